"""Hand-built creatures in a game's own esper world: the assembly helpers, install and uninstall."""

from __future__ import annotations

import esper
import numpy as np
import pytest
from conftest import ATOL_EXACT

from ecs_loco.components import (
    AwarenessCircle,
    Body,
    Limb,
    Motion,
    MovementIntent,
    Target,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco import MetricsRecorder, Terrain
from ecs_loco.assembly import link_limbs, plant_feet, rest_chain
from ecs_loco.systems import SYSTEM_ORDER, AssemblyError, LocomotionWorld, install, uninstall
from ecs_loco.systems.order import PRIORITY


def make_body(position=(0.0, 0.0, 0.0), yaw=0.0, ride_height=0.3) -> int:
    return esper.create_entity(
        Body(step_size=0.3, step_height=0.1, movement_speed=0.8, ride_height=ride_height),
        Transform(position=position, yaw=yaw),
        Motion(),
        MovementIntent(),
        Weight(1.5),
        AwarenessCircle(radius=0.8),
    )


def make_legs(body, zs=(0.25, 0.0, -0.25), lengths=(0.22, 0.35), order=("left", "right")) -> list[int]:
    legs = []
    for z in zs:
        for side in order:
            x = 0.12 if side == "left" else -0.12
            chain = rest_chain(hip=(x, 0.0, z), lengths=lengths)
            legs.append(esper.create_entity(Limb(body, chain, side, name=f"{side}{z}"), TipConstraint(), Target(), Weight()))
    return legs


def limb(e) -> Limb:
    return esper.component_for_entity(e, Limb)


# ---------------------------------------------------------------- rest_chain


def test_a_rest_chain_keeps_the_given_bone_lengths_and_starts_at_the_hip():
    joints = rest_chain(hip=(0.1, 0.05, 0.2), lengths=(0.3, 0.25, 0.1))
    assert joints.shape == (4, 3)
    np.testing.assert_allclose(joints[0], (0.1, 0.05, 0.2), atol=ATOL_EXACT)
    np.testing.assert_allclose(np.linalg.norm(np.diff(joints, axis=0), axis=1), (0.3, 0.25, 0.1), atol=ATOL_EXACT)


def test_a_rest_chain_reaches_outward_on_its_own_side_and_ends_below_the_hip():
    for x, sign in ((0.1, 1.0), (-0.1, -1.0)):
        joints = rest_chain(hip=(x, 0.0, 0.0), lengths=(0.3, 0.4))
        assert sign * (joints[1, 0] - x) > 0 and joints[1, 1] > 0  # knee out and up
        assert sign * (joints[2, 0] - joints[1, 0]) > 0 and joints[2, 1] < 0  # foot out and below


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"hip": (0, 0), "lengths": (0.3, 0.3)}, "hip must have shape"),
        ({"hip": (0, float("nan"), 0), "lengths": (0.3, 0.3)}, "hip must be finite"),
        ({"hip": (0, 0, 0), "lengths": (0.3,)}, "two or more"),
        ({"hip": (0, 0, 0), "lengths": (0.3, 0.0)}, r"> 1 mm"),
        ({"hip": (0, 0, 0), "lengths": (0.3, 0.3), "rise_deg": 95}, "rise_deg"),
    ],
)
def test_a_bad_rest_chain_argument_is_refused_by_name(kwargs, match):
    with pytest.raises(ValueError, match=match):
        rest_chain(**kwargs)


# ---------------------------------------------------------------- link_limbs


def test_link_limbs_pairs_mirror_images_and_links_same_side_neighbours_front_to_hind(ecs):
    body = make_body()
    legs = make_legs(body, order=("right", "left"))  # creation order must not matter
    rng = np.random.default_rng(0)
    link_limbs([legs[i] for i in rng.permutation(len(legs))])
    for e in legs:
        me, other = limb(e), limb(limb(e).opposite)
        assert other.opposite == e and other.side != me.side
        np.testing.assert_allclose(other.rest_joints[0][[1, 2]], me.rest_joints[0][[1, 2]], atol=ATOL_EXACT)
    left = sorted((e for e in legs if limb(e).side == "left"), key=lambda e: -limb(e).rest_joints[0][2])
    assert limb(left[0]).neighbours == (left[1],)
    assert set(limb(left[1]).neighbours) == {left[0], left[2]}
    assert limb(left[2]).neighbours == (left[1],)


