"""ecs-loco's esper processors, one per file, and the module that orders them.

See :mod:`ecs_loco.systems.order` for the tick order and how to insert your own
system, :mod:`ecs_loco.systems.base` for the contract, and
:class:`ecs_loco.systems.resources.LocomotionWorld` for the shared resource.
"""

from ecs_loco.systems.anchoring import Anchoring
from ecs_loco.systems.arc_limit import ArcLimit
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.footsteps import FootstepBatch, Footsteps
from ecs_loco.systems.gait import Gait
from ecs_loco.systems.ik import IK
from ecs_loco.systems.keyframe_playback import KeyframePlayback
from ecs_loco.systems.movement import Movement
from ecs_loco.systems.order import (
    PRIORITY,
    SYSTEM_ORDER,
    build_systems,
    install,
    priority_between,
    uninstall,
)
from ecs_loco.systems.packing import AssemblyError
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.stepping import Stepping
from ecs_loco.systems.traversability import Traversability

__all__ = [
    "IK",
    "PRIORITY",
    "SYSTEM_ORDER",
    "Anchoring",
    "ArcLimit",
    "AssemblyError",
    "FootstepBatch",
    "Footsteps",
    "Gait",
    "KeyframePlayback",
    "LocomotionSystem",
    "LocomotionWorld",
    "Movement",
    "Stepping",
    "Traversability",
    "build_systems",
    "install",
    "priority_between",
    "uninstall",
]
