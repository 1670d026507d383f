"""The demo's frame statistics: what ``--stats`` and the demo's benchmark report of the recorded frames."""

from __future__ import annotations

import numpy as np

__all__ = ["WARMUP_FRAMES", "summarise"]

#: Frames ``--stats`` leaves out at the start (first tick, shader and kernel compiles, caches filling),
#: at most a fifth of the frames run.
WARMUP_FRAMES = 30


def summarise(timings, creatures=(0, 0), tick_s: float = 1 / 60, warmup: int | None = None) -> dict:
    """Statistics of recorded frames ``(frame ms, sim ms, render ms, ticks)``, over the measured ones.

    The first ``warmup`` frames are left out (default: :data:`WARMUP_FRAMES`,
    at most a fifth of them and at least the first, which holds the first
    tick and the compiles). ``frames`` counts every frame recorded;
    ``sim_seconds`` is the game time the measured frames advanced (ticks of
    ``tick_s``), ``wall_seconds`` the real time they took, and
    ``sim_wall_ratio`` their quotient (1: real time kept). ``sim_ms_*`` is
    the ticks' cost per frame, ``tick_ms_mean`` per tick, ``render_ms_*`` the
    drawing's per frame.
    """
    n = len(timings)
    if warmup is None:
        warmup = min(WARMUP_FRAMES, max(1, n // 5)) if n > 1 else 0
    measured = timings[warmup:]
    frame = np.array([t[0] for t in measured]) if measured else np.zeros(1)
    sim = np.array([t[1] for t in measured]) if measured else np.zeros(1)
    ren = np.array([t[2] for t in measured]) if measured else np.zeros(1)
    ticks = np.array([t[3] for t in measured]) if measured else np.zeros(1)
    sim_seconds = float(ticks.sum() * tick_s)
    wall_seconds = float(frame.sum() / 1000.0)
    return {
        "frames": n,
        "warmup_frames": warmup,
        "fps_mean": float(1000.0 / frame.mean()),
        "fps_median": float(1000.0 / np.median(frame)),
        "frame_ms_mean": float(frame.mean()),
        "frame_ms_p90": float(np.percentile(frame, 90)),
        "sim_ms_mean": float(sim.mean()),
        "sim_ms_p90": float(np.percentile(sim, 90)),
        "tick_ms_mean": float(sim.sum() / max(ticks.sum(), 1)),
        "render_ms_mean": float(ren.mean()),
        "render_ms_p90": float(np.percentile(ren, 90)),
        "ticks_per_frame_mean": float(ticks.mean()),
        "sim_seconds": sim_seconds,
        "wall_seconds": wall_seconds,
        "sim_wall_ratio": sim_seconds / wall_seconds if wall_seconds > 0 else 0.0,
        "procedural_creatures": int(creatures[0]),
        "keyframe_creatures": int(creatures[1]),
    }
