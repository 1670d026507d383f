"""Where a foot may stand: walkable ground that is not too steep.

Batch contract: ``x``, ``z`` broadcast; results have their shape.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit
from ecs_loco.core.reach import max_fraction_within

if TYPE_CHECKING:
    from ecs_loco.core.ground import Ground

#: Ground steeper than this is a face, not a foothold (degrees from level; the default of
#: ``max_slope_deg``, the ``FootingTuning`` field in ``ecs_loco.systems.tuning``).
MAX_FOOTHOLD_SLOPE_DEG = 55.0


@functools.lru_cache(maxsize=8)
def min_normal_y(max_slope_deg: float) -> float:
    """The up component of the normal of ground ``max_slope_deg`` degrees steep (remembered)."""
    return float(np.cos(np.radians(max_slope_deg)))


def foothold(terrain: Ground, x: npt.ArrayLike, z: npt.ArrayLike, *, max_slope_deg: float = MAX_FOOTHOLD_SLOPE_DEG,
             below: npt.ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(height, ok)``: walkable ground height at (x, z) and whether a foot may stand there.

    ``ok`` is False off the terrain and where the heightfield is steeper than
    ``max_slope_deg`` (walkable box tops and rock caps count as level).
    ``below`` (m, broadcasting) is the ground query's hint (:class:`Ground`):
    the ground at or under that height.
    """
    y, hit, field, normal = terrain.ground_and_field(x, z, below=below)
    on_field = np.abs(y - field) < 1e-9
    steep = normal[..., 1] < min_normal_y(max_slope_deg)
    return y, hit & ~(on_field & steep)


