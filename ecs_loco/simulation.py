"""The headless facade: a world of walking creatures you can step, drive and measure.

::

    from ecs_loco import Simulation, Terrain
    sim = Simulation(Terrain.hills(60, amplitude=1.0, wavelength=12, seed=1))
    spider = sim.spawn("spider", x=0, z=0)
    sim.drive(spider, forward=1.0)
    sim.run(seconds=5)
    print(sim.metrics(spider))

Each Simulation owns its own esper world (switched in for every call and
switched back after), with the locomotion systems installed in their order.
Time advances only in whole fixed ticks of ``dt``: the same seed and the same
calls give bit-identical states.
"""

from __future__ import annotations

import itertools
import math
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Iterator

import esper
import numpy as np

from components import (
    Body,
    KeyframeAnimation,
    Limb,
    MovementIntent,
    TipConstraint,
    Target,
    Transform,
    Weight,
)
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import BODY_PARAMS, CreatureSpec, reference_creature
from ecs_loco.metrics import MetricsRecorder
from ecs_loco.setup import SpawnedCreature, _finite, spawn_creature
from systems.keyframe_playback import pose_at
from systems.order import install
from systems.resources import LocomotionWorld

_world_ids = itertools.count()

#: Parameters ``set_params`` accepts besides the Body fields.
EXTRA_PARAMS = ("step_size_scale", "body_weight", "limb_weight")


@dataclass(frozen=True)
class Pose:
    """A creature's drawn pose after the last tick (copies; world frame, metres).

    ``body_position`` (3,) and ``body_rotation`` (3, 3) of the head section;
    ``tips``, ``targets`` ``(L, 3)`` and ``planted`` ``(L,)`` in spec limb
    order; ``joints``: one ``(J_i, 3)`` array per limb, hip first;
    ``sections``: ``(S, 3)`` positions and ``section_rotations`` ``(S, 3, 3)``.
    """

    body_position: np.ndarray
    body_rotation: np.ndarray
    tips: np.ndarray
    targets: np.ndarray
    planted: np.ndarray
    joints: tuple[np.ndarray, ...]
    sections: np.ndarray
    section_rotations: np.ndarray

    def __getitem__(self, key: str) -> Any:
        return getattr(self, key)


@dataclass(frozen=True)
class LimbInfo:
    name: str
    side: str
    opposite: int
    bone_count: int


@dataclass(slots=True, eq=False)
class _Animated:
    spec: CreatureSpec
    entity: int
    clip: Any


