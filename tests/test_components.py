"""Every component's defaults, ranges and validation (components/)."""

from __future__ import annotations

import math
import os
import pathlib
import subprocess
import sys
from types import SimpleNamespace

import numpy as np
import pytest

from ecs_loco.components import (
    AwarenessCircle,
    Body,
    Follow,
    KeyframeAnimation,
    Limb,
    Motion,
    MovementIntent,
    Target,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco.components.limb import mid_index
from ecs_loco.components.weight import ARC_SAMPLES
from ecs_loco.core.frames import body_rotation

#: Stored defaults and exactly computed values match to float round-off.
ATOL_EXACT = 1e-12

REPO = pathlib.Path(__file__).resolve().parents[1]

#: A valid three-joint left leg in body frame: hip, knee, foot.
LEFT_LEG = [[0.2, 0.0, 0.0], [0.6, 0.3, 0.0], [1.0, -0.5, 0.0]]


def close(a, b) -> bool:
    return a == pytest.approx(b, abs=ATOL_EXACT)


# ---------------------------------------------------------------- Body

BODY_DEFAULTS = {
    "step_size": 1.0,
    "step_height": 0.5,
    "step_speed": 4.0,
    "movement_speed": 3.0,
    "turn_speed": 3.0,
    "turn_rate_deg": 90.0,
    "sprint_multiplier": 2.0,
    "realignment_speed": 25.0,
    "realignment_threshold": 0.1,
    "arc_half_width_deg": 30.0,
    "ride_height": 0.5,
    "stretch_limit": 0.98,
    "realign_mid_step": True,
    # Beyond the thesis: on by default, each one switch away from the thesis's rule.
    "stable_lift": True,
    "stability_margin": 0.05,
    "speed_gait": True,
    "adaptive_steps": True,
    "multi_joint_ik": True,
    "joint_limits": True,
    "crawl": True,
    # Walking walls and ceilings is for the creatures that set it.
    "climb": False,
}


def test_a_default_body_has_the_thesis_parameters_and_applies_the_starting_pattern():
    b = Body()
    assert set(Body.fields()) == set(BODY_DEFAULTS)
    for name, value in BODY_DEFAULTS.items():
        assert close(getattr(b, name), value), name
    assert b.starting_pattern is True


def test_body_parameters_given_as_keywords_are_stored_and_starting_pattern_is_a_bool():
    b = Body(step_size=0.8, step_height=0.0, movement_speed=0.0, starting_pattern=0)
    assert close(b.step_size, 0.8) and close(b.step_height, 0.0) and close(b.movement_speed, 0.0)
    assert b.starting_pattern is False
    assert close(b.turn_speed, 3.0)


#: (field, values on the edges of its range that are accepted, values just outside that are not)
BODY_RANGES = [
    ("step_size", [1e-9, 1e3], [0.0, -0.1, 1e3 + 1]),
    ("step_height", [0.0, 1e3], [-1e-9, 1e3 + 1]),
    ("step_speed", [0.1, 50.0], [0.099, 50.01]),
    ("movement_speed", [0.0, 1e3], [-0.01, 1e3 + 1]),
    ("turn_speed", [0.1, 10.0], [0.0, 10.01]),
    ("turn_rate_deg", [0.0, 3600.0], [-1.0, 3600.1]),
    ("sprint_multiplier", [1.0, 10.0], [0.99, 10.01]),
    ("realignment_speed", [0.1, 50.0], [0.05, 50.5]),
    ("realignment_threshold", [0.0, 1e3], [-0.01, 1e3 + 1]),
    ("arc_half_width_deg", [0.0, 180.0], [-0.5, 180.5]),
    ("ride_height", [0.0, 1e3], [-0.01, 1e3 + 1]),
    ("stretch_limit", [0.1, 1.0], [0.05, 1.01]),
]


@pytest.mark.parametrize("field, good, bad", BODY_RANGES, ids=[r[0] for r in BODY_RANGES])
def test_each_body_parameter_accepts_the_edges_of_its_range_and_rejects_values_just_outside(field, good, bad):
    for v in good:
        assert close(getattr(Body(**{field: v}), field), v)
    for v in [*bad, float("nan"), float("inf")]:
        with pytest.raises(ValueError) as exc:
            Body(**{field: v})
        assert f"Body.{field}" in str(exc.value) and repr(v) in str(exc.value)


@pytest.mark.parametrize("value", ["1.0", None, True, [1.0]])
def test_a_body_parameter_of_the_wrong_type_raises_type_error_naming_it(value):
    with pytest.raises(TypeError, match=r"Body\.step_size must be a real number"):
        Body(step_size=value)


def test_a_body_rejects_a_parameter_it_does_not_have():
    with pytest.raises(TypeError, match=r"Body has no field 'step_length'"):
        Body(step_length=1.0)


def test_setting_a_body_parameter_later_is_validated_like_the_constructor():
    b = Body()
    with pytest.raises(ValueError, match=r"Body\.sprint_multiplier"):
        b.sprint_multiplier = 0.5
    assert close(b.sprint_multiplier, 2.0)


# ---------------------------------------------------------------- Transform


def test_a_default_transform_is_at_the_origin_unrotated():
    t = Transform()
    np.testing.assert_array_equal(t.position, np.zeros(3))
    assert t.yaw == 0.0 and t.pitch == 0.0 and t.roll == 0.0
    np.testing.assert_allclose(t.rotation, np.eye(3), atol=ATOL_EXACT)


@pytest.mark.parametrize(
    "yaw, pitch, roll",
    [(0.7, 0.0, 0.0), (0.0, 0.3, 0.0), (0.0, 0.0, -0.4), (-2.5, 0.2, 0.15), (math.pi, -0.6, 1.1)],
)
def test_transform_rotation_is_body_rotation_of_its_angles(yaw, pitch, roll):
    t = Transform((1.0, 2.0, 3.0), yaw=yaw, pitch=pitch, roll=roll)
    np.testing.assert_allclose(t.rotation, body_rotation(yaw, pitch, roll), atol=ATOL_EXACT)
    np.testing.assert_allclose(t.rotation @ t.rotation.T, np.eye(3), atol=ATOL_EXACT)
    assert np.linalg.det(t.rotation) == pytest.approx(1.0, abs=ATOL_EXACT)


def test_transform_rotation_faces_the_heading_of_its_yaw():
    yaw = 0.9
    t = Transform(yaw=yaw)
    np.testing.assert_allclose(t.rotation[:, 2], [math.sin(yaw), 0.0, math.cos(yaw)], atol=ATOL_EXACT)


def test_transform_copies_its_position_and_rejects_a_bad_one():
    src = np.array([1.0, 2.0, 3.0])
    t = Transform(src)
    src[0] = 100.0
    np.testing.assert_allclose(t.position, [1.0, 2.0, 3.0], atol=ATOL_EXACT)
    with pytest.raises(ValueError, match=r"Transform\.position must have shape \(3,\)"):
        Transform((1.0, 2.0))
    with pytest.raises(ValueError, match=r"Transform\.yaw must be finite"):
        Transform(yaw=float("nan"))


# ---------------------------------------------------------------- Motion and MovementIntent


def test_a_default_motion_is_at_rest_unhindered_and_unblocked():
    m = Motion()
    np.testing.assert_array_equal(m.velocity, np.zeros(3))
    assert m.yaw_rate == 0.0
    assert close(m.speed_scale, 1.0)
    assert m.blocked is False


def test_a_default_movement_intent_asks_for_nothing():
    i = MovementIntent()
    assert (i.forward, i.strafe, i.turn, i.sprint) == (0.0, 0.0, 0.0, False)


@pytest.mark.parametrize("field", ["forward", "strafe", "turn"])
def test_each_movement_intent_axis_accepts_minus_one_to_one_and_rejects_beyond(field):
    for v in (-1.0, -0.25, 1.0):
        assert close(getattr(MovementIntent(**{field: v}), field), v)
    for v in (-1.0001, 1.0001, 2.0, float("nan")):
        with pytest.raises(ValueError) as exc:
            MovementIntent(**{field: v})
        assert f"MovementIntent.{field}" in str(exc.value) and repr(v) in str(exc.value)


def test_movement_intent_sprint_is_a_bool_and_rejects_non_bools():
    assert MovementIntent(sprint=True).sprint is True
    with pytest.raises(TypeError, match=r"MovementIntent\.sprint must be a bool, got 'yes'"):
        MovementIntent(sprint="yes")


# ---------------------------------------------------------------- Weight and AwarenessCircle


def test_a_default_weight_is_one():
    assert close(Weight().value, 1.0)


def test_weight_accepts_zero_to_ten_and_rejects_outside_non_finite_and_non_numbers():
    for v in (0.0, 0.05, 10.0, 7):
        assert close(Weight(v).value, float(v))
    for v in (-0.001, 10.001, float("nan"), float("inf")):
        with pytest.raises(ValueError) as exc:
            Weight(v)
        assert "Weight.value" in str(exc.value) and repr(v) in str(exc.value)
    for v in (True, "1", None):
        with pytest.raises(TypeError, match=r"Weight\.value"):
            Weight(v)


def test_changing_a_weight_later_is_validated():
    w = Weight(2.0)
    with pytest.raises(ValueError, match=r"Weight\.value"):
        w.value = 11.0
    assert close(w.value, 2.0)


def test_a_default_awareness_circle_has_radius_one_and_a_half_and_nothing_blocked():
    a = AwarenessCircle()
    assert close(a.radius, 1.5)
    assert a.blocked.shape == (ARC_SAMPLES,) and a.blocked.dtype == np.bool_
    assert not a.blocked.any()


def test_awareness_radius_must_be_positive_and_finite():
    assert close(AwarenessCircle(1e-6).radius, 1e-6)
    for v in (0.0, -1.0, float("inf")):
        with pytest.raises(ValueError, match=r"AwarenessCircle\.radius"):
            AwarenessCircle(v)


# ---------------------------------------------------------------- Limb


def test_a_limb_keeps_its_chain_read_only_and_starts_with_root_mid_and_tip_at_rest():
    joints = np.array(LEFT_LEG)
    limb = Limb(5, joints, "left", opposite=6, neighbours=(7, np.int64(8)), name="L1")
    joints[0, 0] = 99.0  # the caller's array is copied
    np.testing.assert_allclose(limb.rest_joints, LEFT_LEG, atol=ATOL_EXACT)
    assert not limb.rest_joints.flags.writeable
    np.testing.assert_allclose(limb.root, LEFT_LEG[0], atol=ATOL_EXACT)
    np.testing.assert_allclose(limb.mid, LEFT_LEG[1], atol=ATOL_EXACT)
    np.testing.assert_allclose(limb.tip, LEFT_LEG[2], atol=ATOL_EXACT)
    assert (limb.body, limb.side, limb.opposite, limb.neighbours, limb.name) == (5, "left", 6, (7, 8), "L1")
    assert all(type(n) is int for n in limb.neighbours)
    assert limb.bone_count == 2


def test_a_limb_chain_length_is_the_sum_of_its_bone_lengths():
    limb = Limb(1, LEFT_LEG, "left")
    expected = math.dist(LEFT_LEG[0], LEFT_LEG[1]) + math.dist(LEFT_LEG[1], LEFT_LEG[2])
    assert limb.chain_length == pytest.approx(expected, abs=ATOL_EXACT)


def test_a_limb_without_links_has_no_opposite_and_no_neighbours():
    limb = Limb(1, LEFT_LEG, "right")
    assert limb.opposite is None and limb.neighbours == () and limb.name == ""


def test_a_limb_default_hint_bends_the_knee_up_and_outward_of_the_mid_joint():
    limb = Limb(1, LEFT_LEG, "left")
    hip, knee = np.array(LEFT_LEG[0]), np.array(LEFT_LEG[1])
    expected = knee + (knee - hip) + np.array([0.0, np.linalg.norm(knee - hip), 0.0])
    np.testing.assert_allclose(limb.hint, expected, atol=ATOL_EXACT)
    custom = Limb(1, LEFT_LEG, "left", hint=(0.0, 5.0, 0.0))
    np.testing.assert_allclose(custom.hint, [0.0, 5.0, 0.0], atol=ATOL_EXACT)


def test_the_mid_joint_is_the_inner_joint_nearest_half_the_chain_length():
    assert mid_index(np.array(LEFT_LEG)) == 1
    chain = np.array([[0.0, 0, 0], [0.25, 0, 0], [0.75, 0, 0], [1.0, 0, 0]])  # a tie: 0.25 either side
    assert mid_index(chain) == 1  # ties go to the joint nearer the hip
    chain = np.array([[0.0, 0, 0], [0.2, 0, 0], [0.45, 0, 0], [1.0, 0, 0]])  # along: 0.2, 0.45
    assert mid_index(chain) == 2
    limb = Limb(1, chain, "left")
    np.testing.assert_allclose(limb.mid, chain[2], atol=ATOL_EXACT)


@pytest.mark.parametrize("k", [0, 1, 2])
def test_a_zero_length_bone_is_rejected_naming_the_limb_and_the_bone_index(k):
    joints = [[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0], [1.5, 0.0, 0.0]]
    joints[k + 1] = list(joints[k])
    for j in range(k + 2, 4):  # keep the later bones long
        joints[j] = [joints[j - 1][0] + 0.5, 0.0, 0.0]
    with pytest.raises(ValueError) as exc:
        Limb(1, joints, "left", name="hind-left")
    text = str(exc.value)
    assert f"bone {k} " in text and "'hind-left'" in text and "1 mm" in text


def test_a_bone_of_one_millimetre_or_less_is_rejected_and_a_longer_one_accepted():
    with pytest.raises(ValueError, match=r"bone 0 of limb 'x'"):
        Limb(1, [[0.0, 0, 0], [1e-3, 0, 0], [1.0, 0, 0]], "left", name="x")
    Limb(1, [[0.0, 0, 0], [1.1e-3, 0, 0], [1.0, 0, 0]], "left", name="x")


@pytest.mark.parametrize(
    "joints",
    [[[0.0, 0, 0], [1.0, 0, 0]], [[0.0, 0], [1.0, 0], [2.0, 0]], [0.0, 1.0, 2.0], np.zeros((3, 3, 1))],
    ids=["two joints", "2d points", "flat", "3d array"],
)
def test_rest_joints_that_are_not_at_least_three_3d_points_are_rejected_with_their_shape(joints):
    with pytest.raises(ValueError) as exc:
        Limb(1, joints, "left")
    assert "Limb.rest_joints must have shape (J, 3) with J >= 3" in str(exc.value)
    assert str(np.shape(joints)) in str(exc.value)


def test_non_finite_rest_joints_are_rejected():
    with pytest.raises(ValueError, match=r"Limb\.rest_joints must be finite"):
        Limb(1, [[0.0, 0, 0], [0.5, np.nan, 0], [1.0, 0, 0]], "left")


@pytest.mark.parametrize("side", ["up", "Left", "", None, "l"])
def test_a_side_other_than_left_or_right_is_rejected_naming_it(side):
    with pytest.raises(ValueError) as exc:
        Limb(1, LEFT_LEG, side)
    assert "Limb.side must be 'left' or 'right'" in str(exc.value) and repr(side) in str(exc.value)


@pytest.mark.parametrize("body", [1.0, "1", True, None, np.float64(2.0)])
def test_a_limb_body_that_is_not_an_int_entity_id_raises_type_error_naming_it(body):
    with pytest.raises(TypeError) as exc:
        Limb(body, LEFT_LEG, "left")
    assert "Limb.body must be an entity id (int)" in str(exc.value) and repr(body) in str(exc.value)


def test_a_numpy_integer_body_is_accepted_and_stored_as_a_python_int():
    limb = Limb(np.int64(4), LEFT_LEG, "left", opposite=np.int32(5))
    assert type(limb.body) is int and limb.body == 4
    assert type(limb.opposite) is int and limb.opposite == 5


@pytest.mark.parametrize(
    "kwargs, label",
    [
        ({"opposite": 2.0}, "Limb.opposite"),
        ({"opposite": False}, "Limb.opposite"),
        ({"neighbours": (3, "4")}, "Limb.neighbours"),
    ],
)
def test_opposite_and_neighbour_ids_must_be_ints(kwargs, label):
    with pytest.raises(TypeError, match=label):
        Limb(1, LEFT_LEG, "left", **kwargs)


def test_a_limb_hint_is_validated_like_any_packed_vector():
    with pytest.raises(ValueError, match=r"Limb\.hint must have shape \(3,\)"):
        Limb(1, LEFT_LEG, "left", hint=(0.0, 1.0))


# ---------------------------------------------------------------- TipConstraint and Target


def test_a_new_tip_constraint_is_planted_at_its_position_and_not_stepping():
    tc = TipConstraint((1.0, 0.0, 2.0))
    np.testing.assert_allclose(tc.position, [1.0, 0.0, 2.0], atol=ATOL_EXACT)
    assert tc.planted is True
    np.testing.assert_array_equal(tc.lift_off, np.zeros(3))
    np.testing.assert_array_equal(tc.destination, np.zeros(3))
    assert tc.progress == 0.0 and tc.duration == 0.0


def test_a_new_target_is_grounded_and_traversable_with_its_offsets():
    t = Target(rest_offset=(0.5, 0.0, 1.0), displacement=(0.0, 0.0, -0.2))
    np.testing.assert_allclose(t.rest_offset, [0.5, 0.0, 1.0], atol=ATOL_EXACT)
    np.testing.assert_allclose(t.displacement, [0.0, 0.0, -0.2], atol=ATOL_EXACT)
    np.testing.assert_array_equal(t.position, np.zeros(3))
    assert t.grounded is True and t.traversable is True
    with pytest.raises(ValueError, match=r"Target\.rest_offset must be finite"):
        Target(rest_offset=(np.inf, 0.0, 0.0))


# ---------------------------------------------------------------- KeyframeAnimation


def _clip(frames: int = 3, limbs: int = 2, joints: int = 3):
    data = np.arange(frames * limbs * joints * 3, dtype=float).reshape(frames, limbs, joints, 3)
    return SimpleNamespace(joints=data)


def test_a_keyframe_animation_starts_at_time_zero_at_rate_one_posed_at_the_first_frame():
    clip = _clip()
    k = KeyframeAnimation(clip)
    assert k.time == 0.0 and close(k.rate, 1.0)
    np.testing.assert_array_equal(k.origin, np.zeros(3))
    np.testing.assert_array_equal(k.pose, clip.joints[0])
    k.pose[0, 0, 0] = -1.0  # its pose is its own copy
    assert clip.joints[0, 0, 0, 0] == 0.0


def test_keyframe_time_and_rate_ranges_are_enforced():
    assert close(KeyframeAnimation(_clip(), rate=0.0).rate, 0.0)
    assert close(KeyframeAnimation(_clip(), rate=100.0).rate, 100.0)
    for kwargs, label in [({"rate": -0.1}, "rate"), ({"rate": 100.5}, "rate"), ({"time": -1e-3}, "time")]:
        with pytest.raises(ValueError, match=rf"KeyframeAnimation\.{label}"):
            KeyframeAnimation(_clip(), **kwargs)


# ---------------------------------------------------------------- Follow


def test_a_follow_keeps_its_leader_and_spacing():
    f = Follow(leader=3, spacing=1.25)
    assert f.leader == 3 and f.spacing == pytest.approx(1.25, abs=ATOL_EXACT)
    assert Follow(np.int64(2), 0.01).leader == 2


@pytest.mark.parametrize("leader", [1.0, "1", True, None])
def test_a_follow_leader_that_is_not_an_int_entity_id_raises_type_error_naming_it(leader):
    with pytest.raises(TypeError) as exc:
        Follow(leader, 1.0)
    assert "Follow.leader must be an entity id (int)" in str(exc.value) and repr(leader) in str(exc.value)


@pytest.mark.parametrize("spacing", [0.0, -0.5, float("nan"), float("inf")])
def test_a_follow_spacing_that_is_not_a_positive_finite_number_raises_value_error_naming_it(spacing):
    with pytest.raises(ValueError) as exc:
        Follow(1, spacing)
    assert "Follow.spacing must be a finite number > 0" in str(exc.value) and repr(spacing) in str(exc.value)


# ---------------------------------------------------------------- known bugs


@pytest.mark.parametrize("spacing", ["2", None])
def test_a_follow_spacing_that_is_not_a_number_raises_type_error_naming_the_field(spacing):
    with pytest.raises(TypeError) as exc:
        Follow(1, spacing)
    assert "Follow.spacing" in str(exc.value) and repr(spacing) in str(exc.value)


# ---------------------------------------------------------------- imports


@pytest.mark.parametrize("module", ["ecs_loco.components", "ecs_loco.systems"])
def test_the_components_and_systems_packages_can_be_imported_first_in_a_fresh_interpreter(module):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.run(
        [sys.executable, "-c", f"import {module}"], cwd=REPO, env=env, capture_output=True, text=True, timeout=120
    )
    assert proc.returncode == 0, proc.stderr
