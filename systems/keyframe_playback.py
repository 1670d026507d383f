"""KeyframePlayback: the baseline creatures, a clip played back per entity.

For each clip, one batched sample for all entities playing it (two compiled
passes with numba, :func:`ecs_loco.core.clip.play_root` and
:func:`~ecs_loco.core.clip.play_joints`, the ground looked up between them): advance
``time`` by ``dt·rate``, move the root along the clip's root motion from
``origin`` in the entity's heading, put the root at the clip's height above
the ground under it (a character controller keeps a keyframed creature on
the ground; its feet do not adapt), and write world joint positions to
``KeyframeAnimation.pose``. Runs after IK; it touches no procedural entity.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import KeyframeAnimation, Transform
from ecs_loco.core.clip import play_joints, play_root
from ecs_loco.core.frames import rotation_from_trig
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.keyframe_play import play_groups

if TYPE_CHECKING:  # annotations only
    from ecs_loco.core.clip import Clip
    from ecs_loco.core.ground import Ground
    from ecs_loco.systems.resources import LocomotionWorld


class KeyframePlayback(LocomotionSystem):
    reads = ("KeyframeAnimation.time", "KeyframeAnimation.rate", "KeyframeAnimation.origin", "Transform.yaw")
    writes = ("KeyframeAnimation.time", "KeyframeAnimation.pose", "Transform.position")

    def __init__(self, world: LocomotionWorld) -> None:
        super().__init__(world)
        self._packed = None  # the clip groups laid out for the fused passes (systems.keyframe_play)

    def run(self, w: LocomotionWorld) -> None:
        if not w.clip_groups:
            return
        A, T = w.animated[KeyframeAnimation], w.animated[Transform]
        A.time[:] += w.dt * A.rate
        # Every group in two compiled passes, the same bits; this per-group path is the reference and runs
        # whenever the passes do not.
        played, self._packed = play_groups(self._packed, w)
        if played:
            return
        # pose_at for every clip, its per-call steps batched over all players: the headings and the ground
        # under the roots are one call each (each row's values are computed alone, so the bits are pose_at's).
        R = _headings(T.yaw)
        played = []
        for g in w.clip_groups:
            rows = g.rows
            Rg = R[rows]
            i, a, height, pos = play_root(g.clip.times, g.clip.root, g.clip.loop, A.time[rows], A.origin[rows], Rg)
            played.append((g, rows, Rg, i, a, height, pos))
        xz = np.concatenate([p[-1] for p in played]) if len(played) > 1 else played[0][-1]
        ground, _hit = w.terrain.ground_at(xz[:, 0], xz[:, 2])
        start = 0
        for g, rows, Rg, i, a, height, pos in played:
            n = len(pos)
            pos[:, 1] = ground[start:start + n] + height
            start += n
            T.position[rows] = pos
            g.pose[:] = play_joints(g.clip.joints, i, a, pos, Rg)


def pose_at(
    clip: Clip, time: np.ndarray, origin: np.ndarray, yaw: np.ndarray, terrain: Ground
) -> tuple[np.ndarray, np.ndarray]:
    """Root positions ``(n, 3)`` and world joints ``(n, L, J, 3)`` of ``clip`` played from ``origin``.

    ``time`` ``(n,)`` playback times, ``origin`` ``(n, 3)`` where each root path starts, ``yaw``
    ``(n,)`` each entity's heading; the root is kept at the clip's height above the ground.
    """
    R = _headings(yaw)
    i, a, height, pos = play_root(clip.times, clip.root, clip.loop, np.asarray(time, np.float64),
                                  np.asarray(origin, np.float64), R)
    ground, _hit = terrain.ground_at(pos[:, 0], pos[:, 2])
    pos[:, 1] = ground + height
    return pos, play_joints(clip.joints, i, a, pos, R)


def _headings(yaw: np.ndarray) -> np.ndarray:
    """``(n, 3, 3)`` heading rotations of ``(n,)`` yaws (rad): ``yaw_rotation``'s matrices without its sines of
    zero pitch and roll (cos 0 = 1, -sin 0 = -0, sin 0 = 0)."""
    yaw = np.asarray(yaw, np.float64)
    one = np.ones_like(yaw)
    return rotation_from_trig(np.cos(yaw), np.sin(yaw), one, np.full_like(yaw, -0.0), one, np.zeros_like(yaw))
