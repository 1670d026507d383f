"""Tuning records of how a body carries itself over its legs.

The gait's tilt and sway, a quadruped's lean toward the feet that carry it,
and the drawn motion of an imported rig's bones that are not legs.
:mod:`ecs_loco.systems.tuning` gathers them into
:class:`~ecs_loco.systems.tuning.Tuning`.
"""

from __future__ import annotations

import dataclasses

from ecs_loco.core.tuning import TuningRecord, knob

__all__ = ["GaitTuning", "LivingTuning", "SwayTuning"]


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
