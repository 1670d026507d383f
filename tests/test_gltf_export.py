"""glTF export: any creature becomes a rigged .glb whose legs and clips read back the same."""

from __future__ import annotations

import numpy as np
import pygltflib
import pytest

import ecs_loco
from ecs_loco.bake import bake_clip
from tests import rigs
from tests.test_gltf_import import _found, _model


def _same_limbs(loaded, original):
    assert [(l.name, l.side, len(l.rest_joints)) for l in loaded.limbs] == [
        (l.name, l.side, len(l.rest_joints)) for l in original.limbs
    ]
    # The reader puts its own body origin midway between the hips: the layout matches up to one shift.
    shift = np.concatenate([a.rest_joints - b.rest_joints for a, b in zip(loaded.limbs, original.limbs)])
    np.testing.assert_allclose(shift, np.broadcast_to(shift[0], shift.shape), atol=1e-5)
    for a, b in zip(loaded.limbs, original.limbs):
        np.testing.assert_allclose(a.bone_lengths, b.bone_lengths, rtol=1e-5)
    return shift[0]


@pytest.mark.slow
@pytest.mark.parametrize("name", ["spider", "mech_spider", "alien_crab"])
def test_a_reference_creature_exports_and_reads_back_with_the_same_limbs_and_walk(tmp_path, name):
    path = ecs_loco.export_gltf(name, tmp_path / f"{name}.glb", clips=("walk",))
    original = ecs_loco.reference_creature(name)
    loaded = ecs_loco.load_gltf(path)
    shift = _same_limbs(loaded, original)
    assert loaded.params["ride_height"] == pytest.approx(original.ride_height, abs=1e-5)
    # The baked walk survives the file: the same joint paths, relative to the body, every keyframe.
    walk = bake_clip(original, "walk")
    back = loaded.clips["walk"]
    assert len(back.times) == len(walk.times)
    np.testing.assert_allclose(back.joints - walk.joints, np.broadcast_to(shift, walk.joints.shape), atol=1e-4)
    np.testing.assert_allclose(back.cycle_motion, walk.cycle_motion, atol=1e-4)


@pytest.mark.slow
def test_the_exported_file_is_plain_gltf_with_skin_mesh_and_both_default_clips(tmp_path):
    path = ecs_loco.export_gltf("spider", tmp_path / "spider.glb")
    g = pygltflib.GLTF2().load(str(path))
    assert [a.name for a in g.animations] == ["walk", "idle"]
    assert len(g.skins) == 1 and len(g.skins[0].joints) == 1 + 8 * 4
    prim = g.meshes[0].primitives[0]
    assert prim.attributes.JOINTS_0 is not None and prim.attributes.NORMAL is not None
    assert g.accessors[prim.attributes.POSITION].min is not None
    # Model space: ground at y = 0, body above it, facing +Z.
    assert g.accessors[prim.attributes.POSITION].min[1] > -0.05


def test_a_centipede_exports_its_fourteen_legs_on_one_body(tmp_path):
    path = ecs_loco.export_gltf("centipede", tmp_path / "centipede.glb", clips=("idle",))
    loaded = ecs_loco.load_gltf(path)
    original = ecs_loco.reference_creature("centipede")
    # Sections are rigid joints in the file: they read back as one body carrying every leg.
    assert loaded.sections == 1
    assert [(l.name, l.side) for l in loaded.limbs] == [(l.name, l.side) for l in original.limbs]


@pytest.mark.slow
def test_a_loaded_rig_exports_with_its_own_skeleton_and_reads_back_the_same(tmp_path):
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "quad.glb", rigs.quadruped(bones=5)))
    back = ecs_loco.load_gltf(ecs_loco.export_gltf(spec, tmp_path / "quad_out.glb", clips=("idle",)))
    assert _found(back) == _found(spec)
    _same_limbs(back, spec)
    assert back.rig.names == spec.rig.names


@pytest.mark.slow
def test_the_fox_exports_textured_with_a_procedural_walk_and_reads_back(tmp_path):
    fox = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
    back = ecs_loco.load_gltf(ecs_loco.export_gltf(fox, tmp_path / "fox.glb", clips=("walk", "Walk")))
    assert _found(back) == _found(fox)
    _same_limbs(back, fox)
    assert set(back.clips) == {"walk", "Walk"}
    assert back.rig.meshes[0].image.shape == fox.rig.meshes[0].image.shape


