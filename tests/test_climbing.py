"""Climbing: climbers walk up walls, over their tops and along ceilings; non-climbers and walls not climbable stop them.

Real meshes built in code (a floor and boxes), real esper worlds through the
facade. The runs record every tick's body frame and feet; the checks read
penetration and float of the planted feet along the face normal (the boxes
are known exactly), skate of planted feet, and that nothing is NaN.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import MeshGround, Simulation, Terrain, reference_creature
from ecs_loco.components import TipConstraint, Transform
from ecs_loco.course import build_section
from ecs_loco.core.frames import body_rotation
from ecs_loco.core.mesh.shapes import box_mesh
from ecs_loco.core.surface import corner_lift, frame_angles, swing_point, turn_frame, yaw_frame
from ecs_loco.systems.climb_steps import ClimbSteps, frames_ahead
from tests.mesh_scenes import square_floor

pytest.importorskip("numba")

#: The floor ends at the foot of the cliffs at z = 3 (nothing under them: a level's cliff face).
FLOOR = np.array([[-20, 0, -20], [20, 0, -20], [20, 0, 3], [-20, 0, 3]], float)
#: A block 4 m tall whose climbable face stands at z = 3 (x from -3 to 3, z from 3 to 7).
TOWER = ((0.0, 2.0, 5.0), (6.0, 4.0, 4.0))
#: A wall block (z 3 to 5, 3 m tall) under an overhang slab reaching back over the floor to z = -3.
WALL = ((0.0, 1.5, 4.0), (6.0, 3.0, 2.0))
SLAB = ((0.0, 3.2, 1.0), (6.0, 0.4, 8.0))


#: Ticks the course's wall section is climbed in the check of legs kept apart (up the wall's face).
CLIMB_CHECK_TICKS = 390


def _ground(*boxes, climbable=True):
    g = MeshGround(FLOOR, [[0, 2, 1], [0, 3, 2]])
    for centre, size in boxes:
        g.add_mesh(*box_mesh(np.array(centre), np.array(size), 0.0), climbable=climbable)
    return g


def _depth_inside(points, boxes):
    """``(n,)`` m how deep each point lies inside the floor or any box (0 outside all)."""
    depth = np.maximum(-points[:, 1], 0.0)
    for centre, size in boxes:
        lo, hi = np.array(centre) - 0.5 * np.array(size), np.array(centre) + 0.5 * np.array(size)
        inside = np.min(np.minimum(points - lo, hi - points), axis=1)
        depth = np.maximum(depth, np.maximum(inside, 0.0))
    return depth


def _gap(points, boxes):
    """``(n,)`` m distance from each point to the nearest surface (floor or box), outside the solids."""
    gap = np.abs(points[:, 1])
    for centre, size in boxes:
        lo, hi = np.array(centre) - 0.5 * np.array(size), np.array(centre) + 0.5 * np.array(size)
        out = np.maximum(np.maximum(lo - points, points - hi), 0.0)
        gap = np.minimum(gap, np.linalg.norm(out, axis=1))
    return gap


def _record(sim, c, ticks):
    """Step ``sim`` ``ticks`` times, recording creature ``c``'s body, feet, targets and whether it climbs."""
    rec = {"pos": [], "R": [], "tips": [], "goals": [], "planted": [], "climbing": []}
    for _ in range(ticks):
        sim.step()
        p = sim.pose(c)
        rec["pos"].append(p.body_position.copy())
        rec["R"].append(p.body_rotation.copy())
        rec["tips"].append(p.tips.copy())
        rec["planted"].append(p.planted.copy())
        rec["goals"].append(sim.world.limb[TipConstraint].position.copy())
        st = sim.world.climb
        rec["climbing"].append(bool(st is not None and st.climbing.any()))
    return {k: np.array(v) for k, v in rec.items()}


def _walk(kind, boxes, ticks, *, z=0.0, climbable=True, **params):
    sim = Simulation(_ground(*boxes, climbable=climbable), seed=0)
    c = sim.spawn(kind, x=0.0, z=z, y=1.0)  # on the floor, under any overhang
    if params:
        sim.set_params(c, **params)
    sim.drive(c, forward=1.0)
    return _record(sim, c, ticks)


