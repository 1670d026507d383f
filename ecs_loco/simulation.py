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

The class is assembled from parts, one module a topic: the world and its
plumbing (:mod:`ecs_loco.sim_base`), reading poses, events and rows
(:mod:`ecs_loco.sim_reading`), the keyframe baseline and imported rigs
(:mod:`ecs_loco.sim_animation`), the autopilot and faults
(:mod:`ecs_loco.sim_interventions`); spawning, driving, ticking and saving are
here. Every public name is importable from this module.
"""

from __future__ import annotations

import math
from typing import Any

import esper
import numpy as np

from ecs_loco import snapshot as saves
from ecs_loco.components import Body, MovementIntent, Weight
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import BODY_PARAMS, CreatureSpec
from ecs_loco.recording import Recording
from ecs_loco.setup import spawn_creature
from ecs_loco.sim_animation import SimulationAnimation
from ecs_loco.sim_base import _new_creature_id, _reserve_creature_ids
from ecs_loco.sim_interventions import SimulationInterventions
from ecs_loco.sim_reading import Footstep, LimbInfo, Pose, SimulationReading

__all__ = ["EXTRA_PARAMS", "Footstep", "LimbInfo", "Pose", "Simulation"]

#: Parameters ``set_params`` accepts besides the Body fields.
EXTRA_PARAMS = ("step_size_scale", "body_weight", "limb_weight")


class Simulation(SimulationReading, SimulationAnimation, SimulationInterventions):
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

    # ------------------------------------------------------------------ save and replay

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

