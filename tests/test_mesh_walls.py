"""Walls of walkable meshes: a block taller than the ground casts' start stops every creature that may not climb it.

Real meshes built in code, real simulations (esper worlds) driven at them.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import MeshGround, Simulation, Terrain
from ecs_loco.core.mesh.shapes import box_mesh
from ecs_loco.course_meshes import prism_mesh
from ecs_loco.systems.walls import casts_rays, climbers, wall_hits
from tests.mesh_scenes import square_floor

pytest.importorskip("numba")

#: The wall's south face (m): the block spans z from here 2 m north, 5 m high, 8 m wide.
WALL_Z = 2.0


def _floor() -> MeshGround:
    return square_floor(20.0, climbable=False)


def _walled(climbable: bool) -> MeshGround:
    ground = _floor()
    ground.add_mesh(*box_mesh(np.array([0.0, 2.5, WALL_Z + 1.0]), np.array([8.0, 5.0, 2.0]), 0.0), raised=True,
                    climbable=climbable)
    return ground


def _drive_north(ground: MeshGround, creature: str, seconds: float = 4.0) -> dict:
    sim = Simulation(ground, seed=0)
    s = sim.spawn(creature, x=0.0, z=-1.0, heading_deg=0.0)
    sim.drive(s, forward=1.0)
    body_z, tip_z, finite = -np.inf, -np.inf, True
    for _ in range(int(round(seconds * 60))):
        sim.step()
        p = sim.pose(s)
        finite &= bool(np.isfinite(p.body_position).all() and np.isfinite(p.tips).all())
        body_z = max(body_z, float(p.body_position[2]))
        tip_z = max(tip_z, float(p.tips[:, 2].max()))
    return {"body_z": body_z, "tip_z": tip_z, "finite": finite, "moved": body_z > -0.9}


@pytest.mark.parametrize("creature", ["alien_crab", "mech_spider"])
def test_a_creature_that_does_not_climb_stops_before_a_tall_mesh_wall(creature):
    r = _drive_north(_walled(climbable=True), creature)
    assert r["finite"] and r["moved"], r
    assert r["body_z"] < WALL_Z and r["tip_z"] < WALL_Z, r  # no foot and no body inside the wall


def test_a_spider_stops_before_a_wall_marked_not_climbable():
    r = _drive_north(_walled(climbable=False), "spider", seconds=3.0)
    assert r["finite"] and r["moved"], r
    assert r["body_z"] < WALL_Z and r["tip_z"] < WALL_Z, r


def _ways(height: float) -> tuple[np.ndarray, np.ndarray]:
    a = np.array([[0.0, height, 0.5]])
    b = np.array([[0.0, height, 2.5]])
    return a, b


def test_only_a_steep_face_whose_solid_rises_over_the_casts_start_is_a_wall():
    ground = _walled(climbable=True)
    a, b = _ways(0.5)
    no = np.zeros(1, bool)
    assert wall_hits(ground, a, b, np.array([1.5]), no, 60.0).tolist() == [True]
    # The block's top under the casts' start: a step the ground casts see, not a wall.
    assert wall_hits(ground, a, b, np.array([5.5]), no, 60.0).tolist() == [False]
    # A climber passes a climbable face, not one marked otherwise.
    assert wall_hits(ground, a, b, np.array([1.5]), ~no, 60.0).tolist() == [False]
    assert wall_hits(_walled(climbable=False), a, b, np.array([1.5]), ~no, 60.0).tolist() == [True]
    # Short of the face, level with nothing, or a zero-length way: never a wall.
    assert wall_hits(ground, a, a + [0.0, 0.0, 1.0], np.array([1.5]), no, 60.0).tolist() == [False]
    assert wall_hits(_floor(), a, b, np.array([1.5]), no, 60.0).tolist() == [False]
    assert wall_hits(ground, a, a, np.array([1.5]), no, 60.0).tolist() == [False]
    assert wall_hits(ground, a * np.nan, b, np.array([1.5]), no, 60.0).tolist() == [False]


def test_a_ramp_met_on_the_way_is_no_wall_whatever_the_wall_slope():
    ground = _floor()
    # A 20-degree ramp rising north from z = 1 to z = 5.
    rise = np.tan(np.radians(20.0)) * 4.0
    ground.add_mesh(*prism_mesh(np.array([[1.0, 0.0], [5.0, rise]]), np.array([[1.0, -0.01], [5.0, -0.01]]), -2.0, 2.0))
    a, b = np.array([[0.0, 0.3, 0.0]]), np.array([[0.0, 0.3, 4.0]])
    assert ground.raycast(a, b - a, 4.0, walls=False).hit.tolist() == [True]
    assert wall_hits(ground, a, b, np.array([0.3 + 0.01]), np.zeros(1, bool), 60.0).tolist() == [False]
    # Even counted steep, its surface is the ground the casts find there: a slope to walk, not a wall.
    assert wall_hits(ground, a, b, np.array([0.3 + 0.01]), np.zeros(1, bool), 10.0).tolist() == [False]


def test_only_grounds_that_cast_rays_have_walls_and_the_climb_column_is_optional():
    assert casts_rays(_floor()) and not casts_rays(Terrain.flat(4.0))

    class Store:
        climb = np.array([True, False, True])

    assert climbers(Store(), np.array([2, 1])).tolist() == [True, False]
    assert climbers(object(), np.array([0, 1])).tolist() == [False, False]


def test_the_floor_under_a_wall_is_no_ground_but_the_floor_under_a_roof_slab_is():
    ground = _walled(climbable=True)
    ground.add_mesh(*box_mesh(np.array([0.0, 2.5, -6.0]), np.array([4.0, 1.0, 2.0]), 0.0), raised=True)  # 2 to 3 m up
    y, hit = ground.ground_at([0.0, 0.0, 0.0, 0.0], [3.0, 3.0, -6.0, -6.0], below=[1.5, 6.0, 2.5, 4.0])
    assert hit.tolist() == [False, True, True, True]  # inside the wall; over it; inside the slab; over it
    assert y[1:].tolist() == pytest.approx([5.0, 0.0, 3.0])
    g, h, field, _ = ground.ground_and_field(0.0, 3.0, below=1.5)
    assert not h and np.isfinite(g) and np.isfinite(field)


class _RaysOnly:
    """A ground that answers the casts but not ``near_steep``: every way is cast."""

    def __init__(self, ground: MeshGround) -> None:
        self._g = ground

    def raycast(self, *a, **k):
        return self._g.raycast(*a, **k)

    def ground_at(self, *a, **k):
        return self._g.ground_at(*a, **k)

    def climbable(self, mesh_id: int) -> bool:
        return self._g.climbable(mesh_id)


def _random_ways(seed: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    a = rng.uniform((-6.0, 0.2, -2.0), (6.0, 6.0, 6.0), (n, 3))
    return a, a + rng.normal(0.0, 1.5, (n, 3))


def test_near_steep_is_true_wherever_a_cast_along_the_way_hits_a_steep_face():
    ground = _walled(climbable=True)
    ground.add_mesh(*box_mesh(np.array([-4.0, 0.5, 0.0]), np.array([1.0, 1.0, 1.0]), 30.0), raised=True)
    ground.set_transform(2, np.array([[1, 0, 0, 0], [0, np.cos(0.3), -np.sin(0.3), 0.2],
                                      [0, np.sin(0.3), np.cos(0.3), 0], [0, 0, 0, 1]], float))
    a, b = _random_ways(3, 3000)
    for slope in (20.0, 45.0, 80.0):
        near = ground.near_steep(a, b, slope)
        d = b - a
        length = np.linalg.norm(d, axis=1)
        hits = ground.raycast(a, d, length, walls=False, both_sides=True)
        steep = hits.hit & (np.abs(hits.normal[:, 1]) < np.cos(np.radians(slope)))
        assert steep.sum() > 50  # the test reaches the walls
        assert not np.any(steep & ~near)
        assert (~near).sum() > 100  # and the pre-test spares casts


def test_a_heightfields_triangles_have_no_steep_face_near_any_way():
    ground = MeshGround.from_terrain(Terrain.hills(30.0, amplitude=0.6, wavelength=12.0, seed=2))
    a, b = _random_ways(4, 500)
    assert not ground.near_steep(a, b, 30.0).any()
    assert ground.near_steep(np.full((1, 3), np.nan), np.zeros((1, 3)), 30.0).all()
    with pytest.raises(ValueError, match="max_slope_deg"):
        ground.near_steep(a, b, float("nan"))


@pytest.mark.parametrize("climb", [False, True])
def test_walls_found_with_the_steep_pre_test_are_those_found_by_casting_every_way(climb):
    ground = _walled(climbable=True)
    a, b = _random_ways(5, 2000)
    over = a[:, 1] + 1.0
    who = np.full(len(a), climb)
    fast = wall_hits(ground, a, b, over, who, 40.0)
    slow = wall_hits(_RaysOnly(ground), a, b, over, who, 40.0)
    assert np.array_equal(fast, slow)
    assert fast.any() != climb
