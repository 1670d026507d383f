"""A ground made of triangle meshes: :class:`TriangleGround` implements :class:`ecs_loco.core.ground.Ground`.

:class:`ecs_loco.MeshGround` is this class plus loading a level from a glTF
file (which lives above the kernels, with the package's glTF reader).

Conventions are the package's (+Y up, metres). A mesh is walkable (its
upward faces are ground) or untraversable (a wall: never ground, and it
blocks segments). A walkable mesh is part of the *base surface* unless it is
added ``raised=True`` (a rock or a platform standing on the base, which a
foothold test counts as level, as :class:`ecs_loco.Terrain` counts its
walkable obstacles). ``climbable`` and ``material`` are carried for the
callers (climbing creatures, footstep sounds); ray hits report the mesh id and
its material.

Ground queries cast straight down. With ``below`` given they start just
above that height (:data:`BELOW_TOLERANCE`), so a surface over the caller (a
bridge over a creature, a cave's ceiling) is never its ground; without it
they start above everything and find the highest walkable face. A cast that
starts inside a walkable solid that stands on the ground it would find (the
nearest face above the start shows its back, and no air lies between the
solid and that ground: a wall whose top is over the start) finds no ground,
so the floor under a wall is no foothold; a roof slab over a tunnel is no
such solid. Only faces whose normal points up (counter-clockwise seen from above) are ground.
Between ticks meshes may be added, moved (:meth:`TriangleGround.set_transform`,
rigid) or removed; each mesh keeps its tree and casts carry their rays into
its frame.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ecs_loco.core.ground_args import as_float, plan_view, rectangles, segment_ends
from ecs_loco.core.mesh import queries, steep
from ecs_loco.core.mesh._compile import require
from ecs_loco.core.mesh.queries import RayHits
from ecs_loco.core.mesh.nearest import NearestFaces, nearest
from ecs_loco.core.mesh.scene import (MOVING, WALK_BASE, WALK_RAISED, WALKABLE, WALL, MeshRecord, Packed, checked_flag,
                                      checked_material, make_record, pack, placed, rigid_matrix, saved_record)
from ecs_loco.core.mesh.shapes import box_mesh, grid_mesh, sphere_mesh

__all__ = ["TriangleGround", "RayHits", "BELOW_TOLERANCE", "REST_DISTANCE"]

#: A query given ``below`` starts this far (m) above it, so a foot resting
#: exactly on a face (give or take rounding) finds that face.
BELOW_TOLERANCE = 1e-6

#: A point rests on a face at most this far (m) under it (:meth:`TriangleGround.surface_under`).
REST_DISTANCE = 1e-3

#: Sky casts start this far (m) above the highest mesh.
_SKY_MARGIN = 1.0


class TriangleGround:
    """Ground made of triangle meshes (see the module docstring); an :class:`ecs_loco.Ground`.

    ``vertices`` ``(N, 3)`` float metres and ``faces`` ``(M, 3)`` int (counter-
    clockwise seen from the walkable side) are mesh 0. Bad meshes raise
    ``ValueError`` naming the mesh and the face; degenerate faces are skipped
    with a warning (:func:`ecs_loco.core.mesh.scene.checked_mesh`). Needs
    numba: without the ``fast`` extra, building one raises ImportError
    saying so.
    """

    def __init__(self, vertices: Any, faces: Any, *, climbable: bool = True, untraversable: bool = False,
                 material: str | None = None) -> None:
        require()
        self._meshes: dict[int, MeshRecord] = {}
        self._next = 0
        self._packed: Packed | None = None
        self.add_mesh(vertices, faces, climbable=climbable, untraversable=untraversable, material=material)

    @classmethod
    def empty(cls) -> "TriangleGround":
        """A ground with no mesh yet (add them with :meth:`add_mesh`; until then nothing is ground)."""
        require()
        ground = cls.__new__(cls)
        ground._meshes = {}
        ground._next = 0
        ground._packed = None
        return ground

    # ----------------------------------------------------------------- build

    @classmethod
    def from_terrain(cls, terrain: Any) -> "TriangleGround":
        """The same level as triangles: the heightfield (mesh 0) and each box and sphere (one mesh each).

        ``terrain`` is an :class:`ecs_loco.Terrain`. Two triangles per
        heightfield cell (exact at the samples and along cell edges; inside a
        cell of a curved field they differ from the bilinear surface by a
        fraction of the cell's height change); walkable obstacles become
        raised meshes, untraversable ones walls. Nothing is climbable. Every
        mesh carries the terrain's material.
        """
        material = getattr(terrain, "material", None)
        v, f = grid_mesh(np.asarray(terrain.heights), terrain.cell_size, *terrain.origin)
        ground = cls(v, f, climbable=False, material=material)
        for rec in terrain.obstacles:
            if rec["kind"] == "box":
                v, f = box_mesh(rec["center"], rec["size"], float(rec["yaw_deg"]))
            else:
                v, f = sphere_mesh(rec["center"], float(rec["radius"]))
            unt = bool(rec["untraversable"])
            ground.add_mesh(v, f, climbable=False, untraversable=unt, material=material, raised=not unt)
        return ground

    def add_mesh(self, vertices: Any, faces: Any, *, climbable: bool = True, untraversable: bool = False,
                 material: str | None = None, raised: bool = False, moving: bool = False,
                 name: str | None = None) -> int:
        """Add a mesh (in world coordinates, at the identity transform) and return its id.

        Ids count up from 0 and are never reused. ``raised``: a walkable mesh
        standing on the base surface (see the module docstring). ``moving``:
        a mesh :meth:`set_transform` will move (a platform, a door): planted
        feet on it ride it from the first move on. A mesh not added moving
        becomes moving at its first :meth:`set_transform`, so feet ride it
        from its second move (feet on static meshes cost nothing). ``name``
        (default ``"mesh <id>"``) is what error messages call it. ValueError
        for a bad mesh or argument (the ground is then unchanged).
        """
        mesh_id = self._next
        label = f"mesh {mesh_id}" if name is None else f"mesh {mesh_id} ({name})"
        rec = make_record(label, vertices, faces, climbable=checked_flag("climbable", climbable),
                          untraversable=checked_flag("untraversable", untraversable),
                          raised=checked_flag("raised", raised), material=checked_material(material),
                          moving=checked_flag("moving", moving))
        self._meshes[mesh_id] = rec
        self._next += 1
        self._packed = None
        return mesh_id

    def _record(self, mesh_id: Any) -> MeshRecord:
        if isinstance(mesh_id, (bool, np.bool_)) or not isinstance(mesh_id, (int, np.integer)) or int(mesh_id) not in self._meshes:
            raise ValueError(f"mesh_id must be the id of a mesh of this ground ({sorted(self._meshes)}), got {mesh_id!r}")
        return self._meshes[int(mesh_id)]

    def set_transform(self, mesh_id: int, matrix: Any) -> None:
        """Place mesh ``mesh_id`` by the absolute rigid transform ``matrix`` (4x4, column vectors,
        ``p' = M @ [p, 1]``, translation in ``M[:3, 3]``) of the mesh as it was given.

        Valid between ticks. ValueError for an unknown id or a matrix that is
        not rigid (scale, shear, mirror, non-finite).
        """
        rec = self._record(mesh_id)
        rec.matrix = rigid_matrix("matrix", matrix)
        rec.moving = True
        if self._packed is not None:  # only this mesh's placement changes: no need to join every mesh again
            self._packed = placed(self._packed, int(mesh_id), rec)

    def transform(self, mesh_id: int) -> np.ndarray:
        """A copy of mesh ``mesh_id``'s world transform (4x4)."""
        return self._record(mesh_id).matrix.copy()

    def remove_mesh(self, mesh_id: int) -> None:
        """Remove mesh ``mesh_id`` (its id is not reused). ValueError for an unknown id."""
        self._record(mesh_id)
        del self._meshes[int(mesh_id)]
        self._packed = None

    def saved_meshes(self) -> tuple[list[dict[str, Any]], int]:
        """``(meshes, next_id)``: every mesh as plain data (ascending id) and the id the next mesh gets.

        Each mesh: ``id``, ``name`` (as error messages call it), ``vertices``
        ``(N, 3)`` and ``faces`` ``(M, 3)`` as given (degenerate faces left
        out), ``rows`` ``(M,)`` each kept face's row in the faces given,
        ``climbable``, ``untraversable``, ``raised``, ``moving``, ``material``
        and ``matrix`` (4x4). :meth:`from_saved_meshes` builds the ground again.
        """
        out = []
        for k in self.mesh_ids:
            r = self._meshes[k]
            out.append({"id": k, "name": r.name, "vertices": r.vertices.copy(), "faces": r.faces.copy(),
                        "rows": np.asarray(r.rows, np.int64).copy(), "climbable": r.climbable,
                        "untraversable": r.untraversable, "raised": r.raised, "moving": r.moving,
                        "material": r.material, "matrix": r.matrix.copy()})
        return out, self._next

    @classmethod
    def from_saved_meshes(cls, meshes: list[dict[str, Any]], next_id: int) -> "TriangleGround":
        """The ground :meth:`saved_meshes` described: the same ids, trees, flags, materials and transforms.

        ValueError naming the mesh for a bad mesh, matrix or flag, ids not
        ascending or not below ``next_id``, or ``rows`` that do not fit the faces.
        """
        ground = cls.empty()
        last = -1
        for m in meshes:
            k = int(m["id"])
            if k <= last or k >= next_id:
                raise ValueError(f"mesh ids must ascend and stay below next_id {next_id}, got {k} after {last}")
            last = k
            ground._meshes[k] = saved_record(m)
        ground._next = int(next_id)
        return ground

    # ------------------------------------------------------------ attributes

    @property
    def mesh_ids(self) -> tuple[int, ...]:
        """The ids of the meshes, ascending."""
        return tuple(sorted(self._meshes))

    def material_of(self, mesh_id: int) -> str | None:
        """The material name of mesh ``mesh_id`` (None if it has none)."""
        return self._record(mesh_id).material

    def climbable(self, mesh_id: int) -> bool:
        """Whether mesh ``mesh_id`` is climbable."""
        return self._record(mesh_id).climbable

    def untraversable(self, mesh_id: int) -> bool:
        """Whether mesh ``mesh_id`` is untraversable (a wall: never ground, never climbed)."""
        return self._record(mesh_id).untraversable

    def mesh_faces(self, mesh_id: int) -> tuple[np.ndarray, np.ndarray]:
        """``(vertices (N, 3), faces (M, 3))`` of mesh ``mesh_id`` in world coordinates (degenerate faces left out)."""
        rec = self._record(mesh_id)
        return rec.vertices @ rec.matrix[:3, :3].T + rec.matrix[:3, 3], rec.faces.copy()

    @property
    def triangle_count(self) -> int:
        """Triangles over all meshes."""
        return sum(len(r.faces) for r in self._meshes.values())

    def __repr__(self) -> str:
        return f"{type(self).__name__}({len(self._meshes)} meshes, {self.triangle_count} triangles)"

    #: Whether queries pick the meshes they test by a plan-view grid over their bounds (:mod:`ecs_loco.core.mesh.broad`);
    #: False tests every mesh: the reference, with the same answers bit for bit. Set by :meth:`set_broad_phase`.
    broad_phase: bool = True

    def set_broad_phase(self, flag: bool) -> None:
        """Pick the meshes each query tests by the plan-view grid (True, the default) or test every one."""
        self.broad_phase = checked_flag("broad_phase", flag)
        self._packed = None

    #: Whether queries that take several kernel calls and numpy glue make them in one compiled call, and down
    #: casts repeat no query of a placement (:mod:`ecs_loco.core.mesh.fused`); False: the reference, same bits.
    fused: bool = True

    def set_fused(self, flag: bool) -> None:
        """Answer the queries :mod:`ecs_loco.core.mesh.fused` covers in one compiled call (True, the default) or not."""
        self.fused = checked_flag("fused", flag)

    def _pack(self) -> Packed:
        if self._packed is None:
            self._packed = pack(self._meshes, self.broad_phase)
        return self._packed

    def _materials(self) -> dict[int, str | None]:
        return {k: r.material for k, r in self._meshes.items()}

    # ------------------------------------------------------------------ casts

    def raycast(self, origins: Any, directions: Any, max_distance: Any = np.inf, *,
                both_sides: bool = False, walls: bool = True) -> RayHits:
        """Nearest face hit by each ray ``origins + t directions`` (``(..., 3)``, broadcasting), ``0 <= t <= max_distance``.

        Directions need not be unit length (distances are in metres along
        them; a zero direction never hits). Only faces facing the ray count
        unless ``both_sides``; untraversable meshes count unless ``walls`` is
        False. See :class:`RayHits`; ValueError for bad arguments.
        """
        include = WALKABLE | (WALL if walls else 0)
        return queries.cast(self._pack(), self._materials(), origins, directions, max_distance, 0.0, include,
                            bool(both_sides))

    def spherecast(self, origins: Any, directions: Any, radius: Any, max_distance: Any = np.inf, *,
                   both_sides: bool = False, walls: bool = True) -> RayHits:
        """First face touched by a sphere of ``radius`` (m, > 0) moving from each origin along its direction.

        As :meth:`raycast`; ``distance`` is how far the centre travelled,
        ``point`` the surface point touched, ``normal`` the unit direction from
        that point to the centre. A sphere already touching a face hits at 0.
        """
        r = float(as_float("radius", radius))
        if not r > 0.0 or not np.isfinite(r):
            raise ValueError(f"radius must be a finite number > 0, got {radius!r}")
        include = WALKABLE | (WALL if walls else 0)
        return queries.cast(self._pack(), self._materials(), origins, directions, max_distance, r, include,
                            bool(both_sides))

    def nearest_surface(self, points: Any, max_distance: Any = np.inf, *, walls: bool = True) -> NearestFaces:
        """The face nearest each point ``(n, 3)`` (m, world) within ``max_distance`` (m, ``(n,)`` or one), either
        side counting, and whether the point lies behind it (inside a closed mesh): see
        :class:`ecs_loco.core.mesh.nearest.NearestFaces`. Untraversable meshes count unless ``walls`` is False.
        ValueError for points not of shape ``(n, 3)`` or finite, or a negative or NaN distance."""
        p = as_float("points", points)
        if p.ndim != 2 or p.shape[1] != 3 or not np.isfinite(p).all():
            raise ValueError(f"points must be finite with shape (n, 3), got shape {p.shape}")
        reach = np.broadcast_to(as_float("max_distance", max_distance), p.shape[:1])
        if np.isnan(reach).any() or (reach < 0.0).any():
            raise ValueError(f"max_distance must be >= 0 (inf allowed), got {max_distance!r}")
        return nearest(self._pack(), p, reach, WALKABLE | (WALL if walls else 0))

    # ------------------------------------------------------- moving surfaces

    def surface_under(self, points: Any, normals: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """``(mesh, local)``: the walkable mesh each point ``(n, 3)`` rests on, and the point in that mesh's frame.

        Only moving meshes count (see :meth:`add_mesh`). A point rests on a mesh when an upward face of it
        lies at most :data:`REST_DISTANCE` under the point (with unit ``normals`` ``(n, 3)``, a climber's foot
        on a wall: that far against its normal). ``mesh`` ``(n,)`` int is -1 where none does (``local`` is
        then the point itself). With :meth:`surface_points` this lets planted feet ride a mesh that moves.
        """
        p = np.ascontiguousarray(np.asarray(points, np.float64).reshape(-1, 3))
        P = self._pack()
        if not P.any(MOVING):
            return np.full(len(p), -1, np.int64), p.copy()
        if normals is None:
            start = p[:, 1] + BELOW_TOLERANCE
            hit, y, _, inst = queries.down_cast(P, p[:, 0], p[:, 2], start, MOVING, normals=False, instances=True)
            inst = np.where(hit & (start - y <= REST_DISTANCE + BELOW_TOLERANCE), inst, -1)
        else:
            inst = queries.rest_against(P, p, np.reshape(normals, p.shape), REST_DISTANCE, BELOW_TOLERANCE, MOVING)
        mesh = np.where(inst >= 0, P.ids[np.maximum(inst, 0)] if len(P.ids) else -1, -1)
        local = p.copy()
        for k in np.unique(inst[inst >= 0]):
            rows = inst == k
            local[rows] = (p[rows] - P.trans[k]) @ P.rot[k]  # R^T (p - t), row-wise
        return mesh, local

    def material_at(self, points: Any) -> np.ndarray:
        """The material of the walkable face each point ``(..., 3)`` rests on (at most :data:`REST_DISTANCE`
        under it), or of the highest walkable face under it; None where there is none or it names none.
        An object array of the batch shape."""
        p = as_float("points", points)
        if p.ndim == 0 or p.shape[-1] != 3:
            raise ValueError(f"points must have shape (..., 3), got shape {p.shape}")
        flat = np.ascontiguousarray(p.reshape(-1, 3))
        P = self._pack()
        hit, _, _, inst = queries.down_cast(P, flat[:, 0], flat[:, 2], flat[:, 1] + REST_DISTANCE, WALKABLE,
                                            normals=False, instances=True)
        out = np.full(len(flat), None, object)
        for k in np.unique(inst[hit]):
            out[inst == k] = self._meshes[int(P.ids[k])].material
        return out.reshape(p.shape[:-1])

    def surface_points(self, mesh: Any, local: Any) -> np.ndarray:
        """World positions ``(n, 3)`` now of points ``local`` ``(n, 3)`` fixed in meshes ``mesh`` ``(n,)``.

        NaN rows where ``mesh`` is -1 or a mesh since removed.
        """
        ids = np.asarray(mesh, np.int64).reshape(-1)
        loc = np.asarray(local, np.float64).reshape(-1, 3)
        out = np.full(loc.shape, np.nan)
        for k in np.unique(ids):
            rec = self._meshes.get(int(k))
            if rec is None:
                continue
            rows = ids == k
            out[rows] = loc[rows] @ rec.matrix[:3, :3].T + rec.matrix[:3, 3]
        return out

    # ----------------------------------------------------------------- ground

    def footprint(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, zmin, zmax)``: the plan-view bounds of the walkable meshes (zeros if none)."""
        return self._pack().fact(("footprint",), self._footprint)

    def _footprint(self) -> tuple[float, float, float, float]:
        P = self._pack()
        walk = (P.flags & WALKABLE) != 0
        if not walk.any():
            return (0.0, 0.0, 0.0, 0.0)
        lo, hi = P.wlo[walk].min(axis=0), P.whi[walk].max(axis=0)
        return (float(lo[0]), float(hi[0]), float(lo[2]), float(hi[2]))

    def _top(self, P: Packed) -> float:
        return P.fact(("top",), lambda: float(P.whi[:, 1].max()) + _SKY_MARGIN if len(P.ids) else _SKY_MARGIN)

    def _queries(self, x: Any, z: Any, below: Any) -> tuple[Packed, np.ndarray, np.ndarray, np.ndarray, tuple]:
        """The packed meshes, flat ``x``, ``z``, cast start heights, and the broadcast shape of ``x``, ``z``, ``below``."""
        P = self._pack()
        top = self._top(P)
        if below is None:
            xf, zf, shape = plan_view(x, z)
            return P, xf, zf, np.full(xf.shape[0], top), shape
        xa, za, b = as_float("x", x), as_float("z", z), as_float("below", below)
        try:
            xa, za, b = np.broadcast_arrays(xa, za, b)
        except ValueError:
            raise ValueError(f"x, z and below must broadcast together, got shapes {xa.shape}, {za.shape} "
                             f"and {b.shape}") from None
        return P, xa.reshape(-1), za.reshape(-1), np.minimum(b.reshape(-1) + BELOW_TOLERANCE, top), xa.shape

    def _base_include(self, P: Packed) -> int:
        return WALK_BASE if P.any(WALK_BASE) else WALKABLE

    def _field(self, P: Packed, xf: np.ndarray, zf: np.ndarray, start: np.ndarray,
               normals: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        """Base surface height and normal (None unless ``normals``) at flat points, clamped into the footprint,
        with the stand-in on a miss."""
        xmin, xmax, zmin, zmax = self.footprint()
        cx = np.clip(xf, xmin, xmax)
        cz = np.clip(zf, zmin, zmax)
        hit, y, n = queries.down_cast(P, cx, cz, start, self._base_include(P), normals=normals, memo=self.fused)
        if not hit.all():
            standin = P.fact(("standin",), lambda: float(P.wlo[:, 1].min()) if len(P.ids) else 0.0)
            y = np.where(hit | np.isnan(xf) | np.isnan(zf), y, standin)
        return y, n

    def _down(self, P: Packed, xf: np.ndarray, zf: np.ndarray, start: np.ndarray) -> tuple:
        """The walkable ground cast down from ``(xf, start, zf)``; none where the start is inside a solid standing on it."""
        hit, y, n = queries.down_cast(P, xf, zf, start, WALKABLE, normals=False, memo=self.fused)
        if hit.any() and queries.may_bury(P, WALKABLE):
            hit &= ~queries.buried(P, np.column_stack([xf, start, zf]), y, WALKABLE, REST_DISTANCE, self.fused)
        return hit, y, n

    def height_at(self, x: Any, z: Any, *, below: Any = None) -> np.ndarray:
        """Height (m) of the base surface straight under ``(x, z)`` (under ``below`` when given).

        Outside the footprint the query is clamped to its edge; over a hole
        (and if nothing is under ``below``) it is the lowest point of the
        meshes, so it is finite for every finite input.
        """
        P, xf, zf, start, shape = self._queries(x, z, below)
        return self._field(P, xf, zf, start, normals=False)[0].reshape(shape)

    def normal_at(self, x: Any, z: Any, *, below: Any = None) -> np.ndarray:
        """Unit upward normal ``shape + (3,)`` of the base surface face :meth:`height_at` finds (+Y where none)."""
        P, xf, zf, start, shape = self._queries(x, z, below)
        return self._field(P, xf, zf, start)[1].reshape(shape + (3,))

    def ground_at(self, x: Any, z: Any, *, below: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """``(height, hit)``: the highest walkable face under ``(x, z)`` (at or under ``below`` when given).

        ``below`` broadcasts with ``x`` and ``z``. Where nothing is hit,
        ``height`` is :meth:`height_at`'s stand-in (finite, no ground).
        """
        P, xf, zf, start, shape = self._queries(x, z, below)
        hit, y, _ = self._down(P, xf, zf, start)
        if not hit.all():
            miss = ~hit
            y[miss] = self._field(P, xf[miss], zf[miss], start[miss], normals=False)[0]
        return y.reshape(shape), hit.reshape(shape)

    def ground_and_field(self, x: Any, z: Any, *, below: Any = None
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`ground_at`, :meth:`height_at` and :meth:`normal_at` of the same points (and ``below``) in one call."""
        P, xf, zf, start, shape = self._queries(x, z, below)
        hit, y, _ = self._down(P, xf, zf, start)
        field, normal = self._field(P, xf, zf, start)
        y = np.where(hit, y, field)
        return y.reshape(shape), hit.reshape(shape), field.reshape(shape), normal.reshape(shape + (3,))

    def ground_range_bound(self, xmin: Any, xmax: Any, zmin: Any, zmax: Any) -> np.ndarray:
        """An upper bound on highest minus lowest :meth:`ground_at` (from the sky) inside each rectangle, or inf.

        Finite only inside a base mesh that covers its plan bounds in one
        layer (a heightfield's triangles: no face points down and the upward
        faces' plan areas add up to the bounds'), not turned: the highest
        walkable face meeting the rectangle minus that mesh's lowest face
        meeting it. ``inf`` elsewhere (always a correct answer).
        """
        xa, xb, za, zb = rectangles(xmin, xmax, zmin, zmax)
        shape = xa.shape
        flat = [np.ascontiguousarray(v, np.float64).reshape(-1) for v in (xa, xb, za, zb)]
        return queries.range_bound(self._pack(), *flat, WALKABLE).reshape(shape)

    def obstacles_meeting(self, xmin: Any, xmax: Any, zmin: Any, zmax: Any) -> tuple[np.ndarray, np.ndarray]:
        """``(walkable_top, wall)`` of plan-view rectangles: the highest raised face whose plan-view bounds meet
        each (``-inf`` for none) and whether any wall face's bounds meet it (conservative for tilted meshes)."""
        xa, xb, za, zb = rectangles(xmin, xmax, zmin, zmax)
        shape = xa.shape
        flat = [np.ascontiguousarray(v, np.float64).reshape(-1) for v in (xa, xb, za, zb)]
        P = self._pack()
        top, _ = queries.rect_tops(P, *flat, WALK_RAISED)
        _, wall = queries.rect_tops(P, *flat, WALL)
        return top.reshape(shape), wall.reshape(shape)

    def can_block(self) -> bool:
        """Whether any mesh is untraversable."""
        return self._pack().any(WALL)

    def near_steep(self, a: Any, b: Any, max_slope_deg: float) -> np.ndarray:
        """Whether a walkable face steeper than ``max_slope_deg`` (degrees) lies near each segment ``a -> b``
        (``(n, 3)`` world, m): ``(n,)`` bool, False certain, True conservative (:mod:`ecs_loco.core.mesh.steep`)."""
        return steep.near_steep(self._pack(), a, b, max_slope_deg, WALKABLE)

    def segment_blocked(self, a: Any, b: Any) -> np.ndarray:
        """Whether each segment ``a -> b`` (``(..., 3)``) touches a face of an untraversable mesh or lies inside one.

        Faces count from both sides and grazing counts. "Inside" is decided
        by the parity of face crossings, so it means inside a closed mesh.
        """
        pa, pb = segment_ends(a, b)
        shape = pa.shape[:-1]
        P = self._pack()
        if pa.size == 0 or not P.any(WALL):
            return np.zeros(shape, bool)
        return queries.blocked(P, pa.reshape(-1, 3), pb.reshape(-1, 3), WALL, self.fused).reshape(shape)
