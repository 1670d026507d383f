"""Every system's tuning record, and :class:`Tuning`, the set a simulation runs with.

Each record holds the numbers that shape one system's behaviour, with today's
defaults (:mod:`ecs_loco.core.tuning` says how a record validates and saves).
A simulation holds one :class:`Tuning` (``LocomotionWorld.tuning``); the
systems read their record from it every tick, so a change between ticks takes
effect on the next one. How each default was found is told in the docs
(``docs/tuning.md``); the code states the rule.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ecs_loco.core import foothold_score, footing
from ecs_loco.core.tuning import TuningRecord, knob

__all__ = [
    "AdaptiveStepTuning",
    "AnchoringTuning",
    "ArcLimitTuning",
    "AutopilotTuning",
    "ClearanceTuning",
    "ClimbTuning",
    "CrawlTuning",
    "FootholdScoreTuning",
    "FootingTuning",
    "GaitTuning",
    "GateTuning",
    "IKTuning",
    "LivingTuning",
    "MovementTuning",
    "RhythmTuning",
    "StepTuning",
    "StrafingTuning",
    "SwayTuning",
    "TraversabilityTuning",
    "Tuning",
    "TurningTuning",
    "WorldTuning",
]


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


@dataclasses.dataclass(frozen=True, slots=True)
class FootingTuning(TuningRecord):
    """Where a foot may stand, and how a swing is checked against walls (:mod:`ecs_loco.core.footing`)."""

    section = "footing"
    max_slope_deg: float = knob(
        footing.MAX_FOOTHOLD_SLOPE_DEG, 0.0, 90.0, lo_open=True,
        doc="ground steeper than this (degrees from level) is a face, not a foothold",
    )
    swing_pieces: int = knob(
        footing.SWING_PIECES, 1, 256, doc="straight pieces a swing is split into when checked against walls"
    )
    swing_raises: tuple[float, ...] = knob(
        footing.SWING_RAISES, 0.0, 1.0,
        doc="lifts tried for a blocked swing: these fractions of the way from its own to the highest allowed",
    )


@dataclasses.dataclass(frozen=True, slots=True)
class FootholdScoreTuning(TuningRecord):
    """The foothold score's terms (:mod:`ecs_loco.core.foothold_score`)."""

    section = "foothold_score"
    slope_good_deg: float = knob(
        foothold_score.SLOPE_GOOD_DEG, 0.0, 90.0, doc="ground up to this steep (degrees) is as good as level"
    )
    edge_samples: int = knob(
        foothold_score.EDGE_SAMPLES, 1, 64, doc="points on the ring that looks for edges and holes around a candidate"
    )
    edge_radius: float = knob(
        foothold_score.EDGE_RADIUS, 0.0, None, lo_open=True, doc="radius of that ring, fraction of the leg's reach"
    )
    hole_radius: float = knob(
        foothold_score.HOLE_RADIUS, 0.0, None, lo_open=True,
        doc="radius of the ring that tells a hole (the point well below the ground around it), fraction of reach",
    )
    edge_jump_low: float = knob(
        foothold_score.EDGE_JUMP_LOW, 0.0, None,
        doc="a height difference on the ring below this fraction of reach is no edge",
    )
    edge_jump_high: float = knob(
        foothold_score.EDGE_JUMP_HIGH, 0.0, None,
        doc="a height difference from this fraction of the reach is a full edge (score 0)",
    )
    reach_good: float = knob(
        foothold_score.REACH_GOOD, 0.0, 1.0, doc="footholds within this fraction of the reach from the hip are easy"
    )
    reach_close: float = knob(
        foothold_score.REACH_CLOSE, 0.0, 1.0,
        doc="footholds nearer the hip than this fraction of the reach fold the leg",
    )
    reach_close_good: float = knob(
        foothold_score.REACH_CLOSE_GOOD, 0.0, 1.0, doc="and from this fraction they are fine again"
    )

    def __post_init__(self) -> None:
        TuningRecord.__post_init__(self)
        name = type(self).__name__
        for lo, hi in (("edge_jump_low", "edge_jump_high"), ("reach_close", "reach_close_good")):
            if not getattr(self, lo) < getattr(self, hi):
                raise ValueError(f"{name}.{lo} must be below {hi} ({getattr(self, hi)!r}), got {getattr(self, lo)!r}")
        if not self.reach_good < 1.0:
            raise ValueError(f"{name}.reach_good must be below 1, got {self.reach_good!r}")
        if not self.slope_good_deg < 90.0:
            raise ValueError(f"{name}.slope_good_deg must be below 90, got {self.slope_good_deg!r}")

    def terms(self, max_slope_deg: float) -> foothold_score.ScoreTerms:
        """The kernels' :class:`ecs_loco.core.foothold_score.ScoreTerms` of these values and ``max_slope_deg``."""
        return foothold_score.score_terms(
            self.slope_good_deg, self.edge_samples, self.edge_radius, self.hole_radius, self.edge_jump_low,
            self.edge_jump_high, self.reach_good, self.reach_close, self.reach_close_good, max_slope_deg,
        )


