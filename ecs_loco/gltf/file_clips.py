"""A file's own animations as keyframe clips (joint positions) and rig matrices (for skinning)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.core.clip import Clip
from ecs_loco.gltf.reader import GltfModel, sample_locals, world_matrices
from ecs_loco.gltf.rig import Rig, RigAnimation
from ecs_loco.gltf.validate import RESAMPLE_RATE, check_resampling

if TYPE_CHECKING:
    from ecs_loco.creatures import CreatureSpec

__all__ = ["file_clips", "to_body_frame"]

def to_body_frame(M: np.ndarray, R: np.ndarray, scale: float, origin: np.ndarray) -> np.ndarray:
    """Matrices ``(..., 4, 4)`` in file units and axes turned by ``R`` ``(3, 3)``, scaled to metres, moved by
    ``-origin`` ``(3,)``: file frame to body frame (rotations stay unscaled)."""
    out = np.array(M, np.float64, copy=True)
    out[..., :3, :3] = R @ M[..., :3, :3]
    out[..., :3, 3] = (M[..., :3, 3] * scale) @ R.T - origin
    return out


def file_clips(model: GltfModel, spec: CreatureSpec, rig: Rig, scale: float, R: np.ndarray, origin: np.ndarray,
               bind_ride: float, limb_bind: dict[str, np.ndarray], clip_rate: float = RESAMPLE_RATE) -> dict[str, Clip]:
    """Every animation of ``model`` as a :class:`Clip` by name; ``rig.animations`` gets their matrices.

    ``bind_ride``: how far the file's own ground lies below the body origin;
    ``limb_bind``: each limb's bind-pose chain (body frame), where its virtual
    tip rides on the joint above it; ``clip_rate`` keys per second a sparse
    animation is resampled to (a dense one keeps its own keys). Raises
    ValueError naming the animation when resampling it at that rate would make
    more matrices than :data:`ecs_loco.gltf.validate.MAX_SAMPLED_MATRICES`.
    """
    clips = {}
    node_of = model.joints
    body = rig.body_joint
    for name, channels in model.animations.items():
        end = max((float(ch.times.max()) for ch in channels if len(ch.times)), default=0.0)
        if not end > 0 or not math.isfinite(end):
            continue
        check_resampling([ch.times for ch in channels], len(model.parent), model.path, f"animations[{name!r}]",
                         clip_rate)
        keys = np.unique(np.concatenate([[0.0], *[ch.times for ch in channels]]))
        # Keep the file's own keys when they are dense (say, our own exports); resample sparse ones.
        if len(keys) >= end * clip_rate:
            times = keys
        else:
            times = np.linspace(0.0, end, max(2, math.ceil(end * clip_rate) + 1))
        n = len(times)
        W = to_body_frame(world_matrices(model, sample_locals(model, channels, times))[:, node_of], R, scale, origin)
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
            chain = limb_bind[l.name]
            for k, q in enumerate(idx):
                if q >= 0:
                    pos[:, li, k] = W[:, q, :3, 3]
                else:
                    # The virtual tip rides on the joint above it as in the bind pose.
                    pj = idx[k - 1]
                    off = rig.inverse_bind[pj] @ np.append(chain[k], 1.0)
                    pos[:, li, k] = (W[:, pj] @ off)[:, :3]
            pos[:, li, len(idx):] = pos[:, li, len(idx) - 1 : len(idx)]
        local = np.einsum("nji,nlkj->nlki", Ry, pos - root_pos[:, None, None, :])
        root = root_pos.copy()
        root[:, 1] = root_pos[:, 1] + bind_ride
        root[:, [0, 2]] -= root_pos[0, [0, 2]]
        root = _root_motion(root, local, times, bind_ride)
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
