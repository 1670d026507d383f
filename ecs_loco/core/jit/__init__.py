"""Optional compiled twins of the tick's hottest kernels (numba), and the registry that wires them.

The numpy kernels in :mod:`ecs_loco.core` are the reference and always run
where numba is not installed. With numba installed (``pip install
'ecs-loco[fast]'``) the kernels listed in :mod:`ecs_loco.core.compiled.twins` run
compiled instead: each is a plain loop over rows that performs the same
floating-point operations in the same order as its numpy reference, so results
are equal bit for bit (``tests/test_jit.py`` runs every registered twin against
its reference on seeded random and degenerate inputs, and whole walks against
each other). Compiled code uses only ``+ - * /``, ``sqrt`` (correctly rounded
everywhere) and exact bit operations: sines, cosines and arctangents are left
to numpy, because its vectorised versions and libm's, which compiled code would
call, differ in the last bit for some inputs.

Why: a tick of 1,000 spiders is some hundreds of numpy calls over 8,000-row
arrays, and each call writes its temporaries to memory; a compiled loop keeps
a row's temporaries in registers and walks the data once.

How a twin is wired, in two steps that never import each other in a circle:

- the numpy kernel is decorated with :func:`twinned`, which registers it under
  its qualified name (``ecs_loco.core.arc.arc_point``) and returns the
  dispatching function that callers import;
- :mod:`ecs_loco.core.compiled.twins`, imported by :mod:`ecs_loco.core` when numba
  is installed, calls :func:`wire` once per kernel with its compiled twin and
  the condition on the arguments under which the twin applies (other
  arguments go to the reference). The twin modules may import the kernel
  modules for their thresholds; the kernel modules never import a twin.

The switch, read at each call:

- :data:`ENABLED` is True when numba imports and the environment variable
  ``ECS_LOCO_JIT`` is not ``0``;
- :func:`set_enabled` changes it at run time (tests and the benchmark compare
  both paths in one process); :func:`use` does so for a ``with`` block;
- :func:`set_twin_enabled` and :func:`without` switch single twins off (the
  twin benchmark, ``python -m ecs_loco.bench.twins``, times each one's saving).

Passes, the other switch: a system whose common case runs as compiled calls of
its own (Gait riding its feet, Stepping's quiet tick, IK's fused solve,
Movement's full move, Anchoring's placement) registers it with
:func:`register_pass` and takes it only while :meth:`Pass.runs`; a pass made of
twins (``twins=``) switches them with it. :func:`set_pass_enabled` and
:func:`without` (pass and twin names alike) switch passes off: their systems
then run their numpy paths, the references the passes match bit for bit.
Whatever needs every fallback run (the lock-step tests, the cache fill, the
profiler's ``--without``) iterates :func:`passes`, so no pass can be left out.

Parallel builds, for crowds: the kernels whose rows are independent (each
row read and written by one iteration, no sum across rows) are compiled twice
from one body, as a serial loop and as a ``prange`` loop numba spreads over
the cores (``NUMBA_NUM_THREADS`` of them, default all). A call takes the
parallel build when its batch has at least :data:`PARALLEL_ROWS` rows
(:func:`set_parallel_rows`, or the environment variable
``ECS_LOCO_PARALLEL_ROWS`` at import): starting the threads costs tens of
microseconds, more than a few creatures' whole kernel (a kernel whose rows are much costlier than a leg's,
such as the overlap pass, counts each row for several). Each row does the same
operations in either build, so the results are equal bit for bit whatever the
number of threads. The parallel build compiles only when a batch first
reaches the threshold, so a start with a few creatures never pays for it.

Kernels are compiled on first use, once per set of argument types (the
twins hand over the inputs whose types varied between callers in one form,
read-only or C-ordered, so one compile serves every caller), and cached on disk beside their source (numba's
``cache=True``), so only the first run on a machine pays the compilation.

Compiling in the background, for a start on a machine with no cache
(:mod:`ecs_loco.core.jit.cache`, its names importable from here):
:func:`compile_in_background` starts a process that runs the compiled
kernels (filling the cache) and holds this process on the numpy kernels
meanwhile; :func:`background_done`, called between ticks, switches the twins
on once that process has ended, so each tick runs wholly on one path. Both
paths give the same bits, so when the switch comes changes no result, only
the speed of the ticks before it.
"""

