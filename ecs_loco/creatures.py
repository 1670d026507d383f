"""Creature specs: what a creature is made of, independent of any world.

A :class:`CreatureSpec` lists body sections, body parts (for drawing and the
centre of mass), limb chains in body frame, weights and parameters. The four
reference creatures of the thesis are built here in code; glTF import (later)
produces the same spec. All positions are body frame: +Z forward, +Y up, +X
the creature's left, metres, origin at the body's pelvis, ground at
``y = -ride_height`` at rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ecs_loco.components import JointLimits
from ecs_loco.components.limb import DEFAULT_HIP_RADIUS, check_bone_radii, tapered_radii

__all__ = ["BODY_PARAMS", "REFERENCE_CREATURES", "BodyPart", "CreatureSpec", "LimbSpec", "limb_index", "reference_creature"]

#: Parameters a spec (and ``Simulation.set_params``) may set on a Body.
BODY_PARAMS = (
    "step_size",
    "step_height",
    "step_speed",
    "movement_speed",
    "turn_speed",
    "turn_rate_deg",
    "sprint_multiplier",
    "realignment_speed",
    "realignment_threshold",
    "arc_half_width_deg",
    "ride_height",
    "stretch_limit",
    "realign_mid_step",
    "stable_lift",
    "stability_margin",
    "speed_gait",
    "adaptive_steps",
    "multi_joint_ik",
    "joint_limits",
    "crawl",
    "climb",
)

#: The Body switches of the behaviours that go beyond the thesis, all on by default.
#: Setting every one to False gives the thesis's rules (with its defects corrected).
FEATURE_SWITCHES = ("stable_lift", "speed_gait", "adaptive_steps", "multi_joint_ik", "joint_limits", "crawl")

#: ``Simulation.set_params`` keywords that switch a creature to the thesis's rules: every feature switch off,
#: and the body tilting only while all of its feet are planted (``realign_mid_step`` off).
THESIS_RULES = {**{name: False for name in FEATURE_SWITCHES}, "realign_mid_step": False}


@dataclass(frozen=True, eq=False)
class LimbSpec:
    """One leg. ``rest_joints`` ``(J, 3)`` body frame, hip first, foot last.

    ``solver``: ``"auto"``, ``"two_bone"`` or ``"fabrik"`` (see
    :class:`components.Limb`). ``limits``: the limb's joint limits, a
    :class:`components.JointLimits`, ``None`` for none, or ``"default"``:
    :meth:`components.JointLimits.defaults_for` its rest chain (every inner
    joint opens to straight and folds to 12°, the first bone within 150° of
    its rest direction; walking never comes near them).
    ``bone_radii``: ``(J-1,)`` m each bone's capsule radius
    (:class:`components.Limb`), or None for the creature's ``leg_radius``
    tapered along the chain (:meth:`bone_radii_for`).
    """

    name: str
    side: str
    rest_joints: np.ndarray
    hint: np.ndarray | None = None
    weight: float = 1.0
    section: int = 0
    solver: str = "auto"
    limits: Any = "default"
    bone_radii: Any = None

    def bone_radii_for(self, leg_radius: float) -> np.ndarray:
        """``(J-1,)`` m: this limb's ``bone_radii``, or the chain tapered from ``leg_radius`` at the hip."""
        if self.bone_radii is not None:
            return check_bone_radii(self.bone_radii, np.asarray(self.rest_joints, float),
                                    f"limb {self.name!r} bone_radii")
        return tapered_radii(self.rest_joints, leg_radius)

    def joint_limits(self) -> JointLimits | None:
        """The :class:`components.JointLimits` this limb gets when spawned, or None."""
        if isinstance(self.limits, str) and self.limits == "default":
            return JointLimits.defaults_for(self.rest_joints)
        return self.limits

    @property
    def bone_lengths(self) -> np.ndarray:
        return np.linalg.norm(np.diff(np.asarray(self.rest_joints, float), axis=0), axis=1)


@dataclass(frozen=True, eq=False)
class BodyPart:
    """An ellipsoid of the body, for drawing and for the centre of mass."""

    name: str
    center: tuple[float, float, float]
    radii: tuple[float, float, float]
    section: int = 0


