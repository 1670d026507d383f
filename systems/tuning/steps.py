"""Tuning records of stepping: when a leg lifts, where it lands and how it swings.

The step itself, adaptive steps, the lift-off queue and stability gate, the
quadruped crawl, the stride rhythm and the clearance between a creature's own
legs, one record each. :mod:`ecs_loco.systems.tuning` gathers them into
:class:`~ecs_loco.systems.tuning.Tuning`.
"""

from __future__ import annotations

import dataclasses

from ecs_loco.core.tuning import TuningRecord, knob

__all__ = ["AdaptiveStepTuning", "ClearanceTuning", "CrawlTuning", "GateTuning", "RhythmTuning", "StepTuning"]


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
        doc="two planted legs solved by FABRIK whose bones, moving on as over the last tick, would overlap more than "
            "now within this many times the duration of a step of the first are closing: the one further behind its "
            "target steps (0: off; two-bone legs are never watched)",
    )
