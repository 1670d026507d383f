"""esper components of ecs-loco: data only, no behaviour.

A walking creature is one *body* entity and one entity per *limb*:

- body entity: :class:`Body` (parameters), :class:`Transform` (pose),
  :class:`Motion` (velocity state), :class:`MovementIntent` (input),
  :class:`Weight`, :class:`AwarenessCircle`; optionally :class:`Follow` for a
  body section that trails another (a centipede's segments);
- limb entity: :class:`Limb` (chain and links), :class:`TipConstraint`
  (where the tip is held), :class:`Target` (where it wants to be),
  :class:`Weight`; optionally :class:`JointLimits`;
- keyframe baseline entity: :class:`KeyframeAnimation` and :class:`Transform`.

Numeric fields are packed (see :mod:`ecs_loco.core.columns`): reading a vector
field gives a view of the world's column, writing it validates and stores.
Frames: *world* is right-handed, +Y up, metres; *body frame* has +Z forward,
+Y up and the creature's right at -X.
"""

from ecs_loco.components.autopilot import Autopilot
from ecs_loco.components.body import Body, Motion, MovementIntent, Transform
from ecs_loco.components.collider import Colliders
from ecs_loco.components.joint_limits import JointLimits
from ecs_loco.components.keyframe import KeyframeAnimation
from ecs_loco.components.limb import Limb, Target, TipConstraint
from ecs_loco.components.sections import Follow
from ecs_loco.components.weight import AwarenessCircle, Weight

__all__ = [
    "Autopilot",
    "AwarenessCircle",
    "Body",
    "Colliders",
    "Follow",
    "JointLimits",
    "KeyframeAnimation",
    "Limb",
    "Motion",
    "MovementIntent",
    "Target",
    "TipConstraint",
    "Transform",
    "Weight",
]
