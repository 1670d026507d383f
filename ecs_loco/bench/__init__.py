"""``python -m ecs_loco.bench``: how long a tick takes, for crowds of spiders on hills.

For each crowd size, spiders are spawned on a grid over rolling hills and
driven forward with slowly varied turning; after a warm-up, ``--repeats``
blocks of ``--ticks`` ticks are timed, every tick and every system separately
(``time.perf_counter`` around each processor; esper's own ``timed_process``
rounds to whole milliseconds), with the process CPU time of each tick beside
the wall time (the CPU time is what a busy shared machine perturbs least).
The same sizes are timed for the keyframe baseline (``spawn_animated``
spiders playing a baked walk) and, at small sizes, for a deliberately naive
per-creature, per-leg implementation (``ecs_loco/bench/naive.py``). It measures
the memory a spider takes and whether a long run allocates more and more, prints a table of
medians, and writes a JSON with the raw per-tick times and a PNG plot of cost
against crowd size, plus the realism metrics of a separate, untimed pass (so
recording them does not inflate the timings). Progress goes to stderr.

Kernels: with numba installed (``pip install 'ecs-loco[fast]'``) the tick runs
the compiled twins of its hottest kernels (:mod:`ecs_loco.core.jit`, equal bit
for bit); ``--kernels numpy`` times the pure-numpy path instead, and
``--numpy-sizes`` also times the numpy path at those sizes in the same run, for
the comparison.

Meshes: ``--mesh-sizes`` times the same crowds on the triangle copy of their
hills (:meth:`ecs_loco.MeshGround.from_terrain`, about 130,000 triangles at
1,000 spiders) beside the heightfield, and the time of 8,000 straight-down
ground casts (the feet of 1,000 spiders) on each.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import statistics
import sys
import time
import tracemalloc
from typing import TYPE_CHECKING

import esper
import numpy as np

from ecs_loco.bench import targets
from ecs_loco.bench.naive import NaiveCrowd
from ecs_loco.bench.placing import placements
from ecs_loco.cli import plain
from ecs_loco.core import jit
from ecs_loco.core.mesh._compile import AVAILABLE as MESHES_AVAILABLE
from ecs_loco.extras import install_hint, missing_message, require
from ecs_loco.levels import MeshGround
from ecs_loco.simulation import Simulation

if TYPE_CHECKING:
    from collections.abc import Callable

DEFAULT_SIZES = (1, 10, 100, 250, 500, 1000, 2000, 4000)
SYSTEMS = ("ArcLimit", "Movement", "Anchoring", "Traversability", "Stepping", "Gait", "IK")
#: The thesis's one Unity spider: about 0.16 ms of frame time (3-5 % of FPS).
THESIS_MS_PER_SPIDER = 0.16
TARGET_MS_AT_1000 = 8.0
#: ``--smoke``: a short run for CI, every timed stage at small sizes and a few ticks; the memory run and the
#: metrics pass (long by nature, and covered by the tests) are left out. Each option still overrides.
SMOKE = {"sizes": [1, 10], "ticks": 6, "repeats": 2, "warmup": 2, "keyframe_sizes": [1, 10], "naive_sizes": [1],
         "naive_ticks": 2, "memory_spiders": 0, "memory_ticks": 600, "metrics_spiders": 0, "numpy_sizes": [1],
         "startup": "off"}


def missing_sizes(out: dict, sizes: dict[str, list[int]]) -> list[str]:
    """What the bench's output ``out`` lacks: ``"<section> <n>"`` for each size asked for in ``sizes``
    (section name to sizes: ``results``, ``keyframe``, ``naive``, ``numpy_kernels``) that has no row."""
    gaps = []
    for section, wanted in sizes.items():
        have = {r.get("spiders") for r in out.get(section) or []}
        gaps += [f"{section} {n}" for n in wanted if n not in have]
    return gaps


class Progress:
    """One status line on stderr, rewritten in place, with the time since start and, given ``stages``,
    which stage of how many is running (:meth:`next_stage` moves on)."""

    def __init__(self, enabled: bool = True, stages: int = 0) -> None:
        self.enabled = enabled
        self.tty = sys.stderr.isatty()
        self.t0 = time.perf_counter()
        self.stages = int(stages)
        self.stage = 0

    def next_stage(self) -> None:
        """Count the next stage as started (a crowd size, a baseline size, the memory run, ...)."""
        self.stage += 1

    def __call__(self, text: str) -> None:
        if not self.enabled:
            return
        where = f" stage {self.stage}/{self.stages}" if self.stages else ""
        line = f"[{time.perf_counter() - self.t0:6.1f} s{where}] {text}"
        if self.tty:
            print(f"\r\033[K{line}", end="", file=sys.stderr, flush=True)
        else:  # a log file gets one line per stage
            print(line, file=sys.stderr, flush=True)

    def done(self) -> None:
        if self.enabled and self.tty:
            print("\r\033[K", end="", file=sys.stderr, flush=True)


def crowd(n: int, seed: int = 0, record_metrics: bool = False, creature: str = "spider",
          mesh: bool = False) -> tuple[Simulation, list[int]]:
    """A Simulation with ``n`` creatures on a grid over hills, each walking forward and turning gently.

    ``mesh``: on the hills' triangle copy (:meth:`ecs_loco.MeshGround.from_terrain`) instead.
    """
    terrain, places = placements(n, seed)
    sim = Simulation(MeshGround.from_terrain(terrain) if mesh else terrain, seed=seed, record_metrics=record_metrics)
    ids = []
    for x, z, heading, turn in places:
        b = sim.spawn(creature, x=x, z=z, heading_deg=heading)
        sim.drive(b, forward=1.0, turn=turn)
        ids.append(b)
    return sim, ids


_BAKED: dict[str, object] = {}


def animated_crowd(n: int, seed: int = 0, creature: str = "spider") -> tuple[Simulation, list[int]]:
    """The keyframe baseline: ``n`` creatures playing the baked walk at the same places.

    The walk is baked once per process (baking is the same for every crowd).
    """
    from dataclasses import replace

    from ecs_loco.bake import bake_clip
    from ecs_loco.creatures import reference_creature

    spec = reference_creature(creature)
    if creature not in _BAKED:
        _BAKED[creature] = bake_clip(spec.validated(), "walk")
    spec = replace(spec, clips={**spec.clips, "walk": _BAKED[creature]})
    terrain, places = placements(n, seed)
    sim = Simulation(terrain, seed=seed, record_metrics=False)
    ids = [sim.spawn_animated(spec, "walk", x=x, z=z, heading_deg=h) for x, z, h, _ in places]
    return sim, ids


def time_ticks(sim: Simulation, ticks: int) -> tuple[list[float], dict[str, list[float]]]:
    """Time ``ticks`` ticks: total ms per tick and ms per system per tick."""
    totals, _cpu, per_system = _time_ticks(sim, ticks)
    return totals, per_system


def _time_ticks(sim: Simulation, ticks: int):
    totals, cpu = [], []
    clock, cpu_clock = time.perf_counter, time.process_time
    with sim._active():
        procs = list(esper._processors)
        # Every processor the world runs, the climbing ones a mesh ground installs included.
        per_system: dict[str, list[float]] = {type(p).__name__: [] for p in procs}
        for _ in range(ticks):
            c0 = cpu_clock()
            t0 = clock()
            esper.clear_dead_entities()
            for p in procs:
                a = clock()
                p.process()
                per_system[type(p).__name__].append((clock() - a) * 1e3)
            totals.append((clock() - t0) * 1e3)
            cpu.append((cpu_clock() - c0) * 1e3)
    return totals, cpu, per_system


def _timed_blocks(sim, ticks: int, warmup: int, repeats: int, progress, label: str) -> dict:
    t0 = time.perf_counter()
    sim.step(1)  # the first tick packs the world
    first_tick_ms = (time.perf_counter() - t0) * 1e3
    progress(f"{label}: warm-up ({warmup} ticks)")
    sim.step(warmup)
    totals, cpu, blocks = [], [], []
    per_system: dict[str, list[float]] = {}
    gc_was = gc.isenabled()
    # ``ticks`` timed ticks in all, split into ``repeats`` blocks (a block's median shows the spread).
    repeats = max(1, min(repeats, ticks))
    sizes = [len(b) for b in np.array_split(np.arange(ticks), repeats)]
    for r, block in enumerate(sizes):
        progress(f"{label}: timing block {r + 1}/{repeats} ({block} ticks)")
        gc.collect()
        gc.disable()  # a collection inside a timed tick measures the collector, not the tick
        try:
            t, c, ps = _time_ticks(sim, block)
        finally:
            if gc_was:
                gc.enable()
        totals += t
        cpu += c
        blocks.append(statistics.median(t))
        for k, v in ps.items():
            per_system.setdefault(k, []).extend(v)
    return {
        "first_tick_ms": first_tick_ms,
        "tick_ms_median": statistics.median(totals),
        "tick_ms_p90": float(np.percentile(totals, 90)),
        "block_medians_ms": blocks,
        # On a shared machine a burst of other work inflates whole blocks; the best block is
        # the least disturbed estimate (reported beside the median, never instead of it).
        "tick_ms_best_block": min(blocks),
        "cpu_ms_median": statistics.median(cpu),
        "systems_ms_median": {k: statistics.median(v) for k, v in per_system.items()},
        "tick_ms": totals,
        "cpu_ms": cpu,
    }


def bench_size(n: int, ticks: int, warmup: int, seed: int = 0, repeats: int = 1,
               progress: Callable[[str], None] | None = None) -> dict:
    """Procedural crowd of ``n`` spiders: spawn time, first tick, timed ticks."""
    progress = progress or Progress(False)
    progress(f"{n} spiders: spawning")
    t0 = time.perf_counter()
    sim, _ids = crowd(n, seed)
    spawn_s = time.perf_counter() - t0
    try:
        r = _timed_blocks(sim, ticks, warmup, repeats, progress, f"{n} spiders")
        limbs = sim.world.L
    finally:
        sim.close()
    r.update({
        "spiders": n,
        "limbs": limbs,
        "ticks": ticks,
        "spawn_s": spawn_s,
        "us_per_spider": r["tick_ms_median"] * 1e3 / n,
        "cpu_us_per_spider": r["cpu_ms_median"] * 1e3 / n,
    })
    return r


def ground_casts(n: int = 8000, repeats: int = 20, seed: int = 0) -> dict:
    """Best-of-``repeats`` ms of ``n`` straight-down ground casts (the feet of ``n / 8`` spiders) on the
    hills of :func:`placements` and on their triangle copy, cast from 0.5 m over the ground."""
    terrain, places = placements(max(1, n // 8), seed)
    ground = MeshGround.from_terrain(terrain)
    rng = np.random.default_rng(seed)
    centre = np.array([(x, z) for x, z, _, _ in places])[:, None, :]
    feet = (centre + rng.uniform(-0.6, 0.6, (len(places), 8, 2))).reshape(-1, 2)[:n]
    x, z = np.ascontiguousarray(feet[:, 0]), np.ascontiguousarray(feet[:, 1])
    start = terrain.ground_at(x, z)[0] + 0.5
    out = {"casts": len(x), "triangles": ground.triangle_count}
    for name, call in (("heightfield_ms", lambda: terrain.ground_at(x, z, below=start)),
                       ("mesh_ms", lambda: ground.ground_at(x, z, below=start))):
        call()
        best = math.inf
        for _ in range(repeats):
            t0 = time.perf_counter()
            call()
            best = min(best, time.perf_counter() - t0)
        out[name] = best * 1e3
    return out


def bench_mesh(n: int, ticks: int, warmup: int, seed: int = 0, repeats: int = 1,
               progress: Callable[[str], None] | None = None) -> dict:
    """``n`` spiders on the hills' triangle copy and, in the same run, on the heightfield itself."""
    progress = progress or Progress(False)
    out: dict = {"spiders": n}
    out["triangles"] = MeshGround.from_terrain(placements(n, seed)[0]).triangle_count
    for key, mesh in (("heightfield", False), ("mesh", True)):
        progress(f"{n} spiders on the {key}: spawning")
        sim, _ids = crowd(n, seed, mesh=mesh)
        try:
            r = _timed_blocks(sim, ticks, warmup, repeats, progress, f"{n} spiders on the {key}")
        finally:
            sim.close()
        out[key] = {k: v for k, v in r.items() if k not in ("tick_ms", "cpu_ms")}
    out["ratio"] = out["mesh"]["tick_ms_median"] / out["heightfield"]["tick_ms_median"]
    out["ratio_cpu"] = out["mesh"]["cpu_ms_median"] / out["heightfield"]["cpu_ms_median"]
    return out


