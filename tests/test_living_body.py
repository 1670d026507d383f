"""The whole skeleton of an imported rig: bone and skinning matrices, the living body, layered clips.

Rigs built in code (tests/rigs.py) and, where present, the shared Fox.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import ecs_loco
from ecs_loco import Simulation, Terrain
from ecs_loco.core.secondary import axis_rotations
from ecs_loco.gltf.reader import read_model, world_matrices
from ecs_loco.gltf.rig import RigAnimation
from ecs_loco.rig_pose import BodyPlan
from tests import rigs
from tests.test_gltf_import import _model

ATOL_EXACT = 1e-9


@pytest.fixture(scope="module")
def quad(tmp_path_factory):
    path = rigs.write_rig(tmp_path_factory.mktemp("living") / "quad.glb", rigs.quadruped(bones=3))
    return path, ecs_loco.load_gltf(path)


def _fox():
    path = _model("fox/Fox.glb")
    return path, ecs_loco.load_gltf(path, scale=0.01)


def _placement(sim, c):
    pose = sim.pose(c)
    P = np.eye(4)
    P[:3, :3], P[:3, 3] = pose.body_rotation, pose.body_position
    return P


def _rel_angles(sim, c, M, j):
    """Yaw and pitch (degrees) of joint ``j`` turned from its bind orientation, in the body's frame."""
    rig = sim.spec(c).rig
    R = sim.pose(c).body_rotation
    f = R.T @ M[j, :3, :3] @ rig.bind[j, :3, :3].T @ [0.0, 0.0, 1.0]
    return math.degrees(math.atan2(f[0], f[2])), math.degrees(math.asin(np.clip(f[1], -1, 1)))


def _local(M, parents, j):
    return np.linalg.inv(M[parents[j]]) @ M[j]


def _angle(A, B):
    return float(np.degrees(np.arccos(np.clip((np.trace(A.T @ B) - 1) / 2, -1, 1))))


# ---------------------------------------------------------------------- bone and skinning matrices


@pytest.mark.parametrize("which", ["quad", "fox"])
def test_in_the_bind_pose_bone_matrices_are_the_files_own_joint_matrices_placed_on_the_body(quad, which):
    path, spec = quad if which == "quad" else _fox()
    scale = 1.0 if which == "quad" else 0.01
    sim = Simulation(Terrain.flat(20.0))
    c = sim.spawn(spec, x=1.0, z=-2.0, heading_deg=30.0)
    M = sim.bone_matrices(c)
    rig = spec.rig
    assert M.shape == (rig.joint_count, 4, 4) and M.dtype == np.float64
    model = read_model(path)
    W = world_matrices(model, model.local)[model.joints]
    W[:, :3, 3] *= scale
    origin = W[rig.body_joint, :3, 3] - rig.bind[rig.body_joint, :3, 3]
    W[:, :3, 3] -= origin
    legs = {int(q) for m in rig.limb_joints.values() for q in m if q >= 0}
    others = [j for j in range(rig.joint_count) if j not in legs]
    P = _placement(sim, c)
    # Standing, every bone that is not a leg is where the file puts it, carried by the body.
    np.testing.assert_allclose(M[others], P[None] @ W[others], atol=1e-6)
    # Legs sit on their solved joints, rigid (rotation, no scale).
    pose = sim.pose(c)
    for li, limb in enumerate(spec.limbs):
        for k, q in enumerate(rig.limb_joints[limb.name]):
            if q >= 0:
                np.testing.assert_allclose(M[q, :3, 3], pose.joints[li][k], atol=ATOL_EXACT)
                np.testing.assert_allclose(M[q, :3, :3] @ M[q, :3, :3].T, np.eye(3), atol=1e-6)


