"""Refuse malformed glTF before it is decoded: the container, the JSON, every index and size the reader follows.

A file from elsewhere may be cut short, hand-edited or written by a broken
exporter. Everything here runs on the plain JSON document (and the lengths of
its binary data) before any array is allocated, so a file is refused in time
proportional to its size, with a :class:`ValueError` that names the file, the
field path (``accessors[3].count``) and what is wrong with it. The checks on
decoded values (finite numbers, indices inside their arrays, key times that
go forward) are the ``check_*`` functions the reader calls on each array.

Only what ecs-loco reads is checked strictly; fields it ignores are left
alone, so files with extensions and extras still load.
"""

from __future__ import annotations

import json
import math
import struct
from typing import Any

import numpy as np

__all__ = [
    "COMPONENTS",
    "MAX_ANIMATION_SECONDS",
    "MAX_MAGNITUDE",
    "MAX_SAMPLED_MATRICES",
    "MAX_TEXTURE_PIXELS",
    "MAX_ZERO_FILLED_BYTES",
    "RESAMPLE_RATE",
    "WIDTHS",
    "check_document",
    "check_finite",
    "check_indices",
    "check_resampling",
    "check_times",
    "value_or",
    "node_parents",
    "read_container",
]

#: glTF component types: numpy dtype of each code (little-endian in the file).
COMPONENTS: dict[int, type] = {
    5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32,
}
#: Components per element of each accessor type.
WIDTHS: dict[str, int] = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}

#: An accessor without a buffer view is all zeros; its decoded size may not exceed this many bytes
#: (so a few bytes of JSON cannot ask for gigabytes).
MAX_ZERO_FILLED_BYTES = 64 << 20
#: Coordinates, matrix entries and key values larger than this (in the file's units) are refused:
#: no creature is that big in any unit, and products of such numbers overflow to inf.
MAX_MAGNITUDE = 1e7
#: Animations are resampled into clips at a fixed rate, so their length sets the memory a clip takes;
#: longer ones are refused rather than allocated.
MAX_ANIMATION_SECONDS = 600.0
#: The rate (keys per second) set-up resamples sparse animations at by default
#: (:class:`ecs_loco.gltf.tuning.SetupTuning` ``clip_rate``); the reader's guard assumes it, set-up checks its own.
RESAMPLE_RATE = 60.0
#: Resampling an animation makes one matrix per node per sample; a file whose animation would make more
#: than this many (256 MB of them) is refused, since a few keys far apart over many nodes cost that much.
MAX_SAMPLED_MATRICES = 2_000_000
#: Textures with more pixels than this (a 4096 x 4096 image) are refused before decoding.
MAX_TEXTURE_PIXELS = 4096 * 4096

_FLOAT = 5126
_UINTS = (5121, 5123, 5125)
_JSON_CHUNK = 0x4E4F534A
_BIN_CHUNK = 0x004E4942
_PATHS = ("translation", "rotation", "scale", "weights", "pointer")
_INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")


def _fail(where: str, path: str, problem: str) -> ValueError:
    return ValueError(f"{where}: {path}: {problem}" if path else f"{where}: {problem}")


def _no_constants(name: str):
    raise ValueError(f"{name} is not a JSON number")


