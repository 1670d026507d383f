"""The quadruped crawl: one leg at a time in a fixed order, swayed over, slowed, still walking."""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco.components import TipConstraint, Transform
from ecs_loco import Simulation, Terrain
from ecs_loco.core.crawl import CRAWL_ORDER, crawl_sequence, lean_goal, next_in_sequence
from ecs_loco.core.support import support_margin
from ecs_loco.scenarios import SCENARIOS
from ecs_loco.systems import support
from ecs_loco.systems.crawl import crawlers, crawling

QUADRUPEDS = ["mech_spider", "alien_crab"]


#: The crawl at walking speed: by default a quadruped crawls only when asked to walk slowly
#: (``RhythmTuning.crawl_below``); these tests hold the crawl to the hill scenario's full pace.
CRAWL_AT_WALKING_SPEED = {"crawl_below": 1.0}


def _hills(creature: str, seconds: float | None = None, **params):
    sc = SCENARIOS["hills"]
    sim = Simulation(sc.terrain(), seed=0)
    sim.set_tuning(rhythm=CRAWL_AT_WALKING_SPEED)
    body = sim.spawn(creature, x=sc.start[0], z=sc.start[1], heading_deg=sc.start[2])
    if params:
        sim.set_params(body, **params)
    sim.drive(body, **sc.drive)
    return sim, body, sc, seconds or sc.seconds


def _distance(sim, sc) -> float:
    """Metres the (only) body got from its start on the ground plane: net, not the path walked."""
    p = sim.world.body[Transform].position[0]
    return float(np.hypot(p[0] - sc.start[0], p[2] - sc.start[1]))


def test_the_crawl_order_is_left_hind_left_fore_right_hind_right_fore_for_any_column_order():
    # Body frame: +X left, +Z forward. Columns shuffled differently in each row.
    legs = {"left hind": (1.5, -1.0), "left fore": (1.4, 1.1), "right hind": (-1.6, -0.9), "right fore": (-1.5, 1.0)}
    rng = np.random.default_rng(3)
    names = list(legs)
    rows, perms = [], []
    for _ in range(20):
        perm = rng.permutation(4)
        perms.append(perm)
        rows.append([legs[names[k]] for k in perm])
    seq = crawl_sequence(np.array(rows))
    for perm, order in zip(perms, seq):
        assert [names[perm[c]] for c in order] == list(CRAWL_ORDER)


def test_crawl_sequence_refuses_a_body_that_is_not_four_legged():
    with pytest.raises(ValueError, match="rest_xz"):
        crawl_sequence(np.zeros((2, 6, 2)))


def test_the_next_turn_follows_the_leg_in_the_air_or_else_the_leg_that_landed_last():
    planted = np.array([[True, False, True, True], [True, True, True, True], [True, True, True, True]])
    progress = np.array([[5.0, 0.3, 9.0, 2.0], [4.0, 3.0, 1.5, 2.5], [0.0, 0.0, 0.0, 0.0]])
    # In the air: position 1, so 2 is next. All down: position 2 landed last, so 3. Never stepped: the left hind.
    assert next_in_sequence(planted, progress).tolist() == [2, 3, 0]


def test_the_lean_goal_is_the_nearest_point_the_triangle_holds_by_the_clearance():
    rng = np.random.default_rng(7)
    n = 400
    tri = rng.uniform(-2.0, 2.0, (n, 3, 2))
    point = rng.uniform(-3.0, 3.0, (n, 2))
    clear = rng.uniform(0.0, 0.4, n)
    goal = lean_goal(tri, point, clear)
    keep = np.ones((n, 3), bool)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    per = np.hypot(*(c - b).T) + np.hypot(*(a - c).T) + np.hypot(*(b - a).T)
    inradius = np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]) / per
    ok = clear < inradius
    assert np.all(support_margin(tri, keep, goal)[ok] >= clear[ok] - 1e-9)
    inside = ok & (support_margin(tri, keep, point) >= clear)
    np.testing.assert_array_equal(goal[inside], point[inside])
    # No point nearer the start holds the triangle by the clearance (sampled round the answer).
    for i in np.flatnonzero(ok & ~inside)[:40]:
        q = goal[i] + rng.normal(0.0, 0.2, (300, 2))
        holds = support_margin(np.repeat(tri[i:i + 1], 300, 0), np.ones((300, 3), bool), q) >= clear[i] + 1e-9
        nearer = np.hypot(*(q - point[i]).T) < np.hypot(*(goal[i] - point[i])) - 1e-9
        assert not np.any(holds & nearer)