def test_skinning_matrices_take_the_bind_mesh_onto_the_standing_body(quad):
    _, spec = quad
    sim = Simulation(Terrain.flat(20.0))
    c = sim.spawn(spec, heading_deg=-50.0)
    rig = spec.rig
    S = sim.skinning_matrices(c)
    np.testing.assert_allclose(S, sim.bone_matrices(c) @ rig.inverse_bind, atol=ATOL_EXACT)
    legs = np.zeros(rig.joint_count, bool)
    legs[[int(q) for m in rig.limb_joints.values() for q in m if q >= 0]] = True
    P = _placement(sim, c)
    for part in rig.meshes:
        body_only = ~np.any(legs[part.joints] & (part.weights > 0), axis=1)
        v = np.c_[part.positions[body_only], np.ones(body_only.sum())]
        skinned = np.einsum("vk,vkij,vj->vi", part.weights[body_only], S[part.joints[body_only]], v)
        np.testing.assert_allclose(skinned, v @ P.T, atol=1e-9)


def test_with_the_living_body_off_bone_matrices_are_the_demos_procedural_pose():
    pyglet = pytest.importorskip("pyglet")
    pyglet.options["headless"] = True
    try:
        from demo_game.skinning import procedural_matrices
    except Exception as e:  # noqa: BLE001 - no GL library here means no demo to compare with
        pytest.skip(f"demo_game.skinning cannot be imported here: {e}")
    _, spec = _fox()
    sim = Simulation(Terrain.hills(20.0, amplitude=0.2, wavelength=5.0, seed=2))
    fox = sim.spawn(spec)
    sim.set_tuning(living={"enabled": False})
    sim.drive(fox, forward=1.0, turn=0.4)
    sim.run(0.5)
    demo = procedural_matrices(sim, spec, [fox])[0]
    np.testing.assert_allclose(sim.bone_matrices(fox), demo, atol=ATOL_EXACT)
    # What the demo uploads to its shader is the same skinning.
    np.testing.assert_allclose(sim.skinning_matrices(fox), demo @ spec.rig.inverse_bind, atol=ATOL_EXACT)


def test_bone_matrices_refuse_reference_creatures_and_strangers(quad):
    sim = Simulation(Terrain.flat(20.0))
    spider = sim.spawn("spider")
    with pytest.raises(ValueError, match="has no rig"):
        sim.bone_matrices(spider)
    with pytest.raises(ValueError, match="not a live"):
        sim.bone_matrices(12345678)
    with pytest.raises(TypeError):
        sim.skinning_matrices("fox")


def test_a_keyframe_copy_playing_the_files_clip_gets_the_clips_own_bone_matrices():
    _, spec = _fox()
    sim = Simulation(Terrain.flat(20.0))
    a = sim.spawn_animated(spec, "Walk", x=0.5)
    sim.run(0.3)
    from ecs_loco.gltf.rig import clip_joint_matrices

    got = sim.bone_matrices(a)
    pose = sim.animated_pose(a)
    want = clip_joint_matrices(spec.rig, "Walk", [pose["time"]], [pose["position"]], [0.0])[0]
    np.testing.assert_allclose(got, want, atol=ATOL_EXACT)


# ---------------------------------------------------------------------- the living body


def test_the_body_plan_finds_head_line_tail_and_torso(quad):
    _, spec = quad
    rig = spec.rig
    plan = BodyPlan(rig, tuple(l.name for l in spec.limbs))
    names = lambda idx: [rig.names[j] for j in idx]  # noqa: E731
    assert names(plan.head) == ["Neck", "Head", "Jaw"] and rig.names[plan.head_joint] == "Head"
    assert names(plan.follow) == ["Tail1", "Tail2", "Tail3"]
    assert {"Pelvis", "Spine", "Chest"} <= set(names(np.flatnonzero(plan.rigid & ~plan.living)))
    spider = ecs_loco.load_gltf(rigs.write_rig(pytest.importorskip("pathlib").Path(spec.rig.source).with_name("sp.glb"), rigs.spider()))
    splan = BodyPlan(spider.rig, tuple(l.name for l in spider.limbs))
    assert [spider.rig.names[j] for j in splan.head] == ["Head"]
    assert sorted(spider.rig.names[j] for j in splan.follow) == ["Abdomen1", "Abdomen2", "FangL", "FangR"]