def _skate(rec):
    """Largest move (m) of a foot's hold (its IK goal) while planted on two ticks running."""
    both = rec["planted"][1:] & rec["planted"][:-1]
    moved = np.linalg.norm(np.diff(rec["goals"], axis=0), axis=2)
    return float(moved[both].max(initial=0.0))


def _check_clean(rec, boxes):
    for k in ("pos", "R", "tips", "goals"):
        assert np.all(np.isfinite(rec[k])), k
    held = rec["goals"][rec["planted"]]
    assert _depth_inside(held, boxes).max() < 1e-6  # planted feet on the surface, along its normal
    assert _gap(held, boxes).max() < 1e-6
    assert _depth_inside(rec["tips"].reshape(-1, 3), boxes).max() < 0.01  # no drawn foot through the mesh
    assert _skate(rec) < 1e-9


@pytest.mark.slow
def test_a_spider_walks_up_a_wall_onto_its_top_and_keeps_walking():
    rec = _walk("spider", (TOWER,), 720)
    up = rec["R"][:, :, 1]
    # On the near face (the body in front of it, z < 3) it walked with its up level, its back to the room.
    vertical = np.flatnonzero((np.abs(up[:, 1]) < 0.1) & (rec["pos"][:, 2] < 3.0))
    assert vertical.size > 30
    assert np.all(np.abs(up[vertical, 2] + 1.0) < 0.1)
    on_top = np.flatnonzero((rec["pos"][:, 1] > 4.3) & (rec["pos"][:, 2] > 3.5) & (up[:, 1] > 0.95))
    assert on_top.size > 0 and on_top[0] > vertical[0]
    # Once on top it keeps walking forward over it, and over its far edge down the far face (z = 7).
    assert rec["pos"][-1, 2] - rec["pos"][on_top[0], 2] > 0.8
    far = np.flatnonzero((np.abs(up[:, 1]) < 0.1) & (rec["pos"][:, 2] > 7.0))
    assert far.size > 0 and np.all(up[far, 2] > 0.9)
    _check_clean(rec, (TOWER,))


@pytest.mark.slow
def test_a_spider_walks_along_the_underside_of_an_overhang():
    rec = _walk("spider", (WALL, SLAB), 1020, z=0.5)
    up, pos = rec["R"][:, :, 1], rec["pos"]
    under = np.flatnonzero((up[:, 1] < -0.97) & (pos[:, 1] > 2.2))
    assert under.size > 120
    first = under[0]
    # Under the slab (which ends at z = -3) it never falls off and walks on, away from the wall.
    out = np.flatnonzero(pos[first:, 2] <= -2.5)
    span = np.arange(first, first + out[0] if out.size else len(pos))
    assert np.all(up[span, 1] < -0.9) and np.all(pos[span, 1] > 2.2)
    assert pos[first, 2] - pos[span, 2].min() > 1.0
    # Hanging, most feet hold on: at most a quarter of the legs in the air.
    assert rec["planted"][under].sum(axis=1).min() >= 6
    # At the slab's end it wraps round the edge onto the slab's top and walks on up there.
    top = np.flatnonzero((up[:, 1] > 0.95) & (pos[:, 1] > 3.6))
    assert top.size > 0 and top[0] > span[-1]
    _check_clean(rec, (WALL, SLAB))


#: A block 1.6 m tall and 2.5 m deep across the centipede's path (z from 2 to 4.5), floor on both sides.
BLOCK = ((0.0, 0.8, 3.25), (8.0, 1.6, 2.5))


