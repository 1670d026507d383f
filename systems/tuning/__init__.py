"""Every system's tuning record, and :class:`Tuning`, the set a simulation runs with.

Each record holds the numbers that shape one system's behaviour, with today's
defaults (:mod:`ecs_loco.core.tuning` says how a record validates and saves).
A simulation holds one :class:`Tuning` (``LocomotionWorld.tuning``); the
systems read their record from it every tick, so a change between ticks takes
effect on the next one. How each default was found is told in the docs
(``docs/tuning.md``); the code states the rule.

The records live by family, each family a module of this package:
:mod:`~ecs_loco.systems.tuning.motion` (targets and how a body moves),
:mod:`~ecs_loco.systems.tuning.ground` (footing and the foothold score),
:mod:`~ecs_loco.systems.tuning.steps` (stepping),
:mod:`~ecs_loco.systems.tuning.body` (gait, sway, the living rig) and
:mod:`~ecs_loco.systems.tuning.climb`; a game imports every record from
this package.
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ecs_loco.systems.tuning.body import GaitTuning, LivingTuning, SwayTuning
from ecs_loco.systems.tuning.climb import ClimbTuning
from ecs_loco.systems.tuning.ground import FootholdScoreTuning, FootingTuning
from ecs_loco.systems.tuning.motion import (
    AnchoringTuning,
    ArcLimitTuning,
    AutopilotTuning,
    IKTuning,
    MovementTuning,
    StrafingTuning,
    TraversabilityTuning,
    TurningTuning,
    WorldTuning,
)
from ecs_loco.systems.tuning.steps import (
    AdaptiveStepTuning,
    ClearanceTuning,
    CrawlTuning,
    GateTuning,
    RhythmTuning,
    StepTuning,
)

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
