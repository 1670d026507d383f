"""Tuning records of the systems that place a body's targets and carry it toward them.

Traversability, the world's shared helpers (reach band, weights), anchoring,
turning, strafing, movement, the arc limit, IK and the autopilot, one record
each. :mod:`ecs_loco.systems.tuning` gathers them into
:class:`~ecs_loco.systems.tuning.Tuning`.
"""

from __future__ import annotations

import dataclasses

from ecs_loco.core import footing
from ecs_loco.core.tuning import TuningRecord, knob

__all__ = ["AnchoringTuning", "ArcLimitTuning", "AutopilotTuning", "IKTuning", "MovementTuning", "StrafingTuning", "TraversabilityTuning", "TurningTuning", "WorldTuning"]


@dataclasses.dataclass(frozen=True, slots=True)
class TraversabilityTuning(TuningRecord):
    """How :class:`ecs_loco.systems.traversability.Traversability` tests a target."""

    section = "traversability"
    trim: float = knob(0.98, 0.0, 1.0, doc="fraction of the centre-of-mass-to-target segment that is tested")
    foot_clearance: float = knob(
        0.01, 0.0, 1.0, doc="height (m) above a foothold at which it is tested for lying inside an obstacle"
    )
    wall_slope_deg: float = knob(
        footing.MAX_FOOTHOLD_SLOPE_DEG, 0.0, 90.0, lo_open=True,
        doc="on meshes, a walkable face steeper than this (degrees from level) on the way to a target is a wall's",
    )


@dataclasses.dataclass(frozen=True, slots=True)
class WorldTuning(TuningRecord):
    """The shared helpers of :class:`ecs_loco.systems.resources.LocomotionWorld` (reach band, weights)."""

    section = "world"
    fold_margin: float = knob(
        0.05, 0.0, 1.0, doc="fraction of a leg's span (reach - minimum reach) an anchor is kept clear of full folding"
    )
    min_weight: float = knob(
        0.1, 0.0, None, lo_open=True, doc="weights below this divide speeds as if they were this (kg-like units)"
    )


@dataclasses.dataclass(frozen=True, slots=True)
class AnchoringTuning(TuningRecord):
    """How :class:`ecs_loco.systems.anchoring.Anchoring` places and scores the targets."""

    section = "anchoring"
    fallback_samples: int = knob(
        8, 1, 1024, doc="points tried from a target with no foothold in toward the point under its hip"
    )
    lead_stretch: float = knob(
        0.85, 0.0, 1.0, lo_open=True,
        doc="the lead stops where a target would be farther than this fraction of the leg's reach from the hip",
    )
    turn_lead: float = knob(
        0.75, 0.0, None, doc="walking and turning at once, the lead is at most this fraction of a step"
    )
    stagger_ahead: float = knob(
        0.5, 0.0, 1.0, lo_open=True,
        doc="the gait stagger is kept whole while at least this share of a foot's motion is straight ahead",
    )
    rhythm_stagger: float = knob(
        0.0, 0.0, 1.0,
        doc="share of the gait stagger a four-legged body keeps while it walks to the stride rhythm (which phases "
        "its steps itself)",
    )
    edge_every: int = knob(
        12, 1, None, doc="the edge-and-hole term of one limb in this many is refreshed each tick"
    )


@dataclasses.dataclass(frozen=True, slots=True)
class TurningTuning(TuningRecord):
    """The turn geometry (:mod:`ecs_loco.systems.turning`): where a turning foot lands, how fast a body may turn."""

    section = "turning"
    land_spacing: float = knob(
        0.3, 0.0, None,
        doc="a turning foot lands at most this fraction of the angle to its nearest neighbour ahead of its rest",
    )
    land_arc: float = knob(
        0.25, 0.0, None, doc="and at most this fraction of a step of arc ahead (the bound for legs with no neighbour)"
    )
    cap_spacing: float = knob(
        0.8, 0.0, None, lo_open=True,
        doc="turning in place, the turn over one nominal step is at most this fraction of the angle between "
        "neighbouring feet (Movement caps the yaw rate there)",
    )