@dataclasses.dataclass(frozen=True, slots=True)
class StepTuning(TuningRecord):
    """When :class:`ecs_loco.systems.stepping.Stepping` lifts a leg, where it lands and how it swings.

    Fractions of reach are of the leg's ``reach``; fractions of span are of
    ``reach - min_reach``.
    """

    section = "stepping"
    reach_trigger: float = knob(
        0.9, 0.0, 1.0, lo_open=True,
        doc="a planted leg stretched past this fraction of its reach steps even if its target is near",
    )
    fold_trigger: float = knob(
        0.15, 0.0, 1.0, doc="a planted leg folded to within this fraction of its span of its minimum reach steps"
    )
    drop_height: float = knob(
        0.05, 0.0, None,
        doc="a planted tip this far above the ground under it (fraction of reach) is let go and falls onto it",
    )
    turn_trigger_share: float = knob(
        0.5, 0.0, 1.0, doc="the turn trigger measures feet whose motion is at least this share turn about the pivot"
    )
    turn_trigger_spacing: float = knob(
        0.1, 0.0, None,
        doc="a turning foot steps once it lags its target about the pivot by the target's lead plus this fraction "
        "of the angle to its nearest neighbour",
    )
    landing_stretch: float = knob(
        0.8, 0.0, 1.0, lo_open=True,
        doc="a destination is pulled in toward the predicted hip to land at most this stretched",
    )
    strafe_landing_stretch: float = knob(
        0.88, 0.0, 1.0, lo_open=True,
        doc="a strafing chain's foot lands at most this stretched from the hip it has at lift-off",
    )
    fold_clearance: float = knob(
        0.05, 0.0, 1.0,
        doc="a strafing chain's destination is kept this fraction of span more than fold_trigger from folding "
        "under the hip",
    )
    rate_exponent: float = knob(
        0.5, 0.0, None,
        doc="with Body.speed_gait, above walking speed the step rate grows as the stance's rate (the speed for a "
        "wave gait, speed^0.4 for a quadruped's Alexander stride) to this power: below 1 the swing shortens less "
        "than the stance and the duty factor falls with speed",
    )
    arc_samples: int = knob(31, 1, None, doc="progress values at which a new step's arc is checked against the ground")
    arc_clearance: float = knob(
        0.02, 0.0, None, doc="clearance of a raised arc over the ground in its way (fraction of reach)"
    )


