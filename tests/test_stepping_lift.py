"""Stepping's lift ticks (:mod:`ecs_loco.systems.stepping.lift_pass`) against the numpy path: the same bits every tick.

Two worlds walk in lock step on the compiled kernels, one measuring the leg
clearance's candidate steps in the compiled pass and one on the numpy path,
and are compared after every tick (the feet and their steps, the queue's
waits, held fronts and blocking marks, the stride clocks, the bodies, the
lifts and landings): spiders on the hills and on their mesh copy, a
quadruped, a centipede, an imported rig whose legs have inner joints (two-bone
solved) and the same rig solved by FABRIK (which keeps the numpy path), and
spiders among walls. Each walk counts the entries the pass measured, the
candidates whose ground was asked once for all their routes and the moved
candidates landed in one query for several batches, so the new code is
reached; the shared ground query is also compared with ``clearing_height``
entry by entry.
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
from ecs_loco.systems.stepping.clearance_moves import Moves
from ecs_loco.systems.stepping.swing import clearing_height
from tests import artist_rigs as art


def _state(w) -> list[bytes]:
    tc, T = w.limb[TipConstraint], w.body[Transform]
    columns = [tc.position, tc.planted, tc.progress, tc.duration, tc.lift_off, tc.destination, tc.arc_height,
               tc.arc_lean, tc.waiting, tc.held, tc.blocking, w.body[Motion].rhythm, T.position, T.rotation,
               w.lifted, w.landed, w.joints]
    goal = b"none" if w.shift_goal is None else np.asarray(w.shift_goal).tobytes()
    return [np.asarray(a).tobytes() for a in columns] + [goal]


class _Pair:
    """Two copies of one world, the second measuring candidate steps in the compiled pass; counts its entries.

    ``kept``: the posed legs ``(k, S, J, 3)`` the pass's last call handed back for the steps it did not refuse
    (its ``kept`` output, for the wall check), or None.
    """

    def __init__(self, monkeypatch, make) -> None:
        self.entries = self.shared = self.landed = 0
        self.kept = None
        measure, shared, land = lift_pass.measure, lift_pass.shared_heights, Moves._land

        def counting(*args):
            got = measure(*args)
            self.entries += len(got)
            kept = args[16] if len(args) > 16 else None
            if kept is not None:
                self.kept = kept[np.isfinite(got)].copy()
            return got

        def counting_shared(*args):
            got = shared(*args)
            self.shared += len(got)
            return got

        def counting_land(moves, rows, *args):
            self.landed += len(rows) if moves.shared else 0
            return land(moves, rows, *args)

        monkeypatch.setattr(lift_pass, "measure", counting)
        monkeypatch.setattr(lift_pass, "shared_heights", counting_shared)
        monkeypatch.setattr(Moves, "_land", counting_land)
        self.monkeypatch = monkeypatch
        self.sims = [make() for _ in range(2)]
        self.lifts = 0

    def step(self, ticks: int) -> None:
        for _ in range(ticks):
            for on, sim in zip((False, True), self.sims):
                self.monkeypatch.setattr(lift_pass.PASS, "enabled", on)
                sim.step(1)
            w0, w1 = self.sims[0].world, self.sims[1].world
            assert _state(w0) == _state(w1)
            self.lifts += int(np.count_nonzero(w1.lifted))

    def close(self) -> None:
        for sim in self.sims:
            sim.close()


def _crowd(creature: str, n: int, mesh: bool = False):
    return lambda: crowd(n, 0, creature=creature, mesh=mesh)[0]


# ``moved``: the walk tries candidates moved aside or shortened (the crowds of spiders do).
@pytest.mark.parametrize(("creature", "n", "mesh", "ticks", "moved"), [
    ("spider", 3, False, 90, True), ("spider", 2, True, 70, True), ("mech_spider", 1, False, 90, False),
    ("centipede", 1, False, 70, False)])
def test_a_walk_gives_the_same_bits_with_the_compiled_clearance_pass_and_without(monkeypatch, creature, n, mesh,
                                                                                 ticks, moved):
    with jit.use(True):
        pair = _Pair(monkeypatch, _crowd(creature, n, mesh))
        pair.step(ticks)
        assert pair.lifts > 0 and pair.entries > 0 and pair.shared > 0
        assert pair.landed > 0 or not moved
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


def test_a_walk_among_walls_gives_the_same_bits_with_the_shared_queries_and_without(monkeypatch):
    # With walls the compiled pass measures the overlap and the legs of the steps it does not refuse are posed
    # for the wall check; the shared ground query under the arc keeps the numpy path; the moved candidates are
    # still landed in one query (their walls checked per row).
    def make() -> Simulation:
        t = Terrain.flat(40.0)
        for x in (-1.0, 0.0, 1.0):  # beams at the knees' height: many a foreseen leg passes through one
            t.add_box((x, 0.6, 0.6), (0.3, 0.6, 0.3), untraversable=True)
        sim = Simulation(t)
        for x in (-1.0, 1.0):
            sim.drive(sim.spawn("spider", x=x, z=-1.0), forward=1.0, turn=0.1)
        return sim

    with jit.use(True):
        pair = _Pair(monkeypatch, make)
        terrain = pair.sims[1].world.terrain
        checks = {"legs": 0, "blocked": 0}
        blocked = terrain.segment_blocked

        def counting_blocked(a, b):
            # The clearance's wall check of the foreseen legs is the call given the legs the pass handed back
            # (``measure``'s ``kept``): its segments' starts are those legs' joints but the tips, row by row.
            got = blocked(a, b)
            kept = pair.kept
            if kept is not None and np.ndim(a) == 4 and np.shape(a)[1:] == kept[:, :, :-1].shape[1:]:
                rows = {leg.tobytes() for leg in kept[:, :, :-1]}
                if len(a) and all(np.ascontiguousarray(leg).tobytes() in rows for leg in a):
                    checks["legs"] += len(a)
                    checks["blocked"] += int(np.count_nonzero(got.any(axis=(1, 2))))
                    pair.kept = None
            return got

        monkeypatch.setattr(terrain, "segment_blocked", counting_blocked)
        pair.step(80)
        assert terrain.can_block()
        assert pair.lifts > 0 and pair.landed > 0
        assert pair.entries > 0 and pair.shared == 0
        # The pass's entries reach the wall check, and some of their legs are blocked by a wall.
        assert checks["legs"] > 0 and checks["blocked"] > 0
        pair.close()


def test_the_shared_ground_query_gives_the_bits_of_clearing_height_per_route():
    # Ridges a few decimetres apart and high: many a step's path is raised over one.
    x = np.arange(241) * 0.25
    sim = Simulation(Terrain.from_heights(np.tile(0.3 * np.sin(3.0 * x), (241, 1)), 0.25, origin=(-30.0, -30.0)))
    sim.drive(sim.spawn("spider"), forward=1.0)
    sim.step(5)
    w = sim.world
    rng = np.random.default_rng(3)
    C, m = 4, 6
    limbs = rng.choice(w.L, m, replace=False)
    lift_off = w.limb[TipConstraint].position[limbs]
    cand = lift_off[None] + rng.uniform(-0.8, 0.8, (C, m, 3)) * np.array([1.0, 0.0, 1.0])
    cand[..., 1] = w.terrain.ground_at(cand[..., 0].ravel(), cand[..., 2].ravel())[0].reshape(C, m)
    floors = np.full((C, m), np.nan)
    raised = 0
    # Two calls: the second finds some candidates already asked and asks the others.
    for k in (7, 30):
        c, p = rng.integers(0, C, k), rng.integers(0, m, k)
        lifted = rng.uniform(0.0, 0.1, k) * rng.choice([1.0, 1.6], k)
        got = lift_pass.shared_heights(w, floors, c, p, cand[c, p], lifted, lift_off, limbs)
        want = clearing_height(w, lift_off[p], cand[c, p], lifted, limbs[p])
        assert got.tobytes() == want.tobytes()
        raised += int(np.count_nonzero(got > lifted))
    assert not np.isnan(floors).all() and raised > 0
    sim.close()
