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

The work is done by topic: which joints do what (:mod:`ecs_loco.rig_plan`),
the state kept between ticks (:mod:`ecs_loco.rig_state`) and one tick's pose
of a group of creatures (:mod:`ecs_loco.rig_posing`); this module holds the
processor and gathers their public names.
"""

from __future__ import annotations

import math
import weakref
from typing import TYPE_CHECKING, Any

import esper
import numpy as np
import numpy.typing as npt

from ecs_loco.components import Body, KeyframeAnimation, TipConstraint, Transform
from ecs_loco.components.body import Motion
from ecs_loco.core.clip import Clip
from ecs_loco.creatures import limb_index
from ecs_loco.gltf.rig import Rig, RigAnimation, clip_joint_matrices, solved_joint_matrices
from ecs_loco.rig_plan import BodyPlan
from ecs_loco.rig_posing import PoseInputs, pose_group
from ecs_loco.rig_state import Layer, LivingState
from ecs_loco.systems.footsteps import Footsteps
from ecs_loco.systems.ik import IK
from ecs_loco.systems.order import priority_between

if TYPE_CHECKING:
    from collections.abc import Sequence

    from ecs_loco.simulation import Simulation

__all__ = ["LIVING_PRIORITY", "BodyPlan", "Layer", "LivingBodies", "LivingState", "PoseInputs", "pose_group"]

#: Runs after IK (the pose it dresses is final) and before Footsteps.
LIVING_PRIORITY = priority_between(IK, Footsteps)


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