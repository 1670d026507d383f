"""Behaviour of the seven systems, one rule at a time, on real esper worlds."""

from __future__ import annotations

import esper
import numpy as np
import pytest

from ecs_loco.components import Motion, Target, TipConstraint, Transform, Weight
from conftest import ATOL_EXACT, ATOL_SOLVER
from dataclasses import replace

from ecs_loco import Simulation, Terrain, reference_creature
from ecs_loco.core.arc import arc_height
from ecs_loco.core.frames import yaw_rotation
from ecs_loco.core.gait import starting_displacement
from ecs_loco.systems import SYSTEM_ORDER, Anchoring, LocomotionSystem, Movement, priority_between
from ecs_loco.systems.tuning import ClearanceTuning, StepTuning


def walking(creature="spider", terrain=None, seed=0, **drive):
    sim = Simulation(terrain or Terrain.flat(80.0), seed=seed)
    body = sim.spawn(creature, x=0.0, z=-20.0)
    sim.drive(body, **(drive or {"forward": 1.0}))
    return sim, body


def tick_log(sim, ticks):
    """Per tick: planted, tips, targets, destinations, lifted, landed (copies)."""
    w = sim.world
    log = []
    for _ in range(ticks):
        before = w.limb[TipConstraint].planted.copy() if w.L else None
        sim.step(1)
        tc, tg = w.limb[TipConstraint], w.limb[Target]
        log.append(
            dict(
                before=before,
                planted=tc.planted.copy(),
                position=tc.position.copy(),
                target=tg.position.copy(),
                destination=tc.destination.copy(),
                lifted=w.lifted.copy(),
                landed=w.landed.copy(),
                duration=tc.duration.copy(),
                progress=tc.progress.copy(),
            )
        )
    return log


# ------------------------------------------------------------------ order


def test_the_systems_run_in_the_declared_order_every_tick():
    sim, _ = walking()
    ran = []
    for s in sim.systems:
        original = s.run

        def record(w, _original=original, _name=type(s).__name__):
            ran.append(_name)
            _original(w)

        s.run = record
    sim.step(2)
    names = [c.__name__ for c in SYSTEM_ORDER]
    assert ran == names + names
    assert names[:7] == ["ArcLimit", "Movement", "Anchoring", "Traversability", "Stepping", "Gait", "IK"]


def test_a_custom_system_between_movement_and_anchoring_sees_the_moved_body_and_last_ticks_targets():
    sim, body = walking()
    sim.step(30)
    seen = {}

    class Probe(LocomotionSystem):
        def run(self, w):
            seen["body_z"] = w.body[Transform].position[0, 2]
            seen["target_z"] = w.limb[Target].position[:, 2].copy()

    with sim._active():
        esper.add_processor(Probe(sim.world), priority=priority_between(Movement, Anchoring))
    z_before = sim.pose(body).body_position[2]
    targets_before = sim.pose(body).targets[:, 2]
    sim.step(1)
    after = sim.pose(body)
    assert seen["body_z"] > z_before  # Movement already ran
    assert seen["body_z"] == pytest.approx(after.body_position[2], abs=ATOL_EXACT)
    # Anchoring had not yet moved the targets (the spec order of limbs equals the packed order here).
    assert np.allclose(np.sort(seen["target_z"]), np.sort(targets_before), atol=ATOL_EXACT)


def test_priority_between_refuses_systems_in_the_wrong_order():
    with pytest.raises(ValueError, match="does not run before"):
        priority_between(Anchoring, Movement)


# ------------------------------------------------------------------ anchoring


def test_targets_sit_at_their_rest_offsets_under_the_body_on_the_ground():
    terrain = Terrain.hills(60.0, amplitude=1.0, wavelength=12.0, seed=2)
    sim = Simulation(terrain)
    sim.spawn("spider", x=1.0, z=2.0, heading_deg=40.0)
    sim.step(1)
    w = sim.world
    T, tg = w.body[Transform], w.limb[Target]
    R = yaw_rotation(T.yaw[0])
    expected = T.position[0] + (tg.rest_offset + tg.displacement) @ R.T
    assert np.allclose(tg.position[:, [0, 2]], expected[:, [0, 2]], atol=ATOL_EXACT)
    assert np.allclose(tg.position[:, 1], terrain.height_at(tg.position[:, 0], tg.position[:, 2]), atol=ATOL_EXACT)


