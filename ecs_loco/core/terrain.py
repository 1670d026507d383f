"""Ground for the walkers: a bilinear heightfield plus box and sphere obstacles.

:class:`Terrain` implements :class:`ecs_loco.core.ground.Ground`. Conventions
follow the rest of the package: right-handed, +Y up, metres. The ground is a
heightfield ``y = h(x, z)`` sampled on a regular grid (:mod:`heightfield
<ecs_loco.core.heightfield>`): ``heights[i, j]`` is the height at ``x =
origin[0] + j * cell_size``, ``z = origin[1] + i * cell_size``. Between
samples the surface is the bilinear interpolant of the four surrounding
samples, so planes are reproduced exactly.

Obstacles sit on top of the heightfield (:mod:`obstacles
<ecs_loco.core.obstacles>`): oriented boxes and spheres, each either
*walkable* (its top face or upper cap is ground a foot can stand on) or
*untraversable* (not ground, and segments through it are blocked).

Every query is vectorised. ``x`` and ``z`` broadcast against each other;
points and segment end points are ``(..., 3)`` arrays with any batch shape.

Edge behaviour: outside the heightfield's footprint ``height_at`` clamps the
query to the nearest edge point (the border heights extend as a plateau), so
it is never NaN for finite input. ``ground_at`` and ``raycast_down`` report
no hit there: beyond the edge there is no ground.

NaN coordinates are not rejected (that would cost a scan per tick): they give
NaN heights and ``False`` for every boolean query.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ecs_loco.core.ground_args import (
    as_float,
    as_points,
    finite_vector,
    flag,
    plan_view,
    positive,
    real,
    rectangles,
    segment_ends,
)
from ecs_loco.core.heightfield import RANGE_TILE_M, Heightfield, heights_array
from ecs_loco.core.heightfield_shapes import flat_heights, hills_heights, slope_heights
from ecs_loco.core.obstacles import Obstacles

__all__ = ["Terrain", "SURFACE_TOLERANCE", "RANGE_TILE_M"]

#: A walkable obstacle top still counts for ``raycast_down`` when the ray starts
#: up to this far (metres) below it, so a foot resting exactly on a box top
#: (give or take rounding) finds that box rather than the ground under it.
SURFACE_TOLERANCE = 1e-6

_UP = np.array([0.0, 1.0, 0.0])


class Terrain:
    """A bilinear heightfield with optional box and sphere obstacles; an :class:`ecs_loco.Ground`.

    Build one with :meth:`flat`, :meth:`hills`, :meth:`slope` or
    :meth:`from_heights` (``Terrain(heights, cell_size, origin)`` is the same
    as ``from_heights``). See the module docstring for conventions.
    """

    # ------------------------------------------------------------------ build

    def __init__(self, heights: Any, cell_size: Any, origin: Any = (0.0, 0.0)) -> None:
        h = heights_array(heights)
        cell = positive("cell_size", cell_size)
        ox, oz = (float(v) for v in finite_vector("origin", origin, 2))
        self._field = Heightfield(h, cell, ox, oz)
        # Grid extent (where the samples are) and reported bounds; the centred
        # constructors set the bounds to exactly +-size/2.
        self._bounds = (ox, self._field.x1, oz, self._field.z1)
        self._obstacles = Obstacles()
        self._material: str | None = None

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

    @classmethod
    def flat(cls, size: Any, height: Any = 0.0, cell_size: Any = None) -> "Terrain":
        """A level square of side ``size`` centred on the origin at ``height``.

        Default ``cell_size`` is ``size / 256`` (a 257 x 257 grid). An explicit
        ``cell_size`` is rounded down so a whole number of cells spans ``size``.
        ValueError for a bad argument.
        """
        return cls._centred(*flat_heights(size, height, cell_size))

    @classmethod
    def slope(cls, size: Any, angle_deg: Any, axis: str = "z", cell_size: Any = None) -> "Terrain":
        """A plane through the origin inclined by ``angle_deg`` rising along ``+axis``.

        ``axis`` is ``"x"`` or ``"z"``; ``angle_deg`` lies strictly between -90
        and 90 (negative descends along ``+axis``). Square of side ``size``
        centred on the origin; default ``cell_size`` is ``size / 256``.
        ValueError for a bad argument.
        """
        return cls._centred(*slope_heights(size, angle_deg, axis, cell_size))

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
        than ``size / 1024`` (at most a 1025 x 1025 grid). ValueError for a bad
        argument (``seed`` must be an int >= 0).
        """
        return cls._centred(*hills_heights(size, amplitude, wavelength, seed, cell_size))

    # ------------------------------------------------------------- attributes

    @property
    def heights(self) -> np.ndarray:
        """Read-only ``(nz, nx)`` view of the height samples (row ``i`` is ``z``)."""
        return self._field.heights.view()

    @property
    def cell_size(self) -> float:
        """Spacing of the height samples (m)."""
        return self._field.cell

    @property
    def origin(self) -> tuple[float, float]:
        """``(x, z)`` of ``heights[0, 0]``."""
        return (self._field.x0, self._field.z0)

    @property
    def size_x(self) -> float:
        """Width of the footprint along x (m)."""
        return self._bounds[1] - self._bounds[0]

    @property
    def size_z(self) -> float:
        """Depth of the footprint along z (m)."""
        return self._bounds[3] - self._bounds[2]

    @property
    def material(self) -> str | None:
        """The surface's material name (None by default), for whoever plays footstep sounds or leaves prints.

        One name for the whole terrain, obstacles included; it changes no
        query. Set it to a str or None (ValueError otherwise).
        """
        return self._material

    @material.setter
    def material(self, value: str | None) -> None:
        if value is not None and not isinstance(value, str):
            raise ValueError(f"material must be a str or None, got {value!r}")
        self._material = value

    def material_at(self, points: Any) -> np.ndarray:
        """:attr:`material` for each point ``(..., 3)``: an object array of the batch shape (one name for all)."""
        p = as_points("points", points)
        return np.full(p.shape[:-1], self._material, object)

    def footprint(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, zmin, zmax)`` of the footprint: :meth:`ground_at` hits exactly inside it."""
        return self._bounds

    def can_block(self) -> bool:
        """Whether any obstacle is untraversable (else :meth:`segment_blocked` is all False)."""
        return self._obstacles.any_walls()

    @property
    def obstacles(self) -> np.ndarray:
        """Read-only structured array (``OBSTACLE_DTYPE``), one record per obstacle,
        indexed by the ids that ``add_box`` / ``add_sphere`` return. Fields:
        ``kind`` ("box"/"sphere"), ``center`` (3,), ``size`` (3,) full extents,
        ``yaw_deg``, ``radius``, ``untraversable``."""
        return self._obstacles.records.view()

    def __repr__(self) -> str:
        xmin, xmax, zmin, zmax = self._bounds
        obs = self._obstacles.records
        nb = int(np.count_nonzero(obs["kind"] == "box"))
        ns = len(obs) - nb
        f = self._field
        return (
            f"Terrain({f.nx}x{f.nz} samples, cell_size={f.cell:.6g}, "
            f"x=[{xmin:.6g}, {xmax:.6g}], z=[{zmin:.6g}, {zmax:.6g}], "
            f"y=[{float(f.heights.min()):.6g}, {float(f.heights.max()):.6g}], boxes={nb}, spheres={ns})"
        )

    # -------------------------------------------------------------- obstacles

    def add_box(self, center: Any, size: Any, yaw_deg: Any = 0.0, untraversable: Any = True) -> int:
        """Add an oriented box and return its obstacle id.

        ``center`` is the box centre (3,), ``size`` its full extents (3,) > 0 in
        its own frame, rotated about +Y by ``yaw_deg`` (local +Z ends up along
        ``(sin yaw, 0, cos yaw)``). Untraversable boxes block segments and are
        not ground; walkable ones (``untraversable=False``) offer their top face
        as ground. ValueError for a bad argument (the terrain is then unchanged).
        """
        c = finite_vector("center", center, 3)
        s = finite_vector("size", size, 3, positive=True)
        yaw = real("yaw_deg", yaw_deg)
        unt = flag("untraversable", untraversable)
        return self._append(("box", c, s, yaw, 0.0, unt))

    def add_sphere(self, center: Any, radius: Any, untraversable: Any = False) -> int:
        """Add a sphere and return its obstacle id.

        Walkable spheres (the default: a field of boulders) offer their upper
        cap as ground; untraversable ones block segments and are not ground.
        ValueError for a bad argument (the terrain is then unchanged).
        """
        c = finite_vector("center", center, 3)
        r = positive("radius", radius)
        unt = flag("untraversable", untraversable)
        return self._append(("sphere", c, np.full(3, 2.0 * r), 0.0, r, unt))

    def _append(self, record: tuple) -> int:
        self._obstacles = self._obstacles.added(record)
        return len(self._obstacles.records) - 1

    # ------------------------------------------------------------ heightfield

    def _inside_flat(self, x: np.ndarray, z: np.ndarray) -> np.ndarray:
        xmin, xmax, zmin, zmax = self._bounds
        out = x >= xmin
        out &= x <= xmax
        out &= z >= zmin
        out &= z <= zmax
        return out

    def contains(self, x: Any, z: Any) -> np.ndarray:
        """Whether ``(x, z)`` lies in the heightfield's closed footprint (bool array)."""
        xf, zf, shape = plan_view(x, z)
        return self._inside_flat(xf, zf).reshape(shape)

    def height_at(self, x: Any, z: Any, *, below: Any = None) -> np.ndarray:
        """Bilinear heightfield height at ``(x, z)`` (broadcast shape); ``below`` is ignored (one surface per point).

        Outside the footprint the query is clamped to the nearest edge point,
        so the border heights continue as a plateau; the result is finite for
        every finite input. Obstacles are ignored (see :meth:`ground_at`).
        """
        xf, zf, shape = plan_view(x, z)
        return self._field.height(xf, zf).reshape(shape)

    def normal_at(self, x: Any, z: Any, smooth: bool = False, *, below: Any = None) -> np.ndarray:
        """Unit upward normal of the heightfield, shape ``broadcast + (3,)``; ``below`` is ignored.

        By default it is the exact normal of the bilinear surface that
        :meth:`height_at` describes: exact on planes, continuous inside a cell
        but not across cell edges, and with the outward slope component zeroed
        across a clamped edge (the plateau is level in that direction).
        ``smooth=True`` blends central-difference vertex normals bilinearly
        instead: continuous everywhere, still exact on planes, and clamped to
        the edge values outside. Obstacles are ignored.
        """
        xf, zf, shape = plan_view(x, z)
        _, n = self._field.height_normal(xf, zf, bool(smooth))
        return n.reshape(shape + (3,))

    # ----------------------------------------------------------------- ground

    def ground_at(self, x: Any, z: Any, *, below: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """Walkable ground under ``(x, z)``: ``(height, hit)``; ``below`` is ignored (the view from the sky).

        ``height`` is the highest of the heightfield and every walkable box top
        or sphere cap covering ``(x, z)``. ``hit`` is ``False`` outside the
        footprint (there is no ground beyond the edge); ``height`` is still a
        finite value there (the clamped surface) but means nothing.
        """
        xf, zf, shape = plan_view(x, z)
        h = self._field.height(xf, zf)
        if self._obstacles.any_walkable():
            top, _, _ = self._obstacles.walkable_tops(xf, zf, None, False)
            np.maximum(h, top, out=h)
        return h.reshape(shape), self._inside_flat(xf, zf).reshape(shape)

    def ground_and_field(self, x: Any, z: Any, *, below: Any = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(ground, hit, field_height, field_normal)`` at ``(x, z)`` from one cell lookup (``below`` ignored).

        The same values as :meth:`ground_at`, :meth:`height_at` and
        :meth:`normal_at` (not smooth) of the same points, which a foothold
        test needs together; the bilinear cell and its corners are found once
        instead of three times. ``field_normal`` has shape ``broadcast + (3,)``.
        """
        xf, zf, shape = plan_view(x, z)
        h, n = self._field.height_normal(xf, zf, False)
        ground = h
        if self._obstacles.any_walkable():
            top, _, _ = self._obstacles.walkable_tops(xf, zf, None, False)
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
        most two tiles (:data:`RANGE_TILE_M` or a little more) along each axis;
        there every :meth:`ground_at` of a point in the rectangle differs from
        any other by at most the bound (a bilinear patch stays within its
        corners' heights, and a walkable obstacle's surface lies below its
        top). Lets a caller skip sampling where nothing can be steep enough to
        matter. Arguments broadcast; the result has their shape.
        """
        xa, xb, za, zb = rectangles(xmin, xmax, zmin, zmax)
        ok, top, bottom = self._field.tile_range(xa, xb, za, zb, self._bounds)
        # A walkable obstacle only raises the ground, and never above its own top.
        if self._obstacles.any_walkable():
            top = np.maximum(top, self.obstacles_meeting(xa, xb, za, zb)[0])
        return np.where(ok, top - bottom, np.inf)

    def circles_to_probe(
        self, position: np.ndarray, radius: np.ndarray, margin: float, limit: np.ndarray
    ) -> tuple[np.ndarray, int] | None:
        """Where the ground may vary by more than ``limit`` about each body, on bare ground only; else None.

        ``(needs (B,) bool, count)``: ``needs`` is where :meth:`ground_range_bound`
        of the square of half side ``radius + margin`` (m) about ``position``
        ``(B, 3)`` is not at most ``limit`` ``(B,)`` (m); one pass over the
        bodies (:meth:`Heightfield.circles_to_probe`). None where the terrain
        has any obstacle (a walkable top raises the bound, a wall's box must be
        met): the caller then asks :meth:`ground_range_bound` and
        :meth:`obstacles_meeting` itself.
        """
        if self._obstacles.any_walkable() or self.can_block():
            return None
        return self._field.circles_to_probe(position, radius, margin, limit, self._bounds)

    def bare_heightfield(self) -> tuple[Heightfield, tuple[float, float, float, float]] | None:
        """``(field, footprint)`` where the heightfield alone is the walkable ground, else None.

        With no walkable obstacle, :meth:`ground_at` and :meth:`ground_and_field` answer from ``field``
        (:class:`ecs_loco.core.heightfield.Heightfield`) alone, and ``hit`` is whether the point lies in
        ``footprint`` ``(xmin, xmax, zmin, zmax)`` (closed): a compiled pass may then ask the grid itself
        (untraversable obstacles are no ground, so they change none of these answers). None where a
        walkable top may raise the ground.
        """
        if self._obstacles.any_walkable():
            return None
        return self._field, self._bounds

    def obstacles_meeting(self, xmin: Any, xmax: Any, zmin: Any, zmax: Any) -> tuple[np.ndarray, np.ndarray]:
        """For plan-view rectangles: ``(walkable_top, wall)``.

        ``walkable_top``: the highest top of the walkable obstacles whose
        plan-view bounding box meets the rectangle (``-inf`` where none does);
        ``wall``: whether any untraversable obstacle's box meets it (if not, no
        segment inside the rectangle can be blocked). Arguments broadcast.
        """
        xa, xb, za, zb = rectangles(xmin, xmax, zmin, zmax)
        shape = xa.shape
        flat = (np.ascontiguousarray(v, np.float64).reshape(-1) for v in (xa, xb, za, zb))
        top, wall = self._obstacles.meeting(*flat)
        return top.reshape(shape), wall.reshape(shape)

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
        array broadcasting with the batch shape; ValueError otherwise).
        Normals are the heightfield normal (``smooth_normals`` as ``smooth`` in
        :meth:`normal_at`), +Y on box tops, radial on sphere caps. Where ``hit``
        is ``False``, ``position`` is the input point and ``normal`` is
        ``(0, 1, 0)``.
        """
        p = as_points("points", points)
        md = as_float("max_distance", max_distance)
        if np.isnan(md).any() or (md < 0.0).any():
            raise ValueError(f"max_distance must be >= 0 (inf allowed), got {max_distance!r}")
        shape = p.shape[:-1]
        cols = p.reshape(-1, 3).T
        px, py, pz = (np.ascontiguousarray(c) for c in cols)
        y, normal = self._field.height_normal(px, pz, bool(smooth_normals))
        if self._obstacles.any_walkable():
            top, kind, index = self._obstacles.walkable_tops(px, pz, py + SURFACE_TOLERANCE, True)
            use = top > y
            if use.any():
                y[use] = top[use]
                self._obstacles.top_normals(normal, use, kind, index, px, y, pz)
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
        pa, pb = segment_ends(a, b)
        shape = pa.shape[:-1]
        n = int(np.prod(shape))
        if not self._obstacles.any_walls() or n == 0:
            return np.zeros(n, bool).reshape(shape)
        ca = np.ascontiguousarray(pa.reshape(-1, 3).T)  # (3, n) columns
        cb = np.ascontiguousarray(pb.reshape(-1, 3).T)
        return self._obstacles.blocked(ca, cb).reshape(shape)
