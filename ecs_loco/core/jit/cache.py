"""numba's on-disk cache of the compiled kernels, and filling it in a background process.

A first start on a machine with no cache compiles every kernel the ticks
reach, which takes tens of seconds. :func:`compile_in_background` starts a
process that runs the compiled kernels (filling numba's cache, which lives
beside the kernels' source, :func:`cache_dir`) and holds this process on the
numpy kernels meanwhile (``ecs_loco.core.jit.ENABLED`` off);
:func:`background_done`, called between ticks, switches them back on once
that process has ended. A fill that completed leaves :data:`FILLED_MARKER`
holding :func:`cache_stamp` of the sources it compiled, so a later start knows
the cache is whole (:func:`compiled_before`). Every name here is importable
from :mod:`ecs_loco.core.jit` too.
"""

from __future__ import annotations

import atexit
import hashlib
import os
import subprocess
from collections.abc import Sequence
from pathlib import Path

# The package whose switch (``ENABLED``) the background compile turns; it imports this module while it loads,
# and only its switch, set by then, is read here (at call time).
from ecs_loco.core import jit

__all__ = ["FILLED_MARKER", "background_done", "cache_dir", "cache_stamp", "compile_in_background", "compiled_before",
           "mark_filled"]

#: The file a completed fill leaves in the cache directory; it holds :func:`cache_stamp` of the kernels it filled.
FILLED_MARKER = "ecs_loco-filled"


def cache_dir() -> Path:
    """Where numba caches this package's kernels: ``NUMBA_CACHE_DIR`` if set, else beside their source."""
    root = os.environ.get("NUMBA_CACHE_DIR")
    return Path(root) if root else Path(__file__).parent.parent / "compiled" / "__pycache__"


def cache_stamp() -> str:
    """SHA-256 of the compiled kernels' sources: a fill of other sources (an older install) does not count."""
    digest = hashlib.sha256()
    for path in sorted((Path(__file__).parent.parent / "compiled").glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def mark_filled() -> None:
    """Record in the cache directory that every kernel of the demo-like scene is compiled for these sources."""
    where = cache_dir()
    where.mkdir(parents=True, exist_ok=True)
    (where / FILLED_MARKER).write_text(cache_stamp())


def compiled_before() -> bool:
    """Whether a fill (:func:`mark_filled`) of these kernel sources completed in numba's on-disk cache.

    A cache holding only some kernels (a run that ended before its first ticks compiled everything) does not
    count: the first ticks would still compile the rest.
    """
    marker = cache_dir() / FILLED_MARKER
    try:
        return marker.read_text() == cache_stamp()
    except OSError:
        return False


#: The process filling the cache while this one is held on the numpy kernels (None when there is none).
_background: subprocess.Popen | None = None


def compile_in_background(command: Sequence[str], env: dict[str, str] | None = None) -> bool:
    """Start ``command``, a process that runs the compiled kernels and so fills numba's cache, and run this
    process on the numpy kernels until it ends (:func:`background_done` switches back).

    Nothing starts, and False is returned, when the compiled kernels are off or the cache already holds
    kernels of this package (:func:`compiled_before`). ``env``: the child's environment (default this
    process's; ``NUMBA_CACHE_DIR`` must be the same for it to fill the cache this process reads). The child
    is ended if this process exits first. Its output goes to this process's stderr.

    Raises:
        TypeError: ``command`` is not a non-empty sequence of strings.
        RuntimeError: a background compile is already running.
    """
    global _background
    if isinstance(command, str) or not command or not all(isinstance(a, str) for a in command):
        raise TypeError(f"command must be a non-empty sequence of strings, got {command!r}")
    if _background is not None:
        raise RuntimeError("a background compile is already running")
    if not jit.ENABLED or compiled_before():
        return False
    _background = subprocess.Popen(list(command), env=env, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    jit.ENABLED = False
    return True


def background_done() -> bool | None:
    """Whether the background compile has ended: None if none was started, False while it runs.

    The call that first sees it ended switches the compiled kernels back on (also when the child failed:
    the kernels it did not cache are then compiled here, on first use). Call it between ticks.
    """
    global _background
    if _background is None:
        return None
    if _background.poll() is None:
        return False
    _background = None
    jit.ENABLED = jit.AVAILABLE
    return True


@atexit.register
def _end_background() -> None:
    if _background is not None and _background.poll() is None:
        _background.terminate()
