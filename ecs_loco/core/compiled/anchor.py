"""Compiled twins of :mod:`ecs_loco.core.anchor`'s passes on a bare heightfield (same operations and order, same bits).

:func:`place_targets` runs in two loops around numpy's sines and cosines of
the turn angles (compiled code must not compute them: the jit module's
docstring): :func:`place_prepass` gives the angles and the stagger fades,
:func:`place_into` everything else (and, where every target found its
foothold, writes the targets and scores them, :func:`score_rows`, the loop of
:func:`score_targets` too). The turn lead's cap divides by numpy's
``hypot`` of the lead; a lead clearly shorter than its cap (``sqrt`` of the
squares at most :data:`SURELY_SHORT` of it) is not capped whatever the last
bit of that ``hypot``, so only a tick with a lead near or over its cap asks
numpy for the lengths and runs the loop again with them. Each row's rules are
the per-row helpers of the other twins (:mod:`ecs_loco.core.compiled.terrain`,
:mod:`ecs_loco.core.compiled.foothold`, :mod:`ecs_loco.core.compiled.reach`).
"""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.anchor import SIDEWAYS_EPS, SIDEWAYS_FLOOR, check_place_args, check_score_args
from ecs_loco.core.compiled._numba import checked_row, kernel
from ecs_loco.core.compiled._numba import maximum as _max
from ecs_loco.core.compiled.foothold import edge_of, score_of
from ecs_loco.core.compiled.reach import within_fraction
from ecs_loco.core.compiled.terrain import height_at, height_normal_at
from ecs_loco.core.foothold_score import DEFAULT_TERMS
from ecs_loco.core.footing import LEAD_SPEED_FLOOR, min_normal_y
from ecs_loco.core.turning import SPEED_FLOOR

#: A lead whose length (``sqrt`` of its squared components) is at most this fraction of its cap is surely not
#: capped: ``hypot`` and that ``sqrt`` differ by a few units in the last place, far less than this margin.
SURELY_SHORT = 1.0 - 1e-9

_EMPTY = np.zeros(0)
_EMPTY.setflags(write=False)


def bare_field(terrain: object) -> tuple | None:
    """The ground's bare heightfield as ``(field, bounds)`` (its optional member ``bare_heightfield``), or None
    where it has none (a mesh, obstacles): only a bare heightfield is read by the compiled loops."""
    member = getattr(terrain, "bare_heightfield", None)
    return None if member is None else member()


def place_targets_applies(terrain, position, cos_yaw, sin_yaw, ground_speed, velocity, speed_scale, yaw_rate,
                          movement_speed, weight, sprint, sprint_multiplier, step_size, limb_body, rest_offset,
                          displacement, height, hips, reach, radius, duration, max_lead, rhythm_fade, knobs, new,
                          hit, normal_y, targets, grounded, edge, score, start, every, terms) -> bool:
    """A ground that is a bare heightfield (its optional member ``bare_heightfield``), whole-number
    ``start`` and ``every``, and fewer limbs than :data:`ecs_loco.core.jit.PARALLEL_ROWS` (the loops are
    serial: a crowd that large keeps the reference, whose kernels have parallel builds)."""
    return (len(limb_body) < jit.PARALLEL_ROWS and type(start) is int and type(every) is int
            and bare_field(terrain) is not None)


def place_targets(terrain, position, cos_yaw, sin_yaw, ground_speed, velocity, speed_scale, yaw_rate,
                  movement_speed, weight, sprint, sprint_multiplier, step_size, limb_body, rest_offset, displacement,
                  height, hips, reach, radius, duration, max_lead, rhythm_fade, knobs, new, hit, normal_y, targets,
                  grounded, edge, score, start, every, terms):
    """``anchor.place_targets`` on a bare heightfield: two compiled loops around numpy's trigonometry."""
    L = len(limb_body)
    angle, fade = np.empty(L), np.empty(L)
    flags = place_prepass(cos_yaw, sin_yaw, ground_speed, velocity, speed_scale, yaw_rate, limb_body, radius,
                          duration, max_lead, _EMPTY if rhythm_fade is None else rhythm_fade, rhythm_fade is not None,
                          knobs.stagger_ahead, angle, fade)
    if flags < 0:
        _raise_place(locals())
    turns = bool(flags & 1)
    if turns:
        ca, sa = np.cos(angle), np.sin(angle)
    else:
        ca = sa = angle
    args = (*field_args(terrain), position, cos_yaw, sin_yaw, velocity, speed_scale, movement_speed, weight, sprint,
            sprint_multiplier, step_size, limb_body, rest_offset, displacement, height, hips, reach, fade,
            bool(flags & 2), turns, ca, sa)
    tail = (*_place_knobs(knobs), new, hit, normal_y, targets, grounded, edge, score, start, every,
            *score_knobs(terms))
    status = place_into(*args, _EMPTY, False, *tail)
    if status == 2:
        # Some lead near its cap: its length from numpy (the loop left the leads' x, z in new's columns).
        length = np.hypot(new[:, 0], new[:, 2])
        status = place_into(*args, length, True, *tail)
    if status < 0:
        _raise_place(locals())
    return new, hit, normal_y, targets, grounded, edge, score, status == 1


