"""Where the leg clearance's candidate steps land: each one moved aside or shortened put on the ground and checked.

:meth:`~ecs_loco.systems.stepping.clearance.LegClearance.clear` tries a
step's candidates in the batches of its plan
(:func:`~ecs_loco.systems.stepping.clearance_plan.search_plan`). A candidate
other than the step as aimed lands on the ground under it (within the leg's
reach under its hip, as the landing casts), and is a foothold only where the
leg may land there (:func:`~ecs_loco.systems.stepping.landing.can_land`) and,
with adaptive steps, where it scores at least ``ClearanceTuning.score_share``
of the step as aimed (unless it keeps the step's full length). Each candidate
of each row depends on that row alone, so :class:`Moves` may ask the ground
for one batch at a time (the reference) or, with
:data:`~ecs_loco.systems.stepping.lift_pass.PASS`, for every moved
candidate of the batches still to come at the first batch that needs any,
and remember the answers for the later batches and the steps that go anyway:
one query of each kind instead of one a batch, the same bits.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body
from ecs_loco.core.foothold_score import ScoreTerms, score_footholds
from ecs_loco.core.footing import foothold
from ecs_loco.systems.stepping.clearance_plan import Stage
from ecs_loco.systems.stepping.landing import can_land

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["Moves"]


class Moves:
    """The candidate steps of the ``n`` lifting legs of one ``LegClearance.clear`` call.

    ``idx`` ``(n,)`` limbs on bodies ``b`` ``(n,)`` lifting off at ``lift_off`` ``(n, 3)`` toward ``dest``
    ``(n, 3)`` world frame; ``along`` ``(n, 3)`` the step, ``side`` ``(n, 3)`` the unit vector across it and
    ``shift`` ``(n,)`` m one sideways stage; ``end_origin`` ``(n, 3)``, ``end_rot`` ``(n, 3, 3)`` each body
    where the step lands; ``fraction``, ``sideways`` ``(U,)`` the plan's candidates
    (:func:`~ecs_loco.systems.stepping.clearance_plan.candidate_order`), which ``Stage.candidate`` indexes;
    ``shared``: remember the answers across batches (else one batch at a time).
    """

    def __init__(self, w: LocomotionWorld, idx: np.ndarray, b: np.ndarray, lift_off: np.ndarray, dest: np.ndarray,
                 along: np.ndarray, side: np.ndarray, shift: np.ndarray, end_origin: np.ndarray,
                 end_rot: np.ndarray, terms: ScoreTerms, fraction: np.ndarray, sideways: np.ndarray,
                 shared: bool) -> None:
        self.w, self.idx, self.b, self.lift_off, self.dest = w, idx, b, lift_off, dest
        self.along, self.side, self.shift, self.end_origin, self.end_rot = along, side, shift, end_origin, end_rot
        self.terms, self.fraction, self.sideways, self.shared = terms, fraction, sideways, shared
        #: ``(n,)`` the score of each step as aimed, asked at first need.
        self.aimed: np.ndarray | None = None
        U, n = len(fraction), len(idx)
        #: ``(U, n)``: whether each candidate of each row is known, its ground height and whether it is a foothold.
        self.known, self.height, self.fine = np.zeros((U, n), bool), np.zeros((U, n)), np.zeros((U, n), bool)
        #: ``(U, n)`` m: each candidate's :func:`~ecs_loco.systems.stepping.swing.clearing_floor`, NaN until asked
        #: (:func:`~ecs_loco.systems.stepping.lift_pass.shared_heights`; its routes, and the steps that go anyway,
        #: ask it once).
        self.floors = np.full((U, n), np.nan)

    def stage(self, r: np.ndarray, stage: Stage, later: tuple[Stage, ...]) -> tuple[np.ndarray, np.ndarray]:
        """``(cand, fine)``: the ``C`` candidates of ``stage`` for rows ``r`` ``(m,)``, ``(C, m, 3)`` world frame
        (moved ones on the ground), and ``(C, m)`` bool which are footholds; ``later`` the batches that may
        follow (asked at once with this one when ``shared``)."""
        f_c, k_c, moved = stage.fraction, stage.sideways, stage.moved
        lift_off, along, side, shift = self.lift_off, self.along, self.side, self.shift
        cand = lift_off[r][None] + f_c[:, None, None] * along[r][None] \
            + (k_c[:, None] * shift[r][None])[..., None] * side[r][None]                    # (C, m, 3)
        fine = np.ones(cand.shape[:2], bool)
        if len(moved) == 0:
            return cand, fine
        if not self.shared:
            c_m = cand[moved].reshape(-1, 3)
            reps = len(moved)
            y, ok = self._land(np.tile(r, reps), c_m, np.repeat(stage.full_length, len(r)))
            c_m[:, 1] = y
            cand[moved] = c_m.reshape(reps, len(r), 3)
            fine[moved] = ok.reshape(reps, len(r))
            return cand, fine
        u = stage.candidate[moved]
        if not self.known[u][:, r].all():
            every = np.unique(np.concatenate([u] + [s.candidate[s.moved] for s in later]))
            cu, cp = np.nonzero(~self.known[every][:, r])
            gu, gr = every[cu], r[cp]
            points = lift_off[gr] + self.fraction[gu][:, None] * along[gr] \
                + (self.sideways[gu] * shift[gr])[:, None] * side[gr]
            self.height[gu, gr], self.fine[gu, gr] = self._land(gr, points, self.fraction[gu] >= 1.0)
            self.known[gu, gr] = True
        cand[moved, :, 1] = self.height[u][:, r]
        fine[moved] = self.fine[u][:, r]
        return cand, fine

    def _land(self, rows: np.ndarray, points: np.ndarray, full_length: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(y, ok)`` ``(k,)``: the ground height under candidates ``points`` ``(k, 3)`` of rows ``rows`` ``(k,)``
        and whether each is a foothold (``full_length`` ``(k,)``: it keeps its step's full length)."""
        w, idx, b = self.w, self.idx, self.b
        hip_then = self.end_origin[rows] + np.einsum("mij,mj->mi", self.end_rot[rows], w.rest_root[idx[rows]])
        ir, br = idx[rows], b[rows]
        hip_now = w.poses.hips()[ir]
        # The ground within the leg's reach under its hip (as the landing casts), so a deck overhead is never
        # taken for it.
        y, hit = foothold(w.terrain, points[:, 0], points[:, 2], max_slope_deg=w.tuning.footing.max_slope_deg,
                          below=np.maximum(hip_then[:, 1], hip_now[:, 1]) + w.reach[ir])
        points = points.copy()
        points[:, 1] = y
        adapt = w.body[Body].adaptive_steps[br]
        ok = can_land(w, ir, br, adapt, points, hit, hip_then, hip_now)
        if np.any(adapt):
            # With adaptive steps a step shortened to keep clear still lands on a good foothold.
            if self.aimed is None:
                aimed_hip = self.end_origin + np.einsum("mij,mj->mi", self.end_rot, w.rest_root[idx])
                self.aimed, _, _ = score_footholds(w.terrain, self.dest[:, 0], self.dest[:, 2], aimed_hip,
                                                   w.reach[idx], terms=self.terms)
            score, _, _ = score_footholds(w.terrain, points[:, 0], points[:, 2], hip_then, w.reach[ir],
                                          terms=self.terms)
            ok &= ~adapt | full_length | (score >= w.tuning.clearance.score_share * self.aimed[rows])
        return y, ok
