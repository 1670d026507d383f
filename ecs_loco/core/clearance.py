"""How far apart two legs' bones are: capsule-capsule distances (numpy only, batched).

A bone is a capsule: the segment between two joints swollen by the bone's
radius. Two capsules touch where the distance between their segments is
less than the sum of their radii; by how much is the contact's depth.

Batch contract: segment ends ``(..., 3)`` world points (broadcasting
together), radii ``(...)`` metres; results ``(...)``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit
from ecs_loco.core.vec import clamp, dot

__all__ = ["bone_pairs", "capsule_depth", "chain_depth", "excess_overlap", "partner_overlap", "segment_distance",
           "touching_bones"]

#: Squared segment lengths (m²) below this are treated as points (no direction to project on).
_DEGENERATE = 1e-18
#: Slack (m) a pair of legs' bounding boxes must be apart by, beyond what could touch, to be
#: skipped untested: far above the rounding of a distance in world coordinates, far below any gap that matters.
BOUND_SLACK = 1e-6


def segment_distance(p0: npt.ArrayLike, p1: npt.ArrayLike, q0: npt.ArrayLike,
                     q1: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(d, s, t)``: the least distance between segments ``p0→p1`` and ``q0→q1`` and where it is.

    ``p0``, ``p1``, ``q0``, ``q1`` ``(..., 3)``; ``d`` ``(...)`` m, ``s`` and
    ``t`` ``(...)`` in [0, 1] the fractions along each segment of the
    closest points (one pair of them where the segments are parallel).
    Segments of zero length are points.
    """
    p0 = np.asarray(p0, np.float64)
    q0 = np.asarray(q0, np.float64)
    u = np.asarray(p1, np.float64) - p0
    v = np.asarray(q1, np.float64) - q0
    r = p0 - q0
    a, e = dot(u, u), dot(v, v)
    b, c, f = dot(u, v), dot(u, r), dot(v, r)
    a_pt, e_pt = a <= _DEGENERATE, e <= _DEGENERATE
    a_safe, e_safe = np.where(a_pt, 1.0, a), np.where(e_pt, 1.0, e)
    denom = a * e - b * b
    # Closest point on p's line to q's line, clamped to the segment (any s where they are parallel).
    s = np.where(denom > _DEGENERATE * np.maximum(a * e, 1.0), (b * f - c * e) / np.where(denom > 0.0, denom, 1.0),
                 0.0)
    s = clamp(s, 0.0, 1.0)
    # The point of q nearest p(s); where it falls off q's ends, clamp it and recompute s.
    t = (b * s + f) / e_safe
    t_lo, t_hi = t < 0.0, t > 1.0
    t = clamp(t, 0.0, 1.0)
    s = np.where(t_lo, clamp(-c / a_safe, 0.0, 1.0), np.where(t_hi, clamp((b - c) / a_safe, 0.0, 1.0), s))
    # Degenerate segments: a point against a segment, or two points.
    s = np.where(a_pt, 0.0, np.where(e_pt, clamp(-c / a_safe, 0.0, 1.0), s))
    t = np.where(e_pt, 0.0, np.where(a_pt, clamp(f / e_safe, 0.0, 1.0), t))
    gap = r + u * s[..., None] - v * t[..., None]
    return np.sqrt(dot(gap, gap)), s, t


def capsule_depth(p0: npt.ArrayLike, p1: npt.ArrayLike, rp: npt.ArrayLike, q0: npt.ArrayLike, q1: npt.ArrayLike,
                  rq: npt.ArrayLike) -> np.ndarray:
    """``(...)`` m by which capsules ``p0→p1`` of radius ``rp`` and ``q0→q1`` of radius ``rq`` overlap.

    ``rp + rq`` less the distance between the segments
    (:func:`segment_distance`): positive where the capsules touch, negative
    (the gap between them) where they do not.
    """
    d, _, _ = segment_distance(p0, p1, q0, q1)
    return np.asarray(rp, np.float64) + np.asarray(rq, np.float64) - d


@jit.twinned
def chain_depth(a: npt.ArrayLike, ra: npt.ArrayLike, b: npt.ArrayLike, rb: npt.ArrayLike) -> np.ndarray:
    """``(...)`` m: the deepest overlap of any bone of chain ``a`` with any bone of chain ``b``.

    ``a`` ``(..., Ja, 3)`` and ``b`` ``(..., Jb, 3)`` joints (bone ``k`` from
    joint ``k`` to ``k+1``), ``ra`` ``(..., Ja-1)`` and ``rb`` ``(..., Jb-1)``
    their bones' radii (:func:`capsule_depth`; negative: the least gap).
    A padded bone (zero length and radius at a shorter chain's tip) never
    overlaps more than the real bone that ends there.
    """
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    ra = np.asarray(ra, np.float64)
    rb = np.asarray(rb, np.float64)
    depth = capsule_depth(a[..., :-1, None, :], a[..., 1:, None, :], ra[..., :, None],
                          b[..., None, :-1, :], b[..., None, 1:, :], rb[..., None, :])
    return depth.max(axis=(-2, -1))