def test_link_limbs_refuses_a_body_with_unequal_sides_and_changes_nothing(ecs):
    body = make_body()
    legs = make_legs(body)
    extra = esper.create_entity(Limb(body, rest_chain((0.12, 0, -0.5), (0.2, 0.3)), "left"), TipConstraint(), Target(), Weight())
    with pytest.raises(ValueError, match=f"body entity {body} has 4 left limbs"):
        link_limbs([*legs, extra])
    assert all(limb(e).opposite is None for e in legs)


def test_link_limbs_refuses_an_entity_that_is_not_a_limb_naming_it(ecs):
    body = make_body()
    with pytest.raises(ValueError, match=f"entity {body} is not a limb entity"):
        link_limbs([body])
    with pytest.raises(TypeError, match="entity ids"):
        link_limbs(["leg"])


# ---------------------------------------------------------------- plant_feet


def test_plant_feet_puts_every_foot_on_the_ground_under_its_rest_pose(ecs):
    terrain = Terrain.hills(30, amplitude=0.3, wavelength=8, seed=3)
    body = make_body(position=(1.0, 5.0, -2.0), yaw=0.7)
    legs = make_legs(body)
    link_limbs(legs)
    plant_feet(body, terrain)
    tf = esper.component_for_entity(body, Transform)
    ground = terrain.height_at(np.array([1.0]), np.array([-2.0]))[0]
    assert tf.position[1] == pytest.approx(ground + 0.3)
    for e in legs:
        tc, target = esper.component_for_entity(e, TipConstraint), esper.component_for_entity(e, Target)
        foot = tc.position
        expected_xz = (tf.position + tf.rotation @ limb(e).rest_joints[-1])[[0, 2]]
        np.testing.assert_allclose(foot[[0, 2]], expected_xz, atol=ATOL_EXACT)
        assert foot[1] == pytest.approx(terrain.height_at(foot[[0]], foot[[2]])[0], abs=ATOL_EXACT)
        assert tc.planted
        np.testing.assert_allclose(target.position, foot, atol=ATOL_EXACT)
        np.testing.assert_allclose(target.rest_offset[[0, 2]], limb(e).rest_joints[-1][[0, 2]], atol=ATOL_EXACT)


def test_plant_feet_refuses_legs_too_short_for_the_ride_height_and_changes_nothing(ecs):
    terrain = Terrain.flat(20)
    body = make_body(ride_height=2.0)
    legs = make_legs(body)
    link_limbs(legs)
    before = esper.component_for_entity(body, Transform).position.copy()
    with pytest.raises(ValueError, match=r"cannot reach the ground.*lower Body.ride_height"):
        plant_feet(body, terrain)
    np.testing.assert_array_equal(esper.component_for_entity(body, Transform).position, before)
    assert all(not esper.component_for_entity(e, TipConstraint).position.any() for e in legs)


def test_plant_feet_refuses_what_is_not_a_body_and_a_body_with_no_limbs(ecs):
    terrain = Terrain.flat(20)
    lonely = make_body()
    with pytest.raises(ValueError, match=f"body entity {lonely} has no limbs"):
        plant_feet(lonely, terrain)
    stray = esper.create_entity(Weight())
    with pytest.raises(ValueError, match=f"entity {stray} is not a body entity"):
        plant_feet(stray, terrain)
    with pytest.raises(TypeError, match="body must be an entity id"):
        plant_feet("body", terrain)


# ---------------------------------------------------------------- a whole hand-built creature


@pytest.mark.slow
def test_a_hand_built_hexapod_walks_with_planted_feet_that_never_slide(ecs):
    terrain = Terrain.hills(40, amplitude=0.3, wavelength=10, seed=1)
    loco = LocomotionWorld(terrain)
    install(loco)
    body = make_body()
    legs = make_legs(body)
    link_limbs(legs)
    plant_feet(body, terrain)
    esper.component_for_entity(body, MovementIntent).forward = 1.0
    recorder = MetricsRecorder(loco)
    recorder.add(body, (body,), tuple(legs))
    for _ in range(240):
        esper.process()
        recorder.record()
    m = recorder.result(body)
    assert m["progress_m"] > 0.85 * m["commanded_m"] > 1.5
    assert m["foot_skate_max_m"] == 0.0
    assert m["neighbour_violations"] == 0
    assert m["penetration_max_m"] < 0.01 and m["float_max_m"] < 0.01
    assert np.all(np.isfinite(loco.joints))


