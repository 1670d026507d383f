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
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager, suppress
from dataclasses import dataclass
from typing import Any, NamedTuple

import esper
import numpy as np
import numpy.typing as npt

from ecs_loco import snapshot as saves
from ecs_loco.bake import bake_clip
from ecs_loco.components import (
    Autopilot,
    Body,
    KeyframeAnimation,
    Limb,
    MovementIntent,
    Target,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco.core.clip import Clip
from ecs_loco.core.ground import Ground, require_ground
from ecs_loco.core.mesh.ground import TriangleGround
from ecs_loco.core.reach import max_fraction_in_annulus
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import BODY_PARAMS, CreatureSpec, limb_index, reference_creature
from ecs_loco.gltf.rig import RigAnimation
from ecs_loco.metrics import MetricsRecorder
from ecs_loco.recording import Recording
from ecs_loco.riding import Riding
from ecs_loco.rig_pose import LIVING_PRIORITY, LivingBodies
from ecs_loco.setup import AnimatedCreature, SpawnedCreature, _finite, spawn_creature
from ecs_loco.systems.autopilot import AutopilotSystem
from ecs_loco.systems.keyframe_playback import pose_at
from ecs_loco.systems.order import AUTOPILOT_PRIORITY, install, install_climbing
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.tuning import Tuning

_world_ids = itertools.count()
#: Creature ids are unique across every Simulation of the process (not esper entity ids,
#: which every world numbers from 1), so an id from another Simulation is refused.
_creature_ids = itertools.count(1)


def _new_creature_id() -> int:
    return next(_creature_ids)


def _reserve_creature_ids(upto: int) -> None:
    """Make every id handed out from now on larger than ``upto`` (after a restore)."""
    global _creature_ids
    nxt = next(_creature_ids)
    _creature_ids = itertools.count(max(nxt, int(upto) + 1))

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


class Footstep(NamedTuple):
    """One foot that touched down: what :meth:`Simulation.on_footstep` callbacks receive.

    ``creature`` is the creature id (from :meth:`Simulation.spawn`), ``limb``
    the limb's name, ``position`` the world point it landed on (metres),
    ``speed`` the body's ground speed (m/s), ``tick`` the tick it landed in
    (:attr:`Simulation.tick` right after that step) and ``material`` the
    material name of the surface it landed on (None where the ground names
    none: see :attr:`ecs_loco.Terrain.material`, :class:`ecs_loco.MeshGround`).
    """

    creature: int
    limb: str
    position: tuple[float, float, float]
    speed: float
    tick: int
    material: str | None = None


@dataclass(frozen=True)
class LimbInfo:
    name: str
    side: str
    opposite: int
    bone_count: int


class Simulation:
    """A headless world of procedural (and keyframe baseline) creatures.

    Parameters
    ----------
    terrain:
        The ground: a :class:`~ecs_loco.Terrain`, or any object implementing :class:`~ecs_loco.Ground`.
    dt:
        Fixed tick in seconds, > 0 (default 1/60).
    seed:
        Seeds the world's only randomness (starting-pattern jitter).
    record_metrics:
        Accumulate :meth:`metrics` every tick (default True; benchmarks turn it off).
    tuning:
        The :class:`~ecs_loco.Tuning` every system reads (default ``Tuning()``,
        today's defaults); change it later with :meth:`set_tuning`.

    Raises TypeError for a terrain that does not implement Ground (naming the missing
    methods) or a tuning that is not a Tuning, ValueError for a bad dt.
    """

    def __init__(
        self,
        terrain: Ground,
        dt: float = 1.0 / 60.0,
        seed: int = 0,
        record_metrics: bool = True,
        tuning: Tuning | None = None,
    ) -> None:
        require_ground("terrain", terrain)
        if not isinstance(record_metrics, (bool, np.bool_)):
            raise TypeError(f"record_metrics must be a bool, got {record_metrics!r}")
        self.world = LocomotionWorld(terrain, dt=dt, seed=seed, tuning=tuning)
        self._name = f"ecs_loco.simulation.{next(_world_ids)}"
        self._creatures: dict[int, SpawnedCreature] = {}
        self._riding = Riding()
        self._animated: dict[int, AnimatedCreature] = {}
        self._base_step: dict[int, float] = {}
        self._clip_cache: dict[tuple[str, str, Tuning], Any] = {}
        self._specs: dict[Any, Any] = {}
        self._gone: set[int] = set()
        self._log: list | None = None
        self._autopilot = None
        self.record_metrics = bool(record_metrics)
        self._entity_owner: dict[int, int] = {}
        self._metrics = MetricsRecorder(self.world)
        self._footstep_callbacks: list[Callable[[list[Footstep]], Any]] = []
        self._limb_names: dict[int, str] = {}

        # A plain function, held here (esper keeps weak references, and its remove_handler
        # cannot find a bound method again).
        def footstep_handler(batch) -> None:
            self._dispatch_footsteps(batch)

        self._footstep_handler = footstep_handler
        with self._active():
            self.systems = install(self.world)
            # Climbers walk walls and ceilings only on meshes: on a heightfield the climb path is not there at all.
            self._climb_path = install_climbing(self.world) if isinstance(terrain, TriangleGround) else []

    # ------------------------------------------------------------------ plumbing

    @contextmanager
    def _active(self) -> Iterator[None]:
        previous = esper.current_world
        esper.switch_world(self._name)
        try:
            yield
        finally:
            esper.switch_world(previous)

    @contextmanager
    def esper_world(self) -> Iterator[None]:
        """Make this simulation's esper world current inside a ``with`` block.

        For esper calls of your own on its entities: adding a game component,
        ``esper.set_handler``, queries. The previous world is current again after.
        """
        with self._active():
            yield

    def close(self) -> None:
        """Delete this simulation's esper world."""
        if self._name in esper.list_worlds() and esper.current_world != self._name:
            esper.delete_world(self._name)

    def __del__(self) -> None:
        # The interpreter may be shutting down (esper half torn down): nothing to clean then.
        with suppress(AttributeError, KeyError, TypeError):
            self.close()

    @property
    def terrain(self) -> Ground:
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

    @property
    def tuning(self) -> Tuning:
        """The :class:`~ecs_loco.Tuning` the systems run with (immutable; change it with :meth:`set_tuning`)."""
        return self.world.tuning

    def set_tuning(self, **sections: Any) -> None:
        """Change tuning sections, from the next tick on (validated, all or nothing).

        Each keyword names a section of :class:`~ecs_loco.Tuning` and gives a
        whole record of that section's type or a dict of the fields to change,
        e.g. ``sim.set_tuning(traversability={"trim": 0.9})``. Raises TypeError
        naming an unknown section or field or a value of the wrong type,
        ValueError naming a value out of range; then nothing changes.
        """
        self.world.tuning = self.world.tuning.replace(**sections)
        logged = {k: (dict(v) if isinstance(v, dict) else v.to_dict()) for k, v in sections.items()}
        self._record("set_tuning", (), logged)

    def _creature(self, body: int) -> SpawnedCreature:
        if isinstance(body, bool) or not isinstance(body, (int, np.integer)):
            raise TypeError(f"body must be a creature id returned by spawn, got {body!r}")
        try:
            return self._creatures[int(body)]
        except KeyError:
            if int(body) in self._gone:
                raise ValueError(
                    f"body {body!r} is not a live procedural creature of this Simulation: it was despawned"
                ) from None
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

    def spawn(self, creature: str | CreatureSpec, x: float = 0.0, z: float = 0.0, heading_deg: float = 0.0,
              y: float | None = None) -> int:
        """Add a procedural creature standing on the ground at (x, z); returns its id.

        Without ``y`` it stands on the highest walkable surface under (x, z);
        with ``y`` (m) on the surface nearest below that height (under a
        bridge, in a cave: see :func:`ecs_loco.setup.spawn_creature`).

        ``creature`` is a reference creature name (``"spider"``,
        ``"mech_spider"``, ``"alien_crab"``, ``"centipede"``) or a
        :class:`CreatureSpec`. The id is unique across Simulations (not an
        esper entity id; :meth:`entities` gives those). Raises ValueError for an unknown name, a bad spec, non-finite coordinates or
        a place outside the terrain.
        """
        spec = self._spec(creature)
        with self._active():
            made = spawn_creature(spec, self.terrain, x, z, heading_deg, rng=self.world.rng, y=y)
        cid = _new_creature_id()
        self._creatures[cid] = made
        self._base_step[cid] = float(spec.params.get("step_size", 1.0))
        self._metrics.add(cid, made.bodies, made.limbs)
        self._record("spawn", (creature, x, z, heading_deg) if y is None else (creature, x, z, heading_deg, y),
                     result=cid)
        return cid

    def despawn(self, body: int) -> None:
        """Remove a creature (procedural or animated). ValueError if it is not live here."""
        if isinstance(body, (int, np.integer)) and not isinstance(body, bool) and int(body) in self._animated:
            a = self._animated.pop(int(body))
            with self._active():
                esper.delete_entity(a.entity, immediate=True)
            self._gone.add(int(body))
            self._record("despawn", (int(body),))
            return
        made = self._creature(body)
        cid = int(body)
        with self._active():
            for e in made.limbs + made.bodies:
                esper.delete_entity(e, immediate=True)
        del self._creatures[cid]
        self._base_step.pop(cid, None)
        self._metrics.remove(cid)
        self._gone.add(cid)
        self._record("despawn", (cid,))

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
        self._record("drive", (int(body),), dict(values, sprint=bool(sprint)))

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
            body_params["step_size"] = self._base_step[int(body)] * float(s)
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
        self._record("set_params", (int(body),), dict(params))

    def params(self, body: int) -> dict[str, float]:
        """The creature's current parameters (head section) and weights."""
        made = self._creature(body)
        with self._active():
            b = esper.component_for_entity(made.head, Body)
            wb = esper.component_for_entity(made.head, Weight).value
        out = {k: getattr(b, k) for k in BODY_PARAMS}
        out["body_weight"] = wb
        return out

    def add_component(self, creature: int, component: object) -> None:
        """Attach your own component (say a :class:`components.Colliders`) to a creature.

        ``creature`` is an id from :meth:`spawn` (the component goes on its head
        body entity) or :meth:`spawn_animated` (on its keyframe entity); for other
        entities of this world use :meth:`esper_world` and esper directly.
        Raises TypeError/ValueError for an id that is no live creature here.
        """
        if isinstance(creature, (int, np.integer)) and not isinstance(creature, bool) and int(creature) in self._animated:
            entity = self._animated[int(creature)].entity
        else:
            entity = self._creature(creature).head
        with self._active():
            esper.add_component(entity, component)

    def add_system(self, system: esper.Processor, priority: int) -> None:
        """Add your own esper Processor to this simulation's world at ``priority``.

        Use :func:`ecs_loco.systems.priority_between` to place it between two of ours.
        Raises TypeError for a non-Processor or a non-integer priority.
        """
        if not isinstance(system, esper.Processor):
            raise TypeError(f"system must be an esper.Processor, got {type(system).__name__}")
        if isinstance(priority, bool) or not isinstance(priority, (int, np.integer)):
            raise TypeError(f"priority must be an int, got {priority!r}")
        with self._active():
            esper.add_processor(system, priority=int(priority))

    def on_footstep(self, callback: Callable[[list[Footstep]], Any]) -> None:
        """Call ``callback(footsteps)`` once per tick with landings, a list of :class:`Footstep`.

        Fed by the ``"footstep"`` event of :class:`ecs_loco.systems.footsteps.Footsteps`;
        ticks without a landing call nothing. The simulation holds the callback
        (strongly) until :meth:`off_footstep`; adding it twice calls it twice.
        TypeError when ``callback`` is not callable.
        """
        if not callable(callback):
            raise TypeError(f"callback must be callable, got {callback!r}")
        if not self._footstep_callbacks:
            with self._active():
                esper.set_handler("footstep", self._footstep_handler)
        self._footstep_callbacks.append(callback)

    def off_footstep(self, callback: Callable[[list[Footstep]], Any]) -> None:
        """Stop calling ``callback`` (once per :meth:`on_footstep` that added it).

        ValueError when it was not added.
        """
        if callback not in self._footstep_callbacks:
            raise ValueError(f"callback {callback!r} was not added with on_footstep")
        self._footstep_callbacks.remove(callback)
        if not self._footstep_callbacks:
            with self._active():
                esper.remove_handler("footstep", self._footstep_handler)

    def _dispatch_footsteps(self, batch) -> None:
        names = self._limb_names
        steps = []
        for e, p, v, m in zip(batch.limbs.tolist(), batch.positions.tolist(), batch.speeds.tolist(),
                              batch.materials.tolist()):
            if e not in names:
                names[e] = esper.component_for_entity(e, Limb).name
            steps.append(Footstep(self.creature_of(e), names[e], (p[0], p[1], p[2]), v, batch.tick, m))
        for cb in list(self._footstep_callbacks):
            cb(steps)

    # ------------------------------------------------------------------ time

    def step(self, n: int = 1) -> None:
        """Advance ``n`` fixed ticks (n >= 0)."""
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
            raise ValueError(f"n must be a whole number of ticks >= 0, got {n!r}")
        with self._active():
            for _ in range(int(n)):
                self._riding.carry(self.world, self.terrain, self._creatures, self._metrics)
                esper.process()
                self._riding.remember(self.world, self.terrain)
                if self.record_metrics:
                    self._metrics.record()
        self._record("step", (int(n),))

    def run(self, seconds: float) -> None:
        """Advance ``round(seconds / dt)`` ticks. ValueError for negative or non-finite seconds."""
        if isinstance(seconds, bool) or not isinstance(seconds, (int, float, np.integer, np.floating)):
            raise TypeError(f"seconds must be a number, got {seconds!r}")
        if not math.isfinite(seconds) or seconds < 0:
            raise ValueError(f"seconds must be finite and >= 0, got {seconds!r}")
        self.step(round(seconds / self.dt))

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
        self._creature(body)
        return self._metrics.result(int(body))

    # ------------------------------------------------------------------ baseline

    def clip(self, creature: str | CreatureSpec, clip: str = "walk") -> Clip:
        """The keyframe clip for a creature: from its spec, or baked from the procedural walk."""
        spec = self._spec(creature)
        if clip in spec.clips:
            return spec.clips[clip]
        key = (spec.name, clip, self.tuning)
        if key not in self._clip_cache:
            self._clip_cache[key] = bake_clip(spec, clip, dt=self.dt, tuning=self.tuning)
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
            raise ValueError(f"spawn_animated at x={x}, z={z} is outside the terrain {self.terrain.footprint()}")
        c = self.clip(spec, clip)
        yaw = math.radians(heading_deg)
        anim = KeyframeAnimation(c, origin=(x, float(g[0]), z))
        pos, joints = pose_at(c, np.zeros(1), np.array([[x, float(g[0]), z]]), np.array([yaw]), self.terrain)
        anim.pose = joints[0]
        with self._active():
            e = esper.create_entity(anim, Transform(pos[0], yaw=yaw))
        cid = _new_creature_id()
        self._animated[cid] = AnimatedCreature(spec, e, c)
        self._record("spawn_animated", (creature, clip, x, z, heading_deg), result=cid)
        return cid

    def animated_pose(self, entity: int) -> dict[str, np.ndarray]:
        """World joints ``(L, J, 3)`` and root ``position`` of a baseline creature."""
        if isinstance(entity, bool) or not isinstance(entity, (int, np.integer)):
            raise TypeError(f"entity must be an id returned by spawn_animated, got {entity!r}")
        if int(entity) not in self._animated:
            raise ValueError(f"entity {entity!r} is not a live animated creature of this Simulation")
        e = self._animated[int(entity)].entity
        self._sync()
        with self._active():
            anim = esper.component_for_entity(e, KeyframeAnimation)
            T = esper.component_for_entity(e, Transform)
        return {"joints": np.array(anim.pose), "position": np.array(T.position), "time": anim.time}

    # ------------------------------------------------------------------ imported rigs: the whole skeleton

    def _living_bodies(self) -> LivingBodies:
        """The processor that poses imported rigs, installed on first use (see :mod:`ecs_loco.rig_pose`)."""
        living = self.__dict__.get("_living")
        if living is None:
            living = self._living = LivingBodies(self)
            with self._active():
                esper.add_processor(living, priority=LIVING_PRIORITY)
        return living

    def bone_matrices(self, creature: int) -> np.ndarray:
        """World matrices ``(J, 4, 4)`` of every joint of an imported creature's rig, after the last tick.

        ``creature``: an id from :meth:`spawn` of a spec from :func:`ecs_loco.load_gltf`
        (or from :meth:`spawn_animated` playing one of the file's own clips).
        Rows follow ``spec.rig.names`` (the file's joints, all skins merged);
        each is a joint's frame in the world (metres, +Y up, right-handed;
        column vectors, translation in the last column): the file's own joint
        axes and orientation, scaled to metres and placed where the creature is.
        Legs are their IK solution; the rest of the body is alive (bent along
        the path, looking, trailing and bobbing; :mod:`ecs_loco.rig_pose`,
        ``Tuning.living``), with any clip layered by :meth:`layer_clip`.
        Raises TypeError/ValueError for an id that is no live creature here,
        ValueError for a creature without a rig (the reference creatures).
        """
        return self._living_bodies().bone_matrices(self, creature)

    def skinning_matrices(self, creature: int) -> np.ndarray:
        """The ``(J, 4, 4)`` matrices a linear-blend skinning shader wants: ``bone_matrices @ rig.inverse_bind``.

        They take a vertex of ``spec.rig.meshes`` (the rig's bind pose, body
        frame, metres) to the world: ``world = sum_i w_i M[j_i] @ (v, 1)``
        over the vertex's four joints ``j_i`` and weights ``w_i``. Upload them
        transposed for a column-major API (OpenGL). Raises as :meth:`bone_matrices`.
        """
        return self.bone_matrices(creature) @ self.spec(creature).rig.inverse_bind

    def look_at(self, creature: int, point: npt.ArrayLike | None) -> None:
        """Make an imported creature's head look at a world ``point`` (x, y, z), or where it heads (None).

        The head eases toward it within ``Tuning.living``'s yaw and pitch limits
        (a rig with no head reaching past its front hips has nothing to turn).
        Drawing only: the creature walks as before. ValueError for a
        non-finite point or a creature without a rig.
        """
        self._living_bodies().look_at(self, creature, point)
        self._record("look_at", (int(creature), None if point is None else np.asarray(point, np.float64).copy()))

    def layer_clip(self, creature: int, clip: str | Clip | RigAnimation | None, bones: Iterable[str] | None = None,
                   weight: float = 1.0) -> None:
        """Play one of the file's clips on an imported creature's bones that are not procedural legs.

        ``clip``: a name in ``spec.clips`` (the Fox's ``"Survey"``), that
        :class:`~ecs_loco.core.clip.Clip`, a :class:`~ecs_loco.gltf.rig.RigAnimation`
        of the rig, or None to remove the layer. It loops from this tick; calling
        again with the same clip (to fade its weight) keeps its playback time.
        ``bones``: joint names it drives (default: every joint below the body
        bone that is not a leg; legs are handed over with :meth:`set_ik_weight`).
        ``weight`` in [0, 1] blends those bones' rotations from the living pose
        (0) to the clip's (1); bone lengths are the rig's. One layer per creature;
        a new call replaces it. Drawing only. TypeError/ValueError naming a bad
        argument (an unknown clip or bone, a leg or body bone in ``bones``).
        """
        bones = None if bones is None else list(bones)
        self._living_bodies().layer_clip(self, creature, clip, bones, weight)
        # A Clip is played by its name; a RigAnimation is logged as it is (a recording holding one replays in
        # memory, and its archive refuses it with TypeError).
        logged = clip.name if isinstance(clip, Clip) else clip
        self._record("layer_clip", (int(creature), logged, None if bones is None else tuple(bones), float(weight)))

    def set_ik_weight(self, creature: int, limb: int | str, weight: float, seconds: float = 0.0) -> None:
        """Blend an imported creature's drawn leg between its layered clip (0) and its IK pose (1, the default).

        ``limb``: a name or an index into :meth:`limbs`; the weight moves
        there linearly over ``seconds`` (0: at once), so a game hands a leg to
        an attack clip and takes it back smoothly. It blends each leg bone's
        rotation relative to its parent (lengths kept); without a layered clip
        the leg stays procedural. Drawing only: the leg keeps stepping underneath.
        ValueError/TypeError naming a bad argument.
        """
        self._living_bodies().set_ik_weight(self, creature, limb, weight, seconds)
        self._record("set_ik_weight", (int(creature), limb, float(weight), float(seconds)))

    def ik_weights(self, creature: int) -> np.ndarray:
        """The imported creature's current per-limb IK weights ``(L,)`` in :meth:`limbs` order."""
        return self._living_bodies().ik_weights(self, creature)

    # ------------------------------------------------------------------ autopilot, faults, save and replay

    def _record(self, name: str, args: tuple, kwargs: dict | None = None, result: Any = None) -> None:
        """Log a call that changed the world, while :meth:`record_inputs` is on."""
        if self._log is not None:
            self._log.append((name, tuple(args), dict(kwargs or {}), result))

    # ------------------------------------------------------------------ for renderers: ids to packed rows

    def sync(self) -> None:
        """Repack now, so :attr:`world`'s columns include every spawn and despawn so far.

        Each tick syncs by itself; call this before reading ``sim.world``
        columns between a spawn and the next tick (a renderer's first frame).
        """
        self._sync()

    def body_rows(self, ids: Iterable[int]) -> np.ndarray:
        """Rows ``(n,)`` of the creatures' head sections in ``world.body`` tables (after a sync).

        Raises TypeError/ValueError, as every call taking a creature id does,
        for an id that is not a live procedural creature of this Simulation.
        """
        heads = [self._creature(b).head for b in ids]
        self._sync()
        return np.array([self.world.body_row[e] for e in heads], np.int64)

    def animated_rows(self, ids: Iterable[int]) -> np.ndarray:
        """Rows ``(n,)`` of keyframe creatures in ``world.animated`` tables (after a sync).

        Raises TypeError for an id that is not an int, ValueError for one that is
        not a live keyframe creature of this Simulation.
        """
        entities = []
        for a in ids:
            if isinstance(a, bool) or not isinstance(a, (int, np.integer)):
                raise TypeError(f"ids must hold ids returned by spawn_animated, got {a!r}")
            if int(a) not in self._animated:
                raise ValueError(f"id {a!r} is not a live animated creature of this Simulation")
            entities.append(self._animated[int(a)].entity)
        self._sync()
        rows = np.searchsorted(self.world.animated_entities, entities)
        return np.asarray(rows, np.int64)

    def creature_of(self, entity: int) -> int:
        """The creature id owning an esper entity of this world (a body section, limb or keyframe entity).

        Raises TypeError for a non-int, ValueError for an entity that belongs to no creature here.
        """
        if isinstance(entity, bool) or not isinstance(entity, (int, np.integer)):
            raise TypeError(f"entity must be an esper entity id (int), got {entity!r}")
        e = int(entity)
        if not self._owns(self._entity_owner.get(e), e):
            # esper never reuses an entity id within a world, so a rebuilt map stays right until
            # a creature is despawned or the world restored; _owns catches both.
            owner: dict[int, int] = {}
            for cid, made in self._creatures.items():
                for part in (*made.bodies, *made.limbs):
                    owner[part] = cid
            for cid, anim in self._animated.items():
                owner[anim.entity] = cid
            self._entity_owner = owner
        cid = self._entity_owner.get(e)
        if not self._owns(cid, e):
            raise ValueError(f"entity {entity!r} belongs to no creature of this Simulation")
        return cid

    def _owns(self, cid: int | None, entity: int) -> bool:
        if cid in self._creatures:
            made = self._creatures[cid]
            return entity in made.bodies or entity in made.limbs
        return cid in self._animated and self._animated[cid].entity == entity

    def entities(self, body: int) -> dict[str, tuple[int, ...]]:
        """The esper entities of a creature in this simulation's world: ``bodies`` (head first) and ``limbs``."""
        made = self._creature(body)
        return {"bodies": made.bodies, "limbs": made.limbs}

    def _ensure_autopilot(self) -> None:
        if self._autopilot is None:
            self._autopilot = AutopilotSystem(self.world)
            with self._active():
                esper.add_processor(self._autopilot, priority=AUTOPILOT_PRIORITY)

    def autopilot(
        self,
        body: int,
        waypoints: npt.ArrayLike,
        radius: float = 0.5,
        speed: float = 1.0,
        sprint: bool = False,
        give_up_seconds: float = 0.0,
        loop: bool = False,
    ) -> None:
        """Walk a creature along ``waypoints`` (``(N, 2)`` world x, z) by writing its intent each tick.

        See :class:`components.Autopilot` for the arguments. Replaces any path
        the creature had; :meth:`drive` calls are overridden until the path is
        done (then the intent is zero and yours again) or :meth:`clear_autopilot`.
        ValueError/TypeError naming the argument for bad input; nothing changes then.
        """
        made = self._creature(body)
        if not isinstance(sprint, (bool, np.bool_)):
            raise TypeError(f"sprint must be a bool, got {sprint!r}")
        if not isinstance(loop, (bool, np.bool_)):
            raise TypeError(f"loop must be a bool, got {loop!r}")
        comp = Autopilot(waypoints, radius=radius, speed=speed, sprint=sprint, give_up_seconds=give_up_seconds,
                         loop=loop)
        with self._active():
            esper.add_component(made.head, comp)
        self._ensure_autopilot()
        args = {"waypoints": np.array(comp.waypoints), "radius": radius, "speed": speed, "sprint": sprint,
                "give_up_seconds": give_up_seconds, "loop": loop}
        self._record("autopilot", (int(body),), args)

    def autopilot_state(self, body: int) -> dict[str, Any] | None:
        """``index``, ``count``, ``done``, ``skipped`` of a creature's path, or None without one."""
        made = self._creature(body)
        with self._active():
            ap = esper.try_component(made.head, Autopilot)
        if ap is None:
            return None
        return {"index": ap.index, "count": len(ap.waypoints), "done": ap.done, "skipped": ap.skipped}

    def clear_autopilot(self, body: int) -> None:
        """Take a creature off its path and stop it (intent zero). No-op without a path."""
        made = self._creature(body)
        with self._active():
            if esper.try_remove_component(made.head, Autopilot) is not None:
                intent = esper.component_for_entity(made.head, MovementIntent)
                intent.forward = intent.strafe = intent.turn = 0.0
                intent.sprint = False
        self._record("clear_autopilot", (int(body),))

    def remove_limb(self, body: int, limb: int | str) -> None:
        """Remove one limb of a creature at run time; it walks on with the rest.

        ``limb`` is a name (``"L2"``) or an index into :meth:`limbs`. Limbs
        whose opposite it was are paired with the nearest remaining limb on the
        other side, on the same body section when there is one, else on another
        section of the creature; its front and hind neighbours become neighbours
        of each other, so the rule that linked limbs are never in the air
        together keeps holding. ValueError for an unknown limb, when fewer than
        two limbs would remain, or when a limb would be left with no limb on the
        other side to pair with; nothing changes then.
        """
        made = self._creature(body)
        with self._active():
            objs = {e: esper.component_for_entity(e, Limb) for e in made.limbs}
        names = [objs[e].name for e in made.limbs]
        i = limb_index(names, limb)
        if len(names) <= 2:
            raise ValueError(f"limb {names[i]!r} cannot be removed: a creature keeps at least two limbs")
        gone = made.limbs[i]
        X = objs[gone]
        rest = [e for e in made.limbs if e != gone]
        # Pick every new opposite before changing anything, so a refusal leaves the creature as it was.
        repaired = {}
        for e in rest:
            Y = objs[e]
            if Y.opposite == gone:
                across = [c for c in rest if c != e and objs[c].side != Y.side]
                if not across:
                    raise ValueError(
                        f"limb {names[i]!r} cannot be removed: limb {Y.name!r} would have no limb on the "
                        f"other side to pair with"
                    )
                same_section = [c for c in across if objs[c].body == Y.body] or across
                repaired[e] = min(same_section, key=lambda c: float(np.linalg.norm(objs[c].root - Y.root)))
        for e in rest:
            Y = objs[e]
            if gone in Y.neighbours:
                bridged = tuple(n for n in X.neighbours if n != e and n not in Y.neighbours)
                Y.neighbours = tuple(n for n in Y.neighbours if n != gone) + bridged
        for e, opposite in repaired.items():
            objs[e].opposite = opposite
        with self._active():
            esper.delete_entity(gone, immediate=True)
        made.limbs = tuple(rest)
        self._metrics.update(int(body), made.bodies, made.limbs)
        self._record("remove_limb", (int(body), limb))

    def teleport(self, body: int, x: float | None = None, z: float | None = None, height: float = 0.0) -> None:
        """Move a whole creature (body sections and feet, rigidly) so its head is over (x, z), ``height`` m up.

        ``x``/``z`` default to where it is; ``height`` >= 0 lifts it above where
        it would stand: feet left in the air drop onto the ground and the body
        settles at its ride height (a creature spawned high). ValueError naming
        the argument for non-finite values or a place outside the terrain.
        """
        made = self._creature(body)
        self._sync()
        w = self.world
        brows = np.array([w.body_row[b] for b in made.bodies])
        lrows = np.array([w.limb_row[e] for e in made.limbs])
        T = w.body[Transform]
        head = T.position[brows[0]]
        x = float(head[0]) if x is None else _finite("x", x)
        z = float(head[2]) if z is None else _finite("z", z)
        height = _finite("height", height)
        if height < 0:
            raise ValueError(f"height must be >= 0, got {height!r}")
        d = np.array([x - head[0], 0.0, z - head[2]])
        moved = T.position[brows] + d
        _, inside = self.terrain.ground_at(moved[:, 0], moved[:, 2])
        if not np.all(inside):
            raise ValueError(f"teleport to x={x}, z={z} puts the creature outside the terrain {self.terrain.footprint()}")
        # The ground change under the head carries the whole creature, then the lift on top.
        g0 = self.terrain.height_at(head[0], head[2])
        g1 = self.terrain.height_at(x, z)
        d[1] = float(g1 - g0) + height
        self._shift(brows, lrows, d, feet=True)
        self._metrics.moved(int(body), lrows, d)
        self._record("teleport", (int(body),), {"x": x, "z": z, "height": height})

    def push(self, body: int, dx: float, dz: float) -> tuple[float, float]:
        """Shove a creature's body (all sections) by up to (dx, dz); its feet stay where they are.

        Planted feet hold: the shove goes only as far as no planted leg is
        stretched past its ``stretch_limit`` (or folded shut), so feet never
        slide and never reach where there is no ground; the legs then catch up
        as usual. Returns the (dx, dz) applied. ValueError for non-finite values.
        """
        made = self._creature(body)
        dx, dz = _finite("dx", dx), _finite("dz", dz)
        self._sync()
        w = self.world
        brows = np.array([w.body_row[b] for b in made.bodies])
        lrows = np.array([w.limb_row[e] for e in made.limbs])
        T, P = w.body[Transform], w.body[Body]
        d = np.array([dx, 0.0, dz])
        moved = T.position.copy()
        moved[brows] += d
        hips0, hips1 = w.hips()[lrows], w.hips(moved, T.rotation)[lrows]
        r_min, r_max = w.reach_band(P.stretch_limit[w.limb_body])
        t = float(np.min(max_fraction_in_annulus(hips0, hips1, w.anchors()[lrows], r_min[lrows], r_max[lrows])))
        self._shift(brows, np.zeros(0, np.int64), d * t, feet=False)
        self._record("push", (int(body), dx, dz))
        return dx * t, dz * t

    def _shift(self, brows: np.ndarray, lrows: np.ndarray, d: np.ndarray, feet: bool) -> None:
        w = self.world
        w.body[Transform].position[brows] += d
        w.com[brows] += d
        if feet and len(lrows):
            tc, tg, limb = w.limb[TipConstraint], w.limb[Target], w.limb[Limb]
            for col in (tc.position, tc.lift_off, tc.destination, tg.position, limb.root, limb.mid, limb.tip):
                col[lrows] += d
            w.joints[lrows] += d
            w.support_dirty = True  # Stepping drops feet left in the air

    def snapshot(self) -> dict[str, Any]:
        """The whole locomotion state as a dict of copies in plain data (a save game; see :mod:`ecs_loco.snapshot`).

        ``ecs_loco.snapshot.dumps(snap)`` makes archive bytes of it. Restoring it
        with :meth:`restore` or :meth:`from_snapshot` continues the run exactly
        as if it had never been interrupted.
        """
        return saves.capture(self)

    def restore(self, snapshot: dict[str, Any] | bytes) -> None:
        """Replace this simulation's state with a :meth:`snapshot` (dict or bytes). Stops any recording.

        Creature ids are those of the snapshot; the tuning is the snapshot's.
        ValueError for something that is not a valid snapshot; then nothing changes.
        """
        saves.restore(self, snapshot)  # what planted feet stood on (riding a moving mesh) comes with it
        self._log = None
        ids = list(self._creatures) + list(self._animated) + list(self._gone)
        _reserve_creature_ids(max(ids, default=0))

    @classmethod
    def from_snapshot(cls, snapshot: dict[str, Any] | bytes, terrain: Terrain | None = None) -> Simulation:
        """A new Simulation continuing from a :meth:`snapshot` (dict or bytes).

        ``terrain`` is the ground to use when the snapshot saved none (its
        simulation's ground was not a :class:`Terrain`); a saved terrain wins.
        ValueError for something that is not a valid snapshot, or for a
        snapshot without terrain and no ``terrain`` given.
        """
        saved = saves.read(snapshot)
        ground = saved.terrain if saved.terrain is not None else terrain
        if ground is None:
            raise ValueError("snapshot saved no terrain (its ground was neither a Terrain nor a MeshGround): pass terrain=")
        d = saved.data
        sim = cls(ground, dt=d["dt"], seed=d["seed"], record_metrics=d["record_metrics"], tuning=saved.tuning)
        sim.restore(saved)
        return sim

    def record_inputs(self) -> Recording:
        """Start logging every call that changes the world; returns the :class:`ecs_loco.replay.Recording`.

        ``ecs_loco.replay.replay(recording)`` makes a new Simulation that ends
        bit for bit where this one is when replayed to the same point.
        """
        rec = Recording(self.snapshot())
        self._log = rec.events
        return rec

    def stop_recording(self) -> None:
        """Stop logging calls (the Recording keeps what it has)."""
        self._log = None
