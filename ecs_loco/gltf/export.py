"""Write a creature as a rigged .glb: skeleton, skinned mesh, and keyframe clips baked from the procedural walk.

The file's model space is the creature's body frame lifted so the ground
at rest is ``y = 0`` (+Y up, +Z forward, metres), which is glTF's own
convention, so it opens the right way up in Blender or any glTF viewer.
Clips become standard animation channels: each joint's translation and
rotation at every keyframe. Leg bones turn by the shortest arc from their
rest direction onto the baked segment directions, the same rule the
skinned renderer uses, so the file plays back what the simulation drew.
"""

from __future__ import annotations

import io
import pathlib
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from ecs_loco.bake import bake_clip
from ecs_loco.core.clip import Clip
from ecs_loco.core.frames import to_body_yaw, yaw_rotation
from ecs_loco.core.rotations import matrix_quaternions
from ecs_loco.creatures import CreatureSpec, reference_creature
from ecs_loco.extras import require
from ecs_loco.gltf.mesh import generated_rig
from ecs_loco.gltf.rig import Rig, solved_joint_matrices

if TYPE_CHECKING:  # annotations only: the facade's simulation imports this package
    from ecs_loco.simulation import Simulation
    import os
    from collections.abc import Iterable

__all__ = ["export_gltf", "matrix_to_quat", "record_clip"]


#: Alias of :func:`ecs_loco.core.rotations.matrix_quaternions` (x, y, z, w, ``w >= 0``), kept under the
#: name the exporter's callers import.
matrix_to_quat = matrix_quaternions


def _decompose(M: np.ndarray):
    """Translation ``(..., 3)``, quaternion ``(..., 4)`` and scale ``(..., 3)`` of affine matrices."""
    t = M[..., :3, 3]
    s = np.linalg.norm(M[..., :3, :3], axis=-2)
    R = M[..., :3, :3] / np.maximum(s[..., None, :], 1e-12)
    return t, matrix_quaternions(R), s


def _spec_of(creature) -> CreatureSpec:
    if isinstance(creature, CreatureSpec):
        return creature.validated()
    if isinstance(creature, str):
        return reference_creature(creature)
    raise TypeError(f"creature must be a reference creature name or a CreatureSpec, got {creature!r}")


