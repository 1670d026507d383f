"""Analytic two-bone IK for whole batches of limbs, after Unity's SolveTwoBoneIK.

Conventions: right-handed world space, +Y up, metres, float64. A limb is a
chain root A -> mid B -> tip C; T is the target the tip should reach and H an
optional hint (pole) point the knee should turn towards. Every point argument
has shape ``(..., 3)`` and weights have shape ``(...)``; all of them broadcast
against each other and results take the broadcast shape. The kernel is fully
vectorised (no Python loop over limbs) and uses only arithmetic and square
roots.

What is solved is Animation Rigging 1.3.1's sequence (REFERENCE.md section 2):

1. effective target ``T = C + position_weight * (T_in - C)``;
2. bone lengths ``l1 = |AB|`` and ``l2 = |BC|`` are taken from the inputs;
3. the interior angle at B is solved by the law of cosines for ``|AT|``,
   clamped: beyond reach the leg goes straight at T, closer than
   ``|l1 - l2|`` it folds as far as it can;
4. the bend axis is ``AB x BC``; for a collinear chain ``(H - A) x BC`` when a
   hint is active, then ``AT x BC``, then the world up axis made normal to
   BC (world X instead when BC is vertical);
5. the mid bone turns by ``old - new`` about that axis, then the whole chain
   turns about A (minimal rotation) so that AC points along AT;
6. with a hint, the chain swings about AC by the angle θ from the knee's
   projection to the hint's projection (both in the plane normal to AC),
   reduced to ``θ' = 2 atan(hint_weight tan(θ/2))``; the tip stays put. As in
   Unity the swing is skipped when the knee's projection is no longer than
   ``sqrt(0.001) * (l1 + l2)``, and a hint weight of 0 disables the hint.

The steps are evaluated in closed form rather than one rotation after the
other: after step 5 the knee lies at angle α from AT (law of cosines in the
triangle l1, l2, |AC|) on the side given by the bend axis carried along by the
aim rotation, so only that axis is rotated. ``tests/scalar_ik.py`` runs the
literal step sequence and the tests check that both agree.

Deliberate differences from Unity, all in degenerate corners: the last bend
fallback is made normal to BC (Unity's raw +Y can be parallel to the bone and
then bends nothing); when AC points almost exactly away from AT the chain
first turns half a turn about its bend axis, so the knee stays in its plane;
the hint swing always turns about AC (Unity's half-turn case may use another
axis and move the tip); a zero-length bone leaves the interior angle alone
instead of dividing by zero.

Speed: temporaries live in per-thread scratch buffers reused across calls of
the same batch size, because touching freshly allocated pages costs several
times the arithmetic at these sizes.
"""

from __future__ import annotations

import threading
from math import prod

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.vec import clamp

if jit.AVAILABLE:
    from ecs_loco.core.jit import ik as _compiled

__all__ = ["solve_two_bone", "chain_reach"]

#: sin² of the angle below which two directions count as parallel.
_SIN2_PARALLEL = 1e-10
#: Squared lengths at or below this count as zero (lengths below 1e-100 m).
_FLOOR2 = 1e-200
#: Products of two lengths at or below this count as degenerate.
_FLOOR_L12 = 1e-150
#: |â + t̂|² below which the aim counts as a half turn (within 1e-6 rad of π).
_ANTIPARALLEL2 = 1e-12
#: Unity skips the hint when |AB projected|² <= this fraction of (l1 + l2)².
_HINT_MIN_ARM2 = 1e-3
#: Squared half-angle vector below which the hint swing is a clean half turn.
_HALF_TURN2 = 1e-30
#: Scratch workspaces kept per thread (one per batch size seen recently).
_SCRATCH_SIZES = 4


# ---------------------------------------------------------------------------
# Input handling
# ---------------------------------------------------------------------------

def _points(name, value):
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got shape {arr.shape}")
    return arr


def _batch_shape(named):
    """Broadcast the batch shapes of ``(name, batch_shape, full_shape)`` triples.

    Raises ValueError naming the first argument that does not fit.
    """
    shape = ()
    for name, batch, full in named:
        try:
            shape = np.broadcast_shapes(shape, batch)
        except ValueError:
            raise ValueError(
                f"{name} with shape {full} does not broadcast against the batch shape "
                f"{shape} of the preceding arguments"
            ) from None
    return shape