def _box_gap(lo_a: np.ndarray, hi_a: np.ndarray, lo_b: np.ndarray, hi_b: np.ndarray) -> np.ndarray:
    """``(...)`` m: the distance between boxes ``[lo_a, hi_a]`` and ``[lo_b, hi_b]`` (corners ``(..., 3)``)."""
    gap = np.maximum(np.maximum(lo_b - hi_a, lo_a - hi_b), 0.0)
    return np.sqrt(dot(gap, gap))


@jit.twinned
def excess_overlap(a: npt.ArrayLike, ra: npt.ArrayLike, b: npt.ArrayLike, rb: npt.ArrayLike, allowed: npt.ArrayLike,
                   row: npt.ArrayLike, exact: npt.ArrayLike | None = None,
                   moments: npt.ArrayLike | None = None) -> np.ndarray:
    """``(m,)`` m: how far each of ``m`` foreseen chains comes deeper into ``K`` others than allowed, at any moment.

    Entry ``i`` is a stepping chain foreseen at ``S`` moments, ``a`` ``(m, S,
    Ja, 3)`` world joints, tested against row ``row[i]`` ``(m,)`` int of the
    per-row arrays: ``ra`` ``(n, Ja-1)`` its bones' radii, ``b`` ``(n, K, S, Jb,
    3)`` the other chains at the same moments, ``rb`` ``(n, K, Jb-1)`` theirs and
    ``allowed`` ``(n, K)`` m the overlap each pair may have (``inf``: never
    tested). The result is the largest
    ``chain_depth(a[i, s], ra[r], b[r, k, s], rb[r, k]) - allowed[r, k]`` (``r =
    row[i]``) over ``k`` and ``s`` where that is positive, else 0.0 (finite joints).

    Pairs whose joints' bounding boxes are further apart than their largest
    radii, less the allowed overlap, plus :data:`BOUND_SLACK`, cannot come too
    close and are not measured: the result is that of measuring every pair.
    ``exact`` ``(m,)`` bool (None: all True): where False, an entry that comes
    too close gives ``inf`` instead of how far (its measure may stop at the
    first pair found too close); a clear entry gives 0.0 either way.
    ``moments`` ``(S,)`` int (None: ``b`` has the same ``S`` moments as ``a``):
    the moment of ``b``'s ``(n, K, S_b, Jb, 3)`` each moment of ``a`` is
    tested against, so a subset of moments needs no copy of ``b``.

    Raises:
        ValueError: the shapes do not fit together, ``row`` is not integers in ``[0, n)``, ``exact`` not bool
            of ``row``'s shape or ``moments`` not integers in ``[0, S_b)``.
    """
    a, ra, b, rb, allowed = (np.asarray(x, np.float64) for x in (a, ra, b, rb, allowed))
    row = np.asarray(row)
    exact = np.ones(row.shape, bool) if exact is None else np.asarray(exact)
    if exact.shape != row.shape or exact.dtype != np.bool_:
        raise ValueError(f"exact must be None or bool of the shape of row {row.shape}, got {exact.dtype} {exact.shape}")
    if moments is not None:
        moments = np.asarray(moments)
        if a.ndim != 4 or b.ndim != 5 or moments.shape != a.shape[1:2] or moments.dtype.kind not in "iu" \
                or (moments.size and (moments.min() < 0 or moments.max() >= b.shape[2])):
            raise ValueError(f"moments must be (S,) integers in [0, S_b) for a {a.shape} and b {b.shape}, "
                             f"got {moments!r}")
        b = b[:, :, moments]
    if a.ndim != 4 or b.ndim != 5 or a.shape[-1] != 3 or b.shape[-1] != 3 or b.shape[2] != a.shape[1] \
            or ra.shape != (b.shape[0], a.shape[2] - 1) or rb.shape != b.shape[:2] + (b.shape[3] - 1,) \
            or allowed.shape != b.shape[:2] or row.shape != a.shape[:1]:
        raise ValueError(f"excess_overlap needs a (m, S, Ja, 3), ra (n, Ja-1), b (n, K, S, Jb, 3), rb (n, K, Jb-1), "
                         f"allowed (n, K), row (m,); got {a.shape}, {ra.shape}, {b.shape}, {rb.shape}, "
                         f"{allowed.shape}, {row.shape}")
    if row.size and (row.dtype.kind not in "iu" or row.min() < 0 or row.max() >= b.shape[0]):
        raise ValueError(f"row must be integers in [0, {b.shape[0]}), got {row!r}")
    m = a.shape[0]
    worst = np.full(m, -np.inf)
    if a.size and b.size and a.shape[2] > 1 and b.shape[3] > 1:
        gap = _box_gap(a.min(axis=-2)[:, None], a.max(axis=-2)[:, None], b.min(axis=-2)[row], b.max(axis=-2)[row])
        reach = (ra.max(axis=-1)[:, None] + rb.max(axis=-1)) - allowed                          # (n, K)
        e, k, s = np.nonzero(gap <= reach[row][..., None] + BOUND_SLACK)
        if len(e):
            r = row[e]
            over = chain_depth(a[e, s], ra[r], b[r, k, s], rb[r, k]) - allowed[r, k]
            np.maximum.at(worst, e, over)
    return np.where(worst > 0.0, np.where(exact, worst, np.inf), 0.0)


