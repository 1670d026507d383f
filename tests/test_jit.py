"""The optional compiled kernels (numba) against their numpy references: equal bit for bit.

Every twin in the registry (:data:`ecs_loco.core.jit.TWINS`) runs on the inputs
its generator below makes (seeded random rows and the degenerate corners the
reference guards) and must return the reference's bytes. A twin registered
without a generator fails the suite. Skipped where numba is not installed; the
numpy kernels are tested on their own everywhere else.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("numba")

from ecs_loco.bench import crowd  # noqa: E402
from ecs_loco.bench import twins as bench_twins  # noqa: E402
from ecs_loco.components import AwarenessCircle, TipConstraint, Transform  # noqa: E402
from ecs_loco.core import clip, foothold_score, frames, ik, jit, reach, schedule, support  # noqa: E402
from ecs_loco.core.rhythm import WaveKnobs  # noqa: E402
from ecs_loco.core import anchor  # noqa: E402
from ecs_loco.core.terrain import Terrain  # noqa: E402
from ecs_loco.systems.arc_limit import SQUARE_MARGIN, ArcLimit  # noqa: E402

Case = tuple[tuple, dict]
#: Registry name -> a function of a seeded generator giving ``{case name: (args, kwargs)}``.
INPUTS: dict[str, Callable[[np.random.Generator], dict[str, Case]]] = {}


def inputs(name: str):
    def register(make):
        INPUTS[name] = make
        return make
    return register


def _copy(x):
    """Fresh copies of the arrays in ``x`` (kernels may write into an ``out`` argument)."""
    if isinstance(x, np.ndarray):
        return x.copy()
    if isinstance(x, tuple) and hasattr(x, "_fields"):  # a NamedTuple of settings
        return type(x)(*(_copy(y) for y in x))
    if isinstance(x, (tuple, list)):
        return type(x)(_copy(y) for y in x)
    if isinstance(x, dict):
        return {k: _copy(v) for k, v in x.items()}
    return x


def _bytes(a: np.ndarray) -> bytes:
    """The array's bytes with every NaN made one NaN (NaN's sign and payload carry no value)."""
    if a.dtype.kind in "fc":
        a = np.where(np.isnan(a), np.nan, a)
    return a.tobytes()


def _same(want, got) -> bool:
    """Equal type, shape, dtype and bytes: -0.0 differs from 0.0 (the fingerprint hashes bytes), NaN equals NaN."""
    if isinstance(want, (tuple, list)):
        return isinstance(got, type(want)) and len(want) == len(got) and all(_same(a, b) for a, b in zip(want, got))
    if isinstance(want, np.ndarray):
        return (isinstance(got, np.ndarray) and want.shape == got.shape and want.dtype == got.dtype
                and _bytes(want) == _bytes(got))
    if isinstance(want, float):
        return type(got) is float and _bytes(np.array(want)) == _bytes(np.array(got))
    return type(want) is type(got) and want == got


def _both(fn, *args, **kwargs):
    with jit.use(False):
        want = fn(*_copy(args), **_copy(kwargs))
    with jit.use(True):
        got = fn(*_copy(args), **_copy(kwargs))
    return want, got


# ---------------------------------------------------------------------------
# Input generators, one per registered twin
# ---------------------------------------------------------------------------

@inputs("ecs_loco.core.vec.distance")
def _distance(rng):
    a, b = rng.normal(size=(2, 5000, 3)) * rng.uniform(1e-8, 1e8, (5000, 1))
    a[:3] = b[:3]  # zero length
    a[3] = -0.0
    b[3] = 0.0
    return {"rows": ((a, b), {}), "one point against rows": ((a, b[0]), {}), "lists": ((a[:4].tolist(), b[:4]), {})}


@inputs("ecs_loco.core.vec.where_rows")
def _where_rows(rng):
    a, b = rng.normal(size=(2, 3000, 3))
    a[:5] = -0.0
    b[5:10] = np.nan
    mask = rng.random(3000) < 0.5
    return {"rows": ((mask, a, b), {}), "float32 rows": ((mask, a.astype(np.float32), b.astype(np.float32)), {})}


@inputs("ecs_loco.core.vec.all_equal")
def _all_equal(rng):
    a = rng.normal(size=900)
    late = a.copy()
    late[-1] += 1e-16 * late[-1] + 1e-300
    nan = a.copy()
    nan[400] = np.nan
    zero, signed = a.copy(), a.copy()
    zero[7], signed[7] = 0.0, -0.0
    return {"equal": ((a, a.copy()), {}), "last differs": ((a, late), {}), "NaN": ((nan, nan.copy()), {}),
            "signed zero": ((zero, signed), {}), "empty": ((a[:0], a[:0].copy()), {}),
            "integers": ((np.arange(9), np.arange(9)), {})}


def _angles(rng, n):
    yaw, pitch, roll = rng.uniform(-7, 7, (3, n))
    yaw[:5] = [0.0, -0.0, np.pi, -np.pi, 1e-300]
    pitch[5:10] = 1e5 * rng.normal(size=5)
    return yaw, pitch, roll


@inputs("ecs_loco.core.frames.rotation_from_trig")
def _rotation_from_trig(rng):
    yaw, pitch, roll = _angles(rng, 4000)
    trig = (np.cos(yaw), np.sin(yaw), np.cos(pitch), -np.sin(pitch), np.cos(roll), np.sin(roll))
    return {"bodies": (trig, {}), "a grid of bodies": (tuple(t.reshape(40, 100) for t in trig), {})}


def _transform_args(rng):
    R = frames.body_rotation(*_angles(rng, 300))
    p = rng.normal(size=(300, 3))
    index = rng.integers(0, 300, 2400)
    return R, p, index, [rng.normal(size=(2400, 3)) for _ in range(3)]


@inputs("ecs_loco.core.frames.transform_rows")
def _transform_rows(rng):
    R, p, index, vs = _transform_args(rng)
    return {"limbs": ((R, p, index, vs[0]), {}), "float32 points": ((R, p, index, vs[0].astype(np.float32)), {})}


@inputs("ecs_loco.core.frames.transform_rows_many")
def _transform_rows_many(rng):
    R, p, index, vs = _transform_args(rng)
    return {"three sets": ((R, p, index, vs), {}), "none": ((R, p, index, []), {})}


def _chains(rng, n):
    """Random two-bone chains with every degenerate corner the solver guards, each in a tenth of the rows."""
    A = rng.normal(size=(n, 3))
    B = A + rng.normal(size=(n, 3))
    C = B + rng.normal(size=(n, 3))
    T = A + 1.5 * rng.normal(size=(n, 3))
    H = A + rng.normal(size=(n, 3))
    k = n // 10
    C[:k] = B[:k] + (B[:k] - A[:k]) * rng.uniform(-2, 2, (k, 1))  # straight or folded flat
    B[k : 2 * k] = A[k : 2 * k]  # no upper bone
    T[2 * k : 3 * k] = A[2 * k : 3 * k]  # target on the root
    H[3 * k : 4 * k] = A[3 * k : 4 * k] + 0.5 * (T[3 * k : 4 * k] - A[3 * k : 4 * k])  # hint on the aim line
    C[4 * k : 5 * k] = B[4 * k : 5 * k]  # no lower bone
    T[5 * k : 6 * k] = A[5 * k : 6 * k] + 10.0 * (T[5 * k : 6 * k] - A[5 * k : 6 * k])  # out of reach
    B[6 * k : 7 * k] = A[6 * k : 7 * k] + 1e-150 * rng.normal(size=(k, 3))  # vanishing upper bone
    return A, B, C, T, H


@inputs("ecs_loco.core.ik_solve.solve_rows")
def _solve_rows(rng):
    n = 5000
    A, B, C, T, H = _chains(rng, n)
    hw = rng.uniform(0, 1, n)
    hw[::7] = 0.0
    pw = rng.uniform(0, 1, n)
    pw[::3] = 1.0
    one, zero, half = np.array(1.0), np.array(0.0), np.array(0.5)
    grid = tuple(x.reshape(2, n // 2, 3) for x in (A, B, C, T))
    return {
        "no hint": (((n,), A, B, C, T, None, one, one), {}),
        "hint": (((n,), A, B, C, T, H, one, one), {}),
        "hint weights per row": (((n,), A, B, C, T, H, hw, one), {}),
        "hint and position weights per row": (((n,), A, B, C, T, H, hw, pw), {}),
        "hint weight zero": (((n,), A, B, C, T, H, zero, one), {}),
        "position weight": (((n,), A, B, C, T, None, one, half), {}),
        "a grid of chains": (((2, n // 2), *grid, None, one, one), {}),
        "one root for all": (((n,), A[0], B, C, T, None, one, one), {}),
    }


@inputs("ecs_loco.core.ik_pass.two_bone_pass")
def _two_bone_pass(rng):
    n, B = 4000, 500
    A, mid, tip, T, H = _chains(rng, n)
    R = frames.body_rotation(*_angles(rng, B))
    p = rng.normal(size=(B, 3))
    body = rng.integers(0, B, n)
    # Rest points in the body frame whose world images keep the chains' degenerate corners.
    back = [np.einsum("lji,lj->li", R[body], x - p[body]) for x in (mid, tip, H)]
    d = np.linalg.norm(T - A, axis=1)
    reach = d * rng.uniform(0.5, 1.5, n)
    reach[:50] = d[:50]  # exactly at full reach
    min_reach = np.minimum(reach, d * rng.uniform(0.0, 1.2, n))
    # Hinge bands about the goals' distances (free in a third of the limbs), root cones on the rest direction.
    limited = rng.random(n) < 2 / 3
    band_min = np.where(limited, d * rng.uniform(0.3, 1.1, n), -np.inf)
    band_max = np.where(limited, band_min + d * rng.uniform(0.0, 0.6, n), np.inf)
    band_max[:20] = band_min[:20]  # a band of one distance
    upper2 = np.sum((mid - A) ** 2, axis=-1)
    cone_dot_min = np.where(rng.random(n) < 0.5, np.cos(rng.uniform(0, np.pi, n)) * upper2, -np.inf)
    args = (R, p, body, back[0], back[1], back[2], A, T, reach, min_reach, band_min, band_max, cone_dot_min)
    free = (*args[:10], np.full(n, -np.inf), np.full(n, np.inf), np.full(n, -np.inf))
    return {"limited limbs": (args, {}), "free limbs": (free, {}),
            "no limbs": ((R, p, body[:0], *(x[:0] for x in args[3:])), {})}


@inputs("ecs_loco.core.chain.place_joints_uniform")
def _place_joints_uniform(rng):
    cases = {}
    L = 400
    for J, mid in [(3, 1), (4, 1), (4, 2), (6, 2)]:
        root = rng.normal(size=(L, 3))
        mid_p = root + rng.normal(size=(L, 3))
        tip = mid_p + rng.normal(size=(L, 3))
        tip[:5] = root[:5] + 2.0 * (mid_p[:5] - root[:5])  # straight: the fallback normal
        slots = np.array([q for q in range(1, J - 1) if q != mid], np.int64)
        segments = (slots > mid).astype(np.int64)
        local = rng.normal(size=(L, len(slots), 3))
        fallback = rng.normal(size=(L, 3))
        args = (root, mid_p, tip, mid, J, slots, segments, local)
        cases[f"{J} joints, mid {mid}"] = ((*args, fallback), {})
        cases[f"{J} joints, mid {mid}, fallback on demand"] = ((*args, lambda rows, f=fallback: f[rows]), {})
    return cases


@inputs("ecs_loco.core.chain.place_joints")
def _place_joints(rng):
    L = 300
    root = rng.normal(size=(L, 3))
    mid_p = root + rng.normal(size=(L, 3))
    tip = mid_p + rng.normal(size=(L, 3))
    mid_row = rng.integers(1, 3, L)  # legs of three and four joints, padded to five slots
    limbs = np.repeat(np.arange(L), 2)
    joint = np.where(np.arange(2 * L) % 2 == 0, mid_row[limbs] + 1, 4)
    segment = (joint > mid_row[limbs]).astype(np.int64)
    local = rng.normal(size=(2 * L, 3))
    fallback = rng.normal(size=(L, 3))
    straight = tip.copy()
    straight[[7, 40, 41]] = root[[7, 40, 41]] + 2.0 * (mid_p[[7, 40, 41]] - root[[7, 40, 41]])  # fallback normals
    args = (mid_row, 5, limbs, joint, segment, local, fallback)
    on_demand = (mid_row, 5, limbs, joint, segment, local, lambda rows, f=fallback: f[rows])
    return {"bent legs": ((root, mid_p, tip, *args), {}), "a straight leg": ((root, mid_p, straight, *args), {}),
            "straight legs, fallback on demand": ((root, mid_p, straight, *on_demand), {}),
            "no inner joints": ((root, mid_p, tip, mid_row, 5, limbs[:0], joint[:0], segment[:0], local[:0],
                                 fallback), {})}


def _moves(rng, n):
    """Hip moves from still (and almost still) to long, against anchors and reach bands of every kind."""
    p = rng.normal(size=(n, 3))
    h0 = p + 0.5 * rng.normal(size=(n, 3))
    h1 = h0 + rng.normal(size=(n, 3)) * rng.choice([0.0, 1e-10, 0.05, 0.5], (n, 1))
    r_min = rng.uniform(0.0, 0.4, n)
    return h0, h1, p, r_min, r_min + rng.uniform(0.0, 0.8, n)


@inputs("ecs_loco.core.reach.max_fraction_in_annulus")
def _max_fraction_in_annulus(rng):
    h0, h1, p, r_min, r_max = _moves(rng, 8000)
    return {"bands per row": ((h0, h1, p, r_min, r_max), {}), "one band": ((h0, h1, p, 0.1, 0.7), {}),
            "one anchor": ((h0, h1, p[0], 0.1, 0.7), {})}


@inputs("ecs_loco.core.reach.chain_fraction_in_annulus")
def _chain_fraction_in_annulus(rng):
    h0, h1, p, r_min, r_max = _moves(rng, 8000)
    B = 1000
    limb_body = np.sort(rng.integers(0, B - 10, 8000))  # the last bodies have no legs
    chain_root = np.arange(B)
    chain_root[1::3] = chain_root[0::3][: len(chain_root[1::3])]  # chains of two and three bodies
    chain_root[2::3] = chain_root[0::3][: len(chain_root[2::3])]
    nan = h1.copy()
    nan[5] = np.nan
    return {"chains": ((h0, h1, p, r_min, r_max, limb_body, chain_root), {}),
            "single bodies, one band": ((h0, h1, p, 0.1, 0.7, limb_body, np.arange(B)), {}),
            "a NaN move": ((h0, nan, p, r_min, r_max, limb_body, chain_root), {}),
            "no legs": ((h0[:0], h1[:0], p[:0], r_min[:0], r_max[:0], limb_body[:0], chain_root), {})}


@inputs("ecs_loco.core.schedule.move_screen")
def _move_screen(rng):
    G, L = 400, 3200
    group = np.sort(rng.integers(0, G - 5, L))  # the last groups have no limbs
    planted, held = rng.random(L) < 0.9, rng.random(L) < 0.05
    margin = rng.normal(0.05, 0.1, G)
    margin[:4] = [np.inf, -np.inf, np.nan, -0.0]
    strength = np.where(rng.random(G) < 0.2, 0.0, rng.uniform(0.0, 1.0, G))
    fraction, footprint = rng.uniform(0.0, 0.3, G), rng.uniform(0.2, 2.0, G)
    step = np.where(rng.random(G) < 0.1, 0.0, rng.uniform(0.0, 0.05, G))
    flags = rng.random((2, G)) < 0.8
    args = (group, planted, held, margin, strength, fraction, footprint, step, *flags)
    return {"groups": (args, {}),
            "no limbs": ((group[:0], planted[:0], held[:0], *args[3:]), {})}


@inputs("ecs_loco.core.reach.leaves_reach")
def _leaves_reach(rng):
    h0, h1, p, r_min, r_max = _moves(rng, 8000)
    h1[:50] = h0[:50]  # still: never out
    return {"bands per row": ((h0, h1, p, r_max, r_min), {}), "one band": ((h0, h1, p, 0.7, 0.1), {})}


@inputs("ecs_loco.core.gait.settled_tilt")
def _settled_tilt(rng):
    B, L = 300, 2400
    lb = np.sort(rng.integers(0, B, L))
    planted = rng.random(L) < 0.97  # some bodies with every foot down
    cols = rng.uniform(-0.6, 0.6, (4, B))
    cols[:, :5] = -0.0
    args = (planted, lb, rng.random(B) < 0.3, rng.uniform(0.0, 1.0, B), *cols)
    return {"bodies": (args, {}), "no limbs": ((np.zeros(0, bool), np.zeros(0, np.int64), *args[2:]), {})}


@inputs("ecs_loco.core.trigger.step_trigger")
def _step_trigger(rng):
    L = 4000
    hips = rng.normal(size=(L, 3))
    tip = hips + rng.normal(size=(L, 3)) * 0.5
    target = tip + rng.normal(size=(L, 3)) * 0.2
    target[:5] = tip[:5]
    reach = rng.uniform(0.5, 1.0, L)
    min_reach = reach * rng.uniform(0.0, 0.4, L)
    return {"legs": ((tip, target, hips, reach, min_reach, rng.uniform(0.1, 0.4, L), 0.15, 0.9), {})}


@inputs("ecs_loco.core.rhythm.lift_plan")
def _lift_plan(rng):
    G, L = 300, 2400
    speed = rng.uniform(0.0, 3.0, G)
    speed[:4] = [0.0, -0.0, np.nan, np.inf]
    walk = rng.uniform(0.0, 2.0, G)
    walk[4:6] = [0.0, -1.0]
    hip = rng.uniform(0.05, 1.0, G)
    per_side = rng.integers(0, 9, G).astype(np.float64)
    per_side[6] = np.nan
    period = rng.uniform(0.0, 2.0, G)
    period[7:11] = [np.inf, 1e-3, np.nan, -np.inf]
    swing = rng.uniform(0.05, 0.6, G)
    group = rng.integers(0, G, L)
    front, hind = rng.integers(0, 5, (2, L))
    right, backward = rng.random(L) < 0.5, rng.random(G) < 0.3
    mixed, knobs = rng.random(G) < 0.4, WaveKnobs(5.0, 0.25, 0.5, 0.3, 1.0, 0.25, 0.5, 0.35, 9.81)

    def case(quad):
        return ((speed, walk, hip, per_side, quad, backward, period, swing, group, front, hind, right, knobs), {})

    return {"mixed groups": case(mixed), "no quadruped": case(np.zeros(G, bool)),
            "only quadrupeds": case(np.ones(G, bool))}


@inputs("ecs_loco.core.arc.arc_point")
def _arc_point(rng):
    n = 700
    lift_off, dest = rng.normal(size=(2, n, 3))
    progress = rng.uniform(-0.2, 1.2, n)  # before, during and after the step
    progress[:3] = [0.0, 1.0, np.nan]
    h = rng.uniform(0.0, 0.3, n)
    tilted = np.array([0.1, 0.99, 0.0])
    leaning = np.array([0.0, 1.0, 0.0]) + rng.normal(size=(n, 3)) * [0.4, 0.0, 0.4]  # a lean per step
    return {"steps": ((lift_off, dest, progress, h), {}), "tilted up": ((lift_off, dest, progress, h, tilted), {}),
            "leaning per step": ((lift_off, dest, progress, h, leaning), {}),
            "one height": ((lift_off, dest, progress, 0.2), {})}


def _legs(rng, n, lead, J, spread):
    """``(n, *lead, J, 3)`` chains of joints about random places ``spread`` apart, bones about 0.3 m."""
    start = rng.normal(size=(n,) + lead + (1, 3)) * spread
    return start + np.cumsum(rng.normal(size=(n,) + lead + (J, 3)) * 0.3, axis=-2)


@inputs("ecs_loco.core.clearance.chain_depth")
def _chain_depth(rng):
    a, b = _legs(rng, 400, (), 4, 0.5), _legs(rng, 400, (), 5, 0.5)
    ra, rb = rng.uniform(0.0, 0.06, (400, 3)), rng.uniform(0.0, 0.06, (400, 4))
    b[:20, 3:] = b[:20, 3:4]  # a padded tip bone: zero length
    a[20:40] = a[20:40, :1]  # every bone a point
    b[40:60, 1] = b[40:60, 0] + 2.0 * (a[40:60, 1] - a[40:60, 0])  # parallel bones
    b[40:60, 0] = a[40:60, 0] + 0.05
    several = _legs(rng, 30, (7,), 4, 0.5)
    return {"rows": ((a, ra, b, rb), {}),
            "one chain against several": ((a[:30, None], ra[:30, None], several, rng.uniform(0, 0.05, (30, 7, 3))), {}),
            "lists": ((a[:2].tolist(), ra[:2], b[:2], rb[:2]), {})}


@inputs("ecs_loco.core.clearance.excess_overlap")
def _excess_overlap(rng):
    n, m, S, K = 60, 180, 6, 5
    a = _legs(rng, m, (S,), 4, 0.4)
    b = _legs(rng, n, (K, S), 4, 0.4)
    ra, rb = rng.uniform(0.0, 0.05, (n, 3)), rng.uniform(0.0, 0.05, (n, K, 3))
    allowed = rng.uniform(-0.02, 0.05, (n, K))
    allowed[rng.random((n, K)) < 0.2] = np.inf  # padded partners
    row = rng.integers(0, n, m)
    far = b + 50.0  # nothing comes close: every pair is pruned
    return {"steps": ((a, ra, b, rb, allowed, row), {}), "apart": ((a, ra, far, rb, allowed, row), {}),
            "no entries": ((a[:0], ra, b, rb, allowed, row[:0]), {}),
            "int32 rows": ((a, ra, b, rb, allowed, row.astype(np.int32)), {}),
            "some entries only clear or not": ((a, ra, b, rb, allowed, row), {"exact": rng.random(m) < 0.3}),
            "a subset of the moments": ((a[:, [4, 1]], ra, b, rb, allowed, row),
                                        {"exact": rng.random(m) < 0.5, "moments": np.array([4, 1])})}


def _clip_arrays(rng, T=25, L=8, J=4):
    times = np.cumsum(rng.uniform(0.01, 0.1, T))
    times[0] = 0.0
    joints = rng.normal(size=(T, L, J, 3))
    joints[:, 0, 0] = 0.0
    joints[:, 1, 0] = -0.0  # zeros keep numpy's signs
    return times, rng.normal(size=(T, 3)), joints


def _players(rng, times, n=500):
    t = rng.uniform(-2.0, 10.0, n)
    t[:7] = [0.0, times[-1], times[3], -0.0, 1e-300, -times[-1], 3.0 * times[-1]]  # keyframes, ends, cycles
    yaw = rng.uniform(-7.0, 7.0, n)
    yaw[:3] = [0.0, np.pi / 2, -0.0]
    return t, rng.normal(size=(n, 3)), frames.yaw_rotation(yaw)


@inputs("ecs_loco.core.clip.play_root")
def _play_root(rng):
    times, root, _ = _clip_arrays(rng)
    t, origin, R = _players(rng, times)
    return {"looping": ((times, root, True, t, origin, R), {}), "once": ((times, root, False, t, origin, R), {}),
            "two keyframes": ((times[:2], root[:2], True, t, origin, R), {})}


@inputs("ecs_loco.core.clip.play_joints")
def _play_joints(rng):
    times, root, joints = _clip_arrays(rng)
    t, origin, R = _players(rng, times)
    i, a, _, pos = clip.play_root(times, root, True, t, origin, R)
    return {"players": ((joints, i, a, pos, R), {}), "nobody": ((joints, i[:0], a[:0], pos[:0], R[:0]), {})}


@inputs("ecs_loco.core.sway.support_goal")
def _support_goal(rng):
    L = 40

    def case(n, N, feet, lean=0.6):
        slots = np.full((n, N), -1, np.int64)
        for r in range(n):
            k = min(feet, N)
            slots[r, rng.permutation(N)[:k]] = rng.choice(L, k, replace=False)
        planted = rng.random(L) < 0.6
        progress = rng.uniform(-0.2, 1.2, L)
        progress[:3] = [-0.0, 0.0, 1.0]
        until = np.where(rng.random(L) < 0.2, np.inf, rng.uniform(0.0, 1.0, L))
        due = rng.random(L) < 0.2
        pos, lift, dest = rng.normal(size=(3, L, 3)) * 10.0 ** rng.integers(-3, 2, (3, L, 1))
        pos[:2] = -0.0
        weight = rng.uniform(0.0, 0.3, L)
        weight[:4] = 0.0
        com = rng.normal(size=(n, 2))
        yaw = rng.uniform(-np.pi, np.pi, n)
        across = np.column_stack([-np.cos(yaw), np.sin(yaw)])
        return ((slots, planted, progress, pos, lift, dest, until, due, weight, com, across, 0.3, 0.1, 0.4, 0.7,
                 lean), {})

    return {"quadrupeds": case(20, 4, 4), "wide slots": case(12, 14, 4), "two blocks": case(9, 20, 18),
            "no feet": case(5, 6, 0), "no lean": case(8, 8, 4, lean=0.0)}


@inputs("ecs_loco.core.arc.path_samples")
def _path_samples(rng):
    lift_off, dest = rng.normal(size=(2, 700, 3))
    return {"33 samples": ((lift_off, dest, np.arange(33) / 32), {})}


def _feet(rng, B, N):
    """Random feet with duplicates, collinear sets, nothing planted, a COM on a foot and NaN in unplanted slots."""
    pts = rng.normal(size=(B, N, 2))
    planted = rng.random((B, N)) < 0.75
    com = 0.5 * rng.normal(size=(B, 2))
    pts[:20, -1] = pts[:20, 0]
    pts[20:40, :, 1] = 2.0 * pts[20:40, :, 0]
    planted[40:45] = False
    com[45:50] = pts[45:50, 0]
    pts[50:55, 0] = np.nan
    planted[50:55, 0] = False
    return pts, planted, com


@inputs("ecs_loco.core.support._margin")
def _margin(rng):
    cases = {}
    for B, N in [(300, 8), (200, 4), (100, 3), (60, 2), (60, 1), (60, 16)]:
        pts, _, com = _feet(rng, B, N)
        x, z = np.ascontiguousarray(pts[..., 0].T), np.ascontiguousarray(pts[..., 1].T)
        x[-1, :20], z[-1, :20] = x[0, :20], z[0, :20]  # duplicates
        cases[f"{N} feet"] = ((x, z, com[:, 0].copy(), com[:, 1].copy()), {})
        if N == 8:
            cx = com[:, 0].copy()
            cx[7] = 1e30
            cases["a centre of mass far off"] = ((x, z, cx, com[:, 1].copy()), {})
        if N >= 8:
            # One creature: numpy sums its feet pairwise, a crowd's row after row.
            cases[f"one creature, {N} feet"] = ((x[:, :1].copy(), z[:, :1].copy(), com[:1, 0], com[:1, 1]), {})
    return cases


@inputs("ecs_loco.core.support._floor")
def _floor(rng):
    cases = {}
    for B, N in [(300, 8), (200, 4), (100, 3), (60, 16)]:
        pts, planted, com = _feet(rng, B, N)
        cases[f"{N} feet"] = ((pts, planted, com, np.full(B, -np.inf)), {})
    return cases


@inputs("ecs_loco.core.gait.tilt_by_body")
def _tilt_by_body(rng):
    L, B, P = 800, 100, 1600
    anchors = rng.normal(size=(L, 3))
    anchors[:40, 1] = anchors[40:80, 1]  # level pairs
    pairs = np.stack([rng.integers(0, L, P), rng.integers(0, L, P), np.sort(rng.integers(0, B, P))], axis=1)
    pairs[:10, 1] = pairs[:10, 0]  # no spread
    yaw = rng.uniform(-3, 3, B)
    threshold, weight = rng.uniform(0, 0.1, B), rng.uniform(0.5, 2, L)
    cases = {}
    for axis in ("pitch", "roll"):
        for pitch_cs in (None, (np.cos(0.1 * yaw), np.sin(0.1 * yaw))):
            name = f"{axis}{'' if pitch_cs is None else ' on a slope'}"
            cases[name] = ((anchors, pairs, np.cos(yaw), np.sin(yaw), axis, threshold, weight, 1e-3, pitch_cs), {})
    return cases


@inputs("ecs_loco.core.gait.centre_of_mass")
def _centre_of_mass(rng):
    L, B = 900, 120
    root, mid, tip = rng.normal(size=(3, L, 3))
    limb_weight = rng.uniform(0.0, 2.0, L)
    body_weight = rng.uniform(0.0, 5.0, B)
    body_weight[:3] = 0.0
    limb_body = np.sort(rng.integers(3, B, L))  # bodies 0-2: no limbs, no weight
    pos = rng.normal(size=(B, 3))
    return {"bodies": ((root, mid, tip, limb_weight, limb_body, body_weight, pos), {})}


@inputs("ecs_loco.core.gait.fit_plane")
def _fit_plane(rng):
    n, G = 3000, 400
    group = rng.integers(0, G, n)
    centre = rng.normal(size=(G, 3)) * 5.0
    points = centre[group] + rng.normal(size=(n, 3)) * rng.uniform(0.0, 1.0, (n, 1))
    weight = rng.uniform(0.0, 2.0, n)
    weight[::9] = 0.0
    in_line = group % 7 == 0  # feet along one line: no plane
    points[in_line, 2] = centre[group[in_line], 2] + 0.5 * (points[in_line, 0] - centre[group[in_line], 0])
    weight[group % 11 == 0] = 0.0  # groups without weight
    spread = rng.uniform(0.0, 0.5, G)
    return {"groups": ((points, weight, group, centre, spread), {}),
            "one spread for all": ((points, weight, group, centre, 0.2), {}),
            "no points": ((points[:0], weight[:0], group[:0], centre, 0.2), {})}


@inputs("ecs_loco.core.gait.feet_plane")
def _feet_plane(rng):
    L, G = 2400, 300
    body = rng.integers(0, G, L)
    centre = rng.normal(size=(G, 3)) * 5.0
    position, lift_off, destination = (centre[body] + rng.normal(size=(L, 3)) for _ in range(3))
    planted = rng.random(L) < 0.6
    progress = rng.uniform(-0.3, 1.3, L)  # clipped to [0, 1]
    progress[:4] = [-0.0, 0.0, 1.0, np.nan]
    planted[:4] = False
    weight = rng.uniform(0.0, 2.0, L)
    # Each body's own feet and some of the next body's, as a centipede section's plane takes them.
    extra = rng.integers(0, L, 500)
    limb = np.concatenate([np.arange(L), extra])
    group = np.concatenate([body, (body[extra] + 1) % G])
    feet = (planted, position, lift_off, destination, progress, weight)
    return {"bodies": ((*feet, limb, group, centre, rng.uniform(0.0, 0.5, G)), {}),
            "one spread for all": ((*feet, limb, group, centre, 0.2), {}),
            "no members": ((*feet, limb[:0], group[:0], centre, 0.2), {})}


@inputs("ecs_loco.core.gait.shortened_change")
def _shortened_change(rng):
    B, L = 500, 4000
    body = rng.integers(0, B, L)
    fraction = np.where(rng.random(L) < 0.7, 1.0, rng.uniform(0.0, 1.0, L))
    fraction[:3] = [0.0, -0.0, np.nan]
    pitch0, pitch1, roll0, roll1 = rng.uniform(-1.0, 1.0, (4, B))
    y0, y1 = rng.normal(size=(2, B))
    pos = np.column_stack([y0, y1, y0])  # a column of rows, as Gait passes the heights
    bodies = (pitch0, pitch1, roll0, roll1)
    return {"bodies": ((fraction, body, *bodies, y0, y1), {}),
            "heights from a column": ((fraction, body, *bodies, pos[:, 1], y1), {}),
            "no limbs": ((fraction[:0], body[:0], *bodies, y0, y1), {})}


@inputs("ecs_loco.core.footing.rest_targets")
def _rest_targets(rng):
    B, L = 150, 1200
    lb = np.sort(rng.integers(0, B, L))
    yaw = rng.uniform(-3, 3, B)
    return {"limbs": ((rng.normal(size=(B, 3)), np.cos(yaw), np.sin(yaw), lb, rng.normal(size=(L, 3)),
                       0.1 * rng.normal(size=(L, 3)), rng.normal(size=L)), {})}


@inputs("ecs_loco.core.footing.led_targets")
def _led_targets(rng):
    L = 1200
    base = rng.normal(size=(L, 3))
    hips = base + 0.6 * rng.normal(size=(L, 3))
    lead = 0.3 * rng.normal(size=(L, 3))
    lead[:50] = 0.0
    return {"limbs": ((base, lead, hips, rng.uniform(0.4, 1.0, L)), {})}


@inputs("ecs_loco.core.footing.walk_leads")
def _walk_leads(rng):
    B, L = 150, 1200
    lb = np.sort(rng.integers(0, B, L))
    speed = rng.uniform(0.0, 3.0, B)
    speed[:10] = 0.0  # standing still: no lead
    speed[10:12] = 1e-10
    velocity = rng.normal(size=(B, 3))
    velocity[12:15] = -0.0
    return {"limbs": ((velocity, rng.uniform(0.0, 1.0, B), speed, rng.uniform(0.1, 3.0, B), rng.random(B) < 0.3,
                       rng.uniform(1.0, 2.0, B), rng.uniform(0.2, 0.8, B), lb), {})}


@inputs("ecs_loco.core.footing.fade_stagger")
def _fade_stagger(rng):
    B, L = 150, 1200
    lb = np.sort(rng.integers(0, B, L))
    yaw = rng.uniform(-7, 7, B)
    fade = rng.uniform(0.0, 1.0, L)
    fade[:100] = 0.0
    return {"limbs": ((rng.normal(size=(L, 3)), fade, np.cos(yaw), np.sin(yaw), lb, 0.2 * rng.normal(size=(L, 3))),
                      {})}


def _turning(rng):
    B, L = 200, 1600
    lb = np.sort(rng.integers(0, B, L))
    omega = rng.normal(size=B)
    omega[:20] = 0.0
    omega[20:25] = -0.0
    speed = np.abs(rng.normal(size=B))
    speed[:10] = 0.0
    return B, L, lb, omega, speed, rng.uniform(0.0, 1.0, L)


def _follow_chains(rng, B, depth):
    """``B`` bodies in chains of ``depth + 1``: the leader of each, the levels of followers, spacings."""
    leader = np.full(B, -1)
    k = np.arange(B)
    leader[k % (depth + 1) != 0] = k[k % (depth + 1) != 0] - 1
    levels = [k[k % (depth + 1) == d] for d in range(1, depth + 1)]
    return leader, levels, rng.uniform(0.2, 1.5, B)


@inputs("ecs_loco.core.follow.follow_leaders")
def _follow_leaders(rng):
    B = 240
    leader, levels, spacing = _follow_chains(rng, B, 5)
    pos = rng.normal(size=(B, 3)) * 3.0
    yaw = rng.uniform(-7, 7, B)
    carry = 0.05 * rng.normal(size=(B, 3))
    carry[::3] = 0.0
    on_leader = pos.copy()
    on_leader[13] = on_leader[12]  # a section on its leader: the heading fallback
    pair_leader, pair_levels, _ = _follow_chains(rng, B, 1)
    return {"chains": ((pos, yaw, leader, spacing, levels, None), {}),
            "chains carried sideways": ((pos, yaw, leader, spacing, levels, carry), {}),
            "a section on its leader": ((on_leader, yaw, leader, spacing, levels, None), {}),
            "pairs": ((pos, yaw, pair_leader, spacing, pair_levels, None), {}),
            "no followers": ((pos, yaw, np.full(B, -1), spacing, [], None), {})}


@inputs("ecs_loco.core.motion.asked_motion")
def _asked_motion(rng):
    B = 400
    strafe, forward = rng.uniform(-1.5, 1.5, (2, B))
    strafe[:20], forward[10:30] = 0.0, -0.0  # standing, and signed zeros
    strafe[30:35], forward[30:35] = 1e-12, 0.0  # (almost) still
    speed = rng.uniform(-1.0, 4.0, B)  # negative: the signed zero of the ground-plane row
    return {"bodies": ((strafe, forward, rng.random(B) < 0.4, speed, rng.uniform(1.0, 2.5, B),
                        rng.uniform(0.05, 3.0, B)), {})}


@inputs("ecs_loco.core.schedule.asked_gate_strength")
def _asked_gate_strength(rng):
    B = 400
    length = rng.uniform(0.0, 1.6, B)
    length[:10] = 0.0  # standing
    length[10:20] = 1.0
    length[20:22] = np.nan
    mult = rng.uniform(0.5, 2.5, B)  # at most 1: no sprint band, the gate stays full
    mult[30:40] = 1.0
    speed, weight = rng.uniform(0.0, 4.0, B), rng.uniform(0.05, 3.0, B)
    sprint, gait = rng.random(B) < 0.5, rng.random(B) < 0.7
    rows = rng.integers(-B, B, 300)
    cols = (length, sprint, speed, mult, weight, gait)
    return {"bodies": ((np.arange(B), *cols), {}), "picked rows": ((rows, *cols), {}),
            "no rows": ((np.zeros(0, np.int64), *cols), {})}


@inputs("ecs_loco.core.motion.eased_motion")
def _eased_motion(rng):
    B = 400
    local = rng.normal(size=(B, 3))
    local[:, 1] = 0.0
    yaw = rng.uniform(-7, 7, B)
    velocity = rng.normal(size=(B, 3))
    velocity[:10] = -0.0
    args = (local, rng.uniform(-1.0, 4.0, B), np.cos(yaw), np.sin(yaw), rng.uniform(0.2, 1.0, B),
            rng.uniform(0.0, 1.0, B), velocity, rng.normal(size=B), rng.random(B) < 0.2, rng.uniform(-1, 1, B),
            rng.uniform(0.5, 3.0, B), rng.random(B) < 0.8)
    return {"bodies": (args, {})}


# Movement's common case (ecs_loco.core.full_move).

@inputs("ecs_loco.core.full_move.full_motion")
def _full_motion(rng):
    B = 300
    strafe, forward = rng.uniform(-1.5, 1.5, (2, B))
    strafe[:20], forward[10:30] = 0.0, -0.0  # standing, and signed zeros
    yaw = rng.uniform(-7, 7, B)
    velocity = rng.normal(size=(B, 3))
    velocity[:10] = -0.0
    turn = rng.uniform(-1, 1, B)
    turn[::4] = 0.0
    rate_deg = rng.uniform(30.0, 200.0, B)
    cap = rng.uniform(0.5, 3.0, B)
    cap[40:45] = np.inf
    cap[45:47] = np.nan
    rate_deg[47:49] = np.nan
    position = rng.normal(size=(B, 3)) * 10.0

    def case(turn):
        return ((strafe, forward, rng.random(B) < 0.4, rng.uniform(-1.0, 4.0, B), rng.uniform(1.0, 2.5, B),
                 rng.uniform(0.05, 3.0, B), np.cos(yaw), np.sin(yaw), rng.uniform(0.2, 1.0, B),
                 rng.uniform(0.0, 1.0, B), velocity, rng.normal(size=B), turn, rate_deg, cap, 1.0 / 60.0, position,
                 yaw, np.empty((B, 3)), np.empty(B), np.empty((B, 3)), np.empty(B)), {})
    return {"bodies": case(turn), "nobody turns": case(np.zeros(B))}


@inputs("ecs_loco.core.full_move.full_reach")
def _full_reach(rng):
    B, L = 60, 480
    lb = np.sort(rng.integers(0, B, L))
    yaw, pitch, roll = rng.uniform(-3, 3, B), rng.uniform(-0.3, 0.3, B), rng.uniform(-0.3, 0.3, B)
    R0 = frames.body_rotation(yaw, pitch, roll)
    pos0 = rng.normal(size=(B, 3)) * 5.0
    rest = rng.normal(size=(L, 3)) * 0.3
    reach = rng.uniform(0.6, 1.2, L)
    min_reach = reach * rng.uniform(0.05, 0.3, L)
    hips0 = frames.transform_rows(R0, pos0, lb, rest)
    # Anchors in the middle of each leg's band: small moves keep them in reach.
    way = rng.normal(size=(L, 3))
    way /= np.linalg.norm(way, axis=1, keepdims=True)
    tip = hips0 + way * (0.5 * (reach + min_reach))[:, None]
    destination = tip + 0.01 * rng.normal(size=(L, 3))
    planted = rng.random(L) < 0.7
    stretch = rng.uniform(0.8, 1.3, B)
    chain_root = np.arange(B)

    trig_p, trig_r = np.stack([np.cos(pitch), np.sin(pitch)]), np.stack([np.cos(roll), np.sin(roll)])

    def case(step, turn, stretch=stretch, chain_root=chain_root):
        yaw1 = yaw + turn
        trig_y = np.stack([np.cos(yaw1), np.sin(yaw1)])
        pos1 = pos0 + step
        return ((R0, pos0, trig_y, trig_p, trig_r, pos1, lb, rest, planted, tip, destination, stretch, reach,
                 min_reach, 0.05, chain_root, np.empty((B, 3, 3)), np.empty((L, 3))), {})
    tiny = 1e-4 * rng.normal(size=(B, 3))
    far = rng.normal(size=(B, 3))
    stretch_nan = stretch.copy()
    stretch_nan[3] = np.nan
    nan_case = case(tiny, 1e-4, stretch=stretch_nan)
    chains = case(tiny, 1e-4, chain_root=np.repeat(np.arange(0, B, 3), 3)[:B])
    return {"within reach": case(tiny, 1e-4), "still": case(np.zeros((B, 3)), 0.0),
            "far moves": case(far, 0.3), "a stretch limit not a number": nan_case, "chains": chains,
            "no limbs": ((R0, pos0, np.stack([np.cos(yaw), np.sin(yaw)]), trig_p, trig_r, pos0, lb[:0], rest[:0],
                          planted[:0], tip[:0], destination[:0], stretch, reach[:0], min_reach[:0], 0.05, chain_root,
                          np.empty((B, 3, 3)), np.empty((0, 3))), {})}


@inputs("ecs_loco.core.full_move.margin_screen_clear")
def _margin_screen_clear(rng):
    B, L = 40, 320
    lg = np.repeat(np.arange(B), L // B)
    tip = rng.normal(size=(L, 3))
    planted = rng.random(L) < 0.8
    planted[163] = False  # body 20, changed below, has a foot in the air
    held = np.zeros(L, bool)
    was_planted = planted.copy()
    was_at = tip[:, [0, 2]].copy()
    margin = np.stack([rng.uniform(0.2, 0.6, B), rng.uniform(-0.1, 0.5, B)], axis=1)
    margin[::5, 1] = -np.inf
    com = rng.normal(size=(B, 3)) * 0.1
    margin_at = com[:, None, [0, 2]] + 0.01 * rng.normal(size=(B, 2, 2))
    velocity = 0.5 * rng.normal(size=(B, 3))
    velocity[:3] = 0.0
    cols = (rng.uniform(0.0, 1.5, B), rng.random(B) < 0.3, rng.uniform(0.5, 2.0, B), rng.uniform(1.0, 2.5, B),
            rng.uniform(0.5, 2.0, B), rng.random(B) < 0.7, rng.uniform(0.05, 0.3, B), rng.uniform(0.3, 1.0, B),
            np.ones(B, bool), np.ones(B, bool))
    cols[5][20] = False  # body 20's gate is full whatever its speed

    def case(**change):
        args = dict(planted=planted, held=held, was_planted=was_planted, was_at=was_at, margin=margin, com=com,
                    velocity=velocity)
        args.update(change)
        return ((lg, args["planted"], args["held"], args["was_planted"], args["was_at"], tip, args["margin"],
                 margin_at, args["com"], args["velocity"], 1.0 / 60.0, *cols), {})
    held1 = held.copy()
    held1[161] = True
    moved = was_at.copy()
    moved[162, 0] += 1e-3
    tight = margin.copy()
    tight[20] = [0.0005, -np.inf]
    unknown = margin.copy()
    unknown[20, 0] = -np.inf
    odd = margin.copy()
    odd[20, 1] = np.nan
    return {"clear": case(), "a foot held": case(held=held1), "a planted foot moved": case(was_at=moved),
            "a tight margin": case(margin=tight), "a group never measured": case(margin=unknown),
            "a margin not a number": case(margin=odd), "every foot down": case(planted=np.ones(L, bool)),
            "nobody moves": case(velocity=np.zeros((B, 3))),
            "no limbs": ((lg[:0], planted[:0], held[:0], was_planted[:0], was_at[:0], tip[:0], margin, margin_at,
                          com, velocity, 1.0 / 60.0, *cols), {})}


def _slide_case(rng, B, K, share, scale):
    from ecs_loco.core.arclimit import _sample_trig
    blocked = rng.random((B, K)) < share
    local = rng.normal(size=(B, 3)) * scale
    local[:, 1] = 0.0
    local[:3] = 0.0
    local[3] = -0.0
    samples, sin_s, cos_s = _sample_trig(K)
    half = np.radians(rng.uniform(0.0, 40.0, B))
    half[5] = np.nan
    return blocked, local, rng.random(B) < 0.9, samples, sin_s, cos_s, half


@inputs("ecs_loco.core.arclimit.slide_walls")
def _slide_walls(rng):
    def case(B, K, share, scale):
        blocked, local, moving, samples, sin_s, cos_s, half = _slide_case(rng, B, K, share, scale)
        angle = np.arctan2(local[:, 0], local[:, 2])
        return ((blocked, samples, sin_s, cos_s, angle, half, moving, local, np.empty(B, bool), np.empty((B, 3))),
                {})
    return {"few blocked": case(200, 16, 0.05, 1.0), "many blocked": case(200, 32, 0.4, 3.0),
            "all blocked, slow": case(50, 8, 1.0, 1e-9), "none blocked": case(20, 16, 0.0, 1.0)}


@inputs("ecs_loco.core.arclimit.slide_kept")
def _slide_kept(rng):
    from ecs_loco.core.arclimit import slide_walls

    def case(B, K, share, scale):
        blocked, local, moving, samples, sin_s, cos_s, half = _slide_case(rng, B, K, share, scale)
        hit, slid = np.empty(B, bool), np.empty((B, 3))
        with jit.use(False):
            slide_walls(blocked, samples, sin_s, cos_s, np.arctan2(local[:, 0], local[:, 2]), half, moving, local,
                        hit, slid)
        return ((blocked, samples, np.arctan2(slid[:, 0], slid[:, 2]), half, hit, slid, local, np.empty((B, 3))), {})
    return {"few blocked": case(200, 16, 0.05, 1.0), "many blocked": case(200, 32, 0.4, 3.0),
            "all blocked, slow": case(50, 8, 1.0, 1e-6)}


def _short_move_legs(rng, B=40, L=320):
    lb = np.sort(rng.integers(0, B, L))
    yaw, pitch, roll = rng.uniform(-3, 3, B), rng.uniform(-0.3, 0.3, B), rng.uniform(-0.3, 0.3, B)
    R = frames.body_rotation(yaw, pitch, roll)
    pos = rng.normal(size=(B, 3)) * 5.0
    rest = rng.normal(size=(L, 3)) * 0.3
    return B, L, lb, R, pos, rest


@inputs("ecs_loco.core.short_move.hips_moved")
def _hips_moved(rng):
    B, L, lb, R, pos, rest = _short_move_legs(rng)
    hips = rng.normal(size=(L, 3))
    return {"some moved": ((R, pos, lb, rest, rng.random(B) < 0.4, hips, np.empty((L, 3))), {}),
            "none moved": ((R, pos, lb, rest, np.zeros(B, bool), hips, np.empty((L, 3))), {}),
            "no limbs": ((R, pos, lb[:0], rest[:0], np.ones(B, bool), hips[:0], np.empty((0, 3))), {})}


@inputs("ecs_loco.core.short_move.turn_kept")
def _turn_kept(rng):
    B, L, lb, R, pos, rest = _short_move_legs(rng)
    reach = rng.uniform(0.6, 1.2, L)
    min_reach = reach * rng.uniform(0.05, 0.3, L)
    hips0 = frames.transform_rows(R, pos + 0.01 * rng.normal(size=(B, 3)), lb, rest)
    way = rng.normal(size=(L, 3))
    way /= np.linalg.norm(way, axis=1, keepdims=True)
    # Anchors about the middle of each band, a few near its ends: some bodies keep the pose, some fail.
    anchors = hips0 + way * (rng.uniform(0.2, 1.05, L) * reach)[:, None]
    stretch = rng.uniform(0.8, 1.3, B)
    stretch[7] = np.nan
    hips1 = rng.normal(size=(L, 3))

    def case(retry, anchors=anchors):
        return ((R, pos, lb, rest, retry, hips0, anchors, reach, min_reach, 0.05, stretch, hips1, np.empty((L, 3)),
                 np.empty(B, bool)), {})
    return {"some retried": case(rng.random(B) < 0.6), "all retried": case(np.ones(B, bool)),
            "all kept": case(np.ones(B, bool), anchors=hips0 + way * (0.6 * reach)[:, None]),
            "none retried": case(np.zeros(B, bool))}


@inputs("ecs_loco.core.turning.turn_lead_angle")
def _turn_lead_angle(rng):
    B, L, lb, omega, speed, radius = _turning(rng)
    omega[25:27] = np.nan
    duration = rng.uniform(0.1, 0.6, L)
    max_lead = rng.uniform(0.0, 0.4, L)
    max_lead[:30] = np.nan
    return {"limbs": ((omega, speed, lb, radius, duration, max_lead), {}),
            "no limbs": ((omega, speed, np.zeros(0, np.int64), radius[:0], duration[:0], max_lead[:0]), {})}


@inputs("ecs_loco.core.turning.stagger_fade")
def _stagger_fade(rng):
    B, _, lb, omega, speed, radius = _turning(rng)
    return {"limbs": ((omega, rng.normal(size=B), speed, rng.random(B) < 0.7, lb, radius, 0.5), {}),
            "none touched": ((omega, rng.normal(size=B), speed, np.zeros(B, bool), lb, radius, 0.5), {})}


@inputs("ecs_loco.core.turning.turn_lead")
def _turn_lead(rng):
    B, L, lb, _, _, _ = _turning(rng)
    base, lead = rng.normal(size=(2, L, 3))
    lead[:10] = 0.0
    angle = rng.uniform(-0.5, 0.5, L)
    angle[:30] = 0.0
    return {"limbs": ((base, rng.normal(size=(B, 3)), lb, lead, angle, rng.uniform(0.1, 0.5, B), 0.75), {})}


def _grounds():
    hills = Terrain.hills(20, 0.6, 4.0, seed=2)
    rocky = Terrain.hills(20, 0.6, 4.0, seed=2)
    rocky.add_box((1.0, 0.3, 1.0), (1.0, 0.6, 1.0), untraversable=False)
    rocky.add_sphere((-2.0, 0.0, 0.5), 0.6)
    return {"hills": hills, "steps and rocks": rocky}


@inputs("ecs_loco.core.foothold_score._edge_on_rings")
def _edge_on_rings(rng):
    cases = {}
    n = 1500
    for name, T in _grounds().items():
        x, z = rng.uniform(-11, 11, (2, n))  # some rings run off the terrain
        y = T.ground_at(x, z)[0]
        reach = rng.uniform(0.3, 1.2, n)
        terms = foothold_score.DEFAULT_TERMS
        cases[name] = ((T, x, z, y, reach, terms), {})
        cases[f"{name}, a grid of points"] = ((T, *(a.reshape(30, 50) for a in (x, z, y, reach)), terms), {})
    return cases


@inputs("ecs_loco.core.foothold_score.foothold_product")
def _foothold_product(rng):
    n = 1500
    points = rng.normal(size=(n, 3))
    hips = points + rng.normal(size=(n, 3)) * 0.4
    hips[:5] = points[:5]
    args = (rng.uniform(0.3, 1.0, n), points, hips, rng.uniform(0.3, 1.2, n), rng.uniform(0, 1, n))
    other = foothold_score.score_terms(slope_good_deg=10.0, reach_good=0.6, reach_close=0.2, reach_close_good=0.5)
    return {"candidates": (args, {}), "candidates, other terms": (args, {"terms": other})}


def _heightfield_queries(rng):
    cases = {}
    for name, T in {"hills": Terrain.hills(40, 0.5, 6.0, seed=1), "fine hills": Terrain.hills(10, 1.0, 2.0, seed=3)}.items():
        x, z = rng.uniform(-30, 30, (2, 4000))  # beyond the grid too: clamped reads
        x[:3] = np.nan
        z[5] = np.inf
        x[6] = -np.inf
        cases[name] = (T, x, z)
    return cases


@inputs("ecs_loco.core.heightfield._height")
def _height(rng):
    return {name: ((T._field, x, z), {}) for name, (T, x, z) in _heightfield_queries(rng).items()}


@inputs("ecs_loco.core.heightfield._height_normal")
def _height_normal(rng):
    cases = {}
    for name, ((field, x, z), _) in _height(rng).items():
        cases[name] = ((field, x, z, False), {})
        cases[f"{name}, smooth"] = ((field, x, z, True), {})
    return cases


@inputs("ecs_loco.core.heightfield._tile_range")
def _tile_range(rng):
    cases = {}
    for name, (T, x, z) in _heightfield_queries(rng).items():
        half = rng.uniform(0.0, 8.0, x.shape)  # from a point to rectangles spanning several tiles
        half[10:20] = 0.0
        sides = (x - half, x + half, z - half, z + half)
        cases[name] = ((T._field, *sides, T._bounds), {})
        cases[f"{name}, a grid of rectangles"] = ((T._field, *(v.reshape(40, 100) for v in sides), T._bounds), {})
        cases[f"{name}, tighter bounds"] = ((T._field, *sides, (-5.0, 7.5, -20.0, 3.0)), {})
    return cases


@inputs("ecs_loco.core.heightfield._circles_to_probe")
def _circles_to_probe(rng):
    cases = {}
    for name, (T, x, z) in _heightfield_queries(rng).items():
        n = len(x)
        position = np.stack([x, rng.normal(size=n), z], axis=1)
        radius = rng.uniform(0.0, 8.0, n)  # from a point to squares spanning several tiles
        radius[10:20] = 0.0
        limit = rng.uniform(0.0, 4.0, n)
        limit[20:25] = [np.nan, np.inf, -np.inf, 0.0, -0.0]
        cases[name] = ((T._field, position, radius, 1e-6, limit, T._bounds), {})
        cases[f"{name}, tighter bounds"] = ((T._field, position, radius, 0.0, limit, (-5.0, 7.5, -20.0, 3.0)), {})
        inner = position * [0.3, 1.0, 0.3]  # inside the grid, most of them settled
        cases[f"{name}, inside"] = ((T._field, inner, radius * 0.25, 1e-6, limit * 3.0, T._bounds), {})
        cases[f"{name}, no bodies"] = ((T._field, position[:0], radius[:0], 1e-6, limit[:0], T._bounds), {})
    return cases


# Anchoring's two passes: placement and cast, and the score, on bare and rocky ground.

def _anchor_limbs(rng, B=40, per=8, turning=True, sideways=True, spread=8.5):
    """Bodies and limbs for ``anchor.place_targets`` (terrain, knobs and outputs left to the caller)."""
    L = B * per
    lb = np.repeat(np.arange(B), per)
    yaw = rng.uniform(-np.pi, np.pi, B)
    position = np.stack([rng.uniform(-spread, spread, B), rng.uniform(0.0, 1.0, B), rng.uniform(-spread, spread, B)],
                        axis=1)
    ahead = np.stack([np.sin(yaw), np.zeros(B), np.cos(yaw)], axis=1)
    velocity = ahead * rng.uniform(0.0, 2.0, B)[:, None]
    if sideways:
        velocity += rng.normal(size=(B, 3)) * [0.8, 0.1, 0.8]
    velocity[:4] = 0.0
    yaw_rate = rng.normal(size=B) if turning else np.zeros(B)
    yaw_rate[::3] = 0.0
    rest_offset = rng.normal(size=(L, 3)) * [0.5, 0.1, 0.5]
    hips = position[lb] + rest_offset * 0.4 + [0.0, 0.45, 0.0]
    cy, sy = np.cos(yaw), np.sin(yaw)
    return (position, cy, sy, np.hypot(velocity[:, 0], velocity[:, 2]), velocity, rng.uniform(0.5, 1.0, B),
            yaw_rate, rng.uniform(0.5, 2.0, B), rng.uniform(0.5, 2.0, B), rng.random(B) < 0.3,
            rng.uniform(1.0, 2.0, B), rng.uniform(0.2, 0.6, B), lb, rest_offset, rng.normal(size=(L, 3)) * 0.1,
            rng.normal(size=L) * 0.3, hips, rng.uniform(0.3, 1.2, L), np.hypot(rest_offset[:, 0], rest_offset[:, 2]),
            rng.uniform(0.1, 0.6, L), rng.uniform(0.0, 0.4, L))


def _anchor_outputs(L, rng=None, start=5, every=12, terms=None):
    """The outputs of ``anchor.place_targets``: the cast, then the targets, their scores and the score's rows."""
    rng = np.random.default_rng(4) if rng is None else rng
    return (np.zeros((L, 3)), np.zeros(L, bool), np.zeros(L), rng.normal(size=(L, 3)), rng.random(L) < 0.5,
            rng.uniform(0.0, 1.0, L), np.zeros(L), start, every, foothold_score.DEFAULT_TERMS if terms is None else terms)


