"""The one place numba is imported: the decorators every compiled kernel uses, and ``prange``."""

from __future__ import annotations

import os
import types
from collections.abc import Callable
from typing import Any

# The parallel builds run on OpenMP where numba finds it. Its threads spin on a core after each parallel
# loop by default, which on a machine shared with other work (or between a tick's many short loops) burns
# the other core and delays the work that waits for it; passive threads sleep at once. A policy set by the
# caller stands. Read when OpenMP loads, at the first parallel call.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import numba  # noqa: E402
from numba import prange  # noqa: E402

from ecs_loco.core import jit  # noqa: E402

# error_model="numpy": a division by zero gives inf or NaN as numpy's does (the
# kernels guard those rows exactly where their numpy twins do) instead of raising.
# No fastmath: it would reorder and fuse operations and break bit equality.
# The thresholds a kernel imports from its reference's module are frozen into it at
# compile time, and the on-disk cache is keyed on the twin module's own source only:
# after changing such a threshold, delete ecs_loco/core/compiled/__pycache__.
kernel = numba.njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
#: ``kernel`` with its ``prange`` loops spread over numba's threads.
parallel_kernel = numba.njit(cache=True, nogil=True, error_model="numpy", boundscheck=False, parallel=True)


class Batched:
    """One kernel body compiled twice, serial and parallel, called with the body's own arguments.

    The body loops over its rows with ``numba.prange`` and each iteration writes only its own rows (no sum
    or other reduction across them), so both builds give the same bits for any number of threads. A call
    whose batch (the length of its positional argument number ``rows``, times ``weight``) reaches
    :data:`ecs_loco.core.jit.PARALLEL_ROWS` runs the parallel build, a smaller one the serial build
    (where ``prange`` is ``range``): threads cost more to start than a small batch costs. ``weight`` is
    how many rows of a one-leg kernel such as the two-bone solve one row of this kernel is worth (a row
    of the overlap pass measures a leg against every other leg at many moments). Each build
    compiles on its first call; the parallel one is cached in a file of its own (numba keys its cache on
    the function's name, not its options), under the body's name with ``__parallel`` appended.

    Attributes:
        serial: the serial build (a numba dispatcher; other kernels may call it).
        parallel: the parallel build.
        rows: which positional argument's length is the batch size.
        weight: the rows one of its rows counts for against the threshold.
    """

    def __init__(self, body: Callable[..., Any], rows: int, weight: int = 1) -> None:
        twin = types.FunctionType(body.__code__, body.__globals__, body.__name__ + "__parallel", body.__defaults__,
                                  body.__closure__)
        twin.__qualname__ = body.__qualname__ + "__parallel"
        twin.__module__ = body.__module__
        twin.__doc__ = body.__doc__
        self.serial = kernel(body)
        self.parallel = parallel_kernel(twin)
        self.rows = rows
        self.weight = weight
        self.__name__, self.__qualname__, self.__module__, self.__doc__, self.__wrapped__ = (
            body.__name__, body.__qualname__, body.__module__, body.__doc__, body)

    def __call__(self, *args: Any) -> Any:
        build = self.parallel if len(args[self.rows]) * self.weight >= jit.PARALLEL_ROWS else self.serial
        return build(*args)

    def __repr__(self) -> str:
        return f"Batched({self.__qualname__})"


def batched(rows: int, weight: int = 1) -> Callable[[Callable[..., Any]], Batched]:
    """Decorator: :class:`Batched` builds of a ``prange`` kernel body whose batch is positional argument ``rows``,
    each of its rows counting ``weight`` rows against the threshold.

    Raises:
        ValueError: ``rows`` is not a non-negative int, or ``weight`` not a positive int.
    """
    if isinstance(rows, bool) or not isinstance(rows, int) or rows < 0:
        raise ValueError(f"rows must be a non-negative int (an argument's position), got {rows!r}")
    if isinstance(weight, bool) or not isinstance(weight, int) or weight < 1:
        raise ValueError(f"weight must be a positive int, got {weight!r}")
    return lambda body: Batched(body, rows, weight)


@kernel
def maximum(x, y):
    """``np.maximum`` of two finite floats: ``y`` on a tie, as numpy returns for signed zeros."""
    return x if x > y else y


@kernel
def minimum(x, y):
    """``np.minimum`` of two finite floats: ``y`` on a tie, as numpy returns for signed zeros."""
    return x if x < y else y


@kernel
def dot3(a0, a1, a2, b0, b1, b2):
    """A dot product summed as ``vec.dot`` sums it: ``(a0 b0 + a1 b1) + a2 b2``."""
    return (a0 * b0 + a1 * b1) + a2 * b2


@kernel
def checked_row(i, n, from_end):
    """Index ``i`` into an axis of ``n`` rows as the numpy twin reads it, or -1 where numpy would refuse it.

    With ``from_end`` (numpy's integer indexing and ``ufunc.at``) ``-n <= i < 0``
    counts from the end and gives ``i + n``; without (``np.bincount``'s bins, and
    the twins that refuse a negative row outright) a negative ``i`` is out of range.
    ``i >= n`` is out of range either way. The caller raises its own error on -1.
    """
    if i >= n or i < (-n if from_end else 0):
        return -1
    return i + n if i < 0 else i
