"""ArcLimit: find the directions a body must not move in (thesis §3.6.3).

Around each body, the awareness circle is probed at ``ARC_SAMPLES`` body-
relative directions. A direction is blocked when the walkable ground there
lies deeper below (or higher above) the ground under the body than the
creature's longest leg chain, when there is no ground at all (off the
terrain), when the straight way there, ``ArcLimitTuning.probe_height`` of
the ride height above the ground, crosses an untraversable obstacle, or, on
a ground of meshes, when the level way there from the body's centre runs
into a wall of a walkable mesh (:mod:`ecs_loco.systems.walls`: a block too
tall for the ground casts, which start a chain's length over the body, to
see; a climber is not stopped by a climbable one).
The thesis only reacted to obstacles; drops are what the rule is for.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import AwarenessCircle, Body, Transform
from ecs_loco.components.weight import ARC_SAMPLES
from ecs_loco.core.arclimit import sample_angles
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.walls import casts_rays, climbers, wall_hits

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

#: Metres added to the awareness radius for the square screened around a body, so the samples' own
#: round-off stays inside it (a round-off guard, not a behaviour knob).
SQUARE_MARGIN = 1e-6


class ArcLimit(LocomotionSystem):
    reads = ("Transform.position", "Transform.yaw", "AwarenessCircle.radius", "Body.ride_height",
             "Body.climb (on a ground of meshes)", "LocomotionWorld.tuning.arc_limit")
    writes = ("AwarenessCircle.blocked",)

    def __init__(self, world) -> None:
        super().__init__(world)
        self._angles = sample_angles(ARC_SAMPLES)
        self._sin, self._cos = np.sin(self._angles)[None, :], np.cos(self._angles)[None, :]

    def run(self, w: LocomotionWorld) -> None:
        if w.B == 0:
            return
        T = w.body[Transform]
        circle = w.body[AwarenessCircle]
        # A direction is blocked by a drop deeper than the legs (or the terrain's edge), or by
        # an untraversable obstacle on the way. Where the ground cannot vary that much around
        # a body (a coarse min/max grid and the walkable obstacles' tops say so) and no wall's
        # box meets its circle, nothing is blocked, and no direction is sampled.
        # A ground that can screen the circles itself in one pass says so (an optional member, see
        # ecs_loco.core.ground); None from it, or no such member, leaves the questions to this system.
        fast = getattr(w.terrain, "circles_to_probe", None)
        screen = None if fast is None else fast(T.position, circle.radius, SQUARE_MARGIN, w.max_chain)
        if screen is None:
            needs = self._needs(w)
        else:
            needs, count = screen  # bare ground: the screen in one pass over the bodies
            if count == 0:
                circle.blocked[:] = False
                return
        rows = np.flatnonzero(needs)
        blocked = np.zeros(circle.blocked.shape, bool)
        if len(rows):
            blocked[rows] = self._probe(w, rows)
        circle.blocked[:] = blocked

    @staticmethod
    def _needs(w) -> np.ndarray:
        """``(B,)`` bodies whose circle may see the ground vary by more than a chain, or meet a wall's box."""
        pos = w.body[Transform].position
        pad = w.body[AwarenessCircle].radius + SQUARE_MARGIN
        rect = (pos[:, 0] - pad, pos[:, 0] + pad, pos[:, 2] - pad, pos[:, 2] + pad)
        needs = ~(w.terrain.ground_range_bound(*rect) <= w.max_chain)
        if w.terrain.can_block():
            needs |= w.terrain.obstacles_meeting(*rect)[1]
        return needs

    def _probe(self, w, rows: np.ndarray) -> np.ndarray:
        """``(len(rows), ARC_SAMPLES)`` blocked samples of the bodies ``rows``."""
        T = w.body[Transform]
        pos, yaw = T.position[rows], T.yaw[rows]
        # sin and cos of yaw + sample angle by the angle-sum identities: B pairs of
        # trigonometric calls instead of B·ARC_SAMPLES (the samples' own are constant).
        r = w.body[AwarenessCircle].radius[rows]
        rs, rc = r * np.sin(yaw), r * np.cos(yaw)
        sx = pos[:, 0:1] + (rs[:, None] * self._cos + rc[:, None] * self._sin)
        sz = pos[:, 2:3] + (rc[:, None] * self._cos - rs[:, None] * self._sin)
        # Cast from a chain's length over the body, not from the sky (a bridge overhead is neither ground nor
        # a riser) and not from the body itself (a ramp ahead may rise above it).
        over = pos[:, 1] + w.max_chain[rows]
        g0, _ = w.terrain.ground_at(pos[:, 0], pos[:, 2], below=pos[:, 1])
        g, hit = w.terrain.ground_at(sx, sz, below=over[:, None])
        blocked = ~hit | (np.abs(g - g0[:, None]) > w.max_chain[rows][:, None])
        if casts_rays(w.terrain):
            a = np.broadcast_to(pos[:, None, :], sx.shape + (3,))
            b = np.stack(np.broadcast_arrays(sx, pos[:, 1:2], sz), axis=-1)
            k = sx.shape[1]
            walled = wall_hits(w.terrain, a.reshape(-1, 3), b.reshape(-1, 3), np.repeat(over, k),
                               np.repeat(climbers(w.body[Body], rows), k), w.tuning.arc_limit.wall_slope_deg)
            blocked |= walled.reshape(sx.shape)
        if not w.terrain.can_block():
            return blocked
        probe = w.tuning.arc_limit.probe_height * w.body[Body].ride_height[rows]
        a = np.stack(np.broadcast_arrays(pos[:, 0:1], (g0 + probe)[:, None], pos[:, 2:3]), axis=-1)
        b = np.stack([sx, g + probe[:, None], sz], axis=-1)
        return blocked | w.terrain.segment_blocked(a, b)
