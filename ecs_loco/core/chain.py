"""Inner joints of a leg that follow its two-bone solve.

A chain's inner joints other than the solver's mid joint ride rigidly on
their segment (root→mid or mid→tip), at fixed coordinates in the frame
``(u along the segment, v = n × u, n the bend-plane normal)`` measured at rest.
Batch contract: per-limb points ``(L, 3)``; inner joints flattened to ``(K,)``
rows that index limbs.
"""

from __future__ import annotations

import numpy as np


def place_joints(root, mid, tip, mid_row, joint_slots, inner_limb, inner_joint, inner_segment, inner_local, fallback_normal):
    """``(L, J, 3)`` joints: root at 0, mid at ``mid_row``, tip in every slot after the last joint.

    ``inner_*`` ``(K,)``/``(K, 3)`` describe the remaining joints; ``fallback_normal``
    ``(L, 3)`` is the bend normal used where a solved leg is straight.
    """
    L = len(root)
    joints = np.repeat(tip[:, None, :], joint_slots, axis=1)
    joints[:, 0] = root
    joints[np.arange(L), mid_row] = mid
    if len(inner_limb):
        i = inner_limb
        normal = np.cross(mid - root, tip - mid)
        n_len = np.linalg.norm(normal, axis=-1, keepdims=True)
        normal = np.where(n_len > 1e-9, normal / np.maximum(n_len, 1e-12), fallback_normal)
        upper = inner_segment == 0
        s0 = np.where(upper[:, None], root[i], mid[i])
        s1 = np.where(upper[:, None], mid[i], tip[i])
        u = s1 - s0
        u /= np.maximum(np.linalg.norm(u, axis=-1, keepdims=True), 1e-12)
        n = normal[i]
        v = np.cross(n, u)
        a, b, c = inner_local[:, 0:1], inner_local[:, 1:2], inner_local[:, 2:3]
        joints[i, inner_joint] = s0 + a * u + b * v + c * n
    return joints
