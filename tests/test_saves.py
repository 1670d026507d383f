"""Save games are data: archives that load bit for bit, refuse anything else by ValueError, and never run code."""

from __future__ import annotations

import dataclasses
import io
import json
import math
import pickle
import zipfile

import numpy as np
import pytest

import ecs_loco
from ecs_loco import Simulation, Terrain, Tuning, archive
from ecs_loco import replay as replays
from ecs_loco.core.columns import Packed
from ecs_loco.gltf.rig import RigAnimation
from ecs_loco.snapshot import EXTRAS, FORMAT, KNOWN, VERSION, dumps, loads
from tests import rigs
from tests.mesh_scenes import square_floor


def same(a, b, where="snapshot") -> None:
    """Deep equality of plain data: same types, same keys, arrays equal in dtype, shape and bits."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} != {type(b).__name__}"
    if isinstance(a, dict):
        assert list(a) == list(b), f"{where}: keys {list(a)} != {list(b)}"
        for k in a:
            same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), f"{where}: lengths {len(a)} != {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{where}[{i}]")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, f"{where}: {a.dtype}{a.shape} != {b.dtype}{b.shape}"
        assert a.tobytes() == b.tobytes(), where
    else:
        assert a == b, f"{where}: {a!r} != {b!r}"


def small_sim() -> tuple[Simulation, int]:
    sim = Simulation(Terrain.flat(12.0), seed=4)
    spider = sim.spawn("spider", x=0.0, z=-2.0)
    sim.drive(spider, forward=1.0)
    sim.step(20)
    return sim, spider


def busy_sim() -> Simulation:
    """Every kind of saved state: sections that follow, a path, joint limits, a keyframe creature, obstacles."""
    terrain = Terrain.hills(40.0, amplitude=0.8, wavelength=9.0, seed=2)
    terrain.add_box((4.0, 0.5, 6.0), (2.0, 1.0, 0.5), yaw_deg=20.0)
    terrain.add_sphere((-3.0, 0.0, 5.0), 0.6, untraversable=True)
    sim = Simulation(terrain, seed=9)
    c = sim.spawn("centipede", x=-4.0, z=-6.0)
    sim.autopilot(c, [(-4.0, 8.0), (4.0, 8.0)], radius=0.7)
    s = sim.spawn("spider", x=4.0, z=-6.0, heading_deg=-20.0)
    sim.drive(s, forward=0.8, turn=0.2)
    sim.spawn_animated("spider", clip="idle", x=0.0, z=-12.0)
    gone = sim.spawn("alien_crab", x=8.0, z=0.0)
    sim.step(30)
    sim.despawn(gone)
    sim.step(5)
    return sim


def state(sim: Simulation) -> bytes:
    """Every packed column, the drawn joints and the metrics: what a walk's next ticks depend on."""
    w = sim.world
    parts = [w.joints.tobytes(), w.com.tobytes(), str(w.tick).encode()]
    for tables in (w.body, w.limb):
        for table in tables.values():
            parts += [col.tobytes() for col in table.columns.values()]
    parts += [repr(sorted(sim.metrics(c).items())).encode() for c in sim.creatures()]
    return b"".join(parts)


@pytest.fixture(scope="module")
def small():
    sim, spider = small_sim()
    return sim, spider, dumps(sim.snapshot())


# ---------------------------------------------------------------- round trips


def test_a_snapshot_dict_goes_to_bytes_and_back_equal_in_every_value_and_type():
    sim = busy_sim()
    snap = sim.snapshot()
    same(snap, loads(dumps(snap)))
    assert dumps(snap) == dumps(loads(dumps(snap)))


def test_a_busy_world_restored_from_bytes_walks_on_bit_for_bit():
    sim = busy_sim()
    data = dumps(sim.snapshot())
    again = Simulation.from_snapshot(data)
    animated = list(again._animated)
    for _ in range(40):
        sim.step()
        again.step()
    assert state(again) == state(sim)
    np.testing.assert_array_equal(again.animated_pose(animated[0])["joints"], sim.animated_pose(animated[0])["joints"])


