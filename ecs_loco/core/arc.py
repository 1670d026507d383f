"""The step arc (thesis §3.2, as it means it).

A stepping tip moves on the straight segment from lift-off to destination and
is lifted along ``up`` by ``4·h·s·(1−s)`` for progress ``s`` in [0, 1]: zero at
both ends, ``h`` at mid-step. At ``s = 1`` it is exactly the destination.
Batch contract: points ``(..., 3)``, ``s`` and ``h`` ``(...)``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit
from ecs_loco.core.vec import clamp

UP = np.array([0.0, 1.0, 0.0])


def arc_height(s: npt.ArrayLike, h: npt.ArrayLike) -> np.ndarray:
    """Lift above the straight path, ``4·h·s·(1−s)``; ``s`` clipped to [0, 1]."""
    s = clamp(s, 0.0, 1.0)
    return 4.0 * np.asarray(h, np.float64) * s * (1.0 - s)


@jit.twinned
def arc_point(lift_off: npt.ArrayLike, destination: npt.ArrayLike, s: npt.ArrayLike, h: npt.ArrayLike,
              up: npt.ArrayLike = UP) -> np.ndarray:
    """Tip position at progress ``s`` of a step from ``lift_off`` to ``destination``.

    ``up`` ``(3,)`` or per step ``(..., 3)``: the direction the arc lifts
    along (its length is the lift per metre of ``h``; a leaning arc's up is
    tilted sideways). Where ``s >= 1`` the result is ``destination`` bit for
    bit, so feet land exactly where the step was aimed whatever the tick length.
    """
    lift_off = np.asarray(lift_off, np.float64)
    destination = np.asarray(destination, np.float64)
    s = np.asarray(s, np.float64)
    up = np.asarray(up, np.float64)
    h = np.asarray(h, np.float64)
    sc = clamp(s, 0.0, 1.0)[..., None]
    p = lift_off + (destination - lift_off) * sc + up * arc_height(s, h)[..., None]
    return np.where((s >= 1.0)[..., None], destination, p)


@jit.twinned
def path_samples(lift_off: npt.ArrayLike, destination: npt.ArrayLike, s: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(x, y, z)``, each ``(n, S)``: the straight paths from ``lift_off`` to ``destination`` ``(n, 3)`` at progress ``s`` ``(S,)``."""
    lift_off = np.asarray(lift_off, np.float64)
    destination = np.asarray(destination, np.float64)
    s = np.asarray(s, np.float64)
    line = lift_off[:, None, :] + (destination - lift_off)[:, None, :] * s[None, :, None]
    return line[..., 0], line[..., 1], line[..., 2]


def clearing_lift(ground: np.ndarray, hit: np.ndarray, path_y: np.ndarray, s: np.ndarray, reach: np.ndarray,
                  adapt: np.ndarray, step_height: npt.ArrayLike, top: npt.ArrayLike, arc_clearance: float,
                  swing_clearance: float, swing_floor: float, swing_taper: float) -> np.ndarray:
    """``(n,)`` arc heights: at least ``step_height``, at most ``top``, that lift the arc over the ground on its path.

    ``ground``, ``hit``, ``path_y`` ``(n, S)``: the walkable ground at the path's samples at progress ``s``
    ``(S,)`` (0 and 1 at the ends), whether there is any, and the path's own height there. A sample must clear
    the highest ground of the intervals either side of it (the path plus the lift is concave in progress, so
    between two samples it is lowest at one of them) where that ground stands above the path by more than
    ``arc_clearance`` of the leg's ``reach`` ``(n,)``; it is then cleared by that much, or, for ``adapt`` ``(n,)``
    legs, where it stands above by more than ``swing_floor`` of that, by ``swing_clearance`` of the reach
    tapered over the first and last ``swing_taper`` of the step. ``step_height``, ``top`` ``(n,)``.
    """
    g = np.where(hit, ground, -np.inf)
    highest = np.maximum(np.maximum(g[:, :-2], g[:, 1:-1]), g[:, 2:])
    si = s[None, 1:-1]
    reach = reach[:, None]
    clearance = arc_clearance * reach
    adapt = adapt[:, None]
    excess = highest - path_y[:, 1:-1]
    taper = np.minimum(1.0, np.minimum(si, 1.0 - si) / swing_taper)
    lift = np.where(adapt, swing_clearance * reach * taper, clearance)
    floor = np.where(adapt, swing_floor * clearance, clearance)
    need = np.where(excess > floor, (excess + lift) / (4.0 * si * (1.0 - si)), 0.0).max(axis=1)
    return np.maximum(step_height, np.minimum(need, top))
