"""Following sections pulled after their leaders, level by level (Movement's chains of bodies).

Batch contract: bodies' positions ``(B, 3)`` (world frame, m) and yaws ``(B,)`` (rad); ``leader``
``(B,)`` int, each body's leader or -1; ``levels`` the followers' rows grouped by depth in their
chain (level 1 follows a root, level 2 a level-1 section, ...), every leader on an earlier level.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.vec import norm

__all__ = ["ON_LEADER", "follow_leaders"]

#: A section nearer its leader than this (m, on the ground plane) falls back along the leader's heading
#: (a round-off guard: the direction toward it is undefined).
ON_LEADER = 1e-9


@jit.twinned
def follow_leaders(pos: np.ndarray, yaw: np.ndarray, leader: np.ndarray, spacing: np.ndarray,
                   levels: list[np.ndarray], carry: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """Place each follower ``spacing`` behind its leader on the ground-plane line toward where it was.

    ``pos`` ``(B, 3)`` and ``yaw`` ``(B,)`` hold the leaders already moved and the followers where
    they were; both are updated in place (followers' x, z and yaw; their y is left) and returned.
    ``carry`` ``(B, 3)`` or None: a sideways move added to each follower's old position first (a
    strafing chain's, so its sections walk beside the head). A follower faces its leader
    (``yaw = atan2(-u_x, -u_z)`` with ``u`` the unit vector from leader to follower); one within
    :data:`ON_LEADER` of its leader falls back behind the leader's heading.
    """
    for rows in levels:
        lead = pos[leader[rows]]
        back = pos[rows] - lead
        if carry is not None:
            back[:, 0] += carry[rows, 0]
            back[:, 2] += carry[rows, 2]
        back[:, 1] = 0.0
        n = norm(back)
        lead_yaw = yaw[leader[rows]]
        fallback = -np.stack([np.sin(lead_yaw), np.zeros(len(rows)), np.cos(lead_yaw)], -1)
        u = np.where((n > ON_LEADER)[:, None], back / np.maximum(n, ON_LEADER)[:, None], fallback)
        target = lead + u * spacing[rows][:, None]
        pos[rows, 0] = target[:, 0]
        pos[rows, 2] = target[:, 2]
        yaw[rows] = np.arctan2(-u[:, 0], -u[:, 2])
    return pos, yaw
