"""Which straight ways may meet a steep face: a cheap test before the casts that look for walls.

The systems look for walls of walkable meshes by casting along the way a
body or a foot would go and asking whether the face hit is steeper than a
slope (:mod:`ecs_loco.systems.walls`). Most of those ways, on most grounds
(a heightfield's triangles, a gently rolling level), pass nowhere near a
steep face, and a cast there can only find a face that is no wall. This
module answers, for a whole batch of segments, whether a steep face lies
near each one at all, so that only those are cast.

The test is conservative: False means the segment's bounds (padded by
:data:`PAD`) meet no steep face's bounds, so no cast along the segment can
hit a steep face; True only means one may. A face counts as steep when its
normal's vertical part in its mesh's own frame is below ``cos(slope)`` plus
:data:`SLOPE_MARGIN` (a mesh turned about +Y only keeps its normals' vertical
parts but for rounding); every face of a mesh tilted any other way counts.
Each tree node's "holds a steep face" flag is computed once per packed mesh
set and slope (:func:`steep_nodes`, cached in
:attr:`ecs_loco.core.mesh.scene.Packed.cache`), so the test walks only the
branches of the trees that hold steep faces.

Shapes: segment ends ``(n, 3)`` world metres; the answer ``(n,)`` bool.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.mesh._compile import kernel as _kernel
from ecs_loco.core.mesh.scene import Packed

__all__ = ["PAD", "SLOPE_MARGIN", "near_steep", "steep_nodes"]

#: How far (m) the bounds of segments and faces are grown, so rounding in a cast never hits outside them.
PAD = 1e-6

#: How much (of the normal's vertical part) a face may be less steep than asked and still count as steep.
SLOPE_MARGIN = 1e-5

#: Depth of the traversal stack (a median-split tree of 2**40 triangles is shallower).
_STACK = 64


@_kernel
def _flag_nodes(node0, tri0, left, start, count, normal, limit, out):
    """``out`` ``(K,)``: whether each packed node's subtree holds a triangle with ``|normal_y| < limit``."""
    for k in range(node0.shape[0]):
        end = node0[k + 1] if k + 1 < node0.shape[0] else left.shape[0]
        # Children are numbered after their parents: fill from the last node back to the root.
        for nd in range(end - 1, node0[k] - 1, -1):
            if left[nd] < 0:
                flag = False
                for j in range(start[nd], start[nd] + count[nd]):
                    if abs(normal[tri0[k] + j, 1]) < limit:
                        flag = True
                out[nd] = flag
            else:
                out[nd] = out[node0[k] + left[nd]] or out[node0[k] + left[nd] + 1]


def steep_nodes(packed: Packed, max_slope_deg: float) -> tuple[np.ndarray, float, bool]:
    """``(flags (K,) bool, limit, some)``: per packed tree node whether it holds a face steeper than
    ``max_slope_deg`` (degrees from level; see the module docstring), the ``|normal_y|`` limit used, and
    whether any node does.

    Computed once per packed mesh set and slope; ValueError for a slope that is not a finite number.
    """
    try:
        slope = float(max_slope_deg)
    except (TypeError, ValueError):
        raise ValueError(f"max_slope_deg must be a number of degrees, got {max_slope_deg!r}") from None
    if not math.isfinite(slope):
        raise ValueError(f"max_slope_deg must be finite, got {max_slope_deg!r}")
    key = ("steep", slope)
    if key not in packed.cache:
        limit = math.cos(math.radians(slope)) + SLOPE_MARGIN
        out = np.zeros(packed.left.shape[0], bool)
        if out.size:
            _flag_nodes(packed.node0, packed.tri0, packed.left, packed.start, packed.count, packed.normal, limit, out)
        packed.cache[key] = (out, limit, bool(out.any()))
    return packed.cache[key]


@_kernel
def _spans(v0, e1, e2, j, c, low, high):
    """Whether triangle ``j``'s extent along axis ``c`` meets ``[low, high]``."""
    p, q, r = v0[j, c], v0[j, c] + e1[j, c], v0[j, c] + e2[j, c]
    return not (low > max(p, q, r) or high < min(p, q, r))


