"""Whole creatures in the standard scenarios, judged by the realism metrics (ecs_loco.metrics)."""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco import REFERENCE_CREATURES
from ecs_loco.scenarios import SCENARIOS, run_scenario

pytestmark = pytest.mark.slow

CREATURES = list(REFERENCE_CREATURES)
#: Planted feet move by nothing at all: the drawn tip is the anchor, bit for bit.
SKATE_LIMIT_M = 0.0
#: Joints may dip this far below the ground, relative to ride height (bilinear cells, arcs over bumps).
PENETRATION_FRACTION = 0.02
#: Where the way ahead is open the body covers at least this share of the commanded distance (along its path
#: smoothed over a stride, so the sway of its steps does not count).
MIN_PROGRESS_RATIO = {"flat": 0.85, "hills": 0.8, "slope": 0.8, "sprint": 0.6, "strafe": 0.75, "turn": 0.6}
#: The quadrupeds' crawl (one leg in the air at a time, the body swayed over the other three) falls behind the
#: pace asked. Along the smoothed path the mech spider covers 82-93 % of it on flat ground, hills and the slope
#: and the crab 66-73 %; the 90-96 % a tick-by-tick sum read was the sway. Their own floors there:
CRAWL_MIN_PROGRESS_RATIO = {"mech_spider": {"flat": 0.8, "hills": 0.8}, "alien_crab": {"flat": 0.62, "hills": 0.65, "slope": 0.7}}


@pytest.fixture(scope="module")
def results():
    cache = {}

    def get(creature, scenario):
        key = (creature, scenario)
        if key not in cache:
            sim, body = run_scenario(creature, scenario)
            cache[key] = (sim.metrics(body), sim.pose(body), sim)
        return cache[key]

    return get


@pytest.mark.parametrize("scenario", list(SCENARIOS))
@pytest.mark.parametrize("creature", CREATURES)
def test_planted_feet_never_slide_and_no_limb_pair_is_airborne_together(results, creature, scenario):
    m, _pose, _sim = results(creature, scenario)
    assert m["foot_skate_max_m"] <= SKATE_LIMIT_M
    assert m["neighbour_violations"] == 0
    assert m["reach_error_max_m"] <= 1e-9


@pytest.mark.parametrize("scenario", list(SCENARIOS))
@pytest.mark.parametrize("creature", CREATURES)
def test_feet_stand_on_the_ground_and_joints_stay_above_it(results, creature, scenario):
    m, _pose, sim = results(creature, scenario)
    ride = sim.spec(sim.creatures()[0]).ride_height
    assert m["float_max_m"] <= 1e-9
    assert m["penetration_max_m"] <= PENETRATION_FRACTION * ride


@pytest.mark.parametrize("scenario", list(MIN_PROGRESS_RATIO))
@pytest.mark.parametrize("creature", CREATURES)
def test_the_body_covers_most_of_the_commanded_distance_where_the_way_is_open(results, creature, scenario):
    m, _pose, _sim = results(creature, scenario)
    assert m["commanded_m"] > 0
    floor = CRAWL_MIN_PROGRESS_RATIO.get(creature, {}).get(scenario, MIN_PROGRESS_RATIO[scenario])
    assert m["progress_m"] >= floor * m["commanded_m"]
    assert m["progress_m"] <= m["commanded_m"] * 1.001


@pytest.mark.parametrize("creature", CREATURES)
def test_a_creature_stops_before_an_untraversable_wall_and_no_foot_lands_in_it(results, creature):
    _m, pose, _sim = results(creature, "wall")
    # The wall occupies |z| <= 0.2 in front of a creature that started at z = -8.
    assert pose.body_position[2] < -0.5
    assert np.all(pose.tips[:, 2] < -0.2)
    assert all(np.all(j[:, 2] < -0.2) for j in pose.joints)