@dataclass(frozen=True, eq=False)
class CreatureSpec:
    """Everything needed to spawn a creature.

    ``limbs`` are in *thesis order*: front to hind, left then right in each
    pair, so limbs ``2k`` and ``2k+1`` are opposite (this is checked, and
    :meth:`validated` reorders by mirror pairing when needed). ``sections``
    body sections trail one another ``section_spacing`` metres apart (a
    centipede); each limb and part names its section. ``leg_radius`` (m):
    how thick its legs are at the hip, as drawn; limbs without their own
    ``bone_radii`` taper from it (:func:`components.limb.tapered_radii`).
    """

    name: str
    limbs: tuple[LimbSpec, ...]
    parts: tuple[BodyPart, ...] = ()
    body_weight: float = 1.0
    params: dict[str, float] = field(default_factory=dict)
    sections: int = 1
    section_spacing: float = 0.0
    awareness_radius: float = 1.5
    starting_pattern: bool = True
    leg_radius: float = DEFAULT_HIP_RADIUS
    clips: dict[str, Any] = field(default_factory=dict)
    #: Skeleton, skin and mesh for drawing (an :class:`ecs_loco.gltf.rig.Rig`), or None.
    rig: Any = None

    @property
    def ride_height(self) -> float:
        return float(self.params.get("ride_height", 0.5))

    def validated(self) -> CreatureSpec:
        """Check the spec; return it with limbs in thesis order.

        Raises ValueError naming the creature and the problem: no limbs, bad
        sides, zero-length bones, sections out of range, bad weights or
        parameters, or limbs that cannot be paired left/right by mirror position.
        """
        where = f"creature {self.name!r}"
        if not self.limbs:
            raise ValueError(f"{where} has no limbs")
        if self.sections < 1:
            raise ValueError(f"{where}: sections must be >= 1, got {self.sections}")
        if self.sections > 1 and not (self.section_spacing > 0 and math.isfinite(self.section_spacing)):
            raise ValueError(f"{where}: section_spacing must be > 0, got {self.section_spacing}")
        for p in self.params:
            if p not in BODY_PARAMS:
                raise ValueError(f"{where}: unknown parameter {p!r}; known: {', '.join(BODY_PARAMS)}")
        if not (0.0 <= self.body_weight <= 10.0):
            raise ValueError(f"{where}: body_weight must be in [0, 10], got {self.body_weight}")
        if not (isinstance(self.leg_radius, (int, float)) and 0.0 < self.leg_radius < math.inf):
            raise ValueError(f"{where}: leg_radius must be a positive finite number (m), got {self.leg_radius!r}")
        for limb in self.limbs:
            j = np.asarray(limb.rest_joints, float)
            if j.ndim != 2 or j.shape[1] != 3 or j.shape[0] < 3:
                raise ValueError(f"{where}: limb {limb.name!r} rest_joints must be (J>=3, 3), got {j.shape}")
            if not np.all(np.isfinite(j)):
                raise ValueError(f"{where}: limb {limb.name!r} rest_joints are not finite")
            bones = limb.bone_lengths
            if np.any(bones <= 1e-3):
                k = int(np.argmin(bones))
                raise ValueError(f"{where}: limb {limb.name!r} bone {k} has zero length ({bones[k]:.3g} m)")
            if limb.side not in ("left", "right"):
                raise ValueError(f"{where}: limb {limb.name!r} side must be 'left' or 'right', got {limb.side!r}")
            if not (0 <= limb.section < self.sections):
                raise ValueError(f"{where}: limb {limb.name!r} section {limb.section} out of range")
            if not (0.0 <= limb.weight <= 10.0):
                raise ValueError(f"{where}: limb {limb.name!r} weight must be in [0, 10], got {limb.weight}")
            if limb.solver not in ("auto", "two_bone", "fabrik"):
                raise ValueError(
                    f"{where}: limb {limb.name!r} solver must be 'auto', 'two_bone' or 'fabrik', got {limb.solver!r}"
                )
            _check_limits(where, limb, j.shape[0])
            if limb.bone_radii is not None:
                check_bone_radii(limb.bone_radii, j, f"{where}: limb {limb.name!r} bone_radii")
        return replace(self, limbs=tuple(_pair_limbs(self)))

    def opposite_index(self, i: int) -> int:
        return i ^ 1


def _check_limits(where: str, limb: LimbSpec, joints: int) -> None:
    lim = limb.limits
    if lim is None or (isinstance(lim, str) and lim == "default"):
        return
    if not isinstance(lim, JointLimits):
        raise TypeError(f"{where}: limb {limb.name!r} limits must be a JointLimits, None or 'default', got {lim!r}")
    lim.check_joints(joints, label=f"{where}: limb {limb.name!r} limits")


