"""Tuning records of the ground a foot may stand on.

Footing (the slope limit and how a swing is checked against walls) and the
foothold score's terms. :mod:`ecs_loco.systems.tuning` gathers them into
:class:`~ecs_loco.systems.tuning.Tuning`.
"""

from __future__ import annotations

import dataclasses

from ecs_loco.core import foothold_score, footing
from ecs_loco.core.tuning import TuningRecord, knob

__all__ = ["FootholdScoreTuning", "FootingTuning"]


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
