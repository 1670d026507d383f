"""The built-in level written as a glTF level file, for ``python -m demo_game --level PATH`` (no GL).

:func:`save_level` writes a binary glTF (``.glb``) with one mesh node per
mesh of the level's ground: the heightfield's grid, each box and sphere, and
each mesh feature at its rest place (the platform does not move in a file).
Each node carries its flags as the custom properties
:func:`ecs_loco.levels.level_meshes` reads (``untraversable``, ``climbable``,
``raised``, ``material``), so ``--level`` loads the same ground back.
"""

from __future__ import annotations

import json
import os
import struct
from typing import Any

import numpy as np

from demo_game.level import Level
from ecs_loco.core.mesh.shapes import box_mesh, grid_mesh, sphere_mesh

__all__ = ["level_parts", "save_level"]

_FLOAT, _UINT = 5126, 5125
_GLB_MAGIC, _JSON_CHUNK, _BIN_CHUNK = 0x46546C67, 0x4E4F534A, 0x004E4942


def level_parts(level: Level) -> list[dict[str, Any]]:
    """The meshes of a built-in ``level`` with their flags, as :func:`ecs_loco.levels.level_meshes` items.

    ValueError for a level without a heightfield (one loaded from a file is one already).
    """
    t = level.heightfield
    if t is None:
        raise ValueError("level has no heightfield: only the built-in level can be saved")
    material = getattr(t, "material", None)
    v, f = grid_mesh(np.asarray(t.heights), t.cell_size, *t.origin)
    parts = [{"name": "ground", "vertices": v, "faces": f, "untraversable": False, "climbable": False,
              "raised": False, "material": material}]
    for i, rec in enumerate(t.obstacles):
        if rec["kind"] == "box":
            v, f = box_mesh(rec["center"], rec["size"], float(rec["yaw_deg"]))
        else:
            v, f = sphere_mesh(rec["center"], float(rec["radius"]))
        unt = bool(rec["untraversable"])
        parts.append({"name": f"{rec['kind']} {i}", "vertices": v, "faces": f, "untraversable": unt,
                      "climbable": False, "raised": not unt, "material": material})
    for feat in (level.features.features if level.features is not None else ()):
        parts.append(feat.as_level_mesh())
    return parts


def save_level(level: Level, path: str | os.PathLike[str]) -> int:
    """Write the built-in ``level`` to ``path`` as a binary glTF; returns the number of mesh nodes.

    ValueError as :func:`level_parts`; OSError if the file cannot be written.
    """
    blob = bytearray()
    views: list[dict] = []
    accessors: list[dict] = []
    meshes: list[dict] = []
    nodes: list[dict] = []

    def add(data: np.ndarray, kind: str, ctype: int) -> int:
        raw = data.tobytes()
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(raw)})
        acc: dict[str, Any] = {"bufferView": len(views) - 1, "componentType": ctype, "count": len(data), "type": kind}
        if kind == "VEC3":
            acc["min"], acc["max"] = data.min(axis=0).tolist(), data.max(axis=0).tolist()
        accessors.append(acc)
        blob.extend(raw + b"\0" * (-len(raw) % 4))
        return len(accessors) - 1

    for part in level_parts(level):
        faces = np.asarray(part["faces"], np.int64)
        used = np.unique(faces)  # only the vertices its faces use (the features' split tops share vertices)
        v = np.ascontiguousarray(np.asarray(part["vertices"], float)[used], "<f4")
        idx = np.ascontiguousarray(np.searchsorted(used, faces).reshape(-1), "<u4")
        pos = add(v, "VEC3", _FLOAT)
        ind = add(idx, "SCALAR", _UINT)
        meshes.append({"primitives": [{"attributes": {"POSITION": pos}, "indices": ind}]})
        extras = {"untraversable": bool(part["untraversable"]), "climbable": bool(part["climbable"]),
                  "raised": bool(part["raised"])}
        if part["material"] is not None:
            extras["material"] = str(part["material"])
        nodes.append({"name": part["name"], "mesh": len(meshes) - 1, "extras": extras})
    doc = {"asset": {"version": "2.0", "generator": "ecs-loco demo_game.level_file"}, "scene": 0,
           "scenes": [{"nodes": list(range(len(nodes)))}], "nodes": nodes, "meshes": meshes,
           "bufferViews": views, "accessors": accessors, "buffers": [{"byteLength": len(blob)}]}
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    with open(path, "wb") as fh:
        fh.write(struct.pack("<III", _GLB_MAGIC, 2, total))
        fh.write(struct.pack("<II", len(text), _JSON_CHUNK) + text)
        fh.write(struct.pack("<II", len(blob), _BIN_CHUNK) + bytes(blob))
    return len(nodes)
