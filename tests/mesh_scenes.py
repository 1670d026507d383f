"""Scene pieces the mesh-ground tests share: placements of a mesh, a flat square floor, and the demo's crowd
on its mesh level walked twice, one ground switch on and off.

Frames: world frame, y up, metres; a placement is the 4x4 matrix
``MeshGround.set_transform`` takes (rotation in the top-left 3x3, translation
in the last column).
"""

from __future__ import annotations

import numpy as np

from ecs_loco import MeshGround
from ecs_loco.components import TipConstraint, Transform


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


def demo_crowds(switch: str, crowd: int = 12, seed: int = 4) -> list:
    """Two demo worlds (``demo_game.world.DemoWorld``) of ``crowd`` spiders on the demo's mesh level, the first with its
    ground's ``switch`` (a ``MeshGround`` method such as ``"set_fused"``) called with ``True``, the second ``False``."""
    from demo_game.level import build_level
    from demo_game.world import DemoWorld

    worlds = []
    for on in (True, False):
        level = build_level()
        getattr(level.terrain, switch)(on)
        worlds.append(DemoWorld(level, crowd=crowd, twins=False, gallery=False, seed=seed))
    return worlds


def assert_walk_alike(worlds: list, ticks: int) -> None:
    """Tick ``worlds`` together ``ticks`` times; every tick their joints, bodies and tips must be the same bits."""
    for tick in range(ticks):
        states = []
        for dw in worlds:
            dw.tick()
            W = dw.sim.world
            tc = W.limb[TipConstraint]
            states.append([a.tobytes() for a in (W.joints, W.body[Transform].position, W.body[Transform].rotation,
                                                 tc.position, tc.planted, tc.destination)])
        assert states[0] == states[1], f"the walks differ at tick {tick}"
