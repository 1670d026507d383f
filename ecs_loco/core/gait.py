"""Gait kernels: the starting pattern, body tilt from limb pairs, the plane through the feet, centre of mass.

Batch contract: points ``(..., 3)`` in world frame unless a name says body
frame; per-pair and per-limb scalars ``(...)``.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit
from ecs_loco.core.vec import clamp


def starting_displacement(n: int, step_size: float) -> np.ndarray:
    """Forward offsets ``(n,)`` of thesis Appendix II for limbs in alternating order.

    Limb ``i`` of ``n`` moves ``step/(2n) + step/(4n)·i`` along the body's
    forward axis, with signs − + + − − + + − …, so limbs ``2k`` and ``2k+1``
    (a left-right pair) always move opposite ways.
    """
    i = np.arange(n)
    distance = step_size / (2.0 * n) + step_size / (4.0 * n) * i
    # The thesis's disparity counter, bumped after every even index.
    disparity = (i + 1) // 2
    sign = np.where(disparity % 2 != 0, 1.0, -1.0)
    return sign * distance


def pair_tilt(a: npt.ArrayLike, b: npt.ArrayLike, yaw: npt.ArrayLike, axis: str, threshold: npt.ArrayLike,
              pitch: npt.ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Tilt angle of the line from tip ``b`` to tip ``a`` in the body's yaw frame.

    ``axis="pitch"`` measures along body forward (+Z): positive when the
    front tip is higher (nose up). ``axis="roll"`` measures along body left
    (+X): positive when the left tip is higher (right side down). Pairs whose
    height difference is below ``threshold``, or with no spread along the axis,
    count as level (angle 0).
    Returns ``(angle, spread)``: radians, and the horizontal spread along the
    axis in metres (near 0 means the pair says nothing about that axis).

    ``pitch`` (radians, nose up), when given, is taken out of the pair's vector
    before a roll is measured: on a slope, left and right feet that are not
    side by side differ in height because of the slope, not because of roll.
    """
    yaw = np.asarray(yaw, np.float64)
    pitch_cs = None if pitch is None else (np.cos(pitch), np.sin(pitch))
    return pair_tilt_cs(a, b, np.cos(yaw), np.sin(yaw), axis, threshold, pitch_cs)


