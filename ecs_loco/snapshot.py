"""Save games: the whole locomotion state of a Simulation, captured and restored bit for bit.

:func:`capture` gathers, as copies, in plain data (dicts, lists, numbers,
strings and numpy arrays; no objects, no module paths): every component
ecs-loco knows on every entity of the simulation's world (one table per
component type: the entity ids, the packed columns, and the per-entity data
that is not packed, such as a limb's rest chain and links), the world's tick,
clock, seed, random generator state and :class:`~ecs_loco.Tuning`, the centre of
mass Traversability reads before Gait refreshes it, the terrain, the metrics
accumulators, the living bodies of imported rigs (springs, head, look target,
layered clip, IK weights: :mod:`ecs_loco.rig_pose`), and the facade's bookkeeping (creature ids, specs as data,
despawned ids). :func:`restore` checks all of it, then rebuilds the world:
entities are created again in their old order (so rows pack in the same order
and every later tick computes exactly what the uninterrupted run computes),
links are renumbered to the new entity ids, and the creature ids stay what
they were.

:func:`dumps` writes a snapshot as a versioned archive (:mod:`ecs_loco.archive`:
an ``.npz`` of the arrays plus a JSON manifest) and :func:`loads` reads one back;
loading never runs code. A pickle, a damaged or truncated file, a newer version,
an archive of another kind, a value of the wrong dtype or shape, or a
non-finite number where none is allowed raises ``ValueError``, and a
simulation being restored into is left exactly as it was.

Components of other types (a game's own) are not part of the snapshot, nor are
processors added with ``Simulation.add_system``: the processors stay installed,
the game's components are gone after a restore. A simulation whose ground is
neither a :class:`~ecs_loco.Terrain` nor a :class:`~ecs_loco.MeshGround` saves no
terrain (``"terrain": None``); restoring keeps the ground the simulation has,
and ``from_snapshot`` needs one. A mesh ground is saved whole (every mesh's
triangles, face rows, flags, material and transform, and the next mesh id),
and so is what each planted foot stood on (``"riding"``, for feet riding a
moving mesh): a restored simulation has a new ground object, equal to the
saved one; move its meshes through ``sim.terrain``. The climb path's state
(``"climb"``: which bodies climb, the faces under their feet and steps, and
the way each climbing chain's head went, its ``path_`` arrays;
:class:`~ecs_loco.systems.climb_state.ClimbState`) is saved by entity, so a
simulation saved mid-climb continues the climb bit for bit. A save without
the ``path_`` arrays loads; its chains start their paths again.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import esper
import numpy as np

from ecs_loco.archive import pack, unpack
from ecs_loco.codecs import (
    Reader,
    clip_data,
    clip_from_data,
    ground_data,
    ground_from_data,
    limits_from_data,
    living_data,
    living_from_data,
    plain,
    spec_data,
    spec_from_data,
    text,
    whole,
)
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
from ecs_loco.components.limb import DEFAULT_HIP_RADIUS, SIDES, SOLVERS, check_bone_radii, mid_index, tapered_radii
from ecs_loco.core.clip import Clip
from ecs_loco.core.columns import Packed, Table
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import CreatureSpec
from ecs_loco.levels import MeshGround
from ecs_loco.metrics import ACCUMULATORS, TILT_BINS, MetricsRecorder
from ecs_loco.setup import AnimatedCreature, SpawnedCreature
from ecs_loco.systems.chain_path import ChainPaths
from ecs_loco.systems.climb_state import ClimbState
from ecs_loco.systems.resources import (
    ANIMATED_COMPONENTS,
    BODY_COMPONENTS,
    LIMB_COMPONENTS,
    LocomotionWorld,
)
from ecs_loco.systems.tuning import Tuning

__all__ = ["FORMAT", "KNOWN", "VERSION", "Saved", "capture", "dumps", "loads", "read", "restore"]

#: The ``format`` of a snapshot dict and of its archive's manifest.
FORMAT = "ecs-loco snapshot"
#: Bumped when the layout of a snapshot changes; :func:`loads` refuses newer ones.
VERSION = 2

#: The component types a snapshot holds, in the order their tables are saved.
KNOWN = (Body, Transform, Motion, MovementIntent, Weight, AwarenessCircle, Limb, TipConstraint, Target, Follow,
         Autopilot, KeyframeAnimation, JointLimits)
_BY_NAME = {c.__name__: c for c in KNOWN}

#: Per-entity attributes of packed components that are not packed columns, saved beside the columns.
EXTRAS = {
    Body: ("starting_pattern",),
    Limb: ("body", "opposite", "neighbours", "name", "side", "solver", "rest_joints", "bone_radii"),
    Autopilot: ("waypoints",),
    KeyframeAnimation: ("clip", "pose"),
}
#: Extras a save may lack (an older save, from before they were saved, gets their defaults).
OPTIONAL_EXTRAS = {Limb: ("bone_radii",)}
#: Attributes of the unpacked components, saved as their table's columns.
UNPACKED = {Follow: ("leader", "spacing"), JointLimits: ("hinge_min_deg", "hinge_max_deg", "cone_deg")}

_TOP = ("format", "version", "dt", "seed", "tick", "rng", "tuning", "terrain", "entities", "components", "com",
        "landed", "lifted", "specs", "clips", "creatures", "animated", "gone", "metrics", "record_metrics",
        "autopilot")
#: Top-level keys a snapshot may lack (one from before they were saved).
_OPTIONAL_TOP = ("living", "riding", "climb")
_CLIMB = ("bodies", "limbs", *ClimbState.BODY_FIELDS, *ClimbState.LIMB_FIELDS)
_PATHS = tuple(f"path_{k}" for k in ChainPaths.FIELDS)
_RIDING = ("rows", "mesh", "local", "tips", "air")
_RIDING_AIR = ("rows", "mesh", "local", "destination")


def _read_riding(d: Any, where: str) -> dict[str, Any]:
    """The checked ``riding`` of a snapshot (see :meth:`ecs_loco.riding.Riding.state`)."""
    r = Reader(d, where, _RIDING)
    out = {"rows": r.array("rows", "iu", (None,)).astype(np.int64)}
    n = len(out["rows"])
    out["mesh"] = r.array("mesh", "iu", (n,)).astype(np.int64)
    out["local"], out["tips"] = r.array("local", "f", (n, 3)), r.array("tips", "f", (n, 3))
    out["air"] = None
    if r.optional("air"):
        a = r.sub("air", _RIDING_AIR)
        rows = a.array("rows", "iu", (None,)).astype(np.int64)
        m = len(rows)
        out["air"] = {"rows": rows, "mesh": a.array("mesh", "iu", (m,)).astype(np.int64),
                      "local": a.array("local", "f", (m, 3)), "destination": a.array("destination", "f", (m, 3))}
    if np.any(out["rows"] < 0) or (out["air"] is not None and np.any(out["air"]["rows"] < 0)):
        raise ValueError(f"{where}: limb rows must be >= 0")
    return out


def _read_climb(d: Any, where: str) -> dict[str, np.ndarray]:
    """The checked ``climb`` of a snapshot (see :meth:`ecs_loco.systems.climb_state.ClimbState.state`)."""
    # A save from before chains kept their head's path has none of the "path_" arrays.
    paths = {k: v for k, v in d.items() if k.startswith("path_")} if isinstance(d, dict) else {}
    r = Reader({k: v for k, v in d.items() if not k.startswith("path_")} if isinstance(d, dict) else d, where, _CLIMB)
    out = {"bodies": r.array("bodies", "iu", (None,)).astype(np.int64),
           "limbs": r.array("limbs", "iu", (None,)).astype(np.int64)}
    n, m = len(out["bodies"]), len(out["limbs"])
    out["climbing"], out["upright_s"] = r.array("climbing", "b", (n,)), r.array("upright_s", "f", (n,))
    for name in ("foot_normal", "lift_normal", "dest_normal", "target_normal"):
        out[name] = r.array(name, "f", (m, 3))
    out["target_ok"] = r.array("target_ok", "b", (m,))
    if np.any(out["upright_s"] < 0.0):
        raise ValueError(f"{where}.upright_s: seconds must be >= 0")
    if paths:
        out.update(_read_paths(paths, where))
    return out


def _read_paths(d: dict, where: str) -> dict[str, np.ndarray]:
    """The checked ``path_`` arrays of a snapshot's ``climb`` ``where`` (see
    :meth:`ecs_loco.systems.chain_path.ChainPaths.state`; each name there prefixed ``path_``)."""
    r = Reader(d, where, _PATHS)
    out = {k: r.array(k, "iu", (None,)).astype(np.int64) for k in ("path_heads", "path_ticks", "path_counts")}
    n = len(out["path_heads"])
    if len(out["path_ticks"]) != n or len(out["path_counts"]) != n:
        raise ValueError(f"{where}: path_heads, path_ticks and path_counts must be as long, got {n}, "
                         f"{len(out['path_ticks'])}, {len(out['path_counts'])}")
    if len(set(out["path_heads"].tolist())) != n:
        raise ValueError(f"{where}.path_heads: a head is listed twice")
    if np.any(out["path_counts"] < 1):
        raise ValueError(f"{where}.path_counts: every path has at least one point, got {out['path_counts'].min()}")
    k = int(out["path_counts"].sum())
    out["path_points"], out["path_ups"] = r.array("path_points", "f", (k, 3)), r.array("path_ups", "f", (k, 3))
    out["path_arc"] = r.array("path_arc", "f", (k,))
    starts = np.cumsum(out["path_counts"])[:-1]
    inside = np.ones(max(k - 1, 0), bool)
    inside[starts - 1] = False  # from one path's last point to the next path's first
    if np.any(np.diff(out["path_arc"])[inside] < 0.0):
        raise ValueError(f"{where}.path_arc: arc lengths must not decrease along a path")
    if np.any(np.linalg.norm(out["path_ups"], axis=1) < 0.5):
        raise ValueError(f"{where}.path_ups: ups must be unit vectors")
    return out


# ---------------------------------------------------------------------------- capture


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


def _ragged(parts: list[np.ndarray], empty: tuple[int, ...]) -> dict[str, np.ndarray]:
    """Arrays of one rank but varying shapes as one flat ``values`` array and each one's ``shapes``."""
    shapes = np.array([p.shape for p in parts], np.int64).reshape(len(parts), len(empty))
    values = np.concatenate([p.reshape(-1) for p in parts]) if parts else np.zeros(0)
    return {"shapes": shapes, "values": np.asarray(values, np.float64)}


