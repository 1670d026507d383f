"""``python -m demo_game --bench``: the thesis's Figures 4.1-4.3, measured here.

Four headless runs of the demo level with one spider and the camera following
it, ``seconds`` each: idle and walking, keyframe-animated (the baked clip
played back) and procedural. The runs are interleaved in one-second slices
(each keeps its own world and clock), so a load change on a shared machine
hits all four alike. Frames run as fast as the machine allows; the
simulation keeps its fixed 60 Hz ticks (the thesis's Unity build likewise ran
locomotion in fixed 50 Hz steps). Writes to ``out``:

- ``bench.json``: per-run summaries and per-frame times (frame, sim, render ms; ticks);
- ``bench_frames.csv``: the same per-frame times, one row per frame;
- ``bench_fps.png``: FPS over time for the four runs (0.5 s bins);
- ``bench_table.md``: means, the procedural/keyframe frame-time ratio, and the thesis's numbers.

Progress goes to stderr, a line per second.
"""

from __future__ import annotations

import csv
import json
import os
import platform
import sys
import time

import numpy as np

from demo_game.app import App, summarise
from demo_game.level import build_level
from demo_game.world import DemoWorld
from ecs_loco.extras import require

#: (run name, state, kind, keyframe clip or None, drive forward)
RUNS = (
    ("idle keyframe", "idle", "keyframe", "idle", 0.0),
    ("idle procedural", "idle", "procedural", None, 0.0),
    ("walking keyframe", "walking", "keyframe", "walk", 1.0),
    ("walking procedural", "walking", "procedural", None, 1.0),
)
#: Thesis §4.3.1 mean FPS (animated, procedural).
THESIS = {"idle": (323.0, 307.0), "walking": (309.0, 294.0)}
#: Start of the walk: a clear stretch along the level's south edge, heading +x.
START = (-18.0, -45.0, 90.0)


class _Run:
    """One of the four configurations: its world, camera state and recorded frames."""

    def __init__(self, level, name: str, clip, forward: float) -> None:
        self.name = name
        self.forward = forward
        self.world = DemoWorld(level, creature="spider", twins=False, gallery=False, keyframe_clip=clip, spawn=START)
        pos, yaw = self.world.player_pose()
        self.camera = (pos, yaw)
        self.elapsed = 0.0
        self.t_s: list[float] = []
        self.frames: list[tuple] = []
        self.accumulator = 0.0


def _slice(app: App, run: _Run, seconds: float, progress) -> None:
    """Play ``run`` in ``app`` for ``seconds`` of wall time, appending its frames."""
    app.world = run.world
    app.autodrive = (run.forward, 0.0, 0.0, False)
    app.timings = run.frames
    app.accumulator = run.accumulator
    app.first_frame = True  # the switch itself is not game time
    start = time.perf_counter()
    last = None
    while True:
        now = time.perf_counter()
        if now - start >= seconds:
            break
        dt = 1 / 60 if last is None else now - last
        last = now
        sim_ms, render_ms, ticks = app.frame(dt)
        app.window.flip()
        end = time.perf_counter()
        run.frames.append(((end - now) * 1e3, sim_ms, render_ms, ticks))
        run.t_s.append(run.elapsed + (now - start))
        progress()
    run.elapsed += time.perf_counter() - start
    run.accumulator = app.accumulator


def table(results: dict) -> str:
    """Markdown table of the four runs' means beside the thesis's."""
    lines = [
        ("| state | keyframe FPS | procedural FPS | procedural/keyframe frame time | drop | "
         "extra sim ms per frame | thesis FPS (animated / procedural) | thesis drop |"),
        "|---|---|---|---|---|---|---|---|",
    ]
    for state in ("idle", "walking"):
        k = results[f"{state} keyframe"]["summary"]
        p = results[f"{state} procedural"]["summary"]
        ratio = p["frame_ms_mean"] / k["frame_ms_mean"]
        drop = 100.0 * (1.0 - p["fps_mean"] / k["fps_mean"])
        ta, tp = THESIS[state]
        lines.append(
            f"| {state} | {k['fps_mean']:.1f} | {p['fps_mean']:.1f} | {ratio:.3f} | {drop:.1f} % | "
            f"{p['sim_ms_mean'] - k['sim_ms_mean']:.2f} | "
            f"{ta:.0f} / {tp:.0f} | {100 * (1 - tp / ta):.1f} % (ratio {ta / tp:.3f}) |"
        )
    lines.append("")
    lines.append("| run | frames | FPS mean | FPS median | frame ms mean | sim ms mean | render ms mean |")
    lines.append("|---|---|---|---|---|---|---|")
    for name, r in results.items():
        s = r["summary"]
        lines.append(f"| {name} | {s['frames']} | {s['fps_mean']:.1f} | {s['fps_median']:.1f} | "
                     f"{s['frame_ms_mean']:.2f} | {s['sim_ms_mean']:.3f} | {s['render_ms_mean']:.2f} |")
    return "\n".join(lines) + "\n"


