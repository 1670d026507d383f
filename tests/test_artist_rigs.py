"""Automatic set-up on rigs as artists export them (tests/artist_rigs.py), and the ``inspect`` sub-command."""

from __future__ import annotations

import ast
import dataclasses
import re

import numpy as np
import pytest

import ecs_loco
from ecs_loco import Simulation, Terrain
from ecs_loco.__main__ import main as cli_main
from ecs_loco.gltf.legs import side_from_name
from ecs_loco.rig_inspect import WALK_GROUNDS, walk_figures
from ecs_loco.rig_inspect import main as inspect_main
from tests import artist_rigs as art
from tests import rigs
from tests.test_gltf_import import _model


def _spider(tmp_path, name="spider", pose="standing", facing="+z", walk=True, **kw):
    bones, clip = art.blender_spider(pose, swap_names=kw.pop("swap_names", False), leaf_bones=kw.pop("leaf_bones", False))
    return art.write_armature(tmp_path / f"{name}.glb", bones, walk=clip if walk else None, facing=facing, **kw)


@pytest.fixture(scope="module")
def loaded(tmp_path_factory):
    """``loaded(**spider options)``: the spec of a Blender spider, written and set up once per module."""
    folder = tmp_path_factory.mktemp("artist_rigs")
    cache = {}

    def load(**kw):
        key = tuple(sorted(kw.items()))
        if key not in cache:
            cache[key] = ecs_loco.load_gltf(_spider(folder, f"spider{len(cache)}", **kw))
        return cache[key]

    return load


def _legs(spec):
    return [(l.name, l.side, len(l.rest_joints) - 1) for l in spec.limbs]


SPIDER_LEGS = [(f"leg{k}_coxa.{s}", side, 5) for k in range(1, 5) for s, side in (("L", "left"), ("R", "right"))]


def test_a_blender_spider_with_ik_bones_and_pincers_gets_eight_five_bone_legs(loaded):
    spec = loaded()
    assert _legs(spec) == SPIDER_LEGS
    rig, report = spec.rig, spec.rig.setup
    assert rig.names[rig.body_joint] == "Thorax" and report.forward == "+z"
    for limb in spec.limbs:
        mapped = [rig.names[q] if q >= 0 else None for q in rig.limb_joints[limb.name]]
        # Five bones of the file, then the tail of the last one (Blender's bones point along +Y): no IK or pole bone.
        assert mapped[-1] is None and len(mapped) == 6
        assert not any(n and ("IK" in n or "pole" in n) for n in mapped)
        # The tail is the foot: the lowest point of the leg, level with the bind pose's ground (hips 0.45 up).
        assert limb.rest_joints[-1, 1] == pytest.approx(-0.45, abs=1e-5) == limb.rest_joints[:, 1].min()
    helpers = " ".join(report.helpers)
    assert "IK_leg1.L" in helpers and "pole_leg4.R" in helpers and "root" in helpers
    assert set(spec.clips) == {"Walk"}
    assert any("clip 'Walk' walks in place" in r for r in report.facing_reasons)


def test_leaf_end_bones_mark_the_feet(loaded):
    spec, ref = loaded(leaf_bones=True), loaded()
    assert _legs(spec) == _legs(ref)
    for a, b in zip(ref.limbs, spec.limbs):
        np.testing.assert_allclose(a.rest_joints, b.rest_joints, atol=1e-3)
    assert any("leg1_tarsus.L_end" in h for h in spec.rig.setup.helpers)


def test_a_hexapod_with_six_bone_legs_under_a_bare_root_facing_minus_x_is_turned_to_face_forward(tmp_path):
    spec = ecs_loco.load_gltf(art.write_armature(tmp_path / "hexapod.glb", art.hexapod_spider(), facing="-x"))
    assert _legs(spec) == [(f"{w}_leg_01_{s}", side, 6) for w in ("front", "middle", "back")
                           for s, side in (("l", "left"), ("r", "right"))]
    assert spec.rig.setup.forward == "-x"
    assert spec.rig.names[spec.rig.body_joint] == "root"
    assert spec.clips == {}
    # Front legs are ahead (+Z in the body frame), left legs on +X.
    front_l = spec.limbs[0].rest_joints
    assert front_l[0, 2] > 0 and front_l[-1, 0] > 0


@pytest.mark.parametrize("facing", ["-x", "+x"])
def test_a_rig_facing_another_axis_sets_up_as_it_would_facing_plus_z(loaded, facing):
    ref = loaded()
    turned = loaded(facing=facing)
    assert turned.rig.setup.forward == facing
    assert _legs(turned) == _legs(ref)
    for a, b in zip(ref.limbs, turned.limbs):
        np.testing.assert_allclose(a.rest_joints, b.rest_joints, atol=1e-5)
    np.testing.assert_allclose(ref.rig.meshes[0].positions, turned.rig.meshes[0].positions, atol=1e-5)


