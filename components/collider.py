"""Colliders: hit volumes that follow a creature's drawn pose, for a game's own physics or hit tests.

The thesis's three options: ``"none"``, ``"box"`` (one oriented box around
the body) and ``"capsules"`` (one capsule per limb segment, radius = segment
length / 8). Put a :class:`Colliders` on a body entity (a procedural
creature's section) or on a keyframe entity; the
:class:`ecs_loco.systems.colliders.ColliderUpdate` system rewrites the world-frame
fields after every tick, batched over all colliders.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from ecs_loco.creatures import CreatureSpec

__all__ = ["COLLIDER_MODES", "Colliders"]

COLLIDER_MODES = ("none", "box", "capsules")
#: Capsule radius as a fraction of its segment's length (the thesis's length / 8).
CAPSULE_RADIUS = 1.0 / 8.0


@dataclass(slots=True, eq=False)
class Colliders:
    """Hit volumes of one body or keyframe entity.

    Set by you: ``mode`` (one of :data:`COLLIDER_MODES`), ``box_center`` and
    ``box_half`` ``(3,)`` the box in body frame (metres). Written by the
    system, world frame: ``box_position`` ``(3,)`` and ``box_rotation``
    ``(3, 3)``; ``capsule_a``, ``capsule_b`` ``(K, 3)`` segment ends and
    ``capsule_radius`` ``(K,)``, one per limb segment hanging from this body
    (empty unless ``mode == "capsules"``); ``capsule_limb`` ``(K,)`` the limb
    entity (procedural) or limb index (keyframe) of each capsule.
    """

    mode: str = "box"
    box_center: np.ndarray = field(default_factory=lambda: np.zeros(3))
    box_half: np.ndarray = field(default_factory=lambda: np.full(3, 0.5))
    box_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    box_rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    capsule_a: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    capsule_b: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    capsule_radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    capsule_limb: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    def __post_init__(self) -> None:
        if self.mode not in COLLIDER_MODES:
            raise ValueError(f"Colliders.mode must be one of {', '.join(COLLIDER_MODES)}, got {self.mode!r}")
        for name in ("box_center", "box_half"):
            v = np.array(getattr(self, name), np.float64)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ValueError(f"Colliders.{name} must be 3 finite numbers, got {getattr(self, name)!r}")
            setattr(self, name, v)
        if np.any(self.box_half <= 0):
            raise ValueError(f"Colliders.box_half must be > 0, got {self.box_half.tolist()}")

    @classmethod
    def for_spec(cls, spec: CreatureSpec, mode: str = "box", section: int = 0) -> Colliders:
        """Colliders sized from a spec: the box bounds the body parts of ``section`` (or its hips)."""
        parts = [p for p in spec.parts if p.section == section]
        if parts:
            c = np.array([p.center for p in parts], np.float64)
            r = np.array([p.radii for p in parts], np.float64)
            lo, hi = (c - r).min(axis=0), (c + r).max(axis=0)
        else:
            hips = np.array([np.asarray(l.rest_joints)[0] for l in spec.limbs if l.section == section])
            lo, hi = hips.min(axis=0) - 0.05, hips.max(axis=0) + 0.05
        return cls(mode, (lo + hi) / 2.0, np.maximum((hi - lo) / 2.0, 1e-3))