def bench_keyframe(n: int, ticks: int, warmup: int, seed: int = 0, repeats: int = 1,
                   progress: Callable[[str], None] | None = None) -> dict:
    """The keyframe baseline at ``n`` spiders (all eight systems installed; only playback has work)."""
    progress = progress or Progress(False)
    progress(f"{n} keyframe spiders: spawning")
    sim, _ids = animated_crowd(n, seed)
    try:
        r = _timed_blocks(sim, ticks, warmup, repeats, progress, f"{n} keyframe spiders")
    finally:
        sim.close()
    r.update({"spiders": n, "ticks": ticks, "us_per_spider": r["tick_ms_median"] * 1e3 / n})
    del r["tick_ms"], r["cpu_ms"]
    return r


def bench_scene(ticks: int, warmup: int, seed: int = 0, repeats: int = 1,
                progress: Callable[[str], None] | None = None) -> dict:
    """The demo-like scene (:func:`ecs_loco.bench.targets.demo_like_scene`): five creatures and five keyframe twins."""
    progress = progress or Progress(False)
    progress("demo-like scene: spawning")
    sim = targets.demo_like_scene(seed)
    try:
        r = _timed_blocks(sim, ticks, warmup, repeats, progress, "demo-like scene")
    finally:
        sim.close()
    r.update({"ticks": ticks})
    del r["tick_ms"], r["cpu_ms"]
    return r


