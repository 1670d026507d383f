"""glTF import: automatic set-up on rigs built in code and on the shared test models, and every bad input."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import ecs_loco
from ecs_loco import Simulation, Terrain
from tests import rigs
from tests.conftest import SHARED


def _models() -> pathlib.Path | None:
    # The shared folder sits beside the repository; a git worktree nests one level deeper.
    for base in [SHARED, *[p / "shared" for p in pathlib.Path(__file__).resolve().parents]]:
        if (base / "models").is_dir():
            return base / "models"
    return None


MODELS = _models()


def _model(rel: str) -> pathlib.Path:
    if MODELS is None or not (MODELS / rel).is_file():
        pytest.skip(f"test model {rel} not found under ../shared/models (not part of the repository)")
    return MODELS / rel


def _found(spec):
    return spec.rig.names[spec.rig.body_joint], [(l.name, l.side, len(l.rest_joints) - 1) for l in spec.limbs]


def _spider_controls():
    return ["Root"] + [f"HipOffset{s}{k}" for s in "LR" for k in range(4)]


def test_an_eight_legged_spider_is_set_up_front_to_hind_in_left_right_pairs(tmp_path):
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "spider.glb", rigs.spider()))
    body, legs = _found(spec)
    assert body == "Body"
    assert legs == [(f"Leg{s}{k}_0", side, 5) for k in range(4) for s, side in (("L", "left"), ("R", "right"))]
    # Fangs and abdomen end high: not legs. Every joint of a leg is kept, hip to foot.
    assert all(len(l.rest_joints) == 6 for l in spec.limbs)


def test_a_hexapod_with_three_bone_legs_gets_six_legs(tmp_path):
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "hexapod.glb", rigs.spider(3, 3)))
    assert _found(spec) == ("Body", [(f"Leg{s}{k}_0", side, 3) for k in range(3) for s, side in (("L", "left"), ("R", "right"))])


def test_unweighted_hip_offset_and_root_bones_are_not_leg_joints(tmp_path):
    path = rigs.write_rig(tmp_path / "offsets.glb", rigs.spider(4, 4, hip_offsets=True), unweighted=_spider_controls())
    spec = ecs_loco.load_gltf(path)
    body, legs = _found(spec)
    assert body == "Body"
    assert [l[2] for l in legs] == [4] * 8
    names = spec.rig.names
    for l in spec.limbs:
        mapped = [names[q] for q in spec.rig.limb_joints[l.name]]
        assert not any(n.startswith("HipOffset") for n in mapped)
        assert mapped[0] == l.name


@pytest.mark.parametrize("bones", [4, 5, 6])
def test_long_legs_keep_their_intermediate_joints(tmp_path, bones):
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / f"quad{bones}.glb", rigs.quadruped(bones=bones)))
    body, legs = _found(spec)
    assert body == "Pelvis"
    assert legs == [("FrontL0", "left", bones), ("FrontR0", "right", bones), ("HindL0", "left", bones), ("HindR0", "right", bones)]
    # The tail hangs off the pelvis toward the ground but ends high: not a leg.
    assert "Tail1" not in [l[0] for l in legs]


def test_toes_collapse_into_their_paw_and_ik_controls_are_ignored_at_centimetre_scale(tmp_path):
    joints = rigs.quadruped(bones=4, toes=3, controls=True, size=100.0)
    unweighted = ["Root"] + [f"IK_{w}{s}" for w in ("Front", "Hind") for s in "LR"]
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "cm.glb", joints, unweighted=unweighted), scale=0.01)
    body, legs = _found(spec)
    assert body == "Pelvis"
    # Four real bones plus a virtual tip on the ground under the raised paw.
    assert legs == [("FrontL0", "left", 5), ("FrontR0", "right", 5), ("HindL0", "left", 5), ("HindR0", "right", 5)]
    assert list(spec.rig.limb_joints["FrontL0"][-1:]) == [-1]
    # Scaled to metres: the pelvis stood 0.6 m up (in cm in the file), the legs are not stretched.
    assert 0.4 < spec.ride_height <= 0.6
    np.testing.assert_allclose(spec.limbs[0].rest_joints[-1, 1], -0.6, atol=1e-6)


def test_parameters_scale_with_the_creature(tmp_path):
    small = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "small.glb", rigs.spider(size=0.5)))
    big = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "big.glb", rigs.spider(size=2.0)))
    for key in ("ride_height", "step_size", "step_height", "movement_speed"):
        assert big.params[key] == pytest.approx(4.0 * small.params[key], rel=1e-4)
    assert big.body_weight == small.body_weight == pytest.approx(1.25)
    assert all(l.weight == 1.0 for l in big.limbs)


@pytest.mark.parametrize("fmt", ["gltf", "gltf+bin"])
def test_text_gltf_with_embedded_or_sibling_buffers_reads_like_glb(tmp_path, fmt):
    glb = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "a.glb", rigs.spider()))
    text = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "b.gltf", rigs.spider(), fmt=fmt))
    assert _found(glb) == _found(text)
    for a, b in zip(glb.limbs, text.limbs):
        np.testing.assert_allclose(a.rest_joints, b.rest_joints, atol=1e-6)


def test_several_skins_sharing_joints_are_merged(tmp_path):
    joints = rigs.quadruped(bones=3)
    names = [j[0] for j in joints]
    legs = [n for n in names if n.startswith(("Front", "Hind"))]
    skins = [[n for n in names if n not in legs], ["Pelvis", "Chest", *legs]]
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "two_skins.glb", joints, skins=skins))
    assert _found(spec)[1] == [("FrontL0", "left", 3), ("FrontR0", "right", 3), ("HindL0", "left", 3), ("HindR0", "right", 3)]
    assert len(spec.rig.meshes) == 2
    assert spec.rig.names.count("Pelvis") == 1


def test_overrides_pick_the_body_and_the_limbs(tmp_path):
    path = rigs.write_rig(tmp_path / "spider.glb", rigs.spider())
    spec = ecs_loco.load_gltf(path, body="Head", limbs=["LegL0_0", "LegR0_0", "LegL3_0", "LegR3_0"])
    body, legs = _found(spec)
    assert body == "Head"
    assert legs == [("LegL0_0", "left", 5), ("LegR0_0", "right", 5), ("LegL3_0", "left", 5), ("LegR3_0", "right", 5)]
    with pytest.raises(ValueError, match="limb root 'Nope' is not a joint"):
        ecs_loco.load_gltf(path, limbs=["Nope", "LegR0_0", "LegL3_0", "LegR3_0"])
    with pytest.raises(ValueError, match="body 'Torso' is not a joint"):
        ecs_loco.load_gltf(path, body="Torso")


@pytest.mark.slow
def test_a_loaded_spider_walks_and_its_file_clip_plays(tmp_path):
    joints = rigs.spider()
    times = np.linspace(0.0, 1.0, 5)
    body = np.array([0.0, 0.5, 0.0])
    wiggle = {"Body": (times, body + np.outer(np.sin(times * 2 * np.pi), [0.0, 0.03, 0.0]))}
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "anim.glb", joints, animation=wiggle))
    assert set(spec.clips) == {"Wiggle"}
    clip = spec.clips["Wiggle"]
    assert clip.joints.shape[1:] == (8, 6, 3)
    assert clip.duration == pytest.approx(1.0)
    sim = Simulation(Terrain.flat(40.0))
    s = sim.spawn(spec)
    sim.drive(s, forward=1.0)
    sim.run(3.0)
    m = sim.metrics(s)
    assert m["progress_m"] > 0.5 and m["foot_skate_max_m"] == 0.0
    a = sim.spawn_animated(spec, "Wiggle", x=5.0)
    sim.run(0.5)
    assert np.all(np.isfinite(sim.animated_pose(a)["joints"]))


# ---------------------------------------------------------------- bad input


def test_a_missing_file_is_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match=r"nothere\.glb: no such file"):
        ecs_loco.load_gltf(tmp_path / "nothere.glb")


def test_a_file_that_is_not_gltf_is_refused(tmp_path):
    p = tmp_path / "notes.glb"
    p.write_text("hello, I am not a model")
    with pytest.raises(ValueError, match=r"notes\.glb: not a glTF file"):
        ecs_loco.load_gltf(p)
    q = tmp_path / "broken.gltf"
    q.write_text('{"asset": {"version": "2.0"}, "nodes": [')
    with pytest.raises(ValueError, match=r"broken\.gltf: not a readable glTF file"):
        ecs_loco.load_gltf(q)


def test_a_file_without_a_skin_is_refused(tmp_path):
    import pygltflib

    p = tmp_path / "static.glb"
    g = pygltflib.GLTF2(asset=pygltflib.Asset(version="2.0"), nodes=[pygltflib.Node(name="Box")], scenes=[pygltflib.Scene(nodes=[0])])
    g.save_binary(str(p))
    with pytest.raises(ValueError, match=r"static\.glb: has no skin"):
        ecs_loco.load_gltf(p)


def test_a_biped_is_refused_naming_the_two_legs_it_found(tmp_path):
    with pytest.raises(ValueError, match=r"biped\.glb: found 2 leg chains \(UpperLegL, UpperLegR\): "
                       r"ecs-loco needs at least two left/right pairs"):
        ecs_loco.load_gltf(rigs.write_rig(tmp_path / "biped.glb", rigs.biped()))


def test_legs_that_cannot_be_paired_are_refused(tmp_path):
    joints = [j for j in rigs.spider() if not j[0].startswith("LegR3")]
    with pytest.raises(ValueError, match=r"legs cannot be paired left/right: 4 left .* and 3 right"):
        ecs_loco.load_gltf(rigs.write_rig(tmp_path / "seven.glb", joints))


def test_legs_that_are_not_mirror_images_are_refused(tmp_path):
    # Right legs shifted a body length back: as many left as right, but no left leg has a mirror twin.
    joints = [
        (n, p, (x, y, z - 1.5) if n.startswith("LegR") else (x, y, z)) for n, p, (x, y, z) in rigs.spider(legs_per_side=2)
    ]
    with pytest.raises(ValueError, match=r"shifted\.glb: .*cannot be paired left/right: .*not mirror images"):
        ecs_loco.load_gltf(rigs.write_rig(tmp_path / "shifted.glb", joints))


def test_a_gltf_1_file_and_a_corrupt_glb_are_refused(tmp_path):
    old = tmp_path / "old.gltf"
    old.write_text('{"asset": {"version": "1.0"}}')
    with pytest.raises(ValueError, match=r"old\.gltf: glTF version 1\.0 is not supported"):
        ecs_loco.load_gltf(old)
    bad = tmp_path / "bad.glb"
    bad.write_bytes(b"glTF" + b"\x02\x00\x00\x00" + b"\xff" * 40)
    with pytest.raises(ValueError, match=r"bad\.glb: not a readable glTF file"):
        ecs_loco.load_gltf(bad)


def test_a_degenerate_bone_is_refused_naming_it(tmp_path):
    joints = rigs.spider(bones=4)
    k = next(i for i, j in enumerate(joints) if j[0] == "LegL1_2")
    joints[k] = ("LegL1_2", "LegL1_1", joints[k - 1][2])
    with pytest.raises(ValueError, match=r"degenerate bone 'LegL1_1' -> 'LegL1_2' in leg 'LegL1_0'"):
        ecs_loco.load_gltf(rigs.write_rig(tmp_path / "zero.glb", joints))


def test_bad_scale_and_override_types_name_the_argument(tmp_path):
    path = rigs.write_rig(tmp_path / "s.glb", rigs.spider())
    for bad in (0, -1.0, float("nan"), "big"):
        with pytest.raises(ValueError, match="scale must be a finite number > 0"):
            ecs_loco.load_gltf(path, scale=bad)
    with pytest.raises(TypeError, match="limbs must be a list of bone names"):
        ecs_loco.load_gltf(path, limbs="LegL0_0")


# ---------------------------------------------------------------- shared models


def test_the_fox_is_found_as_a_quadruped_with_arm_named_front_legs():
    spec = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
    body, legs = _found(spec)
    assert body == "b_Hip_01"
    assert legs == [
        ("b_LeftUpperArm_09", "left", 3),
        ("b_RightUpperArm_06", "right", 3),
        ("b_LeftLeg01_015", "left", 3),
        ("b_RightLeg01_019", "right", 3),
    ]
    names = spec.rig.names
    # Front legs: three arm bones and a virtual tip under the paw; hind legs: all four bones.
    assert [names[q] if q >= 0 else None for q in spec.rig.limb_joints["b_LeftUpperArm_09"]] == [
        "b_LeftUpperArm_09", "b_LeftForeArm_010", "b_LeftHand_011", None]
    assert [names[q] for q in spec.rig.limb_joints["b_LeftLeg01_015"]] == [
        "b_LeftLeg01_015", "b_LeftLeg02_016", "b_LeftFoot01_017", "b_LeftFoot02_018"]
    assert set(spec.clips) == {"Survey", "Walk", "Run"}
    assert spec.clips["Walk"].duration == pytest.approx(0.708, abs=1e-3)
    mesh = spec.rig.meshes[0]
    assert mesh.image is not None and mesh.image.shape[2] == 4
    assert len(mesh.positions) == len(mesh.normals) == len(mesh.uvs) == len(mesh.joints)


@pytest.mark.slow
def test_the_fox_walks_a_few_seconds_without_nan_or_skating():
    spec = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
    sim = Simulation(Terrain.flat(40.0))
    fox = sim.spawn(spec, x=0.0, z=0.0)
    sim.drive(fox, forward=1.0)
    sim.run(4.0)
    m = sim.metrics(fox)
    assert m["foot_skate_max_m"] == 0.0
    # Its crawl falls far behind the pace: along its smoothed path 0.85 m in 4 s (the sway added up read more).
    assert m["progress_m"] > 0.7
    assert all(np.isfinite(v) for v in m.values())
    assert all(np.all(np.isfinite(j)) for j in sim.pose(fox).joints)


def test_the_fox_plays_its_own_walk_clip_moving_forward():
    spec = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
    walk = spec.clips["Walk"]
    # The file's Walk is in place; its planted feet imply ~1 m/s of root motion.
    assert 0.5 < walk.cycle_motion[2] / walk.duration < 2.0
    sim = Simulation(Terrain.flat(40.0))
    a = sim.spawn_animated(spec, "Walk", x=1.0, z=0.0)
    sim.run(2.0)
    pose = sim.animated_pose(a)
    assert pose["position"][2] > 1.0 and np.all(np.isfinite(pose["joints"]))


def test_the_biped_robot_is_refused_with_the_legs_it_found():
    with pytest.raises(ValueError, match=r"RobotExpressive\.glb: found 2 leg chains \(UpperLegL, UpperLegR\): "
                       r"ecs-loco needs at least two left/right pairs"):
        ecs_loco.load_gltf(_model("robot_expressive/RobotExpressive.glb"))


_WALKERS = {
    "spider": (lambda: rigs.spider(), {}, 1.0),
    "hexapod": (lambda: rigs.spider(3, 3), {}, 1.0),
    "hip_offsets": (lambda: rigs.spider(4, 4, hip_offsets=True), {"unweighted": _spider_controls()}, 1.0),
    "six_bone_quadruped": (lambda: rigs.quadruped(bones=6), {}, 1.0),
    "toes_in_cm": (
        lambda: rigs.quadruped(bones=4, toes=3, controls=True, size=100.0),
        {"unweighted": ["Root"] + [f"IK_{w}{s}" for w in ("Front", "Hind") for s in "LR"]},
        0.01,
    ),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(_WALKERS))
def test_every_test_rig_spawns_and_walks_over_hills_without_skating(tmp_path, name):
    build, kw, scale = _WALKERS[name]
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / f"{name}.glb", build(), **kw), scale=scale)
    sim = Simulation(Terrain.hills(40.0, amplitude=0.2, wavelength=6.0, seed=3))
    c = sim.spawn(spec)
    sim.drive(c, forward=1.0, turn=0.2)
    sim.run(3.0)
    m = sim.metrics(c)
    assert m["foot_skate_max_m"] == 0.0
    assert m["progress_m"] > 0.3
    assert all(np.isfinite(v) for v in m.values())
