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