@inputs("ecs_loco.core.anchor.place_targets")
def _place_targets(rng):
    cases = {}
    knobs = anchor.PlaceKnobs(0.85, 0.75, 0.5, 55.0)
    for name, T in _grounds().items():
        limbs = _anchor_limbs(rng)
        L = len(limbs[12])
        rhythm = np.where(rng.random(L) < 0.3, 1.0, 0.0)
        cases[f"{name}, walking and turning"] = ((T, *limbs, None, knobs, *_anchor_outputs(L)), {})
        cases[f"{name}, the rhythm's fade"] = ((T, *limbs, rhythm, knobs, *_anchor_outputs(L)), {})
        # Leads mostly over their cap, and faces too steep to stand on.
        tight = anchor.PlaceKnobs(0.85, 0.15, 0.5, 12.0)
        cases[f"{name}, capped leads and steep faces"] = ((T, *limbs, None, tight, *_anchor_outputs(L)), {})
        ahead = _anchor_limbs(rng, turning=False, sideways=False)
        cases[f"{name}, straight ahead"] = ((T, *ahead, None, knobs, *_anchor_outputs(L)), {})
        strafe = _anchor_limbs(rng, turning=False, sideways=True)
        cases[f"{name}, sideways, no turn"] = ((T, *strafe, rhythm, knobs, *_anchor_outputs(L)), {})
        none = _anchor_limbs(rng, B=3, per=0)
        cases[f"{name}, no limbs"] = ((T, *none, None, knobs, *_anchor_outputs(0)), {})
        # Every target on ground it may stand on (the pass writes and scores them).
        settled = list(_anchor_limbs(rng, spread=4.0))
        settled[17] = np.full(L, 3.0)  # reach
        easy = anchor.PlaceKnobs(0.85, 0.75, 0.5, 89.0)
        other = foothold_score.score_terms(slope_good_deg=10.0, reach_good=0.6, reach_close=0.2, reach_close_good=0.5,
                                           max_slope_deg=89.0)
        cases[f"{name}, every target grounded"] = ((T, *settled, None, easy, *_anchor_outputs(L)), {})
        cases[f"{name}, every target grounded, each edge refreshed"] = (
            (T, *settled, rhythm, easy, *_anchor_outputs(L, start=0, every=1, terms=other)), {})
    return cases


