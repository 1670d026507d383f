"""Legs apart: the capsule distance kernel, the contact metrics, and the reference creatures' walks."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ecs_loco.components import Limb
from ecs_loco.components.limb import DEFAULT_HIP_RADIUS, tapered_radii
from ecs_loco.core.clearance import bone_pairs, capsule_depth, chain_depth, segment_distance, touching_bones
from ecs_loco.creatures import CreatureSpec, LimbSpec, reference_creature
from ecs_loco.scenarios import run_scenario
from ecs_loco.bench import crowd
from ecs_loco.simulation import Simulation
from ecs_loco.systems.stepping.clearance import LegClearance, candidate_order
from ecs_loco.systems.tuning import ClearanceTuning
from ecs_loco.core.terrain import Terrain


def _scalar_segment_distance(p0, p1, q0, q1) -> float:
    """The least distance between two segments, one pair of plain-float segments at a time."""
    def sub(a, b):
        return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]

    def dot(a, b):
        return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]

    def clamp01(x):
        return min(max(x, 0.0), 1.0)

    u, v, r = sub(p1, p0), sub(q1, q0), sub(p0, q0)
    a, e, f = dot(u, u), dot(v, v), dot(v, r)
    if a <= 1e-18 and e <= 1e-18:
        s = t = 0.0
    elif a <= 1e-18:
        s, t = 0.0, clamp01(f / e)
    else:
        c = dot(u, r)
        if e <= 1e-18:
            s, t = clamp01(-c / a), 0.0
        else:
            b = dot(u, v)
            denom = a * e - b * b
            s = clamp01((b * f - c * e) / denom) if denom > 1e-18 * max(a * e, 1.0) else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                s, t = clamp01(-c / a), 0.0
            elif t > 1.0:
                s, t = clamp01((b - c) / a), 1.0
    gap = [p0[k] + u[k] * s - q0[k] - v[k] * t for k in range(3)]
    return math.sqrt(dot(gap, gap))


def test_the_batched_segment_distance_matches_its_scalar_twin_on_seeded_segments():
    rng = np.random.default_rng(18)
    n = 400
    p0, p1, q0, q1 = (rng.normal(size=(n, 3)) for _ in range(4))
    # Some parallel pairs, some points, some touching ends.
    p1[:40] = p0[:40] + (q1[:40] - q0[:40]) * rng.uniform(0.2, 2.0, (40, 1))
    p1[40:60] = p0[40:60]
    q1[60:80] = q0[60:80]
    q0[80:100] = p1[80:100]
    d, s, t = segment_distance(p0, p1, q0, q1)
    want = np.array([_scalar_segment_distance(*(x[i].tolist() for x in (p0, p1, q0, q1))) for i in range(n)])
    np.testing.assert_allclose(d, want, rtol=0, atol=1e-12)
    # The fractions name the closest points: their distance is the one reported.
    gap = p0 + (p1 - p0) * s[:, None] - q0 - (q1 - q0) * t[:, None]
    np.testing.assert_allclose(np.linalg.norm(gap, axis=1), d, rtol=0, atol=1e-12)
    assert np.all((s >= 0) & (s <= 1) & (t >= 0) & (t <= 1))


def test_no_point_pair_on_two_segments_is_closer_than_the_reported_distance():
    rng = np.random.default_rng(7)
    p0, p1, q0, q1 = (rng.normal(size=(30, 3)) for _ in range(4))
    d, _, _ = segment_distance(p0, p1, q0, q1)
    u = np.linspace(0.0, 1.0, 201)
    a = p0[:, None] + (p1 - p0)[:, None] * u[None, :, None]
    b = q0[:, None] + (q1 - q0)[:, None] * u[None, :, None]
    brute = np.linalg.norm(a[:, :, None] - b[:, None, :], axis=-1).min(axis=(1, 2))
    assert np.all(d <= brute + 1e-12)
    assert np.all(brute - d < 0.02)


def test_two_crossing_bones_overlap_by_the_sum_of_their_radii_less_their_distance():
    # Two bones crossing 3 cm apart, one 4 cm and one 2.5 cm thick: 3.5 cm deep.
    depth = capsule_depth([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.04, [0.0, 0.03, -1.0], [0.0, 0.03, 1.0], 0.025)
    assert depth == pytest.approx(0.035, abs=1e-12)
    apart = capsule_depth([-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.04, [0.0, 0.2, -1.0], [0.0, 0.2, 1.0], 0.025)
    assert apart == pytest.approx(-0.135, abs=1e-12)
    chains = chain_depth([[0.0, 0.0, -1.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], [0.05, 0.02],
                         [[0.5, 0.01, -1.0], [0.5, 0.01, 1.0], [0.5, 0.01, 1.0]], [0.03, 0.0])
    assert chains == pytest.approx(0.04, abs=1e-12)


def test_bone_pairs_list_every_pair_of_bones_of_two_different_limbs_of_one_creature_once():
    la, ka, lb, kb = bone_pairs([0, 0, 1, 1, 0, -1], [2, 3, 2, 2, 1, 2])
    got = set(zip(la.tolist(), ka.tolist(), lb.tolist(), kb.tolist()))
    want = {(a, i, b, j) for a, b in ((0, 1), (0, 4), (1, 4), (2, 3))
            for i in range(2 if a == 0 else 3 if a == 1 else 2) for j in range((3, 3, 2, 2, 1)[b])}
    assert got == want and len(la) == len(want)


def test_bone_radii_default_to_the_drawn_taper_and_bad_radii_are_refused():
    joints = [[0.0, 0, 0], [0.5, 0.3, 0], [1.0, -0.5, 0]]
    limb = Limb(1, joints, "left")
    np.testing.assert_allclose(limb.bone_radii, tapered_radii(np.array(joints), DEFAULT_HIP_RADIUS))
    assert limb.bone_radii[0] > limb.bone_radii[1] > DEFAULT_HIP_RADIUS * 0.4
    assert Limb(1, joints, "left", bone_radii=(0.03, 0.02)).bone_radii.tolist() == [0.03, 0.02]
    with pytest.raises(ValueError, match="bone_radii"):
        Limb(1, joints, "left", bone_radii=(0.03,))
    with pytest.raises(ValueError, match="bone_radii"):
        Limb(1, joints, "left", bone_radii=(0.03, -0.01))
    with pytest.raises(TypeError, match="bone_radii"):
        Limb(1, joints, "left", bone_radii=("a", object()))
    spider = reference_creature("spider")
    assert spider.leg_radius == 0.05 and reference_creature("mech_spider").leg_radius > spider.leg_radius


def _crossed_creature() -> CreatureSpec:
    """Two legs on each side whose knees meet in the body's middle plane (mirror images about z = 0)."""
    r = (0.03, 0.02)
    limbs = []
    for side, sx in (("left", 1.0), ("right", -1.0)):
        for name, sz in (("1", 1.0), ("2", -1.0)):
            joints = np.array([[0.2 * sx, 0.0, 0.3 * sz], [0.6 * sx, 0.3, 0.0], [1.0 * sx, -0.5, -0.3 * sz]])
            limbs.append(LimbSpec(f"{side[0].upper()}{name}", side, joints, weight=1.0, bone_radii=r))
    return CreatureSpec("crossed", tuple(limbs), body_weight=1.0, params={"ride_height": 0.5})