@pytest.fixture(scope="module")
def turning(quad):
    """A quadruped walking a left-hand curve for 1 s, then told to stop and left standing for 2 s (samples of both).

    A twin walks the same (the living body never changes the walk) with ``max_lag_deg`` 0, so its trailing bones
    sit exactly on the spring's target: the rigid pose bent along the path. ``swing`` and ``target`` are Tail3's
    yaw (degrees, body frame) in the creature and in the twin at every tick after the stop.
    """
    _, spec = quad
    sim = Simulation(Terrain.flat(40.0))
    c = sim.spawn(spec)
    twin = Simulation(Terrain.flat(40.0))
    tc = twin.spawn(spec)
    twin.set_tuning(living={"max_lag_deg": 0.0})
    twin.bone_matrices(tc)
    still = sim.bone_matrices(c)
    sim.drive(c, forward=1.0, turn=-0.6)  # a negative turn is to the creature's left
    twin.drive(tc, forward=1.0, turn=-0.6)
    rig = spec.rig
    chest = rig.names.index("Chest")
    dips = []
    for _ in range(60):
        sim.step(1)
        twin.step(1)
        M = sim.bone_matrices(c)
        R, p = sim.pose(c).body_rotation, sim.pose(c).body_position
        dips.append((R.T @ (M[chest, :3, 3] - p))[1] - rig.bind[chest, 1, 3])
    walking = sim.bone_matrices(c)
    walk_pose = sim.pose(c)
    head_walk = _rel_angles(sim, c, walking, rig.names.index("Head"))
    tail_walk = (walk_pose.body_rotation.T @ (walking[rig.names.index("Tail3"), :3, 3] - walk_pose.body_position))
    tail = rig.names.index("Tail3")
    swing = [_rel_angles(sim, c, walking, tail)[0]]
    target = [_rel_angles(twin, tc, twin.bone_matrices(tc), tail)[0]]
    sim.drive(c)
    twin.drive(tc)
    for _ in range(120):
        sim.step(1)
        twin.step(1)
        swing.append(_rel_angles(sim, c, sim.bone_matrices(c), tail)[0])
        target.append(_rel_angles(twin, tc, twin.bone_matrices(tc), tail)[0])
    return {"sim": sim, "c": c, "still": still, "dips": np.array(dips), "head_walk": head_walk,
            "tail_walk": tail_walk, "swing": np.array(swing), "target": np.array(target), "dt": sim.world.dt,
            "standing": sim.bone_matrices(c)}


def test_the_head_leads_into_a_turn(turning):
    yaw, pitch = turning["head_walk"]
    assert yaw > 10.0 and abs(pitch) < 1.0


def test_the_tail_bends_along_the_path_toward_the_inside_of_the_turn(turning, quad):
    _, spec = quad
    bind_x = spec.rig.bind[spec.rig.names.index("Tail3"), 0, 3]
    assert turning["tail_walk"][0] > bind_x + 0.03


def test_the_body_bobs_with_the_gait_and_rests_level(turning):
    dips = turning["dips"]
    assert dips.min() < -0.002 and dips.max() <= 1e-12
    assert np.ptp(dips[20:]) > 0.002  # it moves with the steps, not a constant offset


def test_the_tail_swings_on_after_the_body_stops_turning(turning):
    # Told to stop, the body does not stop turning at once: it slows along the same arc (yaw rate and speed fall
    # together over a few tenths of a second), so the bend along the path holds until it is nearly still. What
    # the spring adds is the tail's own inertia: it keeps swinging the way the body was turning (positive yaw),
    # past its target, later than the stop, then follows the target back to the rest line and settles.
    swing, target, dt = turning["swing"], turning["target"], turning["dt"]
    lead = swing - target
    assert target[0] < -15.0  # bent toward the inside of the turn when told to stop
    assert abs(lead[0]) < 1.0  # turning steadily, the tail sits close to its target
    peak = int(np.argmax(lead))
    assert lead[peak] > 2.0  # it swings on past its target ...
    assert peak * dt > 0.15  # ... and most a measurable time after the stop: it lags the body
    assert np.abs(np.diff(swing[: round(0.5 / dt)])).max() > 0.1  # still moving, in degrees a tick
    at = round(1.5 / dt)
    # It comes back: 1.5 s after the stop it is within a fifth of its bend at the stop and tracks its target
    # within a degree; 2 s after, within a degree of rest and still settling.
    assert abs(swing[at]) < 0.2 * abs(swing[0]) and abs(lead[at]) < 1.0
    assert abs(swing[-1]) < 1.0 and abs(lead[-1]) < 0.3


