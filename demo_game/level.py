"""The demo level as pure data: a Terrain plus what is drawn but not simulated.

:func:`build_level` returns a :class:`Level`; nothing here touches GL, so it
is testable on its own. Layout (x east, z north, metres, a 100 m square):

- centre (spawn, around the origin): gently rolling ground and four walls;
- west (x < -12): rolling hills up to about 1.6 m, the keyframe comparison lanes;
- north-west (x < -18, z > 14): a forest of untraversable trees;
- north: a 25° slope (z 13-22) up onto a 4 m plateau (z 22-40) with cliff edges;
- east (x 26-38): three ramps of 8°, 14° and 20° ending in drops;
- south-east (x 12-34, z -38 to -18): a bumpy field of walkable spheres;
- rocks (untraversable boulders) scattered in between;
- just ahead of the spawn, meshes (:mod:`demo_game.mesh_features`): an arch
  bridge, a climbable rock tower, an overhang whose shelf is a ceiling, and a
  platform sliding to and fro.

With the mesh features (the default) the ground is a
:class:`ecs_loco.MeshGround`: the heightfield and its obstacles as triangles
(:meth:`ecs_loco.MeshGround.from_terrain`) plus one mesh per feature; the
heightfield itself stays in :attr:`Level.heightfield` for drawing.

:func:`gltf_level` makes a :class:`Level` of a glTF file instead: its meshes
are the ground (:class:`ecs_loco.MeshGround`) and are drawn as they are.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from demo_game.mesh_features import FeatureLayout, FeatureSet, build_features
from ecs_loco.core.terrain import Terrain
from ecs_loco.levels import MeshGround, level_meshes

SIZE = 100.0
CELL = 0.5
PLATEAU_HEIGHT = 4.0
SLOPE_DEG = 25.0
RAMP_DEGS = (8.0, 14.0, 20.0)

#: Colours (linear RGB) the renderer uses for the level.
GRASS = (0.36, 0.52, 0.26)
CLIFF = (0.46, 0.40, 0.33)
WALL = (0.66, 0.24, 0.18)
ROCK = (0.42, 0.36, 0.44)
BUMP = (0.72, 0.62, 0.42)
TRUNK = (0.40, 0.27, 0.16)
LEAVES = (0.16, 0.40, 0.17)


@dataclass
class Level:
    """The terrain and the drawn-only extras.

    ``trunks`` ``(T, 2, 3)`` segment ends of tree trunks (their obstacle is a
    box in :attr:`terrain`), ``trunk_radius`` ``(T,)``; ``canopies``
    ``(C, 3)`` centres with ``canopy_radii`` ``(C, 3)``; ``trunk_obstacles``
    the obstacle ids drawn as trunks rather than boxes; ``spawn`` (x, z) and
    ``spawn_heading_deg`` for the player; ``lanes``: (x0, z, x1) keyframe
    comparison lanes walked toward +x; ``meshes``: for a level loaded from a
    file, the items of :func:`ecs_loco.levels.level_meshes` that
    :attr:`terrain` (then a :class:`ecs_loco.MeshGround`) is made of, drawn as
    they are (empty for the built-in level); ``heightfield``: the built-in
    level's :class:`ecs_loco.Terrain` (drawn as the grass and its obstacles;
    the same object as :attr:`terrain` without the mesh features, None for a
    file's level); ``features``: the built-in level's mesh features and
    platform (:class:`demo_game.mesh_features.FeatureSet`), whose meshes are
    in :attr:`terrain` (their ``mesh_id``), or None.
    """

    terrain: Terrain | MeshGround
    trunks: np.ndarray
    trunk_radius: np.ndarray
    canopies: np.ndarray
    canopy_radii: np.ndarray
    trunk_obstacles: frozenset
    spawn: tuple[float, float] = (0.0, -2.0)
    spawn_heading_deg: float = 0.0
    lanes: list = field(default_factory=list)
    meshes: list = field(default_factory=list)
    heightfield: Terrain | None = None
    features: FeatureSet | None = None


def _smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3 - 2 * t)


def heights(size: float = SIZE, cell: float = CELL, seed: int = 7) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(h, x, z)``: the heightfield samples ``(n, n)`` and their axes ``(n,)``."""
    n = round(size / cell) + 1
    ax = np.linspace(-size / 2, size / 2, n)
    x, z = np.meshgrid(ax, ax)  # x varies along columns, z along rows (Terrain's layout)
    rng = np.random.default_rng(seed)
    h = np.zeros_like(x)
    for _ in range(6):  # a few plane waves: smooth, with no grid artefacts
        d = rng.uniform(0, 2 * math.pi)
        lam = rng.uniform(9.0, 20.0)
        k = 2 * math.pi / lam
        h += rng.uniform(0.5, 1.0) * np.sin(k * (math.sin(d) * x + math.cos(d) * z) + rng.uniform(0, 2 * math.pi))
    h /= np.abs(h).max()
    # Mostly level near the spawn, real hills in the west.
    amp = 0.25 + 1.35 * _smoothstep(-10.0, -22.0, x)
    h *= amp

    # 25° slope up to the plateau (x -8..6), cliffs elsewhere around the plateau.
    t = math.tan(math.radians(SLOPE_DEG))
    z0 = 22.0 - PLATEAU_HEIGHT / t
    plateau = (x >= -8) & (x <= 22) & (z >= 22) & (z <= 40)
    h[plateau] = PLATEAU_HEIGHT
    ramp = (x >= -8) & (x <= 6) & (z >= z0) & (z < 22)
    h[ramp] = np.maximum(h[ramp], (z[ramp] - z0) * t)

    # Three ramps toward +x, each 4 m wide, ending at a drop.
    for k, deg in enumerate(RAMP_DEGS):
        zc = -4.0 + 6.0 * k
        band = (z >= zc) & (z <= zc + 4.0) & (x >= 26.0) & (x <= 38.0)
        top = 8.0 * math.tan(math.radians(deg))
        h[band] = np.maximum(h[band], np.minimum((x[band] - 26.0) * math.tan(math.radians(deg)), top))
    return h, ax, ax


