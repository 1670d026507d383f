"""Ground for the walkers: a bilinear heightfield plus box and sphere obstacles.

Conventions follow the rest of the package: right-handed, +Y up, metres. The
ground is a heightfield ``y = h(x, z)`` sampled on a regular grid:
``heights[i, j]`` is the height at ``x = origin[0] + j * cell_size``,
``z = origin[1] + i * cell_size``. Between samples the surface is the bilinear
interpolant of the four surrounding samples, so planes are reproduced exactly.

Obstacles sit on top of the heightfield:

* oriented boxes (rotated about +Y by ``yaw_deg``; as everywhere in the
  package a yaw ``θ`` turns body +Z towards +X, so the box's local +Z axis
  points along ``(sin θ, 0, cos θ)``),
* spheres.

Each obstacle is either *walkable* (rocks, platforms: its top face or upper
cap is ground a foot can stand on) or *untraversable* (walls, trees: not
ground, and segments through it are blocked).

Every query is vectorised. ``x`` and ``z`` broadcast against each other;
points and segment end points are ``(..., 3)`` arrays with any batch shape.
Obstacle parameters live in packed numpy arrays that are rebuilt on every
``add_*`` call. A query against obstacles is one broadcast over
``(obstacles, points)`` pairs (in chunks of about ``PAIR_CHUNK`` pairs): a
cheap world bounding-box mask selects candidate pairs and the exact test runs
only on those, so cost grows with the number of nearby obstacles rather than
with all of them.

Edge behaviour: outside the heightfield's footprint ``height_at`` clamps the
query to the nearest edge point (the border heights extend as a plateau), so
it is never NaN for finite input. ``ground_at`` and ``raycast_down`` report
no hit there: beyond the edge there is no ground.

NaN coordinates are not rejected (that would cost a scan per tick): they give
NaN heights and ``False`` for every boolean query.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.obstacle_grid import GRID_MIN_OBSTACLES, ObstacleGrid
from ecs_loco.core.vec import clamp

if jit.AVAILABLE:
    from ecs_loco.core.jit import terrain as _compiled

__all__ = [
    "Terrain",
    "OBSTACLE_DTYPE",
    "SURFACE_TOLERANCE",
    "DEFAULT_CELLS_PER_SIDE",
    "MAX_DEFAULT_CELLS_PER_SIDE",
    "MAX_CELLS_PER_SIDE",
    "HILLS_SAMPLES_PER_WAVELENGTH",
    "HILLS_COMPONENTS",
    "PAIR_CHUNK",
]

#: A walkable obstacle top still counts for ``raycast_down`` when the ray starts
#: up to this far (metres) below it, so a foot resting exactly on a box top
#: (give or take rounding) finds that box rather than the ground under it.
SURFACE_TOLERANCE = 1e-6

#: Default grid resolution of ``flat`` and ``slope``: ``size / 256`` per cell.
#: (Both surfaces are planes, which bilinear interpolation reproduces exactly,
#: so resolution only matters for whoever renders ``heights``.)
DEFAULT_CELLS_PER_SIDE = 256

#: ``hills`` uses ``min(size / 256, wavelength / HILLS_SAMPLES_PER_WAVELENGTH)``
#: by default, but never more than this many cells per side.
MAX_DEFAULT_CELLS_PER_SIDE = 1024

#: Hard limit for any generated square grid (an explicit ``cell_size`` that
#: would need more cells per side raises ``ValueError``).
MAX_CELLS_PER_SIDE = 4096

#: Default sampling density of ``hills``: cells per (nominal) wavelength.
HILLS_SAMPLES_PER_WAVELENGTH = 8

#: Number of random plane waves summed by ``hills``.
HILLS_COMPONENTS = 8

#: Queries against obstacles work on ``(points, obstacles)`` pair blocks of
#: about this many pairs at a time.
PAIR_CHUNK = 1 << 17

#: Record layout of :attr:`Terrain.obstacles`. ``size`` holds full extents (for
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


# ---------------------------------------------------------------------------
# argument checking (all failures are ValueError naming argument and value)
# ---------------------------------------------------------------------------


def _real(name: str, value: Any) -> float:
    """``value`` as a finite float, or ValueError naming ``name``."""
    ok = False
    if not isinstance(value, (bool, np.bool_)):
        if isinstance(value, numbers.Real):
            ok = True
        elif isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
            ok = True
    if ok:
        out = float(value)
        if math.isfinite(out):
            return out
    raise ValueError(f"{name} must be a finite number, got {value!r}")


def _positive(name: str, value: Any) -> float:
    try:
        out = _real(name, value)
    except ValueError:
        out = None
    if out is None or not out > 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return out


def _nonnegative(name: str, value: Any) -> float:
    try:
        out = _real(name, value)
    except ValueError:
        out = None
    if out is None or not out >= 0.0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return out


def _flag(name: str, value: Any) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name} must be a bool, got {value!r}")


def _finite_vector(name: str, value: Any, n: int, positive: bool = False) -> np.ndarray:
    what = f"{n} finite numbers" + (" > 0" if positive else "")
    try:
        if isinstance(value, (str, bytes)):
            raise TypeError
        arr = np.asarray(value)
        if arr.dtype.kind not in "iuf":
            raise TypeError
        arr = arr.astype(np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, got {value!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or (positive and not np.all(arr > 0.0)):
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return arr


def _heights_array(heights: Any) -> np.ndarray:
    try:
        if isinstance(heights, (str, bytes)):
            raise TypeError
        arr = np.asarray(heights)
        if arr.dtype.kind not in "iuf":
            raise TypeError
    except (TypeError, ValueError):
        raise ValueError(f"heights must be a 2-D array of finite numbers, got {heights!r}") from None
    if arr.ndim != 2:
        raise ValueError(f"heights must be 2-D, got an array of shape {arr.shape}")
    if arr.size == 0:
        raise ValueError(f"heights must not be empty, got shape {arr.shape}")
    if arr.shape[0] < 2 or arr.shape[1] < 2:
        raise ValueError(f"heights needs at least 2x2 samples, got shape {arr.shape}")
    arr = np.array(arr, dtype=np.float64, order="C")  # private copy
    bad = ~np.isfinite(arr)
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        raise ValueError(f"heights must be finite, got {arr[i, j]!r} at heights[{i}, {j}]")
    arr.flags.writeable = False
    return arr


def _cells_per_side(size: float, cell_size: float) -> int:
    """Cells needed so that each is at most ``cell_size`` (tolerating rounding)."""
    ratio = size / cell_size
    nearest = round(ratio)
    n = nearest if abs(ratio - nearest) <= 1e-9 * max(1.0, ratio) else math.ceil(ratio)
    return max(1, int(n))


def _square_cells(size: float, cell_size: Any) -> int:
    if cell_size is None:
        return DEFAULT_CELLS_PER_SIDE
    cell = _positive("cell_size", cell_size)
    n = _cells_per_side(size, cell)
    if n > MAX_CELLS_PER_SIDE:
        raise ValueError(
            f"cell_size {cell_size!r} needs {n} cells per side for size {size!r}; "
            f"the limit is {MAX_CELLS_PER_SIDE}"
        )
    return n


def _as_float(name: str, value: Any) -> np.ndarray:
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numeric, got {value!r}") from None


def _as_points(name: str, value: Any) -> np.ndarray:
    arr = _as_float(name, value)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got shape {arr.shape}")
    return arr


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
# Terrain
# ---------------------------------------------------------------------------


#: Smallest side (m) of the tiles of the coarse min/max grid behind :meth:`Terrain.ground_range_bound`
#: (a whole number of cells): rectangles up to this wide get a finite bound.
RANGE_TILE_M = 4.0

class Terrain:
    """A bilinear heightfield with optional box and sphere obstacles.

    Build one with :meth:`flat`, :meth:`hills`, :meth:`slope` or
    :meth:`from_heights` (``Terrain(heights, cell_size, origin)`` is the same
    as ``from_heights``). See the module docstring for conventions.
    """

    # ------------------------------------------------------------------ build

    def __init__(self, heights: Any, cell_size: Any, origin: Any = (0.0, 0.0)) -> None:
        h = _heights_array(heights)
        cell = _positive("cell_size", cell_size)
        ox, oz = (float(v) for v in _finite_vector("origin", origin, 2))
        self._h = h
        self._hflat = h.reshape(-1)
        self._nz, self._nx = h.shape
        self._cell = cell
        self._x0, self._z0 = ox, oz
        # Grid extent (where the samples are) and reported bounds; the centred
        # constructors set the bounds to exactly +-size/2.
        self._gx1 = ox + (self._nx - 1) * cell
        self._gz1 = oz + (self._nz - 1) * cell
        self._bounds = (ox, self._gx1, oz, self._gz1)
        self._vertex_gradient: tuple[np.ndarray, np.ndarray] | None = None
        self._tile_range: tuple[np.ndarray, np.ndarray] | None = None
        obs = np.zeros(0, OBSTACLE_DTYPE)
        obs.flags.writeable = False
        self._obs = obs
        self._rebuild()

    @classmethod
    def from_heights(cls, heights: Any, cell_size: Any, origin: Any = (0.0, 0.0)) -> "Terrain":
        """Terrain from a sampled grid: ``heights[i, j]`` is the height at
        ``x = origin[0] + j * cell_size``, ``z = origin[1] + i * cell_size``.

        ``heights`` must be a finite 2-D array of at least 2x2 samples; it is
        copied. ``cell_size`` must be finite and > 0; ``origin`` two finite
        numbers. Anything else raises ``ValueError``.
        """
        return cls(heights, cell_size, origin)

    @classmethod
    def _centred(cls, heights: np.ndarray, size: float) -> "Terrain":
        n = heights.shape[0] - 1
        half = 0.5 * size
        t = cls(heights, size / n, (-half, -half))
        t._bounds = (-half, half, -half, half)
        return t

    @staticmethod
    def _axis(size: float, n: int) -> np.ndarray:
        return np.linspace(-0.5 * size, 0.5 * size, n + 1)

    @classmethod
    def flat(cls, size: Any, height: Any = 0.0, cell_size: Any = None) -> "Terrain":
        """A level square of side ``size`` centred on the origin at ``height``.

        Default ``cell_size`` is ``size / 256`` (a 257 x 257 grid). An explicit
        ``cell_size`` is rounded down so a whole number of cells spans ``size``.
        """
        size_f = _positive("size", size)
        y = _real("height", height)
        n = _square_cells(size_f, cell_size)
        return cls._centred(np.full((n + 1, n + 1), y), size_f)

    @classmethod
    def slope(cls, size: Any, angle_deg: Any, axis: str = "z", cell_size: Any = None) -> "Terrain":
        """A plane through the origin inclined by ``angle_deg`` rising along ``+axis``.

        ``axis`` is ``"x"`` or ``"z"``; ``angle_deg`` lies strictly between -90
        and 90 (negative descends along ``+axis``). Square of side ``size``
        centred on the origin; default ``cell_size`` is ``size / 256``.
        """
        size_f = _positive("size", size)
        try:
            ang = _real("angle_deg", angle_deg)
        except ValueError:
            ang = None
        if ang is None or not -90.0 < ang < 90.0:
            raise ValueError(f"angle_deg must be a finite number in (-90, 90), got {angle_deg!r}")
        if not isinstance(axis, str) or axis not in ("x", "z"):
            raise ValueError(f"axis must be 'x' or 'z', got {axis!r}")
        n = _square_cells(size_f, cell_size)
        coord = cls._axis(size_f, n) * math.tan(math.radians(ang))
        heights = np.broadcast_to(coord[None, :] if axis == "x" else coord[:, None], (n + 1, n + 1))
        return cls._centred(np.array(heights), size_f)

    @classmethod
    def hills(
        cls,
        size: Any,
        amplitude: Any,
        wavelength: Any,
        seed: Any = 0,
        cell_size: Any = None,
    ) -> "Terrain":
        """Smooth rolling hills on a square of side ``size`` centred on the origin.

        The surface is a sum of ``HILLS_COMPONENTS`` plane waves with random
        directions, phases and weights, and wavelengths drawn from
        ``[0.6, 1.6] * wavelength`` (``numpy.random.default_rng(seed)``, so a
        seed always gives the same terrain). The sampled grid is then scaled so
        that its largest ``|height|`` is exactly ``amplitude``; bilinear
        interpolation never exceeds the samples, so ``|height_at| <= amplitude``
        everywhere.

        Default ``cell_size``: ``min(size / 256, wavelength / 8)``, but no finer
        than ``size / 1024`` (at most a 1025 x 1025 grid).
        """
        size_f = _positive("size", size)
        amp = _nonnegative("amplitude", amplitude)
        lam = _positive("wavelength", wavelength)
        if (
            isinstance(seed, (bool, np.bool_))
            or not isinstance(seed, (numbers.Integral, np.integer))
            or int(seed) < 0
        ):
            raise ValueError(f"seed must be an int >= 0, got {seed!r}")
        if cell_size is None:
            cell = min(size_f / DEFAULT_CELLS_PER_SIDE, lam / HILLS_SAMPLES_PER_WAVELENGTH)
            n = min(_cells_per_side(size_f, cell), MAX_DEFAULT_CELLS_PER_SIDE)
        else:
            n = _square_cells(size_f, cell_size)

        rng = np.random.default_rng(int(seed))
        k = HILLS_COMPONENTS
        direction = rng.uniform(0.0, 2.0 * np.pi, k)
        wave = lam * rng.uniform(0.6, 1.6, k)
        phase = rng.uniform(0.0, 2.0 * np.pi, k)
        weight = rng.uniform(0.5, 1.0, k) * (wave / lam)  # longer waves a little taller
        kx = 2.0 * np.pi / wave * np.sin(direction)
        kz = 2.0 * np.pi / wave * np.cos(direction)

        axis = cls._axis(size_f, n)
        heights = np.zeros((n + 1, n + 1))
        for m in range(k):  # a handful of grid-wide passes, not a per-point loop
            heights += weight[m] * np.sin((kx[m] * axis)[None, :] + (kz[m] * axis + phase[m])[:, None])
        peak = float(np.max(np.abs(heights)))
        heights *= (amp / peak) if peak > 0.0 else 0.0
        return cls._centred(heights, size_f)

    # ------------------------------------------------------------- attributes

    @property
    def heights(self) -> np.ndarray:
        """Read-only ``(nz, nx)`` view of the height samples (row ``i`` is ``z``)."""
        return self._h.view()

    @property
    def cell_size(self) -> float:
        return self._cell

    @property
    def origin(self) -> tuple[float, float]:
        """``(x, z)`` of ``heights[0, 0]``."""
        return (self._x0, self._z0)

    @property
    def size_x(self) -> float:
        return self._bounds[1] - self._bounds[0]

    @property
    def size_z(self) -> float:
        return self._bounds[3] - self._bounds[2]

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, zmin, zmax)`` of the footprint."""
        return self._bounds

    @property
    def has_walls(self) -> bool:
        """Whether any obstacle is untraversable (else :meth:`segment_blocked` is all False)."""
        return bool(self._wall_boxes.n or self._wall_spheres.n)

    @property
    def obstacles(self) -> np.ndarray:
        """Read-only structured array (``OBSTACLE_DTYPE``), one record per obstacle,
        indexed by the ids that ``add_box`` / ``add_sphere`` return. Fields:
        ``kind`` ("box"/"sphere"), ``center`` (3,), ``size`` (3,) full extents,
        ``yaw_deg``, ``radius``, ``untraversable``."""
        return self._obs.view()

    def __repr__(self) -> str:
        xmin, xmax, zmin, zmax = self._bounds
        nb = int(np.count_nonzero(self._obs["kind"] == "box"))
        ns = len(self._obs) - nb
        return (
            f"Terrain({self._nx}x{self._nz} samples, cell_size={self._cell:.6g}, "
            f"x=[{xmin:.6g}, {xmax:.6g}], z=[{zmin:.6g}, {zmax:.6g}], "
            f"y=[{float(self._h.min()):.6g}, {float(self._h.max()):.6g}], boxes={nb}, spheres={ns})"
        )

    # -------------------------------------------------------------- obstacles

    def add_box(self, center: Any, size: Any, yaw_deg: Any = 0.0, untraversable: Any = True) -> int:
        """Add an oriented box and return its obstacle id.

        ``center`` is the box centre (3,), ``size`` its full extents (3,) > 0 in
        its own frame, rotated about +Y by ``yaw_deg`` (local +Z ends up along
        ``(sin yaw, 0, cos yaw)``). Untraversable boxes block segments and are
        not ground; walkable ones (``untraversable=False``) offer their top face
        as ground.
        """
        c = _finite_vector("center", center, 3)
        s = _finite_vector("size", size, 3, positive=True)
        yaw = _real("yaw_deg", yaw_deg)
        flag = _flag("untraversable", untraversable)
        return self._append(("box", c, s, yaw, 0.0, flag))

    def add_sphere(self, center: Any, radius: Any, untraversable: Any = False) -> int:
        """Add a sphere and return its obstacle id.

        Walkable spheres (the default: a field of boulders) offer their upper
        cap as ground; untraversable ones block segments and are not ground.
        """
        c = _finite_vector("center", center, 3)
        r = _positive("radius", radius)
        flag = _flag("untraversable", untraversable)
        return self._append(("sphere", c, np.full(3, 2.0 * r), 0.0, r, flag))

    def _append(self, record: tuple) -> int:
        new = np.array([record], dtype=OBSTACLE_DTYPE)
        obs = np.concatenate([self._obs, new])
        obs.flags.writeable = False
        self._obs = obs
        self._rebuild()
        return len(obs) - 1

    def _rebuild(self) -> None:
        obs = self._obs
        ids = np.arange(len(obs))
        box = obs["kind"] == "box"
        unt = obs["untraversable"]
        self._walk_boxes = _Boxes(obs[box & ~unt], ids[box & ~unt])
        self._wall_boxes = _Boxes(obs[box & unt], ids[box & unt])
        self._walk_spheres = _Spheres(obs[~box & ~unt], ids[~box & ~unt])
        self._wall_spheres = _Spheres(obs[~box & unt], ids[~box & unt])

    # ------------------------------------------------------------ heightfield

    def _xz(self, x: Any, z: Any) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
        xa = _as_float("x", x)
        za = _as_float("z", z)
        if xa.shape != za.shape:
            try:
                xa, za = np.broadcast_arrays(xa, za)
            except ValueError:
                raise ValueError(
                    f"x and z must broadcast together, got shapes {xa.shape} and {za.shape}"
                ) from None
        return xa.reshape(-1), za.reshape(-1), xa.shape

    def _cells(self, x: np.ndarray, z: np.ndarray):
        """Flat sample index of each query's cell corner (i, j) and the
        in-cell fractions ``(k, tx, tz)``, for 1-D coordinate arrays.

        Coordinates are clamped to the grid first, so anything outside reads
        the border cells with a fraction of 0 or 1.
        """
        u = clamp(x, self._x0, self._gx1)
        u -= self._x0
        u /= self._cell
        v = clamp(z, self._z0, self._gz1)
        v -= self._z0
        v /= self._cell
        with np.errstate(invalid="ignore"):  # NaN -> arbitrary int, clamped below; results stay NaN
            j = u.astype(np.intp)
            k = v.astype(np.intp)
        clamp(j, 0, self._nx - 2, out=j)
        clamp(k, 0, self._nz - 2, out=k)
        u -= j
        v -= k
        k *= self._nx
        k += j
        return k, u, v

    def _gather(self, table: np.ndarray, k: np.ndarray):
        """The four corner values (i,j), (i,j+1), (i+1,j), (i+1,j+1) of cells ``k``."""
        nx = self._nx
        return (
            np.take(table, k),
            np.take(table[1:], k),
            np.take(table[nx:], k),
            np.take(table[nx + 1 :], k),
        )

    def _height_flat(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        if jit.ENABLED:
            out = np.empty(x.shape)
            _compiled.height_into(self._hflat, self._nx, self._nz, self._x0, self._z0, self._gx1, self._gz1,
                                  self._cell, x, z, out)
            return out
        k, tx, tz = self._cells(x, z)
        h00, h01, h10, h11 = self._gather(self._hflat, k)
        h01 -= h00
        h01 *= tx
        h01 += h00  # height along the cell's low-z edge
        h11 -= h10
        h11 *= tx
        h11 += h10  # and along its high-z edge
        h11 -= h01
        h11 *= tz
        h11 += h01
        return h11

    def _height_normal_flat(self, x: np.ndarray, z: np.ndarray, smooth: bool):
        if jit.ENABLED and not smooth:
            h = np.empty(x.shape)
            n = np.empty(x.shape + (3,))
            _compiled.height_normal_into(self._hflat, self._nx, self._nz, self._x0, self._z0, self._gx1, self._gz1,
                                         self._cell, x, z, h, n)
            return h, n
        k, tx, tz = self._cells(x, z)
        h00, h01, h10, h11 = self._gather(self._hflat, k)
        d0 = h01 - h00  # x differences along both z edges
        d1 = h11 - h10
        lo = d0 * tx
        lo += h00
        hi = d1 * tx
        hi += h10
        hi -= lo  # z difference at this x
        h = hi * tz
        h += lo
        if smooth:
            gx_table, gz_table = self._vertex_gradients()
            gx = self._blend(gx_table, k, tx, tz)
            gz = self._blend(gz_table, k, tx, tz)
        else:
            # Exact gradient of the bilinear patch. Across a clamped edge
            # height_at is constant, so that component is zero there.
            d1 -= d0
            d1 *= tz
            d1 += d0
            gx = d1
            gx /= self._cell
            gz = hi
            gz /= self._cell
            np.copyto(gx, 0.0, where=(x < self._x0) | (x > self._gx1))
            np.copyto(gz, 0.0, where=(z < self._z0) | (z > self._gz1))
        return h, _normal_from_gradient(gx, gz)

    def _blend(self, table: np.ndarray, k: np.ndarray, tx: np.ndarray, tz: np.ndarray) -> np.ndarray:
        v00, v01, v10, v11 = self._gather(table, k)
        v01 -= v00
        v01 *= tx
        v01 += v00
        v11 -= v10
        v11 *= tx
        v11 += v10
        v11 -= v01
        v11 *= tz
        v11 += v01
        return v11

    def _vertex_gradients(self) -> tuple[np.ndarray, np.ndarray]:
        if self._vertex_gradient is None:
            gz, gx = np.gradient(self._h, self._cell)
            self._vertex_gradient = (gx.reshape(-1), gz.reshape(-1))
        return self._vertex_gradient

    def _inside_flat(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        xmin, xmax, zmin, zmax = self._bounds
        out = x >= xmin
        out &= x <= xmax
        out &= z >= zmin
        out &= z <= zmax
        return out

    def contains(self, x: Any, z: Any) -> np.ndarray:
        """Whether ``(x, z)`` lies in the heightfield's closed footprint (bool array)."""
        xf, zf, shape = self._xz(x, z)
        return self._inside_flat(xf, zf).reshape(shape)

    def height_at(self, x: Any, z: Any) -> np.ndarray:
        """Bilinear heightfield height at ``(x, z)`` (broadcast shape).

        Outside the footprint the query is clamped to the nearest edge point,
        so the border heights continue as a plateau; the result is finite for
        every finite input. Obstacles are ignored (see :meth:`ground_at`).
        """
        xf, zf, shape = self._xz(x, z)
        return self._height_flat(xf, zf).reshape(shape)

    def normal_at(self, x: Any, z: Any, smooth: bool = False) -> np.ndarray:
        """Unit upward normal of the heightfield, shape ``broadcast + (3,)``.

        By default it is the exact normal of the bilinear surface that
        :meth:`height_at` describes: exact on planes, continuous inside a cell
        but not across cell edges, and with the outward slope component zeroed
        across a clamped edge (the plateau is level in that direction).
        ``smooth=True`` blends central-difference vertex normals bilinearly
        instead: continuous everywhere, still exact on planes, and clamped to
        the edge values outside. Obstacles are ignored.
        """
        xf, zf, shape = self._xz(x, z)
        _, n = self._height_normal_flat(xf, zf, bool(smooth))
        return n.reshape(shape + (3,))

    # ----------------------------------------------------------------- ground

    def _walkable_tops(self, x: np.ndarray, z: np.ndarray, ceiling: np.ndarray | None, want_index: bool):
        """Highest walkable obstacle surface over each ``(x, z)``.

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
        for pack, code, tops_of in ((self._walk_boxes, 1, _box_top_pairs), (self._walk_spheres, 2, _sphere_top_pairs)):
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

    def ground_at(self, x: Any, z: Any) -> tuple[np.ndarray, np.ndarray]:
        """Walkable ground under ``(x, z)``: ``(height, hit)``.

        ``height`` is the highest of the heightfield and every walkable box top
        or sphere cap covering ``(x, z)``. ``hit`` is ``False`` outside the
        footprint (there is no ground beyond the edge); ``height`` is still a
        finite value there (the clamped surface) but means nothing.
        """
        xf, zf, shape = self._xz(x, z)
        h = self._height_flat(xf, zf)
        if self._walk_boxes.n or self._walk_spheres.n:
            top, _, _ = self._walkable_tops(xf, zf, None, False)
            np.maximum(h, top, out=h)
        return h.reshape(shape), self._inside_flat(xf, zf).reshape(shape)

    def ground_and_field(self, x: Any, z: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(ground, hit, field_height, field_normal)`` at ``(x, z)`` from one cell lookup.

        The same values as :meth:`ground_at`, :meth:`height_at` and
        :meth:`normal_at` (not smooth) of the same points, which a foothold
        test needs together; the bilinear cell and its corners are found once
        instead of three times. ``field_normal`` has shape ``broadcast + (3,)``.
        """
        xf, zf, shape = self._xz(x, z)
        h, n = self._height_normal_flat(xf, zf, False)
        ground = h
        if self._walk_boxes.n or self._walk_spheres.n:
            top, _, _ = self._walkable_tops(xf, zf, None, False)
            ground = np.maximum(h, top)
        return (
            ground.reshape(shape),
            self._inside_flat(xf, zf).reshape(shape),
            h.reshape(shape),
            n.reshape(shape + (3,)),
        )

    def ground_range_bound(self, xmin: Any, xmax: Any, zmin: Any, zmax: Any) -> np.ndarray:
        """An upper bound on (highest − lowest) ground inside each rectangle, or ``inf``.

        Finite only where the rectangle lies inside the footprint and spans at
        most two tiles (:data:`RANGE_TILE_M` or a little more) along each axis; there every
        :meth:`ground_at` of a point in the rectangle differs from any other
        by at most the bound (a bilinear patch stays within its corners'
        heights, and a walkable obstacle's surface lies below its top). Lets a
        caller skip sampling where nothing can be steep enough to matter. Arguments broadcast; the result has their shape.
        """
        xa, xb, za, zb = np.broadcast_arrays(*(_as_float(n, v) for n, v in
                                               (("xmin", xmin), ("xmax", xmax), ("zmin", zmin), ("zmax", zmax))))
        lo, hi = self._tiles()
        T = self._tile_cells()
        bx0, bx1, bz0, bz1 = self._bounds
        inside = (xa >= max(bx0, self._x0)) & (xb <= min(bx1, self._gx1)) & (za >= max(bz0, self._z0)) & (zb <= min(bz1, self._gz1))
        with np.errstate(invalid="ignore"):
            # Cells as _cells finds them (same monotone arithmetic), then their tiles.
            tj0, tj1 = (clamp(((clamp(v, self._x0, self._gx1) - self._x0) / self._cell).astype(np.intp), 0, self._nx - 2) // T
                        for v in (xa, xb))
            tk0, tk1 = (clamp(((clamp(v, self._z0, self._gz1) - self._z0) / self._cell).astype(np.intp), 0, self._nz - 2) // T
                        for v in (za, zb))
        ok = inside & (tj1 - tj0 <= 1) & (tk1 - tk0 <= 1)
        nt_z, nt_x = hi.shape
        tj1 = np.minimum(tj0 + 1, nt_x - 1)  # two tiles each way (one more only widens the bound)
        tk1 = np.minimum(tk0 + 1, nt_z - 1)
        top = np.maximum(np.maximum(hi[tk0, tj0], hi[tk0, tj1]), np.maximum(hi[tk1, tj0], hi[tk1, tj1]))
        # A walkable obstacle only raises the ground, and never above its own top.
        top = np.maximum(top, self.obstacles_meeting(xa, xb, za, zb)[0])
        bottom = np.minimum(np.minimum(lo[tk0, tj0], lo[tk0, tj1]), np.minimum(lo[tk1, tj0], lo[tk1, tj1]))
        return np.where(ok, top - bottom, np.inf)

    def obstacles_meeting(self, xmin: Any, xmax: Any, zmin: Any, zmax: Any) -> tuple[np.ndarray, np.ndarray]:
        """For plan-view rectangles: ``(walkable_top, wall)``.

        ``walkable_top``: the highest top of the walkable obstacles whose
        plan-view bounding box meets the rectangle (``-inf`` where none does);
        ``wall``: whether any untraversable obstacle's box meets it (if not, no
        segment inside the rectangle can be blocked). Arguments broadcast.
        """
        xa, xb, za, zb = np.broadcast_arrays(*(_as_float(n, v) for n, v in
                                               (("xmin", xmin), ("xmax", xmax), ("zmin", zmin), ("zmax", zmax))))
        shape = xa.shape
        xa, xb, za, zb = (np.ascontiguousarray(v, np.float64).reshape(-1) for v in (xa, xb, za, zb))
        top = np.full(xa.shape, -np.inf)
        wall = np.zeros(xa.shape, bool)
        for pack, walkable in ((self._walk_boxes, True), (self._walk_spheres, True),
                               (self._wall_boxes, False), (self._wall_spheres, False)):
            if not pack.n:
                continue
            for sl in _chunks(xa.shape[0], pack.n):
                m = (xa[sl] <= pack.hi[0]) & (xb[sl] >= pack.lo[0]) & (za[sl] <= pack.hi[2]) & (zb[sl] >= pack.lo[2])
                if walkable:
                    tops = np.where(m, pack.hi[1], -np.inf).max(axis=0)
                    np.maximum(top[sl], tops, out=top[sl])
                else:
                    wall[sl] |= m.any(axis=0)
        return top.reshape(shape), wall.reshape(shape)

    def _tile_cells(self) -> int:
        return max(1, math.ceil(RANGE_TILE_M / self._cell))

    def _tiles(self) -> tuple[np.ndarray, np.ndarray]:
        """Lowest and highest sample of each tile of T x T cells (``T = _tile_cells()``), ``(tz, tx)``.

        Tile ``t`` along an axis covers samples ``t·T`` to ``t·T + T`` inclusive,
        so a cell ``j`` (samples ``j``, ``j + 1``) lies in tile ``j // T``.
        """
        if self._tile_range is None:
            T = self._tile_cells()

            def reduce(a, axis, fn):
                n = a.shape[axis]
                t = -(-(n - 1) // T)
                widths = [(0, t * T + 1 - n) if ax == axis else (0, 0) for ax in range(2)]
                a = np.pad(a, widths, mode="edge")  # repeating the last sample changes no extreme
                body = np.take(a, np.arange(t * T), axis=axis)
                shape = list(body.shape)
                shape[axis : axis + 1] = [t, T]
                return fn(fn.reduce(body.reshape(shape), axis=axis + 1), np.take(a, np.arange(1, t + 1) * T, axis=axis))

            h = self._h
            self._tile_range = (reduce(reduce(h, 1, np.minimum), 0, np.minimum),
                                reduce(reduce(h, 1, np.maximum), 0, np.maximum))
        return self._tile_range

    def raycast_down(
        self, points: Any, max_distance: Any = np.inf, smooth_normals: bool = False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """First walkable surface straight below each point: ``(hit, position, normal)``.

        ``points`` is ``(..., 3)``; ``hit`` has shape ``(...)``, ``position``
        and ``normal`` ``(..., 3)``. A walkable obstacle top counts only if the
        point is at or above it (within ``SURFACE_TOLERANCE``); otherwise the
        ray carries on to whatever is under it. The heightfield always counts:
        a point below it still hits it at its height (targets may be cast from
        any height). There is no hit outside the footprint, nor when the drop
        ``point.y - surface.y`` exceeds ``max_distance`` (a number >= 0, or an
        array broadcasting with the batch shape). Normals are the heightfield
        normal (``smooth_normals`` as ``smooth`` in :meth:`normal_at`), +Y on
        box tops, radial on sphere caps. Where ``hit`` is ``False``,
        ``position`` is the input point and ``normal`` is ``(0, 1, 0)``.
        """
        p = _as_points("points", points)
        md = _as_float("max_distance", max_distance)
        if np.isnan(md).any() or (md < 0.0).any():
            raise ValueError(f"max_distance must be >= 0 (inf allowed), got {max_distance!r}")
        shape = p.shape[:-1]
        cols = p.reshape(-1, 3).T
        px, py, pz = (np.ascontiguousarray(c) for c in cols)
        y, normal = self._height_normal_flat(px, pz, bool(smooth_normals))
        if self._walk_boxes.n or self._walk_spheres.n:
            top, kind, index = self._walkable_tops(px, pz, py + SURFACE_TOLERANCE, True)
            use = top > y
            if use.any():
                y[use] = top[use]
                normal[use & (kind == 1)] = _UP
                sph = np.flatnonzero(use & (kind == 2))
                if sph.size:
                    S = self._walk_spheres
                    k = index[sph]
                    normal[sph, 0] = (px[sph] - S.cx[k]) / S.r[k]
                    normal[sph, 1] = (y[sph] - S.cy[k]) / S.r[k]
                    normal[sph, 2] = (pz[sph] - S.cz[k]) / S.r[k]
        hit = self._inside_flat(px, pz)
        drop = py - y
        if md.ndim == 0:
            hit &= drop <= md
            position = np.array(p.reshape(-1, 3))
            np.copyto(position[:, 1], y, where=hit)
            normal[~hit] = _UP
            return hit.reshape(shape), position.reshape(p.shape), normal.reshape(p.shape)
        # Per-point reach: broadcast everything to the joint batch shape.
        hit = hit.reshape(shape) & (drop.reshape(shape) <= md)
        p = np.broadcast_to(p, hit.shape + (3,))
        position = np.array(p)
        np.copyto(position[..., 1], np.broadcast_to(y.reshape(shape), hit.shape), where=hit)
        normal = np.where(hit[..., None], normal.reshape(shape + (3,)), _UP)
        return hit, position, normal

    # -------------------------------------------------------------- obstacles

    def segment_blocked(self, a: Any, b: Any) -> np.ndarray:
        """Whether each segment ``a -> b`` touches an untraversable obstacle.

        ``a`` and ``b`` are ``(..., 3)`` and broadcast; the result has the
        broadcast batch shape. Obstacles are closed (grazing a face counts as
        blocked). A zero-length segment is blocked when its point is inside or
        on an obstacle. Walkable obstacles and the heightfield never block.
        """
        pa = _as_points("a", a)
        pb = _as_points("b", b)
        if pa.shape != pb.shape:
            try:
                pa, pb = np.broadcast_arrays(pa, pb)
            except ValueError:
                raise ValueError(
                    f"a and b must broadcast together, got shapes {pa.shape} and {pb.shape}"
                ) from None
        shape = pa.shape[:-1]
        W, S = self._wall_boxes, self._wall_spheres
        out = np.zeros(int(np.prod(shape)), bool)
        if not (W.n or S.n) or out.size == 0:
            return out.reshape(shape)
        ca = np.ascontiguousarray(pa.reshape(-1, 3).T)  # (3, n) columns
        cb = np.ascontiguousarray(pb.reshape(-1, 3).T)
        lo = np.minimum(ca, cb)
        hi = np.maximum(ca, cb)
        n = out.size
        # Extreme coordinates may overflow to inf/NaN inside the kernels; such
        # pairs compare False (not blocked) instead of warning every tick.
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            for pack, hits_of in ((W, _slab_hits), (S, _sphere_segment_hits)):
                if not pack.n:
                    continue
                for s in _chunks(n, pack.n):
                    k, q = _segment_pairs(lo[:, s], hi[:, s], pack)
                    if k.size == 0:
                        continue
                    q += s.start
                    hits = hits_of(ca[:, q], cb[:, q], pack, k)
                    out[q[hits]] = True
        return out.reshape(shape)


def _normal_from_gradient(gx: np.ndarray, gz: np.ndarray) -> np.ndarray:
    """Unit normals ``(-gx, 1, -gz) / |.|`` as an ``(n, 3)`` array (consumes its inputs)."""
    inv = gx * gx
    inv += gz * gz
    inv += 1.0
    np.sqrt(inv, out=inv)
    np.divide(1.0, inv, out=inv)
    n = np.empty(gx.shape + (3,))
    np.negative(gx, out=gx)
    np.multiply(gx, inv, out=n[:, 0])
    n[:, 1] = inv
    np.negative(gz, out=gz)
    np.multiply(gz, inv, out=n[:, 2])
    return n
