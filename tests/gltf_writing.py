"""The glTF plumbing both test rig writers share: one binary buffer filled with accessors, skinned box meshes, saving.

:mod:`tests.rigs` (joints only) and :mod:`tests.artist_rigs` (bones with heads
and tails) place their skeletons differently but write them the same way:
every array goes into one buffer behind its own buffer view and accessor, each
weighted joint gets a box of eight skinned vertices, and the file is saved as
``.glb``, ``.gltf`` with a data-URI buffer or ``.gltf`` with a sibling ``.bin``.
"""

from __future__ import annotations

import base64
import pathlib

import numpy as np
import pygltflib

#: The eight triangles of a box's four sides, as indices into its two rings of four corners
#: (corners 0-3 round the first ring, 4-7 the same round the second).
BOX_SIDES = ((0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5), (2, 3, 7), (2, 7, 6), (3, 0, 4), (3, 4, 7))


class Buffer:
    """One glTF buffer being filled: its bytes, and the buffer views and accessors that point into it."""

    def __init__(self) -> None:
        self.blob = bytearray()
        self.views: list[pygltflib.BufferView] = []
        self.accessors: list[pygltflib.Accessor] = []

    def add(self, array, component: int, kind: str, target: int | None = None, minmax: bool = False) -> int:
        """Append ``array`` (``(count, ...)``, already of the dtype ``component`` names) 4-byte aligned behind a
        view and an accessor of type ``kind``; ``minmax`` records its per-component bounds. Returns the accessor's
        index."""
        data = np.ascontiguousarray(array).tobytes()
        while len(self.blob) % 4:
            self.blob.append(0)
        view = pygltflib.BufferView(buffer=0, byteOffset=len(self.blob), byteLength=len(data), target=target)
        self.views.append(view)
        self.blob.extend(data)
        acc = pygltflib.Accessor(bufferView=len(self.views) - 1, componentType=component, count=len(array), type=kind)
        if minmax:
            acc.min = np.asarray(array).reshape(len(array), -1).min(axis=0).tolist()
            acc.max = np.asarray(array).reshape(len(array), -1).max(axis=0).tolist()
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def skinned_mesh(self, name: str, pos, joints, weights, indices) -> pygltflib.Mesh:
        """A one-primitive mesh: ``pos`` ``(V, 3)`` vertex positions, ``joints`` ``(V, 4)`` joint slots of the skin,
        ``weights`` ``(V, 4)``, ``indices`` ``(3 T,)`` triangle corners."""
        attrs = pygltflib.Attributes(
            POSITION=self.add(np.array(pos, np.float32), pygltflib.FLOAT, "VEC3", pygltflib.ARRAY_BUFFER, minmax=True),
            JOINTS_0=self.add(np.array(joints, np.uint16), pygltflib.UNSIGNED_SHORT, "VEC4", pygltflib.ARRAY_BUFFER),
            WEIGHTS_0=self.add(np.array(weights, np.float32), pygltflib.FLOAT, "VEC4", pygltflib.ARRAY_BUFFER),
        )
        ind = self.add(np.array(indices, np.uint32), pygltflib.UNSIGNED_INT, "SCALAR", pygltflib.ELEMENT_ARRAY_BUFFER)
        return pygltflib.Mesh(name=name, primitives=[pygltflib.Primitive(attributes=attrs, indices=ind)])


def add_box(pos: list, joints: list, weights: list, indices: list, rings, slot: int) -> None:
    """Append a box bound wholly to skin slot ``slot``: ``rings`` is its two rings of four corners (each ``(3,)``,
    in the order :data:`BOX_SIDES` assumes); the lists grow in place."""
    base = len(pos)
    for corner in rings:
        pos.append(corner)
        joints.append([slot, 0, 0, 0])
        weights.append([1.0, 0.0, 0.0, 0.0])
    for q in BOX_SIDES:
        indices.extend(base + k for k in q)


def write(path: pathlib.Path, fmt: str, buf: Buffer, asset: pygltflib.Asset, scene_nodes: list[int], nodes: list,
          meshes: list, skins: list, animations: list) -> pathlib.Path:
    """Write one scene of root indices ``scene_nodes`` over ``nodes``, with the meshes, skins and animations whose
    arrays are in ``buf``, at ``path`` as ``fmt`` (as :func:`save` takes it); returns ``path``."""
    g = pygltflib.GLTF2(
        asset=asset,
        scene=0,
        scenes=[pygltflib.Scene(nodes=scene_nodes)],
        nodes=nodes,
        meshes=meshes,
        skins=skins,
        accessors=buf.accessors,
        bufferViews=buf.views,
        buffers=[pygltflib.Buffer(byteLength=len(buf.blob))],
        animations=animations,
    )
    return save(g, buf.blob, path, fmt)


def save(g: pygltflib.GLTF2, blob: bytes, path: pathlib.Path, fmt: str) -> pathlib.Path:
    """Write ``g`` with buffer ``blob`` at ``path`` as ``fmt``: ``"glb"``, ``"gltf"`` (data-URI buffer) or
    ``"gltf+bin"`` (sibling ``.bin`` file); returns ``path``."""
    if fmt == "glb":
        g.set_binary_blob(bytes(blob))
        g.save_binary(str(path))
    elif fmt == "gltf":
        g.buffers[0].uri = "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode()
        g.save_json(str(path))
    elif fmt == "gltf+bin":
        bin_path = path.with_suffix(".bin")
        bin_path.write_bytes(bytes(blob))
        g.buffers[0].uri = bin_path.name
        g.save_json(str(path))
    else:
        raise ValueError(f"fmt must be glb, gltf or gltf+bin, got {fmt!r}")
    return path