def test_a_walk_clip_alone_finds_the_front_of_a_rig_with_meaningless_names(tmp_path):
    bones, clip = art.blender_spider()
    rename = {b.name: f"bone{i}" for i, b in enumerate(bones)}
    anon = [b._replace(name=rename[b.name], parent=rename.get(b.parent)) for b in bones]
    path = art.write_armature(tmp_path / "anon.glb", anon, walk={rename[n]: v for n, v in clip.items()}, facing="-x")
    spec = ecs_loco.load_gltf(path)
    assert spec.rig.setup.forward == "-x"
    assert len(spec.limbs) == 8 and all(len(l.rest_joints) == 6 for l in spec.limbs)


@pytest.mark.parametrize("pose", ["spread", "raised"])
def test_a_spread_or_raised_bind_pose_is_re_posed_to_stand_on_its_feet(loaded, pose):
    spec = loaded(pose=pose, walk=False)
    assert _legs(spec) == SPIDER_LEGS
    ride = spec.ride_height
    for limb in spec.limbs:
        rest, bind = limb.rest_joints, spec.rig.limb_bind[limb.name]
        assert rest[-1, 1] == pytest.approx(-ride, abs=1e-3)
        np.testing.assert_allclose(limb.bone_lengths, np.linalg.norm(np.diff(bind, axis=0), axis=1), rtol=1e-6)
        # The knees arch above the hip, as a spider stands.
        assert rest[1:-1, 1].max() > rest[0, 1]
    assert any("re-posed" in n for n in spec.rig.setup.notes)


def test_side_names_that_contradict_the_geometry_are_reported_and_the_geometry_wins(loaded):
    spec = loaded(swap_names=True, facing="+x")
    assert spec.rig.setup.forward == "+x"
    sides = {l.name: l.side for l in spec.limbs}
    assert sides["leg1_coxa.R"] == "left" and sides["leg1_coxa.L"] == "right"
    assert any("contradicts the geometry" in n for n in spec.rig.setup.notes)
    assert all(l.named_side != l.side for l in spec.rig.setup.legs)


def test_two_skins_in_centimetres_set_up_like_one_skin_in_metres(tmp_path, loaded):
    bones, clip = art.blender_spider()
    legs = [b.name for b in bones if b.name.startswith("leg")]
    skins = [[b.name for b in bones if b.name not in legs], ["Thorax", *legs]]
    cm = art.write_armature(tmp_path / "cm.glb", bones, skins=skins, scale=100.0, walk=clip)
    spec = ecs_loco.load_gltf(cm, scale=0.01)
    ref = loaded()
    assert _legs(spec) == _legs(ref) and len(spec.rig.meshes) == 2
    assert spec.ride_height == pytest.approx(ref.ride_height, rel=1e-4)
    for a, b in zip(ref.limbs, spec.limbs):
        np.testing.assert_allclose(a.rest_joints, b.rest_joints, atol=1e-4)


@pytest.mark.parametrize("twist", [False, True])
def test_a_mixamo_named_quadruped_gets_arms_as_fore_legs(tmp_path, twist):
    spec = ecs_loco.load_gltf(art.write_armature(tmp_path / "mixamo.glb", art.quadruped_mixamo(twist=twist)))
    assert _legs(spec) == [("mixamorig:LeftArm", "left", 3), ("mixamorig:RightArm", "right", 3),
                           ("mixamorig:LeftUpLeg", "left", 3), ("mixamorig:RightUpLeg", "right", 3)]
    assert spec.rig.setup.forward == "+z"


@pytest.mark.parametrize("name, side", [
    ("leg1_coxa.L", "left"), ("leg1_coxa.R", "right"), ("front_leg_01_l", "left"), ("Leg_r", "right"),
    ("L_Leg2", "left"), ("R_UpperLeg", "right"), ("LeftHindLeg", "left"), ("mixamorig:RightUpLeg", "right"),
    ("b_LeftUpperArm_09", "left"), ("Leg.R.001", "right"), ("thigh_L", "left"), ("Spine", None),
    ("Lower", None), ("leg_r3", "right"), ("Ring", None), ("Tail01", None), ("Left_Right", None),
])
def test_side_names_are_read_in_the_usual_spellings(name, side):
    assert side_from_name(name) == side


def test_the_caller_can_override_the_front(tmp_path):
    spec = ecs_loco.load_gltf(_spider(tmp_path), forward="-z")
    assert spec.rig.setup.forward == "-z" and "given by the caller" in spec.rig.setup.facing_reasons[0]
    # Facing back, the fourth pair leads and the sides swap.
    assert spec.limbs[0].name == "leg4_coxa.R" and spec.limbs[0].side == "left"
    with pytest.raises(ValueError, match="forward must be one of"):
        ecs_loco.load_gltf(_spider(tmp_path), forward="up")


