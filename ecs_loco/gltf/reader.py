"""Read a glTF 2.0 file (.gltf with embedded or sibling buffers, or .glb) into numpy arrays.

pygltflib parses the JSON and the GLB container; everything after that
(buffers, accessors, the node hierarchy, skins, animations, images) is
decoded here into plain arrays in the file's own units and axes (glTF: +Y
up, +Z the model's front, right-handed). Nothing here knows about legs.
"""

from __future__ import annotations

import base64
import io
import pathlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.extras import require

if TYPE_CHECKING:
    import os

__all__ = ["Channel", "GltfModel", "MeshPart", "quat_matrix", "read_model", "trs_matrix"]

_COMPONENT = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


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
        index = {int(n): j for j, n in enumerate(self.joints)}
        out = np.full(len(self.joints), -1, np.int64)
        for j, n in enumerate(self.joints):
            p = self.parent[n]
            while p >= 0 and int(p) not in index:
                p = self.parent[p]
            out[j] = index[int(p)] if p >= 0 else -1
        return out


def quat_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of unit quaternions ``(..., 4)`` stored (x, y, z, w)."""
    q = np.asarray(q, np.float64)
    q = q / np.maximum(np.linalg.norm(q, axis=-1, keepdims=True), 1e-12)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def trs_matrix(t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``(..., 4, 4)`` matrices T·R·S from translations ``(..., 3)``, quaternions ``(..., 4)``, scales ``(..., 3)``."""
    t, s = np.asarray(t, np.float64), np.asarray(s, np.float64)
    R = quat_matrix(r)
    M = np.zeros(R.shape[:-2] + (4, 4))
    M[..., :3, :3] = R * s[..., None, :]
    M[..., :3, 3] = t
    M[..., 3, 3] = 1.0
    return M


class _Decoder:
    """Buffers, accessors and images of one file, decoded on demand."""

    def __init__(self, gltf, path: pathlib.Path) -> None:
        self.g = gltf
        self.path = path
        self._buffers: dict[int, bytes] = {}

    def _uri_bytes(self, uri: str, what: str) -> bytes:
        if uri.startswith("data:"):
            try:
                return base64.b64decode(uri.split(",", 1)[1])
            except Exception as e:  # noqa: BLE001 - any decoding failure is the file's fault
                raise ValueError(f"{self.path}: {what} has a data URI that is not base64 ({e})") from None
        target = self.path.parent / uri
        if not target.is_file():
            raise ValueError(f"{self.path}: {what} refers to {uri!r}, which is not a file next to it")
        return target.read_bytes()

    def buffer(self, i: int) -> bytes:
        if i not in self._buffers:
            b = self.g.buffers[i]
            if b.uri is None:
                data = self.g.binary_blob()
                if data is None:
                    raise ValueError(f"{self.path}: buffer {i} has no uri and the file has no binary chunk")
            else:
                data = self._uri_bytes(b.uri, f"buffer {i}")
            self._buffers[i] = bytes(data)
        return self._buffers[i]

    def view(self, i: int) -> tuple[bytes, int, int, int | None]:
        v = self.g.bufferViews[i]
        return self.buffer(v.buffer), v.byteOffset or 0, v.byteLength, v.byteStride

    def accessor(self, i: int) -> np.ndarray:
        """``(count, width)`` (or ``(count,)`` for scalars) as float64 or the integer type."""
        a = self.g.accessors[i]
        dtype = np.dtype(_COMPONENT[a.componentType]).newbyteorder("<")
        width = _WIDTH[a.type]
        if a.bufferView is None:
            out = np.zeros((a.count, width), dtype)
        else:
            data, offset, _length, stride = self.view(a.bufferView)
            offset += a.byteOffset or 0
            item = dtype.itemsize * width
            stride = stride or item
            need = offset + stride * (a.count - 1) + item if a.count else offset
            if need > len(data):
                raise ValueError(f"{self.path}: accessor {i} runs past the end of its buffer")
            raw = np.frombuffer(data, np.uint8, count=need - offset, offset=offset)
            rows = np.lib.stride_tricks.as_strided(raw, (a.count, item), (stride, 1))
            out = np.ascontiguousarray(rows).view(dtype).reshape(a.count, width)
        if a.sparse is not None and a.sparse.count:
            s = a.sparse
            idx_dtype = np.dtype(_COMPONENT[s.indices.componentType]).newbyteorder("<")
            d, o, _l, _s = self.view(s.indices.bufferView)
            idx = np.frombuffer(d, idx_dtype, count=s.count, offset=o + (s.indices.byteOffset or 0))
            d, o, _l, _s = self.view(s.values.bufferView)
            vals = np.frombuffer(d, dtype, count=s.count * width, offset=o + (s.values.byteOffset or 0))
            out = out.copy()
            out[idx.astype(np.int64)] = vals.reshape(s.count, width)
        if a.normalized and dtype.kind in "iu":
            out = np.maximum(out.astype(np.float64) / np.iinfo(dtype).max, -1.0)
        return out[:, 0] if width == 1 else out

    def image(self, i: int) -> np.ndarray | None:
        require("demo", "decoding a glTF texture")
        from PIL import Image

        im = self.g.images[i]
        if im.bufferView is not None:
            data, offset, length, _ = self.view(im.bufferView)
            raw = data[offset : offset + length]
        elif im.uri:
            raw = self._uri_bytes(im.uri, f"image {i}")
        else:
            return None
        try:
            return np.asarray(Image.open(io.BytesIO(raw)).convert("RGBA"))
        except Exception as e:  # noqa: BLE001 - an unreadable texture only costs the texture
            raise ValueError(f"{self.path}: image {i} cannot be decoded ({e})") from None


