"""Chains on the climb path: a centipede's sections climb as one creature (:mod:`ecs_loco.systems.climbing`).

A chain (bodies joined by ``Follow``, see :class:`components.Follow`) takes
and leaves the climb path as a whole: when any of its bodies sees a climbable
face ahead every body of it takes the path, and it leaves only once every
body may leave. On the path the head (the chain's root) is driven by the
intent like a single climber, and each following section moves in its own
tangent plane, after its leader, level by level:

- its move is along the tangent-plane part of the line to its *aim*, at
  most its top speed (``movement_speed`` times ``sprint_multiplier``, over
  its weight), and it turns to face that line. On the path its chain's head
  has taken (:mod:`ecs_loco.systems.chain_path`) the aim is the point of the
  path a step size on from where the section is on it, and it moves no
  further than keeps it its ``spacing`` behind where its leader is on the
  path, nor (where the straight line between them crosses no face) nearer
  its leader than the spacing in a straight line: round a convex edge that
  line is the shorter, and their legs would meet over the edge; round a thin
  edge (a slab's end, one section under it, one on top) the slab is between
  them. So it goes the way the head went, round the end of a slab, not across
  to its leader through it. A section without a place on the path (none yet,
  or it lags further than the path reaches back) aims at where its leader
  will be after this tick, as far as keeps it the spacing behind. Where the
  aim is more than ``ClimbTuning.follow_off_face_deg`` off its face (up a
  wall from the floor, round an edge) it walks straight ahead instead, on to
  the wall, or on along the face it is on until its feet wrap round the edge
  and turn it, as the head did;
- where the faces under its feet and its targets disagree (round a thin
  edge they face apart), it also fits its up to the up its chain's head had
  there on the path (:func:`path_ups`), so it turns where the head turned;
- the chain's move is shortened uniformly (the shortest share of any of its
  bodies), as Movement shortens a chain on level ground, so no section
  outruns its legs, and the sections ahead of one that lags its leader by
  more than a step size stand until it has caught up;
- the limit on legs in the air at once (``air_fraction``,
  ``hanging_air_fraction``) counts the whole chain's legs (a centipede's
  section has two), and the hanging limit holds while any section hangs.

Batch contract: ``rows`` ``(n,)`` are the climbing bodies' world rows (whole
chains), per-row arrays are ``(n, ...)`` in that order, world frame, metres,
seconds.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, MovementIntent, TipConstraint
from ecs_loco.core.surface import unit
from ecs_loco.systems.walls import casts_rays

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.chain_path import ChainPaths  # noqa: F401  (named in docstrings)
    from ecs_loco.systems.climb_state import ClimbState
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["air_limits", "chain_all", "chain_any", "chain_groups", "chain_scale", "face_lead", "follow_moves",
           "path_ups"]


def chain_any(w: LocomotionWorld, flags: np.ndarray) -> np.ndarray:
    """``(B,)`` bool: ``flags`` ``(B,)`` spread to every body of a chain where any of its bodies has it."""
    if not w.follow_levels:
        return flags
    hit = np.zeros(w.B, bool)
    hit[w.chain_root[flags]] = True
    return hit[w.chain_root]


def chain_all(w: LocomotionWorld, rows: np.ndarray, flags: np.ndarray) -> np.ndarray:
    """``(n,)`` bool: ``flags`` ``(n,)`` of bodies ``rows`` where every body of the chain (among ``rows``) has it."""
    if not w.follow_levels:
        return flags
    ok = np.ones(w.B, bool)
    np.logical_and.at(ok, w.chain_root[rows], flags)
    return ok[w.chain_root[rows]]


def chain_groups(w: LocomotionWorld, rows: np.ndarray) -> tuple[np.ndarray, int]:
    """``(group (n,) int, G)``: each body of ``rows``'s chain as an index ``0..G-1`` (a lone body is its own)."""
    _, group = np.unique(w.chain_root[rows], return_inverse=True)
    return group.astype(np.int64), int(group.max(initial=-1)) + 1