def _unragged(r: Reader, key: str, n: int, fixed: tuple[int | None, ...]) -> list[np.ndarray]:
    """The arrays :func:`_ragged` flattened, each checked against ``fixed`` (None: any size) and finite."""
    g = r.sub(key, ("shapes", "values"))
    shapes = g.array("shapes", "iu", (n, len(fixed))).astype(np.int64)
    if np.any(shapes < 0) or any(f is not None and np.any(shapes[:, k] != f) for k, f in enumerate(fixed)):
        raise ValueError(f"{g.at('shapes')} must be non-negative with the fixed sizes {fixed}")
    sizes = np.prod(shapes, axis=1)
    values = g.array("values", "f", (int(sizes.sum()),))
    ends = np.cumsum(sizes)
    return [values[e - k: e].reshape(tuple(sh)) for e, k, sh in zip(ends.tolist(), sizes.tolist(), shapes.tolist())]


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


def dumps(snapshot: dict[str, Any]) -> bytes:
    """A snapshot as archive bytes (see :mod:`ecs_loco.archive`); equal snapshots give equal bytes.

    Raises ValueError for something that is not a snapshot dict of this
    version, TypeError for a value in it that is not plain data.
    """
    _check_label(snapshot)
    return pack(snapshot, FORMAT, VERSION)