def _ground(terrain: Terrain, x: float, z: float) -> float:
    return float(terrain.height_at(x, z))


def build_level(seed: int = 7, bump_count: int = 70,
                features: FeatureLayout | None = FeatureLayout()) -> Level:
    """Build the demo level (deterministic for a seed).

    ``features``: where the arch, tower, overhang and platform stand; they
    make the ground a :class:`ecs_loco.MeshGround` (which needs numba, the
    ``fast`` extra). None: no mesh features, the ground is the plain
    heightfield.
    """
    h, ax, _ = heights(seed=seed)
    terrain = Terrain.from_heights(h, CELL, (ax[0], ax[0]))
    rng = np.random.default_rng(seed + 1)

    # Walls: untraversable boxes (x, z, length, yaw).
    for x, z, length, yaw in ((-13.0, -9.0, 7.0, 60.0), (-7.0, 6.0, 7.0, 90.0), (15.0, 5.0, 8.0, 35.0),
                              (-4.0, -16.0, 6.0, -20.0)):
        g = _ground(terrain, x, z)
        terrain.add_box((x, g + 0.55, z), (length, 1.5, 0.5), yaw_deg=yaw, untraversable=True)

    # Rocks: untraversable boulders.
    rocks = [(-6.0, -13.0, 1.0), (11.0, 13.0, 1.4), (20.0, -6.0, 1.1), (-14.0, -3.0, 1.3), (4.0, 10.0, 0.9),
             (24.0, 16.0, 1.6), (-24.0, -42.0, 1.2), (40.0, -8.0, 1.5), (-2.0, 44.0, 1.2), (30.0, 40.0, 1.8)]
    for x, z, r in rocks:
        terrain.add_sphere((x, _ground(terrain, x, z) + 0.35 * r, z), r, untraversable=True)

    # The bumpy field: walkable spheres half sunk into the ground.
    # (Every walkable sphere costs the simulation's ground queries a little: 70 big ones, not 800 small.)
    bx = rng.uniform(12.0, 34.0, bump_count)
    bz = rng.uniform(-38.0, -18.0, bump_count)
    br = rng.uniform(0.5, 1.2, bump_count)
    bg = terrain.height_at(bx, bz)
    for x, z, r, g in zip(bx, bz, br, bg):
        terrain.add_sphere((x, g - 0.45 * r, z), r, untraversable=False)

    # Trees: an untraversable trunk box each, drawn as a trunk and a canopy.
    trunks, radii, canopies, canopy_r, ids = [], [], [], [], []
    placed: list[tuple[float, float]] = []
    while len(placed) < 32:
        x, z = rng.uniform(-46.0, -18.0), rng.uniform(14.0, 46.0)
        if any((x - px) ** 2 + (z - pz) ** 2 < 3.5 ** 2 for px, pz in placed):
            continue
        placed.append((x, z))
        g = _ground(terrain, x, z)
        tall = rng.uniform(2.6, 3.8)
        r = rng.uniform(0.18, 0.28)
        ids.append(terrain.add_box((x, g + tall / 2, z), (2 * r, tall, 2 * r), untraversable=True))
        trunks.append(((x, g - 0.1, z), (x, g + tall, z)))
        radii.append(r)
        cr = rng.uniform(1.1, 1.6)
        canopies.append((x, g + tall + 0.6 * cr, z))
        canopy_r.append((cr, 1.3 * cr, cr))
    lanes = [(-38.0, z, -12.0) for z in (-38.0, -30.0, -22.0, -14.0)]
    ground: Terrain | MeshGround = terrain
    feature_set = None
    if features is not None:
        feature_set = build_features(terrain, features)
        ground = MeshGround.from_terrain(terrain)
        for f in feature_set.features:
            f.mesh_id = ground.add_mesh(f.vertices, f.faces, climbable=f.climbable, untraversable=f.untraversable,
                                        material=f.material, raised=f.raised, moving=f.name == "platform",
                                        name=f.name)
    return Level(
        terrain=ground,
        heightfield=terrain,
        features=feature_set,
        trunks=np.array(trunks, float),
        trunk_radius=np.array(radii, float),
        canopies=np.array(canopies, float),
        canopy_radii=np.array(canopy_r, float),
        trunk_obstacles=frozenset(ids),
        lanes=lanes,
    )


