"""Row-wise dot products and lengths of ``(..., 3)`` arrays.

Written for speed: on this project's hot path (8,000 rows) ``(a * b).sum(-1)``
and ``np.linalg.norm(a, axis=-1)`` each take ~150 µs, because numpy reduces
a length-3 last axis slowly; ``einsum`` takes ~50 µs for the same result.
A tick calls these a few dozen times.
"""

from __future__ import annotations

import numpy as np


def dot(a, b) -> np.ndarray:
    """Row-wise dot product over the last axis: ``(..., n), (..., n) -> (...)``."""
    return np.einsum("...i,...i->...", a, b)


def norm(a) -> np.ndarray:
    """Row-wise Euclidean length over the last axis: ``(..., n) -> (...)``."""
    return np.sqrt(np.einsum("...i,...i->...", a, a))
