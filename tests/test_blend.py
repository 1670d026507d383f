"""Pose blends between ticks (ecs_loco.core.blend) against scalar twins, on seeded random poses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecs_loco.core import blend
from tests.test_rotations import _rodrigues

# ---------------------------------------------------------------------- scalar twins (one row at a time)


def _mat_vec(R, v):
    return [sum(R[i][k] * v[k] for k in range(3)) for i in range(3)]


def chain_twin(j0, j1, t):
    """Root lerped; each segment rotated about its own normal by t of its angle, its length lerped."""
    out = [[j0[0][k] + t * (j1[0][k] - j0[0][k]) for k in range(3)]]
    for a0, b0, a1, b1 in zip(j0[:-1], j0[1:], j1[:-1], j1[1:]):
        d0 = [b0[k] - a0[k] for k in range(3)]
        d1 = [b1[k] - a1[k] for k in range(3)]
        l0, l1 = math.sqrt(sum(x * x for x in d0)), math.sqrt(sum(x * x for x in d1))
        u0, u1 = [x / l0 for x in d0], [x / l1 for x in d1]
        axis = [u0[1] * u1[2] - u0[2] * u1[1], u0[2] * u1[0] - u0[0] * u1[2], u0[0] * u1[1] - u0[1] * u1[0]]
        s = math.sqrt(sum(x * x for x in axis))
        angle = math.atan2(s, sum(p * q for p, q in zip(u0, u1)))
        u = u0 if s < 1e-12 else _mat_vec(_rodrigues([x / s for x in axis], t * angle), u0)
        length = l0 + t * (l1 - l0)
        out.append([out[-1][k] + length * u[k] for k in range(3)])
    return out


def _small_turns(rng, n, max_angle):
    axis = rng.normal(size=(n, 3))
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)
    return np.array([_rodrigues(a, th) for a, th in zip(axis, rng.uniform(0, max_angle, n))])


# ---------------------------------------------------------------------- joint chains


def _chains(rng, n, joints=4):
    """Two poses of ``n`` chains whose bones keep their lengths, turned by up to ~40 degrees."""
    lengths = rng.uniform(0.2, 0.8, (n, joints - 1))
    u0 = rng.normal(size=(n, joints - 1, 3))
    u0 /= np.linalg.norm(u0, axis=-1, keepdims=True)
    turn = _small_turns(rng, n * (joints - 1), 0.7).reshape(n, joints - 1, 3, 3)
    u1 = np.einsum("nkij,nkj->nki", turn, u0)
    root0 = rng.normal(size=(n, 3))
    root1 = root0 + rng.normal(scale=0.03, size=(n, 3))
    j0 = np.concatenate([root0[:, None], root0[:, None] + np.cumsum(u0 * lengths[..., None], axis=1)], axis=1)
    j1 = np.concatenate([root1[:, None], root1[:, None] + np.cumsum(u1 * lengths[..., None], axis=1)], axis=1)
    return j0, j1, lengths


def test_blended_chains_match_the_scalar_twin_on_seeded_poses():
    rng = np.random.default_rng(19)
    j0, j1, _ = _chains(rng, 40)
    t = rng.uniform(0, 1, 40)
    got = blend.blend_chains(j0, j1, t)
    want = np.array([chain_twin(a.tolist(), b.tolist(), float(s)) for a, b, s in zip(j0, j1, t)])
    assert got.shape == j0.shape
    assert np.abs(got - want).max() < 1e-12


def test_blended_bones_keep_their_lengths_exactly():
    j0, j1, lengths = _chains(np.random.default_rng(7), 50, joints=5)
    for t in (0.0, 0.1, 0.5, 0.93, 1.0):
        got = blend.blend_chains(j0, j1, t)
        assert np.abs(np.linalg.norm(np.diff(got, axis=1), axis=-1) - lengths).max() < 1e-13


def test_a_chain_blend_ends_at_the_two_ticks_and_lerps_the_root():
    j0, j1, _ = _chains(np.random.default_rng(11), 10)
    assert np.abs(blend.blend_chains(j0, j1, 0.0) - j0).max() < 1e-13
    assert np.abs(blend.blend_chains(j0, j1, 1.0) - j1).max() < 1e-12
    mid = blend.blend_chains(j0, j1, 0.5)
    assert np.abs(mid[:, 0] - 0.5 * (j0[:, 0] + j1[:, 0])).max() < 1e-15


def test_a_linear_blend_would_shorten_turning_bones_where_this_one_does_not():
    j0 = np.array([[[0.0, 0, 0], [1.0, 0, 0]]])
    j1 = np.array([[[0.0, 0, 0], [0.0, 1.0, 0]]])  # a quarter turn in one tick
    mid = blend.blend_chains(j0, j1, 0.5)
    assert np.linalg.norm(mid[0, 1]) == pytest.approx(1.0, abs=1e-15)
    assert np.linalg.norm(0.5 * (j0 + j1)[0, 1]) == pytest.approx(math.sqrt(0.5))
    assert np.allclose(mid[0, 1], [math.sqrt(0.5), math.sqrt(0.5), 0.0])


def test_padded_and_opposite_segments_stay_finite_and_padding_stays_on_the_tip():
    j0 = np.array([[[0.0, 0, 0], [0.0, 0, 1.0], [0.0, 0, 1.0]],      # last joint repeats the tip (padding)
                   [[0.0, 0, 0], [0.0, 0, 1.0], [0.0, 0, 2.0]]])
    j1 = np.array([[[0.0, 0, 0], [0.0, 0, 1.0], [0.0, 0, 1.0]],
                   [[0.0, 0, 0], [0.0, 0, 1.0], [0.0, 0, 0.0]]])    # the second bone turned right round
    got = blend.blend_chains(j0, j1, np.array([0.4, 0.5]))
    assert np.all(np.isfinite(got))
    assert np.array_equal(got[0, 2], got[0, 1])
    assert np.linalg.norm(got[1, 2] - got[1, 1]) == pytest.approx(1.0)


def test_per_chain_fractions_broadcast_over_a_batch_of_creatures():
    j0, j1, _ = _chains(np.random.default_rng(2), 12)
    j0, j1 = j0.reshape(3, 4, 4, 3), j1.reshape(3, 4, 4, 3)
    t = np.array([0.0, 0.5, 1.0])
    got = blend.blend_chains(j0, j1, t[:, None])
    assert np.abs(got[0] - j0[0]).max() < 1e-13 and np.abs(got[2] - j1[2]).max() < 1e-12
    assert np.abs(got[1] - blend.blend_chains(j0[1], j1[1], 0.5)).max() < 1e-15


def test_bad_fractions_and_mismatched_poses_are_refused_by_name():
    j0, j1, _ = _chains(np.random.default_rng(0), 2)
    with pytest.raises(ValueError, match="t must lie within"):
        blend.blend_chains(j0, j1, 1.5)
    with pytest.raises(ValueError, match="blend_chains"):
        blend.blend_chains(j0, j1[:1], 0.5)
    with pytest.raises(ValueError, match="lerp"):
        blend.lerp(np.zeros((2, 3)), np.zeros((3, 3)), 0.5)