@pytest.mark.slow
def test_a_centipede_climbs_over_a_wall_its_sections_following_along_the_surface():
    g = square_floor(20.0, climbable=False)
    g.add_mesh(*box_mesh(np.array(BLOCK[0]), np.array(BLOCK[1]), 0.0), climbable=True)
    sim = Simulation(g, seed=0)
    c = sim.spawn("centipede", x=0.0, z=0.0)
    sim.drive(c, forward=1.0)
    spec = reference_creature("centipede")
    rec = {"pos": [], "R": [], "tips": [], "goals": [], "planted": [], "sections": [], "ups": []}
    for _ in range(900):
        sim.step()
        p = sim.pose(c)
        for k, v in (("pos", p.body_position), ("R", p.body_rotation), ("tips", p.tips), ("planted", p.planted),
                     ("goals", sim.world.limb[TipConstraint].position), ("sections", p.sections),
                     ("ups", p.section_rotations[:, :, 1])):
            rec[k].append(np.array(v, copy=True))
    rec = {k: np.array(v) for k, v in rec.items()}
    top = BLOCK[0][1] + 0.5 * BLOCK[1][1]
    far = BLOCK[0][2] + 0.5 * BLOCK[1][2]
    # Every section goes up the near face (its up level, its back to the room), over the top and down.
    for s in range(spec.sections):
        ys, up = rec["sections"][:, s, 1], rec["ups"][:, s]
        assert ys.max() > top + 0.2, s
        assert np.any(np.abs(up[:, 1]) < 0.2), s
    # The head comes down beyond the far face and walks on upright.
    beyond = np.flatnonzero((rec["pos"][:, 2] > far + 1.0) & (rec["R"][:, 1, 1] > 0.99))
    assert beyond.size > 0 and rec["pos"][-1, 2] > far + 2.0
    # The chain holds together: no section lags its leader by more than a step past its spacing.
    gaps = np.linalg.norm(np.diff(rec["sections"], axis=1), axis=2)
    assert gaps.max() < spec.section_spacing + spec.params["step_size"] + 0.05
    # Its steps are foreseen against the legs of the sections beside it, each on its own section: no two legs touch.
    assert sim.metrics(c)["limb_contact_ticks"] == 0
    _check_clean(rec, (BLOCK,))


@pytest.mark.slow
def test_feet_planted_on_the_wall_of_a_moving_mesh_move_with_it():
    g = MeshGround(FLOOR, [[0, 2, 1], [0, 3, 2]])
    tower = g.add_mesh(*box_mesh(np.array(TOWER[0]), np.array(TOWER[1]), 0.0), climbable=True, moving=True)
    sim = Simulation(g, seed=0)
    c = sim.spawn("spider", x=0.0, z=0.0)
    sim.drive(c, forward=1.0)
    for _ in range(300):  # up onto the face
        sim.step()
    assert abs(sim.pose(c).body_rotation[1, 1]) < 0.3
    tc = sim.world.limb[TipConstraint]
    M = np.eye(4)
    checked = 0
    for t in range(1, 61):  # the tower slides sideways and back toward the room, 0.3 m/s each way
        before, planted = tc.position.copy(), tc.planted.copy()
        local = before - M[:3, 3]
        M = np.eye(4)
        M[0, 3], M[2, 3] = 0.3 * t / 60.0, -0.3 * t / 60.0
        g.set_transform(tower, M)
        sim.step()
        on_wall = planted & tc.planted & (np.abs(before[:, 2] - (3.0 - 0.3 * (t - 1) / 60.0)) < 1e-6)
        on_wall &= before[:, 1] > 0.1
        # A foot that held on the wall for the tick is where its point on the wall is now.
        assert np.abs(tc.position[on_wall] - (local[on_wall] + M[:3, 3])).max(initial=0.0) < 1e-9
        checked += int(on_wall.sum())
    assert checked > 60
    assert sim.metrics(c)["foot_skate_max_m"] < 1e-9


def _spider_driven_at_the_course_wall():
    """``(sim, spider, section)``: the reference spider at the start of the course's wall section, driven
    forward at 60 Hz."""
    spider = reference_creature("spider")
    sec = build_section("wall", spider, 0)
    sim = Simulation(sec.ground, dt=1.0 / 60.0, seed=0)
    x, z, heading = sec.start
    c = sim.spawn(spider, x=x, z=z, heading_deg=heading)
    sim.drive(c, forward=1.0)
    return sim, c, sec


