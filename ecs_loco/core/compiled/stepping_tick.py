"""Compiled passes of Stepping's common tick (:mod:`ecs_loco.systems.stepping.quiet`): the stride clocks and the
swings.

Two loops, each the numpy path's operations in the same order, so the results
are equal bit for bit; the numpy path is the reference
(``tests/test_stepping_quiet.py`` walks both):

1. :func:`rhythm_pass`: the stride clocks one tick on and the rhythm's bias of
   the trigger (:func:`ecs_loco.systems.stepping.rhythm.rhythm_trigger` after
   its stride plan);
2. :func:`advance_pass`: every tip in the air one tick along its arc, and the
   landings (:func:`ecs_loco.systems.stepping.swing.advance`, with
   :func:`ecs_loco.core.arc.arc_point` as its twin computes it).

Both write into arrays the caller made: a compiled call hands back given arrays
more cheaply than new ones. ``%`` on floats is Python's remainder, as
``np.mod``'s: fmod moved into ``[0, 1)``, +0.0 for an exact multiple.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.compiled._numba import kernel

__all__ = ["advance_pass", "rhythm_pass"]


@kernel
def rhythm_pass(rhythm, root, group_period, dt, limb_root, offset, window, active, trigger, dist, stretch,
                step_size, late, early, reach_trigger, out, timed):
    """Advance the clocks ``rhythm`` ``(B,)`` of the groups' root bodies ``root`` ``(G,)`` by ``dt`` over their
    periods ``group_period`` ``(G,)`` s, then write the biased trigger ``out`` and the limbs due ``timed``
    ``(L,)`` bool.

    Per limb ``(L,)``: ``limb_root`` its group's root body, ``offset`` and
    ``window`` its lift-off phase and window, ``active`` its group walks to
    the rhythm, ``trigger``, ``dist``, ``stretch``, ``step_size`` as
    :func:`~ecs_loco.systems.stepping.rhythm.rhythm_trigger` takes them;
    ``late``, ``early`` (``RhythmTuning``) and ``reach_trigger``
    (``StepTuning``) its knobs.
    """
    for g in range(root.shape[0]):
        p = group_period[g]
        rate = 1.0 / p if (p > 0.0 and p < np.inf) else 0.0
        r = root[g]
        rhythm[r] = (rhythm[r] + dt * rate) % 1.0
    for i in range(limb_root.shape[0]):
        now = ((rhythm[limb_root[i]] - offset[i]) % 1.0) < window[i]
        if active[i]:
            d, size = dist[i], step_size[i]
            urgent = trigger[i] and (d > late * size or d <= size or stretch[i] > reach_trigger)
            out[i] = urgent or (now and d > early * size)
            timed[i] = now
        else:
            out[i] = trigger[i]
            timed[i] = False


@kernel
def advance_pass(planted, progress, duration, lift_off, destination, arc_height, arc_lean, position, dt, landed):
    """Move every tip not ``planted`` ``(L,)`` one tick of ``dt`` s along its arc, in place; ``landed`` ``(L,)``
    bool: the tips that landed (they are planted, their lean ``(L, 3)`` cleared).

    ``progress``, ``duration``, ``arc_height`` ``(L,)`` and ``lift_off``,
    ``destination``, ``arc_lean``, ``position`` ``(L, 3)`` world frame: the
    ``TipConstraint`` columns. The arc lifts along ``(0, 1, 0)`` plus the lean.
    """
    for i in range(planted.shape[0]):
        landed[i] = False
        if planted[i]:
            continue
        s = progress[i] + dt / duration[i]
        if s > 1.0:
            s = 1.0
        progress[i] = s
        if s >= 1.0:
            for k in range(3):
                position[i, k] = destination[i, k]
            for k in range(3):
                arc_lean[i, k] = 0.0
            planted[i] = True
            landed[i] = True
            continue
        sc = s if s > 0.0 else 0.0
        if s != s:
            sc = s  # numpy's clamp keeps NaN
        lift = ((4.0 * arc_height[i]) * sc) * (1.0 - sc)
        up0, up1, up2 = 0.0 + arc_lean[i, 0], 1.0 + arc_lean[i, 1], 0.0 + arc_lean[i, 2]
        position[i, 0] = (lift_off[i, 0] + (destination[i, 0] - lift_off[i, 0]) * sc) + up0 * lift
        position[i, 1] = (lift_off[i, 1] + (destination[i, 1] - lift_off[i, 1]) * sc) + up1 * lift
        position[i, 2] = (lift_off[i, 2] + (destination[i, 2] - lift_off[i, 2]) * sc) + up2 * lift
