"""Which joints of an imported rig do what: legs, torso, head line, trailing bones (:class:`BodyPlan`).

Found once per rig and limb order by :class:`~ecs_loco.rig_pose.LivingBodies`
(the groups are described in :mod:`ecs_loco.rig_pose`) and read every tick by
:func:`~ecs_loco.rig_posing.pose_group`.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.gltf.rig import Rig

__all__ = ["BodyPlan"]


class BodyPlan:
    """Which joints of a rig do what, for limbs in a given order (see the module docstring).

    ``posed`` joints (the body's descendants that are neither legs nor under
    legs) are placed from their parents, level by level (``levels``);
    ``living`` marks the head line and trailing bones among them; ``head``
    ``(H,)`` the head line root first; ``follow`` ``(F,)`` the trailing bones
    (each with ``bone`` ``(F, 3)``, its bone vector in its own frame);
    ``bend_dz`` ``(N,)`` each joint's bone length along the body's forward
    axis in bind pose (m), which sets how far it bends along a curved path;
    ``leg_levels`` the legs and what hangs below them, by depth.
    """

    def __init__(self, rig: Rig, limb_names: tuple[str, ...]) -> None:
        N = rig.joint_count
        parents = rig.parents
        plan = rig.plan(limb_names)
        is_leg = np.zeros(N, bool)
        is_leg[plan.leg_joint] = True
        self.leg_limb = np.full(N, -1, np.int64)
        self.leg_limb[plan.leg_joint] = plan.leg_limb
        ancestors = [self._ancestors(parents, j) for j in range(N)]
        depth = np.array([len(a) for a in ancestors], np.int64)
        under_leg = np.array([not is_leg[j] and any(is_leg[a] for a in ancestors[j]) for j in range(N)])
        body = rig.body_joint
        below_body = np.array([body in ancestors[j] for j in range(N)])
        torso = np.zeros(N, bool)
        torso[body] = True
        torso[ancestors[body]] = True
        roots = [int(m[0]) for m in (rig.limb_joints[n] for n in limb_names) if len(m) and m[0] >= 0]
        for r in roots:
            for a in ancestors[r]:
                if a == body:
                    break
                torso[a] = True
        posed = below_body & ~is_leg & ~under_leg
        living = posed & ~torso
        self.rigid = ~is_leg & ~under_leg
        self.posed = posed
        self.living = living
        self.layerable = posed.copy()
        children = [[c for c in range(N) if parents[c] == j] for j in range(N)]

        # Bone vector of each joint in its own frame: toward its (deepest-reaching) child, or for a
        # leaf the continuation of the bone that reaches it.
        sub_depth = np.zeros(N, np.int64)
        for j in np.argsort(-depth):
            if children[j]:
                sub_depth[j] = 1 + max(sub_depth[c] for c in children[j])
        bone = np.zeros((N, 3))
        for j in range(N):
            if children[j]:
                c = max(children[j], key=lambda k: sub_depth[k])
                bone[j] = rig.local_bind[c][:3, 3]
            elif parents[j] >= 0:
                t = rig.local_bind[j][:3, 3]
                bone[j] = np.linalg.solve(rig.local_bind[j][:3, :3], t)
        body_bone = np.einsum("nij,nj->ni", rig.bind[:, :3, :3], bone)
        self.bend_dz = np.where(living, body_bone[:, 2], 0.0)

        # The head line: the chain of living joints reaching furthest forward, if it reaches past the front hips.
        front = max((rig.bind[r, 2, 3] for r in roots), default=0.0)
        chain_roots = [j for j in range(N) if living[j] and not living[parents[j]]]
        head: list[int] = []
        best = front
        for r in chain_roots:
            members = [j for j in range(N) if living[j] and (j == r or r in ancestors[j])]
            tip = max(members, key=lambda j: rig.bind[j, 2, 3])
            if rig.bind[tip, 2, 3] > best + 1e-9:
                best = float(rig.bind[tip, 2, 3])
                line = [tip]
                while line[-1] != r:
                    line.append(int(parents[line[-1]]))
                line = line[::-1]
                # A leaf beside siblings at the end (a fang, a jaw) is an appendage of the head, not the head.
                if len(line) > 1 and not children[line[-1]] and len(children[line[-2]]) > 1:
                    line = line[:-1]
                head = line
        self.head = np.array(head, np.int64)
        # The look turns the line's joints in equal shares up to its last joint with a child (the head
        # itself); a leaf at the end (a nose, a jaw) rides on it.
        turning = [j for j in head if children[j]] or head[:1]
        self.head_joint = int(turning[-1]) if head else -1
        steps = np.cumsum([1.0 if j in turning else 0.0 for j in head]) if head else np.zeros(0)
        self.head_share = np.concatenate([[0.0], steps / max(len(turning), 1)])
        in_head = np.zeros(N, bool)
        in_head[self.head] = True
        self.follow = np.flatnonzero(living & ~in_head)
        self.follow_slot = np.full(N, -1, np.int64)
        self.follow_slot[self.follow] = np.arange(len(self.follow))
        self.bone = bone
        self.head_slot = np.full(N, -1, np.int64)
        self.head_slot[self.head] = np.arange(len(self.head))
        self.levels = [lv for d in range(int(depth.max(initial=0)) + 1) if len(lv := np.flatnonzero(posed & (depth == d)))]
        legs_and_below = is_leg | under_leg
        self.leg_levels = [
            (lv, is_leg[lv]) for d in range(int(depth.max(initial=0)) + 1)
            if len(lv := np.flatnonzero(legs_and_below & (depth == d)))
        ]

    @staticmethod
    def _ancestors(parents: np.ndarray, j: int) -> list[int]:
        out, p = [], int(parents[j])
        while p >= 0:
            out.append(p)
            p = int(parents[p])
        return out
