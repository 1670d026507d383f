"""Rigs as artists export them, built in code and written as real glTF files.

:mod:`tests.rigs` places joints only. Files from Blender and other tools
differ: every bone has a head and a tail and points along its local +Y, the
tip of a leg is the tail of its last bone (no joint sits on the ground),
control bones (IK targets, poles, the armature root) are exported as joints
that carry no weight, names follow one of several side conventions, the whole
rig may face another axis than +Z, the bind pose may be spread flat or
raised, and the units may be centimetres. A rig here is a list of
:class:`Bone`; :func:`write_armature` writes it with a box of skinned
vertices along every deforming bone.
"""

from __future__ import annotations

import math
import pathlib
from typing import NamedTuple

import numpy as np
import pygltflib

from tests.gltf_writing import Buffer, add_box, write


class Bone(NamedTuple):
    """A bone as an armature editor holds it: head, tail (file units, +Y up, the rig facing +Z)."""

    name: str
    parent: str | None
    head: tuple
    tail: tuple
    deform: bool = True
    radius: float | None = None


#: The yaw (radians about +Y) that turns a rig built facing +Z to face each axis.
FACING = {"+z": 0.0, "-x": -math.pi / 2, "+x": math.pi / 2, "-z": math.pi}


def _yaw(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _frame(head, tail) -> np.ndarray:
    """World rotation of a bone: +Y along the bone, +Z as near world up (or forward) as it allows."""
    y = np.asarray(tail, float) - np.asarray(head, float)
    y /= np.linalg.norm(y)
    ref = np.array([0.0, 1.0, 0.0]) if abs(y[1]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, ref)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    return np.column_stack([x, y, z])


def matrix_quat(m: np.ndarray) -> list[float]:
    """(x, y, z, w) of a rotation matrix, from its largest diagonal term."""
    t = np.trace(m)
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-12))
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    q = np.array(q)
    return (q / np.linalg.norm(q)).tolist()


