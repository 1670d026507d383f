"""Automatic set-up: a :class:`CreatureSpec` from a skeleton, its skin and its animations.

The thesis's set-up needed the user to pick the body and every limb; here
they are found, on rigs as artists export them:

1. :class:`~ecs_loco.gltf.skeleton.Skeleton`: joints in metres, control bones
   (IK targets, poles, roots, offsets) recognised and left out, the tails of
   bones that point along their local +Y;
2. :mod:`ecs_loco.gltf.legs`: the chains that end in leaves, the body's mirror
   plane, and which chains are legs;
3. :mod:`ecs_loco.gltf.facing`: where the front is (the forward axis lies in
   the mirror plane; its sign from the clips, names and sides);
4. :mod:`ecs_loco.gltf.stance`: rest legs, ride height and walking parameters.

Everything then moves into the body frame (+Z forward, +Y up, +X left). Legs'
sides come from the geometry; names that contradict it are reported, not
followed. What was decided and why is ``spec.rig.setup``
(:class:`~ecs_loco.gltf.report.SetupReport`).
"""

from __future__ import annotations

import pathlib
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components.limb import DEFAULT_HIP_RADIUS, mid_index
from ecs_loco.creatures import BodyPart, CreatureSpec, LimbSpec
from ecs_loco.gltf.facing import decide_facing
from ecs_loco.gltf.file_clips import file_clips, to_body_frame
from ecs_loco.gltf.legs import Candidate, candidate_chains, describe, manual_chains, mirror_plane, select_legs
from ecs_loco.gltf.reader import GltfModel, MeshPart
from ecs_loco.gltf.report import LegReport, SetupReport
from ecs_loco.gltf.rig import Rig
from ecs_loco.gltf.skeleton import Skeleton
from ecs_loco.gltf.stance import settle, walking_params
from ecs_loco.gltf.tuning import SETUP_TUNING, SetupTuning

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["build_spec"]



