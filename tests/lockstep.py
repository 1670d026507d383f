"""Lock-step harness for the compiled passes: two copies of one world, one with the passes off, compared every tick.

A pass (:func:`ecs_loco.core.jit.passes`) must leave every bit as its system's
numpy path leaves it. :class:`Lockstep` makes two copies of a world with
one factory, steps them tick by tick, the first with the named passes
switched off (:func:`ecs_loco.core.jit.without`), the second as it is, and
after each tick compares the whole state both worlds hold (:func:`state`):
every packed column of every component table and every public field of the
:class:`~ecs_loco.systems.resources.LocomotionWorld` that is an array, a
number, or a tuple or small object made of them (the caches included, the
random generator's state too). The assertion names the tick and the fields
that differ, the first (in sorted order) first.

Not a test file: the lock-step tests (``test_full_move.py``,
``test_movement_slide_turn.py``, ``test_gait_ride.py``, ``test_anchor_pass.py``,
``test_stepping_quiet.py``, ``test_ik_fused.py``, ``test_keyframe_play.py``) import it.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from ecs_loco.core import jit

#: World fields left out of the comparison: the ground and the tuning are inputs both copies share by
#: construction (a test that changes them does so on both), the entity dictionaries hold the same ids in
#: both, and the pose memo only remembers results (what it holds changes when they are computed, never
#: what they are).
SKIPPED = frozenset({"terrain", "tuning", "body_row", "limb_row", "poses"})

#: How deep :func:`state` looks into the objects a field holds (a cache's members' members).
DEPTH = 3

_SCALARS = (bool, int, float, str, bytes, np.bool_, np.integer, np.floating, type(None))


def _flatten(prefix: str, value: Any, out: dict[str, Any], depth: int) -> None:
    """Put ``value`` into ``out`` under ``prefix`` as comparable leaves (array bytes with shape and dtype)."""
    if isinstance(value, np.ndarray):
        out[prefix] = (value.dtype.str, value.shape, np.ascontiguousarray(value).tobytes())
    elif isinstance(value, _SCALARS):
        out[prefix] = ("scalar", repr(value))
    elif isinstance(value, np.random.Generator):
        out[prefix] = ("rng", repr(value.bit_generator.state))
    elif depth <= 0 or callable(value):
        return
    elif isinstance(value, (tuple, list)):
        out[prefix + ".len"] = ("len", len(value))
        for k, item in enumerate(value):
            _flatten(f"{prefix}[{k}]", item, out, depth - 1)
    elif isinstance(value, dict):
        for key, item in value.items():
            name = key.__name__ if isinstance(key, type) else repr(key)
            _flatten(f"{prefix}[{name}]", item, out, depth - 1)
    elif hasattr(value, "columns") and isinstance(getattr(value, "columns"), dict):  # a packed Table
        for name, column in value.columns.items():
            _flatten(f"{prefix}.{name}", column, out, depth - 1)
    else:
        names = list(getattr(value, "__dict__", {}))
        for klass in type(value).__mro__:
            slots = getattr(klass, "__slots__", ())
            names.extend([slots] if isinstance(slots, str) else slots)
        for name in dict.fromkeys(names):
            if not name.startswith("__") and hasattr(value, name):
                _flatten(f"{prefix}.{name}", getattr(value, name), out, depth - 1)


def state(w: Any) -> dict[str, Any]:
    """``{field path: leaf}`` of world ``w`` (a ``LocomotionWorld``): every packed column and public field.

    A component column is ``"limb[TipConstraint].position"``; a world field ``"shift_goal"``, a member of a
    cached object ``"support_groups.body_group"``.
    """
    out: dict[str, Any] = {}
    for name in sorted(w.FIELDS):
        if name.startswith("_") or name in SKIPPED:
            continue
        try:
            value = getattr(w, name)
        except (AttributeError, ValueError, TypeError):  # a property with nothing to give in this world
            continue
        _flatten(name, value, out, DEPTH)
    return out


def differences(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    """The field paths (in sorted order) whose leaves differ between states ``a`` and ``b``."""
    return [key for key in sorted(a.keys() | b.keys()) if a.get(key, "<absent>") != b.get(key, "<absent>")]


class Lockstep:
    """Two copies of one world made by ``make()``, the first stepped with the passes ``names`` off.

    ``make()`` gives a ``Simulation`` or ``(sim, ids)``; ``names`` a pass name (or twin name) or several.
    Attributes: ``sims`` ``[off, on]`` and ``ids`` ``[off, on]`` (None where ``make`` gave only a sim),
    ``ticks`` stepped so far.
    """

    def __init__(self, make: Callable[[], Any], names: str | Sequence[str]) -> None:
        self.names = (names,) if isinstance(names, str) else tuple(names)
        unknown = [n for n in self.names if n not in jit.passes() and n not in jit.TWINS]
        assert not unknown, f"no pass or twin named {unknown}; passes: {list(jit.passes())}"
        self.sims: list[Any] = []
        self.ids: list[Any] = []
        for off in (True, False):
            with self._switched(off):
                made = make()
            sim, ids = made if isinstance(made, tuple) else (made, None)
            self.sims.append(sim)
            self.ids.append(ids)
        self.ticks = 0

    @contextlib.contextmanager
    def _switched(self, off: bool) -> Iterator[None]:
        with jit.without(*self.names) if off else contextlib.nullcontext():
            yield

    def step(self, ticks: int = 1, before: Callable[[Any], None] | None = None) -> None:
        """Step both copies ``ticks`` ticks, comparing their whole state after each.

        ``before(sim)``: called on each copy before each of its ticks (the same change to both).
        """
        for _ in range(ticks):
            for off, sim in zip((True, False), self.sims):
                if before is not None:
                    before(sim)
                with self._switched(off):
                    sim.step(1)
            self.ticks += 1
            self.check()

    def check(self) -> None:
        """Assert the two copies hold the same bits now, naming the first field that differs."""
        a, b = (state(sim.world) for sim in self.sims)
        keys = differences(a, b)
        assert not keys, (f"with {', '.join(self.names)} off and on the worlds differ after tick {self.ticks}, "
                          f"first in {keys[0]} (of {len(keys)}: {', '.join(keys[:6])})")

    def each(self, act: Callable[[Any, Any], None]) -> None:
        """``act(sim, ids)`` on both copies (the same change to both)."""
        for sim, ids in zip(self.sims, self.ids):
            act(sim, ids)

    @property
    def on(self) -> Any:
        """The copy with the passes on (``sims[1]``)."""
        return self.sims[1]

    def close(self) -> None:
        for sim in self.sims:
            sim.close()