from __future__ import annotations

import contextlib
import functools
import importlib.util
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any, ParamSpec, TypeVar

from ecs_loco.core.jit.cache import (
    FILLED_MARKER,
    background_done,
    cache_dir,
    cache_stamp,
    compile_in_background,
    compiled_before,
    mark_filled,
)

__all__ = [
    "AVAILABLE",
    "ENABLED",
    "PARALLEL_ROWS",
    "PASSES",
    "Pass",
    "TWINS",
    "Twin",
    "backend",
    "background_done",
    "compile_in_background",
    "FILLED_MARKER",
    "cache_dir",
    "cache_stamp",
    "compiled_before",
    "mark_filled",
    "passes",
    "reference_of",
    "register_pass",
    "set_enabled",
    "set_parallel_rows",
    "set_pass_enabled",
    "set_twin_enabled",
    "twinned",
    "use",
    "without",
    "wire",
]

P = ParamSpec("P")
R = TypeVar("R")

#: numba can be imported here.
AVAILABLE: bool = importlib.util.find_spec("numba") is not None
#: The compiled kernels run (read at each call by the dispatching kernels).
ENABLED: bool = AVAILABLE and os.environ.get("ECS_LOCO_JIT", "1") != "0"


def _check_rows(rows: object, name: str) -> int:
    if isinstance(rows, bool) or not isinstance(rows, int) or rows < 1:
        raise ValueError(f"{name} must be a positive int, got {rows!r}")
    return rows


def _rows_from_env(default: int) -> int:
    text = os.environ.get("ECS_LOCO_PARALLEL_ROWS")
    if text is None:
        return default
    try:
        return _check_rows(int(text), "ECS_LOCO_PARALLEL_ROWS")
    except ValueError:
        raise ValueError(f"ECS_LOCO_PARALLEL_ROWS must be a positive integer, got {text!r}") from None


#: Rows (legs, or chains to solve) from which a batched kernel runs its parallel build; smaller batches run
#: the serial one. On two cores the two-bone solve, the costliest kernel a row, gains from about 2,000 rows
#: (8,192 rows: 0.35 ms serial, 0.21 ms on two threads) and the lighter ones (heightfield lookups, targets)
#: only from several times that, so the default keeps a crowd of 1,000 spiders (8,000 legs) serial and
#: sends 10,000 spiders' legs to the threads. Read at each call.
PARALLEL_ROWS: int = _rows_from_env(16384)


def set_parallel_rows(rows: int) -> int:
    """Set :data:`PARALLEL_ROWS`, the batch size from which the parallel builds run; returns the previous value.

    Raises:
        ValueError: ``rows`` is not a positive int.
    """
    global PARALLEL_ROWS
    previous, PARALLEL_ROWS = PARALLEL_ROWS, _check_rows(rows, "rows")
    return previous


class Twin:
    """A numpy reference kernel and, once wired, its compiled twin.

    Attributes:
        name: the reference's qualified name (``module.function``), the registry key.
        kernel: the dispatching function callers import (it has the reference's name and signature).
        reference: the numpy kernel (always correct, for any arguments it documents).
        compiled: the twin, a function with the reference's signature, or None before :func:`wire`.
        applies: None (the twin takes every call) or a predicate with the reference's signature that
            is True for the arguments the twin takes.
        enabled: False while the twin is switched off alone (:func:`set_twin_enabled`).
        owners: the :class:`Pass` es the twin belongs to (it is off while any of them is).
        on: wired, enabled and every owner enabled: the twin runs whenever :data:`ENABLED` is True and
            ``applies`` holds.
    """

    __slots__ = ("name", "kernel", "reference", "compiled", "applies", "enabled", "owners", "on")

    def __init__(self, name: str, reference: Callable[..., Any]) -> None:
        self.name = name
        self.kernel: Callable[..., Any] = reference
        self.reference = reference
        self.compiled: Callable[..., Any] | None = None
        self.applies: Callable[..., bool] | None = None
        self.enabled = True
        self.owners: tuple[Pass, ...] = ()
        self.on = False

    def _refresh(self) -> None:
        self.on = self.compiled is not None and self.enabled and all(p.enabled for p in self.owners)

    def __repr__(self) -> str:
        state = "unwired" if self.compiled is None else ("on" if self.enabled else "off")
        return f"Twin({self.name!r}, {state})"


