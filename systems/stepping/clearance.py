"""Legs kept apart: a step whose leg would meet another leg of its creature waits, lands short or swings higher.

At lift-off the whole leg's swing is foreseen (:class:`LegClearance`): at
``ClearanceTuning.swing_samples`` moments of the step, and once more
``after_landing`` of its duration after it landed, the body is moved on by its
velocity and turn, the stepping leg is posed with its tip on the arc (raised
over the ground between its ends as the swing will be,
:func:`~ecs_loco.systems.stepping.swing.clearing_height`) and every
other leg of its creature with its tip where it will be then (a planted foot
where it stands, a foot in the air on its own arc), each by the solver the
IK gives it (the two-bone solver toward its knee hint, or FABRIK from the
rest pose, as :func:`~ecs_loco.systems.limb_solvers.solve_chains` solves
it); each moment is foreseen twice, with the bodies
moving on at the pace asked and held where they are. The bones are capsules
(``Limb.bone_radii``); a step is clear when no bone of the stepping leg comes
within ``ClearanceTuning.margin`` of a bone of another leg (or, for a pair
already that close at lift-off, comes no closer; where the stepping leg is
solved by FABRIK, whose every bone moves with the pose, no closer than
touching). Candidates are tried in
turn: the step as aimed, then moved across its direction by ``side_stages``
stages of ``side_shift`` of the leg's reach to either side, then each of
these shortened toward its lift-off in ``shorten_steps`` stages down to
``shortest`` of its length; each is tried swung at the step height, then
``lift_raise`` times higher, and, once none of one length clears so, with
its arc leaning to either side (routed around the other leg:
``lean_stages`` stages of ``lean``, the sideways move per metre of lift,
``TipConstraint.arc_lean``). The first clear candidate that is a foothold
(:func:`~ecs_loco.systems.stepping.landing.can_land`) is taken; with none the
leg waits for the other legs to move on. A leg kept waiting ``max_wait``
nominal step durations, or one the stride rhythm has due, is then also tried
swung ``lift_raise`` higher and leaning at once, and with none of those clear
takes the candidate that overlaps least, unless even that would bring its
bones into another leg's (an overlap past ``margin``): then it waits on while
waiting costs its leg nothing, stretched and folded no further than makes a
planted leg step (``StepTuning.reach_trigger``, ``fold_trigger``).
A strained leg with no step clear of the others marks the planted leg its
least-overlapping step meets deepest (``TipConstraint.blocking``): when that
leg wants to step it outranks every other claim (an over-stretched leg's
too) and is tried as a due step, so it moves out of the way first.
Where the bodies will be is :func:`~ecs_loco.systems.stepping.foresight.bodies_at`.
Two planted legs closing on each other later in their stances are parted by
:mod:`~ecs_loco.systems.stepping.touch`.
Workspaces may overlap: legs stay apart by this timing and routing. It is a
part of choosing footholds beyond the thesis: bodies with
``Body.adaptive_steps`` keep their legs apart (all by default); with it off
the thesis's steps are taken as aimed.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Limb, TipConstraint
from ecs_loco.core.arc import UP, arc_point
from ecs_loco.core.chain import place_joints
from ecs_loco.core.clearance import chain_depth, excess_overlap, partner_overlap
from ecs_loco.core.ik import solve_two_bone
from ecs_loco.core.trigger import step_trigger
from ecs_loco.systems.limb_solvers import solve_chains
from ecs_loco.systems.stepping import lift_pass
from ecs_loco.systems.stepping.clearance_moves import Moves
from ecs_loco.systems.stepping.clearance_plan import SearchPlan, candidate_order, search_plan
from ecs_loco.systems.stepping.foresight import bodies_at
from ecs_loco.systems.stepping.swing import clearing_height

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld
    from ecs_loco.systems.tuning import ClearanceTuning

__all__ = ["LegClearance", "candidate_order"]


#: Fewer candidates than this in a batch are measured at all their moments in one pass (and with fewer lifting
#: legs than this the other legs are posed at every moment at once, and with fewer rows open than this a stage's
#: entries are measured in one batch, not in turn): a second pass's fixed cost would outweigh the work it saves.
#: Only the cost depends on it, never an answer.
WAVE_MIN_ENTRIES = 8


def _doubling(count: int) -> list[int]:
    """Batch bounds ``[0, 1, 3, 7, ..., count]``: batches of 1, 2, 4, ... of ``count`` entries in order."""
    bounds, size = [0], 1
    while bounds[-1] < count:
        bounds.append(min(bounds[-1] + size, count))
        size *= 2
    return bounds


class LegClearance:
    """Foresees steps against the other legs of their creature (one per :class:`Stepping`)."""

    def __init__(self) -> None:
        #: Whether a leg that needs only whether a step is clear stops measuring it at the first overlap found
        #: (the moments in two waves). False measures every step exactly at every moment in one pass; the
        #: answers are the same either way, only the cost differs.
        self.shortcuts = True
        self._generation: int | None = None
        #: ``(L, K)`` rows of the other limbs of each limb's creature, -1 padded.
        self.partners = np.zeros((0, 0), np.int64)
        self._inner: tuple[np.ndarray, np.ndarray, np.ndarray] = (np.zeros(0, np.int64),) * 3
        #: ``(tuning, shortcuts, plan)``: the search plan of the last tuning record and shortcut setting.
        self._plan: tuple[object, bool, SearchPlan] | None = None

    def plan(self, tuning: ClearanceTuning) -> SearchPlan:
        """The :func:`~ecs_loco.systems.stepping.clearance_plan.search_plan` of ``tuning`` and :attr:`shortcuts`,
        made again only for another tuning record or setting."""
        if self._plan is None or self._plan[0] is not tuning or self._plan[1] != self.shortcuts:
            self._plan = (tuning, self.shortcuts, search_plan(tuning, self.shortcuts))
        return self._plan[2]

    def refresh(self, w: LocomotionWorld) -> None:
        """Re-derive :attr:`partners` and the inner-joint index after a repack (nothing to do otherwise)."""
        if self._generation == w.generation:
            return
        self._generation = w.generation
        creature = w.chain_root[w.limb_body] if w.L else np.zeros(0, np.int64)
        groups = np.split(np.argsort(creature, kind="stable"), np.flatnonzero(np.diff(np.sort(creature))) + 1)
        K = max((len(g) for g in groups), default=1) - 1
        table = np.full((w.L, max(K, 0)), -1, np.int64)
        for g in groups:
            for r in g:
                others = g[g != r]
                table[r, : len(others)] = others
        self.partners = table
        # Inner joints (other than mid) grouped by limb, for posing any subset of limbs.
        by = np.argsort(w.inner_limb, kind="stable")
        counts = np.bincount(w.inner_limb, minlength=w.L) if w.L else np.zeros(0, np.int64)
        # np.add.accumulate, not np.cumsum: numpy 2.4's cumsum keeps a small Python object for good on some calls.
        self._inner = (by, counts, np.concatenate([[0], np.add.accumulate(counts)[:-1]]).astype(np.int64))

    # ------------------------------------------------------------------ posing

    def frame(self, w: LocomotionWorld, rows: np.ndarray, origin: np.ndarray,
              rotation: np.ndarray) -> tuple[np.ndarray, ...]:
        """``(root, mid, tip, hint, normal)``, each ``(m, 3)`` world frame: the rest pose of limbs ``rows`` ``(m,)``
        carried by a body at ``origin`` ``(m, 3)``, ``rotation`` ``(m, 3, 3)``, their knee hints and bend normals;
        where any of ``rows`` is solved by FABRIK, followed by the three columns of ``rotation`` (its start pose
        is the rest pose carried by the body).

        Each row depends on its own inputs alone, so a frame computed once may be indexed for any subset.
        """
        def world(v: np.ndarray) -> np.ndarray:
            return origin + np.einsum("mij,mj->mi", rotation, v)

        frame = (world(w.rest_root[rows]), world(w.rest_mid[rows]), world(w.rest_tip[rows]),
                 world(w.limb[Limb].hint[rows]), np.einsum("mij,mj->mi", rotation, w.rest_normal[rows]))
        if w.use_fabrik[rows].any():
            frame += tuple(np.ascontiguousarray(rotation[:, :, k]) for k in range(3))
        return frame

    def pose(self, w: LocomotionWorld, rows: np.ndarray, origin: np.ndarray | None, rotation: np.ndarray | None,
             foot: np.ndarray, frame: tuple[np.ndarray, ...] | None = None) -> np.ndarray:
        """``(m, Jmax, 3)`` world joints of limbs ``rows`` ``(m,)`` on a body at ``origin`` ``(m, 3)``, ``rotation``
        ``(m, 3, 3)``, their tips aimed at ``foot`` ``(m, 3)`` by the solver the IK system gives each: the
        two-bone solver toward the knee hint, FABRIK for a limb the IK solves so
        (:func:`~ecs_loco.systems.limb_solvers.solve_chains`).

        ``frame``: the rows' :meth:`frame` when already known (``origin`` and ``rotation`` are then not read).
        """
        if frame is None:
            frame = self.frame(w, rows, origin, rotation)
        root, rest_mid, rest_tip, hint, normal = frame[:5]
        mid, tip = solve_two_bone(root, rest_mid, rest_tip, foot, hint, check=False)
        by, counts, start = self._inner
        n = counts[rows]
        first = start[rows]
        k = np.arange(int(n.sum())) - np.repeat(np.add.accumulate(n) - n, n)
        entries = by[np.repeat(first, n) + k]
        joints = place_joints(root, mid, tip, w.mid_row[rows], w.rest_joints.shape[1],
                              np.repeat(np.arange(len(rows)), n), w.inner_joint[entries], w.inner_segment[entries],
                              w.inner_local[entries], normal)
        if len(frame) > 5:
            fab = w.use_fabrik[rows]
            rot = np.stack(frame[5:8], axis=-1)
            for J in np.unique(w.joint_count[rows[fab]]):
                sel = np.flatnonzero(fab & (w.joint_count[rows] == J))
                lr = rows[sel]
                rest = w.rest_joints[lr, :J] - w.rest_root[lr][:, None, :]
                chain = root[sel][:, None, :] + np.einsum("mij,mkj->mki", rot[sel], rest)
                sol = solve_chains(w, lr, rot[sel], chain, foot[sel], hint[sel]).joints
                joints[sel, :J] = sol
                joints[sel, J:] = sol[:, -1:, :]
        return joints

    # ------------------------------------------------------------------ the check

    def clear(self, w: LocomotionWorld, idx: np.ndarray, b: np.ndarray, duration: np.ndarray, dest: np.ndarray,
              ok: np.ndarray, due: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(dest, ok, lift, lean)`` of the steps limbs ``idx`` (bodies ``b``) may start now, kept clear of other legs.

        ``duration`` ``(n,)`` s, ``dest`` ``(n, 3)`` and ``ok`` ``(n,)`` from
        :func:`~ecs_loco.systems.stepping.landing.landings`; ``due`` ``(n,)``
        bool (none when None): steps the caller starts whatever this answers
        (a leg the rhythm has due). Returns the destinations (some shortened),
        which steps may start (a step that would meet another leg waits),
        ``lift`` ``(n,)``: the factor on the body's step height each step
        swings with, and ``lean`` ``(n, 3)`` world frame: each arc's sideways
        lean per metre of lift (``TipConstraint.arc_lean``; zero for a step
        swung straight up). A step with no clear candidate that has been kept
        waiting too long, or is due, is also tried with its arc both raised and
        leaning, and otherwise starts with the candidate that overlaps least,
        unless that would put its bones into another leg's while its leg is not
        strained (:meth:`_strained`): then it waits.
        """
        tuning = w.tuning.clearance
        lift = np.ones(len(idx))
        lean = np.zeros((len(idx), 3))
        if not tuning.enabled or len(idx) == 0 or not np.any(w.body[Body].adaptive_steps[b]):
            return dest, ok, lift, lean
        self.refresh(w)
        if self.partners.shape[1] == 0:
            return dest, ok, lift, lean
        tc = w.limb[TipConstraint]
        # Each moment twice: with the bodies moving on at the pace asked, and held where they are
        # (a body may be held back by its other legs during the step).
        plan = self.plan(tuning)
        s, moving, held = plan.moments, plan.moving, plan.held
        t = duration[:, None] * s[None, :]                                                   # (n, S')
        tb = t * moving
        n, K, Sp, J = len(idx), self.partners.shape[1], len(s), w.rest_joints.shape[1]

        # The other legs of the creature at each moment: their bodies moved on, their tips where they will be.
        part = self.partners[idx]                                                            # (n, K)
        has = part >= 0
        pr = np.where(has, part, idx[:, None])
        pb = w.limb_body[pr]
        # The bodies at each moment, measured once per stepping leg, body and moment, in one pass (most partners
        # ride the stepping body; a chain's ride its other sections).
        if np.any(pb != b[:, None]):
            key = np.arange(n)[:, None] * w.B + np.concatenate([b[:, None], pb], 1)
            pair, pair_of = np.unique(key, return_inverse=True)
            pair_row, pair_body, pair_of = pair // w.B, pair % w.B, pair_of.reshape(n, K + 1)
        else:  # every partner on the stepping leg's own body (no np.unique: it costs more than the rest here)
            pair_row, pair_body = np.arange(n), b
            pair_of = np.repeat(pair_row[:, None], K + 1, 1)
        pair_origin, pair_rot = bodies_at(w, np.repeat(pair_body[:, None], Sp, 1), tb[pair_row])
        ob, orot = pair_origin[pair_of[:, 0]], pair_rot[pair_of[:, 0]]                       # (n, S', ...)
        part_origin, part_rot = pair_origin[pair_of[:, 1:]], pair_rot[pair_of[:, 1:]]        # (n, K, S', ...)
        # Each body where the step lands, moving on (the moment at the whole duration).
        end_origin, end_rot = ob[:, plan.landing], orot[:, plan.landing]
        air = ~tc.planted[pr]
        prog = np.minimum(tc.progress[pr][..., None] + t[:, None, :] / np.maximum(tc.duration[pr], w.dt)[..., None],
                          1.0)
        on_arc = arc_point(tc.lift_off[pr][:, :, None, :], tc.destination[pr][:, :, None, :], prog,
                           tc.arc_height[pr][..., None], UP + tc.arc_lean[pr][:, :, None, :])
        foot = np.where(air[..., None, None], on_arc, tc.position[pr][:, :, None, :])
        # A planted leg on a body held where it is has one pose at every held moment: posed once, then copied.
        again = np.zeros((n, K, Sp), bool)
        if len(held) > 1:
            again[:, :, held[1:]] = ~air[..., None]
        others = np.empty((n, K, Sp, J, 3))
        flat_others = others.reshape(-1, J, 3)

        def pose_others(at: np.ndarray, moments: np.ndarray) -> None:
            """Fill ``others`` for rows ``at`` ``(q,)`` at ``moments`` ``(M,)`` (every held one, or none but the
            first)."""
            cell = ((at[:, None, None] * K + np.arange(K)[None, :, None]) * Sp + moments[None, None, :]).reshape(-1)
            copy = again.reshape(-1)[cell]
            posed = cell[~copy]
            flat_others[posed] = self.pose(w, pr.reshape(-1)[posed // Sp], part_origin.reshape(-1, 3)[posed],
                                           part_rot.reshape(-1, 3, 3)[posed], foot.reshape(-1, 3)[posed])
            copied = cell[copy]
            if len(copied):
                flat_others[copied] = flat_others[copied - copied % Sp + held[0]]

        r_others = w.bone_radii[pr]                                                          # (n, K, J-1)
        now = chain_depth(w.joints[idx][:, None], w.bone_radii[idx][:, None], w.joints[pr], w.bone_radii[pr])
        # Pairs already close at lift-off may stay as close, not come closer; a leg the IK solves by FABRIK
        # moves every bone with each pose, so its hip bones drift in and out of the margin of their neighbours'
        # whatever its step (on imported spiders the hips stand about the margin apart): such a pair may come
        # as close as touching, never into each other.
        within = np.where(w.use_fabrik[idx][:, None], np.maximum(now, 0.0), now)
        allowed = np.where(has, np.where(now > -tuning.margin, within, -tuning.margin), np.inf)          # (n, K)

        # The stepping legs' rest poses carried by their bodies at each moment, once for all their candidates.
        me_frame = np.stack(self.frame(w, np.repeat(idx, Sp), np.ascontiguousarray(ob.reshape(-1, 3)),
                                       np.ascontiguousarray(orot.reshape(-1, 3, 3)))).reshape(-1, n, Sp, 3)

        step_height = w.body[Body].step_height[b]
        lift_off = tc.position[idx]
        r_self = w.bone_radii[idx]                                                           # (n, J-1)

        # How far a refused step overlaps matters only to a leg that may take the least overlap (one that has
        # waited long enough, or is due); for the others a measure may stop at the first pair of bones found too
        # close.
        nominal = w.limb_weight()[idx] / w.body[Body].step_speed[b]
        exact = (tc.waiting[idx] >= tuning.max_wait * nominal) | (not self.shortcuts)
        if due is not None:
            exact |= due

        walls = w.terrain.can_block()
        if walls:
            now_legs = w.joints[idx]
            walled = w.terrain.segment_blocked(now_legs[:, :-1], now_legs[:, 1:]).any(axis=1)

        # The moments in two waves: first the one after landing with the bodies moving on (where most refused
        # steps meet the leg ahead), then the rest for the steps still clear. A leg that needs only whether a
        # step is clear stops at the first wave it fails; the worst overlap of the rest is the larger of the
        # two waves' (each pair measured exactly), so the answers are those of measuring every moment at once.
        waves, wave_s, rest = plan.waves, plan.wave_progress, plan.rest
        wave_frame = [np.ascontiguousarray(me_frame[:, :, wv]) for wv in waves]
        whole = (np.arange(Sp), np.minimum(s, 1.0), me_frame)
        # The other legs are posed at the first wave's moments for every row, at the rest only for the rows
        # that measure a candidate there. With a handful of lifting legs one pass over all moments costs less than two.
        upfront = len(waves) == 1 or n < WAVE_MIN_ENTRIES
        compiled = lift_pass.fused() and len(me_frame) == 5  # no FABRIK rows (their frames have 8 parts)
        shared = lift_pass.PASS.enabled and not walls  # each candidate's ground asked once for all its routes
        pose_others(np.arange(n), np.arange(Sp) if upfront else waves[0])
        ready = np.full(n, upfront)

        def worst(cand: np.ndarray, h: np.ndarray, tilt: np.ndarray, sel: np.ndarray, cleared: bool) -> np.ndarray:
            """``(m,)`` overlap past what is allowed (0: none; ``inf`` for a refused step of a leg that needs
            only whether it is clear): rows ``sel`` stepping to ``cand`` ``(m, 3)``, lift ``h`` (``cleared``:
            already its ``clearing_height``), arc lean ``tilt`` ``(m, 3)``."""
            # Lifted as the swing will be: over the ground between its ends where that is higher.
            h = h if cleared else clearing_height(w, lift_off[sel], cand, h, idx[sel])
            over = np.zeros(len(sel))
            blocked = np.zeros(len(sel), bool)
            todo = np.arange(len(sel))
            passes = zip(waves, wave_s, wave_frame) if len(sel) >= WAVE_MIN_ENTRIES else [whole]
            for wv, ws, frame_w in passes:
                if len(todo) == 0:
                    break
                q = sel[todo]
                if len(wv) == Sp or wv is not waves[0]:
                    unposed = np.unique(q[~ready[q]])
                    if len(unposed):
                        pose_others(unposed, rest)
                        ready[unposed] = True
                def posed(k: np.ndarray) -> np.ndarray:
                    """``(len(k), len(wv), J, 3)`` world joints of the entries ``todo[k]`` at this wave's moments."""
                    tip = arc_point(lift_off[q[k]][:, None, :], cand[todo[k]][:, None, :], ws[None, :],
                                    h[todo[k]][:, None], (UP + tilt[todo[k]])[:, None, :])
                    frame = tuple(np.take(frame_w, q[k], axis=1).reshape(len(frame_w), -1, 3))
                    return self.pose(w, np.repeat(idx[q[k]], len(wv)), None, None, tip.reshape(-1, 3),
                                     frame).reshape(len(k), len(wv), J, 3)

                if compiled:  # the arc, pose and overlap below in one compiled pass (the legs kept for walls)
                    kept = np.empty((len(q), len(wv), J, 3)) if walls else None
                    got = lift_pass.measure(w, self._inner, idx, q, cand[todo], h[todo], UP + tilt[todo], lift_off,
                                            ws, frame_w, r_self, others, r_others, allowed, exact[q], wv, kept)
                    # A refused step (inf) stays refused whatever the walls: only the others' legs are checked.
                    check = np.flatnonzero(~walled[q] & np.isfinite(got)) if walls else None
                    legs = kept[check] if walls else None
                else:
                    me = posed(np.arange(len(q)))
                    got = excess_overlap(me, r_self, others, r_others, allowed, q, exact[q], wv)
                    check = np.flatnonzero(~walled[q]) if walls else None
                    legs = me[check] if walls else None
                # Only how far beyond zero matters: a step within what is allowed is clear however wide its gap.
                over[todo] = np.maximum(over[todo], got)
                if walls and len(check):
                    # The whole leg, not only its foot, passes clear of untraversable obstacles (unless
                    # it touches one already at lift-off).
                    blocked[todo[check]] |= w.terrain.segment_blocked(legs[..., :-1, :],
                                                                      legs[..., 1:, :]).any(axis=(1, 2))
                todo = todo[exact[q] | (over[todo] <= 0.0)]
            if walls:
                over = np.where(blocked, np.maximum(over, 0.0) + tuning.obstacle_penalty, over)
            return over

        dest, ok = dest.copy(), ok.copy()
        open_rows = np.flatnonzero(ok & w.body[Body].adaptive_steps[b])
        best, best_dest, best_lift, best_lean = np.full(n, np.inf), dest.copy(), lift.copy(), lean.copy()
        # Sideways (ground plane, across the step) unit vectors and the shift of one stage.
        along = dest - lift_off
        side = np.stack([-along[:, 2], np.zeros(n), along[:, 0]], -1)
        side /= np.maximum(np.hypot(side[:, 0], side[:, 2]), 1e-9)[:, None]
        shift = tuning.side_shift * w.reach[idx]
        terms = w.tuning.foothold_score.terms(w.tuning.footing.max_slope_deg)
        order = np.array(candidate_order(tuning)).reshape(-1, 2)
        moves = Moves(w, idx, b, lift_off, dest, along, side, shift, end_origin, end_rot, terms, order[:, 0],
                      order[:, 1], lift_pass.PASS.enabled)

        # Each row takes its first clear (candidate, route) in the plan's order, measured in batches for the rows
        # still open (:func:`~ecs_loco.systems.stepping.clearance_plan.search_plan`).
        def search(open_rows: np.ndarray, stages: tuple, route_lift: np.ndarray, route_lean: np.ndarray) -> np.ndarray:
            """Settle the rows ``open_rows`` (m,) whose first clear (candidate, route) is among ``stages``: the
            :class:`~ecs_loco.systems.stepping.clearance_plan.Stage` batches measured together, routes indexing
            ``route_lift`` and ``route_lean``; the rows left open."""
            for at, stage in enumerate(stages):
                if len(open_rows) == 0:
                    continue
                r = open_rows
                cand, fine = moves.stage(r, stage, stages[at + 1:])                              # (C, m, 3), (C, m)
                # Every fine (candidate, lift) of every row in one measurement.
                e_c, e_m = stage.entry_candidate, stage.entry_route
                on = fine[e_c]                                                                   # (E, m)
                over = np.full(on.shape, np.inf)
                # The entries in turn, in batches of doubling size: a row clear at an entry takes it whatever the
                # later ones measure, so those are measured only for the rows still open. Each entry's measure
                # is its own, so the answers are those of measuring every entry at once (the open rows'
                # least overlap too: they are measured at every entry).
                batched = self.shortcuts and len(r) >= WAVE_MIN_ENTRIES
                bounds = _doubling(len(e_c)) if batched else [0, len(e_c)]
                want = on.copy()
                for lo, hi in zip(bounds[:-1], bounds[1:]):
                    e, p = np.nonzero(want[lo:hi])
                    if len(e) == 0:
                        continue
                    e += lo
                    h, c_e, u_e = step_height[r[p]] * route_lift[e_m[e]], cand[e_c[e], p], stage.candidate[e_c[e]]
                    if shared:
                        h = lift_pass.shared_heights(w, moves.floors, u_e, r[p], c_e, h, lift_off, idx)
                    over[e, p] = worst(c_e, h, route_lean[e_m[e]][:, None] * side[r[p]], r[p], shared)
                    if hi < len(e_c):
                        want[hi:, np.any(want[lo:hi] & (over[lo:hi] <= 0.0), axis=0)] = False
                clear_at = np.where(on & (over <= 0.0), np.arange(len(e_c))[:, None], len(e_c)).min(axis=0)
                settled = clear_at < len(e_c)
                got = clear_at[settled]
                dest[r[settled]] = cand[e_c[got], np.flatnonzero(settled)]
                lift[r[settled]] = route_lift[e_m[got]]
                lean[r[settled]] = route_lean[e_m[got]][:, None] * side[r[settled]]
                # The rows left open remember their least overlap (the first of equals, in order).
                least = np.argmin(over, axis=0)
                value = over[least, np.arange(len(r))]
                better = ~settled & (value < best[r])
                q = np.flatnonzero(better)
                best[r[q]] = value[q]
                best_dest[r[q]] = cand[e_c[least[q]], q]
                best_lift[r[q]] = route_lift[e_m[least[q]]]
                best_lean[r[q]] = route_lean[e_m[least[q]]][:, None] * side[r[q]]
                open_rows = r[~settled]
            return open_rows

        open_rows = search(open_rows, plan.stages, plan.route_lift, plan.route_lean)
        if len(open_rows):
            # No clear step: wait for the other legs to move on, or, kept waiting too long or due, take the least
            # overlap.
            waited = tc.waiting[idx[open_rows]] >= tuning.max_wait * nominal[open_rows]
            starved = waited & np.isfinite(best[open_rows])
            going = starved | (np.zeros(len(open_rows), bool) if due is None else due[open_rows])
            forced = open_rows[going]
            if len(forced) and plan.forced:
                # A step that goes anyway is also tried swung higher and leaning at once (over and around).
                left = search(forced, plan.forced, plan.forced_lift, plan.forced_lean)
                settled = np.isin(open_rows, forced) & ~np.isin(open_rows, left)
                open_rows, going = open_rows[~settled], going[~settled]
            # One that would still bring its bones into another leg waits while waiting costs its leg nothing
            # (stretched no further, folded no tighter than makes a planted leg step).
            strained = self._strained(w, idx[open_rows])
            going &= (best[open_rows] <= tuning.margin) | strained
            # A strained leg with no step clear of the other legs finds the planted leg most in its way and marks
            # it to go first when it steps (TipConstraint.blocking).
            into = np.flatnonzero(strained & (best[open_rows] > tuning.margin))
            if len(into):
                stuck = open_rows[into]
                unposed = stuck[~ready[stuck]]
                if len(unposed):
                    pose_others(unposed, np.setdiff1d(np.arange(Sp), waves[0]))
                h = clearing_height(w, lift_off[stuck], best_dest[stuck], step_height[stuck] * best_lift[stuck],
                                    idx[stuck])
                tip = arc_point(lift_off[stuck][:, None, :], best_dest[stuck][:, None, :], np.minimum(s, 1.0)[None, :],
                                h[:, None], (UP + best_lean[stuck])[:, None, :])
                frame = tuple(np.take(me_frame, stuck, axis=1).reshape(len(me_frame), -1, 3))
                me = self.pose(w, np.repeat(idx[stuck], Sp), None, None, tip.reshape(-1, 3), frame)
                depth = partner_overlap(me.reshape(len(stuck), Sp, J, 3), r_self[stuck], others[stuck],
                                        r_others[stuck], np.where(air[stuck], np.inf, allowed[stuck]))
                k = np.argmax(depth, axis=1)
                hit = depth[np.arange(len(stuck)), k] > 0.0
                blocker = np.where(hit, part[stuck, k], -1)
                tc.blocking[blocker[hit & ~going[into]]] = True
            go = open_rows[going]
            dest[go], lift[go], lean[go] = best_dest[go], best_lift[go], best_lean[go]
            ok[open_rows[~going]] = False
        return dest, ok, lift, lean

    @staticmethod
    def _strained(w: LocomotionWorld, rows: np.ndarray) -> np.ndarray:
        """``(m,)`` bool: the planted legs ``rows`` ``(m,)`` stretched or folded so far they step whatever their
        target: :func:`~ecs_loco.core.trigger.step_trigger` with the target where the foot stands
        (``StepTuning.reach_trigger``, ``fold_trigger``, the leg's reach)."""
        tuning = w.tuning.stepping
        foot = w.limb[TipConstraint].position[rows]
        return step_trigger(foot, foot, w.poses.hips()[rows], w.reach[rows], w.min_reach[rows], np.zeros(len(rows)),
                            tuning.fold_trigger, tuning.reach_trigger)[2]
