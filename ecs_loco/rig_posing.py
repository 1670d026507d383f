"""One tick's pose of the creatures sharing a rig and limb order: bob, bend, look, trailing springs, clip, legs.

:func:`pose_group` is the batched work :class:`~ecs_loco.rig_pose.LivingBodies`
runs for each group of ``C`` creatures of one rig (``N`` joints); every array
is in the world frame, in metres, seconds and radians (see :mod:`ecs_loco.rig_pose`
for what each group of joints does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.core.frames import body_rotation
from ecs_loco.core.rotations import slerp_rotations
from ecs_loco.core.secondary import align_rotations, axis_rotations, ease, lag_tip
from ecs_loco.gltf.rig import Rig, RigAnimation, solved_joint_matrices
from ecs_loco.rig_plan import BodyPlan
from ecs_loco.rig_state import LivingState
from ecs_loco.systems.tuning import LivingTuning

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["PoseInputs", "pose_group"]


@dataclass(slots=True)
class PoseInputs:
    """What :func:`pose_group` reads of ``C`` creatures of one rig and limb order (world frame, metres, seconds).

    ``rotation`` ``(C, 3, 3)`` and ``position`` ``(C, 3)`` body transforms;
    ``joints`` ``(C, L, Jmax, 3)`` solved limb joints; ``rest`` ``(L, Jmax, 3)``
    body-frame rest joints; ``velocity`` ``(C, 3)`` ground velocity;
    ``yaw_rate`` ``(C,)`` rad/s; ``ride`` ``(C,)`` ride heights; ``swing``
    ``(C, L)`` per limb, 0 planted, ``sin(pi s)`` at step progress ``s``.
    """

    rotation: np.ndarray
    position: np.ndarray
    joints: np.ndarray
    rest: np.ndarray
    velocity: np.ndarray
    yaw_rate: np.ndarray
    ride: np.ndarray
    swing: np.ndarray


def pose_group(rig: Rig, plan: BodyPlan, limb_names: Sequence[str], g: PoseInputs, states: list[LivingState],
               tuning: LivingTuning, dt: float, tick: int, advance: bool) -> np.ndarray:
    """World joint matrices ``(C, N, 4, 4)`` of ``C`` creatures of one rig; advances their states by ``dt``.

    ``g`` holds what is read of the creatures (:class:`PoseInputs`),
    ``states`` their :class:`LivingState` in the same order (updated in
    place when ``advance``). ``dt`` is the tick (s) and ``tick`` the
    simulation's tick count (layered clips play from the tick they were
    layered at); ``advance`` False poses without moving the states.
    """
    out = solved_joint_matrices(rig, limb_names, g.rotation, g.position, g.joints, g.rest)
    C = len(out)
    layer_local, layer_w = _layer_locals(rig, states, dt, tick)
    step = dt if advance else 0.0
    procedural = out.copy()
    if not tuning.enabled:
        return _legs(rig, plan, _layered(rig, plan, out, layer_local, layer_w), procedural, states, layer_local)
    R = g.rotation
    up = R[:, :, 1]
    fresh = np.array([s.fresh for s in states])

    # Bob: the torso dips while legs swing.
    bob_goal = -tuning.bob_height * g.ride * (g.swing.mean(axis=1) if g.swing.shape[1] else 0.0)
    bob = np.array([s.bob for s in states])
    bob = np.where(fresh, bob_goal, ease(bob, bob_goal, tuning.bob_time_s, step))
    out[..., :3, 3][:, plan.rigid] += (bob[:, None] * up)[:, None, :]

    # Curvature of the path (rad/m), and the bend of each living joint along it.
    v_body = np.einsum("cji,cj->ci", R, g.velocity)
    speed = np.hypot(v_body[:, 0], v_body[:, 2])
    kappa = tuning.path_bend * g.yaw_rate / np.maximum(speed, tuning.bend_speed_floor * g.ride)
    max_bend = math.radians(tuning.max_bend_deg)
    bend = np.clip(kappa[:, None] * plan.bend_dz[None, :], -max_bend, max_bend)

    # Where the head looks: a target the game set, else ahead into the turn and toward the direction of travel.
    look = np.array([s.look for s in states])
    if len(plan.head):
        head_at = out[:, plan.head_joint][:, :3, 3]
        moving = speed > tuning.look_speed_floor * g.ride
        travel = np.where(moving, np.arctan2(v_body[:, 0], np.abs(v_body[:, 2])), 0.0) * tuning.travel_look
        goal = np.stack([travel + g.yaw_rate * tuning.head_lead_s, np.zeros(C)], -1)
        for c, s in enumerate(states):
            if s.target is not None:
                d = R[c].T @ (s.target - head_at[c])
                if np.hypot(d[0], d[2]) + abs(d[1]) > 1e-9:
                    goal[c] = (math.atan2(d[0], d[2]), math.atan2(d[1], math.hypot(d[0], d[2])))
        goal[:, 0] = np.clip(goal[:, 0], -math.radians(tuning.max_look_yaw_deg), math.radians(tuning.max_look_yaw_deg))
        goal[:, 1] = np.clip(goal[:, 1], -math.radians(tuning.max_look_pitch_deg), math.radians(tuning.max_look_pitch_deg))
        look = np.where(fresh[:, None], goal, ease(look, goal, tuning.look_time_s, step))
        frac = plan.head_share
        # Cumulative look rotation at each head-line joint, in body frame; each joint adds its share.
        Q = body_rotation(look[:, None, 0] * frac[None, :], look[:, None, 1] * frac[None, :], np.zeros((C, len(frac))))
        share_body = Q[:, 1:] @ np.swapaxes(Q[:, :-1], -1, -2)
        head_turn = R[:, None] @ share_body @ np.swapaxes(R, -1, -2)[:, None]

    tips = [s.tips for s in states]
    vels = [s.velocities for s in states]
    F = len(plan.follow)
    tip_state = np.stack(tips) if F else np.zeros((C, 0, 3))
    vel_state = np.stack(vels) if F else np.zeros((C, 0, 3))
    old_targets = np.stack([s.targets for s in states]) if F else np.zeros((C, 0, 3))
    new_tips, new_vels, new_targets = tip_state.copy(), vel_state.copy(), old_targets.copy()
    freq, zeta = tuning.follow_frequency_hz, tuning.follow_damping
    max_lag = math.radians(tuning.max_lag_deg)
    # Every living joint's turn about itself (world frame): along the path, then, on the head line, the look.
    turn = np.broadcast_to(np.eye(3), (C, rig.joint_count, 3, 3)).copy()
    living = np.flatnonzero(plan.living)
    turn[:, living] = axis_rotations(up[:, None, :], bend[:, living])
    if len(plan.head):
        turn[:, plan.head] = turn[:, plan.head] @ head_turn
    for level in plan.levels:
        parent = out[:, rig.parents[level]]
        base = parent @ rig.local_bind[level][None]
        live = plan.living[level]
        if live.any():
            base[:, live, :3, :3] = turn[:, level[live]] @ base[:, live, :3, :3]
        if layer_local is not None:
            w = layer_w[:, level]
            if np.any(w > 0):
                local = np.swapaxes(parent[..., :3, :3], -1, -2) @ base[..., :3, :3]
                base[..., :3, :3] = parent[..., :3, :3] @ slerp_rotations(local, layer_local[:, level, :3, :3], w)
        fs = plan.follow_slot[level]
        lagging = fs >= 0
        if lagging.any():
            slots = fs[lagging]
            R_t = base[:, lagging, :3, :3]
            anchor = base[..., :3, 3][:, lagging]
            rigid_dir = np.einsum("cfij,fj->cfi", R_t, plan.bone[level[lagging]])
            target = anchor + rigid_dir
            x = np.where(fresh[:, None, None], target, tip_state[:, slots])
            vv = np.where(fresh[:, None, None], 0.0, vel_state[:, slots])
            before = np.where(fresh[:, None, None], target, old_targets[:, slots])
            moving = (target - before) / step if step > 0 else np.zeros_like(target)
            x, vv = lag_tip(anchor, x, vv, target, freq, zeta, max_lag, step, moving)
            new_tips[:, slots], new_vels[:, slots], new_targets[:, slots] = x, vv, target
            lagged = align_rotations(rigid_dir, x - anchor) @ R_t
            if layer_local is not None:
                # A clip at full weight poses its bones exactly; the springs only soften lighter layers.
                lagged = slerp_rotations(lagged, R_t, layer_w[:, level[lagging]])
            base[:, lagging, :3, :3] = lagged
        out[:, level] = base

    if advance or fresh.any():
        for c, s in enumerate(states):
            if advance or s.fresh:
                s.look = look[c].copy()
                s.bob = float(bob[c])
                s.tips, s.velocities, s.targets = new_tips[c].copy(), new_vels[c].copy(), new_targets[c].copy()
                s.fresh = False
    return _legs(rig, plan, out, procedural, states, layer_local)


def _layered(rig: Rig, plan: BodyPlan, out: np.ndarray, layer_local: np.ndarray | None, layer_w: np.ndarray) -> np.ndarray:
    """The layered clip alone over the rigid body (the living body switched off)."""
    if layer_local is None:
        return out
    for level in plan.levels:
        parent = out[:, rig.parents[level]]
        base = parent @ rig.local_bind[level][None]
        local = np.swapaxes(parent[..., :3, :3], -1, -2) @ base[..., :3, :3]
        base[..., :3, :3] = parent[..., :3, :3] @ slerp_rotations(local, layer_local[:, level, :3, :3], layer_w[:, level])
        out[:, level] = base
    return out


def _layer_locals(rig: Rig, states: list[LivingState], dt: float, tick: int) -> tuple[np.ndarray | None, np.ndarray]:
    """Each creature's layered clip as joint-to-parent matrices ``(C, N, 4, 4)`` and per-joint weights ``(C, N)``."""
    C, N = len(states), rig.joint_count
    weights = np.zeros((C, N))
    if all(s.layer is None for s in states):
        return None, weights
    local = np.tile(rig.local_bind, (C, 1, 1, 1))
    for c, s in enumerate(states):
        if s.layer is not None:
            local[c] = _clip_local(rig, s.layer.animation, (tick - s.layer.start_tick) * dt)
            weights[c] = np.where(s.layer.bones, s.layer.weight, 0.0)
    return local, weights


