"""The one place the order of a tick is written down.

esper runs processors by descending priority. The seven locomotion systems
take priorities 7000 down to 1000 in this order; two library
systems follow them at fixed priorities:

==========  ================  ==================================================
priority    system            why here
==========  ================  ==================================================
(7500)      AutopilotSystem   optional, not installed by default: waypoints to intent
7000        ArcLimit          blocked arcs from the body's current place
(6500)      Separation        optional, not installed by default: crowds bend their intent apart
6000        Movement          input to motion, refusing blocked arcs and over-stretch
5000        Anchoring         targets follow the moved body, cast onto the ground
4000        Traversability    may each limb step to its new target?
3000        Stepping          lift, swing along the arc, land on the destination
2000        Gait              centre of mass, tilt and height from the new feet
1000        IK                legs solved last: the drawn pose is consistent
900         Footsteps         one "footstep" event with this tick's landings (final pose)
500         KeyframePlayback  the baseline creatures (independent of the above)
==========  ================  ==================================================

``AutopilotSystem`` (:mod:`ecs_loco.systems.autopilot`) is not one of the seven: add it
at :data:`AUTOPILOT_PRIORITY` when some bodies carry an ``Autopilot``
(``Simulation.autopilot`` does), so the intent it writes is this tick's input.

``Separation`` (:mod:`ecs_loco.systems.separation`) is not one of the seven either: add it
at :data:`SEPARATION_PRIORITY` (``priority_between(ArcLimit, Movement)``) to keep a crowd's
bodies apart; it bends the intent the autopilot or a player wrote before Movement reads it.

Insert your own processor between two of ours with
``esper.add_processor(p, priority=priority_between(Movement, Anchoring))``;
a game's processors at the default priority 0 run after the whole tick.
"""

from __future__ import annotations

import esper

from ecs_loco.systems.anchoring import Anchoring
from ecs_loco.systems.arc_limit import ArcLimit
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.climbing import ClimbHold, Climbing
from ecs_loco.systems.footsteps import Footsteps
from ecs_loco.systems.gait import Gait
from ecs_loco.systems.ik import IK
from ecs_loco.systems.keyframe_playback import KeyframePlayback
from ecs_loco.systems.movement import Movement
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.stepping import Stepping
from ecs_loco.systems.traversability import Traversability

SYSTEM_ORDER: tuple[type[LocomotionSystem], ...] = (
    ArcLimit,
    Movement,
    Anchoring,
    Traversability,
    Stepping,
    Gait,
    IK,
    Footsteps,
    KeyframePlayback,
)

PRIORITY: dict[type[LocomotionSystem], int] = {
    **{cls: 1000 * (7 - i) for i, cls in enumerate(SYSTEM_ORDER[:7])},
    Footsteps: 900,
    KeyframePlayback: 500,
}


#: Priority of the optional AutopilotSystem: before ArcLimit, so its intent is this tick's input.
AUTOPILOT_PRIORITY = 7500


def priority_between(before: type[LocomotionSystem], after: type[LocomotionSystem]) -> int:
    """A priority that runs a processor after ``before`` and before ``after``.

    Raises ValueError unless ``before`` comes earlier in :data:`SYSTEM_ORDER` than ``after``.
    """
    for cls in (before, after):
        if cls not in PRIORITY:
            raise ValueError(f"{cls!r} is not one of the ecs-loco systems: {[c.__name__ for c in SYSTEM_ORDER]}")
    if PRIORITY[before] <= PRIORITY[after]:
        raise ValueError(f"{before.__name__} does not run before {after.__name__}")
    return (PRIORITY[before] + PRIORITY[after]) // 2


#: Priority of the optional Separation system: after this tick's intent is written, before Movement reads it.
SEPARATION_PRIORITY = priority_between(ArcLimit, Movement)


#: Priority of the climb path's ClimbHold: after the autopilot's intent, before ArcLimit (first of the tick).
CLIMB_HOLD_PRIORITY = (AUTOPILOT_PRIORITY + PRIORITY[ArcLimit]) // 2
#: Priority of the climb path's Climbing: after Gait, before IK solves the legs.
CLIMBING_PRIORITY = priority_between(Gait, IK)


def install_climbing(world: LocomotionWorld) -> list[LocomotionSystem]:
    """Add the climb path (:mod:`ecs_loco.systems.climbing`) to the *current* esper world; returns its two systems.

    ``Simulation`` does this on a mesh ground. Raises TypeError when ``world``
    is not a LocomotionWorld, ValueError when they are already installed.
    """
    if esper.get_processor(ClimbHold) is not None or esper.get_processor(Climbing) is not None:
        raise ValueError(f"the climb path is already installed in esper world {esper.current_world!r}")
    hold, climbing = ClimbHold(world), Climbing(world)
    esper.add_processor(hold, priority=CLIMB_HOLD_PRIORITY)
    esper.add_processor(climbing, priority=CLIMBING_PRIORITY)
    return [hold, climbing]


def build_systems(world: LocomotionWorld) -> list[LocomotionSystem]:
    """One instance of every system, in tick order, bound to ``world``."""
    return [cls(world) for cls in SYSTEM_ORDER]


def install(world: LocomotionWorld) -> list[LocomotionSystem]:
    """Add the systems to the *current* esper world at their priorities; returns them.

    The game's own processors keep their priorities and their order among
    themselves. Raises TypeError when ``world`` is not a LocomotionWorld, and
    ValueError when ecs-loco's systems are already installed in this esper
    world (two of each would run every tick); nothing is added then.
    """
    present = [cls.__name__ for cls in SYSTEM_ORDER if esper.get_processor(cls) is not None]
    if present:
        raise ValueError(
            f"ecs-loco systems {present} are already installed in esper world {esper.current_world!r}; "
            "call ecs_loco.systems.uninstall() first"
        )
    systems = build_systems(world)
    for s in systems:
        esper.add_processor(s, priority=PRIORITY[type(s)])
    return systems


def uninstall() -> None:
    """Remove ecs-loco's systems from the current esper world, leaving any others.

    Safe to call when they are not installed (it then does nothing). The climb
    path (:func:`install_climbing`) goes too.
    """
    for cls in (*SYSTEM_ORDER, ClimbHold, Climbing):
        esper.remove_processor(cls)