def test_the_archive_is_an_npz_numpy_opens_without_pickle_and_names_no_module(small):
    _, _, data = small
    with np.load(io.BytesIO(data), allow_pickle=False) as npz:
        manifest = json.loads(bytes(npz["manifest.json"]))
        assert manifest["format"] == FORMAT and manifest["version"] == VERSION
        some = sorted(k for k in npz.files if k != "manifest.json")[0]
        spec = manifest["arrays"][some]
        assert npz[some].dtype.str == spec["dtype"] and list(npz[some].shape) == spec["shape"]
    text = zipfile.ZipFile(io.BytesIO(data)).read("manifest.json").decode()
    assert "ecs_loco" not in text and "__" not in text


def test_every_per_entity_attribute_of_a_saved_component_is_saved():
    derived = {"mid_joint"}  # recomputed from rest_joints
    for cls in KNOWN:
        if not issubclass(cls, Packed):
            continue
        slots = {n.lstrip("_") for k in cls.__mro__ for n in getattr(k, "__slots__", ()) if n not in ("_table", "_row")}
        assert slots - derived == set(EXTRAS.get(cls, ())), cls.__name__


def test_a_creature_loaded_from_gltf_keeps_its_rig_and_clips_through_a_save(tmp_path):
    path = ecs_loco.export_gltf("spider", tmp_path / "spider.glb", clips=("idle",))
    spec = ecs_loco.load_gltf(path)
    sim = Simulation(Terrain.flat(20.0))
    cid = sim.spawn(spec)
    sim.step(3)
    back = Simulation.from_snapshot(dumps(sim.snapshot()))
    rig, rig2 = sim.spec(cid).rig, back.spec(cid).rig
    assert rig2.names == rig.names
    np.testing.assert_array_equal(rig2.bind, rig.bind)
    np.testing.assert_array_equal(rig2.meshes[0].positions, rig.meshes[0].positions)
    assert rig2.meshes[0].positions.dtype == rig.meshes[0].positions.dtype
    assert set(back.spec(cid).clips) == set(sim.spec(cid).clips)



def _wave(rig, joints, degrees):
    """A RigAnimation turning ``joints`` about their own x axis, 0 -> ``degrees`` -> 0 over one second."""
    local = np.tile(rig.local_bind, (3, 1, 1, 1))
    for t, a in enumerate((0.0, math.radians(degrees), 0.0)):
        c, s = math.cos(a), math.sin(a)
        for j in joints:
            local[t, j, :3, :3] = local[t, j, :3, :3] @ np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])
    mats = np.empty_like(local)
    for j in range(rig.joint_count):
        p = rig.parents[j]
        mats[:, j] = local[:, j] if p < 0 else mats[:, p] @ local[:, j]
    return RigAnimation(np.array([0.0, 0.5, 1.0]), mats)


def test_a_living_body_restored_mid_walk_poses_on_exactly_as_the_uninterrupted_one(tmp_path):
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "quad.glb", rigs.quadruped(bones=3)))
    rig = spec.rig
    tail = [rig.names.index(n) for n in ("Tail1", "Tail2", "Neck")]
    rig.animations["Wave"] = _wave(rig, tail, 40.0)  # one of the rig's own clips: saved by name
    sim = Simulation(Terrain.hills(20.0, amplitude=0.1, wavelength=4.0, seed=1), seed=3)
    a, b = sim.spawn(spec, x=-1.5), sim.spawn(spec, x=1.5)
    sim.drive(a, forward=0.8, turn=0.3)
    sim.drive(b, forward=0.6)
    sim.run(0.5)
    sim.look_at(a, (3.0, 0.8, 4.0))
    sim.layer_clip(a, "Wave", weight=0.7)
    sim.set_ik_weight(a, 0, 0.5)
    sim.layer_clip(b, _wave(rig, tail, -30.0), bones=["Tail1", "Tail2"])  # a game's own animation: saved by its keys
    sim.set_ik_weight(b, 1, 0.0, seconds=0.5)  # handed over while the save is taken
    sim.step(7)
    saved = sim.snapshot()
    back = Simulation.from_snapshot(dumps(saved))
    settled = dict(saved, living=None)  # what a save without the living body would restore
    forgetful = Simulation.from_snapshot(dumps(settled))
    differs = False
    for _ in range(20):
        for s in (sim, back, forgetful):
            s.step(1)
        for c in (a, b):
            want = sim.bone_matrices(c)
            assert np.array_equal(back.bone_matrices(c), want)
            assert np.array_equal(back.ik_weights(c), sim.ik_weights(c))
            differs |= not np.allclose(forgetful.bone_matrices(c), want, atol=1e-6)
    assert differs
    held = {d["creature"]: d["state"] for d in saved["living"]["creatures"]}
    assert 0.0 < held[b]["ik_weight"][1] < 1.0 and held[b]["layer"]["clip"] is None
    assert held[a]["layer"]["clip"] == "Wave" and held[a]["ik_weight"][0] == 0.5 and held[a]["target"] is not None
    # Restored into the simulation it was taken from, it runs the same ticks again.
    sim.restore(saved)
    sim.step(20)
    for c in (a, b):
        np.testing.assert_array_equal(sim.bone_matrices(c), back.bone_matrices(c))