def _check_weight(name, w):
    ok = (w >= 0.0) & (w <= 1.0)  # False for NaN too
    if not np.all(ok):
        bad = w if w.ndim == 0 else w[~ok].flat[0]
        raise ValueError(f"{name} must lie in [0, 1], got {float(bad)!r}")


def _check_finite(name, arr):
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} contains non-finite values")


def _flat(w, batch, n):
    """A weight as a plain float if scalar, else broadcast to ``batch`` and flattened."""
    if w.ndim == 0:
        return float(w)
    return np.broadcast_to(w, batch).reshape(n)


# ---------------------------------------------------------------------------
# Scratch buffers and vector helpers on (3, n) arrays
# ---------------------------------------------------------------------------

class _Scratch:
    """Bump allocator over buffers that persist between calls of one batch size."""

    def __init__(self, n):
        self.n = n
        self.tmp = np.empty(n)  # private to the helpers below
        self._vecs = []
        self._scalars = []
        self._nv = 0
        self._ns = 0

    def reset(self):
        self._nv = 0
        self._ns = 0

    def vec(self):
        if self._nv == len(self._vecs):
            self._vecs.append(np.empty((3, self.n)))
        self._nv += 1
        return self._vecs[self._nv - 1]

    def scalar(self):
        if self._ns == len(self._scalars):
            self._scalars.append(np.empty(self.n))
        self._ns += 1
        return self._scalars[self._ns - 1]


_local = threading.local()


def _scratch(n):
    cache = getattr(_local, "cache", None)
    if cache is None:
        cache = _local.cache = {}
    ws = cache.pop(n, None) or _Scratch(n)
    cache[n] = ws  # most recent last
    while len(cache) > _SCRATCH_SIZES:
        del cache[next(iter(cache))]
    ws.reset()
    return ws


def _load(ws, arr, batch):
    """Copy a ``(..., 3)`` argument, broadcast to ``batch``, into a ``(3, n)`` buffer."""
    buf = ws.vec()
    np.copyto(buf.T.reshape(batch + (3,)), arr)
    return buf


def _dot(ws, u, v):
    out = ws.scalar()
    np.multiply(u[0], v[0], out=out)
    np.multiply(u[1], v[1], out=ws.tmp)
    out += ws.tmp
    np.multiply(u[2], v[2], out=ws.tmp)
    out += ws.tmp
    return out


def _cross(ws, u, v):
    out = ws.vec()
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        np.multiply(u[j], v[k], out=out[i])
        np.multiply(u[k], v[j], out=ws.tmp)
        out[i] -= ws.tmp
    return out


# Allocating versions, for the rare degenerate subsets.

