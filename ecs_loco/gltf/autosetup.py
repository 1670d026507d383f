"""Automatic set-up: a :class:`CreatureSpec` from a skeleton and its bind pose alone.

The thesis's set-up needed the user to pick the body and every limb; here
they are found. A *leg* is a chain of weighted joints that ends in a leaf
near the ground, well below where the chain starts. Walking up from such a
leaf, the chain stops at the first joint where the skeleton branches (the
joint the leg hangs from). Tails, heads, jaws and abdomens end high; arms of
an upright creature end high; fingers and toes under one paw collapse into
that paw. Joints that carry no skin weight (roots, hip offsets, IK targets)
are skipped. The body bone is the lowest common ancestor of the legs.
"""

from __future__ import annotations

import math
import pathlib
from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components.limb import mid_index
from ecs_loco.core.clip import Clip
from ecs_loco.creatures import BodyPart, CreatureSpec, LimbSpec
from ecs_loco.gltf.reader import GltfModel, MeshPart, sample_locals, world_matrices
from ecs_loco.gltf.rig import Rig, RigAnimation

if TYPE_CHECKING:
    from collections.abc import Sequence

#: A leaf whose height above the ground is under this fraction of the creature's height is a foot.
FOOT_BAND = 0.2
#: A leg's leaf must lie this fraction of its root's height (above the ground) below the root.
MIN_DROP = 0.3
#: A foot joint higher than this fraction of the creature's height gets a virtual tip on the ground.
TIP_CLEARANCE = 0.02
#: Legs are settled so each hip is at most this fraction of its leg's two-bone reach above its foot.
REST_STRETCH = 0.9
#: Body weight relative to a limb's: "a little heavier".
BODY_WEIGHT = 1.25
#: Keyframes per second when a file's animation is resampled into a clip.
CLIP_RATE = 60.0


class _Skeleton:
    """The joints of a model in metres, with the relations set-up asks about."""

    def __init__(self, model: GltfModel, scale: float) -> None:
        self.model = model
        self.names = model.joint_names()
        self.parent = model.joint_parents()
        self.pos = model.bind[:, :3, 3] * scale
        n = len(self.names)
        self.children: list[list[int]] = [[] for _ in range(n)]
        for j, p in enumerate(self.parent):
            if p >= 0:
                self.children[p].append(j)
        w = model.influence
        self.weighted = w > 1e-4 * max(float(w.max(initial=0.0)), 1e-12)
        # Does a joint's subtree (itself excluded) hold any weighted joint?
        self.heavy_below = np.zeros(n, bool)
        for j in self._post_order():
            self.heavy_below[j] = any(self.weighted[c] or self.heavy_below[c] for c in self.children[j])

    def _post_order(self) -> list[int]:
        out, stack = [], [(j, False) for j in range(len(self.names)) if self.parent[j] < 0]
        while stack:
            j, seen = stack.pop()
            if seen:
                out.append(j)
            else:
                stack.append((j, True))
                stack.extend((c, False) for c in self.children[j])
        return out

    def leaves_under(self, j: int) -> list[int]:
        out, stack = [], [j]
        while stack:
            k = stack.pop()
            if self.weighted[k] and not self.heavy_below[k]:
                out.append(k)
            stack.extend(self.children[k])
        return out

    def branches(self, j: int) -> list[int]:
        """Children of ``j`` that lead to weighted joints."""
        return [c for c in self.children[j] if self.weighted[c] or self.heavy_below[c]]

    def ancestors(self, j: int) -> list[int]:
        out, p = [], self.parent[j]
        while p >= 0:
            out.append(int(p))
            p = self.parent[p]
        return out

    def find(self, name: str, what: str, where: str) -> int:
        if name in self.names:
            return self.names.index(name)
        near = [n for n in self.names if name.lower() in n.lower()]
        hint = f"; did you mean {', '.join(near[:5])}?" if near else f"; joints: {', '.join(self.names[:40])}"
        raise ValueError(f"{where}: {what} {name!r} is not a joint of the skin{hint}")