@dataclasses.dataclass(frozen=True, slots=True)
class AdaptiveStepTuning(TuningRecord):
    """How steps adapt to the ground for bodies with ``Body.adaptive_steps`` (Stepping's landing and swing)."""

    section = "adaptive_steps"
    rise_free: float = knob(
        0.15, 0.0, None, doc="height between a step's ends (fraction of reach) that takes no longer than a level step"
    )
    rise_duration: float = knob(
        1.5, 0.0, None, doc="a step lasts this much longer per reach of height between its ends past rise_free"
    )
    swing_clearance: float = knob(
        0.06, 0.0, None, doc="clearance of a raised arc over a riser or the lip of a drop (fraction of reach)"
    )
    swing_taper: float = knob(
        0.2, 0.0, 0.5, lo_open=True,
        doc="the swing clearance is tapered over this much progress at each end of the step",
    )
    swing_floor: float = knob(
        0.25, 0.0, None,
        doc="ground this fraction of StepTuning.arc_clearance above the straight path already counts as in the way",
    )
    good_foothold: float = knob(
        0.5, 0.0, 1.0, doc="a predicted destination scoring below this looks for a better foothold nearby"
    )
    candidate_rings: tuple[float, ...] = knob(
        (0.25, 0.5), 0.0, None, doc="radii (step sizes) of the rings of candidate footholds round the predicted one"
    )
    candidates_per_ring: int = knob(6, 1, None, doc="candidate footholds on each ring")
    candidate_distance_cost: float = knob(
        0.3, 0.0, None,
        doc="a candidate's score is lowered by this per step size it lies from the predicted destination",
    )
    candidate_min_spread: float = knob(
        0.8, 0.0, None,
        doc="a candidate nearer the body centre than this fraction of the predicted destination's distance is refused",
    )


@dataclasses.dataclass(frozen=True, slots=True)
class GateTuning(TuningRecord):
    """The lift-off queue and the stability gate (``Body.stable_lift``): Stepping, Movement and Gait read it."""

    section = "gate"
    static_min_limbs: int = knob(
        7, 1, None, doc="support groups of at least this many limbs are held to static balance by the gate"
    )
    starve_steps: float = knob(
        4.0, 0.0, None, lo_open=True,
        doc="a limb the gate has held this many nominal step durations lifts anyway",
    )
    sway_slack: float = knob(
        1.6, 0.0, None, doc="a sway over the coming support aims this many times the required margin clear"
    )
    hold_scale: float = knob(
        0.0, 0.0, 1.0,
        doc="share of its speed a body keeps while the front of its queue waits for it to sway over its support",
    )
    static_duty: float = knob(
        0.75, 0.0, None,
        doc="a four-legged body walking to the stride rhythm at a duty factor of at least this (at the speed its "
        "intent asks) is held statically stable by the gate (above 1: never)",
    )
    walk_margin: float = knob(
        0.02, 0.0, 0.5,
        doc="the margin, as a fraction of the footprint, the feet left down keep round the centre of mass in such a walk",
    )
    walk_starve_steps: float = knob(
        0.5, 0.0, None, lo_open=True,
        doc="a leg of such a walk the gate has held this many nominal step durations lifts anyway (a body that "
        "cannot sway far enough must keep its pace)",
    )


@dataclasses.dataclass(frozen=True, slots=True)
class CrawlTuning(TuningRecord):
    """The quadruped crawl (``Body.crawl``, :mod:`ecs_loco.systems.crawl`)."""

    section = "crawl"
    max_turn: float = knob(
        0.5, 0.0, 1.0, doc="a quadruped asked to turn harder than this (|MovementIntent.turn|) does not crawl"
    )
    early_step: float = knob(
        0.3, 0.0, None, doc="the leg whose turn it is wants to step once this fraction of step_size from its target"
    )
    swing_share: float = knob(
        0.5, 0.0, 1.0, lo_open=True,
        doc="a crawling leg's swing lasts this share of the step duration it would have outside the crawl",
    )
    hind_lead: float = knob(
        0.3, 0.0, None, doc="a hind leg lands this fraction of step_size farther ahead than its target's lead"
    )
    stuck_stretch: float = knob(
        0.99, 0.0, None,
        doc="a crawling leg planted at this share of its stretch limit lifts without waiting for the gate",
    )
    walk_on_stretch: float = knob(
        0.75, 0.0, None,
        doc="a crawling body walks on while its waiting leg is planted at less than this share of its stretch limit",
    )
    pace: float = knob(
        1.0, 0.0, 1.0, doc="share of its intent's speed a crawling body walks at, at walking speed"
    )
    hold_pace: float = knob(
        0.5, 0.0, 1.0,
        doc="share of its speed a crawling body keeps while its next leg waits for the centre of mass to come over",
    )


