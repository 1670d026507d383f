"""Movement's and Anchoring's batched kernels on their numpy path: what each rule promises, row by row."""

from __future__ import annotations

import numpy as np

from ecs_loco.core import jit
from ecs_loco.core.follow import follow_leaders
from ecs_loco.core.footing import fade_stagger, walk_leads
from ecs_loco.core.motion import asked_motion, eased_motion


def test_followers_stand_their_spacing_behind_their_leader_and_face_it():
    rng = np.random.default_rng(3)
    pos = rng.normal(size=(6, 3)) * 2.0
    yaw = np.zeros(6)
    leader = np.array([-1, 0, 1, -1, 3, 4])
    spacing = np.array([0.0, 0.5, 0.7, 0.0, 1.1, 0.9])
    levels = [np.array([1, 4]), np.array([2, 5])]
    with jit.use(False):
        p, y = follow_leaders(pos.copy(), yaw.copy(), leader, spacing, levels, None)
    for b in (1, 2, 4, 5):
        back = p[b, [0, 2]] - p[leader[b], [0, 2]]
        assert np.isclose(np.hypot(*back), spacing[b])
        # Facing the leader: the heading (sin yaw, cos yaw) points from the section to its leader.
        assert np.allclose([np.sin(y[b]), np.cos(y[b])], -back / np.hypot(*back))
    assert np.array_equal(p[:, 1], pos[:, 1]) and np.array_equal(p[[0, 3]], pos[[0, 3]])


def test_a_section_on_its_leader_falls_back_behind_the_leader_s_heading():
    pos = np.array([[1.0, 0.0, 2.0], [1.0, 0.3, 2.0]])
    yaw = np.array([0.5, 0.0])
    with jit.use(False):
        p, y = follow_leaders(pos, yaw, np.array([-1, 0]), np.array([0.0, 0.8]), [np.array([1])], None)
    assert np.allclose(p[1, [0, 2]], [1.0 - 0.8 * np.sin(0.5), 2.0 - 0.8 * np.cos(0.5)])
    assert np.isclose(y[1], 0.5)


def test_the_asked_direction_is_at_most_one_long_and_sprinting_multiplies_the_speed():
    with jit.use(False):
        local, speed, moving = asked_motion(np.array([1.0, 0.0, 0.3]), np.array([1.0, 0.0, 0.4]),
                                            np.array([False, True, True]), np.array([2.0, 2.0, 2.0]),
                                            np.array([1.5, 1.5, 1.5]), np.array([1.0, 2.0, 1.0]))
    assert np.allclose(np.linalg.norm(local, axis=1), [1.0, 0.0, 0.5])
    assert np.allclose(local[0], [-np.sqrt(0.5), 0.0, np.sqrt(0.5)])  # strafe right is -X
    assert np.allclose(speed, [2.0, 1.5, 3.0])
    assert moving.tolist() == [True, False, True]


def test_eased_motion_moves_leaders_toward_the_intent_and_holds_followers_still():
    n = 3
    local = np.array([[0.0, 0.0, 1.0]] * n)
    one, zero = np.ones(n), np.zeros(n)
    with jit.use(False):
        vel, rate = eased_motion(local, 2.0 * one, one, zero, one, 0.25 * one, np.zeros((n, 3)), zero,
                                 np.array([False, True, False]), one, 0.5 * one, np.array([True, True, False]))
    assert np.allclose(vel, [[0.0, 0.0, 0.5], [0.0, 0.0, 2.0], [0.0, 0.0, 0.0]])  # eased; a blocked arc at once
    assert np.allclose(rate, [-0.125, -0.125, 0.0])


def test_a_walk_leads_its_targets_half_a_step_at_full_speed_and_none_standing():
    velocity = np.array([[0.0, 0.0, 2.0], [0.0, 0.0, 0.0]])
    with jit.use(False):
        lead = walk_leads(velocity, np.array([1.0, 1.0]), np.array([2.0, 0.0]), np.array([1.0, 1.0]),
                          np.array([False, False]), np.array([1.5, 1.5]), np.array([0.6, 0.6]), np.array([0, 0, 1]))
    assert np.allclose(lead, [[0.0, 0.0, 0.3], [0.0, 0.0, 0.3], [0.0, 0.0, 0.0]])


def test_a_full_fade_takes_the_whole_turned_displacement_away():
    base = np.array([[1.0, 5.0, 1.0]])
    with jit.use(False):
        out = fade_stagger(base.copy(), np.array([1.0]), np.array([0.0]), np.array([1.0]), np.array([0]),
                           np.array([[0.0, 0.0, 0.2]]))
    # Yaw 90°: the body's +Z displacement lies along world +X.
    assert np.allclose(out, [[0.8, 5.0, 1.0]])
