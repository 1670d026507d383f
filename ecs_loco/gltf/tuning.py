"""The numbers automatic set-up works with (:class:`SetupTuning`), in one record a caller can replace."""

from __future__ import annotations

import dataclasses

from ecs_loco.core.tuning import TuningRecord, knob
from ecs_loco.gltf.validate import RESAMPLE_RATE

__all__ = ["SETUP_TUNING", "SetupTuning"]


@dataclasses.dataclass(frozen=True, slots=True)
class SetupTuning(TuningRecord):
    """The numbers automatic set-up finds legs and the front with, and derives stance and gait from."""

    section = "setup"
    # -- the skeleton
    weight_share: float = knob(
        0.0001, 0.0, 1.0,
        doc="a joint carries skin weight when its influence exceeds this share of the heaviest joint's",
    )
    along_y_share: float = knob(
        0.8, 0.0, 1.0, doc="a rig's bones point along their local +Y when this share of its one-child bones do"
    )
    along_y_cos: float = knob(
        0.98, 0.0, 1.0, doc="cosine above which a bone's local +Y counts as pointing at its child"
    )
    # -- which chains are legs
    foot_band: float = knob(
        0.2, 0.0, 1.0, doc="a leg's tip lies within this share of the rig's height of the lowest leg tip"
    )
    leg_min_length: float = knob(
        0.45, 0.0, 1.0, doc="a leg is at least this share as long as the longest chain off the mirror plane"
    )
    plane_band: float = knob(
        0.03, 0.0, 1.0, doc="a chain that keeps within this share of the rig's span of the mirror plane lies on it"
    )
    mirror_fit: float = knob(
        0.04, 0.0, 1.0,
        doc="a mirror plane between two chains (not across a file axis) must map the rig onto itself within this "
        "share of its span",
    )
    mirror_tries: int = knob(48, 0, 10000, doc="planes between chain pairs tried at most (the closest pairs first)")
    paw_reach: float = knob(
        0.2, 0.0, 1.0, doc="leaves within this share of the rig's height of a joint near the ground are its toes"
    )
    stub_offset: float = knob(
        0.08, 0.0, 0.5, doc="a leaf within this share of a bone's length of it, inside it, is a twist bone riding on it"
    )
    tip_clearance: float = knob(
        0.02, 0.0, 1.0, doc="a foot joint higher than this share of the rig's height gets a tip on the ground below it"
    )
    fabrik_bone_ratio: float = knob(
        0.5, 0.0, 1.0, doc="a leg of 3+ bones all at least this share of its longest is solved by FABRIK, else two-bone"
    )
    hip_gap_share: float = knob(
        0.8, 0.0, 1.0, doc="legs are drawn at most this share of half the gap to the nearest other hip thick at the "
        "hip (else the default thickness), so legs standing at rest keep apart"
    )
    # -- the front
    vote_clip: float = knob(3.0, 0.0, 100.0, doc="weight of a clip's vote for the front (root motion or sliding feet)")
    vote_head: float = knob(2.0, 0.0, 100.0, doc="weight of the vote of bones named as a head")
    vote_tail: float = knob(1.0, 0.0, 100.0, doc="weight of the vote of bones named as a tail or abdomen")
    vote_position: float = knob(2.0, 0.0, 100.0, doc="weight of the vote of legs named front or hind")
    vote_sides: float = knob(1.0, 0.0, 100.0, doc="weight of the vote of side names")
    vote_default: float = knob(0.25, 0.0, 100.0, doc="weight of glTF's +Z convention when nothing else votes")
    clip_motion: float = knob(
        0.02, 0.0, 1.0, doc="a clip moves its body or slides its feet at least this share of the rig's size to vote"
    )
    facing_clip_rate: float = knob(30.0, 1.0, 1000.0, doc="samples per second of a clip read for the front")
    # -- the creature
    body_weight: float = knob(1.25, 0.0, 10.0, doc="an imported creature's body weight (each limb weighs 1)")
    clip_rate: float = knob(RESAMPLE_RATE, 1.0, 1000.0, doc="keys per second a file's sparse animation is resampled to")
    # -- stance and gait
    upright_stretch: float = knob(
        0.72, 0.1, 1.0,
        doc="a standing bind pose's body is lowered until no upright leg is stretched past this share of its two-"
        "bone reach",
    )
    sprawl_stretch: float = knob(
        0.9, 0.1, 1.0, doc="the same for a sprawled leg (one whose foot lies out to the side, as a spider's does)"
    )
    upright_share: float = knob(
        0.5, 0.0, 1.0, doc="a leg whose foot lies less than this share of its reach out from its hip is upright"
    )
    min_ride_share: float = knob(
        0.5, 0.0, 1.0, doc="the body is never lowered below this share of its bind-pose hip height"
    )
    spread_drop: float = knob(
        0.2, 0.0, 1.0,
        doc="legs whose tips lie less than this share of their length below their hips (median) are re-posed to "
        "stand",
    )
    stance_ride: float = knob(
        0.3, 0.05, 0.9, doc="a re-posed creature's ride height, as a share of its median leg length"
    )
    stance_reach: float = knob(0.7, 0.1, 0.95, doc="a re-posed leg's hip-to-tip distance, as a share of its length")
    step_reach: float = knob(0.8, 0.05, 1.5, doc="step size as a share of the shortest leg's two-bone reach")
    step_lift: float = knob(0.15, 0.0, 1.0, doc="step height as a share of the mean two-bone reach")
    speed_per_height: float = knob(
        2.25, 0.1, 20.0,
        doc="walking speed (m/s) per metre of hip height (the bind pose's, or the re-posed ride height)",
    )
    step_time_per_height: float = knob(
        0.2, 0.01, 10.0, doc="a step lasts this many seconds per metre of hip height (step speed = 1 / it)"
    )
    step_speed_min: float = knob(2.0, 0.1, 50.0, doc="slowest step speed set-up gives (steps per second, weight 1)")
    step_speed_max: float = knob(12.0, 0.1, 50.0, doc="fastest step speed set-up gives")
    realign_per_ride: float = knob(0.1, 0.0, 1.0, doc="realignment threshold as a share of the ride height")


#: The tuning :func:`ecs_loco.gltf.load_gltf` uses.
SETUP_TUNING = SetupTuning()
