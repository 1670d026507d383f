"""ecs-loco's esper processors, one per file, and the module that orders them.

See :mod:`systems.order` for the tick order and how to insert your own
system, :mod:`systems.base` for the contract, and
:class:`systems.resources.LocomotionWorld` for the shared resource.
"""

from systems.anchoring import Anchoring
from systems.arc_limit import ArcLimit
from systems.base import LocomotionSystem
from systems.footsteps import FootstepBatch, Footsteps
from systems.gait import Gait
from systems.ik import IK
from systems.keyframe_playback import KeyframePlayback
from systems.movement import Movement
from systems.order import (
    PRIORITY,
    SYSTEM_ORDER,
    build_systems,
    install,
    priority_between,
    uninstall,
)
from systems.resources import AssemblyError, LocomotionWorld
from systems.stepping import Stepping
from systems.traversability import Traversability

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