#: Every twinned kernel by qualified name, in registration order.
TWINS: dict[str, Twin] = {}
_BY_KERNEL: dict[Callable[..., Any], Twin] = {}


def twinned(reference: Callable[P, R]) -> Callable[P, R]:
    """Decorator: register a numpy kernel as the reference of a compiled twin; returns the dispatching kernel.

    The returned function has the reference's signature and docstring. Each call runs the wired twin
    when :data:`ENABLED` is True, the twin is on and its condition holds, else the reference.

    Raises:
        ValueError: a kernel of the same qualified name is already registered.
    """
    name = f"{reference.__module__}.{reference.__qualname__}"
    if name in TWINS:
        raise ValueError(f"a kernel named {name!r} is already twinned")
    entry = TWINS[name] = Twin(name, reference)

    def kernel(*args: P.args, **kwargs: P.kwargs) -> R:
        if ENABLED and entry.on:
            applies = entry.applies
            # Most calls pass no keywords; spreading an empty dict costs a little each call, and a tick of a few
            # creatures is hundreds of these calls.
            if kwargs:
                if applies is None or applies(*args, **kwargs):
                    return entry.compiled(*args, **kwargs)
            elif applies is None or applies(*args):
                return entry.compiled(*args)
        return reference(*args, **kwargs)

    functools.update_wrapper(kernel, reference)
    entry.kernel = kernel
    _BY_KERNEL[kernel] = entry
    return kernel


def _entry(kernel: Callable[..., Any]) -> Twin:
    try:
        return _BY_KERNEL[kernel]
    except (KeyError, TypeError):
        raise TypeError(f"kernel must be a function decorated with jit.twinned, got {kernel!r}") from None


def wire(kernel: Callable[..., Any], compiled: Callable[..., Any], applies: Callable[..., bool] | None = None) -> None:
    """Give the twinned ``kernel`` its compiled twin, taken where ``applies(*args)`` (always if None).

    Raises:
        TypeError: ``kernel`` is not a :func:`twinned` kernel, or ``compiled``/``applies`` not callable.
        ValueError: the kernel already has a twin.
    """
    entry = _entry(kernel)
    if not callable(compiled):
        raise TypeError(f"compiled twin of {entry.name} must be callable, got {compiled!r}")
    if applies is not None and not callable(applies):
        raise TypeError(f"applies of {entry.name} must be callable or None, got {applies!r}")
    if entry.compiled is not None:
        raise ValueError(f"{entry.name} already has a compiled twin")
    entry.compiled, entry.applies = compiled, applies
    entry._refresh()


def reference_of(kernel: Callable[..., Any]) -> Callable[..., Any]:
    """The numpy reference behind a :func:`twinned` kernel (for a twin that hands rows back to it).

    Raises:
        TypeError: ``kernel`` is not a :func:`twinned` kernel.
    """
    return _entry(kernel).reference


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


def set_twin_enabled(name: str, flag: bool) -> bool:
    """Switch the twin of the kernel registered as ``name`` on or off alone; returns the previous setting.

    While it is off its reference runs even with :data:`ENABLED` True (the other twins are unaffected).

    Raises:
        TypeError: ``flag`` is not a bool.
        KeyError: no kernel is registered under ``name``.
    """
    if not isinstance(flag, bool):
        raise TypeError(f"flag must be a bool, got {flag!r}")
    if name not in TWINS:
        raise KeyError(f"no twinned kernel named {name!r}; registered: {', '.join(TWINS)}")
    entry = TWINS[name]
    previous, entry.enabled = entry.enabled, flag
    entry._refresh()
    return previous


