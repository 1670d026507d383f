"""The ground protocol (ecs_loco.Ground): what it holds, who implements it, who is refused.

A game's own ground is stood in for by a class that answers exactly the
protocol's questions by delegating to a private Terrain, without deriving from
it: a walk on it must be the walk on the Terrain, bit for bit.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from ecs_loco import Ground, Simulation, Terrain
from ecs_loco.core.ground import GROUND_MEMBERS, missing_members
from ecs_loco.systems.resources import LocomotionWorld

ROOT = Path(__file__).resolve().parents[1]
TICKS = 180  # three seconds at the default 1/60 s


class OwnGround:
    """A ground that is not a Terrain: only the protocol's methods, each handed to a private Terrain."""

    __slots__ = ("_inner",)

    def __init__(self, inner: Terrain) -> None:
        self._inner = inner

    def footprint(self):
        return self._inner.footprint()

    def height_at(self, x, z, *, below=None):
        return self._inner.height_at(x, z, below=below)

    def normal_at(self, x, z, *, below=None):
        return self._inner.normal_at(x, z, below=below)

    def ground_at(self, x, z, *, below=None):
        return self._inner.ground_at(x, z, below=below)

    def ground_and_field(self, x, z, *, below=None):
        return self._inner.ground_and_field(x, z, below=below)

    def ground_range_bound(self, xmin, xmax, zmin, zmax):
        return self._inner.ground_range_bound(xmin, xmax, zmin, zmax)

    def obstacles_meeting(self, xmin, xmax, zmin, zmax):
        return self._inner.obstacles_meeting(xmin, xmax, zmin, zmax)

    def can_block(self):
        return self._inner.can_block()

    def segment_blocked(self, a, b):
        return self._inner.segment_blocked(a, b)


def _level() -> Terrain:
    """Hills with every kind of obstacle in the walkers' way: a wall, a trunk, a block to climb, rocks."""
    t = Terrain.hills(40.0, amplitude=0.6, wavelength=9.0, seed=2)
    t.add_box((0.0, 0.4, 3.0), (3.0, 1.2, 0.3), yaw_deg=15.0, untraversable=True)
    t.add_sphere((-2.5, 0.0, 2.0), 0.5, untraversable=True)
    t.add_box((2.0, 0.1, 1.5), (1.2, 0.5, 1.2), untraversable=False)
    t.add_sphere((-1.0, -0.3, 4.5), 0.7)
    t.add_sphere((1.0, -0.2, 5.5), 0.5)
    return t


def _walk(ground) -> list[np.ndarray]:
    """Every drawn-pose array of a spider and a centipede after every tick of a walk into the obstacles."""
    sim = Simulation(ground, seed=4)
    spider = sim.spawn("spider", x=0.5, z=-0.5)
    centipede = sim.spawn("centipede", x=-2.0, z=-1.0, heading_deg=10.0)
    sim.drive(spider, forward=1.0, turn=0.15)
    sim.drive(centipede, forward=1.0, strafe=0.2)
    out = []
    for tick in range(TICKS):
        if tick == TICKS // 2:
            sim.teleport(spider, x=1.0, z=2.2, height=0.1)
        sim.step()
        for body in (spider, centipede):
            p = sim.pose(body)
            out += [p.body_position, p.body_rotation, p.tips, p.targets, p.planted, *p.joints]
    for body in (spider, centipede):
        out.append(np.array(list(sim.metrics(body).values())))
    sim.close()
    return out


def test_terrain_implements_every_member_of_the_ground_protocol():
    t = Terrain.flat(10.0)
    assert isinstance(t, Ground)
    assert missing_members(t) == []
    assert len(GROUND_MEMBERS) == 9


def test_the_protocol_declares_its_members_as_documented_methods():
    for name in GROUND_MEMBERS:
        member = vars(Ground)[name]
        assert callable(member), name
        assert member.__doc__ and len(member.__doc__.split()) >= 8, name


def test_a_game_ground_that_only_implements_the_protocol_walks_exactly_as_the_terrain():
    own = OwnGround(_level())
    assert isinstance(own, Ground) and not isinstance(own, Terrain)
    assert {n for n in vars(OwnGround) if not n.startswith("_")} == set(GROUND_MEMBERS)
    got = _walk(own)
    want = _walk(_level())
    assert len(got) == len(want)
    assert all(np.array_equal(a, b) for a, b in zip(got, want))
    # The walk met the obstacles: something was blocked along the way.
    assert own.can_block() and bool(own.segment_blocked((0.0, 0.4, 2.0), (0.0, 0.4, 4.0)))