def test_trailing_bones_and_the_head_settle_when_the_creature_stands(turning, quad):
    _, spec = quad
    sim, c, M = turning["sim"], turning["c"], turning["standing"]
    rig = spec.rig
    for name in ("Tail1", "Tail2", "Tail3", "Neck", "Head"):
        j = rig.names.index(name)
        yaw, pitch = _rel_angles(sim, c, M, j)
        assert abs(yaw) < 1.0 and abs(pitch) < 1.0, name


def test_the_head_looks_at_a_point_the_game_sets_within_its_limits(quad):
    _, spec = quad
    sim = Simulation(Terrain.flat(20.0))
    c = sim.spawn(spec)
    sim.set_tuning(living={"look_time_s": 0.1})
    rig = spec.rig
    head = rig.names.index("Head")
    M = sim.bone_matrices(c)
    at = M[head, :3, 3]
    target = at + np.array([3.0, 1.0, 4.0])  # left, up and ahead: inside the limits
    sim.look_at(c, target)
    sim.run(0.6)
    M = sim.bone_matrices(c)
    yaw, pitch = _rel_angles(sim, c, M, head)
    d = target - M[head, :3, 3]
    assert yaw == pytest.approx(math.degrees(math.atan2(d[0], d[2])), abs=2.0)
    assert pitch == pytest.approx(math.degrees(math.atan2(d[1], math.hypot(d[0], d[2]))), abs=2.0)
    sim.look_at(c, at + np.array([-1.0, 0.0, -3.0]))  # behind, to the right: as far as the limit allows
    sim.run(0.6)
    yaw, _ = _rel_angles(sim, c, sim.bone_matrices(c), head)
    assert yaw == pytest.approx(-sim.tuning.living.max_look_yaw_deg, abs=1.0)
    sim.look_at(c, None)
    sim.run(0.6)
    yaw, pitch = _rel_angles(sim, c, sim.bone_matrices(c), head)
    assert abs(yaw) < 1.0 and abs(pitch) < 1.0
    for bad in ((1.0, 2.0), (0.0, math.nan, 0.0), "up"):
        with pytest.raises(ValueError, match="point"):
            sim.look_at(c, bad)


def test_the_living_body_never_changes_how_the_legs_walk(quad):
    _, spec = quad
    sims = [Simulation(Terrain.hills(30.0, amplitude=0.3, wavelength=6.0, seed=3)) for _ in range(2)]
    ids = [s.spawn(spec) for s in sims]
    sims[0].bone_matrices(ids[0])  # installs the living body in one of them only
    for s, c in zip(sims, ids):
        s.drive(c, forward=1.0, turn=0.5)
        s.run(0.6)
    a, b = sims[0].pose(ids[0]), sims[1].pose(ids[1])
    for field in ("body_position", "body_rotation", "tips", "targets", "planted"):
        assert np.array_equal(a[field], b[field]), field
    assert all(np.array_equal(x, y) for x, y in zip(a.joints, b.joints))
    # The drawn legs are the solved ones, whatever the rest of the body does.
    rig = spec.rig
    sims[1].set_tuning(living={"enabled": False})
    on, off = sims[0].bone_matrices(ids[0]), sims[1].bone_matrices(ids[1])
    legs = [int(q) for m in rig.limb_joints.values() for q in m if q >= 0]
    np.testing.assert_allclose(on[legs], off[legs], atol=ATOL_EXACT)
    assert not np.allclose(on, off)


@pytest.mark.parametrize("dt", [1.0 / 240.0, 0.25, 2.0])
def test_the_living_body_stays_finite_for_any_tick_length(quad, dt):
    _, spec = quad
    sim = Simulation(Terrain.flat(60.0), dt=dt)
    c = sim.spawn(spec)
    sim.bone_matrices(c)
    sim.drive(c, forward=1.0, turn=1.0, sprint=True)
    for _ in range(12):
        sim.step(1)
        M = sim.bone_matrices(c)
        assert np.all(np.isfinite(M))
    sim.teleport(c, x=5.0, z=5.0)
    sim.step(2)
    assert np.all(np.isfinite(sim.bone_matrices(c)))