def build_spec(model: GltfModel, scale: float = 1.0, body: str | None = None,
               limbs: Sequence[str] | None = None) -> CreatureSpec:
    """The creature in ``model`` as a validated spec with ``spec.rig`` and ``spec.clips``. See :func:`load_gltf`."""
    where = model.path
    sk = _Skeleton(model, scale)
    if not sk.weighted.any():
        raise ValueError(f"{where}: no joint of the skin carries any weight")
    heights = sk.pos[sk.weighted, 1]
    ground = float(heights.min())
    height = float(heights.max()) - ground
    if not height > 0:
        raise ValueError(f"{where}: the skeleton is flat (all weighted joints at one height)")

    chains = _manual_chains(sk, limbs, where) if limbs is not None else _find_chains(sk, ground, height)
    if limbs is None and len(chains) < 4:
        found = ", ".join(sk.names[c[0]] for c in chains) or "none"
        raise ValueError(
            f"{where}: found {len(chains)} leg chain{'s' if len(chains) != 1 else ''} ({found}): "
            f"ecs-loco needs at least two left/right pairs"
        )
    for c in chains:
        bones = np.linalg.norm(np.diff(sk.pos[c], axis=0), axis=1)
        if np.any(bones <= 1e-3):
            k = int(np.argmin(bones))
            raise ValueError(
                f"{where}: degenerate bone {sk.names[c[k]]!r} -> {sk.names[c[k + 1]]!r} in leg {sk.names[c[0]]!r} "
                f"({bones[k] * 1000:.3g} mm long at scale {scale:g})"
            )

    roots = sk.pos[[c[0] for c in chains]]
    mirror = 0.5 * float(roots[:, 0].max() + roots[:, 0].min())
    span = float(np.ptp(sk.pos[sk.weighted], axis=0).max())
    sides = []
    for c in chains:
        dx = sk.pos[c[0], 0] - mirror
        if abs(dx) < 1e-3 * span:
            raise ValueError(
                f"{where}: legs cannot be paired left/right: leg {sk.names[c[0]]!r} starts on the mirror plane "
                f"(x = {mirror:.3g} m), so it has no side"
            )
        sides.append("left" if dx > 0 else "right")
    left = [sk.names[c[0]] for c, s in zip(chains, sides) if s == "left"]
    right = [sk.names[c[0]] for c, s in zip(chains, sides) if s == "right"]
    if len(left) != len(right):
        raise ValueError(
            f"{where}: legs cannot be paired left/right: {len(left)} left ({', '.join(left) or 'none'}) "
            f"and {len(right)} right ({', '.join(right) or 'none'})"
        )

    if body is not None:
        body_joint = sk.find(body, "body", where)
    else:
        body_joint = _common_ancestor(sk, [c[0] for c in chains])
        if body_joint < 0:
            raise ValueError(f"{where}: the legs do not hang from one skeleton (no common ancestor joint)")

    # Body origin: on the mirror plane, at the hips' mean height, midway between front and hind hips.
    origin = np.array([mirror, float(roots[:, 1].mean()), 0.5 * float(roots[:, 2].max() + roots[:, 2].min())])
    rests, maps = [], []
    for c in chains:
        joints = sk.pos[c]
        idx = list(c)
        if joints[-1, 1] - ground > TIP_CLEARANCE * height:
            # A paw joint above the ground: the foot the solver plants is on the ground below it.
            joints = np.vstack([joints, [joints[-1, 0], ground, joints[-1, 2]]])
            idx.append(-1)
        rests.append(joints - origin)
        maps.append(np.array(idx, np.int64))
    ride = origin[1] - ground
    # Lower the body until no leg is stretched past REST_STRETCH of its two-bone reach.
    reach = np.array([_two_bone_reach(r) for r in rests])
    hip_height = np.array([r[0, 1] - r[-1, 1] for r in rests])
    horizontal = np.array([np.hypot(*(r[0] - r[-1])[[0, 2]]) for r in rests])
    allowed = np.sqrt(np.maximum((REST_STRETCH * reach) ** 2 - horizontal**2, 0.0))
    lower = float(max(np.max(hip_height - allowed), 0.0))
    # The rest layout keeps the bind pose (it sets the bone lengths); only the ride height drops.
    ride -= lower

    limb_specs = []
    for c, r, side in zip(chains, rests, sides):
        limb_specs.append(LimbSpec(sk.names[c[0]], side, r, hint=_bend_hint(r), weight=1.0, solver=_solver_for(r)))
    # Thesis order: front to hind, left before right in each pair.
    order = sorted(range(len(limb_specs)), key=lambda i: (-limb_specs[i].rest_joints[0, 2], limb_specs[i].side != "left"))
    limb_specs = [limb_specs[i] for i in order]
    maps = [maps[i] for i in order]

    size = float(np.mean(reach))
    params = {
        "ride_height": round(float(ride), 6),
        "step_size": round(0.45 * float(reach.min()), 6),
        # Small creatures step quicker: a step lasts about 0.4 ride heights' worth of seconds.
        "step_speed": round(float(np.clip(2.6 / max(ride, 1e-6), 2.0, 12.0)), 6),
        "step_height": round(0.15 * size, 6),
        "movement_speed": round(2.5 * float(ride), 6),
        "realignment_threshold": round(0.1 * float(ride), 6),
    }
    leg_set = {q for m in maps for q in m if q >= 0}
    rig = _make_rig(model, sk, scale, origin, body_joint, {l.name: m for l, m in zip(limb_specs, maps)})
    parts = _body_parts(sk, rig, leg_set, origin, height)
    feet = np.array([l.rest_joints[-1] for l in limb_specs])
    spec = CreatureSpec(
        pathlib.Path(where).stem,
        tuple(limb_specs),
        parts,
        body_weight=BODY_WEIGHT,
        params=params,
        awareness_radius=round(1.2 * float(np.hypot(feet[:, 0], feet[:, 2]).max()), 6),
        rig=rig,
    )
    try:
        spec = spec.validated()
    except ValueError as e:
        raise ValueError(f"{where}: {e}") from None
    return replace(spec, clips=_clips(model, spec, rig, scale, origin, lower))