@inputs("ecs_loco.core.anchor.score_targets")
def _score_targets(rng):
    cases = {}
    L = 300
    for name, T in _grounds().items():
        x, z = rng.uniform(-11, 11, (2, L))  # some rings run off the terrain
        position = np.stack([x, T.ground_at(x, z)[0], z], axis=1)
        hips = position + rng.normal(size=(L, 3)) * 0.4
        args = (T, position, hips, rng.uniform(0.3, 1.2, L), rng.uniform(0.3, 1.0, L), rng.random(L) < 0.8)
        edge, score = rng.uniform(0.0, 1.0, L), np.zeros(L)
        other = foothold_score.score_terms(slope_good_deg=10.0, reach_good=0.6, reach_close=0.2, reach_close_good=0.5)
        cases[f"{name}, one in twelve"] = ((*args, 5, 12, edge, score), {"terms": foothold_score.DEFAULT_TERMS})
        cases[f"{name}, every one, other terms"] = ((*args, 0, 1, edge, score), {"terms": other})
        cases[f"{name}, none refreshed"] = ((*args, L + 3, 4, edge, score), {})
    return cases


@inputs("ecs_loco.core.anchor.settle_missed")
def _settle_missed(rng):
    cases = {}
    L = 300
    for name, T in _grounds().items():
        x, z = rng.uniform(-11, 11, (2, L))  # some targets and rings off the terrain
        new = np.stack([x, T.ground_at(x, z)[0], z], axis=1)
        hips = new + rng.normal(size=(L, 3)) * [0.4, 0.1, 0.4] + [0.0, 0.45, 0.0]
        reach = rng.uniform(0.3, 1.2, L)
        hit = rng.random(L) < 0.5

        def args(samples=8, slope=55.0, start=5, every=12, terms=foothold_score.DEFAULT_TERMS):
            return ((T, hips, reach, new, hit, rng.uniform(0.3, 1.0, L), rng.normal(size=(L, 3)), rng.random(L) < 0.5,
                     rng.uniform(0.0, 1.0, L), np.zeros(L), start, every, samples, slope, terms), {})

        other = foothold_score.score_terms(slope_good_deg=10.0, reach_good=0.6, reach_close=0.2, reach_close_good=0.5,
                                           max_slope_deg=30.0)
        cases[f"{name}, one in twelve"] = args()
        cases[f"{name}, steep faces refused, one sample, every edge"] = args(samples=1, slope=12.0, start=0, every=1)
        cases[f"{name}, other terms, many samples"] = args(samples=20, terms=other)
        cases[f"{name}, none refreshed"] = args(start=L + 3, every=4)
    return cases


