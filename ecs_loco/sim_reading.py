"""Reading a Simulation: poses, limbs, metrics, footstep events, and ids to packed rows.

The calls of :class:`~ecs_loco.simulation.Simulation` that look at the world
without changing how it walks, and the plain types they return
(:class:`Pose`, :class:`LimbInfo`, :class:`Footstep`; also importable from
:mod:`ecs_loco.simulation`).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, NamedTuple

import esper
import numpy as np

from ecs_loco.components import Limb, Target, TipConstraint, Transform
from ecs_loco.creatures import CreatureSpec
from ecs_loco.sim_base import SimulationBase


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


class SimulationReading(SimulationBase):
    """The reading calls of :class:`~ecs_loco.simulation.Simulation` (documented there)."""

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

    # ------------------------------------------------------------------ footstep events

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

