"""Compiled twins of :mod:`ecs_loco.core.clip` (same operations and order, same bits).

A 3x3 product is summed as numpy's ``einsum`` sums it, from zero:
``((0 + r0 v0) + r1 v1) + r2 v2``, which keeps the sign numpy gives a zero.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.vec import F64


@kernel
def _clip(x, lo, hi):
    """``np.clip`` of a float: ``x`` itself unless it lies strictly outside (a zero keeps its sign)."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@kernel
def _root_into(times, root, loop, duration, m0, m2, tk, origin, oi, R, k, pos):
    """One player at playback time ``tk``: its root ``origin[oi] + R[k] @ (root along the path)`` into
    ``pos[k]``; returns ``(keyframe, fraction, root height)``. ``duration``, ``m0``, ``m2``: the clip's length
    and its root's travel along x and z over one loop."""
    T = times.shape[0]
    if loop:
        cycles = np.floor(tk / duration)
        phase = tk - cycles * duration
    else:
        cycles = 0.0
        phase = _clip(tk, 0.0, duration)
    # searchsorted(side="right") - 1: the last keyframe at or before the phase.
    lo, hi = 0, T
    while lo < hi:
        mid = (lo + hi) // 2
        if times[mid] <= phase:
            lo = mid + 1
        else:
            hi = mid
    i = min(max(lo - 1, 0), T - 2)
    a = (phase - times[i]) / (times[i + 1] - times[i])
    a = _clip(a, 0.0, 1.0)
    b = 1.0 - a
    r0 = (root[i, 0] * b + root[i + 1, 0] * a) + cycles * m0
    r1 = (root[i, 1] * b + root[i + 1, 1] * a) + cycles * 0.0
    r2 = (root[i, 2] * b + root[i + 1, 2] * a) + cycles * m2
    v0, v1, v2 = r0 * 1.0, r1 * 0.0, r2 * 1.0
    for c in range(3):
        pos[k, c] = origin[oi, c] + (((0.0 + R[k, c, 0] * v0) + R[k, c, 1] * v1) + R[k, c, 2] * v2)
    return i, a, r1


@kernel
def _joints_into(joints, g, f, pos, R, k, out, n):
    """One player's clip joints blended ``f`` of the way from keyframe ``g`` to the next and carried by
    ``pos[k]``, ``R[k]`` into the world: ``out[n]`` ``(L, J, 3)``."""
    L, J = joints.shape[1], joints.shape[2]
    b = 1.0 - f
    h = g + 1
    for limb in range(L):
        for j in range(J):
            v0 = joints[g, limb, j, 0] * b + joints[h, limb, j, 0] * f
            v1 = joints[g, limb, j, 1] * b + joints[h, limb, j, 1] * f
            v2 = joints[g, limb, j, 2] * b + joints[h, limb, j, 2] * f
            for c in range(3):
                out[n, limb, j, c] = pos[k, c] + (((0.0 + R[k, c, 0] * v0) + R[k, c, 1] * v1) + R[k, c, 2] * v2)


@kernel
def _play_root(times, root, loop, t, origin, R):
    n, T = t.shape[0], times.shape[0]
    duration = times[T - 1]
    m0 = root[T - 1, 0] - root[0, 0]
    m2 = root[T - 1, 2] - root[0, 2]
    index = np.empty(n, np.int64)
    frac = np.empty(n)
    height = np.empty(n)
    pos = np.empty((n, 3))
    for k in range(n):
        index[k], frac[k], height[k] = _root_into(times, root, loop, duration, m0, m2, t[k], origin, k, R, k, pos)
    return index, frac, height, pos


def play_root(times, root, loop, t, origin, R):
    """``play_root`` of float64 arrays of the documented shapes."""
    return _play_root(times, root, bool(loop), t, origin, R)


def play_root_applies(times, root, loop, t, origin, R) -> bool:
    if not all(type(x) is np.ndarray and x.dtype == F64 for x in (times, root, t, origin, R)):
        return False
    n = t.shape[0] if t.ndim == 1 else -1
    return (times.ndim == 1 and len(times) >= 2 and root.shape == (len(times), 3) and origin.shape == (n, 3)
            and R.shape == (n, 3, 3))


@kernel
def play_joints(joints, i, a, pos, R):
    """``play_joints``: lerp between keyframes and carry into the world in one pass."""
    n, L, J = i.shape[0], joints.shape[1], joints.shape[2]
    out = np.empty((n, L, J, 3))
    for k in range(n):
        _joints_into(joints, i[k], a[k], pos, R, k, out, k)
    return out


def play_joints_applies(joints, i, a, pos, R) -> bool:
    if not all(type(x) is np.ndarray and x.dtype == F64 for x in (joints, a, pos, R)):
        return False
    if type(i) is not np.ndarray or i.dtype != np.int64 or i.ndim != 1:
        return False
    n = len(i)
    return (joints.ndim == 4 and joints.shape[-1] == 3 and a.shape == (n,) and pos.shape == (n, 3)
            and R.shape == (n, 3, 3) and (n == 0 or (i.min() >= 0 and i.max() < joints.shape[0] - 1)))