@pytest.mark.slow
def test_a_climbing_spiders_legs_keep_apart_and_out_of_the_wall_it_climbs():
    sim, c, sec = _spider_driven_at_the_course_wall()
    sim.step(CLIMB_CHECK_TICKS)  # from the floor onto the wall and up it, past the concave corner
    assert sim.world.climb.climbing.any() and sim.pose(c).body_position[1] > 2.0
    m = sim.metrics(c)
    # Its steps are foreseen against its other legs: they touch in a few ticks at most (dozens unforeseen).
    assert m["limb_contact_ticks"] <= 6, m
    # No joint goes into the wall (a bone-long knee-to-ankle 8 cm deep, unchecked).
    assert m["penetration_max_m"] < 1e-6, m


#: Ticks the course's wall section is walked in the check over its top and down its far face.
OVER_CHECK_TICKS = 700


@pytest.mark.slow
def test_a_spider_going_down_the_far_face_of_the_wall_keeps_the_legs_left_on_its_top_out_of_it():
    sim, c, sec = _spider_driven_at_the_course_wall()
    sim.step(OVER_CHECK_TICKS)
    p = sim.pose(c)
    assert p.body_position[1] < sec.plan.wall_top - 0.5 and p.body_rotation[1, 1] < 0.5  # down the far face
    m = sim.metrics(c)
    # Its back legs stay planted on the top while their neighbours swing; the body turning down the face
    # does not press their ankles into the edge (3 cm deep when the fit let a bone in while they had to wait).
    assert m["penetration_max_m"] < 1e-6, m
    assert m["limb_contact_ticks"] <= 4, m


#: A climbable block 2.5 m tall (z from -2 to 2) standing on an open floor that is not climbable.
LEDGE = ((0.0, 1.25, 0.0), (6.0, 2.5, 4.0))


def _walk_off_ledge(kind, ticks, *, climbable=True):
    g = square_floor(20.0, climbable=False)
    g.add_mesh(*box_mesh(np.array(LEDGE[0]), np.array(LEDGE[1]), 0.0), climbable=climbable)
    sim = Simulation(g, seed=0)
    c = sim.spawn(kind, x=0.0, z=0.0, y=LEDGE[1][1] + 1.0)  # on the block's top
    sim.drive(c, forward=1.0)
    return _record(sim, c, ticks)


@pytest.mark.slow
def test_a_spider_walks_off_a_ledge_down_its_face_and_on_over_the_floor():
    rec = _walk_off_ledge("spider", 450)
    up, pos = rec["R"][:, :, 1], rec["pos"]
    assert rec["climbing"].any()
    # Down the face (at z = 2) with its back to the room, then upright on the floor beyond it.
    on_face = np.flatnonzero((np.abs(up[:, 1]) < 0.2) & (pos[:, 1] < 2.0))
    assert on_face.size > 10 and np.all(up[on_face, 2] > 0.95)
    on_floor = np.flatnonzero((pos[:, 1] < 0.8) & (pos[:, 2] > 2.5) & (up[:, 1] > 0.99))
    assert on_floor.size > 0 and on_floor[0] > on_face[-1]
    assert pos[-1, 2] - pos[on_floor[0], 2] > 0.5  # and walks on over it
    _check_clean(rec, (LEDGE,))


def test_a_spider_stops_at_the_edge_of_a_block_not_climbable():
    rec = _walk_off_ledge("spider", 180, climbable=False)
    assert not rec["climbing"].any()
    assert rec["pos"][:, 2].max() < 2.0 and rec["pos"][:, 1].min() > LEDGE[1][1]
    assert np.all(rec["R"][:, 1, 1] > 0.99)


def test_a_crab_stops_at_the_wall_as_it_does_today():
    rec = _walk("alien_crab", (TOWER,), 180, z=0.5)
    assert not rec["climbing"].any()
    assert rec["pos"][:, 2].max() < 3.0 - 0.3
    assert np.all(rec["R"][:, 1, 1] > 0.99)


def test_a_climber_stops_at_a_wall_marked_not_climbable():
    rec = _walk("spider", (TOWER,), 180, z=0.5, climbable=False)
    assert not rec["climbing"].any()
    assert rec["pos"][:, 2].max() < 3.0 - 0.3
    assert np.all(rec["R"][:, 1, 1] > 0.99)