def test_a_creature_standing_with_crossed_legs_reports_a_contact_every_tick_as_deep_as_its_pose_says():
    sim = Simulation(Terrain.flat(20.0), dt=1.0 / 60.0)
    body = sim.spawn(_crossed_creature(), x=0.0, z=0.0)
    sim.world.tuning = sim.world.tuning.replace(clearance={"enabled": False})
    sim.run(0.25)
    m = sim.metrics(body)
    w = sim.world
    deepest = 0.0
    for a in range(w.L):
        for b in range(a + 1, w.L):
            for i in range(w.joint_count[a] - 1):
                for j in range(w.joint_count[b] - 1):
                    d = _scalar_segment_distance(*(x.tolist() for x in (w.joints[a, i], w.joints[a, i + 1],
                                                                        w.joints[b, j], w.joints[b, j + 1])))
                    deepest = max(deepest, w.bone_radii[a, i] + w.bone_radii[b, j] - d)
    assert m["limb_contact_ticks"] == m["ticks"] == 15
    assert deepest > 0.02
    assert m["limb_contact_depth_max_m"] == pytest.approx(deepest, abs=1e-9)
    # Every crossed leg is drawn as touching; legs of another creature are never paired with them.
    touching = touching_bones(w.joints, w.bone_radii, bone_pairs(np.zeros(w.L, int), w.joint_count - 1))
    assert touching.any(axis=1).all()
    apart = touching_bones(w.joints, w.bone_radii, bone_pairs(np.arange(w.L), w.joint_count - 1))
    assert not apart.any()