@pytest.mark.parametrize("creature", CREATURES)
def test_a_creature_stops_at_a_cliff_edge_with_every_foot_on_the_plateau(results, creature):
    _m, pose, _sim = results(creature, "cliff")
    assert pose.body_position[2] < 0.0
    assert np.all(pose.tips[:, 2] < 0.0)
    assert np.all(np.abs(pose.tips[:, 1]) < 1e-9)


@pytest.mark.parametrize("creature", CREATURES)
def test_the_body_stands_level_on_flat_ground_and_tilts_with_the_slope(results, creature):
    m_flat, _, _ = results(creature, "flat")
    m_slope, pose, _ = results(creature, "slope")
    assert m_flat["tilt_error_median_deg"] < 0.5
    assert m_slope["tilt_error_median_deg"] < 1.0
    # Walking up a 20° slope (rising along +Z) the nose points up.
    forward = pose.body_rotation[:, 2]
    assert forward[1] > np.sin(np.radians(10.0))


@pytest.mark.parametrize("creature", CREATURES)
def test_hills_keep_the_body_near_the_ground_plane(results, creature):
    m, _, _ = results(creature, "hills")
    assert m["tilt_error_median_deg"] <= 3.0


@pytest.mark.parametrize("creature", CREATURES)
def test_strafing_moves_the_creature_to_its_right_without_turning_it(results, creature):
    _m, pose, sim = results(creature, "strafe")
    # Heading 0 faces +Z, so the creature's right is -X.
    assert pose.body_position[0] < -3.0
    forward = pose.body_rotation[:, 2]
    assert abs(np.degrees(np.arctan2(forward[0], forward[2]))) < 1.0


@pytest.mark.parametrize("creature", CREATURES)
def test_turn_right_turns_the_creature_to_its_right(creature):
    from ecs_loco import Simulation, Terrain

    sim = Simulation(Terrain.flat(40.0))
    body = sim.spawn(creature, x=0.0, z=0.0)
    sim.drive(body, forward=0.5, turn=1.0)
    # One second: a spider's turn is capped near 23 deg/s so its close-set legs never cross.
    sim.run(1.0)
    forward = sim.pose(body).body_rotation[:, 2]
    heading = np.degrees(np.arctan2(forward[0], forward[2]))
    # Turning right from +Z swings the nose toward -X: the heading decreases.
    assert -90.0 < heading < -5.0


def test_on_a_mesh_ground_penetration_and_float_are_distances_along_the_surface_normal():
    from ecs_loco import MeshGround, Simulation
    from ecs_loco.metrics_ground import surface_depth

    slope = np.radians(20.0)
    k = np.tan(slope)
    corners = np.array([[-10.0, 0.0, -10.0], [10.0, 0.0, -10.0], [10.0, 0.0, 10.0], [-10.0, 0.0, 10.0]])
    corners[:, 1] = k * corners[:, 2]  # rising northwards at 20 degrees
    sim = Simulation(MeshGround(corners, [[0, 2, 1], [0, 3, 2]]), seed=0)
    body = sim.spawn("spider")
    sim.step(1)
    w = sim.world
    rows = np.array([0, 1])
    # One point 0.1 m straight under the surface, one 0.1 m straight over it.
    points = np.array([[0.3, k * 0.5 - 0.1, 0.5], [-0.3, k * -0.4 + 0.1, -0.4]])
    depth, hit, normal, _ = surface_depth(w, points, rows)
    assert hit.all()
    assert depth == pytest.approx([0.1 * np.cos(slope), -0.1 * np.cos(slope)], abs=1e-9)
    assert normal @ [0.0, 1.0, 0.0] == pytest.approx([np.cos(slope)] * 2)
    sim.drive(body, forward=1.0)
    sim.run(2.0)
    m = sim.metrics(body)
    assert m["penetration_max_m"] < 0.03 and m["float_max_m"] < 0.03
    assert m["tilt_error_median_deg"] < 5.0  # the body rides the plane of the slope under its feet
