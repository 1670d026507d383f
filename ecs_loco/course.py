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

Every section above also runs on its triangle copy
(``ground="mesh"``: :meth:`ecs_loco.MeshGround.from_terrain`), to compare the
two grounds. The sections of :data:`MESH_SECTIONS` (a bridge, a moving
platform, a tunnel, a wall and a ceiling) exist on meshes only; see
:mod:`ecs_loco.course_meshes`. At the wall and the ceiling the creature is
driven straight ahead (no autopilot: its waypoints would be on the wall) and
the row records what happened (``outcome``, see :func:`climb_outcome`) next to
what is expected of a creature that does or does not climb (``expected``);
``as_expected`` says whether they agree (elsewhere it is ``finished``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field

import numpy as np

from ecs_loco.components.limb import mid_index
from ecs_loco.core.terrain import Terrain
from ecs_loco.course_meshes import CLIMB_SECTIONS, EXPECTED, MESH_SECTIONS, MeshPlan, mesh_plan
from ecs_loco.creatures import REFERENCE_CREATURES, CreatureSpec, reference_creature
from ecs_loco.levels import MeshGround
from ecs_loco.metrics import METRIC_KEYS
from ecs_loco.simulation import Simulation

SECTIONS = ("flat", "hills", "slope15", "slope30", "rocks", "steps", "corridor", "gap", "cliff")
#: Every section: the heightfield ones (which also run on their triangle copies), then the mesh ones.
ALL_SECTIONS = SECTIONS + MESH_SECTIONS
#: What a section can be run on: the heightfield (``Terrain``) or its triangle copy (``MeshGround``).
GROUNDS = ("terrain", "mesh")

#: Length of a section's walk in leg reaches.
LENGTH_D = 6.0
#: Seconds without coming closer after which the autopilot gives up a waypoint (the cliff's first).
GIVE_UP_S = 1.5
#: Ticks between checks for the finish (0.1 s at 60 Hz).
CHECK_TICKS = 6
#: A body that rose more than this many leg reaches over the floor at a climbing section climbed (the
#: steps' tallest riser is 0.3).
STEP_RISE_D = 0.5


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
    """One section built for one creature: ground, start, waypoints and how it is judged.

    ``terrain`` is the heightfield (None for a mesh section); ``ground`` what
    the creature walks on (the terrain, its triangle copy, or the section's
    meshes); ``plan`` the mesh section's driving and judging (None otherwise).
    """

    name: str
    terrain: Terrain | None
    start: tuple[float, float, float]
    waypoints: np.ndarray
    give_up_s: float = 0.0
    radius: float = 0.5
    #: The head must stay south of this z (the cliff edge); None: no limit.
    edge_z: float | None = None
    path_m: float = 0.0
    extra: dict = field(default_factory=dict)
    ground: Terrain | MeshGround | None = None
    plan: MeshPlan | None = None


def _grid(size_x: float, size_z: float, cell: float, height: Callable[[np.ndarray, np.ndarray], np.ndarray]):
    nx, nz = math.ceil(size_x / cell) + 1, math.ceil(size_z / cell) + 1
    x0, z0 = -0.5 * (nx - 1) * cell, -0.5 * (nz - 1) * cell
    x = x0 + np.arange(nx) * cell
    z = z0 + np.arange(nz) * cell
    return Terrain.from_heights(height(x[None, :], z[:, None]) * np.ones((nz, nx)), cell, origin=(x0, z0))


def _check_ground(ground: str) -> str:
    if ground not in GROUNDS:
        raise ValueError(f"ground must be one of {', '.join(map(repr, GROUNDS))}, got {ground!r}")
    return ground


def build_section(name: str, spec: CreatureSpec, seed: int = 0, ground: str = "terrain") -> Section:
    """The section ``name`` sized for ``spec`` (see the module docstring).

    ``ground="mesh"`` puts a heightfield section's terrain into triangles
    (:meth:`ecs_loco.MeshGround.from_terrain`) as its ``ground``; a mesh
    section is on meshes either way. ValueError for an unknown name or ground.
    """
    _check_ground(ground)
    if name not in ALL_SECTIONS:
        raise ValueError(f"unknown section {name!r}; sections: {', '.join(ALL_SECTIONS)}")
    if name in MESH_SECTIONS:
        return _mesh_section(name, spec)
    sec = _terrain_section(name, spec, seed)
    sec.ground = MeshGround.from_terrain(sec.terrain) if ground == "mesh" else sec.terrain
    return sec


def _margin(s: Size) -> float:
    return 2.0 * s.awareness + s.span + s.reach


def _mesh_section(name: str, spec: CreatureSpec) -> Section:
    s = Size.of(spec)
    P = LENGTH_D * s.reach
    plan = mesh_plan(name, s.reach, s.span, s.length, spec.ride_height, _margin(s) + s.length, P)
    way = plan.waypoints if plan.waypoints is not None else np.zeros((0, 2))
    return Section(name, None, plan.start, way, radius=0.3 * s.reach, path_m=plan.path_m, extra=dict(plan.extra or {}),
                   ground=plan.ground, plan=plan)


def _terrain_section(name: str, spec: CreatureSpec, seed: int) -> Section:
    s = Size.of(spec)
    D, W = s.reach, s.span
    P = LENGTH_D * D
    margin = _margin(s)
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


def climb_outcome(section: str, reached: bool, passed_wall: bool, top_m: float, step_m: float) -> str:
    """What happened at a climbing section (``wall`` or ``ceiling``), from what the judge saw.

    ``reached``: the goal was reached; ``passed_wall``: the head went north of
    the wall's face; ``top_m``: the body's greatest height over the floor
    (m); ``step_m``: the height a creature may
    rise by walking (the steps' tallest riser is below it). One of
    ``"over the wall"`` / ``"along the ceiling"`` (rose above ``step_m`` and
    reached the goal), ``"on the wall"`` (rose without reaching it),
    ``"through the wall"`` (went past the face without rising: a fault, even
    if the goal beyond was reached) and ``"stopped at the wall"``.
    """
    if top_m <= step_m:
        return "through the wall" if passed_wall else "stopped at the wall"
    if reached:
        return "over the wall" if section == "wall" else "along the ceiling"
    return "on the wall"


def run_section(
    creature: str | CreatureSpec, name: str, seed: int = 0, dt: float = 1.0 / 60.0, params: dict | None = None,
    ground: str = "terrain",
) -> dict:
    """Autopilot ``creature`` through section ``name``; the result row (see :data:`RESULT_KEYS`).

    ``params``: keywords for ``Simulation.set_params`` applied right after spawning
    (e.g. :data:`ecs_loco.creatures.THESIS_RULES`). ``ground``: ``"terrain"``
    or ``"mesh"`` (a heightfield section on its triangle copy; mesh sections
    are on meshes either way, and their rows say ``"mesh"``). ValueError for
    an unknown section or ground.
    """
    spec = reference_creature(creature) if isinstance(creature, str) else creature.validated()
    sec = build_section(name, spec, seed, ground=ground)
    sim = Simulation(sec.ground, dt=dt, seed=seed)
    try:
        x, z, heading = sec.start
        body = sim.spawn(spec, x=x, z=z, heading_deg=heading)
        if params:
            sim.set_params(body, **params)
        plan = sec.plan
        driven = plan is not None and plan.waypoints is None
        if driven:
            sim.drive(body, forward=1.0)
        else:
            sim.autopilot(body, sec.waypoints, radius=sec.radius, give_up_seconds=sec.give_up_s)
        p = sim.params(body)
        speed = p["movement_speed"] / max(p["body_weight"], 0.1)
        limit = 3.0 * sec.path_m / max(speed, 1e-6) + 5.0
        ticks = math.ceil(limit / dt)
        finished = False
        went_over = False
        closest_edge = math.inf
        done_tick = ticks
        passed_wall = False
        top = 0.0
        floor_y = float(sim.pose(body).body_position[1])
        t = 0
        while t < ticks:
            if plan is not None and plan.moving is not None:
                for _ in range(CHECK_TICKS):
                    t += 1
                    sec.ground.set_transform(plan.moving, plan.platform_matrix(t * dt))
                    sim.step()
            else:
                sim.step(CHECK_TICKS)
                t += CHECK_TICKS
            pose = sim.pose(body)
            head = pose.body_position
            if sec.edge_z is not None:
                head_z = float(head[2])
                went_over |= head_z > sec.edge_z
                closest_edge = min(closest_edge, sec.edge_z - head_z)
            if driven:
                top = max(top, float(head[1]) - floor_y)
                passed_wall |= plan.wall_z is not None and float(head[2]) > plan.wall_z
                axis, sign, value = plan.goal
                up = float(pose.body_rotation[1, 1])
                if sign * float(head[axis]) > sign * value and (plan.goal_up_sign == 0.0 or plan.goal_up_sign * up > 0):
                    done_tick = t
                    finished = True
                    break
                continue
            state = sim.autopilot_state(body)
            if state["done"]:
                done_tick = t
                # The last waypoint must have been reached, not given up.
                finished = state["skipped"] <= (1 if sec.edge_z is not None else 0)
                break
        size = Size.of(spec)
        if sec.edge_z is not None:
            # Stopping at the edge means coming within the awareness radius and a leg of it.
            finished &= not went_over and closest_edge < size.awareness + 1.0 * size.reach
        row = {
            "creature": spec.name,
            "section": name,
            "ground": "mesh" if plan is not None else ground,
            "finished": bool(finished),
            "seconds": round(done_tick * dt, 3),
        }
        m = sim.metrics(body)
        row.update({k: m[k] for k in METRIC_KEYS})
        row["reach_m"] = size.reach
        row["as_expected"] = bool(finished)
        if sec.edge_z is not None:
            row["closest_to_edge_m"] = closest_edge
        if name in CLIMB_SECTIONS:
            climb = p.get("climb")
            climb = None if climb is None else bool(climb)
            row["climb"] = climb
            row["top_m"] = top
            row["outcome"] = climb_outcome(name, finished, passed_wall, top, STEP_RISE_D * size.reach)
            row["expected"] = EXPECTED[name][climb]
            row["as_expected"] = row["outcome"] == row["expected"]
        return row
    finally:
        sim.close()


RESULT_KEYS = ("creature", "section", "ground", "finished", "seconds", *METRIC_KEYS, "as_expected")
#: Extra keys of a climbing section's row (see :func:`climb_outcome`).
CLIMB_KEYS = ("climb", "top_m", "outcome", "expected")


def run_course(
    creatures: Iterable[str | CreatureSpec] | None = None,
    sections: Iterable[str] | None = None,
    seed: int = 0,
    progress: Callable[[int, int, str, str], None] | None = None,
    params: dict | None = None,
    ground: str = "terrain",
) -> list[dict]:
    """Every creature through every section, in order; ``progress(done, total, creature, section)`` before each.

    ``sections`` defaults to the heightfield ones (:data:`SECTIONS`); any of
    :data:`ALL_SECTIONS` may be named. ``ground`` as for :func:`run_section`.
    """
    _check_ground(ground)
    creatures = list(creatures or REFERENCE_CREATURES)
    sections = list(sections or SECTIONS)
    for c in creatures:
        if not isinstance(c, CreatureSpec) and c not in REFERENCE_CREATURES:
            raise ValueError(f"unknown creature {c!r}; reference creatures: {', '.join(REFERENCE_CREATURES)}")
    for s in sections:
        if s not in ALL_SECTIONS:
            raise ValueError(f"unknown section {s!r}; sections: {', '.join(ALL_SECTIONS)}")
    total = len(creatures) * len(sections)
    rows = []
    for c in creatures:
        for s in sections:
            if progress is not None:
                progress(len(rows), total, c if isinstance(c, str) else c.name, s)
            rows.append(run_section(c, s, seed=seed, params=params, ground=ground))
    return rows