def _walls_and_four_creatures() -> Simulation:
    terrain = Terrain.flat(40.0)
    terrain.add_box((1.5, 0.2, 2.0), (1.0, 0.4, 1.0), untraversable=False)
    terrain.add_box((-1.0, 1.0, 3.0), (2.0, 2.0, 0.4), untraversable=True)
    sim = Simulation(terrain, dt=1.0 / 60.0, seed=3)
    for i, creature in enumerate(["spider", "centipede", "mech_spider", "alien_crab"]):
        body = sim.spawn(creature, x=-3.0 + 2.0 * i, z=-2.0, heading_deg=20.0 * i)
        sim.drive(body, forward=1.0, turn=0.5 - 0.3 * i)
    return sim


def answers_without_and_with_shortcuts(monkeypatch) -> list[tuple[tuple, tuple]]:
    """Make every ``LegClearance.clear`` call answer twice, measuring every step exactly and then with the
    shortcuts (whose answer the tick keeps); the list that fills with both answers of each call."""
    original = LegClearance.clear
    answers: list[tuple[tuple, tuple]] = []

    def both(self, w, idx, b, duration, dest, ok, due=None):
        self.shortcuts = False
        want = original(self, w, idx, b, duration, dest, ok, due)
        self.shortcuts = True
        got = original(self, w, idx, b, duration, dest, ok, due)
        answers.append((want, got))
        return got

    monkeypatch.setattr(LegClearance, "clear", both)
    return answers


@pytest.mark.parametrize("scene", ["walls", "spiders on hills"])
def test_the_leg_clearance_answers_the_same_with_its_shortcuts_as_measuring_every_step_exactly(monkeypatch, scene):
    sim = _walls_and_four_creatures() if scene == "walls" else crowd(8, seed=0)[0]
    answers = answers_without_and_with_shortcuts(monkeypatch)
    sim.run(2.0)
    assert len(answers) > 20
    # Some steps were refused (where the shortcuts stop early) and some taken.
    assert sum(int((~got[1]).sum()) for _, got in answers) > (1 if scene == "walls" else 10)
    assert sum(int(got[1].sum()) for _, got in answers) > 10
    for want, got in answers:
        for a, b in zip(want, got):
            assert a.tobytes() == b.tobytes()


SCENARIOS_APART = ("flat", "hills", "turn", "sprint", "strafe")


@pytest.mark.slow
@pytest.mark.parametrize("scenario", SCENARIOS_APART)
@pytest.mark.parametrize("creature", ["spider", "mech_spider", "alien_crab", "centipede"])
def test_the_reference_creatures_legs_never_touch_walking_turning_strafing_and_sprinting(creature, scenario):
    sim, body = run_scenario(creature, scenario)
    m = sim.metrics(body)
    sim.close()
    assert m["limb_contact_ticks"] == 0, m["limb_contact_depth_max_m"]



def test_the_clearance_foresees_the_body_pitching_with_the_ground_it_walks_onto():
    from ecs_loco.components import Transform
    from ecs_loco.systems.stepping.foresight import bodies_at

    # A spider on rolling hills: the body it foresees half a second on has pitched by as much as the ground's
    # slope along its way changes between under it now and under it then; with tilt_span 0 it keeps its tilt.
    terrain = Terrain.hills(80.0, amplitude=1.5, wavelength=14.0, seed=3)
    sim = Simulation(terrain, seed=0)
    s = sim.spawn("spider", x=0.0, z=-8.0)
    sim.drive(s, forward=1.0)
    sim.run(2.0)
    w = sim.world
    T = w.body[Transform]
    b, t = np.array([0]), np.array([0.5])
    origin, rot = bodies_at(w, b, t)
    h = w.tuning.clearance.tilt_span * w.footprint[0]

    def pitch_of_ground(p):
        ahead = np.array([np.sin(T.yaw[0]), 0.0, np.cos(T.yaw[0])]) * h
        y = [terrain.height_at(q[0], q[2]) for q in (p + ahead, p - ahead)]
        return math.atan((float(y[0]) - float(y[1])) / (2.0 * h))

    change = pitch_of_ground(origin[0]) - pitch_of_ground(T.position[0])
    assert abs(change) > math.radians(0.5)  # the ground's slope does change here
    forward = rot[0][:, 2]
    assert math.asin(forward[1]) == pytest.approx(T.pitch[0] + change, abs=math.radians(0.2))
    sim.set_tuning(clearance={"tilt_span": 0.0})
    _origin, kept = bodies_at(w, b, t)
    assert math.asin(kept[0][1, 2]) == pytest.approx(math.asin(T.rotation[0][1, 2]), abs=1e-12)


