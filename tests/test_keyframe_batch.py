"""KeyframePlayback's batched tick against :func:`pose_at` per clip group: the same bits every tick.

The system computes the heading rotations and the ground under the roots once
for all players; the reference below is the per-group form it replaces, one
:func:`ecs_loco.systems.keyframe_playback.pose_at` a clip group. Two copies of the
demo-like scene (four clip groups: spider, crab, centipede and mech spider
playing their walks) run in lock step on both kernel paths.
"""

from __future__ import annotations

import numpy as np
import pytest

from ecs_loco.bench.targets import demo_like_scene
from ecs_loco.components import KeyframeAnimation, Transform
from ecs_loco.core import jit
from ecs_loco.systems import keyframe_playback
from ecs_loco.systems.keyframe_playback import KeyframePlayback, pose_at


def _per_group(system, w) -> None:
    if not w.clip_groups:
        return
    A, T = w.animated[KeyframeAnimation], w.animated[Transform]
    A.time[:] += w.dt * A.rate
    for g in w.clip_groups:
        rows = g.rows
        pos, joints = pose_at(g.clip, A.time[rows], A.origin[rows], T.yaw[rows], w.terrain)
        T.position[rows] = pos
        g.pose[:] = joints


def _state(w) -> list[bytes]:
    T, A = w.animated[Transform], w.animated[KeyframeAnimation]
    return [T.position.tobytes(), A.time.tobytes()] + [g.pose.tobytes() for g in w.clip_groups]


@pytest.mark.parametrize("compiled", [False, True])
def test_the_batched_tick_gives_pose_at_s_bits_for_every_clip_group(monkeypatch, compiled):
    if compiled and not jit.AVAILABLE:
        pytest.skip("numba is not installed")
    batched = KeyframePlayback.run
    with jit.use(compiled):
        sims = [demo_like_scene(0) for _ in range(2)]
        for _ in range(20):
            for run, sim in zip((_per_group, batched), sims):
                monkeypatch.setattr(keyframe_playback.KeyframePlayback, "run", run)
                sim.step(1)
            assert _state(sims[0].world) == _state(sims[1].world)
        assert len(sims[1].world.clip_groups) >= 2  # the batching spans several groups
        assert np.isfinite(sims[1].world.animated[Transform].position).all()
        for sim in sims:
            sim.close()
