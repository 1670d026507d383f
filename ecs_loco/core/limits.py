"""Joint-limit kernels: hinge ranges at inner joints and a cone at the root.

A limb's limits (see :class:`components.JointLimits`) are, per inner joint,
the *interior* angle allowed between the two bones meeting there (180° = the
leg straight through that joint, small = folded shut), and at the root a cone:
the largest angle between the first bone and its rest direction (carried by
the body). Angles here are radians; the component speaks degrees.

Batch contract: points and directions ``(..., 3)``, angles and lengths
``(...)``, all broadcasting; numpy only, no Python loop over limbs. Every
kernel has a scalar twin in ``tests/scalar_ik.py``.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from ecs_loco.core.vec import clamp, dot

__all__ = [
    "DEFAULT_CONE_DEG",
    "DEFAULT_FOLD_DEG",
    "clamp_distance",
    "clamp_signed",
    "clamp_to_cone",
    "cone_two_bone",
    "default_limits",
    "hinge_reach",
    "interior_angle",
    "validate_limits",
]

#: Default smallest interior angle of an inner joint (a joint folds no tighter than this).
DEFAULT_FOLD_DEG = 12.0
#: Default root cone: the first bone stays within this of its rest direction.
DEFAULT_CONE_DEG = 150.0

_TINY = 1e-12


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _unit(v, fallback=None):
    n = np.sqrt(_dot(v, v))
    ok = n > _TINY
    out = v / np.where(ok, n, 1.0)[..., None]
    if fallback is not None:
        out = np.where(ok[..., None], out, fallback)
    return out, n


def interior_angle(a: npt.ArrayLike, b: npt.ArrayLike, c: npt.ArrayLike) -> np.ndarray:
    """Interior angle (radians, in [0, π]) at ``b`` between ``b→a`` and ``b→c``; π where a bone has no length."""
    u = np.asarray(a, np.float64) - b
    v = np.asarray(c, np.float64) - b
    # atan2 of |u×v| and u·v: accurate near 0 and π, where acos is not.
    s = np.sqrt(_dot(np.cross(u, v), np.cross(u, v)))
    cth = _dot(u, v)
    out = np.arctan2(s, cth)
    return np.where((s == 0) & (cth == 0), math.pi, out)


def hinge_reach(l1: npt.ArrayLike, l2: npt.ArrayLike, min_angle: npt.ArrayLike,
                max_angle: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``(d_min, d_max)``: root-to-tip distances of a two-bone chain whose interior angle lies in the range.

    ``l1``, ``l2`` bone lengths, ``min_angle <= max_angle`` in [0, π], all ``(...)``.
    The distance grows with the angle (law of cosines), so the ends map to the ends.
    """
    l1, l2 = np.asarray(l1, np.float64), np.asarray(l2, np.float64)

    def dist(t):
        # |AC|² = (l1 - l2)² + 2 l1 l2 (1 - cos t), written without cancellation near t = 0.
        s = np.sin(0.5 * np.asarray(t, np.float64))
        return np.sqrt((l1 - l2) ** 2 + 4.0 * l1 * l2 * s * s)

    return dist(min_angle), dist(max_angle)


def outside_band(d: np.ndarray, lo: npt.ArrayLike, hi: npt.ArrayLike) -> np.ndarray:
    """``(n,)`` bool: distances ``d`` below ``lo`` or above ``hi`` (all ``(n,)``)."""
    return (d < lo) | (d > hi)


def outside_cone(root: np.ndarray, mid: np.ndarray, rest_mid: np.ndarray, cos_min: npt.ArrayLike) -> np.ndarray:
    """``(n,)`` bool: first segments ``mid - root`` whose dot product with ``rest_mid - root`` is below ``cos_min``.

    Points ``(n, 3)``; ``cos_min`` ``(n,)`` (the cone test of two-bone limbs, on unnormalised segments as IK
    keeps its threshold).
    """
    return dot(mid - root, rest_mid - root) < cos_min


def clamp_distance(root: npt.ArrayLike, target: npt.ArrayLike, d_min: npt.ArrayLike,
                   d_max: npt.ArrayLike) -> np.ndarray:
    """``target`` moved along the ray from ``root`` so its distance lies in ``[d_min, d_max]`` ``(..., 3)``.

    A target on the root stays where it is (no direction to move it along).
    """
    root = np.asarray(root, np.float64)
    v = np.asarray(target, np.float64) - root
    d = np.sqrt(_dot(v, v))
    r = clamp(d, d_min, d_max)
    scale = np.where(d > _TINY, r / np.where(d > _TINY, d, 1.0), 1.0)
    return root + v * scale[..., None]