def _standing_spider() -> Simulation:
    """A spider one tick after it was spawned at the origin of flat ground 20 m across, stepped at 60 Hz."""
    sim = Simulation(Terrain.flat(20.0), dt=1.0 / 60.0)
    sim.spawn("spider", x=0.0, z=0.0)
    sim.step(1)
    return sim


def test_a_leaning_arc_moves_the_tip_sideways_by_its_lean_per_metre_of_lift_and_lands_on_its_destination():
    from ecs_loco.components import TipConstraint
    from ecs_loco.systems.stepping.swing import advance, lift

    sim = _standing_spider()
    w = sim.world
    tc = w.limb[TipConstraint]
    idx = np.array([0])
    start = tc.position[0].copy()
    dest = (start + [0.0, 0.0, 0.4])[None]
    lift(w, idx, np.array([0.5]), dest, None, np.array([[0.5, 0.0, 0.0]]))
    h = float(tc.arc_height[0])
    for _ in range(15):
        advance(w)
    s = float(tc.progress[0])
    assert s == pytest.approx(0.5)
    up = 4.0 * h * s * (1.0 - s)
    want = start + (dest[0] - start) * s + np.array([0.5 * up, up, 0.0])
    np.testing.assert_allclose(tc.position[0], want, atol=1e-12)
    while not tc.planted[0]:
        advance(w)
    assert np.array_equal(tc.position[0], dest[0]) and not tc.arc_lean[0].any()
    sim.close()


def _step_onto_neighbour(sim: Simulation) -> tuple[np.ndarray, ...]:
    """A standing spider's first leg asked to step onto its nearest neighbour's planted foot, with only that
    candidate (swung as aimed or raised) to try: ``(idx, body, duration, dest, ok)`` for ``LegClearance.clear``."""
    from ecs_loco.components import TipConstraint
    from ecs_loco.systems.stepping.clearance import LegClearance

    sim.set_tuning(clearance={"side_stages": 0, "shorten_steps": 0, "lean_stages": 0})
    w = sim.world
    tc = w.limb[TipConstraint]
    legs = LegClearance()
    legs.refresh(w)
    others = legs.partners[0][legs.partners[0] >= 0]
    nearest = others[np.argmin(np.linalg.norm(tc.position[others] - tc.position[0], axis=1))]
    return (np.array([0]), w.limb_body[[0]], np.array([0.3]), tc.position[[nearest]].copy(), np.array([True]))


def test_a_due_step_into_a_planted_neighbour_waits_until_its_leg_is_strained_then_takes_the_least_overlap():
    from ecs_loco.systems.stepping.clearance import LegClearance

    sim = _standing_spider()
    idx, b, duration, dest, ok = _step_onto_neighbour(sim)
    legs = LegClearance()
    # Not due and not kept waiting: it waits, as always.
    _d, go, _lift, _lean = legs.clear(sim.world, idx, b, duration, dest, ok)
    assert not go[0]
    # Due, its leg standing easy: landing on the other foot would put their bones together, so it still waits.
    _d, go, _lift, _lean = legs.clear(sim.world, idx, b, duration, dest, ok, due=np.array([True]))
    assert not go[0]
    # Due, its leg stretched past the step trigger: waiting would cost it, so it goes with the least overlap.
    sim.set_tuning(stepping={"reach_trigger": 0.05})
    new_dest, go, lift, _lean = legs.clear(sim.world, idx, b, duration, dest, ok, due=np.array([True]))
    assert go[0]
    np.testing.assert_allclose(new_dest, dest)
    assert lift[0] in (1.0, sim.world.tuning.clearance.lift_raise)
    sim.close()


def test_a_due_step_with_a_clear_route_goes_as_before():
    from ecs_loco.components import TipConstraint
    from ecs_loco.systems.stepping.clearance import LegClearance

    sim = _standing_spider()
    w = sim.world
    tc = w.limb[TipConstraint]
    idx, b, duration = np.array([0]), w.limb_body[[0]], np.array([0.3])
    # A short step straight ahead of the body, away from every other leg.
    dest = tc.position[[0]] + np.array([[0.0, 0.0, 0.1]])
    for due in (None, np.array([True])):
        new_dest, go, lift, lean = LegClearance().clear(w, idx, b, duration, dest, np.array([True]), due=due)
        assert go[0] and lift[0] == 1.0 and not lean.any()
        np.testing.assert_allclose(new_dest, dest)
    sim.close()