_PLACE_ARGS = ("terrain", "position", "cos_yaw", "sin_yaw", "ground_speed", "velocity", "speed_scale", "yaw_rate",
               "movement_speed", "weight", "sprint", "sprint_multiplier", "step_size", "limb_body", "rest_offset",
               "displacement", "height", "hips", "reach", "radius", "duration", "max_lead", "rhythm_fade", "knobs",
               "new", "hit", "normal_y", "targets", "grounded", "edge", "score", "start", "every", "terms")


def _raise_place(given: dict) -> None:
    """Raise the reference's error (naming the argument) for the arguments a compiled loop refused."""
    check_place_args(tuple(given[name] for name in _PLACE_ARGS))
    raise AssertionError("place_targets: the compiled loop refused arguments the reference accepts")  # not reached


# One entry each: the grid of the last ground, the numbers of the last knobs and score terms (the systems hand
# the same objects tick after tick), so a call reads them without a dozen attribute lookups.
_LAST: dict[str, tuple] = {}


def field_args(terrain: object) -> tuple:
    """The bare heightfield's grid and footprint as the loops take them, their first twelve arguments:
    ``(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1)`` (world frame, m; remembered for the last
    ground). ``terrain`` must have a bare heightfield (:func:`bare_field` not None)."""
    field, bounds = bare_field(terrain)
    last = _LAST.get("grid")
    if last is None or last[0] is not field or last[1] is not bounds:
        last = _LAST["grid"] = (field, bounds, (field.table, field.nx, field.nz, field.x0, field.z0, field.x1,
                                                field.z1, field.cell, *bounds))
    return last[2]


def _place_knobs(knobs) -> tuple:
    last = _LAST.get("knobs")
    if last is None or last[0] is not knobs:
        last = _LAST["knobs"] = (knobs, (float(knobs.turn_lead), float(knobs.lead_stretch),
                                         min_normal_y(knobs.max_slope_deg)))
    return last[1]


def score_knobs(terms: object) -> tuple:
    """The numbers of the foothold score's terms (``foothold_score.ScoreTerms``) as the scoring loops take them:
    ``(radii, ring_x, ring_z, jump_high, jump span, min_normal_y, normal span, 1 - reach_good, reach_close,
    reach_close span)`` (remembered for the last terms)."""
    last = _LAST.get("terms")
    if last is None or last[0] is not terms:
        t, lo = terms, terms.min_normal_y
        last = _LAST["terms"] = (terms, (t.radii, t.ring_x, t.ring_z, t.jump_high, t.jump_high - t.jump_low, lo,
                                         t.good_normal_y - lo, 1.0 - t.reach_good, t.reach_close,
                                         t.reach_close_good - t.reach_close))
    return last[1]


