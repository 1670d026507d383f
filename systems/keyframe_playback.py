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

if TYPE_CHECKING:  # annotations only
    from ecs_loco.core.clip import Clip
    from ecs_loco.core.ground import Ground
    from ecs_loco.systems.resources import LocomotionWorld


class KeyframePlayback(LocomotionSystem):
    reads = ("KeyframeAnimation.time", "KeyframeAnimation.rate", "KeyframeAnimation.origin", "Transform.yaw")
    writes = ("KeyframeAnimation.time", "KeyframeAnimation.pose", "Transform.position")

    def run(self, w: LocomotionWorld) -> None:
        if not w.clip_groups:
            return
        A, T = w.animated[KeyframeAnimation], w.animated[Transform]
        A.time[:] += w.dt * A.rate
        for g in w.clip_groups:
            rows = g.rows
            pos, joints = pose_at(g.clip, A.time[rows], A.origin[rows], T.yaw[rows], w.terrain)
            T.position[rows] = pos
            g.pose[:] = joints


def pose_at(
    clip: Clip, time: np.ndarray, origin: np.ndarray, yaw: np.ndarray, terrain: Ground
) -> tuple[np.ndarray, np.ndarray]:
    """Root positions ``(n, 3)`` and world joints ``(n, L, J, 3)`` of ``clip`` played from ``origin``.

    ``time`` ``(n,)`` playback times, ``origin`` ``(n, 3)`` where each root path starts, ``yaw``
    ``(n,)`` each entity's heading; the root is kept at the clip's height above the ground.
    """
    yaw = np.asarray(yaw, np.float64)
    # yaw_rotation's matrices without its sines of zero pitch and roll (cos 0 = 1, -sin 0 = -0, sin 0 = 0).
    one = np.ones_like(yaw)
    R = rotation_from_trig(np.cos(yaw), np.sin(yaw), one, np.full_like(yaw, -0.0), one, np.zeros_like(yaw))
    i, a, height, pos = play_root(clip.times, clip.root, clip.loop, np.asarray(time, np.float64),
                                  np.asarray(origin, np.float64), R)
    ground, _hit = terrain.ground_at(pos[:, 0], pos[:, 2])
    pos[:, 1] = ground + height
    return pos, play_joints(clip.joints, i, a, pos, R)