@dataclasses.dataclass(frozen=True, slots=True)
class RhythmTuning(TuningRecord):
    """The stride rhythm of walking bodies (:mod:`ecs_loco.systems.stepping.rhythm`) and when a quadruped crawls."""

    section = "rhythm"
    enabled: bool = knob(
        True, doc="walking bodies step to the rhythm, and quadrupeds keep only the opposite link (off: the reactive "
        "trigger alone)",
    )
    sweep: float = knob(
        1.0, 0.0, None, lo_open=True,
        doc="a stride lasts the time the body takes to carry a planted foot this fraction of step_size back, plus a "
        "step's swing",
    )
    chain_sweep: float = knob(
        1.2, 0.0, None, lo_open=True, doc="the same for a chain of sections (a centipede), whose swings follow speed"
    )
    window: float = knob(
        0.25, 0.0, 1.0, lo_open=True, doc="a leg is due to step for this share of a stride after its lift-off phase"
    )
    early: float = knob(
        0.05, 0.0, None, doc="a due leg steps once it is this fraction of step_size from its target"
    )
    late: float = knob(
        1.25, 1.0, None,
        doc="a leg that is not due steps anyway once this fraction of step_size behind its target",
    )
    max_turn: float = knob(
        0.5, 0.0, 1.0, doc="a body asked to turn harder than this (|MovementIntent.turn|) steps without the rhythm"
    )
    mirror_tolerance: float = knob(
        0.1, 0.0, None,
        doc="a body steps to the rhythm only while each leg's hip is within this fraction of its footprint of its "
        "opposite's along the body",
    )
    wave_fast_step: float = knob(
        0.5, 0.0, 1.0,
        doc="at walking speed the legs of a side of a six- or eight-legged body lift this share of a stride apart "
        "(0.5: alternating tripods and tetrapods; slower, 1 / legs per side)",
    )
    retrograde_from: int = knob(
        5, 2, None, doc="bodies with at least this many legs a side walk a wave from head to tail (a centipede)"
    )
    retrograde_fast_step: float = knob(
        0.475, 0.0, 1.0, doc="and at walking speed their neighbouring legs lift this share of a stride apart"
    )
    walk_phase: float = knob(
        0.25, 0.0, 1.0,
        doc="a quadruped's fore foot lifts this share of a stride after the hind foot of its side at a walk "
        "(a lateral-sequence walk)",
    )
    trot_phase: float = knob(0.5, 0.0, 1.0, doc="and this share at a trot (diagonal pairs together)")
    walk_froude: float = knob(
        0.25, 0.0, None, doc="a quadruped walks up to this Froude number (speed squared over g times hip height)"
    )
    trot_froude: float = knob(0.45, 0.0, None, lo_open=True, doc="and trots from this one, blending between")
    min_duty: float = knob(
        0.5, 0.0, 1.0, doc="a quadruped's stride is long enough for each foot to stand at least this share of it"
    )
    crawl_below: float = knob(
        0.35, 0.0, 1.0,
        doc="a quadruped with Body.crawl crawls only when asked for at most this share of its walking speed",
    )

    def __post_init__(self) -> None:
        TuningRecord.__post_init__(self)
        if not self.walk_froude < self.trot_froude:
            raise ValueError(
                f"RhythmTuning.walk_froude must be below trot_froude ({self.trot_froude!r}), got {self.walk_froude!r}"
            )