def build_spec(model: GltfModel, scale: float = 1.0, body: str | None = None, limbs: Sequence[str] | None = None,
               forward: str | Sequence[float] | None = None, tuning: SetupTuning = SETUP_TUNING) -> CreatureSpec:
    """The creature in ``model`` as a validated spec with ``spec.rig`` and ``spec.clips``. See :func:`load_gltf`.

    ``tuning``: the :class:`~ecs_loco.gltf.tuning.SetupTuning` set-up works with.
    """
    where = model.path
    sk = Skeleton(model, scale, tuning)
    if not sk.use.any():
        raise ValueError(f"{where}: no joint of the skin carries any weight")
    heights = sk.pos[sk.use, 1]
    if not float(heights.max() - heights.min()) > 0 and not float(np.ptp(sk.tail[sk.use, 1])) > 0:
        raise ValueError(f"{where}: the skeleton is flat (all weighted joints at one height)")

    chains = candidate_chains(sk) if limbs is None else manual_chains(sk, limbs, where)
    plane = mirror_plane(sk, chains)
    legs = select_legs(sk, chains, plane) if limbs is None else chains
    if limbs is None and len(legs) < 4:
        raise ValueError(_undecided(sk, chains, legs, where))
    for c in legs:
        bones = np.linalg.norm(np.diff(c.points, axis=0), axis=1)
        if np.any(bones <= 1e-3):
            k = int(np.argmin(bones))
            names = [sk.names[j] for j in c.joints] + ["(tail)"]
            raise ValueError(
                f"{where}: degenerate bone {names[k]!r} -> {names[k + 1]!r} in leg {c.name!r} "
                f"({bones[k] * 1000:.3g} mm long at scale {scale:g})"
            )

    facing = decide_facing(sk, legs, plane, forward)
    R = facing.R
    bsk = sk.turned(R)
    points = [c.points @ R.T for c in legs]
    roots = np.array([p[0] for p in points])
    mirror = 0.5 * float(roots[:, 0].max() + roots[:, 0].min())
    span = float(np.ptp(bsk.pos[bsk.use], axis=0).max())
    sides = []
    for c, p in zip(legs, points):
        dx = p[0, 0] - mirror
        if abs(dx) < 1e-3 * span:
            raise ValueError(
                f"{where}: legs cannot be paired left/right: leg {c.name!r} starts on the mirror plane "
                f"(x = {mirror:.3g} m), so it has no side"
            )
        sides.append("left" if dx > 0 else "right")
    left = [c.name for c, s in zip(legs, sides) if s == "left"]
    right = [c.name for c, s in zip(legs, sides) if s == "right"]
    if len(left) != len(right):
        raise ValueError(
            f"{where}: legs cannot be paired left/right: {len(left)} left ({', '.join(left) or 'none'}) "
            f"and {len(right)} right ({', '.join(right) or 'none'})"
        )
    notes = _side_notes(legs, sides)

    if body is not None:
        body_joint = sk.find(body, "body", where)
        body_reason = "given by the caller (body=)"
    else:
        body_joint = sk.common_ancestor([c.joints[0] for c in legs])
        if body_joint < 0:
            raise ValueError(f"{where}: the legs do not hang from one skeleton (no common ancestor joint)")
        body_reason = "the joint every leg hangs from"

    # Body origin: on the mirror plane, at the hips' mean height, midway between front and hind hips.
    origin = np.array([mirror, float(roots[:, 1].mean()), 0.5 * float(roots[:, 2].max() + roots[:, 2].min())])
    bind_chains, maps = [], []
    ground = min(float(bsk.pos[bsk.use, 1].min()), min(float(p[-1, 1]) for p in points))
    height = float(bsk.pos[bsk.use, 1].max()) - ground
    for c, p in zip(legs, points):
        idx = list(c.joints) + [-1] * (len(p) - len(c.joints))
        if p[-1, 1] - ground > tuning.tip_clearance * height and len(p) == len(c.joints):
            # A paw joint above the ground: the foot the solver plants is on the ground below it.
            p = np.vstack([p, [p[-1, 0], ground, p[-1, 2]]])
            idx.append(-1)
        bind_chains.append(p - origin)
        maps.append(np.array(idx, np.int64))
    rests, ride, hip_height, ride_reason, reposed = settle(bind_chains, ground - origin[1], tuning)
    if reposed:
        notes.append("the legs were re-posed to stand; the skin keeps the bind pose's bone directions")

    limb_specs = []
    for c, r, side in zip(legs, rests, sides):
        solver = _solver_for(r, tuning.fabrik_bone_ratio)
        limb_specs.append(LimbSpec(c.name, side, r, hint=_bend_hint(r), weight=1.0, solver=solver))
    # Thesis order: front to hind, left before right in each pair.
    order = sorted(range(len(limb_specs)),
                   key=lambda i: (-round(float(limb_specs[i].rest_joints[0, 2]), 6), limb_specs[i].side != "left"))
    limb_specs = [limb_specs[i] for i in order]
    maps = [maps[i] for i in order]
    limb_bind = {limb_specs[k].name: bind_chains[i] for k, i in enumerate(order)}

    params = walking_params(rests, ride, hip_height, tuning)
    leg_set = {q for m in maps for q in m if q >= 0}
    rig = _make_rig(model, bsk, scale, R, origin, body_joint, {l.name: m for l, m in zip(limb_specs, maps)}, limb_bind)
    parts = _body_parts(bsk, rig, leg_set, origin, height)
    feet = np.array([l.rest_joints[-1] for l in limb_specs])
    spec = CreatureSpec(
        pathlib.Path(where).stem,
        tuple(limb_specs),
        parts,
        body_weight=tuning.body_weight,
        params=params,
        awareness_radius=round(1.2 * float(np.hypot(feet[:, 0], feet[:, 2]).max()), 6),
        leg_radius=_leg_radius(limb_specs, tuning.hip_gap_share),
        rig=rig,
    )
    try:
        spec = spec.validated()
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None
    clips = file_clips(model, spec, rig, scale, R, origin, origin[1] - ground, limb_bind, tuning.clip_rate)
    by_name = {c.name: c for c in legs}
    rig.setup = SetupReport(
        source=str(where), scale=scale, body=sk.names[body_joint], body_reason=body_reason,
        forward=facing.axis_name(), facing_reasons=facing.reasons,
        legs=[LegReport(l.name, l.side, by_name[l.name].named_side,
                        [sk.names[q] if q >= 0 else None for q in m], l.rest_joints[-1].copy(), by_name[l.name].verdict)
              for l, m in zip(limb_specs, maps)],
        candidates=describe(sk, chains),
        helpers=[f"{sk.names[j]} ({why})" for j, why in sorted(sk.helper_reason.items())],
        ride_height=float(params["ride_height"]), ride_reason=ride_reason, params=dict(params),
        clips=sorted(clips), notes=notes, helper_bones=[sk.names[j] for j in sorted(sk.helper_reason)],
    )
    return replace(spec, clips=clips)


def _leg_radius(limbs: list[LimbSpec], share: float) -> float:
    """The legs' thickness at the hip (m): the default, or ``share`` of half the gap between the two nearest
    hips of different legs where that is thinner (hips that coincide are left out: such legs touch there at rest
    whatever their thickness)."""
    hips = np.array([l.rest_joints[0] for l in limbs])
    gap = np.linalg.norm(hips[:, None] - hips[None], axis=2)[np.triu_indices(len(hips), 1)]
    gap = gap[gap > 1e-6]
    thinner = 0.5 * share * float(gap.min()) if gap.size else DEFAULT_HIP_RADIUS
    return DEFAULT_HIP_RADIUS if not 0.0 < thinner < DEFAULT_HIP_RADIUS else round(thinner, 6)


