"""The saved form of a ground: a :class:`~ecs_loco.Terrain` (heights, grid, bounds, obstacles, material) or a
:class:`~ecs_loco.MeshGround` (every mesh's triangles, face rows, flags, material and transform)."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from ecs_loco.codecs_checks import Reader, _optional, real, text
from ecs_loco.core.mesh.ground import TriangleGround
from ecs_loco.core.terrain import Terrain
from ecs_loco.levels import MeshGround

__all__ = ["ground_data", "ground_from_data", "mesh_ground_data", "mesh_ground_from_data", "terrain_data",
           "terrain_from_data"]


_OBSTACLES = ("kind", "center", "size", "yaw_deg", "radius", "untraversable")


def ground_data(ground: Any) -> dict[str, Any] | None:
    """The saved form of a ground: :func:`terrain_data` for a :class:`Terrain`, :func:`mesh_ground_data` for a
    mesh ground (:class:`~ecs_loco.MeshGround`), None for any other :class:`~ecs_loco.Ground` (a game's own
    ground is the game's to save; restoring needs it passed in)."""
    if isinstance(ground, Terrain):
        return terrain_data(ground)
    if isinstance(ground, TriangleGround):
        return mesh_ground_data(ground)
    return None


def ground_from_data(d: Any, where: str) -> Terrain | MeshGround:
    """The ground :func:`ground_data` saved: a :class:`~ecs_loco.MeshGround` where ``d`` says ``"kind": "mesh"``,
    else a :class:`Terrain`. ValueError naming where for anything wrong."""
    if isinstance(d, dict) and "kind" in d:
        return mesh_ground_from_data(d, where)
    return terrain_from_data(d, where)


def terrain_data(t: Terrain) -> dict[str, Any]:
    """A :class:`Terrain`: its height samples, grid, reported bounds, obstacle records and material."""
    obs = t.obstacles
    return {
        "material": t.material,
        "heights": np.array(t.heights, np.float64),
        "cell_size": float(t.cell_size),
        "origin": [float(v) for v in t.origin],
        "bounds": [float(v) for v in t.footprint()],
        "obstacles": {
            "kind": [str(k) for k in obs["kind"]],
            "center": np.array(obs["center"], np.float64).reshape(-1, 3),
            "size": np.array(obs["size"], np.float64).reshape(-1, 3),
            "yaw_deg": np.array(obs["yaw_deg"], np.float64),
            "radius": np.array(obs["radius"], np.float64),
            "untraversable": np.array(obs["untraversable"], bool),
        },
    }


def terrain_from_data(d: Any, where: str) -> Terrain:
    # A save from before materials were saved has none.
    r = Reader(d, where, _optional(d, ("heights", "cell_size", "origin", "bounds", "obstacles"), ("material",)))
    material = None if not r.optional("material") else r.text("material")
    heights = r.array("heights", "f", (None, None))
    cell = r.number("cell_size", 0.0, None, lo_open=True)
    origin = [real(v, f"{r.at('origin')}[{i}]") for i, v in enumerate(r.items("origin", 2))]
    bounds = [real(v, f"{r.at('bounds')}[{i}]") for i, v in enumerate(r.items("bounds", 4))]
    o = r.sub("obstacles", _OBSTACLES)
    kinds = [text(k, f"{o.at('kind')}[{i}]", ("box", "sphere")) for i, k in enumerate(o.items("kind"))]
    n = len(kinds)
    center, size = o.array("center", "f", (n, 3)), o.array("size", "f", (n, 3))
    yaw, radius = o.array("yaw_deg", "f", (n,)), o.array("radius", "f", (n,))
    unt = o.array("untraversable", "b", (n,))
    try:
        t = Terrain.from_heights(heights, cell, origin)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None
    grid = t.footprint()
    span = max(grid[1] - grid[0], grid[3] - grid[2])
    slack = 1e-9 * span
    inside = (grid[0] - slack <= bounds[0] < bounds[1] <= grid[1] + slack
              and grid[2] - slack <= bounds[2] < bounds[3] <= grid[3] + slack)
    if not inside:
        raise ValueError(f"{r.at('bounds')} {bounds} must be ordered and lie on the height grid {list(grid)}")
    # The centred constructors report exactly +-size/2, which the grid's own extent may miss by an ulp;
    # Terrain has no public setter for that.
    t._bounds = tuple(bounds)
    try:
        for i, kind in enumerate(kinds):
            if kind == "box":
                t.add_box(center[i], size[i], yaw_deg=float(yaw[i]), untraversable=bool(unt[i]))
            else:
                t.add_sphere(center[i], float(radius[i]), untraversable=bool(unt[i]))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{o.where}[{i}]: {exc}") from None
    t.material = material
    return t


_MESH_GROUND = ("kind", "next_id", "meshes")
_GROUND_MESH = ("id", "name", "vertices", "faces", "rows", "climbable", "untraversable", "raised", "moving",
                "material", "matrix")


def mesh_ground_data(g: TriangleGround) -> dict[str, Any]:
    """A mesh ground: every mesh's triangles (as given), face rows, flags, material and transform, and the next id."""
    meshes, next_id = g.saved_meshes()
    return {"kind": "mesh", "next_id": int(next_id), "meshes": [{
        "id": int(m["id"]), "name": str(m["name"]),
        "vertices": np.array(m["vertices"], np.float64), "faces": np.array(m["faces"], np.int64),
        "rows": np.array(m["rows"], np.int64),
        "climbable": bool(m["climbable"]), "untraversable": bool(m["untraversable"]), "raised": bool(m["raised"]),
        "moving": bool(m["moving"]), "material": m["material"], "matrix": np.array(m["matrix"], np.float64),
    } for m in meshes]}


def mesh_ground_from_data(d: Any, where: str) -> MeshGround:
    """The :class:`~ecs_loco.MeshGround` :func:`mesh_ground_data` saved (same ids, trees and transforms).

    ValueError naming where for a wrong key, type, shape or value, a bad mesh
    (NaN vertices, faces out of range, degenerate faces, a matrix that is not
    rigid) or ids out of order.
    """
    r = Reader(d, where, _MESH_GROUND)
    r.text("kind", ("mesh",))
    next_id = r.integer("next_id", 0)
    meshes = []
    for i, m in enumerate(r.items("meshes")):
        mr = Reader(m, f"{r.at('meshes')}[{i}]", _GROUND_MESH)
        meshes.append({
            "id": mr.integer("id", 0), "name": mr.text("name"),
            "vertices": mr.array("vertices", "f", (None, 3)), "faces": mr.array("faces", "iu", (None, 3)),
            "rows": mr.array("rows", "iu", (None,)),
            "climbable": mr.flag("climbable"), "untraversable": mr.flag("untraversable"), "raised": mr.flag("raised"),
            "moving": mr.flag("moving"), "material": mr.text("material") if mr.optional("material") else None,
            "matrix": mr.array("matrix", "f", (4, 4)),
        })
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a saved mesh holds no degenerate face: one is a bad save
            return MeshGround.from_saved_meshes(meshes, next_id)
    except (TypeError, ValueError, UserWarning) as exc:
        raise ValueError(f"{where}: {exc}") from None
