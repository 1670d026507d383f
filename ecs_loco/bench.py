"""``python -m ecs_loco.bench``: how long a tick takes, for crowds of spiders on hills.

For each crowd size, spiders are spawned on a grid over rolling hills and
driven forward with slowly varied turning; after a warm-up, every tick is
timed, and every system separately (``time.perf_counter`` around each
processor; esper's own ``timed_process`` rounds to whole milliseconds). It
prints a table of medians and writes a JSON with the raw per-tick times and
the realism metrics of the same runs (recorded in a separate, untimed pass
so they do not inflate the timings).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import sys
import time

import esper
import numpy as np

from ecs_loco.core.terrain import Terrain
from ecs_loco.simulation import Simulation

DEFAULT_SIZES = (1, 10, 100, 500, 1000)


def crowd(n: int, seed: int = 0, record_metrics: bool = False, creature: str = "spider") -> tuple[Simulation, list[int]]:
    """A Simulation with ``n`` creatures on a grid over hills, each walking forward and turning gently."""
    spacing = 4.0
    side = max(1, math.ceil(math.sqrt(n)))
    size = side * spacing + 40.0
    terrain = Terrain.hills(size, amplitude=1.0, wavelength=14.0, seed=seed)
    sim = Simulation(terrain, seed=seed, record_metrics=record_metrics)
    rng = np.random.default_rng(seed)
    ids = []
    for k in range(n):
        i, j = divmod(k, side)
        x = (j - (side - 1) / 2) * spacing
        z = (i - (side - 1) / 2) * spacing
        b = sim.spawn(creature, x=x, z=z, heading_deg=float(rng.uniform(0, 360)))
        sim.drive(b, forward=1.0, turn=float(rng.uniform(-0.3, 0.3)))
        ids.append(b)
    return sim, ids


def time_ticks(sim: Simulation, ticks: int) -> tuple[list[float], dict[str, list[float]]]:
    """Time ``ticks`` ticks: total ms per tick and ms per system per tick."""
    per_system: dict[str, list[float]] = {type(s).__name__: [] for s in sim.systems}
    totals = []
    clock = time.perf_counter
    with sim._active():
        procs = list(esper._processors)
        for _ in range(ticks):
            t0 = clock()
            esper.clear_dead_entities()
            for p in procs:
                a = clock()
                p.process()
                per_system[type(p).__name__].append((clock() - a) * 1e3)
            totals.append((clock() - t0) * 1e3)
    return totals, per_system


def bench_size(n: int, ticks: int, warmup: int, seed: int = 0) -> dict:
    t0 = time.perf_counter()
    sim, ids = crowd(n, seed)
    spawn_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    sim.step(1)  # the first tick packs the world
    first_tick_ms = (time.perf_counter() - t0) * 1e3
    sim.step(warmup)
    totals, per_system = time_ticks(sim, ticks)
    sim.close()
    return {
        "spiders": n,
        "limbs": 8 * n,
        "ticks": ticks,
        "spawn_s": spawn_s,
        "first_tick_ms": first_tick_ms,
        "tick_ms_median": statistics.median(totals),
        "tick_ms_p90": float(np.percentile(totals, 90)),
        "us_per_spider": statistics.median(totals) * 1e3 / n,
        "systems_ms_median": {k: statistics.median(v) for k, v in per_system.items()},
        "tick_ms": totals,
    }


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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ecs_loco.bench", description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=list(DEFAULT_SIZES))
    parser.add_argument("--ticks", type=int, default=120, help="timed ticks per size")
    parser.add_argument("--warmup", type=int, default=30)
    parser.add_argument("--metrics-spiders", type=int, default=20, help="crowd size of the untimed metrics pass (0: skip)")
    parser.add_argument("--out", default="bench_results/bench.json", help="JSON output path")
    args = parser.parse_args(argv)
    for n in args.sizes:
        if n < 1:
            parser.error(f"--sizes must be >= 1, got {n}")

    results = []
    print(f"{'spiders':>8} {'tick ms':>9} {'p90 ms':>8} {'µs/spider':>10} {'spawn s':>8}  per-system median ms")
    for n in args.sizes:
        print(f"  ... {n} spiders", end="\r", file=sys.stderr, flush=True)
        r = bench_size(n, args.ticks, args.warmup)
        results.append(r)
        sysms = " ".join(f"{k}={v:.2f}" for k, v in r["systems_ms_median"].items())
        print(
            f"{n:>8} {r['tick_ms_median']:>9.2f} {r['tick_ms_p90']:>8.2f} {r['us_per_spider']:>10.1f} "
            f"{r['spawn_s']:>8.2f}  {sysms}",
            flush=True,
        )
    by_n = {r["spiders"]: r["tick_ms_median"] for r in results}
    ratios = {}
    for a, b in ((500, 1000), (1000, 2000)):
        if a in by_n and b in by_n:
            ratios[f"{b}/{a}"] = by_n[b] / by_n[a]
            print(f"cost ratio {b}/{a} spiders: {ratios[f'{b}/{a}']:.2f}")
    metrics = None
    if args.metrics_spiders > 0:
        print(f"  ... metrics pass, {args.metrics_spiders} spiders", end="\r", file=sys.stderr, flush=True)
        metrics = metrics_pass(args.metrics_spiders, 10.0)
        print("metrics (worst over the crowd, 10 s on hills): "
              + ", ".join(f"{k}={v:.4g}" for k, v in metrics["worst"].items()))
    out = {
        "machine": {"platform": platform.platform(), "python": platform.python_version(), "cpus": os.cpu_count()},
        "numpy": np.__version__,
        "esper": esper.__version__,
        "results": results,
        "ratios": ratios,
        "metrics": metrics,
    }
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as f:
        json.dump(out, f, indent=1)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
