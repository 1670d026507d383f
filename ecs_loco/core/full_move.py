"""Movement's common case in three kernels: a tick where every body is a single leader and moves in full.

Movement (:mod:`ecs_loco.systems.movement`) turns intent into motion and then
shortens the move by rules most ticks do not need: nothing blocked, no
followers to pull, every leg within reach along the whole move, no support
margin to measure, no crawl. These kernels are those ticks' work, each the
composition of the kernels Movement's numpy path calls, so the rules keep one
source (those kernels) and the compiled twins
(:mod:`ecs_loco.core.compiled.full_move`) fuse each into one loop:

- :func:`full_motion`: the asked motion eased (:func:`ecs_loco.core.motion.asked_motion`,
  :func:`~ecs_loco.core.motion.eased_motion`) and the move it makes;
- :func:`full_reach`: the rotation after the move, the hips before and after, and whether every
  leg stays within its band along the whole move (:func:`ecs_loco.core.reach.chain_fraction_in_annulus`
  is 1) and none leaves reach (:func:`ecs_loco.core.reach.leaves_reach`, Movement's guard);
- :func:`margin_screen_clear`: whether no support group's move needs its margin measured
  (:func:`ecs_loco.core.schedule.move_screen` says so of every group), decided only where it is certain.

The trigonometry stays in the system (numpy's sines and exponentials, see
:mod:`ecs_loco.core.jit`): the kernels take the heading's cosines and sines, the easing factor, the
rotation before the move and the cosines and sines the rotation after it is built from. Batch
contract: ``(B,)`` body values, ``(B, 3)`` world vectors, ``(L,)`` limb values, ``(L, 3)`` world
points, ``(G,)`` support groups; metres, seconds, radians.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.frames import rotation_from_trig, transform_rows
from ecs_loco.core.motion import asked_motion, eased_motion
from ecs_loco.core.reach import chain_fraction_in_annulus, leaves_reach
from ecs_loco.core.schedule import asked_gate_strength
from ecs_loco.core.vec import all_set, any_set, where_rows

__all__ = ["SCREEN_MARGIN", "SCREEN_SLACK", "full_motion", "full_reach", "margin_screen_clear"]

#: Relative and absolute slack (of the margins, distances and need compared, m) that keeps
#: :func:`margin_screen_clear` from deciding where the square roots it takes for the exact rule's
#: ``np.hypot`` could round the other way (they differ by a few units in the last place).
SCREEN_SLACK = 1e-9
SCREEN_MARGIN = 1e-12


def _rows(name: str, a: np.ndarray, n: int) -> None:
    """``a`` has ``n`` rows of the width its name's column has (``(n,)``, ``(n, 2)``, ``(n, 3)``, ``(n, 3, 3)``)."""
    if a.shape[:1] != (n,) or a.shape[1:] != _TAIL.get(name, ()):
        raise ValueError(f"{name} must have shape {(n, *_TAIL.get(name, ()))}, got {a.shape}")


#: The trailing shape of each argument that is not one value a row.
_TAIL = {"velocity": (3,), "position": (3,), "vel_out": (3,), "pos_out": (3,), "R0": (3, 3), "R1_out": (3, 3),
         "pos1": (3,), "rest_root": (3,), "tip": (3,), "destination": (3,), "hips_out": (3,), "was_at": (2,),
         "margin_at": (2, 2), "com": (3,)}


