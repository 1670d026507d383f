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
the ``N`` foot slots (``O(B N^3)`` work in all). For a pair of feet ``(i, j)``
the directed line ``i -> j`` is accepted as a hull edge (hull on its left) when
no foot lies to its right by more than a tolerance; ``j -> i`` is the mirror
test, so each unordered pair is examined once. Every true hull edge is
accepted, and every accepted segment joins two feet and so lies in the hull.
Hence

* if the COM is strictly left of every accepted edge it is inside, and the
  smallest of its distances to those edge lines is its distance to the
  boundary;
* otherwise it is outside (or on the boundary, or the hull is flat), and the
  smallest distance to the accepted segments (and to the feet themselves,
  which covers single feet) is its distance to the hull.

A flat hull accepts its edges in both directions, so the COM is never strictly
left of all of them and the second branch handles segments without a special
case. Unplanted slots are replaced by copies of a planted foot, which changes
no hull, so padded slots may hold any value, NaN included; slots unplanted in
the whole batch are dropped before any work is done.

Robustness: coordinates are taken relative to the feet's centroid and scaled
by a power of two (exactly) so the feet fit in ``[-1, 1)``; large world
coordinates cost no precision and squares cannot overflow. The tolerance is
:data:`REL_EPS` times the spread of the creature's feet (the larger side of
their bounding box): feet closer together than that count as one, and a foot
that near a line counts as on it, so duplicates and collinear feet are decided
consistently; the margin is off by at most about that much. A COM more than
``2**60`` feet-spreads away is measured to the nearest foot directly, which is
the same to double precision.

Performance: scratch arrays are kept per thread between calls (up to
``_WORKSPACE_LIMIT`` bytes; 8.6 MB for ``B=1000, N=16``), because fresh arrays
of that size cost page faults on every call.
"""

from __future__ import annotations

import threading
from functools import lru_cache
from typing import Any

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.vec import clamp

__all__ = ["NO_SUPPORT", "REL_EPS", "groups_intact", "margin_floor", "support_margin"]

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
        Always finite (for coordinates whose differences do not overflow).

    Raises
    ------
    ValueError
        If a shape is wrong (the message names the argument and the shape it
        got) or ``com`` / a planted foot is not finite.
    TypeError
        If ``planted`` is not boolean.
    """
    pts, mask, c = _validate(points, planted, com)
    batch = mask.shape[0]
    out = np.full(batch, NO_SUPPORT, dtype=np.float64)
    # Slots unplanted in every creature (padding) cost work and change nothing.
    live = mask.any(axis=0)
    if not live.all():
        pts = pts[:, live]
        mask = mask[:, live]
    if batch == 0 or mask.shape[1] == 0:
        return out

    has_feet = mask.any(axis=1)
    # Batch on the last axis keeps every inner numpy loop B long. Unplanted
    # slots become copies of the first planted foot (of the COM for creatures
    # with none): duplicates change no hull.
    first = pts[np.arange(batch), mask.argmax(axis=1)]
    fill_x = np.where(has_feet, first[:, 0], c[:, 0])
    fill_z = np.where(has_feet, first[:, 1], c[:, 1])
    cols = np.ascontiguousarray(pts.transpose(2, 1, 0))  # (2, N, B)
    planted_t = np.ascontiguousarray(mask.T)
    x = np.where(planted_t, cols[0], fill_x)  # (N, B), C order
    z = np.where(planted_t, cols[1], fill_z)
    if not (np.isfinite(x).all() and np.isfinite(z).all()):
        raise ValueError("points must be finite where planted is True")

    np.copyto(out, _margin(x, z, c[:, 0], c[:, 1]), where=has_feet)
    return out


@lru_cache(maxsize=None)
def _pairs(feet: int) -> tuple[np.ndarray, np.ndarray]:
    first, second = np.triu_indices(feet, 1)
    return first, second


_local = threading.local()

_BIG = 2.0**900  # added to masked entries before a min; dwarfs any real value
_FLOOR = 2.0**-500  # floor on pair lengths, so that their squares stay normal
#: A centre of mass more than this many feet-spreads away is measured to its nearest foot directly.
_FAR = 2.0**60

_WORKSPACE_LIMIT = 64 * 2**20  # bytes kept per thread between calls


