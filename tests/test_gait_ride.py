"""Gait's fused tick (:mod:`ecs_loco.systems.gait_ride`) against Gait's numpy path: the same bits every tick.

Two worlds walk in lock step, one with the fused passes and one without (both
on the compiled kernels otherwise), and are compared after every tick: whole
walks of creatures that exercise the passes' branches (the gate's shift, a
quadruped's sway, a chain's sections, a mesh ground), the ticks the passes
hand back to the numpy path (a body on the limb pairs' rule, feet that span
no plane), and seeded random disturbances of the feet and the body between
ticks.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from ecs_loco.bench import crowd  # noqa: E402
from ecs_loco.components import Body, TipConstraint, Transform  # noqa: E402
from ecs_loco.core import jit  # noqa: E402
from ecs_loco.systems import gait as gait_system  # noqa: E402
from ecs_loco.systems import gait_ride  # noqa: E402

from lockstep import Lockstep  # noqa: E402

PASS = "gait_ride"


class _Pair(Lockstep):
    """Two copies of one crowd in lock step, the second Gait fused; counts what the fused ticks did."""

    def __init__(self, monkeypatch, creature: str, n: int, mesh: bool = False) -> None:
        self.fused = self.shifted = 0
        ride, shift = gait_ride.ride_feet, gait_system.Gait._shift

        def counting_ride(gait, w):
            took = ride(gait, w)
            self.fused += took
            return took

        def counting_shift(w, alpha):
            out = shift(w, alpha)
            self.shifted += out is not None
            return out

        monkeypatch.setattr(gait_system, "ride_feet", counting_ride)
        monkeypatch.setattr(gait_system.Gait, "_shift", staticmethod(counting_shift))
        super().__init__(lambda: crowd(n, 0, creature=creature, mesh=mesh), PASS)


@pytest.fixture(autouse=True)
def _compiled():
    with jit.use(True):
        yield


@pytest.mark.parametrize(("creature", "n", "mesh"), [("spider", 2, False), ("mech_spider", 1, False),
                                                     ("centipede", 1, False), ("spider", 1, True)])
def test_a_walk_gives_the_same_bits_with_the_fused_tick_and_without(monkeypatch, creature, n, mesh):
    pair = _Pair(monkeypatch, creature, n, mesh)
    swayed = []
    real_sway = gait_ride.support_sway
    monkeypatch.setattr(gait_ride, "support_sway", lambda *a: swayed.append(1) or real_sway(*a))
    ticks = 90
    pair.step(ticks)
    # Only the copy with the pass on takes ticks (switched off, ride_feet hands every tick back at once).
    assert pair.fused == ticks
    if creature == "mech_spider":
        assert swayed  # the quadruped's sway ran inside fused ticks
    pair.close()


def test_the_gate_s_shift_runs_inside_fused_ticks_with_the_same_bits(monkeypatch):
    pair = _Pair(monkeypatch, "spider", 1)
    # A wide margin makes the gate refuse lift-offs, so it shifts the body over the coming support often.
    pair.each(lambda sim, ids: sim.set_params(ids[0], stability_margin=0.15))
    pair.step(75)
    assert pair.fused == 75 and pair.shifted >= 2 * 3  # (both copies count: the shift is the numpy path's own)
    pair.close()


def test_ticks_the_fused_pass_hands_back_give_the_numpy_path_s_bits(monkeypatch):
    pair = _Pair(monkeypatch, "spider", 2)
    pair.step(20)
    before = pair.fused
    # One body on the limb pairs' rule: every tick goes to the numpy path.
    pair.each(lambda sim, ids: sim.set_params(ids[0], realign_mid_step=False))
    pair.step(15)
    assert pair.fused == before
    pair.each(lambda sim, ids: sim.set_params(ids[0], realign_mid_step=True))
    pair.step(10)
    assert pair.fused > before
    # Feet that span no plane (a spread wider than any footprint): handed back after the first pass.
    before = pair.fused
    pair.each(lambda sim, ids: sim.set_tuning(gait={"plane_min_spread": 50.0}))
    pair.step(15)
    assert pair.fused == before
    pair.each(lambda sim, ids: sim.set_tuning(gait={"plane_min_spread": 0.1}))
    pair.step(10)
    assert pair.fused > before
    pair.close()


def test_seeded_disturbances_of_feet_and_body_give_the_same_bits(monkeypatch):
    rng = np.random.default_rng(19)
    pair = _Pair(monkeypatch, "spider", 3)
    pair.step(10)
    for _ in range(25):
        w0 = pair.sims[0].world
        B, L = w0.B, w0.L
        foot = rng.normal(scale=0.05, size=(L, 3))
        dest = rng.normal(scale=0.05, size=(L, 3))
        progress = rng.uniform(-0.2, 1.2, size=L)
        tilt = rng.normal(scale=0.05, size=(B, 2))
        height = rng.normal(scale=0.05, size=B)
        stretch = rng.uniform(0.5, 1.1, size=B)  # tight limits shorten the change

        def disturb(sim, ids):
            w = sim.world
            tc, T, P = w.limb[TipConstraint], w.body[Transform], w.body[Body]
            tc.position += foot
            tc.destination += dest
            tc.progress[:] = np.where(tc.planted, tc.progress, progress)
            T.pitch += tilt[:, 0]
            T.roll += tilt[:, 1]
            T.position[:, 1] += height
            P.stretch_limit[:] = stretch

        pair.each(disturb)
        pair.step(2)
    assert pair.fused > 0
    pair.close()
