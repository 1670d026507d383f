"""Turning in place and strafing: feet re-seated around the pivot, no crossed legs, smooth yaw.

Real Simulation worlds on flat ground, every reference creature. Run as a
script (``PYTHONPATH=. python tests/test_turning.py``) to print the measured
figures these tests assert on. Measured: no crossed legs or
order flips turning in place either way for any reference creature, the spider
at its full 90 deg/s (before: 38 crossed ticks turning left at 21 deg/s), nor
strafing either way for the spider, mech spider and alien crab (before: the
spider 2). Measured: the centipede strafing, no crossed legs
either way (before: right 53 crossed ticks of 360, left 10; its sections
swung round behind the head until the first section's legs reached over the
head's; now a strafing chain is carried sideways with its head), covering
0.92 of the commanded distance (before 0.76-0.83). The spider walking ahead
while turning at the full rate crosses legs on 124 (right) and 149 (left) of
360 ticks (204 before, at 21 deg/s): asserted only to be no more than walking
straight ahead does (210, the gait's own; see the test).
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco.components import Limb, TipConstraint, Transform
from ecs_loco import Terrain
from ecs_loco.creatures import REFERENCE_CREATURES
from ecs_loco.simulation import Simulation

pytestmark = pytest.mark.slow

#: Seconds the creature stands before the input is given, and the input's ramp-up it is given to settle.
SETTLE_S = 1.0
RAMP_S = 1.0
#: Largest tick-to-tick change of the body's yaw rate while a constant turn is held (deg/s per tick).
MAX_YAW_RATE_JUMP_DEG_S = 2.0
#: After turning 180 degrees in place and standing, every foot is this near its rest position in
#: body frame, as a fraction of the creature's step size (measured: spider 0.04, mech_spider 0.08,
#: alien_crab 0.15, centipede 0.14).
REST_TOLERANCE_STEPS = 0.25
#: Turning in place, the spider keeps at least this fraction of its full turn rate (90 deg/s) once the
#: turn has ramped up (measured: all of it; the legs' cap, ecs_loco.systems.turning.turn_cap, is 90.6 deg/s).
SPIDER_RATE_FRACTION = 0.95

def _world(creature: str, **params):
    sim = Simulation(Terrain.flat(120.0), record_metrics=True)
    c = sim.spawn(creature)
    if params:
        sim.set_params(c, **params)
    sim.run(SETTLE_S)
    return sim, c


def _pairs(sim, c):
    """Same-side neighbour pairs ``(front_row, hind_row)`` of the creature, by rest position along its body."""
    w = sim.world
    rows = {int(e): i for i, e in enumerate(w.limb_entities)}
    out = set()
    with sim.esper_world():
        import esper

        for e in sim.entities(c)["limbs"]:
            limb = esper.component_for_entity(e, Limb)
            for n in limb.neighbours:
                a, b = rows[int(e)], rows[int(n)]
                out.add((min(a, b), max(a, b)))
    # Front and hind as the creature stands after spawning (a centipede's sections in a line).
    tips = w.limb[TipConstraint].position
    head = int(sim.body_rows([c])[0])
    yaw = float(w.body[Transform].yaw[head])
    fwd = np.array([np.sin(yaw), 0.0, np.cos(yaw)])
    return [(a, b) if tips[a] @ fwd > tips[b] @ fwd else (b, a) for a, b in sorted(out)]


def _body_frame(w, rows, points):
    """World points ``(n, 3)`` in the yaw-only frame of the bodies of limbs ``rows``: (left, forward)."""
    T = w.body[Transform]
    b = w.limb_body[rows]
    d = points - T.position[b]
    c, s = np.cos(T.yaw[b]), np.sin(T.yaw[b])
    return np.stack([c * d[:, 0] - s * d[:, 2], s * d[:, 0] + c * d[:, 2]], -1)


def _cross(p1, p2, q1, q2) -> bool:
    """Whether the plan-view segments p1-p2 and q1-q2 ``(2,)`` properly intersect."""
    def orient(a, b, c):
        return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])

    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    return (d1 * d2 < 0) and (d3 * d4 < 0)


def drive_and_watch(creature: str, seconds: float, forward=0.0, strafe=0.0, turn=0.0, params=None):
    """Hold an input and watch every tick: yaw-rate jumps, neighbour order, crossed hip-to-foot segments.

    ``params`` (a dict) are set on the creature before it settles. Returns the
    counts and the per-tick yaw rates (rad/s) under ``"rates"``.
    """
    sim, c = _world(creature, **(params or {}))
    w = sim.world
    pairs = _pairs(sim, c)
    b = int(sim.body_rows([c])[0])
    sim.drive(c, forward=forward, strafe=strafe, turn=turn)
    n = round(seconds / sim.dt)
    ramp = round(RAMP_S / sim.dt)
    rates = []
    order_flips = crossings = 0
    for i in range(n):
        y0 = float(w.body[Transform].yaw[b])
        sim.step()
        rates.append((float(w.body[Transform].yaw[b]) - y0) / sim.dt)
        if not pairs:
            continue
        front = np.array([p[0] for p in pairs])
        hind = np.array([p[1] for p in pairs])
        tips, roots = w.limb[Limb].tip, w.limb[Limb].root
        # Along the body between the two hips (a centipede's sections need not be in line).
        axis = roots[front] - roots[hind]
        axis[:, 1] = 0.0
        order = np.einsum("ij,ij->i", tips[front] - tips[hind], axis)
        order_flips += int(np.sum(order <= 0.0))
        for fa, hb in pairs:
            if _cross(roots[fa, [0, 2]], tips[fa, [0, 2]], roots[hb, [0, 2]], tips[hb, [0, 2]]):
                crossings += 1
    jumps = np.abs(np.diff(np.array(rates[ramp:])))
    return {
        "sim": sim,
        "creature": c,
        "max_rate_jump_deg_s": float(np.degrees(jumps.max())) if len(jumps) else 0.0,
        "order_flips": order_flips,
        "crossings": crossings,
        "pairs": len(pairs),
        "yaw_deg": float(np.degrees(w.body[Transform].yaw[b])),
        "rates": np.array(rates),
    }


def rest_error_after_half_turn(creature: str, turn: float = 1.0) -> float:
    """Largest body-frame distance (m) of a planted foot from its rest position after turning 180 degrees and standing."""
    sim, c = _world(creature)
    w = sim.world
    b = int(sim.body_rows([c])[0])
    sim.drive(c, turn=turn)
    yaw0 = float(w.body[Transform].yaw[b])
    for _ in range(int(20.0 / sim.dt)):
        sim.step()
        if abs(float(w.body[Transform].yaw[b]) - yaw0) >= np.pi:
            break
    sim.drive(c)
    sim.run(3.0)
    rows = np.flatnonzero(w.limb_body == b) if creature != "centipede" else np.arange(w.L)
    feet = _body_frame(w, rows, w.limb[TipConstraint].position[rows])
    T = w.body[Transform]
    R = w.poses.rotation(T.yaw, np.zeros_like(T.yaw), np.zeros_like(T.yaw))
    rest_world = np.einsum("nij,nj->ni", R[w.limb_body[rows]], w.rest_tip[rows]) + T.position[w.limb_body[rows]]
    rest = _body_frame(w, rows, rest_world)
    return float(np.max(np.linalg.norm(feet - rest, axis=1)))


def _step_size(creature):
    from ecs_loco.creatures import reference_creature

    return float(reference_creature(creature).params.get("step_size", 1.0))


def _cases(known=(), reason=""):
    """``(creature, value)`` parameters for every reference creature both ways, known failures marked xfail."""
    return [pytest.param(c, v, marks=pytest.mark.xfail(reason=reason, strict=False)) if c in known else (c, v)
            for c in REFERENCE_CREATURES for v in (1.0, -1.0)]


@pytest.mark.parametrize(("creature", "turn"), _cases())
def test_turning_in_place_at_full_rate_never_crosses_legs(creature, turn):
    r = drive_and_watch(creature, 6.0, turn=turn)
    # Turned at (nearly) the full 90 deg/s: 6 s with a 1 s ramp.
    assert abs(r["yaw_deg"]) > 400.0, r
    assert r["order_flips"] == 0, r
    assert r["crossings"] == 0, r
    m = r["sim"].metrics(r["creature"])
    assert m["foot_skate_max_m"] == 0.0 and m["penetration_max_m"] < 1e-3, m


@pytest.mark.parametrize(("creature", "strafe"), _cases())
def test_strafing_either_way_never_crosses_legs(creature, strafe):
    r = drive_and_watch(creature, 6.0, strafe=strafe)
    assert r["order_flips"] == 0, r
    assert r["crossings"] == 0, r
    m = r["sim"].metrics(r["creature"])
    assert m["progress_m"] > 0.5 * m["commanded_m"], m
    assert m["foot_skate_max_m"] == 0.0, m


@pytest.mark.parametrize("creature", [c for c in REFERENCE_CREATURES if c != "spider"])
@pytest.mark.parametrize(("forward", "strafe"), [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)])
def test_walking_diagonally_never_crosses_legs(creature, forward, strafe):
    # Measured: none for the mech spider, crab and centipede (the centipede before:
    # 11 crossed ticks and 16 order flips back and right, 50 flips back and left). The spider is
    # left out: walking at all it crosses on 70-133 ticks, from its gait (see the test below).
    r = drive_and_watch(creature, 6.0, forward=forward, strafe=strafe)
    assert r["order_flips"] == 0, r
    assert r["crossings"] == 0, r
    m = r["sim"].metrics(r["creature"])
    assert m["progress_m"] > 0.5 * m["commanded_m"], m
    assert m["foot_skate_max_m"] == 0.0, m


@pytest.mark.parametrize("turn", [1.0, -1.0])
def test_the_spider_turns_in_place_at_its_full_rate_without_crossing_legs(turn):
    r = drive_and_watch("spider", 6.0, turn=turn)
    full = r["sim"].params(r["creature"])["turn_rate_deg"]
    # Once the turn has ramped up (the yaw rate eases in over about two seconds).
    held = np.degrees(np.abs(r["rates"][round(3.0 / r["sim"].dt):]))
    assert held.min() >= SPIDER_RATE_FRACTION * full, held.min()
    assert r["crossings"] == 0 and r["order_flips"] == 0, r


@pytest.mark.parametrize("turn", [1.0, -1.0])
def test_a_turn_asked_faster_than_the_legs_can_step_is_capped_and_still_never_crosses_legs(turn):
    from ecs_loco.systems.turning import turn_geometry

    r = drive_and_watch("spider", 6.0, turn=turn, params={"turn_rate_deg": 200.0})
    geo = turn_geometry(r["sim"].world)
    cap = np.degrees(r["sim"].world.tuning.turning.cap_spacing * np.min(geo.spacing / geo.duration))
    held = np.degrees(np.abs(r["rates"][round(3.0 / r["sim"].dt):]))
    assert 80.0 < cap < 200.0, cap
    # Held at the cap (not at the 200 deg/s asked, nor stuttering below it).
    assert np.all(held <= cap + 1e-9) and held.min() >= 0.95 * cap, (held.min(), held.max(), cap)
    # Legs apart is measured on the bones (limb_contact_ticks): neighbouring workspaces may overlap, so two
    # tips may pass each other along the body (order_flips) while no hip-to-foot line crosses and no capsules touch.
    m = r["sim"].metrics(r["creature"])
    assert r["crossings"] == 0 and m["limb_contact_ticks"] == 0, (r["crossings"], r["order_flips"], m)
    assert m["foot_skate_max_m"] == 0.0 and m["float_max_m"] == 0.0 and m["reach_error_max_m"] == 0.0, m


def test_the_spider_walking_while_turning_at_its_full_rate_crosses_legs_no_more_often_than_walking_straight():
    # Measured: 124 (turning right) and 149 (left) crossed ticks of 360 against 210
    # walking straight ahead. Those of a straight walk are the gait's: the stride (0.8 m) is longer
    # than the spacing of neighbouring feet (0.65-0.74 m), and with the fore-aft stagger faded out
    # they fall to 58. Turning must not add to them.
    # A swing whose capsules would meet a neighbour's waits for it (the leg clearance), and the capped turn
    # follows the legs, so the walking turn is slower than the ~490 deg the legs made in 6 s without the
    # clearance (measured 255 deg turning left, with 0 contact ticks against 44): it still turns over 200.
    straight = drive_and_watch("spider", 6.0, forward=1.0)["crossings"]
    for turn in (1.0, -1.0):
        r = drive_and_watch("spider", 6.0, forward=1.0, turn=turn)
        assert abs(r["yaw_deg"]) > 200.0, r
        assert r["crossings"] <= straight, (r["crossings"], straight)


@pytest.mark.slow
def test_the_spider_walking_while_turning_touches_legs_no_more_often_than_walking_straight():
    base = drive_and_watch("spider", 6.0, forward=1.0)
    touching = base["sim"].metrics(base["creature"])["limb_contact_ticks"]
    for turn in (1.0, -1.0):
        r = drive_and_watch("spider", 6.0, forward=1.0, turn=turn)
        assert r["sim"].metrics(r["creature"])["limb_contact_ticks"] <= touching


@pytest.mark.parametrize("creature", REFERENCE_CREATURES)
@pytest.mark.parametrize("forward", [0.0, 1.0])
def test_a_held_turn_keeps_the_yaw_rate_smooth(creature, forward):
    r = drive_and_watch(creature, 6.0, forward=forward, turn=1.0)
    assert r["max_rate_jump_deg_s"] < MAX_YAW_RATE_JUMP_DEG_S, r


@pytest.mark.parametrize("creature", REFERENCE_CREATURES)
def test_after_a_half_turn_in_place_the_feet_are_back_near_their_rest_positions(creature):
    err = rest_error_after_half_turn(creature)
    assert err < REST_TOLERANCE_STEPS * _step_size(creature), err


if __name__ == "__main__":
    for name in REFERENCE_CREATURES:
        for kw in ({"turn": 1.0}, {"turn": -1.0}, {"strafe": 1.0}, {"strafe": -1.0}, {"forward": 1.0, "turn": 1.0}):
            r = drive_and_watch(name, 6.0, **kw)
            m = r["sim"].metrics(r["creature"])
            print(f"{name:12s} {kw!s:32s} rate jump {r['max_rate_jump_deg_s']:7.3f} deg/s/tick  flips {r['order_flips']:4d}"
                  f"  crossings {r['crossings']:4d} pairs {r['pairs']}  yaw {r['yaw_deg']:8.1f}  skate {m['foot_skate_max_m']:.4f}"
                  f" pen {m['penetration_max_m']:.4f} progress {m['progress_m']:.2f}/{m['commanded_m']:.2f}")
        print(f"{name:12s} rest error after 180 deg: {rest_error_after_half_turn(name):.3f} m (step {_step_size(name)})")