def clamp_to_cone(direction: npt.ArrayLike, axis: npt.ArrayLike, max_angle: npt.ArrayLike) -> np.ndarray:
    """``direction`` turned toward the unit ``axis`` until within ``max_angle`` of it; length kept ``(..., 3)``.

    Turns in the plane of the two; a direction exactly opposite the axis has no
    such plane and turns about any axis normal to it.
    """
    d = np.asarray(direction, np.float64)
    a = np.asarray(axis, np.float64)
    d, n = _unit(d)
    c = _dot(d, a)
    w = d - a * c[..., None]
    # Any normal to the axis for a direction along it (only used when it is exactly opposite).
    alt = np.cross(a, np.where(np.abs(a[..., :1]) < 0.9, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    w, _ = _unit(w, _unit(alt)[0])
    max_angle = np.asarray(max_angle, np.float64)
    cm = np.cos(max_angle)
    out = a * cm[..., None] + w * np.sin(max_angle)[..., None]
    inside = (c >= cm)[..., None]
    return np.where(inside, d, out) * n[..., None]


def _rotate(v, axis, cos_t, sin_t):
    """Rodrigues: ``v`` turned about unit ``axis`` by the angle with cosine/sine given."""
    k = _dot(axis, v)[..., None]
    return v * cos_t[..., None] + np.cross(axis, v) * sin_t[..., None] + axis * k * (1.0 - cos_t)[..., None]


def cone_two_bone(root: npt.ArrayLike, mid: npt.ArrayLike, tip: npt.ArrayLike, axis: npt.ArrayLike,
                  max_angle: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Keep a solved two-bone chain's first bone within ``max_angle`` of the unit ``axis``.

    Args ``(..., 3)`` world points and rest direction, ``max_angle (...)``
    radians. Where the bone is already inside nothing moves. Otherwise the knee
    first swings about root→tip (the tip stays put) to the nearest swing that
    fits the cone; when no swing fits, the swing that comes closest is taken
    and the whole chain turns rigidly about the root onto the cone's edge (the
    tip then misses by the least rigid turn). Returns ``(mid, tip)``; bone
    lengths and the knee's interior angle are kept.
    """
    A = np.asarray(root, np.float64)
    B = np.asarray(mid, np.float64)
    C = np.asarray(tip, np.float64)
    a = np.asarray(axis, np.float64)
    max_angle = np.asarray(max_angle, np.float64)
    ab = B - A
    e, l1 = _unit(ab)
    cm = np.cos(max_angle)
    out_of_cone = _dot(e, a) < cm
    if not np.any(out_of_cone):
        return np.array(B, copy=True), np.array(C, copy=True)
    shape = np.broadcast_shapes(A.shape, B.shape, C.shape, a.shape, max_angle.shape + (3,))
    A, B, C, a = (np.broadcast_to(x, shape) for x in (A, B, C, a))
    cm = np.broadcast_to(cm, shape[:-1])
    t, _ = _unit(C - A, e)
    # Upper bone = l1 (cos α t + sin α (cos φ p + sin φ q)), p the axis' part normal to t.
    cos_al = _dot(e, t)
    sin_al = np.sqrt(np.maximum(1.0 - cos_al * cos_al, 0.0))
    u, _ = _unit(e - t * cos_al[..., None])  # current knee direction normal to t
    at = _dot(a, t)
    p_raw = a - t * at[..., None]
    p, pm = _unit(p_raw, u)
    q = np.cross(t, p)
    phi0 = np.arctan2(_dot(u, q), _dot(u, p))
    # Best swing (φ = 0) reaches cos = cos α (a·t) + sin α |p|; the cone needs >= cos(max).
    den = sin_al * pm
    need = (cm - cos_al * at) / np.where(den > _TINY, den, 1.0)
    feasible = (den > _TINY) & (need <= 1.0)
    phi_edge = np.arccos(clamp(need, -1.0, 1.0))
    phi = np.where(feasible, np.sign(phi0) * np.minimum(np.abs(phi0), phi_edge), 0.0)
    u_new = p * np.cos(phi)[..., None] + q * np.sin(phi)[..., None]
    ab_new = (t * cos_al[..., None] + u_new * sin_al[..., None]) * l1[..., None]
    B_new = A + ab_new
    C_new = np.array(C, copy=True)
    # No swing fits: turn the whole chain about the root so the bone lands on the cone's edge.
    rigid = ~feasible
    if np.any(rigid & out_of_cone):
        e2, _ = _unit(ab_new, e)
        c2 = clamp(_dot(e2, a), -1.0, 1.0)
        axis_r, an = _unit(np.cross(e2, a))
        ang = np.arccos(c2) - max_angle
        turn = rigid & out_of_cone & (an > _TINY) & (ang > 0)
        ct, st = np.where(turn, np.cos(ang), 1.0), np.where(turn, np.sin(ang), 0.0)
        B_new = np.where(turn[..., None], A + _rotate(ab_new, axis_r, ct, st), B_new)
        C_new = np.where(turn[..., None], A + _rotate(C - A, axis_r, ct, st), C_new)
    keep = ~out_of_cone[..., None]
    return np.where(keep, B, B_new), np.where(keep, C, C_new)


def clamp_signed(angle: npt.ArrayLike, lo: npt.ArrayLike, hi: npt.ArrayLike) -> np.ndarray:
    """Planar angles wrapped to (-π, π] and clamped into ``[lo, hi]`` (radians, ``lo <= hi``), ``(...)``.

    An angle outside the interval goes to the nearer end measured round the circle.
    """
    a = np.asarray(angle, np.float64)
    a = np.remainder(a + math.pi, 2.0 * math.pi) - math.pi
    lo = np.asarray(lo, np.float64)
    hi = np.asarray(hi, np.float64)
    inside = (a >= lo) & (a <= hi)
    to_lo = np.remainder(lo - a, 2.0 * math.pi)
    to_hi = np.remainder(a - hi, 2.0 * math.pi)
    return np.where(inside, a, np.where(to_lo <= to_hi, lo, hi))


def validate_limits(hinge_min_deg: npt.ArrayLike, hinge_max_deg: npt.ArrayLike, cone_deg: float, joints: int | None = None,
                    label: str = "JointLimits") -> tuple[np.ndarray, np.ndarray, float]:
    """Check limit values (degrees); return them as float64 arrays ``(Q,)``, ``(Q,)`` and a float.

    Raises ValueError naming the field and the bad value: a hinge bound outside
    [0, 180], a minimum above its maximum, a cone outside (0, 180], non-finite
    values, mismatched lengths, or (with ``joints``) not one entry per inner joint;
    TypeError for a cone that is not a number.
    """
    lo = np.atleast_1d(np.asarray(hinge_min_deg, np.float64))
    hi = np.atleast_1d(np.asarray(hinge_max_deg, np.float64))
    for name, arr in (("hinge_min_deg", lo), ("hinge_max_deg", hi)):
        if arr.ndim != 1:
            raise ValueError(f"{label}.{name} must be one value per inner joint, got shape {arr.shape}")
        bad = ~(np.isfinite(arr) & (arr >= 0.0) & (arr <= 180.0))
        if bad.any():
            raise ValueError(f"{label}.{name} must lie in [0, 180] degrees, got {float(arr[bad][0])!r}")
    if lo.shape != hi.shape:
        raise ValueError(f"{label}.hinge_min_deg has {lo.size} entries but hinge_max_deg has {hi.size}")
    if joints is not None and lo.size != joints - 2:
        raise ValueError(
            f"{label}.hinge_min_deg must have one entry per inner joint ({joints - 2} for {joints} joints), got {lo.size}"
        )
    over = lo > hi
    if over.any():
        k = int(np.argmax(over))
        raise ValueError(f"{label}.hinge_min_deg[{k}] = {lo[k]!r} exceeds hinge_max_deg[{k}] = {hi[k]!r}")
    if isinstance(cone_deg, bool) or not isinstance(cone_deg, (int, float, np.integer, np.floating)):
        raise TypeError(f"{label}.cone_deg must be a number of degrees, got {cone_deg!r}")
    cone = float(cone_deg)
    if not (math.isfinite(cone) and 0.0 < cone <= 180.0):
        raise ValueError(f"{label}.cone_deg must lie in (0, 180] degrees, got {cone!r}")
    return lo, hi, cone


def default_limits(rest_joints: npt.ArrayLike, *, fold_deg: float = DEFAULT_FOLD_DEG,
                   cone_deg: float = DEFAULT_CONE_DEG) -> tuple[np.ndarray, np.ndarray, float]:
    """Generous limits for a rest chain ``(J, 3)``: ``(hinge_min_deg, hinge_max_deg, cone_deg)``.

    Each inner joint may open to straight and fold to ``fold_deg`` (or
    tighter, if its rest pose is already tighter: half its rest angle, floored
    to a degree); the first bone stays within ``cone_deg`` of its rest
    direction. Walking never needs more: these catch only poses a real joint
    cannot take.
    """
    j = np.asarray(rest_joints, np.float64)
    rest = np.degrees(interior_angle(j[:-2], j[1:-1], j[2:]))
    lo = np.minimum(fold_deg, np.floor(rest * 0.5))
    return lo, np.full(len(rest), 180.0), cone_deg