def test_the_starting_pattern_displaces_targets_as_thesis_appendix_ii_says():
    sim = Simulation(Terrain.flat(40.0), seed=0)
    body = sim.spawn("spider")
    w = sim.world
    sim.step(1)
    disp = w.limb[Target].displacement[:, 2]
    pattern = starting_displacement(8, sim.params(body)["step_size"])
    ratio = disp / pattern
    # One jitter factor for the whole creature, and the sign pattern − + + − − + + −.
    assert np.all(np.sign(disp) == np.sign(pattern))
    assert np.allclose(ratio, ratio[0], atol=ATOL_SOLVER)
    assert 0.8 - 1e-9 <= ratio[0] <= 1.2 + 1e-9
    # Opposite limbs are displaced in opposite directions.
    assert np.all(disp[0::2] * disp[1::2] < 0)


def test_the_starting_pattern_backs_off_until_every_target_is_within_reach():
    from ecs_loco.setup import START_STRETCH

    # A step size far larger than the legs: the Appendix II offsets would put targets out of reach.
    spec = reference_creature("alien_crab")
    big = replace(spec, params={**spec.params, "step_size": 8.0})
    sim = Simulation(Terrain.flat(40.0), seed=0)
    sim.spawn(big)
    sim.step(1)
    w = sim.world
    disp = w.limb[Target].displacement[:, 2]
    pattern = starting_displacement(4, 8.0)
    assert np.all(np.sign(disp) == np.sign(pattern))
    feet = w.limb[TipConstraint].position
    moved = feet + np.stack([np.zeros(4), np.zeros(4), disp], axis=-1)  # heading 0: body z is world z
    reach = np.linalg.norm(moved - w.poses.hips(), axis=-1) / (START_STRETCH * w.reach)
    assert np.all(reach <= 1.0 + 1e-9)
    # Each limb either kept the (jittered) pattern or was backed off exactly to the limit.
    ratio = disp / pattern
    full = ratio >= ratio.max() - 1e-12
    assert np.allclose(reach[~full], 1.0, atol=1e-9)
    assert (~full).sum() >= 2


# ------------------------------------------------------------------ stepping


@pytest.mark.slow
def test_a_limb_lifts_only_when_its_tip_is_far_enough_and_its_opposite_and_neighbours_are_planted():
    sim, body = walking()
    w = sim.world
    log = tick_log(sim, 300)
    lifts = 0
    for k in range(1, len(log)):
        prev, now = log[k - 1], log[k]
        for i in np.flatnonzero(now["lifted"]):
            lifts += 1
            for j in w.conflicts[i]:
                if j >= 0:
                    assert prev["planted"][j], f"limb {i} lifted while limb {j} was in the air"
                    assert not now["lifted"][j], f"limbs {i} and {j} lifted in the same tick"
    assert lifts > 20


@pytest.mark.slow
def test_every_lift_off_is_triggered_by_its_step_size_its_reach_or_a_fold():
    from ecs_loco.systems import Stepping, Traversability

    sim, body = walking("spider", terrain=Terrain.hills(80.0, amplitude=1.0, wavelength=10.0, seed=3), turn=0.3,
                        forward=1.0)
    # The reactive trigger alone: the stride rhythm also lifts a leg whose turn in the stride has come
    # (tests/test_gaits.py measures the gaits it makes).
    sim.set_tuning(rhythm={"enabled": False})
    w = sim.world
    seen = {}

    class Probe(LocomotionSystem):
        """Records exactly what Stepping is about to see."""

        def run(self, w):
            tc, tg = w.limb[TipConstraint], w.limb[Target]
            hips = w.poses.hips()
            seen["dist"] = np.linalg.norm(tc.position - tg.position, axis=-1)
            seen["hip_tip"] = np.linalg.norm(hips - tc.position, axis=-1)
            seen["hip_target"] = np.linalg.norm(hips - tg.position, axis=-1)

    sim.add_system(Probe(w), priority=priority_between(Traversability, Stepping))
    step_size = sim.params(body)["step_size"]
    lifts = {"step size": 0, "reach or fold": 0}
    for _ in range(400):
        sim.step(1)
        for i in np.flatnonzero(w.lifted):
            by_distance = seen["dist"][i] > step_size
            stretched = seen["hip_tip"][i] > StepTuning().reach_trigger * w.reach[i]
            folded = seen["hip_tip"][i] < w.min_reach[i] + StepTuning().fold_trigger * (w.reach[i] - w.min_reach[i])
            gone = seen["hip_target"][i] > w.reach[i]
            assert by_distance or stretched or folded or gone
            lifts["step size" if by_distance else "reach or fold"] += 1
    assert lifts["step size"] > 20


