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

from ecs_loco.core.tuning import TuningRecord, knob

__all__ = [
    "AdaptiveStepTuning",
    "CrawlTuning",
    "GaitTuning",
    "GateTuning",
    "StepTuning",
    "Tuning",
    "TraversabilityTuning",
]


@dataclasses.dataclass(frozen=True, slots=True)
class TraversabilityTuning(TuningRecord):
    """How :class:`ecs_loco.systems.traversability.Traversability` tests a target."""

    section = "traversability"
    trim: float = knob(0.98, 0.0, 1.0, doc="fraction of the centre-of-mass-to-target segment that is tested")
    foot_clearance: float = knob(
        0.01, 0.0, 1.0, doc="height (m) above a foothold at which it is tested for lying inside an obstacle"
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
        0.5, 0.0, None, doc="with Body.speed_gait, above walking speed the step rate grows as speed to this power"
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
class GaitTuning(TuningRecord):
    """How :class:`ecs_loco.systems.gait.Gait` tilts and sways the body."""

    section = "gait"
    min_spread: float = knob(
        1e-3, 0.0, None, doc="a pair of feet closer than this (m) along a tilt axis says nothing about that tilt"
    )
    sway_speed: float = knob(
        2.0, 0.0, None, doc="a sway over the coming support moves the body at most this many times its walking speed"
    )


@dataclasses.dataclass(frozen=True, slots=True)
class Tuning:
    """One record per system; ``Tuning()`` is the defaults.

    ``replace(section=record_or_dict)`` returns a copy with one section changed
    (a dict changes only the fields it names); ``to_dict``/``from_dict`` nest
    one dict per section (what snapshots save).
    """

    traversability: TraversabilityTuning = dataclasses.field(default_factory=TraversabilityTuning)
    stepping: StepTuning = dataclasses.field(default_factory=StepTuning)
    adaptive_steps: AdaptiveStepTuning = dataclasses.field(default_factory=AdaptiveStepTuning)
    gate: GateTuning = dataclasses.field(default_factory=GateTuning)
    crawl: CrawlTuning = dataclasses.field(default_factory=CrawlTuning)
    gait: GaitTuning = dataclasses.field(default_factory=GaitTuning)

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
