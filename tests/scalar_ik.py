"""Slow, literal, one-limb twin of ``ecs_loco.core.ik.solve_two_bone`` (tests only).

The kernel evaluates Unity's SolveTwoBoneIK in closed form on whole batches.
This twin instead runs the steps one after another on plain Python floats,
rotating with unit quaternions (w, x, y, z) the way the Unity code does:

1. lerp the target; 2. measure the bones; 3. interior angles old and new;
4. bend axis with its fallbacks; 5. turn the mid bone by old - new, then
aim the root; 6. swing about AC towards the hint.

The degenerate-case rules (thresholds and fallbacks) are the ones the kernel
documents, so both can be compared everywhere.
"""

from __future__ import annotations

import math

SIN2_PARALLEL = 1e-10
FLOOR2 = 1e-200
FLOOR_L12 = 1e-150
ANTIPARALLEL2 = 1e-12
HINT_MIN_ARM2 = 1e-3


# --- vectors (3-tuples) -----------------------------------------------------

def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def length(a):
    return math.sqrt(dot(a, a))


def unit(a):
    return scale(a, 1.0 / length(a))


def lerp(a, b, t):
    return add(a, scale(sub(b, a), t))


def reject(a, n):
    """Part of ``a`` normal to the unit vector ``n``."""
    return sub(a, scale(n, dot(a, n)))


# --- quaternions (w, x, y, z) -----------------------------------------------

IDENTITY = (1.0, 0.0, 0.0, 0.0)


def quat_axis_angle(axis, angle):
    """Rotation by ``angle`` radians about the unit vector ``axis``."""
    s = math.sin(angle / 2.0)
    return (math.cos(angle / 2.0), axis[0] * s, axis[1] * s, axis[2] * s)


def quat_mul(p, q):
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (
        pw * qw - px * qx - py * qy - pz * qz,
        pw * qx + px * qw + py * qz - pz * qy,
        pw * qy - px * qz + py * qw + pz * qx,
        pw * qz + px * qy - py * qx + pz * qw,
    )


def quat_rotate(q, v):
    """``q v q*`` for a unit quaternion ``q``."""
    conj = (q[0], -q[1], -q[2], -q[3])
    _, x, y, z = quat_mul(quat_mul(q, (0.0, v[0], v[1], v[2])), conj)
    return (x, y, z)


def quat_from_to(a, b, half_turn_axis):
    """Minimal rotation taking the direction of ``a`` onto that of ``b``.

    Identity when either is (near) zero. When they point (almost) opposite ways
    the rotation is a half turn about ``half_turn_axis`` followed by the small
    remaining rotation.
    """
    if dot(a, a) <= FLOOR2 or dot(b, b) <= FLOOR2:
        return IDENTITY
    a_hat, b_hat = unit(a), unit(b)
    s = add(a_hat, b_hat)
    if dot(s, s) < ANTIPARALLEL2:
        flip = quat_axis_angle(half_turn_axis, math.pi)
        return quat_mul(quat_from_to(quat_rotate(flip, a), b, half_turn_axis), flip)
    c = cross(a_hat, b_hat)
    sine = length(c)
    if sine == 0.0:
        return IDENTITY
    return quat_axis_angle(scale(c, 1.0 / sine), math.atan2(sine, dot(a_hat, b_hat)))


# --- the solver -------------------------------------------------------------

def interior_angle_now(ab, bc):
    """Angle at the mid joint between BA and BC, from the vectors themselves."""
    ba = scale(ab, -1.0)
    return math.atan2(length(cross(ba, bc)), dot(ba, bc))


def interior_angle_for(side, l1, l2):
    """Angle opposite ``side`` in a triangle with sides ``l1``, ``l2`` (clamped)."""
    c = (l1 * l1 + l2 * l2 - side * side) / (2.0 * l1 * l2)
    return math.acos(min(1.0, max(-1.0, c)))


def bend_axis(ab, bc, at, ah):
    """Unit axis the mid bone turns about; ``ah`` is None when no hint is active."""
    l1s, l2s = dot(ab, ab), dot(bc, bc)
    normal = cross(ab, bc)
    if dot(normal, normal) > SIN2_PARALLEL * l1s * l2s + FLOOR2:
        return unit(normal)
    # Collinear chain. The axis must be normal to the bone direction.
    if l1s > FLOOR2:
        e1 = unit(ab)
    elif l2s > FLOOR2:
        e1 = unit(bc)
    else:
        e1 = (0.0, 1.0, 0.0)
    ref = bc if l2s > FLOOR2 else e1
    axis = None
    for lever in ([ah] if ah is not None else []) + [at]:
        c = cross(lever, ref)
        if dot(c, c) > SIN2_PARALLEL * dot(lever, lever) * dot(ref, ref) + FLOOR2:
            axis = c
            break
    if axis is None:
        r = unit(ref)
        axis = reject((0.0, 1.0, 0.0), r)
        if dot(axis, axis) <= SIN2_PARALLEL:
            axis = reject((1.0, 0.0, 0.0), r)
    return unit(reject(axis, e1))


