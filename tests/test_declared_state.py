"""Declared state: the world refuses undeclared fields, and every system's reads/writes say what it touches.

A recording :class:`LocomotionWorld` (a subclass: every attribute it hands out
and every column of its packed tables logs who asked) walks the reference
creatures through a mix of intents, terrains and switches in a real esper
world; each system's ``run`` is wrapped so what it touches is logged under its
name. Reads are attribute reads (of world fields, tuning sections and table
columns); writes are assignments to world fields and columns whose contents a
system's run changed. A system may touch only what its ``reads``/``writes``
declare (writing only what ``writes`` does), and everything it declares must be
touched somewhere in the run (so the lists stay true, not padded).

Fields fixed between repacks (:data:`LocomotionWorld.STRUCTURAL`: configuration
and the packed index arrays) may be read without being declared.
"""

from __future__ import annotations

import re
from dataclasses import replace

import esper
import numpy as np
import pytest

import ecs_loco.sim_base
from ecs_loco import Simulation, Terrain, reference_creature
from ecs_loco.components import Body
from ecs_loco.core.mesh.shapes import box_mesh
from ecs_loco.systems import SYSTEM_ORDER, LocomotionWorld
from ecs_loco.systems.autopilot import AutopilotSystem
from ecs_loco.systems.climbing import ClimbHold, Climbing
from ecs_loco.systems.packing import ANIMATED_COMPONENTS, BODY_COMPONENTS, LIMB_COMPONENTS
from ecs_loco.systems.tuning import Tuning
from tests.mesh_scenes import square_floor

CREATURES = ("spider", "mech_spider", "alien_crab", "centipede")
#: Intents walked in turn, a few dozen ticks each.
PHASES = (
    {"forward": 1.0},
    {"forward": 1.0, "sprint": True},
    {"forward": 0.6, "turn": 1.0},
    {"forward": 0.3, "turn": -1.0},
    {"strafe": 1.0},
    {"forward": -0.7, "strafe": 0.7},
    {},
    {"turn": 1.0},
    {"forward": 0.3},  # a slow walk: the quadrupeds crawl
)
TICKS_PER_PHASE = 30
#: Every system a run touches: the tick's systems, the optional autopilot and the climb path (on meshes).
SYSTEMS = (*SYSTEM_ORDER, AutopilotSystem, ClimbHold, Climbing)
#: Ticks of the run on meshes: the spider reaches the wall, climbs it and steps on it.
MESH_TICKS = 150
#: What a reads/writes entry looks like: ``Component.field`` (``a/b/c`` for several, ``*`` for all),
#: ``LocomotionWorld.field`` or ``LocomotionWorld.tuning.section``, then optional words in parentheses.
ENTRY = re.compile(r"^(?P<owner>[A-Z]\w*)\.(?P<fields>\*|\w+(/\w+)*|tuning\.\w+)(\s+\(.*\))?$")
_PUBLIC = frozenset(f for f in LocomotionWorld.FIELDS if not f.startswith("_"))
#: Owners whose fields the recording sees (a system's own packed tables, as the autopilot's, it does not).
_LOGGED = {"LocomotionWorld"} | {c.__name__ for c in (*BODY_COMPONENTS, *LIMB_COMPONENTS, *ANIMATED_COMPONENTS)}


class _Log:
    """What the systems touched: ``reads[system]``, ``writes[system]`` sets of ``Owner.field``."""

    def __init__(self) -> None:
        self.current: str | None = None
        self.reads: dict[str, set[str]] = {}
        self.writes: dict[str, set[str]] = {}

    def read(self, name: str) -> None:
        if self.current is not None:
            self.reads.setdefault(self.current, set()).add(name)

    def wrote(self, name: str) -> None:
        if self.current is not None:
            self.writes.setdefault(self.current, set()).add(name)


LOG = _Log()


class _Columns:
    """A packed table that logs each column read as ``Component.field`` (all of them, ``Component.*``, for its
    ``columns`` dict)."""

    __slots__ = ("_table", "_owner")

    def __init__(self, table, owner: str) -> None:
        self._table, self._owner = table, owner

    def __getattr__(self, name: str):
        value = getattr(self._table, name)
        if name in self._table.columns:
            LOG.read(f"{self._owner}.{name}")
        elif name == "columns":  # the whole table handed out (kept and put back): every column read
            LOG.read(f"{self._owner}.*")
        return value


class _Tables:
    """The ``body``/``limb``/``animated`` dict of a world, handing out logging tables."""

    __slots__ = ("_tables",)

    def __init__(self, tables: dict) -> None:
        self._tables = tables

    def __getitem__(self, cls):
        return _Columns(self._tables[cls], cls.__name__)

    def __iter__(self):
        return iter(self._tables)

    def __len__(self) -> int:
        return len(self._tables)

    def __contains__(self, cls) -> bool:
        return cls in self._tables

    def items(self):
        return ((c, self[c]) for c in self._tables)

    def values(self):
        return (self[c] for c in self._tables)