def test_a_rig_set_up_cannot_decide_lists_its_chains_and_the_override_that_decides_it(tmp_path):
    # Legs of two lengths that end at different heights: only the long pair reaches the ground.
    joints = rigs.spider(legs_per_side=2)
    joints = [(n, p, (x, y + 0.3, z) if n.startswith("LegL1") or n.startswith("LegR1") else (x, y, z))
              for n, p, (x, y, z) in joints]
    path = rigs.write_rig(tmp_path / "uneven.glb", joints)
    with pytest.raises(ValueError) as err:
        ecs_loco.load_gltf(path)
    msg = str(err.value)
    assert "found 2 leg chains" in msg and "chains seen:" in msg
    assert re.search(r"LegL1_0: 5 bones, .* ends 0\.3 m above the lowest foot", msg)
    limbs = ast.literal_eval(re.search(r"limbs=(\[.*?\])", msg).group(1))
    body = re.search(r"body='(\w+)'", msg).group(1)
    assert sorted(limbs) == ["LegL0_0", "LegL1_0", "LegR0_0", "LegR1_0"] and body == "Body"
    spec = ecs_loco.load_gltf(path, limbs=limbs, body=body)
    assert len(spec.limbs) == 4


def test_inspect_prints_what_set_up_found(tmp_path, capsys):
    assert inspect_main([str(_spider(tmp_path))]) == 0
    out = capsys.readouterr().out
    for text in ("body: Thorax", "forward +z", "legs: 8", "leg1_coxa.L: left (named left), 5 bones", "chains seen:",
                 "Abdomen", "control bones left out: ", "ride height: ", "clips: Walk"):
        assert text in out


@pytest.mark.slow
def test_inspect_draws_the_rig_with_its_legs_coloured(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    png = tmp_path / "spider.png"
    assert inspect_main([str(_spider(tmp_path, pose="spread")), "--out", str(png)]) == 0
    assert f"wrote {png}" in capsys.readouterr().out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_inspect_walk_says_how_the_rig_walks_on_flat_ground_and_hills(tmp_path, capsys):
    assert inspect_main([str(_spider(tmp_path)), "--walk", "1"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"walk: 1 s straight ahead at full intent \([\d.]+ m/s asked\)", out)
    for ground in ("flat", "hills"):
        assert re.search(rf"  {ground}: \d+% of the distance asked \([\d.]+ m/s\), foot skate 0\.0 mm, "
                         r"statically stable \d+% of ticks, legs touching \d+ ticks", out)
    with pytest.raises(ValueError, match="seconds must be a whole number"):
        walk_figures(ecs_loco.reference_creature("spider"), WALK_GROUNDS["flat"](), 0.5)


def test_inspect_of_a_rig_set_up_refuses_exits_1_with_the_reason(tmp_path, capsys):
    path = rigs.write_rig(tmp_path / "biped.glb", rigs.biped())
    assert inspect_main([str(path)]) == 1
    assert "found 2 leg chains (UpperLegL, UpperLegR)" in capsys.readouterr().err
    assert cli_main(["inspect", str(path), "--scale", "2"]) == 1


# ---------------------------------------------------------------- walking at the pace asked


def _distance_share(spec, terrain, seconds: int = 8) -> tuple[float, dict]:
    """Share of the asked distance covered along the path (sampled once a second), and the metrics."""
    m = walk_figures(spec, terrain, seconds)
    return m["distance_share"], m


_GROUNDS = WALK_GROUNDS


@pytest.mark.slow
@pytest.mark.parametrize("rig", ["blender_spider", "hexapod_minus_x", "spread_spider"])
@pytest.mark.parametrize("ground", sorted(_GROUNDS))
def test_imported_spiders_cover_nine_tenths_of_the_distance_asked(tmp_path, rig, ground):
    if rig == "hexapod_minus_x":
        path = art.write_armature(tmp_path / "hexapod.glb", art.hexapod_spider(), facing="-x")
    else:
        path = _spider(tmp_path, pose="spread" if rig == "spread_spider" else "standing")
    share, m = _distance_share(ecs_loco.load_gltf(path), _GROUNDS[ground]())
    assert share >= 0.9
    assert m["foot_skate_max_m"] == 0.0 and m["stable_fraction"] > 0.95


@pytest.mark.slow
@pytest.mark.parametrize("ground", sorted(_GROUNDS))
def test_the_fox_covers_nine_tenths_of_the_distance_asked(ground):
    spec = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
    share, m = _distance_share(spec, _GROUNDS[ground]())
    assert share >= 0.9
    assert m["foot_skate_max_m"] == 0.0


@pytest.mark.slow
def test_the_fox_with_movement_speed_4_keeps_walking_without_skating():
    spec = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
    fast = dataclasses.replace(spec, params=dict(spec.params, movement_speed=4.0))
    share, m = _distance_share(fast, _GROUNDS["flat"]())
    # Its steps keep the rate set for its walk, so reach caps it below the pace asked, but it never stops.
    assert share * m["commanded_m"] / 8.0 >= 1.2  # m/s, about its own walking speed and a half
    assert m["foot_skate_max_m"] == 0.0
