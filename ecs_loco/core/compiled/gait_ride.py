"""Compiled passes of Gait's common tick (:mod:`ecs_loco.systems.gait_ride`): a body riding its feet.

Three loops, split around the transcendental values numpy computes between
them (its vectorised ``sin``, ``arctan``, ``arctan2``, ``exp``, ``cos`` and
libm's, which compiled code would call, differ in the last bit for some inputs):

1. :func:`plane_pass`: the centres of mass, each foot's weight, the plane through
   the feet, the plane's slopes in each body's yaw frame and the ease's exponent;
2. :func:`height_pass`: the eased tilt, the ride height over the plane and the
   floor under the body and its hips;
3. :func:`change_pass`: the new hips, each planted leg's allowed share of the
   change and the shortened change, written into the bodies' columns.

Each performs the operations of the numpy path of :class:`ecs_loco.systems.gait.Gait`
in the same order (the compiled twins it reuses are tested against their references
in ``tests/test_jit.py``), so the results are equal bit for bit; the numpy path is
the reference (``tests/test_gait_ride.py`` walks both). Outputs are arrays the
caller made: a compiled call hands back given arrays more cheaply than new ones.
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.compiled._numba import checked_row, kernel
from ecs_loco.core.compiled.frames import rotation_from_trig, transform_rows_into
from ecs_loco.core.compiled.gait import centre_of_mass, feet_plane_rows, shortened_change_rows
from ecs_loco.core.compiled.reach import annulus_into
from ecs_loco.core.compiled.terrain import height_into

# The serial builds, as globals (compiled code calls a dispatcher it finds at module level).
_transform_rows = transform_rows_into.serial
_annulus = annulus_into.serial
_height_rows = height_into.serial


@kernel
def _np_max(x, y):
    """``np.maximum`` of two floats, NaN kept (``y`` on a tie, as numpy returns for signed zeros)."""
    if x != x:
        return x
    if y != y:
        return y
    return x if x > y else y


@kernel
def _np_min(x, y):
    """``np.minimum`` of two floats, NaN kept (``y`` on a tie)."""
    if x != x:
        return x
    if y != y:
        return y
    return x if x < y else y


@kernel
def plane_pass(root, mid, tip, limb_mass, limb_body, body_mass, position, planted, foot, lift_off, destination,
               progress, sine, air_share, min_weight, member_limb, member_group, plane_min_spread, footprint,
               cos_yaw, sin_yaw, neg_dt, speed, ride_height, rotation, rest_root, reach, com, coef, ok, tilt, rate,
               hips, query):
    """Centres of mass into ``com`` ``(B, 3)``; each body's plane through its feet into ``coef`` ``(B, 3)``,
    ``ok`` ``(B,)``; the plane's slope ahead, its slope to the left and ``sqrt(1 + ahead²)`` into ``tilt``
    ``(3, B)`` (``gait.plane_tilt`` before its arctangents); the ease's exponent into ``rate`` ``(B,)``.

    ``sine`` ``(L,)``: ``sin(π·s)`` of each foot's clipped swing progress (``gait.contact_weight``'s);
    ``limb_mass``, ``body_mass`` the raw weights (the centre of mass takes them as they are, the feet and
    the ease floored at ``min_weight``). The hips of the pose now (``rotation`` ``(B, 3, 3)``, the bodies'
    positions and the limbs' ``rest_root`` ``(L, 3)``) go into ``hips`` ``(L, 3)``, and the ground queries
    Gait makes under the centres of mass and under those hips into ``query`` ``(3, B + L)`` (x, z and the
    height cast from), bodies first. Returns how many bodies' feet span a plane.
    """
    B = position.shape[0]
    L = planted.shape[0]
    com[:] = centre_of_mass(root, mid, tip, limb_mass, limb_body, body_mass, position)
    _transform_rows(rotation, position, limb_body, rest_root, hips)
    weight = np.empty(L)
    for i in range(L):
        contact = 1.0 if planted[i] else 1.0 - (1.0 - air_share[i]) * sine[i]
        weight[i] = _np_max(limb_mass[i], min_weight) * contact
    spread = np.empty(B)
    for b in range(B):
        spread[b] = plane_min_spread * footprint[b]
    feet_plane_rows(planted, foot, lift_off, destination, progress, weight, member_limb, member_group, position,
                    spread, coef, ok)
    count = 0
    for b in range(B):
        a, c = coef[b, 0], coef[b, 1]
        ahead = a * sin_yaw[b] + c * cos_yaw[b]
        tilt[0, b] = ahead
        tilt[1, b] = a * cos_yaw[b] - c * sin_yaw[b]
        tilt[2, b] = math.sqrt(1.0 + ahead * ahead)
        rate[b] = neg_dt * speed[b] / _np_max(body_mass[b], min_weight)
        if ok[b]:
            count += 1
        query[0, b], query[1, b], query[2, b] = com[b, 0], com[b, 2], position[b, 1] + ride_height[b]
    for i in range(L):
        query[0, B + i], query[1, B + i], query[2, B + i] = hips[i, 0], hips[i, 2], hips[i, 1] + reach[i]
    return count


@kernel
def height_pass(decay, pitch, pitch_target, roll, roll_target, coef, com, position, ride_height, ground, hit,
                min_clearance, limb_body, hips, out, alpha, lookup, query, table, nx, nz, x0, z0, x1, z1, cell,
                xmin, xmax, zmin, zmax):
    """Into ``out`` ``(3, B)``: the eased pitch and roll and the eased height of bodies riding their feet, and
    into ``alpha`` ``(B,)`` the share of the way each eases this tick.

    ``decay`` ``(B,)`` ``exp`` of the ease's exponent; ``ground``, ``hit`` ``(B + L,)`` the walkable ground
    of :func:`plane_pass` 's ``query``: under the centres of mass, then under the current ``hips`` ``(L, 3)``.
    With ``lookup`` the ground is the bare heightfield (``Terrain.bare_heightfield``: its ``table``, grid and
    footprint ``xmin .. zmax``), looked up here into ``ground`` and ``hit`` as ``Terrain.ground_at`` does; else
    the caller filled them. The height eases toward the plane's height under the centre of mass plus the
    ride height, but no lower than the floor of ``Gait._floor``.
    """
    if lookup:
        _height_rows(table, nx, nz, x0, z0, x1, z1, cell, query[0], query[1], ground)
        for i in range(ground.shape[0]):
            x, z = query[0, i], query[1, i]
            hit[i] = x >= xmin and x <= xmax and z >= zmin and z <= zmax
    B = position.shape[0]
    floor = np.empty(B)
    for b in range(B):
        clear = min_clearance * ride_height[b]
        floor[b] = ground[b] + clear if hit[b] else -np.inf
    for i in range(limb_body.shape[0]):
        b = checked_row(limb_body[i], B, False)
        if b < 0:
            raise IndexError("limb_body out of range for the bodies")
        if hit[B + i]:
            need = (ground[B + i] + min_clearance * ride_height[b]) + (position[b, 1] - hips[i, 1])
        else:
            need = -np.inf
        floor[b] = _np_max(floor[b], need)
    for b in range(B):
        a = 1.0 - decay[b]
        alpha[b] = a
        out[0, b] = pitch[b] + (pitch_target[b] - pitch[b]) * a
        out[1, b] = roll[b] + (roll_target[b] - roll[b]) * a
        level = (coef[b, 2] + coef[b, 0] * (com[b, 0] - position[b, 0])) + coef[b, 1] * (com[b, 2] - position[b, 2])
        goal = _np_max(level + ride_height[b], floor[b])
        y = position[b, 1]
        out[2, b] = y + (goal - y) * a


@kernel
def change_pass(cos_yaw, sin_yaw, trig0, trig1, position, eased, pitch, roll, limb_body, rest_root, planted, foot,
                destination, reach, min_reach, fold_margin, stretch_limit, shifting, shift, limb_mass, body_mass, com,
                rotation, moved, hips, cols, whole):
    """The change of pitch, roll and height, shortened so no leg leaves its band, written into ``pitch``,
    ``roll`` and ``position[:, 1]`` ``(B,)``; returns whether every body took all of it.

    ``trig0``, ``trig1`` ``(4, B)``: the cosines and sines of the pitch and the roll now and of the eased
    ones ``eased[:2]`` ``(2, B)`` (``eased[2]`` the eased heights). With ``shifting``, the bodies also move
    by ``shift`` ``(B, 2)`` on the ground plane (the gate's shift and the sway), shortened with the rest, and
    the body's share of each centre of mass ``com`` ``(B, 3)`` moves with it (``limb_mass``, ``body_mass``
    the raw weights). Fills ``rotation`` ``(B, 3, 3)`` with the eased angles' rotation, ``moved`` ``(B, 3)``
    (the positions the change would reach), ``hips`` ``(L, 3)`` (their hips), ``cols`` ``(4, B)`` scratch
    and ``whole`` ``(B,)``.
    """
    B = position.shape[0]
    L = limb_body.shape[0]
    R0 = rotation_from_trig(cos_yaw, sin_yaw, trig0[0], -trig0[1], trig0[2], trig0[3])
    hips0 = np.empty((L, 3))
    _transform_rows(R0, position, limb_body, rest_root, hips0)
    rotation[:] = rotation_from_trig(cos_yaw, sin_yaw, trig1[0], -trig1[1], trig1[2], trig1[3])
    for b in range(B):
        moved[b, 0], moved[b, 1], moved[b, 2] = position[b, 0], eased[2, b], position[b, 2]
        if shifting:
            moved[b, 0] += shift[b, 0]
            moved[b, 2] += shift[b, 1]
    _transform_rows(rotation, moved, limb_body, rest_root, hips)
    anchors = np.empty((L, 3))
    r_min = np.empty(L)
    r_max = np.empty(L)
    for i in range(L):
        for k in range(3):
            anchors[i, k] = foot[i, k] if planted[i] else destination[i, k]
        r_min[i] = min_reach[i] + fold_margin * (reach[i] - min_reach[i])
        r_max[i] = _np_min(stretch_limit[limb_body[i]], 1.0) * reach[i]
    share = np.empty(L)
    _annulus(hips0, hips, anchors, r_min, r_max, share)
    y0 = np.empty(B)
    for b in range(B):
        y0[b] = position[b, 1]
    scale, p, r, y = cols[0], cols[1], cols[2], cols[3]
    shortened_change_rows(share, limb_body, pitch, eased[0], roll, eased[1], y0, eased[2], scale, whole, p, r, y)
    every = True
    for b in range(B):
        pitch[b], roll[b], position[b, 1] = p[b], r[b], y[b]
        if not whole[b]:
            every = False
    if shifting:
        limbs = np.zeros(B)
        for i in range(L):
            limbs[limb_body[i]] += limb_mass[i]
        for b in range(B):
            if whole[b]:
                mx, mz = shift[b, 0], shift[b, 1]
                position[b, 0], position[b, 2] = moved[b, 0], moved[b, 2]
            else:
                mx, mz = shift[b, 0] * scale[b], shift[b, 1] * scale[b]
                position[b, 0], position[b, 2] = position[b, 0] + mx, position[b, 2] + mz
            share = body_mass[b] / _np_max(body_mass[b] + limbs[b], 1e-12)
            com[b, 0] += mx * share
            com[b, 2] += mz * share
    return every
