"""Argument checks of the grounds' constructors and queries.

Every failure is a ``ValueError`` naming the argument and the value. The
query coercions (:func:`as_float`, :func:`as_points`, :func:`plan_view`) only
convert and check shapes: they do not scan for NaN (that would cost a pass
over every batch every tick).
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

__all__ = [
    "real",
    "positive",
    "nonnegative",
    "flag",
    "finite_vector",
    "as_float",
    "as_points",
    "plan_view",
    "segment_ends",
    "rectangles",
]


def real(name: str, value: Any) -> float:
    """``value`` as a finite float (not a bool), or ValueError naming ``name``."""
    ok = False
    if not isinstance(value, (bool, np.bool_)):
        if isinstance(value, numbers.Real):
            ok = True
        elif isinstance(value, np.ndarray) and value.ndim == 0 and value.dtype.kind in "iuf":
            ok = True
    if ok:
        out = float(value)
        if math.isfinite(out):
            return out
    raise ValueError(f"{name} must be a finite number, got {value!r}")


def positive(name: str, value: Any) -> float:
    """``value`` as a finite float > 0, or ValueError naming ``name``."""
    try:
        out = real(name, value)
    except ValueError:
        out = None
    if out is None or not out > 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return out


def nonnegative(name: str, value: Any) -> float:
    """``value`` as a finite float >= 0, or ValueError naming ``name``."""
    try:
        out = real(name, value)
    except ValueError:
        out = None
    if out is None or not out >= 0.0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return out


def flag(name: str, value: Any) -> bool:
    """``value`` as a bool (Python or numpy bools only), or ValueError naming ``name``."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name} must be a bool, got {value!r}")


def finite_vector(name: str, value: Any, n: int, positive: bool = False) -> np.ndarray:
    """``value`` as a float64 array of shape ``(n,)``, finite (and > 0 if ``positive``)."""
    what = f"{n} finite numbers" + (" > 0" if positive else "")
    try:
        if isinstance(value, (str, bytes)):
            raise TypeError
        arr = np.asarray(value)
        if arr.dtype.kind not in "iuf":
            raise TypeError
        arr = arr.astype(np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {what}, got {value!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)) or (positive and not np.all(arr > 0.0)):
        raise ValueError(f"{name} must be {what}, got {value!r}")
    return arr


def as_float(name: str, value: Any) -> np.ndarray:
    """``value`` as a float64 array of any shape, or ValueError naming ``name``."""
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be numeric, got {value!r}") from None


def as_points(name: str, value: Any) -> np.ndarray:
    """``value`` as a float64 ``(..., 3)`` array, or ValueError naming ``name`` and the shape."""
    arr = as_float(name, value)
    if arr.ndim == 0 or arr.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got shape {arr.shape}")
    return arr


def _broadcast(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """``arrays`` as read-only views of one broadcast shape (ValueError where they do not broadcast).

    ``np.broadcast_to``, not ``np.broadcast_arrays``: the latter's views warn when code asks whether they are
    writeable, as the compiled kernels' wrappers do.
    """
    shape = np.broadcast_shapes(*(a.shape for a in arrays))
    return tuple(np.broadcast_to(a, shape) for a in arrays)


def plan_view(x: Any, z: Any) -> tuple[np.ndarray, np.ndarray, tuple[int, ...]]:
    """Plan-view coordinates ``x``, ``z`` broadcast together and flattened: ``(x (n,), z (n,), shape)``."""
    xa = as_float("x", x)
    za = as_float("z", z)
    if xa.shape != za.shape:
        try:
            xa, za = _broadcast(xa, za)
        except ValueError:
            raise ValueError(f"x and z must broadcast together, got shapes {xa.shape} and {za.shape}") from None
    return xa.reshape(-1), za.reshape(-1), xa.shape


def segment_ends(a: Any, b: Any) -> tuple[np.ndarray, np.ndarray]:
    """Segment ends ``a``, ``b`` as ``(..., 3)`` arrays broadcast to one shape."""
    pa = as_points("a", a)
    pb = as_points("b", b)
    if pa.shape != pb.shape:
        try:
            pa, pb = _broadcast(pa, pb)
        except ValueError:
            raise ValueError(f"a and b must broadcast together, got shapes {pa.shape} and {pb.shape}") from None
    return pa, pb


def rectangles(xmin: Any, xmax: Any, zmin: Any, zmax: Any) -> tuple[np.ndarray, ...]:
    """Plan-view rectangles' four sides as float64 arrays broadcast to one shape."""
    named = (("xmin", xmin), ("xmax", xmax), ("zmin", zmin), ("zmax", zmax))
    return _broadcast(*(as_float(n, v) for n, v in named))
