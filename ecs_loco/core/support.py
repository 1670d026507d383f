"""Stability margin: how far the centre of mass sits inside the support polygon.

The support polygon of a creature is the convex hull of its planted feet,
projected on the ground plane ``(x, z)``. The *margin* is the signed distance
of the projected centre of mass (COM) to that polygon:

* COM strictly inside: ``+`` distance to the nearest hull edge;
* COM on the boundary: ``0``;
* COM outside: ``-`` Euclidean distance to the hull.

Degenerate polygons follow the same rule. Two distinct feet (or any number of
collinear ones) span a segment, which has no inside, so the margin is minus the
distance to the segment (``0`` on it). One foot, or several feet on the same
spot, give minus the distance to that point. A creature with no planted foot
has no support at all and gets :data:`NO_SUPPORT`.

How it is computed
------------------
Everything is vectorised over the batch ``B``; the only Python loop runs over
the ``N`` foot slots. For every ordered pair ``(i, j)`` of feet the directed
line ``i -> j`` is a hull edge (hull on its left) when no foot lies to its
right by more than a tolerance. Every true hull edge passes this test, and every
pair that passes joins two feet, so the accepted segments lie inside the hull.
Hence

* if the COM is strictly on the left of every accepted edge it is inside, and
  the smallest of its distances to those edge lines is its distance to the
  boundary;
* otherwise it is outside (or on the boundary, or the hull is flat), and the
  smallest distance to the accepted segments (and to the feet themselves,
  which covers single feet) is its distance to the hull.

A flat hull accepts every edge in both directions, so the COM can never be
strictly left of all of them and the second branch handles segments without a
special case. Unplanted slots are replaced by a copy of a planted foot, which
changes no hull, so padded slots may hold any value, NaN included.

The tolerance is ``REL_EPS`` times the spread of the creature's feet (the
larger side of their bounding box), so it follows the creature's size; feet
closer together than it count as one, and points within it of a line count as
on it. Coordinates are taken relative to the feet's centroid first, so large
world coordinates do not cost precision.
"""

from __future__ import annotations

import threading
from functools import lru_cache
from typing import Any

import numpy as np

__all__ = ["NO_SUPPORT", "REL_EPS", "support_margin"]

#: Margin of a creature with no planted foot, in metres. A large finite
#: negative number rather than ``-inf`` so that sums, means and comparisons
#: stay well-behaved; it is far below any margin a creature of game size can
#: have. Test ``planted.any(axis=1)`` to tell "no support" apart from a COM
#: that really is a billion metres away.
NO_SUPPORT: float = -1e9

#: Geometric tolerance relative to the spread of a creature's feet.
REL_EPS: float = 1e-11


