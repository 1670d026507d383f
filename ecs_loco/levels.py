"""Levels made of meshes: :class:`MeshGround`, the mesh ground that can also load a glTF level.

A level exported from Blender (+Y up, metres) becomes one mesh per triangle
primitive of every mesh node, placed by the node's world transform (baked
into the vertices, times ``scale``). Each mesh is walkable and climbable
unless its node says otherwise, by custom properties (glTF ``extras``) or by
words in the node's name:

- ``untraversable`` (extras, bool) or the word ``wall`` in the name: a wall
  (not ground, blocks segments);
- ``climbable`` (extras, bool) or the word ``noclimb``: not climbable;
- ``raised`` (extras, bool) or the word ``raised``: a walkable part standing
  on the base surface (a rock, a crate), which a foothold test counts as level;
- ``material`` (extras, str): the material name; else the name of the
  primitive's glTF material; else None.

Words are the parts of the name between characters that are not letters or
digits, compared case-insensitively (``Cliff.wall``, ``crate_raised_02``);
extras win over words. Nodes without a mesh, points and lines are skipped.
Reading a file never runs code from it: the file is parsed as data by the
package's glTF decoder (:mod:`ecs_loco.gltf.reader`).
"""

from __future__ import annotations

import os
import re
from typing import Any

import numpy as np

from ecs_loco.core.ground_args import positive
from ecs_loco.core.mesh.ground import TriangleGround
from ecs_loco.gltf.reader import read_document, world_matrices_of
from ecs_loco.gltf.validate import check_indices, value_or

__all__ = ["MeshGround", "level_meshes"]


def _words(name: str) -> set[str]:
    return {w.lower() for w in re.split(r"[^0-9A-Za-z]+", name) if w}


def _extra(extras: Any, key: str, kind: type, node: str) -> Any:
    if not isinstance(extras, dict) or key not in extras:
        return None
    value = extras[key]
    if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
        raise ValueError(f"node {node!r}: extras[{key!r}] must be a {kind.__name__}, got {value!r}")
    return value


def level_meshes(path: str | os.PathLike[str], scale: float = 1.0) -> list[dict[str, Any]]:
    """The triangle meshes of the glTF level at ``path``, world coordinates times ``scale``.

    Each item: ``name``, ``vertices`` ``(N, 3)``, ``faces`` ``(M, 3)``,
    ``climbable``, ``untraversable``, ``raised``, ``material`` (see the module
    docstring). ValueError naming the file for a missing or unreadable file,
    or one without a single triangle mesh.
    """
    s = positive("scale", scale)
    d = read_document(path)
    p, doc, dec = d.path, d.doc, d.decoder
    nodes = value_or(doc, "nodes", [])
    meshes = value_or(doc, "meshes", [])
    materials = value_or(doc, "materials", [])
    world = world_matrices_of(d.parent, d.local) if len(nodes) else d.local
    out: list[dict[str, Any]] = []
    for i, nd in enumerate(nodes):
        if nd.get("mesh") is None:
            continue
        name = value_or(nd, "name", "") or f"node{i}"
        words = _words(name)
        extras = nd.get("extras")
        unt = _extra(extras, "untraversable", bool, name)
        climb = _extra(extras, "climbable", bool, name)
        raised = _extra(extras, "raised", bool, name)
        material = _extra(extras, "material", str, name)
        m = world[i]
        flip = np.linalg.det(m[:3, :3]) < 0.0  # a mirroring transform turns the winding over
        prims = meshes[nd["mesh"]]["primitives"]
        for k, prim in enumerate(prims):
            at = f"meshes[{nd['mesh']}].primitives[{k}]"
            position = value_or(value_or(prim, "attributes", {}), "POSITION")
            if value_or(prim, "mode", 4) != 4 or position is None:
                continue
            pos = dec.floats(position, f"{at}.attributes.POSITION")
            if prim.get("indices") is not None:
                idx = check_indices(dec.accessor(prim["indices"]).astype(np.int64).reshape(-1), len(pos), str(p),
                                    f"{at}.indices", "vertices")
            else:
                idx = np.arange(len(pos), dtype=np.int64)
            if idx.size % 3:
                raise ValueError(f"{p}: node {name!r} primitive {k} has {idx.size} indices, not a multiple of 3")
            faces = idx.reshape(-1, 3)
            if flip:
                faces = faces[:, ::-1]
            prim_material = None
            if prim.get("material") is not None and 0 <= prim["material"] < len(materials):
                prim_material = value_or(materials[prim["material"]], "name")
            out.append({
                "name": name if len(prims) == 1 else f"{name} primitive {k}",
                "vertices": (pos @ m[:3, :3].T + m[:3, 3]) * s,
                "faces": np.ascontiguousarray(faces),
                "untraversable": bool(unt) if unt is not None else "wall" in words,
                "climbable": bool(climb) if climb is not None else "noclimb" not in words,
                "raised": bool(raised) if raised is not None else "raised" in words,
                "material": material if material is not None else prim_material,
            })
    if not out:
        raise ValueError(f"{p}: has no triangle mesh to stand on")
    return out


class MeshGround(TriangleGround):
    """Ground made of triangle meshes; an :class:`ecs_loco.Ground` (see :mod:`ecs_loco.core.mesh.ground`).

    ``MeshGround(vertices, faces, *, climbable=True, untraversable=False,
    material=None)`` makes mesh 0; :meth:`add_mesh`, :meth:`set_transform`
    and :meth:`remove_mesh` change the set between ticks; :meth:`raycast` and
    :meth:`spherecast` answer batches of casts. :meth:`from_terrain` turns a
    :class:`ecs_loco.Terrain` into triangles; :meth:`from_gltf` loads a level.
    """

    @classmethod
    def from_gltf(cls, path: str | os.PathLike[str], scale: float = 1.0) -> "MeshGround":
        """The level in the glTF file at ``path``: every mesh node with its world transform, times ``scale``.

        Mesh ids follow the file's node order. Flags and materials come from
        node extras and names (see :mod:`ecs_loco.levels`). ValueError naming
        the file for an unreadable file, and naming the node for a bad mesh.
        """
        ground = cls.empty()
        for m in level_meshes(path, scale):
            ground.add_mesh(m["vertices"], m["faces"], climbable=m["climbable"], untraversable=m["untraversable"],
                            material=m["material"], raised=m["raised"], name=m["name"])
        return ground
