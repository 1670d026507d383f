"""The built-in level's mesh features: a rock tower, an arch bridge, an overhang and a moving platform (no GL).

Each feature is a closed triangle mesh, counter-clockwise seen from outside
(so its upward faces are ground, and every face is a surface a climbing
creature may hold on to), placed on the heightfield by a yaw and a
translation. :func:`build_features` lays them out east of the spawn point:

- ``tower``: a rock tower (an irregular eight-sided frustum, 4.5 m tall),
  climbable; a creature that does not climb meets it as a wall;
- ``arch``: an arch bridge (a thick ribbon following a half sine), walked
  over on its deck and under in its middle (2.3 m of headroom);
- ``overhang``: a cliff with a shelf reaching out over the ground at its top
  (a Γ-shaped prism): the shelf's underside is a ceiling to climb along;
- ``platform``: a slab that slides to and fro near the ground (:class:`Platform`
  gives its transform at any time; :class:`demo_game.world.DemoWorld` moves it
  with ``MeshGround.set_transform`` between ticks).

The tower and the overhang are two meshes each: their upward faces
(walkable, climbable) and the rest, their sides and the shelf's underside
(``... sides``: climbable; a creature that does not climb stops at them as
at any wall of a walkable mesh, and :attr:`FeatureLayout.sides_untraversable`
makes them untraversable for every creature, climbers included). The numbers that shape the layout
are :class:`FeatureLayout` fields.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ecs_loco.core.mesh.shapes import box_mesh

__all__ = ["Feature", "FeatureLayout", "Platform", "build_features", "loft", "ribbon", "tower_mesh",
           "arch_mesh", "overhang_mesh"]

#: Colours (linear RGB) of the features.
TOWER = (0.66, 0.60, 0.54)
ARCH = (0.62, 0.55, 0.45)
OVERHANG = (0.64, 0.57, 0.50)
PLATFORM = (0.30, 0.45, 0.62)


@dataclass
class Feature:
    """One mesh of the level: ``vertices`` ``(N, 3)`` world metres at its rest place, ``faces`` ``(M, 3)``.

    ``climbable``, ``untraversable``, ``raised`` and ``material`` are the
    ground's flags (:meth:`ecs_loco.MeshGround.add_mesh`); ``colour`` is how
    it is drawn; ``mesh_id`` is its id in the level's ground once added.
    """

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    colour: tuple[float, float, float]
    climbable: bool = True
    untraversable: bool = False
    raised: bool = False
    material: str | None = "rock"
    mesh_id: int = -1

    def as_level_mesh(self) -> dict[str, Any]:
        """The feature as an item like :func:`ecs_loco.levels.level_meshes` gives."""
        return {"name": self.name, "vertices": self.vertices, "faces": self.faces, "climbable": self.climbable,
                "untraversable": self.untraversable, "raised": self.raised, "material": self.material}


@dataclass(frozen=True)
class FeatureLayout:
    """Where the features stand and how big they are (metres, degrees, seconds).

    ``*_at``: (x, z) of each feature's anchor on the heightfield, ``*_yaw``
    its compass turn. The platform slides from ``platform_at`` by
    ``platform_travel`` along its yaw and back, once every
    ``platform_period`` seconds, resting ``platform_dwell`` of those at each
    end; its top stands ``platform_lift`` above the ground at its start.
    A face counts as the top of the tower or the overhang where its normal is
    within ``top_within_deg`` of straight up; ``sides_untraversable`` flags
    their other faces untraversable, so that climbers cannot climb them either.
    """

    top_within_deg: float = 45.0
    sides_untraversable: bool = False
    tower_at: tuple[float, float] = (7.5, 14.0)
    tower_radius: float = 1.4
    tower_height: float = 4.5
    arch_at: tuple[float, float] = (2.5, 6.0)
    arch_yaw: float = 90.0
    arch_span: float = 16.0
    arch_rise: float = 2.6
    arch_thickness: float = 0.3
    arch_width: float = 3.0
    overhang_at: tuple[float, float] = (-5.0, 13.0)
    overhang_yaw: float = 0.0
    overhang_height: float = 3.0
    overhang_reach: float = 3.0
    overhang_width: float = 6.0
    platform_at: tuple[float, float] = (4.0, 0.0)
    platform_yaw: float = 90.0
    platform_size: tuple[float, float, float] = (3.0, 0.3, 3.0)
    platform_lift: float = 0.25
    platform_travel: float = 6.0
    platform_period: float = 24.0
    platform_dwell: float = 4.0


def loft(a: np.ndarray, b: np.ndarray, cap_a: Any, cap_b: Any) -> tuple[np.ndarray, np.ndarray]:
    """A closed solid between two rings of points: ``(vertices (2n, 3), faces (M, 3))``.

    ``a`` and ``b`` ``(n, 3)``: the rings, ``b`` listed counter-clockwise
    seen from beyond ``b`` looking toward ``a``, and ``a`` in the same order
    (vertex ``i`` of each joined by a side edge). ``cap_a``, ``cap_b``
    ``(K, 3)`` int: each cap's triangles as indices into its ring,
    counter-clockwise as the ring is. The faces are counter-clockwise seen
    from outside.
    """
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 3 or len(a) < 3:
        raise ValueError(f"rings must both be (n >= 3, 3), got {a.shape} and {b.shape}")
    n = len(a)
    i = np.arange(n)
    j = (i + 1) % n
    sides = np.concatenate([np.stack([i, j, n + j], 1), np.stack([i, n + j, n + i], 1)])
    ca = np.asarray(cap_a, np.int64).reshape(-1, 3)[:, ::-1]  # seen from outside a, the ring turns the other way
    cb = np.asarray(cap_b, np.int64).reshape(-1, 3) + n
    return np.concatenate([a, b]), np.ascontiguousarray(np.concatenate([sides, ca, cb]))


def fan(n: int, kernel: int = 0) -> np.ndarray:
    """``(n - 2, 3)`` triangles of a ring of ``n`` points fanned from point ``kernel`` (star-shaped from it)."""
    i = (kernel + 1 + np.arange(n - 2)) % n
    return np.stack([np.full(n - 2, kernel), i, (i + 1) % n], 1)


def ribbon(bottom: np.ndarray, top: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
    """A thick ribbon: the band between polylines ``bottom`` and ``top`` ``(P, 2)`` (x, y) extruded ``width``
    along z (centred on z = 0). Point ``k`` of each is a pair; x rises along both, ``top`` above ``bottom``."""
    bottom, top = np.asarray(bottom, float), np.asarray(top, float)
    P = len(bottom)
    ring2 = np.concatenate([bottom, top[::-1]])  # counter-clockwise seen from +z
    k = np.arange(P - 1)
    quads = np.concatenate([np.stack([k, k + 1, 2 * P - 2 - k], 1), np.stack([k, 2 * P - 2 - k, 2 * P - 1 - k], 1)])
    half = 0.5 * float(width)
    a = np.column_stack([ring2, np.full(2 * P, -half)])
    b = np.column_stack([ring2, np.full(2 * P, half)])
    return loft(a, b, quads, quads)


def _place(v: np.ndarray, at: tuple[float, float], y: float, yaw_deg: float) -> np.ndarray:
    """Local points ``(N, 3)`` turned by ``yaw_deg`` (a compass turn, +Z toward +X) and moved to (x, y, z)."""
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    R = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return v @ R.T + np.array([at[0], y, at[1]])


def tower_mesh(radius: float, height: float, seed: int = 3, sides: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A rock tower standing on y = 0 (from 0.4 m below it): an irregular frustum, narrower at the top."""
    rng = np.random.default_rng(seed)
    ang = 2 * math.pi * np.arange(sides) / sides + rng.uniform(-0.15, 0.15, sides)
    r = radius * rng.uniform(0.85, 1.1, sides)
    # x = r sin(a), z = r cos(a) with a rising is counter-clockwise seen from above (+Y).
    ring = np.column_stack([np.sin(ang), np.zeros(sides), np.cos(ang)]) * r[:, None]
    a = ring + [0.0, -0.4, 0.0]
    b = ring * 0.8 + [0.0, height, 0.0]
    return loft(a, b, fan(sides), fan(sides))