def partner_overlap(a: npt.ArrayLike, ra: npt.ArrayLike, b: npt.ArrayLike, rb: npt.ArrayLike,
                    allowed: npt.ArrayLike) -> np.ndarray:
    """``(m, K)`` m: how far each of ``m`` foreseen chains comes deeper into each of its ``K`` others than allowed.

    ``a`` ``(m, S, Ja, 3)`` world joints of a chain at ``S`` moments, ``ra``
    ``(m, Ja-1)`` its bones' radii, ``b`` ``(m, K, S, Jb, 3)`` the other
    chains at the same moments, ``rb`` ``(m, K, Jb-1)`` theirs, ``allowed``
    ``(m, K)`` m the overlap each pair may have (``inf``: never counted).
    Each entry is the largest ``chain_depth(a[i, s], ra[i], b[i, k, s],
    rb[i, k]) - allowed[i, k]`` over the moments ``s`` (negative: the least
    gap beyond what is allowed; ``-inf`` where not counted).

    Raises:
        ValueError: the shapes do not fit together.
    """
    a, ra, b, rb, allowed = (np.asarray(x, np.float64) for x in (a, ra, b, rb, allowed))
    if a.ndim != 4 or b.ndim != 5 or b.shape[0] != a.shape[0] or b.shape[2] != a.shape[1] or a.shape[-1] != 3 \
            or b.shape[-1] != 3 or ra.shape != (a.shape[0], a.shape[2] - 1) or rb.shape != b.shape[:2] + (b.shape[3] - 1,) \
            or allowed.shape != b.shape[:2]:
        raise ValueError(f"partner_overlap needs a (m, S, Ja, 3), ra (m, Ja-1), b (m, K, S, Jb, 3), rb (m, K, Jb-1), "
                         f"allowed (m, K); got {a.shape}, {ra.shape}, {b.shape}, {rb.shape}, {allowed.shape}")
    m, K, S = b.shape[:3]
    if m * K * S == 0:
        return np.full((m, K), -np.inf)
    shape = (m, K, S)
    depth = chain_depth(np.broadcast_to(a[:, None], shape + a.shape[2:]),
                        np.broadcast_to(ra[:, None, None], shape + ra.shape[1:]), b,
                        np.broadcast_to(rb[:, :, None], shape + rb.shape[2:]))
    over = depth.max(axis=-1) - allowed
    return np.where(np.isfinite(allowed), over, -np.inf)


def bone_pairs(group: npt.ArrayLike, bone_count: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                                         np.ndarray]:
    """Every pair of bones of two different limbs in one group: ``(limb_a, bone_a, limb_b, bone_b)``, each ``(P,)``.

    ``group`` ``(L,)`` int: the group (creature) of each limb, negative for
    none (left out); ``bone_count`` ``(L,)`` int: bones per limb. Each pair
    is listed once, ``limb_a < limb_b``.
    """
    group = np.asarray(group, np.int64).reshape(-1)
    bone_count = np.asarray(bone_count, np.int64).reshape(-1)
    if group.shape != bone_count.shape:
        raise ValueError(f"group and bone_count must have the same length, got {group.shape} and {bone_count.shape}")
    # Limbs sorted by group; each pairs with the limbs after it in its group (no L x L table).
    order = np.argsort(group, kind="stable")
    order = order[group[order] >= 0]
    g = group[order]
    end = np.searchsorted(g, g, side="right")
    later = end - np.arange(len(g)) - 1
    first = np.repeat(np.arange(len(g)), later)
    second = np.arange(int(later.sum())) - np.repeat(np.cumsum(later) - later, later) + first + 1
    a, b = np.minimum(order[first], order[second]), np.maximum(order[first], order[second])
    na, nb = bone_count[a], bone_count[b]
    per = na * nb
    pair = np.repeat(np.arange(len(a)), per)
    k = np.arange(int(per.sum())) - np.repeat(np.cumsum(per) - per, per)
    return a[pair], k // nb[pair], b[pair], k % nb[pair]


def touching_bones(joints: npt.ArrayLike, radii: npt.ArrayLike,
                   pairs: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """``(L, J-1)`` bool: the bones that overlap a bone of another limb of their group (to draw them as touching).

    ``joints`` ``(L, J, 3)`` world joints, ``radii`` ``(L, J-1)`` bone radii,
    ``pairs`` the bone pairs to test (:func:`bone_pairs`).
    """
    joints = np.asarray(joints, np.float64)
    radii = np.asarray(radii, np.float64)
    la, ka, lb, kb = pairs
    out = np.zeros(radii.shape, bool)
    if len(la) == 0:
        return out
    depth = capsule_depth(joints[la, ka], joints[la, ka + 1], radii[la, ka], joints[lb, kb], joints[lb, kb + 1],
                          radii[lb, kb])
    hit = depth > 0.0
    out[la[hit], ka[hit]] = True
    out[lb[hit], kb[hit]] = True
    return out
