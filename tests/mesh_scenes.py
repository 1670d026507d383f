"""Scene pieces the mesh-ground tests share: placements of a mesh and a flat square floor.

Frames: world frame, y up, metres; a placement is the 4x4 matrix
``MeshGround.set_transform`` takes (rotation in the top-left 3x3, translation
in the last column).
"""

from __future__ import annotations

import numpy as np

from ecs_loco import MeshGround


def turn(yaw_deg: float, pitch_deg: float, t) -> np.ndarray:
    """``(4, 4)`` placement: pitched ``pitch_deg`` about x, then turned ``yaw_deg`` about y, moved to ``t`` (3,) m."""
    a, b = np.radians(yaw_deg), np.radians(pitch_deg)
    ry = np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    m = np.eye(4)
    m[:3, :3] = ry @ rx
    m[:3, 3] = t
    return m


def square_floor(half: float, **kwargs) -> MeshGround:
    """A level floor at y = 0 spanning ``[-half, half]`` m in x and z (two triangles facing up); ``kwargs`` as
    ``MeshGround`` takes them (material, climbable)."""
    v = np.array([[-half, 0, -half], [half, 0, -half], [half, 0, half], [-half, 0, half]], float)
    return MeshGround(v, [[0, 2, 1], [0, 3, 2]], **kwargs)
