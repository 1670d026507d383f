"""Compiled twin of :func:`ecs_loco.core.follow.follow_leaders` (same operations and order, same bits).

The followers are placed one after another in level order (a leader is always placed before its
followers, so this equals the reference's level-at-a-time updates); their headings' arctangents
are left to numpy, in one call. Where a section sits on its leader (the reference's fallback needs
the sines of a heading placed in this pass) the rows are restored and the reference runs.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core import follow as follow_ref
from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.vec import F64
from ecs_loco.core.follow import ON_LEADER
from ecs_loco.core.jit import reference_of

_NO_CARRY = np.zeros((0, 3))


def follow_leaders(pos, yaw, leader, spacing, levels, carry):
    """``follow.follow_leaders``: the placement compiled, the headings' arctangents from numpy."""
    if not levels:
        return pos, yaw
    order = levels[0] if len(levels) == 1 else np.concatenate(levels)
    ux, uz, ok = place_followers(pos, leader, spacing, order, _NO_CARRY if carry is None else carry)
    if not ok:
        return reference_of(follow_ref.follow_leaders)(pos, yaw, leader, spacing, levels, carry)
    yaw[order] = np.arctan2(-ux, -uz)
    return pos, yaw


def follow_leaders_applies(pos, yaw, leader, spacing, levels, carry) -> bool:
    return (type(pos) is np.ndarray and pos.dtype == F64 and pos.ndim == 2 and pos.shape[1] == 3
            and type(yaw) is np.ndarray and yaw.dtype == F64 and yaw.shape == pos.shape[:1]
            and type(spacing) is np.ndarray and spacing.dtype == F64 and spacing.shape == pos.shape[:1]
            and (carry is None or (type(carry) is np.ndarray and carry.dtype == F64 and carry.shape == pos.shape)))


@kernel
def place_followers(pos, leader, spacing, order, carry):
    """Followers ``order`` placed in ``pos`` ``(B, 3)``; their unit vectors from the leader ``ux, uz``, and
    False (``pos`` restored) where one is within ``ON_LEADER`` of its leader."""
    n = order.shape[0]
    ux = np.empty(n)
    uz = np.empty(n)
    old_x = np.empty(n)
    old_z = np.empty(n)
    carried = carry.shape[0] > 0
    for k in range(n):
        r = order[k]
        lr = leader[r]
        lx, lz = pos[lr, 0], pos[lr, 2]
        bx = pos[r, 0] - lx
        by = 0.0
        bz = pos[r, 2] - lz
        if carried:
            bx += carry[r, 0]
            bz += carry[r, 2]
        d = math.sqrt((bx * bx + by * by) + bz * bz)
        if not d > ON_LEADER:
            for j in range(k):
                pos[order[j], 0] = old_x[j]
                pos[order[j], 2] = old_z[j]
            return ux, uz, False
        ux[k] = bx / d
        uz[k] = bz / d
        old_x[k] = pos[r, 0]
        old_z[k] = pos[r, 2]
        pos[r, 0] = lx + ux[k] * spacing[r]
        pos[r, 2] = lz + uz[k] * spacing[r]
    return ux, uz, True
