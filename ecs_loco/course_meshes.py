"""The obstacle course's sections on meshes: a bridge, a moving platform, a tunnel, a wall and a ceiling.

Every piece is sized to the creature, as the heightfield sections are
(:mod:`ecs_loco.course`): lengths in leg reaches ``D``, widths in foot spans
``W``. The floor is one level quad, not climbable; the pieces stand on it:

==========  ======================================================================
section     what it asks
==========  ======================================================================
bridge      a bridge along the path on 25° ramps, its deck's underside 1.2 D up
            (its top see :func:`mesh_plan`): walk over it, turn, and come back
            across the path under its deck
platform    step onto a slab 0.1 D high that glides from side to side (amplitude
            0.3 W, period :data:`PLATFORM_PERIOD_S`), walk across it, step off
tunnel      through a tunnel 2.2 W wide and 3 D long, its roof's underside 1.2 D up
wall        a block 1.5 D high and 2 D deep across the path, climbable: a climber
            walks up it, over its top and down its far side
ceiling     a wall 2 D high with a roof jutting 3 D out of its top over the path,
            climbable: a climber walks up the wall, onto the roof's underside, and
            along it upside down
==========  ======================================================================

The bridge, the platform and the tunnel are not climbable (they ask for
walking); the wall and the ceiling are. A creature that does not climb stops at
the wall: that is the outcome expected of it there (:data:`EXPECTED`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ecs_loco.core.mesh.shapes import box_mesh
from ecs_loco.levels import MeshGround

__all__ = ["MESH_SECTIONS", "CLIMB_SECTIONS", "EXPECTED", "PLATFORM_PERIOD_S", "RAMP_DEG", "ROOF_UNDER_D", "ROOF_TOP_D",
           "MeshPlan", "mesh_plan", "prism_mesh"]

MESH_SECTIONS = ("bridge", "platform", "tunnel", "wall", "ceiling")
#: The sections where climbing decides the outcome.
CLIMB_SECTIONS = ("wall", "ceiling")
#: Outcome expected at a climbing section, by whether the creature climbs (``climb``; None: the simulation
#: has no such parameter, so nothing climbs).
EXPECTED = {
    "wall": {True: "over the wall", False: "stopped at the wall", None: "stopped at the wall"},
    "ceiling": {True: "along the ceiling", False: "stopped at the wall", None: "stopped at the wall"},
}

#: Seconds of one side-to-side glide of the moving platform (there and back).
PLATFORM_PERIOD_S = 6.0
#: Slope of the bridge's ramps (degrees): between the course's two ridges.
RAMP_DEG = 25.0
#: Height of a roof's underside over the floor (the bridge's deck, the tunnel's roof), in leg reaches.
ROOF_UNDER_D = 1.2
#: Height of a roof's top over the creature's ride height, in leg reaches (more than the one reach over the
#: body from which the feet look for their ground).
ROOF_TOP_D = 1.25


@dataclass
class MeshPlan:
    """A mesh section for one creature: its ground, start, how it is driven and how it is judged.

    ``waypoints`` ``(N, 2)`` world x, z for the autopilot, or None: the
    creature is driven straight ahead (``forward = 1``) and judged by
    ``goal``. ``goal``: the judge's test ``(axis, sign, value)``: finished
    once ``sign * body[axis] > sign * value`` with the body's up along
    ``goal_up_sign * +Y`` (0: any). ``moving``: mesh id of the moving
    platform (or None), placed each tick by :meth:`platform_matrix`.
    ``wall_z``: the south face of a climbing section's wall; ``wall_top``
    its height (m).
    """

    ground: MeshGround
    start: tuple[float, float, float]
    path_m: float
    waypoints: np.ndarray | None = None
    goal: tuple[int, float, float] | None = None
    goal_up_sign: float = 0.0
    moving: int | None = None
    amplitude: float = 0.0
    wall_z: float | None = None
    wall_top: float = 0.0
    extra: dict | None = None

    def platform_matrix(self, t: float) -> np.ndarray:
        """The moving platform's world transform (4x4) at time ``t`` (s): a glide along x."""
        m = np.eye(4)
        m[0, 3] = self.amplitude * math.sin(2.0 * math.pi * t / PLATFORM_PERIOD_S)
        return m