def test_a_recording_replays_the_living_body_calls_to_the_same_bones(tmp_path):
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "quad.glb", rigs.quadruped(bones=3)))
    rig = spec.rig
    rig.animations["Wave"] = _wave(rig, [rig.names.index(n) for n in ("Tail1", "Neck")], 40.0)
    sim = Simulation(Terrain.flat(20.0), seed=2)
    c = sim.spawn(spec)
    sim.drive(c, forward=0.7, turn=0.2)
    sim.step(10)
    rec = sim.record_inputs()
    sim.look_at(c, (2.0, 0.6, 3.0))
    sim.step(5)
    sim.layer_clip(c, "Wave", bones=("Tail1", "Neck"), weight=0.8)
    sim.set_ik_weight(c, spec.limbs[1].name, 0.0, seconds=0.3)
    sim.step(12)
    sim.look_at(c, None)
    sim.step(6)
    assert [e[0] for e in rec.events if e[0] != "step"] == ["look_at", "layer_clip", "set_ik_weight", "look_at"]
    again = replays.replay(replays.dumps(rec)).sim
    np.testing.assert_array_equal(again.bone_matrices(c), sim.bone_matrices(c))
    np.testing.assert_array_equal(again.ik_weights(c), sim.ik_weights(c))
    sim.layer_clip(c, _wave(rig, [rig.names.index("Tail2")], 10.0))
    with pytest.raises(TypeError):
        replays.dumps(rec)


def test_a_clip_keeps_its_section_rotations_through_a_save():
    spec = ecs_loco.reference_creature("centipede")
    T, S = 5, spec.sections
    times = np.linspace(0.0, 1.0, T)
    joints = np.zeros((T, 1, 3, 3))
    joints[..., 1] = joints[..., 2] = 0.5
    section_pos = np.zeros((T, S, 3))
    section_pos[..., 2] = -np.arange(S) * spec.section_spacing
    level = ecs_loco.Clip("level", times, joints, np.zeros((T, 3)), section_pos, np.zeros((T, S)))
    tilt = np.radians(np.linspace(0.0, 8.0, T))[:, None] * np.linspace(0.5, 1.0, S)[None, :]
    c, s = np.cos(tilt), np.sin(tilt)
    rot = np.zeros((T, S, 3, 3))
    rot[..., 0, 0], rot[..., 1, 1], rot[..., 1, 2], rot[..., 2, 1], rot[..., 2, 2] = 1.0, c, -s, s, c
    leaning = dataclasses.replace(level, name="leaning", section_rotation=rot)
    sim = Simulation(Terrain.flat(20.0))
    cid = sim.spawn(dataclasses.replace(spec, clips={"level": level, "leaning": leaning}))
    sim.step(2)
    back = Simulation.from_snapshot(dumps(sim.snapshot()))
    got = back.spec(cid).clips
    np.testing.assert_array_equal(got["leaning"].section_rotation, rot)
    assert got["level"].section_rotation is None
    # A save from before section rotations were saved still loads: its clips have none.
    old = sim.snapshot()
    for d in old["clips"]:
        del d["section_rotation"]
    assert Simulation.from_snapshot(dumps(old)).spec(cid).clips["leaning"].section_rotation is None