def read_container(data: bytes, where: str) -> tuple[dict, bytes | None]:
    """The JSON document and the binary chunk (None for a .gltf or a .glb without one) of a file's bytes.

    ``where`` names the file in messages. Raises ValueError for a .glb whose
    header or chunks do not add up, for JSON that does not parse (with the
    line and column), and for a document that is not a JSON object.
    """
    blob = None
    if data[:4] == b"glTF":
        if len(data) < 20:
            raise _fail(where, "", f"not a readable glTF file: the .glb header needs 20 bytes, the file has "
                                   f"{len(data)}")
        _, version, length = struct.unpack_from("<III", data, 0)
        if version != 2:
            raise _fail(where, "", f"not a readable glTF file: .glb container version {version} (need 2)")
        if length != len(data):
            raise _fail(where, "", f"not a readable glTF file: the .glb header says {length} bytes, the file has "
                                   f"{len(data)}")
        chunks = []
        at = 12
        while at < len(data):
            if at + 8 > len(data):
                raise _fail(where, "", f"not a readable glTF file: chunk header at byte {at} is cut short")
            size, kind = struct.unpack_from("<II", data, at)
            if at + 8 + size > len(data):
                raise _fail(where, "", f"not a readable glTF file: chunk at byte {at} says {size} bytes, "
                                       f"only {len(data) - at - 8} follow")
            chunks.append((kind, data[at + 8 : at + 8 + size]))
            at += 8 + size
        if not chunks or chunks[0][0] != _JSON_CHUNK:
            raise _fail(where, "", "not a readable glTF file: the first .glb chunk is not JSON")
        text = chunks[0][1]
        if len(chunks) > 1 and chunks[1][0] == _BIN_CHUNK:
            blob = chunks[1][1]
    else:
        text = data
    try:
        doc = json.loads(text.decode("utf-8"), parse_constant=_no_constants)
    except UnicodeDecodeError as e:
        raise _fail(where, "", f"not a readable glTF file: the JSON is not UTF-8 (byte {e.start})") from None
    except json.JSONDecodeError as e:
        raise _fail(where, "", f"not a readable glTF file: broken JSON at line {e.lineno} column {e.colno} "
                               f"({e.msg})") from None
    except ValueError as e:  # a NaN or Infinity literal, or an integer of thousands of digits
        raise _fail(where, "", f"not a readable glTF file: {e}") from None
    except RecursionError:
        raise _fail(where, "", "not a readable glTF file: JSON nested too deep") from None
    if not isinstance(doc, dict):
        raise _fail(where, "", f"not a readable glTF file: the JSON is a {type(doc).__name__}, not an object")
    return doc, blob


# ---------------------------------------------------------------- typed field access


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _int(where: str, obj: dict, key: str, path: str, lo: int = 0, hi: int | None = None, default=None,
         required: bool = False):
    v = obj.get(key)
    if v is None:
        if required:
            raise _fail(where, f"{path}.{key}", "is missing")
        return default
    if not _is_int(v) or v < lo or (hi is not None and v > hi):
        want = f"an integer >= {lo}" if hi is None else f"an integer in {lo}..{hi}"
        raise _fail(where, f"{path}.{key}", f"{v!r} is not {want}")
    return v


def _index(where: str, v, path: str, table: str, n: int) -> int:
    if not _is_int(v) or not 0 <= v < n:
        raise _fail(where, path, f"{v!r} is not an index into {table} ({n} of them)")
    return v


def _ref(where: str, obj: dict, key: str, path: str, table: str, n: int, required: bool = False):
    v = obj.get(key)
    if v is None:
        if required:
            raise _fail(where, f"{path}.{key}", "is missing")
        return None
    return _index(where, v, f"{path}.{key}", table, n)


def _list(where: str, v, path: str, of_dicts: bool = False) -> list:
    if v is None:
        raise _fail(where, path, "is missing")
    if not isinstance(v, list):
        raise _fail(where, path, f"{_short(v)} is not a list")
    if of_dicts:
        for i, item in enumerate(v):
            if not isinstance(item, dict):
                raise _fail(where, f"{path}[{i}]", f"{_short(item)} is not an object")
    return v


def _dict(where: str, v, path: str) -> dict:
    if v is None:
        raise _fail(where, path, "is missing")
    if not isinstance(v, dict):
        raise _fail(where, path, f"{_short(v)} is not an object")
    return v


def _numbers(where: str, obj: dict, key: str, path: str, n: int, limit: float = MAX_MAGNITUDE):
    v = obj.get(key)
    if v is None:
        return None
    ok = isinstance(v, list) and len(v) == n and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and abs(x) <= limit for x in v
    )
    if not ok:
        raise _fail(where, f"{path}.{key}", f"{_short(v)} is not {n} finite numbers of magnitude <= {limit:g}")
    return v


def _short(v) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


# ---------------------------------------------------------------- the document