class _Sections:
    """``LocomotionWorld.tuning`` that logs each section read as ``LocomotionWorld.tuning.section``."""

    __slots__ = ("_tuning",)

    def __init__(self, tuning: Tuning) -> None:
        self._tuning = tuning

    def __getattr__(self, name: str):
        LOG.read(f"LocomotionWorld.tuning.{name}")
        return getattr(self._tuning, name)



class RecordingWorld(LocomotionWorld):
    """A LocomotionWorld that logs the fields the current system reads and assigns."""

    def __getattribute__(self, name: str):
        value = object.__getattribute__(self, name)
        if LOG.current is None:
            return value
        if name not in _PUBLIC:
            return value
        if name in ("body", "limb", "animated"):
            return _Tables(value)
        if name == "tuning":
            return _Sections(value)
        if name not in LocomotionWorld.STRUCTURAL:
            LOG.read(f"LocomotionWorld.{name}")
        return value

    def __setattr__(self, name: str, value) -> None:
        super().__setattr__(name, value)
        if name in _PUBLIC:
            LOG.wrote(f"LocomotionWorld.{name}")

    def support_margin_stale(self) -> None:
        super().support_margin_stale()
        LOG.wrote("LocomotionWorld.support_margin")


def _state(w: LocomotionWorld) -> dict[str, np.ndarray]:
    """Copies of every column and every array-valued world field that may change in a tick."""
    out = {}
    for group in ("body", "limb", "animated"):
        for cls, table in object.__getattribute__(w, group).items():
            for name, col in table.columns.items():
                out[f"{cls.__name__}.{name}"] = col.copy()
    for g, group in enumerate(object.__getattribute__(w, "clip_groups")):
        out[f"KeyframeAnimation.pose/{g}"] = group.pose.copy()
    for name in sorted(_PUBLIC - LocomotionWorld.STRUCTURAL):
        value = None if name == "support_margin" else getattr(w, name, None)
        if isinstance(value, np.ndarray):
            out[f"LocomotionWorld.{name}"] = value.copy()
    return out


def _changed(before: dict, after: dict) -> set[str]:
    def same(a, b):
        return a.shape == b.shape and np.array_equal(a, b, equal_nan=a.dtype.kind == "f")

    return {k.split("/")[0] for k, v in after.items() if k not in before or not same(v, before[k])}


def _wrap(system) -> None:
    name = type(system).__name__
    original = system.run

    def run(w, _original=original):
        before = _state(w)
        LOG.current = name
        try:
            _original(w)
        finally:
            LOG.current = None
        for k in _changed(before, _state(w)):
            LOG.writes.setdefault(name, set()).add(k)

    system.run = run


def _declared(entries: tuple[str, ...], label: str) -> set[str]:
    """``Owner.field`` names of ``entries`` (``Comp.*`` stays a wildcard); malformed entries fail the test."""
    out = set()
    for e in entries:
        m = ENTRY.match(e)
        assert m, f"{label} entry {e!r} is not 'Component.field' or 'LocomotionWorld.field' (with optional notes)"
        owner, fields = m["owner"], m["fields"]
        if fields.startswith("tuning.") or fields == "*":
            out.add(f"{owner}.{fields}")
        else:
            out.update(f"{owner}.{f}" for f in fields.split("/"))
    return out


def _covered(name: str, declared: set[str]) -> bool:
    return name in declared or f"{name.split('.')[0]}.*" in declared


def _run_world(terrain: Terrain, seed: int) -> None:
    sim = Simulation(terrain, dt=1.0 / 60.0, seed=seed)
    crab = reference_creature("alien_crab")
    fabrik_crab = replace(crab, name="fabrik_crab", limbs=tuple(replace(limb, solver="fabrik") for limb in crab.limbs))
    specs = (*CREATURES, fabrik_crab)
    bodies = [sim.spawn(c, x=-8.0 + 4.0 * i, z=-6.0, heading_deg=10.0 * i) for i, c in enumerate(specs)]
    sim.spawn_animated("spider", x=8.0, z=8.0)
    sim.autopilot(bodies[0], [(0.0, 6.0), (-4.0, -4.0)], give_up_seconds=2.0)
    sim.step()  # the first tick packs the world; record from the next one
    with sim.esper_world():
        systems = [esper.get_processor(cls) for cls in SYSTEMS]
    for s in systems:
        if s is not None:
            _wrap(s)
    w = sim.world
    w.body[Body].adaptive_steps[:] = True  # Movement slows for poor footholds ahead
    for k, intent in enumerate(PHASES):
        for b in bodies[1:]:
            sim.drive(b, **intent)
        if k == 3:
            # The solver switches change between ticks: IK re-derives what each limb reaches.
            P = w.body[Body]
            P.multi_joint_ik[:] = ~P.multi_joint_ik
            P.joint_limits[:] = ~P.joint_limits
            P.realign_mid_step[::2] = False  # the thesis's tilt rule on every other body
        if k == 5:
            sim.push(bodies[2], 0.05, 0.0)
        for _ in range(TICKS_PER_PHASE):
            sim.step()
            _ = sim.world.support_margin  # a reader between ticks: Gait's margin is measured on demand
    sim.close()


