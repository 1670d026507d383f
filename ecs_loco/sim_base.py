"""The state and plumbing every part of :class:`ecs_loco.simulation.Simulation` stands on.

:class:`SimulationBase` builds the esper world and the locomotion resource,
holds the creatures and the bookkeeping the other parts share (creature ids,
the input log, the footstep callbacks), switches its world in for a call and
resolves creature ids and specs. The public calls are grouped by topic in
:mod:`ecs_loco.sim_reading`, :mod:`ecs_loco.sim_animation`,
:mod:`ecs_loco.sim_interventions` and :mod:`ecs_loco.simulation` itself;
games use :class:`~ecs_loco.simulation.Simulation`.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from typing import TYPE_CHECKING, Any

import esper
import numpy as np

from ecs_loco.core.ground import Ground, require_ground
from ecs_loco.core.mesh.ground import TriangleGround
from ecs_loco.creatures import CreatureSpec, reference_creature
from ecs_loco.metrics import MetricsRecorder
from ecs_loco.riding import Riding
from ecs_loco.setup import AnimatedCreature, SpawnedCreature
from ecs_loco.systems.order import install, install_climbing
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.tuning import Tuning

if TYPE_CHECKING:  # annotations only: the reading part builds on this module
    from ecs_loco.sim_reading import Footstep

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


class SimulationBase:
    """A Simulation's world, its creatures and the helpers every part of its API uses.

    Takes the arguments of :class:`~ecs_loco.simulation.Simulation` and raises as it does.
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
        # cannot find a bound method again); the dispatch is the reading part's (sim_reading).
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

    def _sync(self) -> None:
        with self._active():
            self.world.sync()

    def _record(self, name: str, args: tuple, kwargs: dict | None = None, result: Any = None) -> None:
        """Log a call that changed the world, while :meth:`record_inputs` is on."""
        if self._log is not None:
            self._log.append((name, tuple(args), dict(kwargs or {}), result))