#: A chain of 4+ joints whose bones are all at least this fraction of its longest is a
#: many-segment leg (a fox's hind leg) and gets FABRIK; a short last bone is a paw riding
#: on a two-bone leg, which two-bone solves exactly.
FABRIK_BONE_RATIO = 0.5


def _solver_for(rest: np.ndarray) -> str:
    """``"fabrik"`` for a leg of three or more comparable bones, else ``"auto"`` (see :class:`components.Limb`)."""
    bones = np.linalg.norm(np.diff(rest, axis=0), axis=1)
    if len(bones) >= 3 and bones.min() >= FABRIK_BONE_RATIO * bones.max():
        return "fabrik"
    return "auto"


def _two_bone_reach(rest: np.ndarray) -> float:
    m = mid_index(rest)
    return float(np.linalg.norm(rest[m] - rest[0]) + np.linalg.norm(rest[-1] - rest[m]))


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


def _find_chains(sk: _Skeleton, ground: float, height: float) -> list[list[int]]:
    """Leg chains, root first. A chain whose leaf stops above the ground (a knee) takes a lone
    foot joint lying right below that leaf (IK rigs often parent the feet to the root)."""
    walked = []
    for leaf in range(len(sk.names)):
        if sk.weighted[leaf] and not sk.heavy_below[leaf]:
            walked.append(_walk_up(sk, leaf, ground, height))
    legs: dict[int, list[int]] = {}
    high, lone = [], []
    for foot, chain, attached in walked:
        if not attached or not chain:
            continue
        root_h = sk.pos[chain[0], 1] - ground
        foot_h = sk.pos[foot, 1] - ground
        if foot_h <= FOOT_BAND * height:
            if len(chain) >= 3 and root_h - foot_h >= MIN_DROP * root_h:
                legs[foot] = chain
            elif len(chain) < 3:
                lone.append(foot)
        elif len(chain) >= 2 and root_h - foot_h >= MIN_DROP * root_h:
            high.append(chain)
    for chain in high:
        knee = sk.pos[chain[-1]]
        below = [f for f in lone if np.hypot(*(sk.pos[f] - knee)[[0, 2]]) <= FOOT_BAND * height]
        if below:
            foot = min(below, key=lambda f: np.hypot(*(sk.pos[f] - knee)[[0, 2]]))
            lone.remove(foot)
            legs[foot] = chain + [foot]
    return list(legs.values())


