"""Tests of keyframe clips (ecs_loco.core.clip.Clip).

``Clip.sample`` is batched over playback times; it is checked against a slow
scalar twin written here (a linear scan for the keyframe, plain Python lerp
per coordinate) on seeded random clips, plus validation, exact keyframes,
looping root motion and clamping.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from conftest import ATOL_EXACT
from hypothesis import given, settings
from hypothesis import strategies as st

from ecs_loco.core.clip import Clip

#: Metres: sampled positions of clips a few metres across (round-off only).
ATOL_METRES = 1e-9

NAME = "test_walk"

#: (T keyframes, L limbs, J joints, S sections, number of playback times)
SHAPES = [(2, 1, 2, 1, 1), (5, 4, 3, 2, 9), (9, 6, 4, 3, 64)]


def random_clip(seed, T, L, J, S, loop=True, name=NAME):
    rng = np.random.default_rng(seed)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.05, 0.4, T - 1))])
    joints = rng.uniform(-2.0, 2.0, (T, L, J, 3))
    root = np.cumsum(rng.uniform(-0.3, 0.5, (T, 3)), axis=0)
    root[:, 1] = rng.uniform(0.4, 0.6, T)  # height above the ground
    section_pos = rng.uniform(-1.0, 1.0, (T, S, 3))
    section_yaw = rng.uniform(-0.5, 0.5, (T, S))
    return Clip(name, times, joints, root, section_pos, section_yaw, loop)


def _fields(clip):
    return clip.times, clip.joints, clip.root, clip.section_pos, clip.section_yaw


def sample_scalar(clip, t):
    """One pose at playback time ``t``, as nested lists."""
    times = clip.times.tolist()
    duration = times[-1]
    if clip.loop:
        cycles = math.floor(t / duration)
        phase = t - cycles * duration
    else:
        cycles = 0
        phase = min(max(t, 0.0), duration)
    i = 0
    while i + 2 < len(times) and times[i + 1] <= phase:
        i += 1
    a = (phase - times[i]) / (times[i + 1] - times[i])
    a = min(max(a, 0.0), 1.0)

    def lerp(x, y):
        return (1.0 - a) * x + a * y

    j0, j1 = clip.joints[i].tolist(), clip.joints[i + 1].tolist()
    joints = [[[lerp(j0[l][j][k], j1[l][j][k]) for k in range(3)] for j in range(len(j0[l]))] for l in range(len(j0))]
    r0, r1 = clip.root[i].tolist(), clip.root[i + 1].tolist()
    first, last = clip.root[0].tolist(), clip.root[-1].tolist()
    motion = [last[0] - first[0], 0.0, last[2] - first[2]]
    root = [lerp(r0[k], r1[k]) + cycles * motion[k] for k in range(3)]
    p0, p1 = clip.section_pos[i].tolist(), clip.section_pos[i + 1].tolist()
    section_pos = [[lerp(p0[s][k], p1[s][k]) for k in range(3)] for s in range(len(p0))]
    y0, y1 = clip.section_yaw[i].tolist(), clip.section_yaw[i + 1].tolist()
    section_yaw = [lerp(y0[s], y1[s]) for s in range(len(y0))]
    return joints, root, section_pos, section_yaw


def _args(T=3, L=2, J=3, S=1):
    """Valid constructor arguments, as a dict to break one at a time."""
    return {
        "times": np.linspace(0.0, 1.0, T),
        "joints": np.zeros((T, L, J, 3)),
        "root": np.zeros((T, 3)),
        "section_pos": np.zeros((T, S, 3)),
        "section_yaw": np.zeros((T, S)),
    }


def _with(field, value, T=3):
    args = _args(T)
    args[field] = value
    return args


# --------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------

BAD_CLIPS = {
    "times not starting at 0": ("times", _with("times", np.array([0.1, 0.5, 1.0]))),
    "times starting below 0": ("times", _with("times", np.array([-0.1, 0.5, 1.0]))),
    "times repeating": ("times", _with("times", np.array([0.0, 0.5, 0.5]))),
    "times decreasing": ("times", _with("times", np.array([0.0, 1.0, 0.5]))),
    "times two-dimensional": ("times", _with("times", np.array([[0.0, 0.5, 1.0]]))),
    "a single keyframe": ("times", dict(_args(1), times=np.array([0.0]))),
    "times with NaN": ("times", _with("times", np.array([0.0, np.nan, 1.0]))),
    "times ending at infinity": ("times", _with("times", np.array([0.0, 0.5, np.inf]))),
    "joints without a joint axis": ("joints", _with("joints", np.zeros((3, 2, 3)))),
    "joints with too few keyframes": ("joints", _with("joints", np.zeros((2, 2, 3, 3)))),
    "joints in two dimensions": ("joints", _with("joints", np.zeros((3, 2, 3, 2)))),
    "joints with NaN": ("joints", _with("joints", np.where(np.arange(18).reshape(3, 2, 3, 1) == 7, np.nan, 0.0) * np.ones(3))),
    "joints with infinity": ("joints", _with("joints", np.full((3, 2, 3, 3), np.inf))),
    "root in two dimensions": ("root", _with("root", np.zeros((3, 2)))),
    "root with too many keyframes": ("root", _with("root", np.zeros((4, 3)))),
    "root flattened": ("root", _with("root", np.zeros(9))),
    "root with infinity": ("root", _with("root", np.array([[0.0, 0.0, 0.0], [0.0, -np.inf, 0.0], [0.0, 0.0, 0.0]]))),
}


@pytest.mark.parametrize("case", list(BAD_CLIPS), ids=list(BAD_CLIPS))
def test_an_invalid_clip_raises_a_value_error_naming_the_clip_and_the_field(case):
    field, args = BAD_CLIPS[case]
    with pytest.raises(ValueError, match=re.escape(f"Clip {NAME!r}") + r".*\b" + field + r"\b"):
        Clip(NAME, **args)


def test_a_valid_clip_is_accepted_and_stored_as_float64():
    args = _args()
    args["joints"] = np.zeros((3, 2, 3, 3), np.int32)
    clip = Clip(NAME, **args)
    for arr in _fields(clip):
        assert arr.dtype == np.float64
    assert clip.duration == 1.0


BAD_SECTIONS = {
    "section_pos of the wrong shape that happens to reshape": _with("section_pos", np.zeros((2, 3, 2)), T=2),
    "section_pos of a shape that cannot reshape": _with("section_pos", np.zeros((3, 1, 2))),
    "section_pos with NaN": _with("section_pos", np.full((3, 1, 3), np.nan)),
    "section_yaw with infinity": _with("section_yaw", np.full((3, 1), np.inf)),
    "section_yaw for more sections than section_pos": _with("section_yaw", np.zeros((3, 4))),
}


@pytest.mark.parametrize("case", list(BAD_SECTIONS), ids=list(BAD_SECTIONS))
def test_invalid_section_arrays_raise_a_value_error_naming_the_clip_and_the_field(case):
    args = BAD_SECTIONS[case]
    field = "section_pos" if "section_pos" in case else "section_yaw"
    with pytest.raises(ValueError, match=re.escape(f"Clip {NAME!r}") + r".*\b" + field + r"\b"):
        Clip(NAME, **args)


# --------------------------------------------------------------------------
# sampling
# --------------------------------------------------------------------------


@pytest.mark.parametrize("T,L,J,S,n", SHAPES)
@pytest.mark.parametrize("loop", [True, False])
def test_sampling_matches_its_scalar_twin_at_random_times(T, L, J, S, n, loop):
    clip = random_clip(100 + T, T, L, J, S, loop)
    rng = np.random.default_rng(200 + n)
    t = rng.uniform(-2.0 * clip.duration, 4.0 * clip.duration, n)
    joints, root, sp, sy = clip.sample(t)
    assert joints.shape == (n, L, J, 3)
    assert root.shape == (n, 3)
    assert sp.shape == (n, S, 3)
    assert sy.shape == (n, S)
    for m in range(n):
        w_joints, w_root, w_sp, w_sy = sample_scalar(clip, float(t[m]))
        np.testing.assert_allclose(joints[m], w_joints, rtol=0, atol=ATOL_METRES)
        np.testing.assert_allclose(root[m], w_root, rtol=0, atol=ATOL_METRES)
        np.testing.assert_allclose(sp[m], w_sp, rtol=0, atol=ATOL_METRES)
        np.testing.assert_allclose(sy[m], w_sy, rtol=0, atol=ATOL_METRES)


@pytest.mark.parametrize("loop", [True, False])
def test_sampling_at_the_keyframe_times_returns_the_keyframes_exactly(loop):
    clip = random_clip(1, 7, 3, 3, 2, loop)
    keys = clip.times if not loop else clip.times[:-1]  # a loop's last time is the next cycle's start
    joints, root, sp, sy = clip.sample(keys)
    n = len(keys)
    assert np.array_equal(joints, clip.joints[:n])
    assert np.array_equal(root, clip.root[:n])
    assert np.array_equal(sp, clip.section_pos[:n])
    assert np.array_equal(sy, clip.section_yaw[:n])


def test_halfway_between_two_keyframes_the_pose_is_their_average():
    clip = random_clip(2, 4, 2, 2, 1, loop=False)
    mid = 0.5 * (clip.times[:-1] + clip.times[1:])
    joints, root, sp, sy = clip.sample(mid)
    np.testing.assert_allclose(joints, 0.5 * (clip.joints[:-1] + clip.joints[1:]), rtol=0, atol=ATOL_METRES)
    np.testing.assert_allclose(root, 0.5 * (clip.root[:-1] + clip.root[1:]), rtol=0, atol=ATOL_METRES)
    np.testing.assert_allclose(sp, 0.5 * (clip.section_pos[:-1] + clip.section_pos[1:]), rtol=0, atol=ATOL_METRES)
    np.testing.assert_allclose(sy, 0.5 * (clip.section_yaw[:-1] + clip.section_yaw[1:]), rtol=0, atol=ATOL_METRES)


def test_between_two_keyframes_the_pose_moves_linearly_in_time():
    clip = random_clip(3, 3, 2, 2, 1, loop=False)
    t0, t1 = clip.times[1], clip.times[2]
    fractions = np.linspace(0.0, 1.0, 11)
    joints, root, _, _ = clip.sample(t0 + fractions * (t1 - t0))
    want = clip.joints[1] + fractions[:, None, None, None] * (clip.joints[2] - clip.joints[1])
    np.testing.assert_allclose(joints, want, rtol=0, atol=ATOL_METRES)
    # Equal time steps give equal steps of the root.
    np.testing.assert_allclose(np.diff(root, axis=0), np.broadcast_to(np.diff(root, axis=0)[0], (10, 3)), atol=ATOL_METRES)


def test_the_cycle_motion_is_the_net_horizontal_root_displacement():
    clip = random_clip(4, 5, 1, 2, 1)
    before = clip.root.copy()
    motion = clip.cycle_motion
    assert motion.shape == (3,)
    assert motion[1] == 0.0
    assert motion[0] == clip.root[-1, 0] - clip.root[0, 0]
    assert motion[2] == clip.root[-1, 2] - clip.root[0, 2]
    assert clip.root[-1, 1] != clip.root[0, 1]  # so y = 0 above is not by accident
    assert np.array_equal(clip.root, before)  # reading it leaves the clip alone
    assert np.array_equal(clip.cycle_motion, motion)


@pytest.mark.parametrize("cycles", [1, 2, 5, -1, -3])
def test_a_looping_clip_repeats_its_pose_and_carries_the_root_forward_per_cycle(cycles):
    clip = random_clip(5, 6, 3, 2, 2, loop=True)
    t = np.random.default_rng(6).uniform(0.0, clip.duration, 25)
    joints, root, sp, sy = clip.sample(t)
    j2, r2, sp2, sy2 = clip.sample(t + cycles * clip.duration)
    tol = ATOL_METRES * (1 + abs(cycles))
    np.testing.assert_allclose(j2, joints, rtol=0, atol=tol)
    np.testing.assert_allclose(sp2, sp, rtol=0, atol=tol)
    np.testing.assert_allclose(sy2, sy, rtol=0, atol=tol)
    np.testing.assert_allclose(r2, root + cycles * clip.cycle_motion, rtol=0, atol=tol)


def test_a_looping_clip_at_its_duration_starts_the_next_cycle():
    clip = random_clip(7, 4, 2, 2, 1, loop=True)
    joints, root, _, _ = clip.sample(np.array([clip.duration, 2 * clip.duration]))
    assert np.array_equal(joints[0], clip.joints[0])
    np.testing.assert_allclose(root[0], clip.root[0] + clip.cycle_motion, rtol=0, atol=ATOL_EXACT)
    np.testing.assert_allclose(root[1], clip.root[0] + 2 * clip.cycle_motion, rtol=0, atol=ATOL_EXACT)
    # Horizontally the next cycle starts where this one ended.
    np.testing.assert_allclose(root[0, [0, 2]], clip.root[-1, [0, 2]], rtol=0, atol=ATOL_EXACT)


@pytest.mark.parametrize("t", [-0.001, -1.0, -50.0])
def test_a_non_looping_clip_holds_its_first_keyframe_before_the_start(t):
    clip = random_clip(8, 4, 2, 3, 2, loop=False)
    joints, root, sp, sy = clip.sample(np.array([t]))
    assert np.array_equal(joints[0], clip.joints[0])
    assert np.array_equal(root[0], clip.root[0])
    assert np.array_equal(sp[0], clip.section_pos[0])
    assert np.array_equal(sy[0], clip.section_yaw[0])


@pytest.mark.parametrize("extra", [0.0, 0.001, 1.0, 50.0])
def test_a_non_looping_clip_holds_its_last_keyframe_after_the_end_without_root_motion(extra):
    clip = random_clip(9, 4, 2, 3, 2, loop=False)
    joints, root, sp, sy = clip.sample(np.array([clip.duration + extra]))
    assert np.array_equal(joints[0], clip.joints[-1])
    assert np.array_equal(root[0], clip.root[-1])
    assert np.array_equal(sp[0], clip.section_pos[-1])
    assert np.array_equal(sy[0], clip.section_yaw[-1])


def test_the_duration_is_the_last_keyframe_time():
    clip = random_clip(10, 6, 1, 1, 1)
    assert clip.duration == float(clip.times[-1])
    assert isinstance(clip.duration, float)


@settings(max_examples=150)
@given(st.integers(0, 10_000), st.floats(0.0, 1.0))
def test_a_sampled_pose_lies_between_the_two_keyframes_around_it(seed, fraction):
    clip = random_clip(seed, 5, 2, 2, 1, loop=False)
    t = fraction * clip.duration
    i = min(int(np.searchsorted(clip.times, t, side="right")) - 1, len(clip.times) - 2)
    joints, root, _, _ = clip.sample(np.array([t]))
    for got, keys in ((joints[0], clip.joints), (root[0], clip.root)):
        lo = np.minimum(keys[i], keys[i + 1]) - ATOL_EXACT
        hi = np.maximum(keys[i], keys[i + 1]) + ATOL_EXACT
        assert np.all((lo <= got) & (got <= hi))


@settings(max_examples=100)
@given(st.integers(0, 10_000), st.floats(1e-6, 1e-3))
def test_a_closed_loop_is_continuous_across_the_cycle_boundary(seed, eps):
    base = random_clip(seed, 6, 2, 2, 1)
    joints = base.joints.copy()
    joints[-1] = joints[0]  # a closed cycle: the last pose is the first
    root = base.root.copy()
    root[-1, 1] = root[0, 1]
    sp = base.section_pos.copy()
    sp[-1] = sp[0]
    sy = base.section_yaw.copy()
    sy[-1] = sy[0]
    clip = Clip("closed", base.times, joints, root, sp, sy, loop=True)
    before = clip.sample(np.array([clip.duration - eps]))
    after = clip.sample(np.array([clip.duration + eps]))
    # Keyframes differ by at most 4 m (or 1 rad) over at least 0.05 s.
    bound = 2 * eps * 4.0 / 0.05 + ATOL_METRES
    for b, a in zip(before, after):
        assert np.max(np.abs(a - b)) <= bound
