"""Restoring a snapshot into a Simulation: checked first, assembled in a scratch world, then applied.

:func:`restore` is what :meth:`ecs_loco.Simulation.restore` calls; a save
that does not assemble raises ValueError and leaves the simulation as it was.
"""

from __future__ import annotations

from typing import Any

import esper
import numpy as np

from ecs_loco.components import Autopilot, Body, Follow, JointLimits, KeyframeAnimation, Limb
from ecs_loco.components.limb import DEFAULT_HIP_RADIUS, mid_index, tapered_radii
from ecs_loco.core.columns import Packed, Table
from ecs_loco.metrics import ACCUMULATORS, MetricsRecorder
from ecs_loco.setup import AnimatedCreature, SpawnedCreature
from ecs_loco.snapshot_format import _BY_NAME
from ecs_loco.snapshot_read import Saved, read
from ecs_loco.systems.climb_state import ClimbState
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.stepping.touch import TouchMemory


def _build(saved: Saved, remap: dict[int, int]) -> dict[int, list[Any]]:
    """The components of every saved entity (by old id), links renumbered through ``remap``."""
    rows: dict[str, dict[int, int]] = {k: {int(e): i for i, e in enumerate(t["entities"])}
                                       for k, t in saved.tables.items()}
    out: dict[int, list[Any]] = {}
    for old, names in saved.order:
        comps = []
        for name in names:
            t, i = saved.tables[name], rows[name][old]
            cls = _BY_NAME[name]
            if cls is Follow:
                comps.append(Follow(leader=remap[int(t["leader"][i])], spacing=float(t["spacing"][i])))
                continue
            if cls is JointLimits:
                comps.append(t["limits"][i])
                continue
            obj = cls.__new__(cls)
            table = Table(cls._fields, 1)
            for k, col in t["columns"].items():
                table.columns[k][0] = col[i]
            obj._table, obj._row = table, 0
            _set_extras(obj, cls, t, i, saved, remap)
            comps.append(obj)
        out[old] = comps
    return out


def _set_extras(obj: Packed, cls: type, t: dict[str, Any], i: int, saved: Saved, remap: dict[int, int]) -> None:
    if cls is Body:
        obj.starting_pattern = bool(t["starting_pattern"][i])
    elif cls is Limb:
        obj.body = remap[int(t["body"][i])]
        obj.opposite = None if t["opposite"][i] < 0 else remap[int(t["opposite"][i])]
        obj.neighbours = tuple(remap[n] for n in t["neighbours"][i])
        obj.name, obj.side, obj.solver = t["name"][i], t["side"][i], t["solver"][i]
        obj.rest_joints = t["rest_joints"][i]
        radii = t["bone_radii"][i]
        obj.bone_radii = tapered_radii(obj.rest_joints, DEFAULT_HIP_RADIUS) if radii is None else radii
        obj.mid_joint = mid_index(obj.rest_joints)
    elif cls is Autopilot:
        obj._waypoints = t["waypoints"][i]
    elif cls is KeyframeAnimation:
        obj.clip = saved.clips[t["clip"][i]]
        obj.pose = np.array(t["pose"][i])


def _create(saved: Saved, remap: dict[int, int], built: dict[int, list[Any]]) -> None:
    """Add the saved entities to the current, empty esper world, which numbers them as ``remap`` says."""
    for old, _ in saved.order:
        e = esper.create_entity()
        if e != remap[old]:
            raise RuntimeError(f"esper numbered a new entity {e}, not {remap[old]}: the world was not empty")
        for c in built[old]:
            esper.add_component(e, c)


def _trial(sim: Any, saved: Saved, remap: dict[int, int], built: dict[int, list[Any]]) -> None:
    """Assemble the saved entities in a scratch world: the world's own checks refuse a bad save there.

    The components are packed there and move on to the simulation's world
    unchanged (a sync only reads them and copies their rows).
    """
    name = f"{sim._name}.restore-check"
    previous = esper.current_world
    esper.switch_world(name)
    try:
        ground = saved.terrain if saved.terrain is not None else sim.world.terrain
        scratch = LocomotionWorld(ground, dt=saved.data["dt"], seed=0)
        _create(saved, remap, built)
        scratch.sync()
    except (TypeError, KeyError) as exc:
        raise ValueError(f"snapshot entities do not assemble: {exc}") from None
    finally:
        esper.switch_world(previous)
        esper.delete_world(name)


