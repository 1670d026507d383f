"""A seeded mutation fuzzer for the glTF loader: real files broken in the ways files from elsewhere break.

Each case takes one base file (a rig built in :mod:`tests.rigs`, or a shared
model when present), applies one mutation (bytes flipped, the file cut short,
the JSON broken, or one field of an accessor, buffer view, buffer, node tree,
skin, mesh or animation set to a bad value, or the binary data under an
accessor overwritten) and loads the result. The outcome is ``"loaded"``
(then the creature spawns and ticks, and must stay finite), ``"refused"``
(a ``ValueError``), or the name of whatever else escaped: that is a crash.

Run it big from the repository root::

    python -m tests.gltf_fuzz --count 600 [--timeout 10]

which prints a table of outcomes per mutation kind and every crash.
"""

from __future__ import annotations

import argparse
import collections
import copy
import json
import math
import pathlib
import signal
import struct
import sys
import time
from dataclasses import dataclass

import numpy as np

from tests import rigs

EVIL = (-1, 0, 1, 3, -7, 2**31 - 1, 2**32 + 5, 10**15, 1e300, -0.5, 2.5, "x", None, [], {}, True, float("nan"))
HUGE = (2**31 - 1, 2**32, 10**12, 10**18)


@dataclass(frozen=True)
class Base:
    """A file to mutate and the scale it loads at."""

    name: str
    path: pathlib.Path
    scale: float = 1.0


@dataclass(frozen=True)
class Outcome:
    base: str
    seed: int
    kind: str
    detail: str
    result: str  # "loaded", "refused", "timeout", "nan", or an exception type name
    message: str
    seconds: float  # to load or refuse the file


# ---------------------------------------------------------------- bases


def rig_bases(folder: pathlib.Path) -> list[Base]:
    """Small rigs built in code: a spider with a clip (.glb), a quadruped (.glb) and the spider as text glTF."""
    times = np.linspace(0.0, 1.0, 6)
    body = np.array([0.0, 0.5, 0.0])
    wiggle = {"Body": (times, body + np.outer(np.sin(times * 2 * np.pi), [0.0, 0.03, 0.0]))}
    return [
        Base("spider", rigs.write_rig(folder / "spider.glb", rigs.spider(legs_per_side=2, bones=3), animation=wiggle)),
        Base("quadruped", rigs.write_rig(folder / "quadruped.glb", rigs.quadruped(bones=3))),
        Base("spider_text", rigs.write_rig(folder / "spider_text.gltf", rigs.spider(legs_per_side=2, bones=3),
                                           fmt="gltf", animation=wiggle)),
    ]


def model_bases(models: pathlib.Path | None) -> list[Base]:
    """The shared models that exist (none when the folder is absent)."""
    out = []
    for name, rel, scale in (("fox", "fox/Fox.glb", 0.01), ("robot", "robot_expressive/RobotExpressive.glb", 1.0)):
        if models is not None and (models / rel).is_file():
            out.append(Base(name, models / rel, scale))
    return out


# ---------------------------------------------------------------- the container


def split(data: bytes) -> tuple[dict, bytes | None, bool]:
    """(JSON document, binary chunk or None, whether the file is a .glb) of a well-formed base file."""
    if data[:4] == b"glTF":
        n = struct.unpack_from("<I", data, 12)[0]
        doc = json.loads(data[20 : 20 + n])
        rest = data[20 + n :]
        blob = rest[8 : 8 + struct.unpack_from("<I", rest, 0)[0]] if len(rest) >= 8 else None
        return doc, blob, True
    return json.loads(data), None, False


def pack(doc: dict | str, blob: bytes | None, glb: bool) -> bytes:
    text = (doc if isinstance(doc, str) else json.dumps(doc)).encode()
    if not glb:
        return text
    text += b" " * (-len(text) % 4)
    chunks = struct.pack("<II", len(text), 0x4E4F534A) + text
    if blob is not None:
        blob = blob + b"\0" * (-len(blob) % 4)
        chunks += struct.pack("<II", len(blob), 0x004E4942) + blob
    return struct.pack("<III", 0x46546C67, 2, 12 + len(chunks)) + chunks


# ---------------------------------------------------------------- mutations


def _pick(rng, seq):
    return seq[int(rng.integers(len(seq)))]


def _evil(rng):
    return _pick(rng, EVIL)


def _items(doc, key):
    v = doc.get(key)
    return v if isinstance(v, list) and v else None


