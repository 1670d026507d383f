"""Batched FABRIK for chains of any length, solved in the plane of root, target and hint.

FABRIK (Aristidou & Lasenby 2011) alternates a backward pass (tip pinned to
the target, each joint pulled onto the line to the next one at its bone's
length) and a forward pass (root pinned, the same from the root) until the
tip is within tolerance or an iteration cap is hit. Out of reach, the chain
simply lines up toward the target.

This solver starts every solve from a given pose (the rest pose carried by
the body, so nothing drifts from tick to tick) *pre-bent into the plane*
through the root A, the target T and the hint H: each bone keeps the angle it
makes in its own rest plane (root→rest tip, toward the hint), now measured
from A→T toward H. Both passes keep points that start in a plane, aiming at a
target in it, in that plane; so the whole solve is planar and runs on 2-D
coordinates ``(x along A→T, y toward H)``, which keeps every knee on the side
the rest pose bends it (toward the hint) and makes hinge limits signed planar
angles. A last analytic step puts the tip on the target
exactly (law of cosines on two rigid halves of the chain, split where it is
most bent, keeping the knee's side) wherever that fits the limits, so a
reachable target is hit to rounding rather than to the tolerance.

Limits (optional, per row): interior angles at inner joints in
``[hinge_min, hinge_max]`` (radians; π = straight) on the side the rest pose
bends, and the first bone within ``cone`` of ``cone_axis``, both enforced on
every forward pass, so the returned pose respects them exactly. The cone is
met within the solve plane: when the plane does not cut the cone, the first
bone takes the in-plane direction nearest it.

Batch contract: ``joints (..., J, 3)``, ``target``/``hint``/``cone_axis``
``(..., 3)``, ``cone (...)``, hinge bounds ``(..., J-2)``; one solve handles
chains of one joint count. Python loops run per iteration and per joint
index, never per chain; converged chains drop out of later iterations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ecs_loco.core.limits import clamp_signed
from ecs_loco.core.vec import clamp

__all__ = ["DEFAULT_MAX_ITERATIONS", "DEFAULT_TOLERANCE", "FabrikResult", "solve_fabrik"]

#: Tip-to-target distance (m) under which a chain counts as solved before the final exact step.
DEFAULT_TOLERANCE = 1e-4
#: Iteration cap (one backward plus one forward pass each).
DEFAULT_MAX_ITERATIONS = 40

_TINY = 1e-12
#: Rest bend (radians) above which a joint keeps the side it bends to at rest.
_SIDED_BEND = math.radians(15.0)
#: Slack (radians) when checking that the exact final step respects the limits.
_LIMIT_SLACK = 1e-9


@dataclass(frozen=True, slots=True, eq=False)
class FabrikResult:
    """``joints (..., J, 3)`` world; ``error (...)`` tip-to-target metres; ``iterations`` used (max over chains)."""

    joints: np.ndarray
    error: np.ndarray
    iterations: int


def _dot(a, b):
    return np.sum(a * b, axis=-1)


def _normal_part(v, e):
    return v - e * _dot(v, e)[..., None]


def _pick_unit(*candidates):
    """Per row, the first candidate ``(n, 3)`` with non-zero length, normalised (the last must never vanish)."""
    out = None
    done = None
    for c in candidates:
        n = np.sqrt(_dot(c, c))
        ok = n > 1e-9
        u = c / np.where(ok, n, 1.0)[:, None]
        if out is None:
            out, done = u, ok
        else:
            out = np.where(done[:, None], out, u)
            done = done | ok
    return out


def _any_normal(e):
    """A unit vector normal to each unit ``e`` ``(n, 3)``."""
    ref = np.where((np.abs(e[:, 1]) < 0.9)[:, None], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0])
    return _pick_unit(_normal_part(ref, e))


def _plane(A, toward, hint, fallback_y):
    """Unit ``ex`` along A→toward and ``ey`` normal to it toward the hint (``(n, 3)`` each)."""
    ex = _pick_unit(toward - A, fallback_y[1], np.broadcast_to([0.0, -1.0, 0.0], A.shape))
    ey = _pick_unit(_normal_part(hint - A, ex), _normal_part(fallback_y[0], ex), _any_normal(ex))
    return ex, ey


def _wrap(a):
    return np.remainder(a + math.pi, 2.0 * math.pi) - math.pi


def solve_fabrik(
    joints: npt.ArrayLike,
    target: npt.ArrayLike,
    hint: npt.ArrayLike,
    *,
    tolerance: float = DEFAULT_TOLERANCE,
    max_iterations: int = DEFAULT_MAX_ITERATIONS,
    hinge_min: npt.ArrayLike | None = None,
    hinge_max: npt.ArrayLike | None = None,
    cone_axis: npt.ArrayLike | None = None,
    cone: npt.ArrayLike | None = None,
) -> FabrikResult:
    """Solve chains so each tip reaches its target, keeping the start pose's bend.

    Args:
        joints: ``(..., J, 3)`` start pose, world, root first (``J >= 3``);
            the root stays put and bone lengths are taken from it.
        target: ``(..., 3)`` where each tip should go.
        hint: ``(..., 3)`` a point on the side the knees should bend toward.
        tolerance: metres; a chain stops iterating once its tip is this near.
        max_iterations: cap on backward+forward pass pairs (>= 1).
        hinge_min, hinge_max: ``None`` or ``(..., J-2)`` interior angles in
            radians, ``0 <= min <= max <= π``; both or neither.
        cone_axis, cone: ``None`` or ``(..., 3)`` unit rest direction of the
            first bone and ``(...)`` its largest allowed angle, radians in
            (0, π]; both or neither.

    Returns:
        :class:`FabrikResult`. Never NaN for finite inputs; an unreachable
        target gets the chain pointing straight at it (as straight as the
        limits allow).

    Raises:
        ValueError: bad shapes (naming the argument), ``J < 3``, a bad
            tolerance or iteration cap, or a half-given limit pair.
    """
    P = np.asarray(joints, np.float64)
    if P.ndim < 2 or P.shape[-1] != 3 or P.shape[-2] < 3:
        raise ValueError(f"joints must have shape (..., J, 3) with J >= 3, got shape {P.shape}")
    batch, J = P.shape[:-2], P.shape[-2]
    T = _batched("target", target, batch)
    H = _batched("hint", hint, batch)
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance > 0):
        raise ValueError(f"tolerance must be a finite number of metres > 0, got {tolerance!r}")
    if isinstance(max_iterations, bool) or not isinstance(max_iterations, (int, np.integer)) or max_iterations < 1:
        raise ValueError(f"max_iterations must be an int >= 1, got {max_iterations!r}")
    if (hinge_min is None) != (hinge_max is None):
        raise ValueError("hinge_min and hinge_max must be given together")
    if (cone_axis is None) != (cone is None):
        raise ValueError("cone_axis and cone must be given together")
    n = int(np.prod(batch, dtype=np.int64))
    P = P.reshape(n, J, 3)
    T = T.reshape(n, 3)
    H = H.reshape(n, 3)
    limited = hinge_min is not None or cone is not None
    if hinge_min is not None:
        lo_in = np.broadcast_to(np.asarray(hinge_min, np.float64), batch + (J - 2,)).reshape(n, J - 2)
        hi_in = np.broadcast_to(np.asarray(hinge_max, np.float64), batch + (J - 2,)).reshape(n, J - 2)
    else:
        lo_in = np.zeros((n, J - 2))
        hi_in = np.full((n, J - 2), math.pi)
    if cone is not None:
        cax = _batched("cone_axis", cone_axis, batch).reshape(n, 3)
        cang = np.broadcast_to(np.asarray(cone, np.float64), batch).reshape(n)
    else:
        cax = np.zeros((n, 3))
        cang = np.full(n, math.pi)

    A = P[:, 0]
    bones = np.diff(P, axis=1)  # (n, J-1, 3)
    lengths = np.sqrt(_dot(bones, bones))
    total = lengths.sum(axis=1)

    # The start pose's own plane (root→its tip, toward the hint) and the solve plane.
    rx, ry = _plane(A, P[:, -1], H, (P[:, 1] - A, P[:, 1] - A))
    ex, ey = _plane(A, T, H, (P[:, 1] - A, P[:, -1] - A))
    phi0 = np.arctan2(_dot(bones, ry[:, None]), _dot(bones, rx[:, None]))  # (n, J-1)
    # A start pose bowed away from the hint is mirrored: the hint sets the overall bend.
    bow = (lengths[:, :-1] * np.sin(phi0[:, :-1])).cumsum(axis=1).sum(axis=1)
    phi0 = np.where((bow < 0.0)[:, None], -phi0, phi0)
    rest_bend = _wrap(phi0[:, 1:] - phi0[:, :-1])
    # A joint nearly straight at rest has no side worth keeping: it may bend either way.
    side = np.where(np.abs(rest_bend) > _SIDED_BEND, np.sign(rest_bend), 0.0)

    v = T - A
    d = np.sqrt(_dot(v, v))
    reachable = d < total
    # Straight at the target out of reach; else the pre-bent start pose, opened up or
    # closed (every bone angle scaled) until its tip is about as far out as the target:
    # FABRIK is slow to straighten or fold a chain, and quick from there.
    phi = np.where(reachable[:, None], _opened(phi0, lengths, d), 0.0)
    X = np.zeros((n, J))
    Y = np.zeros((n, J))
    X[:, 1:] = np.cumsum(lengths * np.cos(phi), axis=1)
    Y[:, 1:] = np.cumsum(lengths * np.sin(phi), axis=1)

    # Signed bend intervals (bend = turn from one bone to the next, on the rest side)
    # and the cone as an interval of in-plane angles around psi.
    bend_lo = math.pi - hi_in
    bend_hi = math.pi - lo_in
    ax, ay = _dot(cax, ex), _dot(cax, ey)
    m = np.hypot(ax, ay)
    psi = np.arctan2(ay, ax)
    ccos = np.cos(cang)
    ratio = np.where(m > _TINY, ccos / np.where(m > _TINY, m, 1.0), np.where(ccos <= 0.0, -2.0, 2.0))
    beta = np.arccos(clamp(ratio, -1.0, 1.0))

    # The passes run on joint-major (J, m) copies: each joint's coordinates are one
    # contiguous row, several times faster to combine than strided columns.
    lT, sideT, loT, hiT = (np.ascontiguousarray(a.T) for a in (lengths, side, bend_lo, bend_hi))

    def forward(x, y, sel):
        lk = lT[:, sel]
        if limited:
            ps, bt, sd, lo_, hi_ = psi[sel], beta[sel], sideT[:, sel], loT[:, sel], hiT[:, sel]
        x[0] = 0.0
        y[0] = 0.0
        prev = None
        for k in range(J - 1):
            dx = x[k + 1] - x[k]
            dy = y[k + 1] - y[k]
            if limited:
                ang = np.arctan2(dy, dx)
                if k == 0:
                    ang = ps + clamp_signed(ang - ps, -bt, bt)
                else:
                    ang = _limit_bend(ang, prev, sd[k - 1], lo_[k - 1], hi_[k - 1])
                prev = ang
                ux, uy = np.cos(ang), np.sin(ang)
            else:
                ux, uy = _unit2(dx, dy, 1.0, 0.0)
            np.multiply(lk[k], ux, out=x[k + 1])
            x[k + 1] += x[k]
            np.multiply(lk[k], uy, out=y[k + 1])
            y[k + 1] += y[k]

    def backward(x, y, sel):
        lk = lT[:, sel]
        x[J - 1] = d[sel]
        y[J - 1] = 0.0
        for k in range(J - 2, -1, -1):
            ux, uy = _unit2(x[k] - x[k + 1], y[k] - y[k + 1], -1.0, 0.0)
            np.multiply(lk[k], ux, out=x[k])
            x[k] += x[k + 1]
            np.multiply(lk[k], uy, out=y[k])
            y[k] += y[k + 1]

    XT = np.ascontiguousarray(X.T)
    YT = np.ascontiguousarray(Y.T)
    everything = slice(None)
    if limited:
        # The start pose (straight, for unreachable targets) made to respect the limits.
        forward(XT, YT, everything)
    used = 0
    for it in range(max_iterations):
        err = np.hypot(XT[-1] - d, YT[-1])
        active = (err > tolerance) & reachable
        if not active.any():
            break
        used = it + 1
        if active.all():
            backward(XT, YT, everything)
            forward(XT, YT, everything)
            continue
        rows = np.flatnonzero(active)
        x, y = XT[:, rows], YT[:, rows]
        backward(x, y, rows)
        forward(x, y, rows)
        XT[:, rows], YT[:, rows] = x, y
    X, Y = np.ascontiguousarray(XT.T), np.ascontiguousarray(YT.T)

    _exact_finish(X, Y, d, reachable, limited, side, bend_lo, bend_hi, psi, beta)
    err = np.hypot(X[:, -1] - d, Y[:, -1])
    out = A[:, None, :] + X[..., None] * ex[:, None, :] + Y[..., None] * ey[:, None, :]
    return FabrikResult(out.reshape(batch + (J, 3)), err.reshape(batch), used)


#: Bisection steps for the opening factor of the start pose (2^-n of its range).
_OPEN_STEPS = 12
#: How much further than the start pose the start may be bent for a near target.
_CLOSE_MAX = 2.0


def _chord(phi, lengths):
    cx = (lengths * np.cos(phi)).sum(axis=1)
    cy = (lengths * np.sin(phi)).sum(axis=1)
    return np.hypot(cx, cy), np.arctan2(cy, cx)


def _opened(phi0, lengths, d):
    """Bone angles ``s * phi0`` turned so the chord lies on +x, ``s`` putting the tip about ``d`` out.

    ``s`` in [0, :data:`_CLOSE_MAX`] by bisection (0 = straight, 1 = the start
    pose, more = bent further the same way), never past a half turn at a joint.
    """
    bends = np.abs(np.diff(phi0, axis=1))
    widest = np.max(np.concatenate([np.abs(phi0[:, :1]), bends], axis=1), axis=1)
    a = np.zeros(len(d))
    b = np.minimum(_CLOSE_MAX, (math.pi - 0.05) / np.maximum(widest, 1e-9))
    for _ in range(_OPEN_STEPS):
        mid = 0.5 * (a + b)
        far = _chord(phi0 * mid[:, None], lengths)[0] > d
        a = np.where(far, mid, a)
        b = np.where(far, b, mid)
    phi = phi0 * (0.5 * (a + b))[:, None]
    return phi - _chord(phi, lengths)[1][:, None]


def _batched(name, value, batch):
    arr = np.asarray(value, np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got shape {arr.shape}")
    try:
        return np.broadcast_to(arr, batch + (3,))
    except ValueError:
        raise ValueError(f"{name} with shape {arr.shape} does not broadcast against the chains' batch {batch}") from None


def _unit2(dx, dy, fx, fy):
    r = np.hypot(dx, dy)
    ok = r > _TINY
    inv = 1.0 / np.where(ok, r, 1.0)
    return np.where(ok, dx * inv, fx), np.where(ok, dy * inv, fy)


def _limit_bend(ang, prev, side, lo, hi):
    """Bone angle ``ang`` with its turn from ``prev`` clamped into ``[lo, hi]`` on the rest ``side``."""
    bend = _wrap(ang - prev)
    s = np.where(side != 0, side, np.where(bend >= 0.0, 1.0, -1.0))
    return prev + s * clamp_signed(s * bend, lo, hi)


def _bend_ok(ang, prev, side, lo, hi):
    bend = _wrap(ang - prev)
    s = np.where(side != 0, side, np.where(bend >= 0.0, 1.0, -1.0))
    b = s * bend
    return (b >= lo - _LIMIT_SLACK) & (b <= hi + _LIMIT_SLACK)


def _exact_finish(X, Y, d, reachable, limited, side, bend_lo, bend_hi, psi, beta):
    """Put the tip on the target exactly, in place, by one two-bone step over rigid halves.

    The chain is split at the inner joint ``m`` with the most slack: joints
    ``0..m`` turn rigidly about the root and joints ``m..J-1`` rigidly about
    joint ``m`` (law of cosines on the two chords, the knee kept on its side).
    Only the bend at ``m`` and the first bone's angle change, so bone lengths
    and all other bends stay exactly; rows where that breaks a limit, or no
    split fits, keep their pose.
    """
    n, J = X.shape
    ar = np.arange(n)
    tipx, tipy = X[:, -1:], Y[:, -1:]
    a = np.hypot(X[:, 1:-1], Y[:, 1:-1])  # (n, J-2) chord root→m
    b = np.hypot(tipx - X[:, 1:-1], tipy - Y[:, 1:-1])  # chord m→tip
    dd = d[:, None]
    slack = np.minimum(a + b - dd, dd - np.abs(a - b))
    k = np.argmax(slack, axis=1)
    m = k + 1
    best = slack[ar, k]
    ok = reachable & (best > 0.0) & (d > _TINY) & (np.hypot(tipx[:, 0] - d, tipy[:, 0]) > 0.0)
    if not ok.any():
        return
    a, b = a[ar, k], b[ar, k]
    px, py = X[ar, m], Y[ar, m]
    a_s = np.where(ok, a, 1.0)
    d_s = np.where(ok, d, 1.0)
    cos_g = clamp((a * a + d * d - b * b) / (2.0 * a_s * d_s), -1.0, 1.0)
    sin_g = np.sqrt(1.0 - cos_g * cos_g)
    s = np.where(py < 0.0, -1.0, 1.0)  # the knee's side of the root→target line
    qx, qy = a * cos_g, s * a * sin_g
    turn_u = np.arctan2(qy, qx) - np.arctan2(py, px)
    turn_l = np.arctan2(-qy, d - qx) - np.arctan2(tipy[:, 0] - py, tipx[:, 0] - px)
    if limited:
        a0 = np.arctan2(Y[:, 1], X[:, 1])
        ok &= np.abs(_wrap(a0 + turn_u - psi)) <= beta + _LIMIT_SLACK
        before = np.arctan2(Y[ar, m] - Y[ar, m - 1], X[ar, m] - X[ar, m - 1]) + turn_u
        after = np.arctan2(Y[ar, m + 1] - Y[ar, m], X[ar, m + 1] - X[ar, m]) + turn_l
        ok &= _bend_ok(after, before, side[ar, k], bend_lo[ar, k], bend_hi[ar, k])
    cu, su = np.cos(turn_u)[:, None], np.sin(turn_u)[:, None]
    cl, sl = np.cos(turn_l)[:, None], np.sin(turn_l)[:, None]
    ux, uy = X * cu - Y * su, X * su + Y * cu
    rx, ry = X - px[:, None], Y - py[:, None]
    lx, ly = qx[:, None] + rx * cl - ry * sl, qy[:, None] + rx * sl + ry * cl
    upper = np.arange(J)[None, :] <= m[:, None]
    take = ok[:, None]
    X[:] = np.where(take, np.where(upper, ux, lx), X)
    Y[:] = np.where(take, np.where(upper, uy, ly), Y)
    # The tip lands on (d, 0) up to rounding; make it exact (a bone changes by that rounding).
    X[:, -1] = np.where(ok, d, X[:, -1])
    Y[:, -1] = np.where(ok, 0.0, Y[:, -1])