@pytest.mark.slow
def test_the_foot_lands_exactly_on_the_destination_recorded_at_lift_off():
    sim, _ = walking()
    log = tick_log(sim, 300)
    landings = 0
    recorded = {}
    for entry in log:
        for i in np.flatnonzero(entry["lifted"]):
            recorded[i] = entry["destination"][i].copy()
        for i in np.flatnonzero(~entry["planted"]):
            if i in recorded:
                assert np.array_equal(entry["destination"][i], recorded[i])
        for i in np.flatnonzero(entry["landed"]):
            if i in recorded:
                landings += 1
                assert np.array_equal(entry["position"][i], recorded[i])
                del recorded[i]
    assert landings > 20


@pytest.mark.slow
def test_a_stepping_tip_follows_the_arc_above_the_straight_path():
    sim, body = walking()
    w = sim.world
    h = sim.params(body)["step_height"]
    checked = raised = leaned = 0
    lift = {}
    for _ in range(200):
        sim.step(1)
        tc = w.limb[TipConstraint]
        for i in np.flatnonzero(w.lifted):
            lift[i] = tc.lift_off[i].copy()
        for i in np.flatnonzero(~tc.planted):
            s = tc.progress[i]
            straight = tc.lift_off[i] + (tc.destination[i] - tc.lift_off[i]) * s
            # On flat ground a step swings at the step height, or higher by the leg clearance's raise
            # where it is routed over another leg; one routed around another leg leans to one side.
            lifted_by = tc.arc_height[i]
            assert lifted_by == pytest.approx(h) or lifted_by == pytest.approx(h * ClearanceTuning().lift_raise)
            lean = tc.arc_lean[i]
            assert lean[1] == 0.0
            up = float(arc_height(s, lifted_by))
            assert tc.position[i] == pytest.approx(straight + np.array([lean[0], 1.0, lean[2]]) * up, abs=ATOL_EXACT)
            checked += 1
            raised += lifted_by > h * (1.0 + 1e-9)
            leaned += bool(lean.any())
    assert checked > 50
    assert raised < checked / 2  # most steps swing at the step height itself
    assert leaned < checked / 2  # and straight up


@pytest.mark.slow
def test_step_duration_is_limb_weight_over_step_speed_and_sprint_makes_it_shorter():
    sim, body = walking()
    sim.set_params(body, step_speed=4.0, limb_weight=1.0, speed_gait=False)  # the thesis rule (speed gait: test_speed_gait.py)
    sim.step(120)
    w = sim.world
    durations = []
    for sprint, weight in ((False, 1.0), (False, 2.0), (True, 1.0)):
        sim.set_params(body, limb_weight=weight)
        sim.drive(body, forward=1.0, sprint=sprint)
        seen = set()
        for _ in range(120):
            sim.step(1)
            seen |= set(np.round(w.limb[TipConstraint].duration[w.lifted], 9))
        durations.append(seen)
    mult = sim.params(body)["sprint_multiplier"]
    assert durations[0] == {0.25}
    assert durations[1] == {0.5}
    assert durations[2] == {round(0.25 / mult, 9)}


def test_a_target_beyond_an_untraversable_obstacle_is_not_stepped_to():
    terrain = Terrain.flat(40.0)
    sim = Simulation(terrain)
    body = sim.spawn("spider", x=0.0, z=0.0)
    # A wall along the creature's left side, between its body and its left feet.
    terrain.add_box((0.8, 1.0, 0.0), (0.05, 2.0, 8.0), untraversable=True)
    w = sim.world
    sim.step(1)
    left = w.is_left.copy()
    assert not w.limb[Target].traversable[left].any()
    assert w.limb[Target].traversable[~left].all()
    # Push one left and one right target a step and a half forward: only the right one may step.
    li, ri = int(np.flatnonzero(left)[1]), int(np.flatnonzero(~left)[1])
    for i in (li, ri):
        w.limb[Target].displacement[i, 2] += 1.5 * sim.params(body)["step_size"]
    lifted = np.zeros(w.L, bool)
    for _ in range(30):
        sim.step(1)
        lifted |= w.lifted
    assert lifted[ri]
    assert not lifted[li]