# ---------------------------------------------------------------------------
# The registry's twins against their references
# ---------------------------------------------------------------------------

def _cases():
    for name in jit.TWINS:
        make = INPUTS.get(name)
        for case in make(np.random.default_rng(1)) if make else ():
            yield pytest.param(name, case, id=f"{name.removeprefix('ecs_loco.core.')}[{case}]")


@pytest.mark.parametrize(("name", "case"), list(_cases()))
def test_every_twin_equals_its_reference_bit_for_bit(name, case):
    twin = jit.TWINS[name]
    args, kwargs = INPUTS[name](np.random.default_rng(1))[case]
    # The dispatching kernel on either switch: the twin where it applies, else the reference.
    want, got = _both(twin.kernel, *args, **kwargs)
    assert _same(want, got)
    if twin.applies is None or twin.applies(*args, **kwargs):
        with jit.use(True):
            assert _same(want, twin.compiled(*_copy(args), **_copy(kwargs)))


def test_every_registered_twin_has_an_input_generator():
    missing = [name for name in jit.TWINS if name not in INPUTS]
    assert not missing, f"twins registered without an input generator in tests/test_jit.py: {missing}"


def test_every_twin_runs_on_some_of_its_inputs():
    idle = []
    for name, twin in jit.TWINS.items():
        cases = INPUTS.get(name, lambda rng: {})(np.random.default_rng(1)).values()
        if not any(twin.applies is None or twin.applies(*a, **k) for a, k in cases):
            idle.append(name)
    assert not idle, f"no input of these twins' generators is one the twin takes: {idle}"