# ---------------------------------------------------------------------- layered clips


def _wave(rig, joints, degrees, times=(0.0, 0.5, 1.0)):
    """A RigAnimation turning ``joints`` about their own x axis, 0 -> ``degrees`` -> 0 over one second."""
    T = len(times)
    local = np.tile(rig.local_bind, (T, 1, 1, 1))
    for t, a in enumerate((0.0, degrees, 0.0)):
        for j in joints:
            local[t, j, :3, :3] = local[t, j, :3, :3] @ axis_rotations(np.array([1.0, 0.0, 0.0]), math.radians(a))
    mats = np.empty_like(local)
    for j in range(rig.joint_count):
        p = rig.parents[j]
        mats[:, j] = local[:, j] if p < 0 else mats[:, p] @ local[:, j]
    return RigAnimation(np.array(times), mats), local


def test_a_layered_clip_at_full_weight_poses_its_bones_exactly_and_at_zero_not_at_all(quad):
    _, spec = quad
    rig = spec.rig
    sim = Simulation(Terrain.flat(20.0))
    c = sim.spawn(spec)
    sim.drive(c, forward=0.6)
    layered = [rig.names.index(n) for n in ("Tail1", "Tail2", "Neck", "Head")]
    anim, local = _wave(rig, layered, 40.0)
    sim.bone_matrices(c)
    sim.layer_clip(c, anim)  # bones=None: every joint below the body that is not a leg
    sim.step(15)  # a quarter of the clip: 20 degrees
    M = sim.bone_matrices(c)
    clip = anim.sample(np.array([15 * sim.dt]))[0]
    for j in range(rig.joint_count):
        if BodyPlan(rig, tuple(l.name for l in spec.limbs)).layerable[j]:
            want = np.linalg.inv(clip[rig.parents[j]]) @ clip[j]
            np.testing.assert_allclose(_local(M, rig.parents, j)[:3, :3], want[:3, :3], atol=1e-9)
            np.testing.assert_allclose(_local(M, rig.parents, j)[:3, 3], rig.local_bind[j, :3, 3], atol=1e-9)
    sim.step(3)
    sim.layer_clip(c, anim, weight=1.0)  # the same clip again keeps its time: 18 ticks in, not 0
    later = anim.sample(np.array([18 * sim.dt]))[0]
    head = rig.names.index("Head")
    np.testing.assert_allclose(_local(sim.bone_matrices(c), rig.parents, head)[:3, :3],
                               (np.linalg.inv(later[rig.parents[head]]) @ later[head])[:3, :3], atol=1e-9)
    sim.layer_clip(c, anim, weight=0.0)
    zero = sim.bone_matrices(c)
    sim.layer_clip(c, None)
    np.testing.assert_allclose(zero, sim.bone_matrices(c), atol=ATOL_EXACT)


