"""The resource every locomotion system shares: terrain, clock, packed state.

Components are the per-entity data; this is per-world data, kept apart from
them. :meth:`LocomotionWorld.sync` looks at esper's cached queries and, only
when the set of bodies or limbs changed, repacks their components into shared
columns (one row per entity, ordered by body then entity id) and rebuilds the
index arrays the systems use: each limb's body row, opposite row, neighbour
rows, rest chain, tilt pairs. Between changes a tick touches no Python
object per limb.
"""

from __future__ import annotations

from dataclasses import dataclass

import esper
import numpy as np

from ecs_loco.components import (
    AwarenessCircle,
    Body,
    Follow,
    JointLimits,
    KeyframeAnimation,
    Limb,
    Motion,
    MovementIntent,
    Target,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco.core.chain import place_joints, place_joints_uniform
from ecs_loco.core.columns import Table, pack
from ecs_loco.core.frames import body_rotation, rotation_from_trig, transform_rows
from ecs_loco.core.limits import hinge_reach
from ecs_loco.core.vec import equal, where_rows
from ecs_loco.systems.tuning import Tuning

LIMB_COMPONENTS = (Limb, TipConstraint, Target, Weight)
BODY_COMPONENTS = (Body, Transform, Motion, MovementIntent, Weight, AwarenessCircle)
ANIMATED_COMPONENTS = (KeyframeAnimation, Transform)

#: Fraction of a leg's span (reach − minimum reach) kept clear of full folding.
FOLD_MARGIN = 0.05

#: How many body poses :meth:`LocomotionWorld.hips` and :meth:`LocomotionWorld.body_rotation` remember.
MEMO_POSES = 3

#: Weights below this divide speeds as if they were this (a weight of 0 would divide by zero).
MIN_WEIGHT = 0.1


class AssemblyError(ValueError):
    """A body or limb entity is put together inconsistently; the message names the entity."""


@dataclass(slots=True, eq=False)
class ClipGroup:
    """Keyframe entities sharing one clip: their rows in the animated tables."""

    clip: object
    rows: np.ndarray
    pose: np.ndarray  # (n, L, J, 3) world joints, rows of the KeyframeAnimation.pose views


class LocomotionWorld:
    """Per-world state of ecs-loco, shared by its systems (a resource, not a component).

    Parameters
    ----------
    terrain:
        An :class:`ecs_loco.core.terrain.Terrain` (heightfield and obstacles).
    dt:
        Fixed tick length in seconds (> 0); every system advances by exactly this.
    seed:
        Seeds :attr:`rng`, the only randomness (the starting-pattern jitter at set-up).
    tuning:
        The :class:`ecs_loco.systems.tuning.Tuning` the systems read (default: ``Tuning()``);
        :attr:`tuning` may be replaced between ticks.
    """

    def __init__(self, terrain, dt: float = 1.0 / 60.0, seed: int = 0, tuning: Tuning | None = None) -> None:
        if isinstance(dt, bool) or not isinstance(dt, (int, float, np.floating, np.integer)):
            raise TypeError(f"dt must be a number of seconds, got {dt!r}")
        if not np.isfinite(dt) or dt <= 0:
            raise ValueError(f"dt must be a finite number of seconds > 0, got {dt!r}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise TypeError(f"seed must be an int, got {seed!r}")
        if tuning is None:
            tuning = Tuning()
        if not isinstance(tuning, Tuning):
            raise TypeError(f"tuning must be a Tuning, got {tuning!r}")
        self.terrain = terrain
        #: The tuning records every system reads (:class:`ecs_loco.systems.tuning.Tuning`).
        self.tuning = tuning
        self.dt = float(dt)
        self.seed = int(seed)
        self.rng = np.random.default_rng(seed)
        self.tick = 0
        self.generation = 0
        self._seen: tuple | None = None
        self._seen_ids: tuple | None = None
        self._hips_memo = _Memo(MEMO_POSES)
        self._rotation_memo = _Memo(MEMO_POSES)
        self._trig_memo = _Memo(2 * MEMO_POSES)  # (cos, sin) of angle arrays: most rotations share pitch and roll
        self._support_margin: np.ndarray | None = None
        self._support_margin_absent = False
        self._empty()

    # ------------------------------------------------------------- stability

    @property
    def support_margin(self) -> np.ndarray:
        """``(B,)`` metres: each body's stability margin over the feet of its support group planted now.

        Measured on the first read after the Gait system's tick (see
        :func:`ecs_loco.systems.gait.measure_support_margin`), then kept until Gait's
        next tick: nothing is paid in a tick where nobody reads it. A value
        assigned here stands until then; after ``del`` the attribute is
        absent (reading it raises ``AttributeError``) until Gait's next tick.
        """
        if self._support_margin_absent:
            raise AttributeError("support_margin")
        if self._support_margin is None or self._support_margin.shape != (self.B,):
            from ecs_loco.systems.gait import measure_support_margin

            self._support_margin = measure_support_margin(self)
        return self._support_margin

    @support_margin.setter
    def support_margin(self, value) -> None:
        self._support_margin = np.asarray(value, dtype=np.float64)
        self._support_margin_absent = False

    @support_margin.deleter
    def support_margin(self) -> None:
        self._support_margin = None
        self._support_margin_absent = True

    def support_margin_stale(self) -> None:
        """Forget the measured :attr:`support_margin` (the feet or the centre of mass moved)."""
        self._support_margin = None
        self._support_margin_absent = False

    # ------------------------------------------------------------------ packing

    def _empty(self) -> None:
        self.B = 0
        self.L = 0
        self.body_entities = np.zeros(0, np.int64)
        self.limb_entities = np.zeros(0, np.int64)
        self.body_row: dict[int, int] = {}
        self.limb_row: dict[int, int] = {}
        self.body = {c: Table(c._fields, 0) for c in BODY_COMPONENTS}
        self.limb = {c: Table(c._fields, 0) for c in LIMB_COMPONENTS}
        self.animated = {c: Table(c._fields, 0) for c in ANIMATED_COMPONENTS}
        self.animated_entities = np.zeros(0, np.int64)
        self.clip_groups: list[ClipGroup] = []
        self._derive_limbs([])
        self._derive_bodies([], {})
        self.com = np.zeros((0, 3))
        self.joints = np.zeros((0, 3, 3))
        self.landed = np.zeros(0, bool)
        self.lifted = np.zeros(0, bool)

    def sync(self) -> bool:
        """Repack if bodies, limbs or keyframe entities changed; True when it did.

        Cheap when nothing changed (three cached esper queries compared by
        identity). Raises :class:`AssemblyError` (a ValueError) naming the
        entity when a limb names a body that is not a complete body entity, an
        opposite or neighbour that is not a limb, or has no opposite; the world
        state is left as it was.
        """
        limbs = esper.get_components(*LIMB_COMPONENTS)
        bodies = esper.get_components(*BODY_COMPONENTS)
        follows = esper.get_component(Follow)
        animated = esper.get_components(*ANIMATED_COMPONENTS)
        limits = esper.get_component(JointLimits)
        seen = (limbs, bodies, follows, animated, limits)
        if self._seen is not None and all(a is b for a, b in zip(seen, self._seen)):
            return False
        ids = tuple(_identity(q) for q in seen)
        if ids != self._seen_ids:
            self._repack(limbs, bodies, follows, animated)
        changed = ids != self._seen_ids
        self._seen, self._seen_ids = seen, ids
        return changed

    def _repack(self, limbs, bodies, follows, animated) -> None:
        bodies = sorted(bodies, key=lambda ec: ec[0])
        body_row = {e: i for i, (e, _) in enumerate(bodies)}
        limb_ents = {e for e, _ in limbs}
        for e, (limb, *_rest) in limbs:
            if limb.body not in body_row:
                raise AssemblyError(
                    f"limb entity {e} ({limb.name or 'unnamed'}) names body {limb.body}, which is not a "
                    f"body entity with {', '.join(c.__name__ for c in BODY_COMPONENTS)}"
                )
            if limb.opposite is None:
                raise AssemblyError(f"limb entity {e} ({limb.name or 'unnamed'}) has no opposite limb: pair it")
            if limb.opposite not in limb_ents:
                raise AssemblyError(
                    f"limb entity {e} ({limb.name or 'unnamed'}) names opposite {limb.opposite}, "
                    f"which is not a limb entity"
                )
        leader_of = {e: f.leader for e, f in follows if e in body_row}
        for e, leader in leader_of.items():
            if leader not in body_row:
                raise AssemblyError(f"body entity {e} follows {leader}, which is not a body entity")
        for e in leader_of:
            seen = [e]
            r = e
            while r in leader_of:
                r = leader_of[r]
                if r in seen:
                    cycle = seen[seen.index(r):]
                    raise AssemblyError(f"body entities {cycle} follow one another in a cycle")
                seen.append(r)

        def creature(b):
            # The head of the follow chain a body belongs to (one creature, however many sections).
            while b in leader_of:
                b = leader_of[b]
            return b

        limb_of = {e: comps[0] for e, comps in limbs}
        for e, limb in limb_of.items():
            other = limb_of[limb.opposite]
            label = f"limb entity {e} ({limb.name or 'unnamed'})"
            # Across another section of the same creature is allowed: a centipede section
            # that lost a leg pairs the other one with the nearest leg across on a neighbour.
            if other.body != limb.body and creature(other.body) != creature(limb.body):
                raise AssemblyError(
                    f"{label} on body {limb.body} names opposite {limb.opposite}, which hangs from body "
                    f"{other.body} of another creature"
                )
            # Opposites need not name each other: a creature that lost a leg re-pairs the
            # orphaned one with the nearest leg across, which keeps its own opposite.
            if other.side == limb.side:
                raise AssemblyError(f"{label} and its opposite {limb.opposite} are both on the {limb.side} side")
        _check_joint_limits(limbs)
        for e, (limb, *_rest) in limbs:
            for n in limb.neighbours:
                if n not in limb_ents:
                    raise AssemblyError(
                        f"limb entity {e} ({limb.name or 'unnamed'}) names neighbour {n}, which is not a limb entity"
                    )
        limbs = sorted(limbs, key=lambda ec: (body_row[ec[1][0].body], ec[0]))
        limb_row = {e: i for i, (e, _) in enumerate(limbs)}

        old_com = dict(zip(self.body_entities.tolist(), self.com))
        self.B, self.L = len(bodies), len(limbs)
        self.body_entities = np.array([e for e, _ in bodies], np.int64)
        self.limb_entities = np.array([e for e, _ in limbs], np.int64)
        self.body_row, self.limb_row = body_row, limb_row
        self.body = {c: pack(c, [comps[k] for _, comps in bodies]) for k, c in enumerate(BODY_COMPONENTS)}
        self.limb = {c: pack(c, [comps[k] for _, comps in limbs]) for k, c in enumerate(LIMB_COMPONENTS)}
        self._derive_limbs(limbs)
        self._derive_bodies(bodies, {e: f for e, f in follows if e in body_row})
        self._pack_animated(animated)
        # Bodies that were here keep last tick's centre of mass (Traversability reads it
        # before Gait updates it); new ones start at their origin.
        pos = self.body[Transform].position
        self.com = np.array([old_com.get(e, p) for e, p in zip(self.body_entities.tolist(), pos)]).reshape(-1, 3)
        limb = self.limb[Limb]
        self.joints = self.place_joints(self.body[Transform].rotation, limb.root, limb.mid, limb.tip)
        self.landed = np.zeros(self.L, bool)
        self.lifted = np.zeros(self.L, bool)
        self.generation += 1

    def _derive_limbs(self, limbs) -> None:
        L = len(limbs)
        row = self.limb_row
        limb_objs = [comps[0] for _, comps in limbs]
        self.limb_body = np.array([self.body_row[l.body] for l in limb_objs], np.int64).reshape(L)
        self.opposite = np.array([row[l.opposite] for l in limb_objs], np.int64).reshape(L)
        k = max((len(l.neighbours) for l in limb_objs), default=0)
        nb = np.full((L, k), -1, np.int64)
        for i, l in enumerate(limb_objs):
            for j, n in enumerate(l.neighbours):
                nb[i, j] = row[n]
        self.neighbours = nb
        # Limbs that must not be in the air together: opposite and neighbours, made symmetric
        # so two limbs always agree which of them may lift.
        rows = np.repeat(np.arange(L), k)
        edges = np.concatenate([np.stack([np.arange(L), self.opposite], 1), np.stack([rows, nb.reshape(-1)], 1)])
        edges = edges[(edges[:, 1] >= 0) & (edges[:, 0] != edges[:, 1])]
        self.conflicts = _padded_adjacency(np.concatenate([edges, edges[:, ::-1]]), L)
        self.is_left = np.array([l.side == "left" for l in limb_objs], bool).reshape(L)
        counts = np.array([len(l.rest_joints) for l in limb_objs], np.int64).reshape(L)
        self.joint_count = counts
        jmax = int(counts.max()) if L else 3
        # Pad shorter chains with their tip; most limbs need no padding, so stack them as they are.
        rest = np.array(
            [j if len(j) == jmax else np.concatenate([j, np.repeat(j[-1:], jmax - len(j), 0)]) for j in
             (l.rest_joints for l in limb_objs)],
            dtype=np.float64,
        ).reshape(L, jmax, 3)
        mids = np.array([l.mid_joint for l in limb_objs], np.int64).reshape(L)
        self.rest_joints = rest
        self.mid_row = mids
        ar = np.arange(L)
        self.rest_root = rest[:, 0].copy()
        self.rest_mid = rest[ar, mids].copy()
        self.rest_tip = rest[ar, counts - 1].copy()
        upper = np.linalg.norm(self.rest_mid - self.rest_root, axis=-1)
        lower = np.linalg.norm(self.rest_tip - self.rest_mid, axis=-1)
        self.reach = upper + lower
        self.min_reach = np.abs(upper - lower)
        bones = np.linalg.norm(np.diff(rest, axis=1), axis=-1)
        self.chain_length = bones.sum(axis=1)
        self._derive_intermediates()
        self._derive_pairs(limb_objs)
        self._derive_ik(limbs)

    def _derive_intermediates(self) -> None:
        """Inner joints other than mid, as coordinates in their segment's frame (batched)."""
        L, jmax = self.rest_joints.shape[:2]
        rest, mids, counts = self.rest_joints, self.mid_row, self.joint_count
        # Rest bend-plane normals in body frame, also the fallback when a solved leg is straight.
        self.rest_normal = _unit(
            np.cross(self.rest_mid - self.rest_root, self.rest_tip - self.rest_mid), fallback=np.array([1.0, 0.0, 0.0])
        )
        q = np.arange(jmax)[None, :]
        inner = (q >= 1) & (q <= counts[:, None] - 2) & (q != mids[:, None])
        li, qi = np.nonzero(inner)
        seg = (qi > mids[li]).astype(np.int64)
        s0 = np.where(seg[:, None] == 1, self.rest_mid[li], self.rest_root[li])
        s1 = np.where(seg[:, None] == 1, self.rest_tip[li], self.rest_mid[li])
        u = _unit(s1 - s0, fallback=np.array([0.0, -1.0, 0.0]))
        n = self.rest_normal[li]
        v = np.cross(n, u)
        d = rest[li, qi] - s0
        self.inner_limb = li.astype(np.int64)
        self.inner_joint = qi.astype(np.int64)
        self.inner_segment = seg
        self.inner_local = np.stack([(d * u).sum(-1), (d * v).sum(-1), (d * n).sum(-1)], axis=-1).reshape(-1, 3)
        # One layout on every limb (a crowd of one kind): joints are placed with slices.
        uniform = L > 0 and bool(np.all(counts == jmax)) and bool(np.all(mids == mids[0]))
        self._uniform_layout = None
        if uniform:
            Q = len(li) // L
            self._uniform_layout = (int(mids[0]), qi[:Q].copy(), seg[:Q].copy(), self.inner_local.reshape(L, Q, 3))

    def _derive_pairs(self, limb_objs) -> None:
        """Left-right pairs (limb, opposite) and front-hind pairs (same-side neighbours)."""
        L = len(limb_objs)
        left = np.flatnonzero(self.is_left)
        lr = np.stack([left, self.opposite[left]], 1).reshape(-1, 2)
        k = self.neighbours.shape[1]
        a = np.repeat(np.arange(L), k)
        b = self.neighbours.reshape(-1)
        keep = b >= 0
        a, b = a[keep], b[keep]
        same_side = self.is_left[a] == self.is_left[b]
        fh = np.stack([np.minimum(a, b), np.maximum(a, b)], 1)[same_side]
        fh = np.unique(fh, axis=0).reshape(-1, 2)

        # A pair tilts every body it touches (a centipede's pairs span two sections).
        def attribute(pairs):
            ba, bb = self.limb_body[pairs[:, 0]], self.limb_body[pairs[:, 1]]
            cross = ba != bb
            out = np.concatenate([np.column_stack([pairs, ba]), np.column_stack([pairs[cross], bb[cross]])])
            return out[np.lexsort((out[:, 2], out[:, 1], out[:, 0]))].astype(np.int64).reshape(-1, 3)

        self.roll_pairs = attribute(lr)
        self.pitch_pairs = attribute(fh)

    def _derive_bodies(self, bodies, follows: dict[int, Follow]) -> None:
        B = len(bodies)
        self.limb_count = np.bincount(self.limb_body, minlength=B) if B else np.zeros(0, np.int64)
        self.body_limb_start = np.concatenate([[0], np.cumsum(self.limb_count)[:-1]]).astype(np.int64)
        self.max_chain = np.zeros(B)
        if self.L:
            np.maximum.at(self.max_chain, self.limb_body, self.chain_length)
        self.leader = np.full(B, -1, np.int64)
        self.spacing = np.zeros(B)
        for e, f in follows.items():
            self.leader[self.body_row[e]] = self.body_row[f.leader]
            self.spacing[self.body_row[e]] = f.spacing
        depth = np.zeros(B, np.int64)
        chain_root = np.arange(B)
        for b in range(B):
            r = b
            while self.leader[r] >= 0:  # acyclic: checked before anything was repacked
                r = int(self.leader[r])
                depth[b] += 1
            chain_root[b] = r
        self.chain_root = chain_root
        self.follow_levels = [np.flatnonzero(depth == d) for d in range(1, int(depth.max(initial=0)) + 1)]
        # Footprint radius: how far the rest feet spread, for the ground plane under a body.
        spread = np.zeros(B)
        if self.L:
            r = np.linalg.norm(self.rest_tip[:, [0, 2]], axis=1)
            np.maximum.at(spread, self.limb_body, r)
        self.footprint = np.maximum(spread, 0.1)

    def _pack_animated(self, animated) -> None:
        animated = sorted(animated, key=lambda ec: ec[0])
        self.animated_entities = np.array([e for e, _ in animated], np.int64)
        self.animated = {c: pack(c, [comps[k] for _, comps in animated]) for k, c in enumerate(ANIMATED_COMPONENTS)}
        groups: dict[int, list[int]] = {}
        clips = {}
        for i, (_, (anim, _t)) in enumerate(animated):
            groups.setdefault(id(anim.clip), []).append(i)
            clips[id(anim.clip)] = anim.clip
        self.clip_groups = []
        for key, rows in groups.items():
            clip = clips[key]
            pose = np.zeros((len(rows),) + clip.joints.shape[1:])
            for n, r in enumerate(rows):
                anim = animated[r][1][0]
                pose[n] = anim.pose
                anim.pose = pose[n]
            self.clip_groups.append(ClipGroup(clip, np.array(rows, np.int64), pose))

    # ------------------------------------------------------------------ IK solvers and limits

    def _derive_ik(self, limbs) -> None:
        """Which solver each limb may use, its joint limits, and the reach of each choice.

        The two-bone values (``reach``/``min_reach`` as computed above) stay the
        reach of two-bone limbs without limits; :meth:`refresh_ik` picks, per
        limb and per the bodies' switches, what ``reach``/``min_reach`` hold.
        """
        L = self.L if limbs else 0
        jmax = self.rest_joints.shape[1]
        self.reach_two_bone = self.reach.copy()
        self.min_reach_two_bone = self.min_reach.copy()
        self.fabrik_eligible = np.array([c[0].uses_fabrik for _, c in limbs], bool).reshape(L)
        found = [esper.try_component(e, JointLimits) for e, _ in limbs]
        self.has_limits = np.array([f is not None for f in found], bool).reshape(L)
        lo = np.zeros((L, max(jmax - 2, 0)))
        hi = np.full((L, max(jmax - 2, 0)), np.pi)
        cone = np.full(L, np.pi)
        for i, f in enumerate(found):
            if f is not None:
                q = len(f.hinge_min_deg)
                lo[i, :q] = np.radians(f.hinge_min_deg)
                hi[i, :q] = np.radians(f.hinge_max_deg)
                cone[i] = np.radians(f.cone_deg)
        self.hinge_min, self.hinge_max, self.cone = lo, hi, cone
        ar = np.arange(L)
        # Two-bone: the mid joint's range applies to the root-mid-tip triangle, the one bend
        # that solver has (on a chain with riders the real joint's angle differs from it by
        # a constant; holding the triangle keeps "straight" reachable, as the solver can).
        k = np.clip(self.mid_row - 1, 0, max(jmax - 3, 0))
        t_lo = lo[ar, k] if L and jmax > 2 else np.zeros(L)
        t_hi = hi[ar, k] if L and jmax > 2 else np.full(L, np.pi)
        upper = np.linalg.norm(self.rest_mid - self.rest_root, axis=-1)
        lower = np.linalg.norm(self.rest_tip - self.rest_mid, axis=-1)
        d_lo, d_hi = hinge_reach(upper, lower, t_lo, t_hi)
        self.two_bone_dmin = np.maximum(d_lo, self.min_reach_two_bone)
        self.two_bone_dmax = np.minimum(d_hi, self.reach_two_bone)
        # FABRIK: straight out (or as open as the hinges allow) and folded in.
        self.fabrik_reach = self.chain_length.copy()
        self.fabrik_min_reach = self.min_reach_two_bone.copy()
        self.fabrik_reach_limited = self.chain_length.copy()
        self.fabrik_min_reach_limited = self.min_reach_two_bone.copy()
        lim = np.flatnonzero(self.has_limits & self.fabrik_eligible)
        for r in lim:
            J = int(self.joint_count[r])
            d_open, d_fold = _planar_chain_reach(self.rest_joints[r, :J], lo[r, : J - 2], hi[r, : J - 2])
            self.fabrik_reach_limited[r] = d_open
            self.fabrik_min_reach_limited[r] = min(max(self.min_reach_two_bone[r], d_fold), d_open)
        self._ik_key = None
        self.refresh_ik()

    def refresh_ik(self) -> None:
        """Apply the bodies' ``multi_joint_ik``/``joint_limits`` switches to the limbs.

        Sets :attr:`use_fabrik`, :attr:`limits_on` ``(L,)`` bool, the FABRIK
        groups :attr:`fabrik_groups` (``[(J, rows)]``), and ``reach``/``min_reach``
        to what each limb's solver can reach root to tip under its limits: the
        two-bone reach for two-bone limbs (narrowed by a hinge range), the chain's
        for FABRIK limbs. Cheap when no switch changed (the IK system calls it
        every tick; a change shows in the other systems from the next tick).
        """
        P = self.body[Body]
        key = (P.multi_joint_ik.tobytes(), P.joint_limits.tobytes(), self.generation)
        if key == self._ik_key:
            return
        self._ik_key = key
        lb = self.limb_body
        mj = P.multi_joint_ik[lb] if self.L else np.zeros(0, bool)
        jl = P.joint_limits[lb] if self.L else np.zeros(0, bool)
        fab = self.fabrik_eligible & mj
        lim = self.has_limits & jl
        self.use_fabrik = fab
        self.limits_on = lim
        tb_lim = lim & ~fab
        # Per-limb bounds the IK system compares against every tick, open (±inf) where unused,
        # so the common case costs two comparisons over all limbs and no gather.
        self.hinge_band = (
            np.where(tb_lim, self.two_bone_dmin, -np.inf),
            np.where(tb_lim, self.two_bone_dmax, np.inf),
        )
        self.any_hinge_band = bool(tb_lim.any())
        # cos(cone) * l1²: a first segment (length l1, like its rest direction) is out of its
        # cone when its dot product with the rest direction falls below this.
        cone_on = tb_lim & (self.cone < np.pi)
        upper2 = np.sum((self.rest_mid - self.rest_root) ** 2, axis=-1)
        self.cone_dot_min = np.where(cone_on, np.cos(self.cone) * upper2, -np.inf)
        self.any_cone = bool(cone_on.any())
        self.reach = np.where(
            fab,
            np.where(lim, self.fabrik_reach_limited, self.fabrik_reach),
            np.where(lim, self.two_bone_dmax, self.reach_two_bone),
        )
        self.min_reach = np.where(
            fab,
            np.where(lim, self.fabrik_min_reach_limited, self.fabrik_min_reach),
            np.where(lim, self.two_bone_dmin, self.min_reach_two_bone),
        )
        rows = np.flatnonzero(fab)
        self.fabrik_groups = [(int(J), rows[self.joint_count[rows] == J]) for J in np.unique(self.joint_count[rows])]

    # ------------------------------------------------------------------ helpers

    def body_weight(self) -> np.ndarray:
        """``(B,)`` body weights, floored at :data:`MIN_WEIGHT` for use as divisors."""
        return np.maximum(self.body[Weight].value, MIN_WEIGHT)

    def limb_weight(self) -> np.ndarray:
        """``(L,)`` limb weights, floored at :data:`MIN_WEIGHT` for use as divisors."""
        return np.maximum(self.limb[Weight].value, MIN_WEIGHT)

    def place_joints(self, body_rotation, root, mid, tip) -> np.ndarray:
        """``(L, Jmax, 3)`` world joints of every chain from its solved root, mid and tip.

        ``body_rotation`` ``(B, 3, 3)``: the bodies' rotations (for the rest bend
        normal, the fallback where a solved leg is straight).
        """
        def fallback(rows):
            return transform_rows(body_rotation, np.zeros((self.B, 3)), self.limb_body[rows], self.rest_normal[rows])

        if self._uniform_layout is not None:
            mid_slot, slots, segments, local = self._uniform_layout
            return place_joints_uniform(root, mid, tip, mid_slot, self.rest_joints.shape[1], slots, segments, local, fallback)
        return place_joints(
            root, mid, tip, self.mid_row, self.rest_joints.shape[1], self.inner_limb, self.inner_joint,
            self.inner_segment, self.inner_local, fallback,
        )

    def anchors(self) -> np.ndarray:
        """``(L, 3)`` where each foot is held or about to be: the planted tip, or a step's destination.

        Movement and Gait keep every anchor within reach, so a foot in the air
        never lands out of reach because the body moved differently than
        predicted at lift-off.
        """
        tc = self.limb[TipConstraint]
        return where_rows(tc.planted, tc.position, tc.destination)

    def reach_band(self, stretch_limit) -> tuple[np.ndarray, np.ndarray]:
        """``(r_min, r_max)`` per limb: how close and how far an anchor may be from its hip."""
        span = self.reach - self.min_reach
        return self.min_reach + FOLD_MARGIN * span, np.minimum(stretch_limit, 1.0) * self.reach

    def hips(self, position=None, rotation=None) -> np.ndarray:
        """``(L, 3)`` world hip positions for body poses (default: the current ones).

        Read-only: the result may be shared. Several systems need the hips of
        the same pose in one tick (Movement's result is what Anchoring,
        Stepping and Gait start from, and Gait's what IK and next tick's
        Movement start from), so the last few poses are remembered, keyed by
        their exact values (comparing 12 numbers a body costs a tenth of the
        transform).
        """
        T = self.body[Transform]
        position = T.position if position is None else np.asarray(position, np.float64)
        rotation = T.rotation if rotation is None else np.asarray(rotation, np.float64)
        key = (position, rotation)
        found = self._hips_memo.get(self.generation, key)
        if found is None:
            found = self._hips_memo.put(self.generation, key, transform_rows(rotation, position, self.limb_body, self.rest_root),
                                        fresh=True)
        return found

    def remember_hips(self, position, rotation, hips, fresh: bool = False) -> np.ndarray:
        """Remember ``hips`` ``(L, 3)`` as :meth:`hips` of the poses ``position``, ``rotation``; returns them read-only.

        For a system that assembled them from hips it already had (Movement
        transforms only the bodies whose move it shortened). They must be what
        :meth:`hips` would compute, bit for bit. ``fresh``: the caller made ``hips`` for this and keeps no
        writable reference (it is then remembered, read-only, without a copy).
        """
        return self._hips_memo.put(self.generation, (np.asarray(position, np.float64), np.asarray(rotation, np.float64)), hips,
                                   fresh=fresh)

    def body_rotation(self, yaw, pitch, roll) -> np.ndarray:
        """:func:`ecs_loco.core.frames.body_rotation` of ``(B,)`` angles, remembered like :meth:`hips`.

        Read-only. Movement needs the rotation Gait made last tick, and Gait
        the one Movement made this tick.
        """
        key = tuple(np.asarray(a, np.float64) for a in (yaw, pitch, roll))
        found = self._rotation_memo.get(self.generation, key)
        if found is None:
            if key[0].ndim == 1 and key[0].shape == key[1].shape == key[2].shape:
                (cy, sy), (cp, sp), (cr, sr) = (self._trig(a) for a in key)
                R = rotation_from_trig(cy, sy, cp, -sp, cr, sr)
            else:
                R = body_rotation(*key)
            found = self._rotation_memo.put(self.generation, key, R, fresh=True)
        return found


    def _trig(self, angle: np.ndarray) -> np.ndarray:
        """``(2, n)`` cosines and sines of ``angle`` ``(n,)``, remembered like :meth:`hips`."""
        found = self._trig_memo.get(self.generation, (angle,))
        if found is None:
            found = self._trig_memo.put(self.generation, (angle,), np.stack([np.cos(angle), np.sin(angle)]), fresh=True)
        return found


class _Memo:
    """The last few results of a function of arrays, keyed by the arrays' exact values.

    Keys and results are copied in, and results handed out read-only, so no
    caller can change what another one will be given.
    """

    def __init__(self, size: int) -> None:
        self.size = size
        self.entries: list[tuple] = []

    def get(self, generation: int, key: tuple):
        for k, (gen, arrays, value) in enumerate(self.entries):
            if gen == generation and all(a is b or equal(a, b) for a, b in zip(arrays, key)):
                if k:
                    self.entries.insert(0, self.entries.pop(k))
                return value
        return None

    def put(self, generation: int, key: tuple, value, fresh: bool = False) -> np.ndarray:
        """Remember ``value`` for ``key``; ``fresh``: the caller made it and keeps no reference (no copy)."""
        value = value if fresh and value.dtype == np.float64 else np.array(value, np.float64)
        value.setflags(write=False)  # (assigning flags.writeable leaks a little each time in numpy 2.4)
        self.entries.insert(0, (generation, tuple(np.array(a, np.float64) for a in key), value))
        del self.entries[self.size:]
        return value


def _padded_adjacency(edges: np.ndarray, n: int) -> np.ndarray:
    """``(n, k)`` sorted neighbour rows of each node from directed ``edges`` ``(E, 2)``, padded with -1."""
    if len(edges) == 0:
        return np.full((n, 0), -1, np.int64)
    edges = np.unique(edges, axis=0)  # sorted by source, then target
    counts = np.bincount(edges[:, 0], minlength=n)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot = np.arange(len(edges)) - start[edges[:, 0]]
    out = np.full((n, int(counts.max())), -1, np.int64)
    out[edges[:, 0], slot] = edges[:, 1]
    return out


def _identity(query) -> tuple:
    return tuple((e, *map(id, c)) if isinstance(c, tuple) else (e, id(c)) for e, c in query)


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    ok = n > 1e-12
    return np.where(ok, v / np.where(ok, n, 1.0), fallback)


def _check_joint_limits(limbs) -> None:
    """AssemblyError naming the limb when its JointLimits do not match its joint count."""
    for e, (limb, *_rest) in limbs:
        f = esper.try_component(e, JointLimits)
        if f is not None:
            try:
                f.check_joints(len(limb.rest_joints), label=f"limb entity {e} ({limb.name or 'unnamed'}) JointLimits")
            except ValueError as err:
                raise AssemblyError(str(err)) from None


def _planar_chain_reach(rest: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[float, float]:
    """Root-to-tip distance of a rest chain ``(J, 3)`` with every joint as open, then as folded, as allowed.

    Bends keep the side the rest pose bends them (as FABRIK does); ``lo``/``hi``
    ``(J-2,)`` interior angles in radians. Both poses are ones the solver can
    take, so every distance between them is reachable.
    """
    bones = np.diff(rest, axis=0)
    lengths = np.linalg.norm(bones, axis=1)
    x = rest[-1] - rest[0]
    x = x / max(np.linalg.norm(x), 1e-12)
    n = np.cross(bones[0], bones[-1])
    y = np.cross(n, x) if np.linalg.norm(n) > 1e-9 else bones[0] - (bones[0] @ x) * x
    y = y / max(np.linalg.norm(y), 1e-12)
    phi = np.arctan2(bones @ y, bones @ x)
    side = np.sign(np.remainder(np.diff(phi) + np.pi, 2 * np.pi) - np.pi)
    side = np.where(side == 0, 1.0, side)

    def reach(bend):
        ang = np.concatenate([[0.0], np.cumsum(side * bend)])
        return float(np.hypot((lengths * np.cos(ang)).sum(), (lengths * np.sin(ang)).sum()))

    return reach(np.pi - hi), reach(np.pi - lo)