def export_gltf(creature: str | CreatureSpec, path: str | os.PathLike[str],
                clips: str | Clip | Iterable[str | Clip] = ("walk", "idle")) -> pathlib.Path:
    """Write ``creature`` as a rigged binary glTF at ``path``; returns the path.

    ``creature``: a reference creature name or a :class:`CreatureSpec`
    (loaded from a file or not: a loaded one keeps its own mesh, skeleton
    and texture). ``clips``: names to bake from the procedural system on
    flat ground (``"walk"``, ``"idle"``), names of the spec's own clips, or
    :class:`Clip` objects (say, a run over terrain from :func:`record_clip`) whose limbs
    match the spec's. Raises ValueError for an unknown clip or a path whose
    folder does not exist.
    """
    import pygltflib


    spec = _spec_of(creature)
    p = pathlib.Path(path)
    if not p.parent.is_dir():
        raise ValueError(f"path {str(p)!r}: folder {str(p.parent)!r} does not exist")
    if isinstance(clips, (str, Clip)):
        clips = (clips,)
    baked: list[Clip] = []
    for c in clips:
        if isinstance(c, Clip):
            baked.append(c)
        elif c in spec.clips:
            baked.append(spec.clips[c])
        elif c in ("walk", "idle"):
            baked.append(bake_clip(spec, c))
        else:
            raise ValueError(f"unknown clip {c!r} for {spec.name!r}: bake 'walk' or 'idle', or pass a Clip")
    rig = spec.rig if isinstance(spec.rig, Rig) else generated_rig(spec)
    lift = -min(float(np.asarray(l.rest_joints)[-1, 1]) for l in spec.limbs)
    up = np.eye(4)
    up[1, 3] = lift
    bind = up @ rig.bind
    N = rig.joint_count

    w = _Writer()
    nodes = []
    children = [[] for _ in range(N)]
    for j, par in enumerate(rig.parents):
        if par >= 0:
            children[par].append(j)
    local = np.array([bind[j] if rig.parents[j] < 0 else np.linalg.inv(bind[rig.parents[j]]) @ bind[j] for j in range(N)])
    t, q, s = _decompose(local)
    for j in range(N):
        node = pygltflib.Node(name=rig.names[j], translation=t[j].tolist(), rotation=q[j].tolist(), children=children[j])
        if not np.allclose(s[j], 1.0, atol=1e-6):
            node.scale = s[j].tolist()
        nodes.append(node)
    ibm = np.linalg.inv(bind).transpose(0, 2, 1).astype(np.float32)  # column-major
    skin = pygltflib.Skin(joints=list(range(N)), inverseBindMatrices=w.add(ibm.reshape(N, 16), "MAT4"), skeleton=0)
    primitives, materials, images, textures = [], [], [], []
    for part in rig.meshes:
        pos = (part.positions + [0.0, lift, 0.0]).astype(np.float32)
        attrs = pygltflib.Attributes(
            POSITION=w.add(pos, "VEC3", target=pygltflib.ARRAY_BUFFER, minmax=True),
            NORMAL=w.add(part.normals.astype(np.float32), "VEC3", target=pygltflib.ARRAY_BUFFER),
            TEXCOORD_0=w.add(part.uvs.astype(np.float32), "VEC2", target=pygltflib.ARRAY_BUFFER),
            JOINTS_0=w.add(part.joints.astype(np.uint16), "VEC4", target=pygltflib.ARRAY_BUFFER),
            WEIGHTS_0=w.add(part.weights.astype(np.float32), "VEC4", target=pygltflib.ARRAY_BUFFER),
        )
        indices = w.add(part.indices.astype(np.uint32), "SCALAR", target=pygltflib.ELEMENT_ARRAY_BUFFER)
        pbr = pygltflib.PbrMetallicRoughness(baseColorFactor=[float(c) for c in part.base_color], metallicFactor=0.0,
                                             roughnessFactor=0.9)
        if part.image is not None:
            require("demo", "writing a glTF texture")
            from PIL import Image

            buf = io.BytesIO()
            Image.fromarray(part.image).save(buf, format="PNG")
            images.append(pygltflib.Image(bufferView=w.raw(buf.getvalue()), mimeType="image/png"))
            textures.append(pygltflib.Texture(source=len(images) - 1, sampler=0))
            pbr.baseColorTexture = pygltflib.TextureInfo(index=len(textures) - 1)
        materials.append(pygltflib.Material(name=f"{spec.name}_{len(materials)}", pbrMetallicRoughness=pbr))
        primitives.append(pygltflib.Primitive(attributes=attrs, indices=indices, material=len(materials) - 1))
    nodes.append(pygltflib.Node(name=spec.name, mesh=0, skin=0))
    animations = [_animation(w, spec, rig, up, c) for c in baked]
    roots = [j for j in range(N) if rig.parents[j] < 0]
    g = pygltflib.GLTF2(
        asset=pygltflib.Asset(version="2.0", generator="ecs-loco export_gltf"),
        scene=0,
        scenes=[pygltflib.Scene(nodes=roots + [N])],
        nodes=nodes,
        meshes=[pygltflib.Mesh(name=spec.name, primitives=primitives)],
        skins=[skin],
        materials=materials,
        images=images,
        textures=textures,
        samplers=[pygltflib.Sampler(magFilter=9729, minFilter=9987)] if textures else [],
        animations=animations,
        accessors=w.accessors,
        bufferViews=w.views,
        buffers=[pygltflib.Buffer(byteLength=len(w.blob))],
    )
    g.set_binary_blob(bytes(w.blob))
    g.save_binary(str(p))
    return p


def record_clip(sim: Simulation, body: int, seconds: float, name: str = "run") -> Clip:
    """Record a procedural creature's drawn pose for ``seconds`` into a one-shot clip (say, a run over terrain).

    The clip's frame is the creature's heading at the start, held fixed (so
    a turn shows in the joints and the root path): root x, z its path, root y
    its height above the ground level where it started, so the exported file
    climbs the hills it walked. Every body section's position and full
    rotation (its tilt on a slope as well as its yaw) are recorded in that
    frame, so the exported body leans as the simulation drew it. The
    simulation is stepped; keep driving it as you like beforehand. Raises
    ValueError for ``seconds`` that is not a number > 0.
    """
    if isinstance(seconds, bool) or not isinstance(seconds, (int, float)) or not seconds > 0:
        raise ValueError(f"seconds must be a number > 0, got {seconds!r}")
    start = sim.pose(body)
    yaw0 = float(np.arctan2(start.body_rotation[0, 2], start.body_rotation[2, 2]))
    frame = yaw_rotation(yaw0)
    origin0 = start.body_position.copy()
    ground0 = float(sim.terrain.height_at(np.array([origin0[0]]), np.array([origin0[2]]))[0])
    n = max(2, round(seconds / sim.dt) + 1)
    joints, root, sec_pos, sec_rot = [], [], [], []
    for k in range(n):
        p = start if k == 0 else sim.pose(body)
        jmax = max(len(j) for j in p.joints)
        J = np.stack([np.concatenate([j, np.repeat(j[-1:], jmax - len(j), 0)]) for j in p.joints])
        joints.append(to_body_yaw(yaw0, J - p.body_position))
        r = to_body_yaw(yaw0, p.body_position - origin0)
        r[1] = p.body_position[1] - ground0
        root.append(r)
        sec_pos.append(to_body_yaw(yaw0, p.sections - p.body_position))
        sec_rot.append(frame.T @ p.section_rotations)
        if k + 1 < n:
            sim.step(1)
    times = np.arange(n) * sim.dt
    rot = np.stack(sec_rot)
    return Clip(name, times, np.stack(joints), np.stack(root), np.stack(sec_pos),
                np.arctan2(rot[..., 0, 2], rot[..., 2, 2]), loop=False, section_rotation=rot)


