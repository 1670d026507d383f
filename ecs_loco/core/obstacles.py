"""Box and sphere obstacles on a ground: their records, packed columns and batched queries.

Obstacles are

* oriented boxes (rotated about +Y by ``yaw_deg``; as everywhere in the
  package a yaw ``θ`` turns body +Z towards +X, so the box's local +Z axis
  points along ``(sin θ, 0, cos θ)``),
* spheres,

each either *walkable* (rocks, platforms: its top face or upper cap is ground
a foot can stand on) or *untraversable* (walls, trees: not ground, and
segments through it are blocked). Obstacles are closed: touching a face
counts.

:class:`Obstacles` holds the records (:data:`OBSTACLE_DTYPE`) and, per kind
and flag, packed numpy columns rebuilt whenever a record is added. A query is
one broadcast over ``(obstacles, points)`` pairs, in chunks of about
:data:`PAIR_CHUNK` pairs: a cheap world bounding-box test selects candidate
pairs (through an :class:`ObstacleGrid` when a pack is large) and the exact
test runs only on those, so cost grows with the number of nearby obstacles
rather than with all of them. Queries take flat ``(n,)`` coordinates or
``(3, n)`` columns; the caller broadcasts and reshapes.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.obstacle_grid import GRID_MIN_OBSTACLES, ObstacleGrid
from ecs_loco.core.vec import clamp

__all__ = ["Obstacles", "OBSTACLE_DTYPE", "PAIR_CHUNK"]

#: Queries against obstacles work on ``(points, obstacles)`` pair blocks of
#: about this many pairs at a time.
PAIR_CHUNK = 1 << 17

#: Record layout of :attr:`Obstacles.records`. ``size`` holds full extents (for
#: a sphere ``2 * radius`` on every axis); ``radius`` is 0 for boxes;
#: ``yaw_deg`` is 0 for spheres.
OBSTACLE_DTYPE = np.dtype(
    [
        ("kind", "U6"),
        ("center", np.float64, (3,)),
        ("size", np.float64, (3,)),
        ("yaw_deg", np.float64),
        ("radius", np.float64),
        ("untraversable", np.bool_),
    ]
)

_UP = np.array([0.0, 1.0, 0.0])


def _chunks(n: int, per_row: int):
    step = max(1, PAIR_CHUNK // max(1, per_row))
    for start in range(0, n, step):
        yield slice(start, min(n, start + step))


# ---------------------------------------------------------------------------
# packed obstacle arrays and pair kernels
# ---------------------------------------------------------------------------
#
# Pair masks are laid out obstacle-major, ``(M, n)``: the long, contiguous
# axis is the query axis, which keeps numpy's inner loops vectorised (the
# ``(n, M)`` layout is about ten times slower for small M). A cheap world
# bounding-box mask picks candidate pairs; the exact test runs on those only.


class _Boxes:
    """Packed boxes: 1-D parameter columns plus world bounding boxes.

    ``lo`` and ``hi`` have shape ``(3, M, 1)`` so ``lo[axis]`` broadcasts
    against a query row of shape ``(n,)`` into an ``(M, n)`` mask.
    """

    __slots__ = ("n", "ids", "cx", "cy", "cz", "hx", "hy", "hz", "cos", "sin", "top", "lo", "hi", "grid")

    def __init__(self, records: np.ndarray, ids: np.ndarray) -> None:
        self.n = len(records)
        self.ids = ids
        c = records["center"].reshape(-1, 3)
        h = 0.5 * records["size"].reshape(-1, 3)
        yaw = np.radians(records["yaw_deg"])
        self.cx, self.cy, self.cz = (np.ascontiguousarray(c[:, k]) for k in range(3))
        self.hx, self.hy, self.hz = (np.ascontiguousarray(h[:, k]) for k in range(3))
        self.cos, self.sin = np.cos(yaw), np.sin(yaw)
        self.top = self.cy + self.hy
        ac, as_ = np.abs(self.cos), np.abs(self.sin)
        ext = np.stack([ac * self.hx + as_ * self.hz, self.hy, as_ * self.hx + ac * self.hz])
        self.lo = (c.T - ext)[:, :, None]
        self.hi = (c.T + ext)[:, :, None]
        self.grid = ObstacleGrid(self.lo, self.hi) if self.n >= GRID_MIN_OBSTACLES else None


class _Spheres:
    __slots__ = ("n", "ids", "cx", "cy", "cz", "r", "r2", "lo", "hi", "grid")

    def __init__(self, records: np.ndarray, ids: np.ndarray) -> None:
        self.n = len(records)
        self.ids = ids
        c = records["center"].reshape(-1, 3)
        self.cx, self.cy, self.cz = (np.ascontiguousarray(c[:, k]) for k in range(3))
        self.r = np.ascontiguousarray(records["radius"])
        self.r2 = self.r * self.r
        self.lo = (c.T - self.r)[:, :, None]
        self.hi = (c.T + self.r)[:, :, None]
        self.grid = ObstacleGrid(self.lo, self.hi) if self.n >= GRID_MIN_OBSTACLES else None


def _mask_pairs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(obstacle, query)`` index arrays of the true entries of an ``(M, n)`` mask."""
    flat = np.flatnonzero(mask)
    k = flat // mask.shape[1]
    return k, flat - k * mask.shape[1]


