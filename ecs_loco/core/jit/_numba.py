"""The one place numba is imported: the decorator every compiled kernel uses."""

from __future__ import annotations

import numba

# error_model="numpy": a division by zero gives inf or NaN as numpy's does (the
# kernels guard those rows exactly where their numpy twins do) instead of raising.
# No fastmath: it would reorder and fuse operations and break bit equality.
kernel = numba.njit(cache=True, nogil=True, error_model="numpy", boundscheck=False)
