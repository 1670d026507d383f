"""The leg-clearance check on imported rigs: legs solved by FABRIK foreseen as the IK solves them, and planted legs
closing on each other stepping apart."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace

import numpy as np
import pytest

import ecs_loco
from ecs_loco.components import Limb, TipConstraint, Transform
from ecs_loco.creatures import reference_creature
from ecs_loco.simulation import Simulation
from ecs_loco.snapshot import dumps, loads
from ecs_loco.systems.stepping.clearance import LegClearance
from ecs_loco.systems.stepping.touch import TouchTrigger
from ecs_loco.core.terrain import Terrain
from tests import artist_rigs as art


def _blender_spider(tmp_path) -> ecs_loco.CreatureSpec:
    bones, clip = art.blender_spider()
    return ecs_loco.load_gltf(art.write_armature(tmp_path / "spider.glb", bones, walk=clip))


def test_the_clearance_check_poses_a_fabrik_leg_as_the_ik_solves_it(tmp_path):
    sim = Simulation(Terrain.flat(60.0))
    c = sim.spawn(_blender_spider(tmp_path))
    sim.drive(c, forward=1.0)
    w = sim.world
    check = LegClearance()
    worst = 0.0
    for _ in range(40):
        sim.step()
        assert w.use_fabrik.all()
        check.refresh(w)
        rows = np.arange(w.L)
        T = w.body[Transform]
        b = w.limb_body
        posed = check.pose(w, rows, T.position[b], T.rotation[b], w.joints[rows, w.joint_count - 1])
        worst = max(worst, float(np.abs(posed - w.joints).max()))
    # Posed by the two-bone solver the knees of these five-bone legs were up to 0.4 m off.
    assert worst < 1e-6


def test_a_fabrik_legs_step_may_bring_bones_already_within_the_margin_as_close_as_touching(tmp_path):
    """Every pair within a margin of 1 m at lift-off: a short step straight ahead of a middle or hind leg goes as
    aimed where FABRIK solves the legs (their bones come closer, never into each other), and is moved, raised, leant
    or held where the same rig's legs are solved with two bones (a pair that close may come no closer)."""
    spec = _blender_spider(tmp_path)
    for fabrik in (True, False):
        sim = Simulation(Terrain.flat(20.0))
        sim.spawn(spec if fabrik else replace(spec, params=dict(spec.params, multi_joint_ik=False)))
        sim.step(2)
        w = sim.world
        assert w.use_fabrik.all() == fabrik and w.use_fabrik.any() == fabrik
        sim.set_tuning(clearance={"margin": 1.0})
        tc = w.limb[TipConstraint]
        for leg in range(2, w.L):
            idx = np.array([leg])
            dest = tc.position[idx] + np.array([[0.0, 0.0, 0.1]])
            new, go, lift, lean = LegClearance().clear(w, idx, w.limb_body[idx], np.array([0.3]), dest,
                                                       np.array([True]))
            as_aimed = bool(go[0] and lift[0] == 1.0 and not lean.any() and np.allclose(new, dest))
            assert as_aimed == fabrik, (leg, fabrik, new - dest, go, lift, lean)
        sim.close()


def _with_touch_lead(w, lead: float = 1.0) -> None:
    """Set the closing-legs trigger's lead (0 turns it off)."""
    w.tuning = w.tuning.replace(clearance=replace(w.tuning.clearance, touch_lead=lead))


class _Stand:
    """The reference spider standing, its legs marked as solved by FABRIK (the only legs the trigger watches; it is
    called here on the joints alone, never solved again), the trigger's memory forgotten (its next call is as the
    first after a repack); with a fresh trigger, the clearance check's partners, two neighbouring legs and the
    trigger's inputs of a tick with every foot planted and none lifting (``ratio`` zero: on their targets)."""

    def __init__(self) -> None:
        self.sim = Simulation(Terrain.flat(60.0))
        self.sim.spawn(reference_creature("spider"))
        w = self.w = self.sim.world
        _with_touch_lead(w)
        self.sim.step()
        w.touch = None
        w.use_fabrik = np.ones(w.L, bool)
        self.check = LegClearance()
        self.check.refresh(w)
        self.touch = TouchTrigger()
        self.legs = _neighbours(w)
        self.planted = np.ones(w.L, bool)
        self.none = np.zeros(w.L, bool)
        self.ratio = np.zeros(w.L)

    def trigger(self, planted: np.ndarray | None = None) -> np.ndarray:
        """The trigger's ``(L,)`` steps this tick (``planted`` default every foot)."""
        feet = self.planted if planted is None else planted
        return self.touch(self.w, self.check.partners, feet, self.none, self.ratio)

    def primed(self) -> None:
        """Two ticks of standing still (the trigger carries the legs on only from the second tick after a repack)."""
        _primed(self.touch, self.w, self.check.partners, self.planted, self.ratio)


