"""Optional compiled twins of the tick's hottest kernels (numba).

The numpy kernels in :mod:`ecs_loco.core` are the reference and always run
where numba is not installed. With numba installed (``pip install
'ecs-loco[fast]'``) the kernels listed in this package run compiled instead:
each is a plain loop over rows that performs the same floating-point
operations in the same order as its numpy twin, so results are equal bit for
bit (``tests/test_jit.py`` checks every kernel against its twin on seeded
random inputs, and whole walks against each other). Compiled code uses only
``+ - * /``, ``sqrt`` (correctly rounded everywhere) and exact bit operations:
sines, cosines and arctangents are left to numpy, because its vectorised
versions and libm's, which compiled code would call, differ in the last bit
for some inputs.

Why: a tick of 1,000 spiders is some hundreds of numpy calls over 8,000-row
arrays, and each call writes its temporaries to memory; a compiled loop keeps
a row's temporaries in registers and walks the data once.

The switch, read at each call:

- :data:`ENABLED` is True when numba imports and the environment variable
  ``ECS_LOCO_JIT`` is not ``0``;
- :func:`set_enabled` changes it at run time (tests and the benchmark compare
  both paths in one process); :func:`use` does so for a ``with`` block.

Kernels are compiled on first use and cached on disk beside their source
(numba's ``cache=True``), so only the first run on a machine pays the
compilation (a few seconds).
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
from collections.abc import Iterator

__all__ = ["AVAILABLE", "ENABLED", "set_enabled", "use", "backend", "compiled_before"]

#: numba can be imported here.
AVAILABLE: bool = importlib.util.find_spec("numba") is not None
#: The compiled kernels run (read at each call by the dispatching numpy kernels).
ENABLED: bool = AVAILABLE and os.environ.get("ECS_LOCO_JIT", "1") != "0"


def set_enabled(flag: bool) -> bool:
    """Switch the compiled kernels on or off; returns the previous setting.

    Raises:
        TypeError: ``flag`` is not a bool.
        RuntimeError: ``flag`` is True and numba is not installed.
    """
    global ENABLED
    if not isinstance(flag, bool):
        raise TypeError(f"flag must be a bool, got {flag!r}")
    if flag and not AVAILABLE:
        raise RuntimeError("the compiled kernels need numba: pip install 'ecs-loco[fast]'")
    previous, ENABLED = ENABLED, flag
    return previous


@contextlib.contextmanager
def use(flag: bool) -> Iterator[None]:
    """``with use(False):`` runs the block on the numpy kernels (True: compiled), then restores."""
    previous = set_enabled(flag)
    try:
        yield
    finally:
        set_enabled(previous)


def backend() -> str:
    """``"numba"`` or ``"numpy"``: which kernels run now (for benchmark reports)."""
    return "numba" if ENABLED else "numpy"


def compiled_before() -> bool:
    """Whether numba's on-disk cache holds kernels of this package (else the first ticks compile them)."""
    from pathlib import Path

    root = os.environ.get("NUMBA_CACHE_DIR")
    where = Path(root) if root else Path(__file__).parent / "__pycache__"
    return where.is_dir() and any(where.rglob("*.nbi"))