def _undecided(sk: Skeleton, chains: list[Candidate], legs: list[Candidate], where: str) -> str:
    """The refusal when fewer than four legs are found: what was seen, and the override that would decide it."""
    found = ", ".join(c.name for c in legs) or "none"
    msg = (f"{where}: found {len(legs)} leg chain{'s' if len(legs) != 1 else ''} ({found}): "
           f"ecs-loco needs at least two left/right pairs")
    if chains:
        msg += "\nchains seen:\n" + describe(sk, chains)
    guess = [c for c in chains if c.bones >= 2 and not c.on_plane]
    if len(guess) >= 4:
        body = sk.common_ancestor([c.joints[0] for c in guess])
        names = ", ".join(repr(c.name) for c in guess)
        msg += f"\nif these are its legs, pass limbs=[{names}]"
        if body >= 0:
            msg += f" (and body={sk.names[body]!r} for the bone they hang from)"
    else:
        msg += "\npass limbs=[...] naming the first bone of every leg, and body='...' for the bone they hang from"
    return msg


def _side_notes(legs: list[Candidate], sides: list[str]) -> list[str]:
    named = [(c, s) for c, s in zip(legs, sides) if c.named_side]
    wrong = [c.name for c, s in named if c.named_side != s]
    if not wrong:
        return []
    if len(wrong) == len(named):
        return [f"every side name contradicts the geometry ({wrong[0]} lies on the {sides[legs.index(named[0][0])]}, "
                f"seen from behind with +Y up): sides are taken from the geometry"]
    return [f"side names of {', '.join(wrong)} contradict the geometry: sides are taken from the geometry"]


def _solver_for(rest: np.ndarray, ratio: float) -> str:
    """``"fabrik"`` for a leg of three or more bones all at least ``ratio`` of its longest, else ``"auto"``.

    A short last bone is a paw riding on a two-bone leg, which two-bone solves exactly (see :class:`components.Limb`).
    """
    bones = np.linalg.norm(np.diff(rest, axis=0), axis=1)
    if len(bones) >= 3 and bones.min() >= ratio * bones.max():
        return "fabrik"
    return "auto"


def _bend_hint(rest: np.ndarray):
    """A knee pole: the mid joint pushed further the way the rest leg already bends (None if straight)."""
    m = mid_index(rest)
    r, k, t = rest[0], rest[m], rest[-1]
    u = t - r
    u /= max(np.linalg.norm(u), 1e-12)
    bend = (k - r) - ((k - r) @ u) * u
    b = np.linalg.norm(bend)
    if b < 1e-3 * np.linalg.norm(t - r):
        return None
    return k + bend / b * np.linalg.norm(k - r)


def _make_rig(model, sk, scale, R, origin, body_joint, limb_maps, limb_bind) -> Rig:
    bind = to_body_frame(model.bind, R, scale, origin)
    inv = np.linalg.inv(bind)
    local = np.empty_like(bind)
    for j, p in enumerate(sk.parent):
        local[j] = bind[j] if p < 0 else inv[p] @ bind[j]
    meshes = []
    for m in model.meshes:
        meshes.append(MeshPart((m.positions * scale) @ R.T - origin, m.normals @ R.T, m.uvs, m.joints, m.weights,
                               m.indices, m.image, m.base_color))
    return Rig(sk.names, sk.parent.copy(), bind, inv, local, body_joint, limb_maps, meshes, source=model.path,
               limb_bind=limb_bind)


def _body_parts(sk, rig, leg_set, origin, height) -> tuple[BodyPart, ...]:
    """One ellipsoid around what is not leg: the mesh's body vertices, or the body joints."""
    leg = np.zeros(len(sk.names), bool)
    leg[list(leg_set)] = True
    pts = []
    for m in rig.meshes:
        main = m.joints[np.arange(len(m.joints)), np.argmax(m.weights, axis=1)]
        pts.append(m.positions[~leg[main]])
    pts = np.vstack(pts) if pts and sum(len(p) for p in pts) else sk.pos[sk.use & ~leg] - origin
    if len(pts) == 0:
        pts = np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    radii = np.maximum((hi - lo) / 2.0, 0.05 * height)
    center = (hi + lo) / 2.0
    return (BodyPart("body", tuple(round(float(v), 6) for v in center), tuple(round(float(v), 6) for v in radii)),)