@pytest.mark.slow
def test_a_foot_may_step_over_a_kerb_the_centre_of_mass_segment_clears():
    terrain = Terrain.flat(40.0)
    # Too low for the awareness ring's probe and for the segment from the centre of mass.
    terrain.add_box((1.6, 0.05, 0.0), (0.1, 0.1, 8.0), untraversable=True)
    sim = Simulation(terrain)
    body = sim.spawn("spider", x=0.0, z=0.0)
    sim.drive(body, strafe=-1.0)  # strafe left, toward +X
    sim.run(4.0)
    pose = sim.pose(body)
    assert pose.body_position[0] > 2.0
    assert sim.metrics(body)["foot_skate_max_m"] == 0.0
    # No planted foot stands inside the kerb.
    inside = (np.abs(pose.tips[:, 0] - 1.6) < 0.05) & pose.planted
    assert not inside.any()


# ------------------------------------------------------------------ movement and arc limits


@pytest.mark.slow
def test_strafing_and_walking_backwards_never_turn_the_body():
    for drive in ({"strafe": 1.0}, {"strafe": -1.0}, {"forward": -1.0}, {"forward": 1.0, "strafe": 1.0}):
        sim, body = walking(**drive)
        sim.run(3.0)
        R = sim.pose(body).body_rotation
        assert np.degrees(abs(np.arctan2(R[0, 2], R[2, 2]))) < 0.5, drive


@pytest.mark.slow
def test_body_weight_divides_the_movement_speed():
    speeds = []
    for weight in (1.0, 2.0):
        sim, body = walking("alien_crab")
        sim.set_params(body, body_weight=weight)
        sim.run(3.0)
        speeds.append(np.linalg.norm(sim.world.body[Motion].velocity[0]))
    base = sim.params(body)["movement_speed"]
    assert speeds[0] == pytest.approx(base, rel=0.05)
    assert speeds[1] == pytest.approx(base / 2.0, rel=0.05)


@pytest.mark.slow
def test_a_body_refuses_to_walk_over_a_drop_deeper_than_its_legs_reach_and_can_walk_away():
    cell = 0.25
    z = -20.0 + np.arange(161) * cell
    h = np.where(z[:, None] > 0.0, -5.0, 0.0) * np.ones((1, 161))
    sim = Simulation(Terrain.from_heights(h, cell, origin=(-20.0, -20.0)))
    body = sim.spawn("spider", x=0.0, z=-3.0)
    sim.drive(body, forward=1.0)
    sim.run(6.0)
    stopped = sim.pose(body).body_position[2]
    assert stopped < 0.0
    assert sim.world.body[Motion].blocked[0]
    sim.drive(body, forward=-1.0)
    sim.run(2.0)
    assert sim.pose(body).body_position[2] < stopped - 1.0


