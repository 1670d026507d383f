"""The stride plan behind ``lift_schedule`` is made once for as long as its inputs hold, and never stale."""

from __future__ import annotations

import esper
import numpy as np

from ecs_loco import Simulation, Terrain
from ecs_loco.components import Body, Motion, MovementIntent, Weight
from ecs_loco.core.rhythm import WaveKnobs, lift_plan
from ecs_loco.systems.anchoring import Anchoring
from ecs_loco.systems.gait import Gait
from ecs_loco.systems.order import priority_between
from ecs_loco.systems.stepping import Stepping
from ecs_loco.systems.stepping.rhythm import LiftSchedule, lift_schedule
from ecs_loco.systems.support import support_groups
from ecs_loco.systems.traversability import Traversability

FIELDS = ("active", "phase", "offset", "window", "period")


def _walking_world(ticks: int = 40) -> Simulation:
    """A four-legged mech spider and a spider walking ahead on flat ground, ``ticks`` ticks in."""
    sim = Simulation(Terrain.flat(40.0), seed=0)
    quad = sim.spawn("mech_spider", x=0.0, z=0.0)
    spider = sim.spawn("spider", x=4.0, z=0.0)
    sim.drive(quad, forward=1.0)
    sim.drive(spider, forward=1.0)
    sim.step(ticks)
    return sim


def _fresh(w) -> LiftSchedule:
    """The schedule worked out from scratch (the held plan forgotten), then the held plan put back."""
    held = w.stride_plan
    w.stride_plan = None
    try:
        return lift_schedule(w)
    finally:
        w.stride_plan = held


def _assert_same(a: LiftSchedule, b: LiftSchedule) -> None:
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_the_stride_plan_is_made_once_while_its_inputs_hold_and_the_phase_is_read_at_every_call():
    sim = _walking_world()
    w = sim.world
    first = lift_schedule(w)
    plan = w.stride_plan
    assert np.any(first.active)
    M = w.body[Motion]
    M.rhythm[:] = np.mod(M.rhythm + 0.25, 1.0)
    again = lift_schedule(w)
    assert w.stride_plan is plan
    assert not np.array_equal(again.phase, first.phase)
    _assert_same(again, _fresh(w))
    assert not again.offset.flags.writeable


def test_a_changed_intent_speed_weight_velocity_or_tuning_makes_the_plan_again():
    sim = _walking_world()
    w = sim.world
    lift_schedule(w)
    I, P, M = w.body[MovementIntent], w.body[Body], w.body[Motion]
    changes = (
        lambda: I.forward.__imul__(0.3),
        lambda: I.turn.fill(0.9),
        lambda: P.movement_speed.__imul__(0.5),
        lambda: w.limb[Weight].value.__setitem__(0, 3.0),
        lambda: M.velocity.__imul__(2.0),
        lambda: np.logical_not(P.crawl, out=P.crawl),
        lambda: sim.set_tuning(rhythm={"window": 0.2}),
    )
    for k, change in enumerate(changes):
        before = w.stride_plan
        change()
        got = lift_schedule(w)
        assert w.stride_plan is not before, k
        _assert_same(got, _fresh(w))


def test_an_intent_changed_by_a_game_system_inside_the_tick_reaches_the_stepping_schedule():
    sim = _walking_world(20)
    w = sim.world
    seen: list[tuple[LiftSchedule, LiftSchedule]] = []

    class TurnHard(esper.Processor):
        """A game's system after Anchoring: turns every body hard, so none walks to the rhythm."""

        def process(self, *args, **kwargs) -> None:
            w.body[MovementIntent].turn[:] = 1.0

    class Look(esper.Processor):
        """A game's system after Stepping: the schedule it sees must be the one the state gives."""

        def process(self, *args, **kwargs) -> None:
            seen.append((lift_schedule(w), _fresh(w)))

    sim.add_system(TurnHard(), priority_between(Anchoring, Traversability))
    sim.add_system(Look(), priority_between(Stepping, Gait))
    sim.step(3)
    assert len(seen) == 3
    for got, fresh in seen:
        _assert_same(got, fresh)
        assert not np.any(got.active)


def test_a_quadrupeds_static_balance_follows_an_intent_changed_in_place():
    sim = Simulation(Terrain.flat(40.0), seed=0)
    quad = sim.spawn("mech_spider")
    sim.drive(quad, forward=0.3)  # slow enough to crawl
    sim.step(10)
    w = sim.world
    groups = support_groups(w)
    assert groups.static.all() and not groups.static.flags.writeable
    w.body[MovementIntent].forward[:] = 1.0
    assert not support_groups(w).static.any()
    w.body[MovementIntent].forward[:] = 0.3
    assert support_groups(w).static.all()
    w.body[MovementIntent].turn[:] = 0.1
    assert support_groups(w).static.all()
    sim.set_tuning(crawl={"max_turn": 0.05})  # a new tuning, the intents as they were
    assert not support_groups(w).static.any()


def test_the_lift_plan_phases_a_quadrupeds_hind_and_fore_feet_and_runs_a_centipedes_wave_head_to_tail():
    knobs = WaveKnobs(5.0, 0.2, 0.5, 0.3, 1.0, 0.25, 0.5, 0.35, 9.81)
    # Group 0 a quadruped walking slowly (Froude 0.01), group 1 a centipede at walking speed; two legs
    # on the left of each (places 0 and 1 from the front, 1 and 0 from the hind end) and one on the right.
    group = np.array([0, 0, 0, 1, 1, 1])
    front, hind = np.array([0, 1, 0, 0, 1, 0]), np.array([1, 0, 1, 5, 4, 5])
    right = np.array([False, False, True, False, False, True])
    args = (np.array([0.3, 1.0]), np.array([1.0, 1.0]), np.array([0.9, 0.5]), np.array([2.0, 6.0]),
            np.array([True, False]), np.array([False, False]), np.array([1.0, 2.0]), np.array([0.3, 1.0]),
            group, front, hind, right, knobs)
    offset, window = lift_plan(*args)
    # The quadruped's hind foot first, the fore foot a quarter stride after it; the centipede's legs a
    # fifth of a stride apart from the head back; right legs half a stride after the left.
    np.testing.assert_allclose(offset, [0.25, 0.0, 0.75, 0.0, 0.2, 0.5])
    np.testing.assert_allclose(window, [0.3, 0.3, 0.3, 0.35, 0.35, 0.35])
    back, _ = lift_plan(*args[:5], np.array([True, True]), *args[6:])
    np.testing.assert_allclose(back, [0.0, 0.25, 0.5, 0.0, 0.8, 0.5])  # walking backward the wave turns round


def test_a_changed_velocity_keeps_the_plans_base_and_a_changed_intent_makes_it_again():
    sim = _walking_world()
    w = sim.world
    lift_schedule(w)
    plan = w.stride_plan
    w.body[Motion].velocity[:] *= 1.5
    got = lift_schedule(w)
    assert w.stride_plan is not plan and w.stride_plan.base is plan.base
    _assert_same(got, _fresh(w))
    w.body[MovementIntent].strafe[:] = 0.2
    got = lift_schedule(w)
    assert w.stride_plan.base is not plan.base
    _assert_same(got, _fresh(w))


def test_a_changed_tick_length_makes_the_plan_again_with_the_velocities_unchanged():
    sim = _walking_world()
    w = sim.world
    lift_schedule(w)
    plan = w.stride_plan
    w.dt = w.dt * 4.0
    again = lift_schedule(w)
    assert w.stride_plan is not plan
    _assert_same(again, _fresh(w))