@dataclasses.dataclass(frozen=True, slots=True)
class ClearanceTuning(TuningRecord):
    """How :mod:`ecs_loco.systems.stepping.clearance` keeps a creature's legs apart when one steps.

    It applies to bodies with ``Body.adaptive_steps`` on.
    """

    section = "clearance"
    enabled: bool = knob(
        True, doc="steps of bodies with adaptive steps are foreseen against the creature's other legs (off: legs may "
        "cross)"
    )
    margin: float = knob(
        0.02, 0.0, None, doc="gap (m) a stepping leg's bones keep from other legs' bones beyond the sum of their radii"
    )
    swing_samples: int = knob(16, 1, None, doc="moments of a step (evenly over its duration) at which it is foreseen")
    tilt_span: float = knob(
        0.5, 0.0, None,
        doc="the foreseen body pitches and rolls with the ground's slope measured this fraction of its footprint "
            "either side of it (0: it keeps its tilt)",
    )
    after_landing: float = knob(
        0.5, 0.0, None, doc="the step is also foreseen this fraction of its duration after it landed"
    )
    lift_raise: float = knob(
        1.6, 1.0, None, doc="a step that would meet another leg is tried swung this many times the step height"
    )
    lean_stages: int = knob(
        2, 0, None, doc="stages to either side a step that would meet another leg is tried with its arc leaning by"
    )
    lean: float = knob(
        0.35, 0.0, None,
        doc="the lean of one stage: the arc moves sideways (across its direction) by this much per metre it lifts",
    )
    shorten_steps: int = knob(8, 0, None, doc="stages in which a step that would meet another leg is shortened")
    side_stages: int = knob(
        2, 0, None, doc="at each length, stages to either side a step that would meet another leg is moved by"
    )
    side_shift: float = knob(0.06, 0.0, None, doc="the sideways move of one stage (fraction of the leg's reach)")
    shortest: float = knob(
        0.3, 0.0, 1.0, doc="the shortest a step is made (fraction of its length from lift-off) to keep clear"
    )
    score_share: float = knob(
        0.9, 0.0, 1.0,
        doc="with adaptive steps, a step shortened to keep clear lands where the foothold scores at least this share "
        "of the aimed one's score",
    )
    obstacle_penalty: float = knob(
        1.0, 0.0, None, lo_open=True,
        doc="a step whose leg would pass through an untraversable obstacle counts as overlapping by this much (m) "
        "more, so it is taken only when nothing better is left",
    )
    max_wait: float = knob(
        1.5, 0.0, None,
        doc="a leg held this many nominal step durations with no clear step takes the step that overlaps least, "
            "unless that would put its bones into another leg while its leg is not strained",
    )
    touch_lead: float = knob(
        1.0, 0.0, None,
        doc="two planted legs whose bones, moving on as over the last tick, would overlap more than now within this "
            "many times the duration of a step of the first are closing: the one further behind its target steps "
            "(0: off)",
    )


@dataclasses.dataclass(frozen=True, slots=True)
class GaitTuning(TuningRecord):
    """How :class:`ecs_loco.systems.gait.Gait` tilts and sways the body."""

    section = "gait"
    min_spread: float = knob(
        1e-3, 0.0, None, doc="a pair of feet closer than this (m) along a tilt axis says nothing about that tilt"
    )
    sway_speed: float = knob(
        2.0, 0.0, None, doc="a sway over the coming support moves the body at most this many times its walking speed"
    )
    air_share: float = knob(
        0.25, 0.0, 1.0,
        doc="how much a foot at mid-swing counts in the plane through the feet the body rides (a planted foot: 1)",
    )
    pair_air_share: float = knob(
        0.5, 0.0, 1.0,
        doc="air_share for a quadruped whose fore and hind foot of one side may swing together (Body.speed_gait, "
            "RhythmTuning.enabled): that side is not left nearly unweighted, so the plane does not swing to it",
    )
    min_clearance: float = knob(
        0.8, 0.0, 1.0,
        doc="a body riding its feet keeps at least this fraction of its ride height above the ground under its "
            "centre of mass",
    )
    plane_min_spread: float = knob(
        0.1, 0.0, None,
        doc="the feet must spread this fraction of the body's footprint across their narrowest direction for "
            "their plane to tilt it (else the limb pairs' tilt)",
    )