class _Lacks(OwnGround):
    __slots__ = ()
    segment_blocked = None  # type: ignore[assignment]


class _FootprintIsATuple(OwnGround):
    __slots__ = ()
    footprint = (0.0, 1.0, 0.0, 1.0)  # type: ignore[assignment]


@pytest.mark.parametrize("make", [Simulation, LocomotionWorld])
def test_an_object_missing_a_member_is_refused_with_a_message_naming_the_member(make):
    with pytest.raises(TypeError, match=r"terrain must implement ecs_loco.Ground.*_Lacks lacks segment_blocked\(\)"):
        make(_Lacks(Terrain.flat(10.0)))
    with pytest.raises(TypeError, match=r"lacks footprint\(\)$"):
        make(_FootprintIsATuple(Terrain.flat(10.0)))
    with pytest.raises(TypeError, match=r"terrain must implement ecs_loco.Ground.*str lacks footprint\(\), height_at\(\)"):
        make("flat")


#: What a ground of meshes answers beyond the protocol (``ecs_loco.MeshGround``).
CAST_CAPABILITIES = {"raycast", "spherecast", "nearest_surface"}
#: Optional members a ground may answer faster than the protocol's questions (asked only after a check).
SCREEN_CAPABILITIES = {"circles_to_probe", "bare_heightfield"}


def _scanned_sources() -> list[Path]:
    """The systems, the components and the facade: every module that uses a ground without owning one.

    The save codec of grounds (``codecs_ground.py``) owns Terrain's saved form, so it reads a Terrain's data;
    so does the mesh ground's conversion of a Terrain into triangles (``core/mesh/ground.py``).
    """
    own = {"terrain.py", "heightfield.py", "heightfield_shapes.py", "obstacles.py", "obstacle_grid.py",
           "ground.py", "ground_args.py"}
    files = [*(ROOT / "systems").rglob("*.py"), *(ROOT / "components").rglob("*.py")]
    files += [p for p in (ROOT / "ecs_loco").rglob("*.py")
              if not (p.parent.name == "core" and p.name in own)
              and p.relative_to(ROOT).as_posix() not in ("ecs_loco/core/compiled/terrain.py",
                                                       "ecs_loco/codecs_ground.py", "ecs_loco/core/mesh/ground.py")]
    return sorted(files)


def test_the_systems_and_the_facade_ask_the_ground_only_the_protocol_s_questions():
    asked: dict[str, set[str]] = {}
    for path in _scanned_sources():
        text = path.read_text()
        for name in re.findall(r"\bterrain\.(\w+)", text):  # lower case: the ground object, not the class
            asked.setdefault(name, set()).add(path.relative_to(ROOT).as_posix())
        assert not re.search(r"isinstance\([^)]*\bTerrain\b", text), f"{path} special-cases Terrain"
    assert {"ground_at", "segment_blocked", "can_block"} <= set(asked)  # the scan sees the systems' questions
    # ... and the climb path's casts, asked of the world's ground by name.
    assert {"systems/climbing.py", "systems/climb_steps.py"} <= asked.get("raycast", set())
    assert "systems/climbing.py" in asked.get("spherecast", set())
    # Ray and sphere casts and the nearest-face query are optional capabilities of mesh grounds: a module may
    # ask them only where it checks first that the ground answers them.
    # Besides its own check, a module may rely on one of the rules that check for a whole path: ray casts'
    # (``ecs_loco.systems.walls.casts_rays``) and the climb path's (``systems.climb_hold.climbs_on``, which every
    # body ``Climbing`` moves has passed), provided the rule really checks the capability.
    hold = (ROOT / "systems" / "climb_hold.py").read_text()
    assert 'callable(getattr(ground, "spherecast", None))' in hold and "casts_rays(ground)" in hold
    climb_rule = r"from ecs_loco\.systems\.climb_hold import [^\n]*\bclimbs_on\b"
    rules = {"raycast": (r"\bcasts_rays\(", climb_rule), "spherecast": (climb_rule,)}
    for name in (CAST_CAPABILITIES | SCREEN_CAPABILITIES) & set(asked):
        for where in asked[name]:
            text = (ROOT / where).read_text()
            assert re.search(rf"getattr\([\w.]+, \"{name}\"", text) \
                or any(re.search(rule, text) for rule in rules.get(name, ())), \
                f"{where} casts {name} without checking that the ground answers it"
    beyond = {name: sorted(where) for name, where in asked.items()
              if name not in GROUND_MEMBERS and name not in CAST_CAPABILITIES | SCREEN_CAPABILITIES}
    assert beyond == {}
