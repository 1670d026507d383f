"""The level's own drawables for the demo: obstacles and trees as instance rows, the mesh features."""

from __future__ import annotations

import numpy as np

from demo_game import instances, render
from demo_game.level import BUMP, LEAVES, ROCK, TRUNK, WALL, Level
from demo_game.meshes import level_mesh

__all__ = ["FEATURE_GRID", "FeatureMeshes", "static_rows"]


def static_rows(level: Level) -> instances.Batch:
    """Instance rows of the level's obstacles and trees (built once; none for a mesh level)."""
    out = instances.Batch.empty()
    if level.meshes or level.heightfield is None:
        return out
    obs = level.heightfield.obstacles
    ids = np.arange(len(obs))
    is_box = (obs["kind"] == "box") & ~np.isin(ids, list(level.trunk_obstacles))
    b = obs[is_box]
    out.box.append(instances.box_rows(b["center"], b["size"], b["yaw_deg"], WALL, grid=0.6))
    s = obs[obs["kind"] == "sphere"]
    rock = s["untraversable"]
    out.sphere.append(instances.sphere_rows(s["center"][rock], s["radius"][rock], ROCK, grid=0.25))
    out.sphere.append(instances.sphere_rows(s["center"][~rock], s["radius"][~rock], BUMP, grid=0.5))
    if len(level.trunks):
        a, t = level.trunks[:, 0], level.trunks[:, 1]
        out.cylinder.append(instances.segment_rows(a, t, level.trunk_radius, 0.7 * level.trunk_radius, TRUNK))
        R = np.broadcast_to(np.eye(3), (len(level.canopies), 3, 3))
        out.sphere.append(instances.ellipsoid_rows(level.canopies, R, level.canopy_radii, LEAVES))
        out.shadow.append(instances.shadow_rows(level.canopies * [1, 0, 1] + level.trunks[:, 0] * [0, 1, 0],
                                                level.canopy_radii[:, 0] * 1.1, 0.45, level.heightfield))
    return out


#: How strongly the world grid shows on the level's mesh features (0: not at all, 1: fully).
FEATURE_GRID = 0.6


class FeatureMeshes:
    """The built-in level's mesh features (:mod:`demo_game.mesh_features`), one instanced draw each.

    Static features keep their one instance row; the moving platform's row is
    set each frame from ``matrix`` (see :meth:`place`).
    """

    def __init__(self, level: Level, prog) -> None:
        self.parts: dict[str, render.InstancedMesh] = {}
        self.colours: dict[str, tuple] = {}
        fs = level.features
        for f in (fs.features if fs is not None else ()):
            mesh, _ranges, _boxes = level_mesh([f.as_level_mesh()])
            self.parts[f.name] = render.InstancedMesh(mesh, prog)
            self.colours[f.name] = f.colour
            self.place(f.name, np.eye(4))

    def place(self, name: str, matrix: np.ndarray) -> None:
        """Draw feature ``name`` moved by the rigid transform ``matrix`` ``(4, 4)`` from where it was built."""
        m = np.asarray(matrix, float)
        row = instances.rows(m[None, :3, 3], m[None, :3, :3], np.r_[self.colours[name], 1.0][None],
                             np.array([[1.0, FEATURE_GRID, 0.0, 0.0]]))
        self.parts[name].set_instances(row)

    def draw(self, frame: render.FrameUniforms) -> None:
        for part in self.parts.values():
            part.draw(frame)
