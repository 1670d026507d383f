"""Body sway kernels: how much each foot carries over a stride, and where the centre of mass leans to.

Batch contract: per-foot values ``(n, N)`` (``n`` bodies of ``N`` foot slots)
or ``(L,)``; ground-plane points ``(..., 2)`` holding world ``(x, z)``, metres.

A walking animal whose feet cannot always hold it statically leans toward the
feet that carry it: over the feet still down while one swings, and back as it
lands. :func:`support_weight` says how much each foot carries, phase-locked to
the stride (a foot about to lift already carries less, a landing foot takes
its share back before it touches down), and :func:`lean_goal` where the centre
of mass leans to: across the way only (a lean along it would hold the pace
back or push it), part of the way from the middle of all the feet toward the
middle of the feet weighted by what they carry, never farther than a cap.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit
from ecs_loco.core.gait import contact_point

__all__ = ["lean_goal", "smoothstep", "support_goal", "support_weight"]


def smoothstep(x: npt.ArrayLike) -> np.ndarray:
    """``(...)`` ``3x² - 2x³`` of ``x`` clipped to [0, 1]: 0 to 1 with a flat start and end."""
    t = np.clip(np.asarray(x, np.float64), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def support_weight(planted: npt.ArrayLike, progress: npt.ArrayLike, until_lift: npt.ArrayLike,
                   due: npt.ArrayLike, lead: float, air: float, land: float) -> np.ndarray:
    """``(...)`` in [``air``, 1]: how much of its share of the body each foot carries.

    ``planted`` ``(...)`` bool; ``progress`` ``(...)`` the swing's progress
    (0 at lift-off, 1 at touch-down) of a foot in the air; ``until_lift``
    ``(...)`` strides until a planted foot's lift-off phase (``inf`` where no
    rhythm says when it lifts); ``due`` ``(...)`` bool, the foot is in its
    lift-off window (it lifts as soon as it may). A planted foot carries 1,
    easing down to ``air`` over the last ``lead`` strides before its lift-off
    phase and staying there while it is due; a foot in the air carries
    ``air`` until the last ``land`` share of its swing, over which it eases
    back up to 1 at touch-down. Continuous through a lift-off on time.
    Raises ``ValueError`` unless ``lead > 0``, ``air`` is in [0, 1] and
    ``land`` in (0, 1].
    """
    if not lead > 0.0:
        raise ValueError(f"lead must be > 0 strides, got {lead!r}")
    if not 0.0 <= air <= 1.0:
        raise ValueError(f"air must be in [0, 1], got {air!r}")
    if not 0.0 < land <= 1.0:
        raise ValueError(f"land must be in (0, 1], got {land!r}")
    until = np.asarray(until_lift, np.float64)
    near = np.where(np.isfinite(until), 1.0 - until / lead, 0.0)
    drop = np.where(np.asarray(due, bool), 1.0, smoothstep(near))
    standing = 1.0 - (1.0 - air) * drop
    swinging = air + (1.0 - air) * smoothstep((np.asarray(progress, np.float64) - (1.0 - land)) / land)
    return np.where(np.asarray(planted, bool), standing, swinging)


def lean_goal(points: np.ndarray, mask: np.ndarray, weight: np.ndarray, com: np.ndarray, across: np.ndarray,
              share: float, cap: np.ndarray) -> np.ndarray:
    """``(n, 2)`` where each body's centre of mass leans to over its feet.

    ``points`` ``(n, N, 2)`` where each foot bears on the ground, ``mask``
    ``(n, N)`` the slots that are feet, ``weight`` ``(n, N)`` what each
    carries (:func:`support_weight`), ``com`` ``(n, 2)`` the centre of mass,
    ``across`` ``(n, 2)`` the unit ground direction across the body (its
    right), ``share`` in [0, 1] how far of the way toward the carrying feet,
    ``cap`` ``(n,)`` the farthest lean from the middle of the feet, as a
    share of their mean distance from it across the body. The goal
    keeps the centre of mass's place along the body and puts it across the
    body at the middle of all the feet plus ``share`` of the way from there to
    their weighted middle (at most ``cap``). A body with no feet keeps its
    centre of mass.
    """
    m = mask.astype(np.float64)
    count = m.sum(1)
    middle = (points * m[..., None]).sum(1) / np.maximum(count, 1.0)[:, None]
    wm = weight * m
    carried = (points * wm[..., None]).sum(1) / np.maximum(wm.sum(1), 1e-12)[:, None]
    lean = share * ((carried - middle) * across).sum(1)
    half = (np.abs(((points - middle[:, None]) * across[:, None]).sum(2)) * m).sum(1) / np.maximum(count, 1.0)
    lean = np.clip(lean, -cap * half, cap * half)
    off = ((middle - com) * across).sum(1) + lean
    goal = com + off[:, None] * across
    return np.where((count > 0)[:, None] & (wm.sum(1) > 0)[:, None], goal, com)


@jit.twinned
def support_goal(slots: np.ndarray, planted: np.ndarray, progress: np.ndarray, position: np.ndarray,
                 lift_off: np.ndarray, destination: np.ndarray, until_lift: np.ndarray, due: np.ndarray,
                 limb_weight: np.ndarray, com: np.ndarray, across: np.ndarray, lead: float, air: float, land: float,
                 share: float, max_lean: float) -> np.ndarray:
    """``(n, 2)`` :func:`lean_goal` of ``n`` bodies over their feet, each foot carrying :func:`support_weight`.

    ``slots`` ``(n, N)`` int64 each body's limb rows, -1 padded; per limb ``(L,)``: ``planted``, ``progress``,
    ``until_lift``, ``due`` as :func:`support_weight` takes them, ``position``, ``lift_off``, ``destination``
    ``(L, 3)`` world (where each foot bears on the ground: :func:`ecs_loco.core.gait.contact_point`),
    ``limb_weight`` ``(L,)`` each limb's share of its body; ``com`` ``(n, 2)`` and ``across`` ``(n, 2)`` ground
    ``(x, z)``; ``lead``, ``air``, ``land`` as :func:`support_weight`, ``share`` and ``max_lean`` (every body's
    ``cap``) as :func:`lean_goal`.
    """
    mask = slots >= 0
    s = np.maximum(slots, 0)
    weight = support_weight(planted, progress, until_lift, due, lead, air, land)
    point = contact_point(planted, position, lift_off, destination, progress)[:, [0, 2]]
    return lean_goal(point[s], mask, weight[s] * limb_weight[s], com, across, share, np.full(len(slots), max_lean))