def _workspace(count: int, shape: tuple[int, int]) -> np.ndarray:
    """``count`` float64 scratch arrays of ``shape``, reused across calls.

    Fresh arrays of this size are paid for in page faults on every call;
    keeping one buffer per thread (up to ``_WORKSPACE_LIMIT`` bytes) avoids
    that. Callers never return views of it.
    """
    size = count * shape[0] * shape[1]
    buf = getattr(_local, "buf", None)
    if buf is None or buf.size < size:
        buf = np.empty(size, dtype=np.float64)
        if buf.nbytes <= _WORKSPACE_LIMIT:
            _local.buf = buf
    return buf[:size].reshape(count, *shape)


@jit.twinned
def _margin(x: np.ndarray, z: np.ndarray, cx: np.ndarray, cz: np.ndarray) -> np.ndarray:
    """Margins from feet ``x, z`` of shape (N, B), all planted, and COM ``cx, cz`` (B,)."""
    feet, batch = x.shape
    # Relative to the feet's centroid, times the power of two that brings the
    # feet into [-1, 1): the scaling is exact and squares cannot overflow.
    ref_x = x.mean(axis=0)
    ref_z = z.mean(axis=0)
    x = x - ref_x
    z = z - ref_z
    cx = cx - ref_x
    cz = cz - ref_z
    reach = np.maximum(np.abs(x).max(axis=0), np.abs(z).max(axis=0))
    com_reach = np.maximum(np.abs(cx), np.abs(cz))
    # Feet all on one spot: size the arithmetic by the COM instead.
    reach = np.where(reach > 0.0, reach, com_reach)
    power = np.frexp(np.where(reach > 0.0, reach, 1.0))[1].clip(-1000, 1000)
    shrink = np.ldexp(1.0, -power)
    grow = np.ldexp(1.0, power)
    # A COM more than 2**60 feet-sizes away is, to double precision, as far
    # from the hull as from its nearest foot: measure that directly and keep
    # the COM out of the scaled arithmetic, where it could overflow.
    with np.errstate(over="ignore"):
        far = com_reach * shrink > _FAR
    far_any = bool(far.any())
    if far_any:
        far_margin = -np.hypot(cx - x, cz - z).min(axis=0)
        cx = np.where(far, 0.0, cx)
        cz = np.where(far, 0.0, cz)
    x *= shrink
    z *= shrink
    cx = cx * shrink
    cz = cz * shrink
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
    # stays proportional to |d| because every |p| < 1.
    np.multiply(dx, zi, out=w)
    w -= np.multiply(dz, xi, out=tmp)
    lo.fill(np.inf)
    hi.fill(-np.inf)
    for k in range(feet):
        np.multiply(dx, z[k], out=term)
        np.multiply(dz, x[k], out=tmp)
        np.subtract(term, tmp, out=term)
        np.minimum(lo, term, out=lo)
        np.maximum(hi, term, out=hi)
    lo -= w
    hi -= w

    length = np.multiply(dx, dx, out=term)
    length += np.multiply(dz, dz, out=tmp)
    np.sqrt(length, out=length)
    slack = np.multiply(length, tol, out=tmp)
    short = length <= tol
    # i -> j has the hull on its left unless some foot is right of it by more
    # than the slack; j -> i likewise with "left".
    not_forward = np.add(lo, slack, out=lo) < 0.0
    not_forward |= short
    not_backward = np.subtract(hi, slack, out=hi) > 0.0
    not_backward |= short
    not_edge = not_forward & not_backward
    # Only masked pairs can be this short; the floor keeps their (ignored)
    # quotients finite.
    np.maximum(length, _FLOOR, out=length)

    # COM relative to foot i.
    ex = np.subtract(cx, xi, out=xi)
    ez = np.subtract(cz, zi, out=zi)

    # Signed distance of the COM left of line i -> j. Masking is done by
    # adding _BIG to the excluded entries: several times faster than
    # np.where or reductions with where=.
    left = np.multiply(dx, ez, out=w)
    left -= np.multiply(dz, ex, out=tmp)
    left /= length
    masked = np.multiply(not_forward, _BIG, out=lo)
    masked += left
    inner = masked.min(axis=0, initial=_BIG)
    masked = np.multiply(not_backward, _BIG, out=lo)
    np.subtract(masked, left, out=masked)
    inner = np.minimum(inner, masked.min(axis=0, initial=_BIG))
    inside = (inner > 0.0) & ~not_edge.all(axis=0)

    # Squared distance to segment i-j.
    t = np.multiply(dx, ex, out=lo)
    t += np.multiply(dz, ez, out=tmp)
    t /= np.multiply(length, length, out=tmp)
    clamp(t, 0.0, 1.0, out=t)
    rx = np.subtract(ex, np.multiply(t, dx, out=tmp), out=tmp)
    rz = np.subtract(ez, np.multiply(t, dz, out=hi), out=hi)
    rx *= rx
    rz *= rz
    rx += rz
    rx += np.multiply(not_edge, _BIG, out=hi)
    seg = np.sqrt(rx.min(axis=0, initial=_BIG))
    ex = cx - x
    ez = cz - z
    nearest_foot = np.sqrt((ex * ex + ez * ez).min(axis=0))

    margin = np.where(inside, inner, -np.minimum(seg, nearest_foot)) * grow
    if far_any:
        margin = np.where(far, far_margin, margin)
    return margin


