"""The limb-scheduling queue and the speed rule of the stability gate (numpy only, batched).

Limbs that want to step queue for lift-off. Their claim, highest first, is
today's claim (an over-stretched leg far on top, then distance to target over
``step_size``) plus the seconds each has waited, counted in nominal step
durations: a limb held back for one step's time ranks with one a whole
``step_size`` farther from its target, so no request waits for ever.

The stability gate asks the feet that stay planted to keep the centre of mass
inside their polygon by a margin. How strictly, follows the body's speed when
``Body.speed_gait`` is on: at walking speed or below (``movement_speed / body
weight``) the gate is static and full; it gives way linearly until sprint speed
(walking speed times ``sprint_multiplier``), where support is dynamic (a
running body is held up by its momentum, not by its polygon) and the gate is off.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.vec import clamp

__all__ = ["asked_gate_strength", "gate_strength", "move_screen", "queue_claim", "queue_held", "required_margin"]


def queue_claim(claim: np.ndarray, waiting: np.ndarray, nominal_duration: np.ndarray, queued: np.ndarray) -> np.ndarray:
    """Claims ``(n,)`` with waiting time added where ``queued``.

    ``claim`` ``(n,)`` today's claims, ``waiting`` ``(n,)`` seconds held,
    ``nominal_duration`` ``(n,)`` seconds (> 0) of one step, ``queued`` ``(n,)``
    bool: the rows whose body runs the queue (others keep their claim exactly).
    """
    return np.where(queued, claim + waiting / nominal_duration, claim)


def gate_strength(speed: np.ndarray, walk_speed: np.ndarray, sprint_multiplier: np.ndarray, follows_speed: np.ndarray) -> np.ndarray:
    """``(B,)`` in [0, 1]: 1 = static stability required, 0 = dynamic support (gate off).

    ``speed`` ``(B,)`` ground speed m/s; ``walk_speed`` ``(B,)`` m/s;
    ``sprint_multiplier`` ``(B,)`` >= 1; ``follows_speed`` ``(B,)`` bool
    (``Body.speed_gait``): where False the gate is always full.
    """
    span = walk_speed * (sprint_multiplier - 1.0)
    over = np.where(span > 0.0, (speed - walk_speed) / np.where(span > 0.0, span, 1.0), 0.0)
    return np.where(follows_speed, 1.0 - clamp(over, 0.0, 1.0), 1.0)


@jit.twinned
def asked_gate_strength(rows: np.ndarray, intent_length: np.ndarray, sprint: np.ndarray, movement_speed: np.ndarray,
                        sprint_multiplier: np.ndarray, weight: np.ndarray, follows_speed: np.ndarray) -> np.ndarray:
    """``(n,)`` :func:`gate_strength` of bodies ``rows`` ``(n,)`` int at the ground speed their intent asks.

    The asked speed is walking speed (``movement_speed / weight``) times ``sprint_multiplier`` where
    ``sprint``, times ``intent_length`` (the intent's length) capped at 1. Every other argument is a
    ``(B,)`` column of all the bodies (``weight`` already floored above 0); ``rows`` picks the bodies.
    """
    walk = movement_speed[rows] / weight[rows]
    speed = walk * np.where(sprint[rows], sprint_multiplier[rows], 1.0) * np.minimum(intent_length[rows], 1.0)
    return gate_strength(speed, walk, sprint_multiplier[rows], follows_speed[rows])


def required_margin(strength: np.ndarray, margin_fraction: np.ndarray, footprint: np.ndarray) -> np.ndarray:
    """Margin ``(n,)`` metres the feet left planted must keep round the centre of mass.

    ``margin_fraction × footprint`` for a full gate, falling linearly with the
    gate's ``strength`` to minus that when it is all but off (a fast body may
    lift with its centre of mass a little outside the polygon).
    """
    return margin_fraction * footprint * (2.0 * strength - 1.0)


@jit.twinned
def move_screen(limb_group: np.ndarray, planted: np.ndarray, held: np.ndarray, margin: np.ndarray,
                strength: np.ndarray, margin_fraction: np.ndarray, footprint: np.ndarray, step: np.ndarray,
                stable_lift: np.ndarray, static: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Which support groups' moves must be measured against their margin: ``(check, waits, margin, need)`` ``(G,)``.

    Per limb ``(L,)``: its group ``limb_group``, whether it stands ``planted`` and whether the gate ``held``
    it; per group ``(G,)``: a lower bound on its margin now (``margin``, m), the gate's ``strength``,
    its ``margin_fraction`` and ``footprint`` (m), the length of its move ``step`` (m), and whether it
    lifts only when stable and holds to static balance. ``waits``: a limb of the group is held (its
    bound is then -inf, returned as ``margin``); ``need``: half :func:`required_margin`; ``check``: a
    stable-lift, static group with the gate on, a foot in the air and a move whose bound, less the move,
    is not known to keep ``need``. A group index out of range raises ``IndexError``.
    """
    G = len(margin)
    if len(limb_group) and (limb_group.min() < 0 or limb_group.max() >= G):
        raise IndexError(f"move_screen: limb_group must index the {G} groups")
    in_air = np.bincount(limb_group, weights=~planted, minlength=G) > 0
    waits = np.bincount(limb_group, weights=held, minlength=G) > 0
    margin = np.where(waits, -np.inf, margin)
    need = 0.5 * required_margin(strength, margin_fraction, footprint)
    check = stable_lift & static & (strength > 0.0) & in_air & (step > 0.0) & ~(margin - step >= need)
    return check, waits, margin, need


