"""The optional Separation system: a crowd's bodies keep apart, found on a grid, by bending the intent."""

from __future__ import annotations

import esper
import numpy as np
import pytest

from ecs_loco import Terrain, reference_creature
from ecs_loco.components import MovementIntent, Transform
from ecs_loco.setup import spawn_creature
from ecs_loco.systems import install
from ecs_loco.systems.arc_limit import ArcLimit
from ecs_loco.systems.movement import Movement
from ecs_loco.systems.order import PRIORITY, SEPARATION_PRIORITY
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.separation import Separation, SeparationTuning, neighbour_pairs


def test_neighbour_pairs_on_the_grid_are_every_overlapping_pair_of_a_brute_force_search():
    rng = np.random.default_rng(7)
    xz = rng.uniform(-20.0, 20.0, (300, 2))
    radius = rng.uniform(0.2, 1.5, 300)
    i, j = neighbour_pairs(xz, radius)
    d = np.linalg.norm(xz[:, None] - xz[None], axis=-1)
    want = {(a, b) for a, b in zip(*np.nonzero(d < radius[:, None] + radius[None])) if a < b}
    assert set(zip(i.tolist(), j.tolist())) == want and len(i) == len(want) > 20


def test_separation_runs_after_this_ticks_intent_and_before_movement_reads_it():
    assert PRIORITY[ArcLimit] > SEPARATION_PRIORITY > PRIORITY[Movement]
    with pytest.raises(TypeError, match="SeparationTuning"):
        Separation(LocomotionWorld(Terrain.flat(10.0)), tuning={"margin": 1.0})


def _head_on(separate: bool) -> tuple[float, float, list[tuple[float, float]]]:
    """Two spiders walking straight at each other: the closest their bodies came, and the sum of their discs."""
    previous = esper.current_world
    esper.switch_world("separation-test")
    try:
        world = LocomotionWorld(Terrain.flat(60.0))
        install(world)
        if separate:
            esper.add_processor(Separation(world), priority=SEPARATION_PRIORITY)
        spec = reference_creature("spider")
        a = spawn_creature(spec, world.terrain, 0.1, -4.0)
        b = spawn_creature(spec, world.terrain, -0.1, 4.0, heading_deg=180.0)
        for made in (a, b):
            esper.component_for_entity(made.head, MovementIntent).forward = 1.0
        closest = np.inf
        asked = []
        for _ in range(60 * 6):
            esper.process()
            p = world.body[Transform].position
            closest = min(closest, float(np.hypot(*(p[0, [0, 2]] - p[1, [0, 2]]))))
            intent = esper.component_for_entity(a.head, MovementIntent)
            asked.append((intent.forward, intent.strafe))
        discs = 2.0 * float(world.footprint[0]) * (1.0 + SeparationTuning().margin)
        return closest, discs, asked
    finally:
        esper.switch_world(previous)
        esper.delete_world("separation-test")


@pytest.mark.slow
def test_two_creatures_walking_head_on_pass_each_other_apart_and_their_intent_returns_when_clear():
    through, discs, _ = _head_on(False)
    apart, _, asked = _head_on(True)
    assert through < 0.3 * discs  # without it their bodies walk through each other
    assert apart > 0.5 * discs  # measured: 0.59 of the discs' touching distance at the closest
    bent = [k for k, (f, s) in enumerate(asked) if (f, s) != (1.0, 0.0)]
    assert bent and bent[-1] < len(asked) - 1  # bent while close, and back to what was asked once clear
    assert asked[-1] == (1.0, 0.0)
