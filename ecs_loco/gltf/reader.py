"""Read a glTF 2.0 file (.gltf with embedded or sibling buffers, or .glb) into numpy arrays.

The container and the JSON document are read and checked by
:mod:`ecs_loco.gltf.validate` (a malformed file is refused before anything
is allocated); everything after that (buffers, accessors, the node
hierarchy, skins, animations, images) is decoded here into plain arrays in
the file's own units and axes (glTF: +Y up, +Z the model's front,
right-handed). Nothing here knows about legs.
"""

from __future__ import annotations

import base64
import io
import pathlib
import re
import urllib.parse
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.core.rotations import quaternion_matrices
from ecs_loco.extras import require
from ecs_loco.gltf.validate import (
    COMPONENTS,
    MAX_TEXTURE_PIXELS,
    WIDTHS,
    check_document,
    check_finite,
    check_indices,
    check_resampling,
    check_times,
    value_or,
    node_parents,
    read_container,
)

if TYPE_CHECKING:
    import os

__all__ = ["Channel", "GltfDocument", "GltfModel", "MeshPart", "node_depths", "read_document", "read_model", "trs_matrix"]

_SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")


@dataclass(slots=True, eq=False)
class MeshPart:
    """One skinned primitive, its joints renumbered into :attr:`GltfModel.joints` order.

    ``positions``, ``normals`` ``(V, 3)`` mesh space; ``uvs`` ``(V, 2)``
    (glTF convention: origin at the image's top-left); ``joints`` ``(V, 4)``
    indices into the model's joint list; ``weights`` ``(V, 4)`` summing to 1;
    ``indices`` ``(I,)`` triangle list; ``image`` ``(H, W, 4)`` uint8 RGBA base
    colour texture (first row = top) or None; ``base_color`` ``(4,)`` factor.
    """

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    indices: np.ndarray
    image: np.ndarray | None
    base_color: np.ndarray


@dataclass(slots=True, eq=False)
class Channel:
    """One animation channel: ``times`` ``(K,)`` and ``values`` ``(K, 3|4)`` for a node's ``path``."""

    node: int
    path: str
    times: np.ndarray
    values: np.ndarray
    interpolation: str


@dataclass(slots=True, eq=False)
class GltfModel:
    """A glTF file decoded: node hierarchy, skins merged into one joint list, meshes, animations.

    ``parent`` ``(N,)`` node parent (-1 for scene roots); ``local`` ``(N, 4, 4)``
    node rest transforms; ``joints`` ``(J,)`` node index of each joint (the union
    of all skins, first appearance first); ``bind`` ``(J, 4, 4)`` each joint's
    bind-pose matrix (the inverse of its inverse bind matrix, model units);
    ``influence`` ``(J,)`` total skin weight each joint carries, plus one for
    every mesh node attached rigidly under it.
    """

    path: str
    names: list[str]
    parent: np.ndarray
    local: np.ndarray
    trs: list[tuple[np.ndarray, np.ndarray, np.ndarray] | None]
    joints: np.ndarray
    bind: np.ndarray
    influence: np.ndarray
    meshes: list[MeshPart]
    animations: dict[str, list[Channel]] = field(default_factory=dict)

    def joint_names(self) -> list[str]:
        return [self.names[n] for n in self.joints]

    def joint_parents(self) -> np.ndarray:
        """``(J,)`` index of each joint's nearest ancestor that is also a joint, or -1."""
        joint_of = np.full(len(self.parent), -1, np.int64)
        joint_of[self.joints] = np.arange(len(self.joints))
        # Nearest joint at or above each node, filled roots first so each node looks one step up.
        above = np.full(len(self.parent), -1, np.int64)
        for i in np.argsort(node_depths(self.parent), kind="stable"):
            p = self.parent[i]
            if p >= 0:
                above[i] = joint_of[p] if joint_of[p] >= 0 else above[p]
        return above[self.joints]


