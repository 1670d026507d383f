"""Save games: the whole locomotion state of a Simulation, captured and restored bit for bit.

:func:`capture` gathers, as copies: every component ecs-loco knows on every
entity of the simulation's world (the packed columns row by row, the chain and
link data of each limb, Follow links, Autopilot paths, keyframe playback),
the world's tick, clock, seed and random generator state, the centre of mass
Traversability reads before Gait refreshes it, the metrics accumulators, and
the facade's bookkeeping (creature ids, specs, despawned ids). :func:`restore`
rebuilds the world from it: entities are created again in their old order (so
rows pack in the same order and every later tick computes exactly what the
uninterrupted run computes), links are renumbered to the new entity ids, and
the creature ids stay what they were.

Components of other types (a game's own) are not part of the snapshot, nor
are processors added with ``Simulation.add_system``; they stay as they are in
the restored Simulation. :func:`dumps`/:func:`loads` turn a snapshot into bytes
with :mod:`pickle`: load only saves you wrote yourself.
"""

from __future__ import annotations

import copy
import pickle
from typing import Any

import esper
import numpy as np

from ecs_loco.components import (
    Autopilot,
    AwarenessCircle,
    Body,
    Follow,
    JointLimits,
    KeyframeAnimation,
    Limb,
    Motion,
    MovementIntent,
    Target,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco.core.columns import Packed, Table

#: Bumped when the layout of a snapshot changes.
VERSION = 1

#: The component types a snapshot holds.
KNOWN = (Body, Transform, Motion, MovementIntent, Weight, AwarenessCircle, Limb, TipConstraint, Target, Follow,
         Autopilot, KeyframeAnimation, JointLimits)
_BY_NAME = {c.__name__: c for c in KNOWN}


def _slots(cls) -> tuple[str, ...]:
    names = []
    for klass in cls.__mro__:
        for n in getattr(klass, "__slots__", ()):
            if n not in ("_table", "_row") and n not in names:
                names.append(n)
    return tuple(names)


def _component_record(c) -> tuple[str, dict, dict]:
    cls = type(c)
    if isinstance(c, Packed):
        cols = {name: np.array(c._table.columns[name][c._row]) for name in cls._fields}
        # Arrays are copied; clips, names and id tuples are immutable and shared.
        extra = {n: _copied(getattr(c, n)) for n in _slots(cls)}
        if isinstance(c, KeyframeAnimation):
            extra["pose"] = np.array(c.pose)
        return cls.__name__, cols, extra
    if isinstance(c, Follow):
        return "Follow", {}, {"leader": c.leader, "spacing": c.spacing}
    if isinstance(c, JointLimits):  # immutable: shared
        return "JointLimits", {}, {"limits": c}
    raise TypeError(f"cannot snapshot a {cls.__name__}")


def _copied(v):
    if not isinstance(v, np.ndarray):
        return v
    out = np.array(v)
    out.setflags(write=v.flags.writeable)
    return out


def _rebuild(record, remap) -> Any:
    name, cols, extra = record
    cls = _BY_NAME[name]
    if cls is Follow:
        return Follow(leader=remap[extra["leader"]], spacing=extra["spacing"])
    if cls is JointLimits:
        return extra["limits"]
    obj = cls.__new__(cls)
    table = Table(cls._fields, 1)
    for k, v in cols.items():
        table.columns[k][0] = v
    obj._table, obj._row = table, 0
    for k, v in extra.items():
        object.__setattr__(obj, k, _copied(v))
    if cls is Limb:
        obj.body = remap[obj.body]
        obj.opposite = None if obj.opposite is None else remap[obj.opposite]
        obj.neighbours = tuple(remap[n] for n in obj.neighbours)
    return obj


def capture(sim) -> dict:
    """The whole locomotion state of ``sim`` as a dict of copies (see the module docstring)."""
    w = sim.world
    with sim._active():
        w.sync()
        entities = []
        for e in sorted(esper.get_entities()):
            comps = [_component_record(c) for c in esper.components_for_entity(e) if type(c) in KNOWN]
            if comps:
                entities.append((int(e), comps))
    return {
        "version": VERSION,
        "terrain": copy.deepcopy(w.terrain),
        "dt": w.dt,
        "seed": w.seed,
        "tick": w.tick,
        "rng": copy.deepcopy(w.rng.bit_generator.state),
        "entities": entities,
        "com": {int(e): w.com[i].copy() for i, e in enumerate(w.body_entities.tolist())},
        "landed": {int(e): bool(w.landed[i]) for i, e in enumerate(w.limb_entities.tolist())},
        "lifted": {int(e): bool(w.lifted[i]) for i, e in enumerate(w.limb_entities.tolist())},
        "creatures": [(cid, m.spec, m.bodies, m.limbs, sim._base_step[cid]) for cid, m in sim._creatures.items()],
        "animated": [(cid, a.spec, a.entity, a.clip) for cid, a in sim._animated.items()],
        "gone": sorted(sim._gone),
        "metrics": sim._metrics.state(),
        "record_metrics": sim.record_metrics,
        "autopilot": sim._autopilot is not None,
    }


def restore(sim, snap: dict) -> None:
    """Replace ``sim``'s locomotion state with ``snap`` (from :func:`capture`)."""
    from ecs_loco.metrics import MetricsRecorder
    from ecs_loco.setup import SpawnedCreature
    from ecs_loco.simulation import _Animated, _reserve_creature_ids

    if isinstance(snap, (bytes, bytearray)):
        snap = loads(snap)
    if not isinstance(snap, dict) or snap.get("version") != VERSION:
        got = snap.get("version") if isinstance(snap, dict) else type(snap).__name__
        raise ValueError(f"snapshot must be a dict from Simulation.snapshot() (version {VERSION}), got {got!r}")
    w = sim.world
    with sim._active():
        esper.clear_database()
        remap: dict[int, int] = {}
        # Entities in their old order get increasing new ids: rows pack in the same order.
        for old, _ in snap["entities"]:
            remap[old] = esper.create_entity()
        for old, comps in snap["entities"]:
            for rec in comps:
                esper.add_component(remap[old], _rebuild(rec, remap))
        w.terrain = copy.deepcopy(snap["terrain"])
        w.dt = float(snap["dt"])
        w.seed = int(snap["seed"])
        w.rng = np.random.default_rng()
        w.rng.bit_generator.state = copy.deepcopy(snap["rng"])
        w._seen = w._seen_ids = None
        w.sync()
        w.tick = int(snap["tick"])
        inverse = {new: old for old, new in remap.items()}
        old_bodies = [inverse[e] for e in w.body_entities.tolist()]
        old_limbs = [inverse[e] for e in w.limb_entities.tolist()]
        w.com = np.array([snap["com"].get(e, np.zeros(3)) for e in old_bodies], np.float64).reshape(-1, 3)
        w.landed = np.array([snap["landed"].get(e, False) for e in old_limbs], bool)
        w.lifted = np.array([snap["lifted"].get(e, False) for e in old_limbs], bool)

    sim._creatures = {
        cid: SpawnedCreature(spec, tuple(remap[b] for b in bodies), tuple(remap[limb] for limb in limbs))
        for cid, spec, bodies, limbs, _ in snap["creatures"]
    }
    sim._base_step = {cid: step for cid, _, _, _, step in snap["creatures"]}
    sim._animated = {cid: _Animated(spec, remap[e], clip) for cid, spec, e, clip in snap["animated"]}
    sim._gone = set(snap["gone"])
    sim.record_metrics = bool(snap["record_metrics"])
    sim._metrics = MetricsRecorder(w)
    for cid, made in sim._creatures.items():
        sim._metrics.add(cid, made.bodies, made.limbs)
    sim._metrics.set_state(snap["metrics"])
    if snap["autopilot"]:
        sim._ensure_autopilot()
    ids = list(sim._creatures) + list(sim._animated) + list(sim._gone)
    _reserve_creature_ids(max(ids, default=0))


def dumps(snap: dict) -> bytes:
    """A snapshot as bytes (pickle)."""
    return pickle.dumps(snap, protocol=pickle.HIGHEST_PROTOCOL)


def loads(data: bytes) -> dict:
    """A snapshot from :func:`dumps` bytes. Unpickles: only load saves you wrote yourself."""
    if not isinstance(data, (bytes, bytearray)):
        raise TypeError(f"data must be bytes from ecs_loco.snapshot.dumps, got {type(data).__name__}")
    return pickle.loads(data)
