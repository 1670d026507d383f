"""Row-wise dot products and lengths of ``(..., 3)`` arrays, a cheap clamp, and cheap tests and fills of small arrays.

Written for speed: on this project's hot path (8,000 rows) numpy reduces a
length-3 last axis slowly: ``(a * b).sum(-1)`` and ``np.linalg.norm(a, axis=-1)``
take ~150 µs, ``einsum`` ~45 µs, while adding the three column products
(strided views, no reduction) takes ~15 µs. A tick calls these a few dozen
times. Other lengths of the last axis fall back to ``einsum``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit


def dot(a: npt.ArrayLike, b: npt.ArrayLike) -> np.ndarray:
    """Row-wise dot product over the last axis: ``(..., n), (..., n) -> (...)``."""
    a = np.asarray(a, np.float64)
    b = np.asarray(b, np.float64)
    if a.shape[-1:] == (3,) and b.shape[-1:] == (3,):
        out = a[..., 0] * b[..., 0]
        out += a[..., 1] * b[..., 1]  # the first product already has the broadcast shape
        out += a[..., 2] * b[..., 2]
        return out
    return np.einsum("...i,...i->...", a, b)


def norm(a: npt.ArrayLike) -> np.ndarray:
    """Row-wise Euclidean length over the last axis: ``(..., n) -> (...)``."""
    d = dot(a, a)
    return np.sqrt(d, out=d) if isinstance(d, np.ndarray) and d.ndim else np.sqrt(d)


@jit.twinned
def distance(a: npt.ArrayLike, b: npt.ArrayLike) -> np.ndarray:
    """``norm(a - b)``: row-wise distances ``(...)`` between points ``(..., 3)`` (broadcasting), bit for bit."""
    return norm(np.asarray(a, np.float64) - np.asarray(b, np.float64))


@jit.twinned
def where_rows(mask: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.where(mask[:, None], a, b)`` for ``mask`` ``(n,)`` bool and rows ``a``, ``b`` ``(n, 3)``."""
    return np.where(mask[:, None], a, b)


def equal(a: np.ndarray, b: np.ndarray) -> bool:
    """``a.shape == b.shape and (a == b).all()`` for float64 arrays (stops at the first difference when compiled)."""
    if a.shape != b.shape:
        return False
    a, b = a.reshape(-1), b.reshape(-1)
    # Arrays that differ mostly differ at once (a memo's keys are whole poses): one element decides.
    if a.size and not a[0] == b[0]:
        return False
    return all_equal(a, b)


@jit.twinned
def all_equal(a: np.ndarray, b: np.ndarray) -> bool:
    """``bool((a == b).all())`` for flat arrays of one length (the compiled twin stops at the first difference)."""
    return bool((a == b).all())


def clamp(x: npt.ArrayLike, lo: npt.ArrayLike, hi: npt.ArrayLike, out: np.ndarray | None = None) -> np.ndarray:
    """``np.clip(x, lo, hi)`` (``lo <= hi``) as two ufunc calls: ``np.clip``'s Python wrapper costs
    a few microseconds a call, several times the work on this project's arrays, and a tick clamps
    dozens of times."""
    if out is None:
        return np.minimum(np.maximum(x, lo), hi)
    np.maximum(x, lo, out=out)
    return np.minimum(out, hi, out=out)


def any_set(a: np.ndarray) -> bool:
    """``bool(a.any())``: some element of ``a`` (any shape) is nonzero (NaN counts, as in ``any``).

    ``np.count_nonzero`` is one C call; ``ndarray.any`` goes through numpy's Python reduction wrapper,
    several times the cost on the few rows of a tick of a handful of creatures, and a tick asks dozens of times.
    """
    return np.count_nonzero(a) > 0


def all_set(a: np.ndarray) -> bool:
    """``bool(a.all())``: every element of the array ``a`` (any shape; True when empty) is nonzero, as :func:`any_set`."""
    return np.count_nonzero(a) == a.size


def filled(n: int, value: float) -> np.ndarray:
    """``np.full(n, value)`` as float64 ``(n,)``: ``np.full`` and ``np.ones`` are Python wrappers around the same fill."""
    out = np.empty(n)
    out.fill(value)
    return out
