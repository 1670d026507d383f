"""Compiled twins of :mod:`ecs_loco.core.full_move`: Movement's common case, a loop each (same bits).

:func:`full_motion` runs ``asked_motion_into`` and ``eased_motion_into`` (:mod:`ecs_loco.core.compiled.motion`)
for one body at a time, then moves it; :func:`full_reach` places both hips of a leg as
``transform_rows_into`` does, takes its fraction with :func:`ecs_loco.core.compiled.reach.annulus_row`
and its guard test as ``leaves_reach_rows``; :func:`margin_screen_clear` walks the limbs once for the
groups' feet and the groups once for their bounds. Each fills the outputs its caller made.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import kernel
from ecs_loco.core.compiled.reach import annulus_row
from ecs_loco.core.compiled.vec import F64
from ecs_loco.core.full_move import SCREEN_MARGIN, SCREEN_SLACK


_BOOL = np.dtype(np.bool_)


def _f64(*arrays) -> bool:
    for a in arrays:  # (a loop: a generator would cost more than the checks, at every call)
        if type(a) is not np.ndarray or a.dtype != F64:
            return False
    return True


def _flags(*arrays) -> bool:
    for a in arrays:
        if type(a) is not np.ndarray or a.dtype != _BOOL:
            return False
    return True


def _ints(*arrays) -> bool:
    for a in arrays:
        if type(a) is not np.ndarray or a.dtype.kind != "i" or a.ndim != 1:
            return False
    return True


def _shaped(shape, *arrays) -> bool:
    for a in arrays:
        if a.shape != shape:
            return False
    return True


def full_motion_applies(strafe, forward, sprint, movement_speed, sprint_multiplier, weight, cos_yaw, sin_yaw,
                        foothold_scale, alpha, velocity, yaw_rate, turn, full_rate, dt, position, yaw, vel_out,
                        rate_out, pos_out, yaw_out) -> bool:
    """float64 ``(B,)`` columns and ``(B, 3)`` rows, a bool ``sprint`` (else numpy's path runs, and checks)."""
    if not (_f64(strafe, forward, movement_speed, sprint_multiplier, weight, cos_yaw, sin_yaw, foothold_scale, alpha,
                 yaw_rate, turn, full_rate, yaw, rate_out, yaw_out, velocity, position, vel_out, pos_out)
            and _flags(sprint) and isinstance(dt, float) and strafe.ndim == 1):
        return False
    B = strafe.shape
    return (_shaped(B, forward, movement_speed, sprint_multiplier, weight, cos_yaw, sin_yaw, foothold_scale, alpha,
                    yaw_rate, turn, full_rate, yaw, rate_out, yaw_out, sprint)
            and _shaped((B[0], 3), velocity, position, vel_out, pos_out))


@kernel
def full_motion(strafe, forward, sprint, movement_speed, sprint_multiplier, weight, cos_yaw, sin_yaw,
                foothold_scale, alpha, velocity, yaw_rate, turn, full_rate, dt, position, yaw, vel_out, rate_out,
                pos_out, yaw_out):
    """``full_move.full_motion``: per body the asked motion, eased, and the move, into the outputs."""
    for i in range(strafe.shape[0]):
        # asked_motion
        l0, l1, l2 = -strafe[i], 0.0, forward[i]
        m = math.sqrt((l0 * l0 + l1 * l1) + l2 * l2)
        m = 1.0 if m < 1.0 else m  # np.maximum(m, 1.0), NaN kept
        l0 /= m
        l2 /= m
        speed = movement_speed[i] / weight[i] * (sprint_multiplier[i] if sprint[i] else 1.0)
        # eased_motion, nothing hit, a leader
        c, s, a = cos_yaw[i], sin_yaw[i], alpha[i]
        fs = foothold_scale[i]
        d0 = ((c * l0 + s * l2) * speed) * fs
        d1 = (0.0 * speed) * fs
        d2 = ((-s * l0 + c * l2) * speed) * fs
        v0 = velocity[i, 0] + (d0 - velocity[i, 0]) * a
        v1 = velocity[i, 1] + (d1 - velocity[i, 1]) * a
        v2 = velocity[i, 2] + (d2 - velocity[i, 2]) * a
        rate = yaw_rate[i] + (-turn[i] * full_rate[i] - yaw_rate[i]) * a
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


def full_reach_applies(R0, pos0, R1, pos1, limb_body, rest_root, planted, tip, destination, stretch_limit, reach,
                       min_reach, fold_margin, chain_root, hips_out) -> bool:
    """float64 poses ``(B, 3, 3)``, ``(B, 3)`` and limb rows ``(L, 3)``, ``(L,)``; int indices, bool ``planted``."""
    if not (_f64(R0, pos0, R1, pos1, rest_root, tip, destination, stretch_limit, reach, min_reach, hips_out)
            and _ints(limb_body, chain_root) and _flags(planted) and isinstance(fold_margin, float)):
        return False
    B, L = pos0.shape[0], limb_body.shape[0]
    return (R0.shape == R1.shape == (B, 3, 3) and pos0.shape == pos1.shape == (B, 3)
            and stretch_limit.shape == chain_root.shape == (B,)
            and rest_root.shape == tip.shape == destination.shape == hips_out.shape == (L, 3)
            and planted.shape == reach.shape == min_reach.shape == (L,))


@kernel
def full_reach(R0, pos0, R1, pos1, limb_body, rest_root, planted, tip, destination, stretch_limit, reach, min_reach,
               fold_margin, chain_root, hips_out):
    """``full_move.full_reach``: per leg both hips, its fraction and its guard test; a bad index raises."""
    B = pos0.shape[0]
    for b in range(B):
        if chain_root[b] < -B or chain_root[b] >= B:
            raise IndexError("full_reach: chain_root must index the bodies")
    for i in range(limb_body.shape[0]):
        if limb_body[i] < 0 or limb_body[i] >= B:
            raise IndexError("full_reach: limb_body must index the bodies")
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
    return hips_out, full


def margin_screen_clear_applies(limb_group, planted, held, was_planted, was_at, tip, margin, margin_at, com, velocity,
                                dt, strength, margin_fraction, footprint, stable_lift, static) -> bool:
    """Int ``(L,)`` groups with bool and float64 limb columns, float64 and bool ``(B,)`` body columns."""
    if not (_ints(limb_group) and _flags(planted, held, was_planted, stable_lift, static)
            and _f64(was_at, tip, margin, margin_at, com, velocity, strength, margin_fraction, footprint)
            and isinstance(dt, float)):
        return False
    L, G = limb_group.shape, strength.shape
    return (planted.shape == held.shape == was_planted.shape == L and was_at.shape == (L[0], 2)
            and tip.shape == (L[0], 3) and margin.shape == (G[0], 2) and com.shape == velocity.shape == (G[0], 3)
            and margin_at.shape == (G[0], 2, 2)
            and margin_fraction.shape == footprint.shape == stable_lift.shape == static.shape == G)


@kernel
def margin_screen_clear(limb_group, planted, held, was_planted, was_at, tip, margin, margin_at, com, velocity, dt,
                        strength, margin_fraction, footprint, stable_lift, static):
    """``full_move.margin_screen_clear``: the bodies' feet in one pass over the limbs, then each body's bound."""
    G = margin.shape[0]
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