@kernel
def place_prepass(cos_yaw, sin_yaw, ground_speed, velocity, speed_scale, yaw_rate, limb_body, radius, duration,
                  max_lead, rhythm, has_rhythm, full_ahead, angle, fade):
    """The turn angles (where any body turns) and the stagger fades into ``angle``, ``fade`` ``(L,)``.

    Returns bit 0: some body turns (``angle`` holds ``turning.turn_lead_angle``); bit 1: a fade is to be
    applied (``fade`` holds the larger of the turn-and-sideways fade and the rhythm's); -1 (nothing written):
    an array of the wrong length or a limb of no body (the wrapper raises the reference's error).
    """
    B, L = cos_yaw.shape[0], limb_body.shape[0]
    for n in (sin_yaw.shape[0], ground_speed.shape[0], velocity.shape[0], speed_scale.shape[0], yaw_rate.shape[0]):
        if n != B:
            return -1
    for n in (radius.shape[0], duration.shape[0], max_lead.shape[0], angle.shape[0], fade.shape[0]):
        if n != L:
            return -1
    if has_rhythm and rhythm.shape[0] != L:
        return -1
    if velocity.shape[1] != 3:
        return -1
    for i in range(L):
        if checked_row(limb_body[i], B, False) < 0:
            return -1
    turns = False
    touched_any = False
    for b in range(B):
        turns = turns or yaw_rate[b] != 0.0
        side = cos_yaw[b] * velocity[b, 0] - sin_yaw[b] * velocity[b, 2]
        touched_any = touched_any or _touched(yaw_rate[b], side, ground_speed[b])
    some = False
    for i in range(L):
        b = limb_body[i]
        f = 0.0
        if touched_any:
            side = cos_yaw[b] * velocity[b, 0] - sin_yaw[b] * velocity[b, 2]
            if _touched(yaw_rate[b], side, ground_speed[b]):
                # turning.stagger_fade's row
                ahead = sin_yaw[b] * velocity[b, 0] + cos_yaw[b] * velocity[b, 2]
                d = ground_speed[b] + abs(yaw_rate[b]) * radius[i]
                d = d if d > SPEED_FLOOR else SPEED_FLOOR
                f = (full_ahead - abs(ahead) / d) / full_ahead
                f = f if f > 0.0 else 0.0
                f = f if f < 1.0 else 1.0
                some = some or f > 0.0
        fade[i] = f
        if turns:
            angle[i] = _turn_angle(yaw_rate[b] * speed_scale[b], ground_speed[b] * speed_scale[b], radius[i],
                                   duration[i], max_lead[i])
    if has_rhythm:
        for i in range(L):
            fade[i] = _max(fade[i], rhythm[i]) if some else rhythm[i]
    return (1 if turns else 0) + (2 if some or has_rhythm else 0)


@kernel
def _touched(yaw_rate, side, speed):
    """A body that turns or moves sideways at all (``anchor._stagger_fade``'s test)."""
    return yaw_rate != 0.0 or abs(side) > SIDEWAYS_EPS * speed + SIDEWAYS_FLOOR


@kernel
def _turn_angle(om, ground_speed, radius, duration, cap):
    """``turning.turn_lead_angle`` of one limb (as its twin computes it)."""
    a = abs(om)
    tangential = a * radius
    den = tangential + ground_speed
    den = SPEED_FLOOR if den < SPEED_FLOOR else den
    share = tangential / den
    sign = 1.0 if om > 0.0 else (-1.0 if om < 0.0 else (0.0 if om == 0.0 else om))
    lead = 0.5 * a * duration
    lead = cap if cap < lead or cap != cap else lead
    return (sign * share) * lead


