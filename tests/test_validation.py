"""Bad input everywhere: every facade call refuses it by name, changes nothing, and the world ticks on."""

from __future__ import annotations

import math

import esper
import numpy as np
import pytest

from ecs_loco import Simulation, Terrain
from ecs_loco.replay import replay
from ecs_loco.snapshot import dumps

NAN, INF = math.nan, math.inf


@pytest.fixture(scope="module")
def world():
    sim = Simulation(Terrain.flat(30.0), seed=1)
    spider = sim.spawn("spider", x=-3.0)
    crab = sim.spawn("alien_crab", x=4.0)
    sim.drive(spider, forward=1.0)
    sim.autopilot(crab, [(4.0, 8.0)])
    baseline = sim.spawn_animated("spider", clip="idle", x=0.0, z=-8.0)
    sim.step(5)
    other = Simulation(Terrain.flat(30.0))
    stranger = other.spawn("spider")
    gone = sim.spawn("centipede", x=0.0, z=8.0, heading_deg=90.0)
    sim.despawn(gone)
    return sim, {"spider": spider, "crab": crab, "baseline": baseline, "stranger": stranger, "gone": gone}


# (call, exception, words the message must contain: the argument and the value)
CASES = [
    ("spawn", lambda s, i: s.spawn("dragon"), ValueError, ["'dragon'"]),
    ("spawn type", lambda s, i: s.spawn(3), TypeError, ["creature", "3"]),
    ("spawn x nan", lambda s, i: s.spawn("spider", x=NAN), ValueError, ["x", "nan"]),
    ("spawn z str", lambda s, i: s.spawn("spider", z="1"), TypeError, ["z", "'1'"]),
    ("spawn heading inf", lambda s, i: s.spawn("spider", heading_deg=INF), ValueError, ["heading_deg", "inf"]),
    ("spawn outside", lambda s, i: s.spawn("spider", x=500.0), ValueError, ["x=500.0", "outside"]),
    ("despawn twice", lambda s, i: s.despawn(i["gone"]), ValueError, [" was despawned"]),
    ("despawn stranger", lambda s, i: s.despawn(i["stranger"]), ValueError, ["another Simulation"]),
    ("despawn str", lambda s, i: s.despawn("spider"), TypeError, ["body", "'spider'"]),
    ("drive range", lambda s, i: s.drive(i["spider"], forward=2.0), ValueError, ["forward", "2.0"]),
    ("drive nan", lambda s, i: s.drive(i["spider"], turn=NAN), ValueError, ["turn", "nan"]),
    ("drive str", lambda s, i: s.drive(i["spider"], strafe="left"), TypeError, ["strafe", "'left'"]),
    ("drive sprint", lambda s, i: s.drive(i["spider"], sprint=1), TypeError, ["sprint", "1"]),
    ("drive bool body", lambda s, i: s.drive(True, forward=1.0), TypeError, ["body", "True"]),
    ("drive stranger", lambda s, i: s.drive(i["stranger"], forward=1.0), ValueError, ["another Simulation"]),
    ("set_params unknown", lambda s, i: s.set_params(i["spider"], speed=2.0), ValueError, ["'speed'"]),
    ("set_params range", lambda s, i: s.set_params(i["spider"], step_speed=0.0), ValueError, ["step_speed", "0.0"]),
    ("set_params weight", lambda s, i: s.set_params(i["spider"], step_height=0.2, body_weight=11.0), ValueError,
     ["Weight.value", "11.0"]),
    ("set_params limb nan", lambda s, i: s.set_params(i["spider"], limb_weight=NAN), ValueError,
     ["Weight.value", "nan"]),
    ("set_params scale", lambda s, i: s.set_params(i["spider"], step_size_scale=-1.0), ValueError,
     ["step_size_scale", "-1.0"]),
    ("set_params bool", lambda s, i: s.set_params(i["spider"], realign_mid_step=1), TypeError,
     ["realign_mid_step", "1"]),
    ("params", lambda s, i: s.params(i["gone"]), ValueError, ["despawned"]),
    ("add_system", lambda s, i: s.add_system(object(), 10), TypeError, ["system", "object"]),
    ("add_system priority", lambda s, i: s.add_system(esper.Processor(), "high"), TypeError, ["priority", "'high'"]),
    ("step negative", lambda s, i: s.step(-1), ValueError, ["n", "-1"]),
    ("step float", lambda s, i: s.step(1.5), ValueError, ["n", "1.5"]),
    ("run nan", lambda s, i: s.run(NAN), ValueError, ["seconds", "nan"]),
    ("run str", lambda s, i: s.run("1"), TypeError, ["seconds", "'1'"]),
    ("pose", lambda s, i: s.pose(i["stranger"]), ValueError, ["another Simulation"]),
    ("limbs", lambda s, i: s.limbs(None), TypeError, ["body", "None"]),
    ("spec", lambda s, i: s.spec(i["gone"]), ValueError, ["despawned"]),
    ("metrics", lambda s, i: s.metrics(i["baseline"]), ValueError, ["animated"]),
    ("entities", lambda s, i: s.entities(-5), ValueError, ["-5"]),
    ("clip unknown", lambda s, i: s.clip("spider", "fly"), ValueError, ["'fly'"]),
    ("clip creature", lambda s, i: s.clip("dragon"), ValueError, ["'dragon'"]),
    ("spawn_animated clip", lambda s, i: s.spawn_animated("spider", clip="fly"), ValueError, ["'fly'"]),
    ("spawn_animated x", lambda s, i: s.spawn_animated("spider", x=NAN), ValueError, ["x", "nan"]),
    ("spawn_animated outside", lambda s, i: s.spawn_animated("spider", z=-99.0), ValueError, ["z=-99.0", "outside"]),
    ("animated_pose", lambda s, i: s.animated_pose(i["spider"]), ValueError, ["animated"]),
    ("animated_pose type", lambda s, i: s.animated_pose("a"), TypeError, ["entity", "'a'"]),
    ("autopilot shape", lambda s, i: s.autopilot(i["spider"], [1.0, 2.0]), ValueError, ["waypoints", "(2,)"]),
    ("autopilot empty", lambda s, i: s.autopilot(i["spider"], np.zeros((0, 2))), ValueError, ["waypoints", "(0, 2)"]),
    ("autopilot nan", lambda s, i: s.autopilot(i["spider"], [(0.0, NAN)]), ValueError, ["waypoints", "nan"]),
    ("autopilot str", lambda s, i: s.autopilot(i["spider"], "north"), TypeError, ["waypoints", "'north'"]),
    ("autopilot radius", lambda s, i: s.autopilot(i["spider"], [(0, 5)], radius=0.0), ValueError,
     ["Autopilot.radius", "0.0"]),
    ("autopilot speed", lambda s, i: s.autopilot(i["spider"], [(0, 5)], speed=1.5), ValueError,
     ["Autopilot.speed", "1.5"]),
    ("autopilot give up", lambda s, i: s.autopilot(i["spider"], [(0, 5)], give_up_seconds=-1.0), ValueError,
     ["Autopilot.give_up_seconds", "-1.0"]),
    ("autopilot sprint", lambda s, i: s.autopilot(i["spider"], [(0, 5)], sprint="yes"), TypeError,
     ["sprint", "'yes'"]),
    ("autopilot loop", lambda s, i: s.autopilot(i["spider"], [(0, 5)], loop=1), TypeError, ["loop", "1"]),
    ("autopilot stranger", lambda s, i: s.autopilot(i["stranger"], [(0, 5)]), ValueError, ["another Simulation"]),
    ("autopilot_state", lambda s, i: s.autopilot_state(i["gone"]), ValueError, ["despawned"]),
    ("clear_autopilot", lambda s, i: s.clear_autopilot(1.5), TypeError, ["body", "1.5"]),
    ("remove_limb name", lambda s, i: s.remove_limb(i["spider"], "L9"), ValueError, ["'L9'"]),
    ("remove_limb index", lambda s, i: s.remove_limb(i["spider"], 8), ValueError, ["8", "8 limbs"]),
    ("remove_limb type", lambda s, i: s.remove_limb(i["spider"], 1.0), TypeError, ["limb", "1.0"]),
    ("teleport x", lambda s, i: s.teleport(i["spider"], x=NAN), ValueError, ["x", "nan"]),
    ("teleport height", lambda s, i: s.teleport(i["spider"], height=-1.0), ValueError, ["height", "-1.0"]),
    ("teleport outside", lambda s, i: s.teleport(i["spider"], x=100.0), ValueError, ["x=100.0", "outside"]),
    ("push", lambda s, i: s.push(i["spider"], INF, 0.0), ValueError, ["dx", "inf"]),
    ("push str", lambda s, i: s.push(i["spider"], 0.0, "1"), TypeError, ["dz", "'1'"]),
    ("restore", lambda s, i: s.restore({"version": 99}), ValueError, ["snapshot", "99"]),
    ("restore type", lambda s, i: s.restore([1, 2]), ValueError, ["snapshot", "list"]),
    ("from_snapshot", lambda s, i: Simulation.from_snapshot("save"), ValueError, ["snapshot", "str"]),
    ("replay", lambda s, i: replay({"events": []}), TypeError, ["recording", "events"]),
]


