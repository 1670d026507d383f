"""Reading a snapshot: every key checked, every object it describes built, no simulation touched.

:func:`read` turns a snapshot dict (or its archive bytes) into a :class:`Saved`
that :func:`ecs_loco.snapshot_restore.restore` applies, or raises ValueError
naming the first thing wrong.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ecs_loco.codecs import (
    Reader,
    clip_from_data,
    ground_from_data,
    limits_from_data,
    living_from_data,
    spec_from_data,
    text,
    whole,
)
from ecs_loco.components import Autopilot, Body, Follow, KeyframeAnimation, Limb
from ecs_loco.components.limb import SIDES, SOLVERS, check_bone_radii
from ecs_loco.core.clip import Clip
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import CreatureSpec
from ecs_loco.levels import MeshGround
from ecs_loco.metrics import ACCUMULATORS, TILT_BINS
from ecs_loco.snapshot_format import (
    EXTRAS,
    KNOWN,
    OPTIONAL_EXTRAS,
    UNPACKED,
    _BY_NAME,
    _CLIMB,
    _OPTIONAL_TOP,
    _PATHS,
    _RIDING,
    _RIDING_AIR,
    _TOP,
    _TOUCH,
    _check_label,
    _unpacked,
    _unragged,
)
from ecs_loco.systems.resources import ANIMATED_COMPONENTS, BODY_COMPONENTS, LIMB_COMPONENTS
from ecs_loco.systems.tuning import Tuning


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


def _read_touch(d: Any, where: str, tick: int) -> dict[str, Any]:
    """The checked ``touch`` of a snapshot taken at ``tick`` (see
    :meth:`ecs_loco.systems.stepping.touch.TouchMemory.state`)."""
    r = Reader(d, where, _TOUCH)
    limbs = r.array("limbs", "iu", (None,)).astype(np.int64)
    if len(set(limbs.tolist())) != len(limbs) or np.any(limbs < 1):
        raise ValueError(f"{where}.limbs: entity ids must be >= 1 and listed once")
    out = {"limbs": limbs, "tick": r.integer("tick", 0, tick - 1)}
    out["since"] = r.integer("since", 0, out["tick"])
    out["seen"] = r.array("seen", "f", (len(limbs), None, 3))
    out["now"] = r.array("now", "f", out["seen"].shape)
    if out["seen"].shape[1] < 2:
        raise ValueError(f"{where}.seen: every chain has at least two joints, got shape {out['seen'].shape}")
    return out


def _check_touch_limbs(touch: dict[str, Any], limbs: dict[str, Any] | None) -> None:
    """The saved touch memory names every saved limb once, with the joints of the longest chain."""
    ents = [] if limbs is None else limbs["entities"].tolist()
    if sorted(touch["limbs"].tolist()) != sorted(ents):
        raise ValueError(f"snapshot.touch.limbs must list each limb entity once, got {touch['limbs'][:4]}")
    jmax = max((len(j) for j in limbs["rest_joints"]), default=0) if limbs is not None else 0
    if touch["seen"].shape[1] != jmax:
        raise ValueError(f"snapshot.touch.seen must hold {jmax} joints per limb (the longest chain), got "
                         f"shape {touch['seen'].shape}")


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
    touch = _read_touch(r.get("touch"), "snapshot.touch", r.d["tick"]) if r.optional("touch") else None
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
    data["touch"] = touch
    data["components"] = tables
    data.update(_read_world_rest(r, have))
    if touch is not None:
        _check_touch_limbs(touch, tables.get("Limb"))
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