@dataclasses.dataclass(frozen=True, slots=True)
class SwayTuning(TuningRecord):
    """How a walking or trotting quadruped leans toward the feet that carry it (:mod:`ecs_loco.systems.sway`).

    It applies to single four-legged bodies with ``Body.speed_gait`` that walk to the stride rhythm (not
    crawling: the crawl sways on its own) and whose stability gate does not shift them this tick.
    """

    section = "sway"
    enabled: bool = knob(True, doc="quadrupeds lean toward the feet that carry them (off: the body keeps its path)")
    share: float = knob(
        0.6, 0.0, 1.0,
        doc="the centre of mass leans this share of the way across the body from the middle of the feet toward "
            "the middle of the feet weighted by what each carries",
    )
    max_lean: float = knob(
        0.17, 0.0, 1.0,
        doc="but no farther from the middle of the feet than this share of their mean distance from it across the "
            "body",
    )
    lead: float = knob(
        0.25, 0.0, None, lo_open=True,
        doc="a planted foot starts giving up its load this many strides before its lift-off phase (the rhythm's)",
    )
    air: float = knob(0.0, 0.0, 1.0, doc="what a foot carries at lift-off and through most of its swing")
    land: float = knob(
        0.3, 0.0, 1.0, lo_open=True, doc="a swinging foot takes its load back over this last share of its swing"
    )


@dataclasses.dataclass(frozen=True, slots=True)
class LivingTuning(TuningRecord):
    """How the bones of an imported rig that are not legs move (:mod:`ecs_loco.rig_pose`; drawn pose only)."""

    section = "living"
    enabled: bool = knob(True, doc="dress imported rigs' heads, necks, tails and body chains (off: they ride rigidly on the body)")
    path_bend: float = knob(
        1.0, 0.0, 2.0, doc="share of the path's curvature the chains ahead of and behind the torso bend to (1: along the path)"
    )
    max_bend_deg: float = knob(12.0, 0.0, 90.0, doc="largest bend (degrees) of one joint along the path")
    bend_speed_floor: float = knob(
        0.5, 0.0, None, lo_open=True,
        doc="below this speed (ride heights per second) curvature is taken at this speed: turning on the spot bends too",
    )
    head_lead_s: float = knob(0.4, 0.0, 2.0, doc="the head turns ahead of the body by the yaw the body turns in this many seconds")
    travel_look: float = knob(0.7, 0.0, 1.0, doc="share of the angle between facing and direction of travel the head turns to")
    look_speed_floor: float = knob(
        0.2, 0.0, None, doc="slower than this (ride heights per second), the direction of travel does not turn the head"
    )
    max_look_yaw_deg: float = knob(60.0, 0.0, 120.0, doc="largest yaw (degrees) of the head from the body's facing")
    max_look_pitch_deg: float = knob(35.0, 0.0, 80.0, doc="largest pitch (degrees) of the head from the body's facing")
    look_time_s: float = knob(0.25, 0.0, 5.0, doc="time constant (s) of the head easing toward where it looks")
    follow_frequency_hz: float = knob(2.5, 0.0, 30.0, lo_open=True, doc="natural frequency (Hz) of tails, antennae and other trailing bones")
    follow_damping: float = knob(0.8, 0.0, 10.0, doc="damping ratio of the trailing bones' springs (1: critical, no swing)")
    max_lag_deg: float = knob(35.0, 0.0, 180.0, doc="largest angle (degrees) a trailing bone lags behind its rigid pose")
    bob_height: float = knob(0.06, 0.0, 0.5, doc="how far (ride heights) the torso dips while legs swing (all legs in mid-swing)")
    bob_time_s: float = knob(0.06, 0.0, 2.0, doc="time constant (s) of the torso's bob following the legs' swings")


