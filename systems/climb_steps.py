"""The climb path's steps: when a climbing leg lifts, where it lands, and its swing (:mod:`ecs_loco.systems.climbing`).

A planted foot steps when its target is a step size away, or a share
``early_step`` of one when the target's face is turned more than
``face_turn_deg`` from the foot's or the leg holds the body back. No leg lifts
while a leg it conflicts with (its opposite, its neighbours) is in the air, and
at most ``air_fraction`` of the legs are in the air at once,
``hanging_air_fraction`` while the body's up points below level.

A step that passes those rules is foreseen against the creature's other legs
as on level ground (:mod:`ecs_loco.systems.stepping.clearance`, whose posing
works in the body's frame whatever way it faces): at ``ClimbTuning.swing_samples``
moments of the step (its own count: the floor's finer sampling makes a climber
refuse more steps and press its planted legs into the face), with the body moved on along its tangent-plane velocity
and turned about its up (and held where it is), the stepping leg is posed with its tip on its
swing and every other leg with its tip where it will be, on its own body (a
chain's other sections move on by their own velocities), and their bones
(capsules) must keep ``ClearanceTuning.margin`` apart (or come no closer, for a
pair already that close), and no bone of the stepping leg may pass into the
surface (a ray cast along each bone stops short of it by the bone's radius;
crossing costs ``obstacle_penalty``, as an untraversable obstacle does on level
ground) unless one does at lift-off. With ``ClimbTuning.foresee_pitch`` the moving body is also pitched toward
the surface under its feet as its fit will turn it (:func:`frames_ahead`; at an edge it turns through tens of
degrees within one step), and the leg is kept out of the surface with the body held as well. With
``ClimbTuning.foresee_height`` (off by default) the moving body also eases to its ride height over its planted
feet as its fit eases it (:func:`height_error`). Candidates are tried in the floor's order: the step
as aimed, moved across its direction in the destination face's plane, each
shortened toward its lift-off, each swung at its height and ``lift_raise``
times higher; a moved candidate is cast back onto the surface along the
destination face's normal and must be a foothold the leg reaches. With none
clear the leg waits, unless it has waited ``max_wait`` nominal step durations,
when it takes the candidate that overlaps least; a leg that holds the body
back is routed so but never waits (a body held by a waiting leg could stand
for good). A planted leg with a bone in the surface (the body has moved on over
an edge) steps as soon as it has somewhere to go, as a leg holding the body
back does.

The swing is the thesis's parabola lifted along the surface normal, blending
from the lift-off face's normal to the destination face's
(:func:`ecs_loco.core.surface.swing_point`), raised to clear a convex edge
between its ends (:func:`ecs_loco.core.surface.corner_lift`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, MovementIntent, Target, TipConstraint
from ecs_loco.core.clearance import chain_depth, excess_overlap
from ecs_loco.core.surface import corner_lift, swing_point, turn_frame, unit, yaw_frame
from ecs_loco.systems.climb_chain import air_limits
from ecs_loco.systems.stepping.clearance import LegClearance, candidate_order
from ecs_loco.systems.walls import casts_rays

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.climb_state import ClimbState
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["ClimbSteps", "SurfaceCast", "fit_normal", "frames_ahead", "height_error"]

#: ``(points (m, 3), normals (m, 3), body row) -> (ok (m,), point (m, 3), normal (m, 3))``: footholds found from
#: the points along ``-normals`` (a moved step candidate cast back onto the surface; ``ok`` False: none there).
SurfaceCast = Callable[[np.ndarray, np.ndarray, int], tuple[np.ndarray, np.ndarray, np.ndarray]]

#: A leg stretched to its limit steps to a target this share of a step away (any real move; a round-off guard).
_STRETCHED_STEP = 0.02
#: Two planted legs pressed together may stay so, not press deeper: deeper than this (m) counts (a round-off guard).
_DEEPER = 1e-9
_UP = np.array([0.0, 1.0, 0.0])


def fit_normal(w: LocomotionWorld, st: ClimbState, lrows: np.ndarray, lb: np.ndarray, n: int,
               planted: np.ndarray) -> np.ndarray:
    """``(n, 3)`` the up (not unit) each of ``n`` climbing bodies eases toward: the sum of the face normals under
    their planted feet (``planted`` ``(l,)`` bool, of limbs ``lrows`` ``(l,)`` of bodies ``lb`` ``(l,)``, indices
    into the ``n``) and of their target casts' hits, ``ClimbTuning.probe_weight`` each."""
    k = w.tuning.climb.probe_weight * st.target_ok[lrows]
    out = np.zeros((n, 3))
    np.add.at(out, lb, planted[:, None] * st.foot_normal[lrows] + k[:, None] * st.target_normal[lrows])
    return out