def test_export_refuses_unknown_creatures_clips_and_folders(tmp_path):
    with pytest.raises(ValueError, match="unknown creature 'dragon'"):
        ecs_loco.export_gltf("dragon", tmp_path / "x.glb")
    with pytest.raises(ValueError, match="unknown clip 'dance'"):
        ecs_loco.export_gltf("spider", tmp_path / "x.glb", clips=("dance",))
    with pytest.raises(ValueError, match="does not exist"):
        ecs_loco.export_gltf("spider", tmp_path / "no" / "x.glb")
    with pytest.raises(TypeError, match="creature must be"):
        ecs_loco.export_gltf(3, tmp_path / "x.glb")


def test_a_recorded_run_over_hills_exports_and_reads_back_with_its_climb(tmp_path):
    from ecs_loco import Simulation, Terrain
    from ecs_loco.gltf.export import record_clip

    sim = Simulation(Terrain.hills(40.0, amplitude=0.6, wavelength=8.0, seed=2))
    crab = sim.spawn("alien_crab", x=0.0, z=-5.0)
    sim.drive(crab, forward=1.0)
    sim.run(1.0)
    run = record_clip(sim, crab, 2.0)
    assert not run.loop and run.duration == pytest.approx(2.0)
    assert np.ptp(run.root[:, 1]) > 0.05  # the body rose and fell with the hills
    back = ecs_loco.load_gltf(ecs_loco.export_gltf("alien_crab", tmp_path / "run.glb", clips=(run,)))
    clip = back.clips["run"]
    shift = _same_limbs(back, ecs_loco.reference_creature("alien_crab"))
    np.testing.assert_allclose(clip.joints - run.joints, np.broadcast_to(shift, run.joints.shape), atol=1e-4)
    np.testing.assert_allclose(clip.root[:, 1] - clip.root[0, 1], run.root[:, 1] - run.root[0, 1], atol=1e-4)
    with pytest.raises(ValueError, match="seconds must be a number > 0"):
        record_clip(sim, crab, 0)


# ---------------------------------------------------------------- matrix_to_quat


def _half_turn_axes():
    """Every axis with components in {-1, 0, 1}, the issue's (-1, 2, 3), and seeded random ones."""
    grid = [np.array(v, float) for v in np.ndindex(3, 3, 3)]
    axes = [v - 1.0 for v in grid if np.any(v != 1)]
    axes.append(np.array([-1.0, 2.0, 3.0]))
    axes += list(np.random.default_rng(17).normal(size=(50, 3)))
    return np.array([a / np.linalg.norm(a) for a in axes])


def test_matrix_to_quat_is_exact_for_half_turns_about_every_axis():
    from ecs_loco.gltf.export import matrix_to_quat
    from ecs_loco.core.rotations import quaternion_matrices

    axes = _half_turn_axes()
    q_true = np.concatenate([axes, np.zeros((len(axes), 1))], axis=1)  # 180 degrees: w = 0
    R = quaternion_matrices(q_true)
    q = matrix_to_quat(R)
    np.testing.assert_allclose(quaternion_matrices(q), R, atol=1e-12)
    # Same rotation, so the same quaternion up to sign.
    np.testing.assert_allclose(np.abs((q * q_true).sum(-1)), 1.0, atol=1e-12)
    # Just short of a half turn too, where the old sign rule had the least to go on.
    near = np.concatenate([axes * np.sin(0.5 * (np.pi - 1e-7)), np.full((len(axes), 1), np.cos(0.5 * (np.pi - 1e-7)))], 1)
    R_near = quaternion_matrices(near)
    np.testing.assert_allclose(quaternion_matrices(matrix_to_quat(R_near)), R_near, atol=1e-12)


def test_matrix_to_quat_round_trips_random_rotations_in_any_batch_shape():
    from ecs_loco.gltf.export import matrix_to_quat
    from ecs_loco.core.rotations import quaternion_matrices

    rng = np.random.default_rng(1234)
    q_true = rng.normal(size=(4, 250, 4))
    q_true /= np.linalg.norm(q_true, axis=-1, keepdims=True)
    R = quaternion_matrices(q_true)
    q = matrix_to_quat(R)
    assert q.shape == (4, 250, 4)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)
    assert np.all(q[..., 3] >= 0)
    np.testing.assert_allclose(quaternion_matrices(q), R, atol=1e-12)
    np.testing.assert_allclose(np.abs((q * q_true).sum(-1)), 1.0, atol=1e-12)
    np.testing.assert_allclose(matrix_to_quat(np.eye(3)), [0.0, 0.0, 0.0, 1.0])
    with pytest.raises(ValueError, match=r"R must have shape \(\.\.\., 3, 3\), got shape \(4, 4\)"):
        matrix_to_quat(np.eye(4))


