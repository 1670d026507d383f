"""The meshes of a mesh ground: checked triangles, their trees, flags, transforms, and the packed arrays the casts read.

A mesh is given once in its own frame (vertices ``(N, 3)`` metres, faces
``(M, 3)`` int, counter-clockwise seen from the walkable side) and placed in
the world by an absolute rigid transform (4x4, column vectors,
``p' = M @ [p, 1]``). Its tree is built once (:mod:`ecs_loco.core.mesh.bvh`);
moving it only changes its transform and world bounds.

Checks (:func:`checked_mesh`): vertices must be finite and faces must index
them; a mesh with no faces is refused. A degenerate triangle (zero area,
repeated or collinear corners) is skipped with a warning naming the mesh and
the faces; a mesh left with none is refused. Every refusal is a
``ValueError`` naming the mesh and the face (or vertex).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ecs_loco.core.mesh.broad import Broad, build_broad, loosened, unbinned
from ecs_loco.core.mesh.bvh import Tree, build_tree
from ecs_loco.core.mesh.plan_grid import PlanGrid, build_plan_grid

__all__ = [
    "WALK_BASE",
    "WALK_RAISED",
    "WALL",
    "WALKABLE",
    "MOVING",
    "DEGENERATE_RATIO",
    "MeshRecord",
    "Packed",
    "checked_flag",
    "checked_material",
    "checked_mesh",
    "rigid_matrix",
    "pack",
    "placed",
    "make_record",
    "saved_record",
]

#: Flag bits of a placed mesh: walkable base surface, walkable raised part, untraversable; and moving.
WALK_BASE = 1
WALK_RAISED = 2
WALL = 4
WALKABLE = WALK_BASE | WALK_RAISED
MOVING = 8

#: A triangle is degenerate when twice its area is at most this fraction of the
#: squared length of its longest edge (zero area, or a sliver no cast can hit reliably).
DEGENERATE_RATIO = 1e-9

#: How far (relative) a transform's rotation part may be from orthonormal.
_RIGID_TOLERANCE = 1e-6


@dataclass(eq=False)
class MeshRecord:
    """One mesh of a ground: its checked triangles and tree, flags, material and world transform."""

    name: str
    vertices: np.ndarray
    faces: np.ndarray
    tree: Tree
    rows: np.ndarray
    grid: PlanGrid
    climbable: bool
    untraversable: bool
    raised: bool
    material: str | None
    matrix: np.ndarray = field(default_factory=lambda: np.eye(4))
    moving: bool = False

    @property
    def flags(self) -> int:
        kind = WALL if self.untraversable else WALK_RAISED if self.raised else WALK_BASE
        return kind | (MOVING if self.moving else 0)

    def world_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` ``(3,)``: world bounds of the mesh's local bounding box under its transform."""
        lo, hi = self.tree.bounds
        rot, t = self.matrix[:3, :3], self.matrix[:3, 3]
        centre = rot @ (0.5 * (lo + hi)) + t
        half = np.abs(rot) @ (0.5 * (hi - lo))
        return centre - half, centre + half