def fingerprint(sim: Simulation) -> bytes:
    snap = sim.snapshot()
    snap.pop("terrain")  # compared separately: the terrain is not touched by any call here
    return dumps(snap)


@pytest.mark.parametrize("label, call, error, words", CASES, ids=[c[0] for c in CASES])
def test_every_refused_call_names_the_argument_and_value_and_changes_nothing(world, label, call, error, words):
    sim, ids = world
    before = fingerprint(sim)
    with pytest.raises(error) as info:
        call(sim, ids)
    message = str(info.value)
    for w in words:
        assert w in message, f"{label}: {message!r} lacks {w!r}"
    assert fingerprint(sim) == before
    # The world keeps running after the refusal.
    sim.step(1)
    assert np.all(np.isfinite(sim.world.joints))
    assert sim.creatures() == [ids["spider"], ids["crab"]]


@pytest.mark.parametrize(
    "kwargs, error, words",
    [
        ({"terrain": "flat"}, TypeError, ["terrain", "str"]),
        ({"dt": 0.0}, ValueError, ["dt", "0.0"]),
        ({"dt": NAN}, ValueError, ["dt", "nan"]),
        ({"dt": "fast"}, TypeError, ["dt", "'fast'"]),
        ({"seed": 1.5}, TypeError, ["seed", "1.5"]),
        ({"record_metrics": "yes"}, TypeError, ["record_metrics", "'yes'"]),
    ],
)
def test_a_simulation_refuses_bad_construction_by_name(kwargs, error, words):
    args = {"terrain": Terrain.flat(10.0), **kwargs}
    with pytest.raises(error) as info:
        Simulation(**args)
    for w in words:
        assert w in str(info.value)
