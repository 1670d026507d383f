"""The resource every locomotion system shares: terrain, clock, packed state.

Components are the per-entity data; this is per-world data, kept apart from
them. :meth:`LocomotionWorld.sync` looks at esper's cached queries and, only
when the set of bodies or limbs changed, repacks their components into shared
columns (one row per entity, ordered by body then entity id; see
:mod:`ecs_loco.systems.packing`) and rebuilds the index arrays the systems
use. Between changes a tick touches no Python object per limb.

Every field is declared below, with its shape, units, and who writes and reads
it; assigning any other attribute raises ``AttributeError``, so state one
system hands to another is always one of these.
"""

from __future__ import annotations

import inspect
from typing import Any, ClassVar

import esper
import numpy as np

from ecs_loco.components import Follow, JointLimits, Limb, TipConstraint, Transform, Weight
from ecs_loco.core.chain import place_joints, place_joints_uniform
from ecs_loco.core.columns import Table, pack
from ecs_loco.core.frames import transform_rows
from ecs_loco.core.ground import Ground, require_ground
from ecs_loco.core.vec import where_rows
from ecs_loco.systems.limb_solvers import refresh_ik
from ecs_loco.systems.poses import Poses
from ecs_loco.systems.packing import (
    ANIMATED_COMPONENTS,
    BODY_COMPONENTS,
    LIMB_COMPONENTS,
    AssemblyError,
    ClipGroup,
    check_assembly,
    derive_bodies,
    derive_limbs,
    identity,
    pack_animated,
)
from ecs_loco.systems.support import measure_support_margin
from ecs_loco.systems.tuning import Tuning

__all__ = ["ANIMATED_COMPONENTS", "BODY_COMPONENTS", "LIMB_COMPONENTS", "AssemblyError", "LocomotionWorld"]


