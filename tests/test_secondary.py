"""Secondary-motion kernels (ecs_loco.core.secondary) against slow scalar twins, on seeded inputs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ecs_loco.core.secondary import (
    align_rotations,
    axis_rotations,
    ease,
    lag_tip,
    spring_step,
)

ATOL_EXACT = 1e-12
ATOL_ROUNDING = 1e-9


def _scalar_spring(x, v, t, f, z, dt, vt):
    k = (2 * math.pi * f) ** 2
    c = 2 * z * 2 * math.pi * f
    v1 = (v - dt * k * (x - t) + dt * c * vt) / (1 + dt * c + dt * dt * k)
    return x + dt * v1, v1


def test_spring_step_matches_its_scalar_twin_element_by_element():
    rng = np.random.default_rng(0)
    x, v, t, vt = (rng.normal(size=(5, 4, 3)) for _ in range(4))
    f = rng.uniform(0.1, 8.0, size=(5, 4))
    z = rng.uniform(0.0, 2.0, size=(5, 4))
    got_x, got_v = spring_step(x, v, t, f, z, 0.02, vt)
    for idx in np.ndindex(5, 4, 3):
        ex, ev = _scalar_spring(x[idx], v[idx], t[idx], f[idx[:2]], z[idx[:2]], 0.02, vt[idx])
        assert got_x[idx] == pytest.approx(ex, abs=ATOL_ROUNDING)
        assert got_v[idx] == pytest.approx(ev, abs=ATOL_ROUNDING)


@pytest.mark.parametrize("dt", [1.0 / 240.0, 1.0 / 60.0, 0.5, 10.0, 1e6])
def test_a_spring_settles_on_its_target_without_growing_for_any_step(dt):
    rng = np.random.default_rng(1)
    x, v = rng.normal(size=(20, 3)) * 5.0, rng.normal(size=(20, 3)) * 5.0
    target = rng.normal(size=(20, 3))
    energy = lambda x, v: np.sum((x - target) ** 2, -1) * (2 * np.pi * 2.0) ** 2 + np.sum(v**2, -1)  # noqa: E731
    e0 = energy(x, v)
    for _ in range(max(math.ceil(20.0 / dt), 50)):
        x, v = spring_step(x, v, target, 2.0, 0.5, dt)
        assert np.all(np.isfinite(x)) and np.all(energy(x, v) <= e0 * (1 + 1e-9))
    np.testing.assert_allclose(x, target, atol=1e-6)


def test_a_spring_follows_a_steadily_moving_target_without_lag():
    target, vel = np.zeros(3), np.array([1.5, 0.0, -0.3])
    x, v = target.copy(), vel.copy()
    for _ in range(200):
        target = target + vel / 60.0
        x, v = spring_step(x, v, target, 2.0, 0.5, 1.0 / 60.0, vel)
    np.testing.assert_allclose(x, target, atol=1e-9)


def test_ease_is_the_exact_first_order_lag_and_never_overshoots():
    rng = np.random.default_rng(2)
    a, b = rng.normal(size=50), rng.normal(size=50)
    tau = rng.uniform(0.0, 2.0, size=50)
    tau[:5] = 0.0
    for dt in (0.0, 0.01, 1.0, 1e9):
        got = ease(a, b, tau, dt)
        for i in range(50):
            keep = math.exp(-dt / tau[i]) if tau[i] > 0 else 0.0
            assert got[i] == pytest.approx(b[i] + (a[i] - b[i]) * keep, abs=ATOL_EXACT)
        assert np.all(np.abs(got - b) <= np.abs(a - b) + ATOL_EXACT)


def _scalar_lag(anchor, tip, vel, target, f, z, max_angle, dt, vt):
    x, v = [], []
    for k in range(3):
        xk, vk = _scalar_spring(tip[k], vel[k], target[k], f, z, dt, vt[k])
        x.append(xk)
        v.append(vk)
    t = [target[k] - anchor[k] for k in range(3)]
    length = math.sqrt(sum(c * c for c in t))
    td = [c / length for c in t]
    d = [x[k] - anchor[k] for k in range(3)]
    dn = math.sqrt(sum(c * c for c in d))
    dd = [c / dn for c in d]
    cos_a = max(-1.0, min(1.0, sum(p * q for p, q in zip(dd, td))))
    angle = math.acos(cos_a)
    if angle > max_angle:
        perp = [dd[k] - cos_a * td[k] for k in range(3)]
        pn = math.sqrt(sum(c * c for c in perp))
        dd = [math.cos(max_angle) * td[k] + math.sin(max_angle) * perp[k] / pn for k in range(3)]
    radial = sum(v[k] * dd[k] for k in range(3))
    return [anchor[k] + dd[k] * length for k in range(3)], [v[k] - radial * dd[k] for k in range(3)]


def test_lag_tip_matches_its_scalar_twin_keeps_the_bone_length_and_the_angle_limit():
    rng = np.random.default_rng(3)
    n = 40
    anchor = rng.normal(size=(n, 3))
    target = anchor + rng.normal(size=(n, 3))
    tip = anchor + rng.normal(size=(n, 3))
    vel, vt = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    max_angle = np.radians(40.0)
    x, v = lag_tip(anchor, tip, vel, target, 2.0, 0.5, max_angle, 0.05, vt)
    for i in range(n):
        ex, ev = _scalar_lag(anchor[i], tip[i], vel[i], target[i], 2.0, 0.5, max_angle, 0.05, vt[i])
        np.testing.assert_allclose(x[i], ex, atol=ATOL_ROUNDING)
        np.testing.assert_allclose(v[i], ev, atol=ATOL_ROUNDING)
    np.testing.assert_allclose(np.linalg.norm(x - anchor, axis=1), np.linalg.norm(target - anchor, axis=1), atol=ATOL_ROUNDING)
    d, t = x - anchor, target - anchor
    cos = (d * t).sum(1) / np.linalg.norm(d, axis=1) / np.linalg.norm(t, axis=1)
    assert np.all(np.arccos(np.clip(cos, -1, 1)) <= max_angle + 1e-9)


def test_lag_tip_snaps_a_broken_state_to_its_target():
    anchor = np.zeros((3, 3))
    target = np.array([[0.0, 0.0, -1.0]] * 3)
    tip = np.array([[np.nan, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    vel = np.array([[0.0, 0.0, 0.0], [np.inf, 0.0, 0.0], [0.0, 0.0, 0.0]])
    x, v = lag_tip(anchor, tip, vel, target, 2.0, 0.5, np.pi, 1.0 / 60.0)
    assert np.all(np.isfinite(x)) and np.all(np.isfinite(v))
    np.testing.assert_allclose(x[:2], target[:2], atol=ATOL_EXACT)
    np.testing.assert_allclose(np.linalg.norm(x, axis=1), 1.0, atol=ATOL_ROUNDING)


def test_align_and_axis_rotations_are_proper_rotations_that_do_what_they_say():
    rng = np.random.default_rng(6)
    a, b = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    b[0] = -a[0]
    R = align_rotations(a, b)
    np.testing.assert_allclose(R @ np.swapaxes(R, -1, -2), np.broadcast_to(np.eye(3), R.shape), atol=ATOL_ROUNDING)
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=ATOL_ROUNDING)
    got = np.einsum("nij,nj->ni", R, a / np.linalg.norm(a, axis=1, keepdims=True))
    np.testing.assert_allclose(got, b / np.linalg.norm(b, axis=1, keepdims=True), atol=1e-9)
    Ry = axis_rotations(np.array([0.0, 1.0, 0.0]), 0.3)
    np.testing.assert_allclose(Ry @ [0.0, 0.0, 1.0], [math.sin(0.3), 0.0, math.cos(0.3)], atol=ATOL_EXACT)