def test_ik_weights_hand_a_leg_to_the_clip_and_back_by_rotation_keeping_bone_lengths(quad):
    _, spec = quad
    rig = spec.rig
    sim = Simulation(Terrain.flat(20.0))
    c = sim.spawn(spec)
    sim.drive(c, forward=0.8)
    sim.run(0.5)
    limb = spec.limbs[0].name
    leg = [int(q) for q in rig.limb_joints[limb] if q >= 0]
    anim, _ = _wave(rig, leg, 60.0, times=(0.0, 0.5, 1.0))
    sim.layer_clip(c, anim, bones=["Tail1"])
    procedural = sim.bone_matrices(c)
    sim.set_ik_weight(c, limb, 1.0)
    assert np.array_equal(sim.bone_matrices(c), procedural)
    clip = anim.sample(np.array([0.0]))[0]
    sim.set_ik_weight(c, limb, 0.0)
    handed = sim.bone_matrices(c)
    for j in leg:
        want = np.linalg.inv(clip[rig.parents[j]]) @ clip[j]
        np.testing.assert_allclose(_local(handed, rig.parents, j)[:3, :3], want[:3, :3], atol=1e-9)
    others = [j for j in range(rig.joint_count) if j not in leg and rig.parents[j] not in leg]
    np.testing.assert_allclose(handed[others], procedural[others], atol=ATOL_EXACT)
    sim.set_ik_weight(c, 0, 0.5)
    half = sim.bone_matrices(c)
    for j in leg[1:]:
        p = rig.parents[j]
        a = _angle(_local(handed, rig.parents, j)[:3, :3], _local(half, rig.parents, j)[:3, :3])
        b = _angle(_local(half, rig.parents, j)[:3, :3], np.linalg.inv(procedural[p] if p in leg else half[p])[:3, :3] @ procedural[j, :3, :3])
        assert a == pytest.approx(b, abs=0.5)
    lengths = lambda M: np.linalg.norm(np.diff(M[leg, :3, 3], axis=0), axis=1)  # noqa: E731
    np.testing.assert_allclose(lengths(half), np.linalg.norm(np.diff(rig.bind[leg, :3, 3], axis=0), axis=1), atol=1e-9)
    # Taken back over half a second: halfway after a quarter of a second.
    sim.set_ik_weight(c, limb, 0.0)
    sim.set_ik_weight(c, limb, 1.0, seconds=0.5)
    sim.step(15)
    assert sim.ik_weights(c)[0] == pytest.approx(0.5, abs=1e-9)
    sim.step(20)
    assert sim.ik_weights(c)[0] == 1.0


def test_the_fox_surveys_with_its_head_while_its_legs_walk():
    _, spec = _fox()
    rig = spec.rig
    sim = Simulation(Terrain.flat(20.0))
    fox = sim.spawn(spec)
    sim.drive(fox, forward=1.0)
    sim.layer_clip(fox, spec.clips["Survey"])  # the spec's Clip object names the same animation
    sim.step(40)
    M = sim.bone_matrices(fox)
    clip = rig.animations["Survey"].sample(np.array([40 * sim.dt]))[0]
    head = rig.names.index("b_Head_05")
    want = np.linalg.inv(clip[rig.parents[head]]) @ clip[head]
    np.testing.assert_allclose(_local(M, rig.parents, head)[:3, :3], want[:3, :3], atol=1e-9)
    legs = [int(q) for m in rig.limb_joints.values() for q in m if q >= 0]
    sim.set_tuning(living={"enabled": False})
    sim.layer_clip(fox, None)
    np.testing.assert_allclose(M[legs], sim.bone_matrices(fox)[legs], atol=ATOL_EXACT)


def test_layering_refuses_what_it_cannot_play(quad):
    _, spec = quad
    sim = Simulation(Terrain.flat(20.0))
    c = sim.spawn(spec)
    with pytest.raises(ValueError, match="not one of the rig's clips"):
        sim.layer_clip(c, "Attack")
    with pytest.raises(ValueError, match="leg joint"):
        sim.layer_clip(c, "Wiggle" if "Wiggle" in spec.rig.animations else _wave(spec.rig, [], 0.0)[0], bones=["FrontL1"])
    with pytest.raises(ValueError, match="carries the body"):
        sim.layer_clip(c, _wave(spec.rig, [], 0.0)[0], bones=["Pelvis"])
    with pytest.raises(ValueError, match="not a joint"):
        sim.layer_clip(c, _wave(spec.rig, [], 0.0)[0], bones=["Wing"])
    with pytest.raises(ValueError, match="weight"):
        sim.layer_clip(c, _wave(spec.rig, [], 0.0)[0], weight=1.5)
    with pytest.raises(ValueError, match="limb 'Tentacle'"):
        sim.set_ik_weight(c, "Tentacle", 0.0)
    with pytest.raises(ValueError, match="seconds"):
        sim.set_ik_weight(c, 0, 0.0, seconds=-1.0)
    with pytest.raises(TypeError, match="clip"):
        sim.layer_clip(c, 3)