def foothold_with_normal(terrain: Ground, x: npt.ArrayLike, z: npt.ArrayLike, *, max_slope_deg: float = MAX_FOOTHOLD_SLOPE_DEG,
                         below: npt.ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(height, ok, normal_y)``: :func:`foothold` plus the up component of the ground's normal there.

    ``normal_y`` is the heightfield normal's Y where the foot stands on the
    field and 1 on a walkable box top or rock cap (counted as level), so a
    caller can score the slope without a second ground query. ``below`` as in :func:`foothold`.
    """
    y, hit, field, normal = terrain.ground_and_field(x, z, below=below)
    on_field = np.abs(y - field) < 1e-9
    ny = np.where(on_field, normal[..., 1], 1.0)
    return y, hit & ~(on_field & (normal[..., 1] < min_normal_y(max_slope_deg))), ny


def turned(points: npt.ArrayLike, pivot: npt.ArrayLike, angle: npt.ArrayLike) -> np.ndarray:
    """Points ``(..., 3)`` turned about the vertical axis through ``pivot`` ``(..., 3)`` by ``angle`` ``(...)`` rad.

    The body's convention (``frames.body_rotation``): a positive angle turns
    +Z toward +X, the way a positive yaw faces the body. Heights are kept.
    """
    p = np.asarray(points, np.float64)
    q = np.asarray(pivot, np.float64)
    c, s = np.cos(angle), np.sin(angle)
    dx, dz = p[..., 0] - q[..., 0], p[..., 2] - q[..., 2]
    out = np.array(p)
    # Written as a change of the point, so no turn leaves it exactly where it was.
    out[..., 0] += (c - 1.0) * dx + s * dz
    out[..., 2] += (c - 1.0) * dz - s * dx
    return out


@jit.twinned
def rest_targets(position: np.ndarray, cos_yaw: np.ndarray, sin_yaw: np.ndarray, limb_body: np.ndarray,
                 rest_offset: np.ndarray, displacement: np.ndarray, height: np.ndarray) -> np.ndarray:
    """``(L, 3)`` each limb's target before its lead: its body's ``position`` ``(B, 3)`` plus its ``rest_offset``
    and gait ``displacement`` ``(L, 3)`` (body frame) turned by the body's yaw (``cos_yaw``, ``sin_yaw`` ``(B,)``),
    on the ground plane, at ``height`` ``(L,)``."""
    c, s = cos_yaw[limb_body], sin_yaw[limb_body]
    off = rest_offset + displacement
    x0 = position[limb_body, 0] + c * off[:, 0] + s * off[:, 2]
    z0 = position[limb_body, 2] - s * off[:, 0] + c * off[:, 2]
    return np.stack([x0, height, z0], axis=-1)


#: A body asked for less speed than this (m/s) leads its targets by nothing (a round-off guard).
LEAD_SPEED_FLOOR = 1e-9


@jit.twinned
def walk_leads(velocity: np.ndarray, speed_scale: np.ndarray, movement_speed: np.ndarray, weight: np.ndarray,
               sprint: np.ndarray, sprint_multiplier: np.ndarray, step_size: np.ndarray,
               limb_body: np.ndarray) -> np.ndarray:
    """``(L, 3)`` each limb's walk lead: half its body's ``step_size`` ``(B,)`` m in the direction of travel, in
    proportion to the ground speed (``velocity`` ``(B, 3)`` m/s times this tick's ``speed_scale`` ``(B,)``) over
    the full speed (``movement_speed / weight``, times ``sprint_multiplier`` where ``sprint``, ``(B,)``); none for
    a body whose full speed is at most :data:`LEAD_SPEED_FLOOR`. ``weight`` must be positive."""
    full = movement_speed / weight * np.where(sprint, sprint_multiplier, 1.0)
    moved = velocity * speed_scale[:, None]
    lead = moved / np.maximum(full, LEAD_SPEED_FLOOR)[:, None] * (0.5 * step_size)[:, None]
    return np.where((full > LEAD_SPEED_FLOOR)[:, None], lead, 0.0)[limb_body]


@jit.twinned
def fade_stagger(base: np.ndarray, fade: np.ndarray, cos_yaw: np.ndarray, sin_yaw: np.ndarray,
                 limb_body: np.ndarray, displacement: np.ndarray) -> np.ndarray:
    """Targets ``base`` ``(L, 3)`` less ``fade`` ``(L,)`` of their gait ``displacement`` ``(L, 3)`` (body frame,
    turned by the body's yaw, ``cos_yaw``, ``sin_yaw`` ``(B,)``) on the ground plane; ``base`` is changed in place
    and returned."""
    c, s = cos_yaw[limb_body], sin_yaw[limb_body]
    d = displacement
    base[:, 0] -= fade * (c * d[:, 0] + s * d[:, 2])
    base[:, 2] -= fade * (-s * d[:, 0] + c * d[:, 2])
    return base


@jit.twinned
def led_targets(base: np.ndarray, lead: np.ndarray, hips: np.ndarray, radius: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(x, z)`` ``(L,)``: targets ``base`` ``(L, 3)`` moved along ``lead`` ``(L, 3)`` as far as keeps them within
    ``radius`` ``(L,)`` of the ``hips`` (:func:`ecs_loco.core.reach.max_fraction_within`)."""
    k = max_fraction_within(base, base + lead, hips, radius)
    return base[:, 0] + k * lead[:, 0], base[:, 2] + k * lead[:, 2]


def swept(velocity: npt.ArrayLike, angle: npt.ArrayLike, duration: npt.ArrayLike) -> np.ndarray:
    """Ground-plane travel ``(..., 3)`` of a body moving at ``velocity`` ``(..., 3)`` while it turns by ``angle``.

    The body's velocity turns with its heading, so over ``duration`` ``(...)``
    it runs along a circular arc: the chord is the velocity times the
    duration, turned by half the angle and shortened by ``sin(a/2)/(a/2)``.
    With no turn it is ``velocity * duration`` exactly.
    """
    v = np.asarray(velocity, np.float64)
    half = 0.5 * np.asarray(angle, np.float64)
    k = np.sinc(half / np.pi) * np.asarray(duration, np.float64)
    c, s = np.cos(half), np.sin(half)
    out = np.zeros(np.broadcast_shapes(v.shape, np.shape(half) + (3,)))
    out[..., 0] = k * (c * v[..., 0] + s * v[..., 2])
    out[..., 2] = k * (-s * v[..., 0] + c * v[..., 2])
    return out


#: Straight pieces a swing is split into when it is checked against untraversable obstacles
#: (the default of ``FootingTuning.swing_pieces``).
SWING_PIECES = 8
#: Lifts tried for a swing blocked at its own: this fraction of the way from it to the highest allowed
#: (the default of ``FootingTuning.swing_raises``).
SWING_RAISES = (0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0)


def swing_over_walls(terrain: Ground, lift_off: npt.ArrayLike, dest: npt.ArrayLike, height: npt.ArrayLike,
                     max_height: np.ndarray, *, pieces: int = SWING_PIECES,
                     raises: tuple[float, ...] = SWING_RAISES) -> tuple[np.ndarray, np.ndarray]:
    """``(height, clear)`` ``(n,)``: the lowest tried arc lift at which each swing misses every untraversable obstacle.

    A swing ``lift_off -> dest`` ``(n, 3)`` follows the step arc
    (``arc.arc_point``) with lift ``height`` ``(n,)``; it is split into
    ``pieces`` straight pieces and tested with ``segment_blocked`` at the
    lifts ``raises`` of the way from ``height`` to ``max_height`` ``(n,)``.
    ``clear`` is False where even the highest is blocked (a trunk too tall to
    step over), and ``height`` is then the input. Only swings whose plan-view
    box meets an untraversable obstacle are sampled.
    """
    lift_off = np.asarray(lift_off, np.float64)
    dest = np.asarray(dest, np.float64)
    h0 = np.asarray(height, np.float64)
    out, clear = np.array(h0), np.ones(len(h0), bool)
    lo, hi = np.minimum(lift_off, dest), np.maximum(lift_off, dest)
    _, wall = terrain.obstacles_meeting(lo[:, 0], hi[:, 0], lo[:, 2], hi[:, 2])
    rows = np.flatnonzero(wall)
    if not len(rows):
        return out, clear
    a, b = lift_off[rows], dest[rows]
    lifts = h0[rows, None] + (np.maximum(max_height[rows], h0[rows]) - h0[rows])[:, None] * np.asarray(raises)
    s = np.linspace(0.0, 1.0, pieces + 1)
    pts = a[:, None, None, :] + (b - a)[:, None, None, :] * s[None, None, :, None]
    pts = np.repeat(pts, len(raises), axis=1)
    pts[..., 1] += 4.0 * lifts[:, :, None] * (s * (1.0 - s))[None, None, :]
    blocked = terrain.segment_blocked(pts[:, :, :-1], pts[:, :, 1:]).any(axis=2)
    free = ~blocked
    first = np.argmax(free, axis=1)
    ok = free[np.arange(len(rows)), first]
    out[rows] = np.where(ok, lifts[np.arange(len(rows)), first], h0[rows])
    clear[rows] = ok
    return out, clear