# ---------------------------------------------------------------- tilt, sections, and the Khronos validator


@pytest.fixture(scope="module")
def centipede_run():
    """A centipede recorded turning over steep hills: its sections lean and yaw apart."""
    from ecs_loco import Simulation, Terrain
    from ecs_loco.gltf.export import record_clip

    sim = Simulation(Terrain.hills(40.0, amplitude=0.8, wavelength=6.0, seed=2))
    c = sim.spawn("centipede", x=0.0, z=-5.0)
    sim.drive(c, forward=1.0, turn=0.3)
    sim.run(0.5)
    return record_clip(sim, c, 0.5)


def test_a_recorded_run_exports_every_sections_tilt_and_position(tmp_path, centipede_run):
    from ecs_loco.gltf.reader import read_model, sample_locals, world_matrices

    run = centipede_run
    S = ecs_loco.reference_creature("centipede").sections
    assert run.section_rotation.shape == (len(run.times), S, 3, 3)
    tilt = np.degrees(np.arccos(np.clip(run.section_rotation[..., 1, 1], -1.0, 1.0)))
    assert tilt.max() > 3.0  # the hills lean the body: a level export would be wrong here
    model = read_model(ecs_loco.export_gltf("centipede", tmp_path / "run.glb", clips=(run,)))
    W = world_matrices(model, sample_locals(model, model.animations["run"], run.times))
    # Section joints come first in the file, head to tail; model space is the clip's frame, ground at y = 0.
    for s in range(S):
        np.testing.assert_allclose(W[:, s, :3, :3], run.section_rotation[:, s], atol=1e-5)
        np.testing.assert_allclose(W[:, s, :3, 3], run.root + run.section_pos[:, s], atol=1e-5)


def _validator():
    """(node, NODE_PATH) that can require the Khronos glTF validator, or skip."""
    import os
    import shutil
    import subprocess

    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not installed (the Khronos glTF validator runs on node)")
    paths = [p for p in os.environ.get("NODE_PATH", "").split(os.pathsep) if p]
    npm = shutil.which("npm")
    if npm is not None:
        root = subprocess.run([npm, "root", "-g"], capture_output=True, text=True, check=False).stdout.strip()
        paths.append(root)
    env_path = os.pathsep.join(paths)
    probe = subprocess.run([node, "-e", "require.resolve('gltf-validator')"], env={**os.environ, "NODE_PATH": env_path},
                           capture_output=True, check=False)
    if probe.returncode != 0:
        pytest.skip("npm package gltf-validator not found (npm install --prefix DIR gltf-validator; NODE_PATH=DIR/node_modules)")
    return node, env_path


_VALIDATE_JS = """
const fs = require('fs');
const validator = require('gltf-validator');
(async () => {
  const out = [];
  for (const f of process.argv.slice(1)) {
    const r = await validator.validateBytes(new Uint8Array(fs.readFileSync(f)));
    out.push({file: f, errors: r.issues.numErrors,
              messages: r.issues.messages.filter(m => m.severity === 0).slice(0, 10)});
  }
  console.log(JSON.stringify(out));
})().catch(e => { console.error(String(e)); process.exit(2); });
"""


@pytest.mark.slow  # bakes two idles and re-exports the Fox: ~10 s
def test_exported_files_pass_the_khronos_gltf_validator_with_no_errors(tmp_path, centipede_run):
    import json
    import os
    import subprocess

    node, node_path = _validator()
    files = [
        ecs_loco.export_gltf("centipede", tmp_path / "centipede_run.glb", clips=(centipede_run,)),
        ecs_loco.export_gltf("spider", tmp_path / "spider_idle.glb", clips=("idle",)),
    ]
    quad = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "quad.glb", rigs.quadruped(bones=4)))
    files.append(ecs_loco.export_gltf(quad, tmp_path / "quad_out.glb", clips=("idle",)))
    try:
        fox = ecs_loco.load_gltf(_model("fox/Fox.glb"), scale=0.01)
        files.append(ecs_loco.export_gltf(fox, tmp_path / "fox_out.glb", clips=("Walk",)))
    except pytest.skip.Exception:
        pass  # without the shared models, the files built here are checked
    done = subprocess.run([node, "-e", _VALIDATE_JS, *map(str, files)], capture_output=True, text=True, check=False,
                          env={**os.environ, "NODE_PATH": node_path}, timeout=120)
    assert done.returncode == 0, done.stderr
    reports = json.loads(done.stdout)
    assert [r["file"] for r in reports] == [str(f) for f in files]
    for r in reports:
        assert r["errors"] == 0, r
