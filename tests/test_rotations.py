"""Quaternions and rotation slerp (ecs_loco.core.rotations) against scalar twins, on seeded rotations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecs_loco.core.rotations import matrix_quaternions, quaternion_matrices, slerp_quaternions, slerp_rotations

# ---------------------------------------------------------------------- scalar twins (one row at a time)


def _mat_mul(A, B):
    return [[sum(A[i][k] * B[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def _rodrigues(axis, angle):
    x, y, z = axis
    c, s, C = math.cos(angle), math.sin(angle), 1.0 - math.cos(angle)
    return [[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
            [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
            [z * x * C - y * s, z * y * C + x * s, c + z * z * C]]


def _axis_angle_rotations(axes, angles):
    return np.array([_rodrigues(a / np.linalg.norm(a), th) for a, th in zip(axes, angles)])


def slerp_twin(R0, R1, t):
    """R0 @ exp(t log(R0^T R1)) by axis and angle (angles well below a half turn)."""
    R0T = [[R0[j][i] for j in range(3)] for i in range(3)]
    rel = _mat_mul(R0T, R1)
    angle = math.acos(max(-1.0, min(1.0, (rel[0][0] + rel[1][1] + rel[2][2] - 1.0) / 2.0)))
    if angle < 1e-12:
        return R0
    axis = [rel[2][1] - rel[1][2], rel[0][2] - rel[2][0], rel[1][0] - rel[0][1]]
    n = math.sqrt(sum(a * a for a in axis))
    return _mat_mul(R0, _rodrigues([a / n for a in axis], t * angle))


def _scalar_slerp(qa, qb, t):
    d = sum(a * b for a, b in zip(qa, qb))
    if d < 0:
        qb, d = [-b for b in qb], -d
    theta = math.acos(min(1.0, d))
    if math.sin(theta) < 1e-6:
        q = [a * (1 - t) + b * t for a, b in zip(qa, qb)]
    else:
        s = math.sin(theta)
        q = [a * math.sin((1 - t) * theta) / s + b * math.sin(t * theta) / s for a, b in zip(qa, qb)]
    n = math.sqrt(sum(c * c for c in q))
    return [c / n for c in q]


def _random_rotations(rng, n):
    return _axis_angle_rotations(rng.normal(size=(n, 3)), rng.uniform(0.0, math.pi, n))


def _half_turn_axes():
    """Every axis with components in {-1, 0, 1}, (-1, 2, 3), and seeded random ones."""
    axes = [np.array(v, float) - 1.0 for v in np.ndindex(3, 3, 3) if np.any(np.array(v) != 1)]
    axes.append(np.array([-1.0, 2.0, 3.0]))
    axes += list(np.random.default_rng(17).normal(size=(20, 3)))
    return np.array([a / np.linalg.norm(a) for a in axes])


def _angle(A, B):
    return np.arccos(np.clip((np.trace(np.swapaxes(A, -1, -2) @ B, axis1=-2, axis2=-1) - 1) / 2, -1, 1))


# ---------------------------------------------------------------------- matrices and quaternions


def test_quaternion_matrices_match_the_axis_angle_twin_in_xyzw_order():
    rng = np.random.default_rng(2)
    axes, angles = rng.normal(size=(100, 3)), rng.uniform(0.0, 2.0 * math.pi, 100)
    unit = axes / np.linalg.norm(axes, axis=1, keepdims=True)
    q = np.concatenate([unit * np.sin(angles / 2)[:, None], np.cos(angles / 2)[:, None]], axis=1)
    assert np.abs(quaternion_matrices(3.0 * q) - _axis_angle_rotations(axes, angles)).max() < 1e-12


def test_matrix_quaternions_round_trip_every_rotation_including_half_turns():
    rng = np.random.default_rng(4)
    R = np.concatenate([_random_rotations(rng, 200), np.eye(3)[None]])
    q = matrix_quaternions(R)
    assert np.all(q[:, 3] >= 0) and np.abs(np.linalg.norm(q, axis=1) - 1.0).max() < 1e-12
    assert np.abs(quaternion_matrices(q) - R).max() < 1e-12
    assert np.array_equal(matrix_quaternions(np.eye(3)), [0.0, 0.0, 0.0, 1.0])
    axes = _half_turn_axes()
    half = _axis_angle_rotations(axes, np.full(len(axes), math.pi))
    q = matrix_quaternions(half)
    assert np.abs(quaternion_matrices(q) - half).max() < 1e-12
    # A half turn's quaternion is its axis (w = 0), up to sign.
    assert np.abs(np.abs((q[:, :3] * axes).sum(-1)) - 1.0).max() < 1e-12 and np.abs(q[:, 3]).max() < 1e-12


def test_quaternions_keep_any_batch_shape():
    R = _random_rotations(np.random.default_rng(8), 24).reshape(2, 3, 4, 3, 3)
    q = matrix_quaternions(R)
    assert q.shape == (2, 3, 4, 4) and quaternion_matrices(q).shape == R.shape
    assert np.array_equal(q[1, 2], matrix_quaternions(R[1, 2]))


# ---------------------------------------------------------------------- slerp


def test_slerp_quaternions_match_the_scalar_twin_along_the_shorter_arc():
    rng = np.random.default_rng(5)
    q0 = rng.normal(size=(40, 4))
    q0 /= np.linalg.norm(q0, axis=1, keepdims=True)
    q1 = rng.normal(size=(40, 4))
    q1 /= np.linalg.norm(q1, axis=1, keepdims=True)
    q1[:5] = -q0[:5] + 1e-9  # the same rotation from the other hemisphere: the small-angle fallback
    q1[5:10] = q0[5:10]
    t = rng.uniform(0.0, 1.0, 40)
    got = slerp_quaternions(q0, q1, t)
    want = np.array([_scalar_slerp(list(a), list(b), s) for a, b, s in zip(q0, q1, t)])
    assert np.abs(got - want).max() < 1e-12
    assert np.all((got * q0).sum(-1) >= np.minimum(np.abs((q0 * q1).sum(-1)), 1.0) - 1e-12)  # never the long way


def test_slerped_rotations_match_the_axis_angle_twin_on_seeded_poses():
    rng = np.random.default_rng(19)
    R0 = _random_rotations(rng, 64)
    R1 = R0 @ _axis_angle_rotations(rng.normal(size=(64, 3)), rng.uniform(0.0, 2.5, 64))
    t = rng.uniform(0, 1, 64)
    got = slerp_rotations(R0, R1, t)
    want = np.array([slerp_twin(a.tolist(), b.tolist(), float(s)) for a, b, s in zip(R0, R1, t)])
    assert np.abs(got - want).max() < 1e-12
    assert np.abs(got @ np.swapaxes(got, -1, -2) - np.eye(3)).max() < 1e-13
    assert np.all(np.abs(np.linalg.det(got) - 1.0) < 1e-13)


def test_slerp_rotations_is_exact_at_its_ends_and_turns_at_a_constant_rate():
    rng = np.random.default_rng(3)
    R0, R1 = _random_rotations(rng, 30), _random_rotations(rng, 30)
    assert np.array_equal(slerp_rotations(R0, R1, 0.0), R0) and np.array_equal(slerp_rotations(R0, R1, 1.0), R1)
    ends = np.where(np.arange(30) % 2 == 0, 0.0, 1.0)
    assert np.array_equal(slerp_rotations(R0, R1, ends), np.where(ends[:, None, None] == 0.0, R0, R1))
    total = _angle(R0, R1)
    for t in (0.25, 0.5, 0.8):
        Rt = slerp_rotations(R0, R1, t)
        assert np.allclose(_angle(R0, Rt), t * total, atol=1e-7)
        assert np.allclose(_angle(Rt, R1), (1 - t) * total, atol=1e-7)


def test_identical_rotations_blend_to_themselves():
    R = _random_rotations(np.random.default_rng(1), 8)
    assert np.abs(slerp_rotations(R, R, 0.37) - R).max() < 1e-13


def test_bad_shapes_and_fractions_are_refused_by_name():
    with pytest.raises(ValueError, match=r"R must have shape \(\.\.\., 3, 3\), got shape \(4, 4\)"):
        matrix_quaternions(np.eye(4))
    with pytest.raises(ValueError, match="q must have shape"):
        quaternion_matrices(np.zeros(3))
    with pytest.raises(ValueError, match="R1 must have shape"):
        slerp_rotations(np.eye(3), np.eye(4), 0.5)
    with pytest.raises(ValueError, match="q0 must have shape"):
        slerp_quaternions(np.zeros(3), np.zeros(4), 0.5)
    with pytest.raises(ValueError, match="t must lie within"):
        slerp_rotations(np.eye(3), np.eye(3), 1.5)
