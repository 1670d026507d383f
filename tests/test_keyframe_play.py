"""KeyframePlayback's fused passes (:mod:`ecs_loco.systems.keyframe_play`) against its per-group path.

Two copies of the demo-like scene (four clip groups: spider, crab, centipede and
mech spider playing their walks) run in lock step, one with the passes and one
without, compared after every tick: the looping walks, the same clips played
once (held at their last keyframe), and the times of the players disturbed
between ticks (a player before the clip's start, one cycles ahead).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

pytest.importorskip("numba")

from ecs_loco.bench.targets import demo_like_scene  # noqa: E402
from ecs_loco.components import KeyframeAnimation  # noqa: E402
from ecs_loco.core import jit  # noqa: E402
from ecs_loco.systems import keyframe_playback  # noqa: E402

from lockstep import Lockstep  # noqa: E402

PASS = "clip_groups"


class _Pair(Lockstep):
    """Two copies of the demo-like scene in lock step, the second played in the fused passes; counts them."""

    def __init__(self, monkeypatch) -> None:
        self.fused = 0
        play = keyframe_playback.play_groups

        def counting_play(packed, w):
            took, packed = play(packed, w)
            self.fused += took
            return took, packed

        monkeypatch.setattr(keyframe_playback, "play_groups", counting_play)
        super().__init__(lambda: demo_like_scene(0), PASS)


@pytest.fixture(autouse=True)
def _compiled():
    with jit.use(True):
        yield


def test_the_scene_s_walks_give_the_same_bits_with_the_fused_passes_and_without(monkeypatch):
    pair = _Pair(monkeypatch)
    try:
        pair.step(40)
        assert len(pair.on.world.clip_groups) >= 3  # several clips, so several groups in one pass
        assert pair.fused == 40  # every tick of the second copy, none of the first
    finally:
        pair.close()


def test_clips_played_once_and_disturbed_times_give_the_same_bits(monkeypatch):
    pair = _Pair(monkeypatch)
    rng = np.random.default_rng(3)

    def play_once(sim, _ids):
        for g in sim.world.clip_groups[::2]:
            g.clip = dataclasses.replace(g.clip, loop=False)

    def disturb(sim):
        A = sim.world.animated[KeyframeAnimation]
        pick = np.random.default_rng(int(draw[0])).integers(0, len(A.time), 2)
        A.time[pick[0]] = -0.25 * draw[1]
        A.time[pick[1]] += 7.0 * draw[1]

    try:
        pair.step(1)  # the groups are packed at the first tick
        pair.each(play_once)
        for _ in range(12):
            draw = rng.integers(0, 1000, 2)
            pair.step(1, before=disturb)
        assert pair.fused == 13
    finally:
        pair.close()