def height_error(w: LocomotionWorld, rows: np.ndarray, lrows: np.ndarray, lb: np.ndarray, p: np.ndarray,
                 R: np.ndarray, planted: np.ndarray) -> np.ndarray:
    """``(n,)`` m: how far climbing bodies ``rows`` ``(n,)`` at ``p`` ``(n, 3)`` with frames ``R`` ``(n, 3, 3)``
    stand above their ride height along their up (negative: below it), as their fit measures it.

    The height is over the mean of their planted feet (``planted`` ``(l,)`` bool, of limbs ``lrows`` ``(l,)``
    of bodies ``lb`` ``(l,)``, indices into the ``n``; a body with none: over its swinging feet's
    destinations), or down to the face under the body along its down (``ClimbTuning.cast_depth`` ride
    heights) where that is nearer: over a convex edge the feet's mean lies inside the solid.
    """
    C, P, tc = w.tuning.climb, w.body[Body], w.limb[TipConstraint]
    anchors = np.where(planted[:, None], tc.position[lrows], tc.destination[lrows])
    weight = np.where(planted, 1.0, 1e-6)
    centre = np.zeros((rows.size, 3))
    np.add.at(centre, lb, anchors * weight[:, None])
    centre /= np.maximum(np.bincount(lb, weights=weight, minlength=rows.size), 1e-12)[:, None]
    ride = P.ride_height[rows]
    up = R[:, :, 1]
    height = np.einsum("bi,bi->b", p - centre, up)
    under = w.terrain.raycast(p, unit(-up, _UP), np.maximum(C.cast_depth * ride, 0.0))
    height = np.where(under.hit, np.minimum(height, under.distance), height)
    return height - ride


def frames_ahead(R: np.ndarray, p: np.ndarray, vel: np.ndarray, yaw_rate: np.ndarray, up: np.ndarray, rate: float,
                 t: np.ndarray, sink: np.ndarray | float = 0.0, sink_rate: float = 0.0
                 ) -> tuple[np.ndarray, np.ndarray]:
    """``(origin (..., 3), frame (..., 3, 3))``: where climbing bodies will be ``t`` ``(...)`` s on, as the climb
    path moves and fits them.

    The bodies stand at ``p`` ``(..., 3)`` (world, m) with surface frames
    ``R`` ``(..., 3, 3)`` (columns left, up, forward); each turns about its
    up at ``yaw_rate`` ``(...)`` rad/s and its up eases toward ``up``
    ``(..., 3)`` (any length, :func:`fit_normal`) at ``rate`` 1/s, as the
    body's fit eases it (``ClimbTuning.up_rate``: over an edge the body
    pitches; ``rate`` 0: it does not). It moves at ``vel`` ``(..., 3)`` m/s, its velocity pitched with
    its up (kept in its tangent plane, as the move keeps it; the turn half
    way is taken for the whole move) but not turned with its heading (the
    move eases it toward that only over time). A body ``sink`` ``(...)`` m
    above its ride height (:func:`height_error`) eases down along its up by
    that at ``sink_rate`` 1/s (``ClimbTuning.height_rate``; where the body
    turns from a floor onto a wall its height over the feet changes fast,
    along the new up). All inputs broadcast together.
    """
    if rate == 0.0:
        origin, frame = p + vel * t[..., None], yaw_frame(R, yaw_rate * t)
    else:
        up = np.broadcast_to(up, R.shape[:-1])

        def pitched(s: np.ndarray) -> np.ndarray:
            return turn_frame(R, up, 1.0 - np.exp(-rate * s))

        local = np.einsum("...ji,...j->...i", R, vel)
        frame = turn_frame(yaw_frame(R, yaw_rate * t), up, 1.0 - np.exp(-rate * t))
        origin = p + np.einsum("...ij,...j->...i", pitched(0.5 * t), local) * t[..., None]
    if sink_rate == 0.0:
        return origin, frame
    eased = np.asarray(sink, np.float64) * (1.0 - np.exp(-sink_rate * np.asarray(t, np.float64)))
    return origin - frame[..., :, 1] * eased[..., None], frame


