"""Packing: the world's components into shared columns, and the index arrays derived from them.

:meth:`ecs_loco.systems.resources.LocomotionWorld.sync` calls these when the
set of bodies, limbs or keyframe entities changed: :func:`check_assembly`
refuses an inconsistent assembly before anything changes, then the
``derive_*`` functions fill the world's per-limb and per-body fields (each is
declared and documented on :class:`~ecs_loco.systems.resources.LocomotionWorld`).
Rows are ordered by body, then entity id.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import esper
import numpy as np

from ecs_loco.components import (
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
from ecs_loco.core.columns import pack
from ecs_loco.systems.limb_solvers import derive_ik

if TYPE_CHECKING:  # annotations only: resources imports this module
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = [
    "ANIMATED_COMPONENTS",
    "BODY_COMPONENTS",
    "LIMB_COMPONENTS",
    "AssemblyError",
    "ClipGroup",
    "check_assembly",
    "derive_bodies",
    "derive_limbs",
    "pack_animated",
]

LIMB_COMPONENTS = (Limb, TipConstraint, Target, Weight)
BODY_COMPONENTS = (Body, Transform, Motion, MovementIntent, Weight, AwarenessCircle)
ANIMATED_COMPONENTS = (KeyframeAnimation, Transform)


class AssemblyError(ValueError):
    """A body or limb entity is put together inconsistently; the message names the entity."""


@dataclass(slots=True, eq=False)
class ClipGroup:
    """Keyframe entities sharing one clip: their rows in the animated tables."""

    clip: object
    rows: np.ndarray
    pose: np.ndarray  # (n, L, J, 3) world joints, rows of the KeyframeAnimation.pose views


def check_assembly(limbs: list, bodies: list, follows: list) -> tuple[list, dict[int, int], list, dict[int, int]]:
    """Bodies and limbs sorted into rows, and their rows by entity: ``(bodies, body_row, limbs, limb_row)``.

    ``limbs``, ``bodies``, ``follows``: esper query results. Raises
    :class:`AssemblyError` naming the entity when a limb names a body that is
    not a complete body entity, an opposite or neighbour that is not a limb,
    or has no opposite, or when bodies follow one another in a cycle.
    """
    bodies = sorted(bodies, key=lambda ec: ec[0])
    body_row = {e: i for i, (e, _) in enumerate(bodies)}
    limb_ents = {e for e, _ in limbs}
    for e, (limb, *_rest) in limbs:
        if limb.body not in body_row:
            raise AssemblyError(
                f"limb entity {e} ({limb.name or 'unnamed'}) names body {limb.body}, which is not a "
                f"body entity with {', '.join(c.__name__ for c in BODY_COMPONENTS)}"
            )
        if limb.opposite is None:
            raise AssemblyError(f"limb entity {e} ({limb.name or 'unnamed'}) has no opposite limb: pair it")
        if limb.opposite not in limb_ents:
            raise AssemblyError(
                f"limb entity {e} ({limb.name or 'unnamed'}) names opposite {limb.opposite}, "
                f"which is not a limb entity"
            )
    leader_of = {e: f.leader for e, f in follows if e in body_row}
    for e, leader in leader_of.items():
        if leader not in body_row:
            raise AssemblyError(f"body entity {e} follows {leader}, which is not a body entity")
    for e in leader_of:
        seen = [e]
        r = e
        while r in leader_of:
            r = leader_of[r]
            if r in seen:
                cycle = seen[seen.index(r):]
                raise AssemblyError(f"body entities {cycle} follow one another in a cycle")
            seen.append(r)

    def creature(b):
        # The head of the follow chain a body belongs to (one creature, however many sections).
        while b in leader_of:
            b = leader_of[b]
        return b

    limb_of = {e: comps[0] for e, comps in limbs}
    for e, limb in limb_of.items():
        other = limb_of[limb.opposite]
        label = f"limb entity {e} ({limb.name or 'unnamed'})"
        # Across another section of the same creature is allowed: a centipede section
        # that lost a leg pairs the other one with the nearest leg across on a neighbour.
        if other.body != limb.body and creature(other.body) != creature(limb.body):
            raise AssemblyError(
                f"{label} on body {limb.body} names opposite {limb.opposite}, which hangs from body "
                f"{other.body} of another creature"
            )
        # Opposites need not name each other: a creature that lost a leg re-pairs the
        # orphaned one with the nearest leg across, which keeps its own opposite.
        if other.side == limb.side:
            raise AssemblyError(f"{label} and its opposite {limb.opposite} are both on the {limb.side} side")
    check_joint_limits(limbs)
    for e, (limb, *_rest) in limbs:
        for n in limb.neighbours:
            if n not in limb_ents:
                raise AssemblyError(
                    f"limb entity {e} ({limb.name or 'unnamed'}) names neighbour {n}, which is not a limb entity"
                )
    limbs = sorted(limbs, key=lambda ec: (body_row[ec[1][0].body], ec[0]))
    limb_row = {e: i for i, (e, _) in enumerate(limbs)}
    return bodies, body_row, limbs, limb_row


def check_joint_limits(limbs: list) -> None:
    """AssemblyError naming the limb when its JointLimits do not match its joint count."""
    for e, (limb, *_rest) in limbs:
        f = esper.try_component(e, JointLimits)
        if f is not None:
            try:
                f.check_joints(len(limb.rest_joints), label=f"limb entity {e} ({limb.name or 'unnamed'}) JointLimits")
            except ValueError as err:
                raise AssemblyError(str(err)) from None



def derive_limbs(w: LocomotionWorld, limbs: list) -> None:
    """The per-limb index arrays and rest geometry of ``limbs`` (``(entity, components)``, in row order)."""
    L = len(limbs)
    row = w.limb_row
    limb_objs = [comps[0] for _, comps in limbs]
    w.limb_body = np.array([w.body_row[l.body] for l in limb_objs], np.int64).reshape(L)
    w.opposite = np.array([row[l.opposite] for l in limb_objs], np.int64).reshape(L)
    k = max((len(l.neighbours) for l in limb_objs), default=0)
    nb = np.full((L, k), -1, np.int64)
    for i, l in enumerate(limb_objs):
        for j, n in enumerate(l.neighbours):
            nb[i, j] = row[n]
    w.neighbours = nb
    # Limbs that must not be in the air together: opposite and neighbours, made symmetric
    # so two limbs always agree which of them may lift.
    rows = np.repeat(np.arange(L), k)
    edges = np.concatenate([np.stack([np.arange(L), w.opposite], 1), np.stack([rows, nb.reshape(-1)], 1)])
    edges = edges[(edges[:, 1] >= 0) & (edges[:, 0] != edges[:, 1])]
    w.conflicts = padded_adjacency(np.concatenate([edges, edges[:, ::-1]]), L)
    w.is_left = np.array([l.side == "left" for l in limb_objs], bool).reshape(L)
    counts = np.array([len(l.rest_joints) for l in limb_objs], np.int64).reshape(L)
    w.joint_count = counts
    jmax = int(counts.max()) if L else 3
    # Pad shorter chains with their tip; most limbs need no padding, so stack them as they are.
    rest = np.array(
        [j if len(j) == jmax else np.concatenate([j, np.repeat(j[-1:], jmax - len(j), 0)]) for j in
         (l.rest_joints for l in limb_objs)],
        dtype=np.float64,
    ).reshape(L, jmax, 3)
    mids = np.array([l.mid_joint for l in limb_objs], np.int64).reshape(L)
    w.rest_joints = rest
    w.mid_row = mids
    ar = np.arange(L)
    w.rest_root = rest[:, 0].copy()
    w.rest_mid = rest[ar, mids].copy()
    w.rest_tip = rest[ar, counts - 1].copy()
    upper = np.linalg.norm(w.rest_mid - w.rest_root, axis=-1)
    lower = np.linalg.norm(w.rest_tip - w.rest_mid, axis=-1)
    w.reach = upper + lower
    w.min_reach = np.abs(upper - lower)
    bones = np.linalg.norm(np.diff(rest, axis=1), axis=-1)
    w.chain_length = bones.sum(axis=1)
    # Padded bones (a shorter chain's tip repeated) have no length and no radius.
    w.bone_radii = np.array(
        [np.concatenate([l.bone_radii, np.zeros(jmax - len(l.rest_joints))]) for l in limb_objs], np.float64
    ).reshape(L, jmax - 1)
    derive_intermediates(w)
    derive_pairs(w, limb_objs)
    derive_ik(w, limbs)


def derive_intermediates(w: LocomotionWorld) -> None:
    """Inner joints other than mid, as coordinates in their segment's frame (batched)."""
    L, jmax = w.rest_joints.shape[:2]
    rest, mids, counts = w.rest_joints, w.mid_row, w.joint_count
    # Rest bend-plane normals in body frame, also the fallback when a solved leg is straight.
    w.rest_normal = unit(
        np.cross(w.rest_mid - w.rest_root, w.rest_tip - w.rest_mid), fallback=np.array([1.0, 0.0, 0.0])
    )
    q = np.arange(jmax)[None, :]
    inner = (q >= 1) & (q <= counts[:, None] - 2) & (q != mids[:, None])
    li, qi = np.nonzero(inner)
    seg = (qi > mids[li]).astype(np.int64)
    s0 = np.where(seg[:, None] == 1, w.rest_mid[li], w.rest_root[li])
    s1 = np.where(seg[:, None] == 1, w.rest_tip[li], w.rest_mid[li])
    u = unit(s1 - s0, fallback=np.array([0.0, -1.0, 0.0]))
    n = w.rest_normal[li]
    v = np.cross(n, u)
    d = rest[li, qi] - s0
    w.inner_limb = li.astype(np.int64)
    w.inner_joint = qi.astype(np.int64)
    w.inner_segment = seg
    w.inner_local = np.stack([(d * u).sum(-1), (d * v).sum(-1), (d * n).sum(-1)], axis=-1).reshape(-1, 3)
    # One layout on every limb (a crowd of one kind): joints are placed with slices.
    uniform = L > 0 and bool(np.all(counts == jmax)) and bool(np.all(mids == mids[0]))
    w.uniform_layout = None
    if uniform:
        Q = len(li) // L
        w.uniform_layout = (int(mids[0]), qi[:Q].copy(), seg[:Q].copy(), w.inner_local.reshape(L, Q, 3))