def test_a_climber_walks_as_a_non_climber_on_a_heightfield_copy():
    terrain = Terrain.flat(30.0)
    terrain.add_box((0.0, 1.0, 3.0), (3.0, 2.0, 2.0), untraversable=False)
    poses = []
    for climb in (True, False):
        sim = Simulation(MeshGround.from_terrain(terrain), seed=0)
        c = sim.spawn("spider", x=0.0, z=0.0)
        sim.set_params(c, climb=climb)
        sim.drive(c, forward=1.0)
        sim.step(90)
        p = sim.pose(c)
        poses.append(np.concatenate([p.body_position, p.body_rotation.ravel(), p.tips.ravel()]))
    assert np.array_equal(poses[0], poses[1])


def test_climb_is_a_parameter_the_spider_and_centipede_set():
    assert reference_creature("spider").params["climb"] is True
    assert reference_creature("centipede").params["climb"] is True
    assert "climb" not in reference_creature("alien_crab").params
    sim = Simulation(Terrain.flat(10.0), seed=0)
    crab = sim.spawn("alien_crab", x=0.0, z=0.0)
    assert not sim.params(crab)["climb"]
    sim.set_params(crab, climb=True)
    assert bool(sim.params(crab)["climb"])


def test_a_surface_frame_turned_onto_a_wall_carries_forward_up_the_wall():
    R = body_rotation(np.array([0.3]), np.array([0.0]), np.array([0.0]))
    wall = np.array([[0.0, 0.0, -1.0]])
    full = turn_frame(R, wall, np.array([1.0]))
    assert np.allclose(full[0] @ full[0].T, np.eye(3), atol=1e-12)
    assert np.allclose(full[0][:, 1], wall[0])
    assert full[0][1, 2] > 0.9  # forward now points up the wall
    half = turn_frame(R, wall, np.array([0.5]))
    assert np.isclose(half[0][:, 1] @ np.array([0.0, 1.0, 0.0]), np.cos(np.pi / 4))
    turned = yaw_frame(full, np.array([0.4]))
    assert np.allclose(turned[0][:, 1], wall[0])
    yaw, pitch, roll = frame_angles(R)
    assert np.allclose(body_rotation(yaw, pitch, roll), R)


def test_a_swing_across_an_edge_rises_along_the_blended_normal_and_clears_a_convex_edge():
    lift, dest = np.array([0.0, 3.7, 3.0]), np.array([0.0, 4.0, 3.3])  # wall below a top edge at (y 4, z 3)
    n0, n1 = np.array([0.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0])
    extra = corner_lift(lift, dest, n0, n1)
    assert extra > 0.2
    assert corner_lift(np.zeros(3), np.array([0.0, 0.0, 1.0]), n1, n1) == 0.0
    t = np.linspace(0.0, 1.0, 41)
    path = swing_point(lift, dest, n0, n1, np.full(t.shape, 0.1 + extra), t)
    assert np.allclose(path[0], lift) and np.allclose(path[-1], dest)
    inside = (path[1:-1, 1] < 4.0) & (path[1:-1, 2] > 3.0)
    assert not inside.any()


def test_a_step_is_foreseen_with_the_body_pitching_onto_the_wall_as_its_fit_turns_it():
    # A body on the floor walking north toward a wall whose face looks south (-Z), its fit easing its up onto it.
    R = np.broadcast_to(body_rotation(np.array([0.0]), np.array([0.0]), np.array([0.0]))[0], (3, 3, 3))
    p, vel, wall = np.array([0.0, 0.5, 0.0]), np.array([0.0, 0.0, 0.8]), np.array([0.0, 0.0, -2.0])
    t = np.array([0.0, 0.125, 0.25])
    origin, frame = frames_ahead(R, p, vel, np.zeros(3), wall, 6.0, t)
    assert np.allclose(origin[0], p) and np.allclose(frame[0], R[0])
    # Its up turns toward the wall by the fit's easing share, and its path bends up with it.
    angle = np.degrees(np.arccos(np.clip(frame[:, 1, 1], -1.0, 1.0)))
    assert np.allclose(angle, 90.0 * (1.0 - np.exp(-6.0 * t)), atol=1e-9)
    assert np.allclose(np.einsum("sij,sik->sjk", frame, frame), np.eye(3), atol=1e-12)
    assert origin[2, 1] > p[1] + 0.05 and origin[2, 2] < p[2] + 0.8 * 0.25
    assert np.isclose(np.linalg.norm(origin[2] - p), 0.8 * 0.25)
    # With no turn to make (its up already the surface's) it only moves on and yaws, as on the floor.
    level, yawed = frames_ahead(R, p, vel, np.full(3, 0.4), np.array([0.0, 3.0, 0.0]), 6.0, t)
    assert np.allclose(level, p + vel * t[:, None]) and np.allclose(yawed, yaw_frame(R, 0.4 * t), atol=1e-12)
    # With no pitch foreseen (``ClimbTuning.foresee_pitch`` off) it moves on and yaws exactly as before.
    straight, still = frames_ahead(R, p, vel, np.full(3, 0.4), wall, 0.0, t)
    assert np.array_equal(straight, p + vel * t[:, None]) and np.array_equal(still, yaw_frame(R, 0.4 * t))


