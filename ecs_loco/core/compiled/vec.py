"""Compiled twins of :mod:`ecs_loco.core.vec` (same operations and order, same bits)."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ecs_loco.core.compiled._numba import kernel


F64 = np.dtype(np.float64)


def rows3(a, b, c=None) -> bool:
    """``a``, ``b`` (and ``c``) are float64 ``(n, 3)`` arrays of one shape, the rows the compiled kernels loop over."""
    if type(a) is not np.ndarray or type(b) is not np.ndarray:
        return False
    shape = a.shape
    if len(shape) != 2 or shape[1] != 3 or b.shape != shape or a.dtype != F64 or b.dtype != F64:
        return False
    return c is None or (type(c) is np.ndarray and c.shape == shape and c.dtype == F64)


def frozen(a: np.ndarray) -> np.ndarray:
    """``a`` read-only: itself if it is already, else a read-only view of it (no copy).

    numba compiles a kernel once for each new set of argument types, and a read-only array is a type of
    its own, as is a strided one: a kernel that some callers hand frozen arrays and others writable ones
    compiles twice, and the cold start pays for both. The twins pass their inputs frozen, so one compile
    serves every caller; the values, and so the results, are the same.
    """
    if not a.flags.writeable:
        return a
    view = a.view()
    view.flags.writeable = False
    return view


def frozen_c(a: np.ndarray) -> np.ndarray:
    """``a`` C-contiguous (a copy only if it is strided) and read-only: one array type whatever the caller's."""
    return frozen(np.ascontiguousarray(a))


def frozen_inputs(twin: Callable[..., Any]) -> Callable[..., Any]:
    """``twin`` called with every array argument :func:`frozen`; only for twins that write into none of them."""

    @functools.wraps(twin)
    def call(*args: Any) -> Any:
        # (A list, not a generator: this runs at every call, and a generator resumes once per argument.)
        return twin(*[frozen(a) if type(a) is np.ndarray and a.flags.writeable else a for a in args])

    return call


@kernel
def distance(a, b):
    """``(n,)`` lengths of ``a - b`` for ``(n, 3)`` rows, summed ``(x² + y²) + z²`` as ``vec.dot`` does."""
    n = a.shape[0]
    out = np.empty(n)
    for i in range(n):
        d0 = a[i, 0] - b[i, 0]
        d1 = a[i, 1] - b[i, 1]
        d2 = a[i, 2] - b[i, 2]
        out[i] = math.sqrt((d0 * d0 + d1 * d1) + d2 * d2)
    return out


@kernel
def _all_equal(a, b):
    for i in range(a.shape[0]):
        if not a[i] == b[i]:
            return False
    return True


def all_equal(a, b) -> bool:
    """Whether two flat float64 arrays of one length hold equal values (``==``: NaN differs, -0.0 equals 0.0)."""
    return bool(_all_equal(a, b))


def all_equal_applies(a, b) -> bool:
    return a.dtype == F64 and b.dtype == F64


@kernel
def where_rows(mask, a, b):
    """``(n, 3)``: row ``i`` of ``a`` where ``mask[i]``, else of ``b``."""
    n = mask.shape[0]
    out = np.empty((n, 3))
    for i in range(n):
        src = a if mask[i] else b
        out[i, 0] = src[i, 0]
        out[i, 1] = src[i, 1]
        out[i, 2] = src[i, 2]
    return out


def where_rows_applies(mask, a, b) -> bool:
    return rows3(a, b) and type(mask) is np.ndarray and mask.shape == a.shape[:1]