@pytest.fixture
def stand() -> Iterator[_Stand]:
    s = _Stand()
    yield s
    s.sim.close()


def _primed(touch: TouchTrigger, w, partners: np.ndarray, planted: np.ndarray, ratio: np.ndarray) -> None:
    """Show ``touch`` two ticks of standing still (it carries the legs on only from the second tick after a repack)."""
    none = np.zeros(w.L, bool)
    for _ in range(2):
        w.tick += 1
        assert not touch(w, partners, planted, none, ratio).any()


def _close_in(w, legs: tuple[int, int], by: float) -> None:
    """Move the joints of ``legs`` (all but their hips) ``by`` of the way toward each other's."""
    a, b = legs
    J = w.joints
    gap = J[b, 1:] - J[a, 1:]
    J[a, 1:] += by * gap
    J[b, 1:] -= by * gap


def _neighbours(w) -> tuple[int, int]:
    """Two legs of one side whose hips are nearest."""
    hips = w.joints[:, 0]
    d = np.linalg.norm(hips[:, None] - hips[None], axis=-1)
    side = np.sign(hips[:, 0])
    d[side[:, None] != side[None]] = np.inf
    np.fill_diagonal(d, np.inf)
    a, b = np.unravel_index(np.argmin(d), d.shape)
    return int(a), int(b)


@pytest.mark.parametrize("behind", [0, 1])
def test_of_two_planted_legs_closing_on_each_other_the_one_further_behind_its_target_steps(stand, behind):
    w, legs = stand.w, stand.legs
    stand.ratio[legs[behind]] = 0.5
    stand.primed()
    # A tick later both legs' knees and feet have moved a twentieth of the way toward each other's: within a step's
    # time at that rate they meet.
    w.tick += 1
    _close_in(w, legs, 1.0 / 20.0)
    assert np.flatnonzero(stand.trigger()).tolist() == [legs[behind]]


def test_planted_legs_moving_apart_a_leg_in_the_air_or_the_check_off_add_no_step(stand):
    w, legs, planted = stand.w, stand.legs, stand.planted
    stand.primed()
    start = w.joints.copy()
    w.tick += 1
    _close_in(w, legs, -1.0 / 20.0)
    assert not stand.trigger().any()
    closing = [(planted & (np.arange(w.L) != legs[0]), w.tuning), (planted, w.tuning.replace(
        clearance=replace(w.tuning.clearance, touch_lead=0.0)))]
    for feet, tuning in closing:
        w.joints = start.copy()
        stand.trigger()
        w.tick += 1
        _close_in(w, legs, 1.0 / 20.0)
        saved, w.tuning = w.tuning, tuning
        assert not stand.trigger(feet).any()
        w.tuning = saved


@pytest.mark.slow
@pytest.mark.parametrize(("lead", "most"), [(0.0, 45), (1.0, 15)])
def test_the_imported_blender_spiders_legs_touch_in_few_ticks_walking_straight_on_flat_ground(tmp_path, lead, most):
    sim = Simulation(Terrain.flat(60.0))
    c = sim.spawn(_blender_spider(tmp_path))
    _with_touch_lead(sim.world, lead)
    sim.drive(c, forward=1.0)
    sim.run(8.0)
    m = sim.metrics(c)
    # 179 of 480 ticks while its legs were foreseen posed by the two-bone solver; 43 posed as the IK solves them,
    # 12 with the closing-legs trigger on as well (the default).
    assert m["limb_contact_ticks"] <= most, m


def test_planted_legs_the_ik_solves_with_two_bones_are_not_watched(stand):
    w = stand.w
    stand.primed()
    w.use_fabrik = np.zeros(w.L, bool)
    w.tick += 1
    _close_in(w, stand.legs, 1.0 / 20.0)
    assert not stand.trigger().any()


def test_legs_moved_in_the_first_tick_after_a_repack_add_no_step(stand):
    w = stand.w
    stand.trigger()
    w.tick += 1
    _close_in(w, stand.legs, 1.0 / 20.0)
    assert not stand.trigger().any()