def _footprint_pairs(x: np.ndarray, z: np.ndarray, pack) -> tuple[np.ndarray, np.ndarray]:
    """Pairs whose obstacle's world bounding box covers ``(x, z)`` in plan view."""
    if pack.grid is not None:
        return pack.grid.point_pairs(x, z)
    return _footprint_pairs_all(x, z, pack)


def _footprint_pairs_all(x: np.ndarray, z: np.ndarray, pack) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_footprint_pairs` by the all-pairs ``(M, n)`` mask."""
    m = np.empty((pack.n, x.shape[0]), bool)
    tmp = np.empty_like(m)
    np.greater_equal(x, pack.lo[0], out=m)
    m &= np.less_equal(x, pack.hi[0], out=tmp)
    m &= np.greater_equal(z, pack.lo[2], out=tmp)
    m &= np.less_equal(z, pack.hi[2], out=tmp)
    return _mask_pairs(m)


def _segment_pairs(lo: np.ndarray, hi: np.ndarray, pack) -> tuple[np.ndarray, np.ndarray]:
    """Pairs whose segment bounding box (``lo``/``hi`` of shape (3, n)) meets the obstacle's."""
    if pack.grid is not None:
        return pack.grid.segment_pairs(lo, hi, lambda rows: _segment_pairs_all(lo[:, rows], hi[:, rows], pack))
    return _segment_pairs_all(lo, hi, pack)


def _segment_pairs_all(lo: np.ndarray, hi: np.ndarray, pack) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_segment_pairs` by the all-pairs ``(M, n)`` mask."""
    m = np.empty((pack.n, lo.shape[1]), bool)
    tmp = np.empty_like(m)
    np.less_equal(lo[0], pack.hi[0], out=m)
    m &= np.greater_equal(hi[0], pack.lo[0], out=tmp)
    m &= np.less_equal(lo[2], pack.hi[2], out=tmp)
    m &= np.greater_equal(hi[2], pack.lo[2], out=tmp)
    m &= np.less_equal(lo[1], pack.hi[1], out=tmp)
    m &= np.greater_equal(hi[1], pack.lo[1], out=tmp)
    return _mask_pairs(m)


def _box_local_xz(x: np.ndarray, z: np.ndarray, P: _Boxes, k: np.ndarray):
    """World ``(x, z)`` of pair i in box k[i]'s frame (inverse yaw rotation)."""
    dx = x - P.cx[k]
    dz = z - P.cz[k]
    c, s = P.cos[k], P.sin[k]
    return c * dx - s * dz, s * dx + c * dz


def _box_top_pairs(x: np.ndarray, z: np.ndarray, P: _Boxes, k: np.ndarray) -> np.ndarray:
    """Top height of box k[i] over point i, ``-inf`` where the top does not cover it."""
    lx, lz = _box_local_xz(x, z, P, k)
    cover = (np.abs(lx) <= P.hx[k]) & (np.abs(lz) <= P.hz[k])
    return np.where(cover, P.top[k], -np.inf)


def _sphere_top_pairs(x: np.ndarray, z: np.ndarray, S: _Spheres, k: np.ndarray) -> np.ndarray:
    """Upper-cap height of sphere k[i] over point i, ``-inf`` outside its disc."""
    dx = x - S.cx[k]
    dz = z - S.cz[k]
    rest = S.r2[k] - dx * dx - dz * dz
    top = S.cy[k] + np.sqrt(np.maximum(rest, 0.0))
    top[rest < 0.0] = -np.inf
    return top