def _walk_up(sk: _Skeleton, leaf: int, ground: float, height: float):
    """(foot, weighted chain root first, whether it reached a branching joint) walking up from ``leaf``."""
    foot, chain = leaf, [leaf]
    a = int(sk.parent[leaf])
    while a >= 0:
        if len(sk.branches(a)) > 1:
            if _is_paw(sk, a, ground, height):
                foot, chain = a, [a]  # toes: the paw they share is the foot
                a = int(sk.parent[a])
                continue
            break
        if sk.weighted[a]:
            chain.append(a)
        a = int(sk.parent[a])
    return foot, chain[::-1], a >= 0


def _is_paw(sk: _Skeleton, j: int, ground: float, height: float) -> bool:
    """Every leaf under ``j`` is near the ground and close to it: ``j`` is a paw and the leaves toes."""
    if not sk.weighted[j] or sk.pos[j, 1] - ground > 1.5 * FOOT_BAND * height:
        return False
    leaves = sk.leaves_under(j)
    if not leaves:
        return False
    near_ground = np.all(sk.pos[leaves, 1] - ground <= FOOT_BAND * height)
    close = np.all(np.linalg.norm(sk.pos[leaves] - sk.pos[j], axis=1) <= FOOT_BAND * height)
    return bool(near_ground and close)


def _manual_chains(sk: _Skeleton, limbs, where: str) -> list[list[int]]:
    if isinstance(limbs, str) or not all(isinstance(n, str) for n in limbs):
        raise TypeError(f"limbs must be a list of bone names, got {limbs!r}")
    chains = []
    for name in limbs:
        j = sk.find(name, "limb root", where)
        chain = [j]
        while sk.branches(j):
            # Follow the branch that reaches lowest: a foot, not a dew claw.
            j = min(sk.branches(j), key=lambda c: min(sk.pos[k, 1] for k in [c] + sk.leaves_under(c)))
            if sk.weighted[j]:
                chain.append(j)
        if len(chain) < 3:
            raise ValueError(f"{where}: limb {name!r} has {len(chain)} weighted joints; a leg needs at least 3")
        chains.append(chain)
    if len(chains) < 4 or len(chains) % 2:
        raise ValueError(
            f"{where}: limbs= names {len(chains)} legs ({', '.join(limbs)}): ecs-loco needs at least two "
            f"left/right pairs"
        )
    return chains


def _common_ancestor(sk: _Skeleton, joints: list[int]) -> int:
    paths = [sk.ancestors(j)[::-1] for j in joints]
    common = -1
    for level in zip(*paths):
        if len(set(level)) != 1:
            break
        common = level[0]
    return common


def _make_rig(model, sk, scale, origin, body_joint, limb_maps) -> Rig:
    bind = model.bind.copy()
    bind[:, :3, 3] = bind[:, :3, 3] * scale - origin
    inv = np.linalg.inv(bind)
    local = np.empty_like(bind)
    for j, p in enumerate(sk.parent):
        local[j] = bind[j] if p < 0 else inv[p] @ bind[j]
    meshes = []
    for m in model.meshes:
        meshes.append(
            MeshPart(m.positions * scale - origin, m.normals, m.uvs, m.joints, m.weights, m.indices, m.image, m.base_color)
        )
    return Rig(sk.names, sk.parent.copy(), bind, inv, local, body_joint, limb_maps, meshes, source=model.path)


def _body_parts(sk, rig, leg_set, origin, height) -> tuple[BodyPart, ...]:
    """One ellipsoid around what is not leg: the mesh's body vertices, or the body joints."""
    leg = np.zeros(len(sk.names), bool)
    leg[list(leg_set)] = True
    pts = []
    for m in rig.meshes:
        main = m.joints[np.arange(len(m.joints)), np.argmax(m.weights, axis=1)]
        pts.append(m.positions[~leg[main]])
    pts = np.vstack(pts) if pts and sum(len(p) for p in pts) else sk.pos[sk.weighted & ~leg] - origin
    if len(pts) == 0:
        pts = np.zeros((1, 3))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    radii = np.maximum((hi - lo) / 2.0, 0.05 * height)
    center = (hi + lo) / 2.0
    return (BodyPart("body", tuple(round(float(v), 6) for v in center), tuple(round(float(v), 6) for v in radii)),)