def _set_field(rng, doc, key, fields):
    items = _items(doc, key)
    if not items:
        return None
    i = int(rng.integers(len(items)))
    f = _pick(rng, fields)
    v = _pick(rng, HUGE) if f == "count" and rng.random() < 0.4 else _evil(rng)
    if not isinstance(items[i], dict):
        return None
    items[i][f] = v
    return f"{key}[{i}].{f} = {v!r}"


def _accessor_region(doc, blob, a):
    """(offset, length) in the binary chunk of accessor ``a``'s data, or None."""
    try:
        acc = doc["accessors"][a]
        view = doc["bufferViews"][acc["bufferView"]]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        return start, view["byteLength"] - acc.get("byteOffset", 0)
    except (KeyError, IndexError, TypeError):
        return None


def _overwrite(rng, doc, blob, a, values: np.ndarray):
    region = _accessor_region(doc, blob, a)
    if region is None or blob is None:
        return None
    start, length = region
    raw = values.tobytes()[:length]
    out = bytearray(blob)
    out[start : start + len(raw)] = raw
    return bytes(out)


def mutate(data: bytes, rng: np.random.Generator) -> tuple[str, str, bytes]:
    """(kind, detail, mutated bytes) of one random mutation of a well-formed file."""
    doc, blob, glb = split(data)
    kinds = ["flip_bytes", "truncate", "broken_json", "accessor", "buffer_view", "buffer", "node_tree",
             "node_value", "skin", "mesh", "animation", "data", "huge_count", "any_value", "drop_key", "plausible"]
    kind = _pick(rng, kinds)
    doc = copy.deepcopy(doc)
    detail = None
    if kind == "flip_bytes":
        out = bytearray(data)
        k = int(rng.integers(1, 9))
        for i in rng.integers(0, len(out), k):
            out[int(i)] ^= 1 << int(rng.integers(8))
        return kind, f"{k} bits", bytes(out)
    if kind == "truncate":
        n = int(rng.integers(0, len(data)))
        out = bytearray(data[:n])
        patched = glb and n >= 12 and rng.random() < 0.5
        if patched:  # the header agrees with the cut, so the chunks and buffers must notice
            out[8:12] = struct.pack("<I", n)
        return kind, f"at {n} of {len(data)}{' (header patched)' if patched else ''}", bytes(out)
    if kind == "broken_json":
        text = json.dumps(doc)
        cut = int(rng.integers(1, len(text)))
        how = _pick(rng, ("cut", "drop", "insert"))
        if how == "cut":
            text = text[:cut]
        elif how == "drop":
            text = text[:cut] + text[cut + 1 :]
        else:
            text = text[:cut] + '}[,"'[int(rng.integers(4))] + text[cut:]
        return kind, f"{how} at {cut}", pack(text, blob, glb)
    if kind == "accessor":
        detail = _set_field(rng, doc, "accessors", ("count", "byteOffset", "componentType", "type", "bufferView",
                                                    "normalized", "sparse"))
    elif kind == "buffer_view":
        detail = _set_field(rng, doc, "bufferViews", ("byteOffset", "byteLength", "byteStride", "buffer"))
    elif kind == "buffer":
        items = _items(doc, "buffers")
        if items:
            if rng.random() < 0.5:
                detail = _set_field(rng, doc, "buffers", ("byteLength", "uri"))
            else:
                uri = _pick(rng, ("/etc/passwd", "../../../etc/passwd", "http://example.com/x.bin", "data:,abc",
                                  "data:application/octet-stream;base64,@@@", "nothere.bin", ""))
                items[0]["uri"] = uri
                detail = f"buffers[0].uri = {uri!r}"
    elif kind == "node_tree":
        nodes = _items(doc, "nodes")
        if nodes:
            n = len(nodes)
            how = _pick(rng, ("cycle", "self", "out_of_range", "negative", "two_parents", "not_a_list", "scene"))
            i = int(rng.integers(n))
            kids = nodes[i].setdefault("children", [])
            if how == "cycle":
                parent = {c: p for p, nd in enumerate(nodes) for c in nd.get("children", [])}
                a = i
                while a in parent:
                    a = parent[a]
                leaf = i
                while nodes[leaf].get("children"):
                    leaf = nodes[leaf]["children"][0]
                nodes[leaf].setdefault("children", []).append(a)
                detail = f"nodes[{leaf}] gets its ancestor {a} as a child"
            elif how == "self":
                kids.append(i)
                detail = f"nodes[{i}] is its own child"
            elif how == "out_of_range":
                kids.append(n + int(rng.integers(0, 5)))
                detail = f"nodes[{i}].children gets {kids[-1]}"
            elif how == "negative":
                kids.append(-1)
                detail = f"nodes[{i}].children gets -1"
            elif how == "two_parents":
                j = int(rng.integers(n))
                kids.append(j)
                detail = f"nodes[{i}] also parents node {j}"
            elif how == "not_a_list":
                nodes[i]["children"] = _evil(rng)
                detail = f"nodes[{i}].children = {nodes[i]['children']!r}"
            else:
                scenes = _items(doc, "scenes")
                if scenes:
                    scenes[0]["nodes"] = [n + 3, -2]
                    detail = "scenes[0].nodes out of range"
    elif kind == "node_value":
        nodes = _items(doc, "nodes")
        if nodes:
            i = int(rng.integers(len(nodes)))
            f = _pick(rng, ("translation", "rotation", "scale", "matrix", "mesh", "skin", "name"))
            v = _pick(rng, ([float("nan")] * 3, [0.0, 0.0, 0.0, 0.0], [1e308, 1e308, 1e308], [0.0, 0.0, 0.0], [1.0],
                            list(range(16)), [0.0] * 16, _evil(rng), 99, -1))
            nodes[i][f] = v
            detail = f"nodes[{i}].{f} = {v!r}"
    elif kind == "skin":
        skins = _items(doc, "skins")
        if skins:
            s = skins[0]
            how = _pick(rng, ("joint_out_of_range", "duplicate", "empty", "ibm_other", "ibm_bad", "skeleton", "drop_joint"))
            if how == "joint_out_of_range":
                s["joints"][int(rng.integers(len(s["joints"])))] = len(doc["nodes"]) + int(rng.integers(0, 4))
            elif how == "duplicate":
                s["joints"].append(s["joints"][0])
            elif how == "empty":
                s["joints"] = []
            elif how == "ibm_other":
                s["inverseBindMatrices"] = int(rng.integers(len(doc["accessors"])))
            elif how == "ibm_bad":
                s["inverseBindMatrices"] = _evil(rng)
            elif how == "skeleton":
                s["skeleton"] = _evil(rng)
            else:
                s["joints"].pop()
            detail = f"skins[0] {how}"
    elif kind == "mesh":
        meshes = _items(doc, "meshes")
        if meshes:
            prim = meshes[0]["primitives"][0]
            attrs = prim["attributes"]
            how = _pick(rng, ("attribute", "indices", "mode", "material", "drop_attribute"))
            if how == "attribute":
                name = _pick(rng, sorted(attrs))
                attrs[name] = int(rng.integers(len(doc["accessors"]))) if rng.random() < 0.7 else _evil(rng)
                detail = f"meshes[0].primitives[0].attributes.{name} = {attrs[name]!r}"
            elif how == "drop_attribute":
                name = _pick(rng, sorted(attrs))
                del attrs[name]
                detail = f"meshes[0].primitives[0].attributes.{name} dropped"
            else:
                prim[how] = int(rng.integers(len(doc["accessors"]))) if rng.random() < 0.6 else _evil(rng)
                detail = f"meshes[0].primitives[0].{how} = {prim[how]!r}"
    elif kind == "animation":
        anims = _items(doc, "animations")
        if anims:
            a = anims[int(rng.integers(len(anims)))]
            how = _pick(rng, ("sampler_index", "target_node", "path", "input", "output", "interpolation", "times_backwards",
                              "times_nan", "swap"))
            ch = a["channels"][int(rng.integers(len(a["channels"])))]
            smp = a["samplers"][int(rng.integers(len(a["samplers"])))]
            if how == "sampler_index":
                ch["sampler"] = len(a["samplers"]) + int(rng.integers(0, 3)) if rng.random() < 0.6 else _evil(rng)
            elif how == "target_node":
                ch["target"]["node"] = len(doc["nodes"]) + 1 if rng.random() < 0.6 else _evil(rng)
            elif how == "path":
                ch["target"]["path"] = _pick(rng, ("weights", "dance", "", None, 3))
            elif how in ("input", "output"):
                smp[how] = int(rng.integers(len(doc["accessors"]))) if rng.random() < 0.7 else _evil(rng)
            elif how == "interpolation":
                smp["interpolation"] = _pick(rng, ("CUBICSPLINE", "STEP", "SMOOTH", 7, None))
            elif how == "swap":
                smp["input"], smp["output"] = smp["output"], smp["input"]
            else:
                acc = doc["accessors"][smp["input"]]
                k = acc["count"]
                t = np.linspace(1.0, 0.0, k, dtype=np.float32) if how == "times_backwards" else np.full(k, np.nan, np.float32)
                blob = _overwrite(rng, doc, blob, smp["input"], t) if blob is not None else None
                if blob is None:
                    return kind, f"{how} (no binary chunk)", pack(doc, None, glb)
            detail = f"animation {how}"
    elif kind == "data":
        accs = _items(doc, "accessors")
        if accs and blob is not None:
            a = int(rng.integers(len(accs)))
            v = _pick(rng, (np.full(64, np.nan, np.float32), np.full(64, np.inf, np.float32),
                            np.full(64, 3e38, np.float32), np.full(64, 0xFFFF, np.uint16),
                            np.full(64, 0xFFFFFFFF, np.uint32), np.zeros(64, np.float32),
                            rng.integers(0, 256, 256).astype(np.uint8)))
            blob2 = _overwrite(rng, doc, blob, a, v)
            if blob2 is not None:
                blob = blob2
                detail = f"data of accessors[{a}] overwritten with {v.dtype} {v[0]}"
    elif kind == "huge_count":
        accs = _items(doc, "accessors")
        if accs:
            a = int(rng.integers(len(accs)))
            accs[a]["count"] = _pick(rng, HUGE)
            if rng.random() < 0.5:
                accs[a].pop("bufferView", None)
            if rng.random() < 0.3:
                accs[a]["sparse"] = {"count": _pick(rng, HUGE), "indices": {"bufferView": 0, "componentType": 5125},
                                     "values": {"bufferView": 0}}
            detail = f"accessors[{a}] count {accs[a]['count']}{'' if 'bufferView' in accs[a] else ' without a view'}"
    elif kind == "plausible":
        detail = _plausible(rng, doc, blob)
        if isinstance(detail, tuple):
            detail, blob = detail
    elif kind in ("any_value", "drop_key"):
        paths = []

        def walk(node, path):
            if isinstance(node, dict):
                for k, v in node.items():
                    paths.append((node, k, f"{path}.{k}"))
                    walk(v, f"{path}.{k}")
            elif isinstance(node, list):
                for k, v in enumerate(node):
                    paths.append((node, k, f"{path}[{k}]"))
                    walk(v, f"{path}[{k}]")

        walk(doc, "")
        container, key, path = paths[int(rng.integers(len(paths)))]
        if kind == "drop_key" and isinstance(container, dict):
            del container[key]
            detail = f"{path} dropped"
        else:
            container[key] = _evil(rng)
            detail = f"{path} = {container[key]!r}"
    if detail is None:
        return "flip_bytes", "fallback 1 bit", bytes([data[0] ^ 1]) + data[1:]
    return kind, detail, pack(doc, blob, glb)


