"""A bounding-volume hierarchy over one mesh's triangles, built once in the mesh's own frame.

The tree is binary, top-down, split at the median centroid along the longest
axis of the node's centroid bounds (a sort per node: deterministic, no
heuristics to tune, and fast enough: about 0.1 s for 100,000 triangles).
Leaves hold at most :data:`LEAF_TRIANGLES` triangles. A moving mesh keeps its
tree: casts carry their rays into the mesh's frame instead
(:mod:`ecs_loco.core.mesh.cast`), so :meth:`set_transform` never rebuilds.

Layout (every array C-ordered): nodes ``lo``, ``hi`` ``(K, 3)`` bounds;
``left`` ``(K,)`` index of the first child (the second is ``left + 1``), -1 on
a leaf; ``start``, ``count`` ``(K,)`` the leaf's triangles as a range of the
tree's triangle order. Triangles are stored in that order as ``v0``,
``e1 = v1 - v0``, ``e2 = v2 - v0`` and unit ``normal`` ``(M, 3)``
(counter-clockwise seen from the side the normal points to); ``face``
``(M,)`` maps a stored triangle back to its row in the faces given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ecs_loco.core.mesh._compile import kernel as _kernel

__all__ = ["LEAF_TRIANGLES", "Tree", "build_tree"]

#: Most triangles in one leaf of the tree.
LEAF_TRIANGLES = 4


@dataclass(frozen=True, eq=False)
class Tree:
    """One mesh's triangles in tree order and the nodes over them (see the module docstring)."""

    lo: np.ndarray
    hi: np.ndarray
    left: np.ndarray
    start: np.ndarray
    count: np.ndarray
    v0: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    normal: np.ndarray
    face: np.ndarray

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lo, hi)`` ``(3,)`` of the whole mesh in its own frame."""
        return self.lo[0].copy(), self.hi[0].copy()


@_kernel
def _build(tlo, thi, cen, leaf):
    m = cen.shape[0]
    order = np.arange(m)
    cap = 2 * m + 1
    lo = np.empty((cap, 3))
    hi = np.empty((cap, 3))
    left = np.full(cap, -1, np.int64)
    start = np.zeros(cap, np.int64)
    count = np.zeros(cap, np.int64)
    st_node = np.empty(cap, np.int64)
    st_a = np.empty(cap, np.int64)
    st_b = np.empty(cap, np.int64)
    st_node[0], st_a[0], st_b[0] = 0, 0, m
    sp = 1
    nodes = 1
    cmin = np.empty(3)
    cmax = np.empty(3)
    while sp > 0:
        sp -= 1
        node, a, b = st_node[sp], st_a[sp], st_b[sp]
        for k in range(3):
            lo[node, k] = np.inf
            hi[node, k] = -np.inf
            cmin[k] = np.inf
            cmax[k] = -np.inf
        for i in range(a, b):
            t = order[i]
            for k in range(3):
                if tlo[t, k] < lo[node, k]:
                    lo[node, k] = tlo[t, k]
                if thi[t, k] > hi[node, k]:
                    hi[node, k] = thi[t, k]
                if cen[t, k] < cmin[k]:
                    cmin[k] = cen[t, k]
                if cen[t, k] > cmax[k]:
                    cmax[k] = cen[t, k]
        if b - a <= leaf:
            start[node] = a
            count[node] = b - a
            continue
        axis = 0
        for k in range(1, 3):
            if cmax[k] - cmin[k] > cmax[axis] - cmin[axis]:
                axis = k
        sub = order[a:b].copy()
        keys = np.empty(b - a)
        for i in range(b - a):
            keys[i] = cen[sub[i], axis]
        rank = np.argsort(keys, kind="mergesort")
        for i in range(b - a):
            order[a + i] = sub[rank[i]]
        mid = (a + b) // 2
        first = nodes
        nodes += 2
        left[node] = first
        st_node[sp], st_a[sp], st_b[sp] = first, a, mid
        sp += 1
        st_node[sp], st_a[sp], st_b[sp] = first + 1, mid, b
        sp += 1
    return lo[:nodes].copy(), hi[:nodes].copy(), left[:nodes].copy(), start[:nodes].copy(), count[:nodes].copy(), order


def build_tree(vertices: np.ndarray, faces: np.ndarray) -> Tree:
    """The tree of triangles ``vertices[faces]``: ``vertices`` ``(N, 3)`` float64, ``faces`` ``(M, 3)`` int, M >= 1.

    The triangles must already be valid (finite, indices in range, not
    degenerate: :mod:`ecs_loco.core.mesh.scene` checks them); the result is
    the same for the same input, bit for bit.
    """
    tri = vertices[faces]  # (M, 3 corners, 3)
    tlo = np.ascontiguousarray(tri.min(axis=1))
    thi = np.ascontiguousarray(tri.max(axis=1))
    cen = np.ascontiguousarray(tri.mean(axis=1))
    lo, hi, left, start, count, order = _build(tlo, thi, cen, LEAF_TRIANGLES)
    tri = tri[order]
    v0 = np.ascontiguousarray(tri[:, 0])
    e1 = np.ascontiguousarray(tri[:, 1] - tri[:, 0])
    e2 = np.ascontiguousarray(tri[:, 2] - tri[:, 0])
    n = np.cross(e1, e2)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return Tree(lo, hi, left, start, count, v0, e1, e2, np.ascontiguousarray(n), np.ascontiguousarray(order))