def _slab_hits(a: np.ndarray, b: np.ndarray, P: _Boxes, k: np.ndarray) -> np.ndarray:
    """Segment a[i]->b[i] (shape (3, n) columns) against closed box k[i]: slab test."""
    lax, laz = _box_local_xz(a[0], a[2], P, k)
    lbx, lbz = _box_local_xz(b[0], b[2], P, k)
    cy = P.cy[k]
    axes = ((lax, lbx, P.hx[k]), (a[1] - cy, b[1] - cy, P.hy[k]), (laz, lbz, P.hz[k]))
    enter = np.zeros(len(k))
    leave = np.ones(len(k))
    for la, lb, h in axes:
        inv = 1.0 / (lb - la)
        t1 = (-h - la) * inv
        t2 = (h - la) * inv
        lo = np.fmin(t1, t2)
        hi = np.fmax(t1, t2)
        # No motion along this axis (or too little to divide by): the segment
        # is inside the slab for all t, or for none.
        par = np.isinf(inv)
        if par.any():
            inside = np.abs(la[par]) <= h[par]
            lo[par] = np.where(inside, -np.inf, np.inf)
            hi[par] = np.where(inside, np.inf, -np.inf)
        np.maximum(enter, lo, out=enter)
        np.minimum(leave, hi, out=leave)
    return enter <= leave


def _sphere_segment_hits(a: np.ndarray, b: np.ndarray, S: _Spheres, k: np.ndarray) -> np.ndarray:
    """Segment a[i]->b[i] (shape (3, n) columns) against closed sphere k[i]."""
    ax, ay, az = a[0] - S.cx[k], a[1] - S.cy[k], a[2] - S.cz[k]  # a relative to the centre
    dx, dy, dz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    dd = dx * dx + dy * dy + dz * dz
    t = -(ax * dx + ay * dy + az * dz) / np.where(dd > 0.0, dd, 1.0)
    clamp(t, 0.0, 1.0, out=t)
    ox, oy, oz = ax + t * dx, ay + t * dy, az + t * dz
    return ox * ox + oy * oy + oz * oz <= S.r2[k]


# ---------------------------------------------------------------------------
# the collection
# ---------------------------------------------------------------------------