def test_every_twin_is_wired_and_on():
    assert jit.TWINS
    assert all(t.compiled is not None and t.enabled for t in jit.TWINS.values()), list(jit.TWINS.values())


def test_no_kernel_module_reads_the_switch_itself():
    core = Path(jit.__file__).parent.parent
    readers = [p.name for p in core.glob("*.py") if "jit.ENABLED" in p.read_text()]
    assert not readers


# ---------------------------------------------------------------------------
# The registry and the switches
# ---------------------------------------------------------------------------

def test_a_twin_switched_off_alone_leaves_its_reference_running_and_the_others_compiled(monkeypatch):
    ran = []
    distance = jit.TWINS["ecs_loco.core.vec.distance"]
    equal = jit.TWINS["ecs_loco.core.vec.all_equal"]
    monkeypatch.setattr(distance, "compiled", lambda a, b: ran.append("compiled") or np.zeros(len(a)))
    a = np.ones((4, 3))
    with jit.use(True):
        with jit.without("ecs_loco.core.vec.distance"):
            assert not distance.enabled and equal.enabled
            distance.kernel(a, a)
        assert distance.enabled
        distance.kernel(a, a)
    assert ran == ["compiled"]


def test_a_twin_switch_takes_a_registered_name_and_a_bool():
    with pytest.raises(KeyError, match="no twinned kernel named 'nothing'"):
        jit.set_twin_enabled("nothing", False)
    with pytest.raises(TypeError, match="flag must be a bool, got 0"):
        jit.set_twin_enabled("ecs_loco.core.vec.distance", 0)


