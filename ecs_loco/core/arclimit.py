"""Directional limits on the awareness circle (thesis §3.6.3).

Directions are body-relative angles measured on the ground plane from +Z
(forward) toward +X (left), in radians; sample ``k`` of ``K`` looks along
``2·pi·k/K``. A direction of motion is refused when it lies within the
half-width of any blocked sample, with wrap-around.
Batch contract: masks ``(..., K)``, angles ``(...)``.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.frames import wrap_angle


def sample_angles(k: int) -> np.ndarray:
    """``(k,)`` body-frame sample angles ``2·pi·i/k``."""
    return 2.0 * np.pi * np.arange(k) / k


def direction_blocked(blocked, angle, half_width) -> np.ndarray:
    """True where ``angle`` ``(...)`` falls inside a blocked arc of ``blocked`` ``(..., K)``."""
    blocked = np.asarray(blocked, bool)
    k = blocked.shape[-1]
    diff = np.abs(wrap_angle(np.asarray(angle, np.float64)[..., None] - sample_angles(k)))
    return np.any(blocked & (diff <= np.asarray(half_width, np.float64)[..., None]), axis=-1)


def nearest_blocked_angle(blocked, angle) -> np.ndarray:
    """Angle of the blocked sample nearest ``angle`` (``angle`` itself where none is blocked)."""
    blocked = np.asarray(blocked, bool)
    k = blocked.shape[-1]
    angle = np.asarray(angle, np.float64)
    diff = np.abs(wrap_angle(angle[..., None] - sample_angles(k)))
    diff = np.where(blocked, diff, np.inf)
    idx = np.argmin(diff, axis=-1)
    found = np.isfinite(np.take_along_axis(diff, idx[..., None], -1)[..., 0])
    return np.where(found, sample_angles(k)[idx], angle)


def blocked_arcs(blocked, half_width: float) -> list[tuple[float, float]]:
    """Merged blocked arcs of one mask ``(K,)`` as ``(start, end)`` radians.

    Each blocked sample contributes ``[a − w, a + w]``; overlapping arcs merge
    and arcs are reported with ``start`` in [-pi, pi) and ``end > start``
    (``end`` may exceed pi when an arc wraps). The whole circle is ``(-pi, pi)``.
    """
    blocked = np.asarray(blocked, bool)
    k = blocked.shape[-1]
    if not blocked.any():
        return []
    step = 2.0 * np.pi / k
    if blocked.all() or half_width * 2 >= 2 * np.pi:
        return [(-np.pi, np.pi)]
    # Start walking just after an unblocked sample so no run is split by the seam.
    start = int(np.argmin(blocked))
    arcs: list[tuple[float, float]] = []
    run: list[int] = []
    for j in range(1, k + 1):
        i = (start + j) % k
        if blocked[i]:
            run.append(j)
        elif run:
            arcs.append((run[0], run[-1]))
            run = []
    if run:
        arcs.append((run[0], run[-1]))
    out: list[tuple[float, float]] = []
    base = start * step
    for a, b in arcs:
        lo = base + a * step - half_width
        hi = base + b * step + half_width
        lo_w = float(wrap_angle(lo))
        out.append((lo_w, lo_w + (hi - lo)))
    # Runs closer than twice the half-width overlap; merge them.
    out.sort()
    merged: list[tuple[float, float]] = []
    for lo, hi in out:
        if merged and lo <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
        else:
            merged.append((lo, hi))
    return merged
