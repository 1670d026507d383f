"""The obstacle course: every reference creature finishes every section, and walks it realistically."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ecs_loco import REFERENCE_CREATURES, Simulation, Terrain
from ecs_loco.__main__ import main
from ecs_loco.course import SECTIONS, Size, build_section, run_course, run_section
from ecs_loco.creatures import reference_creature
from ecs_loco.metrics import METRIC_KEYS

#: Deepest joint below the ground and highest planted foot above it, as a fraction of the
#: creature's leg reach (3 % is 4-8 cm for the reference creatures).
DEPTH_BOUND = 0.03
#: Median tilt error (degrees) the body may keep against the ground under its feet, by section: it rides
#: the plane of its feet. The course's uneven sections share one bound (the 3-degree target is the hills
#: scenario's, in tests/test_scenarios.py).
TILT_BOUND_DEG = {"hills": 6.0, "steps": 6.0, "slope30": 6.0}


@pytest.mark.slow
@pytest.mark.parametrize("creature", list(REFERENCE_CREATURES))
def test_every_reference_creature_finishes_every_section_without_sliding_sinking_or_floating(creature):
    rows = run_course([creature])
    assert [r["section"] for r in rows] == list(SECTIONS)
    bound = DEPTH_BOUND * Size.of(reference_creature(creature)).reach
    for r in rows:
        where = f"{creature} in {r['section']}: {r}"
        assert r["finished"], where
        assert r["foot_skate_max_m"] == 0.0, where
        assert r["penetration_max_m"] <= bound, where
        assert r["float_max_m"] <= bound, where
        assert r["neighbour_violations"] == 0, where
        assert r["tilt_error_median_deg"] <= TILT_BOUND_DEG.get(r["section"], 90.0), where
        assert r["progress_m"] > 0.8 * build_section(r["section"], reference_creature(creature)).path_m, where


def test_the_sections_scale_with_the_creature():
    small, big = reference_creature("centipede"), reference_creature("mech_spider")
    for name in ("steps", "gap", "corridor"):
        a, b = build_section(name, small), build_section(name, big)
        assert b.path_m > a.path_m
        assert b.extra != a.extra
    s = Size.of(small)
    steps = build_section("steps", small)
    tops = sorted({round(float(o["center"][1] * 2), 9) for o in steps.terrain.obstacles})
    rises = np.diff([0.0, *tops]) / s.reach
    assert np.allclose(rises, [0.1, 0.2, 0.3])  # step-ups of 0.1, 0.2, 0.3 leg lengths (and back down)


@pytest.mark.slow
def test_the_cliff_creature_stops_at_the_edge_and_walks_along_it():
    r = run_section("spider", "cliff")
    size = Size.of(reference_creature("spider"))
    assert r["finished"]
    assert 0.0 < r["closest_to_edge_m"] < size.awareness + size.reach


@pytest.mark.slow
def test_a_course_with_an_unreachable_waypoint_is_not_finished():
    sim = Simulation(Terrain.flat(30.0))
    body = sim.spawn("spider")
    # A waypoint inside a closed box: never reached; the autopilot gives it up.
    sim.terrain.add_box((0.0, 1.0, 6.0), (3.0, 2.0, 3.0))
    sim.autopilot(body, [(0.0, 6.0)], give_up_seconds=1.0)
    sim.run(12.0)
    state = sim.autopilot_state(body)
    assert state["done"] and state["skipped"] == 1
    assert sim.pose(body).body_position[2] < 4.5


@pytest.mark.slow
def test_the_course_command_prints_a_table_and_writes_json(tmp_path, capsys):
    out = tmp_path / "course.json"
    code = main(["course", "--creature", "spider", "--section", "flat", "--section", "gap", "--json", str(out)])
    assert code == 0
    printed = capsys.readouterr()
    assert "spider" in printed.out and "gap" in printed.out and "2/2 sections finished" in printed.out
    assert "[  1/2]" in printed.err  # the progress display goes to stderr
    rows = json.loads(out.read_text())["results"]
    assert [(r["creature"], r["section"], r["finished"]) for r in rows] == [("spider", "flat", True),
                                                                            ("spider", "gap", True)]
    for key in ("seconds", *METRIC_KEYS):
        assert key in rows[0]


def test_unknown_sections_and_creatures_are_refused_by_name():
    with pytest.raises(ValueError, match="'moon'"):
        build_section("moon", reference_creature("spider"))
    with pytest.raises(ValueError, match="'dragon'"):
        run_course(["dragon"])


@pytest.mark.slow
def test_the_autopilot_walks_a_crowd_along_their_paths_in_one_batched_system():
    sim = Simulation(Terrain.flat(60.0))
    ids = [sim.spawn("spider", x=-12.0 + 6.0 * k, z=-10.0) for k in range(5)]
    goals = [(-12.0 + 6.0 * k + (-1) ** k * 4.0, 6.0) for k in range(5)]
    for body, goal in zip(ids, goals):
        sim.autopilot(body, [(goal[0], -2.0), goal], radius=0.5)
    sim.run(20.0)
    for body, goal in zip(ids, goals):
        state = sim.autopilot_state(body)
        assert state == {"index": 2, "count": 2, "done": True, "skipped": 0}
        x, _, z = sim.pose(body).body_position
        assert np.hypot(x - goal[0], z - goal[1]) < 0.8
        assert sim.metrics(body)["foot_skate_max_m"] == 0.0
    # Done: the intent is let go (zero), and the creature stays where it arrived.
    here = sim.pose(ids[0]).body_position.copy()
    sim.run(1.0)
    assert np.linalg.norm(sim.pose(ids[0]).body_position - here) < 0.05


@pytest.mark.slow
def test_the_autopilot_runs_in_a_games_own_esper_world_and_loops():
    import esper

    from ecs_loco.components import Autopilot, MovementIntent, Transform
    from ecs_loco.setup import spawn_creature
    from ecs_loco.systems import install
    from ecs_loco.systems.autopilot import AutopilotSystem
    from ecs_loco.systems.order import AUTOPILOT_PRIORITY, PRIORITY
    from ecs_loco.systems.resources import LocomotionWorld

    assert AUTOPILOT_PRIORITY > max(PRIORITY.values())  # before ArcLimit: this tick's input
    previous = esper.current_world
    esper.switch_world("autopilot-game")
    try:
        world = LocomotionWorld(Terrain.flat(40.0))
        install(world)
        esper.add_processor(AutopilotSystem(world), priority=AUTOPILOT_PRIORITY)
        made = spawn_creature(reference_creature("alien_crab"), world.terrain, 0.0, 0.0)
        square = [(0.0, 4.0), (4.0, 4.0), (4.0, 0.0), (0.0, 0.0)]
        pilot = Autopilot(square, radius=0.6, loop=True)
        esper.add_component(made.head, pilot)
        laps = 0
        last = 0
        corner = np.zeros(2)
        for _ in range(60 * 30):
            esper.process()
            if pilot.index < last:
                laps += 1
            last = pilot.index
            corner = np.maximum(corner, world.body[Transform].position[0, [0, 2]])
        assert laps >= 1 and not pilot.done
        assert np.all(corner > 3.4)  # it went round the far corner (4, 4)
        intent = esper.component_for_entity(made.head, MovementIntent)
        assert np.hypot(intent.forward, intent.strafe) == pytest.approx(1.0)  # still under way
        pilot.waypoints = [(10.0, 10.0)]  # a new path starts from its first point
        assert pilot.index == 0 and not pilot.done
    finally:
        esper.switch_world(previous)
        esper.delete_world("autopilot-game")


def test_a_step_over_a_riser_is_raised_to_clear_it_and_a_level_step_is_not():
    from ecs_loco.core.arc import arc_point
    from ecs_loco.systems.stepping.swing import clearing_height

    terrain = Terrain.flat(20.0)
    terrain.add_box((0.0, 0.25, 1.0), (4.0, 0.5, 2.0), untraversable=False)  # a riser at z = 0, 0.5 m high
    sim = Simulation(terrain)
    sim.spawn("spider", x=0.0, z=-3.0)
    sim.step(1)
    w = sim.world
    idx = np.array([0, 1])
    lift = np.array([[0.0, 0.0, -0.05], [0.0, 0.0, -3.0]])  # at the riser's foot; far from it
    dest = np.array([[0.0, 0.5, 0.6], [0.0, 0.0, -2.4]])
    h = clearing_height(w, lift, dest, np.array([0.3, 0.3]), idx)
    assert h[1] == 0.3  # nothing in the way: the body's step height
    assert h[0] > 0.3
    s = np.linspace(0.0, 1.0, 201)
    path = arc_point(np.repeat(lift[:1], len(s), 0), np.repeat(dest[:1], len(s), 0), s, np.full(len(s), h[0]))
    g, _ = terrain.ground_at(path[:, 0], path[:, 2])
    assert np.all(path[:, 1] >= g - 1e-9)


def test_an_over_stretched_leg_steps_before_one_that_only_trails_its_target():
    from ecs_loco.systems.stepping.trigger import claim as step_claim
    from ecs_loco.systems.tuning import StepTuning

    trigger = StepTuning().reach_trigger
    claim = step_claim(np.array([1.3, 0.2, 0.5]), np.array([0.5, trigger + 0.05, 0.6]), trigger)
    assert claim[1] > claim[0] > claim[2]


# ----------------------------------------------------------------------------------- the course on meshes

def _same_finish_on_the_triangle_copy(creature: str, section: str) -> None:
    field = run_section(creature, section)
    copy = run_section(creature, section, ground="mesh")
    assert field["ground"] == "terrain" and copy["ground"] == "mesh"
    where = f"{creature} in {section}: {field} / {copy}"
    assert field["finished"] and copy["finished"] == field["finished"], where
    assert copy["foot_skate_max_m"] == 0.0 and copy["neighbour_violations"] == 0, where


@pytest.mark.parametrize("creature, section", [("centipede", "steps"), ("centipede", "slope30")])
def test_a_heightfield_section_ends_on_its_triangle_copy_as_on_the_heightfield(creature, section):
    _same_finish_on_the_triangle_copy(creature, section)


@pytest.mark.slow
@pytest.mark.parametrize("section", SECTIONS)
@pytest.mark.parametrize("creature", list(REFERENCE_CREATURES))
def test_every_heightfield_section_ends_on_its_triangle_copy_as_on_the_heightfield(creature, section):
    _same_finish_on_the_triangle_copy(creature, section)


def test_the_triangle_copy_of_a_section_is_the_same_level_in_triangles():
    spec = reference_creature("spider")
    field, copy = build_section("steps", spec), build_section("steps", spec, ground="mesh")
    assert copy.ground is not field.ground and field.ground is field.terrain
    assert len(copy.ground.mesh_ids) == 1 + len(field.terrain.obstacles)
    rng = np.random.default_rng(0)
    x, z = rng.uniform(-3.0, 3.0, 200), rng.uniform(-8.0, 8.0, 200)
    assert np.allclose(copy.ground.ground_at(x, z)[0], field.terrain.ground_at(x, z)[0], atol=1e-9)
    with pytest.raises(ValueError, match="'lava'"):
        build_section("flat", spec, ground="lava")


def test_the_mesh_pieces_are_closed_and_face_outwards():
    from ecs_loco.course_meshes import prism_mesh

    top = np.array([[-3.0, 0.0], [-1.0, 1.0], [1.0, 1.0], [3.0, 0.0]])
    v, f = prism_mesh(top, top - [0.0, 0.3], -1.0, 1.0)
    edges = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)  # every edge shared by two faces: closed
    tri = v[f]
    volume = np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6.0
    assert volume == pytest.approx(2.0 * 0.3 * 6.0)  # outward faces give the slab's volume, positive
    with pytest.raises(ValueError, match="ascend"):
        prism_mesh(top[::-1], top[::-1] - [0.0, 0.3], -1.0, 1.0)


def test_the_mesh_sections_scale_with_the_creature_and_keep_roofs_above_a_legs_reach():
    from ecs_loco.course_meshes import MESH_SECTIONS

    for name in MESH_SECTIONS:
        small, big = build_section(name, reference_creature("centipede")), build_section(name, reference_creature("mech_spider"))
        assert small.terrain is None and small.plan is not None and big.path_m > small.path_m
    for creature in ("spider", "mech_spider"):
        spec = reference_creature(creature)
        s = Size.of(spec)
        for name in ("bridge", "tunnel"):
            g = build_section(name, spec).ground
            top = g.ground_at(0.0, 0.0)[0]
            assert top > spec.ride_height + s.reach  # the feet, casting from a reach over the body, never take it
            assert g.ground_at(0.0, 0.0, below=spec.ride_height)[0] == pytest.approx(0.0)  # the floor under it


@pytest.mark.parametrize("section", ["tunnel", "platform"])
def test_the_spider_walks_through_the_tunnel_and_across_the_moving_platform(section):
    r = run_section("spider", section)
    assert r["ground"] == "mesh" and r["finished"] and r["as_expected"], r
    assert r["foot_skate_max_m"] == 0.0 and r["neighbour_violations"] == 0, r
    assert r["penetration_max_m"] <= DEPTH_BOUND * r["reach_m"] and r["float_max_m"] <= DEPTH_BOUND * r["reach_m"], r


@pytest.mark.slow
@pytest.mark.parametrize("section", ["ceiling", "platform"])
def test_the_centipede_climbs_to_the_ceiling_and_rides_the_moving_platform(section):
    r = run_section("centipede", section)
    assert r["finished"] and r["as_expected"], r
    assert r["foot_skate_max_m"] == 0.0 and r["neighbour_violations"] == 0 and r["reach_error_max_m"] == 0.0, r
    assert r["penetration_max_m"] <= DEPTH_BOUND * r["reach_m"] and r["float_max_m"] <= DEPTH_BOUND * r["reach_m"], r


def test_the_moving_platform_glides_while_the_creature_is_on_it():
    sec = build_section("platform", reference_creature("spider"))
    plan = sec.plan
    xs = [plan.platform_matrix(t)[0, 3] for t in np.linspace(0.0, 6.0, 61)]
    assert max(xs) == pytest.approx(plan.amplitude) and min(xs) == pytest.approx(-plan.amplitude)
    assert plan.moving in sec.ground.mesh_ids


@pytest.mark.slow
def test_the_spider_walks_over_the_bridge_and_back_under_it():
    r = run_section("spider", "bridge")
    assert r["finished"] and r["foot_skate_max_m"] == 0.0 and r["neighbour_violations"] == 0, r


def test_a_climbing_section_records_what_happened():
    from ecs_loco.course import climb_outcome

    step = 0.5
    assert climb_outcome("wall", False, False, 0.1, step) == "stopped at the wall"
    assert climb_outcome("wall", True, True, 0.1, step) == "through the wall"  # reached, but never rose: a fault
    assert climb_outcome("wall", False, True, 1.4, step) == "on the wall"
    assert climb_outcome("wall", True, True, 2.6, step) == "over the wall"
    assert climb_outcome("ceiling", True, False, 3.0, step) == "along the ceiling"


@pytest.mark.slow
def test_a_creature_that_does_not_climb_stops_at_the_wall():
    r = run_section("mech_spider", "wall")
    assert r["expected"] == "stopped at the wall"
    assert r["outcome"] == "stopped at the wall", r