def _pair_limbs(spec: CreatureSpec) -> list[LimbSpec]:
    """Order limbs front to hind in left/right pairs matched by mirror position."""
    out: list[LimbSpec] = []
    size = max(float(np.abs(np.asarray(l.rest_joints)[:, [0, 2]]).max()) for l in spec.limbs)
    for section in range(spec.sections):
        left = [l for l in spec.limbs if l.section == section and l.side == "left"]
        right = [l for l in spec.limbs if l.section == section and l.side == "right"]
        if len(left) != len(right):
            names = lambda ls: ", ".join(l.name for l in ls) or "none"
            raise ValueError(
                f"creature {spec.name!r}: limbs cannot be paired left/right in section {section}: "
                f"{len(left)} left ({names(left)}) and {len(right)} right ({names(right)})"
            )
        key = lambda l: -float(np.asarray(l.rest_joints)[0, 2])
        left.sort(key=key)
        right.sort(key=key)
        for a, b in zip(left, right):
            ha = np.asarray(a.rest_joints)[0] * [-1.0, 1.0, 1.0]
            hb = np.asarray(b.rest_joints)[0]
            if np.linalg.norm(ha - hb) > 0.35 * size:
                raise ValueError(
                    f"creature {spec.name!r}: limbs cannot be paired left/right: {a.name!r} and "
                    f"{b.name!r} are not mirror images (hips {np.round(ha * [-1, 1, 1], 3).tolist()} "
                    f"and {np.round(hb, 3).tolist()})"
                )
            out += [a, b]
    return out


# --------------------------------------------------------------------------
# Reference creatures
# --------------------------------------------------------------------------


def _leg(
    name: str,
    side: str,
    hip: tuple[float, float, float],
    angle_deg: float,
    knee_out: float,
    knee_up: float,
    foot_out: float,
    foot_y: float,
    ankle: float | None = None,
    section: int = 0,
    weight: float = 1.0,
) -> LimbSpec:
    """A leg fanned out at ``angle_deg`` from the body's side (0 = straight out, + = forward).

    Joints lie in the vertical plane through the hip along that direction:
    hip, knee (``knee_out`` out, ``knee_up`` above the hip), optionally an
    ankle at fraction ``ankle`` of the way knee-to-foot lifted outward, foot
    (``foot_out`` out, at ``foot_y``). Left legs point to +X, right to -X.
    """
    s = 1.0 if side == "left" else -1.0
    a = math.radians(angle_deg)
    d = np.array([s * math.cos(a), 0.0, math.sin(a)])
    h = np.array([s * hip[0], hip[1], hip[2]])
    knee = h + d * knee_out + np.array([0.0, knee_up, 0.0])
    foot = h + d * foot_out
    foot[1] = foot_y
    joints = [h, knee]
    if ankle is not None:
        # A bend in the lower leg, pushed outward like a spider's tibia-metatarsus joint.
        m = knee + (foot - knee) * ankle + d * 0.12 * (foot_out - knee_out)
        joints.append(m)
    joints.append(foot)
    hint = knee + d * 0.5 * knee_out + np.array([0.0, 1.0 * max(knee_up, 0.2), 0.0])
    return LimbSpec(name, side, np.array(joints), hint=hint, section=section, weight=weight)


def _spider() -> CreatureSpec:
    ride = 0.55
    limbs = []
    # hip (x, y, z), fan angle, knee out/up, foot out; front legs reach forward, hind back.
    layout = [(0.42, 45.0), (0.22, 15.0), (0.02, -15.0), (-0.18, -40.0)]
    for k, (hz, ang) in enumerate(layout, start=1):
        for side in ("left", "right"):
            limbs.append(
                _leg(f"{side[0].upper()}{k}", side, (0.22, 0.0, hz), ang, 0.5, 0.38, 1.05, -ride, ankle=0.45)
            )
    parts = (
        BodyPart("cephalothorax", (0.0, 0.0, 0.15), (0.3, 0.2, 0.38)),
        BodyPart("abdomen", (0.0, 0.12, -0.55), (0.38, 0.3, 0.48)),
    )
    return CreatureSpec(
        "spider",
        tuple(limbs),
        parts,
        body_weight=1.5,
        # Its front-hind pairs are only 0.2-0.6 m apart: the thesis's 0.1 m dead band would read
        # slopes under ~10° as level, so the threshold scales down with the spacing.
        params={"ride_height": ride, "step_size": 0.8, "step_height": 0.3, "movement_speed": 2.0,
                "realignment_threshold": 0.03, "climb": True},
        awareness_radius=1.4,
        leg_radius=0.05,
    )


