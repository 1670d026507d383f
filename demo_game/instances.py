"""Per-instance rows for the instanced draws, built from packed columns with numpy.

A row is :data:`demo_game.render.INSTANCE_FLOATS` = 24 float32: the model
matrix column-major (16), colour RGBA (4), params (taper, grid, emissive, 0).
Every builder takes whole batches, ``(N, 3)`` positions and so on; nothing
here loops over limbs. :class:`CreaturePlan` holds the index arrays that map
the locomotion world's rows (bodies, limbs, joints, keyframe groups) to
drawn parts; it is rebuilt only when the world repacks.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from ecs_loco.components import KeyframeAnimation, TipConstraint, Transform
from demo_game.transforms import orthonormal_frames
from ecs_loco.core.frames import yaw_rotation

ROW = 24

#: Per creature: body colour, leg colour, joint colour, leg radius at the hip (m).
STYLES = {
    "spider": ((0.30, 0.22, 0.20), (0.36, 0.28, 0.24), (0.85, 0.45, 0.15), 0.05),
    "mech_spider": ((0.55, 0.58, 0.62), (0.42, 0.45, 0.50), (0.95, 0.75, 0.20), 0.085),
    "alien_crab": ((0.75, 0.30, 0.45), (0.65, 0.35, 0.50), (0.35, 0.85, 0.75), 0.07),
    "centipede": ((0.62, 0.42, 0.12), (0.45, 0.30, 0.10), (0.95, 0.80, 0.35), 0.04),
}
#: Keyframe twins are drawn with the same model, tinted toward this colour.
TWIN_TINT = (0.55, 0.72, 1.0)
TWIN_TINT_AMOUNT = 0.35


def style(name: str):
    """Colours and leg radius for a creature name (a stable made-up one for names not listed)."""
    if name in STYLES:
        return STYLES[name]
    h = zlib.crc32(name.encode())
    base = np.array([(h >> s & 255) / 255 for s in (0, 8, 16)]) * 0.5 + 0.25
    return tuple(base), tuple(base * 0.8), (0.9, 0.6, 0.2), 0.05


def rows(translation: np.ndarray, basis: np.ndarray, colour: np.ndarray, params: np.ndarray) -> np.ndarray:
    """Instance rows ``(N, 24)`` from translations ``(N, 3)``, bases ``(N, 3, 3)`` (columns = the
    scaled local axes, mutually orthogonal), colours ``(N, 4)`` and params ``(N, 4)``."""
    n = len(translation)
    out = np.zeros((n, ROW), np.float32)
    m = out[:, :16].reshape(n, 4, 4)  # m[:, c] is column c
    m[:, :3, :3] = np.swapaxes(basis, 1, 2)
    m[:, 3, :3] = translation
    m[:, 3, 3] = 1.0
    out[:, 16:20] = colour
    out[:, 20:24] = params
    return out


def _params(n: int, taper=1.0, grid=0.0, emissive=0.0) -> np.ndarray:
    p = np.zeros((n, 4), np.float32)
    p[:, 0], p[:, 1], p[:, 2] = taper, grid, emissive
    return p


def _rgba(colour, n: int) -> np.ndarray:
    c = np.asarray(colour, np.float32)
    if c.ndim == 1:
        c = np.broadcast_to(c, (n, c.shape[0]))
    if c.shape[1] == 3:
        c = np.concatenate([c, np.ones((n, 1), np.float32)], axis=1)
    return c


def sphere_rows(center: np.ndarray, radius, colour, grid=0.0, emissive=0.0) -> np.ndarray:
    """Spheres at ``center`` ``(N, 3)`` of ``radius`` (scalar or ``(N,)``)."""
    n = len(center)
    r = np.broadcast_to(np.asarray(radius, float), (n,))
    basis = np.eye(3)[None] * r[:, None, None]
    return rows(center, basis, _rgba(colour, n), _params(n, grid=grid, emissive=emissive))


def ellipsoid_rows(center: np.ndarray, rotation: np.ndarray, radii: np.ndarray, colour, grid=0.0) -> np.ndarray:
    """Ellipsoids: ``rotation`` ``(N, 3, 3)`` body-to-world, ``radii`` ``(N, 3)`` along its axes."""
    n = len(center)
    return rows(center, rotation * radii[:, None, :], _rgba(colour, n), _params(n, grid=grid))


def segment_rows(a: np.ndarray, b: np.ndarray, r0, r1, colour) -> np.ndarray:
    """Tapered cylinders from ``a`` to ``b`` ``(N, 3)``, radius ``r0`` at ``a`` and ``r1`` at ``b``."""
    n = len(a)
    r0 = np.broadcast_to(np.asarray(r0, float), (n,))
    r1 = np.broadcast_to(np.asarray(r1, float), (n,))
    d = b - a
    length = np.linalg.norm(d, axis=1)
    axis = d / np.maximum(length, 1e-9)[:, None]
    axis[length < 1e-9] = (0.0, 1.0, 0.0)
    u, v = orthonormal_frames(axis)
    basis = np.stack([u * r0[:, None], d + (length < 1e-9)[:, None] * axis * 1e-6, v * r0[:, None]], axis=2)
    return rows(a, basis, _rgba(colour, n), _params(n, taper=r1 / np.maximum(r0, 1e-9)))


def box_rows(center: np.ndarray, size: np.ndarray, yaw_deg: np.ndarray, colour, grid=0.0) -> np.ndarray:
    """Boxes of full extents ``size`` ``(N, 3)`` rotated about +Y by ``yaw_deg`` ``(N,)``."""
    n = len(center)
    R = yaw_rotation(np.radians(np.asarray(yaw_deg, float)))
    return rows(center, R * size[:, None, :], _rgba(colour, n), _params(n, grid=grid))


def shadow_rows(points: np.ndarray, radius: np.ndarray, strength: float, terrain,
                ground: np.ndarray | None = None) -> np.ndarray:
    """Blob shadows under ``points`` ``(N, 3)``: discs tilted to the heightfield below, larger and
    fainter the higher the point is above it.

    ``ground`` ``(N,)`` gives the surface height where it is known (a planted foot stands on it);
    otherwise the heightfield is sampled (obstacles are ignored: cheap, and a disc hidden inside
    a boulder costs nothing).
    """
    n = len(points)
    if n == 0:
        return np.zeros((0, ROW), np.float32)
    x, z = points[:, 0], points[:, 2]
    g = terrain.height_at(x, z) if ground is None else ground
    normal = terrain.normal_at(x, z)
    height = np.maximum(points[:, 1] - g, 0.0)
    fade = np.clip(1.0 - height / 3.0, 0.0, 1.0)
    r = radius * (1.0 + 0.35 * np.minimum(height, 2.0))
    u, v = orthonormal_frames(normal)
    basis = np.stack([u * r[:, None], normal, v * r[:, None]], axis=2)
    colour = np.zeros((n, 4), np.float32)
    colour[:, 3] = strength * fade
    base = np.stack([x, g, z], axis=1) + normal * 0.03
    return rows(base, basis, colour, _params(n))


def tint(colour: np.ndarray, amount: float = TWIN_TINT_AMOUNT) -> np.ndarray:
    c = np.array(colour, np.float32)
    c[..., :3] = c[..., :3] * (1 - amount) + np.asarray(TWIN_TINT, np.float32) * amount
    return c


@dataclass
class Batch:
    """Instance rows of one frame, by mesh kind."""

    sphere: list
    sphere_lo: list
    joint: list
    cylinder: list
    cylinder_lo: list
    box: list
    shadow: list

    KINDS = ("sphere", "sphere_lo", "joint", "cylinder", "cylinder_lo", "box", "shadow")

    @classmethod
    def empty(cls) -> Batch:
        return cls([], [], [], [], [], [], [])

    def add(self, other: Batch) -> None:
        for k in self.KINDS:
            getattr(self, k).extend(getattr(other, k))

    @staticmethod
    def stack(parts: list) -> np.ndarray:
        parts = [p for p in parts if len(p)]
        return np.concatenate(parts) if parts else np.zeros((0, ROW), np.float32)


def _leg_radii(rest_joints: np.ndarray, counts: np.ndarray, hip_radius: np.ndarray) -> np.ndarray:
    """``(L, J)`` radius at each joint: ``hip_radius`` tapering to 40 % at the foot along the chain."""
    bones = np.linalg.norm(np.diff(rest_joints, axis=1), axis=-1)
    J = rest_joints.shape[1]
    valid = np.arange(J - 1)[None, :] < (counts[:, None] - 1)
    bones = bones * valid
    along = np.concatenate([np.zeros((len(bones), 1)), np.cumsum(bones, axis=1)], axis=1)
    frac = along / np.maximum(along[:, -1:], 1e-9)
    return hip_radius[:, None] * (1.0 - 0.6 * frac)


class CreaturePlan:
    """Index arrays from a :class:`~ecs_loco.systems.resources.LocomotionWorld`'s rows to drawn parts.

    ``spec_of(head_entity)`` returns the :class:`~ecs_loco.creatures.CreatureSpec`
    of a procedural head or a keyframe entity (``Simulation.spec``).
    """

    def __init__(self, world, spec_of) -> None:
        w = world
        self.generation = w.generation
        B, L = w.B, w.L
        # Section index of each body row: how many leaders up to its chain's head.
        depth = np.zeros(B, np.int64)
        for b in range(B):
            r = b
            while w.leader[r] >= 0:
                r = int(w.leader[r])
                depth[b] += 1
        head_entity = w.body_entities[w.chain_root] if B else np.zeros(0, np.int64)
        specs = {int(e): spec_of(int(e)) for e in set(head_entity.tolist())}
        self.body_spec = [specs[int(e)] for e in head_entity]

        # Body parts of procedural creatures.
        pr, pc, prad, pcol = [], [], [], []
        for b in range(B):
            spec = self.body_spec[b]
            colour = style(spec.name)[0]
            for part in spec.parts:
                if part.section == depth[b]:
                    pr.append(b)
                    pc.append(part.center)
                    prad.append(part.radii)
                    pcol.append(colour)
        self.part_row = np.array(pr, np.int64)
        self.part_center = np.array(pc, float).reshape(-1, 3)
        self.part_radii = np.array(prad, float).reshape(-1, 3)
        self.part_colour = _rgba(np.array(pcol, np.float32).reshape(-1, 3), len(pr))

        # Legs: segments between consecutive joints and a sphere at every joint but the hip.
        limb_style = [style(self.body_spec[b].name) for b in w.limb_body] if L else []
        hip_r = np.array([s[3] for s in limb_style], float)
        radii = _leg_radii(w.rest_joints, w.joint_count, hip_r) if L else np.zeros((0, 3))
        J = w.rest_joints.shape[1] if L else 3
        seg = np.arange(J - 1)[None, :] < (w.joint_count[:, None] - 1) if L else np.zeros((0, 2), bool)
        self.seg_limb, self.seg_j = np.nonzero(seg)
        self.seg_r0 = radii[self.seg_limb, self.seg_j]
        self.seg_r1 = radii[self.seg_limb, self.seg_j + 1]
        leg_col = np.array([s[1] for s in limb_style], np.float32).reshape(-1, 3)
        joint_col = np.array([s[2] for s in limb_style], np.float32).reshape(-1, 3)
        self.seg_colour = _rgba(leg_col[self.seg_limb], len(self.seg_limb))
        jm = (np.arange(J)[None, :] >= 1) & (np.arange(J)[None, :] < w.joint_count[:, None]) if L else seg
        self.joint_limb, self.joint_j = np.nonzero(jm)
        self.joint_r = radii[self.joint_limb, self.joint_j] * 1.25
        self.joint_colour = _rgba(joint_col[self.joint_limb], len(self.joint_limb))
        self.tip_index = np.maximum(w.joint_count - 1, 0)
        self.foot_radius = hip_r * 2.5

        # Support polygons: planted feet grouped by creature (chain head), padded.
        creature = w.chain_root[w.limb_body] if L else np.zeros(0, np.int64)
        heads, self.limb_creature = np.unique(creature, return_inverse=True)
        counts = np.bincount(self.limb_creature, minlength=len(heads))
        n = int(counts.max()) if len(counts) else 0
        order = np.argsort(self.limb_creature, kind="stable")
        start = np.concatenate([[0], np.cumsum(counts)[:-1]]) if len(counts) else np.zeros(0, int)
        slot = np.arange(L) - start[self.limb_creature[order]] if L else np.zeros(0, int)
        self.foot_slots = np.full((len(heads), n), -1, np.int64)
        if L:
            self.foot_slots[self.limb_creature[order], slot] = order
        #: Body row of each creature's head ``(C,)``, and each body row's creature ``(B,)`` (-1: none with limbs).
        self.creature_head = heads.astype(np.int64)
        k = np.searchsorted(heads, w.chain_root) if B else np.zeros(0, np.int64)
        hit = k < len(heads)
        hit[hit] = heads[k[hit]] == w.chain_root[hit]
        self.body_creature = np.where(hit, k, -1).astype(np.int64)

        # Keyframe groups: one entry per clip group, repeated over its entities.
        self.groups = []
        for g in w.clip_groups:
            spec = spec_of(int(w.animated_entities[g.rows[0]]))
            body_c, leg_c, joint_c, hip = style(spec.name)
            Lc, Jc = g.clip.joints.shape[1:3]
            rest = np.array([np.concatenate([l.rest_joints, np.repeat(l.rest_joints[-1:], Jc - len(l.rest_joints), 0)])
                             for l in spec.limbs])
            cnt = np.array([len(l.rest_joints) for l in spec.limbs])
            rad = _leg_radii(rest, cnt, np.full(Lc, hip))
            sl, sj = np.nonzero(np.arange(Jc - 1)[None, :] < (cnt[:, None] - 1))
            jl, jj = np.nonzero((np.arange(Jc)[None, :] >= 1) & (np.arange(Jc)[None, :] < cnt[:, None]))
            self.groups.append({
                "src": g, "clip": g.clip, "rows": g.rows, "spec": spec,
                "part_section": np.array([p.section for p in spec.parts], np.int64),
                "part_center": np.array([p.center for p in spec.parts], float).reshape(-1, 3),
                "part_radii": np.array([p.radii for p in spec.parts], float).reshape(-1, 3),
                "body": tint(np.r_[body_c, 1.0]), "leg": tint(np.r_[leg_c, 1.0]), "joint": tint(np.r_[joint_c, 1.0]),
                "seg": (sl, sj, rad[sl, sj], rad[sl, sj + 1]), "joints": (jl, jj, rad[jl, jj] * 1.25),
                "tips": cnt - 1, "foot_radius": hip * 2.5,
            })

    # ------------------------------------------------------------------ per frame

    def build(self, w, shadows: bool = True, eye: np.ndarray | None = None, lod_distance: float = 18.0) -> Batch:
        """This frame's rows for every creature in ``w`` (procedural and keyframe).

        With the camera position ``eye`` (3,), procedural creatures farther than
        ``lod_distance`` metres go to the coarse kinds (``sphere_lo``,
        ``cylinder_lo``) without joint spheres or foot shadows (they would be a
        pixel or two wide).
        """
        out = Batch.empty()
        if w.B:
            T = w.body[Transform]
            if eye is None:
                body_near = np.ones(w.B, bool)
            else:
                d = T.position - eye
                body_near = np.einsum("ij,ij->i", d, d) < lod_distance ** 2
            near = body_near[w.limb_body]
            R = T.rotation[self.part_row]
            centre = T.position[self.part_row] + np.einsum("nij,nj->ni", R, self.part_center)
            bodies = ellipsoid_rows(centre, R, self.part_radii, self.part_colour)
            pn = body_near[self.part_row]
            out.sphere.append(bodies[pn])
            out.sphere_lo.append(bodies[~pn])
            j = w.joints
            seg_near = near[self.seg_limb]
            a = j[self.seg_limb, self.seg_j]
            b = j[self.seg_limb, self.seg_j + 1]
            rows_ = segment_rows(a, b, self.seg_r0, self.seg_r1, self.seg_colour)
            out.cylinder.append(rows_[seg_near])
            out.cylinder_lo.append(rows_[~seg_near])
            jn = near[self.joint_limb]
            out.joint.append(sphere_rows(j[self.joint_limb[jn], self.joint_j[jn]], self.joint_r[jn],
                                         self.joint_colour[jn]))
            if shadows:
                tips = j[np.arange(w.L), self.tip_index][near]
                pts = np.concatenate([centre, tips])
                rad = np.concatenate([np.max(self.part_radii[:, [0, 2]], axis=1) * 1.2, self.foot_radius[near]])
                planted = w.limb[TipConstraint].planted[near]
                foot_ground = np.where(planted, tips[:, 1], w.terrain.height_at(tips[:, 0], tips[:, 2]))
                ground = np.concatenate([w.terrain.height_at(centre[:, 0], centre[:, 2]), foot_ground])
                out.shadow.append(shadow_rows(pts, rad, 0.5, w.terrain, ground))
        if self.groups:
            A, T = w.animated[KeyframeAnimation], w.animated[Transform]
            for g in self.groups:
                out.add(self._build_group(g, A, T, w.terrain, shadows))
        return out

    def _build_group(self, g, A, T, terrain, shadows: bool) -> Batch:
        rows_ = g["rows"]
        n = len(rows_)
        _j, _root, sp, sy = g["clip"].sample(A.time[rows_])
        yaw = T.yaw[rows_]
        pos = T.position[rows_]
        Ry = yaw_rotation(yaw)
        sec_pos = pos[:, None, :] + np.einsum("nij,nsj->nsi", Ry, sp)
        sec_R = yaw_rotation(yaw[:, None] + sy)  # (n, S, 3, 3)
        ps = g["part_section"]
        R = sec_R[:, ps].reshape(-1, 3, 3)
        centre = sec_pos[:, ps].reshape(-1, 3) + np.einsum("nij,nj->ni", R, np.tile(g["part_center"], (n, 1)))
        out = Batch.empty()
        out.sphere.append(ellipsoid_rows(centre, R, np.tile(g["part_radii"], (n, 1)), g["body"]))
        joints = g["src"].pose  # (n, L, J, 3) world joints, written by KeyframePlayback
        sl, sj, r0, r1 = g["seg"]
        a = joints[:, sl, sj].reshape(-1, 3)
        b = joints[:, sl, sj + 1].reshape(-1, 3)
        out.cylinder.append(segment_rows(a, b, np.tile(r0, n), np.tile(r1, n), g["leg"]))
        jl, jj, jr = g["joints"]
        out.joint.append(sphere_rows(joints[:, jl, jj].reshape(-1, 3), np.tile(jr, n), g["joint"]))
        if shadows:
            tips = joints[:, np.arange(joints.shape[1]), g["tips"]].reshape(-1, 3)
            rad = np.concatenate([np.tile(np.max(g["part_radii"][:, [0, 2]], axis=1) * 1.2, n),
                                  np.full(len(tips), g["foot_radius"])])
            out.shadow.append(shadow_rows(np.concatenate([centre, tips]), rad, 0.5, terrain))
        return out