@kernel
def place_into(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, position, cos_yaw, sin_yaw, velocity,
               speed_scale, movement_speed, weight, sprint, sprint_multiplier, step_size, limb_body, rest_offset,
               displacement, height, hips, reach, fade, faded, turns, ca, sa, length, have_length, cap,
               lead_stretch, min_ny, new, hit, normal_y, targets, grounded, edge, score, start, every, radii, ring_x,
               ring_z, high, span, score_min_ny, normal_span, reach_good_span, close, close_span):
    """Every target led, cast and checked into ``new``, ``hit``, ``normal_y``; returns 0 (all found a foothold),
    1 (some did not), 2 (a lead near its cap and no ``length``: ``new[:, 0]``, ``new[:, 2]`` hold the leads'
    x, z for numpy's ``hypot``; the outputs are otherwise unfilled) or -1 (an array of the wrong length,
    nothing written). ``limb_body`` must be in range (:func:`place_prepass` checks it). Where it returns 0
    it has also written ``targets``, ``grounded`` and, by :func:`score_rows`, ``edge`` and ``score``."""
    B, L = position.shape[0], limb_body.shape[0]
    for n in (cos_yaw.shape[0], movement_speed.shape[0], weight.shape[0], sprint.shape[0],
              sprint_multiplier.shape[0], step_size.shape[0]):
        if n != B:
            return -1
    for n in (rest_offset.shape[0], displacement.shape[0], height.shape[0], hips.shape[0], reach.shape[0],
              new.shape[0], hit.shape[0], normal_y.shape[0]):
        if n != L:
            return -1
    for n in (targets.shape[0], grounded.shape[0], edge.shape[0], score.shape[0]):
        if n != L:
            return -1
    for n in (position.shape[1], rest_offset.shape[1], displacement.shape[1], hips.shape[1], new.shape[1],
              targets.shape[1]):
        if n != 3:
            return -1
    if every < 1 or start < 0:
        return -1
    lx = np.empty(L)
    ly = np.empty(L)
    lz = np.empty(L)
    unsure = False
    for i in range(L):
        b = limb_body[i]  # in range: the prepass checked
        # footing.walk_leads
        full = movement_speed[b] / weight[b] * (sprint_multiplier[b] if sprint[b] else 1.0)
        if full > LEAD_SPEED_FLOOR:
            half = 0.5 * step_size[b]
            lx[i] = (velocity[b, 0] * speed_scale[b]) / full * half
            ly[i] = (velocity[b, 1] * speed_scale[b]) / full * half
            lz[i] = (velocity[b, 2] * speed_scale[b]) / full * half
        else:
            lx[i] = 0.0
            ly[i] = 0.0
            lz[i] = 0.0
        if turns:
            # turning.turn_lead's turned part (the cap below)
            c, s = cos_yaw[b], sin_yaw[b]
            bx, bz = _base(position, c, s, rest_offset, displacement, fade, faded, b, i)
            dx = bx - position[b, 0]
            dz = bz - position[b, 2]
            tx = (lx[i] + (ca[i] - 1.0) * dx) + sa[i] * dz
            tz = (lz[i] + (ca[i] - 1.0) * dz) - sa[i] * dx
            lx[i], ly[i], lz[i] = tx, 0.0, tz
            m = cap * step_size[b]
            if not (m >= SPEED_FLOOR and math.sqrt(tx * tx + tz * tz) <= m * SURELY_SHORT):
                unsure = True
    if unsure and not have_length:
        for i in range(L):
            new[i, 0] = lx[i]
            new[i, 2] = lz[i]
        return 2
    missed = False
    for i in range(L):
        b = limb_body[i]
        c, s = cos_yaw[b], sin_yaw[b]
        bx, bz = _base(position, c, s, rest_offset, displacement, fade, faded, b, i)
        by = height[i]
        if turns:
            m = cap * step_size[b]
            k = 1.0
            if have_length:
                # turning's capped_lead row
                d = length[i] if length[i] > SPEED_FLOOR else SPEED_FLOOR
                k = m / d
                k = 1.0 if 1.0 < k else k
            lx[i] = lx[i] * k
            lz[i] = lz[i] * k
        # footing.led_targets
        radius = lead_stretch * reach[i]
        k = within_fraction(bx - hips[i, 0], by - hips[i, 1], bz - hips[i, 2], (bx + lx[i]) - bx,
                            (by + ly[i]) - by, (bz + lz[i]) - bz, radius * radius)
        x = bx + k * lx[i]
        z = bz + k * lz[i]
        # footing.foothold_with_normal on the bare field: the ground is the field
        h, _, ny, _ = height_normal_at(table, nx, nz, x0, z0, x1, z1, cell, x, z)
        inside = x >= bx0 and x <= bx1 and z >= bz0 and z <= bz1
        on_field = abs(h - h) < 1e-9
        ok = inside and not (on_field and ny < min_ny)
        ok = ok and abs(hips[i, 1] - h) < reach[i]
        new[i, 0], new[i, 1], new[i, 2] = x, h, z
        hit[i] = ok
        normal_y[i] = ny if on_field else 1.0
        missed = missed or not ok
    if missed:
        return 1
    for i in range(L):
        targets[i, 0], targets[i, 1], targets[i, 2] = new[i, 0], new[i, 1], new[i, 2]
        grounded[i] = True
    score_rows(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, targets, hips, reach, normal_y, grounded,
               start, every, radii, ring_x, ring_z, high, span, score_min_ny, normal_span, reach_good_span, close,
               close_span, edge, score)
    return 0


@kernel
def _base(position, c, s, rest_offset, displacement, fade, faded, b, i):
    """Limb ``i``'s target before its lead on the ground plane ``(x, z)``: footing.rest_targets, fade_stagger."""
    o0 = rest_offset[i, 0] + displacement[i, 0]
    o2 = rest_offset[i, 2] + displacement[i, 2]
    x = (position[b, 0] + c * o0) + s * o2
    z = (position[b, 2] - s * o0) + c * o2
    if faded:
        d0, d2 = displacement[i, 0], displacement[i, 2]
        x -= fade[i] * (c * d0 + s * d2)
        z -= fade[i] * (-s * d0 + c * d2)
    return x, z