def loads(data: bytes) -> dict[str, Any]:
    """The snapshot dict :func:`dumps` wrote, checked through (see :func:`read`); never runs code.

    Raises TypeError when ``data`` is not bytes, ValueError for anything that
    is not a valid snapshot archive this version reads.
    """
    snap = _unpacked(data)
    read(snap)
    return snap


def _unpacked(data: Any) -> dict[str, Any]:
    out = unpack(data, FORMAT, VERSION)
    snap = out["data"]
    if snap.get("version") != out["version"] or snap.get("format") != FORMAT:
        raise ValueError("not an ecs-loco snapshot archive: its manifest and its data disagree on format or version")
    return snap


def _check_label(snapshot: Any) -> None:
    if not isinstance(snapshot, dict):
        raise ValueError(f"snapshot must be a dict from Simulation.snapshot() or its bytes, got "
                         f"{type(snapshot).__name__}")
    v = snapshot.get("version")
    if snapshot.get("format") != FORMAT or v != VERSION:
        raise ValueError(f"snapshot must be a dict from Simulation.snapshot() (format {FORMAT!r}, version "
                         f"{VERSION}), got format {snapshot.get('format')!r}, version {v!r}")


# ---------------------------------------------------------------------------- read and check


@dataclass(eq=False)
class Saved:
    """A snapshot read and checked through: what :func:`restore` applies.

    ``data`` is the checked snapshot dict (arrays copied from what was given);
    the other attributes are the objects built from it. Make one with :func:`read`.
    """

    data: dict[str, Any]
    terrain: Terrain | MeshGround | None
    rng_state: dict[str, Any]
    tuning: Tuning
    clips: list[Clip]
    specs: list[CreatureSpec]
    order: list[tuple[int, list[str]]]
    tables: dict[str, dict[str, Any]]


