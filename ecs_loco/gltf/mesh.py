"""Simple skinned geometry for creatures that have no model: ellipsoid bodies, tapered legs, round feet.

:func:`generated_rig` builds a :class:`~ecs_loco.gltf.rig.Rig` for any spec
(one joint per body section, one per limb joint), so built-in creatures can
be exported and drawn like imported ones. Each bone's geometry is bound
rigidly to the joint it starts at; every joint carries weight, so the
automatic set-up finds the same legs when the file is read back.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ecs_loco.creatures import CreatureSpec
from ecs_loco.gltf.reader import MeshPart, vertex_normals
from ecs_loco.gltf.rig import Rig

__all__ = ["ellipsoid", "generated_rig", "limb_joint_name", "section_joint_name", "tapered_tube"]

BODY_COLOR = np.array([0.42, 0.36, 0.30, 1.0])
LEG_COLOR = np.array([0.70, 0.62, 0.50, 1.0])


def section_joint_name(s: int) -> str:
    return "body" if s == 0 else f"body{s}"


def limb_joint_name(limb: str, k: int) -> str:
    # The root joint carries the limb's own name: reading the file back names the legs the same.
    return limb if k == 0 else f"{limb}.{k}"


def ellipsoid(center: npt.ArrayLike, radii: npt.ArrayLike, rings: int = 8, segments: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(V, 3)`` and triangles ``(F, 3)`` of an ellipsoid (UV sphere)."""
    th = np.linspace(0.0, np.pi, rings + 1)
    ph = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    T, P = np.meshgrid(th, ph, indexing="ij")
    unit = np.stack([np.sin(T) * np.cos(P), np.cos(T), np.sin(T) * np.sin(P)], -1).reshape(-1, 3)
    verts = np.asarray(center) + unit * np.asarray(radii)
    tris = []
    for r in range(rings):
        for s in range(segments):
            a, b = r * segments + s, r * segments + (s + 1) % segments
            c, d = a + segments, b + segments
            tris += [(a, b, c), (b, d, c)]  # counter-clockwise seen from outside (glTF front faces)
    return verts, np.array(tris, np.int64)


def tapered_tube(a: npt.ArrayLike, b: npt.ArrayLike, r0: float, r1: float, segments: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """A closed tube from ``a`` (radius ``r0``) to ``b`` (radius ``r1``): vertices and triangles."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    u = b - a
    u /= max(np.linalg.norm(u), 1e-12)
    ref = np.array([0.0, 1.0, 0.0]) if abs(u[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
    v = np.cross(u, ref)
    v /= np.linalg.norm(v)
    w = np.cross(u, v)
    ang = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    ring = np.cos(ang)[:, None] * v + np.sin(ang)[:, None] * w
    verts = np.vstack([a + r0 * ring, b + r1 * ring, a[None], b[None]])
    tris = []
    for s in range(segments):
        t = (s + 1) % segments
        tris += [(s, t, segments + s), (t, segments + t, segments + s)]
        tris += [(2 * segments, t, s), (2 * segments + 1, segments + s, segments + t)]
    return verts, np.array(tris, np.int64)


def generated_rig(spec: CreatureSpec) -> Rig:
    """A skeleton and mesh for ``spec`` in its body frame (section ``s`` sits ``s`` spacings behind)."""
    names, parents, pos = [], [], []
    for s in range(spec.sections):
        names.append(section_joint_name(s))
        parents.append(s - 1)
        pos.append([0.0, 0.0, -s * spec.section_spacing])
    limb_joints = {}
    for limb in spec.limbs:
        offset = np.array([0.0, 0.0, -limb.section * spec.section_spacing])
        idx = []
        for k, p in enumerate(np.asarray(limb.rest_joints, float)):
            idx.append(len(names))
            names.append(limb_joint_name(limb.name, k))
            parents.append(limb.section if k == 0 else len(names) - 2)
            pos.append(p + offset)
        limb_joints[limb.name] = np.array(idx, np.int64)
    pos = np.array(pos)
    N = len(names)
    bind = np.tile(np.eye(4), (N, 1, 1))
    bind[:, :3, 3] = pos
    parents = np.array(parents, np.int64)
    inv = np.linalg.inv(bind)
    local = np.array([bind[j] if parents[j] < 0 else inv[parents[j]] @ bind[j] for j in range(N)])

    body_v, body_t, body_j = [], [], []
    for part in spec.parts or ():
        c = np.asarray(part.center) + [0.0, 0.0, -part.section * spec.section_spacing]
        v, t = ellipsoid(c, part.radii)
        body_t.append(t + sum(len(x) for x in body_v))
        body_v.append(v)
        body_j.append(np.full(len(v), part.section))
    leg_v, leg_t, leg_j = [], [], []
    scale = float(np.mean([np.asarray(l.bone_lengths).mean() for l in spec.limbs]))
    for limb in spec.limbs:
        idx = limb_joints[limb.name]
        P = pos[idx]
        n = len(P) - 1
        for k in range(n):
            length = float(np.linalg.norm(P[k + 1] - P[k]))
            r0 = max(0.1 * length, 0.02 * scale) * (1.0 - 0.4 * k / n)
            r1 = max(0.1 * length, 0.02 * scale) * (1.0 - 0.4 * (k + 1) / n)
            v, t = tapered_tube(P[k], P[k + 1], r0, r1)
            leg_t.append(t + sum(len(x) for x in leg_v))
            leg_v.append(v)
            leg_j.append(np.full(len(v), idx[k]))
        v, t = ellipsoid(P[-1], [0.06 * scale] * 3, rings=4, segments=6)
        leg_t.append(t + sum(len(x) for x in leg_v))
        leg_v.append(v)
        leg_j.append(np.full(len(v), idx[-1]))
    meshes = []
    for verts, tris, jts, color in ((body_v, body_t, body_j, BODY_COLOR), (leg_v, leg_t, leg_j, LEG_COLOR)):
        if not verts:
            continue
        V, F, J = np.vstack(verts), np.vstack(tris), np.concatenate(jts)
        joints = np.zeros((len(V), 4), np.int64)
        joints[:, 0] = J
        weights = np.zeros((len(V), 4))
        weights[:, 0] = 1.0
        meshes.append(MeshPart(V, vertex_normals(V, F), np.zeros((len(V), 2)), joints, weights, F.reshape(-1), None, color))
    return Rig(names, parents, bind, inv, local, 0, limb_joints, meshes, source="")