def test_a_kernel_is_twinned_once_and_wired_once():
    with pytest.raises(ValueError, match="already twinned"):
        jit.twinned(jit.TWINS["ecs_loco.core.vec.distance"].reference)
    with pytest.raises(ValueError, match="already has a compiled twin"):
        jit.wire(jit.TWINS["ecs_loco.core.vec.distance"].kernel, lambda a, b: None)
    with pytest.raises(TypeError, match="decorated with jit.twinned"):
        jit.wire(math.sqrt, math.sqrt)


def test_every_system_s_compiled_common_case_is_a_registered_pass():
    import ecs_loco.simulation  # noqa: F401  (imports every system)

    assert set(jit.passes()) >= {"full_move", "anchor", "gait_ride", "stepping_quiet", "ik_fused"}
    assert all(p.enabled and p.doc for p in jit.passes().values())


def test_a_pass_switched_off_takes_its_twins_with_it_and_is_restored():
    import ecs_loco.simulation  # noqa: F401

    anchor_pass = jit.PASSES["anchor"]
    twins = [jit.TWINS[name] for name in anchor_pass.twins]
    assert twins and all(t.on for t in twins)
    with jit.use(True):
        with jit.without("anchor", "gait_ride"):
            assert not anchor_pass.enabled and not jit.PASSES["gait_ride"].runs()
            assert not any(t.on for t in twins) and all(t.enabled for t in twins)
        with jit.without(anchor_pass.twins[0]):  # a twin off alone stays off when its pass comes back on
            with jit.without("anchor"):
                pass
            assert anchor_pass.enabled and not twins[0].on and twins[1].on
        assert anchor_pass.enabled and jit.PASSES["gait_ride"].runs() and all(t.on for t in twins)
    with jit.use(False):
        assert jit.PASSES["gait_ride"].enabled and not jit.PASSES["gait_ride"].runs()


