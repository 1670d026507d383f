"""Tuning record of climbing: how a climber walks on climbable mesh faces.

:mod:`ecs_loco.systems.tuning` gathers it into
:class:`~ecs_loco.systems.tuning.Tuning`.
"""

from __future__ import annotations

import dataclasses

from ecs_loco.core.tuning import TuningRecord, knob

__all__ = ["ClimbTuning"]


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
    foresee_height: bool = knob(
        False,
        doc="a climbing step is foreseen with the body easing to its ride height over its planted feet as its fit "
        "eases it (off: the body keeps its height over the step; on, the spider's legs touch more often on the "
        "course's ceiling and wall: urgent steps the forecast finds no clear candidate for go anyway)",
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