def _plausible(rng, doc, blob):
    """A change that keeps the file valid but odd: what a careless artist, not a broken writer, produces."""
    nodes = _items(doc, "nodes")
    if not nodes:
        return None
    i = int(rng.integers(len(nodes)))
    nd = nodes[i]
    how = _pick(rng, ("stretch", "zero_scale", "tiny_scale", "turn", "collapse", "weights_zero", "times_squeezed",
                      "ibm_scaled", "mirror"))
    if how == "stretch" and nd.get("matrix") is None:
        f = float(rng.uniform(-3.0, 3.0))
        nd["translation"] = [f * v for v in nd.get("translation", [0.0, 0.0, 0.0])]
    elif how in ("zero_scale", "tiny_scale", "mirror") and nd.get("matrix") is None:
        nd["scale"] = {"zero_scale": [0.0, 0.0, 0.0], "tiny_scale": [1e-6] * 3, "mirror": [-1.0, 1.0, 1.0]}[how]
    elif how == "turn" and nd.get("matrix") is None:
        q = rng.normal(size=4)
        nd["rotation"] = (q / np.linalg.norm(q)).tolist()
    elif how == "collapse" and nd.get("matrix") is None:
        nd["translation"] = [0.0, 0.0, 0.0]
    elif how in ("weights_zero", "times_squeezed", "ibm_scaled") and blob is not None:
        if how == "weights_zero":
            prim = _items(doc, "meshes") and doc["meshes"][0]["primitives"][0]
            a = prim["attributes"].get("WEIGHTS_0") if prim else None
            values = np.zeros(4096, np.float32)
        elif how == "times_squeezed":
            anims = _items(doc, "animations")
            a = anims[0]["samplers"][0]["input"] if anims else None
            values = np.linspace(0.0, 1e-6, 4096, dtype=np.float32)
        else:
            skins = _items(doc, "skins")
            a = skins[0].get("inverseBindMatrices") if skins else None
            m = np.eye(4, dtype=np.float32) * float(rng.choice([1e-4, 1e3]))
            m[3, 3] = 1.0
            values = np.tile(m.reshape(-1), 256)
        if a is None:
            return None
        out = _overwrite(rng, doc, blob, a, values)
        return (f"{how} (accessors[{a}])", out) if out is not None else None
    else:
        return None
    return f"nodes[{i}] {how}"