def solve_two_bone_scalar(root, mid, tip, target, hint=None, hint_weight=1.0, position_weight=1.0):
    """One limb: returns ``(new_mid, new_tip)`` as 3-tuples."""
    a = tuple(float(x) for x in root)
    b = tuple(float(x) for x in mid)
    c = tuple(float(x) for x in tip)
    t = lerp(c, tuple(float(x) for x in target), float(position_weight))
    hint_active = hint is not None and hint_weight > 0.0
    ah = sub(tuple(float(x) for x in hint), a) if hint_active else None

    ab, bc, at = sub(b, a), sub(c, b), sub(t, a)
    l1, l2 = length(ab), length(bc)

    # Step 3-5a: turn the mid bone so the interior angle becomes the one for |AT|.
    axis = bend_axis(ab, bc, at, ah)
    if l1 * l2 > FLOOR_L12:
        old = interior_angle_now(ab, bc)
        new = interior_angle_for(length(at), l1, l2)
        bc = quat_rotate(quat_axis_angle(axis, old - new), bc)

    # Step 5b: aim the whole chain so AC points along AT.
    aim = quat_from_to(add(ab, bc), at, axis)
    ab = quat_rotate(aim, ab)
    ac = add(ab, quat_rotate(aim, bc))

    # Step 6: swing about AC towards the hint, weighted on the half angle. There
    # is no axis when the solve put the tip on the root (|AC| is rounding noise).
    reach = l1 + l2
    solved_reach = min(max(length(at), abs(l1 - l2)), reach)
    if hint_active and l1 * solved_reach > FLOOR_L12:
        n = unit(ac)
        ab_p = reject(ab, n)
        ah_p = reject(ah, n)
        if dot(ab_p, ab_p) > HINT_MIN_ARM2 * reach * reach and dot(ah_p, ah_p) > (
            SIN2_PARALLEL * dot(ah, ah) + FLOOR2
        ):
            theta = math.atan2(dot(n, cross(ab_p, ah_p)), dot(ab_p, ah_p))
            theta_w = 2.0 * math.atan(hint_weight * math.tan(theta / 2.0))
            ab = quat_rotate(quat_axis_angle(n, theta_w), ab)

    return add(a, ab), add(a, ac)


# ---------------------------------------------------------------------------
# Joint-limit twins (ecs_loco/core/limits.py), one point at a time, by the
# geometric definition rather than the kernels' closed forms.
# ---------------------------------------------------------------------------

def interior_angle_scalar(a, b, c):
    u, v = sub(a, b), sub(c, b)
    lu, lv = length(u), length(v)
    if lu == 0.0 or lv == 0.0:
        return math.pi
    return math.acos(max(-1.0, min(1.0, dot(u, v) / (lu * lv))))


def hinge_reach_scalar(l1, l2, min_angle, max_angle):
    def side(t):
        return math.sqrt(max(l1 * l1 + l2 * l2 - 2.0 * l1 * l2 * math.cos(t), 0.0))

    return side(min_angle), side(max_angle)


def clamp_distance_scalar(root, target, d_min, d_max):
    v = sub(target, root)
    d = length(v)
    if d <= 1e-12:
        return tuple(target)
    r = min(max(d, d_min), d_max)
    return add(root, scale(v, r / d))


def rotate_axis_angle(v, axis, angle):
    return quat_rotate(quat_axis_angle(unit(axis), angle), v)


def clamp_to_cone_scalar(direction, axis, max_angle):
    n = length(direction)
    ang = math.acos(max(-1.0, min(1.0, dot(direction, axis) / n)))
    if ang <= max_angle:
        return tuple(direction)
    turn = cross(direction, axis)
    return rotate_axis_angle(direction, turn, ang - max_angle)


def cone_two_bone_scalar(root, mid, tip, axis, max_angle, steps=3600):
    """Brute force: try swings of the knee about root→tip, then the least rigid turn."""
    ab = sub(mid, root)

    def angle(v):
        return math.acos(max(-1.0, min(1.0, dot(v, axis) / length(v))))

    if angle(ab) <= max_angle + 1e-12:
        return tuple(mid), tuple(tip)
    t = sub(tip, root)
    best = None
    # Swing angles nearest zero first: the smallest swing that fits wins.
    for k in range(steps + 1):
        for s in (1.0, -1.0):
            phi = s * math.pi * k / steps
            v = rotate_axis_angle(ab, t, phi)
            if angle(v) <= max_angle + 1e-9:
                return add(root, v), tuple(tip)
            if best is None or angle(v) < best[0]:
                best = (angle(v), v)
    v = best[1]
    turn = cross(v, axis)
    extra = angle(v) - max_angle
    return add(root, rotate_axis_angle(v, turn, extra)), add(root, rotate_axis_angle(t, turn, extra))


def clamp_signed_scalar(angle, lo, hi):
    a = math.atan2(math.sin(angle), math.cos(angle))
    if lo <= a <= hi:
        return a
    to_lo = (lo - a) % (2.0 * math.pi)
    to_hi = (a - hi) % (2.0 * math.pi)
    return lo if to_lo <= to_hi else hi
