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

from ecs_loco.core import jit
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
    the given array where no body is hit.

    Two twinned kernels around numpy's arctangents (:func:`slide_walls`, :func:`slide_kept`): the
    direction's and the slide's angles are numpy's, each taken of a ``(B, 3)`` array's columns.
    """
    B = len(local)
    hit = np.zeros(B, bool)
    if not any_set(blocked):
        return local, hit
    blocked = np.asarray(blocked, bool)
    samples, sin_s, cos_s = _sample_trig(blocked.shape[-1])
    half = np.radians(half_width_deg)
    angle = np.arctan2(local[:, 0], local[:, 2])
    slid = np.empty((B, 3))
    if not slide_walls(blocked, samples, sin_s, cos_s, angle, half, moving, local, hit, slid):
        return local, hit
    slid_angle = np.arctan2(slid[:, 0], slid[:, 2])
    return slide_kept(blocked, samples, slid_angle, half, hit, slid, local, np.empty((B, 3))), hit


#: ``K -> (sample angles, their sines, their cosines)`` ``(K,)`` each, numpy's (read-only).
_TRIG: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}


def _sample_trig(k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(sample_angles(k), sin, cos)`` ``(k,)``, made once per ``k``: numpy's sine of a sample is the same
    bits whichever array holds it, so a wall's normal is looked up instead of taken again."""
    trig = _TRIG.get(k)
    if trig is None:
        samples = sample_angles(k)
        trig = _TRIG[k] = (samples, np.sin(samples), np.cos(samples))
        for a in trig:
            a.flags.writeable = False
    return trig


def _offsets(angle: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """``(B, K)`` ``|wrap_angle(angle - sample)|``: how far each direction ``(B,)`` lies from each sample."""
    return np.abs(wrap_angle(angle[:, None] - samples))


@jit.twinned
def slide_walls(blocked: np.ndarray, samples: np.ndarray, sin_s: np.ndarray, cos_s: np.ndarray, angle: np.ndarray,
                half: np.ndarray, moving: np.ndarray, local: np.ndarray, hit_out: np.ndarray,
                slid_out: np.ndarray) -> bool:
    """Which moving bodies head into a blocked arc, and their motion less its part into the nearest wall.

    ``blocked`` ``(B, K)``; ``samples``, ``sin_s``, ``cos_s`` ``(K,)`` the sample angles and their
    sines and cosines (:func:`_sample_trig`); ``angle`` ``(B,)`` the direction of ``local`` ``(B, 3)``
    (body frame, radians from +Z toward +X), ``half`` ``(B,)`` the half-widths in radians, ``moving``
    ``(B,)``. Fills ``hit_out`` ``(B,)`` (moving and inside a blocked arc) and, on hit rows,
    ``slid_out`` ``(B, 3)``: ``local`` less its positive part along the nearest blocked sample's
    direction (the first of equals); other rows are 0. Returns whether any body is hit.

    Raises:
        ValueError: a column does not have ``B = len(local)`` rows, or the samples ``K = blocked.shape[1]``.
    """
    B, K = len(local), blocked.shape[1]
    _shapes(blocked, samples, sin_s, cos_s, angle, half, moving, local, hit_out, slid_out, B, K)
    diff = _offsets(angle, samples)
    hit = moving & np.any(blocked & (diff <= half[:, None]), axis=-1)
    hit_out[:] = hit
    slid_out[:] = 0.0
    if not any_set(hit):
        return False
    rows = np.flatnonzero(hit)
    idx = np.argmin(np.where(blocked[rows], diff[rows], np.inf), axis=-1)
    n = np.stack([sin_s[idx], np.zeros(len(rows)), cos_s[idx]], axis=-1)
    into = np.maximum(dot(local[rows], n), 0.0)
    slid_out[rows] = local[rows] - into[:, None] * n
    return True


@jit.twinned
def slide_kept(blocked: np.ndarray, samples: np.ndarray, slid_angle: np.ndarray, half: np.ndarray, hit: np.ndarray,
               slid: np.ndarray, local: np.ndarray, out: np.ndarray) -> np.ndarray:
    """The motion after the slide into ``out`` ``(B, 3)``: ``local`` where not ``hit``, else ``slid`` where
    it is more than 1e-6 m/s long and its direction ``slid_angle`` ``(B,)`` is in no blocked arc, else 0.

    ``blocked`` ``(B, K)``, ``samples`` ``(K,)``, ``half`` ``(B,)`` radians, ``hit`` ``(B,)``, ``slid`` and
    ``local`` ``(B, 3)`` as :func:`slide_walls` leaves them. Returns ``out``.

    Raises:
        ValueError: a column does not have ``B = len(local)`` rows, or the samples ``K = blocked.shape[1]``.
    """
    B, K = len(local), blocked.shape[1]
    _shapes(blocked, samples, samples, samples, slid_angle, half, hit, local, hit, slid, B, K)
    if out.shape != (B, 3):
        raise ValueError(f"out must have shape {(B, 3)}, got {out.shape}")
    ok = (norm(slid) > 1e-6) & ~np.any(blocked & (_offsets(slid_angle, samples) <= half[:, None]), axis=-1)
    out[:] = np.where(hit[:, None], np.where(ok[:, None], slid, 0.0), local)
    return out


def _shapes(blocked, samples, sin_s, cos_s, angle, half, flags, local, flags_out, rows_out, B, K) -> None:
    """The slide's arguments have ``B`` rows (``(B, 3)`` for the motions) and ``K`` samples, else ValueError."""
    if blocked.shape != (B, K):
        raise ValueError(f"blocked must have shape {(B, K)}, got {blocked.shape}")
    for name, a in (("samples", samples), ("sin_s", sin_s), ("cos_s", cos_s)):
        if a.shape != (K,):
            raise ValueError(f"{name} must have shape {(K,)}, got {a.shape}")
    for name, a in (("angle", angle), ("half", half), ("moving or hit", flags), ("hit_out", flags_out)):
        if a.shape != (B,):
            raise ValueError(f"{name} must have shape {(B,)}, got {a.shape}")
    for name, a in (("local", local), ("slid", rows_out)):
        if a.shape != (B, 3):
            raise ValueError(f"{name} must have shape {(B, 3)}, got {a.shape}")