def pair_tilt_cs(a: npt.ArrayLike, b: npt.ArrayLike, cos_yaw: npt.ArrayLike, sin_yaw: npt.ArrayLike, axis: str,
                 threshold: npt.ArrayLike, pitch_cs: tuple[npt.ArrayLike, npt.ArrayLike] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """:func:`pair_tilt` given the cosines and sines of ``yaw`` (and ``pitch_cs = (cos, sin)`` of ``pitch``).

    Bit for bit the same result. For speed: a body's many pairs share its
    angles, so the caller takes the sines once per body and gathers them.
    """
    if axis not in ("pitch", "roll"):
        raise ValueError(f"axis must be 'pitch' or 'roll', got {axis!r}")
    v = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    # The yaw-only body frame (to_body_yaw), written out on the columns.
    dx = cos_yaw * x - sin_yaw * z
    dy = y
    dz = sin_yaw * x + cos_yaw * z
    if pitch_cs is not None:
        c, s = pitch_cs
        dy, dz = c * dy - s * dz, s * dy + c * dz
    along = dz if axis == "pitch" else dx
    spread = np.abs(along)
    angle = np.arctan2(dy * np.where(along < 0.0, -1.0, 1.0), spread)
    # Tips one above the other say nothing about this axis (and have no sign).
    angle = np.where((np.abs(dy) < threshold) | (spread == 0.0), 0.0, angle)
    return angle, spread


@jit.twinned
def tilt_by_body(anchors: np.ndarray, pairs: np.ndarray, cos_yaw: np.ndarray, sin_yaw: np.ndarray, axis: str,
                 threshold: np.ndarray, limb_weight: np.ndarray, min_spread: float,
                 pitch_cs: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """``(B,)`` each body's tilt: the mean :func:`pair_tilt_cs` angle of its limb pairs, weighted by the pair's limb weights.

    ``anchors`` ``(L, 3)`` world tips; ``pairs`` ``(P, 3)`` int rows ``(limb a, limb b, body)``;
    ``cos_yaw``, ``sin_yaw``, ``threshold`` ``(B,)`` per body (and ``pitch_cs`` a ``(cos, sin)`` pair of
    ``(B,)`` for roll); ``limb_weight`` ``(L,)``. Pairs spread less than ``min_spread`` along the axis
    count for nothing; a body with no pair that counts gets 0.
    """
    if axis not in ("pitch", "roll"):
        raise ValueError(f"axis must be 'pitch' or 'roll', got {axis!r}")
    n_bodies = len(cos_yaw)
    a, b, body = pairs[:, 0], pairs[:, 1], pairs[:, 2]
    angle, spread = pair_tilt_cs(
        anchors[a], anchors[b], cos_yaw[body], sin_yaw[body], axis, threshold[body],
        None if pitch_cs is None else (pitch_cs[0][body], pitch_cs[1][body]),
    )
    weight = 0.5 * (limb_weight[a] + limb_weight[b]) * (spread > min_spread)
    num = np.bincount(body, weights=angle * weight, minlength=n_bodies)
    den = np.bincount(body, weights=weight, minlength=n_bodies)
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


def contact_weight(planted: npt.ArrayLike, progress: npt.ArrayLike, air_share: npt.ArrayLike) -> np.ndarray:
    """``(...)`` how planted each foot is: 1 planted; in the air ``1 - (1 - air_share)·sin(π·s)``.

    ``s`` is the swing's ``progress`` clipped to [0, 1], so the weight leaves 1 at lift-off and comes back to
    it at touch-down without a jump, lowest (``air_share``, in [0, 1], a float or one per foot) at mid-swing.
    """
    # (``clamp``, not ``np.clip``: the two differ only in the sign of a zero, whose sine weighs the same.)
    s = clamp(np.asarray(progress, np.float64), 0.0, 1.0)
    return np.where(planted, 1.0, 1.0 - (1.0 - air_share) * np.sin(np.pi * s))


def contact_point(planted: np.ndarray, position: np.ndarray, lift_off: np.ndarray, destination: np.ndarray,
                  progress: np.ndarray) -> np.ndarray:
    """``(..., 3)`` where each foot bears on the ground: its planted position, or in the air the point
    ``progress`` (clipped to [0, 1]) of the way from its lift-off to its destination (world frame).

    Continuous through a step: the lift-off point at ``progress`` 0, the destination at 1.
    """
    s = np.clip(np.asarray(progress, np.float64), 0.0, 1.0)[..., None]
    along = lift_off + (destination - lift_off) * s
    return np.where(np.asarray(planted)[..., None], position, along)


@jit.twinned
def fit_plane(points: np.ndarray, weight: np.ndarray, group: np.ndarray, centre: np.ndarray,
              min_spread: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least-squares planes ``y = c + a·(x - cx) + b·(z - cz)``, one per group of points.

    Batch contract: ``N`` points in ``G`` groups give ``G`` planes. ``points`` ``(N, 3)`` world frame,
    ``weight`` ``(N,)`` (>= 0), ``group`` ``(N,)`` int in ``[0, G)``, ``centre`` ``(G, 3)`` world frame
    (only x and z are used: the plane's height ``c`` is measured above it). Returns ``(coef, ok)``:
    ``coef`` ``(G, 3)`` holding ``(a, b, c)`` (slopes, metres per metre, along +X and +Z, and the height
    in metres), and ``ok`` ``(G,)`` bool: the group's points span a plane, spread at least ``min_spread``
    metres (a float or ``(G,)``; a weighted standard deviation) across their narrowest horizontal
    direction. Where not ok, ``coef`` is zero.
    """
    points = np.asarray(points, np.float64)
    weight = np.asarray(weight, np.float64)
    n_groups = len(centre)
    dx = points[:, 0] - centre[group, 0]
    dz = points[:, 2] - centre[group, 2]
    y = points[:, 1]

    def total(v):
        return np.bincount(group, weights=weight * v, minlength=n_groups)

    sw = total(np.ones_like(dx))
    safe = np.where(sw > 0, sw, 1.0)
    # Moments about the weighted mean: the slopes are a 2x2 solve, the height follows.
    mx, mz, my = total(dx) / safe, total(dz) / safe, total(y) / safe
    sxx = total(dx * dx) / safe - mx * mx
    szz = total(dz * dz) / safe - mz * mz
    sxz = total(dx * dz) / safe - mx * mz
    sxy = total(dx * y) / safe - mx * my
    szy = total(dz * y) / safe - mz * my
    det = sxx * szz - sxz * sxz
    # The smaller eigenvalue of the horizontal covariance: the spread across the narrowest direction, squared.
    half = 0.5 * (sxx + szz)
    narrow = half - np.sqrt(np.maximum(half * half - det, 0.0))
    ok = (sw > 0) & (narrow >= min_spread * min_spread) & (det > 0)
    d = np.where(ok, det, 1.0)
    a = np.where(ok, (sxy * szz - szy * sxz) / d, 0.0)
    b = np.where(ok, (szy * sxx - sxy * sxz) / d, 0.0)
    c = np.where(ok, my - a * mx - b * mz, 0.0)
    return np.stack([a, b, c], axis=-1), ok


@jit.twinned
def feet_plane(planted: np.ndarray, position: np.ndarray, lift_off: np.ndarray, destination: np.ndarray,
               progress: np.ndarray, weight: np.ndarray, member_limb: np.ndarray, member_group: np.ndarray,
               centre: np.ndarray, min_spread: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """:func:`fit_plane` through the feet's :func:`contact_point` s, each group taking the feet listed for it.

    Feet ``(L,)``/``(L, 3)`` as :func:`contact_point` takes them, ``weight`` ``(L,)`` each foot's weight;
    ``member_limb``, ``member_group`` ``(M,)`` int: the foot and the group of each of the ``M`` points
    (a foot may count in several groups); ``centre`` ``(G, 3)`` and ``min_spread`` as :func:`fit_plane`
    takes them. Returns :func:`fit_plane` 's ``(coef (G, 3), ok (G,))``.
    """
    point = contact_point(planted, position, lift_off, destination, progress)
    return fit_plane(point[member_limb], np.asarray(weight, np.float64)[member_limb], member_group, centre,
                     min_spread)


@jit.twinned
def shortened_change(fraction: np.ndarray, limb_body: np.ndarray, pitch0: np.ndarray, pitch1: np.ndarray,
                     roll0: np.ndarray, roll1: np.ndarray, y0: np.ndarray,
                     y1: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each body's change of pitch, roll and height, shortened to the least share its limbs allow.

    ``fraction`` ``(L,)`` the share of the change each limb allows (1: all of it), ``limb_body`` ``(L,)`` int;
    ``pitch0``, ``roll0`` (radians) and ``y0`` (metres) ``(B,)`` where each body is, ``pitch1``, ``roll1``,
    ``y1`` ``(B,)`` where the change would take it. Returns ``(scale, whole, pitch, roll, y)`` ``(B,)``: the
    share each body takes (the least of its limbs', at most 1), whether that is all of it (the change then
    lands exactly on its targets) and the angles and height reached.
    """
    scale = np.ones(len(pitch0))
    # A NaN share is kept as its body's share, as np.minimum keeps it (the compiled twin keeps it too); that is
    # the result, not a fault to warn about.
    with np.errstate(invalid="ignore"):
        np.minimum.at(scale, limb_body, fraction)
    whole = scale >= 1.0
    pitch = np.where(whole, pitch1, pitch0 + (pitch1 - pitch0) * scale)
    roll = np.where(whole, roll1, roll0 + (roll1 - roll0) * scale)
    y = np.where(whole, y1, y0 + (y1 - y0) * scale)
    return scale, whole, pitch, roll, y


@jit.twinned
def settled_tilt(planted: np.ndarray, limb_body: np.ndarray, rides: np.ndarray, alpha: np.ndarray,
                 pitch: np.ndarray, pitch_target: np.ndarray, roll: np.ndarray,
                 roll_target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(pitch, roll)`` ``(B,)`` radians eased by ``alpha`` toward their targets where a body may settle.

    A body settles its tilt while all its feet are down (``planted`` ``(L,)`` bool of limbs on bodies
    ``limb_body`` ``(L,)`` int) or where it ``rides`` ``(B,)`` bool its feet mid-step; elsewhere it keeps
    its angles exactly. ``alpha``, ``pitch``, ``pitch_target``, ``roll``, ``roll_target``: ``(B,)``.
    """
    in_air = np.bincount(limb_body, weights=(~planted).astype(float), minlength=len(pitch))
    settle = np.where((in_air == 0) | rides, alpha, 0.0)
    return pitch + (pitch_target - pitch) * settle, roll + (roll_target - roll) * settle


def plane_tilt(slope_x: npt.ArrayLike, slope_z: npt.ArrayLike, cos_yaw: npt.ArrayLike,
               sin_yaw: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """``(pitch, roll)`` radians ``(...)`` that put a body's up axis on the normal of the plane ``y = a·x + b·z``.

    ``slope_x``, ``slope_z`` are ``a`` and ``b``; ``cos_yaw``, ``sin_yaw`` the body's heading. Pitch is nose up
    positive (the plane rising ahead), roll right side down positive (the plane rising to the left),
    as :func:`ecs_loco.core.frames.body_rotation` composes them: yaw, then pitch, then roll.
    """
    a = np.asarray(slope_x, np.float64)
    b = np.asarray(slope_z, np.float64)
    ahead = a * sin_yaw + b * cos_yaw
    left = a * cos_yaw - b * sin_yaw
    return np.arctan(ahead), np.arctan2(left, np.sqrt(1.0 + ahead * ahead))


@jit.twinned
def centre_of_mass(root: np.ndarray, mid: np.ndarray, tip: np.ndarray, limb_weight: np.ndarray, limb_body: np.ndarray,
                   body_weight: np.ndarray, body_position: np.ndarray) -> np.ndarray:
    """``(B, 3)`` each body's centre of mass: its limbs' weights at the mean of their root, mid and tip, and its
    own weight at its position; the position where the weights sum to 0.

    ``root``, ``mid``, ``tip`` ``(L, 3)``, ``limb_weight`` ``(L,)``, ``limb_body`` ``(L,)`` int,
    ``body_weight`` ``(B,)``, ``body_position`` ``(B, 3)``.
    """
    n_bodies = len(body_weight)
    if len(limb_body):
        parts = (root + mid + tip) / 3.0
        sums, total = weighted_mean_by_group(parts, limb_weight, limb_body, n_bodies)
    else:
        sums, total = np.zeros((n_bodies, 3)), np.zeros(n_bodies)
    sums = sums + body_weight[:, None] * body_position
    total = total + body_weight
    ok = total > 0
    return np.where(ok[:, None], sums / np.where(ok, total, 1.0)[:, None], body_position)


def weighted_mean_by_group(values: npt.ArrayLike, weights: npt.ArrayLike, group: np.ndarray,
                           n_groups: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-group weighted sums: returns ``(sum_w·v (G, D), sum_w (G,))`` for values ``(N, D)``."""
    values = np.asarray(values, np.float64)
    weights = np.asarray(weights, np.float64)
    total_w = np.bincount(group, weights=weights, minlength=n_groups)
    sums = np.stack(
        [np.bincount(group, weights=weights * values[:, k], minlength=n_groups) for k in range(values.shape[1])],
        axis=1,
    )
    return sums, total_w
