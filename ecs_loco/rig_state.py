"""What the living body of an imported creature keeps between ticks: its springs, head, layered clip, IK weights.

:class:`LivingState` is what :class:`~ecs_loco.rig_pose.LivingBodies` holds per
creature and what a snapshot saves (:mod:`ecs_loco.codecs_living`); a
:class:`Layer` is a file's clip laid over some of its bones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ecs_loco.gltf.rig import RigAnimation

__all__ = ["Layer", "LivingState"]


@dataclass(slots=True, eq=False)
class Layer:
    """A clip layered over a creature: the rig animation, the bones it drives ``(N,)`` bool, its weight, start tick."""

    name: str
    animation: RigAnimation
    bones: np.ndarray
    weight: float
    start_tick: int


@dataclass(slots=True, eq=False)
class LivingState:
    """One creature's secondary-motion state (world frame, metres, seconds, radians)."""

    entity: int
    look: np.ndarray
    bob: float
    tips: np.ndarray
    velocities: np.ndarray
    targets: np.ndarray
    fresh: bool = True
    target: np.ndarray | None = None
    layer: Layer | None = None
    ik_weight: np.ndarray | None = None
    ik_goal: np.ndarray | None = None
    ik_rate: np.ndarray | None = None

    def copy(self, entity: int | None = None) -> LivingState:
        """A copy sharing nothing that changes (a layer's animation is shared: it is never changed), for ``entity``."""
        def opt(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a.copy()

        layer = self.layer
        if layer is not None:
            layer = Layer(layer.name, layer.animation, layer.bones.copy(), layer.weight, layer.start_tick)
        return LivingState(self.entity if entity is None else int(entity), self.look.copy(), self.bob,
                           self.tips.copy(), self.velocities.copy(), self.targets.copy(), self.fresh, opt(self.target),
                           layer, opt(self.ik_weight), opt(self.ik_goal), opt(self.ik_rate))
