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
from ecs_loco.core.compiled.clip import _joints_into, _root_into
from ecs_loco.core.compiled.frames import _rotation_into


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
            _rotation_into(cy[k], sy[k], cp, sp, cr, sr, R, k)
            index[k], frac[k], height[k] = _root_into(ts, root, loop, duration, m0, m2, t[row], origin, row, R, k,
                                                      pos)


@kernel
def joints_pass(joints, poses, starts, order, ground, height, pos, R, index, frac, position):
    """Put each root ``ground + height`` high and write it to ``position`` ``(A, 3)`` (animated rows) and the
    world joints into ``poses`` (each group's ``(n_g, L, J, 3)``).

    ``joints`` the tuple of each group's clip joints ``(T, L, J, 3)``; ``ground`` ``(n,)`` the ground under
    each packed player's root; the rest :func:`roots_pass`'s.
    """
    for g in range(starts.shape[0] - 1):
        clip, out = joints[g], poses[g]
        first = starts[g]
        for k in range(first, starts[g + 1]):
            pos[k, 1] = ground[k] + height[k]
            row = order[k]
            for c in range(3):
                position[row, c] = pos[k, c]
            _joints_into(clip, index[k], frac[k], pos, R, k, out, k - first)
