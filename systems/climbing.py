"""Climbing: creatures with ``Body.climb`` walk on climbable mesh faces at any angle, walls and ceilings included.

One mechanism, the *climb path*: a climbing body's orientation is a surface
frame (``Transform.rotation``, columns left, up, forward; see
:mod:`ecs_loco.core.surface`) whose up follows the surface under its feet,
and for the bodies on it this module does, in that frame, what Movement,
Anchoring, Stepping and Gait do on level ground with +Y up. The other systems
are not changed: :class:`ClimbHold` (first in the tick,
:mod:`ecs_loco.systems.climb_hold`) notes which bodies climb and keeps their
state; the tick's systems run over every body as usual; :class:`Climbing`
(between Gait and IK) puts the climbing bodies' state back
and advances it by the climb path, and IK solves their legs in the surface
frame. A climber takes the climb path only while a climbable face steeper
than ``steep_deg`` lies ahead of it (``probe_ahead``), or a climbable edge
ahead drops away (:mod:`ecs_loco.systems.climb_ahead`), or it is not yet back
upright on level ground; elsewhere it walks exactly as a non-climber.

In the surface frame, each tick and climbing body:

- **move**: the intent is turned into a velocity in the tangent plane (forward
  is the frame's forward), eased as Movement eases it; the heading turns about
  the frame's up; the move slides along any face a sphere of ``body_clearance``
  about the body meets, is shortened so no leg's hold leaves its reach band
  (``Body.stretch_limit``), no planted leg's bone goes into the surface and no
  two planted legs' bones press deeper into each other,
  and is refused toward a leg whose target found no foothold;
- **cast targets along the body's down**: each leg's rest point (its rest
  offset plus gait displacement, led by up to half a step along the velocity)
  is looked for by up to four ray casts: from the body toward the point (at a
  concave corner this hits the wall ahead), then from the point along the
  body's down (``cast_depth``), then, where that finds nothing (beyond a
  convex edge), from the end of that cast back toward the body's foot plane
  (``wrap_reach``), which finds the face round the edge, and last, for a
  body none of whose legs found anything so (gone on past an edge with its
  feet behind it, its targets beside it rather than ahead), from there toward
  the leg's foot. The first face hit is
  the foothold if its mesh is climbable, or if it lies within ``level_deg`` of
  level and its mesh is walkable; any other face (a wall not climbable, an
  untraversable mesh) stops the leg's foothold and the body's move toward it;
- **step**: a planted foot steps when its target is a step size away, or a
  share ``early_step`` of one when the target's face is turned more than
  ``face_turn_deg`` from the foot's; no leg lifts while a leg it conflicts with
  (its opposite, its neighbours) is in the air, and at most ``air_fraction``
  of the legs are in the air at once, ``hanging_air_fraction`` while the body's
  up points below level (on a ceiling gravity pulls the feet off, so more of
  them hold on). Each step is foreseen against the creature's other legs and
  keeps every bone out of the surface (:mod:`ecs_loco.systems.climb_steps`).
  The swing is the thesis's parabola lifted along the surface normal, blending
  from the lift-off face's normal to the destination face's, and raised to
  clear a convex edge between its ends;
- **fit the body to the surface**: the frame's up eases (``up_rate``) toward
  the mean of the planted feet's face normals and the target casts' normals
  (``probe_weight`` each); the body eases (``height_rate``) to its ride height
  over its planted feet along its up.

A chain of bodies (a centipede's sections) takes and leaves the path as one creature, its sections moving
after their leaders along the surface (:mod:`ecs_loco.systems.climb_chain`). Bodies on a ``Terrain`` never take
the climb path.
Numbers: ``w.tuning.climb`` (:class:`ecs_loco.systems.tuning.ClimbTuning`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, MovementIntent, Target, TipConstraint, Transform
from ecs_loco.core.frames import body_rotation
from ecs_loco.core.surface import frame_angles, turn_frame, unit, yaw_frame
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.climb_chain import chain_all, chain_scale, face_lead, follow_moves, path_ups
from ecs_loco.systems.climb_ahead import way_ahead, wall_ahead
from ecs_loco.systems.climb_hold import HELD_BODY_TABLES, HELD_LIMB_TABLES, ClimbHold, climbs_on
from ecs_loco.systems.climb_steps import ClimbSteps, fit_normal, height_error

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["ClimbHold", "Climbing", "climbs_on", "wall_ahead"]

_UP = np.array([0.0, 1.0, 0.0])
#: A foothold moved out of a fold goes this much past the fold bound (a round-off guard).
_UNFOLD = 1.05


def _out_of_band(far: np.ndarray, now: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: a hip-to-anchor distance ``far`` leaves the band ``[low, high]`` further than ``now`` does."""
    return (far > np.maximum(high, now)) | (far < np.minimum(low, now))


