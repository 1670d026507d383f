"""The ground protocol: every question the systems and the facade ask the ground.

:class:`Ground` is what :class:`ecs_loco.Simulation` (and
:class:`ecs_loco.systems.resources.LocomotionWorld`) accept as the ground.
:class:`ecs_loco.core.terrain.Terrain` (a heightfield with boxes and spheres)
implements it; so may a game's own class (a level made of meshes, a ground
streamed in tiles) without deriving from anything: a class that defines these
methods is a ground. The systems call nothing else on it, and no system has a
faster path for one kind of ground.

Conventions (the package's): world frame, right-handed, +Y up, metres. The
ground is looked at in *plan view*: a query point is ``(x, z)``, and "under"
and "over" mean along -Y and +Y.

Batch contract, the same for every member: coordinate arguments ``x``, ``z``
(and rectangle sides ``xmin`` ... ``zmax``) are array-likes of float that
broadcast against each other, and results have their broadcast shape (a
Python float gives a 0-d array); points and segment ends are ``(..., 3)``
arrays whose leading shapes broadcast, and results have the broadcast leading
shape; vectors come back as ``shape + (3,)``. Empty batches give empty
results. A member raises ``ValueError`` (naming the argument) for arguments
that are not numeric or do not broadcast, and nothing else: finite input
never raises, and non-finite input is not rejected (a NaN coordinate gives a
NaN height and False for every boolean answer). Answers are deterministic: the
same question gives the same bits. The ground may change between ticks (an
obstacle added), never during one. ``Simulation.snapshot`` deep-copies it
(:func:`copy.deepcopy` must work on it).

Walkable ground: the surface a foot may stand on and a body rides over. The
*ground* at ``(x, z)`` is the highest walkable surface over that point seen
from above (the heightfield, or a walkable obstacle's top face or upper cap
above it). The *base surface* is the ground without the walkable parts
raised on it (for :class:`Terrain`, the heightfield); a foothold on the base
surface is judged by its slope, a foothold on a raised walkable top counts as
level. A ground with no such distinction returns the ground itself as its
base surface. Untraversable parts (walls, trunks) are not ground; they only
block segments.

Casting from the body: the plan-view queries (:meth:`Ground.height_at`,
:meth:`Ground.normal_at`, :meth:`Ground.ground_at`,
:meth:`Ground.ground_and_field`) take a keyword ``below`` (m, broadcasting
with ``x`` and ``z``, default None). With it, a ground that has surfaces
over one another (a bridge, a cave) answers with the surfaces at or under
that height only, as a cast down from there would find them; callers pass
the height of the body asking (plus a margin), so a bridge overhead never
captures a foot. A ground with one surface over each point (a heightfield
with obstacles on it, :class:`Terrain`) may ignore it and answer as seen from
the sky; ``below=None`` is always the view from the sky.

Moving surfaces (optional members, not part of :data:`GROUND_MEMBERS`): a
ground whose surfaces move between ticks may also define
``surface_under(points (n, 3)) -> (surface (n,) int, local (n, 3))``, the
surface each point rests on (-1 for none) and the point in that surface's
frame, and ``surface_points(surface, local) -> (n, 3)``, where those points
are now (NaN for a surface gone). The simulation then carries planted feet
with their surface (:mod:`ecs_loco.riding`); a ground without them never
moves.

Screening circles (optional member): ``circles_to_probe(position (B, 3),
radius (B,), margin, limit (B,)) -> (needs (B,) bool, count) | None``, where
``needs`` is True exactly where :meth:`Ground.ground_range_bound` of the
square of half side ``radius + margin`` about ``position`` is not at most
``limit``, or where :meth:`Ground.obstacles_meeting` finds a wall's box
meeting that square, asked in one pass; None where the ground leaves those
questions to the caller (:class:`Terrain` answers on bare ground only).

A bare heightfield (optional member): ``bare_heightfield() -> (field, footprint) | None``,
where the walkable ground is a :class:`ecs_loco.core.heightfield.Heightfield` alone: every
:meth:`Ground.ground_at` and :meth:`Ground.ground_and_field` is the field's bilinear height
(and its exact patch normal), with ``hit`` True exactly inside the closed ``footprint``
``(xmin, xmax, zmin, zmax)``. Anchoring's and Gait's compiled passes then read the grid themselves
(:mod:`ecs_loco.core.compiled.anchor`, :mod:`ecs_loco.core.compiled.gait_ride`); None, or no such member, keeps
every ground query on the ground's own methods (:class:`Terrain` answers None while it has
a walkable obstacle).

Materials (optional member): ``material_at(points (..., 3)) -> (...)``
object array of the material name of the surface under each point (None
for none); footstep events carry it. A ground without it names no materials.
"""

from __future__ import annotations

from typing import Protocol, cast, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["Ground", "GROUND_MEMBERS", "missing_members", "require_ground"]