def prism_mesh(top_zy: np.ndarray, bottom_zy: np.ndarray, x0: float, x1: float) -> tuple[np.ndarray, np.ndarray]:
    """A slab between the polylines ``top_zy`` and ``bottom_zy`` ``(K, 2)`` in the (z, y) plane (z ascending,
    the bottom under the top at each corner), extruded along x from ``x0`` to ``x1``: a ramp, a deck, an arch.

    Returns ``(vertices (4K, 3), faces (8K - 4, 3))``, counter-clockwise seen
    from outside. ValueError for mismatched or too short polylines, z not
    ascending, a bottom not under its top, or ``x1 <= x0``.
    """
    top, bot = np.asarray(top_zy, np.float64), np.asarray(bottom_zy, np.float64)
    if top.ndim != 2 or top.shape[1] != 2 or top.shape != bot.shape or len(top) < 2:
        raise ValueError(f"top_zy and bottom_zy must both be (K, 2) with K >= 2, got shapes {top.shape}, {bot.shape}")
    if np.any(np.diff(top[:, 0]) <= 0.0) or np.any(np.diff(bot[:, 0]) <= 0.0) or np.any(bot[:, 1] >= top[:, 1]):
        raise ValueError(f"the polylines must ascend in z with the bottom under the top, got {top.tolist()}, "
                         f"{bot.tolist()}")
    if not x1 > x0:
        raise ValueError(f"x1 must be greater than x0, got x0={x0!r}, x1={x1!r}")
    k = len(top)
    # Corner rows: top at x0, top at x1, bottom at x0, bottom at x1.
    v = np.concatenate([np.column_stack([np.full(k, x), c[:, 1], c[:, 0]])
                        for c, x in ((top, x0), (top, x1), (bot, x0), (bot, x1))])
    T0, T1, B0, B1 = 0, k, 2 * k, 3 * k
    faces: list[tuple[int, int, int]] = []
    out: list[tuple[float, float, float]] = []  # a direction each face must face (outwards)

    def quad(a: int, b: int, c: int, d: int, outwards: tuple[float, float, float]) -> None:
        faces.extend([(a, b, c), (a, c, d)])
        out.extend([outwards, outwards])

    for i in range(k - 1):
        j = i + 1
        quad(T0 + i, T1 + i, T1 + j, T0 + j, (0.0, 1.0, 0.0))
        quad(B0 + i, B1 + i, B1 + j, B0 + j, (0.0, -1.0, 0.0))
        quad(T0 + i, T0 + j, B0 + j, B0 + i, (-1.0, 0.0, 0.0))
        quad(T1 + i, T1 + j, B1 + j, B1 + i, (1.0, 0.0, 0.0))
    e = k - 1
    quad(T0, T1, B1, B0, (0.0, 0.0, -1.0))
    quad(T0 + e, T1 + e, B1 + e, B0 + e, (0.0, 0.0, 1.0))
    f = np.array(faces, np.int64)
    tri = v[f]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    inward = np.einsum("ij,ij->i", n, np.array(out)) < 0.0
    f[inward] = f[inward][:, ::-1]
    return v, f


def _floor(half: float) -> MeshGround:
    v = np.array([[-half, 0.0, -half], [half, 0.0, -half], [half, 0.0, half], [-half, 0.0, half]])
    return MeshGround(v, [[0, 2, 1], [0, 3, 2]], climbable=False)


def _box(ground: MeshGround, lo: tuple[float, float, float], hi: tuple[float, float, float], **flags) -> int:
    lo_a, hi_a = np.asarray(lo, float), np.asarray(hi, float)
    return ground.add_mesh(*box_mesh(0.5 * (lo_a + hi_a), hi_a - lo_a, 0.0), **flags)


