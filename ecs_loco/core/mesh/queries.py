"""Batched ray and sphere casts over a :class:`ecs_loco.core.mesh.scene.Packed` mesh set, in numpy shapes.

Batch contract: origins and directions are ``(..., 3)`` arrays whose leading
shapes broadcast (world frame, metres; directions need not be unit length,
a zero direction never hits); reach and radius broadcast with the batch.
Results have the broadcast batch shape (``(...)`` and ``(..., 3)``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ecs_loco.core.ground_args import as_float, as_points
from ecs_loco.core.mesh.cast import cast_batch, crossings_batch, rect_batch, within_any_batch
from ecs_loco.core.mesh import fused as _fused
from ecs_loco.core.mesh.fused import blocked_batch, down_memo, within_solid_batch
from ecs_loco.core.mesh.plan_grid import down_batch, grid_range
from ecs_loco.core.mesh.scene import WALK_BASE, WALK_RAISED, Packed

__all__ = ["RayHits", "blocked", "cast", "down_cast", "buried", "may_bury", "crossings", "rect_tops", "range_bound",
           "rest_against", "run", "PARITY_DIRECTION"]

#: The direction of the containment test's rays: skewed off every axis so that
#: it rarely grazes an edge of an axis-aligned mesh (which could miscount).
PARITY_DIRECTION = np.array([0.3271, 0.8793, 0.3461]) / np.linalg.norm([0.3271, 0.8793, 0.3461])

_DOWN = np.array([0.0, -1.0, 0.0])


@dataclass(frozen=True, eq=False)
class RayHits:
    """The answers of a batch of casts, each of the batch shape ``S``.

    ``hit`` ``S`` bool; ``distance`` ``S`` metres travelled along the unit
    direction (``inf`` on a miss; for a sphere, the distance its centre
    travelled); ``point`` ``S + (3,)`` world contact point (the surface point
    touched; the origin on a miss); ``normal`` ``S + (3,)`` unit world normal
    of the surface there, turned to face the cast (``(0, 1, 0)`` on a miss);
    ``mesh`` ``S`` int mesh id (-1 on a miss); ``face`` ``S`` int row of the
    face in the faces the mesh was given (-1 on a miss); ``material`` ``S``
    object array of the mesh's material name (None on a miss or for a mesh
    without one).
    """

    hit: np.ndarray
    distance: np.ndarray
    point: np.ndarray
    normal: np.ndarray
    mesh: np.ndarray
    face: np.ndarray
    material: np.ndarray


def _rays(origins: object, directions: object, reach: object) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple]:
    o = as_points("origins", origins)
    d = as_points("directions", directions)
    r = as_float("max_distance", reach)
    if np.isnan(r).any() or (r < 0.0).any():
        raise ValueError(f"max_distance must be >= 0 (inf allowed), got {reach!r}")
    try:
        shape = np.broadcast_shapes(o.shape[:-1], d.shape[:-1], r.shape)
    except ValueError:
        raise ValueError(f"origins, directions and max_distance must broadcast together, got shapes "
                         f"{o.shape}, {d.shape} and {r.shape}") from None
    o = np.ascontiguousarray(np.broadcast_to(o, shape + (3,)).reshape(-1, 3))
    d = np.broadcast_to(d, shape + (3,)).reshape(-1, 3)
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.ascontiguousarray(d / length[:, None])
    r = np.array(np.broadcast_to(r, shape).reshape(-1), dtype=np.float64)
    r[~(length > 0.0)] = -1.0  # a zero direction reaches nothing
    return o, unit, r, shape


def run(packed: Packed, o: np.ndarray, d: np.ndarray, reach: np.ndarray, radius: float, include: int,
        cull: bool, any_hit: bool = False) -> tuple[np.ndarray, ...]:
    """The raw kernel answers ``(t, instance, packed triangle, point, normal)`` of flat ``(n, 3)`` rays."""
    n = o.shape[0]
    t = np.empty(n)
    inst = np.empty(n, np.int64)
    tri = np.empty(n, np.int64)
    point = np.array(o)
    normal = np.zeros((n, 3))
    normal[:, 1] = 1.0
    if n and packed.any(include):
        cast_batch(o, d, reach, float(radius), include, cull, any_hit, *packed.instances(), *packed.broad.arrays(),
                   *packed.nodes(),
                   packed.v0, packed.e1, packed.e2, packed.normal, t, inst, tri, point, normal)
    else:
        t[:] = np.inf
        inst[:] = -1
        tri[:] = -1
    return t, inst, tri, point, normal


def rest_against(packed: Packed, points: np.ndarray, normals: np.ndarray, gap: float, lift: float,
                 include: int) -> np.ndarray:
    """``(n,)`` the instance of ``include`` whose face, facing along unit ``normals`` ``(n, 3)``, lies at most
    ``gap`` m from each point ``(n, 3)`` against its normal (cast from ``lift`` m over it); -1 where none does."""
    _, inst, _, _, _ = run(packed, points + normals * lift, -normals, np.full(len(points), gap + lift), 0.0, include,
                           True)
    return inst


def cast(packed: Packed, materials: dict[int, str | None], origins: object, directions: object,
         max_distance: object, radius: float, include: int, both_sides: bool) -> RayHits:
    """Nearest hit of each ray (``radius`` 0) or sphere (``radius`` > 0) within ``max_distance`` (see :class:`RayHits`)."""
    o, d, reach, shape = _rays(origins, directions, max_distance)
    t, inst, tri, point, normal = run(packed, o, d, reach, radius, include, not both_sides)
    hit = inst >= 0
    mesh = np.where(hit, packed.ids[np.maximum(inst, 0)] if packed.ids.size else -1, -1)
    face = np.where(hit, packed.face[np.maximum(tri, 0)] if packed.face.size else -1, -1)
    material = np.empty(mesh.shape, object)
    for m in np.unique(mesh[hit]):
        material[mesh == m] = materials.get(int(m))
    return RayHits(hit.reshape(shape), t.reshape(shape), point.reshape(shape + (3,)), normal.reshape(shape + (3,)),
                   mesh.reshape(shape), face.reshape(shape), material.reshape(shape))


def down_cast(packed: Packed, x: np.ndarray, z: np.ndarray, start: np.ndarray, include: int,
              normals: bool = True, instances: bool = False, memo: bool = False) -> tuple:
    """Straight down from ``(x, start, z)`` (flat ``(n,)``) onto upward faces of ``include``:
    ``(hit (n,), height (n,), normal (n, 3))`` (height NaN, normal +Y on a miss; None unless ``normals``),
    and with ``instances`` the instance hit ``(n,)`` (-1 on a miss) as a fourth item.

    Through the plan grids when every included mesh is turned about +Y only,
    else through the trees. ``memo``: plan-grid casts go through this
    placement's memo of answers (:func:`ecs_loco.core.mesh.fused.down_memo`,
    :data:`~ecs_loco.core.mesh.fused.MEMO_SLOTS` slots), the same bits."""
    n = x.shape[0]
    if n and packed.any(include) and packed.level_only(include):
        y = np.empty(n)
        inst = np.empty(n, np.int64)
        tri = np.empty(n, np.int64)
        xc, zc, sc = (np.ascontiguousarray(v, np.float64) for v in (x, z, start))
        if memo:
            bits = np.empty((n, 3), np.int64)
            bits[:, 0], bits[:, 1], bits[:, 2] = xc.view(np.int64), zc.view(np.int64), sc.view(np.int64)
            table = packed.fact(("down memo", include), lambda: _fused.memo_table(_fused.MEMO_SLOTS))
            down_memo(xc, zc, sc, bits, include, packed.flags, packed.rot, packed.trans, packed.wlo, packed.whi,
                      packed.tri0, *packed.broad.arrays(), *packed.grids(), *table, y, inst, tri)
        else:
            down_batch(xc, zc, sc, include, packed.flags, packed.rot, packed.trans, packed.wlo, packed.whi,
                       packed.tri0, *packed.broad.arrays(), *packed.grids(), y, inst, tri)
        hit = inst >= 0
        normal = None
        if normals:
            normal = np.zeros((n, 3))
            normal[:, 1] = 1.0
            if hit.any():
                k, j = inst[hit], tri[hit]
                normal[hit] = np.einsum("nij,nj->ni", packed.rot[k], packed.normal[j])
        out = (hit, np.where(hit, y, np.nan), normal)
        return out + (inst,) if instances else out
    o = np.empty((n, 3))
    o[:, 0], o[:, 1], o[:, 2] = x, start, z
    d = np.ascontiguousarray(np.broadcast_to(_DOWN, o.shape))
    reach = np.full(n, np.inf)
    t, inst, _, point, normal = run(packed, o, d, reach, 0.0, include, True)
    hit = inst >= 0
    y = np.where(hit, point[:, 1], np.nan)
    return (hit, y, normal, inst) if instances else (hit, y, normal)


def _solids(packed: Packed, include: int) -> np.ndarray:
    """The instances of ``include`` that can enclose anything: not a mesh covering its plan bounds in one
    layer (a heightfield's triangles)."""
    return packed.fact(("solids", include), lambda: np.flatnonzero(((packed.flags & include) != 0) & ~packed.cover))


def may_bury(packed: Packed, include: int) -> bool:
    """Whether any mesh of ``include`` can enclose a point (else :func:`buried` is False everywhere)."""
    return bool(_solids(packed, include).size)


def buried(packed: Packed, points: np.ndarray, ground: np.ndarray, include: int, gap: float,
           fused: bool = True) -> np.ndarray:
    """Whether each point ``(n, 3)`` lies inside a solid of ``include`` that stands on its ground ``(n,)`` (m).

    Inside: the nearest face straight above the point shows its back (an
    upward face: the solid's top). Standing on the ground: the nearest face
    straight below, either side, lies at most ``gap`` (m) over ``ground``,
    so no air is between the solid and the ground (a wall on the floor,
    not a tunnel's roof slab over it). Only points inside the world bounds
    of a mesh that can enclose anything (not one covering its plan bounds in
    one layer) are cast from, so a point in the open costs a bounds test
    (``fused``: only of the solids the plan-view grid lists for it, the same answers).
    """
    n = points.shape[0]
    out = np.zeros(n, bool)
    solid = _solids(packed, include)
    if not n or not solid.size:
        return out
    p = np.ascontiguousarray(points, np.float64)
    within = np.zeros(n, bool)
    if fused:
        mask = packed.fact(("solid mask", include), lambda: np.isin(np.arange(len(packed.flags)), solid))
        within_solid_batch(p, mask, packed.wlo, packed.whi, *packed.broad.arrays(), within)
    else:
        lo, hi = packed.fact(("solid bounds", include), lambda: (np.ascontiguousarray(packed.wlo[solid]),
                                                                 np.ascontiguousarray(packed.whi[solid])))
        within_any_batch(p, lo, hi, within)
    rows = np.flatnonzero(within)
    if not rows.size:
        return out
    o = np.ascontiguousarray(p[rows])
    up = np.ascontiguousarray(np.broadcast_to(-_DOWN, o.shape))
    down = np.ascontiguousarray(np.broadcast_to(_DOWN, o.shape))
    far = np.full(len(rows), np.inf)
    t_any, inst_any, *_ = run(packed, o, up, far.copy(), 0.0, include, False)
    t_front, inst_front, *_ = run(packed, o, up, far.copy(), 0.0, include, True)
    inside = (inst_any >= 0) & ((inst_front < 0) | (t_any < t_front))
    t_below, inst_below, *_ = run(packed, o, down, far.copy(), 0.0, include, False)
    on_ground = (inst_below >= 0) & (o[:, 1] - t_below <= ground[rows] + gap)
    out[rows] = inside & on_ground
    return out


def crossings(packed: Packed, points: np.ndarray, include: int) -> np.ndarray:
    """Whether each point ``(n, 3)`` lies inside a closed mesh of ``include`` (odd face crossings)."""
    out = np.zeros(points.shape[0], np.int64)
    if points.shape[0] and packed.any(include):
        crossings_batch(np.ascontiguousarray(points), PARITY_DIRECTION, include, *packed.instances(),
                        *packed.broad.arrays(),
                        *packed.nodes(), packed.v0, packed.e1, packed.e2, out)
    return (out & 1) == 1


def blocked(packed: Packed, pa: np.ndarray, pb: np.ndarray, include: int, fused: bool = True) -> np.ndarray:
    """``(n,)`` whether each segment ``pa -> pb`` (flat ``(n, 3)``) touches a face of a mesh of ``include`` (either
    side, grazing counts) or starts inside a closed one: an any-hit cast along it, then the parity count
    (:func:`crossings`) of the rest. ``fused``: both in one compiled call (:func:`blocked_batch`), the same bits."""
    o = np.ascontiguousarray(pa, np.float64)
    d = pb - o
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    if fused:
        out = np.zeros(o.shape[0], bool)
        blocked_batch(o, np.ascontiguousarray(pb, np.float64), length, PARITY_DIRECTION, include,
                      *packed.instances(), *packed.broad.arrays(), *packed.nodes(), packed.v0, packed.e1, packed.e2,
                      packed.normal, out)
        return out
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(length[:, None] > 0.0, d / length[:, None], (0.0, 1.0, 0.0))
    t, inst, _, _, _ = run(packed, o, np.ascontiguousarray(unit), length, 0.0, include, False, any_hit=True)
    out = inst >= 0
    rest = np.flatnonzero(~out)
    if rest.size:
        out[rest] = crossings(packed, o[rest], include)
    return out


def rect_tops(packed: Packed, xa: np.ndarray, xb: np.ndarray, za: np.ndarray, zb: np.ndarray,
              include: int) -> tuple[np.ndarray, np.ndarray]:
    """``(top, any)`` ``(n,)`` of flat plan-view rectangles over the meshes of ``include`` (see ``rect_batch``)."""
    n = xa.shape[0]
    top = np.full(n, -np.inf)
    meets = np.zeros(n, bool)
    if n and packed.any(include):
        rect_batch(*(np.ascontiguousarray(v, np.float64) for v in (xa, xb, za, zb)), include, *packed.instances(),
                   *packed.broad.arrays(), *packed.nodes(), packed.v0, packed.e1, packed.e2, top, meets)
    return top, meets


def range_bound(packed: Packed, xa: np.ndarray, xb: np.ndarray, za: np.ndarray, zb: np.ndarray,
                include: int) -> np.ndarray:
    """Upper bound ``(n,)`` on highest minus lowest walkable face over flat plan-view rectangles, else inf.

    Finite only for a rectangle inside the plan bounds of a base mesh that
    covers them in one layer, unturned (``Packed.cover``): there every point
    has ground at or above that mesh's lowest face in the grid cells the
    rectangle meets, and no ground above the highest of those faces and of
    the other walkable faces meeting it.
    """
    n = xa.shape[0]
    out = np.full(n, np.inf)
    cover = np.flatnonzero(packed.cover)
    if not n or not cover.size:
        return out
    cols = [np.ascontiguousarray(v, np.float64) for v in (xa, xb, za, zb)]
    bases = int(np.count_nonzero(packed.flags & WALK_BASE))
    others = (include & WALK_RAISED) | (include & WALK_BASE if bases > 1 else 0)
    top = rect_tops(packed, *cols, others)[0] if others and packed.any(others) else np.full(n, -np.inf)
    low, high = np.empty(n), np.empty(n)
    for k in cover:
        inside = ((cols[0] >= packed.wlo[k, 0]) & (cols[1] <= packed.whi[k, 0])
                  & (cols[2] >= packed.wlo[k, 2]) & (cols[3] <= packed.whi[k, 2]))
        if not inside.any():
            continue
        g = packed.plan_grids[k]
        tx, ty, tz = (float(v) for v in packed.trans[k])
        grid_range(*cols, g.x0, g.z0, g.cell, g.nx, g.nz, tx, ty, tz, g.cell_low, g.cell_high, low, high)
        np.minimum(out, np.where(inside, np.maximum(top, high) - low, np.inf), out=out)
    return out