@pytest.mark.slow
def test_trailing_bones_lag_behind_a_stiff_tail_and_catch_up(quad):
    _, spec = quad
    tail = spec.rig.names.index("Tail3")
    angles = []
    for frequency in (30.0, 2.0):
        sim = Simulation(Terrain.flat(20.0))
        sim.set_tuning(living={"follow_frequency_hz": frequency, "follow_damping": 1.0})
        c = sim.spawn(spec)
        sim.bone_matrices(c)
        sim.drive(c, turn=1.0)
        sim.run(0.5)
        sim.drive(c)
        run = []
        for _ in range(20):
            sim.step(1)
            run.append(_rel_angles(sim, c, sim.bone_matrices(c), tail)[0])
        sim.run(2.5)
        run.append(_rel_angles(sim, c, sim.bone_matrices(c), tail)[0])
        angles.append(np.array(run))
    stiff, soft = angles
    assert np.abs(soft[:20] - stiff[:20]).max() > 3.0
    assert abs(soft[-1]) < 1.0 and abs(stiff[-1]) < 1.0


def test_creatures_of_one_rig_are_posed_together_as_each_would_be_alone(quad):
    _, spec = quad
    both, alone = Simulation(Terrain.flat(30.0)), Simulation(Terrain.flat(30.0))
    a, b = both.spawn(spec, x=-3.0), both.spawn(spec, x=3.0, heading_deg=90.0)
    solo = alone.spawn(spec, x=-3.0)
    for sim, ids in ((both, (a, b)), (alone, (solo,))):
        sim.bone_matrices(ids[0])
        sim.drive(ids[0], forward=1.0, turn=0.5)
        if len(ids) > 1:
            sim.drive(ids[1], forward=0.5, turn=-1.0)
            sim.look_at(ids[1], (0.0, 1.0, 5.0))
        sim.run(0.5)
    assert np.array_equal(both.pose(a).tips, alone.pose(solo).tips)
    np.testing.assert_allclose(both.bone_matrices(a), alone.bone_matrices(solo), atol=ATOL_EXACT)
    assert not np.allclose(both.bone_matrices(b)[:, :3, :3], alone.bone_matrices(solo)[:, :3, :3])


def _convention_rigs(tmp):
    yield "spider", ecs_loco.load_gltf(rigs.write_rig(tmp / "spider.glb", rigs.spider(), animation={
        "Abdomen2": ([0.0, 0.5, 1.0], [[0.0, 0.55, -0.9], [0.2, 0.6, -0.85], [0.0, 0.55, -0.9]])}))
    offsets = ["Root"] + [f"HipOffset{s}{k}" for s in "LR" for k in range(4)]
    yield "offsets", ecs_loco.load_gltf(rigs.write_rig(tmp / "off.glb", rigs.spider(4, 4, hip_offsets=True), unweighted=offsets))
    controls = ["Root"] + [f"IK_{w}{s}" for w in ("Front", "Hind") for s in "LR"]
    joints = rigs.quadruped(bones=4, toes=3, controls=True, size=100.0)
    yield "centimetres", ecs_loco.load_gltf(rigs.write_rig(tmp / "cm.glb", joints, unweighted=controls), scale=0.01)
    yield "hexapod", ecs_loco.load_gltf(rigs.write_rig(tmp / "hex.glb", rigs.spider(3, 3)))


def test_every_convention_rig_walks_with_a_living_body_and_layers_its_own_clip(tmp_path):
    for name, spec in _convention_rigs(tmp_path):
        sim = Simulation(Terrain.hills(30.0, amplitude=0.2, wavelength=6.0, seed=4))
        c = sim.spawn(spec)
        rest = sim.bone_matrices(c)
        assert rest.shape == (spec.rig.joint_count, 4, 4), name
        sim.drive(c, forward=1.0, turn=0.7)
        if spec.rig.animations:
            sim.layer_clip(c, next(iter(spec.rig.animations)), weight=0.5)
            sim.set_ik_weight(c, 0, 0.3, seconds=0.1)
        sim.look_at(c, (2.0, 1.0, 4.0))
        sim.run(0.3)
        M = sim.bone_matrices(c)
        assert np.all(np.isfinite(M)) and np.all(np.isfinite(sim.skinning_matrices(c))), name
        # Every joint is a rigid frame: rotation without scale, as the file's bind frames are.
        R = M[:, :3, :3] @ np.linalg.inv(spec.rig.bind[:, :3, :3])
        np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=1e-6, err_msg=name)
