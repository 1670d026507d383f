"""Stepping's lift ticks (:mod:`ecs_loco.systems.stepping.lift_pass`) against the numpy path: the same bits every tick.

Two worlds walk in lock step on the compiled kernels, one measuring the leg
clearance's candidate steps in the compiled pass and one on the numpy path,
and are compared after every tick (the feet and their steps, the queue's
waits, held fronts and blocking marks, the stride clocks, the bodies, the
lifts and landings): spiders on the hills and on their mesh copy, a
quadruped, a centipede, an imported rig whose legs have inner joints (two-bone
solved) and the same rig solved by FABRIK (which keeps the numpy path). Each
walk counts the entries the pass measured, so the new code is reached.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import ecs_loco
from ecs_loco.bench import crowd
from ecs_loco.components import Motion, TipConstraint, Transform
from ecs_loco.core import jit
from ecs_loco.core.terrain import Terrain
from ecs_loco.simulation import Simulation
from ecs_loco.systems.stepping import lift_pass
from tests import artist_rigs as art


def _state(w) -> list[bytes]:
    tc, T = w.limb[TipConstraint], w.body[Transform]
    columns = [tc.position, tc.planted, tc.progress, tc.duration, tc.lift_off, tc.destination, tc.arc_height,
               tc.arc_lean, tc.waiting, tc.held, tc.blocking, w.body[Motion].rhythm, T.position, T.rotation,
               w.lifted, w.landed, w.joints]
    goal = b"none" if w.shift_goal is None else np.asarray(w.shift_goal).tobytes()
    return [np.asarray(a).tobytes() for a in columns] + [goal]


class _Pair:
    """Two copies of one world, the second measuring candidate steps in the compiled pass; counts its entries."""

    def __init__(self, monkeypatch, make) -> None:
        self.entries = 0
        measure = lift_pass.measure

        def counting(*args):
            got = measure(*args)
            self.entries += len(got)
            return got

        monkeypatch.setattr(lift_pass, "measure", counting)
        self.monkeypatch = monkeypatch
        self.sims = [make() for _ in range(2)]
        self.lifts = 0

    def step(self, ticks: int) -> None:
        for _ in range(ticks):
            for on, sim in zip((False, True), self.sims):
                self.monkeypatch.setattr(lift_pass, "ENABLED", on)
                sim.step(1)
            w0, w1 = self.sims[0].world, self.sims[1].world
            assert _state(w0) == _state(w1)
            self.lifts += int(np.count_nonzero(w1.lifted))

    def close(self) -> None:
        for sim in self.sims:
            sim.close()


def _crowd(creature: str, n: int, mesh: bool = False):
    return lambda: crowd(n, 0, creature=creature, mesh=mesh)[0]


@pytest.mark.parametrize(("creature", "n", "mesh", "ticks"), [
    ("spider", 3, False, 90), ("spider", 2, True, 70), ("mech_spider", 1, False, 90), ("centipede", 1, False, 70)])
def test_a_walk_gives_the_same_bits_with_the_compiled_clearance_pass_and_without(monkeypatch, creature, n, mesh,
                                                                                 ticks):
    with jit.use(True):
        pair = _Pair(monkeypatch, _crowd(creature, n, mesh))
        pair.step(ticks)
        assert pair.lifts > 0 and pair.entries > 0
        pair.close()


def test_the_parallel_build_of_the_pass_gives_the_same_bits(monkeypatch):
    with jit.use(True):
        previous = jit.set_parallel_rows(1)  # every batch on the parallel build
        try:
            pair = _Pair(monkeypatch, _crowd("spider", 2))
            pair.step(60)
            assert pair.lifts > 0 and pair.entries > 0
            pair.close()
        finally:
            jit.set_parallel_rows(previous)


@pytest.mark.parametrize("fabrik", [False, True])
def test_an_imported_rig_gives_the_same_bits_with_the_compiled_clearance_pass_and_without(monkeypatch, tmp_path,
                                                                                          fabrik):
    bones, clip = art.blender_spider()
    spec = ecs_loco.load_gltf(art.write_armature(tmp_path / "spider.glb", bones, walk=clip))
    if not fabrik:
        spec = replace(spec, params=dict(spec.params, multi_joint_ik=False))

    def make() -> Simulation:
        sim = Simulation(Terrain.flat(60.0))
        sim.drive(sim.spawn(spec), forward=1.0, turn=0.2)
        return sim

    with jit.use(True):
        pair = _Pair(monkeypatch, make)
        pair.step(60)
        w = pair.sims[1].world
        assert pair.lifts > 0
        assert w.use_fabrik.all() == fabrik
        # Two-bone legs with inner joints reach the pass; FABRIK legs keep the numpy path.
        assert (pair.entries > 0) != fabrik
        if not fabrik:
            assert len(w.inner_limb) > 0
        pair.close()
