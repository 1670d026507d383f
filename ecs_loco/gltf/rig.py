"""What a renderer needs of an imported (or exported) creature, and how to pose it.

A :class:`Rig` rides on ``CreatureSpec.rig``. Everything in it is in the
spec's *body frame* (metres, origin at the body origin the spec uses, +Z
forward, +Y up, +X left), so a renderer multiplies by the body's world
transform and nothing else. Posing is batched over creatures: ``(C, ...)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from ecs_loco.core.secondary import align_rotations
from ecs_loco.gltf.reader import MeshPart

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["Rig", "RigAnimation", "align_rotations", "clip_joint_matrices", "solved_joint_matrices"]


@dataclass(slots=True, eq=False)
class RigAnimation:
    """A file's own animation: joint matrices ``(T, N, 4, 4)`` in the clip's root frame at ``times`` ``(T,)``.

    The root frame is the one :class:`ecs_loco.core.clip.Clip` uses: yaw-only,
    origin at the clip's root, so ``world = placement(root position, yaw) @ mats``.
    """

    times: np.ndarray
    mats: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def sample(self, t: np.ndarray) -> np.ndarray:
        """Matrices ``(n, N, 4, 4)`` at playback times ``t`` ``(n,)`` (looping; nearest-key blend)."""
        t = np.asarray(t, np.float64) % max(self.duration, 1e-9)
        i = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        a = np.clip((t - self.times[i]) / (self.times[i + 1] - self.times[i]), 0.0, 1.0)[:, None, None, None]
        # Keys are dense (60 Hz): a plain blend of neighbouring matrices stays visibly rigid.
        return self.mats[i] * (1.0 - a) + self.mats[i + 1] * a


@dataclass(slots=True, eq=False)
class Rig:
    """Skeleton, skin and mesh of a creature, body frame.

    ``names`` joint names ``(N,)``; ``parents`` ``(N,)`` (-1: a root);
    ``bind`` ``(N, 4, 4)`` bind-pose joint matrices and ``inverse_bind`` their
    inverses; ``local_bind`` ``(N, 4, 4)`` each joint relative to its parent;
    ``body_joint`` the body bone; ``limb_joints`` maps a limb name to one rig
    joint index per entry of its ``rest_joints`` (-1 where the limb has a
    virtual tip on the ground below a joint that has no bone there);
    ``meshes`` skinned parts (positions in body frame); ``animations`` the
    file's clips as joint matrices; ``source`` the file it came from;
    ``limb_bind`` each limb's bind-pose chain ``(J, 3)`` (body frame, like its
    ``rest_joints``, which differ where set-up re-posed a spread bind pose to
    stand): the skin's bone directions; ``setup`` what automatic set-up
    decided (:class:`ecs_loco.gltf.report.SetupReport`, None for an export).
    """

    names: list[str]
    parents: np.ndarray
    bind: np.ndarray
    inverse_bind: np.ndarray
    local_bind: np.ndarray
    body_joint: int
    limb_joints: dict[str, np.ndarray]
    meshes: list[MeshPart]
    animations: dict[str, RigAnimation] = field(default_factory=dict)
    source: str = ""
    limb_bind: dict[str, np.ndarray] = field(default_factory=dict)
    setup: Any = None
    _plan: dict = field(default_factory=dict)

    @property
    def joint_count(self) -> int:
        return len(self.names)

    def plan(self, limb_names: tuple[str, ...]) -> _PosePlan:
        key = tuple(limb_names)
        if key not in self._plan:
            self._plan[key] = _PosePlan(self, key)
        return self._plan[key]


class _PosePlan:
    """Index arrays for posing one rig with its limbs in a given order (computed once per order).

    Per leg joint (flattened over limbs): its limb, its slot in the limb's
    joints, and the two slots whose segment it turns with (its own bone, or
    the one before for a chain's last joint). ``levels``: joints hanging
    below a leg joint that are not leg joints themselves, by depth, so each
    level follows its parent in one batched product.
    """

    def __init__(self, rig: Rig, limb_names: tuple[str, ...]) -> None:
        N = rig.joint_count
        leg_limb, leg_slot, seg_a, seg_b, leg_joint = [], [], [], [], []
        is_leg = np.zeros(N, bool)
        for li, name in enumerate(limb_names):
            idx = rig.limb_joints[name]
            for k, q in enumerate(idx):
                if q < 0:
                    continue  # a virtual tip: no bone of the skeleton there
                is_leg[q] = True
                leg_limb.append(li)
                leg_slot.append(k)
                a = k if k + 1 < len(idx) else k - 1
                seg_a.append(a)
                seg_b.append(a + 1)
                leg_joint.append(q)
        self.leg_limb = np.array(leg_limb, np.int64)
        self.leg_slot = np.array(leg_slot, np.int64)
        self.seg_a = np.array(seg_a, np.int64)
        self.seg_b = np.array(seg_b, np.int64)
        self.leg_joint = np.array(leg_joint, np.int64)
        self.bind_rot = rig.bind[self.leg_joint, :3, :3]
        depth = np.zeros(N, np.int64)
        follows_parent = np.zeros(N, bool)
        for j in range(N):
            p, d, under_leg = rig.parents[j], 0, False
            while p >= 0:
                under_leg |= bool(is_leg[p])
                p, d = rig.parents[p], d + 1
            depth[j] = d
            follows_parent[j] = under_leg and not is_leg[j]
        levels = [np.flatnonzero(follows_parent & (depth == d)) for d in range(int(depth.max(initial=0)) + 1)]
        self.levels = [lv for lv in levels if len(lv)]


def solved_joint_matrices(rig: Rig, limb_names: Sequence[str], body_rotation: npt.ArrayLike, body_position: npt.ArrayLike,
                          limb_joints: npt.ArrayLike, rest_joints: npt.ArrayLike) -> np.ndarray:
    """World joint matrices ``(C, N, 4, 4)`` of ``C`` creatures from their solved pose.

    ``body_rotation`` ``(C, 3, 3)`` and ``body_position`` ``(C, 3)`` the body
    transforms; ``limb_joints`` ``(C, L, Jmax, 3)`` world joints of the limbs
    in ``limb_names`` order; ``rest_joints`` ``(L, Jmax, 3)`` their body-frame
    rest joints (padded like ``limb_joints``). Each leg bone is its bind
    orientation turned by the shortest arc from its rest direction onto its
    solved direction, placed at its solved joint; the rest of the skeleton
    keeps its bind pose relative to the body (or to the leg bone it hangs from).
    """
    plan = rig.plan(tuple(limb_names))
    R = np.asarray(body_rotation, np.float64)
    p = np.asarray(body_position, np.float64)
    C = len(R)
    body = np.zeros((C, 4, 4))
    body[:, :3, :3] = R
    body[:, :3, 3] = p
    body[:, 3, 3] = 1.0
    out = body[:, None] @ rig.bind[None]
    if len(plan.leg_joint):
        J = np.asarray(limb_joints, np.float64)
        rest = np.array(rest_joints, np.float64)
        for k, name in enumerate(limb_names):
            # The skin's bones point along the bind pose, which a re-posed rest pose no longer follows.
            chain = rig.limb_bind.get(name)
            if chain is not None and len(chain) <= rest.shape[1]:
                rest[k, : len(chain)] = chain
                rest[k, len(chain):] = chain[-1]
        li = plan.leg_limb
        d_now = J[:, li, plan.seg_b] - J[:, li, plan.seg_a]
        d_rest = rest[li, plan.seg_b] - rest[li, plan.seg_a]
        d_rest_w = np.einsum("cij,kj->cki", R, d_rest)
        turn = align_rotations(d_rest_w, d_now)
        rot = turn @ np.einsum("cij,kjl->ckil", R, plan.bind_rot)
        legs = out[:, plan.leg_joint]
        legs[..., :3, :3] = rot
        legs[..., :3, 3] = J[:, li, plan.leg_slot]
        out[:, plan.leg_joint] = legs
    for level in plan.levels:
        out[:, level] = out[:, rig.parents[level]] @ rig.local_bind[level][None]
    return out


def clip_joint_matrices(rig: Rig, clip_name: str, time: npt.ArrayLike, root_position: npt.ArrayLike,
                        yaw: npt.ArrayLike) -> np.ndarray:
    """World joint matrices ``(C, N, 4, 4)`` of creatures playing the file's own clip.

    ``time`` ``(C,)`` playback times, ``root_position`` ``(C, 3)`` and ``yaw``
    ``(C,)`` the clip roots as :class:`ecs_loco.systems.keyframe_playback.KeyframePlayback` places them.
    """
    anim = rig.animations[clip_name]
    mats = anim.sample(np.atleast_1d(time))
    yaw = np.atleast_1d(np.asarray(yaw, np.float64))
    c, s = np.cos(yaw), np.sin(yaw)
    place = np.zeros((len(yaw), 4, 4))
    place[:, 0, 0], place[:, 0, 2], place[:, 2, 0], place[:, 2, 2] = c, s, -s, c
    place[:, 1, 1] = place[:, 3, 3] = 1.0
    place[:, :3, 3] = np.asarray(root_position, np.float64).reshape(-1, 3)
    return place[:, None] @ mats