def _rot(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def write_armature(path, bones, *, skins=None, scale=1.0, facing="+z", walk=None, fmt="glb"):
    """Write ``bones`` as a skinned glTF at ``path``; returns the path.

    ``skins`` splits the bones into several skins (lists of names), each with
    its own mesh; ``scale`` multiplies every position (100: a rig in
    centimetres); ``facing`` turns the whole rig to face ``"+z"``, ``"-x"``,
    ``"+x"`` or ``"-z"``; ``walk`` maps a bone name to ``(phase, side)`` of a
    leg's first bone in a looping, walk-in-place clip "Walk" (side +1 for a
    leg on the rig's left, -1 on its right); ``fmt`` as :func:`tests.gltf_writing.save` takes it.
    """
    path = pathlib.Path(path)
    turn = _yaw(FACING[facing])
    names = [b.name for b in bones]
    index = {n: i for i, n in enumerate(names)}
    by_name = {b.name: b for b in bones}
    head = {b.name: turn @ np.asarray(b.head, float) * scale for b in bones}
    tail = {b.name: turn @ np.asarray(b.tail, float) * scale for b in bones}
    rot = {b.name: turn @ _frame(b.head, b.tail) for b in bones}
    buf = Buffer()
    add, accessors = buf.add, buf.accessors

    def local(n, R=None):
        """Translation and rotation of bone ``n`` relative to its parent (world rotation ``R``)."""
        R = rot[n] if R is None else R
        p = by_name[n].parent
        if p is None:
            return head[n], R
        return rot[p].T @ (head[n] - head[p]), rot[p].T @ R

    nodes = []
    for b in bones:
        t, r = local(b.name)
        kids = [index[c.name] for c in bones if c.parent == b.name]
        nodes.append(pygltflib.Node(name=b.name, translation=t.tolist(), rotation=matrix_quat(r), children=kids))
    meshes, skin_objs, mesh_nodes = [], [], []
    for s, group in enumerate(skins or [names]):
        pos, jts, wts, idx = [], [], [], []
        for local_j, n in enumerate(group):
            b = by_name[n]
            if not b.deform:
                continue
            a, c, R = head[n], tail[n], rot[n]
            length = np.linalg.norm(c - a)
            r = (b.radius * scale) if b.radius else 0.12 * length + 0.01 * scale
            rings = [a + (c - a) * t + R[:, 0] * dx + R[:, 2] * dz
                     for t in (0.0, 1.0) for dx, dz in ((-r, -r), (r, -r), (r, r), (-r, r))]
            add_box(pos, jts, wts, idx, rings, local_j)
        if not pos:
            continue
        meshes.append(buf.skinned_mesh(f"mesh{s}", pos, jts, wts, idx))
        ibm = []
        for n in group:
            m = np.eye(4)
            m[:3, :3], m[:3, 3] = rot[n], head[n]
            ibm.append(np.linalg.inv(m).T)
        ibm_acc = add(np.array(ibm, np.float32), pygltflib.FLOAT, "MAT4")
        skin_objs.append(pygltflib.Skin(joints=[index[n] for n in group], inverseBindMatrices=ibm_acc))
        mesh_nodes.append(pygltflib.Node(name=f"{path.stem}_mesh{s}", mesh=len(meshes) - 1, skin=len(skin_objs) - 1))
    roots = [index[b.name] for b in bones if b.parent is None]
    nodes.extend(mesh_nodes)
    animations = []
    if walk:
        animations.append(_walk_clip(walk, rot, local, index, add, accessors, turn))
    asset = pygltflib.Asset(version="2.0", generator="tests.artist_rigs")
    return write(path, fmt, buf, asset, roots + list(range(len(names), len(nodes))), nodes, meshes, skin_objs, animations)


#: Walk clip: its period (s), the swing of a leg's first bone about the vertical and its lift (radians).
WALK_PERIOD, WALK_SWING, WALK_LIFT = 1.0, 0.3, 0.25


def _walk_clip(walk, rot, local, index, add, accessors, turn):
    """Walk in place: each leg swings its first bone about the vertical, lifting while it swings forward."""
    times = np.linspace(0.0, WALK_PERIOD, 25)
    up = np.array([0.0, 1.0, 0.0])
    forward = turn @ np.array([0.0, 0.0, 1.0])
    samplers, channels = [], []
    for n, (phase, side) in walk.items():
        quats = []
        for t in times:
            w = 2 * math.pi * t / WALK_PERIOD + phase
            # A left leg's foot moves forward while the swing angle falls, a right leg's while it rises.
            lift = WALK_LIFT * max(0.0, -side * math.cos(w))
            D = _rot(up, WALK_SWING * math.sin(w)) @ _rot(forward, side * lift)
            quats.append(matrix_quat(local(n, D @ rot[n])[1]))
        inp = add(times.astype(np.float32), pygltflib.FLOAT, "SCALAR")
        accessors[inp].min, accessors[inp].max = [0.0], [float(times[-1])]
        samplers.append(pygltflib.AnimationSampler(input=inp, output=add(np.array(quats, np.float32), pygltflib.FLOAT, "VEC4")))
        channels.append(pygltflib.AnimationChannel(
            sampler=len(samplers) - 1, target=pygltflib.AnimationChannelTarget(node=index[n], path="rotation")))
    return pygltflib.Animation(name="Walk", samplers=samplers, channels=channels)


# ---------------------------------------------------------------- legs


def _leg_points(hip, outward, bones: int, length: float, hip_height: float, pose: str) -> list[np.ndarray]:
    """``bones + 1`` points from ``hip`` out along ``outward`` (x, z): an arch to the ground, or spread or raised."""
    hip = np.asarray(hip, float)
    d = np.array([outward[0], 0.0, outward[1]], float)
    d /= np.linalg.norm(d)
    pts = []
    for k in range(bones + 1):
        t = k / bones
        out = length * (0.55 * t + 0.45 * t * t)
        if pose == "standing":
            knee = 0.45 * hip_height
            y = hip[1] + knee * math.sin(1.5 * math.pi * t) if t <= 1 / 3 else (hip[1] + knee) * (1 - ((t - 1 / 3) / (2 / 3)) ** 1.3)
            out = length * (0.45 * t + 0.35 * t * t)
        elif pose == "spread":
            y = hip[1] + 0.08 * length * math.sin(math.pi * t)
        elif pose == "raised":
            y = hip[1] + 0.35 * length * t
        else:
            raise ValueError(f"pose must be standing, spread or raised, got {pose!r}")
        pts.append(hip + d * out + np.array([0.0, y - hip[1], 0.0]))
    return pts


def _chain(names, parent, pts, deform=True):
    out, prev = [], parent
    for n, a, b in zip(names, pts[:-1], pts[1:]):
        out.append(Bone(n, prev, tuple(a), tuple(b), deform))
        prev = n
    return out


def _spider_body(h: float):
    """Armature root, a body chain along +Z (thorax, neck, head with two-bone pincers) and an abdomen behind."""
    return [
        Bone("root", None, (0.0, 0.0, 0.0), (0.0, 0.0, 0.3), deform=False),
        Bone("Thorax", "root", (0.0, h, -0.15), (0.0, h, 0.2), radius=0.15),
        Bone("Neck", "Thorax", (0.0, h, 0.2), (0.0, h + 0.03, 0.3)),
        Bone("Head", "Neck", (0.0, h + 0.03, 0.3), (0.0, h + 0.05, 0.5), radius=0.1),
        Bone("Pincer.L", "Head", (0.05, h, 0.45), (0.09, h - 0.05, 0.58)),
        Bone("Pincer_tip.L", "Pincer.L", (0.09, h - 0.05, 0.58), (0.06, h - 0.1, 0.66)),
        Bone("Pincer.R", "Head", (-0.05, h, 0.45), (-0.09, h - 0.05, 0.58)),
        Bone("Pincer_tip.R", "Pincer.R", (-0.09, h - 0.05, 0.58), (-0.06, h - 0.1, 0.66)),
        Bone("Abdomen", "Thorax", (0.0, h, -0.15), (0.0, h + 0.1, -0.55), radius=0.2),
        Bone("Abdomen.001", "Abdomen", (0.0, h + 0.1, -0.55), (0.0, h + 0.05, -0.9), radius=0.18),
    ]


LEG_SEGMENTS5 = ("coxa", "femur", "patella", "tibia", "tarsus")


def blender_spider(pose: str = "standing", swap_names: bool = False, size: float = 1.0, leaf_bones: bool = False):
    """Eight legs of five bones named ``leg1_coxa.L`` ... with IK targets and poles under the root bone.

    ``swap_names``: every ``.L`` leg lies on the rig's right (names as seen from its front);
    ``leaf_bones``: a weightless ``..._end`` bone at the tail of every leaf bone (Blender's export option).
    Returns ``(bones, walk)``; ``walk`` is :func:`write_armature`'s argument for a tetrapod walk.
    """
    h = 0.45
    bones = _spider_body(h)
    walk = {}
    for k in range(4):
        z = 0.15 - 0.1 * k
        ang = math.radians(50.0 - 33.0 * k)
        for side, s in (("L", 1.0), ("R", -1.0)):
            named = {"L": "R", "R": "L"}[side] if swap_names else side
            pts = _leg_points((s * 0.12, h, z), (s * math.cos(ang), math.sin(ang)), 5, 1.05, h, pose)
            names = [f"leg{k + 1}_{seg}.{named}" for seg in LEG_SEGMENTS5]
            bones += _chain(names, "Thorax", pts)
            tip, knee = pts[-1], pts[2]
            if leaf_bones:
                bones.append(Bone(f"{names[-1]}_end", names[-1], tuple(tip), tuple(tip + (pts[-1] - pts[-2]) * 0.2),
                                  deform=False))
            bones.append(Bone(f"IK_leg{k + 1}.{named}", "root", tuple(tip), tuple(tip + [0, 0, 0.1]), deform=False))
            pole = knee + np.array([s * 0.3, 0.3, 0.0])
            bones.append(Bone(f"pole_leg{k + 1}.{named}", "root", tuple(pole), tuple(pole + [0, 0, 0.1]), deform=False))
            # Alternating tetrapods: L1, R2, L3, R4 against R1, L2, R3, L4.
            walk[names[0]] = (math.pi * ((k + (side == "R")) % 2), s)
    return [_scaled(b, size) for b in bones], {n: v for n, v in walk.items()}


def _scaled(b: Bone, size: float) -> Bone:
    return b._replace(head=tuple(np.multiply(b.head, size)), tail=tuple(np.multiply(b.tail, size)),
                      radius=None if b.radius is None else b.radius * size)


def hexapod_spider(pose: str = "standing"):
    """Six legs of six bones named ``front_leg_01_l`` ... straight under a bare ``root``; no animation.

    A weighted ``body`` bone with a ``head`` is the legs' sibling under the root.
    """
    h = 0.35
    bones = [
        Bone("root", None, (0.0, h, 0.0), (0.0, h, 0.2), deform=False),
        Bone("body", "root", (0.0, h, -0.25), (0.0, h + 0.02, 0.2), radius=0.14),
        Bone("head", "body", (0.0, h + 0.02, 0.2), (0.0, h + 0.04, 0.38), radius=0.08),
        Bone("tail", "body", (0.0, h, -0.25), (0.0, h + 0.05, -0.6), radius=0.12),
    ]
    for k, where in enumerate(("front", "middle", "back")):
        z = 0.15 - 0.15 * k
        ang = math.radians(40.0 - 40.0 * k)
        for side, s in (("l", 1.0), ("r", -1.0)):
            pts = _leg_points((s * 0.12, h, z), (s * math.cos(ang), math.sin(ang)), 6, 0.8, h, pose)
            bones += _chain([f"{where}_leg_{seg:02d}_{side}" for seg in range(1, 7)], "root", pts)
    return bones


def quadruped_mixamo(prefix: str = "mixamorig:", twist: bool = False):
    """A dog-like rig named the Mixamo way (``mixamorig:LeftUpLeg``): ``Left``/``Right`` words, no dots.

    ``twist``: every upper leg bone carries a weighted twist bone along it (as game rigs do), and every
    lower leg an unnamed one.
    """
    h = 0.5
    bones = [
        Bone(f"{prefix}Hips", None, (0.0, h, -0.3), (0.0, h + 0.02, 0.0), radius=0.1),
        Bone(f"{prefix}Spine", f"{prefix}Hips", (0.0, h + 0.02, 0.0), (0.0, h + 0.03, 0.3), radius=0.1),
        Bone(f"{prefix}Neck", f"{prefix}Spine", (0.0, h + 0.03, 0.3), (0.0, h + 0.2, 0.42)),
        Bone(f"{prefix}Head", f"{prefix}Neck", (0.0, h + 0.2, 0.42), (0.0, h + 0.25, 0.6), radius=0.08),
        Bone(f"{prefix}Tail", f"{prefix}Hips", (0.0, h, -0.3), (0.0, h - 0.1, -0.6)),
        Bone(f"{prefix}Tail1", f"{prefix}Tail", (0.0, h - 0.1, -0.6), (0.0, h - 0.2, -0.8)),
    ]
    for where, parent, z, zig in (("Arm", "Spine", 0.3, -1.0), ("UpLeg", "Hips", -0.3, 1.0)):
        for side, s in (("Left", 1.0), ("Right", -1.0)):
            pts = [np.array([s * 0.12, h * (1 - t), z + zig * 0.05 * math.sin(math.pi * t)]) for t in (0.0, 0.45, 0.85, 1.0)]
            parts = ("UpLeg", "Leg", "Foot") if where == "UpLeg" else ("Arm", "ForeArm", "Hand")
            bones += _chain([f"{prefix}{side}{p}" for p in parts], f"{prefix}{parent}", pts)
            if twist:
                mid = (pts[0] + pts[1]) / 2
                bones.append(Bone(f"{prefix}{side}{parts[0]}Twist", f"{prefix}{side}{parts[0]}", tuple(mid),
                                  tuple(mid + (pts[1] - pts[0]) * 0.2)))
                mid = pts[1] + (pts[2] - pts[1]) * 0.4
                bones.append(Bone(f"{prefix}{side}{parts[1]}Sub", f"{prefix}{side}{parts[1]}", tuple(mid),
                                  tuple(mid + (pts[2] - pts[1]) * 0.2)))
    return bones