def air_limits(w: LocomotionWorld, rows: np.ndarray, lb: np.ndarray, frac: np.ndarray, planted: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(group (l,), cap (G,), air (G,))``: the legs in the air at once counted over each chain.

    ``lb`` ``(l,)``: each climbing limb's index into ``rows``; ``frac``
    ``(n,)`` the share of its legs a body may have in the air (the least over
    a chain counts: a hanging section holds the whole chain to the hanging
    share); ``planted`` ``(l,)`` bool. ``group``: each limb's chain, ``cap``
    the most legs of the chain that may be in the air (at least one), ``air``
    how many are.
    """
    group, G = chain_groups(w, rows)
    gl = group[lb]
    least = np.ones(G)
    np.minimum.at(least, group, frac)
    cap = np.maximum(np.floor(np.bincount(gl, minlength=G) * least), 1.0)
    return gl, cap, np.bincount(gl, weights=~planted, minlength=G)


def chain_scale(w: LocomotionWorld, rows: np.ndarray, scale: np.ndarray, p: np.ndarray, vel: np.ndarray
                ) -> np.ndarray:
    """``(n,)`` the least of ``scale`` ``(n,)`` (a share of the tick's move) over each body's chain, 0 for a chain
    the move would pull apart.

    ``p`` ``(n, 3)`` m the bodies' positions, ``vel`` ``(n, 3)`` m/s their
    moves. Where the move would leave a section more than its ``spacing``
    and a step size (``step_size``) from its leader, and further than now,
    the bodies ahead of it stand (0): the head waits for a section that
    cannot follow it yet.
    """
    if not w.follow_levels:
        return scale
    group, G = chain_groups(w, rows)
    least = np.full(G, np.inf)
    np.minimum.at(least, group, scale)
    scale = least[group]
    slot = np.full(w.B, -1, np.int64)
    slot[rows] = np.arange(rows.size)
    f = np.flatnonzero(w.leader[rows] >= 0)
    lead = slot[w.leader[rows[f]]]
    f, lead = f[lead >= 0], lead[lead >= 0]
    after = p + vel * (w.dt * scale)[:, None]
    now = np.linalg.norm(p[lead] - p[f], axis=1)
    gap = np.linalg.norm(after[lead] - after[f], axis=1)
    apart = (gap > w.spacing[rows[f]] + w.body[Body].step_size[rows[f]]) & (gap > now)
    # The lagging section and those behind it move on; those ahead of it wait.
    depth = np.zeros(w.B, np.int64)
    for k, level in enumerate(w.follow_levels, start=1):
        depth[level] = k
    d = depth[rows]
    first = np.full(G, np.iinfo(np.int64).max)
    np.minimum.at(first, group[f[apart]], d[f[apart]])
    first[first == np.iinfo(np.int64).max] = 0  # no section lags: nobody waits
    return np.where(d < first[group], 0.0, scale)


def follow_moves(w: LocomotionWorld, rows: np.ndarray, p: np.ndarray, R: np.ndarray, vel: np.ndarray,
                 yaw_rate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(vel, yaw_rate)`` with the following sections' rows replaced by their moves after their leaders.

    ``p`` ``(n, 3)`` positions and ``R`` ``(n, 3, 3)`` surface frames of
    bodies ``rows`` as the tick begins; ``vel`` ``(n, 3)`` m/s and
    ``yaw_rate`` ``(n,)`` rad/s their moves so far (kept for the chains'
    heads and lone bodies). A follower whose leader is not among ``rows`` is
    left as it is. Extends the chains' paths (``w.climb.paths``,
    :meth:`ChainPaths.record`) by their heads as the tick begins. See the
    module docstring.
    """
    vel, yaw_rate = vel.copy(), yaw_rate.copy()
    if not w.follow_levels or rows.size == 0:
        return vel, yaw_rate
    dt = w.dt
    slot = np.full(w.B, -1, np.int64)
    slot[rows] = np.arange(rows.size)
    P = w.body[Body]
    walk = P.movement_speed[rows] / w.body_weight()[rows]
    sprint = np.where(w.body[MovementIntent].sprint[rows], P.sprint_multiplier[rows], 1.0)
    same_face = np.cos(np.radians(w.tuning.climb.face_turn_deg))
    off_cos = np.cos(np.radians(w.tuning.climb.follow_off_face_deg))
    far_cos = np.cos(np.radians(w.tuning.climb.follow_far_side_deg))
    after = p + vel * dt  # where each body will be after this tick's move
    paths = w.climb.paths if w.climb is not None else None
    ways = {}
    arc_after = np.zeros(rows.size)  # each body's arc length along its chain's path after its move
    if paths is not None:
        paths.record(w, rows, p, R)
        ways = paths.extended(w, rows, after)
        for h, way in ways.items():
            arc_after[slot[h]] = way[2][-1]
    for level in w.follow_levels:
        f = slot[level]
        f = f[f >= 0]
        if f.size == 0:
            continue
        lead = slot[w.leader[rows[f]]]
        f, lead = f[lead >= 0], lead[lead >= 0]
        up, left, fwd = R[f][:, :, 1], R[f][:, :, 0], R[f][:, :, 2]
        g = after[lead] - p[f]
        # Toward where its leader will be, as far as that is beyond the spacing; on its chain's path, below.
        reach = np.linalg.norm(g, axis=1) - w.spacing[rows[f]]
        leader_up = R[lead][:, :, 1]
        on_path = np.zeros(f.size, bool)
        if ways and casts_rays(w.terrain):
            # Never nearer its leader than the spacing along the path, nor in a straight line (round a convex
            # edge that is the shorter, and the two's legs would meet over the edge) unless the leader stands
            # on the far side of a face the line crosses (a thin slab, one under it, one on top): then the
            # path alone spaces them.
            hits = w.terrain.raycast(p[f], unit(g, up), np.linalg.norm(g, axis=1))
            across = hits.hit & (np.einsum("ki,ki->k", hits.normal, leader_up) < -far_cos)
        for h, way in ways.items():
            k = np.flatnonzero(w.chain_root[rows[f]] == h)
            s_now = paths.project(way, p[f[k]])
            s_goal = arc_after[lead[k]] - w.spacing[rows[f[k]]]
            # A section whose place lies before the path's start (it lags far behind) follows its leader.
            placed = s_goal > way[2][0]
            k, s_now, s_goal = k[placed], s_now[placed], s_goal[placed]
            if k.size == 0:
                continue
            # Its aim is a step size on along the path from where it is (further on, the path may already run
            # back over the far side of a thin slab).
            aim, aim_up, _ = paths.sample(way, s_now + P.step_size[rows[f[k]]])
            g[k], leader_up[k], on_path[k] = aim - p[f[k]], aim_up, True
            reach[k] = np.where(across[k], s_goal - s_now, np.minimum(reach[k], s_goal - s_now))
            arc_after[f[k]] = s_now
        along = g - up * np.einsum("ki,ki->k", g, up)[:, None]
        # It catches up at a sprint where it stands on the face its leader (its aim on the path) stands on;
        # across an edge, at a walk, so it does not run on past the edge before its feet have wrapped round it.
        plane = np.einsum("ki,ki->k", up, leader_up) >= same_face
        top = walk[f] * np.where(plane, P.sprint_multiplier[rows[f]], sprint[f])
        step = np.clip(reach, 0.0, top * dt)
        arc_after[f] = np.where(on_path, arc_after[f] + step, arc_after[f])
        # A leader far off the section's face (up a wall from the floor it stands on, over an edge) is
        # followed straight ahead: on to the face the leader went up, or round the edge.
        off_face = np.linalg.norm(along, axis=1) < off_cos * np.linalg.norm(g, axis=1)
        d = np.where(off_face[:, None], fwd, unit(along, fwd))
        vel[f] = d * (step / dt)[:, None]
        after[f] = p[f] + d * step[:, None]
        # Facing the leader along the surface, at most at its fastest turn (a leader off its face leaves the
        # heading as it is).
        turn = np.arctan2(np.einsum("ki,ki->k", along, left), np.einsum("ki,ki->k", along, fwd))
        fastest = np.radians(P.turn_rate_deg[rows[f]]) * P.sprint_multiplier[rows[f]] * dt
        yaw_rate[f] = np.where(off_face, 0.0, np.clip(turn, -fastest, fastest) / dt)
    return vel, yaw_rate


def face_lead(w: LocomotionWorld, st: ClimbState, rows: np.ndarray, lrows: np.ndarray, lb: np.ndarray,
              press: np.ndarray, lead: np.ndarray) -> np.ndarray:
    """``(n, 3)`` m the targets' lead ``lead`` ``(n, 3)`` of bodies ``rows``, reaching onto a face they press into.

    A body whose legs stand beside it rather than ahead (a centipede's
    section) is stopped by the clearance about it before any of its targets
    reaches the face in front of it, and it would stand there. Where a body
    presses into a face this tick (``press`` ``(n, 3)``, the face's normal;
    0: none) and none of its feet (``lrows``, of body ``lb``) stands planted
    on that face (its normal within ``face_turn_deg`` of the face's), its
    targets lead a step size past its clearance toward the face: the cast
    toward them hits the face and the legs step onto it, as a climber's front
    legs do at the foot of a wall. Feet, not targets, end the lead: a target
    led onto the face would fall back off it the next tick, before its leg
    had stepped there.
    """
    pressed = np.linalg.norm(press, axis=1) > 0.5
    if not pressed.any():
        return lead
    C, P = w.tuning.climb, w.body[Body]
    on = np.einsum("li,li->l", st.foot_normal[lrows], press[lb]) > np.cos(np.radians(C.face_turn_deg))
    on_face = np.zeros(rows.size, bool)
    on_face[lb[on & w.limb[TipConstraint].planted[lrows]]] = True
    reach = (C.body_clearance * P.ride_height[rows] + P.step_size[rows])[:, None]
    return np.where((pressed & ~on_face)[:, None], -press * reach, lead)


def path_ups(w: LocomotionWorld, st: ClimbState, rows: np.ndarray, lrows: np.ndarray, lb: np.ndarray,
             planted: np.ndarray, p: np.ndarray, fit: np.ndarray) -> np.ndarray:
    """``(n, 3)`` the up (not unit) the following sections among bodies ``rows`` at ``p`` ``(n, 3)`` add to their
    surface fit ``fit`` ``(n, 3)`` (:func:`ecs_loco.systems.climb_steps.fit_normal` of the limbs ``lrows`` of
    bodies ``lb``, ``planted`` ``(l,)`` bool).

    Round a thin edge (a slab's end, walked from its underside onto its
    top) a section's targets wrap onto the top while its feet still stand on
    the underside: the faces' normals cancel in its fit, and it stays half
    turned and walks on, hanging, past the end. Where they disagree so (the
    fit's length is less than ``ClimbTuning.path_up_agree`` of the weight
    of the normals in it), a section within ``path_up_reach`` ride heights
    of its chain's path (:class:`ChainPaths`) adds the up its chain's head
    had at the point of the path nearest it, weighted ``path_up_weight``
    times as much as those normals, in full where they cancel and less the
    more they agree: it turns where the head turned. Its feet alone decide
    wherever they and its targets agree to ``path_up_agree`` or better (on
    a face, round a right-angled edge). 0 for the chains' heads, lone bodies
    and sections off the path.
    """
    out = np.zeros((rows.size, 3))
    paths = w.climb.paths if w.climb is not None else None
    C = w.tuning.climb
    if paths is None or not w.follow_levels or C.path_up_weight == 0.0:
        return out
    weight = np.bincount(lb, weights=planted + C.probe_weight * st.target_ok[lrows], minlength=rows.size)
    agree = np.linalg.norm(fit, axis=1) / np.maximum(weight, 1e-12)
    share = np.clip(1.0 - agree / C.path_up_agree, 0.0, 1.0) * weight * C.path_up_weight
    pull = (w.leader[rows] >= 0) & (share > 0.0)
    if not pull.any():
        return out
    ride = w.body[Body].ride_height[rows]
    for k in np.flatnonzero((w.leader[rows] < 0) & np.isin(rows, w.chain_root[w.leader >= 0])):
        path = paths.paths.get(int(w.body_entities[rows[k]]))
        if path is None:
            continue
        f = np.flatnonzero(pull & (w.chain_root[rows] == rows[k]))
        if f.size == 0:
            continue
        point, up, _ = paths.sample(path, paths.project(path, p[f]))
        near = np.linalg.norm(point - p[f], axis=1) <= C.path_up_reach * ride[f]
        out[f] = np.where(near[:, None], share[f, None] * up, 0.0)
    return out