@dataclasses.dataclass(frozen=True, slots=True)
class StrafingTuning(TuningRecord):
    """When a chain of sections strafes (:func:`ecs_loco.systems.intent.strafing_chains`, Movement's carry)."""

    section = "strafing"
    chain_share: float = knob(
        0.5, 0.0, 1.0, lo_open=True,
        doc="a chain whose root moves across its heading by at least this share of its ground speed mostly strafes "
        "(and is carried sideways in full)",
    )
    carry_from: float = knob(
        0.25, 0.0, 1.0, doc="a strafing chain is not carried sideways at or below this share of sideways motion"
    )

    def __post_init__(self) -> None:
        TuningRecord.__post_init__(self)
        if not self.carry_from < self.chain_share:
            raise ValueError(
                f"StrafingTuning.carry_from must be below chain_share ({self.chain_share!r}), got {self.carry_from!r}"
            )


@dataclasses.dataclass(frozen=True, slots=True)
class MovementTuning(TuningRecord):
    """How :class:`ecs_loco.systems.movement.Movement` slows a body for poor footholds ahead (adaptive steps)."""

    section = "movement"
    slow_score_high: float = knob(
        0.3, 0.0, 1.0, doc="a worst foothold score ahead at or above this does not slow the body"
    )
    slow_score_low: float = knob(
        0.05, 0.0, 1.0, doc="at or below this worst score ahead the body walks at min_foothold_scale"
    )
    min_foothold_scale: float = knob(
        0.3, 0.0, 1.0, doc="the slowest share of its speed a body is made to walk for poor footholds"
    )
    foothold_ease_s: float = knob(
        0.25, 0.0, None, lo_open=True, doc="time constant (s) over which the foothold slow-down eases"
    )

    def __post_init__(self) -> None:
        TuningRecord.__post_init__(self)
        if not self.slow_score_low < self.slow_score_high:
            raise ValueError(
                f"MovementTuning.slow_score_low must be below slow_score_high ({self.slow_score_high!r}), "
                f"got {self.slow_score_low!r}"
            )


@dataclasses.dataclass(frozen=True, slots=True)
class ArcLimitTuning(TuningRecord):
    """How :class:`ecs_loco.systems.arc_limit.ArcLimit` probes for obstacles."""

    section = "arc_limit"
    probe_height: float = knob(
        0.25, 0.0, None, doc="obstacle probes run this fraction of the ride height above the ground"
    )
    wall_slope_deg: float = knob(
        footing.MAX_FOOTHOLD_SLOPE_DEG, 0.0, 90.0, lo_open=True,
        doc="on meshes, a walkable face steeper than this (degrees from level) met on the level way out from the "
            "body is a wall's",
    )


@dataclasses.dataclass(frozen=True, slots=True)
class IKTuning(TuningRecord):
    """How :class:`ecs_loco.systems.ik.IK` runs FABRIK."""

    section = "ik"
    fabrik_tolerance: float = knob(
        1e-5, 0.0, 1.0, lo_open=True, doc="FABRIK's tolerance (m) before its exact last step"
    )
    fabrik_max_iterations: int = knob(40, 1, 10_000, doc="FABRIK's iteration cap")


@dataclasses.dataclass(frozen=True, slots=True)
class AutopilotTuning(TuningRecord):
    """How :class:`ecs_loco.systems.autopilot.AutopilotSystem` steers."""

    section = "autopilot"
    full_turn_deg: float = knob(
        45.0, 0.0, 180.0, lo_open=True,
        doc="heading error (degrees) at and beyond which the autopilot turns at full rate",
    )
    progress_eps: float = knob(
        0.01, 0.0, None, doc="coming closer than this (m) to the waypoint counts as progress for give_up_seconds"
    )
