"""``python -m demo_game --bench``: the thesis's Figures 4.1-4.3, measured here.

Four headless runs of the demo level with one spider and the camera following
it, ``seconds`` each: idle and walking, keyframe-animated (the baked clip
played back) and procedural. Frames run as fast as the machine allows; the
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


def one_run(app_holder: dict, level, name: str, clip, forward: float, seconds: float, width: int,
            height: int) -> dict:
    world = DemoWorld(level, creature="spider", twins=False, gallery=False, keyframe_clip=clip, spawn=START)
    app = app_holder.get("app")
    if app is None:
        app = App(width, height, visible=False, world=world)
        app_holder["app"] = app
    else:
        app.world.sim.close()
        app.world = world
        pos, yaw = world.player_pose()
        app.camera.snap(pos)
        app.camera.yaw = yaw
    app.autodrive = (forward, 0.0, 0.0, False)
    app.timings = []
    app.first_frame = True
    app.accumulator = 0.0
    start = time.perf_counter()
    last = start
    next_report = start + 1.0
    frame = 0
    times = []
    while True:
        now = time.perf_counter()
        if now - start >= seconds:
            break
        dt = now - last if frame else 1 / 60
        last = now
        sim_ms, render_ms, ticks = app.frame(dt)
        app.window.flip()
        end = time.perf_counter()
        app.timings.append(((end - now) * 1e3, sim_ms, render_ms, ticks))
        times.append(now - start)
        frame += 1
        if end >= next_report:
            recent = [t[0] for t in app.timings[-30:]]
            print(f"  [{name}] {end - start:5.1f}/{seconds:g} s  {frame} frames  "
                  f"fps {1000.0 / np.mean(recent):6.1f}", file=sys.stderr, flush=True)
            next_report += 1.0
    summary = summarise(app.timings, creatures=world.counts())
    return {"name": name, "summary": summary, "t_s": times, "frames": [list(t) for t in app.timings]}


def table(results: dict) -> str:
    """Markdown table of the four runs' means beside the thesis's."""
    lines = [
        ("| state | keyframe FPS | procedural FPS | procedural/keyframe frame time | drop | "
        "thesis FPS (animated / procedural) | thesis drop |"),
        "|---|---|---|---|---|---|---|",
    ]
    for state in ("idle", "walking"):
        k = results[f"{state} keyframe"]["summary"]
        p = results[f"{state} procedural"]["summary"]
        ratio = p["frame_ms_mean"] / k["frame_ms_mean"]
        drop = 100.0 * (1.0 - p["fps_mean"] / k["fps_mean"])
        ta, tp = THESIS[state]
        lines.append(
            f"| {state} | {k['fps_mean']:.1f} | {p['fps_mean']:.1f} | {ratio:.3f} | {drop:.1f} % | "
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


def run_bench(seconds: float, out: str, width: int = 1280, height: int = 720) -> dict:
    """Run the four runs and write the files (see the module docstring); returns the results."""
    if not seconds > 0:
        raise ValueError(f"seconds must be > 0, got {seconds!r}")
    os.makedirs(out, exist_ok=True)
    level = build_level()
    holder: dict = {}
    results = {}
    try:
        for name, _state, _kind, clip, forward in RUNS:
            print(f"bench: {name} ({seconds:g} s)", file=sys.stderr, flush=True)
            results[name] = one_run(holder, level, name, clip, forward, seconds, width, height)
    finally:
        if "app" in holder:
            holder["app"].close()
    md = table(results)
    meta = {"seconds": seconds, "resolution": [width, height], "python": platform.python_version(),
            "machine": platform.machine(), "cpus": os.cpu_count()}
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