def _mech_spider() -> CreatureSpec:
    ride = 0.95
    limbs = []
    for k, (hz, ang) in enumerate([(0.5, 45.0), (-0.5, -45.0)], start=1):
        for side in ("left", "right"):
            limbs.append(_leg(f"{side[0].upper()}{k}", side, (0.5, 0.0, hz), ang, 0.9, 0.55, 1.75, -ride))
    parts = (
        BodyPart("hull", (0.0, 0.05, 0.0), (0.65, 0.3, 0.75)),
        BodyPart("turret", (0.0, 0.4, 0.15), (0.3, 0.18, 0.35)),
    )
    return CreatureSpec(
        "mech_spider",
        tuple(limbs),
        parts,
        body_weight=2.0,
        params={"ride_height": ride, "step_size": 2.0, "step_height": 0.5, "movement_speed": 3.0},
        awareness_radius=2.2,
        leg_radius=0.085,
    )


def _alien_crab() -> CreatureSpec:
    ride = 0.6
    limbs = []
    for k, (hz, ang) in enumerate([(0.3, 25.0), (-0.3, -25.0)], start=1):
        for side in ("left", "right"):
            limbs.append(_leg(f"{side[0].upper()}{k}", side, (0.55, 0.0, hz), ang, 0.6, 0.5, 1.4, -ride))
    parts = (
        BodyPart("carapace", (0.0, 0.05, 0.0), (0.7, 0.25, 0.5)),
        BodyPart("head", (0.0, 0.1, 0.5), (0.25, 0.15, 0.15)),
    )
    return CreatureSpec(
        "alien_crab",
        tuple(limbs),
        parts,
        body_weight=2.0,
        params={"ride_height": ride, "step_size": 0.9, "step_height": 0.35, "movement_speed": 3.0},
        awareness_radius=1.6,
        leg_radius=0.07,
    )


def _centipede() -> CreatureSpec:
    ride = 0.4
    n = 7
    limbs = []
    parts = []
    for s in range(n):
        parts.append(BodyPart(f"segment{s}", (0.0, 0.0, 0.0), (0.32, 0.2, 0.62), section=s))
        for side in ("left", "right"):
            limbs.append(
                _leg(f"{side[0].upper()}{s + 1}", side, (0.25, 0.0, 0.0), 0.0, 0.45, 0.35, 0.8, -ride, section=s)
            )
    parts.insert(1, BodyPart("head", (0.0, 0.02, 0.7), (0.26, 0.16, 0.25), section=0))
    return CreatureSpec(
        "centipede",
        tuple(limbs),
        tuple(parts),
        body_weight=1.0,
        params={"ride_height": ride, "step_size": 0.6, "step_height": 0.25, "movement_speed": 1.5, "step_speed": 5.0,
                "realignment_threshold": 0.03, "climb": True},
        sections=n,
        section_spacing=1.25,
        awareness_radius=1.1,
        leg_radius=0.04,
    )


REFERENCE_CREATURES = {
    "spider": _spider,
    "mech_spider": _mech_spider,
    "alien_crab": _alien_crab,
    "centipede": _centipede,
}


def reference_creature(name: str) -> CreatureSpec:
    """The spec of a reference creature by name; ValueError for an unknown name."""
    if not isinstance(name, str):
        raise TypeError(f"creature must be a name (str) or a CreatureSpec, got {name!r}")
    try:
        build = REFERENCE_CREATURES[name]
    except KeyError:
        raise ValueError(
            f"unknown creature {name!r}; reference creatures: {', '.join(REFERENCE_CREATURES)}"
        ) from None
    return build().validated()


def limb_index(names: list[str], limb: int | str) -> int:
    """The index in ``names`` (a creature's limb names, in its limb order) of ``limb``, a name or an index.

    ValueError for a name not in ``names`` or an index out of range; TypeError
    for anything else (a bool included).
    """
    if isinstance(limb, str):
        if limb not in names:
            raise ValueError(f"limb {limb!r} is not a limb of this creature; it has {', '.join(names)}")
        return names.index(limb)
    if isinstance(limb, (int, np.integer)) and not isinstance(limb, bool):
        if not 0 <= int(limb) < len(names):
            raise ValueError(f"limb index {limb!r} out of range: the creature has {len(names)} limbs")
        return int(limb)
    raise TypeError(f"limb must be a limb name (str) or index (int), got {limb!r}")