def check_document(doc: dict, where: str, blob_length: int | None) -> None:
    """Raise ValueError naming the field path for anything in ``doc`` the reader would trip on.

    ``blob_length`` is the length of the .glb binary chunk (None without one).
    Checks types and ranges of every field the reader follows, that every
    index points into its array, that every buffer view lies inside its
    buffer and every accessor inside its view (or within
    :data:`MAX_ZERO_FILLED_BYTES`), that accessors have the type and
    component type their use needs and matching counts, and that the nodes
    form a forest (no cycles, no node with two parents).
    """
    asset = doc.get("asset")
    version = str(asset.get("version", "") or "") if isinstance(asset, dict) else ""
    if not version.startswith("2"):
        raise ValueError(f"{where}: glTF version {version or '?'} is not supported (need 2.0)")
    tables = {}
    for key in ("accessors", "animations", "buffers", "bufferViews", "images", "materials", "meshes", "nodes",
                "samplers", "scenes", "skins", "textures"):
        tables[key] = _list(where, value_or(doc, key, []), key, of_dicts=True)
    n = {k: len(v) for k, v in tables.items()}

    for i, b in enumerate(tables["buffers"]):
        _int(where, b, "byteLength", f"buffers[{i}]", lo=0, required=True)
        if b.get("uri") is None:
            if i != 0 or blob_length is None:
                raise _fail(where, f"buffers[{i}]", "has no uri and the file has no binary chunk for it")
            if b["byteLength"] > blob_length:
                raise _fail(where, f"buffers[{i}].byteLength",
                            f"{b['byteLength']} bytes, but the binary chunk holds {blob_length}")
        elif not isinstance(b["uri"], str):
            raise _fail(where, f"buffers[{i}].uri", f"{_short(b['uri'])} is not a string")

    for i, v in enumerate(tables["bufferViews"]):
        path = f"bufferViews[{i}]"
        b = _ref(where, v, "buffer", path, "buffers", n["buffers"], required=True)
        offset = _int(where, v, "byteOffset", path, default=0)
        length = _int(where, v, "byteLength", path, lo=1, required=True)
        _int(where, v, "byteStride", path, lo=4, hi=252)
        size = tables["buffers"][b]["byteLength"]
        if offset + length > size:
            raise _fail(where, path, f"bytes {offset}..{offset + length} run past the end of buffers[{b}] "
                                     f"({size} bytes)")

    for i, a in enumerate(tables["accessors"]):
        _check_accessor(where, doc, a, f"accessors[{i}]", n)

    for i, im in enumerate(tables["images"]):
        _ref(where, im, "bufferView", f"images[{i}]", "bufferViews", n["bufferViews"])
        if im.get("uri") is not None and not isinstance(im["uri"], str):
            raise _fail(where, f"images[{i}].uri", f"{_short(im['uri'])} is not a string")
    for i, t in enumerate(tables["textures"]):
        _ref(where, t, "source", f"textures[{i}]", "images", n["images"])
    for i, m in enumerate(tables["materials"]):
        pbr = m.get("pbrMetallicRoughness")
        if pbr is None:
            continue
        path = f"materials[{i}].pbrMetallicRoughness"
        _dict(where, pbr, path)
        _numbers(where, pbr, "baseColorFactor", path, 4)
        tex = pbr.get("baseColorTexture")
        if tex is not None:
            _ref(where, _dict(where, tex, f"{path}.baseColorTexture"), "index", f"{path}.baseColorTexture",
                 "textures", n["textures"], required=True)

    for i, m in enumerate(tables["meshes"]):
        prims = _list(where, m.get("primitives"), f"meshes[{i}].primitives", of_dicts=True)
        for k, prim in enumerate(prims):
            _check_primitive(where, doc, prim, f"meshes[{i}].primitives[{k}]", n)

    _check_nodes(where, tables["nodes"], n)
    for i, s in enumerate(tables["scenes"]):
        for k, node in enumerate(_list(where, value_or(s, "nodes", []), f"scenes[{i}].nodes")):
            _index(where, node, f"scenes[{i}].nodes[{k}]", "nodes", n["nodes"])

    for i, s in enumerate(tables["skins"]):
        path = f"skins[{i}]"
        joints = _list(where, s.get("joints"), f"{path}.joints")
        if not joints:
            raise _fail(where, f"{path}.joints", "is empty")
        for k, j in enumerate(joints):
            _index(where, j, f"{path}.joints[{k}]", "nodes", n["nodes"])
        seen: set[int] = set()
        for k, j in enumerate(joints):
            if j in seen:
                raise _fail(where, f"{path}.joints[{k}]", f"lists node {j} a second time")
            seen.add(j)
        _ref(where, s, "skeleton", path, "nodes", n["nodes"])
        ibm = _ref(where, s, "inverseBindMatrices", path, "accessors", n["accessors"])
        if ibm is not None:
            _check_use(where, doc, ibm, f"{path}.inverseBindMatrices", ("MAT4",), (_FLOAT,), count=len(joints))

    for i, anim in enumerate(tables["animations"]):
        _check_animation(where, doc, anim, f"animations[{i}]", n)


def _element_size(a: dict) -> int:
    return np.dtype(COMPONENTS[a["componentType"]]).itemsize * WIDTHS[a["type"]]