class LocomotionWorld:
    """Per-world state of ecs-loco, shared by its systems (a resource, not a component).

    Parameters
    ----------
    terrain:
        The ground, any :class:`ecs_loco.core.ground.Ground` (TypeError otherwise); the systems
        ask it only the protocol's questions.
    dt:
        Fixed tick length in seconds (> 0); every system advances by exactly this.
    seed:
        Seeds :attr:`rng`, the only randomness (the starting-pattern jitter at set-up).
    tuning:
        The :class:`ecs_loco.systems.tuning.Tuning` the systems read (default: ``Tuning()``);
        :attr:`tuning` may be replaced between ticks.

    Raises ``TypeError``/``ValueError`` naming the argument for a bad one.
    Shapes: ``B`` bodies, ``L`` limbs, ``Jmax`` joints of the longest chain;
    positions in world metres unless a field says body frame; angles in radians.
    """

    # ------------------------------------------------------------ configuration
    #: The ground (any :class:`ecs_loco.core.ground.Ground`); read by ArcLimit, Anchoring, Traversability,
    #: Stepping, Gait, KeyframePlayback.
    terrain: Ground
    #: Tuning records every system reads each tick (:class:`ecs_loco.systems.tuning.Tuning`).
    tuning: Tuning
    #: Tick length (s).
    dt: float
    #: The seed :attr:`rng` was made from.
    seed: int
    #: The only randomness (set-up jitter).
    rng: np.random.Generator
    #: Ticks run so far; IK advances it at the end of every tick (Anchoring, Stepping and Footsteps read it).
    tick: int
    #: Bumped by every repack: caches keyed by it are rebuilt.
    generation: int

    # ------------------------------------------------------------ packed components (written by sync)
    #: Number of bodies (sections) and of limbs.
    B: int
    L: int
    #: ``(B,)``/``(L,)`` int64 esper entity of each row.
    body_entities: np.ndarray
    limb_entities: np.ndarray
    #: Row of each body/limb entity.
    body_row: dict[int, int]
    limb_row: dict[int, int]
    #: Packed tables of the body components (:data:`BODY_COMPONENTS`), one row per body.
    body: dict[type, Table]
    #: Packed tables of the limb components (:data:`LIMB_COMPONENTS`), one row per limb.
    limb: dict[type, Table]
    #: Packed tables of the keyframe entities (:data:`ANIMATED_COMPONENTS`) and their entities ``(A,)``.
    animated: dict[type, Table]
    animated_entities: np.ndarray
    #: Keyframe entities grouped by clip (KeyframePlayback, ColliderUpdate).
    clip_groups: list[ClipGroup]

    # ------------------------------------------------------------ per limb (written by sync)
    #: ``(L,)`` int64: each limb's body row; its opposite limb's row.
    limb_body: np.ndarray
    opposite: np.ndarray
    #: ``(L, k)`` int64 neighbour rows, -1 padded.
    neighbours: np.ndarray
    #: ``(L, c)`` int64 rows that may not be in the air with each limb (opposite, neighbours; symmetric), -1 padded.
    conflicts: np.ndarray
    #: ``(L,)`` bool: the limb is on the left.
    is_left: np.ndarray
    #: ``(L,)`` int64 joints per chain; ``(L,)`` int64 index of its mid joint.
    joint_count: np.ndarray
    mid_row: np.ndarray
    #: ``(L, Jmax, 3)`` body-frame rest joints, shorter chains padded with their tip.
    rest_joints: np.ndarray
    #: ``(L, 3)`` body-frame rest root (hip), mid joint and tip.
    rest_root: np.ndarray
    rest_mid: np.ndarray
    rest_tip: np.ndarray
    #: ``(L, 3)`` body-frame unit normal of the rest bend plane (the fallback for a straight leg).
    rest_normal: np.ndarray
    #: ``(L,)`` m: root-to-tip reach and minimum reach of the solver each limb uses under its limits
    #: (:func:`ecs_loco.systems.limb_solvers.refresh_ik`).
    reach: np.ndarray
    min_reach: np.ndarray
    #: ``(L,)`` m: sum of the bone lengths.
    chain_length: np.ndarray
    #: ``(L, Jmax-1)`` m: each bone's capsule radius (``Limb.bone_radii``), 0 for padded bones.
    bone_radii: np.ndarray
    #: Inner joints other than mid, flat ``(Q,)``: limb row, joint index, segment (0 root-mid, 1 mid-tip),
    #: and ``(Q, 3)`` coordinates in their segment's frame.
    inner_limb: np.ndarray
    inner_joint: np.ndarray
    inner_segment: np.ndarray
    inner_local: np.ndarray
    #: ``(mid, slots, segments, local)`` when every limb has one layout (joints placed with slices), else None.
    uniform_layout: tuple | None
    #: ``(P, 3)`` int64 ``(limb, other, body)``: left-right pairs (roll) and same-side front-hind pairs (pitch),
    #: once per body they touch.
    roll_pairs: np.ndarray
    pitch_pairs: np.ndarray

    # ------------------------------------------------------------ per body (written by sync)
    #: ``(B,)`` int64 limbs per body and the row of its first limb.
    limb_count: np.ndarray
    body_limb_start: np.ndarray
    #: ``(B,)`` m: the body's longest chain.
    max_chain: np.ndarray
    #: ``(B,)`` int64 leader row (-1: leads), ``(B,)`` m spacing behind it, ``(B,)`` int64 chain root row.
    leader: np.ndarray
    spacing: np.ndarray
    chain_root: np.ndarray
    #: Body rows by follow depth 1, 2, ... (Movement pulls them after their leaders level by level).
    follow_levels: list[np.ndarray]
    #: ``(B,)`` m: how far the rest feet spread (at least 0.1).
    footprint: np.ndarray

    # ------------------------------------------------------------ solvers and limits (ecs_loco.systems.limb_solvers)
    #: ``(L,)`` m: two-bone reach and minimum reach without limits.
    reach_two_bone: np.ndarray
    min_reach_two_bone: np.ndarray
    #: ``(L,)`` bool: the limb asks for FABRIK (``Limb.solver``); has a JointLimits component.
    fabrik_eligible: np.ndarray
    has_limits: np.ndarray
    #: ``(L, Jmax-2)`` rad interior-angle range of each inner joint; ``(L,)`` rad root cone.
    hinge_min: np.ndarray
    hinge_max: np.ndarray
    cone: np.ndarray
    #: ``(L,)`` m: root-tip distance band the two-bone solver reaches under the mid hinge's range.
    two_bone_dmin: np.ndarray
    two_bone_dmax: np.ndarray
    #: ``(L,)`` m: FABRIK's reach and minimum reach, without and with limits.
    fabrik_reach: np.ndarray
    fabrik_min_reach: np.ndarray
    fabrik_reach_limited: np.ndarray
    fabrik_min_reach_limited: np.ndarray
    #: The bodies' switches :attr:`use_fabrik` and the rest were last derived for.
    ik_key: tuple | None
    #: ``(L,)`` bool: solved by FABRIK; limits enforced (the bodies' ``multi_joint_ik``/``joint_limits``).
    use_fabrik: np.ndarray
    limits_on: np.ndarray
    #: ``((L,), (L,))`` m distance band the IK system holds two-bone goals in (±inf where unused); any finite.
    hinge_band: tuple[np.ndarray, np.ndarray]
    any_hinge_band: bool
    #: ``(L,)`` m²: a first segment is out of its cone when its dot with the rest direction falls below this.
    cone_dot_min: np.ndarray
    any_cone: bool
    #: ``[(J, rows)]``: FABRIK limbs grouped by joint count.
    fabrik_groups: list[tuple[int, np.ndarray]]

    # ------------------------------------------------------------ handed from system to system
    #: ``(B, 3)`` m centre of mass. Gait writes it (Simulation.push moves it); Traversability, Movement and
    #: Stepping read last tick's; a repack keeps each surviving body's.
    com: np.ndarray
    #: ``(L, Jmax, 3)`` m world joints of the drawn pose. IK writes it; ColliderUpdate and the facade read it.
    joints: np.ndarray
    #: ``(L,)`` bool: the feet that lifted off / touched down this tick. Stepping writes them; Footsteps
    #: reads ``landed``.
    lifted: np.ndarray
    landed: np.ndarray
    #: ``(B, 2)`` m ground-plane point each body's centre of mass should ease toward (NaN: none), or None.
    #: Stepping writes this tick's request; Gait reads and clears it.
    shift_goal: np.ndarray | None
    #: True when feet were moved outside the systems (Simulation.push): Stepping drops feet left in the air
    #: and clears it.
    support_dirty: bool
    #: The climb path's state (:class:`ecs_loco.systems.climbing.ClimbState`: which bodies climb, their feet's
    #: surface normals), or None before it first runs. ClimbHold and Climbing write and read it.
    climb: Any
    #: Last tick's joints as the touch trigger saw them (:class:`~ecs_loco.systems.stepping.touch.TouchMemory`).
    touch: Any

    # ------------------------------------------------------------ caches (rebuilt when stale)
    #: The :class:`~ecs_loco.systems.support.SupportGroups` (``support_groups(w)``), per generation.
    support_groups: Any
    #: The support groups' :class:`~ecs_loco.systems.support.MarginBound` (Movement and Stepping), per generation.
    margin_bound: Any
    #: ``(generation, (g, root, seq) or None)``: the four-legged groups (``ecs_loco.systems.crawlers.crawlers``).
    crawlers: tuple | None
    #: ``(key, TurnGeometry)``: :func:`ecs_loco.systems.turning.turn_geometry`.
    turn_geometry: tuple | None
    #: ``(geometry, cap_spacing, (B,) rad/s)``: :func:`ecs_loco.systems.turning.turn_cap`.
    turn_cap: tuple | None
    #: The :class:`~ecs_loco.systems.stepping.rhythm.StridePlan` behind ``lift_schedule``, kept while its inputs hold.
    stride_plan: Any
    #: The :class:`~ecs_loco.systems.poses.Poses`: hips and rotations of the last few body poses, remembered
    #: (``poses.hips()``, ``poses.rotation(yaw, pitch, roll)``; results read-only).
    poses: Poses

    # ------------------------------------------------------------ private
    _seen: tuple | None  # the esper queries seen by the last sync, and their identities
    _seen_ids: tuple | None
    _support_margin: np.ndarray | None  # see support_margin
    _support_margin_absent: bool

    #: Every declared field (the annotations above, and properties), filled in after the class.
    FIELDS: ClassVar[frozenset[str]] = frozenset()

    #: Fields fixed between repacks (configuration and the packed index arrays): written by the
    #: constructor, :meth:`sync` (and a snapshot's restore) only, so a system reads them without
    #: naming them in its ``reads``. Every other field a system touches is in its ``reads``/``writes``.
    STRUCTURAL: ClassVar[frozenset[str]] = frozenset({
        "terrain", "dt", "seed", "rng", "generation", "poses", "B", "L", "body_entities", "limb_entities", "body_row",
        "limb_row", "body", "limb", "animated", "animated_entities", "clip_groups", "limb_body", "opposite",
        "neighbours", "conflicts", "is_left", "joint_count", "mid_row", "rest_joints", "rest_root", "rest_mid",
        "rest_tip", "rest_normal", "chain_length", "bone_radii", "inner_limb", "inner_joint", "inner_segment", "inner_local",
        "uniform_layout", "roll_pairs", "pitch_pairs", "limb_count", "body_limb_start", "max_chain", "leader",
        "spacing", "chain_root", "follow_levels", "footprint", "reach_two_bone", "min_reach_two_bone",
        "fabrik_eligible", "has_limits", "hinge_min", "hinge_max", "cone", "two_bone_dmin", "two_bone_dmax",
        "fabrik_reach", "fabrik_min_reach", "fabrik_reach_limited", "fabrik_min_reach_limited",
    })

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        cls.FIELDS = _declared(cls)

    def __setattr__(self, name: str, value: Any) -> None:
        if name not in self.FIELDS:
            raise AttributeError(
                f"LocomotionWorld has no field {name!r}: state shared between systems is declared on the class "
                "(see ecs_loco.systems.resources)"
            )
        object.__setattr__(self, name, value)

    def __init__(self, terrain: Ground, dt: float = 1.0 / 60.0, seed: int = 0, tuning: Tuning | None = None) -> None:
        require_ground("terrain", terrain)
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
        self.tuning = tuning
        self.dt = float(dt)
        self.seed = int(seed)
        self.rng = np.random.default_rng(seed)
        self.tick = 0
        self.generation = 0
        self._seen = None
        self._seen_ids = None
        self.poses = Poses(self)
        self._support_margin = None
        self._support_margin_absent = False
        self.shift_goal = None
        self.support_dirty = False
        self.climb = self.touch = None
        self._forget_caches()
        self._empty()

    def _forget_caches(self) -> None:
        self.support_groups = self.margin_bound = self.crawlers = None
        self.turn_geometry = self.turn_cap = self.stride_plan = None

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
            self._support_margin = measure_support_margin(self)
        return self._support_margin

    @support_margin.setter
    def support_margin(self, value: np.ndarray) -> None:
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
        self.B = self.L = 0
        self.body_entities = np.zeros(0, np.int64)
        self.limb_entities = np.zeros(0, np.int64)
        self.body_row = {}
        self.limb_row = {}
        self.body = {c: Table(c._fields, 0) for c in BODY_COMPONENTS}
        self.limb = {c: Table(c._fields, 0) for c in LIMB_COMPONENTS}
        self.animated = {c: Table(c._fields, 0) for c in ANIMATED_COMPONENTS}
        self.animated_entities = np.zeros(0, np.int64)
        self.clip_groups = []
        derive_limbs(self, [])
        derive_bodies(self, [], {})
        self.com = np.zeros((0, 3))
        self.joints = np.zeros((0, 3, 3))
        self.landed, self.lifted = np.zeros(0, bool), np.zeros(0, bool)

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
        ids = tuple(identity(q) for q in seen)
        if ids != self._seen_ids:
            self._repack(limbs, bodies, follows, animated)
        changed = ids != self._seen_ids
        self._seen, self._seen_ids = seen, ids
        return changed

    def _repack(self, limbs, bodies, follows, animated) -> None:
        bodies, body_row, limbs, limb_row = check_assembly(limbs, bodies, follows)
        old_com = dict(zip(self.body_entities.tolist(), self.com))
        self.B, self.L = len(bodies), len(limbs)
        self.body_entities = np.array([e for e, _ in bodies], np.int64)
        self.limb_entities = np.array([e for e, _ in limbs], np.int64)
        self.body_row, self.limb_row = body_row, limb_row
        self.body = {c: pack(c, [comps[k] for _, comps in bodies]) for k, c in enumerate(BODY_COMPONENTS)}
        self.limb = {c: pack(c, [comps[k] for _, comps in limbs]) for k, c in enumerate(LIMB_COMPONENTS)}
        derive_limbs(self, limbs)
        derive_bodies(self, bodies, {e: f for e, f in follows if e in body_row})
        pack_animated(self, animated)
        # Bodies that were here keep last tick's centre of mass (Traversability reads it
        # before Gait updates it); new ones start at their origin.
        pos = self.body[Transform].position
        self.com = np.array([old_com.get(e, p) for e, p in zip(self.body_entities.tolist(), pos)]).reshape(-1, 3)
        limb = self.limb[Limb]
        self.joints = self.place_joints(self.body[Transform].rotation, limb.root, limb.mid, limb.tip)
        self.landed = np.zeros(self.L, bool)
        self.lifted = np.zeros(self.L, bool)
        self._forget_caches()
        self.generation += 1

    def refresh_ik(self) -> None:
        """Apply the bodies' ``multi_joint_ik``/``joint_limits`` switches to the limbs.

        See :func:`ecs_loco.systems.limb_solvers.refresh_ik`: sets
        :attr:`use_fabrik`, :attr:`limits_on`, :attr:`fabrik_groups` and
        ``reach``/``min_reach``; cheap when no switch changed.
        """
        refresh_ik(self)

    # ------------------------------------------------------------------ helpers

    def body_weight(self) -> np.ndarray:
        """``(B,)`` body weights, floored at ``tuning.world.min_weight`` for use as divisors."""
        return np.maximum(self.body[Weight].value, self.tuning.world.min_weight)

    def limb_weight(self) -> np.ndarray:
        """``(L,)`` limb weights, floored at ``tuning.world.min_weight`` for use as divisors."""
        return np.maximum(self.limb[Weight].value, self.tuning.world.min_weight)

    def place_joints(
        self, body_rotation: np.ndarray, root: np.ndarray, mid: np.ndarray, tip: np.ndarray
    ) -> np.ndarray:
        """``(L, Jmax, 3)`` world joints of every chain from its solved root, mid and tip.

        ``body_rotation`` ``(B, 3, 3)``: the bodies' rotations (for the rest bend
        normal, the fallback where a solved leg is straight).
        """
        def fallback(rows):
            return transform_rows(body_rotation, np.zeros((self.B, 3)), self.limb_body[rows], self.rest_normal[rows])

        if self.uniform_layout is not None:
            mid_slot, slots, segments, local = self.uniform_layout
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

    def reach_band(self, stretch_limit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(r_min, r_max)`` ``(L,)`` m per limb: how close and how far an anchor may be from its hip.

        ``r_min`` keeps ``tuning.world.fold_margin`` of the leg's span clear of
        full folding; ``r_max`` is ``stretch_limit`` ``(L,)`` (at most 1) of the reach.
        """
        span = self.reach - self.min_reach
        return self.min_reach + self.tuning.world.fold_margin * span, np.minimum(stretch_limit, 1.0) * self.reach


def _declared(cls: type) -> frozenset[str]:
    """The fields of ``cls``: annotated names and properties along its MRO (``ClassVar`` s excluded)."""
    names: set[str] = set()
    for klass in cls.__mro__[:-1]:
        names.update(k for k, v in inspect.get_annotations(klass).items() if "ClassVar" not in str(v))
        names.update(k for k, v in vars(klass).items() if isinstance(v, property))
    return frozenset(names)


LocomotionWorld.FIELDS = _declared(LocomotionWorld)
