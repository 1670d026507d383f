"""Capturing a Simulation's whole locomotion state as a snapshot dict of plain-data copies.

:func:`capture` is what :meth:`ecs_loco.Simulation.snapshot` returns; the
layout is :mod:`ecs_loco.snapshot_format`'s, the rules :mod:`ecs_loco.snapshot`'s.
"""

from __future__ import annotations

from typing import Any

import esper
import numpy as np

from ecs_loco.codecs import clip_data, ground_data, living_data, plain, spec_data
from ecs_loco.components import Autopilot, Body, Follow, KeyframeAnimation, Limb
from ecs_loco.core.clip import Clip
from ecs_loco.creatures import CreatureSpec
from ecs_loco.metrics import ACCUMULATORS, TILT_BINS
from ecs_loco.snapshot_format import FORMAT, KNOWN, UNPACKED, VERSION, _BY_NAME, _ragged


class _Clips:
    """Clips saved once each (a clip shared by a spec and a keyframe entity stays one clip)."""

    def __init__(self) -> None:
        self.index: dict[int, int] = {}
        self.data: list[dict] = []
        self._keep: list[Clip] = []

    def __call__(self, clip: Clip) -> int:
        k = self.index.get(id(clip))
        if k is None:
            k = self.index[id(clip)] = len(self.data)
            self.data.append(clip_data(clip))
            self._keep.append(clip)
        return k


def _table(cls: type, rows: list[tuple[int, Any]], clips: _Clips) -> dict[str, Any]:
    entities = np.array([e for e, _ in rows], np.int64)
    comps = [c for _, c in rows]
    out: dict[str, Any] = {"entities": entities}
    if cls in UNPACKED:
        if cls is Follow:
            out["leader"] = np.array([c.leader for c in comps], np.int64)
            out["spacing"] = np.array([c.spacing for c in comps], np.float64)
        else:
            for k in ("hinge_min_deg", "hinge_max_deg"):
                out[k] = _ragged([np.asarray(getattr(c, k), np.float64) for c in comps], (0,))
            out["cone_deg"] = np.array([c.cone_deg for c in comps], np.float64)
        return out
    out["columns"] = {
        name: np.array([c._table.columns[name][c._row] for c in comps], f.dtype).reshape((len(comps), *f.shape))
        for name, f in cls._fields.items()
    }
    if cls is Body:
        out["starting_pattern"] = np.array([c.starting_pattern for c in comps], bool)
    elif cls is Limb:
        out["body"] = np.array([c.body for c in comps], np.int64)
        out["opposite"] = np.array([-1 if c.opposite is None else c.opposite for c in comps], np.int64)
        out["neighbours"] = [[int(n) for n in c.neighbours] for c in comps]
        out["name"] = [str(c.name) for c in comps]
        out["side"] = [str(c.side) for c in comps]
        out["solver"] = [str(c.solver) for c in comps]
        out["rest_joints"] = _ragged([np.asarray(c.rest_joints, np.float64) for c in comps], (0, 3))
        out["bone_radii"] = _ragged([np.asarray(c.bone_radii, np.float64) for c in comps], (0,))
    elif cls is Autopilot:
        out["waypoints"] = _ragged([np.asarray(c.waypoints, np.float64) for c in comps], (0, 2))
    elif cls is KeyframeAnimation:
        out["clip"] = [clips(c.clip) for c in comps]
        out["pose"] = _ragged([np.asarray(c.pose, np.float64) for c in comps], (0, 0, 3))
    return out


def capture(sim: Any) -> dict[str, Any]:
    """The whole locomotion state of ``sim`` as a dict of copies (see the module docstring).

    Raises TypeError when a creature's spec holds something a save cannot
    (a clip that is not a :class:`~ecs_loco.Clip`, a rig of another type).
    """
    w = sim.world
    clips = _Clips()
    with sim._active():
        w.sync()
        entities = []
        by_type: dict[type, list[tuple[int, Any]]] = {c: [] for c in KNOWN}
        for e in sorted(esper.get_entities()):
            comps = [c for c in esper.components_for_entity(e) if type(c) in _BY_NAME.values()]
            if comps:
                entities.append({"id": int(e), "components": [type(c).__name__ for c in comps]})
                for c in comps:
                    by_type[type(c)].append((int(e), c))
    specs: list[dict] = []
    spec_index: dict[int, int] = {}

    def spec_ref(spec: CreatureSpec) -> int:
        if id(spec) not in spec_index:
            spec_index[id(spec)] = len(specs)
            specs.append(spec_data(spec, clips))
        return spec_index[id(spec)]

    creatures = [{"id": int(cid), "spec": spec_ref(m.spec), "bodies": [int(b) for b in m.bodies],
                  "limbs": [int(x) for x in m.limbs], "base_step": float(sim._base_step[cid])}
                 for cid, m in sim._creatures.items()]
    animated = [{"id": int(cid), "spec": spec_ref(a.spec), "entity": int(a.entity), "clip": clips(a.clip)}
                for cid, a in sim._animated.items()]
    components = {c.__name__: _table(c, rows, clips) for c, rows in by_type.items() if rows}
    metrics = sim._metrics.state()
    prev = metrics["prev"]
    rng = w.rng.bit_generator.state
    return {
        "format": FORMAT,
        "version": VERSION,
        "dt": float(w.dt),
        "seed": int(w.seed),
        "tick": int(w.tick),
        "rng": {"bit_generator": str(rng["bit_generator"]), "state": {k: int(v) for k, v in rng["state"].items()},
                "has_uint32": int(rng["has_uint32"]), "uinteger": int(rng["uinteger"])},
        "tuning": w.tuning.to_dict(),
        "terrain": ground_data(w.terrain),
        "entities": entities,
        "components": components,
        "com": {"entities": np.array(w.body_entities, np.int64), "values": np.array(w.com, np.float64).reshape(-1, 3)},
        "landed": {"entities": np.array(w.limb_entities, np.int64), "values": np.array(w.landed, bool)},
        "lifted": {"entities": np.array(w.limb_entities, np.int64), "values": np.array(w.lifted, bool)},
        "specs": specs,
        "clips": clips.data,
        "creatures": creatures,
        "animated": animated,
        "gone": sorted(int(g) for g in sim._gone),
        "metrics": {
            "creatures": [int(k) for k in metrics["acc"]],
            "fields": list(ACCUMULATORS),
            "values": np.array([[plain(v[f]) for f in ACCUMULATORS] for v, _ in metrics["acc"].values()],
                               np.float64).reshape(-1, len(ACCUMULATORS)),
            "tilt": np.array([t for _, t in metrics["acc"].values()], np.int64).reshape(-1, TILT_BINS),
            "prev": None if prev is None else {"tip": np.array(prev[0], np.float64), "planted": np.array(prev[1], bool)},
        },
        "record_metrics": bool(sim.record_metrics),
        "autopilot": sim._autopilot is not None,
        "living": _living(sim),
        "riding": sim._riding.state(),
        "climb": None if w.climb is None else w.climb.state(),
        "touch": None if w.touch is None else w.touch.state(w),
    }


def _living(sim: Any) -> dict[str, Any] | None:
    """The living bodies' states (None while nothing has posed a rig), by creature id."""
    living = sim.__dict__.get("_living")
    if living is None:
        return None
    out = []
    for cid, state in sorted(living.states.items()):
        made = sim._creatures.get(cid)
        # A state left by a despawned creature, or by one whose id now names another body, is never used again.
        if made is not None and made.spec.rig is not None and state.entity == made.bodies[0]:
            out.append({"creature": int(cid), "state": living_data(state, made.spec.rig)})
    return {"creatures": out}

