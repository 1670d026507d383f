"""Plain-data forms of what a save holds besides the packed columns, and the checks that read them back.

Each ``*_data`` function turns an object into plain data (dicts, lists, strings,
numbers, numpy arrays; see :mod:`ecs_loco.archive`), each ``*_from_data`` builds
the object again from it, checking every field: a bad value raises
``ValueError`` naming where it is (``snapshot.specs[0].limbs[2].rest_joints``)
and what was found. Objects: :class:`~ecs_loco.CreatureSpec` (with its limbs,
body parts, clips by index, and glTF rig), :class:`~ecs_loco.Clip`,
:class:`~ecs_loco.Terrain`, :class:`~ecs_loco.MeshGround`, :class:`~ecs_loco.components.JointLimits` and
the living body's state of an imported creature (:class:`ecs_loco.rig_pose.LivingState`:
springs, head, layered clip, IK weights).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ecs_loco.components import JointLimits
from ecs_loco.components.limb import DEFAULT_HIP_RADIUS
from ecs_loco.core.clip import Clip
from ecs_loco.core.mesh.ground import TriangleGround
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import BodyPart, CreatureSpec, LimbSpec
from ecs_loco.gltf.reader import MeshPart
from ecs_loco.gltf.rig import Rig, RigAnimation
from ecs_loco.levels import MeshGround
from ecs_loco.rig_pose import Layer, LivingState

__all__ = [
    "Reader",
    "clip_data",
    "clip_from_data",
    "ground_data",
    "ground_from_data",
    "mesh_ground_data",
    "mesh_ground_from_data",
    "limits_data",
    "limits_from_data",
    "living_data",
    "living_from_data",
    "spec_data",
    "spec_from_data",
    "terrain_data",
    "terrain_from_data",
]

#: A shape pattern: a whole number fixes a dimension, None lets it be any size.
Shape = Sequence[int | None]


class Reader:
    """Reads one dict of a save, checking each value; errors name ``where`` and the key.

    Every method raises ``ValueError`` (never anything else) when the value is
    missing or not what is asked for.
    """

    __slots__ = ("d", "where")

    def __init__(self, d: Any, where: str, keys: Sequence[str] | None = None) -> None:
        if not isinstance(d, dict):
            raise ValueError(f"{where} must be a dict, got {type(d).__name__}")
        if keys is not None and set(d) != set(keys):
            extra, missing = sorted(set(d) - set(keys)), sorted(set(keys) - set(d))
            raise ValueError(f"{where} has unexpected keys {extra} or lacks keys {missing}")
        self.d, self.where = d, where

    def at(self, key: str) -> str:
        return f"{self.where}.{key}"

    def get(self, key: str) -> Any:
        if key not in self.d:
            raise ValueError(f"{self.where} lacks {key!r}")
        return self.d[key]

    def sub(self, key: str, keys: Sequence[str] | None = None) -> Reader:
        return Reader(self.get(key), self.at(key), keys)

    def integer(self, key: str, lo: int | None = None, hi: int | None = None) -> int:
        return whole(self.get(key), self.at(key), lo, hi)

    def number(self, key: str, lo: float | None = None, hi: float | None = None, lo_open: bool = False) -> float:
        return real(self.get(key), self.at(key), lo, hi, lo_open)

    def flag(self, key: str) -> bool:
        v = self.get(key)
        if not isinstance(v, bool):
            raise ValueError(f"{self.at(key)} must be a bool, got {v!r}")
        return v

    def text(self, key: str, choices: Sequence[str] | None = None) -> str:
        return text(self.get(key), self.at(key), choices)

    def items(self, key: str, n: int | None = None) -> list:
        v = self.get(key)
        if not isinstance(v, list) or (n is not None and len(v) != n):
            want = "a list" if n is None else f"a list of {n}"
            raise ValueError(f"{self.at(key)} must be {want}, got {_brief(v)}")
        return v

    def array(self, key: str, kinds: str, shape: Shape, finite: bool = True) -> np.ndarray:
        return array(self.get(key), self.at(key), kinds, shape, finite)

    def optional(self, key: str) -> bool:
        """Whether ``key`` holds something (present and not None)."""
        return self.d.get(key) is not None


def whole(v: Any, where: str, lo: int | None = None, hi: int | None = None) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise ValueError(f"{where} must be a whole number, got {_brief(v)}")
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        raise ValueError(f"{where} must be in [{lo}, {hi}], got {v!r}")
    return int(v)


def real(v: Any, where: str, lo: float | None = None, hi: float | None = None, lo_open: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise ValueError(f"{where} must be a number, got {_brief(v)}")
    f = float(v)
    if not math.isfinite(f):
        raise ValueError(f"{where} must be finite, got {v!r}")
    if (lo is not None and (f <= lo if lo_open else f < lo)) or (hi is not None and f > hi):
        raise ValueError(f"{where} must be in {'(' if lo_open else '['}{lo}, {hi}], got {v!r}")
    return f


def text(v: Any, where: str, choices: Sequence[str] | None = None) -> str:
    if not isinstance(v, str):
        raise ValueError(f"{where} must be a string, got {_brief(v)}")
    if choices is not None and v not in choices:
        raise ValueError(f"{where} must be one of {', '.join(map(repr, choices))}, got {v!r}")
    return v


def array(v: Any, where: str, kinds: str, shape: Shape, finite: bool = True) -> np.ndarray:
    """A copy of ``v`` after checking it is an ndarray of dtype kind in ``kinds`` and ``shape``.

    ``kinds``: numpy kind letters (``"f"`` float, ``"iu"`` ints, ``"b"`` bool);
    ints are accepted where floats are asked for and converted. ``finite``
    refuses NaN and infinities in float arrays.
    """
    if not isinstance(v, np.ndarray):
        raise ValueError(f"{where} must be an array, got {_brief(v)}")
    kind = v.dtype.kind
    if kind not in kinds and not ("f" in kinds and kind in "iu"):
        raise ValueError(f"{where} must be an array of kind {kinds!r}, got dtype {v.dtype}")
    if len(v.shape) != len(shape) or any(s is not None and s != n for s, n in zip(shape, v.shape)):
        want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
        raise ValueError(f"{where} must have shape {want}, got {v.shape}")
    out = np.array(v, dtype=np.float64 if "f" in kinds and kind in "iuf" else v.dtype)
    if finite and out.dtype.kind == "f" and not np.all(np.isfinite(out)):
        raise ValueError(f"{where} must be finite")
    return out


def _brief(v: Any) -> str:
    r = repr(v)
    return f"{type(v).__name__} {r[:60]}{'...' if len(r) > 60 else ''}"


def plain(v: Any) -> Any:
    """A numpy scalar as the Python scalar it holds (saves hold plain ints, floats and bools)."""
    return v.item() if isinstance(v, np.generic) else v


# ---------------------------------------------------------------------------- clips, limits, terrain


def clip_data(clip: Clip) -> dict[str, Any]:
    if not isinstance(clip, Clip):
        raise TypeError(f"a save holds clips that are ecs_loco.Clip, got {type(clip).__name__}")
    return {
        "name": str(clip.name),
        "times": np.array(clip.times),
        "joints": np.array(clip.joints),
        "root": np.array(clip.root),
        "section_pos": np.array(clip.section_pos),
        "section_yaw": np.array(clip.section_yaw),
        "loop": bool(clip.loop),
        "section_rotation": None if clip.section_rotation is None else np.array(clip.section_rotation),
    }


def clip_from_data(d: Any, where: str) -> Clip:
    """The clip of :func:`clip_data`, checked (a save from before ``section_rotation`` was saved lacks it)."""
    r = Reader(d, where, _optional(d, ("name", "times", "joints", "root", "section_pos", "section_yaw", "loop"),
                                   ("section_rotation",)))
    try:
        return Clip(
            r.text("name"),
            r.array("times", "f", (None,)),
            r.array("joints", "f", (None, None, None, 3)),
            r.array("root", "f", (None, 3)),
            r.array("section_pos", "f", (None, None, 3)),
            r.array("section_yaw", "f", (None, None)),
            loop=r.flag("loop"),
            section_rotation=(r.array("section_rotation", "f", (None, None, 3, 3))
                              if r.optional("section_rotation") else None),
        )
    except TypeError as exc:
        raise ValueError(f"{where}: {exc}") from None


def limits_data(lim: JointLimits) -> dict[str, Any]:
    return {
        "hinge_min_deg": np.array(lim.hinge_min_deg),
        "hinge_max_deg": np.array(lim.hinge_max_deg),
        "cone_deg": float(lim.cone_deg),
    }


def limits_from_data(d: Any, where: str) -> JointLimits:
    r = Reader(d, where, ("hinge_min_deg", "hinge_max_deg", "cone_deg"))
    try:
        return JointLimits(r.array("hinge_min_deg", "f", (None,)), r.array("hinge_max_deg", "f", (None,)),
                           r.number("cone_deg"))
    except TypeError as exc:
        raise ValueError(f"{where}: {exc}") from None


_OBSTACLES = ("kind", "center", "size", "yaw_deg", "radius", "untraversable")


def ground_data(ground: Any) -> dict[str, Any] | None:
    """The saved form of a ground: :func:`terrain_data` for a :class:`Terrain`, :func:`mesh_ground_data` for a
    mesh ground (:class:`~ecs_loco.MeshGround`), None for any other :class:`~ecs_loco.Ground` (a game's own
    ground is the game's to save; restoring needs it passed in)."""
    if isinstance(ground, Terrain):
        return terrain_data(ground)
    if isinstance(ground, TriangleGround):
        return mesh_ground_data(ground)
    return None


def ground_from_data(d: Any, where: str) -> Terrain | MeshGround:
    """The ground :func:`ground_data` saved: a :class:`~ecs_loco.MeshGround` where ``d`` says ``"kind": "mesh"``,
    else a :class:`Terrain`. ValueError naming where for anything wrong."""
    if isinstance(d, dict) and "kind" in d:
        return mesh_ground_from_data(d, where)
    return terrain_from_data(d, where)


def terrain_data(t: Terrain) -> dict[str, Any]:
    """A :class:`Terrain`: its height samples, grid, reported bounds, obstacle records and material."""
    obs = t.obstacles
    return {
        "material": t.material,
        "heights": np.array(t.heights, np.float64),
        "cell_size": float(t.cell_size),
        "origin": [float(v) for v in t.origin],
        "bounds": [float(v) for v in t.footprint()],
        "obstacles": {
            "kind": [str(k) for k in obs["kind"]],
            "center": np.array(obs["center"], np.float64).reshape(-1, 3),
            "size": np.array(obs["size"], np.float64).reshape(-1, 3),
            "yaw_deg": np.array(obs["yaw_deg"], np.float64),
            "radius": np.array(obs["radius"], np.float64),
            "untraversable": np.array(obs["untraversable"], bool),
        },
    }


def terrain_from_data(d: Any, where: str) -> Terrain:
    # A save from before materials were saved has none.
    r = Reader(d, where, _optional(d, ("heights", "cell_size", "origin", "bounds", "obstacles"), ("material",)))
    material = None if not r.optional("material") else r.text("material")
    heights = r.array("heights", "f", (None, None))
    cell = r.number("cell_size", 0.0, None, lo_open=True)
    origin = [real(v, f"{r.at('origin')}[{i}]") for i, v in enumerate(r.items("origin", 2))]
    bounds = [real(v, f"{r.at('bounds')}[{i}]") for i, v in enumerate(r.items("bounds", 4))]
    o = r.sub("obstacles", _OBSTACLES)
    kinds = [text(k, f"{o.at('kind')}[{i}]", ("box", "sphere")) for i, k in enumerate(o.items("kind"))]
    n = len(kinds)
    center, size = o.array("center", "f", (n, 3)), o.array("size", "f", (n, 3))
    yaw, radius = o.array("yaw_deg", "f", (n,)), o.array("radius", "f", (n,))
    unt = o.array("untraversable", "b", (n,))
    try:
        t = Terrain.from_heights(heights, cell, origin)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None
    grid = t.footprint()
    span = max(grid[1] - grid[0], grid[3] - grid[2])
    slack = 1e-9 * span
    inside = (grid[0] - slack <= bounds[0] < bounds[1] <= grid[1] + slack
              and grid[2] - slack <= bounds[2] < bounds[3] <= grid[3] + slack)
    if not inside:
        raise ValueError(f"{r.at('bounds')} {bounds} must be ordered and lie on the height grid {list(grid)}")
    # The centred constructors report exactly +-size/2, which the grid's own extent may miss by an ulp;
    # Terrain has no public setter for that.
    t._bounds = tuple(bounds)
    try:
        for i, kind in enumerate(kinds):
            if kind == "box":
                t.add_box(center[i], size[i], yaw_deg=float(yaw[i]), untraversable=bool(unt[i]))
            else:
                t.add_sphere(center[i], float(radius[i]), untraversable=bool(unt[i]))
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{o.where}[{i}]: {exc}") from None
    t.material = material
    return t


# ---------------------------------------------------------------------------- mesh grounds

_MESH_GROUND = ("kind", "next_id", "meshes")
_GROUND_MESH = ("id", "name", "vertices", "faces", "rows", "climbable", "untraversable", "raised", "moving",
                "material", "matrix")


def mesh_ground_data(g: TriangleGround) -> dict[str, Any]:
    """A mesh ground: every mesh's triangles (as given), face rows, flags, material and transform, and the next id."""
    meshes, next_id = g.saved_meshes()
    return {"kind": "mesh", "next_id": int(next_id), "meshes": [{
        "id": int(m["id"]), "name": str(m["name"]),
        "vertices": np.array(m["vertices"], np.float64), "faces": np.array(m["faces"], np.int64),
        "rows": np.array(m["rows"], np.int64),
        "climbable": bool(m["climbable"]), "untraversable": bool(m["untraversable"]), "raised": bool(m["raised"]),
        "moving": bool(m["moving"]), "material": m["material"], "matrix": np.array(m["matrix"], np.float64),
    } for m in meshes]}


def mesh_ground_from_data(d: Any, where: str) -> MeshGround:
    """The :class:`~ecs_loco.MeshGround` :func:`mesh_ground_data` saved (same ids, trees and transforms).

    ValueError naming where for a wrong key, type, shape or value, a bad mesh
    (NaN vertices, faces out of range, degenerate faces, a matrix that is not
    rigid) or ids out of order.
    """
    r = Reader(d, where, _MESH_GROUND)
    r.text("kind", ("mesh",))
    next_id = r.integer("next_id", 0)
    meshes = []
    for i, m in enumerate(r.items("meshes")):
        mr = Reader(m, f"{r.at('meshes')}[{i}]", _GROUND_MESH)
        meshes.append({
            "id": mr.integer("id", 0), "name": mr.text("name"),
            "vertices": mr.array("vertices", "f", (None, 3)), "faces": mr.array("faces", "iu", (None, 3)),
            "rows": mr.array("rows", "iu", (None,)),
            "climbable": mr.flag("climbable"), "untraversable": mr.flag("untraversable"), "raised": mr.flag("raised"),
            "moving": mr.flag("moving"), "material": mr.text("material") if mr.optional("material") else None,
            "matrix": mr.array("matrix", "f", (4, 4)),
        })
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # a saved mesh holds no degenerate face: one is a bad save
            return MeshGround.from_saved_meshes(meshes, next_id)
    except (TypeError, ValueError, UserWarning) as exc:
        raise ValueError(f"{where}: {exc}") from None


# ---------------------------------------------------------------------------- creature specs

_SPEC = ("name", "limbs", "parts", "body_weight", "params", "sections", "section_spacing", "awareness_radius",
         "starting_pattern", "clips", "rig")
_LIMB = ("name", "side", "rest_joints", "hint", "weight", "section", "solver", "limits")
_PART = ("name", "center", "radii", "section")
_RIG = ("names", "parents", "bind", "inverse_bind", "local_bind", "body_joint", "limb_joints", "meshes",
        "animations", "source")
_MESH = ("positions", "normals", "uvs", "joints", "weights", "indices", "image", "base_color")


def _optional(d: Any, keys: tuple[str, ...], newer: tuple[str, ...]) -> tuple[str, ...]:
    """``keys`` and those of ``newer`` that ``d`` holds: a save from before they were added lacks them."""
    return keys + tuple(k for k in newer if isinstance(d, dict) and k in d)


def spec_data(spec: CreatureSpec, clip_index: Callable[[Clip], int]) -> dict[str, Any]:
    """A :class:`CreatureSpec`; its clips become indices from ``clip_index`` (saved once, shared)."""
    limbs = []
    for limb in spec.limbs:
        lim = limb.limits
        limbs.append({
            "name": str(limb.name),
            "side": str(limb.side),
            "rest_joints": np.array(limb.rest_joints, np.float64),
            "hint": None if limb.hint is None else np.array(limb.hint, np.float64),
            "weight": float(limb.weight),
            "section": int(limb.section),
            "solver": str(limb.solver),
            "limits": lim if lim is None or isinstance(lim, str) else limits_data(lim),
            "bone_radii": None if limb.bone_radii is None else np.array(limb.bone_radii, np.float64),
        })
    parts = [{"name": str(p.name), "center": [float(v) for v in p.center], "radii": [float(v) for v in p.radii],
              "section": int(p.section)} for p in spec.parts]
    return {
        "name": str(spec.name),
        "limbs": limbs,
        "parts": parts,
        "body_weight": float(spec.body_weight),
        "params": {str(k): plain(v) for k, v in spec.params.items()},
        "sections": int(spec.sections),
        "section_spacing": float(spec.section_spacing),
        "awareness_radius": float(spec.awareness_radius),
        "starting_pattern": bool(spec.starting_pattern),
        "leg_radius": float(spec.leg_radius),
        "clips": {str(k): clip_index(c) for k, c in spec.clips.items()},
        "rig": None if spec.rig is None else _rig_data(spec.rig),
    }


def spec_from_data(d: Any, where: str, clips: Sequence[Clip]) -> CreatureSpec:
    """The spec of :func:`spec_data`, checked and validated (``clips`` resolves its clip indices)."""
    r = Reader(d, where, _optional(d, _SPEC, ("leg_radius",)))
    limbs = []
    for i, ld in enumerate(r.items("limbs")):
        lr = Reader(ld, f"{r.at('limbs')}[{i}]", _optional(ld, _LIMB, ("bone_radii",)))
        lim = ld["limits"]
        if lim is not None and lim != "default":
            lim = limits_from_data(lim, lr.at("limits"))
        limbs.append(LimbSpec(
            name=lr.text("name"),
            side=lr.text("side", ("left", "right")),
            rest_joints=lr.array("rest_joints", "f", (None, 3)),
            hint=lr.array("hint", "f", (3,)) if lr.optional("hint") else None,
            weight=lr.number("weight", 0.0, 10.0),
            section=lr.integer("section", 0),
            solver=lr.text("solver", ("auto", "two_bone", "fabrik")),
            limits=lim,
            bone_radii=lr.array("bone_radii", "f", (None,)) if lr.optional("bone_radii") else None,
        ))
    parts = []
    for i, pd in enumerate(r.items("parts")):
        pr = Reader(pd, f"{r.at('parts')}[{i}]", _PART)
        parts.append(BodyPart(
            pr.text("name"),
            tuple(real(v, f"{pr.at('center')}[{k}]") for k, v in enumerate(pr.items("center", 3))),
            tuple(real(v, f"{pr.at('radii')}[{k}]") for k, v in enumerate(pr.items("radii", 3))),
            pr.integer("section", 0),
        ))
    params: dict[str, Any] = {}
    pr = r.sub("params")
    for k, v in pr.d.items():
        params[k] = v if isinstance(v, bool) else real(v, pr.at(k))
    cr = r.sub("clips")
    spec_clips = {k: clips[whole(i, cr.at(k), 0, len(clips) - 1)] for k, i in cr.d.items()}
    spec = CreatureSpec(
        name=r.text("name"),
        limbs=tuple(limbs),
        parts=tuple(parts),
        body_weight=r.number("body_weight"),
        params=params,
        sections=r.integer("sections", 1),
        section_spacing=r.number("section_spacing"),
        awareness_radius=r.number("awareness_radius", 0.0, None, lo_open=True),
        starting_pattern=r.flag("starting_pattern"),
        leg_radius=(r.number("leg_radius", 0.0, None, lo_open=True) if r.optional("leg_radius")
                    else DEFAULT_HIP_RADIUS),
        clips=spec_clips,
        rig=_rig_from_data(r.get("rig"), r.at("rig")) if r.optional("rig") else None,
    )
    try:
        spec.validated()
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None
    return spec


def _rig_data(rig: Rig) -> dict[str, Any]:
    if not isinstance(rig, Rig):
        raise TypeError(f"a save holds rigs that are ecs_loco.gltf.rig.Rig, got {type(rig).__name__}")
    return {
        "names": [str(n) for n in rig.names],
        "parents": np.array(rig.parents),
        "bind": np.array(rig.bind),
        "inverse_bind": np.array(rig.inverse_bind),
        "local_bind": np.array(rig.local_bind),
        "body_joint": int(rig.body_joint),
        "limb_joints": {str(k): np.array(v) for k, v in rig.limb_joints.items()},
        "meshes": [{k: (None if getattr(m, k) is None else np.array(getattr(m, k))) for k in _MESH}
                   for m in rig.meshes],
        "animations": {str(k): {"times": np.array(a.times), "mats": np.array(a.mats)} for k, a in rig.animations.items()},
        "source": str(rig.source),
    }


def _rig_from_data(d: Any, where: str) -> Rig:
    r = Reader(d, where, _RIG)
    names = [text(v, f"{r.at('names')}[{i}]") for i, v in enumerate(r.items("names"))]
    n = len(names)

    def keep(a: np.ndarray, kinds: str, shape: Shape, at: str) -> np.ndarray:
        out = array(a, at, kinds, shape)
        return out if out.dtype == a.dtype else a.astype(a.dtype)  # drawing code keeps the file's dtypes

    lj = r.sub("limb_joints")
    meshes = []
    for i, md in enumerate(r.items("meshes")):
        m = Reader(md, f"{r.at('meshes')}[{i}]", _MESH)
        v = m.get("positions").shape[0] if isinstance(m.get("positions"), np.ndarray) else None
        meshes.append(MeshPart(
            keep(m.get("positions"), "f", (v, 3), m.at("positions")),
            keep(m.get("normals"), "f", (v, 3), m.at("normals")),
            keep(m.get("uvs"), "f", (v, 2), m.at("uvs")),
            keep(m.get("joints"), "iu", (v, 4), m.at("joints")),
            keep(m.get("weights"), "f", (v, 4), m.at("weights")),
            keep(m.get("indices"), "iu", (None,), m.at("indices")),
            keep(m.get("image"), "u", (None, None, 4), m.at("image")) if m.optional("image") else None,
            keep(m.get("base_color"), "f", (4,), m.at("base_color")),
        ))
    animations = {}
    ar = r.sub("animations")
    for k in ar.d:
        a = ar.sub(k, ("times", "mats"))
        times = a.array("times", "f", (None,))
        animations[k] = RigAnimation(times, a.array("mats", "f", (len(times), n, 4, 4)))
    return Rig(
        names=names,
        parents=r.array("parents", "iu", (n,)),
        bind=r.array("bind", "f", (n, 4, 4)),
        inverse_bind=r.array("inverse_bind", "f", (n, 4, 4)),
        local_bind=r.array("local_bind", "f", (n, 4, 4)),
        body_joint=r.integer("body_joint", 0, max(n - 1, 0)),
        limb_joints={k: lj.array(k, "iu", (None,)) for k in lj.d},
        meshes=meshes,
        animations=animations,
        source=r.text("source"),
    )


# ---------------------------------------------------------------------------- the living body of an imported rig

_LIVING = ("look", "bob", "tips", "velocities", "targets", "fresh", "target", "layer", "ik_weight", "ik_goal", "ik_rate")
_LAYER = ("name", "clip", "times", "mats", "bones", "weight", "start_tick")


def living_data(state: LivingState, rig: Rig) -> dict[str, Any]:
    """One creature's :class:`~ecs_loco.rig_pose.LivingState` (its head entity is not saved: restore sets it).

    A layered clip that is one of ``rig``'s own animations is saved by name;
    any other (a :class:`~ecs_loco.gltf.rig.RigAnimation` the game made) by its keys.
    """
    if not isinstance(state, LivingState):
        raise TypeError(f"a save holds living states that are ecs_loco.rig_pose.LivingState, got {type(state).__name__}")
    layer = None
    if state.layer is not None:
        lay = state.layer
        own = rig.animations.get(lay.name) is lay.animation
        layer = {
            "name": str(lay.name),
            "clip": str(lay.name) if own else None,
            "times": None if own else np.array(lay.animation.times, np.float64),
            "mats": None if own else np.array(lay.animation.mats, np.float64),
            "bones": np.array(lay.bones, bool),
            "weight": float(lay.weight),
            "start_tick": int(lay.start_tick),
        }

    def opt(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else np.array(a, np.float64)

    return {
        "look": np.array(state.look, np.float64),
        "bob": float(state.bob),
        "tips": np.array(state.tips, np.float64),
        "velocities": np.array(state.velocities, np.float64),
        "targets": np.array(state.targets, np.float64),
        "fresh": bool(state.fresh),
        "target": opt(state.target),
        "layer": layer,
        "ik_weight": opt(state.ik_weight),
        "ik_goal": opt(state.ik_goal),
        "ik_rate": opt(state.ik_rate),
    }


def living_from_data(d: Any, where: str, rig: Rig, limb_count: int) -> LivingState:
    """The state of :func:`living_data`, checked against the creature's ``rig`` and ``limb_count``.

    Its ``entity`` is 0 until restore sets the creature's head. A layered
    clip saved by name must be one of ``rig.animations`` (the restored state
    plays that very animation); IK weights and their goals lie in [0, 1],
    rates are >= 0. Raises ValueError naming the first thing wrong.
    """
    r = Reader(d, where, _LIVING)
    tips = r.array("tips", "f", (None, 3))
    F = len(tips)
    look = r.array("look", "f", (2,))
    state = LivingState(0, look, r.number("bob"), tips, r.array("velocities", "f", (F, 3)),
                        r.array("targets", "f", (F, 3)), fresh=r.flag("fresh"))
    state.target = r.array("target", "f", (3,)) if r.optional("target") else None
    ik = {}
    for key, hi in (("ik_weight", 1.0), ("ik_goal", 1.0), ("ik_rate", None)):
        if r.optional(key):
            a = r.array(key, "f", (limb_count,))
            if np.any(a < 0.0) or (hi is not None and np.any(a > hi)):
                want = "in [0, 1]" if hi is not None else ">= 0"
                raise ValueError(f"{r.at(key)} must be {want}, got {a}")
            ik[key] = a
        else:
            ik[key] = None
    if (ik["ik_goal"] is None) != (ik["ik_rate"] is None) or (ik["ik_goal"] is not None and ik["ik_weight"] is None):
        raise ValueError(f"{where}: ik_goal and ik_rate are saved together, with ik_weight")
    state.ik_weight, state.ik_goal, state.ik_rate = ik["ik_weight"], ik["ik_goal"], ik["ik_rate"]
    if r.optional("layer"):
        lr = r.sub("layer", _LAYER)
        name = lr.text("name")
        if lr.optional("clip"):
            clip = lr.text("clip", tuple(rig.animations))
            animation = rig.animations[clip]
        else:
            times = lr.array("times", "f", (None,))
            if len(times) < 2 or times[0] != 0.0 or np.any(np.diff(times) <= 0):
                raise ValueError(f"{lr.at('times')} must start at 0 and increase strictly, with at least 2 keys")
            animation = RigAnimation(times, lr.array("mats", "f", (len(times), rig.joint_count, 4, 4)))
        state.layer = Layer(name, animation, lr.array("bones", "b", (rig.joint_count,)),
                            lr.number("weight", 0.0, 1.0), lr.integer("start_tick"))
    return state
