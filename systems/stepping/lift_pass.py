"""Stepping's lift ticks with the compiled kernels: the leg clearance's candidate steps measured in one pass.

On a tick where legs lift, :class:`~ecs_loco.systems.stepping.clearance.LegClearance`
measures every candidate step of every lifting leg against the other legs of
its creature. Its numpy path puts each batch of candidates through three
calls (the tips on their arcs, the stepping legs posed, their worst overlap);
with the compiled kernels :func:`measure` does all three for the whole batch
in one call (:mod:`ecs_loco.core.compiled.clearance_pass`), with the same
bits. The numpy path stays the one source of the rules and the reference
``tests/test_stepping_lift.py`` compares this with, tick by tick. A batch
whose legs the IK solves by FABRIK keeps the numpy path. On ground with walls
the pass also hands back the posed legs of the steps it did not refuse for
the wall check, which stays numpy (a refused step stays refused whatever
the walls).

With this switch on (on either kernel path), a candidate step tried on
several routes also asks the ground under its path once
(:func:`shared_heights`) where the numpy path asks it again for each route
(``clearing_height``); without walls the heights are the same bits.
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.core import jit
from ecs_loco.systems.stepping.swing import clearing_floor

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["PASS", "fused", "measure", "shared_heights"]

#: The switch of the lift ticks' pass: on, a candidate's ground is asked once for all its routes
#: (``PASS.enabled``, on either kernel path) and, with the compiled kernels, the candidates are measured in one
#: compiled pass (``PASS.runs()``); off, the leg clearance keeps the full numpy path.
PASS = jit.register_pass("stepping_lift", "Stepping: the leg clearance of lifting legs' candidate steps")

_PASS: ModuleType | None = None


def fused() -> bool:
    """Whether :func:`measure` may run this tick (this switch and the compiled kernels on)."""
    return PASS.runs()


def shared_heights(w: LocomotionWorld, floors: np.ndarray, u: np.ndarray, rows: np.ndarray, points: np.ndarray,
                   lifted: np.ndarray, lift_off: np.ndarray, limbs: np.ndarray) -> np.ndarray:
    """``(k,)`` m: ``clearing_height`` of ``k`` entries, candidate ``u`` ``(k,)`` of row ``rows`` ``(k,)`` at
    ``points`` ``(k, 3)`` world frame swung at least ``lifted`` ``(k,)`` m, on ground without walls.

    The ``n`` rows lift off at ``lift_off`` ``(n, 3)``, limbs ``limbs`` ``(n,)``; ``floors`` ``(U, n)`` each
    candidate's :func:`~ecs_loco.systems.stepping.swing.clearing_floor`, NaN where not yet asked: filled here
    for the candidates asked first, so each is measured once whatever its routes.
    """
    known = floors[u, rows]
    ask = np.flatnonzero(np.isnan(known))
    if len(ask):
        first = np.full(floors.shape, -1)
        first[u[ask], rows[ask]] = ask  # one entry of each candidate asked (all of its entries stand at one place)
        cs, ps = np.nonzero(first >= 0)
        floors[cs, ps] = clearing_floor(w, lift_off[ps], points[first[cs, ps]], limbs[ps])
        known = floors[u, rows]
    return np.maximum(lifted, known)


def _kernels() -> ModuleType:
    """:mod:`ecs_loco.core.compiled.clearance_pass`, imported at first use (it imports numba)."""
    global _PASS
    if _PASS is None:
        from ecs_loco.core.compiled import clearance_pass

        _PASS = clearance_pass
    return _PASS


def measure(w: LocomotionWorld, inner: tuple[np.ndarray, np.ndarray, np.ndarray], idx: np.ndarray,
            row: np.ndarray, cand: np.ndarray, h: np.ndarray, up: np.ndarray, lift_off: np.ndarray,
            progress: np.ndarray, frame: np.ndarray, ra: np.ndarray, others: np.ndarray, r_others: np.ndarray,
            allowed: np.ndarray, exact: np.ndarray, moments: np.ndarray,
            kept: np.ndarray | None = None) -> np.ndarray:
    """``(m,)`` m: the worst overlap past what is allowed of ``m`` candidate steps, as the numpy path measures it
    (``arc_point``, ``LegClearance.pose``, ``excess_overlap``).

    ``inner`` ``LegClearance``'s inner-joint index ``(by, counts, start)``; ``idx`` ``(n,)`` the stepping
    limbs; entry ``i`` is row ``row[i]`` ``(m,)`` int64 stepping to ``cand[i]`` ``(m, 3)`` world frame with
    arc height ``h[i]`` ``(m,)`` m along ``up[i]`` ``(m, 3)``, from ``lift_off`` ``(n, 3)``, at ``progress``
    ``(S,)``; ``frame`` ``(5, n, S, 3)`` the rows' ``LegClearance.frame`` at those moments (no FABRIK rows);
    ``ra`` ``(n, J-1)``, ``others`` ``(n, K, S_b, J, 3)``, ``r_others`` ``(n, K, J-1)``, ``allowed``
    ``(n, K)``, ``exact`` ``(m,)`` bool and ``moments`` ``(S,)`` int64 as in
    :func:`ecs_loco.core.clearance.excess_overlap`; ``kept`` ``(m, S, J, 3)`` C-contiguous float64, when
    given: filled with the posed legs of the entries not refused (``LegClearance.pose``'s bits).
    """
    by, counts, start = inner
    as_int = np.intp
    return _kernels().foreseen_excess(
        np.ascontiguousarray(row, as_int), np.ascontiguousarray(cand, np.float64), np.ascontiguousarray(h, np.float64),
        np.ascontiguousarray(up, np.float64), np.ascontiguousarray(lift_off, np.float64),
        np.ascontiguousarray(progress, np.float64), np.ascontiguousarray(frame, np.float64),
        np.ascontiguousarray(w.mid_row[idx], as_int), np.ascontiguousarray(start[idx], as_int),
        np.ascontiguousarray(counts[idx], as_int), np.ascontiguousarray(by, as_int),
        np.ascontiguousarray(w.inner_joint, as_int), np.ascontiguousarray(w.inner_segment, as_int),
        np.ascontiguousarray(w.inner_local, np.float64), np.ascontiguousarray(ra, np.float64),
        np.ascontiguousarray(others, np.float64), np.ascontiguousarray(r_others, np.float64),
        np.ascontiguousarray(allowed, np.float64), np.ascontiguousarray(exact, np.bool_),
        np.ascontiguousarray(moments, as_int), kept)
