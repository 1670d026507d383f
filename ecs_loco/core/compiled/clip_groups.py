"""Compiled pass of KeyframePlayback over every clip group at once (:mod:`ecs_loco.systems.keyframe_play`).

Two loops over all players, split around the ground lookup between them:

1. :func:`roots_pass`: each player's heading rotation, keyframe, fraction and root;
2. :func:`joints_pass`: the root put on the ground and the world joints, into the
   animated positions and each group's pose.

Each is the operations of :func:`ecs_loco.core.compiled.frames.rotation_from_trig`
(with the headings' zero pitch and roll), :func:`ecs_loco.core.compiled.clip.play_root`
and :func:`~ecs_loco.core.compiled.clip.play_joints` in the same order, so the bits are
theirs (and their numpy references'); the groups' clips arrive as tuples of their
arrays, player ``k`` of the packed order belonging to the group ``g`` with
``starts[g] <= k < starts[g + 1]``.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.clip import _clip


@kernel
def roots_pass(times, roots, loops, starts, order, t, origin, cy, sy, R, index, frac, height, pos):
    """Fill ``R`` ``(n, 3, 3)``, ``index``, ``frac``, ``height`` ``(n,)`` and ``pos`` ``(n, 3)`` (y: the origin's).

    ``times``, ``roots`` tuples of each group's keyframe times ``(T,)`` and root path ``(T, 3)``; ``loops``
    ``(G,)`` bool; ``starts`` ``(G + 1,)`` the groups' first packed players; ``order`` ``(n,)`` each packed
    player's animated row; ``t`` ``(A,)`` playback times and ``origin`` ``(A, 3)`` of every animated row;
    ``cy``, ``sy`` ``(n,)`` the cosine and sine of each packed player's yaw.
    """
    # The headings' pitch and roll: cos 0 = 1, -sin 0 = -0, sin 0 = 0 (as systems.keyframe_playback._headings).
    cp, sp, cr, sr = 1.0, -0.0, 1.0, 0.0
    for g in range(starts.shape[0] - 1):
        ts, root, loop = times[g], roots[g], loops[g]
        T = ts.shape[0]
        duration = ts[T - 1]
        m0 = root[T - 1, 0] - root[0, 0]
        m2 = root[T - 1, 2] - root[0, 2]
        for k in range(starts[g], starts[g + 1]):
            row = order[k]
            zero = 0.0
            m00, m01, m02 = cr, -sr, zero
            m10, m11, m12 = cp * sr, cp * cr, -sp
            m20, m21, m22 = sp * sr, sp * cr, cp
            R[k, 0, 0] = cy[k] * m00 + sy[k] * m20
            R[k, 0, 1] = cy[k] * m01 + sy[k] * m21
            R[k, 0, 2] = cy[k] * m02 + sy[k] * m22
            R[k, 1, 0] = m10
            R[k, 1, 1] = m11
            R[k, 1, 2] = m12
            R[k, 2, 0] = -sy[k] * m00 + cy[k] * m20
            R[k, 2, 1] = -sy[k] * m01 + cy[k] * m21
            R[k, 2, 2] = -sy[k] * m02 + cy[k] * m22
            if loop:
                cycles = np.floor(t[row] / duration)
                phase = t[row] - cycles * duration
            else:
                cycles = 0.0
                phase = _clip(t[row], 0.0, duration)
            # searchsorted(side="right") - 1: the last keyframe at or before the phase.
            lo, hi = 0, T
            while lo < hi:
                mid = (lo + hi) // 2
                if ts[mid] <= phase:
                    lo = mid + 1
                else:
                    hi = mid
            i = min(max(lo - 1, 0), T - 2)
            a = _clip((phase - ts[i]) / (ts[i + 1] - ts[i]), 0.0, 1.0)
            index[k] = i
            frac[k] = a
            b = 1.0 - a
            r0 = (root[i, 0] * b + root[i + 1, 0] * a) + cycles * m0
            r1 = (root[i, 1] * b + root[i + 1, 1] * a) + cycles * 0.0
            r2 = (root[i, 2] * b + root[i + 1, 2] * a) + cycles * m2
            height[k] = r1
            v0, v1, v2 = r0 * 1.0, r1 * 0.0, r2 * 1.0
            for c in range(3):
                pos[k, c] = origin[row, c] + (((0.0 + R[k, c, 0] * v0) + R[k, c, 1] * v1) + R[k, c, 2] * v2)


@kernel
def joints_pass(joints, poses, starts, order, ground, height, pos, R, index, frac, position):
    """Put each root ``ground + height`` high and write it to ``position`` ``(A, 3)`` (animated rows) and the
    world joints into ``poses`` (each group's ``(n_g, L, J, 3)``).

    ``joints`` the tuple of each group's clip joints ``(T, L, J, 3)``; ``ground`` ``(n,)`` the ground under
    each packed player's root; the rest :func:`roots_pass`'s.
    """
    for g in range(starts.shape[0] - 1):
        clip, out = joints[g], poses[g]
        L, J = clip.shape[1], clip.shape[2]
        first = starts[g]
        for k in range(first, starts[g + 1]):
            pos[k, 1] = ground[k] + height[k]
            row = order[k]
            for c in range(3):
                position[row, c] = pos[k, c]
            f = frac[k]
            b = 1.0 - f
            h0, h1 = index[k], index[k] + 1
            n = k - first
            for limb in range(L):
                for j in range(J):
                    v0 = clip[h0, limb, j, 0] * b + clip[h1, limb, j, 0] * f
                    v1 = clip[h0, limb, j, 1] * b + clip[h1, limb, j, 1] * f
                    v2 = clip[h0, limb, j, 2] * b + clip[h1, limb, j, 2] * f
                    for c in range(3):
                        out[n, limb, j, c] = pos[k, c] + (((0.0 + R[k, c, 0] * v0) + R[k, c, 1] * v1)
                                                          + R[k, c, 2] * v2)