def checked_flag(name: str, value: object) -> bool:
    """``value`` as a bool; ValueError naming ``name`` and the value for anything but a bool."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name} must be a bool, got {value!r}")


def checked_material(value: object) -> str | None:
    """``value`` as a material name (a str or None); ValueError naming the value for anything else."""
    if value is None or isinstance(value, str):
        return value
    raise ValueError(f"material must be a str or None, got {value!r}")


def checked_mesh(name: str, vertices: object, faces: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(vertices (N, 3) float64, faces (M', 3) int64, rows (M',) int64)`` of mesh ``name``: degenerate
    faces dropped, ``rows`` the kept faces' rows in ``faces``.

    Raises ValueError naming the mesh and the face or vertex: vertices not an
    ``(N, 3)`` array of numbers or not finite, faces not an ``(M, 3)`` array of
    integers, an index out of range, no faces, or no face left that is not
    degenerate. Warns (``UserWarning``) naming the faces it skips.
    """
    try:
        v = np.asarray(vertices)
        if v.dtype.kind not in "iuf":
            raise TypeError
        v = np.array(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"mesh {name}: vertices must be an (N, 3) array of numbers, got {vertices!r}") from None
    if v.ndim != 2 or v.shape[1] != 3:
        raise ValueError(f"mesh {name}: vertices must have shape (N, 3), got shape {v.shape}")
    try:
        f = np.asarray(faces)
        if f.dtype.kind not in "iu" and not (f.dtype.kind == "f" and f.size and np.all(f == np.round(f))):
            raise TypeError
        f = f.astype(np.int64)
    except (TypeError, ValueError):
        raise ValueError(f"mesh {name}: faces must be an (M, 3) array of vertex indices, got {faces!r}") from None
    if f.size == 0:
        raise ValueError(f"mesh {name}: has no faces")
    if f.ndim != 2 or f.shape[1] != 3:
        raise ValueError(f"mesh {name}: faces must have shape (M, 3), got shape {f.shape}")
    bad = np.flatnonzero(((f < 0) | (f >= len(v))).any(axis=1))
    if bad.size:
        i = int(bad[0])
        raise ValueError(f"mesh {name}: face {i} {f[i].tolist()} indexes a vertex outside 0..{len(v) - 1}")
    nonfinite = ~np.isfinite(v).all(axis=1)
    if nonfinite.any():
        j = int(np.flatnonzero(nonfinite)[0])
        users = np.flatnonzero((f == j).any(axis=1))
        where = f"face {int(users[0])} uses it" if users.size else "no face uses it"
        raise ValueError(f"mesh {name}: vertex {j} is not finite ({v[j].tolist()}); {where}")
    tri = v[f]
    e1, e2, e3 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0], tri[:, 2] - tri[:, 1]
    area2 = np.linalg.norm(np.cross(e1, e2), axis=1)
    longest = np.max([np.einsum("ij,ij->i", e, e) for e in (e1, e2, e3)], axis=0)
    degenerate = area2 <= DEGENERATE_RATIO * longest
    if degenerate.all():
        raise ValueError(f"mesh {name}: every face is degenerate (zero area), face 0 is {f[0].tolist()}")
    if degenerate.any():
        skipped = np.flatnonzero(degenerate)
        listed = ", ".join(str(int(i)) for i in skipped[:8]) + (" ..." if skipped.size > 8 else "")
        warnings.warn(f"mesh {name}: skipping {skipped.size} degenerate face(s) (zero area): {listed}",
                      UserWarning, stacklevel=3)
        f = f[~degenerate]
    return v, np.ascontiguousarray(f), np.flatnonzero(~degenerate)