def _check_accessor(where: str, doc: dict, a: dict, path: str, n: dict) -> None:
    ct = a.get("componentType")
    if not _is_int(ct) or ct not in COMPONENTS:
        raise _fail(where, f"{path}.componentType", f"{_short(ct)} is not one of {sorted(COMPONENTS)}")
    if not isinstance(a.get("type"), str) or a["type"] not in WIDTHS:
        raise _fail(where, f"{path}.type", f"{_short(a.get('type'))} is not one of {', '.join(WIDTHS)}")
    count = _int(where, a, "count", path, lo=1, required=True)
    if not isinstance(a.get("normalized", False), bool):
        raise _fail(where, f"{path}.normalized", f"{_short(a['normalized'])} is not true or false")
    item = _element_size(a)
    view = _ref(where, a, "bufferView", path, "bufferViews", n["bufferViews"])
    offset = _int(where, a, "byteOffset", path, default=0)
    if view is None:
        if count * item > MAX_ZERO_FILLED_BYTES:
            raise _fail(where, f"{path}.count", f"{count} elements without a buffer view would fill "
                                                f"{count * item} bytes with zeros (at most {MAX_ZERO_FILLED_BYTES})")
    else:
        _fits(where, doc, view, offset, count, item, f"{path}.count", f"{count} elements of {item} bytes")
    sparse = a.get("sparse")
    if sparse is not None:
        sp = f"{path}.sparse"
        _dict(where, sparse, sp)
        k = _int(where, sparse, "count", sp, lo=1, hi=count, required=True)
        ind = _dict(where, sparse.get("indices"), f"{sp}.indices")
        ict = ind.get("componentType")
        if not _is_int(ict) or ict not in _UINTS:
            raise _fail(where, f"{sp}.indices.componentType", f"{_short(ict)} is not one of {list(_UINTS)}")
        iv = _ref(where, ind, "bufferView", f"{sp}.indices", "bufferViews", n["bufferViews"], required=True)
        io = _int(where, ind, "byteOffset", f"{sp}.indices", default=0)
        _fits(where, doc, iv, io, k, np.dtype(COMPONENTS[ict]).itemsize, f"{sp}.indices", f"{k} indices", packed=True)
        val = _dict(where, sparse.get("values"), f"{sp}.values")
        vv = _ref(where, val, "bufferView", f"{sp}.values", "bufferViews", n["bufferViews"], required=True)
        vo = _int(where, val, "byteOffset", f"{sp}.values", default=0)
        _fits(where, doc, vv, vo, k, item, f"{sp}.values", f"{k} values of {item} bytes", packed=True)


def _fits(where, doc, view, offset, count, item, path, what, packed=False) -> None:
    v = doc["bufferViews"][view]
    stride = item if packed or v.get("byteStride") is None else v["byteStride"]
    if stride < item:
        raise _fail(where, f"bufferViews[{view}].byteStride",
                    f"{stride} is shorter than the {item}-byte elements of {path}")
    need = offset + stride * (count - 1) + item
    if need > v["byteLength"]:
        raise _fail(where, path, f"{what} from byte {offset} need {need} bytes of bufferViews[{view}], "
                                 f"which has {v['byteLength']}")


def _check_use(where, doc, index, path, types, components, count=None, normalized_ok=()) -> dict:
    """The accessor at ``index`` has a type in ``types`` and a component type in ``components`` (or in
    ``normalized_ok`` when normalized), and ``count`` elements when given."""
    a = doc["accessors"][index]
    ct, norm = a["componentType"], a.get("normalized", False)
    if a["type"] not in types or not ((ct in components and not norm) or (norm and ct in normalized_ok)):
        kind = f"{'normalized ' if norm else ''}{np.dtype(COMPONENTS[ct]).name} {a['type']}"
        raise _fail(where, path, f"accessor {index} is {kind}; this needs {' or '.join(types)} of "
                                 f"{' or '.join(np.dtype(COMPONENTS[c]).name for c in components)}")
    if count is not None and a["count"] != count:
        raise _fail(where, path, f"accessor {index} has {a['count']} elements, need {count}")
    return a


_ATTRIBUTES = {
    "POSITION": (("VEC3",), (_FLOAT,), ()),
    "NORMAL": (("VEC3",), (_FLOAT,), ()),
    "TEXCOORD_0": (("VEC2",), (_FLOAT,), (5121, 5123)),
    "JOINTS_0": (("VEC4",), (5121, 5123), ()),
    "WEIGHTS_0": (("VEC4",), (_FLOAT,), (5121, 5123)),
}