# ---------------------------------------------------------------- running


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout


def load_and_walk(path: pathlib.Path, scale: float, ticks: int = 8, timer: list | None = None) -> None:
    """Load ``path``; when it loads, spawn it, walk a few ticks and play its clips. AssertionError on NaN.

    ``timer`` (a list) gets the seconds the load took appended, whether it loaded or was refused.
    """
    from ecs_loco import Simulation, Terrain, load_gltf
    from ecs_loco.components import Transform

    start = time.perf_counter()
    try:
        spec = load_gltf(path, scale=scale)
    finally:
        if timer is not None:
            timer.append(time.perf_counter() - start)
    for clip in spec.clips.values():
        assert np.all(np.isfinite(clip.joints)) and np.all(np.isfinite(clip.root)), f"clip {clip.name} is not finite"
    sim = Simulation(Terrain.flat(30.0))
    body = sim.spawn(spec)
    sim.drive(body, forward=1.0, turn=0.3)
    sim.step(ticks)
    w = sim.world
    assert np.all(np.isfinite(w.joints)), "joints not finite after a few ticks"
    assert np.all(np.isfinite(w.body[Transform].position)) and np.all(np.isfinite(w.body[Transform].rotation))


def run_case(base: Base, seed: int, folder: pathlib.Path, timeout: float = 0.0) -> Outcome:
    """Mutate ``base`` with ``seed``, load the result and say what happened (``timeout`` > 0 arms an alarm)."""
    rng = np.random.default_rng([seed, sum(base.name.encode())])
    kind, detail, data = mutate(base.path.read_bytes(), rng)
    path = folder / f"{base.name}_{seed}{base.path.suffix}"
    path.write_bytes(data)
    result, message = "loaded", ""
    if timeout > 0:
        signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, timeout)
    start = time.perf_counter()
    timer: list[float] = []
    try:
        load_and_walk(path, base.scale, timer=timer)
    except ValueError as e:
        result, message = "refused", str(e)
    except AssertionError as e:
        result, message = "nan", str(e)
    except _Timeout:
        result = "timeout"
    except Exception as e:  # noqa: BLE001 - anything else is what the fuzzer is looking for
        result, message = type(e).__name__, str(e)[:200]
    finally:
        if timeout > 0:
            signal.setitimer(signal.ITIMER_REAL, 0)
    # The load's own time (the walk after it is the simulation's); the whole case when the load never ended.
    seconds = timer[0] if timer else time.perf_counter() - start
    path.unlink()
    return Outcome(base.name, seed, kind, detail, result, message, seconds)