@_kernel
def _near(a, b, include, flags, rot, trans, wlo, whi, node0, tri0, lo, hi, left, start, count, v0, e1, e2, normal,
          steep, limit, pad, out):
    stack = np.empty(_STACK, np.int64)
    sa = np.empty(3)
    sb = np.empty(3)
    for i in range(a.shape[0]):
        out[i] = False
        for k in range(flags.shape[0]):
            if out[i]:
                break
            if (flags[k] & include) == 0:
                continue
            tilted = abs(rot[k, 1, 1] - 1.0) > 1e-12  # its normals' vertical parts are not its faces' slopes
            if not tilted and not steep[node0[k]]:
                continue
            apart = False
            for c in range(3):
                if min(a[i, c], b[i, c]) - pad > whi[k, c] or max(a[i, c], b[i, c]) + pad < wlo[k, c]:
                    apart = True
            if apart:
                continue
            if tilted:
                out[i] = True
                continue
            for c in range(3):  # the ends in the mesh's frame (R^T (p - t))
                sa[c] = ((a[i, 0] - trans[k, 0]) * rot[k, 0, c] + (a[i, 1] - trans[k, 1]) * rot[k, 1, c]
                         + (a[i, 2] - trans[k, 2]) * rot[k, 2, c])
                sb[c] = ((b[i, 0] - trans[k, 0]) * rot[k, 0, c] + (b[i, 1] - trans[k, 1]) * rot[k, 1, c]
                         + (b[i, 2] - trans[k, 2]) * rot[k, 2, c])
            l0, l1, l2 = min(sa[0], sb[0]) - pad, min(sa[1], sb[1]) - pad, min(sa[2], sb[2]) - pad
            h0, h1, h2 = max(sa[0], sb[0]) + pad, max(sa[1], sb[1]) + pad, max(sa[2], sb[2]) + pad
            stack[0] = node0[k]
            sp = 1
            while sp > 0 and not out[i]:
                sp -= 1
                nd = stack[sp]
                if not steep[nd] or l0 > hi[nd, 0] or h0 < lo[nd, 0] or l1 > hi[nd, 1] or h1 < lo[nd, 1] \
                        or l2 > hi[nd, 2] or h2 < lo[nd, 2]:
                    continue
                if left[nd] < 0:
                    for j in range(start[nd], start[nd] + count[nd]):
                        tj = tri0[k] + j
                        if not abs(normal[tj, 1]) < limit:
                            continue
                        if _spans(v0, e1, e2, tj, 0, l0, h0) and _spans(v0, e1, e2, tj, 1, l1, h1) \
                                and _spans(v0, e1, e2, tj, 2, l2, h2):
                            out[i] = True
                            break
                    continue
                stack[sp] = node0[k] + left[nd]
                stack[sp + 1] = node0[k] + left[nd] + 1
                sp += 2


def near_steep(packed: Packed, a: np.ndarray, b: np.ndarray, max_slope_deg: float, include: int) -> np.ndarray:
    """``(n,)`` bool: whether a face of the meshes of ``include`` steeper than ``max_slope_deg`` lies near
    each segment ``a -> b`` (``(n, 3)`` world points, metres). False is certain (no cast along the segment
    can hit such a face); True is conservative. Non-finite rows are True (the caller decides about them)."""
    a = np.ascontiguousarray(a, np.float64).reshape(-1, 3)
    b = np.ascontiguousarray(b, np.float64).reshape(-1, 3)
    n = a.shape[0]
    out = np.zeros(n, bool)
    if not n or not packed.any(include):
        return out
    steep, limit, some = steep_nodes(packed, max_slope_deg)
    sel = (packed.flags & include) != 0
    if some or np.any(np.abs(packed.rot[sel, 1, 1] - 1.0) > 1e-12):
        _near(a, b, include, *packed.instances(), *packed.nodes(), packed.v0, packed.e1, packed.e2, packed.normal,
              steep, limit, PAD, out)
    out |= ~(np.isfinite(a).all(axis=1) & np.isfinite(b).all(axis=1))
    return out