class Simulation:
    """A headless world of procedural (and keyframe baseline) creatures.

    Parameters
    ----------
    terrain:
        A :class:`Terrain`.
    dt:
        Fixed tick in seconds, > 0 (default 1/60).
    seed:
        Seeds the world's only randomness (starting-pattern jitter).
    record_metrics:
        Accumulate :meth:`metrics` every tick (default True; benchmarks turn it off).

    Raises TypeError for a terrain that is not a Terrain, ValueError for a bad dt.
    """

    def __init__(self, terrain: Terrain, dt: float = 1.0 / 60.0, seed: int = 0, record_metrics: bool = True) -> None:
        if not isinstance(terrain, Terrain):
            raise TypeError(f"terrain must be an ecs_loco.Terrain, got {type(terrain).__name__}")
        self.world = LocomotionWorld(terrain, dt=dt, seed=seed)
        self._name = f"ecs_loco.simulation.{next(_world_ids)}"
        self._creatures: dict[int, SpawnedCreature] = {}
        self._animated: dict[int, _Animated] = {}
        self._base_step: dict[int, float] = {}
        self._clip_cache: dict[tuple[str, str], Any] = {}
        self._specs: dict[Any, Any] = {}
        self.record_metrics = bool(record_metrics)
        self._metrics = MetricsRecorder(self.world)
        with self._active():
            self.systems = install(self.world)

    # ------------------------------------------------------------------ plumbing

    @contextmanager
    def _active(self) -> Iterator[None]:
        previous = esper.current_world
        esper.switch_world(self._name)
        try:
            yield
        finally:
            esper.switch_world(previous)

    def close(self) -> None:
        """Delete this simulation's esper world."""
        if self._name in esper.list_worlds() and esper.current_world != self._name:
            esper.delete_world(self._name)

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass

    @property
    def terrain(self) -> Terrain:
        return self.world.terrain

    @property
    def dt(self) -> float:
        return self.world.dt

    @property
    def tick(self) -> int:
        return self.world.tick

    @property
    def time(self) -> float:
        return self.world.tick * self.world.dt

    def _creature(self, body: int) -> SpawnedCreature:
        if isinstance(body, bool) or not isinstance(body, (int, np.integer)):
            raise TypeError(f"body must be a creature id returned by spawn, got {body!r}")
        try:
            return self._creatures[int(body)]
        except KeyError:
            raise ValueError(
                f"body {body!r} is not a live procedural creature of this Simulation "
                f"(despawned, animated, or from another Simulation)"
            ) from None

    def _spec(self, creature: str | CreatureSpec) -> CreatureSpec:
        """A validated spec; reference creatures are built once per Simulation."""
        if isinstance(creature, CreatureSpec):
            key = id(creature)
            cached = self._specs.get(key)
            if cached is None or cached[0] is not creature:
                cached = (creature, creature.validated())
                self._specs[key] = cached
            return cached[1]
        if isinstance(creature, str) and creature in self._specs:
            return self._specs[creature]
        spec = reference_creature(creature)
        self._specs[creature] = spec
        return spec

    # ------------------------------------------------------------------ creatures

    def spawn(self, creature: str | CreatureSpec, x: float = 0.0, z: float = 0.0, heading_deg: float = 0.0) -> int:
        """Add a procedural creature standing on the ground at (x, z); returns its id.

        ``creature`` is a reference creature name (``"spider"``,
        ``"mech_spider"``, ``"alien_crab"``, ``"centipede"``) or a
        :class:`CreatureSpec`. The id is the head body's entity. Raises
        ValueError for an unknown name, a bad spec, non-finite coordinates or
        a place outside the terrain.
        """
        spec = self._spec(creature)
        with self._active():
            made = spawn_creature(spec, self.terrain, x, z, heading_deg, rng=self.world.rng)
        self._creatures[made.head] = made
        self._base_step[made.head] = float(spec.params.get("step_size", 1.0))
        self._metrics.add(made.head, made.bodies, made.limbs)
        return made.head

    def despawn(self, body: int) -> None:
        """Remove a creature (procedural or animated). ValueError if it is not live here."""
        if isinstance(body, (int, np.integer)) and not isinstance(body, bool) and int(body) in self._animated:
            a = self._animated.pop(int(body))
            with self._active():
                esper.delete_entity(a.entity, immediate=True)
            return
        made = self._creature(body)
        with self._active():
            for e in made.limbs + made.bodies:
                esper.delete_entity(e, immediate=True)
        del self._creatures[made.head]
        self._metrics.remove(made.head)

    def creatures(self) -> list[int]:
        """Ids of the live procedural creatures, in spawn order."""
        return list(self._creatures)

    def drive(self, body: int, forward: float = 0.0, strafe: float = 0.0, turn: float = 0.0, sprint: bool = False) -> None:
        """Set a creature's movement intent, held until changed.

        ``forward``, ``strafe`` (+ to its right), ``turn`` (+ to its right) in
        [-1, 1]; ``sprint`` bool. ValueError/TypeError naming the argument for
        non-finite, out-of-range or wrongly typed values; nothing changes then.
        """
        made = self._creature(body)
        values = {}
        for name, v in (("forward", forward), ("strafe", strafe), ("turn", turn)):
            if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
                raise TypeError(f"{name} must be a number in [-1, 1], got {v!r}")
            if not math.isfinite(float(v)) or not -1.0 <= float(v) <= 1.0:
                raise ValueError(f"{name} must be finite and in [-1, 1], got {v!r}")
            values[name] = float(v)
        if not isinstance(sprint, (bool, np.bool_)):
            raise TypeError(f"sprint must be a bool, got {sprint!r}")
        with self._active():
            intent = esper.component_for_entity(made.head, MovementIntent)
        intent.forward, intent.strafe, intent.turn, intent.sprint = (
            values["forward"],
            values["strafe"],
            values["turn"],
            bool(sprint),
        )

    def set_params(self, body: int, **params: float) -> None:
        """Change a creature's parameters at run time (validated, all or nothing).

        Accepts every :class:`components.Body` parameter (``step_size``,
        ``step_height``, ``movement_speed``, ...), ``step_size_scale`` (times
        the spec's step size), ``body_weight`` and ``limb_weight`` (every
        limb) in [0, 10]. Raises ValueError naming an unknown parameter or a
        bad value; then nothing changes.
        """
        made = self._creature(body)
        for k in params:
            if k not in BODY_PARAMS and k not in EXTRA_PARAMS:
                raise ValueError(f"unknown parameter {k!r}; known: {', '.join(BODY_PARAMS + EXTRA_PARAMS)}")
        body_params = {k: v for k, v in params.items() if k in BODY_PARAMS}
        if "step_size_scale" in params:
            s = params["step_size_scale"]
            if isinstance(s, bool) or not isinstance(s, (int, float)) or not math.isfinite(s) or s <= 0:
                raise ValueError(f"step_size_scale must be a finite number > 0, got {s!r}")
            body_params["step_size"] = self._base_step[made.head] * float(s)
        with self._active():
            comps = [(esper.component_for_entity(b, Body), esper.component_for_entity(b, Weight)) for b in made.bodies]
            limb_weights = [esper.component_for_entity(e, Weight) for e in made.limbs]
        # Validate everything first (Field.coerce raises naming the field), then write.
        for k, v in body_params.items():
            Body._fields[k].coerce(v)
        for k in ("body_weight", "limb_weight"):
            if k in params:
                Weight._fields["value"].coerce(params[k])
        for b, wgt in comps:
            for k, v in body_params.items():
                setattr(b, k, v)
            if "body_weight" in params:
                wgt.value = params["body_weight"]
        if "limb_weight" in params:
            for lw in limb_weights:
                lw.value = params["limb_weight"]

    def params(self, body: int) -> dict[str, float]:
        """The creature's current parameters (head section) and weights."""
        made = self._creature(body)
        with self._active():
            b = esper.component_for_entity(made.head, Body)
            wb = esper.component_for_entity(made.head, Weight).value
        out = {k: getattr(b, k) for k in BODY_PARAMS}
        out["body_weight"] = wb
        return out

    def add_component(self, entity: int, component) -> None:
        """Attach your own component (say a :class:`components.Colliders`) to an entity of this world."""
        with self._active():
            esper.add_component(int(entity), component)

    def add_system(self, system, priority: int) -> None:
        """Add your own esper Processor to this simulation's world at ``priority``.

        Use :func:`systems.priority_between` to place it between two of ours.
        Raises TypeError for a non-Processor or a non-integer priority.
        """
        if not isinstance(system, esper.Processor):
            raise TypeError(f"system must be an esper.Processor, got {type(system).__name__}")
        if isinstance(priority, bool) or not isinstance(priority, (int, np.integer)):
            raise TypeError(f"priority must be an int, got {priority!r}")
        with self._active():
            esper.add_processor(system, priority=int(priority))

    # ------------------------------------------------------------------ time

    def step(self, n: int = 1) -> None:
        """Advance ``n`` fixed ticks (n >= 0)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f"n must be a whole number of ticks >= 0, got {n!r}")
        with self._active():
            for _ in range(int(n)):
                esper.process()
                if self.record_metrics:
                    self._metrics.record()

    def run(self, seconds: float) -> None:
        """Advance ``round(seconds / dt)`` ticks. ValueError for negative or non-finite seconds."""
        if isinstance(seconds, bool) or not isinstance(seconds, (int, float, np.integer, np.floating)):
            raise TypeError(f"seconds must be a number, got {seconds!r}")
        if not math.isfinite(seconds) or seconds < 0:
            raise ValueError(f"seconds must be finite and >= 0, got {seconds!r}")
        self.step(int(round(seconds / self.dt)))

    # ------------------------------------------------------------------ reading

    def _sync(self) -> None:
        with self._active():
            self.world.sync()

    def pose(self, body: int) -> Pose:
        """The creature's drawn pose after the last tick (see :class:`Pose`)."""
        made = self._creature(body)
        self._sync()
        w = self.world
        rows = np.array([w.limb_row[e] for e in made.limbs])
        brows = np.array([w.body_row[b] for b in made.bodies])
        T = w.body[Transform]
        joints = tuple(w.joints[r, : w.joint_count[r]].copy() for r in rows)
        return Pose(
            body_position=T.position[brows[0]].copy(),
            body_rotation=T.rotation[brows[0]].copy(),
            tips=w.limb[Limb].tip[rows].copy(),
            targets=w.limb[Target].position[rows].copy(),
            planted=w.limb[TipConstraint].planted[rows].copy(),
            joints=joints,
            sections=T.position[brows].copy(),
            section_rotations=T.rotation[brows].copy(),
        )

    def limbs(self, body: int) -> list[LimbInfo]:
        """Per limb, in spec order: name, side, index of its opposite, bone count."""
        made = self._creature(body)
        index = {e: i for i, e in enumerate(made.limbs)}
        with self._active():
            objs = [esper.component_for_entity(e, Limb) for e in made.limbs]
        return [LimbInfo(l.name, l.side, index.get(l.opposite, -1), l.bone_count) for l in objs]

    def spec(self, body: int) -> CreatureSpec:
        if isinstance(body, (int, np.integer)) and int(body) in self._animated:
            return self._animated[int(body)].spec
        return self._creature(body).spec

    def metrics(self, body: int) -> dict[str, float]:
        """Realism metrics of a creature since it spawned (see :mod:`ecs_loco.metrics`)."""
        made = self._creature(body)
        return self._metrics.result(made.head)

    # ------------------------------------------------------------------ baseline

    def clip(self, creature: str | CreatureSpec, clip: str = "walk"):
        """The keyframe clip for a creature: from its spec, or baked from the procedural walk."""
        spec = self._spec(creature)
        if clip in spec.clips:
            return spec.clips[clip]
        key = (spec.name, clip)
        if key not in self._clip_cache:
            from ecs_loco.bake import bake_clip

            self._clip_cache[key] = bake_clip(spec, clip, dt=self.dt)
        return self._clip_cache[key]

    def spawn_animated(
        self, creature: str | CreatureSpec, clip: str = "walk", x: float = 0.0, z: float = 0.0, heading_deg: float = 0.0
    ) -> int:
        """Add a keyframe-animated baseline creature playing ``clip``; returns its entity.

        Reference creatures get ``"walk"`` and ``"idle"`` clips baked from the
        procedural system on flat ground (once per Simulation). ValueError for
        an unknown clip or a place outside the terrain.
        """
        spec = self._spec(creature)
        if clip not in ("walk", "idle") and clip not in spec.clips:
            raise ValueError(f"unknown clip {clip!r} for {spec.name!r}; have: walk, idle, {', '.join(spec.clips)}")
        x, z, heading_deg = _finite("x", x), _finite("z", z), _finite("heading_deg", heading_deg)
        g, hit = self.terrain.ground_at(np.array([x]), np.array([z]))
        if not hit[0]:
            raise ValueError(f"spawn_animated at x={x}, z={z} is outside the terrain {self.terrain.bounds}")
        c = self.clip(spec, clip)
        yaw = math.radians(heading_deg)
        anim = KeyframeAnimation(c, origin=(x, float(g[0]), z))
        pos, joints = pose_at(c, np.zeros(1), np.array([[x, float(g[0]), z]]), np.array([yaw]), self.terrain)
        anim.pose = joints[0]
        with self._active():
            e = esper.create_entity(anim, Transform(pos[0], yaw=yaw))
        self._animated[e] = _Animated(spec, e, c)
        return e

    def animated_pose(self, entity: int) -> dict[str, np.ndarray]:
        """World joints ``(L, J, 3)`` and root ``position`` of a baseline creature."""
        if int(entity) not in self._animated:
            raise ValueError(f"entity {entity!r} is not a live animated creature of this Simulation")
        self._sync()
        with self._active():
            anim = esper.component_for_entity(int(entity), KeyframeAnimation)
            T = esper.component_for_entity(int(entity), Transform)
        return {"joints": np.array(anim.pose), "position": np.array(T.position), "time": anim.time}