# ---------------------------------------------------------------- refusals


class _Plant:
    """Unpickling this writes a file: what a crafted save would do if it were ever unpickled."""

    def __init__(self, target: str) -> None:
        self.target = target

    def __reduce__(self):
        return (open, (self.target, "w"))


def test_a_crafted_pickle_is_refused_and_its_code_never_runs(tmp_path, small):
    sim, _, _ = small
    target = tmp_path / "pwned"
    crafted = pickle.dumps({"version": VERSION, "payload": _Plant(str(target))})
    before = dumps(sim.snapshot())
    for load in (loads, sim.restore, Simulation.from_snapshot, replays.loads, replays.replay):
        with pytest.raises(ValueError, match="pickle"):
            load(crafted)
    assert not target.exists()
    assert dumps(sim.snapshot()) == before


def test_a_pickle_inside_an_npy_member_is_refused_and_never_loaded(tmp_path, small):
    _, _, data = small
    target = tmp_path / "pwned"
    zin = zipfile.ZipFile(io.BytesIO(data))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as zout:
        for info in zin.infolist():
            body = zin.read(info.filename)
            if info.filename == "a0.npy":
                npy = io.BytesIO()
                np.lib.format.write_array(npy, np.array([_Plant(str(target))], dtype=object), allow_pickle=True)
                body = npy.getvalue()
            zout.writestr(info.filename, body)
    with pytest.raises(ValueError, match="dtype"):
        loads(out.getvalue())
    assert not target.exists()


def test_every_truncation_is_refused_with_a_value_error_and_the_simulation_is_untouched(small):
    sim, spider, data = small
    before = dumps(sim.snapshot())
    for cut in sorted({*range(64), *np.linspace(64, len(data) - 1, 120).astype(int).tolist()}):
        with pytest.raises(ValueError):
            sim.restore(data[:cut])
    assert dumps(sim.snapshot()) == before
    sim.step(1)
    assert sim.creatures() == [spider]


def test_flipped_bytes_raise_nothing_but_value_error_and_never_load_altered_values(small):
    _, _, data = small
    original = loads(data)
    rng = np.random.default_rng(15)
    refused = 0
    for _ in range(300):
        bad = bytearray(data)
        for i in rng.integers(0, len(bad), size=int(rng.integers(1, 4))):
            bad[i] ^= int(rng.integers(1, 256))
        try:
            got = loads(bytes(bad))
        except ValueError:
            refused += 1
        else:
            # Only header fields zip does not read (times, attributes, local copies of sizes) were hit.
            same(got, original)
    assert refused > 200


def test_a_newer_version_is_refused_naming_both_versions(small):
    sim, _, _ = small
    snap = sim.snapshot()
    newer = archive.pack(dict(snap, version=VERSION + 1), FORMAT, VERSION + 1)
    with pytest.raises(ValueError, match=f"version {VERSION + 1}.*up to version {VERSION}"):
        loads(newer)
    with pytest.raises(ValueError, match="version"):
        sim.restore(dict(snap, version=VERSION + 1))


@pytest.mark.parametrize("kind", ["plain npz", "other format", "extra member", "bad manifest", "empty zip"])
def test_a_foreign_archive_is_refused(small, kind):
    sim, _, data = small
    buf = io.BytesIO()
    if kind == "plain npz":
        np.savez(buf, positions=np.zeros((3, 3)))
    elif kind == "other format":
        buf.write(archive.pack(sim.snapshot(), "somebody else's save", 1))
    elif kind == "empty zip":
        zipfile.ZipFile(buf, "w").close()
    else:
        zin = zipfile.ZipFile(io.BytesIO(data))
        with zipfile.ZipFile(buf, "w") as zout:
            for info in zin.infolist():
                body = zin.read(info.filename)
                if kind == "bad manifest" and info.filename == "manifest.json":
                    body = b'{"format": "ecs-loco snapshot", "version": 2, "arrays": {}, "data": []}'
                zout.writestr(info.filename, body)
            if kind == "extra member":
                zout.writestr("../../evil.py", b"import os")
    before = dumps(sim.snapshot())
    with pytest.raises(ValueError, match="not an ecs-loco snapshot"):
        sim.restore(buf.getvalue())
    assert dumps(sim.snapshot()) == before