def table(outcomes: list[Outcome]) -> str:
    """Counts per result, per mutation kind, then one line per crash."""
    results = sorted({o.result for o in outcomes}, key=lambda r: (r not in ("loaded", "refused"), r))
    kinds = sorted({o.kind for o in outcomes})
    lines = [f"{'kind':<14}" + "".join(f"{r:>16}" for r in results) + f"{'total':>8}"]
    for k in kinds + ["all"]:
        row = [o for o in outcomes if k == "all" or o.kind == k]
        lines.append(f"{k:<14}" + "".join(f"{sum(o.result == r for o in row):>16}" for r in results) + f"{len(row):>8}")
    slow = sorted(outcomes, key=lambda o: -o.seconds)[:3]
    lines.append("slowest: " + ", ".join(f"{o.base}#{o.seed} {o.kind} {o.seconds:.2f}s" for o in slow))
    for o in outcomes:
        if o.result not in ("loaded", "refused"):
            lines.append(f"  {o.result:<14} {o.base}#{o.seed} {o.kind}: {o.detail} :: {o.message[:160]}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    import tempfile

    from tests.test_gltf_import import MODELS

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=600)
    ap.add_argument("--timeout", type=float, default=10.0)
    ap.add_argument("--first-seed", type=int, default=0)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = pathlib.Path(tmp)
        bases = rig_bases(folder) + model_bases(MODELS)
        outcomes = []
        start = time.perf_counter()
        for k in range(args.count):
            base = bases[k % len(bases)]
            outcomes.append(run_case(base, args.first_seed + k, folder, args.timeout))
        print(table(outcomes))
        print(f"{len(outcomes)} mutations of {', '.join(b.name for b in bases)} in {time.perf_counter() - start:.1f} s")
    return int(any(o.result not in ("loaded", "refused") for o in outcomes))


if __name__ == "__main__":
    sys.exit(main())