def gltf_level(path: str | os.PathLike[str], scale: float = 1.0) -> Level:
    """The glTF level at ``path`` (times ``scale``) as a :class:`Level`: its meshes are the ground and the picture.

    The spawn point is the middle of the walkable meshes' plan-view bounds;
    there are no trees and no gallery lanes. ValueError (from
    :func:`ecs_loco.levels.level_meshes`) naming the file for a missing or
    unreadable file, or one with no triangle mesh.
    """
    ground = MeshGround.from_gltf(path, scale)
    parts = level_meshes(path, scale)  # the same meshes with their flags, for drawing and crowd placement
    xmin, xmax, zmin, zmax = ground.footprint()
    return Level(terrain=ground, trunks=np.zeros((0, 2, 3)), trunk_radius=np.zeros(0),
                 canopies=np.zeros((0, 3)), canopy_radii=np.zeros((0, 3)), trunk_obstacles=frozenset(),
                 spawn=(0.5 * (xmin + xmax), 0.5 * (zmin + zmax)), meshes=parts)


class ShadowGround:
    """Where the built-in level's blob shadows fall: its heightfield, or its mesh ground over a mesh feature.

    The heightfield answers most points far more cheaply than the meshes;
    inside the plan-view bounds of a feature (the platform's whole travel
    included) the mesh ground answers, so shadows lie on the arch's deck and
    the platform. ``height_at`` and ``normal_at`` as :class:`ecs_loco.Ground`'s.
    """

    def __init__(self, level: Level) -> None:
        self.level = level
        boxes = []
        fs = level.features
        for f in (fs.features if fs is not None else ()):
            v = f.vertices
            if f.name == "platform" and fs.platform is not None:
                v = np.concatenate([v, v + fs.platform.travel])
            boxes.append((v[:, [0, 2]].min(axis=0), v[:, [0, 2]].max(axis=0)))
        self._lo = np.array([b[0] for b in boxes]).reshape(-1, 2)
        self._hi = np.array([b[1] for b in boxes]).reshape(-1, 2)

    def _on_feature(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        p = np.stack([x, z], axis=-1)[..., None, :]
        return np.any(np.all((p >= self._lo) & (p <= self._hi), axis=-1), axis=-1)

    def _answer(self, name: str, x: Any, z: Any, below: Any) -> np.ndarray:
        x, z = np.asarray(x, float), np.asarray(z, float)
        b = None if below is None else np.broadcast_to(np.asarray(below, float), x.shape)
        t = self.level.heightfield if self.level.heightfield is not None else self.level.terrain
        out = np.asarray(getattr(t, name)(x, z, below=b), float).copy()
        on = self._on_feature(x, z)
        if on.any() and self.level.terrain is not t:
            out[on] = getattr(self.level.terrain, name)(x[on], z[on], below=None if b is None else b[on])
        return out

    def height_at(self, x: Any, z: Any, *, below: Any = None) -> np.ndarray:
        return self._answer("height_at", x, z, below)

    def normal_at(self, x: Any, z: Any, *, below: Any = None) -> np.ndarray:
        return self._answer("normal_at", x, z, below)


def crowd_spots(level: Level, n: int, seed: int = 0, clearance: float = 2.5) -> np.ndarray:
    """``(n, 2)`` (x, z) places for a crowd: on walkable, fairly level ground, clear of obstacles.

    A grid is thinned to spots whose ground varies less than 0.8 m within 1.5 m
    and that are at least ``clearance`` metres from every untraversable obstacle;
    the grid gets finer until ``n`` spots fit. Deterministic for a seed.
    """
    if n < 0:
        raise ValueError(f"n must be >= 0, got {n!r}")
    t = level.terrain
    if level.meshes:  # a mesh level: its walls are meshes, kept clear of by their plan-view bounds
        walls = [m["vertices"] for m in level.meshes if m["untraversable"]]
        centre = np.array([0.5 * (v.min(axis=0) + v.max(axis=0)) for v in walls]).reshape(-1, 3)
        size = np.array([v.max(axis=0) - v.min(axis=0) for v in walls]).reshape(-1, 3)
        xmin, xmax, zmin, zmax = t.footprint()
    else:
        obs = level.heightfield.obstacles
        wall = obs[obs["untraversable"]]
        centre, size = wall["center"], wall["size"]
        if level.features is not None:  # the mesh features (and the platform's whole travel) by their bounds
            boxes = []
            for f in level.features.features:
                v = f.vertices
                if f.name == "platform" and level.features.platform is not None:
                    v = np.concatenate([v, v + level.features.platform.travel])
                boxes.append((0.5 * (v.min(axis=0) + v.max(axis=0)), v.max(axis=0) - v.min(axis=0)))
            centre = np.concatenate([centre, [b[0] for b in boxes]])
            size = np.concatenate([size, [b[1] for b in boxes]])
        xmin, xmax, zmin, zmax = -45.0, 45.0, -45.0, 45.0
    reach = 0.5 * np.linalg.norm(size[:, [0, 2]], axis=1)
    spacing = 5.0
    while True:
        x, z = (a.ravel() for a in np.meshgrid(np.arange(xmin, xmax + 1e-9, spacing),
                                               np.arange(zmin, zmax + 1e-9, spacing)))
        d = np.hypot(x[:, None] - centre[None, :, 0], z[:, None] - centre[None, :, 2])
        ok = np.all(d - reach[None, :] > clearance, axis=1)
        g = t.height_at(x, z)
        for dx, dz in ((1.5, 0), (-1.5, 0), (0, 1.5), (0, -1.5)):
            ok &= np.abs(t.height_at(x + dx, z + dz) - g) < 0.8
        spots = np.stack([x[ok], z[ok]], axis=1)
        if len(spots) >= n or spacing < 1.0:
            break
        spacing *= 0.8
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(spots))
    # Nearest to the centre first, so a small crowd gathers where the camera starts.
    order = order[np.argsort(np.hypot(spots[order, 0], spots[order, 1]), kind="stable")]
    return spots[order[:n]]