def queue_held(group: np.ndarray, claim: np.ndarray, blocked: np.ndarray, groups: int) -> np.ndarray:
    """Rows ``(n,)`` that must wait because a blocked row of their group ranks above them.

    ``group`` ``(n,)`` support-group index of each candidate row, ``claim``
    ``(n,)``, ``blocked`` ``(n,)`` bool: candidates the gate refused. The front
    of a group's queue that cannot lift holds back the limbs behind it, so the
    body shifts over for it rather than other legs taking its turn.
    """
    top = np.full(groups, -np.inf)
    if np.any(blocked):
        np.maximum.at(top, group[blocked], claim[blocked])
    return ~blocked & (claim < top[group])


def stays_after_claims(slots: np.ndarray, rows: np.ndarray, group: np.ndarray, lifting: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For lift candidates ``rows`` ``(n,)`` in claim order within their ``group`` ``(n,)`` (sorted by group):
    ``(stays, start)``.

    ``slots`` ``(n, N)``: the limbs of each candidate's support group (-1 padding); ``lifting`` ``(L,)``: limbs in
    the air or lifting regardless. ``stays[i, k]``: slot ``k`` stays planted when candidate ``i`` is measured, with
    every candidate ranked above it in its group lifting too. ``start[i]``: the first candidate of ``i``'s group.
    """
    s = np.maximum(slots, 0)
    mine = s == rows[:, None]
    # np.add.accumulate, not np.cumsum: numpy 2.4's cumsum keeps a small Python object for good
    # on some calls (measured: 3.5 kB per 400 ticks of the gate, never released).
    count = np.add.accumulate(mine.astype(np.int64), axis=0)
    above = count - mine  # candidates before this row, counted per slot
    first = np.concatenate([[True], group[1:] != group[:-1]])
    start = np.maximum.accumulate(np.where(first, np.arange(len(group)), 0))
    above -= count[start] - mine[start]
    return (slots >= 0) & ~lifting[s] & ~mine & (above == 0), start


def queue_fronts(refused: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(front, through)`` ``(n,)``: candidates refused (``refused``), or let through, with no refusal before them
    in their group (whose first candidate is ``start`` ``(n,)``, as :func:`stays_after_claims` gives it)."""
    seen = np.add.accumulate(refused.astype(np.int64)) - refused
    clear = seen == seen[start]
    return refused & clear, ~refused & clear