def _tampered(snap: dict, change) -> dict:
    snap = loads(dumps(snap))  # a deep copy
    change(snap)
    return snap


TAMPERINGS = {
    "column dtype": (lambda s: s["components"]["Transform"]["columns"].update(
        position=s["components"]["Transform"]["columns"]["position"].astype(np.float32)), "float64"),
    "column shape": (lambda s: s["components"]["Limb"]["columns"].update(
        tip=s["components"]["Limb"]["columns"]["tip"][:, :2]), "shape"),
    "missing column": (lambda s: s["components"]["Body"]["columns"].pop("step_size"), "step_size"),
    "nan in a column": (lambda s: s["components"]["TipConstraint"]["columns"]["position"].__setitem__((0, 1), np.nan),
                        "finite"),
    "inf in a column": (lambda s: s["components"]["Motion"]["columns"]["velocity"].__setitem__((0, 0), np.inf),
                        "finite"),
    "nan in the centre of mass": (lambda s: s["com"]["values"].__setitem__((0, 0), np.nan), "finite"),
    "bad dt": (lambda s: s.update(dt=-1.0), "dt"),
    "unknown table": (lambda s: s["components"].update(Colliders={}), "Colliders"),
    "dangling limb link": (lambda s: s["components"]["Limb"]["opposite"].__setitem__(0, 999), "999"),
    "opposites on one side": (lambda s: s["components"]["Limb"]["side"].__setitem__(
        1, s["components"]["Limb"]["side"][0]), "side"),
    "limb opposite a body": (lambda s: s["components"]["Limb"]["opposite"].__setitem__(
        0, s["creatures"][0]["bodies"][0]), "lacks"),
    "zero-length bone": (lambda s: s["components"]["Limb"]["rest_joints"]["values"].__setitem__(slice(0, 9), 0.0),
                         "bone"),
    "ragged sizes that do not add up": (lambda s: s["components"]["Limb"]["rest_joints"]["shapes"].__setitem__(
        (0, 0), 99), "shape"),
    "unknown tuning section": (lambda s: s["tuning"].update(nonsense={}), "nonsense"),
    "tuning out of range": (lambda s: s["tuning"]["traversability"].update(trim=5.0), "trim"),
    "rng of another kind": (lambda s: s["rng"].update(bit_generator="MT19937"), "rng"),
    "creature without its limbs": (lambda s: s["creatures"][0].update(limbs=[]), "limbs"),
    "metrics of a stranger": (lambda s: s["metrics"].update(creatures=[12345]), "creature"),
    "spec that does not validate": (lambda s: s["specs"][0].update(sections=0), "sections"),
    "terrain with nan": (lambda s: s["terrain"]["heights"].__setitem__((0, 0), np.nan), "finite"),
    "a tuple for a list": (lambda s: s.update(gone=(1, 2)), "gone"),
}


@pytest.mark.parametrize("label", list(TAMPERINGS))
def test_a_save_with_wrong_values_is_refused_by_name_and_changes_nothing(small, label):
    sim, spider, _ = small
    change, words = TAMPERINGS[label]
    bad = _tampered(sim.snapshot(), change)
    before = dumps(sim.snapshot())
    entities = sim.entities(spider)
    with pytest.raises(ValueError, match=words):
        sim.restore(bad)
    with pytest.raises(ValueError, match=words):
        Simulation.from_snapshot(bad)
    assert dumps(sim.snapshot()) == before and sim.entities(spider) == entities


def test_an_unmeasured_autopilot_best_may_be_infinite():
    sim = Simulation(Terrain.flat(20.0))
    cid = sim.spawn("spider")
    sim.autopilot(cid, [(0.0, 5.0)])
    snap = sim.snapshot()
    assert np.isinf(snap["components"]["Autopilot"]["columns"]["best"]).all()
    Simulation.from_snapshot(dumps(snap)).step(2)


# ---------------------------------------------------------------- tuning