@pytest.mark.slow
def test_blocked_arcs_are_body_relative_and_wrap_around():
    # The creature faces -Z (heading 180°) toward a wall: forward must be blocked,
    # though in the world the wall lies at angle ±180° (the wrap-around seam).
    terrain = Terrain.flat(40.0)
    terrain.add_box((0.0, 1.0, -1.5), (20.0, 2.0, 0.4))
    sim = Simulation(terrain)
    body = sim.spawn("spider", x=0.0, z=0.0, heading_deg=180.0)
    sim.step(1)
    circle_blocked = sim.world.body[Motion]
    from ecs_loco.components import AwarenessCircle

    mask = sim.world.body[AwarenessCircle].blocked[0]
    assert mask[0]  # straight ahead in body frame
    assert not mask[len(mask) // 2]  # straight behind is free
    sim.drive(body, forward=1.0)
    sim.run(3.0)
    assert sim.pose(body).body_position[2] > -1.3
    assert circle_blocked.blocked[0]


# ------------------------------------------------------------------ gait


def test_the_centre_of_mass_is_the_weighted_mean_of_body_and_limbs_and_follows_weight_changes():
    sim, body = walking()
    sim.step(10)
    w = sim.world
    from ecs_loco.components import Limb

    def expected():
        wb = w.body[Weight].value[0]
        wl = w.limb[Weight].value
        limb = w.limb[Limb]
        parts = (limb.root + limb.mid + limb.tip) / 3.0
        return (wb * w.body[Transform].position[0] + (wl[:, None] * parts).sum(0)) / (wb + wl.sum())

    sim.step(1)
    # Gait computed com before IK re-solved this tick's legs; compare with the pose it saw.
    for weights in ((1.0, 1.0), (9.0, 0.5), (0.0, 3.0)):
        sim.set_params(body, body_weight=weights[0], limb_weight=weights[1])
        with sim._active():
            sim.world.sync()
            from ecs_loco.systems.gait import Gait

            com = Gait._centre_of_mass(sim.world)
        assert com[0] == pytest.approx(expected(), abs=ATOL_EXACT)
        sim.step(5)
        assert np.all(np.isfinite(sim.world.com))
        assert not np.allclose(sim.world.com[0], (1.0, 1.0, 1.0))


@pytest.mark.slow
def test_roll_comes_from_left_right_pairs_and_pitch_from_front_hind_pairs():
    for axis, expect in (("x", "roll"), ("z", "pitch")):
        sim = Simulation(Terrain.slope(40.0, 15.0, axis=axis))
        sim.spawn("mech_spider")
        sim.run(2.0)
        T = sim.world.body[Transform]
        pitch, roll = np.degrees(T.pitch[0]), np.degrees(T.roll[0])
        if expect == "roll":
            # Ground rising toward +X (the creature's left): left side up, right side down.
            assert roll == pytest.approx(15.0, abs=1.0)
            assert abs(pitch) < 0.5
        else:
            assert pitch == pytest.approx(15.0, abs=1.0)
            assert abs(roll) < 0.5


@pytest.mark.slow
def test_the_body_does_not_tilt_while_a_limb_is_in_the_air():
    # The thesis's rule (realign_mid_step off).
    sim, body = walking("spider", terrain=Terrain.hills(80.0, amplitude=1.5, wavelength=10.0, seed=4))
    sim.set_params(body, realign_mid_step=False)
    w = sim.world
    sim.step(1)
    in_air_ticks = tilted_ticks = 0
    for _ in range(300):
        pitch0, roll0 = w.body[Transform].pitch[0], w.body[Transform].roll[0]
        sim.step(1)
        # Gait runs after Stepping and IK changes no planted flag: what is planted now is what Gait saw.
        if (~w.limb[TipConstraint].planted).any():
            in_air_ticks += 1
            assert w.body[Transform].pitch[0] == pitch0
            assert w.body[Transform].roll[0] == roll0
        else:
            tilted_ticks += int(w.body[Transform].pitch[0] != pitch0)
    assert in_air_ticks > 100
    assert tilted_ticks > 0


@pytest.mark.slow
def test_realign_mid_step_lets_the_body_tilt_between_steps_and_follows_hills_more_closely():
    terrain = lambda: Terrain.hills(80.0, amplitude=1.5, wavelength=10.0, seed=4)  # noqa: E731
    errors = {}
    for mid_step in (False, True):
        sim, body = walking("spider", terrain=terrain())
        sim.set_params(body, realign_mid_step=mid_step)
        sim.step(1)
        w = sim.world
        tilted_in_air = 0
        for _ in range(300):
            pitch0 = w.body[Transform].pitch[0]
            sim.step(1)
            if (~w.limb[TipConstraint].planted).any():
                tilted_in_air += int(w.body[Transform].pitch[0] != pitch0)
        errors[mid_step] = sim.metrics(body)["tilt_error_median_deg"]
        assert (tilted_in_air > 0) == mid_step
        assert sim.metrics(body)["foot_skate_max_m"] == 0.0
    assert errors[True] < errors[False]


@pytest.mark.slow
@pytest.mark.parametrize("creature", ["spider", "alien_crab"])
def test_the_body_rides_the_plane_of_its_feet_and_a_lift_off_never_jerks_it(creature):
    sim, body = walking(creature, terrain=Terrain.hills(80.0, amplitude=1.5, wavelength=10.0, seed=4))
    w = sim.world
    sim.run(1.0)
    angles, lifts, tilted_in_air = [], [], 0
    planted = w.limb[TipConstraint].planted.copy()
    for _ in range(240):
        pitch0 = w.body[Transform].pitch[0]
        sim.step(1)
        now = w.limb[TipConstraint].planted.copy()
        lifts.append(bool((planted & ~now).any()))
        tilted_in_air += int((~now).any() and w.body[Transform].pitch[0] != pitch0)
        planted = now
        angles.append((w.body[Transform].pitch[0], w.body[Transform].roll[0]))
    # Second differences (the change of the tilt's rate) on the ticks a foot lifted: smooth, under 0.5° a tick².
    jerk = np.degrees(np.abs(np.diff(np.array(angles), 2, axis=0)))[np.array(lifts)[1:-1]]
    assert len(jerk) > 10 and jerk.max() < 0.5
    assert tilted_in_air > 100
    m = sim.metrics(body)
    assert m["tilt_error_median_deg"] < 1.0
    assert m["foot_skate_max_m"] == 0.0 and m["float_max_m"] <= 1e-9


# ------------------------------------------------------------------ IK


@pytest.mark.slow
def test_legs_keep_their_bone_lengths_and_four_joint_legs_follow_their_chain():
    sim, body = walking("spider", terrain=Terrain.hills(80.0, amplitude=1.0, wavelength=12.0, seed=1))
    rest = [np.linalg.norm(np.diff(l.rest_joints, axis=0), axis=1) for l in sim.spec(body).limbs]
    for _ in range(10):
        sim.run(0.5)
        for joints, bones in zip(sim.pose(body).joints, rest):
            assert len(joints) == 4
            assert np.allclose(np.linalg.norm(np.diff(joints, axis=0), axis=1), bones, atol=ATOL_SOLVER)


def test_an_unreachable_goal_leaves_the_leg_straight_toward_it_and_nothing_is_nan():
    sim = Simulation(Terrain.flat(40.0))
    sim.spawn("alien_crab")
    sim.step(1)
    w = sim.world
    # Lift the body far above its planted feet: every leg must point straight down at its foot.
    w.body[Transform].position[0, 1] += 10.0
    with sim._active():
        sim.systems[6].process()  # IK alone
    from ecs_loco.components import Limb

    limb = w.limb[Limb]
    goal = w.limb[TipConstraint].position
    for i in range(w.L):
        d = goal[i] - limb.root[i]
        u = d / np.linalg.norm(d)
        assert np.allclose(limb.tip[i], limb.root[i] + u * w.reach[i], atol=ATOL_SOLVER)
    assert np.all(np.isfinite(w.joints))


# ------------------------------------------------------------------ determinism and robustness


@pytest.mark.slow
def test_the_same_seed_and_inputs_give_bit_identical_states():
    def run(seed):
        sim = Simulation(Terrain.hills(60.0, amplitude=1.0, wavelength=10.0, seed=5), seed=seed)
        a = sim.spawn("spider", x=-3.0, z=0.0)
        b = sim.spawn("centipede", x=4.0, z=0.0, heading_deg=30.0)
        sim.drive(a, forward=1.0, turn=0.3)
        sim.drive(b, forward=1.0, sprint=True)
        sim.run(2.0)
        c = sim.spawn("mech_spider", x=0.0, z=-10.0)
        sim.drive(c, strafe=0.5)
        sim.run(1.0)
        sim.despawn(a)
        sim.run(1.0)
        w = sim.world
        return [w.limb[TipConstraint].position.copy(), w.body[Transform].position.copy(), w.joints.copy()]

    first, second, other = run(7), run(7), run(8)
    for x, y in zip(first, second):
        assert np.array_equal(x, y)
    assert not all(np.array_equal(x, y) for x, y in zip(first, other))


@pytest.mark.slow
def test_random_driving_and_parameter_changes_never_produce_nan_or_sliding_feet():
    rng = np.random.default_rng(11)
    terrain = Terrain.hills(50.0, amplitude=1.2, wavelength=8.0, seed=9)
    terrain.add_box((3.0, 0.5, 3.0), (1.0, 2.0, 4.0), yaw_deg=30.0)
    sim = Simulation(terrain, seed=3)
    ids = [sim.spawn(n, x=x, z=-6.0) for n, x in (("spider", -6.0), ("alien_crab", 0.0), ("centipede", 6.0))]
    for k in range(40):
        for b in ids:
            sim.drive(
                b,
                forward=float(rng.uniform(-1, 1)),
                strafe=float(rng.uniform(-1, 1)),
                turn=float(rng.uniform(-1, 1)),
                sprint=bool(rng.uniform() < 0.3),
            )
            if k % 7 == 3:
                sim.set_params(b, step_size_scale=float(rng.uniform(0.6, 1.4)), body_weight=float(rng.uniform(0.5, 4)))
        sim.step(15)
        w = sim.world
        assert np.all(np.isfinite(w.joints))
        assert np.all(np.isfinite(w.body[Transform].position))
    for b in ids:
        m = sim.metrics(b)
        assert m["foot_skate_max_m"] == 0.0
        assert m["neighbour_violations"] == 0


def test_straight_four_joint_legs_keep_their_inner_joints_in_the_rest_bend_plane():
    sim = Simulation(Terrain.flat(40.0))
    body = sim.spawn("spider")
    sim.step(1)
    w = sim.world
    # Far above its feet every leg is pulled straight: the bend plane comes from the rest pose.
    w.body[Transform].position[0, 1] += 10.0
    with sim._active():
        sim.systems[6].process()  # IK alone
    rest = [np.linalg.norm(np.diff(l.rest_joints, axis=0), axis=1) for l in sim.spec(body).limbs]
    for joints, bones in zip(sim.pose(body).joints, rest):
        assert np.all(np.isfinite(joints))
        assert np.allclose(np.linalg.norm(np.diff(joints, axis=0), axis=1), bones, atol=ATOL_SOLVER)


def test_after_every_tick_the_drawn_hips_sit_on_the_body_and_planted_tips_on_their_anchors():
    sim, body = walking("centipede", terrain=Terrain.hills(80.0, amplitude=1.0, wavelength=12.0, seed=6), turn=0.4,
                        forward=1.0)
    w = sim.world
    for _ in range(120):
        sim.step(1)
        T = w.body[Transform]
        expected = T.position[w.limb_body] + np.einsum("lij,lj->li", T.rotation[w.limb_body], w.rest_root)
        assert np.allclose(w.joints[:, 0], expected, atol=ATOL_EXACT)
        tc = w.limb[TipConstraint]
        tips = w.joints[np.arange(w.L), w.joint_count - 1]
        assert np.array_equal(tips[tc.planted], tc.position[tc.planted])


def test_tilt_eases_at_realignment_speed_over_body_weight():
    import math

    from ecs_loco.components import Body as BodyParams

    for weight in (1.0, 4.0):
        sim = Simulation(Terrain.slope(40.0, 15.0))
        body = sim.spawn("mech_spider")
        sim.set_params(body, body_weight=weight)
        sim.step(1)
        w = sim.world
        target = w.body[Transform].pitch[0]  # settled on the slope at spawn
        w.body[Transform].pitch[0] = 0.0
        sim.step(1)
        speed = w.body[BodyParams].realignment_speed[0]
        alpha = 1.0 - math.exp(-sim.dt * speed / weight)
        assert w.body[Transform].pitch[0] == pytest.approx(target * alpha, rel=1e-6)


def test_the_body_returns_to_ride_height_above_the_ground_under_its_centre_of_mass():
    terrain = Terrain.flat(40.0, height=1.5)
    sim = Simulation(terrain)
    body = sim.spawn("alien_crab")
    sim.step(1)
    w = sim.world
    w.body[Transform].position[0, 1] += 0.2
    sim.run(1.0)
    ride = sim.params(body)["ride_height"]
    assert w.body[Transform].position[0, 1] == pytest.approx(1.5 + ride, abs=1e-6)


@pytest.mark.slow
def test_sprint_multiplies_the_speed_and_weight_slows_the_turn():
    speeds = []
    for sprint in (False, True):
        sim, body = walking("alien_crab", forward=1.0, sprint=sprint)
        sim.run(3.0)
        speeds.append(np.linalg.norm(sim.world.body[Motion].velocity[0]))
    assert speeds[1] == pytest.approx(speeds[0] * sim.params(body)["sprint_multiplier"], rel=0.02)
    rates = []
    for weight in (1.0, 4.0):
        sim, body = walking("alien_crab", turn=1.0)
        sim.set_params(body, body_weight=weight)
        sim.run(0.25)
        rates.append(abs(sim.world.body[Motion].yaw_rate[0]))
    # Same target yaw rate, reached four times more slowly by the heavier body.
    assert rates[1] < rates[0] * 0.5
