"""The obstacle course: every reference creature, autopiloted through nine sections, measured.

Each section is a small terrain of its own, scaled to the creature: lengths
are multiples of its leg reach ``D`` (the longest hip-to-foot reach of its
legs) and widths of its foot span ``W`` (how far apart its rest feet stand), so
a 1.7 m spider and a 2.8 m mech meet the same course at their own size. The
creature starts at the south end facing north (+Z) and an
:class:`components.Autopilot` walks it along the section's waypoints through
its movement intent, exactly the input a player gives.

========  =======================================================================
section   what it asks
========  =======================================================================
flat      walk 6 D on level ground
hills     rolling hills, amplitude 0.25 D, wavelength 3 D
slope15   up a 15° ramp, over the crest and down the other side
slope30   the same at 30°
rocks     a field of walkable boulders, radius 0.08-0.2 D, half buried
steps     step-ups of 0.1, 0.2 and 0.3 D, then step-downs of 0.3, 0.2 and 0.1 D
corridor  between untraversable walls 2.2 W apart, with a right-angle turn
gap       through an opening 1.3 W wide in an untraversable wall
cliff     walk at a drop of 3 D (deeper than any leg reaches): stop at the edge,
          then walk 3 D along it
========  =======================================================================

A section is finished when the autopilot reached its last waypoint within
the time limit (three times the time the walk would take at full speed, plus
5 s); at the cliff also only if the body never went past the edge. The first
cliff waypoint lies over the drop: the creature must stop at the edge (the
autopilot gives that waypoint up once the creature came no closer for
``GIVE_UP_S`` seconds) and then walk along it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from ecs_loco.components.limb import mid_index
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import REFERENCE_CREATURES, CreatureSpec, reference_creature
from ecs_loco.metrics import METRIC_KEYS
from ecs_loco.simulation import Simulation

SECTIONS = ("flat", "hills", "slope15", "slope30", "rocks", "steps", "corridor", "gap", "cliff")

#: Length of a section's walk in leg reaches.
LENGTH_D = 6.0
#: Seconds without coming closer after which the autopilot gives up a waypoint (the cliff's first).
GIVE_UP_S = 1.5
#: Ticks between checks for the finish (0.1 s at 60 Hz).
CHECK_TICKS = 6


@dataclass(frozen=True)
class Size:
    """How big a creature is: leg reach ``D``, foot span ``W``, body length, awareness radius (m)."""

    reach: float
    span: float
    length: float
    awareness: float

    @classmethod
    def of(cls, spec: CreatureSpec) -> Size:
        reach = 0.0
        span = 0.0
        for limb in spec.limbs:
            j = np.asarray(limb.rest_joints, float)
            m = mid_index(j)
            reach = max(reach, float(np.linalg.norm(j[m] - j[0]) + np.linalg.norm(j[-1] - j[m])))
            span = max(span, 2.0 * abs(float(j[-1, 0])))
        z = np.array([np.asarray(limb.rest_joints, float)[-1, 2] for limb in spec.limbs])
        length = (spec.sections - 1) * spec.section_spacing + float(z.max() - z.min())
        return cls(reach, span, length, spec.awareness_radius)


@dataclass
class Section:
    """One section built for one creature: terrain, start, waypoints and how it is judged."""

    name: str
    terrain: Terrain
    start: tuple[float, float, float]
    waypoints: np.ndarray
    give_up_s: float = 0.0
    radius: float = 0.5
    #: The head must stay south of this z (the cliff edge); None: no limit.
    edge_z: float | None = None
    path_m: float = 0.0
    extra: dict = field(default_factory=dict)


def _grid(size_x: float, size_z: float, cell: float, height: Callable[[np.ndarray, np.ndarray], np.ndarray]):
    nx, nz = math.ceil(size_x / cell) + 1, math.ceil(size_z / cell) + 1
    x0, z0 = -0.5 * (nx - 1) * cell, -0.5 * (nz - 1) * cell
    x = x0 + np.arange(nx) * cell
    z = z0 + np.arange(nz) * cell
    return Terrain.from_heights(height(x[None, :], z[:, None]) * np.ones((nz, nx)), cell, origin=(x0, z0))


def build_section(name: str, spec: CreatureSpec, seed: int = 0) -> Section:
    """The section ``name`` sized for ``spec`` (see the module docstring). ValueError for an unknown name."""
    if name not in SECTIONS:
        raise ValueError(f"unknown section {name!r}; sections: {', '.join(SECTIONS)}")
    s = Size.of(spec)
    D, W = s.reach, s.span
    P = LENGTH_D * D
    margin = 2.0 * s.awareness + W + D
    # South end: the creature and its trailing sections fit behind the start.
    z_start = -0.5 * P
    size_z = P + 2.0 * (s.length + margin)
    size_x = max(P, 2.0 * W) + 2.0 * margin
    start = (0.0, z_start, 0.0)
    end = np.array([[0.0, 0.5 * P]])
    radius = 0.3 * D

    if name == "flat":
        return Section(name, Terrain.flat(max(size_x, size_z)), start, end, radius=radius, path_m=P)
    if name == "hills":
        t = Terrain.hills(max(size_x, size_z), amplitude=0.25 * D, wavelength=3.0 * D, seed=seed + 3)
        return Section(name, t, start, end, radius=radius, path_m=P)
    if name in ("slope15", "slope30"):
        k = math.tan(math.radians(15.0 if name == "slope15" else 30.0))
        half = 0.3 * P  # the ramp climbs from z = -half to the crest at 0, then descends to +half

        def ridge(x, z):
            return k * np.maximum(half - np.abs(z), 0.0) + 0.0 * x

        t = _grid(size_x, size_z, D / 16.0, ridge)
        return Section(name, t, start, end, radius=radius, path_m=P, extra={"crest_m": k * half})
    if name == "rocks":
        t = Terrain.flat(max(size_x, size_z))
        rng = np.random.default_rng(seed + 11)
        n = round(1.2 * P * (W + D) / D**2 * 4)
        xs = rng.uniform(-0.5 * W - 0.5 * D, 0.5 * W + 0.5 * D, n)
        zs = rng.uniform(z_start + 0.5 * D, 0.5 * P, n)
        rs = rng.uniform(0.08, 0.2, n) * D
        sink = rng.uniform(0.2, 0.6, n)
        for x, z, r, k in zip(xs, zs, rs, sink):
            t.add_sphere((float(x), float(-k * r), float(z)), float(r), untraversable=False)
        return Section(name, t, start, end, radius=radius, path_m=P, extra={"rocks": n})
    if name == "steps":
        t = Terrain.flat(max(size_x, size_z))
        rises = [0.1, 0.2, 0.3, -0.3, -0.2, -0.1]
        tread = P / (len(rises) + 2)
        level = 0.0
        z = z_start + tread
        for r in rises[:-1]:
            level += r * D
            # One walkable box per tread, from the ground to its top, wider than the creature.
            t.add_box((0.0, 0.5 * level, z + 0.5 * tread), (3.0 * W + 2.0 * D, level, tread), untraversable=False)
            z += tread
        return Section(name, t, start, end, radius=radius, path_m=P, extra={"tread_m": tread})
    if name == "corridor":
        t = Terrain.flat(max(size_x, size_z))
        C = 2.2 * W
        turn_z = 0.2 * P
        far_x = -0.5 * P
        h, th = 2.0 * D, 0.2 * D
        south = z_start - s.length - D
        # Northbound leg: its east (+X, the creature's left) and west walls.
        t.add_box((0.5 * C + 0.5 * th, 0.5 * h, 0.5 * (south + turn_z + 0.5 * C)),
                  (th, h, turn_z + 0.5 * C - south + th))
        t.add_box((-0.5 * C - 0.5 * th, 0.5 * h, 0.5 * (south + turn_z - 0.5 * C)),
                  (th, h, turn_z - 0.5 * C - south))
        # Westbound leg after a right turn: north and south walls.
        t.add_box((0.5 * (0.5 * C + far_x - D), 0.5 * h, turn_z + 0.5 * C + 0.5 * th),
                  (0.5 * C - far_x + D + th, h, th))
        t.add_box((0.5 * (-0.5 * C + far_x - D), 0.5 * h, turn_z - 0.5 * C - 0.5 * th),
                  (-0.5 * C - far_x + D, h, th))
        way = np.array([[0.0, turn_z], [far_x, turn_z]])
        return Section(name, t, start, way, radius=radius, path_m=(turn_z - z_start) + abs(far_x),
                       extra={"width_m": C})
    if name == "gap":
        t = Terrain.flat(max(size_x, size_z))
        G = 1.3 * W
        h, th = 2.0 * D, 0.2 * D
        outer = 0.5 * max(size_x, size_z)
        for sign in (1.0, -1.0):
            t.add_box((sign * 0.5 * (0.5 * G + outer), 0.5 * h, 0.0), (outer - 0.5 * G, h, th))
        return Section(name, t, start, end, radius=radius, path_m=P, extra={"width_m": G})
    # cliff: a plateau south of edge_z, a drop of 3 D beyond it.
    edge = 0.0
    cell = D / 16.0

    def plateau(x, z):
        return np.where(z > edge, -3.0 * D, 0.0) + 0.0 * x

    t = _grid(size_x, size_z, cell, plateau)
    along = 3.0 * D
    stand = edge - s.awareness - 0.25 * D
    way = np.array([[0.0, edge + 2.0 * D], [along, stand]])
    return Section(name, t, start, way, give_up_s=GIVE_UP_S, radius=radius, edge_z=edge,
                   path_m=(stand - z_start) + along, extra={"stand_z": stand})


def run_section(
    creature: str | CreatureSpec, name: str, seed: int = 0, dt: float = 1.0 / 60.0, params: dict | None = None
) -> dict:
    """Autopilot ``creature`` through section ``name``; the result row (see :data:`RESULT_KEYS`).

    ``params``: keywords for ``Simulation.set_params`` applied right after spawning
    (e.g. :data:`ecs_loco.creatures.THESIS_RULES`).
    """
    spec = reference_creature(creature) if isinstance(creature, str) else creature.validated()
    sec = build_section(name, spec, seed)
    sim = Simulation(sec.terrain, dt=dt, seed=seed)
    try:
        x, z, heading = sec.start
        body = sim.spawn(spec, x=x, z=z, heading_deg=heading)
        if params:
            sim.set_params(body, **params)
        sim.autopilot(body, sec.waypoints, radius=sec.radius, give_up_seconds=sec.give_up_s)
        p = sim.params(body)
        speed = p["movement_speed"] / max(p["body_weight"], 0.1)
        limit = 3.0 * sec.path_m / max(speed, 1e-6) + 5.0
        ticks = math.ceil(limit / dt)
        finished = False
        went_over = False
        closest_edge = math.inf
        done_tick = ticks
        t = 0
        while t < ticks:
            sim.step(CHECK_TICKS)
            t += CHECK_TICKS
            if sec.edge_z is not None:
                head_z = float(sim.pose(body).body_position[2])
                went_over |= head_z > sec.edge_z
                closest_edge = min(closest_edge, sec.edge_z - head_z)
            state = sim.autopilot_state(body)
            if state["done"]:
                done_tick = t
                # The last waypoint must have been reached, not given up.
                finished = state["skipped"] <= (1 if sec.edge_z is not None else 0)
                break
        if sec.edge_z is not None:
            # Stopping at the edge means coming within the awareness radius and a leg of it.
            finished &= not went_over and closest_edge < Size.of(spec).awareness + 1.0 * Size.of(spec).reach
        row = {
            "creature": spec.name,
            "section": name,
            "finished": bool(finished),
            "seconds": round(done_tick * dt, 3),
        }
        m = sim.metrics(body)
        row.update({k: m[k] for k in METRIC_KEYS})
        row["reach_m"] = Size.of(spec).reach
        if sec.edge_z is not None:
            row["closest_to_edge_m"] = closest_edge
        return row
    finally:
        sim.close()


RESULT_KEYS = ("creature", "section", "finished", "seconds", *METRIC_KEYS)


def run_course(
    creatures: Iterable[str | CreatureSpec] | None = None,
    sections: Iterable[str] | None = None,
    seed: int = 0,
    progress: Callable[[int, int, str, str], None] | None = None,
    params: dict | None = None,
) -> list[dict]:
    """Every creature through every section, in order; ``progress(done, total, creature, section)`` before each."""
    creatures = list(creatures or REFERENCE_CREATURES)
    sections = list(sections or SECTIONS)
    for c in creatures:
        if not isinstance(c, CreatureSpec) and c not in REFERENCE_CREATURES:
            raise ValueError(f"unknown creature {c!r}; reference creatures: {', '.join(REFERENCE_CREATURES)}")
    for s in sections:
        if s not in SECTIONS:
            raise ValueError(f"unknown section {s!r}; sections: {', '.join(SECTIONS)}")
    total = len(creatures) * len(sections)
    rows = []
    for c in creatures:
        for s in sections:
            if progress is not None:
                progress(len(rows), total, c if isinstance(c, str) else c.name, s)
            rows.append(run_section(c, s, seed=seed, params=params))
    return rows