def test_a_simulation_runs_with_the_tuning_it_is_given_and_saves_it():
    tuned = Tuning().replace(traversability={"trim": 0.9})
    sim = Simulation(Terrain.flat(20.0), tuning=tuned)
    assert sim.tuning is tuned and sim.world.tuning is tuned
    back = Simulation.from_snapshot(dumps(sim.snapshot()))
    assert back.tuning == tuned


def test_set_tuning_takes_a_record_or_a_dict_and_refuses_bad_values_changing_nothing():
    sim = Simulation(Terrain.flat(20.0))
    sim.set_tuning(traversability={"foot_clearance": 0.02})
    assert sim.tuning.traversability.foot_clearance == 0.02
    record = sim.tuning.traversability.replace(trim=0.5)
    assert sim.set_tuning(traversability=record) is None
    assert sim.tuning.traversability == record
    before = sim.tuning
    for bad, error in (({"trim": 2.0}, ValueError), ({"trim": "x"}, TypeError), ({"nope": 1.0}, TypeError), (3, TypeError)):
        with pytest.raises(error):
            sim.set_tuning(traversability=bad)
    with pytest.raises(TypeError, match="nonsense"):
        sim.set_tuning(nonsense={})
    assert sim.tuning is before


def test_a_tuning_changed_mid_walk_changes_the_walk_and_restores_with_the_snapshot():
    def walk(trim):
        terrain = Terrain.flat(20.0)
        for x, z in ((0.6, 0.0), (-0.7, 1.5), (0.5, 3.0), (-0.4, 4.5)):
            terrain.add_sphere((x, 0.0, z), 0.4, untraversable=True)
        sim = Simulation(terrain, seed=4)
        sim.drive(sim.spawn("spider", x=0.0, z=-2.5), forward=1.0)
        sim.step(1)
        if trim is not None:
            sim.set_tuning(traversability={"trim": trim})
        snap = sim.snapshot()
        sim.step(180)
        return sim, snap

    default, _ = walk(None)
    tuned, snap = walk(0.3)
    again = Simulation.from_snapshot(snap)
    again.step(180)
    assert state(again) == state(tuned)
    assert again.tuning.traversability.trim == 0.3
    assert state(tuned) != state(default)


# ---------------------------------------------------------------- recordings


def test_a_recording_goes_to_bytes_and_replays_to_the_same_bits():
    sim, spider = small_sim()
    rec = sim.record_inputs()
    spec = ecs_loco.reference_creature("alien_crab")
    crab = sim.spawn(spec, x=3.0, z=2.0)
    sim.autopilot(crab, [(3.0, 5.0)])
    sim.set_tuning(traversability={"trim": 0.9})
    sim.set_params(spider, step_size_scale=0.9)
    sim.step(30)
    data = replays.dumps(rec)
    back = replays.loads(data)
    assert [e[0] for e in back.events] == [e[0] for e in rec.events]
    same(back.start, rec.start)
    played = replays.replay(data)
    assert state(played.sim) == state(sim)
    assert played.sim.spec(played.ids[crab]).name == "alien_crab"


def test_a_recording_with_a_call_it_does_not_know_is_refused(small):
    sim, _, _ = small
    rec = sim.record_inputs()
    sim.step(1)
    sim.stop_recording()
    tree = {"start": rec.start, "specs": [], "clips": [],
            "events": [{"call": "__import__", "args": ["os"], "kwargs": {}, "result": None}]}
    with pytest.raises(ValueError, match="__import__"):
        replays.loads(archive.pack(tree, "ecs-loco recording", 1))


def _leaves(v, path=()):
    if isinstance(v, dict):
        for k, x in v.items():
            yield from _leaves(x, (*path, k))
    elif isinstance(v, list):
        for i, x in enumerate(v[:2]):
            yield from _leaves(x, (*path, i))
    if path:
        yield path


def test_any_value_of_a_snapshot_replaced_by_junk_is_refused_by_value_error_or_restores_into_a_world_that_ticks(small):
    sim, _, data = small
    paths = list(_leaves(loads(data)))
    junk = [None, "x", -1, 10**40, 1.5, True, [], {}, np.zeros(0), np.zeros((2, 2)), np.full(3, np.nan), [1, 2]]
    rng = np.random.default_rng(3)
    other = Simulation(Terrain.flat(12.0))
    for _ in range(100):
        snap = loads(data)
        path = paths[int(rng.integers(len(paths)))]
        target = snap
        for k in path[:-1]:
            target = target[k]
        target[path[-1]] = junk[int(rng.integers(len(junk)))]
        try:
            other.restore(snap)
        except ValueError:
            continue
        other.step(1)
        assert np.all(np.isfinite(other.world.joints)), path


