"""ColliderUpdate: move every :class:`components.Colliders` onto its entity's drawn pose.

Not one of the locomotion systems: add it where you want it, normally after
IK and KeyframePlayback (``sim.add_system(ColliderUpdate(sim.world),
COLLIDER_PRIORITY)``). Whenever colliders or the packed world change, it
builds flat index arrays over all of them and points each component's
arrays at slices of shared buffers; every tick is then a handful of batched
gathers: boxes from the body and keyframe transforms, capsules from the
solved joints and the keyframe poses (one gather per clip group).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import esper
import numpy as np

from ecs_loco.components import Transform
from ecs_loco.components.collider import CAPSULE_RADIUS, Colliders
from ecs_loco.core.frames import yaw_rotation
from ecs_loco.systems.base import LocomotionSystem

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["COLLIDER_PRIORITY", "ColliderUpdate"]

#: After IK (1000) and KeyframePlayback (500), before a game's own processors (0).
COLLIDER_PRIORITY = 250


class ColliderUpdate(LocomotionSystem):
    reads = ("Transform.position", "Transform.rotation", "Transform.yaw", "LocomotionWorld.joints",
             "KeyframeAnimation.pose")
    writes = ("Colliders.box_position", "Colliders.box_rotation", "Colliders.capsule_a", "Colliders.capsule_b")

    def __init__(self, world) -> None:
        super().__init__(world)
        self._key = None
        self._modes = ()

    def run(self, w: LocomotionWorld) -> None:
        comps = esper.get_component(Colliders)
        # A repack replaces these containers; esper replaces the query list when entities change.
        key = (comps, w.body_row, w.limb_row, w.clip_groups)
        modes = tuple(c.mode for _, c in comps)
        if self._key is None or any(a is not b for a, b in zip(key, self._key)) or modes != self._modes:
            self._plan(w, comps)
            self._key, self._modes = key, modes
        if self._box_body.size:
            T = w.body[Transform]
            R = T.rotation[self._box_body]
            self._box_pos[self._box_body_slot] = T.position[self._box_body] + np.einsum(
                "nij,nj->ni", R, self._box_body_center
            )
            self._box_rot[self._box_body_slot] = R
        if self._box_anim.size:
            T = w.animated[Transform]
            R = yaw_rotation(T.yaw[self._box_anim])
            self._box_pos[self._box_anim_slot] = T.position[self._box_anim] + np.einsum(
                "nij,nj->ni", R, self._box_anim_center
            )
            self._box_rot[self._box_anim_slot] = R
        if self._seg_row.size:
            self._cap_a[self._proc_slots] = w.joints[self._seg_row, self._seg_k]
            self._cap_b[self._proc_slots] = w.joints[self._seg_row, self._seg_k + 1]
        for g, slots, rows, limbs, ks in self._anim_groups:
            pose = w.clip_groups[g].pose
            self._cap_a[slots] = pose[rows, limbs, ks]
            self._cap_b[slots] = pose[rows, limbs, ks + 1]

    def _plan(self, w, comps) -> None:
        """Index arrays over every collider, and component arrays as views of shared buffers."""
        body_rows, anim_rows = w.body_row, {int(e): i for i, e in enumerate(w.animated_entities)}
        group_of = {}
        for g, grp in enumerate(w.clip_groups):
            for n, r in enumerate(grp.rows):
                group_of[int(r)] = (g, n)
        boxes = [(e, c) for e, c in comps if c.mode == "box"]
        self._box_pos = np.zeros((len(boxes), 3))
        self._box_rot = np.tile(np.eye(3), (len(boxes), 1, 1))
        bb, bb_slot, bb_c, ba, ba_slot, ba_c = [], [], [], [], [], []
        for i, (e, c) in enumerate(boxes):
            if e in body_rows:
                bb.append(body_rows[e]), bb_slot.append(i), bb_c.append(c.box_center)
            elif e in anim_rows:
                ba.append(anim_rows[e]), ba_slot.append(i), ba_c.append(c.box_center)
            c.box_position, c.box_rotation = self._box_pos[i], self._box_rot[i]
        self._box_body, self._box_body_slot = np.array(bb, np.int64), np.array(bb_slot, np.int64)
        self._box_body_center = np.array(bb_c).reshape(-1, 3)
        self._box_anim, self._box_anim_slot = np.array(ba, np.int64), np.array(ba_slot, np.int64)
        self._box_anim_center = np.array(ba_c).reshape(-1, 3)

        caps = [(e, c) for e, c in comps if c.mode == "capsules"]
        seg_row, seg_k, radius, owner, limb_id = [], [], [], [], []
        # Procedural creatures: segments of every limb hanging from the entity.
        lengths = np.linalg.norm(np.diff(w.rest_joints, axis=1), axis=2) if w.L else np.zeros((0, 0))
        for ci, (e, _c) in enumerate(caps):
            if e not in body_rows:
                continue
            for r in np.flatnonzero(w.limb_body == body_rows[e]):
                for k in range(int(w.joint_count[r]) - 1):
                    seg_row.append(r), seg_k.append(k), radius.append(CAPSULE_RADIUS * lengths[r, k])
                    owner.append(ci), limb_id.append(int(w.limb_entities[r]))
        self._n_proc = len(seg_row)
        self._seg_row, self._seg_k = np.array(seg_row, np.int64), np.array(seg_k, np.int64)
        # Keyframe creatures: segments of the clip's limbs (padding repeats a limb's last joint).
        per_group: dict[int, list] = {}
        for ci, (e, _c) in enumerate(caps):
            if e not in anim_rows or anim_rows[e] not in group_of:
                continue
            g, n = group_of[anim_rows[e]]
            first = w.clip_groups[g].clip.joints[0]
            seg = np.linalg.norm(np.diff(first, axis=1), axis=2)
            for li, k in zip(*np.nonzero(seg > 1e-9)):
                slot = len(radius)
                per_group.setdefault(g, []).append((slot, n, li, k))
                radius.append(CAPSULE_RADIUS * seg[li, k])
                owner.append(ci), limb_id.append(int(li))
        K = len(radius)
        self._cap_a, self._cap_b = np.zeros((K, 3)), np.zeros((K, 3))
        self._anim_groups = [
            (g, *(np.array(col, np.int64) for col in zip(*items))) for g, items in per_group.items()
        ]
        radius, owner, limb_id = np.array(radius), np.array(owner, np.int64), np.array(limb_id, np.int64)
        # Each component sees a contiguous run of the shared buffers: order capsules by owner.
        order = np.argsort(owner, kind="stable")
        if K and not np.array_equal(order, np.arange(K)):
            inverse = np.empty(K, np.int64)
            inverse[order] = np.arange(K)  # the new slot of each old slot
            self._proc_slots = inverse[: self._n_proc]
            self._anim_groups = [(g, inverse[s], r, li, k) for g, s, r, li, k in self._anim_groups]
            radius, owner, limb_id = radius[order], owner[order], limb_id[order]
        else:
            self._proc_slots = np.arange(self._n_proc)
        for ci, (_e, c) in enumerate(caps):
            idx = np.flatnonzero(owner == ci)
            lo, hi = (int(idx[0]), int(idx[-1]) + 1) if len(idx) else (0, 0)
            c.capsule_a, c.capsule_b = self._cap_a[lo:hi], self._cap_b[lo:hi]
            c.capsule_radius, c.capsule_limb = radius[lo:hi], limb_id[lo:hi]
        for _e, c in comps:
            if c.mode != "capsules":
                c.capsule_a = c.capsule_b = np.zeros((0, 3))
                c.capsule_radius, c.capsule_limb = np.zeros(0), np.zeros(0, np.int64)