def _clips(model, spec, rig, scale, origin, lower) -> dict:
    """The file's animations as keyframe clips (joint positions) and rig matrices (for skinning)."""
    clips = {}
    node_of = model.joints
    ride = spec.ride_height + lower  # the model's own ground is this far below the bind origin
    body = rig.body_joint
    for name, channels in model.animations.items():
        end = max(float(ch.times.max()) for ch in channels)
        if not end > 0:
            continue
        keys = np.unique(np.concatenate([[0.0], *[ch.times for ch in channels]]))
        # Keep the file's own keys when they are dense (say, our own exports); resample sparse ones.
        if len(keys) >= end * CLIP_RATE:
            times = keys
        else:
            times = np.linspace(0.0, end, max(2, math.ceil(end * CLIP_RATE) + 1))
        n = len(times)
        W = world_matrices(model, sample_locals(model, channels, times))[:, node_of]
        W[..., :3, 3] = W[..., :3, 3] * scale - origin
        if not np.all(np.isfinite(W)):
            continue
        # The body origin rides on the body bone; the clip's root frame is its yaw-only frame.
        carry = W[:, body] @ rig.inverse_bind[body]
        root_pos = carry[:, :3, 3]
        fwd = carry[:, :3, 2]
        yaw = np.arctan2(fwd[:, 0], fwd[:, 2])
        c, s = np.cos(yaw), np.sin(yaw)
        Ry = np.zeros((n, 3, 3))
        Ry[:, 0, 0], Ry[:, 0, 2], Ry[:, 2, 0], Ry[:, 2, 2], Ry[:, 1, 1] = c, s, -s, c, 1.0
        limbs = spec.limbs
        jmax = max(len(l.rest_joints) for l in limbs)
        pos = np.zeros((n, len(limbs), jmax, 3))
        for li, l in enumerate(limbs):
            idx = rig.limb_joints[l.name]
            for k, q in enumerate(idx):
                if q >= 0:
                    pos[:, li, k] = W[:, q, :3, 3]
                else:
                    # The virtual tip rides on its paw joint as at rest.
                    pj = idx[k - 1]
                    off = rig.inverse_bind[pj] @ np.append(l.rest_joints[k], 1.0)
                    pos[:, li, k] = (W[:, pj] @ off)[:, :3]
            pos[:, li, len(idx):] = pos[:, li, len(idx) - 1 : len(idx)]
        local = np.einsum("nji,nlkj->nlki", Ry, pos - root_pos[:, None, None, :])
        root = root_pos.copy()
        root[:, 1] = root_pos[:, 1] + ride
        root[:, [0, 2]] -= root_pos[0, [0, 2]]
        root = _root_motion(root, local, times, ride)
        place = np.zeros((n, 4, 4))
        place[:, :3, :3] = Ry
        place[:, :3, 3] = root_pos
        place[:, 3, 3] = 1.0
        mats = np.linalg.inv(place)[:, None] @ W
        clips[name] = Clip(name, times, local, root, np.zeros((n, 1, 3)), np.zeros((n, 1)), loop=True)
        rig.animations[name] = RigAnimation(times, mats)
    return clips


def _root_motion(root, local, times, ride):
    """A clip that walks in place gets the root motion its planted feet imply (else they would skate)."""
    travel = root[-1, [0, 2]] - root[0, [0, 2]]
    if np.linalg.norm(travel) > 0.05 * ride:
        return root
    feet = local[:, :, -1, :]
    y = feet[..., 1]
    low = y <= y.min(axis=0, keepdims=True) + 0.03 * ride
    vz = np.gradient(feet[..., 2], times, axis=0)
    stance = low[1:-1] & low[:-2] & low[2:]
    if stance.sum() < 3:
        return root
    speed = -float(np.median(vz[1:-1][stance]))
    if speed <= 0.02 * ride:
        return root
    out = root.copy()
    out[:, 2] += speed * times
    return out
