"""The whole skeleton of an imported rig, posed every tick: legs from IK, the rest of the body alive.

:meth:`Simulation.bone_matrices <ecs_loco.Simulation.bone_matrices>` and
:meth:`~ecs_loco.Simulation.skinning_matrices` read what this module poses.
A creature spawned from :func:`ecs_loco.load_gltf` carries a
:class:`~ecs_loco.gltf.rig.Rig`; its joints fall into four groups, found once
per rig (:class:`BodyPlan`):

- **legs**: the joints set-up mapped to limbs, placed on their solved joints
  (:func:`~ecs_loco.gltf.rig.solved_joint_matrices`), and what hangs below them
  (toes) riding on them;
- **torso**: the body bone, its ancestors, and every joint between it and a
  leg's root. It carries the hips the solver plants from, so it stays rigid with
  the body; it only dips a little while legs swing (the bob);
- **head line**: the chain reaching furthest forward beyond the front hips
  (neck and head). It bends along the path, turns ahead into turns, toward the
  direction of travel, or toward a point the game sets (:meth:`LivingBodies.look_at`),
  eased, within limits;
- **trailing bones**: every other joint (tails, abdomens, antennae, jaws, ears).
  They bend along the path and trail on damped springs (:func:`~ecs_loco.core.secondary.lag_tip`),
  so they swing when the body turns or lurches and settle when it holds still.

On top, a game may layer one of the file's clips on chosen bones
(:meth:`LivingBodies.layer_clip`) and hand legs between the clip and the
procedural pose with a per-limb IK weight (:meth:`LivingBodies.set_ik_weight`).
All of it is drawing only: nothing here feeds back into locomotion (``Simulation.pose``,
the metrics, the feet are the same with or without it). Parameters:
:class:`ecs_loco.systems.tuning.LivingTuning` (``Tuning.living``).

Why a processor after IK, owned by the facade: springs integrate over every
tick whether or not the game reads the matrices that tick, so the result is the
same however often a game draws; it runs after IK so it dresses the tick's final
pose; and it lives above the systems because it needs the rig, which only the
glTF layer knows. It is installed the first time any of these calls is made
and, from then on, poses every imported creature of the simulation each tick
(the living body starts settled). Its state (springs, head, look target,
layered clip, IK weights and their ramps) is part of snapshots
(:func:`ecs_loco.codecs.living_data`): a restored simulation poses its bodies
on exactly as the uninterrupted one does.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import esper
import numpy as np
import numpy.typing as npt

from ecs_loco.components import Body, KeyframeAnimation, TipConstraint, Transform
from ecs_loco.components.body import Motion
from ecs_loco.core.clip import Clip
from ecs_loco.core.frames import body_rotation
from ecs_loco.core.rotations import slerp_rotations
from ecs_loco.core.secondary import align_rotations, axis_rotations, ease, lag_tip
from ecs_loco.creatures import limb_index
from ecs_loco.gltf.rig import Rig, RigAnimation, clip_joint_matrices, solved_joint_matrices
from ecs_loco.systems.footsteps import Footsteps
from ecs_loco.systems.ik import IK
from ecs_loco.systems.order import priority_between
from ecs_loco.systems.tuning import LivingTuning

if TYPE_CHECKING:
    from collections.abc import Sequence

    from ecs_loco.simulation import Simulation

__all__ = ["LIVING_PRIORITY", "BodyPlan", "Layer", "LivingBodies", "LivingState", "PoseInputs", "pose_group"]

#: Runs after IK (the pose it dresses is final) and before Footsteps.
LIVING_PRIORITY = priority_between(IK, Footsteps)


class BodyPlan:
    """Which joints of a rig do what, for limbs in a given order (see the module docstring).

    ``posed`` joints (the body's descendants that are neither legs nor under
    legs) are placed from their parents, level by level (``levels``);
    ``living`` marks the head line and trailing bones among them; ``head``
    ``(H,)`` the head line root first; ``follow`` ``(F,)`` the trailing bones
    (each with ``bone`` ``(F, 3)``, its bone vector in its own frame);
    ``bend_dz`` ``(N,)`` each joint's bone length along the body's forward
    axis in bind pose (m), which sets how far it bends along a curved path;
    ``leg_levels`` the legs and what hangs below them, by depth.
    """

    def __init__(self, rig: Rig, limb_names: tuple[str, ...]) -> None:
        N = rig.joint_count
        parents = rig.parents
        plan = rig.plan(limb_names)
        is_leg = np.zeros(N, bool)
        is_leg[plan.leg_joint] = True
        self.leg_limb = np.full(N, -1, np.int64)
        self.leg_limb[plan.leg_joint] = plan.leg_limb
        ancestors = [self._ancestors(parents, j) for j in range(N)]
        depth = np.array([len(a) for a in ancestors], np.int64)
        under_leg = np.array([not is_leg[j] and any(is_leg[a] for a in ancestors[j]) for j in range(N)])
        body = rig.body_joint
        below_body = np.array([body in ancestors[j] for j in range(N)])
        torso = np.zeros(N, bool)
        torso[body] = True
        torso[ancestors[body]] = True
        roots = [int(m[0]) for m in (rig.limb_joints[n] for n in limb_names) if len(m) and m[0] >= 0]
        for r in roots:
            for a in ancestors[r]:
                if a == body:
                    break
                torso[a] = True
        posed = below_body & ~is_leg & ~under_leg
        living = posed & ~torso
        self.rigid = ~is_leg & ~under_leg
        self.posed = posed
        self.living = living
        self.layerable = posed.copy()
        children = [[c for c in range(N) if parents[c] == j] for j in range(N)]

        # Bone vector of each joint in its own frame: toward its (deepest-reaching) child, or for a
        # leaf the continuation of the bone that reaches it.
        sub_depth = np.zeros(N, np.int64)
        for j in np.argsort(-depth):
            if children[j]:
                sub_depth[j] = 1 + max(sub_depth[c] for c in children[j])
        bone = np.zeros((N, 3))
        for j in range(N):
            if children[j]:
                c = max(children[j], key=lambda k: sub_depth[k])
                bone[j] = rig.local_bind[c][:3, 3]
            elif parents[j] >= 0:
                t = rig.local_bind[j][:3, 3]
                bone[j] = np.linalg.solve(rig.local_bind[j][:3, :3], t)
        body_bone = np.einsum("nij,nj->ni", rig.bind[:, :3, :3], bone)
        self.bend_dz = np.where(living, body_bone[:, 2], 0.0)

        # The head line: the chain of living joints reaching furthest forward, if it reaches past the front hips.
        front = max((rig.bind[r, 2, 3] for r in roots), default=0.0)
        chain_roots = [j for j in range(N) if living[j] and not living[parents[j]]]
        head: list[int] = []
        best = front
        for r in chain_roots:
            members = [j for j in range(N) if living[j] and (j == r or r in ancestors[j])]
            tip = max(members, key=lambda j: rig.bind[j, 2, 3])
            if rig.bind[tip, 2, 3] > best + 1e-9:
                best = float(rig.bind[tip, 2, 3])
                line = [tip]
                while line[-1] != r:
                    line.append(int(parents[line[-1]]))
                line = line[::-1]
                # A leaf beside siblings at the end (a fang, a jaw) is an appendage of the head, not the head.
                if len(line) > 1 and not children[line[-1]] and len(children[line[-2]]) > 1:
                    line = line[:-1]
                head = line
        self.head = np.array(head, np.int64)
        # The look turns the line's joints in equal shares up to its last joint with a child (the head
        # itself); a leaf at the end (a nose, a jaw) rides on it.
        turning = [j for j in head if children[j]] or head[:1]
        self.head_joint = int(turning[-1]) if head else -1
        steps = np.cumsum([1.0 if j in turning else 0.0 for j in head]) if head else np.zeros(0)
        self.head_share = np.concatenate([[0.0], steps / max(len(turning), 1)])
        in_head = np.zeros(N, bool)
        in_head[self.head] = True
        self.follow = np.flatnonzero(living & ~in_head)
        self.follow_slot = np.full(N, -1, np.int64)
        self.follow_slot[self.follow] = np.arange(len(self.follow))
        self.bone = bone
        self.head_slot = np.full(N, -1, np.int64)
        self.head_slot[self.head] = np.arange(len(self.head))
        self.levels = [lv for d in range(int(depth.max(initial=0)) + 1) if len(lv := np.flatnonzero(posed & (depth == d)))]
        legs_and_below = is_leg | under_leg
        self.leg_levels = [
            (lv, is_leg[lv]) for d in range(int(depth.max(initial=0)) + 1)
            if len(lv := np.flatnonzero(legs_and_below & (depth == d)))
        ]

    @staticmethod
    def _ancestors(parents: np.ndarray, j: int) -> list[int]:
        out, p = [], int(parents[j])
        while p >= 0:
            out.append(p)
            p = int(parents[p])
        return out


@dataclass(slots=True, eq=False)
class Layer:
    """A clip layered over a creature: the rig animation, the bones it drives ``(N,)`` bool, its weight, start tick."""

    name: str
    animation: RigAnimation
    bones: np.ndarray
    weight: float
    start_tick: int


@dataclass(slots=True, eq=False)
class LivingState:
    """One creature's secondary-motion state (world frame, metres, seconds, radians)."""

    entity: int
    look: np.ndarray
    bob: float
    tips: np.ndarray
    velocities: np.ndarray
    targets: np.ndarray
    fresh: bool = True
    target: np.ndarray | None = None
    layer: Layer | None = None
    ik_weight: np.ndarray | None = None
    ik_goal: np.ndarray | None = None
    ik_rate: np.ndarray | None = None

    def copy(self, entity: int | None = None) -> LivingState:
        """A copy sharing nothing that changes (a layer's animation is shared: it is never changed), for ``entity``."""
        def opt(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a.copy()

        layer = self.layer
        if layer is not None:
            layer = Layer(layer.name, layer.animation, layer.bones.copy(), layer.weight, layer.start_tick)
        return LivingState(self.entity if entity is None else int(entity), self.look.copy(), self.bob,
                           self.tips.copy(), self.velocities.copy(), self.targets.copy(), self.fresh, opt(self.target),
                           layer, opt(self.ik_weight), opt(self.ik_goal), opt(self.ik_rate))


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


class LivingBodies(esper.Processor):
    """Poses every imported creature of one simulation each tick (see the module docstring).

    Made and installed by the :class:`~ecs_loco.Simulation` methods that use
    it; ``poses`` maps a creature id to ``(tick, (N, 4, 4) world matrices)``.
    """

    def __init__(self, sim: Simulation) -> None:
        self._sim = weakref.ref(sim)
        self.states: dict[int, LivingState] = {}
        self.poses: dict[int, tuple[int, np.ndarray]] = {}
        self._plans: dict[tuple[int, tuple[str, ...]], BodyPlan] = {}
        self._limb_names: dict[int, tuple[tuple[int, ...], tuple[str, ...]]] = {}

    def reset(self, states: dict[int, LivingState]) -> None:
        """Replace every creature's state with ``states`` (by creature id), as a restore does; cached poses go."""
        self.states = dict(states)
        self.poses.clear()
        self._plans.clear()
        self._limb_names.clear()

    # ------------------------------------------------------------------ the tick

    def process(self, *args: Any, **kwargs: Any) -> None:
        sim = self._sim()
        if sim is None:
            return
        sim.world.sync()
        live = [c for c in sim.creatures() if sim.spec(c).rig is not None]
        for gone in set(self.states) - set(live):
            del self.states[gone]
        for gone in set(self.poses) - set(live):
            del self.poses[gone]
        for gone in set(self._limb_names) - set(live):
            del self._limb_names[gone]
        dt = sim.world.dt
        for s in self.states.values():
            if s.ik_goal is not None:
                step = s.ik_rate * dt
                s.ik_weight = np.where(np.abs(s.ik_goal - s.ik_weight) <= step, s.ik_goal,
                                       s.ik_weight + np.sign(s.ik_goal - s.ik_weight) * step)
        self._pose(sim, live, advance=True)

    def _plan(self, rig: Rig, names: tuple[str, ...]) -> BodyPlan:
        key = (id(rig), names)
        if key not in self._plans:
            self._plans[key] = BodyPlan(rig, names)
        return self._plans[key]

    def _names(self, sim: Simulation, creature: int) -> tuple[str, ...]:
        """The creature's limb names in order (cached until its limbs change)."""
        limbs = sim.entities(creature)["limbs"]
        got = self._limb_names.get(creature)
        if got is None or got[0] != limbs:
            got = (limbs, tuple(l.name for l in sim.limbs(creature)))
            self._limb_names[creature] = got
        return got[1]

    def state(self, sim: Simulation, creature: int) -> LivingState:
        """The creature's state, made settled the first time (or when its id now names another creature)."""
        head = sim.entities(creature)["bodies"][0]
        rig = sim.spec(creature).rig
        names = self._names(sim, creature)
        plan = self._plan(rig, names)
        s = self.states.get(creature)
        if s is None or s.entity != head or len(s.tips) != len(plan.follow):
            F = len(plan.follow)
            s = LivingState(head, np.zeros(2), 0.0, np.zeros((F, 3)), np.zeros((F, 3)), np.zeros((F, 3)))
            self.states[creature] = s
        if s.ik_weight is None or len(s.ik_weight) != len(names):
            s.ik_weight, s.ik_goal, s.ik_rate = np.ones(len(names)), None, None
        return s

    def _pose(self, sim: Simulation, creatures: Sequence[int], advance: bool) -> None:
        w = sim.world
        groups: dict[tuple[int, tuple[str, ...]], list[int]] = {}
        for c in creatures:
            names = self._names(sim, c)
            groups.setdefault((id(sim.spec(c).rig), names), []).append(c)
        T, M, B = w.body[Transform], w.body[Motion], w.body[Body]
        TC = w.limb[TipConstraint]
        for (_, names), ids in groups.items():
            rig = sim.spec(ids[0]).rig
            plan = self._plan(rig, names)
            states = [self.state(sim, c) for c in ids]
            brows = np.array([w.body_row[sim.entities(c)["bodies"][0]] for c in ids], np.int64)
            lrows = np.array([[w.limb_row[e] for e in sim.entities(c)["limbs"]] for c in ids], np.int64).reshape(len(ids), -1)
            progress = np.clip(TC.progress[lrows], 0.0, 1.0)
            swing = np.where(TC.planted[lrows], 0.0, np.sin(np.pi * progress))
            g = PoseInputs(T.rotation[brows], T.position[brows], w.joints[lrows], w.rest_joints[lrows[0]],
                       M.velocity[brows], M.yaw_rate[brows], B.ride_height[brows], swing)
            mats = pose_group(rig, plan, names, g, states, w.tuning.living, w.dt, w.tick, advance)
            if not np.all(np.isfinite(mats)):
                # Never draw a broken pose: fall back to the bare procedural one and start the springs over.
                mats = solved_joint_matrices(rig, names, g.rotation, g.position, g.joints, g.rest)
                for s in states:
                    s.fresh = True
            for c, m in zip(ids, mats):
                self.poses[c] = (w.tick, m)

    # ------------------------------------------------------------------ what the facade asks

    def bone_matrices(self, sim: Simulation, creature: int) -> np.ndarray:
        """World matrices ``(N, 4, 4)`` of every joint of the creature's rig (see ``Simulation.bone_matrices``)."""
        if _is_animated(sim, creature):
            return _animated_matrices(sim, creature)
        _rig_of(sim, creature)
        sim.sync()
        got = self.poses.get(int(creature))
        if got is None or got[0] != sim.world.tick:
            self._pose(sim, [int(creature)], advance=False)
            got = self.poses[int(creature)]
        return got[1].copy()

    def invalidate(self, creature: int) -> None:
        self.poses.pop(int(creature), None)

    def look_at(self, sim: Simulation, creature: int, point: npt.ArrayLike | None) -> None:
        _rig_of(sim, creature)
        s = self.state(sim, creature)
        if point is None:
            s.target = None
        else:
            p = np.asarray(point, np.float64) if not isinstance(point, (str, bytes)) else np.zeros(0)
            if p.shape != (3,) or not np.all(np.isfinite(p)):
                raise ValueError(f"point must be a finite world point (x, y, z) or None, got {point!r}")
            s.target = p.copy()
        self.invalidate(creature)

    def layer_clip(self, sim: Simulation, creature: int, clip: str | Clip | RigAnimation | None,
                   bones: Sequence[str] | None = None, weight: float = 1.0) -> None:
        rig = _rig_of(sim, creature)
        s = self.state(sim, creature)
        if clip is None:
            s.layer = None
            self.invalidate(creature)
            return
        name, anim = _animation(rig, clip)
        weight = _unit("weight", weight)
        plan = self._plan(rig, self._names(sim, creature))
        if bones is None:
            mask = plan.layerable.copy()
        else:
            if isinstance(bones, str) or not all(isinstance(b, str) for b in bones):
                raise TypeError(f"bones must be a list of joint names or None, got {bones!r}")
            mask = np.zeros(rig.joint_count, bool)
            for b in bones:
                if b not in rig.names:
                    raise ValueError(f"bones: {b!r} is not a joint of the rig; joints: {', '.join(rig.names)}")
                j = rig.names.index(b)
                if plan.leg_limb[j] >= 0:
                    raise ValueError(
                        f"bones: {b!r} is a leg joint; hand a leg to the clip with set_ik_weight(creature, limb, 0)"
                    )
                if not plan.layerable[j]:
                    raise ValueError(
                        f"bones: {b!r} carries the body (the body bone or above it) or hangs from a leg; "
                        f"layerable joints: {', '.join(rig.names[k] for k in np.flatnonzero(plan.layerable))}"
                    )
                mask[j] = True
        # The same clip again (a game fading its weight) keeps playing where it is.
        same = s.layer is not None and s.layer.animation is anim
        s.layer = Layer(name, anim, mask, weight, s.layer.start_tick if same else sim.world.tick)
        self.invalidate(creature)

    def set_ik_weight(self, sim: Simulation, creature: int, limb: int | str, weight: float, seconds: float = 0.0) -> None:
        _rig_of(sim, creature)
        names = [l.name for l in sim.limbs(creature)]
        i = limb_index(names, limb)
        weight = _unit("weight", weight)
        if isinstance(seconds, bool) or not isinstance(seconds, (int, float, np.integer, np.floating)):
            raise TypeError(f"seconds must be a number >= 0, got {seconds!r}")
        if not math.isfinite(seconds) or seconds < 0:
            raise ValueError(f"seconds must be finite and >= 0, got {seconds!r}")
        s = self.state(sim, creature)
        if s.ik_goal is None:
            s.ik_goal, s.ik_rate = s.ik_weight.copy(), np.zeros(len(names))
        s.ik_goal[i] = weight
        if seconds == 0:
            s.ik_weight[i], s.ik_rate[i] = weight, 0.0
        else:
            s.ik_rate[i] = abs(weight - s.ik_weight[i]) / seconds
        self.invalidate(creature)

    def ik_weights(self, sim: Simulation, creature: int) -> np.ndarray:
        _rig_of(sim, creature)
        return self.state(sim, creature).ik_weight.copy()



def _rig_of(sim: Simulation, creature: int) -> Rig:
    """The rig of a live procedural creature; ValueError for one without (a reference creature)."""
    spec = sim.spec(creature)
    sim.entities(creature)  # TypeError/ValueError for an id that is no live procedural creature here
    if spec.rig is None:
        raise ValueError(
            f"creature {creature!r} ({spec.name!r}) has no rig: only creatures loaded with ecs_loco.load_gltf have bones"
        )
    return spec.rig


def _is_animated(sim: Simulation, creature: int) -> bool:
    try:
        sim.animated_rows([creature])
    except ValueError:
        return False
    return True


def _animated_matrices(sim: Simulation, creature: int) -> np.ndarray:
    """A keyframe creature playing one of its file's clips: the clip's own bone matrices, placed where it plays."""
    spec = sim.spec(creature)
    row = int(sim.animated_rows([creature])[0])
    w = sim.world
    with sim.esper_world():
        entity = int(w.animated_entities[row])
        name = esper.component_for_entity(entity, KeyframeAnimation).clip.name
    if spec.rig is None or name not in spec.rig.animations:
        raise ValueError(f"keyframe creature {creature!r} plays {name!r}, which is not one of its rig's own clips")
    A, T = w.animated[KeyframeAnimation], w.animated[Transform]
    return clip_joint_matrices(spec.rig, name, A.time[[row]], T.position[[row]], T.yaw[[row]])[0]


def _animation(rig: Rig, clip: str | Clip | RigAnimation) -> tuple[str, RigAnimation]:
    if isinstance(clip, RigAnimation):
        if clip.mats.ndim != 4 or clip.mats.shape[1:] != (rig.joint_count, 4, 4):
            raise ValueError(f"clip: a RigAnimation of {rig.joint_count} joints is needed, got mats {clip.mats.shape}")
        return "", clip
    if isinstance(clip, Clip):
        clip = clip.name
    if not isinstance(clip, str):
        raise TypeError(f"clip must be a clip name, a Clip, a RigAnimation or None, got {clip!r}")
    if clip not in rig.animations:
        raise ValueError(f"clip {clip!r} is not one of the rig's clips; it has {', '.join(rig.animations) or 'none'}")
    return clip, rig.animations[clip]


def _unit(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number in [0, 1], got {value!r}")
    if not math.isfinite(float(value)) or not 0.0 <= float(value) <= 1.0:
        raise ValueError(f"{name} must be finite and in [0, 1], got {value!r}")
    return float(value)
