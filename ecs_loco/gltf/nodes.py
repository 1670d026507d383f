"""A glTF node hierarchy's matrices: rest transforms from translation, rotation and scale, depths, world matrices,
and the local matrices an animation's channels give at chosen times.

Matrices are ``(..., 4, 4)`` for column vectors, in the file's units; a
hierarchy is given by ``parent`` ``(N,)`` (-1 for roots).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.core.rotations import quaternion_matrices

if TYPE_CHECKING:
    from ecs_loco.gltf.model import Channel, GltfModel

__all__ = ["node_depths", "sample_locals", "trs_matrix", "world_matrices", "world_matrices_of"]


def trs_matrix(t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """``(..., 4, 4)`` matrices T·R·S from translations ``(..., 3)``, quaternions ``(..., 4)``, scales ``(..., 3)``."""
    t, s = np.asarray(t, np.float64), np.asarray(s, np.float64)
    R = quaternion_matrices(r)
    M = np.zeros(R.shape[:-2] + (4, 4))
    M[..., :3, :3] = R * s[..., None, :]
    M[..., :3, 3] = t
    M[..., 3, 3] = 1.0
    return M


def node_depths(parent: np.ndarray) -> np.ndarray:
    """``(N,)`` depth of each node of a forest given by ``parent`` ``(N,)`` (-1 for roots, which are at 0).

    Linear in N: each node's depth is its parent's plus one, visited roots first.
    """
    n = len(parent)
    children: list[list[int]] = [[] for _ in range(n)]
    for i, p in enumerate(parent):
        if p >= 0:
            children[p].append(i)
    depth = np.zeros(n, np.int64)
    frontier = [i for i in range(n) if parent[i] < 0]
    d = 0
    while frontier:
        depth[frontier] = d
        frontier = [c for q in frontier for c in children[q]]
        d += 1
    return depth


def sample_locals(model: GltfModel, channels: list[Channel], times: np.ndarray) -> np.ndarray:
    """Node local matrices ``(T, N, 4, 4)`` at ``times`` ``(T,)``, channels over the rest transforms."""
    T = len(times)
    n = len(model.names)
    t = np.zeros((T, n, 3))
    r = np.zeros((T, n, 4))
    s = np.ones((T, n, 3))
    r[..., 3] = 1.0
    fixed = np.zeros(n, bool)
    for i, trs in enumerate(model.trs):
        if trs is None:
            fixed[i] = True
        else:
            t[:, i], r[:, i], s[:, i] = trs
    for ch in channels:
        v = _sample_channel(ch, times)
        target = {"translation": t, "rotation": r, "scale": s}[ch.path]
        target[:, ch.node] = v
        fixed[ch.node] = False
    out = trs_matrix(t, r, s)
    out[:, fixed] = model.local[fixed]
    return out


def _sample_channel(ch: Channel, times: np.ndarray) -> np.ndarray:
    kt, kv = ch.times, ch.values
    if len(kt) == 1:
        return np.repeat(kv[:1], len(times), 0)
    i = np.clip(np.searchsorted(kt, times, side="right") - 1, 0, len(kt) - 2)
    a = np.clip((times - kt[i]) / np.maximum(kt[i + 1] - kt[i], 1e-12), 0.0, 1.0)[:, None]
    if ch.interpolation == "STEP":
        a = (a >= 1.0).astype(float)
    v0, v1 = kv[i], kv[i + 1]
    if ch.path == "rotation":
        # Normalised lerp on the short arc: indistinguishable from slerp at keyframe spacing.
        v1 = np.where((v0 * v1).sum(1, keepdims=True) < 0, -v1, v1)
        q = v0 * (1 - a) + v1 * a
        return q / np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-12)
    return v0 * (1 - a) + v1 * a


def world_matrices(model: GltfModel, locals_: np.ndarray) -> np.ndarray:
    """World matrices ``(..., N, 4, 4)`` from node local matrices ``(..., N, 4, 4)``."""
    return world_matrices_of(model.parent, locals_)


def world_matrices_of(parent: np.ndarray, locals_: np.ndarray) -> np.ndarray:
    """World matrices ``(..., N, 4, 4)`` of a node hierarchy: one batched product per depth."""
    depth = node_depths(parent)
    out = np.empty_like(locals_)
    for d in range(int(depth.max(initial=-1)) + 1):
        level = np.flatnonzero(depth == d)
        if d == 0:
            out[..., level, :, :] = locals_[..., level, :, :]
        else:
            out[..., level, :, :] = out[..., parent[level], :, :] @ locals_[..., level, :, :]
    return out
