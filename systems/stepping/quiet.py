"""Stepping's quiet tick: the shortcuts taken while no limb is a candidate to lift.

Most ticks of a walk lift no leg: every planted foot is still near its
target, or the legs that want to step wait for a linked one in the air. On
such a tick the link check, the claims of the lift-off queue and the check
of who outranks whom all work on empty rows and change nothing; only the
queue's bookkeeping (``TipConstraint.waiting`` and ``held``,
``w.shift_goal``) and the swing advance remain. The shortcuts here give that
result without the empty work, in the same operations on the rows that
remain, so the bits are those of the full path
(:func:`ecs_loco.systems.stepping.gate.lift_queue`,
:func:`ecs_loco.systems.stepping.trigger.free_of_links`), which stays the
one source of the rules and the reference ``tests/test_stepping_quiet.py``
compares them with, tick by tick.

With the compiled kernels, two more parts of every tick run as one compiled
loop each (:mod:`ecs_loco.core.compiled.stepping_tick`): the stride clocks
and the rhythm's bias of the trigger, and the swing advance with the
landings. They do the numpy path's operations in the same order; the numpy
path (:func:`ecs_loco.systems.stepping.rhythm.rhythm_trigger`,
:func:`ecs_loco.systems.stepping.swing.advance`) is their reference.
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import TipConstraint
from ecs_loco.core import jit

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["PASS", "fused", "idle_queue", "no_rows", "passes"]

#: The switch of the quiet tick: on, its shortcuts are taken (``PASS.enabled``, on either kernel path) and, with
#: the compiled kernels, its compiled passes run (``PASS.runs()``); off, every tick keeps the full numpy path.
PASS = jit.register_pass("stepping_quiet", "Stepping: the quiet tick's shortcuts, stride clocks and swing advance")

_PASSES = None


def fused() -> bool:
    """Whether the compiled passes (:mod:`ecs_loco.core.compiled.stepping_tick`) run this tick."""
    return PASS.runs()


def passes() -> ModuleType:
    """:mod:`ecs_loco.core.compiled.stepping_tick`, imported at first use (it imports numba)."""
    global _PASSES
    if _PASSES is None:
        from ecs_loco.core.compiled import stepping_tick

        _PASSES = stepping_tick
    return _PASSES


def no_rows() -> np.ndarray:
    """``(0,)`` intp: no limb rows (what ``np.flatnonzero`` gives for an all-False mask)."""
    return np.zeros(0, np.intp)


def idle_queue(w: LocomotionWorld, want: np.ndarray) -> np.ndarray:
    """``(L,)`` bool, all False: the lift-off queue of a tick with no candidate (no limb lifts).

    ``want`` ``(L,)`` the limbs that want to step: each of them is held back
    another tick (its ``TipConstraint.waiting`` counts on), every other limb's
    wait is reset; no queue front is held and no shift asked for, as the full
    queue leaves them when nothing is about to lift.
    """
    tc = w.limb[TipConstraint]
    w.shift_goal = None
    tc.held[:] = False
    tc.waiting[:] = np.where(want, tc.waiting + w.dt, 0.0)
    return np.zeros(w.L, bool)