def score_targets_applies(terrain, position, hips, reach, normal_y, grounded, start, every, edge, score, *,
                          terms=None) -> bool:
    """A ground that is a bare heightfield, whole-number ``start``, ``every``, and fewer targets than
    :data:`ecs_loco.core.jit.PARALLEL_ROWS` (as :func:`place_targets_applies`)."""
    return (len(position) < jit.PARALLEL_ROWS and type(start) is int and type(every) is int
            and bare_field(terrain) is not None)


def score_targets(terrain, position, hips, reach, normal_y, grounded, start, every, edge, score, *, terms=None):
    """``anchor.score_targets`` on a bare heightfield in one loop."""
    ok = score_into(*field_args(terrain), position, hips, reach, normal_y, grounded, start, every,
                    *score_knobs(DEFAULT_TERMS if terms is None else terms), edge, score)
    if not ok:
        check_score_args(position, hips, reach, normal_y, grounded, start, every, edge, score)  # the named error
    return edge, score


@kernel
def score_into(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, position, hips, reach, normal_y, grounded,
               start, every, radii, ring_x, ring_z, high, span, min_ny, normal_span, reach_good_span, close,
               close_span, edge, score):
    """The edge terms of rows ``start::every`` into ``edge``, then every row's score into ``score``; False (nothing
    written) for an array of the wrong length, ``every`` < 1 or ``start`` < 0."""
    L = position.shape[0]
    for n in (hips.shape[0], reach.shape[0], normal_y.shape[0], grounded.shape[0], edge.shape[0], score.shape[0]):
        if n != L:
            return False
    if every < 1 or start < 0 or position.shape[1] != 3 or hips.shape[1] != 3:
        return False
    score_rows(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, position, hips, reach, normal_y, grounded,
               start, every, radii, ring_x, ring_z, high, span, min_ny, normal_span, reach_good_span, close,
               close_span, edge, score)
    return True


@kernel
def score_rows(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, position, hips, reach, normal_y, grounded,
               start, every, radii, ring_x, ring_z, high, span, min_ny, normal_span, reach_good_span, close,
               close_span, edge, score):
    """The edge terms of rows ``start::every`` into ``edge``, then every row's score into ``score`` (lengths
    checked by the caller)."""
    L = position.shape[0]
    for i in range(start, L, every):
        edge[i] = ring_edge(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, position[i, 0], position[i, 1],
                            position[i, 2], reach[i], radii, ring_x, ring_z, high, span)
    for i in range(L):
        s = score_of(normal_y[i], position[i, 0] - hips[i, 0], position[i, 1] - hips[i, 1],
                     position[i, 2] - hips[i, 2], reach[i], edge[i], min_ny, normal_span, reach_good_span, close,
                     close_span)
        score[i] = s if grounded[i] else 0.0


@kernel
def ring_edge(table, nx, nz, x0, z0, x1, z1, cell, bx0, bx1, bz0, bz1, x, y, z, reach, radii, ring_x, ring_z, high,
              span):
    """The edge-and-hole term of the point ``(x, y, z)`` (``y`` its ground height) for a leg of ``reach``:
    foothold_score's edge_on_rings twin, the ground from the field (a ring point counts only inside the footprint)."""
    S = ring_x.shape[0]
    r0 = radii[0] * reach
    r1 = radii[1] * reach
    rim = -np.inf
    total = 0.0
    for k in range(S):
        px = x + r0 * ring_x[k]
        pz = z + r0 * ring_z[k]
        inside = px >= bx0 and px <= bx1 and pz >= bz0 and pz <= bz1
        v = abs(height_at(table, nx, nz, x0, z0, x1, z1, cell, px, pz) - y) if inside else np.inf
        rim = v if v > rim else rim
        px = x + r1 * ring_x[k]
        pz = z + r1 * ring_z[k]
        inside = px >= bx0 and px <= bx1 and pz >= bz0 and pz <= bz1
        h = height_at(table, nx, nz, x0, z0, x1, z1, cell, px, pz) if inside else np.inf
        total = total + h if k else h
    return edge_of(rim, total, S, y, reach, high, span)