def trs_matrix(t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``(..., 4, 4)`` matrices T·R·S from translations ``(..., 3)``, quaternions ``(..., 4)``, scales ``(..., 3)``."""
    t, s = np.asarray(t, np.float64), np.asarray(s, np.float64)
    R = quaternion_matrices(r)
    M = np.zeros(R.shape[:-2] + (4, 4))
    M[..., :3, :3] = R * s[..., None, :]
    M[..., :3, 3] = t
    M[..., 3, 3] = 1.0
    return M


class _Decoder:
    """Buffers, accessors and images of one checked document, decoded on demand."""

    def __init__(self, doc: dict, blob: bytes | None, path: pathlib.Path) -> None:
        self.doc = doc
        self.blob = blob
        self.path = path
        self.where = str(path)
        self._buffers: dict[int, bytes] = {}

    def _uri_bytes(self, uri: str, what: str) -> bytes:
        if uri.startswith("data:"):
            head, sep, payload = uri.partition(",")
            if not sep or not head.endswith(";base64"):
                raise ValueError(f"{self.path}: {what}.uri is a data URI that is not base64")
            try:
                return base64.b64decode(payload, validate=True)
            except ValueError as e:
                raise ValueError(f"{self.path}: {what}.uri has a data URI that is not base64 ({e})") from None
        name = urllib.parse.unquote(uri)
        if _SCHEME.match(name) or pathlib.PurePath(name).is_absolute():
            raise ValueError(f"{self.path}: {what}.uri {uri!r} is not a relative file name: only files in the "
                             "model's folder and data: URIs are read")
        folder = self.path.parent.resolve()
        target = (folder / name).resolve()
        if folder not in target.parents:
            raise ValueError(f"{self.path}: {what}.uri {uri!r} points outside the model's folder")
        if not target.is_file():
            raise ValueError(f"{self.path}: {what}.uri refers to {uri!r}, which is not a file next to it")
        return target.read_bytes()

    def buffer(self, i: int) -> bytes:
        if i not in self._buffers:
            b = self.doc["buffers"][i]
            # The document check made sure a buffer without a uri is the .glb's binary chunk.
            data = self.blob if b.get("uri") is None else self._uri_bytes(b["uri"], f"buffers[{i}]")
            if len(data) < b["byteLength"]:
                raise ValueError(f"{self.path}: buffers[{i}].byteLength: {b['byteLength']} bytes, "
                                 f"but its data holds {len(data)}")
            self._buffers[i] = bytes(data)
        return self._buffers[i]

    def view(self, i: int) -> tuple[bytes, int, int, int | None]:
        v = self.doc["bufferViews"][i]
        return self.buffer(v["buffer"]), value_or(v, "byteOffset", 0), v["byteLength"], v.get("byteStride")

    def accessor(self, i: int) -> np.ndarray:
        """``(count, width)`` (or ``(count,)`` for scalars) as float64 or the integer type.

        The document check has put every element inside its view; sparse
        indices outside the accessor raise ValueError.
        """
        a = self.doc["accessors"][i]
        dtype = np.dtype(COMPONENTS[a["componentType"]]).newbyteorder("<")
        width = WIDTHS[a["type"]]
        count = a["count"]
        if a.get("bufferView") is None:
            out = np.zeros((count, width), dtype)
        else:
            data, offset, _length, stride = self.view(a["bufferView"])
            offset += value_or(a, "byteOffset", 0)
            item = dtype.itemsize * width
            stride = stride or item
            need = offset + stride * (count - 1) + item
            raw = np.frombuffer(data, np.uint8, count=need - offset, offset=offset)
            rows = np.lib.stride_tricks.as_strided(raw, (count, item), (stride, 1))
            out = np.ascontiguousarray(rows).view(dtype).reshape(count, width)
        sparse = a.get("sparse")
        if sparse is not None:
            k = sparse["count"]
            ind, val = sparse["indices"], sparse["values"]
            idx_dtype = np.dtype(COMPONENTS[ind["componentType"]]).newbyteorder("<")
            d, o, _l, _s = self.view(ind["bufferView"])
            idx = np.frombuffer(d, idx_dtype, count=k, offset=o + value_or(ind, "byteOffset", 0)).astype(np.int64)
            check_indices(idx, count, self.where, f"accessors[{i}].sparse.indices", "elements")
            d, o, _l, _s = self.view(val["bufferView"])
            vals = np.frombuffer(d, dtype, count=k * width, offset=o + value_or(val, "byteOffset", 0))
            out = out.copy()
            out[idx] = vals.reshape(k, width)
        if a.get("normalized") and dtype.kind in "iu":
            out = np.maximum(out.astype(np.float64) / np.iinfo(dtype).max, -1.0)
        return out[:, 0] if width == 1 else out

    def floats(self, i: int, path: str) -> np.ndarray:
        """Accessor ``i`` as float64, refused at ``path`` unless every value is finite and of sane magnitude."""
        with np.errstate(invalid="ignore"):  # a signalling NaN in the file is refused just below, not warned about
            values = self.accessor(i).astype(np.float64)
        return check_finite(values, self.where, path)

    def image(self, i: int) -> np.ndarray | None:
        require("demo", "decoding a glTF texture")
        from PIL import Image

        im = self.doc["images"][i]
        if im.get("bufferView") is not None:
            data, offset, length, _ = self.view(im["bufferView"])
            raw = data[offset : offset + length]
        elif im.get("uri"):
            raw = self._uri_bytes(im["uri"], f"images[{i}]")
        else:
            return None
        try:
            with Image.open(io.BytesIO(raw)) as picture:
                w, h = picture.size
                if w * h > MAX_TEXTURE_PIXELS:
                    raise ValueError(f"{w} x {h} pixels, more than {MAX_TEXTURE_PIXELS}")
                return np.asarray(picture.convert("RGBA"))
        except Exception as e:  # noqa: BLE001 - whatever the image library objects to is the file's fault
            raise ValueError(f"{self.path}: images[{i}] cannot be decoded ({e})") from None


def _node_trs(node: dict):
    if node.get("matrix") is not None:
        return None
    t = np.array(value_or(node, "translation", [0.0, 0.0, 0.0]), np.float64)
    r = np.array(value_or(node, "rotation", [0.0, 0.0, 0.0, 1.0]), np.float64)
    s = np.array(value_or(node, "scale", [1.0, 1.0, 1.0]), np.float64)
    return t, r, s


@dataclass(slots=True, eq=False)
class GltfDocument:
    """A glTF file read and checked, not yet interpreted: what :func:`read_model` and level loaders start from.

    ``doc`` the checked JSON document; ``decoder`` decodes its accessors
    (``decoder.accessor(i)``, ``decoder.floats(i, path)``); ``parent`` ``(N,)``
    each node's parent (-1 for roots); ``local`` ``(N, 4, 4)`` node rest
    transforms (column vectors).
    """

    path: pathlib.Path
    doc: dict
    decoder: _Decoder
    parent: np.ndarray
    local: np.ndarray
    trs: list[tuple[np.ndarray, np.ndarray, np.ndarray] | None]


def read_document(path: str | os.PathLike[str]) -> GltfDocument:
    """Read and check the glTF file at ``path`` (``.glb`` or JSON ``.gltf``) without interpreting it.

    Raises ValueError naming the file for a missing or non-glTF file, and
    naming the file and the field path for anything malformed inside it
    (see :mod:`ecs_loco.gltf.validate`); nothing is allocated before the
    sizes it asks for are checked against the data it has.
    """
    p = pathlib.Path(path)
    if not p.is_file():
        raise ValueError(f"{p}: no such file")
    data = p.read_bytes()
    if data[:4] != b"glTF" and data[:64].lstrip()[:1] != b"{":
        raise ValueError(f"{p}: not a glTF file (neither a .glb binary nor glTF JSON)")
    where = str(p)
    doc, blob = read_container(data, where)
    check_document(doc, where, None if blob is None else len(blob))
    nodes = value_or(doc, "nodes", [])
    trs = [_node_trs(nd) for nd in nodes]
    local = np.empty((len(nodes), 4, 4))
    for i, nd in enumerate(nodes):
        if trs[i] is None:
            local[i] = np.array(nd["matrix"], np.float64).reshape(4, 4).T  # glTF stores column-major
        else:
            local[i] = trs_matrix(*trs[i])
    return GltfDocument(p, doc, _Decoder(doc, blob, p), node_parents(nodes, where), local, trs)


def read_model(path: str | os.PathLike[str]) -> GltfModel:
    """Decode the rigged creature in the glTF file at ``path``.

    Raises ValueError as :func:`read_document` does, and naming the file for
    a file without a skin.
    """
    d = read_document(path)
    p, doc, dec, parent, local, trs = d.path, d.doc, d.decoder, d.parent, d.local, d.trs
    where = str(p)
    nodes = value_or(doc, "nodes", [])
    n = len(nodes)
    names = [value_or(nd, "name", "") or f"node{i}" for i, nd in enumerate(nodes)]

    skins = value_or(doc, "skins", [])
    if not skins:
        raise ValueError(f"{p}: has no skin (no rigged mesh): ecs-loco needs a skeleton bound to a mesh")
    joint_nodes: list[int] = []
    joint_index: dict[int, int] = {}
    binds: list[np.ndarray] = []
    skin_maps: list[np.ndarray] = []
    for s, skin in enumerate(skins):
        joints_of = skin["joints"]
        if skin.get("inverseBindMatrices") is not None:
            ibm = dec.floats(skin["inverseBindMatrices"], f"skins[{s}].inverseBindMatrices")
            ibm = ibm.reshape(-1, 4, 4).transpose(0, 2, 1)
        else:
            ibm = np.tile(np.eye(4), (len(joints_of), 1, 1))
        mapping = []
        for k, (jn, m) in enumerate(zip(joints_of, ibm)):
            if jn not in joint_index:
                if abs(np.linalg.det(m[:3, :3])) < 1e-12:
                    raise ValueError(f"{p}: skins[{s}].inverseBindMatrices: matrix {k} (joint {names[jn]!r}) "
                                     "is singular")
                joint_index[jn] = len(joint_nodes)
                joint_nodes.append(jn)
                binds.append(np.linalg.inv(m))
            mapping.append(joint_index[jn])
        skin_maps.append(np.array(mapping, np.int64))
    joints = np.array(joint_nodes, np.int64)
    binds_arr = np.array(binds)
    # Inverse bind matrices map *mesh space* into each joint; when the armature itself is
    # transformed (a rotated or 100x scaled root), mesh space is not the scene's. The skeleton's
    # top joint rarely moves between bind and rest, so its rest world times its inverse bind
    # gives the mesh-to-scene transform, applied to the bind pose and the vertices alike.
    depth = node_depths(parent)
    world_rest = world_matrices_of(parent, local)
    top = int(np.argmin(depth[joints]))
    mesh_to_scene = world_rest[joints[top]] @ np.linalg.inv(binds_arr[top])
    if not np.all(np.isfinite(mesh_to_scene)) or abs(np.linalg.det(mesh_to_scene[:3, :3])) < 1e-12:
        mesh_to_scene = np.eye(4)
    binds_arr = mesh_to_scene @ binds_arr
    if not np.all(np.isfinite(binds_arr)):
        raise ValueError(f"{p}: skins: the bind pose is not finite (inverse bind matrices too large or degenerate)")
    influence = np.zeros(len(joints))

    meshes: list[MeshPart] = []
    images: dict[int, np.ndarray | None] = {}
    for i, nd in enumerate(nodes):
        if nd.get("mesh") is None:
            continue
        if nd.get("skin") is None:
            # A rigid mesh under a bone moves with that bone: the bone carries weight.
            a = parent[i]
            while a >= 0 and int(a) not in joint_index:
                a = parent[a]
            if a >= 0:
                influence[joint_index[int(a)]] += 1.0
            continue
        remap = skin_maps[nd["skin"]]
        for k, prim in enumerate(doc["meshes"][nd["mesh"]]["primitives"]):
            at = prim["attributes"]
            if at.get("POSITION") is None or at.get("JOINTS_0") is None or at.get("WEIGHTS_0") is None:
                continue
            if value_or(prim, "mode", 4) != 4:
                continue  # only triangle lists are drawn
            here = f"meshes[{nd['mesh']}].primitives[{k}]"
            pos = dec.floats(at["POSITION"], f"{here}.attributes.POSITION")
            pos = pos @ mesh_to_scene[:3, :3].T + mesh_to_scene[:3, 3]
            jt = dec.accessor(at["JOINTS_0"]).astype(np.int64)
            check_indices(jt, len(remap), where, f"{here}.attributes.JOINTS_0", f"joints in skins[{nd['skin']}]")
            wt = dec.floats(at["WEIGHTS_0"], f"{here}.attributes.WEIGHTS_0")
            if wt.min(initial=0.0) < 0:
                raise ValueError(f"{p}: {here}.attributes.WEIGHTS_0: holds a negative weight {wt.min():g}")
            jt = remap[jt]
            np.add.at(influence, jt.ravel(), wt.ravel())
            total = wt.sum(axis=1, keepdims=True)
            wt = np.where(total > 0, wt / np.maximum(total, 1e-12), [[1.0, 0.0, 0.0, 0.0]])
            if prim.get("indices") is not None:
                idx = dec.accessor(prim["indices"]).astype(np.int64)
                check_indices(idx, len(pos), where, f"{here}.indices", "vertices")
            else:
                idx = np.arange(len(pos), dtype=np.int64)
            if len(idx) % 3:
                raise ValueError(f"{p}: {here}.indices: {len(idx)} indices do not make whole triangles")
            uv = (dec.floats(at["TEXCOORD_0"], f"{here}.attributes.TEXCOORD_0") if at.get("TEXCOORD_0") is not None
                  else np.zeros((len(pos), 2)))
            nrm = (
                _unit_rows(dec.floats(at["NORMAL"], f"{here}.attributes.NORMAL") @ np.linalg.inv(mesh_to_scene[:3, :3]))
                if at.get("NORMAL") is not None
                else vertex_normals(pos, idx.reshape(-1, 3))
            )
            image, color = None, np.ones(4)
            if prim.get("material") is not None:
                pbr = doc["materials"][prim["material"]].get("pbrMetallicRoughness")
                if pbr is not None:
                    if pbr.get("baseColorFactor") is not None:
                        color = np.array(pbr["baseColorFactor"], np.float64)
                    if pbr.get("baseColorTexture") is not None:
                        src = doc["textures"][pbr["baseColorTexture"]["index"]].get("source")
                        if src is not None:
                            if src not in images:
                                images[src] = dec.image(src)
                            image = images[src]
            meshes.append(MeshPart(pos, nrm, uv, jt, wt, idx, image, color))

    animations: dict[str, list[Channel]] = {}
    for k, anim in enumerate(value_or(doc, "animations", [])):
        chans = []
        for c, ch in enumerate(anim["channels"]):
            target = ch["target"]
            if target.get("node") is None or target.get("path") not in ("translation", "rotation", "scale"):
                continue
            smp = anim["samplers"][ch["sampler"]]
            here = f"animations[{k}].samplers[{ch['sampler']}]"
            times = check_times(dec.floats(smp["input"], f"{here}.input").reshape(-1), where, f"{here}.input")
            values = dec.floats(smp["output"], f"{here}.output")
            interp = value_or(smp, "interpolation", "LINEAR")
            if interp == "CUBICSPLINE":
                values = values.reshape(len(times), 3, -1)[:, 1]  # keep the keyed values, drop tangents
            values = values.reshape(len(times), -1)
            if target["path"] == "rotation" and np.any(np.linalg.norm(values, axis=1) < 1e-6):
                raise ValueError(f"{p}: {here}.output: a rotation key has length 0")
            chans.append(Channel(target["node"], target["path"], times, values, interp))
        check_resampling([c.times for c in chans], n, where, f"animations[{k}]")
        name = value_or(anim, "name", "") or f"animation{k}"
        if chans:
            animations[name] = chans
    return GltfModel(str(p), names, parent, local, trs, joints, binds_arr, influence, meshes, animations)


def _unit_rows(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)


def node_depths(parent: np.ndarray) -> np.ndarray:
    """``(N,)`` depth of each node of a forest given by ``parent`` ``(N,)`` (-1 for roots, which are at 0).

    Linear in N: each node's depth is its parent's plus one, visited roots first.
    """
    n = len(parent)
    children: list[list[int]] = [[] for _ in range(n)]
    for i, p in enumerate(parent):
        if p >= 0:
            children[p].append(i)
    depth = np.zeros(n, np.int64)
    frontier = [i for i in range(n) if parent[i] < 0]
    d = 0
    while frontier:
        depth[frontier] = d
        frontier = [c for q in frontier for c in children[q]]
        d += 1
    return depth


def vertex_normals(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Smooth normals ``(V, 3)``: area-weighted face normals summed at shared positions."""
    a, b, c = (positions[triangles[:, k]] for k in range(3))
    face = np.cross(b - a, c - a)
    # Vertices split for UV seams share a position: weld them so seams do not show.
    _, weld = np.unique(np.round(positions, 5), axis=0, return_inverse=True)
    weld = weld.reshape(-1)
    acc = np.zeros((weld.max() + 1, 3))
    for k in range(3):
        np.add.at(acc, weld[triangles[:, k]], face)
    nrm = acc[weld]
    length = np.linalg.norm(nrm, axis=1, keepdims=True)
    return np.where(length > 1e-12, nrm / np.maximum(length, 1e-12), [[0.0, 1.0, 0.0]])


def sample_locals(model: GltfModel, channels: list[Channel], times: np.ndarray) -> np.ndarray:
    """Node local matrices ``(T, N, 4, 4)`` at ``times`` ``(T,)``, channels over the rest transforms."""
    T = len(times)
    n = len(model.names)
    t = np.zeros((T, n, 3))
    r = np.zeros((T, n, 4))
    s = np.ones((T, n, 3))
    r[..., 3] = 1.0
    fixed = np.zeros(n, bool)
    for i, trs in enumerate(model.trs):
        if trs is None:
            fixed[i] = True
        else:
            t[:, i], r[:, i], s[:, i] = trs
    for ch in channels:
        v = _sample_channel(ch, times)
        target = {"translation": t, "rotation": r, "scale": s}[ch.path]
        target[:, ch.node] = v
        fixed[ch.node] = False
    out = trs_matrix(t, r, s)
    out[:, fixed] = model.local[fixed]
    return out


def _sample_channel(ch: Channel, times: np.ndarray) -> np.ndarray:
    kt, kv = ch.times, ch.values
    if len(kt) == 1:
        return np.repeat(kv[:1], len(times), 0)
    i = np.clip(np.searchsorted(kt, times, side="right") - 1, 0, len(kt) - 2)
    a = np.clip((times - kt[i]) / np.maximum(kt[i + 1] - kt[i], 1e-12), 0.0, 1.0)[:, None]
    if ch.interpolation == "STEP":
        a = (a >= 1.0).astype(float)
    v0, v1 = kv[i], kv[i + 1]
    if ch.path == "rotation":
        # Normalised lerp on the short arc: indistinguishable from slerp at keyframe spacing.
        v1 = np.where((v0 * v1).sum(1, keepdims=True) < 0, -v1, v1)
        q = v0 * (1 - a) + v1 * a
        return q / np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-12)
    return v0 * (1 - a) + v1 * a


def world_matrices(model: GltfModel, locals_: np.ndarray) -> np.ndarray:
    """World matrices ``(..., N, 4, 4)`` from node local matrices ``(..., N, 4, 4)``."""
    return world_matrices_of(model.parent, locals_)


def world_matrices_of(parent: np.ndarray, locals_: np.ndarray) -> np.ndarray:
    """World matrices ``(..., N, 4, 4)`` of a node hierarchy: one batched product per depth."""
    depth = node_depths(parent)
    out = np.empty_like(locals_)
    for d in range(int(depth.max(initial=-1)) + 1):
        level = np.flatnonzero(depth == d)
        if d == 0:
            out[..., level, :, :] = locals_[..., level, :, :]
        else:
            out[..., level, :, :] = out[..., parent[level], :, :] @ locals_[..., level, :, :]
    return out