class ClimbSteps:
    """Lifts, foresees and swings the climbing legs (one per :class:`~ecs_loco.systems.climbing.Climbing`)."""

    def __init__(self) -> None:
        self._legs = LegClearance()

    def run(self, w: LocomotionWorld, st: ClimbState, rows: np.ndarray, lrows: np.ndarray, lb: np.ndarray,
            p: np.ndarray, R: np.ndarray, holding: np.ndarray, surface: SurfaceCast) -> None:
        """Start and advance the steps of climbing limbs ``lrows`` ``(l,)`` of bodies ``rows`` ``(n,)``.

        ``lb`` ``(l,)``: each limb's index into ``rows``; ``p`` ``(n, 3)`` and
        ``R`` ``(n, 3, 3)``: the bodies' moved positions and surface frames;
        ``holding`` ``(l,)`` bool: the leg holds its body back. ``surface``: how a moved candidate is cast
        back onto the surface (:data:`SurfaceCast`).
        """
        C, P, tc, tg = w.tuning.climb, w.body[Body], w.limb[TipConstraint], w.limb[Target]
        dt = w.dt
        planted = tc.planted[lrows].copy()
        dist = np.linalg.norm(tc.position[lrows] - tg.position[lrows], axis=1)
        step = P.step_size[rows][lb]
        turned = np.einsum("li,li->l", st.foot_normal[lrows], st.target_normal[lrows]) \
            < np.cos(np.radians(C.face_turn_deg))
        # A leg that holds the body back (the move would stretch it past its limit) steps as soon as it has
        # somewhere to go.
        # So does a planted leg with a bone in the surface (the body moved on over an edge): it lands clear.
        inside = planted & self._crossing(w, w.joints[lrows][:, None], w.bone_radii[lrows][:, None])
        urgent = (holding | inside) & (dist > _STRETCHED_STEP * step)
        soon = (turned & (dist > C.early_step * step)) | urgent
        want = planted & tg.grounded[lrows] & ((dist > step) | soon)
        waited = np.zeros(w.L, bool)
        if want.any():
            hanging = R[:, 1, 1] < 0.0
            frac = np.where(hanging, C.hanging_air_fraction, C.air_fraction)
            gl, cap, air = air_limits(w, rows, lb, frac, planted)
            in_air = np.zeros(w.L, bool)
            in_air[lrows] = ~planted
            sprint = w.body[MovementIntent].sprint[rows]
            lw = w.limb_weight()
            M = w.body[Motion]
            vel, yaw_rate = M.velocity[rows], M.yaw_rate[rows]
            ups = fit_normal(w, st, lrows, lb, rows.size, planted)
            sink = height_error(w, rows, lrows, lb, p, R, planted) if C.foresee_height else np.zeros(rows.size)
            for k in np.flatnonzero(want)[np.argsort(-dist[want], kind="stable")]:
                b, limb = lb[k], lrows[k]
                others = w.conflicts[limb]
                if air[gl[k]] >= cap[gl[k]] or in_air[others[others >= 0]].any():
                    continue
                row = rows[b]
                rate = P.step_speed[row] * (P.sprint_multiplier[row] if sprint[b] else 1.0)
                duration = max(lw[limb] / rate, dt)
                chosen = self._clear(w, st, limb, b, rows, p, R, vel, yaw_rate, ups, sink, duration, surface,
                                     bool(urgent[k]))
                if chosen is None:
                    waited[limb] = True
                    continue
                dest, normal, raise_by = chosen
                air[gl[k]] += 1
                in_air[limb] = True
                planted[k] = False
                tc.duration[limb] = duration
                tc.progress[limb] = 0.0
                tc.lift_off[limb] = tc.position[limb]
                tc.destination[limb] = dest
                tc.planted[limb] = False
                st.lift_normal[limb] = st.foot_normal[limb]
                st.dest_normal[limb] = normal
                tc.arc_height[limb] = P.step_height[row] * raise_by + float(corner_lift(
                    tc.lift_off[limb], tc.destination[limb], st.lift_normal[limb], st.dest_normal[limb]))
                w.lifted[limb] = True
        # Seconds each leg has wanted to step and been kept back by the other legs' clearance.
        tc.waiting[lrows] = np.where(waited[lrows], tc.waiting[lrows] + dt, 0.0)
        swinging = lrows[~tc.planted[lrows]]
        if swinging.size == 0:
            return
        t = np.minimum(tc.progress[swinging] + dt / np.maximum(tc.duration[swinging], dt), 1.0)
        tc.progress[swinging] = t
        tc.position[swinging] = swing_point(tc.lift_off[swinging], tc.destination[swinging], st.lift_normal[swinging],
                                            st.dest_normal[swinging], tc.arc_height[swinging], t)
        down = swinging[t >= 1.0]
        tc.position[down] = tc.destination[down]
        tc.planted[down] = True
        st.foot_normal[down] = st.dest_normal[down]
        w.landed[down] = True

    # ------------------------------------------------------------------ foresight

    def legs_in_surface(self, w: LocomotionWorld, limbs: np.ndarray, origin: np.ndarray, rotation: np.ndarray,
                        feet: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(inside (l,) bool, overlap (l, K) m)``: limbs ``limbs`` ``(l,)`` posed on bodies at
        ``origin`` ``(l, 3)`` with frames ``rotation`` ``(l, 3, 3)``, tips aimed at ``feet`` ``(l, 3)``, would have
        a bone in the surface (:meth:`_crossing`), and how deep each would overlap each other leg of its creature among ``limbs`` posed so
        (:func:`~ecs_loco.core.clearance.chain_depth`; ``-inf`` for a partner not among them)."""
        self._legs.refresh(w)
        K = self._legs.partners.shape[1]
        if limbs.size == 0:
            return np.zeros(0, bool), np.zeros((0, K))
        legs = self._legs.pose(w, limbs, origin, rotation, feet)
        return self._crossing(w, legs[:, None], w.bone_radii[limbs][:, None]), self._overlaps(w, limbs, legs)

    def legs_deeper(self, w: LocomotionWorld, limbs: np.ndarray, origin: np.ndarray, rotation: np.ndarray,
                    feet: np.ndarray, before: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        """``(l,)`` bool: posed so (as for :meth:`legs_in_surface`), a limb would have a bone in the surface that
        ``before`` (its :meth:`legs_in_surface` as it stands) it had not, or its bones would touch another of
        those legs' (their capsules overlap) deeper than they do now. A leg already in the surface is not held
        to how deep: holding it would stall a body turning round a corner."""
        inside, overlap = self.legs_in_surface(w, limbs, origin, rotation, feet)
        touching = (overlap > 0.0) & (overlap > before[1] + _DEEPER)
        return (inside & ~before[0]) | touching.any(axis=1)

    def _overlaps(self, w: LocomotionWorld, limbs: np.ndarray, legs: np.ndarray) -> np.ndarray:
        """``(l, K)`` m: how deep posed legs ``legs`` ``(l, J, 3)`` of limbs ``limbs`` ``(l,)`` overlap each of
        their partners (:attr:`LegClearance.partners`) that is among them (``-inf`` for one that is not)."""
        part = self._legs.partners[limbs]
        at = np.full(w.L, -1, np.int64)
        at[limbs] = np.arange(limbs.size)
        other = np.where(part >= 0, at[np.maximum(part, 0)], -1)
        out = np.full(part.shape, -np.inf)
        i, k = np.nonzero(other >= 0)
        if i.size:
            j = other[i, k]
            out[i, k] = chain_depth(legs[i], w.bone_radii[limbs[i]], legs[j], w.bone_radii[limbs[j]])
        return out

    @staticmethod
    def _crossing(w: LocomotionWorld, legs: np.ndarray, radii: np.ndarray) -> np.ndarray:
        """``(m,)`` bool: a bone of legs ``(m, s, J, 3)`` (world joints at ``s`` moments) passes into the surface
        further than its radius ``radii`` (broadcast to ``(m, s, J-1)``): a ray cast along the bone meets a face
        before its end.

        Always False on a ground that answers no ray casts (the climb path runs on none).
        """
        ground = w.terrain
        if not casts_rays(ground):
            return np.zeros(len(legs), bool)
        a, d = legs[..., :-1, :], legs[..., 1:, :] - legs[..., :-1, :]
        length = np.linalg.norm(d, axis=-1)
        hits = w.terrain.raycast(a, d / np.maximum(length, 1e-12)[..., None], np.maximum(length - radii, 0.0))
        return hits.hit.reshape(len(legs), -1).any(axis=1)

    def _clear(self, w: LocomotionWorld, st: ClimbState, limb: int, b: int, rows: np.ndarray, p_all: np.ndarray,
               R_all: np.ndarray, vel_all: np.ndarray, yaw_all: np.ndarray, up_all: np.ndarray,
               sink_all: np.ndarray, duration: float,
               surface: SurfaceCast, urgent: bool = False) -> tuple[np.ndarray, np.ndarray, float] | None:
        """``(destination (3,), its face normal (3,), lift factor)`` of the step limb ``limb`` may start now, or None.

        The climbing bodies ``rows`` ``(n,)`` are at ``p_all`` ``(n, 3)`` with
        frames ``R_all`` ``(n, 3, 3)``, moving at ``vel_all`` ``(n, 3)`` m/s,
        turning at ``yaw_all`` ``(n,)`` rad/s, easing toward the ups ``up_all``
        ``(n, 3)`` (:func:`fit_normal`, at ``up_rate``) and standing ``sink_all``
        ``(n,)`` m above their ride heights (:func:`height_error`, eased away at
        ``height_rate`` with ``foresee_height``); the leg's body is ``rows[b]``
        and each other leg of its creature is posed on its own body (a chain's
        sections move apart). The step lasts ``duration`` s. None: no candidate
        is clear yet and the leg has not waited ``max_wait`` nominal step
        durations. An ``urgent`` step (the leg holds the body back, or has a
        bone in the surface) is routed but never held: with none clear it takes
        the one that overlaps least.
        """
        row = int(rows[b])
        p, R, vel, yaw_rate = p_all[b], R_all[b], vel_all[b], yaw_all[b]
        tuning = w.tuning.clearance
        tc, tg = w.limb[TipConstraint], w.limb[Target]
        aimed = (tg.position[limb].copy(), st.target_normal[limb].copy(), 1.0)
        if not tuning.enabled or not w.body[Body].adaptive_steps[row]:
            return aimed
        legs = self._legs
        legs.refresh(w)
        part = legs.partners[limb]
        part = part[part >= 0]
        if part.size == 0:
            return aimed
        S = w.tuning.climb.swing_samples
        once = np.concatenate([np.arange(1, S + 1) / S, [1.0 + tuning.after_landing]])
        s = np.concatenate([once, once])
        t = duration * s * np.concatenate([np.ones(once.size), np.zeros(once.size)])     # (S',) the body's time
        pitch = w.tuning.climb.foresee_pitch
        rate = w.tuning.climb.up_rate if pitch else 0.0
        sink_rate = w.tuning.climb.height_rate if w.tuning.climb.foresee_height else 0.0
        origin, rot = frames_ahead(np.broadcast_to(R, (s.size, 3, 3)), p, vel, yaw_rate, up_all[b], rate, t,
                                   sink_all[b], sink_rate)
        K, Sp = part.size, s.size
        # The other legs at each moment: planted feet where they stand, feet in the air on their swings.
        pace = duration / np.maximum(tc.duration[part], w.dt)
        prog = np.minimum(tc.progress[part][:, None] + pace[:, None] * s[None, :], 1.0)
        on_arc = swing_point(tc.lift_off[part][:, None], tc.destination[part][:, None], st.lift_normal[part][:, None],
                             st.dest_normal[part][:, None], tc.arc_height[part][:, None], prog)
        foot = np.where(tc.planted[part][:, None, None], tc.position[part][:, None], on_arc)  # (K, S', 3)
        J = w.rest_joints.shape[1]
        # Each other leg on its own body at each moment (another section of a chain moves on by itself).
        p_origin, p_rot = np.tile(origin, (K, 1, 1)), np.tile(rot, (K, 1, 1, 1))        # (K, S', 3), (K, S', 3, 3)
        slot = np.searchsorted(rows, w.limb_body[part])
        slot = np.minimum(slot, rows.size - 1)
        away = np.flatnonzero((rows[slot] == w.limb_body[part]) & (slot != b))
        if away.size:
            o = slot[away]
            p_origin[away], p_rot[away] = frames_ahead(
                np.broadcast_to(R_all[o][:, None], (o.size, Sp, 3, 3)), p_all[o][:, None], vel_all[o][:, None],
                yaw_all[o][:, None], up_all[o][:, None], rate, np.broadcast_to(t, (o.size, Sp)),
                sink_all[o][:, None], sink_rate)
        others = legs.pose(w, np.repeat(part, Sp), p_origin.reshape(-1, 3), p_rot.reshape(-1, 3, 3),
                           foot.reshape(-1, 3)).reshape(1, K, Sp, J, 3)
        r_self, r_others = w.bone_radii[limb][None], w.bone_radii[part][None]
        now = chain_depth(w.joints[limb][None], r_self, w.joints[part], r_others[0])
        allowed = np.maximum(-tuning.margin, now)[None]                                   # (1, K)

        crossing_now = bool(self._crossing(w, w.joints[limb][None, None], r_self[0])[0])
        lift_off = tc.position[limb]
        n0 = st.foot_normal[limb]
        along = aimed[0] - lift_off
        side = unit(np.cross(aimed[1], along), R[:, 0])
        shift = tuning.side_shift * w.reach[limb]
        hip_then = origin[once.size - 2] + rot[once.size - 2] @ w.rest_root[limb]
        low, limit = (band[limb] for band in w.reach_band(w.body[Body].stretch_limit[w.limb_body]))
        height = w.body[Body].step_height[row]
        best, best_pick = np.inf, None
        order = candidate_order(tuning)
        lifts = (1.0, tuning.lift_raise)
        for f in sorted({c[0] for c in order}, reverse=True):
            stage = [c for c in order if c[0] == f]
            cand = np.array([lift_off + f * along + k * shift * side for _, k in stage])   # (c, 3)
            normal = np.broadcast_to(aimed[1], cand.shape).copy()
            fine = np.ones(len(stage), bool)
            moved = np.array([f < 1.0 or k != 0 for _, k in stage])
            if moved.any():
                ok, point, n = surface(cand[moved], normal[moved], row)
                reach = np.linalg.norm(point - hip_then, axis=1)
                ok &= (reach >= low) & (reach <= limit)
                cand[moved], normal[moved], fine[moved] = point, n, ok
            pick = [(c, m) for m in lifts for c in np.flatnonzero(fine)]
            if not pick:
                continue
            ci = np.array([c for c, _ in pick])
            hm = np.array([m for _, m in pick])
            h = height * hm + corner_lift(lift_off, cand[ci], n0, normal[ci])
            tip = swing_point(lift_off, cand[ci][:, None], n0, normal[ci][:, None], h[:, None],
                              np.minimum(s, 1.0)[None])
            me = legs.pose(w, np.full(ci.size * Sp, limb), np.tile(origin, (ci.size, 1)), np.tile(rot, (ci.size, 1, 1)),
                           tip.reshape(-1, 3)).reshape(ci.size, Sp, J, 3)
            over = excess_overlap(me, r_self, others, r_others, allowed, np.zeros(ci.size, np.int64))
            # The whole leg stays out of the surface, not only its foot: landed, and on its way unless it is
            # in already; with a pitch foreseen, also with the body held (a fit held back by the other legs
            # turns it over an edge less than foreseen, and a swing routed for that turn goes through the edge).
            first = once.size - 2 if crossing_now else 0
            moments = np.r_[first:once.size, once.size + first:2 * once.size] if pitch else np.r_[first:once.size]
            cross = self._crossing(w, me[:, moments], r_self[0])
            over = np.where(cross, np.maximum(over, 0.0) + tuning.obstacle_penalty, over)
            # In the floor's order: each candidate at its height, then raised.
            rank = np.lexsort((hm, ci))
            clear = rank[over[rank] <= 0.0]
            if clear.size:
                q = clear[0]
                return cand[ci[q]], normal[ci[q]], float(hm[q])
            q = int(np.argmin(over))
            if over[q] < best:
                best, best_pick = float(over[q]), (cand[ci[q]], normal[ci[q]], float(hm[q]))
        nominal = w.limb_weight()[limb] / w.body[Body].step_speed[row]
        if best_pick is not None and (urgent or tc.waiting[limb] >= tuning.max_wait * nominal):
            return best_pick
        if urgent:
            return aimed
        return None
