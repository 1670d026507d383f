"""Pulling a step's destination toward or away from a hip on the ground plane (numpy only, batched).

Batch contract: ``dest`` and ``hip`` ``(n, 3)`` world points, ``radius`` ``(n,)``
metres; the result is a new ``(n, 3)`` array whose heights are ``dest``'s. Only
the ground-plane offset (x, z) moves; the height difference counts toward the
distance, so a destination far below its hip is pulled in farther.
"""

from __future__ import annotations

import numpy as np

__all__ = ["beyond_reach", "within_reach"]

#: Ground-plane offsets shorter than this (m) have no direction to push along.
_NO_DIRECTION = 1e-9


def within_reach(dest: np.ndarray, hip: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """``dest`` ``(n, 3)`` pulled toward ``hip`` ``(n, 3)`` until within ``radius`` ``(n,)`` of it."""
    d = dest - hip
    flat = np.hypot(d[:, 0], d[:, 2])
    allowed = np.sqrt(np.maximum(radius * radius - d[:, 1] ** 2, 0.0))
    k = np.where(flat > allowed, allowed / np.maximum(flat, 1e-12), 1.0)
    out = dest.copy()
    out[:, 0] = hip[:, 0] + d[:, 0] * k
    out[:, 2] = hip[:, 2] + d[:, 2] * k
    return out


def beyond_reach(dest: np.ndarray, hip: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """``dest`` ``(n, 3)`` pushed away from ``hip`` ``(n, 3)`` until at least ``radius`` ``(n,)`` from it.

    Straight out along the hip-to-destination direction on the ground plane; a
    destination right under the hip is left where it is.
    """
    d = dest - hip
    flat = np.hypot(d[:, 0], d[:, 2])
    need = np.sqrt(np.maximum(radius * radius - d[:, 1] ** 2, 0.0))
    k = np.where((flat < need) & (flat > _NO_DIRECTION), need / np.maximum(flat, _NO_DIRECTION), 1.0)
    out = dest.copy()
    out[:, 0] = hip[:, 0] + d[:, 0] * k
    out[:, 2] = hip[:, 2] + d[:, 2] * k
    return out