@dataclasses.dataclass(frozen=True, slots=True)
class ClimbTuning(TuningRecord):
    """How a climber (``Body.climb``) walks on climbable mesh faces (:mod:`ecs_loco.systems.climbing`).

    Lengths are in the body's ride heights, so every size of creature climbs alike.
    """

    section = "climb"
    probe_ahead: float = knob(
        3.5, 0.0, 20.0, lo_open=True,
        doc="how far (ride heights) ahead a climber looks for a climbable face to climb (beyond its awareness circle)",
    )
    steep_deg: float = knob(
        50.0, 0.0, 180.0, doc="a climbable face at least this steep (degrees from level) ahead starts the climb path",
    )
    level_deg: float = knob(
        40.0, 0.0, 90.0, doc="a face within this of level (degrees) is ground for a climber even if not climbable",
    )
    cast_depth: float = knob(
        2.5, 0.0, 20.0, lo_open=True, doc="how far (ride heights) a target cast looks along the body's down",
    )
    wrap_reach: float = knob(
        1.5, 0.0, 10.0, lo_open=True,
        doc="the cast that wraps round a convex edge looks this many times the way back to the body's foot plane",
    )
    edge_ahead: float = knob(
        3.5, 0.0, 20.0, lo_open=True,
        doc="how far (ride heights) ahead of a climber on a climbable floor a drop past a climbable edge is looked for",
    )
    edge_drop: float = knob(
        1.0, 0.0, 20.0, lo_open=True,
        doc="a drop at least this deep (ride heights) past a climbable edge ahead starts the climb path down its face",
    )
    edge_turn_deg: float = knob(
        45.0, 0.0, 90.0,
        doc="the drop past a climbable edge is also looked for along the way turned this far (degrees) to either side",
    )
    body_clearance: float = knob(
        0.6, 0.0, 5.0, doc="the body slides along a face rather than come nearer to it than this (ride heights)",
    )
    up_rate: float = knob(6.0, 0.0, 100.0, lo_open=True, doc="rate (1/s) the body's up eases toward the surface fit")
    height_rate: float = knob(
        8.0, 0.0, 100.0, lo_open=True, doc="rate (1/s) the body's ride height over its feet eases along its up",
    )
    probe_weight: float = knob(
        1.0, 0.0, 10.0, doc="weight of each target cast's normal against a planted foot's (1) in the surface fit",
    )
    face_turn_deg: float = knob(
        25.0, 0.0, 180.0,
        doc="a foot whose target lies on a face turned more than this (degrees) from its own steps early",
    )
    early_step: float = knob(
        0.25, 0.0, 1.0, doc="such a foot steps once its target is this share of a step size away",
    )
    air_fraction: float = knob(
        0.5, 0.0, 1.0, lo_open=True, doc="share of a climber's legs that may be in the air at once on a floor or wall",
    )
    hanging_air_fraction: float = knob(
        0.25, 0.0, 1.0, lo_open=True,
        doc="share of its legs that may be in the air at once while its up points below level (a ceiling)",
    )
    leave_deg: float = knob(
        8.0, 0.0, 45.0, doc="a climber upright within this (degrees) with every foot on level ground may leave the climb path",
    )
    leave_s: float = knob(0.5, 0.0, 60.0, doc="after this long (s) so, with no climbable face ahead, it walks as a non-climber")
    swing_samples: int = knob(
        8, 1, None,
        doc="moments of a climbing step (evenly over its duration) at which it is foreseen against the other legs",
    )
    foresee_pitch: bool = knob(
        True,
        doc="a climbing step is foreseen with the body pitching as its fit will turn it, and its leg kept out of "
        "the surface with the body held as well (off: the body only moves on and yaws, and over an edge a step "
        "foreseen clear meets the leg beside it more often)",
    )
    follow_off_face_deg: float = knob(
        60.0, 0.0, 90.0,
        doc="a chain section whose leader is more than this (degrees) out of its own face's plane walks straight ahead",
    )
    path_step: float = knob(
        0.1, 0.0, 10.0, lo_open=True,
        doc="a climbing chain's head leaves a point of the path its sections follow every this many ride heights",
    )
    follow_far_side_deg: float = knob(
        60.0, 0.0, 90.0,
        doc="a section's leader whose up is within this (degrees) of facing away from a face between them stands on "
            "its far side (a thin slab): only the path keeps them apart",
    )
    path_up_weight: float = knob(
        1.0, 0.0, 10.0,
        doc="a following section whose feet and targets' normals cancel in its surface fit adds its chain's head's up "
            "where it is on the path, this many times their weight (it turns round a thin edge where the head turned)",
    )
    path_up_agree: float = knob(
        0.95, 0.0, 1.0, lo_open=True,
        doc="a section's feet and targets agree when their normals' mean is at least this long (0.71 half on each "
            "face of a right-angled edge); less, its chain's head's up counts in its fit, in full where they cancel",
    )
    path_up_reach: float = knob(
        1.0, 0.0, 10.0,
        doc="a following section further than this many ride heights from its chain's path fits to its feet alone",
    )


