"""Set-up: turn a :class:`CreatureSpec` into esper entities, placed and settled.

:func:`spawn_creature` works in the *current* esper world, so it serves the
headless :class:`~ecs_loco.Simulation` and a game's own world alike. It
creates one body entity per section and one entity per limb, links
opposites and same-side neighbours (for every creature: the thesis's
automatic set-up silently lost these links), applies the starting pattern
(thesis Appendix I/II, with its back-off loop replaced by an exact solve),
puts the feet on the ground under their rest positions, and settles the body
at its ride height and tilt. It uses small numpy arrays of this creature only
and never repacks the world, so spawning many creatures stays linear.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import esper
import numpy as np

from ecs_loco.components import (
    AwarenessCircle,
    Body,
    Follow,
    Limb,
    Motion,
    MovementIntent,
    Target,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco.components.limb import _default_hint, mid_index
from ecs_loco.core.clip import Clip
from ecs_loco.core.footing import foothold
from ecs_loco.core.frames import body_rotation, yaw_rotation
from ecs_loco.core.gait import pair_tilt, starting_displacement
from ecs_loco.core.ground import Ground
from ecs_loco.core.ik import solve_two_bone
from ecs_loco.core.reach import max_fraction_within
from ecs_loco.creatures import CreatureSpec

#: Starting targets are backed off until the leg is stretched at most this much (of reach).
START_STRETCH = 0.85
#: Relative jitter of the starting pattern per creature, drawn from the world's seeded rng.
PATTERN_JITTER = 0.2


@dataclass(slots=True, eq=False)
class SpawnedCreature:
    """The entities of one creature: body sections (head first) and limbs in spec order."""

    spec: CreatureSpec
    bodies: tuple[int, ...]
    limbs: tuple[int, ...]

    @property
    def head(self) -> int:
        return self.bodies[0]


@dataclass(slots=True, eq=False)
class AnimatedCreature:
    """The entity of one keyframe-animated creature and the clip it plays."""

    spec: CreatureSpec
    entity: int
    clip: Clip


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return v


def spawn_creature(
    spec: CreatureSpec,
    terrain: Ground,
    x: float = 0.0,
    z: float = 0.0,
    heading_deg: float = 0.0,
    rng: np.random.Generator | None = None,
    y: float | None = None,
) -> SpawnedCreature:
    """Create ``spec``'s entities in the current esper world, on ``terrain`` at (x, z).

    Without ``y`` the creature stands on the highest walkable surface under
    (x, z); with ``y`` (m) on the surface nearest below that height (under a
    bridge, in a cave), its feet on the ground under a leg's reach over its body. Raises ValueError when a coordinate is not finite or the creature
    (any of its sections) would stand outside the terrain or over no ground
    below ``y``; nothing is created then.
    """
    x, z, heading_deg = _finite("x", x), _finite("z", z), _finite("heading_deg", heading_deg)
    if y is not None:
        y = _finite("y", y)
    yaw = math.radians(heading_deg)
    fwd = np.array([math.sin(yaw), 0.0, math.cos(yaw)])
    S = spec.sections
    origins = np.array([[x, 0.0, z]]) - np.arange(S)[:, None] * spec.section_spacing * fwd
    start = None if y is None else np.full(S, y)
    _, inside = terrain.ground_at(origins[:, 0], origins[:, 2], below=start)
    if not np.all(inside):
        xmin, xmax, zmin, zmax = terrain.footprint()
        under = "" if y is None else f" or over no ground below y={y}"
        raise ValueError(
            f"spawn at x={x}, z={z} puts {spec.name!r} outside the terrain "
            f"(x in [{xmin}, {xmax}], z in [{zmin}, {zmax}]){under}"
        )

    params = dict(spec.params)
    ride = float(params.get("ride_height", 0.5))
    step_size = float(params.get("step_size", 1.0))
    prep = _prepare(spec)
    n, sec, rest, hips, feet, reach = prep.n, prep.section, prep.rest, prep.hips, prep.feet, prep.reach

    # Feet on the ground under their rest positions; targets displaced by the starting pattern.
    R_yaw = yaw_rotation(yaw)
    foot_w = origins[sec] + feet @ R_yaw.T
    # Ride height above the ground under each section, as Gait keeps it.
    origins[:, 1] = terrain.ground_at(origins[:, 0], origins[:, 2], below=start)[0] + ride
    feet_from = None if y is None else origins[sec, 1] + reach  # no foot stands above its leg's reach
    gy, ghit = terrain.ground_at(foot_w[:, 0], foot_w[:, 2], below=feet_from)
    foot_w[:, 1] = np.where(ghit, gy, terrain.height_at(foot_w[:, 0], foot_w[:, 2], below=feet_from))

    disp = np.zeros((n, 3))
    if spec.starting_pattern:
        jitter = 1.0 + PATTERN_JITTER * (rng.uniform(-1.0, 1.0) if rng is not None else 0.0)
        disp[:, 2] = starting_displacement(n, step_size) * jitter
        hip_w = origins[sec] + hips @ R_yaw.T
        moved = foot_w + disp @ R_yaw.T
        t = max_fraction_within(foot_w, moved, hip_w, START_STRETCH * reach)
        disp *= t[:, None]

    # Tilt from the feet as Gait would measure it, so the first tick starts settled.
    threshold = float(params.get("realignment_threshold", 0.1))
    pitch, roll = _settled_tilts(spec, sec, S, foot_w, yaw, threshold)
    # On steep ground a rest foot's ground point can be out of the leg's reach: plant it
    # at the farthest reachable foothold on the way in toward the hip instead.
    hip_w = origins[sec] + np.einsum("lij,lj->li", body_rotation(yaw, pitch, roll)[sec], hips)
    moved_feet = _reachable_feet(terrain, hip_w, foot_w, prep.min_reach, reach, feet_from)
    # A foot with no reachable foothold on that line (a hip on a ridge over a deep
    # valley) brings its section down until the foot is in reach.
    horizontal = np.hypot(*(hip_w - moved_feet)[:, [0, 2]].T)
    highest_hip = moved_feet[:, 1] + np.sqrt(np.maximum((START_STRETCH * reach) ** 2 - horizontal**2, 0.0))
    drop = np.maximum(hip_w[:, 1] - highest_hip, 0.0)
    lower = np.zeros(S)
    np.maximum.at(lower, sec, drop)
    origins[:, 1] -= lower
    if not np.array_equal(moved_feet, foot_w) or lower.any():
        foot_w = moved_feet
        pitch, roll = _settled_tilts(spec, sec, S, foot_w, yaw, threshold)

    # The drawn pose of the first tick: every leg solved in one batched call.
    R = body_rotation(yaw, pitch, roll)[sec]
    o = origins[sec]
    world = lambda v: o + np.einsum("lij,lj->li", R, v)  # noqa: E731
    root_w = world(prep.root)
    mid_w, _ = solve_two_bone(root_w, world(prep.mid), world(feet), foot_w, world(prep.hint), check=False)

    bodies: list[int] = []
    for s in range(S):
        comps = [
            Body(starting_pattern=spec.starting_pattern, **params),
            Transform(origins[s], yaw=yaw, pitch=pitch[s], roll=roll[s]),
            Motion(),
            MovementIntent(),
            Weight(spec.body_weight),
            AwarenessCircle(spec.awareness_radius),
        ]
        if s > 0:
            comps.append(Follow(leader=bodies[s - 1], spacing=spec.section_spacing))
        bodies.append(esper.create_entity(*comps))

    limb_objs: list[Limb] = []
    limb_ents: list[int] = []
    for i, l in enumerate(spec.limbs):
        limb = Limb(bodies[l.section], rest[i], l.side, hint=prep.hint[i], name=l.name, solver=l.solver,
                    bone_radii=l.bone_radii_for(spec.leg_radius))
        limb.root, limb.mid, limb.tip = root_w[i], mid_w[i], foot_w[i]
        target = Target(rest_offset=(feet[i][0], 0.0, feet[i][2]), displacement=disp[i])
        target.position = foot_w[i] + R_yaw @ disp[i]
        tc = TipConstraint(foot_w[i])
        tc.destination = foot_w[i]
        tc.lift_off = foot_w[i]
        limb_objs.append(limb)
        comps = [limb, tc, target, Weight(l.weight)]
        limits = prep.limits[i]
        if limits is not None:
            comps.append(limits)
        limb_ents.append(esper.create_entity(*comps))
    for i in range(n):
        limb_objs[i].opposite = limb_ents[i ^ 1]
    for i in range(n):
        limb_objs[i].neighbours = tuple(limb_ents[j] for j in prep.neighbours[i])
    return SpawnedCreature(spec, tuple(bodies), tuple(limb_ents))


@dataclass(slots=True, eq=False)
class _Prepared:
    """What spawning needs from a spec, computed once per spec object."""

    n: int
    section: np.ndarray
    rest: list[np.ndarray]
    hips: np.ndarray
    feet: np.ndarray
    root: np.ndarray
    mid: np.ndarray
    hint: np.ndarray
    reach: np.ndarray
    min_reach: np.ndarray
    neighbours: list[tuple[int, ...]]
    limits: list  # JointLimits or None per limb (read-only, shared by every spawn of the spec)


_PREPARED: "weakref.WeakKeyDictionary[CreatureSpec, _Prepared]" = weakref.WeakKeyDictionary()


def _prepare(spec: CreatureSpec) -> _Prepared:
    prep = _PREPARED.get(spec)
    if prep is not None:
        return prep
    rest = [np.asarray(l.rest_joints, np.float64) for l in spec.limbs]
    mids = [mid_index(j) for j in rest]
    hips = np.array([j[0] for j in rest])
    feet = np.array([j[-1] for j in rest])
    mid = np.array([j[m] for j, m in zip(rest, mids)])
    hint = np.array(
        [np.asarray(l.hint, np.float64) if l.hint is not None else _default_hint(j) for l, j in zip(spec.limbs, rest)]
    )
    upper, lower = np.linalg.norm(mid - hips, axis=1), np.linalg.norm(feet - mid, axis=1)
    reach, min_reach = upper + lower, np.abs(upper - lower)
    n = len(spec.limbs)
    # Same-side neighbours: front to hind along the whole creature (across sections).
    neighbours: list[list[int]] = [[] for _ in range(n)]
    for side in ("left", "right"):
        order = sorted(
            (i for i in range(n) if spec.limbs[i].side == side), key=lambda i: (spec.limbs[i].section, -hips[i][2])
        )
        for a, b in zip(order, order[1:]):
            neighbours[a].append(b)
            neighbours[b].append(a)
    prep = _Prepared(
        n,
        np.array([l.section for l in spec.limbs]),
        rest,
        hips,
        feet,
        hips,
        mid,
        hint,
        reach,
        min_reach,
        [tuple(sorted(nb)) for nb in neighbours],
        [l.joint_limits() for l in spec.limbs],
    )
    _PREPARED[spec] = prep
    return prep


def _settled_tilts(spec, sec, S, feet, yaw, threshold):
    pitch = np.zeros(S)
    roll = np.zeros(S)
    for s in range(S):
        idx = np.flatnonzero(sec == s)
        pitch[s], roll[s] = _settled_tilt(spec, idx, feet, yaw, threshold)
    return pitch, roll


#: Points tried, from the rest foot in toward the hip, when a rest foot is out of reach.
REACH_SAMPLES = 17
#: Fraction of a leg's span (reach − minimum reach) a spawned foot keeps clear of full folding.
SPAWN_FOLD_MARGIN = 0.15


def _reachable_feet(terrain, hip_w, foot_w, min_reach, reach, below) -> np.ndarray:
    """Feet ``(n, 3)`` moved, where needed, to the farthest reachable foothold toward the hip.

    Candidates lie on the ground-plane segment from each rest foot to the
    point under its hip. A candidate is good when it is a foothold and its
    distance from the hip is within [min reach + margin, START_STRETCH · reach].
    A foot with no good candidate stays where it was.
    """
    t = np.linspace(1.0, 0.0, REACH_SAMPLES)[None, :]
    x = hip_w[:, 0:1] + (foot_w[:, 0:1] - hip_w[:, 0:1]) * t
    z = hip_w[:, 2:3] + (foot_w[:, 2:3] - hip_w[:, 2:3]) * t
    y, ok = foothold(terrain, x, z, below=None if below is None else below[:, None])
    d = np.sqrt((x - hip_w[:, 0:1]) ** 2 + (y - hip_w[:, 1:2]) ** 2 + (z - hip_w[:, 2:3]) ** 2)
    near = (min_reach + SPAWN_FOLD_MARGIN * (reach - min_reach))[:, None]
    good = ok & (d <= START_STRETCH * reach[:, None]) & (d >= near)
    first = np.argmax(good, axis=1)
    any_good = good.any(axis=1)
    # Feet already fine (the first candidate) stay bit for bit where they were.
    keep = ~any_good | (first == 0)
    rows = np.arange(len(foot_w))
    moved = np.stack([x[rows, first], y[rows, first], z[rows, first]], axis=-1)
    return np.where(keep[:, None], foot_w, moved)


def _settled_tilt(spec: CreatureSpec, idx: np.ndarray, feet: np.ndarray, yaw: float, threshold: float):
    """Pitch and roll of one section from its feet, as the Gait system measures them."""
    left = [i for i in idx if spec.limbs[i].side == "left"]
    right = [i for i in idx if spec.limbs[i].side == "right"]
    roll_pairs = [(i, i ^ 1) for i in left if (i ^ 1) in set(idx)]
    pitch_pairs = [(a, b) for side in (left, right) for a, b in zip(side, side[1:])]
    out = []
    for pairs, axis in ((pitch_pairs, "pitch"), (roll_pairs, "roll")):
        if not pairs:
            out.append(0.0)
            continue
        a = np.array([p[0] for p in pairs])
        b = np.array([p[1] for p in pairs])
        ang, spread = pair_tilt(feet[a], feet[b], yaw, axis, threshold)
        w = (spread > 1e-3).astype(float)
        out.append(float((ang * w).sum() / w.sum()) if w.sum() > 0 else 0.0)
    return out[0], out[1]
