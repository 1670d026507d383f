"""Per-instance rows for the instanced draws, built from packed columns with numpy.

A row is :data:`demo_game.render.INSTANCE_FLOATS` = 24 float32: the model
matrix column-major (16), colour RGBA (4), params (taper, grid, emissive, 0).
Every builder takes whole batches, ``(N, 3)`` positions and so on; nothing
here loops over limbs. :class:`CreaturePlan` holds the index arrays that map
the locomotion world's rows (bodies, limbs, joints, keyframe groups) to
drawn parts; it is rebuilt only when the world repacks. A :class:`Pose` is what
the rows are built from (a copy taken after a tick); :func:`blend_poses` gives
the pose between two ticks that a frame draws.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from ecs_loco.components import KeyframeAnimation, TipConstraint, Transform
from demo_game.meshes import visible_spheres
from demo_game.transforms import orthonormal_frames
from ecs_loco.core import blend
from ecs_loco.core.rotations import slerp_rotations
from ecs_loco.core.frames import wrap_angle, yaw_rotation

ROW = 24
#: A chain's joints lie within its rest length of its root; the slack covers a reach clamp's stretch.
CHAIN_REACH_SLACK = 1.1
#: How far below a body its blob shadow may fall (m), for leaving out off-screen shadows.
SHADOW_DROP = 2.5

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
    below = points[:, 1]  # the surface under the point, not a bridge or a shelf over it
    g = terrain.height_at(x, z, below=below) if ground is None else ground
    normal = terrain.normal_at(x, z, below=np.maximum(below, g + 0.01))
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

    Every creature, procedural or keyframe, is drawn from two flat tables of
    a :class:`Pose`: *frames* (a procedural body row, then every section of
    every keyframe creature: a position and an orientation each) and *chains*
    (a procedural limb row, then every limb of every keyframe creature:
    ``J`` world joints each, short chains padded with their tip). Parts ride
    on frames, leg segments and joint spheres on chains, so a frame's rows
    come from one pass over all creatures, whatever their kinds.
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
        self.bodies, self.limbs = B, L
        J = w.joints.shape[1] if L else 1
        group_specs = [spec_of(int(w.animated_entities[g.rows[0]])) for g in w.clip_groups]
        J = max([J] + [g.clip.joints.shape[2] for g in w.clip_groups])
        self.joints_per_chain = J

        parts = []  # (frame, centre, radii, colour)
        segs = []  # (chain, j, r0, r1, colour)
        spheres = []  # (chain, j, radius, colour)
        tips = []  # (chain, j, foot radius)
        chain_frame = []
        lengths = []  # of each chain at rest (m)

        # Procedural creatures: body rows are frames 0..B-1, limb rows chains 0..L-1.
        for b in range(B):
            spec = self.body_spec[b]
            colour = np.r_[style(spec.name)[0], 1.0]
            parts += [(b, p.center, p.radii, colour) for p in spec.parts if p.section == depth[b]]
        if L:
            limb_style = [style(self.body_spec[b].name) for b in w.limb_body]
            hip_r = np.array([s[3] for s in limb_style], float)
            radii = _leg_radii(w.rest_joints, w.joint_count, hip_r)
            for l in range(L):
                n = int(w.joint_count[l])
                leg, joint = np.r_[limb_style[l][1], 1.0], np.r_[limb_style[l][2], 1.0]
                segs += [(l, k, radii[l, k], radii[l, k + 1], leg) for k in range(n - 1)]
                spheres += [(l, k, radii[l, k] * 1.25, joint) for k in range(1, n)]
                tips.append((l, max(n - 1, 0), hip_r[l] * 2.5))
            chain_frame += list(w.limb_body)
            valid = np.arange(J - 1)[None, :] < (w.joint_count[:, None] - 1)
            lengths += list((np.linalg.norm(np.diff(w.rest_joints, axis=1), axis=-1) * valid).sum(axis=1))

        # Keyframe creatures: each group's entities in row order, their sections and limbs after those.
        self.groups = []
        frame0, chain0 = B, L
        for g, spec in zip(w.clip_groups, group_specs):
            body_c, leg_c, joint_c, hip = style(spec.name)
            body_c, leg_c, joint_c = (tint(np.r_[c, 1.0]) for c in (body_c, leg_c, joint_c))
            n = len(g.rows)
            Lc, Jc = g.clip.joints.shape[1:3]
            rest = np.array([np.concatenate([l.rest_joints, np.repeat(l.rest_joints[-1:], Jc - len(l.rest_joints), 0)])
                             for l in spec.limbs])
            cnt = np.array([len(l.rest_joints) for l in spec.limbs])
            rad = _leg_radii(rest, cnt, np.full(Lc, hip))
            S = self._sections(g)
            for i in range(n):
                f, c = frame0 + i * S, chain0 + i * Lc
                parts += [(f + p.section, p.center, p.radii, body_c) for p in spec.parts]
                for k in range(Lc):
                    segs += [(c + k, j, rad[k, j], rad[k, j + 1], leg_c) for j in range(cnt[k] - 1)]
                    spheres += [(c + k, j, rad[k, j] * 1.25, joint_c) for j in range(1, cnt[k])]
                    tips.append((c + k, cnt[k] - 1, hip * 2.5))
                    chain_frame.append(f)
                    lengths.append(float(np.linalg.norm(np.diff(rest[k, : cnt[k]], axis=0), axis=-1).sum()))
            self.groups.append({"src": g, "clip": g.clip, "rows": g.rows, "sections": S, "limbs": Lc,
                                "frames": (frame0, frame0 + n * S), "chains": (chain0, chain0 + n * Lc)})
            frame0 += n * S
            chain0 += n * Lc
        self.frames, self.chains = frame0, chain0

        def col(items, k, shape=()):
            return np.array([it[k] for it in items], float).reshape((-1, *shape))

        self.part_frame = col(parts, 0).astype(np.int64).ravel()
        self.part_center, self.part_radii = col(parts, 1, (3,)), col(parts, 2, (3,))
        self.part_colour = col(parts, 3, (4,)).astype(np.float32)
        self.part_shadow_radius = np.max(self.part_radii[:, [0, 2]], axis=1) * 1.2
        self.seg_chain, self.seg_j = col(segs, 0).astype(np.int64).ravel(), col(segs, 1).astype(np.int64).ravel()
        self.seg_r0, self.seg_r1 = col(segs, 2).ravel(), col(segs, 3).ravel()
        self.seg_colour = col(segs, 4, (4,)).astype(np.float32)
        self.joint_chain = col(spheres, 0).astype(np.int64).ravel()
        self.joint_j = col(spheres, 1).astype(np.int64).ravel()
        self.joint_r = col(spheres, 2).ravel()
        self.joint_colour = col(spheres, 3, (4,)).astype(np.float32)
        self.tip_chain, self.tip_j = col(tips, 0).astype(np.int64).ravel(), col(tips, 1).astype(np.int64).ravel()
        self.foot_radius = col(tips, 2).ravel()
        self.chain_frame = np.array(chain_frame, np.int64)
        #: Radius around a chain's root that holds the whole chain, with room for the leg's thickness (m).
        self.chain_reach = np.array(lengths, float) * CHAIN_REACH_SLACK + 0.1
        self.part_bound = self.part_radii.max(axis=1) if len(parts) else np.zeros(0)
        # Procedural limbs only, as the debug views read them.
        self.tip_index = np.maximum(w.joint_count - 1, 0) if L else np.zeros(0, np.int64)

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

    @staticmethod
    def _sections(g) -> int:
        _j, _root, sp, _sy = g.clip.sample(np.zeros(1))
        return sp.shape[1]

    # ------------------------------------------------------------------ per tick and per frame

    def snapshot(self, w) -> Pose:
        """What the drawing reads from ``w`` after a tick (copies): frames and chains (see the class)."""
        J = self.joints_per_chain
        positions, yaws, chains = [], [], []
        rotation = np.zeros((0, 3, 3))
        planted = np.zeros(self.chains, bool)
        if w.B:
            T = w.body[Transform]
            positions.append(T.position)
            rotation = T.rotation.copy()
        if w.L:
            chains.append(_pad_chains(w.joints, J))
            planted[: w.L] = w.limb[TipConstraint].planted
        if self.groups:
            A, T = w.animated[KeyframeAnimation], w.animated[Transform]
            for g in self.groups:
                rows_ = g["rows"]
                _j, _root, sp, sy = g["clip"].sample(A.time[rows_])
                yaw = T.yaw[rows_]
                positions.append((T.position[rows_][:, None, :] + np.einsum("nij,nsj->nsi", yaw_rotation(yaw), sp))
                                 .reshape(-1, 3))
                yaws.append((yaw[:, None] + sy).ravel())
                pose = np.asarray(g["src"].pose, np.float64)
                chains.append(_pad_chains(pose.reshape(-1, *pose.shape[2:]), J))
        return Pose(self.generation, np.concatenate(positions) if positions else np.zeros((0, 3)), rotation,
                    np.concatenate(yaws) if yaws else np.zeros(0),
                    np.concatenate(chains) if chains else np.zeros((0, J, 3)), planted)

    def build(self, w, shadows: bool = True, eye: np.ndarray | None = None, lod_distance: float = 18.0,
              pose: Pose | None = None, view_proj: np.ndarray | None = None, ground=None) -> Batch:
        """This frame's rows for every creature in ``w`` (procedural and keyframe), drawn at ``pose``
        (a :meth:`snapshot` of ``w``'s generation, or a blend of two; default: ``w`` as it is now).

        With the camera position ``eye`` (3,), creatures farther than
        ``lod_distance`` metres go to the coarse kinds (``sphere_lo``,
        ``cylinder_lo``) without joint spheres or foot shadows (they would be a
        pixel or two wide). With ``view_proj`` (4, 4), parts and legs wholly
        outside the view frustum are left out (so are their shadows). Shadows
        fall on ``ground`` (anything with ``height_at`` and ``normal_at``;
        default: the world's ground).
        """
        pose = self.snapshot(w) if pose is None else pose
        out = Batch.empty()
        if not self.frames:
            return out
        position, j = pose.frame_position, pose.chains
        rotation = pose.body_rotation
        if len(pose.section_yaw):
            rotation = np.concatenate([rotation, yaw_rotation(pose.section_yaw)])
        if eye is None:
            frame_near = np.ones(self.frames, bool)
        else:
            d = position - eye
            frame_near = np.einsum("ij,ij->i", d, d) < lod_distance ** 2
        R = rotation[self.part_frame]
        centre = position[self.part_frame] + np.einsum("nij,nj->ni", R, self.part_center)
        if view_proj is None:
            part_in = shadow_in = np.ones(len(centre), bool)
        else:
            part_in = visible_spheres(view_proj, centre, self.part_bound)
            shadow_in = visible_spheres(view_proj, centre, self.part_bound + SHADOW_DROP)
        pn = frame_near[self.part_frame]
        fine, coarse = part_in & pn, part_in & ~pn
        out.sphere.append(ellipsoid_rows(centre[fine], R[fine], self.part_radii[fine], self.part_colour[fine]))
        out.sphere_lo.append(ellipsoid_rows(centre[coarse], R[coarse], self.part_radii[coarse],
                                            self.part_colour[coarse]))
        if not self.chains:
            return out
        near = frame_near[self.chain_frame]
        chain_in = np.ones(self.chains, bool) if view_proj is None else visible_spheres(view_proj, j[:, 0],
                                                                                        self.chain_reach)
        sc = self.seg_chain[chain_in[self.seg_chain]]
        sj = self.seg_j[chain_in[self.seg_chain]]
        keep = chain_in[self.seg_chain]
        rows_ = segment_rows(j[sc, sj], j[sc, sj + 1], self.seg_r0[keep], self.seg_r1[keep], self.seg_colour[keep])
        seg_near = near[sc]
        out.cylinder.append(rows_[seg_near])
        out.cylinder_lo.append(rows_[~seg_near])
        jn = near[self.joint_chain] & chain_in[self.joint_chain]
        out.joint.append(sphere_rows(j[self.joint_chain[jn], self.joint_j[jn]], self.joint_r[jn],
                                     self.joint_colour[jn]))
        if shadows:
            tn = near[self.tip_chain] & chain_in[self.tip_chain]
            tips = j[self.tip_chain[tn], self.tip_j[tn]]
            bodies = centre[shadow_in]
            pts = np.concatenate([bodies, tips])
            rad = np.concatenate([self.part_shadow_radius[shadow_in], self.foot_radius[tn]])
            planted = pose.planted[self.tip_chain[tn]]
            surface = w.terrain if ground is None else ground
            under = surface.height_at(pts[:, 0], pts[:, 2], below=pts[:, 1])
            under[len(bodies):] = np.where(planted, tips[:, 1], under[len(bodies):])
            out.shadow.append(shadow_rows(pts, rad, 0.5, surface, under))
        return out


def _pad_chains(joints: np.ndarray, J: int) -> np.ndarray:
    """``(C, J, 3)`` copies of chains ``(C, j, 3)``, padded to ``J`` joints with their last."""
    joints = np.asarray(joints, np.float64)
    if joints.shape[1] == J:
        return joints.copy()
    return np.concatenate([joints, np.repeat(joints[:, -1:], J - joints.shape[1], axis=1)], axis=1)


@dataclass
class Pose:
    """What the creatures look like at one moment: the arrays :meth:`CreaturePlan.build` draws from.

    ``generation`` is the world's packing generation the rows belong to;
    ``frame_position`` ``(F, 3)`` world (procedural body rows, then keyframe
    sections), ``body_rotation`` ``(B, 3, 3)`` body to world for the body
    rows, ``section_yaw`` ``(F - B,)`` radians for the keyframe sections,
    ``chains`` ``(C, J, 3)`` world joints (procedural limb rows, then keyframe
    limbs), ``planted`` ``(C,)`` (keyframe limbs: False).
    """

    generation: int
    frame_position: np.ndarray
    body_rotation: np.ndarray
    section_yaw: np.ndarray
    chains: np.ndarray
    planted: np.ndarray

    def matches(self, other: Pose) -> bool:
        """Whether the two poses have the same rows (same generation, same shapes), so they can be blended."""
        return (self.generation == other.generation and self.chains.shape == other.chains.shape
                and self.frame_position.shape == other.frame_position.shape
                and self.body_rotation.shape == other.body_rotation.shape)


def blend_poses(before: Pose, after: Pose, t: float) -> Pose:
    """The pose a fraction ``t`` in [0, 1] of a tick from ``before`` to ``after``, moving by rotations
    (:mod:`ecs_loco.core.blend`, :mod:`ecs_loco.core.rotations`): frames lerped, bodies slerped, keyframe sections turned about +Y the
    short way, legs turned joint by joint so they keep their lengths. ``after`` itself when the two do
    not match (the world repacked between them) or ``t`` is 1; feet count as planted as ``after`` says.
    """
    if not 0.0 <= t <= 1.0:
        raise ValueError(f"t must lie within [0, 1], got {t!r}")
    if t == 1.0 or not before.matches(after):
        return after
    return Pose(after.generation, blend.lerp(before.frame_position, after.frame_position, t),
                slerp_rotations(before.body_rotation, after.body_rotation, t),
                before.section_yaw + t * wrap_angle(after.section_yaw - before.section_yaw),
                blend.blend_chains(before.chains, after.chains, t), after.planted)