def read(snapshot: dict[str, Any] | bytes | Saved) -> Saved:
    """Check a snapshot (dict or :func:`dumps` bytes) through and build its objects; touches no simulation.

    Raises ValueError naming the first thing wrong (TypeError never: a value
    of the wrong type in a save is a bad save).
    """
    if isinstance(snapshot, Saved):
        return snapshot
    if isinstance(snapshot, (bytes, bytearray, memoryview)):
        snapshot = _unpacked(snapshot)
    _check_label(snapshot)
    # A snapshot with its terrain left out (or None) keeps the ground of the simulation it is restored into;
    # one from before riding or the living body was saved has nothing riding and its bodies start settled.
    keys = _TOP if "terrain" in snapshot else tuple(k for k in _TOP if k != "terrain")
    r = Reader(snapshot, "snapshot", keys + tuple(k for k in _OPTIONAL_TOP if k in snapshot))
    r.number("dt", 0.0, None, lo_open=True)
    r.integer("seed")
    r.integer("tick", 0)
    rng_state = _rng_state(r.get("rng"))
    try:
        tuning = Tuning.from_dict(r.get("tuning"))
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"snapshot.tuning: {exc}") from None
    terrain = ground_from_data(r.get("terrain"), "snapshot.terrain") if r.optional("terrain") else None
    riding = _read_riding(r.get("riding"), "snapshot.riding") if r.optional("riding") else None
    climb = _read_climb(r.get("climb"), "snapshot.climb") if r.optional("climb") else None
    clips = [clip_from_data(c, f"snapshot.clips[{i}]") for i, c in enumerate(r.items("clips"))]
    specs = [spec_from_data(s, f"snapshot.specs[{i}]", clips) for i, s in enumerate(r.items("specs"))]

    order: list[tuple[int, list[str]]] = []
    have: dict[int, set[str]] = {}
    for i, ed in enumerate(r.items("entities")):
        er = Reader(ed, f"snapshot.entities[{i}]", ("id", "components"))
        e = er.integer("id", 1)
        names = [text(n, f"{er.at('components')}[{k}]", tuple(_BY_NAME)) for k, n in enumerate(er.items("components"))]
        if e in have or len(set(names)) != len(names):
            raise ValueError(f"snapshot.entities[{i}]: entity {e} or one of its components is listed twice")
        have[e] = set(names)
        order.append((e, names))
    tables = _read_tables(r.sub("components"), have, len(clips))
    _check_links(tables, have)
    data = dict(snapshot)
    data["riding"] = riding
    data["climb"] = climb
    data["components"] = tables
    data.update(_read_world_rest(r, have))
    data.update(_read_facade(r, have, specs, clips, tables))
    data["living"] = _read_living(r, data["creatures"], specs) if r.optional("living") else None
    return Saved(data, terrain, rng_state, tuning, clips, specs, order, tables)


def _rng_state(d: Any) -> dict[str, Any]:
    r = Reader(d, "snapshot.rng", ("bit_generator", "state", "has_uint32", "uinteger"))
    state = {"bit_generator": r.text("bit_generator"), "state": dict(r.sub("state").d),
             "has_uint32": r.integer("has_uint32", 0, 1), "uinteger": r.integer("uinteger", 0, 2**32 - 1)}
    for k, v in state["state"].items():
        whole(v, f"snapshot.rng.state.{k}", 0)
    try:
        np.random.default_rng().bit_generator.state = state
    except (TypeError, ValueError, KeyError, OverflowError) as exc:
        raise ValueError(f"snapshot.rng is not a state of this numpy's generator: {exc}") from None
    return state


