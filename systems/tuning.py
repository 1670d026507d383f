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

__all__ = ["Tuning", "TraversabilityTuning"]


@dataclasses.dataclass(frozen=True, slots=True)
class TraversabilityTuning(TuningRecord):
    """How :class:`ecs_loco.systems.traversability.Traversability` tests a target."""

    section = "traversability"
    trim: float = knob(0.98, 0.0, 1.0, doc="fraction of the centre-of-mass-to-target segment that is tested")
    foot_clearance: float = knob(
        0.01, 0.0, 1.0, doc="height (m) above a foothold at which it is tested for lying inside an obstacle"
    )


@dataclasses.dataclass(frozen=True, slots=True)
class Tuning:
    """One record per system; ``Tuning()`` is the defaults.

    ``replace(section=record_or_dict)`` returns a copy with one section changed
    (a dict changes only the fields it names); ``to_dict``/``from_dict`` nest
    one dict per section (what snapshots save).
    """

    traversability: TraversabilityTuning = dataclasses.field(default_factory=TraversabilityTuning)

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