def test_an_unpaired_hand_built_limb_is_reported_at_the_first_tick_naming_it(ecs):
    loco = LocomotionWorld(Terrain.flat(20))
    install(loco)
    body = make_body()
    legs = make_legs(body)  # link_limbs skipped: no opposites
    with pytest.raises(AssemblyError, match=rf"limb entity {legs[0]} \(left0.25\) has no opposite"):
        esper.process()


def test_a_limb_naming_a_body_that_does_not_exist_is_reported_at_the_first_tick(ecs):
    loco = LocomotionWorld(Terrain.flat(20))
    install(loco)
    a = esper.create_entity(Limb(999, rest_chain((0.1, 0, 0), (0.2, 0.3)), "left"), TipConstraint(), Target(), Weight())
    b = esper.create_entity(Limb(999, rest_chain((-0.1, 0, 0), (0.2, 0.3)), "right", opposite=a), TipConstraint(), Target(), Weight())
    limb(a).opposite = b
    with pytest.raises(AssemblyError, match=f"limb entity {a} .* names body 999, which is not a body entity"):
        esper.process()


# ---------------------------------------------------------------- install / uninstall


class GameInput(esper.Processor):
    def __init__(self, log):
        self.log = log

    def process(self, *args):
        self.log.append("input")


class GameScore(esper.Processor):
    def __init__(self, log):
        self.log = log

    def process(self, *args):
        self.log.append("score")


class Probe(esper.Processor):
    """Notes when the locomotion tick has run: the world's tick counter has advanced."""

    def __init__(self, log, loco):
        self.log, self.loco = log, loco

    def process(self, *args):
        self.log.append(f"probe@{self.loco.tick}")


def test_install_adds_the_systems_beside_the_games_own_without_touching_their_priorities(ecs):
    log: list[str] = []
    loco = LocomotionWorld(Terrain.flat(20))
    esper.add_processor(GameInput(log), priority=9000)
    esper.add_processor(GameScore(log), priority=-5)
    esper.add_processor(Probe(log, loco), priority=0)
    installed = install(loco)
    assert [type(s) for s in installed] == list(SYSTEM_ORDER)
    assert esper.get_processor(GameInput).priority == 9000
    assert esper.get_processor(GameScore).priority == -5
    assert all(esper.get_processor(cls).priority == PRIORITY[cls] for cls in SYSTEM_ORDER)
    esper.process()
    esper.process()
    # Input before the tick; the probe at priority 0 sees the tick already counted; score last.
    assert log == ["input", "probe@1", "score", "input", "probe@2", "score"]


def test_installing_twice_is_refused_and_uninstall_leaves_the_games_processors(ecs):
    log: list[str] = []
    loco = LocomotionWorld(Terrain.flat(20))
    esper.add_processor(GameInput(log), priority=9000)
    install(loco)
    with pytest.raises(ValueError, match="already installed"):
        install(LocomotionWorld(Terrain.flat(20)))
    uninstall()
    assert all(esper.get_processor(cls) is None for cls in SYSTEM_ORDER)
    assert esper.get_processor(GameInput).priority == 9000
    uninstall()  # a second time does nothing
    esper.process()
    assert log == ["input"] and loco.tick == 0
    install(loco)  # and it can come back
    esper.process()
    assert loco.tick == 1


def test_install_touches_only_the_current_esper_world(ecs):
    loco = LocomotionWorld(Terrain.flat(20))
    install(loco)
    other = f"{ecs}_other"
    esper.switch_world(other)
    try:
        assert all(esper.get_processor(cls) is None for cls in SYSTEM_ORDER)
    finally:
        esper.switch_world(ecs)
        esper.delete_world(other)
    assert all(esper.get_processor(cls) is not None for cls in SYSTEM_ORDER)