def _animation(w: _Writer, spec: CreatureSpec, rig: Rig, up: np.ndarray, clip: Clip):
    """One glTF animation of ``clip``: translation and rotation of every joint at every keyframe."""
    import pygltflib

    T = len(clip.times)
    names = tuple(l.name for l in spec.limbs)
    jmax = clip.joints.shape[2]
    rest = np.zeros((len(names), jmax, 3))
    for i, l in enumerate(spec.limbs):
        idx = rig.limb_joints[l.name]
        r = np.where((idx >= 0)[:, None], rig.bind[np.maximum(idx, 0), :3, 3], np.asarray(l.rest_joints))
        rest[i, : len(r)] = r
        rest[i, len(r):] = r[-1]
    root = np.asarray(clip.root, np.float64)
    body_pos = root.copy()  # x, z along the path; y the body's height above the ground (ground at 0)
    # Clip joints are in the root (yaw) frame; the clip does not turn, so model space is that frame moved.
    world_joints = clip.joints + body_pos[:, None, None, :]
    # Each section's rotation in model space: the full one when the clip kept it (tilt included), else its yaw.
    S = clip.section_pos.shape[1]
    rotation = clip.section_rotation if clip.section_rotation is not None else yaw_rotation(clip.section_yaw)
    R = rotation[:, 0] if S else np.tile(np.eye(3), (T, 1, 1))
    W = solved_joint_matrices(rig, names, R, body_pos, world_joints, rest)
    if spec.sections > 1 and S == spec.sections:
        for s in range(1, spec.sections):
            M = np.tile(np.eye(4), (T, 1, 1))
            M[:, :3, :3] = rotation[:, s]
            M[:, :3, 3] = body_pos + clip.section_pos[:, s]
            sec_bind = up @ rig.bind[s]
            offset = np.eye(4)
            offset[:3, :3] = sec_bind[:3, :3]
            W[:, s] = M @ offset
    parents = rig.parents
    inv = np.linalg.inv(W)
    local = np.where(
        (parents < 0)[None, :, None, None], W, inv[:, np.maximum(parents, 0)] @ W
    )
    t, q, _s = _decompose(local)
    # Neighbouring keys on the same hemisphere, so players interpolate the short way.
    flip = np.cumsum(np.r_[np.zeros((1, q.shape[1]), bool), (q[1:] * q[:-1]).sum(-1) < 0], axis=0) % 2 == 1
    q = np.where(flip[..., None], -q, q)
    times = w.add(clip.times.astype(np.float32), "SCALAR", minmax=True)
    samplers, channels = [], []
    for j in range(rig.joint_count):
        for path, values, kind in (("translation", t[:, j], "VEC3"), ("rotation", q[:, j], "VEC4")):
            samplers.append(pygltflib.AnimationSampler(input=times, output=w.add(values.astype(np.float32), kind)))
            channels.append(pygltflib.AnimationChannel(
                sampler=len(samplers) - 1, target=pygltflib.AnimationChannelTarget(node=j, path=path)))
    return pygltflib.Animation(name=clip.name, samplers=samplers, channels=channels)


class _Writer:
    """One binary buffer and its views and accessors."""

    _TYPES: ClassVar[dict] = {np.dtype(np.float32): 5126, np.dtype(np.uint16): 5123, np.dtype(np.uint32): 5125}

    def __init__(self) -> None:
        self.blob = bytearray()
        self.views: list = []
        self.accessors: list = []

    def raw(self, data: bytes, target=None) -> int:
        import pygltflib

        while len(self.blob) % 4:
            self.blob.append(0)
        self.views.append(pygltflib.BufferView(buffer=0, byteOffset=len(self.blob), byteLength=len(data), target=target))
        self.blob.extend(data)
        return len(self.views) - 1

    def add(self, array: np.ndarray, kind: str, target=None, minmax: bool = False) -> int:
        import pygltflib

        a = np.ascontiguousarray(array)
        view = self.raw(a.tobytes(), target)
        acc = pygltflib.Accessor(bufferView=view, componentType=self._TYPES[a.dtype], count=len(a), type=kind)
        if minmax:
            flat = a.reshape(len(a), -1)
            acc.min = [float(v) for v in flat.min(axis=0)]
            acc.max = [float(v) for v in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1