@pytest.mark.slow
@pytest.mark.parametrize("creature", QUADRUPEDS)
def test_a_crawling_quadruped_lifts_one_leg_at_a_time_in_the_crawl_order(creature):
    sim, body, _, seconds = _hills(creature)
    sim.step(1)
    w = sim.world
    names = [limb.name for limb in sim.limbs(body)]
    # The reference quadrupeds: L1/R1 fore, L2/R2 hind.
    order = ["L2", "L1", "R2", "R1"]
    lifts, most_up, planted = [], 0, 0.0
    ticks = int(seconds / w.dt)
    for _ in range(ticks):
        sim.step(1)
        up = ~w.limb[TipConstraint].planted
        most_up = max(most_up, int(up.sum()))
        planted += 1.0 - up.mean()
        lifts += [names[i] for i in np.flatnonzero(w.lifted)]
    assert most_up == 1
    assert planted / ticks >= 0.75
    assert len(lifts) >= 12
    start = order.index(lifts[0])
    assert lifts == [order[(start + k) % 4] for k in range(len(lifts))]


@pytest.mark.slow
@pytest.mark.parametrize("creature", QUADRUPEDS)
def test_a_crawling_quadruped_covers_at_least_seven_tenths_of_the_hill_distance_it_walks_without_the_crawl(creature):
    # Measured over 10 s: mech_spider 12.4 m, alien_crab 10.5 m; with crawl=False 13.9 m and 14.0 m.
    sim, _, sc, seconds = _hills(creature)
    sim.run(seconds)
    crawl = _distance(sim, sc)
    sim, _, sc, seconds = _hills(creature, crawl=False)
    sim.run(seconds)
    free = _distance(sim, sc)
    assert free > 12.0
    assert crawl >= 0.7 * free


def test_the_crawl_gives_way_at_a_sprint_where_more_than_one_leg_may_be_in_the_air():
    sim = Simulation(Terrain.flat(200.0), record_metrics=False)
    body = sim.spawn("mech_spider", z=-60.0)
    sim.drive(body, forward=1.0, sprint=True)
    sim.run(1.5)
    w = sim.world
    most_up = 0
    for _ in range(180):
        sim.step(1)
        most_up = max(most_up, int((~w.limb[TipConstraint].planted).sum()))
    assert most_up >= 2


def test_only_four_legged_stable_lift_bodies_crawl_and_a_spider_world_has_no_crawlers():
    sim = Simulation(Terrain.flat(60.0), record_metrics=False)
    sim.spawn("spider", x=-10.0)
    sim.spawn("centipede", x=10.0)
    sim.step(1)
    assert crawlers(sim.world) is None
    crab = sim.spawn("alien_crab", z=10.0)
    sim.step(1)
    _, root, seq = crawlers(sim.world)
    assert root.tolist() == sim.body_rows([crab]).tolist()
    assert seq.shape == (1, 4)


def test_with_the_crawl_switch_off_a_quadruped_is_not_gated_and_does_not_crawl():
    sim = Simulation(Terrain.flat(40.0), record_metrics=False)
    sim.set_tuning(rhythm=CRAWL_AT_WALKING_SPEED)
    body = sim.spawn("mech_spider")
    sim.drive(body, forward=1.0)
    sim.step(1)
    assert crawling(sim.world) is not None and support.support_groups(sim.world).static.all()
    sim.set_params(body, crawl=False)
    assert not sim.params(body)["crawl"]
    sim.step(1)
    assert crawling(sim.world) is None
    assert not support.support_groups(sim.world).static.any()


def test_a_quadruped_strafing_or_turning_hard_does_not_crawl_and_one_walking_back_crawls_in_its_own_order():
    sim = Simulation(Terrain.flat(40.0), record_metrics=False)
    sim.set_tuning(rhythm=CRAWL_AT_WALKING_SPEED)
    body = sim.spawn("alien_crab")
    names = [limb.name for limb in sim.limbs(body)]
    for drive in ({"strafe": 1.0}, {"forward": 0.5, "strafe": -0.8}, {"forward": 1.0, "turn": 0.8}):
        sim.drive(body, **drive)
        sim.step(1)
        assert crawling(sim.world) is None, drive
    sim.drive(body, forward=0.6, strafe=0.5)
    sim.step(1)
    assert crawling(sim.world) is not None
    # Walking backward the hind legs lead: the order turns round with the direction of travel.
    sim.drive(body, forward=-1.0)
    sim.step(1)
    _, _, seq, _ = crawling(sim.world)
    assert [names[i] for i in seq[0]] == ["R1", "R2", "L1", "L2"]
    sim.drive(body, forward=1.0)
    sim.step(1)
    _, _, seq, _ = crawling(sim.world)
    assert [names[i] for i in seq[0]] == ["L2", "L1", "R2", "R1"]


@pytest.mark.slow
def test_asking_whether_a_body_crawls_between_ticks_does_not_change_the_walk():
    def walk(ask: bool):
        sim = Simulation(Terrain.flat(40.0), record_metrics=False)
        body = sim.spawn("alien_crab")
        for drive in ({"forward": 1.0}, {"forward": 1.0, "turn": 1.0}, {"strafe": 1.0}, {"forward": -1.0}) * 3:
            sim.drive(body, **drive)
            for _ in range(20):
                sim.step(1)
                if ask:
                    crawling(sim.world)
                    support.support_groups(sim.world)
        return sim.world.limb[TipConstraint].position.copy()

    np.testing.assert_array_equal(walk(True), walk(False))
