"""IK's fused tick (:mod:`ecs_loco.systems.ik_fused`) against IK's numpy path: the same bits every tick.

Two worlds walk in lock step, one with the fused call and one without (both on
the compiled kernels otherwise), and are compared after every tick: walks of
the reference creatures, a creature with FABRIK legs (its ticks handed back
until the switch is off), and seeded disturbances of the goals that make legs
straight or turn them out of their root cones (ticks handed back), and goals
inside the hinge bands' clamp.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("numba")

from ecs_loco import Simulation, Terrain  # noqa: E402
from ecs_loco.bench import crowd  # noqa: E402
from ecs_loco.components import TipConstraint  # noqa: E402
from ecs_loco.core import jit  # noqa: E402
from ecs_loco.creatures import reference_creature  # noqa: E402
from ecs_loco.systems import ik as ik_system  # noqa: E402
from ecs_loco.systems import ik_fused  # noqa: E402

from lockstep import Lockstep  # noqa: E402


PASS = "ik_fused"


class _Pair(Lockstep):
    """Two copies of one world (``make()`` gives ``(sim, ids)``) in lock step, the second with IK fused; counts
    the ticks the fused call took."""

    def __init__(self, monkeypatch, make) -> None:
        self.fused = 0
        self.before = None
        pose = ik_fused.pose_two_bone
        run = ik_system.IK.run

        def counting(w, ik):
            took = pose(w, ik)
            self.fused += took
            return took

        def disturbed_run(ik, w):
            if self.before is not None:
                self.before(w)
            run(ik, w)

        monkeypatch.setattr(ik_system, "pose_two_bone", counting)
        monkeypatch.setattr(ik_system.IK, "run", disturbed_run)
        super().__init__(make, PASS)

    def step(self, ticks: int = 1, before=None) -> None:
        """``ticks`` ticks of both copies, compared after each; ``before(world)`` changes both before IK runs."""
        self.before = before
        try:
            super().step(ticks)
        finally:
            self.before = None


def _fabrik_crab():
    spec = reference_creature("alien_crab")
    spec = replace(spec, limbs=tuple(replace(l, solver="fabrik") for l in spec.limbs))
    sim = Simulation(Terrain.hills(60.0, amplitude=1.0, wavelength=10.0, seed=5))
    cid = sim.spawn(spec, x=0.0, z=-10.0)
    sim.drive(cid, forward=1.0, turn=0.2)
    return sim, [cid]


@pytest.fixture(autouse=True)
def _compiled():
    with jit.use(True):
        yield


@pytest.mark.parametrize(("creature", "n"), [("spider", 2), ("mech_spider", 1), ("centipede", 1)])
def test_a_walk_gives_the_same_bits_with_the_fused_tick_and_without(monkeypatch, creature, n):
    pair = _Pair(monkeypatch, lambda: crowd(n, 0, creature=creature))
    ticks = 90
    pair.step(ticks)
    assert pair.fused == ticks  # every tick of these walks is the common one
    pair.close()


def test_fabrik_legs_hand_the_tick_back_until_switched_off(monkeypatch):
    pair = _Pair(monkeypatch, _fabrik_crab)
    pair.step(20)
    assert pair.on.world.fabrik_groups and pair.fused == 0
    pair.each(lambda sim, ids: sim.set_params(ids[0], multi_joint_ik=False))
    pair.step(20)
    assert pair.fused >= 19
    pair.close()


@pytest.mark.parametrize("seed", range(3))
def test_disturbed_goals_give_the_numpy_path_s_bits_taken_or_handed_back(monkeypatch, seed):
    pair = _Pair(monkeypatch, lambda: crowd(1, 0))
    pair.step(10)
    rng = np.random.default_rng(seed)
    cases = []
    for _ in range(24):
        kind = int(rng.integers(3))
        scale = (0.2, 1.0, 4.0)[kind]  # close in (hinge band, cones), about the leg, far out (straight legs)
        cases.append(rng.normal(size=(8, 3)) * scale)

    def disturb(offsets):
        def before(w):
            tc = w.limb[TipConstraint]
            root = w.poses.hips()
            tc.position[:] = root + offsets[: w.L]
        return before

    start = pair.fused
    for offsets in cases:
        pair.step(1, before=disturb(offsets))
    taken = pair.fused - start
    assert 0 < taken < len(cases)  # some ticks taken, some handed back (straight legs, legs out of their cones)
    pair.close()
