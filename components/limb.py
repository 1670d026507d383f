"""Limb-entity components: the chain, where its tip is held, where it wants to go."""

from __future__ import annotations

from typing import Any

import numpy as np

from ecs_loco.core.columns import Field, Packed

SIDES = ("left", "right")
#: IK solvers a limb may ask for (see :class:`Limb`).
SOLVERS = ("auto", "two_bone", "fabrik")
#: ``solver="auto"`` limbs with at least this many joints are solved by FABRIK. Four-joint
#: chains (the reference spider) stay two-bone: exact, and cheaper than FABRIK for a crowd of
#: them (see systems/ik.py).
AUTO_FABRIK_JOINTS = 5
#: Radius (m) of a leg at its hip when no ``bone_radii`` are given: how thick the demo draws the
#: legs of a creature it has no style for (see :func:`tapered_radii`).
DEFAULT_HIP_RADIUS = 0.05
#: A leg drawn with :func:`tapered_radii` narrows linearly along the chain to this fraction of its
#: hip radius at the foot.
TIP_RADIUS_FRACTION = 0.4


def _entity(label: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{label} must be an entity id (int), got {value!r}")
    return int(value)


class Limb(Packed):
    """One leg: its joint chain in body frame and its links to other limbs.

    ``mid_joint`` is the index of the solver's middle joint (see :func:`mid_index`).

    Parameters
    ----------
    body:
        Entity id of the body this limb hangs from.
    rest_joints:
        ``(J, 3)`` joint positions in body frame at rest, hip first and tip
        last, ``J >= 3``; bone lengths come from it and every bone must be
        longer than 1 mm. The two-bone solver drives joint 0 (root), the inner
        joint nearest the chain's midpoint by length (mid, see
        :func:`mid_index`) and joint ``J-1`` (tip); the others follow their
        segment rigidly.
    side:
        ``"left"`` (+X in body frame) or ``"right"`` (-X).
    opposite:
        Entity id of the limb across the body, or None (then the limb cannot
        be paired and the systems raise when they first see it).
    neighbours:
        Entity ids of same-side adjacent limbs that must be planted before this
        one lifts (front and hind neighbour); may be empty.
    hint:
        ``(3,)`` body-frame point the middle joint bends toward (a knee pole).
    name:
        For people: shown in tables and errors.
    solver:
        ``"auto"`` (default), ``"two_bone"`` or ``"fabrik"``: which IK solver
        drives the chain while its body's ``multi_joint_ik`` is on (off: always
        two-bone). ``"auto"`` picks FABRIK for chains of
        :data:`AUTO_FABRIK_JOINTS` or more joints. Fixed at creation.
    bone_radii:
        ``(J-1,)`` m, the radius of each bone's capsule (bone ``k`` runs
        from joint ``k`` to ``k+1``), each finite and positive; what keeps two legs apart is the sum of two bones'
        radii (:mod:`ecs_loco.core.clearance`). None (the default): the leg
        as drawn, :func:`tapered_radii` of :data:`DEFAULT_HIP_RADIUS`. Fixed
        at creation.

    Joint limits are a separate, optional limb-entity component,
    :class:`components.JointLimits`.

    ``hint`` is packed (may be changed at run time). Packed fields written by
    the IK system every tick (world frame): ``root``, ``mid``, ``tip`` ``(3,)``.
    """

    __slots__ = ("body", "bone_radii", "mid_joint", "name", "neighbours", "opposite", "rest_joints", "side", "solver")

    root = Field(shape=(3,))
    mid = Field(shape=(3,))
    tip = Field(shape=(3,))
    hint = Field(shape=(3,))

    def __init__(
        self,
        body: int,
        rest_joints: Any,
        side: str,
        opposite: int | None = None,
        neighbours: tuple[int, ...] = (),
        hint: Any = None,
        name: str = "",
        solver: str = "auto",
        bone_radii: Any = None,
    ) -> None:
        super().__init__()
        if solver not in SOLVERS:
            raise ValueError(f"Limb.solver must be one of {', '.join(map(repr, SOLVERS))}, got {solver!r}")
        self.solver = solver
        self.body = _entity("Limb.body", body)
        joints = np.array(rest_joints, dtype=np.float64)
        if joints.ndim != 2 or joints.shape[1] != 3 or joints.shape[0] < 3:
            raise ValueError(f"Limb.rest_joints must have shape (J, 3) with J >= 3, got {joints.shape}")
        if not np.all(np.isfinite(joints)):
            raise ValueError(f"Limb.rest_joints must be finite, got {joints.tolist()}")
        bones = np.linalg.norm(np.diff(joints, axis=0), axis=1)
        if np.any(bones <= 1e-3):
            k = int(np.argmin(bones))
            raise ValueError(
                f"Limb.rest_joints bone {k} of limb {name!r} has length {bones[k]:.3g} m; bones must be > 1 mm"
            )
        joints.setflags(write=False)
        self.rest_joints = joints
        self.bone_radii = check_bone_radii(
            tapered_radii(joints, DEFAULT_HIP_RADIUS) if bone_radii is None else bone_radii, joints,
            f"Limb.bone_radii of limb {name!r}")
        if side not in SIDES:
            raise ValueError(f"Limb.side must be 'left' or 'right', got {side!r}")
        self.side = side
        self.opposite = None if opposite is None else _entity("Limb.opposite", opposite)
        self.neighbours = tuple(_entity("Limb.neighbours", n) for n in neighbours)
        if hint is None:
            hint = _default_hint(joints)
        self.hint = hint
        self.name = str(name)
        self.root = joints[0]
        self.tip = joints[-1]
        self.mid_joint = mid_index(joints)
        self.mid = joints[self.mid_joint]

    @property
    def uses_fabrik(self) -> bool:
        """Whether this limb is solved by FABRIK while its body's ``multi_joint_ik`` is on."""
        return self.solver == "fabrik" or (self.solver == "auto" and len(self.rest_joints) >= AUTO_FABRIK_JOINTS)

    @property
    def bone_count(self) -> int:
        return len(self.rest_joints) - 1

    @property
    def chain_length(self) -> float:
        """Sum of bone lengths (m): the thesis's maximum chain length."""
        return float(np.linalg.norm(np.diff(self.rest_joints, axis=0), axis=1).sum())


def mid_index(rest_joints: np.ndarray) -> int:
    """Index of the joint the two-bone solver treats as the middle one.

    The inner joint whose distance along the chain is nearest half the
    chain's length (ties go to the joint nearer the hip).
    """
    bones = np.linalg.norm(np.diff(rest_joints, axis=0), axis=1)
    along = np.cumsum(bones)[:-1]
    return int(np.argmin(np.abs(along - bones.sum() / 2.0))) + 1


def tapered_radii(rest_joints: Any, hip_radius: float) -> np.ndarray:
    """``(J-1,)`` m bone radii of a leg drawn ``hip_radius`` thick at the hip, narrowing along the chain.

    ``rest_joints`` ``(J, 3)`` the chain; the drawn radius falls linearly with
    the distance along the chain from ``hip_radius`` at the hip to
    :data:`TIP_RADIUS_FRACTION` of it at the foot, and each bone's capsule has
    the drawn radius at its middle. Raises ValueError for a ``hip_radius`` that
    is not a positive finite number.
    """
    r = float(hip_radius)
    if not np.isfinite(r) or r <= 0.0:
        raise ValueError(f"hip_radius must be a positive finite number (m), got {hip_radius!r}")
    joints = np.asarray(rest_joints, np.float64)
    bones = np.linalg.norm(np.diff(joints, axis=0), axis=1)
    along = np.concatenate([[0.0], np.cumsum(bones)])
    middle = 0.5 * (along[:-1] + along[1:]) / max(along[-1], 1e-12)
    return r * (1.0 - (1.0 - TIP_RADIUS_FRACTION) * middle)


def check_bone_radii(value: Any, rest_joints: np.ndarray, label: str = "bone_radii") -> np.ndarray:
    """``value`` as a read-only ``(J-1,)`` float array of bone radii for the chain ``rest_joints`` ``(J, 3)``.

    Raises TypeError when ``value`` is not numeric, ValueError (naming
    ``label`` and the value) for the wrong length or a radius that is not
    finite and positive.
    """
    try:
        radii = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise TypeError(f"{label} must be a sequence of numbers (m), got {value!r}") from None
    n = len(rest_joints) - 1
    if radii.shape != (n,):
        raise ValueError(f"{label} must hold one radius per bone, shape ({n},), got shape {radii.shape}")
    if not np.all(np.isfinite(radii)) or np.any(radii <= 0.0):
        raise ValueError(f"{label} must be finite and positive (m), got {radii.tolist()}")
    radii.setflags(write=False)
    return radii


def _default_hint(joints: np.ndarray) -> np.ndarray:
    # Knees bend up and out, away from the body: the mid joint pushed further
    # along the hip-to-mid direction and up.
    m = joints[mid_index(joints)]
    return m + (m - joints[0]) + np.array([0.0, np.linalg.norm(m - joints[0]), 0.0])


class TipConstraint(Packed):
    """Where the limb's tip is held this tick (world frame).

    ``position`` (3,) is the IK goal: the planted foothold, or the point on
    the step arc while stepping. ``planted`` True while the tip is locked to
    the ground. During a step, ``lift_off`` and ``destination`` (3,) are the
    arc's ends (the destination is fixed at lift-off), ``progress`` runs 0 to 1
    over ``duration`` seconds; a planted leg of a crawling quadruped
    (``Body.crawl``) keeps counting it on while it stands (1 plus the
    seconds since it landed), which is how the crawl knows whose turn is next, so a
    snapshot restores the crawl's order. ``arc_height`` (m) is the step's lift at mid-step,
    fixed at lift-off: the body's ``step_height``, raised where the ground
    between the ends (a riser, a crest) would cut through the arc.
    ``arc_lean`` (3,) world frame: how far the arc leans sideways per metre
    of lift (zero: straight up; a step routed around another leg leans,
    :mod:`ecs_loco.systems.stepping.clearance`), fixed at lift-off.
    ``waiting`` (s): how long the limb has wanted to step but was held (by a
    linked limb in the air, a better claim, or the stability gate); 0 when it
    is not waiting. It raises the limb's place in the lift-off queue.
    ``held``: the limb is the front of its queue and the stability gate refused
    it last tick; it keeps its turn while the body is slowed and swayed for it.
    ``blocking``: the limb stands planted in the way of a strained leg of its
    creature that has no clear step (:mod:`ecs_loco.systems.stepping.clearance`):
    when it wants to step it goes first, its claim above an over-stretched
    leg's; the mark clears once it lifts or no planted leg of its creature waits.
    """

    __slots__ = ()
    position = Field(shape=(3,))
    planted = Field(dtype=np.bool_, default=True)
    lift_off = Field(shape=(3,))
    destination = Field(shape=(3,))
    progress = Field()
    duration = Field()
    arc_height = Field()
    arc_lean = Field(shape=(3,))
    waiting = Field()
    held = Field(dtype=np.bool_, default=False)
    blocking = Field(dtype=np.bool_, default=False)

    def __init__(self, position=(0.0, 0.0, 0.0)) -> None:
        super().__init__(position=position)


class Target(Packed):
    """Where the limb's tip wants to be (world frame), anchored to the ground.

    ``rest_offset`` (3,) body frame: the foot's rest position under the body
    (only x and z are used; the target is cast onto the ground). ``displacement``
    (3,) body frame: the gait-pattern shift added to it (thesis §3.3).
    ``position`` (3,): the anchored target, written by Anchoring.
    ``grounded``: the downward ray found walkable ground (else the target keeps
    its last position). ``traversable``: written by Traversability.
    ``score`` in [0, 1]: how good a foothold the target is (1 = ideal; slope,
    nearby edges and holes, reach from the hip: ``core.foothold_score``),
    written by Anchoring; 0 where it is not grounded. ``edge`` in [0, 1]: the
    edge-and-hole term of that score, which Anchoring refreshes for a few
    limbs a tick in turn (it costs a ring of ground queries).
    """

    __slots__ = ()
    position = Field(shape=(3,))
    rest_offset = Field(shape=(3,))
    displacement = Field(shape=(3,))
    grounded = Field(dtype=np.bool_, default=True)
    traversable = Field(dtype=np.bool_, default=True)
    score = Field(default=1.0)
    edge = Field(default=1.0)

    def __init__(self, rest_offset=(0.0, 0.0, 0.0), displacement=(0.0, 0.0, 0.0)) -> None:
        super().__init__(rest_offset=rest_offset, displacement=displacement)
