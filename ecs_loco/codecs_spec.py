"""The saved form of a creature: its :class:`~ecs_loco.CreatureSpec` (limbs, body parts, clips by index, glTF
rig), its clips (:class:`~ecs_loco.Clip`) and its joint limits (:class:`~ecs_loco.components.JointLimits`)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ecs_loco.codecs_checks import Reader, Shape, _optional, array, plain, real, text, whole
from ecs_loco.components import JointLimits
from ecs_loco.components.limb import DEFAULT_HIP_RADIUS
from ecs_loco.core.clip import Clip
from ecs_loco.creatures import BodyPart, CreatureSpec, LimbSpec
from ecs_loco.gltf.reader import MeshPart
from ecs_loco.gltf.rig import Rig, RigAnimation

__all__ = ["clip_data", "clip_from_data", "limits_data", "limits_from_data", "spec_data", "spec_from_data"]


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


_SPEC = ("name", "limbs", "parts", "body_weight", "params", "sections", "section_spacing", "awareness_radius",
         "starting_pattern", "clips", "rig")
_LIMB = ("name", "side", "rest_joints", "hint", "weight", "section", "solver", "limits")
_PART = ("name", "center", "radii", "section")
_RIG = ("names", "parents", "bind", "inverse_bind", "local_bind", "body_joint", "limb_joints", "meshes",
        "animations", "source")
_MESH = ("positions", "normals", "uvs", "joints", "weights", "indices", "image", "base_color")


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