def margin_floor(points: Any, planted: Any, com: Any) -> np.ndarray:
    """A cheap lower bound ``(B,)`` on :func:`support_margin`.

    Same arguments as :func:`support_margin`. The planted feet, sorted by
    their angle round the centre of mass, are joined into a closed polygon.
    When the centre of mass is strictly left of every edge (each step round
    it turns by less than half a turn), the smallest distance from the centre
    of mass to an edge's line is returned: every ray from the centre of mass
    meets the polygon no nearer than that, at a point of the hull, so the disc
    of that radius lies in the support polygon. Elsewhere (fewer than three
    feet, the centre of mass on or outside the hull) the bound is ``-inf``.
    Never above the margin; equal to it when every planted foot is a corner of
    the hull (a foot tucked inside makes the bound smaller).

    For a caller that only needs to know whether the margin reaches some
    value: where the bound does, :func:`support_margin` need not run.

    Raises as :func:`support_margin` does for wrong shapes, dtypes and a
    non-finite ``com``.
    """
    pts, mask, c = _validate(points, planted, com)
    batch, feet = mask.shape
    out = np.full(batch, -np.inf)
    if batch == 0 or feet < 3:
        return out
    return _floor(pts, mask, c, out)


@jit.twinned
def _floor(pts: np.ndarray, mask: np.ndarray, c: np.ndarray, out: np.ndarray) -> np.ndarray:
    """:func:`margin_floor` of validated ``pts`` ``(B, N, 2)``, ``mask`` ``(B, N)``, ``c`` ``(B, 2)`` with
    ``N >= 3``, written into ``out`` ``(B,)`` (filled with ``-inf``) and returned."""
    feet = mask.shape[1]
    count = mask.sum(axis=1)
    with np.errstate(invalid="ignore"):
        x = np.where(mask, pts[..., 0] - c[:, :1], 0.0)
        z = np.where(mask, pts[..., 1] - c[:, 1:], 0.0)
        # Planted feet by angle round the COM, the rest after them (angles are at most pi).
        order = np.argsort(np.where(mask, np.arctan2(z, x), 4.0), axis=1, kind="stable")
    x = np.take_along_axis(x, order, axis=1)
    z = np.take_along_axis(z, order, axis=1)
    on = np.arange(feet) < count[:, None]
    nxt = (np.arange(feet) + 1) % np.maximum(count, 1)[:, None]
    xn = np.take_along_axis(x, nxt, axis=1)
    zn = np.take_along_axis(z, nxt, axis=1)
    cross = x * zn - z * xn  # twice the triangle (COM, foot, next foot): > 0 turning left
    ex, ez = xn - x, zn - z
    with np.errstate(divide="ignore", invalid="ignore"):
        dist = np.where(on, cross / np.sqrt(ex * ex + ez * ez), np.inf)
    finite = np.isfinite(np.where(on, x, 0.0)).all(axis=1) & np.isfinite(np.where(on, z, 0.0)).all(axis=1)
    ok = (count >= 3) & ~(on & ~(cross > 0.0)).any(axis=1) & finite
    out[ok] = dist.min(axis=1)[ok]
    return out


def groups_intact(was_planted: np.ndarray, planted: np.ndarray, x: np.ndarray, z: np.ndarray, was_x: np.ndarray,
                  was_z: np.ndarray, limb_group: np.ndarray, n_groups: int) -> np.ndarray:
    """``(G,)`` bool: no limb of the group that was planted (``was_planted`` ``(L,)``, at ``was_x, was_z``)
    has lifted (``planted`` ``(L,)``) or moved (now at ``x, z``) since; ``limb_group`` ``(L,)`` int.

    A support margin measured over those feet then still bounds the group's margin from below
    (:class:`ecs_loco.systems.gait.MarginBound`).
    """
    gone = was_planted & ~(planted & (x == was_x) & (z == was_z))
    return np.bincount(limb_group, weights=gone, minlength=n_groups) == 0
