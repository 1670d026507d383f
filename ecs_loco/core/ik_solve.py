"""The numpy kernel of :func:`ecs_loco.core.ik.solve_two_bone`: the closed-form solve on ``(3, n)`` buffers.

Read :mod:`ecs_loco.core.ik` for the geometry (the steps solved and where they
differ from Unity's). :func:`solve_rows` is the kernel the public function
calls once its arguments are checked; it has a compiled twin
(:mod:`ecs_loco.core.compiled.ik`), which takes these thresholds from here.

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

__all__ = ["solve_rows"]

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


@jit.twinned
def solve_rows(batch: tuple[int, ...], root: np.ndarray, mid: np.ndarray, tip: np.ndarray, target: np.ndarray,
               hint: np.ndarray | None, hint_weight: np.ndarray, position_weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(new_mid, new_tip)`` ``batch + (3,)`` of chains whose arguments :func:`ecs_loco.core.ik.solve_two_bone`
    has checked: points float64 broadcasting to ``batch + (3,)``, ``hint`` such an array or None, weights float64
    arrays broadcasting to ``batch``."""
    n = prod(batch)
    ws = _scratch(n)
    bufs = [_load(ws, a, batch) for a in (root, mid, tip, target)]
    hw = _flat(hint_weight, batch, n)
    use_hint = hint is not None and bool(np.any(hw > 0.0))
    H = _load(ws, hint, batch) if use_hint else None
    with np.errstate(divide="ignore", invalid="ignore"):
        # Rows that divide by zero here are the guarded ones and get replaced.
        new_mid, new_tip = _solve(ws, *bufs, H, hw, _flat(position_weight, batch, n))
    out_mid = np.empty(batch + (3,))
    out_tip = np.empty(batch + (3,))
    np.copyto(out_mid.reshape(n, 3).T, new_mid)
    np.copyto(out_tip.reshape(n, 3).T, new_tip)
    return out_mid, out_tip


def _flat(w, batch, n):
    """A weight as a plain float if scalar, else broadcast to ``batch`` and flattened."""
    if w.ndim == 0:
        return float(w)
    return np.broadcast_to(w, batch).reshape(n)