def plot(results: dict, path: str) -> None:
    require("plot", "the demo benchmark's plot")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5), dpi=100)
    styles = {"idle keyframe": ("tab:blue", "--"), "idle procedural": ("tab:blue", "-"),
              "walking keyframe": ("tab:orange", "--"), "walking procedural": ("tab:orange", "-")}
    for name, r in results.items():
        t = np.asarray(r["t_s"])
        ms = np.asarray([f[0] for f in r["frames"]])
        if len(t) == 0:
            continue
        bins = np.floor(t / 0.5).astype(int)
        count = np.bincount(bins)
        total = np.bincount(bins, weights=ms)
        keep = count > 0
        fps = 1000.0 * count[keep] / total[keep]
        colour, ls = styles.get(name, (None, "-"))
        ax.plot((np.nonzero(keep)[0] + 0.5) * 0.5, fps, ls, color=colour, label=name)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("frames per second")
    ax.set_title("One spider, keyframe-animated vs procedural (headless, software OpenGL)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def run_bench(seconds: float, out: str, width: int = 1280, height: int = 720, slice_s: float = 1.0) -> dict:
    """Run the four runs and write the files (see the module docstring); returns the results.

    The runs are interleaved in slices of ``slice_s`` seconds (each keeps its own
    world and clock), so that a load change on a shared machine hits all four alike.
    """
    if not seconds > 0:
        raise ValueError(f"seconds must be > 0, got {seconds!r}")
    if not slice_s > 0:
        raise ValueError(f"slice_s must be > 0, got {slice_s!r}")
    os.makedirs(out, exist_ok=True)
    level = build_level()
    runs = [_Run(level, name, clip, forward) for name, _state, _kind, clip, forward in RUNS]
    app = App(width, height, visible=False, world=runs[0].world)
    clock = {"next": time.perf_counter() + 1.0, "start": time.perf_counter()}
    total = seconds * len(runs)

    def progress() -> None:
        now = time.perf_counter()
        if now >= clock["next"]:
            clock["next"] += 1.0
            done = sum(r.elapsed for r in runs)
            fps = ", ".join(f"{r.name} {1000.0 / np.mean([f[0] for f in r.frames[-30:]]):.1f}"
                            for r in runs if r.frames)
            print(f"  bench {now - clock['start']:5.1f} s of ~{total:g} s ({done:5.1f} s recorded)  fps: {fps}",
                  file=sys.stderr, flush=True)

    try:
        print(f"bench: {', '.join(r.name for r in runs)}; {seconds:g} s each, interleaved in "
              f"{slice_s:g} s slices", file=sys.stderr, flush=True)
        while any(r.elapsed < seconds for r in runs):
            for r in runs:
                if r.elapsed < seconds:
                    pos, yaw = r.world.player_pose()
                    app.camera.snap(pos)
                    app.camera.yaw = yaw
                    _slice(app, r, min(slice_s, seconds - r.elapsed), progress)
    finally:
        app.close()
        for r in runs:
            r.world.sim.close()
    results = {r.name: {"name": r.name,
                        "summary": summarise(r.frames, creatures=r.world.counts(), tick_s=r.world.sim.dt, warmup=0),
                        "t_s": r.t_s, "frames": [list(f) for f in r.frames]} for r in runs}
    md = table(results)
    meta = {"seconds": seconds, "slice_s": slice_s, "resolution": [width, height],
            "python": platform.python_version(), "machine": platform.machine(), "cpus": os.cpu_count()}
    with open(os.path.join(out, "bench.json"), "w") as f:
        json.dump({"meta": meta, "runs": results}, f)
    with open(os.path.join(out, "bench_frames.csv"), "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(["run", "frame", "t_s", "frame_ms", "sim_ms", "render_ms", "ticks"])
        for name, r in results.items():
            for i, (t, fr) in enumerate(zip(r["t_s"], r["frames"])):
                wr.writerow([name, i, f"{t:.6f}", f"{fr[0]:.4f}", f"{fr[1]:.4f}", f"{fr[2]:.4f}", fr[3]])
    plot(results, os.path.join(out, "bench_fps.png"))
    with open(os.path.join(out, "bench_table.md"), "w") as f:
        f.write(md)
    print(md)
    return results
