"""When a planted leg wants to lift, and which of two linked legs goes first (thesis §3.1).

A planted limb wants to step when its tip is farther than ``step_size`` from
its target, when its target has left the leg's reach, or when its hip has
moved so far that the planted leg is stretched past
``StepTuning.reach_trigger`` of its reach or folded to within
``fold_trigger`` of its span (:func:`ecs_loco.core.trigger.step_trigger`).
While the body turns, a foot also steps once it lags its target too far about
the pivot (:func:`turn_trigger`). A limb whose opposite or same-side
neighbour is in the air waits (:func:`free_of_links`), and of two linked
limbs wanting to go the same tick the one with the better claim goes
(:func:`claim`, :func:`outranked`). A quadruped with ``Body.speed_gait``
(and ``RhythmTuning.enabled``) keeps only the opposite link (:func:`links`): a fore and hind leg of one side
may swing together, as a walk and a trot have them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, Target, TipConstraint, Transform
from ecs_loco.core.vec import any_set
from ecs_loco.systems.stepping import quiet
from ecs_loco.systems.support import support_groups
from ecs_loco.systems.turning import landing_lead, turn_geometry, turn_share

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["OVERSTRETCH_CLAIM", "claim", "free_of_links", "links", "outranked", "turn_trigger"]

#: Added to the claim of an over-stretched leg: a rank offset above any claim a leg that only
#: trails its target reaches (distance over step size plus waited steps), not a tuning number.
OVERSTRETCH_CLAIM = 1e3


def claim(distance_ratio: np.ndarray, stretch: np.ndarray, reach_trigger: float) -> np.ndarray:
    """How urgently each limb ``(n,)`` wants to step; the higher claim of two linked limbs goes first.

    ``distance_ratio`` ``(n,)`` the tip's distance from its target over
    ``step_size``; ``stretch`` ``(n,)`` its hip distance over its reach. An
    over-stretched leg (past ``reach_trigger``) outranks any leg that only
    trails its target: it is the one holding the body back, and a leg that
    cannot get nearer its target (on a steep descent) would otherwise win
    again every time it lands and starve it.
    """
    urgent = stretch > reach_trigger
    return np.where(urgent, OVERSTRETCH_CLAIM + stretch, np.maximum(distance_ratio, stretch / reach_trigger))


def links(w: LocomotionWorld) -> np.ndarray:
    """``(L, c)`` rows that may not be in the air with each limb: ``w.conflicts``, -1 padded, less the same-side
    neighbours of quadrupeds (four-legged single bodies) with ``Body.speed_gait`` on (while
    ``RhythmTuning.enabled``)."""
    groups = support_groups(w)
    if not groups.has_quad or not w.tuning.rhythm.enabled:
        return w.conflicts
    lb = w.limb_body
    quad = groups.quad[groups.body_group[lb]] & w.body[Body].speed_gait[lb]
    if not quad.any():
        return w.conflicts
    nb = w.conflicts
    keep = ~quad[:, None] | (nb == w.opposite[:, None])
    return np.where(keep, nb, -1)


def free_of_links(w: LocomotionWorld, want: np.ndarray, planted: np.ndarray) -> np.ndarray:
    """Rows ``(k,)`` of the limbs in ``want`` ``(L,)`` none of whose linked limbs is in the air.

    ``planted`` ``(L,)`` the feet down at the start of the tick. Only limbs that
    want to step are checked against their conflicts (a few a tick).
    """
    if quiet.PASS.enabled and not any_set(want):
        return quiet.no_rows()
    air = ~planted
    idx = np.flatnonzero(want)
    nb = links(w)[idx]
    busy = np.any((nb >= 0) & air[np.maximum(nb, 0)], axis=1)
    return idx[~busy]


def outranked(w: LocomotionWorld, cand: np.ndarray, claims: np.ndarray) -> np.ndarray:
    """Candidates ``(L,)`` that a conflicting candidate (opposite or neighbour) beats this tick.

    ``cand`` ``(L,)`` bool, ``claims`` ``(L,)``; a tie goes to the lower row.
    Only candidate rows are examined (False elsewhere).
    """
    rows = np.flatnonzero(cand)
    nb = links(w)[rows]
    valid = nb >= 0
    o = np.maximum(nb, 0)
    mine = claims[rows][:, None]
    beats = (claims[o] > mine) | ((claims[o] == mine) & (o < rows[:, None]))
    out = np.zeros(w.L, bool)
    out[rows] = np.any(valid & cand[o] & beats, axis=1)
    return out


def turn_trigger(w: LocomotionWorld, trigger: np.ndarray) -> np.ndarray:
    """``trigger`` ``(L,)`` plus the feet of turning bodies that lag too far, less those that wait for a farther one.

    Turning in place, a planted foot falls behind about the pivot at the
    yaw rate; were it left until it trails its target by a step size, it
    would reach into its neighbour's room (a spider's legs stand about 30
    degrees apart). So where the turn is at least
    ``StepTuning.turn_trigger_share`` of a foot's motion
    (:func:`ecs_loco.systems.anchoring.turn_share`), the foot is due once its
    angle about the body origin lags its target's by more than the target's
    lead (:func:`ecs_loco.systems.anchoring.landing_lead`) plus
    ``turn_trigger_spacing`` of the angle to its nearest neighbour.

    A due foot that lags less than a due linked one (opposite or
    neighbour) kept down by a foot in the air waits for it: otherwise
    neighbours take turns past a foot that trails on until it reaches
    under them. The farthest behind never waits, so the queue cannot lock,
    and the legs fall into alternating sets, each foot's range about its
    rest the turn over about one step. Bodies that do not turn are left as
    they were.
    """
    M, T = w.body[Motion], w.body[Transform]
    if not (M.yaw_rate != 0.0).any():
        return trigger
    # The outermost rest foot has the largest share: a body whose turn is not at least
    # half of it is not measured (a crowd walking and turning gently).
    geo = turn_geometry(w)
    tangential = np.abs(M.yaw_rate) * geo.body_radius
    if not (tangential >= np.hypot(M.velocity[:, 0], M.velocity[:, 2])).any():
        return trigger
    tuning = w.tuning.stepping
    tc, tg = w.limb[TipConstraint], w.limb[Target]
    share = turn_share(w)
    # Only the planted feet of bodies turning more than walking are measured: the rest keep
    # ``lag`` -inf and are never due.
    rows = np.flatnonzero((np.abs(share) >= tuning.turn_trigger_share) & tc.planted)
    if len(rows) == 0:
        return trigger
    pivot = T.position[w.limb_body[rows]]
    p, q = tc.position[rows], tg.position[rows]
    foot = np.arctan2(p[:, 0] - pivot[:, 0], p[:, 2] - pivot[:, 2])
    target = np.arctan2(q[:, 0] - pivot[:, 0], q[:, 2] - pivot[:, 2])
    lag = np.full(w.L, -np.inf)
    lag[rows] = np.sign(share[rows]) * (np.mod(target - foot + np.pi, 2.0 * np.pi) - np.pi)
    limit = np.abs(share[rows]) * landing_lead(w)[rows] + tuning.turn_trigger_spacing * geo.spacing[rows]
    due = np.zeros(w.L, bool)
    due[rows] = lag[rows] > limit
    out = trigger | due
    late = np.flatnonzero(due)
    nb = links(w)[late]
    valid = nb >= 0
    o = np.maximum(nb, 0)
    waits = np.zeros(w.L, bool)
    waits[late] = np.any(valid & ~tc.planted[o], axis=1)
    behind = valid & waits[o] & (lag[o] > lag[late, None])
    out[late[np.any(behind, axis=1)]] = False
    return out