def rigid_matrix(name: str, matrix: object) -> np.ndarray:
    """``matrix`` as a float64 (4, 4) rigid transform (rotation and translation, last row 0 0 0 1).

    ValueError naming ``name`` and the value for anything else (a scale, a
    shear, a mirror, NaN).
    """
    try:
        m = np.array(matrix, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a 4x4 rigid transform, got {matrix!r}") from None
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise ValueError(f"{name} must be a finite 4x4 matrix, got {matrix!r}")
    rot = m[:3, :3]
    if (not np.allclose(m[3], (0.0, 0.0, 0.0, 1.0), rtol=0.0, atol=_RIGID_TOLERANCE)
            or not np.allclose(rot.T @ rot, np.eye(3), rtol=0.0, atol=_RIGID_TOLERANCE)
            or np.linalg.det(rot) < 0.0):
        raise ValueError(f"{name} must be rigid (a rotation and a translation, no scale or mirror), got {m.tolist()}")
    m[3] = (0.0, 0.0, 0.0, 1.0)
    return m


@dataclass(frozen=True, eq=False)
class Packed:
    """Every placed mesh's arrays side by side, as :func:`ecs_loco.core.mesh.cast.cast_batch` reads them.

    Instance ``k`` is mesh ``ids[k]``; ``flags`` ``(I,)``; ``rot`` ``(I, 3, 3)``
    and ``trans`` ``(I, 3)`` its world transform; ``wlo``/``whi`` ``(I, 3)`` its
    world bounds; ``node0``/``tri0`` ``(I,)`` where its nodes and triangles
    start in the concatenated tree arrays; ``broad`` the plan-view grid over the
    instances' world bounds the queries pick instances by (:mod:`ecs_loco.core.mesh.broad`).
    """

    ids: np.ndarray
    flags: np.ndarray
    rot: np.ndarray
    trans: np.ndarray
    wlo: np.ndarray
    whi: np.ndarray
    node0: np.ndarray
    tri0: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    left: np.ndarray
    start: np.ndarray
    count: np.ndarray
    v0: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    normal: np.ndarray
    face: np.ndarray
    level: np.ndarray
    cover: np.ndarray
    gx0: np.ndarray
    gz0: np.ndarray
    gcell: np.ndarray
    gnx: np.ndarray
    gnz: np.ndarray
    gstart0: np.ndarray
    gstarts: np.ndarray
    gitems: np.ndarray
    gdata: np.ndarray
    plan_grids: tuple[PlanGrid, ...]
    broad: Broad
    #: Facts derived from the trees (e.g. :func:`ecs_loco.core.mesh.steep.steep_nodes`), shared by the
    #: placements :func:`placed` makes of this set (moving a mesh changes no tree).
    cache: dict = field(default_factory=dict)
    #: Facts of this placement (what a flag mask includes, which meshes can enclose a point, the footprint),
    #: derived once per placement: every query asks them again. :func:`placed` starts a fresh one.
    facts: dict = field(default_factory=dict)

    def fact(self, key: tuple, derive: Callable[[], Any]) -> Any:
        """The fact ``key`` of this placement, ``derive()`` the first time it is asked (then kept)."""
        try:
            return self.facts[key]
        except KeyError:
            value = self.facts[key] = derive()
            return value

    def grids(self) -> tuple[np.ndarray, ...]:
        """The plan grids' arrays as :func:`ecs_loco.core.mesh.plan_grid.down_batch` reads them."""
        return self.gx0, self.gz0, self.gcell, self.gnx, self.gnz, self.gstart0, self.gstarts, self.gitems, self.gdata

    def level_only(self, include: int) -> bool:
        """Whether every included mesh is turned about +Y only (its plan grid then answers down casts)."""
        return self.fact(("level", include), lambda: bool(np.all(self.level[(self.flags & include) != 0])))

    def instances(self) -> tuple[np.ndarray, ...]:
        return self.flags, self.rot, self.trans, self.wlo, self.whi, self.node0, self.tri0

    def nodes(self) -> tuple[np.ndarray, ...]:
        return self.lo, self.hi, self.left, self.start, self.count

    def any(self, include: int) -> bool:
        return self.fact(("any", include), lambda: bool(np.any(self.flags & include)))


def pack(meshes: dict[int, MeshRecord], broad_phase: bool = True) -> Packed:
    """The :class:`Packed` arrays of ``meshes`` (by ascending id). ``broad_phase`` False: the queries test every
    instance (:func:`ecs_loco.core.mesh.broad.unbinned`), the reference the grid's answers equal bit for bit."""
    ids = np.array(sorted(meshes), np.int64)
    recs = [meshes[int(i)] for i in ids]
    trees = [r.tree for r in recs]
    sizes = np.array([len(t.left) for t in trees], np.int64)
    tris = np.array([len(t.face) for t in trees], np.int64)
    bounds = [r.world_bounds() for r in recs]
    wlo = np.ascontiguousarray(np.array([b[0] for b in bounds]).reshape(-1, 3))
    whi = np.ascontiguousarray(np.array([b[1] for b in bounds]).reshape(-1, 3))
    moving = np.array([r.moving for r in recs], bool)

    def cat(attr: str, width: int | None) -> np.ndarray:
        parts = [getattr(t, attr) for t in trees]
        if not parts:
            return np.zeros((0, width) if width else 0, np.float64 if width else np.int64)
        return np.ascontiguousarray(np.concatenate(parts))

    return Packed(
        ids=ids,
        flags=np.array([r.flags for r in recs], np.int64),
        rot=np.ascontiguousarray(np.array([r.matrix[:3, :3] for r in recs]).reshape(-1, 3, 3)),
        trans=np.ascontiguousarray(np.array([r.matrix[:3, 3] for r in recs]).reshape(-1, 3)),
        wlo=wlo,
        whi=whi,
        node0=np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64) if len(recs) else np.zeros(0, np.int64),
        tri0=np.concatenate([[0], np.cumsum(tris)[:-1]]).astype(np.int64) if len(recs) else np.zeros(0, np.int64),
        lo=cat("lo", 3), hi=cat("hi", 3), left=cat("left", None), start=cat("start", None),
        count=cat("count", None), v0=cat("v0", 3), e1=cat("e1", 3), e2=cat("e2", 3),
        normal=cat("normal", 3),
        face=(np.ascontiguousarray(np.concatenate([r.rows[r.tree.face] for r in recs])) if recs
              else np.zeros(0, np.int64)),
        level=np.array([abs(r.matrix[1, 1] - 1.0) <= 1e-12 for r in recs], bool),
        cover=np.array([r.grid.covering and r.flags & ~MOVING == WALK_BASE and np.array_equal(r.matrix[:3, :3], np.eye(3))
                        for r in recs], bool),
        **_grids([r.grid for r in recs]),
        plan_grids=tuple(r.grid for r in recs),
        broad=build_broad(wlo, whi, moving) if broad_phase else unbinned(len(recs)),
    )