def derive_pairs(w: LocomotionWorld, limb_objs: list) -> None:
    """Left-right pairs (limb, opposite) and front-hind pairs (same-side neighbours)."""
    L = len(limb_objs)
    left = np.flatnonzero(w.is_left)
    lr = np.stack([left, w.opposite[left]], 1).reshape(-1, 2)
    k = w.neighbours.shape[1]
    a = np.repeat(np.arange(L), k)
    b = w.neighbours.reshape(-1)
    keep = b >= 0
    a, b = a[keep], b[keep]
    same_side = w.is_left[a] == w.is_left[b]
    fh = np.stack([np.minimum(a, b), np.maximum(a, b)], 1)[same_side]
    fh = np.unique(fh, axis=0).reshape(-1, 2)

    # A pair tilts every body it touches (a centipede's pairs span two sections).
    def attribute(pairs):
        ba, bb = w.limb_body[pairs[:, 0]], w.limb_body[pairs[:, 1]]
        cross = ba != bb
        out = np.concatenate([np.column_stack([pairs, ba]), np.column_stack([pairs[cross], bb[cross]])])
        return out[np.lexsort((out[:, 2], out[:, 1], out[:, 0]))].astype(np.int64).reshape(-1, 3)

    w.roll_pairs = attribute(lr)
    w.pitch_pairs = attribute(fh)


