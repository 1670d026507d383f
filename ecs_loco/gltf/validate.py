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

The work is done by topic: the container and JSON (:mod:`ecs_loco.gltf.container`),
typed field access (:mod:`ecs_loco.gltf.fields`), the limits and tables
(:mod:`ecs_loco.gltf.limits`) and the decoded values (:mod:`ecs_loco.gltf.values`);
this module checks the document and gathers their public names.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.gltf.container import read_container
from ecs_loco.gltf.fields import _dict, _fail, _index, _int, _is_int, _list, _numbers, _ref, _short
from ecs_loco.gltf.limits import (
    COMPONENTS,
    MAX_ANIMATION_SECONDS,
    MAX_MAGNITUDE,
    MAX_SAMPLED_MATRICES,
    MAX_TEXTURE_PIXELS,
    MAX_ZERO_FILLED_BYTES,
    RESAMPLE_RATE,
    WIDTHS,
)
from ecs_loco.gltf.values import check_finite, check_indices, check_resampling, check_times, value_or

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

_FLOAT = 5126
_UINTS = (5121, 5123, 5125)
_PATHS = ("translation", "rotation", "scale", "weights", "pointer")
_INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")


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

