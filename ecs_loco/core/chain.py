"""Inner joints of a leg that follow its two-bone solve.

A chain's inner joints other than the solver's mid joint ride rigidly on
their segment (root→mid or mid→tip), at fixed coordinates in the frame
``(u along the segment, v = n × u, n the bend-plane normal)`` measured at rest.
Batch contract: per-limb points ``(L, 3)``; inner joints flattened to ``(K,)``
rows that index limbs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit
from ecs_loco.core.vec import dot

if TYPE_CHECKING:
    from collections.abc import Callable

#: A bend normal shorter than this (the leg's three key joints in line) is taken from the fallback.
STRAIGHT = 1e-9
#: Floor on lengths divided by, so a vanishing segment gives no NaN.
LENGTH_FLOOR = 1e-12


def _cross(a, b):
    # np.cross moves axes and casts; on (N, 3) rows the plain products are several times faster.
    return np.stack(
        [a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2], a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]],
        axis=-1,
    )


@jit.twinned
def place_joints(root: np.ndarray, mid: np.ndarray, tip: np.ndarray, mid_row: np.ndarray, joint_slots: int,
                 inner_limb: np.ndarray, inner_joint: np.ndarray, inner_segment: np.ndarray, inner_local: np.ndarray,
                 fallback_normal: np.ndarray | Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """``(L, J, 3)`` joints: root at 0, mid at ``mid_row``, tip in every slot after the last joint.

    ``inner_*`` ``(K,)``/``(K, 3)`` describe the remaining joints.
    ``fallback_normal`` gives the bend normal where a solved leg is straight
    (its three key joints in line): an ``(L, 3)`` array, or a callable taking
    the limb rows that need it and returning their ``(n, 3)`` normals (so the
    rare fallback costs nothing on ticks without a straight leg).
    """
    L = len(root)
    joints = np.empty((L, joint_slots, 3))
    joints[:] = tip[:, None, :]
    joints[:, 0] = root
    joints[np.arange(L), mid_row] = mid
    if len(inner_limb):
        i = inner_limb
        r, m, t = np.take(root, i, axis=0), np.take(mid, i, axis=0), np.take(tip, i, axis=0)
        n = _cross(m - r, t - m)
        n_len = np.sqrt(dot(n, n))
        straight = n_len <= STRAIGHT
        n /= np.maximum(n_len, LENGTH_FLOOR)[:, None]
        if straight.any():
            rows = np.flatnonzero(straight)
            fb = fallback_normal(i[rows]) if callable(fallback_normal) else fallback_normal[i[rows]]
            n[rows] = fb
        # Segment 0 runs root→mid, segment 1 mid→tip.
        upper = (inner_segment == 0)[:, None]
        s0 = np.where(upper, r, m)
        u = np.where(upper, m, t) - s0
        u /= np.maximum(np.sqrt(dot(u, u)), LENGTH_FLOOR)[:, None]
        v = _cross(n, u)
        a, b, c = inner_local[:, 0:1], inner_local[:, 1:2], inner_local[:, 2:3]
        joints[i, inner_joint] = s0 + a * u + b * v + c * n
    return joints


# Written for speed: a crowd of one creature kind has the same joint layout on
# every limb, so each inner joint slot is a plain slice of the ``(L, J, 3)``
# array instead of a fancy-indexed scatter, the bend normal is computed once per
# limb (not once per inner joint), and the arithmetic runs on contiguous x, y, z
# rows of ``(3, L)`` copies: numpy multiplies two contiguous ``(L,)`` rows about
# twice as fast as two strided columns, and ten times as fast as it broadcasts
# an ``(L, 1)`` factor over ``(L, 3)``. Same result, bit for bit, as
# :func:`place_joints` on the same layout (tests/test_fast_kernels.py).


def _rows_cross(a, b):
    """Cross products of ``(3, N)`` row-stacked vectors."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _rows_unit(v):
    """``v / max(|v|, LENGTH_FLOOR)`` for ``(3, N)`` rows (in place), and ``|v|``."""
    length = v[0] * v[0]
    length += v[1] * v[1]
    length += v[2] * v[2]
    np.sqrt(length, out=length)
    v /= np.maximum(length, LENGTH_FLOOR)
    return v, length


@jit.twinned
def place_joints_uniform(root: npt.ArrayLike, mid: npt.ArrayLike, tip: npt.ArrayLike, mid_slot: int, joint_slots: int,
                         inner_slots: np.ndarray, inner_segment: np.ndarray, inner_local: np.ndarray,
                         fallback_normal: np.ndarray | Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """:func:`place_joints` for limbs that all share one layout: ``(L, J, 3)`` joints.

    Every limb has ``joint_slots`` joints (no padding), its mid joint in slot
    ``mid_slot``, and its other inner joints in slots ``inner_slots`` ``(Q,)``
    on segments ``inner_segment`` ``(Q,)`` (0: root→mid, 1: mid→tip), at
    segment-frame coordinates ``inner_local`` ``(L, Q, 3)``. ``fallback_normal``
    as in :func:`place_joints` (an ``(L, 3)`` array or a callable on limb rows).
    """
    root, mid, tip = (np.asarray(x, np.float64) for x in (root, mid, tip))
    slots = [tip] * joint_slots
    slots[0], slots[mid_slot] = root, mid
    if len(inner_slots):
        rT, mT, tT = (np.ascontiguousarray(x.T) for x in (root, mid, tip))
        upper = mT - rT
        lower = tT - mT
        n, n_len = _rows_unit(_rows_cross(upper, lower))
        straight = n_len <= STRAIGHT
        if straight.any():
            rows = np.flatnonzero(straight)
            n[:, rows] = (fallback_normal(rows) if callable(fallback_normal) else fallback_normal[rows]).T
        frames = {}
        for q, seg, loc in zip(inner_slots.tolist(), inner_segment.tolist(), np.moveaxis(inner_local, 1, 0)):
            if seg not in frames:
                u, _ = _rows_unit(upper.copy() if seg == 0 else lower.copy())
                frames[seg] = (rT if seg == 0 else mT, u, _rows_cross(n, u))
            s0, u, v = frames[seg]
            a, b, c = (np.ascontiguousarray(loc[:, k]) for k in range(3))
            p = a * u
            p += s0
            p += b * v
            p += c * n
            slots[q] = p.T
    # One pass over the output: the slots are interleaved row by row.
    return np.stack(slots, axis=1)