def _check_primitive(where: str, doc: dict, prim: dict, path: str, n: dict) -> None:
    attrs = _dict(where, prim.get("attributes"), f"{path}.attributes")
    counts = set()
    for name, acc in attrs.items():
        i = _index(where, acc, f"{path}.attributes.{name}", "accessors", n["accessors"])
        if name in _ATTRIBUTES:
            types, comps, norm = _ATTRIBUTES[name]
            _check_use(where, doc, i, f"{path}.attributes.{name}", types, comps, normalized_ok=norm)
        counts.add(doc["accessors"][i]["count"])
    if len(counts) > 1:
        raise _fail(where, f"{path}.attributes", f"attributes have different counts {sorted(counts)}")
    idx = _ref(where, prim, "indices", path, "accessors", n["accessors"])
    if idx is not None:
        _check_use(where, doc, idx, f"{path}.indices", ("SCALAR",), _UINTS)
    _int(where, prim, "mode", path, lo=0, hi=6)
    _ref(where, prim, "material", path, "materials", n["materials"])


def _check_nodes(where: str, nodes: list[dict], n: dict) -> None:
    for i, nd in enumerate(nodes):
        path = f"nodes[{i}]"
        if nd.get("name") is not None and not isinstance(nd["name"], str):
            raise _fail(where, f"{path}.name", f"{_short(nd['name'])} is not a string")
        _numbers(where, nd, "matrix", path, 16)
        _numbers(where, nd, "translation", path, 3)
        _numbers(where, nd, "scale", path, 3)
        if _numbers(where, nd, "rotation", path, 4) is not None and math.hypot(*nd["rotation"]) < 1e-6:
            raise _fail(where, f"{path}.rotation", f"{nd['rotation']!r} has length 0: not a rotation")
        mesh = _ref(where, nd, "mesh", path, "meshes", n["meshes"])
        if _ref(where, nd, "skin", path, "skins", n["skins"]) is not None and mesh is None:
            raise _fail(where, f"{path}.skin", "is set on a node without a mesh")
        kids = _list(where, value_or(nd, "children", []), f"{path}.children")
        for k, c in enumerate(kids):
            _index(where, c, f"{path}.children[{k}]", "nodes", n["nodes"])
    node_parents(nodes, where)


def node_parents(nodes: list[dict], where: str) -> np.ndarray:
    """``(N,)`` parent of each node (-1 for roots) of checked ``nodes``; ValueError unless they form a forest.

    Refused: a node that is its own child, a node listed as a child of two
    parents (or twice by one), and cycles (nodes that never reach a root).
    """
    parent = np.full(len(nodes), -1, np.int64)
    for i, nd in enumerate(nodes):
        for k, c in enumerate(nd.get("children") or []):
            if c == i:
                raise _fail(where, f"nodes[{i}].children[{k}]", f"node {i} is its own child")
            if parent[c] >= 0:
                raise _fail(where, f"nodes[{i}].children[{k}]", f"node {c} already has parent {parent[c]}: "
                                                               "a node may have only one parent")
            parent[c] = i
    # Every node must reach a root: visit breadth first from the roots and see who is left.
    children = [nd.get("children") or [] for nd in nodes]
    seen = np.zeros(len(nodes), bool)
    frontier = list(np.flatnonzero(parent < 0))
    seen[frontier] = True
    while frontier:
        nxt = [c for p in frontier for c in children[p]]
        seen[nxt] = True
        frontier = nxt
    if not seen.all():
        # A node that never reaches a root sits under a cycle: walk up until a node repeats.
        a, on_path, visited = int(np.flatnonzero(~seen)[0]), [], set()
        while a not in visited:
            on_path.append(a)
            visited.add(a)
            a = int(parent[a])
        cycle = on_path[on_path.index(a):][::-1]
        shown = " -> ".join(str(c) for c in cycle[:8]) + (" -> ..." if len(cycle) > 8 else f" -> {cycle[0]}")
        raise _fail(where, f"nodes[{cycle[-1]}].children", f"close a cycle in the node tree ({shown})")
    return parent