def test_a_pass_switch_takes_a_registered_name_and_a_bool_and_a_pass_is_registered_once():
    import ecs_loco.simulation  # noqa: F401

    with pytest.raises(KeyError, match="no pass named 'nothing'"):
        jit.set_pass_enabled("nothing", False)
    with pytest.raises(TypeError, match="flag must be a bool, got 0"):
        jit.set_pass_enabled("anchor", 0)
    with pytest.raises(KeyError, match="no pass or twinned kernel named 'nothing'"):
        with jit.without("anchor", "nothing"):
            pass
    assert jit.PASSES["anchor"].enabled  # nothing was switched by the refused call
    with pytest.raises(ValueError, match="already registered"):
        jit.register_pass("anchor", "again")
    with pytest.raises(TypeError, match="non-empty strings"):
        jit.register_pass("", "a pass with no name")
    with pytest.raises(TypeError, match="decorated with jit.twinned"):
        jit.register_pass("sqrt", "not a twin", twins=(math.sqrt,))
    assert "sqrt" not in jit.PASSES


def test_the_cache_fill_runs_with_every_registered_pass_off(monkeypatch):
    from ecs_loco.bench import compile_cost

    monkeypatch.setitem(jit.PASSES, "late", jit.Pass("late", "a pass registered after the others", ()))
    with compile_cost._common_cases_off():
        assert not any(p.enabled for p in jit.PASSES.values())
    assert all(p.enabled for p in jit.PASSES.values())


