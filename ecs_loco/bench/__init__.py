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

The work is done by part: timing ticks (:mod:`ecs_loco.bench.timing`), the
crowds and the metrics pass (:mod:`ecs_loco.bench.crowds`), the timed stages
(:mod:`ecs_loco.bench.stages`), the memory run (:mod:`ecs_loco.bench.memory`)
and the figure (:mod:`ecs_loco.bench.plotting`); this module gathers their
public names and runs them from the command line.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import esper
import numpy as np

from ecs_loco.bench import targets
from ecs_loco.bench.crowds import animated_crowd, crowd, metrics_pass
from ecs_loco.bench.memory import bench_memory
from ecs_loco.bench.naive import NaiveCrowd
from ecs_loco.bench.placing import placements
from ecs_loco.bench.plotting import TARGET_MS_AT_1000, THESIS_MS_PER_SPIDER, plot
from ecs_loco.bench.stages import bench_keyframe, bench_mesh, bench_naive, bench_scene, bench_size, ground_casts
from ecs_loco.bench.timing import Progress, time_ticks
from ecs_loco.cli import plain
from ecs_loco.core import jit
from ecs_loco.core.mesh._compile import AVAILABLE as MESHES_AVAILABLE
from ecs_loco.extras import install_hint, missing_message

# NaiveCrowd and placements (the naive reference, the crowds' places) are importable from here too.
__all__ = ["DEFAULT_SIZES", "SMOKE", "SYSTEMS", "TARGET_MS_AT_1000", "THESIS_MS_PER_SPIDER", "Progress",
           "animated_crowd", "bench_keyframe", "bench_memory", "bench_mesh", "bench_naive", "bench_scene",
           "bench_size", "crowd", "ground_casts", "main", "metrics_pass", "missing_sizes", "plot", "time_ticks"]

DEFAULT_SIZES = (1, 10, 100, 250, 500, 1000, 2000, 4000)
SYSTEMS = ("ArcLimit", "Movement", "Anchoring", "Traversability", "Stepping", "Gait", "IK")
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