# ---------------------------------------------------------------- mesh grounds

def _platform(t: int) -> np.ndarray:
    m = np.eye(4)
    m[0, 3] = 0.4 * np.sin(t / 30.0)
    m[1, 3] = 0.1 * (1.0 - np.cos(t / 40.0))
    return m


def mesh_sim() -> tuple[Simulation, int, int]:
    """A spider riding a moving platform on a ground of several meshes: flags, materials, a turned mesh, an id gap."""
    from ecs_loco.core.mesh.shapes import box_mesh

    g = square_floor(15.0, material="grass", climbable=False)
    gone = g.add_mesh(*box_mesh(np.array([5.0, 0.5, 5.0]), np.array([1.0, 1.0, 1.0]), 0.0))
    rock = g.add_mesh(*box_mesh(np.array([-4.0, 0.3, 3.0]), np.array([1.5, 0.6, 1.5]), 0.0), raised=True,
                      material="rock", name="rock")
    turn = np.eye(4)
    turn[:3, :3] = [[np.cos(0.4), 0.0, np.sin(0.4)], [0.0, 1.0, 0.0], [-np.sin(0.4), 0.0, np.cos(0.4)]]
    g.set_transform(rock, turn)
    g.add_mesh(*box_mesh(np.array([6.0, 1.0, 0.0]), np.array([0.4, 2.0, 6.0]), 0.0), untraversable=True)
    pad = g.add_mesh(*box_mesh(np.array([0.0, 0.1, 0.0]), np.array([5.0, 0.2, 5.0]), 0.0), raised=True,
                     moving=True, material="wood")
    g.remove_mesh(gone)
    sim = Simulation(g, seed=3)
    s = sim.spawn("spider", x=0.0, z=-0.5)
    sim.drive(s, forward=0.4, turn=0.1)
    for t in range(40):
        g.set_transform(pad, _platform(t))
        sim.step()
    return sim, s, pad


def _ride(sim: Simulation, pad: int, start: int, ticks: int) -> None:
    for t in range(start, start + ticks):
        sim.terrain.set_transform(pad, _platform(t))
        sim.step()


def test_a_simulation_on_a_mesh_ground_saves_its_meshes_and_continues_bit_for_bit():
    from ecs_loco import MeshGround

    sim, spider, pad = mesh_sim()
    snap = sim.snapshot()
    assert snap["terrain"]["kind"] == "mesh" and snap["riding"] is not None
    same(snap, loads(dumps(snap)))
    again = Simulation.from_snapshot(dumps(snap))
    g, h = sim.terrain, again.terrain
    assert isinstance(h, MeshGround) and h is not g and h.mesh_ids == g.mesh_ids
    for k in g.mesh_ids:
        assert h.material_of(k) == g.material_of(k) and h.climbable(k) == g.climbable(k)
        np.testing.assert_array_equal(h.transform(k), g.transform(k))
    assert h.add_mesh(*g.mesh_faces(0)) == g.add_mesh(*g.mesh_faces(0))  # the next id carries on
    _ride(sim, pad, 40, 60)
    _ride(again, pad, 40, 60)
    assert state(again) == state(sim)
    assert sim.metrics(spider)["foot_skate_max_m"] == 0.0


def _climbing_sim() -> tuple[Simulation, int]:
    """A spider driven at a climbable wall from just before it, on a floor of triangles."""
    from ecs_loco.core.mesh.shapes import box_mesh

    g = square_floor(10.0, climbable=False)
    g.add_mesh(*box_mesh(np.array([0.0, 1.5, 2.0]), np.array([8.0, 3.0, 2.0]), 0.0), climbable=True)
    sim = Simulation(g, seed=4)
    spider = sim.spawn("spider", x=0.0, z=-0.6)
    sim.drive(spider, forward=1.0)
    return sim, spider