def bench_naive(n: int, ticks: int, seed: int = 0, progress: Callable[[str], None] | None = None) -> dict:
    """The naive per-leg reference (ecs_loco/bench/naive.py) at ``n`` spiders."""
    from ecs_loco.creatures import reference_creature

    progress = progress or Progress(False)
    progress(f"{n} naive spiders")
    terrain, places = placements(n, seed)
    c = NaiveCrowd(reference_creature("spider").validated(), terrain, [(x, z, h) for x, z, h, _ in places])
    for k, (_x, _z, _h, turn) in enumerate(places):
        c.drive(k, forward=1.0, turn=turn)
    c.step(3)
    wall, cpu = [], []
    for _ in range(ticks):
        c0, t0 = time.process_time(), time.perf_counter()
        c.step(1)
        wall.append((time.perf_counter() - t0) * 1e3)
        cpu.append((time.process_time() - c0) * 1e3)
    med = statistics.median(wall)
    return {"spiders": n, "ticks": ticks, "tick_ms_median": med, "cpu_ms_median": statistics.median(cpu),
            "us_per_spider": med * 1e3 / n}


def _world_bytes(world) -> int:
    """Bytes of every numpy array the LocomotionWorld holds (columns, index arrays, caches)."""
    seen, total = set(), 0

    def add(a):
        nonlocal total
        if isinstance(a, np.ndarray) and id(a) not in seen:
            seen.add(id(a))
            total += a.nbytes

    for v in vars(world).values():
        add(v)
        if isinstance(v, dict):
            for t in v.values():
                for col in getattr(t, "columns", {}).values():
                    add(col)
    return total


