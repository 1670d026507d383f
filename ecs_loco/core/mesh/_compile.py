"""The decorator of the mesh kernels: numba when installed, else a stand-in that says which extra to install."""

from __future__ import annotations

import functools
import importlib.util
from collections.abc import Callable
from typing import Any

__all__ = ["AVAILABLE", "MISSING", "kernel", "require"]

#: Whether numba can be imported (the mesh casts have no numpy path).
AVAILABLE: bool = importlib.util.find_spec("numba") is not None

#: What a mesh ground without numba raises.
MISSING = "meshes as ground need numba, the 'fast' extra: pip install 'ecs-loco[fast]'"


def require() -> None:
    """ImportError naming the extra to install when numba is missing."""
    if not AVAILABLE:
        raise ImportError(MISSING)


def kernel(fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn`` compiled (cached on disk beside this package), or a stand-in raising :data:`MISSING`."""
    if AVAILABLE:
        import numba  # optional extra

        return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)

    @functools.wraps(fn)
    def missing(*args: Any, **kwargs: Any) -> Any:
        raise ImportError(MISSING)

    return missing
