"""JointLimits: how far a limb's joints may turn (optional, on a limb entity)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ecs_loco.core.limits import default_limits, validate_limits


@dataclass(slots=True, eq=False)
class JointLimits:
    """Per-limb joint limits, respected by every IK solver while ``Body.joint_limits`` is on.

    Parameters
    ----------
    hinge_min_deg, hinge_max_deg:
        ``(J-2,)`` degrees, one per inner joint (joint 1 to ``J-2`` of
        ``Limb.rest_joints``): the *interior* angle between the two bones
        meeting there may range over ``[min, max]`` (180 = straight through,
        small = folded shut), ``0 <= min <= max <= 180``. FABRIK also keeps
        each joint bending to the side its rest pose bends (toward the hint).
    cone_deg:
        Degrees in (0, 180]: the first bone stays within this angle of its rest
        direction (body frame, carried by the body). 180 = no cone.

    The two-bone solver (limbs it drives: chains of 3 or 4 joints by default)
    applies the hinge range of its mid joint to the root-mid-tip triangle (its
    one bend; exact for 3-joint legs, within the riders' constant offset for
    longer ones, whose other joints ride rigidly at their rest angle) and the
    cone to the root→mid segment. Read when the limb set is repacked (adding,
    removing or replacing the component repacks); the arrays are read-only.
    Raises ValueError naming the field and the value for bad limits.
    """

    hinge_min_deg: np.ndarray
    hinge_max_deg: np.ndarray
    cone_deg: float = 180.0

    def __post_init__(self) -> None:
        lo, hi, cone = validate_limits(self.hinge_min_deg, self.hinge_max_deg, self.cone_deg)
        lo.setflags(write=False)
        hi.setflags(write=False)
        self.hinge_min_deg, self.hinge_max_deg, self.cone_deg = lo, hi, cone

    @classmethod
    def defaults_for(cls, rest_joints: npt.ArrayLike) -> JointLimits:
        """Generous limits for a rest chain ``(J, 3)`` (see :func:`ecs_loco.core.limits.default_limits`)."""
        lo, hi, cone = default_limits(rest_joints)
        return cls(lo, hi, cone)

    def check_joints(self, joints: int, label: str = "JointLimits") -> None:
        """ValueError unless there is one hinge entry per inner joint of a ``joints``-joint chain."""
        validate_limits(self.hinge_min_deg, self.hinge_max_deg, self.cone_deg, joints=joints, label=label)
