"""Rigged test creatures built in code and written as real glTF files (.glb, .gltf embedded or sibling .bin).

A rig is a list of joints ``(name, parent name or None, world position)``
in the file's units. :func:`write_rig` gives every weighted joint a little
box of skinned vertices around its bone, one skin per group of joints, the
inverse bind matrices from the joint positions, and optionally a looping
animation. Builders below make the varied creatures the set-up is tested on.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np
import pygltflib

from tests.gltf_writing import Buffer, add_box, write

Joint = tuple  # (name, parent or None, (x, y, z))


def write_rig(path, joints, *, unweighted=(), skins=None, fmt="glb", scale=1.0, animation=None, extra_nodes=()):
    """Write ``joints`` as a skinned glTF at ``path``; returns the path.

    ``unweighted`` names joints that get no vertices; ``skins`` splits joints
    into several skins (lists of names; a joint may be in more than one), each
    with its own mesh; ``fmt`` is ``"glb"``, ``"gltf"`` (data-URI buffer) or
    ``"gltf+bin"`` (sibling .bin file); positions are multiplied by ``scale``;
    ``animation`` maps a joint name to ``(times, translations (K, 3))`` of a clip "Wiggle".
    """
    path = pathlib.Path(path)
    names = [j[0] for j in joints]
    parent = {j[0]: j[1] for j in joints}
    world = {j[0]: np.asarray(j[2], np.float64) * scale for j in joints}
    children = {n: [c for c in names if parent[c] == n] for n in names}
    index = {n: i for i, n in enumerate(names)}
    skins = skins or [names]
    buf = Buffer()
    add, accessors = buf.add, buf.accessors

    nodes = []
    for n in names:
        p = parent[n]
        local = world[n] - (world[p] if p else 0.0)
        nodes.append(pygltflib.Node(name=n, translation=local.tolist(), children=[index[c] for c in children[n]]))
    meshes, skin_objs, mesh_nodes = [], [], []
    for s, group in enumerate(skins):
        pos, jts, wts, idx = [], [], [], []
        for local_j, n in enumerate(group):
            if n in unweighted:
                continue
            a = world[n]
            kids = [c for c in children[n] if c in group]
            b = world[kids[0]] if kids else a + np.array([0.0, -0.05, 0.0]) * scale
            r = 0.02 * scale + 0.1 * np.linalg.norm(b - a)
            rings = [a + (b - a) * t + [dx, 0.0, dz] for t in (0.2, 0.8) for dx, dz in ((-r, -r), (r, -r), (r, r), (-r, r))]
            add_box(pos, jts, wts, idx, rings, local_j)
        if not pos:
            continue
        meshes.append(buf.skinned_mesh(f"mesh{s}", pos, jts, wts, idx))
        ibm = np.array([np.linalg.inv(_translation(world[n])).T for n in group], np.float32)
        skin_objs.append(pygltflib.Skin(joints=[index[n] for n in group], inverseBindMatrices=add(ibm, pygltflib.FLOAT, "MAT4")))
        mesh_nodes.append(pygltflib.Node(name=f"skinned{s}", mesh=len(meshes) - 1, skin=len(skin_objs) - 1))
    roots = [index[n] for n in names if parent[n] is None]
    nodes.extend(mesh_nodes)
    for name, p in extra_nodes:
        nodes.append(pygltflib.Node(name=name))
        nodes[index[p]].children.append(len(nodes) - 1)
    scene_nodes = roots + list(range(len(names), len(names) + len(mesh_nodes)))
    animations = []
    if animation:
        samplers, channels = [], []
        for n, (times, values) in animation.items():
            p = parent[n]
            local = np.asarray(values, np.float64) * scale - (world[p] if p else 0.0)
            samplers.append(pygltflib.AnimationSampler(
                input=add(np.asarray(times, np.float32), pygltflib.FLOAT, "SCALAR", minmax=False),
                output=add(local.astype(np.float32), pygltflib.FLOAT, "VEC3")))
            accessors[samplers[-1].input].min = [float(np.min(times))]
            accessors[samplers[-1].input].max = [float(np.max(times))]
            channels.append(pygltflib.AnimationChannel(
                sampler=len(samplers) - 1, target=pygltflib.AnimationChannelTarget(node=index[n], path="translation")))
        animations.append(pygltflib.Animation(name="Wiggle", samplers=samplers, channels=channels))
    return write(path, fmt, buf, pygltflib.Asset(version="2.0"), scene_nodes, nodes, meshes, skin_objs, animations)


def _translation(p):
    m = np.eye(4)
    m[:3, 3] = p
    return m


def leg(prefix: str, parent: str, hip, outward, bones: int, height: float, length: float, toes: int = 0):
    """A leg of ``bones`` bones from ``hip`` going out along ``outward`` (x, z) and down to the ground.

    The knee rises above the hip, then the chain falls to the ground at
    ``length`` out; ``toes`` short toe bones fan out from the foot.
    """
    hip = np.asarray(hip, float)
    d = np.array([outward[0], 0.0, outward[1]], float)
    d /= np.linalg.norm(d)
    out = []
    prev = parent
    for k in range(bones + 1):
        t = k / bones
        # Up to a knee over the first third, then down to the ground: a spider-like arch.
        knee = hip[1] + 0.4 * height
        if t <= 1 / 3:
            y = hip[1] + (knee - hip[1]) * math.sin(1.5 * math.pi * t)
        else:
            y = knee * (1.0 - ((t - 1 / 3) / (2 / 3)) ** 1.3)
        p = hip + d * length * (0.6 * t + 0.4 * t * t) + np.array([0.0, y - hip[1], 0.0])
        if k == bones:
            p[1] = 0.0 if not toes else 0.04 * height
        name = f"{prefix}{k}"
        out.append((name, prev, tuple(p)))
        prev = name
    for k in range(toes):
        a = (k - (toes - 1) / 2) * 0.5
        foot = np.array(out[-1][2])
        tip = foot + np.array([math.sin(a) * 0.06 * height, -foot[1], math.cos(a) * 0.06 * height])
        out.append((f"{prefix}Toe{k}", prev, tuple(tip)))
    return out


def spider(legs_per_side: int = 4, bones: int = 5, size: float = 1.0, hip_offsets: bool = False):
    """A spider: body, abdomen chain, head with two fangs; ``legs_per_side`` pairs of legs."""
    h = 0.5 * size
    j = [("Root", None, (0.0, 0.0, 0.0)), ("Body", "Root", (0.0, h, 0.0))]
    j += [("Abdomen1", "Body", (0.0, h + 0.05 * size, -0.4 * size)), ("Abdomen2", "Abdomen1", (0.0, h + 0.1 * size, -0.9 * size))]
    j += [("Head", "Body", (0.0, h + 0.05 * size, 0.35 * size)),
          ("FangL", "Head", (0.05 * size, h - 0.1 * size, 0.45 * size)), ("FangR", "Head", (-0.05 * size, h - 0.1 * size, 0.45 * size))]
    for k in range(legs_per_side):
        z = (0.3 - 0.6 * k / max(legs_per_side - 1, 1)) * size
        ang = (45.0 - 90.0 * k / max(legs_per_side - 1, 1))
        for side, s in (("L", 1.0), ("R", -1.0)):
            parent = "Body"
            hip = (s * 0.2 * size, h, z)
            if hip_offsets:
                j.append((f"HipOffset{side}{k}", "Body", hip))
                parent = f"HipOffset{side}{k}"
                hip = (s * 0.25 * size, h, z)
            out = (s * math.cos(math.radians(ang)), math.sin(math.radians(ang)))
            j += leg(f"Leg{side}{k}_", parent, hip, out, bones, h, 1.0 * size)
    return j


def quadruped(bones: int = 3, size: float = 1.0, toes: int = 0, tail: bool = True, controls: bool = False):
    """A dog-like quadruped with upright legs of ``bones`` bones, a neck and head, a tail, optional IK controls."""
    h = 0.6 * size
    j = [("Root", None, (0.0, 0.0, 0.0)), ("Pelvis", "Root", (0.0, h, -0.4 * size)),
         ("Spine", "Pelvis", (0.0, h + 0.02 * size, 0.0)), ("Chest", "Spine", (0.0, h + 0.04 * size, 0.4 * size)),
         ("Neck", "Chest", (0.0, h + 0.25 * size, 0.55 * size)), ("Head", "Neck", (0.0, h + 0.35 * size, 0.7 * size)),
         ("Jaw", "Head", (0.0, h + 0.25 * size, 0.8 * size))]
    if tail:
        j += [("Tail1", "Pelvis", (0.0, h, -0.6 * size)), ("Tail2", "Tail1", (0.0, h - 0.15 * size, -0.8 * size)),
              ("Tail3", "Tail2", (0.0, h - 0.3 * size, -0.95 * size))]
    for where, parent, z in (("Front", "Chest", 0.4 * size), ("Hind", "Pelvis", -0.4 * size)):
        for side, s in (("L", 1.0), ("R", -1.0)):
            prev = parent
            for k in range(bones + 1):
                t = k / bones
                y = h * (1 - t)
                if k == bones:
                    y = 0.04 * size if toes else 0.0
                zig = 0.04 * size * math.sin(math.pi * t) * (1 if where == "Hind" else -1)
                name = f"{where}{side}{k}"
                j.append((name, prev, (s * 0.15 * size, y, z + zig)))
                prev = name
            for k in range(toes):
                a = (k - (toes - 1) / 2) * 0.5
                j.append((f"{where}{side}Toe{k}", prev, (s * 0.15 * size + math.sin(a) * 0.05 * size, 0.0, z + 0.06 * size)))
            if controls:
                j.append((f"IK_{where}{side}", "Root", (s * 0.15 * size, 0.0, z)))
    return j


def biped(size: float = 1.0):
    """Two legs and two arms: not a creature ecs-loco can walk."""
    h = 1.0 * size
    j = [("Hips", None, (0.0, h, 0.0)), ("Chest", "Hips", (0.0, 1.4 * size, 0.0)), ("Head", "Chest", (0.0, 1.7 * size, 0.0))]
    for side, s in (("L", 1.0), ("R", -1.0)):
        j += [(f"UpperLeg{side}", "Hips", (s * 0.1 * size, h, 0.0)), (f"LowerLeg{side}", f"UpperLeg{side}", (s * 0.1 * size, 0.5 * size, 0.03 * size)),
              (f"Foot{side}", f"LowerLeg{side}", (s * 0.1 * size, 0.0, 0.0))]
        j += [(f"Arm{side}", "Chest", (s * 0.2 * size, 1.4 * size, 0.0)), (f"ForeArm{side}", f"Arm{side}", (s * 0.25 * size, 1.1 * size, 0.0)),
              (f"Hand{side}", f"ForeArm{side}", (s * 0.27 * size, 0.85 * size, 0.0))]
    return j
