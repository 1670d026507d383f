"""The one place numba is imported: the decorator every compiled kernel uses."""

from __future__ import annotations

import numba

# error_model="numpy": a division by zero gives inf or NaN as numpy's does (the
# kernels guard those rows exactly where their numpy twins do) instead of raising.
# No fastmath: it would reorder and fuse operations and break bit equality.
# The thresholds a kernel imports from its reference's module are frozen into it at
# compile time, and the on-disk cache is keyed on the twin module's own source only:
# after changing such a threshold, delete ecs_loco/core/compiled/__pycache__.
kernel = numba.njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)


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
