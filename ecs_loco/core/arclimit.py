"""Directional limits on the awareness circle (thesis §3.6.3).

Directions are body-relative angles measured on the ground plane from +Z
(forward) toward +X (left), in radians; sample ``k`` of ``K`` looks along
``2·pi·k/K``. A direction of motion is refused when it lies within the
half-width of any blocked sample, with wrap-around.
Batch contract: masks ``(..., K)``, angles ``(...)``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.core.frames import wrap_angle
from ecs_loco.core.vec import any_set, dot, norm

#: Arcs closer than this (radians) count as touching, so round-off does not split them.
MERGE_EPS = 1e-9


def sample_angles(k: int) -> np.ndarray:
    """``(k,)`` body-frame sample angles ``2·pi·i/k``."""
    return 2.0 * np.pi * np.arange(k) / k


def direction_blocked(blocked: npt.ArrayLike, angle: npt.ArrayLike, half_width: npt.ArrayLike) -> np.ndarray:
    """True where ``angle`` ``(...)`` falls inside a blocked arc of ``blocked`` ``(..., K)``."""
    blocked = np.asarray(blocked, bool)
    k = blocked.shape[-1]
    diff = np.abs(wrap_angle(np.asarray(angle, np.float64)[..., None] - sample_angles(k)))
    return np.any(blocked & (diff <= np.asarray(half_width, np.float64)[..., None]), axis=-1)


def nearest_blocked_angle(blocked: npt.ArrayLike, angle: npt.ArrayLike) -> np.ndarray:
    """Angle of the blocked sample nearest ``angle`` (``angle`` itself where none is blocked)."""
    blocked = np.asarray(blocked, bool)
    k = blocked.shape[-1]
    angle = np.asarray(angle, np.float64)
    diff = np.abs(wrap_angle(angle[..., None] - sample_angles(k)))
    diff = np.where(blocked, diff, np.inf)
    idx = np.argmin(diff, axis=-1)
    found = np.isfinite(np.take_along_axis(diff, idx[..., None], -1)[..., 0])
    return np.where(found, sample_angles(k)[idx], angle)


def blocked_arcs(blocked: npt.ArrayLike, half_width: float) -> list[tuple[float, float]]:
    """The union of the blocked arcs of one mask ``(K,)``, as ``(start, end)`` radians.

    Each blocked sample at angle ``a`` contributes ``[a − w, a + w]``. Arcs are
    returned sorted, with ``start`` in [-pi, pi) and ``end > start``; an arc that
    crosses the seam at ±pi has ``end > pi``. When the arcs cover the whole
    circle the result is ``[(-pi, pi)]``.
    """
    blocked = np.asarray(blocked, bool)
    k = blocked.shape[-1]
    if not blocked.any():
        return []
    w = float(half_width)
    if w >= np.pi:
        return [(-np.pi, np.pi)]
    centres = sample_angles(k)[blocked]
    merged: list[list[float]] = []
    for a in np.sort(wrap_angle(centres - w)):
        b = a + 2 * w
        if merged and a <= merged[-1][1] + MERGE_EPS:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([float(a), float(b)])
    # The last arc may run past pi and swallow arcs that start just after -pi.
    while len(merged) > 1 and merged[0][0] + 2 * np.pi <= merged[-1][1] + MERGE_EPS:
        first = merged.pop(0)
        merged[-1][1] = max(merged[-1][1], first[1] + 2 * np.pi)
    if merged[-1][1] - merged[-1][0] >= 2 * np.pi - MERGE_EPS:
        return [(-np.pi, np.pi)]
    return [(a, b) for a, b in merged]


def slide_off_blocked(blocked: np.ndarray, local: np.ndarray, moving: np.ndarray,
                      half_width_deg: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The asked motion with the part pointing into a blocked arc removed, and which bodies were hit.

    ``blocked`` ``(B, K)`` the awareness circles' blocked samples, ``local`` ``(B, 3)`` the asked
    velocities in the yaw-only body frame (+Z forward, +X left), ``moving`` ``(B,)`` the bodies asked to
    move, ``half_width_deg`` ``(B,)`` each sample's half-width in degrees. A moving body whose direction
    falls in a blocked arc (``hit`` ``(B,)``) keeps the part of its motion along the nearest blocked
    sample's wall, so it slides along a wall or a cliff edge instead of stopping dead; where that slide
    is also blocked, or next to nothing, it stops. Returns ``(local (B, 3), hit (B,))``; ``local`` is
    the given array where nothing is blocked.
    """
    B = len(local)
    hit = np.zeros(B, bool)
    if not any_set(blocked):
        return local, hit
    blocked = np.asarray(blocked, bool)
    samples = sample_angles(blocked.shape[-1])
    half = np.radians(half_width_deg)
    angle = np.arctan2(local[:, 0], local[:, 2])
    # direction_blocked's and nearest_blocked_angle's offsets from every sample, taken once for both
    diff = np.abs(wrap_angle(angle[:, None] - samples))
    hit = moving & np.any(blocked & (diff <= np.asarray(half, np.float64)[:, None]), axis=-1)
    if any_set(hit):
        diff = np.where(blocked, diff, np.inf)
        idx = np.argmin(diff, axis=-1)
        wall = np.where(np.isfinite(diff[np.arange(B), idx]), samples[idx], angle)
        n = np.stack([np.sin(wall), np.zeros(B), np.cos(wall)], axis=-1)
        into = np.maximum(dot(local, n), 0.0)
        slid = local - into[:, None] * n
        slid_angle = np.arctan2(slid[:, 0], slid[:, 2])
        slid_ok = (norm(slid) > 1e-6) & ~direction_blocked(blocked, slid_angle, half)
        local = np.where(hit[:, None], np.where(slid_ok[:, None], slid, 0.0), local)
    return local, hit
