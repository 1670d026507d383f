"""Compiled twins of :mod:`ecs_loco.core.full_move`: Movement's common case, a loop each (same bits).

:func:`full_motion` runs ``asked_motion_into`` and ``eased_motion_into`` (:mod:`ecs_loco.core.compiled.motion`)
for one body at a time, then moves it; :func:`full_reach` places both hips of a leg as
``transform_rows_into`` does, takes its fraction with :func:`ecs_loco.core.compiled.reach.annulus_row`
and its guard test as ``leaves_reach_rows``; :func:`margin_screen_clear` walks the limbs once for the
groups' feet and the groups once for their bounds. Each fills the outputs its caller made.

Each ``applies`` checks only the types (float64, bool or int arrays of the right number of
dimensions, a float ``dt``): it runs at every call, so it is kept to one cheap test an argument.
The kernels check the shapes themselves and raise ``ValueError`` as their references do.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.frames import _rotation_into
from ecs_loco.core.compiled.reach import annulus_row
from ecs_loco.core.compiled.schedule import asked_gate_strength
from ecs_loco.core.compiled.vec import F64
from ecs_loco.core.full_move import SCREEN_MARGIN, SCREEN_SLACK


_BOOL = np.dtype(np.bool_)


def _typed(kind, ndim, *arrays) -> bool:
    """Every one of ``arrays`` is a numpy array of dtype float64 (``kind`` ``"f"``), bool (``"b"``) or int (``"i"``).

    (``ndim`` documents the shape the kernel reads; a wrong number of dimensions fails numba's typing
    rather than reading wrong memory, so it is not checked at every call. A loop, not a generator:
    this runs at every call.)
    """
    try:
        if kind == "f":
            for a in arrays:
                if a.dtype != F64 or type(a) is not np.ndarray:
                    return False
        elif kind == "b":
            for a in arrays:
                if a.dtype != _BOOL or type(a) is not np.ndarray:
                    return False
        else:
            for a in arrays:
                if a.dtype.kind != "i" or type(a) is not np.ndarray:
                    return False
    except AttributeError:  # not an array
        return False
    return True


def full_motion_applies(strafe, forward, sprint, movement_speed, sprint_multiplier, weight, cos_yaw, sin_yaw,
                        foothold_scale, alpha, velocity, yaw_rate, turn, turn_rate_deg, turn_cap, dt, position, yaw,
                        vel_out, rate_out, pos_out, yaw_out) -> bool:
    """float64 ``(B,)`` columns and ``(B, 3)`` rows, a bool ``sprint``, a float ``dt``."""
    return (isinstance(dt, float) and _typed("b", 1, sprint)
            and _typed("f", 1, strafe, forward, movement_speed, sprint_multiplier, weight, cos_yaw, sin_yaw,
                       foothold_scale, alpha, yaw_rate, turn, turn_rate_deg, turn_cap, yaw, rate_out, yaw_out)
            and _typed("f", 2, velocity, position, vel_out, pos_out))


@kernel
def _wide(a, n, k):
    """``a`` (2 or 3 dimensions) has ``n`` rows of ``k`` values."""
    return a.shape[0] == n and a.shape[1] == k


@kernel
def _motion_shapes(strafe, forward, sprint, movement_speed, sprint_multiplier, weight, cos_yaw, sin_yaw,
                   foothold_scale, alpha, velocity, yaw_rate, turn, turn_rate_deg, turn_cap, position, yaw, vel_out,
                   rate_out, pos_out, yaw_out):
    B = strafe.shape[0]
    for n in (forward.shape[0], sprint.shape[0], movement_speed.shape[0], sprint_multiplier.shape[0], weight.shape[0],
              cos_yaw.shape[0], sin_yaw.shape[0], foothold_scale.shape[0], alpha.shape[0], yaw_rate.shape[0],
              turn.shape[0], turn_rate_deg.shape[0], turn_cap.shape[0], yaw.shape[0], rate_out.shape[0],
              yaw_out.shape[0]):
        if n != B:
            raise ValueError("full_motion: every body column must have the rows of strafe")
    if not _wide(velocity, B, 3):
        raise ValueError("full_motion: velocity must have shape (B, 3)")
    if not _wide(position, B, 3):
        raise ValueError("full_motion: position must have shape (B, 3)")
    if not _wide(vel_out, B, 3):
        raise ValueError("full_motion: vel_out must have shape (B, 3)")
    if not _wide(pos_out, B, 3):
        raise ValueError("full_motion: pos_out must have shape (B, 3)")


@kernel
def full_motion(strafe, forward, sprint, movement_speed, sprint_multiplier, weight, cos_yaw, sin_yaw,
                foothold_scale, alpha, velocity, yaw_rate, turn, turn_rate_deg, turn_cap, dt, position, yaw, vel_out,
                rate_out, pos_out, yaw_out):
    """``full_move.full_motion``: per body the asked motion, eased, and the move, into the outputs."""
    _motion_shapes(strafe, forward, sprint, movement_speed, sprint_multiplier, weight, cos_yaw, sin_yaw,
                   foothold_scale, alpha, velocity, yaw_rate, turn, turn_rate_deg, turn_cap, position, yaw, vel_out,
                   rate_out, pos_out, yaw_out)
    turning = False
    for i in range(turn.shape[0]):
        if turn[i] != 0.0:
            turning = True
    for i in range(strafe.shape[0]):
        # asked_motion
        l0, l1, l2 = -strafe[i], 0.0, forward[i]
        m = math.sqrt((l0 * l0 + l1 * l1) + l2 * l2)
        m = 1.0 if m < 1.0 else m  # np.maximum(m, 1.0), NaN kept
        l0 /= m
        l2 /= m
        speed = movement_speed[i] / weight[i] * (sprint_multiplier[i] if sprint[i] else 1.0)
        # the full rate: np.radians, then np.minimum with the cap (NaN kept) once any body turns
        full_rate = turn_rate_deg[i] * (math.pi / 180.0)
        if turning:
            cap = turn_cap[i]
            full_rate = full_rate if (full_rate < cap or full_rate != full_rate) else cap
        # eased_motion, nothing hit, a leader
        c, s, a = cos_yaw[i], sin_yaw[i], alpha[i]
        fs = foothold_scale[i]
        d0 = ((c * l0 + s * l2) * speed) * fs
        d1 = (0.0 * speed) * fs
        d2 = ((-s * l0 + c * l2) * speed) * fs
        v0 = velocity[i, 0] + (d0 - velocity[i, 0]) * a
        v1 = velocity[i, 1] + (d1 - velocity[i, 1]) * a
        v2 = velocity[i, 2] + (d2 - velocity[i, 2]) * a
        rate = yaw_rate[i] + (-turn[i] * full_rate - yaw_rate[i]) * a
        vel_out[i, 0] = v0
        vel_out[i, 1] = v1
        vel_out[i, 2] = v2
        rate_out[i] = rate
        # the move, on the ground plane
        pos_out[i, 0] = position[i, 0] + v0 * dt
        pos_out[i, 1] = position[i, 1]
        pos_out[i, 2] = position[i, 2] + v2 * dt
        yaw_out[i] = yaw[i] + rate * dt
    return vel_out, rate_out, pos_out, yaw_out


def full_reach_applies(R0, pos0, yaw_trig, pitch_trig, roll_trig, pos1, limb_body, rest_root, planted, tip,
                       destination, stretch_limit, reach, min_reach, fold_margin, chain_root, R1_out, hips_out) -> bool:
    """float64 poses ``(B, 3, 3)``, ``(B, 3)``, sines ``(2, B)`` and limb rows ``(L, 3)``, ``(L,)``; int indices,
    bool ``planted``."""
    return (isinstance(fold_margin, float) and _typed("i", 1, limb_body, chain_root) and _typed("b", 1, planted)
            and _typed("f", 3, R0, R1_out)
            and _typed("f", 2, pos0, pos1, rest_root, tip, destination, hips_out, yaw_trig, pitch_trig, roll_trig)
            and _typed("f", 1, stretch_limit, reach, min_reach))


@kernel
def _reach_shapes(R0, pos0, yaw_trig, pitch_trig, roll_trig, pos1, limb_body, rest_root, planted, tip, destination,
                  stretch_limit, reach, min_reach, chain_root, R1_out, hips_out):
    B, L = pos0.shape[0], limb_body.shape[0]
    if pos0.shape[1] != 3 or pos1.shape[0] != B or pos1.shape[1] != 3:
        raise ValueError("full_reach: pos0 and pos1 must have shape (B, 3)")
    if not (_wide(R0, B, 3) and R0.shape[2] == 3 and _wide(R1_out, B, 3) and R1_out.shape[2] == 3):
        raise ValueError("full_reach: R0 and R1_out must have shape (B, 3, 3)")
    if not (_wide(yaw_trig, 2, B) and _wide(pitch_trig, 2, B) and _wide(roll_trig, 2, B)):
        raise ValueError("full_reach: yaw_trig, pitch_trig and roll_trig must have shape (2, B)")
    if stretch_limit.shape[0] != B or chain_root.shape[0] != B:
        raise ValueError("full_reach: stretch_limit and chain_root must have shape (B,)")
    if not (_wide(rest_root, L, 3) and _wide(tip, L, 3) and _wide(destination, L, 3)):
        raise ValueError("full_reach: rest_root, tip and destination must have shape (L, 3)")
    if not _wide(hips_out, L, 3):
        raise ValueError("full_reach: hips_out must have shape (L, 3)")
    if planted.shape[0] != L or reach.shape[0] != L or min_reach.shape[0] != L:
        raise ValueError("full_reach: planted, reach and min_reach must have shape (L,)")


@kernel
def full_reach(R0, pos0, yaw_trig, pitch_trig, roll_trig, pos1, limb_body, rest_root, planted, tip, destination,
               stretch_limit, reach, min_reach, fold_margin, chain_root, R1_out, hips_out):
    """``full_move.full_reach``: per body the rotation after the move (as ``rotation_from_trig``), then per leg
    both hips, its fraction and its guard test; a bad index raises."""
    _reach_shapes(R0, pos0, yaw_trig, pitch_trig, roll_trig, pos1, limb_body, rest_root, planted, tip, destination,
                  stretch_limit, reach, min_reach, chain_root, R1_out, hips_out)
    B = pos0.shape[0]
    for b in range(B):
        if chain_root[b] < -B or chain_root[b] >= B:
            raise IndexError("full_reach: chain_root must index the bodies")
    for i in range(limb_body.shape[0]):
        if limb_body[i] < 0 or limb_body[i] >= B:
            raise IndexError("full_reach: limb_body must index the bodies")
    R1 = R1_out
    for b in range(B):
        # rotation_from_trig of (cos yaw, sin yaw, cos pitch, -sin pitch, cos roll, sin roll)
        cy, sy = yaw_trig[0, b], yaw_trig[1, b]
        cp, sp = pitch_trig[0, b], -pitch_trig[1, b]
        cr, sr = roll_trig[0, b], roll_trig[1, b]
        _rotation_into(cy, sy, cp, sp, cr, sr, R1, b)
    full = True
    for i in range(limb_body.shape[0]):
        b = limb_body[i]
        src = tip if planted[i] else destination
        p0, p1, p2 = src[i, 0], src[i, 1], src[i, 2]
        v0, v1, v2 = rest_root[i, 0], rest_root[i, 1], rest_root[i, 2]
        h00 = ((pos0[b, 0] + R0[b, 0, 0] * v0) + R0[b, 0, 1] * v1) + R0[b, 0, 2] * v2
        h01 = ((pos0[b, 1] + R0[b, 1, 0] * v0) + R0[b, 1, 1] * v1) + R0[b, 1, 2] * v2
        h02 = ((pos0[b, 2] + R0[b, 2, 0] * v0) + R0[b, 2, 1] * v1) + R0[b, 2, 2] * v2
        h10 = ((pos1[b, 0] + R1[b, 0, 0] * v0) + R1[b, 0, 1] * v1) + R1[b, 0, 2] * v2
        h11 = ((pos1[b, 1] + R1[b, 1, 0] * v0) + R1[b, 1, 1] * v1) + R1[b, 1, 2] * v2
        h12 = ((pos1[b, 2] + R1[b, 2, 0] * v0) + R1[b, 2, 1] * v1) + R1[b, 2, 2] * v2
        hips_out[i, 0] = h10
        hips_out[i, 1] = h11
        hips_out[i, 2] = h12
        if not full:
            continue  # (the hips are still wanted)
        lo, hi = min_reach[i], reach[i]
        r_min = lo + fold_margin * (hi - lo)
        sl = stretch_limit[b]
        r_max = (sl if sl < 1.0 or sl != sl else 1.0) * hi  # np.minimum(sl, 1.0), NaN kept
        e0, e1, e2 = h00 - p0, h01 - p1, h02 - p2
        t = annulus_row(e0, e1, e2, h10 - h00, h11 - h01, h12 - h02, r_min, r_max)
        # A chain moves in full where each of its legs' fractions, min'ed from 1, stays 1.
        if not t >= 1.0:
            full = False
            continue
        g0, g1, g2 = h10 - p0, h11 - p1, h12 - p2
        d0 = math.sqrt((e0 * e0 + e1 * e1) + e2 * e2)
        d1 = math.sqrt((g0 * g0 + g1 * g1) + g2 * g2)
        if (d1 > hi and d1 > d0) or (d1 < lo and d1 < d0):
            full = False
    return R1_out, hips_out, full


def margin_screen_clear_applies(limb_group, planted, held, was_planted, was_at, tip, margin, margin_at, com, velocity,
                                dt, intent_length, sprint, movement_speed, sprint_multiplier, weight, speed_gait,
                                margin_fraction, footprint, stable_lift, static) -> bool:
    """Int ``(L,)`` groups with bool and float64 limb columns, float64 and bool ``(B,)`` body columns, a float ``dt``."""
    return (isinstance(dt, float) and _typed("i", 1, limb_group)
            and _typed("b", 1, planted, held, was_planted, sprint, speed_gait, stable_lift, static)
            and _typed("f", 1, intent_length, movement_speed, sprint_multiplier, weight, margin_fraction, footprint)
            and _typed("f", 2, was_at, tip, margin, com, velocity) and _typed("f", 3, margin_at))


@kernel
def _screen_shapes(limb_group, planted, held, was_planted, was_at, tip, margin, margin_at, com, velocity,
                   intent_length, sprint, movement_speed, sprint_multiplier, weight, speed_gait, margin_fraction,
                   footprint, stable_lift, static):
    G, L = margin.shape[0], limb_group.shape[0]
    if planted.shape[0] != L or held.shape[0] != L or was_planted.shape[0] != L:
        raise ValueError("margin_screen_clear: planted, held and was_planted must have shape (L,)")
    if was_at.shape[0] != L or was_at.shape[1] != 2 or tip.shape[0] != L or tip.shape[1] != 3:
        raise ValueError("margin_screen_clear: was_at must have shape (L, 2) and tip (L, 3)")
    if margin.shape[1] != 2 or margin_at.shape[0] != G or margin_at.shape[1] != 2 or margin_at.shape[2] != 2:
        raise ValueError("margin_screen_clear: margin must have shape (B, 2) and margin_at (B, 2, 2)")
    if not (_wide(com, G, 3) and _wide(velocity, G, 3)):
        raise ValueError("margin_screen_clear: com and velocity must have shape (B, 3)")
    for n in (intent_length.shape[0], sprint.shape[0], movement_speed.shape[0], sprint_multiplier.shape[0],
              weight.shape[0], speed_gait.shape[0], margin_fraction.shape[0], footprint.shape[0],
              stable_lift.shape[0], static.shape[0]):
        if n != G:
            raise ValueError("margin_screen_clear: every body column must have the rows of margin")


@kernel
def margin_screen_clear(limb_group, planted, held, was_planted, was_at, tip, margin, margin_at, com, velocity, dt,
                        intent_length, sprint, movement_speed, sprint_multiplier, weight, speed_gait, margin_fraction,
                        footprint, stable_lift, static):
    """``full_move.margin_screen_clear``: the bodies' feet in one pass over the limbs, then each body's bound."""
    _screen_shapes(limb_group, planted, held, was_planted, was_at, tip, margin, margin_at, com, velocity,
                   intent_length, sprint, movement_speed, sprint_multiplier, weight, speed_gait, margin_fraction,
                   footprint, stable_lift, static)
    G = margin.shape[0]
    strength = asked_gate_strength(np.arange(G), intent_length, sprint, movement_speed, sprint_multiplier, weight,
                                   speed_gait)
    in_air = np.zeros(G, np.bool_)
    waits = np.zeros(G, np.bool_)
    broken = np.zeros(G, np.bool_)
    for i in range(limb_group.shape[0]):
        g = limb_group[i]
        if g < 0 or g >= G:
            raise IndexError("margin_screen_clear: limb_group must index the bodies")
        if not (planted[i] and not held[i]):
            in_air[g] = True
        if held[i]:
            waits[g] = True
        if was_planted[i] and not (planted[i] and tip[i, 0] == was_at[i, 0] and tip[i, 2] == was_at[i, 1]):
            broken[g] = True
    for g in range(G):
        sx, sz = velocity[g, 0] * dt, velocity[g, 2] * dt
        if not (stable_lift[g] and static[g] and strength[g] > 0.0 and in_air[g] and (sx != 0.0 or sz != 0.0)):
            continue
        m0 = margin[g, 0]
        if broken[g] or waits[g] or not (m0 - m0 == 0.0):  # a bound of -inf (or not a number): the screen checks
            return False
        bound = 0.0
        err = 0.0
        for k in range(2):
            dx, dz = com[g, 0] - margin_at[g, k, 0], com[g, 2] - margin_at[g, k, 1]
            far = math.sqrt(dx * dx + dz * dz)
            mk = margin[g, k]
            term = mk - far
            e = 0.0 if mk == -np.inf else abs(mk) + far
            if term != term:
                return False
            if k == 0:
                bound, err = term, e
            else:
                bound = bound if bound > term else term
                err = err if err > e else e
        length = math.sqrt(sx * sx + sz * sz)
        need = 0.5 * (margin_fraction[g] * footprint[g] * (2.0 * strength[g] - 1.0))
        slack = SCREEN_SLACK * (((err + abs(bound)) + length) + abs(need)) + SCREEN_MARGIN
        if not (bound - bound == 0.0 and length - length == 0.0 and need - need == 0.0 and slack - slack == 0.0):
            return False
        if not ((bound - length) - need > slack):
            return False
    return True