@dataclasses.dataclass(frozen=True, slots=True)
class Tuning:
    """One record per system; ``Tuning()`` is the defaults.

    ``replace(section=record_or_dict)`` returns a copy with one section changed
    (a dict changes only the fields it names); ``to_dict``/``from_dict`` nest
    one dict per section (what snapshots save).
    """

    traversability: TraversabilityTuning = dataclasses.field(default_factory=TraversabilityTuning)
    world: WorldTuning = dataclasses.field(default_factory=WorldTuning)
    anchoring: AnchoringTuning = dataclasses.field(default_factory=AnchoringTuning)
    turning: TurningTuning = dataclasses.field(default_factory=TurningTuning)
    strafing: StrafingTuning = dataclasses.field(default_factory=StrafingTuning)
    movement: MovementTuning = dataclasses.field(default_factory=MovementTuning)
    arc_limit: ArcLimitTuning = dataclasses.field(default_factory=ArcLimitTuning)
    ik: IKTuning = dataclasses.field(default_factory=IKTuning)
    autopilot: AutopilotTuning = dataclasses.field(default_factory=AutopilotTuning)
    footing: FootingTuning = dataclasses.field(default_factory=FootingTuning)
    foothold_score: FootholdScoreTuning = dataclasses.field(default_factory=FootholdScoreTuning)
    stepping: StepTuning = dataclasses.field(default_factory=StepTuning)
    adaptive_steps: AdaptiveStepTuning = dataclasses.field(default_factory=AdaptiveStepTuning)
    gate: GateTuning = dataclasses.field(default_factory=GateTuning)
    crawl: CrawlTuning = dataclasses.field(default_factory=CrawlTuning)
    rhythm: RhythmTuning = dataclasses.field(default_factory=RhythmTuning)
    clearance: ClearanceTuning = dataclasses.field(default_factory=ClearanceTuning)
    gait: GaitTuning = dataclasses.field(default_factory=GaitTuning)
    sway: SwayTuning = dataclasses.field(default_factory=SwayTuning)
    living: LivingTuning = dataclasses.field(default_factory=LivingTuning)
    climb: ClimbTuning = dataclasses.field(default_factory=ClimbTuning)

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, type(f.default_factory())):
                raise TypeError(f"Tuning.{f.name} must be a {type(f.default_factory()).__name__}, got {value!r}")

    def replace(self, **sections: Any) -> "Tuning":
        names = {f.name for f in dataclasses.fields(self)}
        changes = {}
        for name, value in sections.items():
            if name not in names:
                raise TypeError(f"Tuning has no section {name!r}; sections: {sorted(names)}")
            changes[name] = getattr(self, name).replace(**value) if isinstance(value, dict) else value
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        return {f.name: getattr(self, f.name).to_dict() for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, data: dict[str, dict[str, Any]]) -> "Tuning":
        if not isinstance(data, dict):
            raise TypeError(f"Tuning.from_dict needs a dict, got {type(data).__name__}")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - set(fields))
        if unknown:
            raise KeyError(f"Tuning has no section {unknown[0]!r}")
        return cls(**{k: type(fields[k].default_factory()).from_dict(v) for k, v in data.items()})