def test_a_climbing_body_is_refused_a_pose_pressing_two_planted_legs_deeper_into_each_other():
    sim = Simulation(_ground(TOWER), seed=0)
    c = sim.spawn("spider", x=0.0, z=0.0)
    sim.step()
    w = sim.world
    steps = ClimbSteps()
    limbs = np.arange(w.L)
    T = w.body[Transform]
    origin, rotation = T.position[w.limb_body], T.rotation[w.limb_body]
    feet = w.limb[TipConstraint].position.copy()
    stands = steps.legs_in_surface(w, limbs, origin, rotation, feet)
    assert np.all(stands[1] < 0.0)  # standing, no two legs touch
    assert not steps.legs_deeper(w, limbs, origin, rotation, feet, stands).any()
    # The front left foot (limbs in the spider's order: L1, R1, L2, R2, ...) put down where the second left one
    # stands: those two legs press into each other.
    crossed = feet.copy()
    crossed[0] = feet[2]
    deeper = steps.legs_deeper(w, limbs, origin, rotation, crossed, stands)
    assert deeper[0] and deeper[2] and not deeper[[1, 3, 4, 5, 6, 7]].any()
    # Already pressed so, the same pose goes no deeper and is not refused.
    pressed = steps.legs_in_surface(w, limbs, origin, rotation, crossed)
    assert not steps.legs_deeper(w, limbs, origin, rotation, crossed, pressed).any()


def test_a_step_is_foreseen_with_the_body_easing_to_its_ride_height_along_its_foreseen_up():
    # A body on the floor turning onto a wall whose face looks south (-Z), 0.2 m above its ride height.
    R = np.broadcast_to(body_rotation(np.array([0.0]), np.array([0.0]), np.array([0.0]))[0], (3, 3, 3))
    p, vel, wall = np.array([0.0, 0.5, 0.0]), np.array([0.0, 0.0, 0.8]), np.array([0.0, 0.0, -2.0])
    t = np.array([0.0, 0.125, 0.25])
    held, frame = frames_ahead(R, p, vel, np.zeros(3), wall, 6.0, t)
    sunk, sunk_frame = frames_ahead(R, p, vel, np.zeros(3), wall, 6.0, t, 0.2, 8.0)
    # The frames are the same; the origin comes down along each moment's up by the fit's easing share.
    assert np.array_equal(sunk_frame, frame)
    eased = 0.2 * (1.0 - np.exp(-8.0 * t))
    assert np.allclose(sunk, held - frame[:, :, 1] * eased[:, None], atol=1e-12)
    assert np.allclose(np.linalg.norm(sunk - held, axis=1), eased, atol=1e-12) and eased[-1] > 0.1
    # Along the turned up, not the world's: at the last moment the body comes toward the wall as well as down.
    assert sunk[2, 2] > held[2, 2] + 0.05
    # No easing foreseen (``ClimbTuning.foresee_height`` off, or a fit the legs hold back): as before.
    same, _ = frames_ahead(R, p, vel, np.zeros(3), wall, 6.0, t, 0.2, 0.0)
    assert np.array_equal(same, held)