def mesh_plan(name: str, reach: float, span: float, length: float, ride: float, margin: float,
              path: float) -> MeshPlan:
    """The mesh section ``name`` for a creature of leg reach ``reach``, foot span ``span``, body length
    ``length`` and ride height ``ride`` (m); ``margin`` (m) of floor round everything; ``path`` the
    heightfield sections' walk (m).

    A roof over the path (the bridge's deck, the tunnel's roof) has its top
    :data:`ROOF_TOP_D` leg reaches above the creature's ride height: the
    feet look for their ground from a leg's reach over the body, so a roof
    top lower than that would be taken for ground. ValueError for an
    unknown name.
    """
    if name not in MESH_SECTIONS:
        raise ValueError(f"unknown mesh section {name!r}; mesh sections: {', '.join(MESH_SECTIONS)}")
    D, W = reach, span
    z_start = -0.5 * path
    thick = 0.1 * D
    raised = {"raised": True, "climbable": False}
    base = {"raised": False, "climbable": False}
    under = ROOF_UNDER_D * D
    roof = ride + ROOF_TOP_D * D
    if name == "bridge":
        top = roof
        thick = roof - under
        ramp = top / math.tan(math.radians(RAMP_DEG))
        deck = W + 2.0 * D
        half_x = 0.5 * (1.5 * W + D)
        foot = 0.5 * deck + ramp
        z0 = -(foot + D + 0.5 * length)
        north = foot + D + 0.5 * length
        side = half_x + W + D
        ground = _floor(2.0 * (north + side + margin))
        zs = np.array([-foot, -0.5 * deck, 0.5 * deck, foot])
        upper = np.column_stack([zs, [0.0, top, top, 0.0]])
        lower = np.column_stack([zs, [-thick, under, under, -thick]])
        ground.add_mesh(*prism_mesh(upper, lower, -half_x, half_x), **base)
        way = np.array([[0.0, north], [side, north], [side, 0.0], [-side, 0.0]])
        return MeshPlan(ground, (0.0, z0, 0.0), (north - z0) + side + north + 2.0 * side, waypoints=way,
                        extra={"deck_m": top, "under_m": under})
    if name == "platform":
        rise = 0.1 * D
        amp = 0.3 * W
        deep = 2.5 * D + length
        wide = 3.0 * W + 2.0 * D + 2.0 * amp
        ground = _floor(max(path, wide) + margin)
        pad = _box(ground, (-0.5 * wide, 0.0, -0.5 * deep), (0.5 * wide, rise, 0.5 * deep), moving=True, **raised)
        return MeshPlan(ground, (0.0, z_start, 0.0), path, waypoints=np.array([[0.0, 0.5 * path]]), moving=pad,
                        amplitude=amp, extra={"rise_m": rise, "amplitude_m": amp})
    if name == "tunnel":
        C = 2.2 * W
        th = 0.2 * D
        run = 3.0 * D
        ground = _floor(path + margin)
        for s in (-1.0, 1.0):
            x_in, x_out = s * 0.5 * C, s * (0.5 * C + th)
            _box(ground, (min(x_in, x_out), 0.0, -0.5 * run), (max(x_in, x_out), under, 0.5 * run),
                 untraversable=True, climbable=False)
        _box(ground, (-0.5 * C - th, under, -0.5 * run), (0.5 * C + th, roof, 0.5 * run), **raised)
        return MeshPlan(ground, (0.0, z_start, 0.0), path, waypoints=np.array([[0.0, 0.5 * path]]),
                        extra={"width_m": C, "under_m": under})
    wide = 3.0 * W + 2.0 * D
    ground = _floor(path + wide + margin)
    climbable = {"raised": True, "climbable": True}
    if name == "wall":
        high, deep = 1.5 * D, 2.0 * D
        zw = 0.0
        _box(ground, (-0.5 * wide, 0.0, zw), (0.5 * wide, high, zw + deep), **climbable)
        end = zw + deep + 1.5 * D
        return MeshPlan(ground, (0.0, z_start, 0.0), (end - z_start) + 2.0 * high, goal=(2, 1.0, end),
                        goal_up_sign=1.0, wall_z=zw, wall_top=high, extra={"height_m": high})
    # ceiling
    high, jut, deep = 2.0 * D, 3.0 * D, 2.0 * D
    zw = 0.5 * path
    _box(ground, (-0.5 * wide, 0.0, zw), (0.5 * wide, high, zw + deep), **climbable)
    _box(ground, (-0.5 * wide, high, zw - jut), (0.5 * wide, high + thick, zw + deep), **climbable)
    end = zw - 0.6 * jut
    return MeshPlan(ground, (0.0, z_start, 0.0), (zw - z_start) + high + (zw - end), goal=(2, -1.0, end),
                    goal_up_sign=-1.0, wall_z=zw, wall_top=high, extra={"height_m": high, "overhang_m": jut})