def restore(sim: Any, snapshot: dict[str, Any] | bytes | Saved) -> None:
    """Replace ``sim``'s locomotion state with ``snapshot`` (from :func:`capture`, :func:`dumps` or :func:`read`).

    Raises ValueError, before changing anything, for anything that is not a
    valid snapshot (see the module docstring).
    """
    saved = read(snapshot)
    # A fresh or cleared esper world numbers entities from 1: in their old order they get 1, 2, ...,
    # so rows pack in the same order as before.
    remap = {old: k + 1 for k, (old, _) in enumerate(saved.order)}
    built = _build(saved, remap)
    _trial(sim, saved, remap, built)
    d = saved.data
    w = sim.world
    with sim._active():
        esper.clear_database()
        _create(saved, remap, built)
        if saved.terrain is not None:
            w.terrain = saved.terrain
        w.dt = float(d["dt"])
        w.seed = int(d["seed"])
        w.tuning = saved.tuning
        w.rng = np.random.default_rng()
        w.rng.bit_generator.state = saved.rng_state
        w._seen = w._seen_ids = None
        w.sync()
        w.tick = int(d["tick"])
        inverse = {new: old for old, new in remap.items()}
        old_bodies = [inverse[e] for e in w.body_entities.tolist()]
        old_limbs = [inverse[e] for e in w.limb_entities.tolist()]
        com = dict(zip(d["com"]["entities"].tolist(), d["com"]["values"]))
        landed = dict(zip(d["landed"]["entities"].tolist(), d["landed"]["values"].tolist()))
        lifted = dict(zip(d["lifted"]["entities"].tolist(), d["lifted"]["values"].tolist()))
        w.com = np.array([com.get(e, np.zeros(3)) for e in old_bodies], np.float64).reshape(-1, 3)
        w.landed = np.array([landed.get(e, False) for e in old_limbs], bool)
        w.lifted = np.array([lifted.get(e, False) for e in old_limbs], bool)
        # Which bodies climb and the faces under their feet: the climb path continues where it was.
        w.climb = None if d.get("climb") is None else ClimbState.from_state(d["climb"], remap)
        # The solved joints and those the touch trigger saw the tick before: the first ticks go as the saved world's.
        TouchMemory.restore(d.get("touch"), remap, w)

    sim._creatures = {
        c["id"]: SpawnedCreature(saved.specs[c["spec"]], tuple(remap[b] for b in c["bodies"]),
                                 tuple(remap[x] for x in c["limbs"]))
        for c in d["creatures"]
    }
    sim._base_step = {c["id"]: float(c["base_step"]) for c in d["creatures"]}
    sim._animated = {a["id"]: AnimatedCreature(saved.specs[a["spec"]], remap[a["entity"]], saved.clips[a["clip"]])
                     for a in d["animated"]}
    sim._gone = set(d["gone"])
    sim._entity_owner = {}
    sim._limb_names = {}
    sim.record_metrics = bool(d["record_metrics"])
    sim._metrics = MetricsRecorder(w)
    for cid, made in sim._creatures.items():
        sim._metrics.add(cid, made.bodies, made.limbs)
    m = d["metrics"]
    prev = m["prev"]
    sim._metrics.set_state({
        "acc": {k: (dict(zip(ACCUMULATORS, m["values"][i].tolist())), m["tilt"][i].copy())
                for i, k in enumerate(m["creatures"])},
        "prev": None if prev is None else (prev["tip"].copy(), prev["planted"].copy()),
    })
    if d["autopilot"]:
        sim._ensure_autopilot()
    living = d.get("living")
    if living is not None or sim.__dict__.get("_living") is not None:
        # Copies: the saved states stay as saved, however the restored run moves its own.
        states = {cid: s.copy(entity=sim._creatures[cid].bodies[0]) for cid, s in (living or {}).items()}
        sim._living_bodies().reset(states)
    sim._riding.set_state(d.get("riding"))