def _cast(w: LocomotionWorld, o: np.ndarray, d: np.ndarray, length: np.ndarray):
    """Ray casts on the world's ground (one :func:`climbs_on` accepts) from ``o`` ``(n, 3)`` along ``d``
    ``(n, 3)`` (any length) for ``length`` ``(n,)`` m."""
    return w.terrain.raycast(o, unit(d, _UP), np.maximum(length, 0.0))


class Climbing(LocomotionSystem):
    """Between Gait and IK: the climbing bodies' tick, in their surface frames (see the module docstring)."""

    reads = (
        "LocomotionWorld.climb",
        "LocomotionWorld.tuning.climb",
        "Transform.* (climbing bodies)",
        "Motion.* (climbing bodies)",
        "TipConstraint.* (climbing limbs)",
        "MovementIntent.forward/strafe/turn/sprint",
        "Body.movement_speed/sprint_multiplier/turn_speed/turn_rate_deg/step_size/step_height/step_speed",
        "Body.ride_height/stretch_limit/adaptive_steps",
        "Limb.hint (a step foreseen against the other legs)",
        "LocomotionWorld.joints (last tick's, a step foreseen)",
        "LocomotionWorld.use_fabrik (which legs a step is foreseen for as FABRIK solves them)",
        "LocomotionWorld.tuning.clearance",
        "Weight.value (bodies and limbs)",
        "Target.rest_offset/displacement",
        "LocomotionWorld.reach",
        "LocomotionWorld.min_reach (the legs' reach bands)",
        "LocomotionWorld.tuning.world (the least weight)",
    )
    writes = (
        "Transform.* (climbing bodies)",
        "Motion.* (climbing bodies)",
        "TipConstraint.* (climbing limbs)",
        "Target.* (climbing limbs)",
        "LocomotionWorld.com",
        "LocomotionWorld.lifted/landed",
        "LocomotionWorld.support_margin (marked stale)",
        "LocomotionWorld.climb",
    )

    def __init__(self, world: LocomotionWorld) -> None:
        super().__init__(world)
        self._steps = ClimbSteps()

    def run(self, w: LocomotionWorld) -> None:
        st = w.climb
        if st is None or st.held is None:
            return
        rows, lrows, kept, com = st.held
        st.held = None
        for c, cols in zip(HELD_BODY_TABLES, kept[:2]):
            for k, v in cols.items():
                w.body[c].columns[k][rows] = v
        for c, cols in zip(HELD_LIMB_TABLES, kept[2:]):
            for k, v in cols.items():
                w.limb[c].columns[k][lrows] = v
        w.com[rows] = com
        w.lifted[lrows] = False
        w.landed[lrows] = False
        climb_ids, walk_ids = st.tables(w.terrain)
        slot = np.full(w.B, -1, np.int64)
        slot[rows] = np.arange(rows.size)
        lb = slot[w.limb_body[lrows]]  # each climbing limb's index into rows
        p, R, vel, holding, press = self._move(w, st, rows, lrows, lb)
        self._anchor(w, st, rows, lrows, lb, p, R, vel, press, climb_ids, walk_ids)
        self._steps.run(w, st, rows, lrows, lb, p, R, holding,
                        lambda pts, normals, row: self._onto_surface(w, climb_ids, walk_ids, pts, normals, row))
        self._fit(w, st, rows, lrows, lb, p, R)
        self._leave(w, st, rows, lrows, lb, climb_ids)
        w.support_margin_stale()

    # ------------------------------------------------------------------ move

    def _move(self, w, st, rows, lrows, lb):
        T, M, I, P = w.body[Transform], w.body[Motion], w.body[MovementIntent], w.body[Body]
        dt = w.dt
        wb = w.body_weight()[rows]
        R = T.rotation[rows].copy()
        p = T.position[rows].copy()
        up = R[:, :, 1]
        speed = P.movement_speed[rows] / wb * np.where(I.sprint[rows], P.sprint_multiplier[rows], 1.0)
        local = np.stack([-I.strafe[rows], np.zeros(rows.size), I.forward[rows]], -1)
        local /= np.maximum(np.linalg.norm(local, axis=1), 1.0)[:, None]
        desired = np.einsum("bij,bj->bi", R, local) * speed[:, None]
        alpha = 1.0 - np.exp(-dt * P.turn_speed[rows] / wb)
        vel = M.velocity[rows]
        vel = vel - up * np.einsum("bi,bi->b", vel, up)[:, None]
        vel = vel + (desired - vel) * alpha[:, None]
        # Never into the direction of a leg that found no foothold.
        tg = w.limb[Target]
        bad = ~st.target_ok[lrows]
        blocked = np.zeros(rows.size, bool)
        if bad.any():
            off = tg.rest_offset[lrows] + tg.displacement[lrows]
            d = np.einsum("lij,lj->li", R[lb], off * np.array([1.0, 0.0, 1.0]))
            d = unit(d, R[lb][:, :, 2])
            for k in np.flatnonzero(bad):
                b = lb[k]
                into = float(vel[b] @ d[k])
                if into > 0.0:
                    vel[b] = vel[b] - into * d[k]
                    blocked[b] = True
        yaw_rate = M.yaw_rate[rows] + (-I.turn[rows] * np.radians(P.turn_rate_deg[rows]) - M.yaw_rate[rows]) * alpha
        vel, yaw_rate = follow_moves(w, rows, p, R, vel, yaw_rate)
        vel, press = self._clear(w, rows, p, vel)
        # The longest move (of 1, 1/2, 1/4, 0) that stretches no planted leg past its limit, or further than now,
        # puts no bone of a planted leg into the surface that is not in it now, and presses no two planted
        # legs' bones into each other deeper than now (where the faces under the feet meet at a concave corner,
        # the body's turn swings one leg's knee into its neighbour's foot). A leg so refused holds the body back,
        # so it steps as soon as it may.
        tc = w.limb[TipConstraint]
        planted = tc.planted[lrows]
        anchors = np.where(planted[:, None], tc.position[lrows], tc.destination[lrows])
        low, limit = (band[lrows] for band in w.reach_band(P.stretch_limit[w.limb_body]))
        now = np.linalg.norm(p[lb] + np.einsum("lij,lj->li", R[lb], w.rest_root[lrows]) - anchors, axis=1)
        held = np.flatnonzero(planted)
        before = self._steps.legs_in_surface(w, lrows[held], p[lb[held]], R[lb[held]], anchors[held])
        scale = np.zeros(rows.size)
        undecided = np.ones(rows.size, bool)
        holding = None
        for s in (1.0, 0.5, 0.25):
            R1 = yaw_frame(R, yaw_rate * dt * s)
            p1 = p + vel * (dt * s)
            far = np.linalg.norm(p1[lb] + np.einsum("lij,lj->li", R1[lb], w.rest_root[lrows]) - anchors, axis=1)
            bad_leg = _out_of_band(far, now, low, limit)
            bad_leg[held] |= self._steps.legs_deeper(w, lrows[held], p1[lb[held]], R1[lb[held]], anchors[held], before)
            holding = planted & bad_leg if holding is None else holding
            ok = np.ones(rows.size, bool)
            np.logical_and.at(ok, lb[bad_leg], False)
            scale = np.where(undecided & ok, s, scale)
            undecided &= ~ok
        scale = chain_scale(w, rows, scale, p, vel)
        # Legs the body would stretch past their limit within a step's time step now, so it keeps moving.
        rate = P.step_speed[rows] * np.where(I.sprint[rows], P.sprint_multiplier[rows], 1.0)
        ahead = p[lb] + vel[lb] * (w.limb_weight()[lrows] / rate[lb])[:, None]
        far = np.linalg.norm(ahead + np.einsum("lij,lj->li", R[lb], w.rest_root[lrows]) - anchors, axis=1)
        holding = holding | (planted & (far > limit))
        R = yaw_frame(R, yaw_rate * dt * scale)
        p = p + vel * (dt * scale)[:, None]
        M.velocity[rows] = vel
        M.yaw_rate[rows] = yaw_rate
        M.speed_scale[rows] = scale
        M.blocked[rows] = blocked
        return p, R, vel, holding, press

    @staticmethod
    def _clear(w, rows, p, vel):
        """``(vel, press)``: ``vel`` ``(n, 3)`` without its part into any face a sphere of ``body_clearance`` about the
        body meets this tick; ``press`` ``(n, 3)`` the normal of the face it pressed into (0: none)."""
        clear = w.tuning.climb.body_clearance * w.body[Body].ride_height[rows]
        out, press = vel.copy(), np.zeros_like(vel)
        if not np.any(clear > 0.0):
            return out, press
        for r in np.unique(clear[clear > 0.0]):
            k = np.flatnonzero(clear == r)
            for _ in range(2):  # a corner: slide along the second face too
                v = out[k]
                hits = w.terrain.spherecast(p[k], unit(v, _UP), float(r), np.linalg.norm(v, axis=1) * w.dt)
                into = np.minimum(np.einsum("ki,ki->k", v, hits.normal), 0.0)
                out[k] = np.where(hits.hit[:, None], v - into[:, None] * hits.normal, v)
                press[k] = np.where((hits.hit & (into < 0.0))[:, None], hits.normal, press[k])
        return out, press

    # ------------------------------------------------------------------ targets

    def _anchor(self, w, st, rows, lrows, lb, p, R, vel, press, climb_ids, walk_ids):
        C, P, tg = w.tuning.climb, w.body[Body], w.limb[Target]
        ride = P.ride_height[rows][lb]
        off = (tg.rest_offset[lrows] + tg.displacement[lrows]) * np.array([1.0, 0.0, 1.0])
        pb, up = p[lb], R[lb][:, :, 1]
        speed = np.linalg.norm(vel, axis=1)
        top = (P.movement_speed[rows] / w.body_weight()[rows] * P.sprint_multiplier[rows])
        lead = vel / np.maximum(speed, 1e-9)[:, None] * (0.5 * P.step_size[rows] * np.minimum(speed / np.maximum(top, 1e-9), 1.0))[:, None]
        lead = face_lead(w, st, rows, lrows, lb, press, lead)
        q = pb + np.einsum("lij,lj->li", R[lb], off) + lead[lb]
        depth = C.cast_depth * ride
        # In order: toward the point from the body; from it along the body's down; from the end of that back
        # toward the body's foot plane.
        end = q - up * depth[:, None]
        foot_plane = pb - up * ride[:, None]
        casts = (
            _cast(w, pb, q - pb, np.linalg.norm(q - pb, axis=1)),
            _cast(w, q, -up, depth),
            _cast(w, end, foot_plane - end, C.wrap_reach * np.linalg.norm(foot_plane - end, axis=1)),
        )
        # A body none of whose casts hit has gone on past an edge with its feet behind it, its legs beside it (a
        # centipede's section: the way back to its foot plane runs parallel to the face round the edge). Its legs
        # look from the end of the down cast toward their own feet, across that face (a zero direction: no cast).
        lost = np.ones(rows.size, bool)
        np.logical_and.at(lost, lb, ~(casts[0].hit | casts[1].hit | casts[2].hit))
        tc = w.limb[TipConstraint]
        back = np.where(tc.planted[lrows][:, None], tc.position[lrows], tc.destination[lrows]) - end
        casts += (w.terrain.raycast(end, unit(back, _UP) * lost[lb][:, None], np.linalg.norm(back, axis=1)),)
        first = np.full(lrows.size, len(casts) - 1)
        for i in range(len(casts) - 2, -1, -1):
            first = np.where(casts[i].hit, i, first)
        hit = np.choose(first, [h.hit for h in casts])
        mesh = np.choose(first, [h.mesh for h in casts])
        point = np.choose(first[:, None], [h.point for h in casts])
        normal = np.choose(first[:, None], [h.normal for h in casts])
        level = normal[:, 1] >= np.cos(np.radians(C.level_deg))
        ok = hit & (climb_ids[mesh] | (level & walk_ids[mesh]))
        # A foothold beyond the leg's stretch limit from its hip (or folding it) is not stepped to (but does not stop the body):
        # the leg looks instead from the point along the body's down bent toward the face its foot stands on
        # (over a convex edge the body's down runs far down the face left), then from its hip onto that face.
        hip = pb + np.einsum("lij,lj->li", R[lb], w.rest_root[lrows])
        low, limit = (band[lrows] for band in w.reach_band(P.stretch_limit[w.limb_body]))

        # ... nor, for a leg whose foot stands on a face turned more than ``face_turn_deg`` from the body's up (the
        # face being left), one the body's move would take past that limit within a step's time.
        rate = P.step_speed[rows] * np.where(w.body[MovementIntent].sprint[rows], P.sprint_multiplier[rows], 1.0)
        hip_on = hip + vel[lb] * (w.limb_weight()[lrows] / rate[lb])[:, None]
        left = np.einsum("li,li->l", st.foot_normal[lrows], up) < np.cos(np.radians(C.face_turn_deg))

        def within(pts: np.ndarray, k: np.ndarray) -> np.ndarray:
            d, on = np.linalg.norm(pts - hip[k], axis=1), np.linalg.norm(pts - hip_on[k], axis=1)
            return (d >= low[k]) & (d <= limit[k]) & ((on <= limit[k]) | ~left[k])

        reach = ok & within(point, np.arange(lrows.size))
        # A foothold that would fold the leg (a corner close over the hip) moves out along its face until it
        # would not, if the face goes on there.
        d = np.linalg.norm(point - hip, axis=1)
        k = np.flatnonzero(ok & ~reach & (d < low))
        if k.size:
            n = normal[k]
            e = np.einsum("ki,ki->k", hip[k] - point[k], n)
            under = hip[k] - e[:, None] * n
            out = unit(point[k] - under, np.einsum("kij,kj->ki", R[lb[k]], off[k]))
            radial = np.sqrt(np.maximum(low[k] ** 2 - e**2, 0.0)) * _UNFOLD
            f = _cast(w, under + out * radial[:, None] + n * ride[k, None], -n, 2.0 * ride[k])
            good = f.hit & (np.einsum("ki,ki->k", f.normal, n) > 0.99) & within(f.point, k)
            k = k[good]
            point[k], normal[k], reach[k] = f.point[good], f.normal[good], True
        for origin, toward in ((q, -unit(up + st.foot_normal[lrows], up)), (hip, -st.foot_normal[lrows])):
            k = np.flatnonzero(~reach)
            if k.size == 0:
                break
            f = _cast(w, origin[k], toward[k], np.maximum(depth[k], w.reach[lrows[k]]))
            good = f.hit & (climb_ids[f.mesh] | ((f.normal[:, 1] >= np.cos(np.radians(C.level_deg))) & walk_ids[f.mesh]))
            good &= within(f.point, k)
            k = k[good]
            point[k], normal[k], reach[k] = f.point[good], f.normal[good], True
        # A leg whose casts met nothing but whose second looks found a foothold has one (round a corner the
        # body's down runs past the face its feet stand on): only a face that refuses feet stops the body.
        ok |= reach & ~hit
        tg.position[lrows] = np.where(reach[:, None], point, tg.position[lrows])
        tg.grounded[lrows] = reach
        tg.traversable[lrows] = ok
        tg.score[lrows] = reach.astype(np.float64)
        st.target_normal[lrows] = np.where(reach[:, None], normal, st.target_normal[lrows])
        st.target_ok[lrows] = ok

    @staticmethod
    def _onto_surface(w, climb_ids, walk_ids, points, normals, row):
        """``(ok (m,), point (m, 3), normal (m, 3))``: footholds found from ``points`` ``(m, 3)`` along
        ``-normals`` ``(m, 3)`` within a ride height of body ``row`` either side (``ok`` False: none there)."""
        ride = float(w.body[Body].ride_height[row])
        f = _cast(w, points + normals * ride, -normals, np.full(len(points), 2.0 * ride))
        level = f.normal[:, 1] >= np.cos(np.radians(w.tuning.climb.level_deg))
        ok = f.hit & (climb_ids[f.mesh] | (level & walk_ids[f.mesh]))
        return ok, np.where(ok[:, None], f.point, points), np.where(ok[:, None], f.normal, normals)

    # ------------------------------------------------------------------ body

    def _fit(self, w, st, rows, lrows, lb, p, R):
        C, T, tc = w.tuning.climb, w.body[Transform], w.limb[TipConstraint]
        dt = w.dt
        planted = tc.planted[lrows]
        n = fit_normal(w, st, lrows, lb, rows.size, planted)
        n = n + path_ups(w, st, rows, lrows, lb, planted, p, n)
        R0 = R
        R = turn_frame(R0, n, 1.0 - np.exp(-C.up_rate * dt))
        up = R[:, :, 1]
        anchors = np.where(planted[:, None], tc.position[lrows], tc.destination[lrows])
        err = height_error(w, rows, lrows, lb, p, R, planted)
        p, R = self._fit_within_reach(w, rows, lrows, lb, planted, anchors, p, R0, R,
                                      up * (err * (1.0 - np.exp(-C.height_rate * dt)))[:, None])
        T.position[rows] = p
        T.rotation[rows] = R
        yaw, pitch, roll = frame_angles(R)
        T.yaw[rows], T.pitch[rows], T.roll[rows] = yaw, pitch, roll
        mass_b = w.body_weight()[rows]
        mass_l = w.limb_weight()[lrows]
        com = p * mass_b[:, None]
        np.add.at(com, lb, tc.position[lrows] * mass_l[:, None])
        w.com[rows] = com / (mass_b + np.bincount(lb, weights=mass_l, minlength=rows.size))[:, None]

    def _fit_within_reach(self, w, rows, lrows, lb, planted, anchors, p, R0, R1, lower):
        """The largest share (1, 1/2, 1/4, 0) of the fit's turn ``R0 -> R1`` and shift ``-lower`` that stretches
        no planted leg past its limit (or further than now), puts no bone of one into the surface that is not in it and
        presses no two planted legs' bones into each other deeper than now.

        A body every share of whose fit would put a bone into the surface still takes the least share that
        keeps its legs' reach (the body is never held off its surface for good), unless a leg that refuses it
        may not lift yet (a leg it conflicts with is in the air): that leg steps once the other lands, and a
        bone let in meanwhile would go on deeper with every move."""
        low, limit = (band[lrows] for band in w.reach_band(w.body[Body].stretch_limit[w.limb_body]))
        now = np.linalg.norm(p[lb] + np.einsum("lij,lj->li", R0[lb], w.rest_root[lrows]) - anchors, axis=1)
        k = np.flatnonzero(planted)
        before = self._steps.legs_in_surface(w, lrows[k], p[lb[k]], R0[lb[k]], anchors[k])
        out_p, out_R = p.copy(), R0.copy()
        undecided = np.ones(rows.size, bool)
        for share in (1.0, 0.5, 0.25):
            Rs = R1 if share == 1.0 else turn_frame(R0, R1[:, :, 1], share)
            ps = p - lower * share
            far = np.linalg.norm(ps[lb] + np.einsum("lij,lj->li", Rs[lb], w.rest_root[lrows]) - anchors, axis=1)
            stretched = _out_of_band(far, now, low, limit)
            bad_leg = stretched.copy()
            bad_leg[k] |= self._steps.legs_deeper(w, lrows[k], ps[lb[k]], Rs[lb[k]], anchors[k], before)
            ok, reach_ok = np.ones(rows.size, bool), np.ones(rows.size, bool)
            np.logical_and.at(ok, lb[bad_leg], False)
            np.logical_and.at(reach_ok, lb[stretched], False)
            take = undecided & ok
            out_p[take], out_R[take] = ps[take], Rs[take]
            undecided &= ~ok
        conflict = w.conflicts[lrows]
        held_down = np.where(conflict >= 0, ~w.limb[TipConstraint].planted[np.maximum(conflict, 0)], False).any(axis=1)
        waiting = np.zeros(rows.size, bool)
        np.logical_or.at(waiting, lb, bad_leg & held_down)
        last = undecided & reach_ok & ~waiting
        out_p[last], out_R[last] = ps[last], Rs[last]
        return out_p, out_R

    def _leave(self, w, st, rows, lrows, lb, climb_ids):
        """Hand bodies upright on level ground, every foot down and no wall ahead, back to the tick's systems."""
        C, T, tc = w.tuning.climb, w.body[Transform], w.limb[TipConstraint]
        level = np.cos(np.radians(C.leave_deg))
        ok = T.rotation[rows][:, 1, 1] >= level
        flat = tc.planted[lrows] & (st.foot_normal[lrows][:, 1] >= level)
        np.logical_and.at(ok, lb, flat)
        if ok.any():
            ok[ok] = ~way_ahead(w, rows[ok], climb_ids)
        st.upright_s[rows] = np.where(ok, st.upright_s[rows] + w.dt, 0.0)
        gone = rows[chain_all(w, rows, ok & (st.upright_s[rows] >= C.leave_s))]
        if gone.size:
            st.climbing[gone] = False
            T.roll[gone] = 0.0
            T.pitch[gone] = 0.0
            T.rotation[gone] = body_rotation(T.yaw[gone], T.pitch[gone], T.roll[gone])