def test_the_clearance_search_plan_tries_every_candidate_and_route_once_and_is_kept_per_tuning_record():
    tuning = ClearanceTuning()
    clearance = LegClearance()
    plan = clearance.plan(tuning)
    assert clearance.plan(tuning) is plan
    cands = candidate_order(tuning)
    tried = [(float(st.fraction[c]), int(st.sideways[c]), int(m))
             for st in plan.stages for c, m in zip(st.entry_candidate, st.entry_route)]
    routes = 2 + 2 * tuning.lean_stages
    assert len(tried) == len(set(tried)) == len(cands) * routes
    assert tried[0] == (1.0, 0, 0)  # the step as aimed, swung at the step height, first
    assert plan.moments[plan.landing] == 1.0 and plan.moving[plan.landing] == 1.0
    other = clearance.plan(replace(tuning, lean_stages=0))
    assert other is not plan and not other.forced
    clearance.shortcuts = False
    assert len(clearance.plan(tuning).waves) == 1


def test_a_planted_leg_counts_as_strained_exactly_where_the_step_trigger_lifts_it_whatever_its_target():
    from ecs_loco.components import TipConstraint
    from ecs_loco.core.trigger import step_trigger

    sim = _standing_spider()
    w = sim.world
    rows = np.arange(w.L)
    foot = w.limb[TipConstraint].position
    seen = []
    for stepping in ({}, {"reach_trigger": 0.05}, {"fold_trigger": 1.0}):
        sim.set_tuning(stepping=stepping)
        t = w.tuning.stepping
        strained = LegClearance._strained(w, rows)
        # A target far off would trigger by distance: the strain is the trigger with the target underfoot.
        _d, stretch, want = step_trigger(foot, foot, w.poses.hips(), w.reach, w.min_reach, np.zeros(w.L), t.fold_trigger,
                                         t.reach_trigger)
        np.testing.assert_array_equal(strained, want)
        seen.append(int(strained.sum()))
    # Standing easy none is strained; stretched past a tiny trigger, or folded within the whole span, all are.
    assert seen == [0, w.L, w.L]
    sim.close()


def test_a_strained_leg_whose_step_meets_a_planted_neighbour_marks_it_to_go_first(monkeypatch):
    import ecs_loco.systems.stepping.gate as gate
    from ecs_loco.components import TipConstraint
    from ecs_loco.systems.stepping.trigger import OVERSTRETCH_CLAIM

    sim = _standing_spider()
    w = sim.world
    tc = w.limb[TipConstraint]
    idx, b, duration, dest, ok = _step_onto_neighbour(sim)
    nearest = int(np.argmin(np.linalg.norm(tc.position - dest[0], axis=1)))
    # Not strained: it waits and marks nothing, even when due.
    _d, go, _lift, _lean = LegClearance().clear(w, idx, b, duration, dest, ok, due=np.array([True]))
    assert not go[0] and not tc.blocking.any()
    # Strained, neither due nor kept waiting long: it waits, and the leg in its way (the one whose foot it would
    # land on) is marked to go first.
    sim.set_tuning(stepping={"reach_trigger": 0.05})
    _d, go, _lift, _lean = LegClearance().clear(w, idx, b, duration, dest, ok)
    assert not go[0]
    assert np.flatnonzero(tc.blocking).tolist() == [nearest]
    # In the lift-off queue the marked leg's claim is above any over-stretched leg's (OVERSTRETCH_CLAIM plus
    # its stretch, at most a little over 1).
    cand = np.zeros(w.L, bool)
    cand[[nearest]] = True
    seen = {}

    def spy(w_, cand_, claims):
        seen["claims"] = claims.copy()
        return np.zeros(w_.L, bool)

    monkeypatch.setattr(gate, "outranked", spy)
    gate.lift_queue(w, None, cand, cand, tc.planted.copy(), np.zeros(w.L), np.full(w.L, 0.5), np.ones(w.L),
                    np.ones(w.L), np.array([nearest]), np.array([0.3]), dest, w.poses.hips())
    assert seen["claims"][nearest] > OVERSTRETCH_CLAIM + 1.5
    sim.close()