@jit.twinned
def full_motion(strafe: np.ndarray, forward: np.ndarray, sprint: np.ndarray, movement_speed: np.ndarray,
                sprint_multiplier: np.ndarray, weight: np.ndarray, cos_yaw: np.ndarray, sin_yaw: np.ndarray,
                foothold_scale: np.ndarray, alpha: np.ndarray, velocity: np.ndarray, yaw_rate: np.ndarray,
                turn: np.ndarray, turn_rate_deg: np.ndarray, turn_cap: np.ndarray, dt: float, position: np.ndarray,
                yaw: np.ndarray,
                vel_out: np.ndarray, rate_out: np.ndarray, pos_out: np.ndarray,
                yaw_out: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Velocity, yaw rate, position and yaw after a full move of single leaders with nothing blocked.

    The intent (``strafe``, ``forward``, ``sprint``, ``turn`` ``(B,)``) asks a motion
    (:func:`~ecs_loco.core.motion.asked_motion` of the speeds and ``weight``), eased by ``alpha``
    from last tick's ``velocity`` ``(B, 3)`` and ``yaw_rate`` (:func:`~ecs_loco.core.motion.eased_motion`,
    heading ``cos_yaw``, ``sin_yaw``, no body hit, every body a leader; the full yaw rate ``turn_rate_deg``
    in radians, capped at ``turn_cap`` rad/s once any body turns); the body then moves by
    ``velocity * dt`` on the ground plane (x, z of ``position`` ``(B, 3)``) and turns by ``rate * dt``.
    Fills and returns ``(vel_out (B, 3), rate_out (B,), pos_out (B, 3), yaw_out (B,))``.

    Raises:
        ValueError: a column or an output does not have ``B = len(strafe)`` rows.
    """
    B = len(strafe)
    for name, a in (("forward", forward), ("sprint", sprint), ("movement_speed", movement_speed),
                    ("sprint_multiplier", sprint_multiplier), ("weight", weight), ("cos_yaw", cos_yaw),
                    ("sin_yaw", sin_yaw), ("foothold_scale", foothold_scale), ("alpha", alpha),
                    ("yaw_rate", yaw_rate), ("turn", turn), ("turn_rate_deg", turn_rate_deg), ("turn_cap", turn_cap),
                    ("velocity", velocity), ("position", position), ("yaw", yaw),
                    ("vel_out", vel_out), ("rate_out", rate_out), ("pos_out", pos_out), ("yaw_out", yaw_out)):
        _rows(name, a, B)
    local, speed, _ = asked_motion(strafe, forward, sprint, movement_speed, sprint_multiplier, weight)
    full_rate = np.radians(turn_rate_deg)
    if any_set(turn != 0.0):
        full_rate = np.minimum(full_rate, turn_cap)
    vel, rate = eased_motion(local, speed, cos_yaw, sin_yaw, foothold_scale, alpha, velocity, yaw_rate,
                             np.zeros(B, bool), turn, full_rate, np.ones(B, bool))
    d = vel * dt
    pos = position.copy()
    pos[:, 0] += d[:, 0]
    pos[:, 2] += d[:, 2]
    vel_out[:] = vel
    rate_out[:] = rate
    pos_out[:] = pos
    yaw_out[:] = yaw + rate * dt
    return vel_out, rate_out, pos_out, yaw_out


@jit.twinned
def full_reach(R0: np.ndarray, pos0: np.ndarray, yaw_trig: np.ndarray, pitch_trig: np.ndarray,
               roll_trig: np.ndarray, pos1: np.ndarray, limb_body: np.ndarray, rest_root: np.ndarray,
               planted: np.ndarray, tip: np.ndarray, destination: np.ndarray, stretch_limit: np.ndarray,
               reach: np.ndarray, min_reach: np.ndarray, fold_margin: float, chain_root: np.ndarray,
               R1_out: np.ndarray, hips_out: np.ndarray) -> tuple[np.ndarray, np.ndarray, bool]:
    """The rotation and hips after the move (into ``R1_out`` ``(B, 3, 3)``, ``hips_out`` ``(L, 3)``), and
    whether every leg keeps its anchor in reach.

    Pose before: rotation ``R0`` ``(B, 3, 3)``, position ``pos0`` ``(B, 3)``; after: position ``pos1``
    ``(B, 3)`` and the rotation of the new yaw and the pitch and roll, built as
    :func:`ecs_loco.core.frames.rotation_from_trig` builds it from the cosines (row 0) and sines (row 1)
    ``(2, B)`` of the yaw ``yaw_trig``, the pitch ``pitch_trig`` and the roll ``roll_trig`` (numpy's, as
    the pose memo keeps them). Each leg's body ``limb_body`` and hip in its body's frame ``rest_root``
    ``(L, 3)``. A leg's anchor is its ``tip`` where ``planted``, else its step's ``destination``
    (``LocomotionWorld.anchors``); its band (``LocomotionWorld.reach_band``) runs from ``min_reach``
    plus ``fold_margin`` of its span to ``stretch_limit`` ``(B,)`` (of its body, at most 1) of its
    ``reach``. True where the least fraction of the move over each chain (``chain_root`` ``(B,)``)
    keeping every anchor in its band is 1 and no hip leaves ``[min_reach, reach]`` of its anchor: the
    move is then taken in full, and Movement's guard holds nothing back.

    Raises:
        IndexError: a limb's body, or a body's chain root, is out of range.
        ValueError: the body or limb columns, the sines or an output do not have ``B = len(pos0)`` or
            ``L = len(limb_body)`` rows.
    """
    B, L = len(pos0), len(limb_body)
    _rows("position", pos0, B)
    for name, a in (("R0", R0), ("R1_out", R1_out), ("pos1", pos1), ("stretch_limit", stretch_limit),
                    ("chain_root", chain_root)):
        _rows(name, a, B)
    for name, a in (("yaw_trig", yaw_trig), ("pitch_trig", pitch_trig), ("roll_trig", roll_trig)):
        if a.shape != (2, B):
            raise ValueError(f"{name} must have shape {(2, B)}, got {a.shape}")
    for name, a in (("rest_root", rest_root), ("planted", planted), ("tip", tip), ("destination", destination),
                    ("reach", reach), ("min_reach", min_reach), ("hips_out", hips_out)):
        _rows(name, a, L)
    if L and (limb_body.min() < 0 or limb_body.max() >= B):
        raise IndexError(f"full_reach: limb_body must index the {B} bodies")
    R1_out[:] = rotation_from_trig(yaw_trig[0], yaw_trig[1], pitch_trig[0], -pitch_trig[1], roll_trig[0],
                                   roll_trig[1])
    anchors = where_rows(planted, tip, destination)
    hips0 = transform_rows(R0, pos0, limb_body, rest_root)
    hips_out[:] = transform_rows(R1_out, pos1, limb_body, rest_root)
    r_min = min_reach + fold_margin * (reach - min_reach)
    r_max = np.minimum(stretch_limit[limb_body], 1.0) * reach
    scale = chain_fraction_in_annulus(hips0, hips_out, anchors, r_min, r_max, limb_body, chain_root)
    bad = leaves_reach(hips0, hips_out, anchors, reach, min_reach)
    return R1_out, hips_out, bool(all_set(scale == 1.0) and not any_set(bad))


@jit.twinned
def margin_screen_clear(limb_group: np.ndarray, planted: np.ndarray, held: np.ndarray, was_planted: np.ndarray,
                        was_at: np.ndarray, tip: np.ndarray, margin: np.ndarray, margin_at: np.ndarray,
                        com: np.ndarray, velocity: np.ndarray, dt: float, intent_length: np.ndarray,
                        sprint: np.ndarray, movement_speed: np.ndarray, sprint_multiplier: np.ndarray,
                        weight: np.ndarray, speed_gait: np.ndarray, margin_fraction: np.ndarray,
                        footprint: np.ndarray, stable_lift: np.ndarray, static: np.ndarray) -> bool:
    """True where :func:`ecs_loco.core.schedule.move_screen` is sure to check no group: no margin to measure.

    Per support group ``G`` (a single body is its own; a chain's values are its root body's, its
    centre of mass the group's). The screen's inputs as Movement gathers them (``MarginBound.lower``,
    ``move_screen``), per limb ``(L,)``: its group ``limb_group``, ``planted`` and gate-``held`` now,
    ``was_planted`` at the bound's measurement and where (``was_at`` ``(L, 2)`` x, z), the ``tip``
    ``(L, 3)`` now; per group ``(G,)``: the two remembered margins ``margin`` ``(B, 2)`` measured with the centre of
    mass at ``margin_at`` ``(B, 2, 2)`` (x, z), the centre of mass now ``com`` ``(B, 3)``, the move
    ``velocity * dt`` ``(B, 3)``, the gate's strength at the speed the intent asks
    (:func:`ecs_loco.core.schedule.asked_gate_strength` of ``intent_length``, ``sprint``,
    ``movement_speed``, ``sprint_multiplier``, ``weight``, ``speed_gait``), ``margin_fraction``,
    ``footprint``, ``stable_lift`` and ``static``.

    A body is clear where the exact screen cannot check it: no stable lift, not static, the gate
    off, every foot down (planted and not held), or no move on the ground plane; or its margin
    bound, less the move, keeps the need by more than the rounding of the square roots taken here
    for the exact screen's ``np.hypot`` (:data:`SCREEN_SLACK`, :data:`SCREEN_MARGIN`). False where
    any body is not clear (also where a value is not finite): Movement's numpy path then decides.

    Raises:
        IndexError: a limb's group is out of range.
        ValueError: a limb or group column does not have ``L = len(limb_group)`` or ``G = len(margin)`` rows.
    """
    G, L = len(margin), len(limb_group)
    if margin.shape != (G, 2):
        raise ValueError(f"margin must have shape {(G, 2)}, got {margin.shape}")
    for name, a in (("planted", planted), ("held", held), ("was_planted", was_planted), ("was_at", was_at),
                    ("tip", tip)):
        _rows(name, a, L)
    for name, a in (("margin_at", margin_at), ("com", com), ("velocity", velocity), ("intent_length", intent_length),
                    ("sprint", sprint), ("movement_speed", movement_speed), ("sprint_multiplier", sprint_multiplier),
                    ("weight", weight), ("speed_gait", speed_gait), ("margin_fraction", margin_fraction),
                    ("footprint", footprint), ("stable_lift", stable_lift), ("static", static)):
        _rows(name, a, G)
    strength = asked_gate_strength(np.arange(G), intent_length, sprint, movement_speed, sprint_multiplier, weight,
                                   speed_gait)
    if len(limb_group) and (limb_group.min() < 0 or limb_group.max() >= G):
        raise IndexError(f"margin_screen_clear: limb_group must index the {G} bodies")
    down = planted & ~held
    in_air = np.bincount(limb_group, weights=~down, minlength=G) > 0
    waits = np.bincount(limb_group, weights=held, minlength=G) > 0
    gone = was_planted & ~(planted & (tip[:, 0] == was_at[:, 0]) & (tip[:, 2] == was_at[:, 1]))
    intact = np.bincount(limb_group, weights=gone, minlength=G) == 0
    step = velocity[:, [0, 2]] * dt
    moves = (step[:, 0] != 0.0) | (step[:, 1] != 0.0)
    may = stable_lift & static & (strength > 0.0) & in_air & moves
    with np.errstate(invalid="ignore", over="ignore"):
        far = [np.sqrt((com[:, 0] - margin_at[:, k, 0]) ** 2 + (com[:, 2] - margin_at[:, k, 1]) ** 2)
               for k in range(2)]
        term = [margin[:, k] - far[k] for k in range(2)]
        # A term of a margin never measured (-inf) is -inf on both screens, exactly.
        err = [np.where(margin[:, k] == -np.inf, 0.0, np.abs(margin[:, k]) + far[k]) for k in range(2)]
        bound = np.maximum(term[0], term[1])
        length = np.sqrt(step[:, 0] ** 2 + step[:, 1] ** 2)
        need = 0.5 * (margin_fraction * footprint * (2.0 * strength - 1.0))
        slack = SCREEN_SLACK * (np.maximum(err[0], err[1]) + np.abs(bound) + length + np.abs(need)) + SCREEN_MARGIN
        sure = np.isfinite(bound) & np.isfinite(length) & np.isfinite(need) & np.isfinite(slack)
        keeps = sure & np.isfinite(margin[:, 0]) & intact & ~waits & ((bound - length) - need > slack)
    return not any_set(may & ~keeps)