def _cross_plain(u, v):
    return np.stack(
        [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    )


def _dot_plain(u, v):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


# ---------------------------------------------------------------------------
# Solver
# ---------------------------------------------------------------------------

def _collinear_frame(ab, bc, at, ah, hint_on):
    """Unit bone direction ``e1`` and bend axis ``k`` (``k ⊥ e1``) for collinear chains.

    Arguments are ``(3, m)`` (``hint_on``: ``(m,)``; ``ah`` may be None). This
    runs on the few collinear limbs only, so it allocates freely.
    """
    m = ab.shape[1]
    l1s = _dot_plain(ab, ab)
    l2s = _dot_plain(bc, bc)
    has_ab = l1s > _FLOOR2
    has_bc = l2s > _FLOOR2
    up = np.zeros((3, m))
    up[1] = 1.0
    e1 = np.where(has_ab, ab, np.where(has_bc, bc, up))
    e1 /= np.sqrt(_dot_plain(e1, e1))
    ref = np.where(has_bc, bc, e1)  # the bone the axis must be normal to
    ref_s = np.where(has_bc, l2s, 1.0)

    axis = np.empty((3, m))
    done = np.zeros(m, dtype=bool)
    levers = [] if ah is None else [(ah, hint_on)]
    levers.append((at, True))
    for lever, allowed in levers:
        c = _cross_plain(lever, ref)
        c2 = _dot_plain(c, c)
        ok = ~done & allowed & (c2 > _SIN2_PARALLEL * _dot_plain(lever, lever) * ref_s + _FLOOR2)
        axis[:, ok] = c[:, ok]
        done |= ok
    rest = ~done
    if rest.any():
        # World up made normal to the bone, or world X when the bone is vertical.
        r = ref[:, rest] / np.sqrt(ref_s[rest])
        y_up = -r * r[1]
        y_up[1] += 1.0
        x_side = -r * r[0]
        x_side[0] += 1.0
        axis[:, rest] = np.where(_dot_plain(y_up, y_up) > _SIN2_PARALLEL, y_up, x_side)
    axis -= e1 * _dot_plain(axis, e1)  # exactly normal to AB, even if only nearly straight
    axis /= np.sqrt(_dot_plain(axis, axis))
    return e1, axis


def _solve(ws, A, B, C, T, H, hint_weight, position_weight):
    """The kernel on ``(3, n)`` buffers (overwritten); returns ``(mid, tip)`` buffers."""
    S = ws.scalar
    if not (isinstance(position_weight, float) and position_weight == 1.0):
        T -= C
        T *= position_weight
        T += C
    bc = np.subtract(C, B, out=C)
    ab = np.subtract(B, A, out=B)
    at = np.subtract(T, A, out=T)
    ah = None if H is None else np.subtract(H, A, out=H)

    l1s = _dot(ws, ab, ab)
    l2s = _dot(ws, bc, bc)
    d2 = _dot(ws, at, at)
    l1 = np.sqrt(l1s, out=S())
    l2 = np.sqrt(l2s, out=S())
    d = np.sqrt(d2, out=S())
    reach = np.add(l1, l2, out=S())
    diff = np.subtract(l1, l2, out=S())
    shortest = np.abs(diff, out=S())
    r = clamp(d, shortest, reach, out=S())  # where the tip ends up from the root

    # Bend plane: unit AB (e1), unit bend axis (k) and f = k x e1 towards the tip.
    k = _cross(ws, ab, bc)
    n2 = _dot(ws, k, k)
    threshold = np.multiply(l1s, l2s, out=S())
    threshold *= _SIN2_PARALLEL
    threshold += _FLOOR2
    collinear = n2 <= threshold
    e1 = np.divide(ab, l1, out=ws.vec())
    k /= np.sqrt(n2, out=n2)
    if collinear.any():
        idx = np.flatnonzero(collinear)
        hint_on = None
        if ah is not None:
            hint_on = np.broadcast_to(np.asarray(hint_weight) > 0.0, collinear.shape)[idx]
        e1[:, idx], k[:, idx] = _collinear_frame(
            ab[:, idx], bc[:, idx], at[:, idx], None if ah is None else ah[:, idx], hint_on
        )
    f = _cross(ws, k, e1)

    # Angle α at the root between AB and the solved AC, by the law of cosines
    # with l1² - l2² written as (l1 - l2)(l1 + l2) (no cancellation when the
    # bones are nearly equal), and the sine from Heron's product, whose factors
    # are exactly 0 for a straight or a fully folded leg (r was clipped).
    den = np.multiply(l1, r, out=S())
    den *= 2.0
    cos_a = np.multiply(r, r, out=S())
    cos_a += np.multiply(diff, reach, out=ws.tmp)
    cos_a /= den
    clamp(cos_a, -1.0, 1.0, out=cos_a)
    sin_a = np.subtract(r, diff, out=S())
    factor = np.add(r, diff, out=diff)
    sin_a *= factor
    np.subtract(reach, r, out=factor)
    sin_a *= factor
    np.add(r, reach, out=factor)
    sin_a *= factor
    np.maximum(sin_a, 0.0, out=sin_a)
    np.sqrt(sin_a, out=sin_a)
    sin_a /= den
    no_angle = ~(den > _FLOOR_L12)
    # An upper bone vanishingly short beside the lower one (l1/l2 below ~1e-16) leaves both
    # terms to rounding, near 0 together; the angle at the root is then anything: take 0.
    lost = np.multiply(cos_a, cos_a, out=ws.tmp)
    lost += np.multiply(sin_a, sin_a, out=S())
    no_angle |= lost < 0.5
    if no_angle.any():
        cos_a[no_angle] = 1.0
        sin_a[no_angle] = 0.0

    # Tip direction after the mid rotation, then the aim onto AT.
    a_hat = e1
    a_hat *= cos_a
    f *= sin_a
    a_hat += f
    t_hat = np.divide(at, d, out=at)
    no_target = ~(d2 > _FLOOR2)
    if no_target.any():
        t_hat[:, no_target] = a_hat[:, no_target]  # nothing to aim at: no aim
    s = np.add(a_hat, t_hat, out=ws.vec())
    s2 = _dot(ws, s, s)  # 2 (1 + cos of the aim angle)
    anti = s2 < _ANTIPARALLEL2
    if anti.any():
        # Half turn about k first: the tip direction flips, k stays.
        s[:, anti] = t_hat[:, anti] - a_hat[:, anti]
        s2[anti] = _dot_plain(s[:, anti], s[:, anti])
    # The minimal rotation taking â to t̂ sends a vector k normal to â to
    # k - (â + t̂)(t̂·k)/(1 + â·t̂).
    coef = _dot(ws, t_hat, k)
    coef *= 2.0
    coef /= s2
    s *= coef
    k -= s
    u = _cross(ws, t_hat, k)  # unit knee direction, normal to AT

    if ah is not None:
        v = _cross(ws, t_hat, u)
        p = _dot(ws, ah, u)
        q = _dot(ws, ah, v)
        h2 = np.multiply(p, p, out=S())
        h2 += np.multiply(q, q, out=ws.tmp)  # |AH projected normal to AT|²
        ah2 = _dot(ws, ah, ah)
        arm2 = np.multiply(sin_a, sin_a, out=S())
        arm2 *= l1s
        np.multiply(reach, reach, out=ws.tmp)
        ws.tmp *= _HINT_MIN_ARM2
        on = arm2 > ws.tmp
        ah2 *= _SIN2_PARALLEL
        ah2 += _FLOOR2
        on &= h2 > ah2
        on &= np.asarray(hint_weight) > 0.0
        if on.any():
            inv_h = np.sqrt(h2, out=h2)
            np.divide(1.0, inv_h, out=inv_h)
            # (1 + cos θ, sin θ) points along the half angle θ/2; the weight
            # scales its sine part as Unity scales the quaternion's vector part.
            ch = np.multiply(p, inv_h, out=p)
            ch += 1.0
            np.maximum(ch, 0.0, out=ch)
            sh = np.multiply(q, inv_h, out=q)
            sh *= hint_weight
            norm2 = np.multiply(ch, ch, out=S())
            norm2 += np.multiply(sh, sh, out=ws.tmp)
            half_turn = norm2 < _HALF_TURN2
            if half_turn.any():
                sh[half_turn] = 1.0
                norm2[half_turn] = 1.0
            cos_w = np.multiply(ch, ch, out=S())
            cos_w -= np.multiply(sh, sh, out=ws.tmp)
            cos_w /= norm2
            sin_w = np.multiply(ch, sh, out=S())
            sin_w *= 2.0
            sin_w /= norm2
            off = ~on
            cos_w[off] = 1.0
            sin_w[off] = 0.0
            u *= cos_w
            v *= sin_w
            u += v

    # new mid = A + l1 (cos α t̂ + sin α û); new tip = A + r t̂.
    along = np.multiply(l1, cos_a, out=S())
    side = np.multiply(l1, sin_a, out=S())
    mid = np.multiply(t_hat, along, out=ws.vec())
    u *= side
    mid += u
    mid += A
    t_hat *= r
    t_hat += A
    return mid, t_hat


# ---------------------------------------------------------------------------
# Public API
# ---------------------------------------------------------------------------

def solve_two_bone(
    root,
    mid,
    tip,
    target,
    hint=None,
    hint_weight=1.0,
    position_weight=1.0,
    *,
    check: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Solve a batch of two-bone chains so each tip reaches its target.

    Args:
        root, mid, tip: world positions A, B, C of the chains, ``(..., 3)``.
            The root never moves; bone lengths are measured from these.
        target: world position the tip should reach, ``(..., 3)``.
        hint: ``None`` or world position the knee should turn towards,
            ``(..., 3)``.
        hint_weight: in [0, 1], scalar or ``(...)``; 0 switches the hint off.
        position_weight: in [0, 1], scalar or ``(...)``; the tip aims at
            ``tip + position_weight * (target - tip)``.
        check: validate weight ranges and finiteness (one pass over each
            input). Shapes are always checked. Hot loops pass ``False``.

    Returns:
        ``(new_mid, new_tip)``: world positions, each float64 of the broadcast
        shape ``(..., 3)`` and freshly allocated. ``|new_mid - root|`` and
        ``|new_tip - new_mid|`` equal the input bone lengths, and a reachable
        target is hit. Never NaN or inf for finite inputs (coordinates well
        below 1e75 m, so that fourth powers of lengths stay finite).

    Raises:
        ValueError: a point argument whose last dimension is not 3, or
            arguments whose shapes do not broadcast (naming the argument and
            its shape); with ``check``, a weight outside [0, 1] (naming the
            argument and the value) or a non-finite input (naming it).
    """
    root = _points("root", root)
    mid = _points("mid", mid)
    tip = _points("tip", tip)
    target = _points("target", target)
    named = [("root", root), ("mid", mid), ("tip", tip), ("target", target)]
    if hint is not None:
        hint = _points("hint", hint)
        named.append(("hint", hint))
    hw = np.asarray(hint_weight, dtype=np.float64)
    pw = np.asarray(position_weight, dtype=np.float64)
    batch = _batch_shape(
        [(name, a.shape[:-1], a.shape) for name, a in named]
        + [("hint_weight", hw.shape, hw.shape), ("position_weight", pw.shape, pw.shape)]
    )
    if check:
        _check_weight("hint_weight", hw)
        _check_weight("position_weight", pw)
        for name, a in named:
            _check_finite(name, a)

    n = prod(batch)
    if jit.ENABLED and len(batch) == 1 and all(a.shape == batch + (3,) for _, a in named):
        return _solve_compiled(root, mid, tip, target, hint, hw, pw, batch)
    ws = _scratch(n)
    bufs = [_load(ws, a, batch) for _, a in named[:4]]
    hw = _flat(hw, batch, n)
    use_hint = hint is not None and bool(np.any(hw > 0.0))
    H = _load(ws, hint, batch) if use_hint else None
    with np.errstate(divide="ignore", invalid="ignore"):
        # Rows that divide by zero here are the guarded ones and get replaced.
        new_mid, new_tip = _solve(ws, *bufs, H, hw, _flat(pw, batch, n))
    out_mid = np.empty(batch + (3,))
    out_tip = np.empty(batch + (3,))
    np.copyto(out_mid.reshape(n, 3).T, new_mid)
    np.copyto(out_tip.reshape(n, 3).T, new_tip)
    return out_mid, out_tip


def _solve_compiled(root, mid, tip, target, hint, hw, pw, batch):
    """The compiled twin (:mod:`ecs_loco.core.jit.ik`) on ``(n, 3)`` rows, same results bit for bit."""
    hw_rows = np.ascontiguousarray(np.broadcast_to(hw, batch))
    use_hint = hint is not None and bool(np.any(hw_rows > 0.0))
    apply_pw = not (pw.ndim == 0 and float(pw) == 1.0)
    pw_rows = np.ascontiguousarray(np.broadcast_to(pw, batch))
    out_mid = np.empty(batch + (3,))
    out_tip = np.empty(batch + (3,))
    _compiled.solve_two_bone_into(
        root, mid, tip, target, hint if use_hint else root, hw_rows, pw_rows, apply_pw, use_hint, out_mid, out_tip
    )
    return out_mid, out_tip


def chain_reach(root, mid, tip) -> np.ndarray:
    """Full reach ``|AB| + |BC|`` of each chain.

    Args:
        root, mid, tip: world positions, ``(..., 3)``, broadcasting.

    Returns:
        float64 array of the broadcast batch shape ``(...)``.

    Raises:
        ValueError: a last dimension other than 3, or shapes that do not
            broadcast (naming the argument and its shape).
    """
    a = _points("root", root)
    b = _points("mid", mid)
    c = _points("tip", tip)
    _batch_shape([(name, x.shape[:-1], x.shape) for name, x in zip(("root", "mid", "tip"), (a, b, c))])
    ab = b - a
    bc = c - b
    return np.sqrt((ab * ab).sum(-1)) + np.sqrt((bc * bc).sum(-1))