def _read_tables(r: Reader, have: dict[int, set[str]], n_clips: int) -> dict[str, dict[str, Any]]:
    for name in r.d:
        if name not in _BY_NAME:
            raise ValueError(f"snapshot.components has a table {name!r} of no known component")
    tables = {}
    for cls in KNOWN:
        name = cls.__name__
        listed = sorted(e for e, names in have.items() if name in names)
        if name not in r.d:
            if listed:
                raise ValueError(f"snapshot.components lacks the {name} table entities {listed[:3]} list")
            continue
        raw, optional = r.d[name], OPTIONAL_EXTRAS.get(cls, ())
        extras = UNPACKED.get(cls) or ("columns",) + tuple(
            k for k in EXTRAS.get(cls, ()) if k not in optional or (isinstance(raw, dict) and k in raw))
        t = r.sub(name, ("entities",) + extras)
        ents = t.array("entities", "iu", (None,))
        if sorted(ents.tolist()) != listed or len(set(ents.tolist())) != len(ents):
            raise ValueError(f"{t.at('entities')} must list each entity that has a {name} once")
        n = len(ents)
        out: dict[str, Any] = {"entities": ents.astype(np.int64)}
        if cls in UNPACKED:
            out.update(_read_unpacked(cls, t, n))
        else:
            cols = t.sub("columns", tuple(cls._fields))
            out["columns"] = {k: _column(cols, k, f, n) for k, f in cls._fields.items()}
            out.update(_read_extras(cls, t, n, n_clips))
        tables[name] = out
    return tables


def _column(cols: Reader, name: str, f: Any, n: int) -> np.ndarray:
    v = cols.get(name)
    where = cols.at(name)
    if not isinstance(v, np.ndarray) or v.dtype != f.dtype or v.shape != (n, *f.shape):
        got = f"{v.dtype} {v.shape}" if isinstance(v, np.ndarray) else type(v).__name__
        raise ValueError(f"{where} must be {f.dtype} of shape {(n, *f.shape)}, got {got}")
    out = np.array(v)
    if out.dtype.kind == "f":
        # A field whose default is not finite (a "nothing measured yet" mark) may hold infinities; NaN never.
        bad = np.isnan(out) if not np.isfinite(f.default) else ~np.isfinite(out)
        if np.any(bad):
            raise ValueError(f"{where} holds values that are not finite")
    return out


def _read_unpacked(cls: type, t: Reader, n: int) -> dict[str, Any]:
    if cls is Follow:
        spacing = t.array("spacing", "f", (n,))
        if np.any(spacing <= 0):
            raise ValueError(f"{t.at('spacing')} must be > 0")
        return {"leader": t.array("leader", "iu", (n,)).astype(np.int64), "spacing": spacing}
    lo, hi = _unragged(t, "hinge_min_deg", n, (None,)), _unragged(t, "hinge_max_deg", n, (None,))
    cone = t.array("cone_deg", "f", (n,))
    limits = [limits_from_data({"hinge_min_deg": lo[i], "hinge_max_deg": hi[i], "cone_deg": float(cone[i])},
                               f"{t.where}[{i}]") for i in range(n)]
    return {"limits": limits}


def _read_extras(cls: type, t: Reader, n: int, n_clips: int) -> dict[str, Any]:
    if cls is Body:
        return {"starting_pattern": t.array("starting_pattern", "b", (n,))}
    if cls is Autopilot:
        out = _unragged(t, "waypoints", n, (None, 2))
        for i, a in enumerate(out):
            if len(a) < 1:
                raise ValueError(f"{t.at('waypoints')}[{i}] must hold at least one waypoint")
            a.setflags(write=False)
        return {"waypoints": out}
    if cls is KeyframeAnimation:
        clip = [whole(c, f"{t.at('clip')}[{i}]", 0, n_clips - 1) for i, c in enumerate(t.items("clip", n))]
        pose = _unragged(t, "pose", n, (None, None, 3))
        return {"clip": clip, "pose": pose}
    if cls is not Limb:
        return {}
    out = {
        "body": t.array("body", "iu", (n,)).astype(np.int64),
        "opposite": t.array("opposite", "iu", (n,)).astype(np.int64),
        "name": [text(v, f"{t.at('name')}[{i}]") for i, v in enumerate(t.items("name", n))],
        "side": [text(v, f"{t.at('side')}[{i}]", SIDES) for i, v in enumerate(t.items("side", n))],
        "solver": [text(v, f"{t.at('solver')}[{i}]", SOLVERS) for i, v in enumerate(t.items("solver", n))],
        "neighbours": [],
        "rest_joints": [],
    }
    for i, nb in enumerate(t.items("neighbours", n)):
        if not isinstance(nb, list):
            raise ValueError(f"{t.at('neighbours')}[{i}] must be a list of entity ids, got {type(nb).__name__}")
        out["neighbours"].append(tuple(whole(x, f"{t.at('neighbours')}[{i}]", 1) for x in nb))
    for i, j in enumerate(_unragged(t, "rest_joints", n, (None, 3))):
        where = f"{t.at('rest_joints')}[{i}]"
        if len(j) < 3 or np.any(np.linalg.norm(np.diff(j, axis=0), axis=1) <= 1e-3):
            raise ValueError(f"{where} must be a chain of at least 3 joints with bones longer than 1 mm")
        j.setflags(write=False)
        out["rest_joints"].append(j)
    radii = _unragged(t, "bone_radii", n, (None,)) if "bone_radii" in t.d else [None] * n
    out["bone_radii"] = [None if r is None else check_bone_radii(r, j, f"{t.at('bone_radii')}[{i}]")
                         for i, (r, j) in enumerate(zip(radii, out["rest_joints"]))]
    return out


