"""Per-limb turning terms of Anchoring: the turn's share of a foot's motion, the stagger fade, the turn lead.

Batch contract: per-body values ``(B,)``, per-limb values ``(L,)`` and points
``(L, 3)``; ``limb_body`` ``(L,)`` int maps limbs to bodies.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit

#: Floor on the speeds and lengths divided by, so a still body or a zero lead gives no NaN.
SPEED_FLOOR = 1e-12


def turn_share(omega: np.ndarray, ground_speed: np.ndarray, limb_body: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """``(L,)`` signed share of the turn in each foot's motion: its speed about the pivot, ``|omega|·radius``, over
    that plus the body's ``ground_speed``; signed as the yaw rate ``omega`` ``(B,)``."""
    tangential = np.abs(omega)[limb_body] * radius
    share = tangential / np.maximum(tangential + ground_speed[limb_body], SPEED_FLOOR)
    return np.sign(omega)[limb_body] * share


@jit.twinned
def turn_lead_angle(omega: np.ndarray, ground_speed: np.ndarray, limb_body: np.ndarray, radius: np.ndarray,
                    duration: np.ndarray, max_lead: np.ndarray) -> np.ndarray:
    """``(L,)`` signed angle (rad) each foot's target is turned ahead about its body's pivot.

    :func:`turn_share` of the yaw rate ``omega`` ``(B,)`` rad/s and ``ground_speed`` ``(B,)`` m/s at the
    feet's ``radius`` ``(L,)`` m, times the landing lead: half the turn over a step of ``duration``
    ``(L,)`` s, at most ``max_lead`` ``(L,)`` rad.
    """
    lead = np.minimum(0.5 * np.abs(omega)[limb_body] * duration, max_lead)
    return turn_share(omega, ground_speed, limb_body, radius) * lead


@jit.twinned
def stagger_fade(yaw_rate: np.ndarray, ahead: np.ndarray, speed: np.ndarray, touched: np.ndarray, limb_body: np.ndarray,
                 radius: np.ndarray, full_ahead: float) -> tuple[np.ndarray, bool]:
    """``(L,)`` share of the gait pattern's stagger to take away, and whether any is.

    The share of a foot's motion that is straight ahead (``|ahead|`` over ``speed`` plus its speed about the
    pivot, ``|yaw_rate|·radius``) keeps the whole stagger from ``full_ahead`` up, none at 0; only ``touched``
    ``(B,)`` bodies fade.
    """
    tangential = np.abs(yaw_rate)[limb_body] * radius
    keep = np.abs(ahead)[limb_body] / np.maximum(speed[limb_body] + tangential, SPEED_FLOOR)
    fade = np.where(touched[limb_body], np.clip((full_ahead - keep) / full_ahead, 0.0, 1.0), 0.0)
    return fade, bool(np.any(fade > 0.0))


@jit.twinned
def turn_lead(base: np.ndarray, position: np.ndarray, limb_body: np.ndarray, lead: np.ndarray, angle: np.ndarray,
              step: np.ndarray, cap: float) -> np.ndarray:
    """``(L, 3)`` leads of targets ``base`` ``(L, 3)`` with their turn ``angle`` ``(L,)`` about their bodies' origins
    added to the walk's ``lead`` ``(L, 3)``, on the ground plane (y 0), each at most ``cap`` times its body's
    ``step`` ``(B,)`` long; ``position`` ``(B, 3)``, ``limb_body`` ``(L,)`` int.

    The turn's part is :func:`ecs_loco.core.footing.turned` of the target less the target (a rotation about +Y by ``angle``).
    """
    c, s = np.cos(angle), np.sin(angle)
    dx, dz = base[:, 0] - position[:, 0][limb_body], base[:, 2] - position[:, 2][limb_body]
    tx = lead[:, 0] + (c - 1.0) * dx + s * dz
    tz = lead[:, 2] + (c - 1.0) * dz - s * dx
    k = np.minimum(1.0, cap * step[limb_body] / np.maximum(np.hypot(tx, tz), SPEED_FLOOR))
    out = np.zeros_like(lead)
    out[:, 0] = tx * k
    out[:, 2] = tz * k
    return out


