"""``python -m ecs_loco.bench.twins``: what each compiled twin saves a tick.

For each crowd size (the benchmark's spiders on hills, :func:`ecs_loco.bench.crowd`)
and each twin in :data:`ecs_loco.core.jit.TWINS`, ticks are timed in pairs of
adjacent blocks, one with only that twin switched off (its numpy reference
runs, every other twin stays compiled) and one with all twins on, the order
alternating from pair to pair. A twin's saving is the median over the pairs
of the difference of the blocks' median tick times, so drift of the crowd's
walk and bursts of other work on a shared machine cancel out of it. Times are
the process's CPU time per tick (what other processes perturb least);
``--clock wall`` takes wall time instead. The last row, all twins off against
all on, is the whole compiled path's saving.

A twin earns its place when it saves at least ``--keep-ms`` (0.1 ms) a tick
at the largest size or ``--keep-us`` (5 µs) at the smallest; the table marks
the others ``drop``. Needs numba (``pip install 'ecs-loco[fast]'``).
"""

from __future__ import annotations

import argparse
import gc
import json
import statistics
import sys
import time
from pathlib import Path

import esper

from ecs_loco.bench import Progress, crowd
from ecs_loco.core import jit
from ecs_loco.simulation import Simulation

__all__ = ["measure", "main"]

ALL = "all twins"


def _block(sim: Simulation, ticks: int, clock) -> float:
    """Median time (ms) of ``ticks`` ticks, the collector paused."""
    times = []
    gc.collect()
    gc.disable()
    try:
        with sim._active():
            procs = list(esper._processors)
            for _ in range(ticks):
                t0 = clock()
                esper.clear_dead_entities()
                for p in procs:
                    p.process()
                times.append((clock() - t0) * 1e3)
    finally:
        gc.enable()
    return statistics.median(times)


def measure(n: int, names: list[str], ticks: int, pairs: int, warmup: int, clock, progress) -> dict[str, dict]:
    """``{name: {"saving_ms", "pairs_ms", "on_ms"}}``: each twin's saving at a crowd of ``n`` spiders.

    ``names`` are registry names; :data:`ALL` times all twins off (the numpy path) against all on.
    """
    sim, _ = crowd(n)
    try:
        with jit.use(True):
            sim.step(1 + warmup)  # packs the world and compiles every twin the tick reaches
            out = {}
            for k, name in enumerate(names):
                diffs, ons = [], []
                for r in range(pairs):
                    progress(f"{n} spiders: {name} ({k + 1}/{len(names)}), pair {r + 1}/{pairs}")
                    timed = {}
                    for off in ((True, False) if r % 2 == 0 else (False, True)):
                        if not off:
                            timed[off] = _block(sim, ticks, clock)
                        elif name == ALL:
                            with jit.use(False):
                                timed[off] = _block(sim, ticks, clock)
                        else:
                            with jit.without(name):
                                timed[off] = _block(sim, ticks, clock)
                    diffs.append(timed[True] - timed[False])
                    ons.append(timed[False])
                out[name] = {"saving_ms": statistics.median(diffs), "pairs_ms": diffs, "on_ms": statistics.median(ons)}
    finally:
        sim.close()
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ecs_loco.bench.twins", description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 1000], help="crowd sizes (smallest and largest decide)")
    parser.add_argument("--ticks", type=int, nargs="+", default=[60, 12],
                        help="ticks per block, one per size (the last repeats for more sizes)")
    parser.add_argument("--pairs", type=int, default=7, help="pairs of blocks per twin and size")
    parser.add_argument("--warmup", type=int, default=30)
    parser.add_argument("--twins", nargs="*", default=None, help="registry names (default: every twin)")
    parser.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    parser.add_argument("--keep-ms", type=float, default=0.1, help="saving at the largest size that keeps a twin")
    parser.add_argument("--keep-us", type=float, default=5.0, help="saving at the smallest size that keeps a twin")
    parser.add_argument("--out", default=None, help="JSON path for the raw figures")
    parser.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    args = parser.parse_args(argv)
    if not jit.AVAILABLE:
        parser.error("the twins need numba: pip install 'ecs-loco[fast]'")
    for label, values in (("--sizes", args.sizes), ("--ticks", args.ticks)):
        if any(v < 1 for v in values):
            parser.error(f"{label} must be positive, got {values}")
    if args.pairs < 1:
        parser.error(f"--pairs must be positive, got {args.pairs}")
    names = list(jit.TWINS) if args.twins is None else args.twins
    unknown = [name for name in names if name not in jit.TWINS]
    if unknown:
        parser.error(f"no twin named {', '.join(unknown)}; registered: {', '.join(jit.TWINS)}")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    clock = time.process_time if args.clock == "cpu" else time.perf_counter
    progress = Progress(not args.quiet)
    sizes = sorted(set(args.sizes))
    results = {}
    for i, n in enumerate(sizes):
        ticks = args.ticks[min(i, len(args.ticks) - 1)]
        results[n] = measure(n, names + [ALL], ticks, args.pairs, args.warmup, clock, progress)
    progress.done()

    small, large = sizes[0], sizes[-1]
    print(f"saving of each twin per tick ({args.clock} time, median of {args.pairs} pairs of blocks; "
          f"keep: >= {args.keep_ms} ms at {large} or >= {args.keep_us} µs at {small})")
    head = "".join(f" | {n} spiders" for n in sizes)
    print(f"| twin{head} | verdict |")
    print("|---" * (len(sizes) + 2) + "|")
    for name in names + [ALL]:
        cells = "".join(
            f" | {results[n][name]['saving_ms'] * 1e3:.1f} µs" if n == small and n != large
            else f" | {results[n][name]['saving_ms']:.3f} ms" for n in sizes
        )
        keep = (results[large][name]["saving_ms"] >= args.keep_ms
                or results[small][name]["saving_ms"] * 1e3 >= args.keep_us)
        short = name.removeprefix("ecs_loco.core.")
        print(f"| {short}{cells} | {'keep' if keep else 'drop'} |")
    print("tick with all twins on: " + ", ".join(f"{results[n][ALL]['on_ms']:.3f} ms at {n}" for n in sizes))
    if args.out:
        Path(args.out).write_text(json.dumps({"clock": args.clock, "pairs": args.pairs, "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