def _check_links(tables: dict[str, dict[str, Any]], have: dict[int, set[str]]) -> None:
    def need(e: int, comps: tuple[type, ...], where: str) -> None:
        missing = [c.__name__ for c in comps if c.__name__ not in have.get(int(e), ())]
        if missing:
            raise ValueError(f"{where} names entity {int(e)}, which lacks {', '.join(missing)}")

    limb = tables.get("Limb")
    if limb is not None:
        for i in range(len(limb["entities"])):
            need(limb["body"][i], BODY_COMPONENTS, f"snapshot.components.Limb.body[{i}]")
            need(limb["opposite"][i], LIMB_COMPONENTS, f"snapshot.components.Limb.opposite[{i}]")
            for nb in limb["neighbours"][i]:
                need(nb, LIMB_COMPONENTS, f"snapshot.components.Limb.neighbours[{i}]")
    follow = tables.get("Follow")
    if follow is not None:
        for i, leader in enumerate(follow["leader"]):
            need(leader, BODY_COMPONENTS, f"snapshot.components.Follow.leader[{i}]")


def _read_world_rest(r: Reader, have: dict[int, set[str]]) -> dict[str, Any]:
    out = {}
    for key, kinds, shape in (("com", "f", (None, 3)), ("landed", "b", (None,)), ("lifted", "b", (None,))):
        t = r.sub(key, ("entities", "values"))
        ents = t.array("entities", "iu", (None,))
        values = t.array("values", kinds, (len(ents), *shape[1:]))
        unknown = sorted(set(ents.tolist()) - set(have))
        if unknown:
            raise ValueError(f"{t.at('entities')} names entities {unknown[:3]} the snapshot does not hold")
        out[key] = {"entities": ents.astype(np.int64), "values": values}
    return out


