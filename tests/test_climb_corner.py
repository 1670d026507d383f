"""Climbing round convex edges whatever their direction: a vertical outside corner, and a ledge met at an angle.

Real meshes built in code (an open floor not climbable and a climbable box on
it), real esper worlds through the facade. Each run records the body frame and
the feet every tick; the checks read how far the planted feet lie from the
box's faces (it is known exactly), how deep any drawn foot goes into it, foot
skate, and that nothing is NaN.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import Simulation
from ecs_loco.components import TipConstraint
from ecs_loco.core.mesh.shapes import box_mesh
from tests.mesh_scenes import square_floor

pytest.importorskip("numba")

#: A climbable tower 3 m square and 4 m tall: its near face at z = 3 (x from -1.5 to 1.5), its side faces at
#: x = -1.5 and x = 1.5, its back face at z = 6.
TOWER = ((0.0, 2.0, 4.5), (3.0, 4.0, 3.0))
#: A climbable block 2.5 m tall, wide enough (x from -6 to 6) that a diagonal walk down its face at z = 2 stays
#: on that face.
WIDE_LEDGE = ((0.0, 1.25, 0.0), (12.0, 2.5, 4.0))


def _ground(box):
    g = square_floor(20.0, climbable=False)
    g.add_mesh(*box_mesh(np.array(box[0]), np.array(box[1]), 0.0), climbable=True)
    return g


def _depth_inside(points, box):
    """``(n,)`` m how deep each point lies inside the floor or the box (0 outside both)."""
    lo, hi = np.array(box[0]) - 0.5 * np.array(box[1]), np.array(box[0]) + 0.5 * np.array(box[1])
    inside = np.maximum(np.min(np.minimum(points - lo, hi - points), axis=1), 0.0)
    return np.maximum(inside, np.maximum(-points[:, 1], 0.0))


def _gap(points, box):
    """``(n,)`` m distance from each point to the nearest surface (floor or box), outside the solids."""
    lo, hi = np.array(box[0]) - 0.5 * np.array(box[1]), np.array(box[0]) + 0.5 * np.array(box[1])
    out = np.maximum(np.maximum(lo - points, points - hi), 0.0)
    return np.minimum(np.abs(points[:, 1]), np.linalg.norm(out, axis=1))


def _run(box, ticks, *, x, z, heading=0.0, y=None, on_wall=None):
    """Drive a spider forward from ``(x, z)``; once its up is level on a face above 1.2 m, ``on_wall(sim, c)``.

    Returns the record of every tick (body position and frame, drawn feet,
    IK goals, planted flags) and the tick ``on_wall`` was called at (None: never).
    """
    sim = Simulation(_ground(box), seed=0)
    c = sim.spawn("spider", x=x, z=z, heading_deg=heading, y=y)
    sim.drive(c, forward=1.0)
    rec = {"pos": [], "R": [], "tips": [], "goals": [], "planted": []}
    switched = None
    for t in range(ticks):
        sim.step()
        p = sim.pose(c)
        if on_wall is not None and switched is None and abs(p.body_rotation[1, 1]) < 0.1 \
                and p.body_position[1] > 1.2:
            switched = t
            on_wall(sim, c)
        for k, v in (("pos", p.body_position), ("R", p.body_rotation), ("tips", p.tips), ("planted", p.planted),
                     ("goals", sim.world.limb[TipConstraint].position)):
            rec[k].append(np.array(v, copy=True))
    return {k: np.array(v) for k, v in rec.items()}, switched


def _check_clean(rec, box, *, drawn=0.01):
    for k in ("pos", "R", "tips", "goals"):
        assert np.all(np.isfinite(rec[k])), k
    held = rec["goals"][rec["planted"]]
    assert _depth_inside(held, box).max() < 1e-6  # planted feet on the faces, along their normals
    assert _gap(held, box).max() < 1e-6
    assert _depth_inside(rec["tips"].reshape(-1, 3), box).max() < drawn  # no drawn foot through the mesh
    both = rec["planted"][1:] & rec["planted"][:-1]
    moved = np.linalg.norm(np.diff(rec["goals"], axis=0), axis=2)
    assert moved[both].max(initial=0.0) < 1e-9  # planted feet do not skate


@pytest.mark.slow
def test_a_spider_walking_sideways_on_a_wall_goes_round_the_outside_corner_and_on_along_the_next_face():
    rec, switched = _run(TOWER, 640, x=0.5, z=0.0, on_wall=lambda sim, c: sim.drive(c, strafe=1.0))
    assert switched is not None  # up the near face, then driven to its right (toward x = -1.5)
    pos, up = rec["pos"][switched:], rec["R"][switched:, :, 1]
    # Round the corner its up turns from the near face's normal (-z) to the side face's (-x) ...
    side = np.flatnonzero((up[:, 0] < -0.97) & (pos[:, 0] < -1.5))
    assert side.size > 30
    assert np.all(up[: side[0], 0] > -0.97)
    # ... and it walks on along the side face, away from the corner, toward the tower's next corner (z = 6).
    assert pos[side[-1], 2] - pos[side[0], 2] > 0.6
    assert pos[-1, 2] > 5.0
    # It never falls off or stalls: the body stays up by the tower, moving every second.
    lo, hi = np.array(TOWER[0]) - 0.5 * np.array(TOWER[1]), np.array(TOWER[0]) + 0.5 * np.array(TOWER[1])
    off = np.linalg.norm(np.maximum(np.maximum(lo - pos, pos - hi), 0.0), axis=1)
    assert np.all(off < 1.0) and np.all(pos[:, 1] > 1.5)
    assert np.linalg.norm(pos[60:] - pos[:-60], axis=1).min() > 0.3
    _check_clean(rec, TOWER)


@pytest.mark.slow
def test_a_spider_walking_into_a_towers_corner_edge_on_climbs_it():
    # From the floor toward the corner at (x -1.5, z 3), heading between the two faces that meet there.
    rec, _ = _run(TOWER, 480, x=-3.6, z=0.9, heading=45.0)
    pos, up = rec["pos"], rec["R"][:, :, 1]
    on_face = np.flatnonzero(np.abs(up[:, 1]) < 0.25)
    assert on_face.size > 0
    assert pos[-1, 1] > 1.5
    # One swinging foot grazes the corner edge by about a centimetre on the way.
    _check_clean(rec, TOWER, drawn=0.02)


def _ledge_top(rec):
    return WIDE_LEDGE[0][1] + 0.5 * WIDE_LEDGE[1][1]


@pytest.mark.slow
def test_a_spider_walking_at_45_degrees_to_a_ledge_goes_down_its_face_and_on_over_the_floor():
    rec, _ = _run(WIDE_LEDGE, 500, x=-0.5, z=0.5, heading=45.0, y=WIDE_LEDGE[1][1] + 1.0)
    pos, up = rec["pos"], rec["R"][:, :, 1]
    # Down the face at z = 2, turned toward it (its up leans out over the floor), then upright on the floor.
    on_face = np.flatnonzero((up[:, 2] > 0.8) & (pos[:, 1] < 2.0))
    assert on_face.size > 10
    on_floor = np.flatnonzero((pos[:, 1] < 0.8) & (pos[:, 2] > 2.5) & (up[:, 1] > 0.99))
    assert on_floor.size > 0 and on_floor[0] > on_face[0]
    assert np.linalg.norm(pos[-1] - pos[on_floor[0]]) > 0.5  # and walks on over it
    _check_clean(rec, WIDE_LEDGE)


@pytest.mark.slow
def test_a_spider_walking_at_a_slant_to_a_ledge_takes_the_climb_path_and_goes_over_it():
    # At 70 degrees to the edge's normal its way ahead runs along the top: held off the edge as a non-climber
    # is, it would creep along it for good.
    rec, _ = _run(WIDE_LEDGE, 360, x=-3.0, z=1.0, heading=70.0, y=WIDE_LEDGE[1][1] + 1.0)
    pos, up = rec["pos"], rec["R"][:, :, 1]
    assert np.any(up[:60, 1] < 0.99)  # it leans toward the drop at once
    assert pos[-1, 2] > 2.0 and pos[-1, 1] < _ledge_top(rec) + 0.55 - 0.4 and up[-1, 2] > 0.5
    _check_clean(rec, WIDE_LEDGE)
