"""Read a glTF 2.0 file (.gltf with embedded or sibling buffers, or .glb) into numpy arrays.

The container and the JSON document are read and checked by
:mod:`ecs_loco.gltf.validate` (a malformed file is refused before anything
is allocated); everything after that (buffers, accessors, the node
hierarchy, skins, animations, images) is decoded here into plain arrays in
the file's own units and axes (glTF: +Y up, +Z the model's front,
right-handed). Nothing here knows about legs.

The work is done by topic: what a decoded file holds (:mod:`ecs_loco.gltf.model`),
the decoding of buffers, accessors and images (:mod:`ecs_loco.gltf.decoder`) and
the node hierarchy's matrices (:mod:`ecs_loco.gltf.nodes`); this module reads a
file through them and gathers their public names.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.gltf.decoder import _Decoder
from ecs_loco.gltf.model import Channel, GltfModel, MeshPart
from ecs_loco.gltf.nodes import node_depths, sample_locals, trs_matrix, world_matrices, world_matrices_of
from ecs_loco.gltf.validate import (
    check_document,
    check_indices,
    check_resampling,
    check_times,
    node_parents,
    read_container,
    value_or,
)

if TYPE_CHECKING:
    import os

__all__ = ["Channel", "GltfDocument", "GltfModel", "MeshPart", "node_depths", "read_document", "read_model", "trs_matrix"]

# sample_locals, world_matrices, world_matrices_of and vertex_normals are importable from here too.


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