def derive_bodies(w: LocomotionWorld, bodies: list, follows: dict[int, Follow]) -> None:
    """Per-body limb counts and spans, the follow chains and footprints of ``bodies`` (in row order)."""
    B = len(bodies)
    w.limb_count = np.bincount(w.limb_body, minlength=B) if B else np.zeros(0, np.int64)
    w.body_limb_start = np.concatenate([[0], np.cumsum(w.limb_count)[:-1]]).astype(np.int64)
    w.max_chain = np.zeros(B)
    if w.L:
        np.maximum.at(w.max_chain, w.limb_body, w.chain_length)
    w.leader = np.full(B, -1, np.int64)
    w.spacing = np.zeros(B)
    for e, f in follows.items():
        w.leader[w.body_row[e]] = w.body_row[f.leader]
        w.spacing[w.body_row[e]] = f.spacing
    depth = np.zeros(B, np.int64)
    chain_root = np.arange(B)
    for b in range(B):
        r = b
        while w.leader[r] >= 0:  # acyclic: checked before anything was repacked
            r = int(w.leader[r])
            depth[b] += 1
        chain_root[b] = r
    w.chain_root = chain_root
    w.follow_levels = [np.flatnonzero(depth == d) for d in range(1, int(depth.max(initial=0)) + 1)]
    # Footprint radius: how far the rest feet spread, for the ground plane under a body.
    spread = np.zeros(B)
    if w.L:
        r = np.linalg.norm(w.rest_tip[:, [0, 2]], axis=1)
        np.maximum.at(spread, w.limb_body, r)
    w.footprint = np.maximum(spread, 0.1)