class Pass:
    """A system's compiled common case, switchable by name (:func:`register_pass`).

    Attributes:
        name: the registry key, a short name (``"gait_ride"``).
        doc: one line: which system runs it and what it computes.
        twins: qualified names of the twinned kernels that make the pass (switched off with it), often none.
        enabled: False while switched off (:func:`set_pass_enabled`, :func:`without`): its system then runs
            its numpy path.
    """

    __slots__ = ("name", "doc", "twins", "enabled")

    def __init__(self, name: str, doc: str, twins: tuple[str, ...]) -> None:
        self.name, self.doc, self.twins, self.enabled = name, doc, twins, True

    def runs(self) -> bool:
        """Whether the pass's compiled calls run now: switched on, and the compiled kernels too (:data:`ENABLED`)."""
        return ENABLED and self.enabled


#: Every registered pass by name, in registration order.
PASSES: dict[str, Pass] = {}


def register_pass(name: str, doc: str, twins: Sequence[Callable[..., Any]] = ()) -> Pass:
    """Register a system's compiled common case as the switchable pass ``name``; returns it (the system reads it).

    ``twins``: :func:`twinned` kernels that are the pass itself (their dispatch decides which calls it takes):
    while the pass is off they are off too.

    Raises:
        TypeError: ``name`` or ``doc`` is not a non-empty string, or a twin is not a :func:`twinned` kernel.
        ValueError: a pass of that name is already registered.
    """
    if not (isinstance(name, str) and name and isinstance(doc, str) and doc):
        raise TypeError(f"a pass's name and doc must be non-empty strings, got {name!r} and {doc!r}")
    if name in PASSES:
        raise ValueError(f"a pass named {name!r} is already registered")
    entries = [_entry(kernel) for kernel in twins]
    entry = PASSES[name] = Pass(name, doc, tuple(t.name for t in entries))
    for twin in entries:
        twin.owners = (*twin.owners, entry)
        twin._refresh()
    return entry


def passes() -> dict[str, Pass]:
    """Every registered pass by name, in registration order (a copy: switch them with :func:`set_pass_enabled`)."""
    return dict(PASSES)


def set_pass_enabled(name: str, flag: bool) -> bool:
    """Switch the pass registered as ``name`` (and its twins) on or off; returns the previous setting.

    Raises:
        TypeError: ``flag`` is not a bool.
        KeyError: no pass is registered under ``name``.
    """
    if not isinstance(flag, bool):
        raise TypeError(f"flag must be a bool, got {flag!r}")
    if name not in PASSES:
        raise KeyError(f"no pass named {name!r}; registered: {', '.join(PASSES)}")
    entry = PASSES[name]
    previous, entry.enabled = entry.enabled, flag
    for twin in entry.twins:
        TWINS[twin]._refresh()
    return previous


@contextlib.contextmanager
def without(*names: str) -> Iterator[None]:
    """``with without(name, ...):`` runs the block with those passes or twins off, then restores.

    Raises:
        KeyError: a name is neither a registered pass nor a twinned kernel.
    """
    unknown = [name for name in names if name not in PASSES and name not in TWINS]
    if unknown:
        raise KeyError(f"no pass or twinned kernel named {', '.join(map(repr, unknown))}; passes: "
                       f"{', '.join(PASSES)}")
    previous = []
    try:
        for name in names:
            switch = set_pass_enabled if name in PASSES else set_twin_enabled
            previous.append((switch, name, switch(name, False)))
        yield
    finally:
        for switch, name, flag in reversed(previous):
            switch(name, flag)


def backend() -> str:
    """``"numba"`` or ``"numpy"``: which kernels run now (for benchmark reports)."""
    return "numba" if ENABLED else "numpy"