def placed(P: Packed, mesh_id: int, rec: MeshRecord) -> Packed:
    """``P`` with mesh ``mesh_id``'s placement (flags, transform, world bounds) taken from ``rec``: what
    :func:`pack` would give after moving that one mesh, without joining every mesh's arrays again."""
    k = int(np.searchsorted(P.ids, mesh_id))
    if k >= len(P.ids) or P.ids[k] != mesh_id:
        raise ValueError(f"mesh_id {mesh_id!r} is not packed")
    flags, rot, trans, wlo, whi = P.flags.copy(), P.rot.copy(), P.trans.copy(), P.wlo.copy(), P.whi.copy()
    level, cover = P.level.copy(), P.cover.copy()
    flags[k], rot[k], trans[k] = rec.flags, rec.matrix[:3, :3], rec.matrix[:3, 3]
    wlo[k], whi[k] = rec.world_bounds()
    level[k] = abs(rec.matrix[1, 1] - 1.0) <= 1e-12
    cover[k] = bool(rec.grid.covering and rec.flags & ~MOVING == WALK_BASE
                    and np.array_equal(rec.matrix[:3, :3], np.eye(3)))
    broad = loosened(P.broad, k, wlo, whi)  # a moved mesh is tested by every query: the grid never follows it
    return replace(P, flags=flags, rot=rot, trans=trans, wlo=wlo, whi=whi, level=level, cover=cover, broad=broad,
                   facts={})


def _grids(grids: list[PlanGrid]) -> dict[str, np.ndarray]:
    cells = np.array([len(g.starts) for g in grids], np.int64)
    items = np.array([len(g.items) for g in grids], np.int64)
    start0 = np.concatenate([[0], np.cumsum(cells)[:-1]]).astype(np.int64) if grids else np.zeros(0, np.int64)
    item0 = np.concatenate([[0], np.cumsum(items)[:-1]]).astype(np.int64) if grids else np.zeros(0, np.int64)
    return {
        "gx0": np.array([g.x0 for g in grids], np.float64),
        "gz0": np.array([g.z0 for g in grids], np.float64),
        "gcell": np.array([g.cell for g in grids], np.float64),
        "gnx": np.array([g.nx for g in grids], np.int64),
        "gnz": np.array([g.nz for g in grids], np.int64),
        "gstart0": start0,
        "gstarts": (np.ascontiguousarray(np.concatenate([g.starts + o for g, o in zip(grids, item0)]))
                    if grids else np.zeros(1, np.int64)),
        "gitems": np.ascontiguousarray(np.concatenate([g.items for g in grids])) if grids else np.zeros(0, np.int64),
        "gdata": np.ascontiguousarray(np.concatenate([g.data for g in grids])) if grids else np.zeros((0, 10)),
    }


def make_record(name: str, vertices: object, faces: object, *, climbable: bool, untraversable: bool,
                raised: bool, material: str | None, moving: bool = False) -> MeshRecord:
    """A checked mesh (see :func:`checked_mesh`) with its tree, placed at the identity."""
    v, f, rows = checked_mesh(name, vertices, faces)
    tree = build_tree(v, f)
    grid = build_plan_grid(tree.v0, tree.e1, tree.e2, tree.normal)
    return MeshRecord(name, v, f, tree, rows, grid, climbable, untraversable, raised, material, moving=moving)


def saved_record(m: dict) -> MeshRecord:
    """The record of one mesh as :meth:`ecs_loco.core.mesh.ground.TriangleGround.saved_meshes` describes it
    (its tree built again); ValueError naming the mesh for a bad mesh, matrix, flag or ``rows``."""
    rec = make_record(str(m["name"]), m["vertices"], m["faces"], climbable=checked_flag("climbable", m["climbable"]),
                      untraversable=checked_flag("untraversable", m["untraversable"]),
                      raised=checked_flag("raised", m["raised"]), material=checked_material(m["material"]),
                      moving=checked_flag("moving", m["moving"]))
    rows = np.asarray(m["rows"])
    if (rows.shape != (len(rec.faces),) or len(rec.faces) != len(np.asarray(m["faces"]))
            or rows.dtype.kind not in "iu" or (rows.size and (rows[0] < 0 or np.any(np.diff(rows) <= 0)))):
        raise ValueError(f"mesh {rec.name}: rows must be {len(rec.faces)} ascending face rows >= 0 (one per "
                         f"face, no degenerate face saved), got {m['rows']!r}")
    rec.rows = rows.astype(np.int64)
    rec.matrix = rigid_matrix(f"mesh {rec.name} matrix", m["matrix"])
    return rec