def _run_mesh_world() -> None:
    """A spider driven at a climbable wall and a crab beside it, on a floor of triangles: the climb path runs."""
    ground = square_floor(10.0, climbable=False)
    ground.add_mesh(*box_mesh(np.array([0.0, 1.5, 2.0]), np.array([8.0, 3.0, 2.0]), 0.0), climbable=True)
    sim = Simulation(ground, dt=1.0 / 60.0, seed=3)
    bodies = [sim.spawn("spider", x=0.0, z=-1.8), sim.spawn("alien_crab", x=-3.0, z=-1.0)]
    sim.step()
    with sim.esper_world():
        systems = [esper.get_processor(cls) for cls in SYSTEMS]
    for s in systems:
        if s is not None:
            _wrap(s)
    for b in bodies:
        sim.drive(b, forward=1.0)
    for t in range(MESH_TICKS):
        if t == MESH_TICKS // 2:
            sim.drive(bodies[0], forward=1.0, turn=0.5)
        sim.step()
    assert sim.world.climb is not None and sim.world.climb.climbing.any()  # the run covers the climb path
    sim.close()


@pytest.fixture(scope="module")
def touched():
    LOG.reads.clear()
    LOG.writes.clear()
    patch = pytest.MonkeyPatch()
    patch.setattr(ecs_loco.sim_base, "LocomotionWorld", RecordingWorld)  # where Simulation builds its world
    try:
        flat = Terrain.flat(40.0)
        flat.add_box((1.5, 0.2, 4.0), (1.0, 0.4, 1.0), untraversable=False)
        flat.add_box((-3.0, 1.0, 4.0), (2.0, 2.0, 0.4), untraversable=True)
        flat.add_sphere((0.5, -0.2, 2.5), 0.6)
        flat.add_box((0.0, 0.3, -4.0), (24.0, 0.6, 0.8), untraversable=False)  # a ledge: poor footholds ahead
        _run_world(flat, seed=1)
        _run_world(Terrain.hills(40.0, amplitude=1.2, wavelength=9.0, seed=5), seed=2)
        _run_mesh_world()
    finally:
        patch.undo()
    return LOG


def test_the_world_refuses_an_attribute_it_does_not_declare():
    w = LocomotionWorld(Terrain.flat(4.0))
    with pytest.raises(AttributeError, match="no field 'shift_gaol'"):
        w.shift_gaol = None
    w.shift_goal = np.zeros((0, 2))  # declared: fine
    assert w.support_dirty is False and w.shift_goal.shape == (0, 2)


def test_every_declared_field_is_initialised_on_a_fresh_world():
    w = LocomotionWorld(Terrain.flat(4.0))
    missing = [f for f in sorted(LocomotionWorld.FIELDS) if not f.startswith("_") and not hasattr(w, f)]
    assert missing == []


def test_structural_fields_are_declared_fields():
    assert LocomotionWorld.STRUCTURAL <= LocomotionWorld.FIELDS


@pytest.mark.parametrize("cls", SYSTEMS, ids=lambda c: c.__name__)
def test_a_system_touches_only_what_its_reads_and_writes_declare(cls, touched):
    reads = _declared(cls.reads, f"{cls.__name__}.reads")
    writes = _declared(cls.writes, f"{cls.__name__}.writes")
    got_reads = touched.reads.get(cls.__name__, set())
    got_writes = touched.writes.get(cls.__name__, set())
    undeclared_writes = sorted(n for n in got_writes if not _covered(n, writes))
    undeclared_reads = sorted(n for n in got_reads if not _covered(n, reads | writes))
    assert undeclared_writes == [], f"{cls.__name__} writes fields its `writes` does not name"
    assert undeclared_reads == [], f"{cls.__name__} reads fields its `reads`/`writes` do not name: {undeclared_reads}"


@pytest.mark.parametrize("cls", SYSTEMS, ids=lambda c: c.__name__)
def test_everything_a_system_declares_it_touches(cls, touched):
    got = touched.reads.get(cls.__name__, set()) | touched.writes.get(cls.__name__, set())
    owners = {n.split(".")[0] for n in got}
    declared = _declared(cls.reads, "reads") | _declared(cls.writes, "writes")
    # A wildcard is touched when any field of its component is; components of a system's own
    # (Autopilot) are not packed in the world, so they are not logged.
    stale = sorted(
        d for d in declared
        if d not in got and not (d.endswith(".*") and d.split(".")[0] in owners) and d.split(".")[0] in _LOGGED
    )
    assert stale == [], f"{cls.__name__} declares fields it never touched in the run"