class Obstacles:
    """An immutable set of obstacle records and their packs.

    ``records`` is a structured array of :data:`OBSTACLE_DTYPE` (already
    validated); the ids of the obstacles are its row indices. Adding one makes
    a new set (:meth:`added`), so a copy of a ground never shares a pack that
    later changes.
    """

    __slots__ = ("records", "walk_boxes", "wall_boxes", "walk_spheres", "wall_spheres")

    def __init__(self, records: np.ndarray | None = None) -> None:
        obs = np.zeros(0, OBSTACLE_DTYPE) if records is None else records
        obs.flags.writeable = False
        self.records = obs
        ids = np.arange(len(obs))
        box = obs["kind"] == "box"
        unt = obs["untraversable"]
        self.walk_boxes = _Boxes(obs[box & ~unt], ids[box & ~unt])
        self.wall_boxes = _Boxes(obs[box & unt], ids[box & unt])
        self.walk_spheres = _Spheres(obs[~box & ~unt], ids[~box & ~unt])
        self.wall_spheres = _Spheres(obs[~box & unt], ids[~box & unt])

    def added(self, record: tuple) -> "Obstacles":
        """This set plus one record ``(kind, center, size, yaw_deg, radius, untraversable)``; its id is ``len(records)``."""
        return Obstacles(np.concatenate([self.records, np.array([record], dtype=OBSTACLE_DTYPE)]))

    def packs(self) -> tuple[_Boxes, _Boxes, _Spheres, _Spheres]:
        """The walkable boxes, wall boxes, walkable spheres and wall spheres."""
        return self.walk_boxes, self.wall_boxes, self.walk_spheres, self.wall_spheres

    def any_walkable(self) -> bool:
        return bool(self.walk_boxes.n or self.walk_spheres.n)

    def any_walls(self) -> bool:
        return bool(self.wall_boxes.n or self.wall_spheres.n)

    def walkable_tops(self, x: np.ndarray, z: np.ndarray, ceiling: np.ndarray | None, want_index: bool
                      ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Highest walkable obstacle surface over each ``(x, z)`` (flat ``(n,)`` arrays).

        Only surfaces at or below ``ceiling`` count when it is given. Returns
        ``(top, kind, index)``: ``top`` is ``-inf`` where nothing covers the
        point; ``kind`` is 0 none / 1 box / 2 sphere and ``index`` the
        position in that kind's walkable pack (both ``None`` unless
        ``want_index``).
        """
        n = x.shape[0]
        best = np.full(n, -np.inf)
        kind = np.zeros(n, np.int8) if want_index else None
        index = np.zeros(n, np.intp) if want_index else None
        for pack, code, tops_of in ((self.walk_boxes, 1, _box_top_pairs), (self.walk_spheres, 2, _sphere_top_pairs)):
            if not pack.n:
                continue
            for s in _chunks(n, pack.n):
                k, q = _footprint_pairs(x[s], z[s], pack)
                if k.size == 0:
                    continue
                q += s.start
                top = tops_of(x[q], z[q], pack, k)
                if ceiling is not None:
                    top[top > ceiling[q]] = -np.inf
                if not want_index:
                    np.maximum.at(best, q, top)
                    continue
                local = np.full(s.stop - s.start, -np.inf)
                np.maximum.at(local, q - s.start, top)
                chunk_best = best[s]
                better = local > chunk_best
                if not better.any():
                    continue
                win = better[q - s.start] & (top == local[q - s.start])
                index[q[win]] = k[win]  # ties: any of the equal tops
                kind[s][better] = code
                chunk_best[better] = local[better]
        return best, kind, index

    def top_normals(self, normal: np.ndarray, use: np.ndarray, kind: np.ndarray, index: np.ndarray,
                    x: np.ndarray, y: np.ndarray, z: np.ndarray) -> None:
        """Write into ``normal`` ``(n, 3)``, where ``use``, the normal of the walkable top found by
        :meth:`walkable_tops` (``kind``, ``index``) at ``(x, y, z)``: +Y on a box top, radial on a sphere cap."""
        normal[use & (kind == 1)] = _UP
        sph = np.flatnonzero(use & (kind == 2))
        if sph.size:
            S = self.walk_spheres
            k = index[sph]
            normal[sph, 0] = (x[sph] - S.cx[k]) / S.r[k]
            normal[sph, 1] = (y[sph] - S.cy[k]) / S.r[k]
            normal[sph, 2] = (z[sph] - S.cz[k]) / S.r[k]

    def meeting(self, xa: np.ndarray, xb: np.ndarray, za: np.ndarray, zb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(walkable_top, wall)`` ``(n,)`` of the plan-view rectangles ``[xa, xb] x [za, zb]`` (flat ``(n,)``).

        ``walkable_top``: the highest top of the walkable obstacles whose
        plan-view bounding box meets the rectangle (``-inf`` where none does);
        ``wall``: whether any untraversable obstacle's box meets it.
        """
        top = np.full(xa.shape, -np.inf)
        wall = np.zeros(xa.shape, bool)
        for pack, walkable in ((self.walk_boxes, True), (self.walk_spheres, True),
                               (self.wall_boxes, False), (self.wall_spheres, False)):
            if not pack.n:
                continue
            for sl in _chunks(xa.shape[0], pack.n):
                m = (xa[sl] <= pack.hi[0]) & (xb[sl] >= pack.lo[0]) & (za[sl] <= pack.hi[2]) & (zb[sl] >= pack.lo[2])
                if walkable:
                    tops = np.where(m, pack.hi[1], -np.inf).max(axis=0)
                    np.maximum(top[sl], tops, out=top[sl])
                else:
                    wall[sl] |= m.any(axis=0)
        return top, wall

    def blocked(self, ca: np.ndarray, cb: np.ndarray) -> np.ndarray:
        """Whether each segment ``ca[:, i] -> cb[:, i]`` (``(3, n)`` columns) touches an untraversable obstacle."""
        n = ca.shape[1]
        out = np.zeros(n, bool)
        lo = np.minimum(ca, cb)
        hi = np.maximum(ca, cb)
        # Extreme coordinates may overflow to inf/NaN inside the kernels; such
        # pairs compare False (not blocked) instead of warning every tick.
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for pack, hits_of in ((self.wall_boxes, _slab_hits), (self.wall_spheres, _sphere_segment_hits)):
                if not pack.n:
                    continue
                for s in _chunks(n, pack.n):
                    k, q = _segment_pairs(lo[:, s], hi[:, s], pack)
                    if k.size == 0:
                        continue
                    q += s.start
                    hits = hits_of(ca[:, q], cb[:, q], pack, k)
                    out[q[hits]] = True
        return out