def arch_mesh(span: float, rise: float, thickness: float, width: float,
              samples: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """An arch bridge along x from 0 to ``span``: its deck rises as a half sine to ``rise``; its ends sink
    below y = 0 so they meet uneven ground."""
    x = np.linspace(0.0, span, samples)
    top = rise * np.sin(np.pi * x / span)
    bottom = np.minimum(top - thickness, top - thickness - 0.5 * (1.0 - np.sin(np.pi * x / span)))
    return ribbon(np.column_stack([x, bottom]), np.column_stack([x, top]), width)


def overhang_mesh(height: float, reach: float, width: float, wall: float = 1.5,
                  shelf: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """A cliff ``wall`` m thick with a shelf reaching ``reach`` m out (+x) at its top, ``width`` along z:
    a Γ-shaped prism from 0.4 m below y = 0 to ``height``; the shelf's underside is ``shelf`` m below the top."""
    lo, under = -0.4, height - shelf
    profile = np.array([[0.0, lo], [wall, lo], [wall, under], [wall + reach, under], [wall + reach, height],
                        [0.0, height]])  # counter-clockwise seen from +z, star-shaped from its last point
    half = 0.5 * float(width)
    a = np.column_stack([profile, np.full(6, -half)])
    b = np.column_stack([profile, np.full(6, half)])
    caps = fan(6, kernel=5)
    return loft(a, b, caps, caps)


class Platform:
    """A slab sliding to and fro: its rigid transform at any time (:meth:`matrix`).

    ``start`` (3,) world point where the slab's rest mesh is, ``travel``
    (3,) the offset of the far end. In each ``period`` s it rests ``dwell`` s at
    the start, eases out to the far end, rests ``dwell`` s, and eases back.
    """

    def __init__(self, travel: np.ndarray, period: float, dwell: float) -> None:
        if not (period > 0 and 0 <= 2 * dwell < period):
            raise ValueError(f"period must be > 0 and dwell in [0, period / 2), got {period!r}, {dwell!r}")
        self.travel = np.asarray(travel, float).reshape(3)
        self.period = float(period)
        self.dwell = float(dwell)

    def fraction(self, t: float) -> float:
        """How far along its travel (0 at the start, 1 at the far end) the slab is at ``t`` seconds."""
        p = float(t) % self.period
        move = 0.5 * self.period - self.dwell
        if p < self.dwell:
            return 0.0
        if p < 0.5 * self.period:
            u = (p - self.dwell) / move
        elif p < 0.5 * self.period + self.dwell:
            return 1.0
        else:
            u = 1.0 - (p - 0.5 * self.period - self.dwell) / move
        return u * u * (3.0 - 2.0 * u)

    def matrix(self, t: float) -> np.ndarray:
        """The slab's world transform ``(4, 4)`` at ``t`` s (a translation, column vectors)."""
        m = np.eye(4)
        m[:3, 3] = self.fraction(t) * self.travel
        return m


@dataclass
class FeatureSet:
    """:func:`build_features`' result: the features, and the platform's mover (its feature is ``platform``)."""

    features: list[Feature] = field(default_factory=list)
    platform: Platform | None = None

    def named(self, name: str) -> Feature:
        for f in self.features:
            if f.name == name:
                return f
        raise KeyError(f"no feature named {name!r}; there are {[f.name for f in self.features]}")


def build_features(ground: Any, layout: FeatureLayout = FeatureLayout()) -> FeatureSet:
    """The four features placed on ``ground`` (anything with ``height_at(x, z)``, the heightfield)."""
    L = layout

    def g(at: tuple[float, float]) -> float:
        return float(np.asarray(ground.height_at(at[0], at[1])))

    out = FeatureSet()
    up = math.cos(math.radians(L.top_within_deg))

    def split(name: str, v: np.ndarray, f: np.ndarray, colour: tuple[float, float, float]) -> None:
        tri = v[f]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        top = n[:, 1] > up * np.linalg.norm(n, axis=1)
        out.features.append(Feature(name, v, f[top], colour))
        out.features.append(Feature(f"{name} sides", v, f[~top], colour, untraversable=L.sides_untraversable))

    v, f = tower_mesh(L.tower_radius, L.tower_height)
    split("tower", _place(v, L.tower_at, g(L.tower_at), 0.0), f, TOWER)
    v, f = arch_mesh(L.arch_span, L.arch_rise, L.arch_thickness, L.arch_width)
    # The arch's x runs along its yaw's forward (+Z turned): local x -> local z first.
    v = v[:, [2, 1, 0]]
    f = f[:, ::-1]  # swapping two axes mirrors the mesh: turn its faces back outward
    v[:, 2] -= 0.5 * L.arch_span
    out.features.append(Feature("arch", _place(v, L.arch_at, g(L.arch_at) - 0.05, L.arch_yaw), f, ARCH))
    v, f = overhang_mesh(L.overhang_height, L.overhang_reach, L.overhang_width)
    split("overhang", _place(v, L.overhang_at, g(L.overhang_at), L.overhang_yaw), f, OVERHANG)
    sx, sy, sz = L.platform_size
    base = g(L.platform_at) + L.platform_lift - 0.5 * sy
    v, f = box_mesh(np.array([L.platform_at[0], base, L.platform_at[1]]), np.array([sx, sy, sz]), L.platform_yaw)
    out.features.append(Feature("platform", v, f, PLATFORM, climbable=False, raised=True, material="metal"))
    yaw = math.radians(L.platform_yaw)
    out.platform = Platform(L.platform_travel * np.array([math.sin(yaw), 0.0, math.cos(yaw)]), L.platform_period,
                            L.platform_dwell)
    return out