def _check_animation(where: str, doc: dict, anim: dict, path: str, n: dict) -> None:
    samplers = _list(where, anim.get("samplers"), f"{path}.samplers", of_dicts=True)
    channels = _list(where, anim.get("channels"), f"{path}.channels", of_dicts=True)
    for k, s in enumerate(samplers):
        sp = f"{path}.samplers[{k}]"
        i = _ref(where, s, "input", sp, "accessors", n["accessors"], required=True)
        _check_use(where, doc, i, f"{sp}.input", ("SCALAR",), (_FLOAT,))
        _ref(where, s, "output", sp, "accessors", n["accessors"], required=True)
        interp = value_or(s, "interpolation", "LINEAR")
        if interp not in _INTERPOLATIONS:
            raise _fail(where, f"{sp}.interpolation", f"{_short(interp)} is not one of {', '.join(_INTERPOLATIONS)}")
    for k, ch in enumerate(channels):
        cp = f"{path}.channels[{k}]"
        s = _ref(where, ch, "sampler", cp, f"{path}.samplers", len(samplers), required=True)
        target = _dict(where, ch.get("target"), f"{cp}.target")
        _ref(where, target, "node", f"{cp}.target", "nodes", n["nodes"])
        p = target.get("path")
        if p not in _PATHS:
            raise _fail(where, f"{cp}.target.path", f"{_short(p)} is not one of {', '.join(_PATHS)}")
        if p not in ("translation", "rotation", "scale"):
            continue
        smp = samplers[s]
        keys = doc["accessors"][smp["input"]]["count"]
        per = 3 if smp.get("interpolation") == "CUBICSPLINE" else 1
        if p == "rotation":
            _check_use(where, doc, smp["output"], f"{path}.samplers[{s}].output", ("VEC4",), (_FLOAT,),
                       count=per * keys, normalized_ok=(5120, 5121, 5122, 5123))
        else:
            _check_use(where, doc, smp["output"], f"{path}.samplers[{s}].output", ("VEC3",), (_FLOAT,),
                       count=per * keys)


# ---------------------------------------------------------------- decoded values


def check_finite(values: np.ndarray, where: str, path: str, limit: float = MAX_MAGNITUDE) -> np.ndarray:
    """``values`` unchanged if every entry is finite and at most ``limit`` in magnitude; else ValueError at ``path``."""
    bad = ~np.isfinite(values) | (np.abs(values) > limit)
    if bad.any():
        k = int(np.flatnonzero(bad.reshape(-1))[0])
        row = k // max(values.size // max(len(values), 1), 1)
        raise _fail(where, path, f"element {row} holds {float(values.reshape(-1)[k])!r}, not a finite number of "
                                 f"magnitude <= {limit:g}")
    return values


def check_indices(values: np.ndarray, size: int, where: str, path: str, what: str) -> np.ndarray:
    """``values`` unchanged if every entry indexes ``size`` ``what`` (say, "vertices"); else ValueError at ``path``."""
    if values.size and (values.min() < 0 or values.max() >= size):
        bad = int(values.max()) if values.max() >= size else int(values.min())
        raise _fail(where, path, f"holds index {bad}, but there are {size} {what}")
    return values


def check_times(times: np.ndarray, where: str, path: str) -> np.ndarray:
    """Key times ``(K,)`` unchanged if finite, in 0..:data:`MAX_ANIMATION_SECONDS` and never going back."""
    check_finite(times, where, path, MAX_ANIMATION_SECONDS)
    if times.min(initial=0.0) < 0:
        raise _fail(where, path, f"key time {times.min():g} s is before 0")
    back = np.flatnonzero(np.diff(times) < 0)
    if len(back):
        k = int(back[0])
        raise _fail(where, path, f"key times go backwards at key {k + 1} ({times[k]:g} s, then {times[k + 1]:g} s)")
    return times


def check_resampling(times: list[np.ndarray], nodes: int, where: str, path: str, rate: float = RESAMPLE_RATE) -> None:
    """ValueError at ``path`` when resampling an animation keyed at ``times`` (one ``(K,)`` array per channel)
    over ``nodes`` nodes at ``rate`` keys per second would make more than :data:`MAX_SAMPLED_MATRICES` matrices."""
    if not times:
        return
    end = max(float(t.max(initial=0.0)) for t in times)
    keys = len(np.unique(np.concatenate(times)))
    samples = max(keys, math.ceil(end * rate) + 1)
    if samples * nodes > MAX_SAMPLED_MATRICES:
        raise _fail(where, path, f"{end:g} s with {keys} distinct key times over {nodes} nodes would resample into "
                                 f"{samples * nodes} matrices (at most {MAX_SAMPLED_MATRICES})")


def value_or(obj: dict, key: str, default: Any = None) -> Any:
    """``obj[key]`` or ``default`` when absent or null (glTF leaves optional fields out)."""
    v = obj.get(key)
    return default if v is None else v