def _clip_local(rig: Rig, animation: RigAnimation, t: float) -> np.ndarray:
    """The clip's joint-to-parent matrices ``(N, 4, 4)`` at time ``t``, translations kept at the bind's (bone lengths)."""
    mats = animation.sample(np.array([t]))[0]
    parents = rig.parents
    local = rig.local_bind.copy()
    # A joint keyed to zero scale (a file hiding a part) has no frame to be relative to: it keeps its bind.
    ok = (parents >= 0) & (np.abs(np.linalg.det(mats[np.maximum(parents, 0), :3, :3])) > 1e-12)
    ok &= np.all(np.isfinite(mats), axis=(1, 2))
    local[ok] = np.linalg.inv(mats[parents[ok]]) @ mats[ok]
    local[:, :3, 3] = rig.local_bind[:, :3, 3]
    return local


def _legs(rig: Rig, plan: BodyPlan, out: np.ndarray, procedural: np.ndarray, states: list[LivingState],
          layer_local: np.ndarray | None) -> np.ndarray:
    """Legs placed from IK, or handed (partly) to the layered clip by their IK weight; toes re-hung on their legs."""
    C = len(states)
    ik_w = np.ones((C, rig.joint_count))
    legs = plan.leg_limb >= 0
    for c, s in enumerate(states):
        if s.layer is not None and s.ik_weight is not None:
            ik_w[c, legs] = s.ik_weight[plan.leg_limb[legs]]
    blending = layer_local is not None and bool(np.any(ik_w < 1.0))
    for level, is_leg in plan.leg_levels:
        parent = out[:, rig.parents[level]]
        placed = parent @ rig.local_bind[level][None]
        if is_leg.any():
            k = level[is_leg]
            placed[:, is_leg] = procedural[:, k]
            if blending:
                w = ik_w[:, k]
                pk = rig.parents[k]
                # A leg's root hangs from the torso as posed; its lower bones from their procedural parents.
                hip = plan.leg_limb[pk] < 0
                proc_parent = np.where(hip[None, :, None, None], out[:, pk], procedural[:, pk])
                proc_local = np.linalg.inv(proc_parent) @ procedural[:, k]
                clip_local = layer_local[:, k]
                mixed = np.zeros_like(proc_local)
                mixed[..., :3, :3] = slerp_rotations(clip_local[..., :3, :3], proc_local[..., :3, :3], w)
                mixed[..., :3, 3] = clip_local[..., :3, 3] + (proc_local[..., :3, 3] - clip_local[..., :3, 3]) * w[..., None]
                mixed[..., 3, 3] = 1.0
                placed[:, is_leg] = np.where((w >= 1.0)[..., None, None], procedural[:, k], parent[:, is_leg] @ mixed)
        out[:, level] = placed
    return out