def bench_memory(n: int, ticks: int, seed: int = 0, progress: Callable[[str], None] | None = None) -> dict:
    """Bytes per spider (traced allocations and packed arrays), and allocation growth over ``ticks`` ticks.

    Python-heap growth is measured with tracemalloc between the end of the
    warm-up and the end of the run, and the resident set size (RSS, from
    /proc) is sampled every 500 ticks; a steady run ends where it started.
    """
    progress = progress or Progress(False)
    progress(f"memory: {n} spiders")
    terrain, places = placements(n, seed)
    sim = Simulation(terrain, seed=seed, record_metrics=False)
    sim.step(1)  # the systems' one-off set-up is not the spiders'
    gc.collect()
    tracemalloc.start()
    base = tracemalloc.get_traced_memory()[0]
    for x, z, heading, turn in places:
        sim.drive(sim.spawn("spider", x=x, z=z, heading_deg=heading), forward=1.0, turn=turn)
    sim.step(1)
    gc.collect()
    spawned = tracemalloc.get_traced_memory()[0] - base
    world = _world_bytes(sim.world)
    warm = 200
    sim.step(warm)
    gc.collect()
    traced0 = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()  # tracing slows every allocation; the long run samples RSS instead
    rss = [(warm, _rss_bytes())]
    done = warm
    while done < ticks:
        k = min(500, ticks - done)
        sim.step(k)
        done += k
        rss.append((done, _rss_bytes()))
        progress(f"memory: {n} spiders, tick {done}/{ticks}")
    # Traced again for the last ticks: blocks freed after tracing restarts were not traced,
    # so the first 100 ticks only settle the books. Then three 400-tick windows of Python
    # objects, numpy's array data left out: numpy keeps freed small buffers for reuse (up to
    # seven of each size) and a crowd's arrays change size every tick, so that cache keeps
    # filling for thousands of ticks. Data kept for good would show in the RSS instead, and
    # an array kept shows here by its object. The last window is the figure.
    tracemalloc.start()
    sim.step(100)
    gc.collect()
    windows = []
    before = _python_heap()
    for _ in range(3):
        sim.step(400)
        gc.collect()
        now = _python_heap()
        windows.append(now - before)
        before = now
    tracemalloc.stop()
    sim.close()
    r0 = rss[0][1]
    mid = rss[len(rss) // 2][1]
    return {
        "spiders": n,
        "ticks": ticks,
        "bytes_per_spider_traced": spawned / n,  # everything a spawned, packed spider allocates
        "bytes_per_spider_arrays": world / n,
        "traced_after_warmup_bytes": traced0 - base,
        "traced_growth_over_400_ticks_bytes": windows[-1],
        "traced_growth_windows_bytes": windows,
        "rss_bytes": rss,
        "rss_growth_second_half_bytes": rss[-1][1] - mid,
        "rss_growth_bytes": rss[-1][1] - r0,
    }


def _python_heap() -> int:
    """Traced bytes outside numpy's array-data domain (tracing must be on)."""
    snap = tracemalloc.take_snapshot().filter_traces([tracemalloc.DomainFilter(False, np.lib.tracemalloc_domain)])
    return sum(t.size for t in snap.traces)


def _rss_bytes() -> int:
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:  # not Linux: peak RSS is the best we have
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024


def metrics_pass(n: int, seconds: float, seed: int = 0) -> dict:
    """Realism metrics of a (smaller) crowd over the same hills, worst case over creatures."""
    sim, ids = crowd(n, seed, record_metrics=True)
    sim.run(seconds)
    ms = [sim.metrics(b) for b in ids]
    sim.close()
    worst = {
        "foot_skate_max_m": max(m["foot_skate_max_m"] for m in ms),
        "penetration_max_m": max(m["penetration_max_m"] for m in ms),
        "float_max_m": max(m["float_max_m"] for m in ms),
        "neighbour_violations": sum(m["neighbour_violations"] for m in ms),
        "reach_error_max_m": max(m["reach_error_max_m"] for m in ms),
        "stable_fraction_min": min(m["stable_fraction"] for m in ms),
        "tilt_error_median_deg_max": max(m["tilt_error_median_deg"] for m in ms),
        "progress_ratio_median": statistics.median(m["progress_m"] / max(m["commanded_m"], 1e-9) for m in ms),
    }
    return {"spiders": n, "seconds": seconds, "worst": worst}


def plot(out: dict, path: str) -> None:
    """Median tick (and per-spider cost) against crowd size, log-log, as a PNG."""
    require("plot", "the benchmark's plot")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 4.2), dpi=90)
    kernels = out.get("kernels", "numpy")
    series = [(f"procedural (7 systems, {kernels} kernels)", out["results"], "o-", "tick_ms_median"),
              ("procedural, CPU time", out["results"], ".:", "cpu_ms_median"),
              ("procedural, numpy kernels", out.get("numpy_kernels") or [], "D", "tick_ms_median"),
              ("keyframe baseline", out.get("keyframe") or [], "s--", "tick_ms_median"),
              ("naive per-leg (ecs_loco/bench/naive.py)", out.get("naive") or [], "^-.", "tick_ms_median")]
    for label, rows, style, key in series:
        if rows:
            n = [r["spiders"] for r in rows]
            ax.plot(n, [r[key] for r in rows], style, label=label)
            ax2.plot(n, [r[key] * 1e3 / r["spiders"] for r in rows], style, label=label)
    sizes = [r["spiders"] for r in out["results"]]
    lo, hi = min(sizes + [1]), max(sizes + [1000])
    ax.plot([1000], [TARGET_MS_AT_1000], "r*", markersize=12, label="target: 8 ms at 1,000")
    ax2.axhline(THESIS_MS_PER_SPIDER * 1e3, color="grey", lw=1, ls="--")
    ax2.text(lo, THESIS_MS_PER_SPIDER * 1e3 * 1.1, "thesis: 0.16 ms for one Unity spider", fontsize=8, color="grey")
    for a in (ax, ax2):
        a.set_xscale("log")
        a.set_yscale("log")
        a.set_xlim(lo * 0.8, hi * 1.25)
        a.grid(True, which="both", alpha=0.3)
        a.set_xlabel("spiders (8 legs each)")
    ax.set_ylabel("median ms per tick")
    ax2.set_ylabel("µs per spider per tick")
    ax.legend(fontsize=7, loc="upper left")
    ax.set_title("cost of a tick, spiders walking over hills", fontsize=9)
    ax2.set_title("cost per spider", fontsize=9)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ecs_loco.bench", description=plain(__doc__.split("\n\n")[0]))
    parser.add_argument("--smoke", action="store_true",
                        help="a short check for CI: every timed stage at small sizes and a few ticks, no memory run "
                             "or metrics pass (other options still override); exits 1 if a size asked for is "
                             "missing from the output")
    parser.add_argument("--sizes", type=int, nargs="+", default=None,
                        help=f"crowd sizes (default: {' '.join(map(str, DEFAULT_SIZES))})")
    parser.add_argument("--ticks", type=int, default=None, help="timed ticks per size (default 300)")
    parser.add_argument("--repeats", type=int, default=None,
                        help="blocks the timed ticks are split into (medians over all ticks, and per block; default 5)")
    parser.add_argument("--warmup", type=int, default=None, help="untimed ticks before the timed ones (default 30)")
    parser.add_argument("--metrics-spiders", type=int, default=None,
                        help="crowd size of the untimed metrics pass (default 20; 0: skip)")
    parser.add_argument("--keyframe-sizes", type=int, nargs="*", default=None,
                        help="sizes for the keyframe baseline (default: the --sizes up to 1,000; none to skip)")
    parser.add_argument("--naive-sizes", type=int, nargs="*", default=None,
                        help="sizes for the naive per-leg reference (slow: ~2 ms a spider a tick; "
                             "default: the --sizes up to 100; none to skip)")
    parser.add_argument("--naive-ticks", type=int, default=None, help="ticks of the naive reference (default 20)")
    parser.add_argument("--memory-spiders", type=int, default=None,
                        help="crowd of the memory run (default: the largest --sizes up to 100; 0: skip)")
    parser.add_argument("--memory-ticks", type=int, default=None, help="ticks of the memory run (default 10000)")
    parser.add_argument("--out", default="bench_results/bench.json", help="JSON output path")
    parser.add_argument("--plot", default=None, help="PNG path (default: the JSON path with .png)")
    parser.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    parser.add_argument("--mesh-sizes", type=int, nargs="*", default=[],
                        help="also time these crowds on the hills' triangle copy (a MeshGround) beside the "
                             "heightfield, and 8,000 ground casts on each")
    parser.add_argument("--kernels", choices=("auto", "numpy", "numba"), default="auto",
                        help="which kernels the timed runs use (auto: numba's compiled twins when installed)")
    parser.add_argument("--numpy-sizes", type=int, nargs="*", default=None,
                        help="sizes also timed on the pure-numpy kernels, for comparison (default: 1000 if it is "
                             "in --sizes and the compiled kernels run; none to skip)")
    parser.add_argument("--startup", choices=("on", "off"), default=None,
                        help="time four fresh launches to the first tick of the demo-like scene: on the numpy "
                             "kernels, with an empty numba cache (compiling first), with it filled, and with an "
                             "empty one compiled in the background as the demo starts (default on; about two "
                             "minutes)")
    args = parser.parse_args(argv)
    # The full run also times five keyframe creatures (a target of its own).
    five = [5] if args.sizes is None and not args.smoke else []
    full = {"sizes": list(DEFAULT_SIZES), "ticks": 300, "repeats": 5, "warmup": 30, "metrics_spiders": 20,
            "naive_ticks": 20, "memory_ticks": 10000, "startup": "on"}
    for name, value in (SMOKE if args.smoke else full).items():
        if getattr(args, name) is None:
            setattr(args, name, value)
    no_plot = missing_message("plot", "the benchmark's plot")
    if no_plot is not None:
        parser.error(no_plot)
    if args.mesh_sizes and not MESHES_AVAILABLE:
        parser.error(f"--mesh-sizes needs numba: {install_hint('fast')}")
    for name in ("sizes", "keyframe_sizes", "naive_sizes", "mesh_sizes"):
        for n in getattr(args, name) or []:
            if n < 1:
                parser.error(f"--{name.replace('_', '-')} must be >= 1, got {n}")
    for name in ("ticks", "repeats"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be >= 1, got {getattr(args, name)}")
    if args.kernels == "numba" and not jit.AVAILABLE:
        parser.error(f"--kernels numba needs numba: {install_hint('fast')}")
    if args.kernels != "auto":
        jit.set_enabled(args.kernels == "numba")
    if args.numpy_sizes is None:
        args.numpy_sizes = [1000] if 1000 in args.sizes and jit.ENABLED else []
    for n in args.numpy_sizes:
        if n < 1:
            parser.error(f"--numpy-sizes must be >= 1, got {n}")
    kf_sizes = (sorted({*five, *(n for n in args.sizes if n <= 1000)}) if args.keyframe_sizes is None
                else args.keyframe_sizes)
    naive_sizes = [n for n in args.sizes if n <= 100] if args.naive_sizes is None else args.naive_sizes
    if args.memory_spiders is None:
        args.memory_spiders = min(100, max(args.sizes))
    numpy_sizes = list(args.numpy_sizes) if jit.ENABLED else []
    stages = (len(args.sizes) + len(numpy_sizes) + len(kf_sizes) + len(naive_sizes) + (args.memory_spiders > 0)
              + (args.metrics_spiders > 0) + 1 + (args.startup == "on"))
    progress = Progress(not args.quiet, stages=stages)

    print(f"kernels: {jit.backend()}" + ("" if jit.AVAILABLE else " (numba not installed)"))
    results = []
    print(f"{'spiders':>8} {'tick ms':>9} {'best blk':>8} {'p90 ms':>8} {'cpu ms':>8} {'µs/spider':>10} {'spawn s':>8}"
          "  per-system median ms")
    for n in args.sizes:
        progress.next_stage()
        r = bench_size(n, args.ticks, args.warmup, repeats=args.repeats, progress=progress)
        results.append(r)
        progress.done()
        sysms = " ".join(f"{k}={v:.2f}" for k, v in r["systems_ms_median"].items())
        print(f"{n:>8} {r['tick_ms_median']:>9.2f} {r['tick_ms_best_block']:>8.2f} {r['tick_ms_p90']:>8.2f} "
              f"{r['cpu_ms_median']:>8.2f} "
              f"{r['us_per_spider']:>10.1f} {r['spawn_s']:>8.2f}  {sysms}", flush=True)
    numpy_path = []
    for n in numpy_sizes:
        progress.next_stage()
        with jit.use(False):
            numpy_path.append(bench_size(n, args.ticks, args.warmup, repeats=args.repeats, progress=progress))
        progress.done()
        r = numpy_path[-1]
        print(f"numpy    {n:>6} {r['tick_ms_median']:>9.2f} ms  best block {r['tick_ms_best_block']:.2f} ms  "
              f"cpu {r['cpu_ms_median']:.2f} ms (the pure-numpy kernels)", flush=True)
    keyframe = []
    for n in kf_sizes:
        progress.next_stage()
        keyframe.append(bench_keyframe(n, args.ticks, args.warmup, repeats=args.repeats, progress=progress))
        progress.done()
        print(f"keyframe {n:>6} {keyframe[-1]['tick_ms_median']:>9.2f} ms  best block "
              f"{keyframe[-1]['tick_ms_best_block']:.2f} ms  cpu {keyframe[-1]['cpu_ms_median']:.2f} ms", flush=True)
    progress.next_stage()
    scene = bench_scene(args.ticks, args.warmup, repeats=args.repeats, progress=progress)
    progress.done()
    print(f"scene    {scene['tick_ms_median']:>9.2f} ms  best block {scene['tick_ms_best_block']:.2f} ms  "
          f"cpu {scene['cpu_ms_median']:.2f} ms (the demo-like scene: five creatures, five keyframe twins)", flush=True)
    boot = None
    if args.startup == "on":
        progress.next_stage()
        progress("start-up: four fresh launches (numpy, empty numba cache, cache filled, compiled in the background)")
        boot = targets.startup()
        progress.done()
        print("start-up to the first tick: " + ", ".join(f"{k} {v['first_tick_s']:.1f} s" for k, v in boot.items()),
              flush=True)
    naive = []
    for n in naive_sizes:
        progress.next_stage()
        naive.append(bench_naive(n, args.naive_ticks, progress=progress))
        progress.done()
        print(f"naive    {n:>6} {naive[-1]['tick_ms_median']:>9.2f} ms  cpu {naive[-1]['cpu_ms_median']:.2f} ms", flush=True)

    meshes, casts = [], None
    if args.mesh_sizes:
        casts = ground_casts()
        print(f"ground casts: {casts['casts']} in {casts['mesh_ms']:.2f} ms on {casts['triangles']} triangles, "
              f"{casts['heightfield_ms']:.2f} ms on the heightfield", flush=True)
    for n in args.mesh_sizes:
        meshes.append(bench_mesh(n, args.ticks, args.warmup, repeats=args.repeats, progress=progress))
        progress.done()
        r = meshes[-1]
        print(f"mesh     {n:>6} {r['mesh']['tick_ms_median']:>9.2f} ms on {r['triangles']} triangles, "
              f"{r['heightfield']['tick_ms_median']:.2f} ms on the heightfield: {r['ratio']:.2f}x "
              f"(cpu {r['ratio_cpu']:.2f}x)", flush=True)

    ratios = {}
    by_n = {r["spiders"]: r for r in results}
    for a, b in ((500, 1000), (1000, 2000), (2000, 4000)):
        if a in by_n and b in by_n:
            ratios[f"{b}/{a}"] = by_n[b]["tick_ms_median"] / by_n[a]["tick_ms_median"]
            ratios[f"{b}/{a} cpu"] = by_n[b]["cpu_ms_median"] / by_n[a]["cpu_ms_median"]
            ratios[f"{b}/{a} best block"] = by_n[b]["tick_ms_best_block"] / by_n[a]["tick_ms_best_block"]
    kf_by_n = {r["spiders"]: r for r in keyframe}
    for n in sorted(set(by_n) & set(kf_by_n)):
        ratios[f"procedural/keyframe at {n}"] = by_n[n]["tick_ms_median"] / kf_by_n[n]["tick_ms_median"]
        ratios[f"procedural/keyframe at {n} best block"] = (by_n[n]["tick_ms_best_block"]
                                                              / kf_by_n[n]["tick_ms_best_block"])
    for r in numpy_path:
        if r["spiders"] in by_n:
            ratios[f"numpy kernels/compiled at {r['spiders']}"] = r["tick_ms_median"] / by_n[r["spiders"]]["tick_ms_median"]
    naive_by_n = {r["spiders"]: r for r in naive}
    for n in sorted(set(by_n) & set(naive_by_n)):
        ratios[f"naive/procedural at {n}"] = naive_by_n[n]["tick_ms_median"] / by_n[n]["tick_ms_median"]
    for k, v in ratios.items():
        print(f"ratio {k}: {v:.2f}")

    memory = None
    if args.memory_spiders > 0:
        progress.next_stage()
        memory = bench_memory(args.memory_spiders, args.memory_ticks, progress=progress)
        progress.done()
        print(f"memory: {memory['bytes_per_spider_arrays']:.0f} B a spider in packed arrays, "
              f"{memory['bytes_per_spider_traced']:.0f} B traced (components, entities, arrays); "
              f"over {memory['ticks']} ticks RSS grew {memory['rss_growth_bytes'] / 1e6:.2f} MB "
              f"({memory['rss_growth_second_half_bytes'] / 1e6:.2f} MB in the second half), "
              f"traced heap {memory['traced_growth_over_400_ticks_bytes'] / 1e3:.1f} kB over the last 400 ticks")
    metrics = None
    if args.metrics_spiders > 0:
        progress.next_stage()
        progress(f"metrics pass, {args.metrics_spiders} spiders")
        metrics = metrics_pass(args.metrics_spiders, 10.0)
        progress.done()
        print("metrics (worst over the crowd, 10 s on hills): "
              + ", ".join(f"{k}={v:.4g}" for k, v in metrics["worst"].items()))
    out = {
        "command": "python -m ecs_loco.bench " + " ".join(sys.argv[1:] if argv is None else argv),
        "machine": {"platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count(),
                    "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None},
        "numpy": np.__version__,
        "esper": esper.__version__,
        "kernels": jit.backend(),
        "numba": _numba_version(),
        "thesis_ms_per_spider": THESIS_MS_PER_SPIDER,
        "results": results,
        "keyframe": keyframe,
        "numpy_kernels": numpy_path,
        "naive": naive,
        "mesh": meshes,
        "ground_casts": casts,
        "ratios": ratios,
        "memory": memory,
        "metrics": metrics,
        "scene": scene,
        "startup": boot,
    }
    out["targets"] = targets.evaluate(out)
    for t in out["targets"]:
        got = "not measured" if t["measured"] is None else f"{t['measured']:.3g} ({'met' if t['met'] else 'missed'})"
        print(f"target {t['target']}: at most {t['limit']:g} {t['unit']}, {got}")
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    png = args.plot or os.path.splitext(args.out)[0] + ".png"
    plot(out, png)
    print(f"wrote {args.out} and {png} ({time.perf_counter() - progress.t0:.0f} s)")
    gaps = missing_sizes(out, {"results": args.sizes, "keyframe": kf_sizes, "naive": naive_sizes,
                               "numpy_kernels": numpy_sizes})
    if gaps:
        print(f"bench: sizes missing from the output: {', '.join(gaps)}", file=sys.stderr)
        return 1
    return 0


def _numba_version() -> str | None:
    if not jit.AVAILABLE:
        return None
    import numba

    return numba.__version__
