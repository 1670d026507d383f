"""The stride rhythm: a phase clock per body and the share of a stride at which each leg is due to lift.

Batch contract: per-body values ``(B,)``, per-limb values ``(L,)``; phases are
in strides (0..1, wrapping).

A walking body carries a clock, its stride phase, that advances by one stride
per stride period (:func:`stride_period`, :func:`advance_phase`). Each leg has
a lift-off offset in that stride (:func:`lift_offsets`): ``0.5`` for the right
side (the two legs of a segment in antiphase) plus ``step`` times its place
along its side, counted from the hindmost leg for a wave that runs back to
front (Wilson's insects and spiders; a quadruped's fore leg follows the hind
leg of its side by ``step``, Hildebrand's phase) or from the foremost for a
wave that runs head to tail (a centipede's retrograde wave). A leg is due
while the clock is within ``window`` strides past its offset (:func:`due`).
How far apart the legs of a side lift (:func:`wave_step`, :func:`quadruped_step`)
changes with speed: a slow wave gait spaces the legs of a side evenly over the
stride (``1 / legs per side``), rising to half a stride at full walking speed
(alternating tripods for six legs, tetrapods for eight); a quadruped walks a
lateral-sequence walk (fore after hind by a quarter stride) at a low Froude
number and trots (half a stride: diagonal pairs together) from a higher one.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ecs_loco.core import jit

__all__ = [
    "WaveKnobs",
    "advance_phase",
    "ALEXANDER_EXPONENT",
    "ALEXANDER_STRIDE",
    "alexander_period",
    "due",
    "lift_offsets",
    "lift_plan",
    "quadruped_step",
    "stance_rate",
    "stride_period",
    "wave_step",
]

#: Alexander's relative stride at Froude number 1: a stride is ``ALEXANDER_STRIDE·Fr^ALEXANDER_EXPONENT`` hip heights.
ALEXANDER_STRIDE = 2.3
#: The power of the Froude number in Alexander's relative stride.
ALEXANDER_EXPONENT = 0.3


class WaveKnobs(NamedTuple):
    """The numbers :func:`lift_plan` spaces the legs by (from ``RhythmTuning``; see :func:`wave_step`,
    :func:`quadruped_step`): ``retrograde_from`` legs a side from which the wave runs head to tail, the
    ``fast_step`` of such a wave (``retrograde_fast_step``) and of a back-to-front one (``wave_fast_step``),
    the quadruped's Froude band and phases, the longest ``window`` a leg is due for (strides), and
    ``gravity`` (m/s²) of the Froude number."""

    retrograde_from: float
    retrograde_fast_step: float
    wave_fast_step: float
    walk_froude: float
    trot_froude: float
    walk_phase: float
    trot_phase: float
    window: float
    gravity: float


def lift_offsets(place: np.ndarray, right: np.ndarray, step: np.ndarray) -> np.ndarray:
    """``(L,)`` lift-off phase of each leg within its body's stride, in [0, 1).

    ``place`` ``(L,)`` int, the leg's place along its side (0 for the leg the
    wave starts at); ``right`` ``(L,)`` bool, the leg is on the right (half a
    stride after its left partner); ``step`` ``(L,)`` strides between the
    lift-offs of neighbouring legs of a side.
    """
    return np.mod(0.5 * np.asarray(right, dtype=np.float64) + np.asarray(step, dtype=np.float64) * place, 1.0)


def wave_step(speed_ratio: np.ndarray, per_side: np.ndarray, fast_step: np.ndarray | float) -> np.ndarray:
    """``(n,)`` strides between neighbouring legs of a side for a many-legged wave gait.

    ``speed_ratio`` ``(n,)`` ground speed over walking speed; ``per_side``
    ``(n,)`` legs on each side. ``1 / per_side`` when standing or slow (the
    legs of a side evenly spread over the stride, a slow wave gait), rising
    linearly to ``fast_step`` (``(n,)`` or one number) at walking speed and staying there faster.
    """
    per_side = np.maximum(np.asarray(per_side, dtype=np.float64), 1.0)
    r = np.clip(np.asarray(speed_ratio, dtype=np.float64), 0.0, 1.0)
    slow = 1.0 / per_side
    return slow + (fast_step - slow) * r


def quadruped_step(froude: np.ndarray, walk_froude: float, trot_froude: float, walk_phase: float,
                   trot_phase: float) -> np.ndarray:
    """``(n,)`` strides by which a quadruped's fore foot follows the hind foot of its side (Hildebrand's phase).

    ``walk_phase`` up to Froude number ``walk_froude`` (a lateral-sequence
    walk), ``trot_phase`` from ``trot_froude`` (a trot), linear between.
    Raises ``ValueError`` unless ``walk_froude < trot_froude``.
    """
    if not walk_froude < trot_froude:
        raise ValueError(f"walk_froude must be below trot_froude ({trot_froude!r}), got {walk_froude!r}")
    f = np.clip((np.asarray(froude, dtype=np.float64) - walk_froude) / (trot_froude - walk_froude), 0.0, 1.0)
    return walk_phase + (trot_phase - walk_phase) * f


def stride_period(speed: np.ndarray, sweep: np.ndarray, swing: np.ndarray) -> np.ndarray:
    """``(B,)`` seconds of a stride at ground ``speed`` ``(B,)`` m/s, inf for a body standing still.

    A foot stands while the body carries it ``sweep`` ``(B,)`` metres back
    and swings for ``swing`` ``(B,)`` seconds: ``sweep / speed + swing``. The
    stance shortens with speed and the swing does not, so the duty factor
    ``1 - swing / period`` falls as speed rises.
    """
    speed = np.asarray(speed, dtype=np.float64)
    moving = speed > 1e-9
    return np.where(moving, np.asarray(sweep, dtype=np.float64) / np.where(moving, speed, 1.0) + swing, np.inf)


def alexander_period(speed: np.ndarray, hip_height: np.ndarray, swing: np.ndarray, gravity: float,
                     min_duty: float) -> np.ndarray:
    """``(n,)`` seconds of a quadruped's stride at ground ``speed`` ``(n,)`` m/s, inf standing still.

    The stride of Alexander's dynamic similarity, ``2.3·Fr^0.3`` hip heights
    (``hip_height`` ``(n,)`` m, ``Fr = v² / (gravity·h)``), walked at ``speed``;
    at least long enough that a step's ``swing`` ``(n,)`` s leaves the foot
    down ``min_duty`` of it (no suspension phase for ``min_duty`` 0.5).
    """
    speed = np.asarray(speed, dtype=np.float64)
    h = np.asarray(hip_height, dtype=np.float64)
    moving = speed > 1e-9
    v = np.where(moving, speed, 1.0)
    stride = ALEXANDER_STRIDE * (v * v / (gravity * h)) ** ALEXANDER_EXPONENT * h
    return np.where(moving, np.maximum(stride / v, np.asarray(swing, dtype=np.float64) / (1.0 - min_duty)), np.inf)


def stance_rate(speed_ratio: np.ndarray, alexander: np.ndarray) -> np.ndarray:
    """``(n,)`` how many times faster a stride goes by at ``speed_ratio`` ``(n,)`` (ground speed over walking
    speed) than at walking speed, its swing left out (1 at walking speed, 0 standing still).

    A wave gait's foot stands while the body carries it a fixed sweep, so its
    stance goes by as fast as the speed rises (``speed_ratio``). A stride of
    Alexander's length (``alexander`` ``(n,)`` bool) grows as ``Fr^0.3``, as
    the speed to the power 0.6, so it goes by only as the speed to the power
    ``1 - 2·0.3`` (0.4).
    """
    r = np.maximum(np.asarray(speed_ratio, dtype=np.float64), 0.0)
    return np.where(np.asarray(alexander, dtype=bool), r ** (1.0 - 2.0 * ALEXANDER_EXPONENT), r)


def advance_phase(phase: np.ndarray, dt: float, period: np.ndarray) -> np.ndarray:
    """``(B,)`` stride phase one tick of ``dt`` seconds on, in [0, 1); a body with an infinite ``period`` holds."""
    period = np.asarray(period, dtype=np.float64)
    rate = np.where(np.isfinite(period) & (period > 0.0), 1.0 / np.where(period > 0.0, period, 1.0), 0.0)
    return np.mod(np.asarray(phase, dtype=np.float64) + dt * rate, 1.0)


def due(phase: np.ndarray, offset: np.ndarray, window: np.ndarray) -> np.ndarray:
    """``(L,)`` bool: legs whose lift-off ``offset`` the clock ``phase`` ``(L,)`` passed less than ``window`` ago."""
    return np.mod(np.asarray(phase, dtype=np.float64) - offset, 1.0) < window


@jit.twinned
def lift_plan(speed: np.ndarray, walk_speed: np.ndarray, hip_height: np.ndarray, per_side: np.ndarray,
              quad: np.ndarray, backward: np.ndarray, period: np.ndarray, swing: np.ndarray, group: np.ndarray,
              front: np.ndarray, hind: np.ndarray, right: np.ndarray,
              knobs: WaveKnobs) -> tuple[np.ndarray, np.ndarray]:
    """``(offset, window)``, each ``(L,)``: every leg's lift-off phase in its group's stride and the share of a
    stride it is due for after it.

    Per group ``(G,)`` float64 (bool where a switch): ground ``speed`` and ``walk_speed`` (m/s), ``hip_height``
    (m), ``per_side`` (float, the most legs on a side), ``quad`` (a four-legged
    single body: Hildebrand's phase by Froude number, else :func:`wave_step` by
    speed over walking speed), ``backward`` (asked to walk backward: the wave
    runs the other way along the body), ``period`` and ``swing`` (s). Per
    leg ``(L,)``: its ``group`` (int), its place counted from the foremost
    (``front``) and the hindmost (``hind``) leg of its side, and ``right``
    (bool). A wave of ``knobs.retrograde_from`` or more legs a side runs head
    to tail. The window is the swing's share of the period (0 for an infinite
    one), at most ``knobs.window``, so a leg that lifts in it steps once a
    stride. Raises ``ValueError`` unless ``knobs.walk_froude < knobs.trot_froude``
    where some group is a quadruped.
    """
    ratio = np.where(walk_speed > 0.0, speed / np.where(walk_speed > 0.0, walk_speed, 1.0), 0.0)
    froude = speed * speed / (knobs.gravity * hip_height)
    many = per_side >= knobs.retrograde_from
    fast = np.where(many, knobs.retrograde_fast_step, knobs.wave_fast_step)
    if not quad.any():
        step = wave_step(ratio, per_side, fast)
    else:
        walk = quadruped_step(froude, knobs.walk_froude, knobs.trot_froude, knobs.walk_phase, knobs.trot_phase)
        step = walk if quad.all() else np.where(quad, walk, wave_step(ratio, per_side, fast))
    from_front = (many & ~quad)[group]
    place = np.where(from_front, front, hind)
    place = np.where(backward[group], np.where(from_front, hind, front), place)
    offset = lift_offsets(place, right, step[group])
    finite = np.isfinite(period)
    window = np.minimum(knobs.window, np.where(finite, swing / np.where(finite, period, 1.0), 0.0))
    return offset, window[group]