def _node_trs(node):
    if node.matrix is not None:
        return None
    t = np.array(node.translation if node.translation is not None else [0.0, 0.0, 0.0], np.float64)
    r = np.array(node.rotation if node.rotation is not None else [0.0, 0.0, 0.0, 1.0], np.float64)
    s = np.array(node.scale if node.scale is not None else [1.0, 1.0, 1.0], np.float64)
    return t, r, s


def read_model(path: str | os.PathLike[str]) -> GltfModel:
    """Decode the glTF file at ``path``. ValueError naming the file for a missing, non-glTF or broken file."""
    import pygltflib

    p = pathlib.Path(path)
    if not p.is_file():
        raise ValueError(f"{p}: no such file")
    head = p.read_bytes()[:64]
    is_glb = head[:4] == b"glTF"
    if not is_glb and not head.lstrip()[:1] == b"{":
        raise ValueError(f"{p}: not a glTF file (neither a .glb binary nor glTF JSON)")
    try:
        g = pygltflib.GLTF2().load_binary(str(p)) if is_glb else pygltflib.GLTF2().load_json(str(p))
    except Exception as e:  # noqa: BLE001 - the parser's own errors are deep and unhelpful
        raise ValueError(f"{p}: not a readable glTF file ({type(e).__name__}: {e})") from None
    if g is None:
        raise ValueError(f"{p}: not a readable glTF file")
    version = str(getattr(g.asset, "version", "") or "")
    if not version.startswith("2"):
        raise ValueError(f"{p}: glTF version {version or '?'} is not supported (need 2.0)")
    dec = _Decoder(g, p)

    n = len(g.nodes)
    names = [nd.name or f"node{i}" for i, nd in enumerate(g.nodes)]
    parent = np.full(n, -1, np.int64)
    for i, nd in enumerate(g.nodes):
        for c in nd.children or []:
            parent[c] = i
    trs = [_node_trs(nd) for nd in g.nodes]
    local = np.empty((n, 4, 4))
    for i, nd in enumerate(g.nodes):
        if trs[i] is None:
            local[i] = np.array(nd.matrix, np.float64).reshape(4, 4).T  # glTF stores column-major
        else:
            local[i] = trs_matrix(*trs[i])

    if not g.skins:
        raise ValueError(f"{p}: has no skin (no rigged mesh): ecs-loco needs a skeleton bound to a mesh")
    joint_nodes: list[int] = []
    binds: list[np.ndarray] = []
    skin_maps: list[np.ndarray] = []
    for s, skin in enumerate(g.skins):
        ibm = (
            dec.accessor(skin.inverseBindMatrices).reshape(-1, 4, 4).transpose(0, 2, 1)
            if skin.inverseBindMatrices is not None
            else np.tile(np.eye(4), (len(skin.joints), 1, 1))
        )
        if len(ibm) != len(skin.joints):
            raise ValueError(f"{p}: skin {s} has {len(skin.joints)} joints but {len(ibm)} inverse bind matrices")
        mapping = []
        for jn, m in zip(skin.joints, ibm):
            if jn not in joint_nodes:
                if abs(np.linalg.det(m[:3, :3])) < 1e-12:
                    raise ValueError(f"{p}: joint {names[jn]!r} has a singular inverse bind matrix")
                joint_nodes.append(jn)
                binds.append(np.linalg.inv(m))
            mapping.append(joint_nodes.index(jn))
        skin_maps.append(np.array(mapping, np.int64))
    joints = np.array(joint_nodes, np.int64)
    binds_arr = np.array(binds)
    # Inverse bind matrices map *mesh space* into each joint; when the armature itself is
    # transformed (a rotated or 100x scaled root), mesh space is not the scene's. The skeleton's
    # top joint rarely moves between bind and rest, so its rest world times its inverse bind
    # gives the mesh-to-scene transform, applied to the bind pose and the vertices alike.
    world_rest = world_matrices_of(parent, local)
    top = min(range(len(joints)), key=lambda j: _depth(parent, int(joints[j])))
    mesh_to_scene = world_rest[joints[top]] @ np.linalg.inv(binds_arr[top])
    if not np.all(np.isfinite(mesh_to_scene)) or abs(np.linalg.det(mesh_to_scene[:3, :3])) < 1e-12:
        mesh_to_scene = np.eye(4)
    binds_arr = mesh_to_scene @ binds_arr
    influence = np.zeros(len(joints))
    node_joint = {int(jn): j for j, jn in enumerate(joints)}

    meshes: list[MeshPart] = []
    images: dict[int, np.ndarray | None] = {}
    for i, nd in enumerate(g.nodes):
        if nd.mesh is None:
            continue
        if nd.skin is None:
            # A rigid mesh under a bone moves with that bone: the bone carries weight.
            a = parent[i]
            while a >= 0 and int(a) not in node_joint:
                a = parent[a]
            if a >= 0:
                influence[node_joint[int(a)]] += 1.0
            continue
        remap = skin_maps[nd.skin]
        for prim in g.meshes[nd.mesh].primitives:
            at = prim.attributes
            if at.POSITION is None or at.JOINTS_0 is None or at.WEIGHTS_0 is None:
                continue
            pos = dec.accessor(at.POSITION).astype(np.float64) @ mesh_to_scene[:3, :3].T + mesh_to_scene[:3, 3]
            jt = dec.accessor(at.JOINTS_0).astype(np.int64)
            wt = dec.accessor(at.WEIGHTS_0).astype(np.float64)
            if jt.max(initial=0) >= len(remap):
                raise ValueError(f"{p}: mesh {nd.mesh} refers to joint {jt.max()} of a {len(remap)}-joint skin")
            jt = remap[jt]
            np.add.at(influence, jt.ravel(), wt.ravel())
            total = wt.sum(axis=1, keepdims=True)
            wt = np.where(total > 0, wt / np.maximum(total, 1e-12), [[1.0, 0.0, 0.0, 0.0]])
            idx = (
                dec.accessor(prim.indices).astype(np.int64)
                if prim.indices is not None
                else np.arange(len(pos), dtype=np.int64)
            )
            if prim.mode not in (None, 4):
                continue  # only triangle lists are drawn
            uv = dec.accessor(at.TEXCOORD_0).astype(np.float64) if at.TEXCOORD_0 is not None else np.zeros((len(pos), 2))
            nrm = (
                _unit_rows(dec.accessor(at.NORMAL).astype(np.float64) @ np.linalg.inv(mesh_to_scene[:3, :3]))
                if at.NORMAL is not None
                else vertex_normals(pos, idx.reshape(-1, 3))
            )
            image, color = None, np.ones(4)
            if prim.material is not None:
                pbr = g.materials[prim.material].pbrMetallicRoughness
                if pbr is not None:
                    if pbr.baseColorFactor is not None:
                        color = np.array(pbr.baseColorFactor, np.float64)
                    if pbr.baseColorTexture is not None:
                        src = g.textures[pbr.baseColorTexture.index].source
                        if src is not None:
                            if src not in images:
                                images[src] = dec.image(src)
                            image = images[src]
            meshes.append(MeshPart(pos, nrm, uv, jt, wt, idx, image, color))

    animations: dict[str, list[Channel]] = {}
    for k, anim in enumerate(g.animations or []):
        chans = []
        for ch in anim.channels:
            if ch.target.node is None or ch.target.path not in ("translation", "rotation", "scale"):
                continue
            smp = anim.samplers[ch.sampler]
            times = dec.accessor(smp.input).astype(np.float64).reshape(-1)
            values = dec.accessor(smp.output).astype(np.float64)
            interp = smp.interpolation or "LINEAR"
            if interp == "CUBICSPLINE":
                values = values.reshape(len(times), 3, -1)[:, 1]  # keep the keyed values, drop tangents
            chans.append(Channel(ch.target.node, ch.target.path, times, values.reshape(len(times), -1), interp))
        name = anim.name or f"animation{k}"
        if chans:
            animations[name] = chans
    return GltfModel(str(p), names, parent, local, trs, joints, binds_arr, influence, meshes, animations)


def _unit_rows(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-12)


def _depth(parent: np.ndarray, i: int) -> int:
    d = 0
    while parent[i] >= 0:
        i, d = int(parent[i]), d + 1
    return d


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
    depth = np.array([_depth(parent, i) for i in range(len(parent))], np.int64)
    out = np.empty_like(locals_)
    for d in range(int(depth.max(initial=-1)) + 1):
        level = np.flatnonzero(depth == d)
        if d == 0:
            out[..., level, :, :] = locals_[..., level, :, :]
        else:
            out[..., level, :, :] = out[..., parent[level], :, :] @ locals_[..., level, :, :]
    return out