def pack_animated(w: LocomotionWorld, animated: list) -> None:
    """Pack the keyframe entities ``animated`` and group them by clip (:class:`ClipGroup`)."""
    animated = sorted(animated, key=lambda ec: ec[0])
    w.animated_entities = np.array([e for e, _ in animated], np.int64)
    w.animated = {c: pack(c, [comps[k] for _, comps in animated]) for k, c in enumerate(ANIMATED_COMPONENTS)}
    groups: dict[int, list[int]] = {}
    clips = {}
    for i, (_, (anim, _t)) in enumerate(animated):
        groups.setdefault(id(anim.clip), []).append(i)
        clips[id(anim.clip)] = anim.clip
    w.clip_groups = []
    for key, rows in groups.items():
        clip = clips[key]
        pose = np.zeros((len(rows),) + clip.joints.shape[1:])
        for n, r in enumerate(rows):
            anim = animated[r][1][0]
            pose[n] = anim.pose
            anim.pose = pose[n]
        w.clip_groups.append(ClipGroup(clip, np.array(rows, np.int64), pose))


def padded_adjacency(edges: np.ndarray, n: int) -> np.ndarray:
    """``(n, k)`` sorted neighbour rows of each node from directed ``edges`` ``(E, 2)``, padded with -1."""
    if len(edges) == 0:
        return np.full((n, 0), -1, np.int64)
    edges = np.unique(edges, axis=0)  # sorted by source, then target
    counts = np.bincount(edges[:, 0], minlength=n)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot = np.arange(len(edges)) - start[edges[:, 0]]
    out = np.full((n, int(counts.max())), -1, np.int64)
    out[edges[:, 0], slot] = edges[:, 1]
    return out


def identity(query: list[tuple[int, object]]) -> tuple[tuple[int, ...], ...]:
    return tuple((e, *map(id, c)) if isinstance(c, tuple) else (e, id(c)) for e, c in query)


def unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = n > 1e-12
    return np.where(ok, v / np.where(ok, n, 1.0), fallback)