def test_the_dispatching_kernel_keeps_the_reference_s_name_and_docstring():
    twin = jit.TWINS["ecs_loco.core.trigger.step_trigger"]
    assert twin.kernel.__name__ == "step_trigger" and twin.kernel.__doc__ == twin.reference.__doc__
    assert jit.reference_of(twin.kernel) is twin.reference


def test_the_twin_benchmark_prints_each_twin_s_saving_and_a_verdict(capsys):
    assert bench_twins.main(["--sizes", "1", "--record", "3", "--repeats", "1", "--warmup", "1", "--ab", "1",
                             "--ab-ticks", "2", "--quiet", "--twins", "ecs_loco.core.full_move.full_motion"]) == 0
    out = capsys.readouterr().out
    assert "| 1: calls | 1: saving | 1: ticks | verdict |" in out
    row = next(line for line in out.splitlines() if line.startswith("| full_move.full_motion | "))
    assert float(row.split(" | ")[1]) > 0  # a lone spider's Movement tries its compiled pass every tick
    assert "| all twins | " in out
    with pytest.raises(SystemExit):
        bench_twins.main(["--twins", "nothing"])


def test_batches_the_compiled_solve_does_not_take_still_go_through_numpy_and_agree():
    rng = np.random.default_rng(12)
    A, B, C, T, H = _chains(rng, 60)
    # A (2, 30) batch and a broadcast root are numpy's path whatever the switch says.
    want, got = _both(ik.solve_two_bone, A[:1], B.reshape(2, 30, 3), C.reshape(2, 30, 3), T.reshape(2, 30, 3))
    assert _same(want, got)


def test_the_compiled_row_transform_refuses_an_index_past_the_bodies():
    R = np.tile(np.eye(3), (2, 1, 1))
    with jit.use(True), pytest.raises(IndexError):
        frames.transform_rows(R, np.zeros((2, 3)), np.array([0, 2]), np.zeros((2, 3)))


def test_a_centre_of_mass_far_off_is_measured_by_the_numpy_path_on_either_switch():
    pts, planted, com = _feet(np.random.default_rng(30), 60, 6)
    com[7] = (1e30, -1e30)
    want, got = _both(support.support_margin, pts, planted, com)
    assert _same(want, got)
    assert got[7] < -1e29


def test_one_creature_s_margin_equals_the_numpy_one_however_numpy_sums_its_feet():
    rng = np.random.default_rng(5)
    for _ in range(300):
        n = int(rng.integers(8, 17))
        pts = rng.normal(size=(1, n, 2)) + 10.0 * rng.normal(size=(1, 1, 2))
        com = pts.mean(axis=1) + 0.3 * rng.normal(size=(1, 2))
        want, got = _both(support.support_margin, pts, np.ones((1, n), bool), com)
        assert _same(want, got), (pts, com)


@pytest.mark.parametrize("terrain", ["hills", "fine hills"])
def test_the_compiled_heightfield_lookups_equal_the_numpy_ones_bit_for_bit(terrain):
    T, x, z = _heightfield_queries(np.random.default_rng(31))[terrain]
    want, got = _both(lambda: (T.height_at(x, z), *T.ground_and_field(x, z), T.ground_at(x, z)[0]))
    assert all(_same(a, b) for a, b in zip(want, got))


def _walk(creature, n, ticks):
    sim, _ = crowd(n, 0, creature=creature)
    states = []
    for _ in range(ticks // 30):
        sim.step(30)
        w = sim.world
        states.append([np.array(a) for a in (
            w.joints, w.body[Transform].position, w.body[Transform].rotation,
            w.limb[TipConstraint].position, w.limb[TipConstraint].planted,
        )])
    sim.close()
    return states


@pytest.mark.slow
@pytest.mark.parametrize(("creature", "n"), [("spider", 12), ("mech_spider", 3), ("alien_crab", 3), ("centipede", 2)])
def test_a_crowd_walks_the_same_bits_on_either_kernels(creature, n):
    want, got = _both(_walk, creature, n, 180)
    assert _same(want, got)


@pytest.mark.parametrize(("creature", "n"), [("spider", 1), ("spider", 10), ("alien_crab", 1), ("centipede", 1)])
def test_the_arc_screen_of_real_walks_is_the_numpy_one_and_the_ground_bound_s(creature, n):
    sim, _ = crowd(n, 0, creature=creature)
    for _ in range(6):
        sim.step(10)
        w = sim.world
        args = (w.body[Transform].position, w.body[AwarenessCircle].radius, SQUARE_MARGIN, w.max_chain)
        with jit.use(True):
            assert jit.TWINS["ecs_loco.core.heightfield._circles_to_probe"].applies(w.terrain._field, *args,
                                                                                    w.terrain._bounds)
        want, got = _both(w.terrain.circles_to_probe, *args)
        assert _same(want, got)
        for share in (0.5, 0.2, 0.0):  # limits the hills exceed in some or all of these squares
            tight = _both(w.terrain.circles_to_probe, *args[:3], w.max_chain * share)
            assert _same(*tight)
        # The same bodies the composition over any ground (the ground's range bound) picks.
        assert np.array_equal(got[0], ArcLimit._needs(w)) and got[1] == np.count_nonzero(got[0])
    sim.close()


def test_the_switch_takes_only_a_bool_and_restores_itself():
    before = jit.ENABLED
    with pytest.raises(TypeError, match="flag must be a bool, got 1"):
        jit.set_enabled(1)
    with jit.use(not before):
        assert jit.ENABLED is (not before)
        assert jit.backend() == ("numba" if not before else "numpy")
    assert jit.ENABLED is before


def test_the_gate_strength_of_a_row_out_of_range_raises_index_error_on_either_kernels():
    cols = (np.ones(3), np.zeros(3, bool), np.ones(3), np.full(3, 2.0), np.ones(3), np.ones(3, bool))
    for flag in (False, True):
        with jit.use(flag), pytest.raises(IndexError):
            schedule.asked_gate_strength(np.array([0, 3]), *cols)


def test_a_limb_of_no_group_or_a_body_of_no_chain_raises_index_error_on_either_kernels():
    feet = (np.ones(2, bool), np.zeros(2, bool))
    groups = (np.zeros(2), np.ones(2), np.ones(2), np.ones(2), np.ones(2), np.ones(2, bool), np.ones(2, bool))
    h = np.zeros((2, 3))
    for flag in (False, True):
        with jit.use(flag):
            with pytest.raises(IndexError):
                schedule.move_screen(np.array([0, 2]), *feet, *groups)
            with pytest.raises(IndexError):
                reach.chain_fraction_in_annulus(h, h + 0.1, h, 0.1, 0.7, np.array([0, 1]), np.array([0, 5]))