def test_a_simulation_saved_mid_climb_continues_the_climb_bit_for_bit():
    sim, spider = _climbing_sim()
    for _ in range(90):
        sim.step()
    assert sim.world.climb.climbing.any()  # on the climb path, part way up the wall
    snap = sim.snapshot()
    same(snap, loads(dumps(snap)))
    again = Simulation.from_snapshot(dumps(snap))
    for _ in range(40):
        sim.step()
        again.step()
    assert state(again) == state(sim)
    a, b = again.world.climb.state(), sim.world.climb.state()
    for k in b:
        if k not in ("bodies", "limbs"):  # entity ids are renumbered on a restore
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert sim.pose(spider).body_rotation[1, 1] < 0.9  # still on the wall: the climb itself was restored


def test_a_terrains_material_is_saved():
    t = Terrain.flat(12.0)
    t.material = "snow"
    sim = Simulation(t, seed=1)
    sim.spawn("spider")
    again = Simulation.from_snapshot(dumps(sim.snapshot()))
    assert again.terrain.material == "snow"
    old = sim.snapshot()
    del old["terrain"]["material"]  # a save from before materials were saved
    assert Simulation.from_snapshot(old).terrain.material is None


@pytest.mark.parametrize("label, change", [
    ("vertices", lambda m: m["vertices"].__setitem__((0, 0), np.nan)),
    ("faces", lambda m: m["faces"].__setitem__((0, 0), 10**6)),
    ("matrix", lambda m: m["matrix"].__setitem__((0, 0), 2.0)),
    ("rows", lambda m: m.__setitem__("rows", m["rows"][:-1])),
    ("degenerate", lambda m: m["faces"].__setitem__(0, [0, 0, 1])),
    ("flag", lambda m: m.__setitem__("raised", 1)),
])
def test_a_saved_mesh_ground_with_a_bad_mesh_is_refused_by_name(label, change):
    sim, _, _ = mesh_sim()
    snap = loads(dumps(sim.snapshot()))
    change(snap["terrain"]["meshes"][1])
    before = state(sim)
    with pytest.raises(ValueError, match=r"snapshot\.terrain"):
        sim.restore(snap)
    assert state(sim) == before
@pytest.mark.slow
def test_junk_in_a_saved_living_body_is_refused_by_value_error_or_poses_finite_bones(tmp_path):
    spec = ecs_loco.load_gltf(rigs.write_rig(tmp_path / "quad.glb", rigs.quadruped(bones=3)))
    rig = spec.rig
    rig.animations["Wave"] = _wave(rig, [rig.names.index("Tail1")], 30.0)
    sim = Simulation(Terrain.flat(12.0))
    c = sim.spawn(spec)
    sim.drive(c, forward=0.8)
    sim.look_at(c, (1.0, 0.5, 3.0))
    sim.layer_clip(c, "Wave", weight=0.5)
    sim.set_ik_weight(c, 0, 0.0, seconds=0.5)
    sim.step(5)
    data = dumps(sim.snapshot())
    by_key = _wave(rig, [rig.names.index("Tail2")], 20.0)
    snap = loads(data)
    snap["living"]["creatures"][0]["state"]["layer"].update(clip=None, times=by_key.times, mats=by_key.mats)
    keyed = dumps(snap)  # a layer saved by its keys as well as one saved by name
    junk = [None, "x", "Wave", -1, 10**40, 1.5, True, [], {}, np.zeros(0), np.zeros((2, 2)), np.full(3, np.nan),
            np.ones(3, bool), [1, 2]]
    other = Simulation(Terrain.flat(12.0))
    rng = np.random.default_rng(5)
    for saved in (data, keyed):
        paths = [p for p in _leaves(loads(saved)) if p[0] == "living"]
        assert len(paths) > 15
        for _ in range(15):
            path, j = paths[int(rng.integers(len(paths)))], junk[int(rng.integers(len(junk)))]
            snap = loads(saved)
            target = snap
            for k in path[:-1]:
                target = target[k]
            target[path[-1]] = j
            try:
                other.restore(snap)
            except ValueError:
                continue
            other.step(1)
            assert np.all(np.isfinite(other.bone_matrices(c))), (path, j)
