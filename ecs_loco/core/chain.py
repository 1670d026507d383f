"""Inner joints of a leg that follow its two-bone solve.

A chain's inner joints other than the solver's mid joint ride rigidly on
their segment (root→mid or mid→tip), at fixed coordinates in the frame
``(u along the segment, v = n × u, n the bend-plane normal)`` measured at rest.
Batch contract: per-limb points ``(L, 3)``; inner joints flattened to ``(K,)``
rows that index limbs.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.vec import dot


def _cross(a, b):
    # np.cross moves axes and casts; on (N, 3) rows the plain products are several times faster.
    return np.stack(
        [a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2], a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]],
        axis=-1,
    )


def place_joints(root, mid, tip, mid_row, joint_slots, inner_limb, inner_joint, inner_segment, inner_local, fallback_normal):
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
        straight = n_len <= 1e-9
        n /= np.maximum(n_len, 1e-12)[:, None]
        if straight.any():
            rows = np.flatnonzero(straight)
            fb = fallback_normal(i[rows]) if callable(fallback_normal) else fallback_normal[i[rows]]
            n[rows] = fb
        # Segment 0 runs root→mid, segment 1 mid→tip.
        upper = (inner_segment == 0)[:, None]
        s0 = np.where(upper, r, m)
        u = np.where(upper, m, t) - s0
        u /= np.maximum(np.sqrt(dot(u, u)), 1e-12)[:, None]
        v = _cross(n, u)
        a, b, c = inner_local[:, 0:1], inner_local[:, 1:2], inner_local[:, 2:3]
        joints[i, inner_joint] = s0 + a * u + b * v + c * n
    return joints