def _read_facade(r: Reader, have: dict[int, set[str]], specs: list, clips: list, tables: dict) -> dict[str, Any]:
    used: set[int] = set()
    ids: set[int] = set()

    def claim(e: int, comps: tuple[type, ...], where: str) -> int:
        missing = [c.__name__ for c in comps if c.__name__ not in have.get(e, ())]
        if missing or e in used:
            raise ValueError(f"{where}: entity {e} " + (f"lacks {', '.join(missing)}" if missing else "is used twice"))
        used.add(e)
        return e

    def new_id(v: Any, where: str) -> int:
        cid = whole(v, where, 1)
        if cid in ids:
            raise ValueError(f"{where}: creature id {cid} is used twice")
        ids.add(cid)
        return cid

    creatures = []
    for i, cd in enumerate(r.items("creatures")):
        c = Reader(cd, f"snapshot.creatures[{i}]", ("id", "spec", "bodies", "limbs", "base_step"))
        bodies = [claim(whole(b, c.at("bodies"), 1), BODY_COMPONENTS, c.at("bodies")) for b in c.items("bodies")]
        limbs = [claim(whole(x, c.at("limbs"), 1), LIMB_COMPONENTS, c.at("limbs")) for x in c.items("limbs")]
        if not bodies or len(limbs) < 2:
            raise ValueError(f"{c.where} must have a body and at least two limbs")
        creatures.append({"id": new_id(c.get("id"), c.at("id")), "spec": c.integer("spec", 0, len(specs) - 1),
                          "bodies": bodies, "limbs": limbs,
                          "base_step": c.number("base_step", 0.0, None, lo_open=True)})
    animated = []
    for i, ad in enumerate(r.items("animated")):
        a = Reader(ad, f"snapshot.animated[{i}]", ("id", "spec", "entity", "clip"))
        animated.append({"id": new_id(a.get("id"), a.at("id")), "spec": a.integer("spec", 0, len(specs) - 1),
                         "entity": claim(a.integer("entity", 1), ANIMATED_COMPONENTS, a.at("entity")),
                         "clip": a.integer("clip", 0, len(clips) - 1)})
    gone = [new_id(g, f"snapshot.gone[{i}]") for i, g in enumerate(r.items("gone"))]
    limb_count = sum(1 for names in have.values() if all(c.__name__ in names for c in LIMB_COMPONENTS))
    metrics = _read_metrics(r.sub("metrics", ("creatures", "fields", "values", "tilt", "prev")),
                            [c["id"] for c in creatures], limb_count)
    return {"creatures": creatures, "animated": animated, "gone": gone, "metrics": metrics,
            "record_metrics": r.flag("record_metrics"), "autopilot": r.flag("autopilot")}


def _read_living(r: Reader, creatures: list[dict[str, Any]], specs: list[CreatureSpec]) -> dict[int, Any]:
    """Each saved living state by creature id, checked against the creature's rig and limbs."""
    lr = r.sub("living", ("creatures",))
    by_id = {c["id"]: c for c in creatures}
    out = {}
    for i, ld in enumerate(lr.items("creatures")):
        c = Reader(ld, f"{lr.at('creatures')}[{i}]", ("creature", "state"))
        cid = c.integer("creature", 1)
        made = by_id.get(cid)
        if made is None or cid in out:
            raise ValueError(f"{c.at('creature')}: {cid} is no saved creature, or is listed twice")
        rig = specs[made["spec"]].rig
        if rig is None:
            raise ValueError(f"{c.at('creature')}: creature {cid} has no rig to pose")
        out[cid] = living_from_data(c.get("state"), c.at("state"), rig, len(made["limbs"]))
    return out


def _read_metrics(m: Reader, creature_ids: list[int], limb_count: int) -> dict[str, Any]:
    keys = [whole(k, m.at("creatures"), 1) for k in m.items("creatures")]
    if sorted(keys) != sorted(creature_ids) or len(set(keys)) != len(keys):
        raise ValueError(f"{m.at('creatures')} must list each creature once, got {keys[:5]}")
    fields = m.get("fields")
    # A save from before a measure was added lacks its accumulator: it starts afresh (at 0).
    if (not isinstance(fields, list) or not all(isinstance(f, str) for f in fields) or len(set(fields)) != len(fields)
            or not set(fields) <= set(ACCUMULATORS)
            or "ticks" not in fields):
        raise ValueError(f"{m.at('fields')} must be {list(ACCUMULATORS)}, got {fields!r}")
    c = len(keys)
    saved = m.array("values", "f", (c, len(fields)), finite=False)
    values = np.zeros((c, len(ACCUMULATORS)))
    values[:, ACCUMULATORS.index("margin_min")] = np.inf
    values[:, [ACCUMULATORS.index(f) for f in fields]] = saved
    # Only the running minimum starts at +inf (nothing measured yet).
    unbounded = np.array([f == "margin_min" for f in ACCUMULATORS])
    if np.any(np.isnan(values)) or np.any(~np.isfinite(values[:, ~unbounded])):
        raise ValueError(f"{m.at('values')} holds values that are not finite")
    tilt = m.array("tilt", "iu", (c, TILT_BINS)).astype(np.int64)
    if np.any(tilt < 0):
        raise ValueError(f"{m.at('tilt')} holds negative counts")
    prev = None
    if m.optional("prev"):
        p = m.sub("prev", ("tip", "planted"))
        prev = {"tip": p.array("tip", "f", (limb_count, 3)), "planted": p.array("planted", "b", (limb_count,))}
    return {"creatures": keys, "fields": list(ACCUMULATORS), "values": values, "tilt": tilt, "prev": prev}


# ---------------------------------------------------------------------------- restore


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