# ---------------------------------------------------------------- saves

def _walking_spider(tmp_path, ticks: int) -> tuple[Simulation, int]:
    """The Blender spider as imported (FABRIK legs, the touch trigger on), walking straight ahead on flat ground."""
    bones, clip = art.blender_spider("standing")
    spec = ecs_loco.load_gltf(art.write_armature(tmp_path / "standing.glb", bones, walk=clip, facing="+z"))
    sim = Simulation(Terrain.flat(60.0), seed=0)
    c = sim.spawn(spec)
    sim.drive(c, forward=1.0)
    sim.step(ticks)
    assert sim.world.use_fabrik.all() and sim.world.tuning.clearance.touch_lead > 0.0
    return sim, c


def _walk_state(sim: Simulation) -> bytes:
    w = sim.world
    tc = w.limb[TipConstraint]
    return b"".join([w.joints.tobytes(), tc.position.tobytes(), tc.planted.tobytes(), str(w.tick).encode()])


@pytest.mark.slow
def test_a_spider_with_fabrik_legs_restored_at_many_points_mid_walk_walks_on_bit_for_bit(tmp_path):
    """Restored from its save (through bytes) every third tick of a walk, it walks on as the uninterrupted one:
    the closing-legs trigger's memory of last tick's joints and the solved joints are saved by limb entity (without
    them 9 of these 60 restores went differently at their first tick)."""
    sim, c = _walking_spider(tmp_path, 60)
    for k in range(60):
        snap = sim.snapshot()
        assert snap["touch"] is not None
        other = Simulation.from_snapshot(dumps(snap))
        assert _walk_state(other) == _walk_state(sim), k
        for t in range(4):
            sim.step(1)
            other.step(1)
            assert _walk_state(other) == _walk_state(sim), (k, t)
            np.testing.assert_array_equal(other.pose(c).tips, sim.pose(c).tips)
        a, b = other.world.touch, sim.world.touch
        assert (a.tick, a.since) == (b.tick, b.since) and a.seen.tobytes() == b.seen.tobytes(), k
        sim.step(2)


def test_a_save_without_the_touch_memory_restores_with_none_and_walks_on(tmp_path):
    sim, c = _walking_spider(tmp_path, 20)
    old = loads(dumps(sim.snapshot()))
    del old["touch"]  # a save from before the memory was saved
    again = Simulation.from_snapshot(old)
    assert again.world.touch is None
    again.step(10)
    assert again.world.touch is not None and np.all(np.isfinite(again.pose(c).tips))


@pytest.mark.parametrize("label, change, match", [
    ("limbs", lambda t: t.update(limbs=t["limbs"][:-1], seen=t["seen"][:-1], now=t["now"][:-1]),
     r"snapshot\.touch\.limbs must list each limb entity once"),
    ("rows", lambda t: t.__setitem__("limbs", t["limbs"][:-1]), r"snapshot\.touch\.seen must have shape"),
    ("twice", lambda t: t["limbs"].__setitem__(0, t["limbs"][1]), r"snapshot\.touch\.limbs"),
    ("tick", lambda t: t.__setitem__("tick", t["tick"] + 1), r"snapshot\.touch\.tick"),
    ("since", lambda t: t.__setitem__("since", t["tick"] + 1), r"snapshot\.touch\.since"),
    ("seen", lambda t: t["seen"].__setitem__((0, 0, 0), np.nan), r"snapshot\.touch\.seen must be finite"),
    ("now", lambda t: t.__setitem__("now", t["now"][:, :-1]), r"snapshot\.touch\.now must have shape"),
    ("joints", lambda t: t.update(seen=t["seen"][:, :-1], now=t["now"][:, :-1]), r"snapshot\.touch\.seen must hold"),
    ("missing", lambda t: t.pop("since"), r"lacks keys \['since'\]"),
    ("junk", lambda t: t.__setitem__("tick", "x"), r"snapshot\.touch\.tick"),
])
def test_a_saved_touch_memory_that_is_wrong_is_refused_by_name_and_changes_nothing(tmp_path, label, change, match):
    sim, _ = _walking_spider(tmp_path, 20)
    snap = loads(dumps(sim.snapshot()))
    change(snap["touch"])
    before, memory = _walk_state(sim), sim.world.touch
    with pytest.raises(ValueError, match=match):
        sim.restore(snap)
    assert _walk_state(sim) == before and sim.world.touch is memory