def _validate(points: Any, planted: Any, com: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 3 or pts.shape[2] != 2:
        raise ValueError(f"points must have shape (B, N, 2), got {pts.shape}")
    batch, feet = pts.shape[:2]

    mask = np.asarray(planted)
    if mask.shape != (batch, feet):
        raise ValueError(
            f"planted must have shape (B, N) = {(batch, feet)} to match points, got {mask.shape}"
        )
    if mask.dtype != np.bool_:
        raise TypeError(f"planted must be a boolean array, got dtype {mask.dtype}")

    c = np.asarray(com, dtype=np.float64)
    if c.shape != (batch, 2):
        raise ValueError(f"com must have shape (B, 2) = {(batch, 2)} to match points, got {c.shape}")

    if not np.isfinite(c).all():
        raise ValueError("com must be finite")
    if not np.isfinite(pts[mask]).all():
        raise ValueError("points must be finite where planted is True")
    return pts, mask, c


def support_margin(points: Any, planted: Any, com: Any) -> np.ndarray:
    """Signed stability margin of each creature.

    Parameters
    ----------
    points:
        ``(B, N, 2)`` foot positions on the ground plane ``(x, z)``, metres,
        world frame. Slots whose ``planted`` entry is False are ignored (their
        values may be anything, even NaN).
    planted:
        ``(B, N)`` bool, True for feet on the ground.
    com:
        ``(B, 2)`` centre of mass projected on the ground plane ``(x, z)``.

    Returns
    -------
    numpy.ndarray
        ``(B,)`` float64 margin in metres: distance to the nearest edge of the
        support polygon when the COM is inside, minus the distance to the
        polygon when outside, :data:`NO_SUPPORT` when nothing is planted.
        Always finite.

    Raises
    ------
    ValueError
        If a shape is wrong (the message names the argument and the shape it
        got) or ``com`` / a planted foot is not finite.
    TypeError
        If ``planted`` is not boolean.
    """
    pts, mask, c = _validate(points, planted, com)
    batch, feet = mask.shape
    out = np.full(batch, NO_SUPPORT, dtype=np.float64)
    if batch == 0 or feet == 0:
        return out
    margin = _kernel(pts, mask, c)
    np.copyto(out, margin, where=mask.any(axis=1))
    return out


@lru_cache(maxsize=None)
def _pairs(feet: int) -> tuple[np.ndarray, np.ndarray]:
    first, second = np.triu_indices(feet, 1)
    return first, second


_local = threading.local()


def _workspace(count: int, shape: tuple[int, int]) -> np.ndarray:
    """``count`` float64 scratch arrays of ``shape``, reused across calls.

    Fresh large arrays are paid for in page faults on every call; keeping one
    buffer per thread (up to ``_WORKSPACE_LIMIT`` bytes) avoids that.
    """
    size = count * shape[0] * shape[1]
    buf = getattr(_local, "buf", None)
    if buf is None or buf.size < size:
        buf = np.empty(size, dtype=np.float64)
        if buf.nbytes <= _WORKSPACE_LIMIT:
            _local.buf = buf
    return buf[:size].reshape(count, *shape)


_WORKSPACE_LIMIT = 64 * 2**20


def _kernel(pts: np.ndarray, mask: np.ndarray, c: np.ndarray) -> np.ndarray:
    batch, feet = mask.shape
    cols = np.arange(batch)
    has_feet = mask.any(axis=1)

    # Batch on the last axis keeps every inner numpy loop B long.
    # Unplanted slots become copies of the first planted foot (or of the COM
    # for creatures with none): duplicates change no hull.
    planted_t = mask.T
    first = mask.argmax(axis=1)
    cx, cz = c[:, 0], c[:, 1]
    fill_x = np.where(has_feet, pts[cols, first, 0], cx)
    fill_z = np.where(has_feet, pts[cols, first, 1], cz)
    x = np.where(planted_t, pts[:, :, 0].T, fill_x)  # (N, B)
    z = np.where(planted_t, pts[:, :, 1].T, fill_z)

    # Relative to the feet's centroid, divided by the power of two that brings
    # the feet into [-1, 1): exact scaling, and squares cannot overflow.
    ref_x = x.mean(axis=0)
    ref_z = z.mean(axis=0)
    x -= ref_x
    z -= ref_z
    cx = cx - ref_x
    cz = cz - ref_z
    reach = np.maximum(np.abs(x).max(axis=0), np.abs(z).max(axis=0))
    # Feet all on one spot: size the arithmetic by the COM instead.
    reach = np.where(reach > 0.0, reach, np.maximum(np.abs(cx), np.abs(cz)))
    power = np.frexp(np.where(reach > 0.0, reach, 1.0))[1]  # reach < 2**power
    # A COM more than 2**60 feet-sizes away is, to double precision, as far
    # from the hull as from its nearest foot; measure it directly and keep it
    # out of the scaled arithmetic, where it could overflow.
    far = np.maximum(np.abs(cx), np.abs(cz)) > np.ldexp(1.0, power + 60)
    far_margin = -np.hypot(cx - x, cz - z).min(axis=0)
    cx = np.where(far, 0.0, cx)
    cz = np.where(far, 0.0, cz)
    x = np.ldexp(x, -power)
    z = np.ldexp(z, -power)
    cx = np.ldexp(cx, -power)
    cz = np.ldexp(cz, -power)
    spread = np.maximum(x.max(axis=0) - x.min(axis=0), z.max(axis=0) - z.min(axis=0))
    tol = REL_EPS * spread  # (B,)

    # Unordered pairs i < j; the edge test of j -> i is the mirror of i -> j.
    first_i, second_j = _pairs(feet)
    xi, zi, dx, dz, w, lo, hi, term, tmp = _workspace(9, (first_i.size, batch))
    np.take(x, first_i, axis=0, out=xi, mode="clip")
    np.take(z, first_i, axis=0, out=zi, mode="clip")
    np.take(x, second_j, axis=0, out=dx, mode="clip")
    np.take(z, second_j, axis=0, out=dz, mode="clip")
    dx -= xi
    dz -= zi
    # cross(d, p_k - p_i) = cross(d, p_k) - w with w = cross(d, p_i); the error
    # stays proportional to |d| because every |p| <= 1.
    np.multiply(dx, zi, out=w)
    np.multiply(dz, xi, out=tmp)
    w -= tmp
    lo.fill(np.inf)
    hi.fill(-np.inf)
    for k in range(feet):
        np.multiply(dx, z[k], out=term)
        np.multiply(dz, x[k], out=tmp)
        term -= tmp
        np.minimum(lo, term, out=lo)
        np.maximum(hi, term, out=hi)
    lo -= w
    hi -= w

    length = term
    np.multiply(dx, dx, out=length)
    np.multiply(dz, dz, out=tmp)
    length += tmp
    np.sqrt(length, out=length)
    slack = np.multiply(length, tol, out=tmp)
    usable = length > tol
    # i -> j has the hull on its left: nothing right of it beyond the slack.
    forward = np.add(lo, slack, out=lo) >= 0.0
    forward &= usable
    # j -> i likewise: nothing left of i -> j beyond the slack.
    backward = np.subtract(hi, slack, out=hi) <= 0.0
    backward &= usable
    edge = forward | backward
    np.copyto(length, 1.0, where=~usable)

    # COM relative to foot i.
    ex = np.subtract(cx, xi, out=xi)
    ez = np.subtract(cz, zi, out=zi)

    # Signed distance of the COM left of line i -> j.
    left = np.multiply(dx, ez, out=w)
    left -= np.multiply(dz, ex, out=tmp)
    left /= length
    # (masked reductions via ``where=`` are several times slower than this)
    inner = np.minimum(
        np.where(forward, left, np.inf).min(axis=0, initial=np.inf),
        -np.where(backward, left, -np.inf).max(axis=0, initial=-np.inf),
    )
    inside = edge.any(axis=0) & (inner > 0.0)

    # Squared distance to segment i-j.
    t = np.multiply(dx, ex, out=lo)
    t += np.multiply(dz, ez, out=tmp)
    t /= np.multiply(length, length, out=tmp)
    np.clip(t, 0.0, 1.0, out=t)
    rx = np.subtract(ex, np.multiply(t, dx, out=tmp), out=tmp)
    rz = np.subtract(ez, np.multiply(t, dz, out=hi), out=hi)
    rx *= rx
    rz *= rz
    rx += rz
    seg = np.sqrt(np.where(edge, rx, np.inf).min(axis=0, initial=np.inf))
    ex = cx - x
    ez = cz - z
    nearest_foot = np.sqrt((ex * ex + ez * ez).min(axis=0))

    margin = np.ldexp(np.where(inside, inner, -np.minimum(seg, nearest_foot)), power)
    return np.where(far, far_margin, margin)