@runtime_checkable
class Ground(Protocol):
    """The ground as the locomotion systems see it (see the module docstring for the conventions)."""

    def footprint(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, zmin, zmax)`` in metres: a plan-view rectangle holding all the ground.

        Outside it :meth:`ground_at` never hits; inside it may still miss
        (a hole). Used to say where a creature could be placed.
        """
        ...

    def height_at(self, x: ArrayLike, z: ArrayLike, *, below: ArrayLike | None = None) -> np.ndarray:
        """Height (m) of the base surface at ``(x, z)`` (at or under ``below``), finite for every finite input.

        Where there is no base surface (beyond the footprint, over a hole) the
        answer continues the nearest one (:class:`Terrain` clamps to its edge,
        a plateau), so a caller that needs a number everywhere (the height
        change of a teleport, a baked clip's origin, drawing) always gets one.
        """
        ...

    def normal_at(self, x: ArrayLike, z: ArrayLike, *, below: ArrayLike | None = None) -> np.ndarray:
        """Unit upward normal (``y > 0``) of the surface :meth:`height_at` describes, shape ``broadcast + (3,)``."""
        ...

    def ground_at(self, x: ArrayLike, z: ArrayLike, *, below: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
        """``(height, hit)``: the walkable ground under ``(x, z)`` and whether there is any.

        ``height`` (m) is the highest walkable surface over the point (at or
        under ``below`` when given: see the module docstring). ``hit``
        (bool) is False where there is no ground (outside the footprint, over
        a hole); ``height`` is then still finite for finite input (a stand-in,
        such as :meth:`height_at`'s) but is no ground: callers never stand on it.
        """
        ...

    def ground_and_field(
        self, x: ArrayLike, z: ArrayLike, *, below: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(ground, hit, field_height, field_normal)``: :meth:`ground_at`, :meth:`height_at` and
        :meth:`normal_at` of the same points (and ``below``) in one call, each equal to the separate answer.

        A foothold test needs all three: where ``|ground - field_height| <
        1e-9`` the foot stands on the base surface and ``field_normal`` says
        how steep it is; elsewhere it stands on a raised walkable top, which
        counts as level. ``field_normal`` has shape ``broadcast + (3,)``.
        """
        ...

    def ground_range_bound(self, xmin: ArrayLike, xmax: ArrayLike, zmin: ArrayLike, zmax: ArrayLike) -> np.ndarray:
        """An upper bound (m) on highest minus lowest :meth:`ground_at` inside each closed plan-view rectangle.

        Finite only where every point of the rectangle has ground (``hit``);
        ``inf`` elsewhere, and ``inf`` is always a correct answer (the caller
        then samples the ground itself). Lets a system skip sampling where
        nothing can be steep enough to matter.
        """
        ...

    def obstacles_meeting(
        self, xmin: ArrayLike, xmax: ArrayLike, zmin: ArrayLike, zmax: ArrayLike
    ) -> tuple[np.ndarray, np.ndarray]:
        """``(walkable_top, wall)`` of each plan-view rectangle: what may stand inside it.

        ``walkable_top`` (m): an upper bound on the raised walkable surfaces
        over the rectangle, ``-inf`` where there are none. ``wall`` (bool):
        where it is False, :meth:`segment_blocked` is False for every segment
        whose plan-view bounding box lies inside the rectangle. Both may be
        conservative (``+inf``, True): the caller then asks the exact question.
        """
        ...

    def can_block(self) -> bool:
        """Whether any segment could be blocked.

        False promises that :meth:`segment_blocked` is all False and
        :meth:`obstacles_meeting`'s ``wall`` all False, so callers skip those
        queries; True is always a correct answer.
        """
        ...

    def segment_blocked(self, a: ArrayLike, b: ArrayLike) -> np.ndarray:
        """Whether each straight segment ``a -> b`` (``(..., 3)``, metres) touches an untraversable part.

        Untraversable parts are closed (grazing a face counts). A zero-length
        segment is blocked when its point is inside or on one. Walkable parts
        and the base surface never block. The result has the broadcast
        leading shape.
        """
        ...


#: The names of :class:`Ground`'s members, in the order they are declared.
GROUND_MEMBERS: tuple[str, ...] = tuple(
    name for name, value in vars(Ground).items() if not name.startswith("_") and callable(value)
)


def missing_members(value: object) -> list[str]:
    """The :data:`GROUND_MEMBERS` that ``value`` lacks or holds as something not callable."""
    return [name for name in GROUND_MEMBERS if not callable(getattr(value, name, None))]


def require_ground(name: str, value: object) -> Ground:
    """``value`` if it implements :class:`Ground`; else TypeError naming ``name``, its type and the missing members."""
    missing = missing_members(value)
    if missing:
        listed = ", ".join(f"{m}()" for m in missing)
        raise TypeError(
            f"{name} must implement ecs_loco.Ground (an ecs_loco.Terrain, or an object with its methods); "
            f"{type(value).__name__} lacks {listed}"
        )
    return cast(Ground, value)
