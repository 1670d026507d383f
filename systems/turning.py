"""Turn geometry: where each limb's rest foot sits about its body's pivot, and what a turn asks of it.

Used by Anchoring (the landing lead of a turning foot), Stepping (a turning
foot's trigger and landing) and Movement (the yaw-rate cap). Turning in place,
a foot's stance lasts about one step: its neighbours, which may not be in the
air with it, take theirs meanwhile. Its range about the pivot is therefore the
turn over a nominal step, centred on its rest; it lands half that turn ahead
(:func:`landing_lead`), and a body may turn no faster than keeps that range
within ``TurningTuning.cap_spacing`` of the angle to the nearest neighbouring
foot (:func:`turn_cap`), so neighbouring feet, which step in anti-phase, never
reach past each other. Numbers: ``w.tuning.turning``
(:class:`ecs_loco.systems.tuning.TurningTuning`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ecs_loco.components import Body, Motion
from ecs_loco.core import turning

if TYPE_CHECKING:  # annotations only: this module is imported below resources (by the support margin)
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["TurnGeometry", "landing_lead", "turn_cap", "turn_geometry", "turn_lead_angle", "turn_share"]


class TurnGeometry(NamedTuple):
    """Per-limb rest layout about each body's pivot, for turning (see :func:`turn_geometry`).

    ``radius`` ``(L,)`` m: the rest tip's distance from the body origin on the
    ground plane; ``spacing`` ``(L,)`` rad: the angle about the body origin from
    the rest tip to the nearest same-body neighbour's (inf without one);
    ``duration`` ``(L,)`` s: the nominal step duration (limb weight /
    step_speed); ``body_spacing`` ``(B,)``: the tightest ``spacing`` of each
    body; ``max_lead`` ``(L,)`` rad: the most :func:`landing_lead` gives;
    ``body_radius`` ``(B,)`` m: each body's largest ``radius``.
    """

    radius: np.ndarray
    spacing: np.ndarray
    duration: np.ndarray
    body_spacing: np.ndarray
    max_lead: np.ndarray
    body_radius: np.ndarray


def turn_geometry(w: LocomotionWorld) -> TurnGeometry:
    """The :class:`TurnGeometry` of the world's limbs, kept in ``w.turn_geometry`` until its inputs change.

    Depends on ``Body.step_speed``, ``Body.step_size``, the limb weights and
    ``w.tuning.turning`` (``land_spacing``, ``land_arc``).
    """
    P = w.body[Body]
    knobs = w.tuning.turning
    key = (w.generation, P.step_speed.tobytes(), P.step_size.tobytes(), w.limb_weight().tobytes(), knobs.land_spacing,
           knobs.land_arc)
    cached = w.turn_geometry
    if cached is not None and cached[0] == key:
        return cached[1]
    rest = w.rest_tip
    angle = np.arctan2(rest[:, 0], rest[:, 2])
    nb = w.neighbours
    o = np.maximum(nb, 0)
    same = (nb >= 0) & (w.limb_body[o] == w.limb_body[:, None])
    gap = np.abs(np.angle(np.exp(1j * (angle[:, None] - angle[o]))))
    spacing = np.where(same, gap, np.inf).min(axis=1, initial=np.inf)
    body_spacing = np.full(w.B, np.inf)
    np.minimum.at(body_spacing, w.limb_body, spacing)
    radius = np.hypot(rest[:, 0], rest[:, 2])
    step = P.step_size[w.limb_body]
    max_lead = np.minimum(knobs.land_spacing * spacing, knobs.land_arc * step / np.maximum(radius, step))
    body_radius = np.zeros(w.B)
    np.maximum.at(body_radius, w.limb_body, radius)
    geo = TurnGeometry(radius, spacing, w.limb_weight() / P.step_speed[w.limb_body], body_spacing, max_lead,
                       body_radius)
    w.turn_geometry = (key, geo)
    return geo


def landing_lead(w: LocomotionWorld) -> np.ndarray:
    """``(L,)`` angle (rad, unsigned) about the pivot by which a foot turning in place lands ahead of its rest.

    Half the turn over a nominal step, at most ``land_spacing`` of the angle
    to its nearest neighbour and ``land_arc`` of a step of arc (which alone
    bounds legs with no neighbour on their body, a centipede's).
    """
    M = w.body[Motion]
    geo = turn_geometry(w)
    omega = np.abs(M.yaw_rate * M.speed_scale)[w.limb_body]
    return np.minimum(0.5 * omega * geo.duration, geo.max_lead)


def turn_share(w: LocomotionWorld, radius: np.ndarray | None = None) -> np.ndarray:
    """``(L,)`` signed share of the turn in the motion of every limb's rest foot.

    The foot's speed about the pivot (at ``radius`` ``(L,)``, by default its
    rest radius) over that speed plus the body's ground speed: 1 turning in
    place at any rate, 0 walking straight; signed as the yaw rate. Rates are
    after Movement's slow-down; the per-body terms are formed once per body.
    """
    M = w.body[Motion]
    lb = w.limb_body
    omega = M.yaw_rate * M.speed_scale
    v = np.hypot(M.velocity[:, 0], M.velocity[:, 2]) * M.speed_scale
    r = turn_geometry(w).radius if radius is None else radius
    return turning.turn_share(omega, v, lb, np.asarray(r, np.float64))


def turn_lead_angle(w: LocomotionWorld) -> np.ndarray:
    """``(L,)`` signed angle (rad) about the pivot each limb's target is turned ahead: :func:`turn_share` times
    :func:`landing_lead`, in one pass (:func:`ecs_loco.core.turning.turn_lead_angle`)."""
    M = w.body[Motion]
    geo = turn_geometry(w)
    omega = M.yaw_rate * M.speed_scale
    v = np.hypot(M.velocity[:, 0], M.velocity[:, 2]) * M.speed_scale
    return turning.turn_lead_angle(omega, v, w.limb_body, np.asarray(geo.radius, np.float64), geo.duration,
                                   geo.max_lead)


def turn_cap(w: LocomotionWorld) -> np.ndarray:
    """``(B,)`` the fastest yaw rate (rad/s) each body's legs keep up with without crossing (inf: no limit).

    Where the turn over a nominal step is wider than ``cap_spacing`` of the
    angle from a foot's rest to its nearest same-body neighbour's, the rate is
    capped, for the tightest leg of the body (a spider's legs, 28 to 33
    degrees apart with quarter-second steps, allow about 90 deg/s); legs with
    no neighbour on their body (the four-legged creatures, a centipede's
    sections) are not capped. Kept in ``w.turn_cap`` while the geometry and
    ``cap_spacing`` stay.
    """
    if w.L == 0:
        return np.full(w.B, np.inf)
    geo = turn_geometry(w)
    fraction = w.tuning.turning.cap_spacing
    cached = w.turn_cap
    if cached is None or cached[0] is not geo or cached[1] != fraction:
        cap = np.full(w.B, np.inf)
        np.minimum.at(cap, w.limb_body, fraction * geo.spacing / geo.duration)
        w.turn_cap = cached = (geo, fraction, cap)
    return cached[2]
