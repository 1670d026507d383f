"""``python -m ecs_loco.bench.twins``: what each compiled twin saves a tick.

For each crowd size (the benchmark's spiders on hills, :func:`ecs_loco.bench.crowd`)
and each twin in :data:`ecs_loco.core.jit.TWINS`, two measurements:

- **replay** (the verdict): the crowd walks ``--record`` ticks with every twin
  on while each twinned kernel's calls are recorded (copies of their
  arguments). Each recorded call is then timed ``--repeats`` times through
  the dispatching kernel (the twin where it applies) and through the numpy
  reference alone (what runs once the twin is dropped, its inner kernels
  still compiled); the fastest of the repeats counts, which keeps bursts of
  other work on a shared machine out of the figures. The saving is the
  difference summed over a tick's calls. The calls find their arguments in
  the caches; ``--cold`` flushes them before each timing instead, closer to a
  large crowd's tick, where the arrays come from memory.
- **ticks** (``--ab``, the kernel switch on whole ticks): pairs of adjacent
  blocks of ticks, one with only that twin switched off
  (:func:`ecs_loco.core.jit.without`) and one with all twins on, the order
  alternating; the saving is the median over the pairs of the difference of
  the blocks' median CPU time per tick. Honest but noisy on a busy machine.

A twin earns its place when it saves at least ``--keep-ms`` (0.1 ms) a tick at
the largest size or ``--keep-us`` (5 µs) at the smallest; the table marks the
others ``drop``. The last row sums the replayed savings and times all twins off
against all on. Needs numba
(``pip install 'ecs-loco[fast]'``).
"""

from __future__ import annotations

import argparse
import gc
import json
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import esper
import numpy as np

from ecs_loco.bench import Progress, crowd
from ecs_loco.core import jit
from ecs_loco.simulation import Simulation

__all__ = ["ALL", "main", "record", "replay", "tick_pairs"]

#: The row that switches every twin off at once (the numpy path).
ALL = "all twins"

Call = tuple[tuple, dict]
#: Bytes written between timings of ``--cold`` replays: several times any cache of a desktop CPU.
_EVICT_BYTES = 64 * 2**20


def _copy(x: Any) -> Any:
    """Copies of the arrays in ``x`` (a system may change them after the call); other objects as they are."""
    if isinstance(x, np.ndarray):
        return x.copy()
    if isinstance(x, tuple):
        return tuple(_copy(y) for y in x)
    if isinstance(x, list):
        return [_copy(y) for y in x]
    if isinstance(x, dict):
        return {k: _copy(v) for k, v in x.items()}
    return x


def record(sim: Simulation, names: list[str], ticks: int) -> dict[str, list[Call]]:
    """``{name: [(args, kwargs), ...]}``: every call of those twinned kernels during ``ticks`` ticks, all twins on."""
    calls: dict[str, list[Call]] = {name: [] for name in names}
    saved = {}

    def recorder(entry: jit.Twin, compiled: Callable, applies: Callable | None) -> Callable:
        log = calls[entry.name]

        def call(*args: Any, **kwargs: Any) -> Any:
            log.append((_copy(args), _copy(kwargs)))
            if applies is None or applies(*args, **kwargs):
                return compiled(*args, **kwargs)
            return entry.reference(*args, **kwargs)

        return call

    try:
        for name in names:
            entry = jit.TWINS[name]
            saved[name] = (entry.compiled, entry.applies)
            entry.compiled, entry.applies = recorder(entry, entry.compiled, entry.applies), None
        with jit.use(True):
            sim.step(ticks)
    finally:
        for name, (compiled, applies) in saved.items():
            jit.TWINS[name].compiled, jit.TWINS[name].applies = compiled, applies
    return calls


def _fastest(fn: Callable, args: tuple, kwargs: dict, repeats: int, evict: np.ndarray | None) -> float:
    best = float("inf")
    clock = time.perf_counter
    for _ in range(repeats):
        a, k = _copy(args), _copy(kwargs)
        if evict is not None:
            evict += 1.0  # pushes the arguments out of the caches, as a tick's other work does
        t0 = clock()
        fn(*a, **k)
        best = min(best, clock() - t0)
    return best


def replay(name: str, calls: list[Call], repeats: int, cold: bool = False) -> tuple[float, float]:
    """``(reference_s, twin_s)``: the recorded calls' total time on the reference alone and through the kernel.

    ``cold``: the caches are flushed before each timing (a tick of a large crowd finds its arrays in memory).
    """
    entry = jit.TWINS[name]
    evict = np.zeros(_EVICT_BYTES // 8) if cold else None
    ref = twin = 0.0
    gc.collect()
    gc.disable()
    try:
        with jit.use(True):
            for args, kwargs in calls:
                ref += _fastest(entry.reference, args, kwargs, repeats, evict)
                twin += _fastest(entry.kernel, args, kwargs, repeats, evict)
    finally:
        gc.enable()
    return ref, twin


def _block(sim: Simulation, ticks: int) -> float:
    """Median CPU time (ms) of ``ticks`` ticks, the collector paused."""
    times = []
    clock = time.process_time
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


def tick_pairs(sim: Simulation, name: str, ticks: int, pairs: int) -> float:
    """Median over ``pairs`` of (block with the twin ``name`` off) - (block with all on), ms per tick."""
    diffs = []
    with jit.use(True):
        for r in range(pairs):
            timed = {}
            for off in ((True, False) if r % 2 == 0 else (False, True)):
                if not off:
                    timed[off] = _block(sim, ticks)
                elif name == ALL:
                    with jit.use(False):
                        timed[off] = _block(sim, ticks)
                else:
                    with jit.without(name):
                        timed[off] = _block(sim, ticks)
            diffs.append(timed[True] - timed[False])
    return statistics.median(diffs)


def measure(n: int, names: list[str], record_ticks: int, repeats: int, warmup: int, ab_ticks: int, pairs: int,
            progress: Progress, cold: bool = False) -> dict[str, dict[str, float]]:
    """Per twin (and :data:`ALL`) at a crowd of ``n``: ``saving_ms`` (replay), ``calls`` per tick, ``ab_ms``."""
    sim, _ = crowd(n)
    out: dict[str, dict[str, float]] = {}
    try:
        with jit.use(True):
            sim.step(1 + warmup)  # packs the world and compiles every twin the tick reaches
        progress(f"{n} spiders: recording {record_ticks} ticks")
        calls = record(sim, names, record_ticks)
        for k, name in enumerate(names):
            progress(f"{n} spiders: replaying {name} ({k + 1}/{len(names)}, {len(calls[name])} calls)")
            ref, twin = replay(name, calls[name], repeats, cold)
            out[name] = {"saving_ms": (ref - twin) * 1e3 / record_ticks, "reference_ms": ref * 1e3 / record_ticks,
                         "twin_ms": twin * 1e3 / record_ticks, "calls": len(calls[name]) / record_ticks}
        del calls
        out[ALL] = {"saving_ms": sum(r["saving_ms"] for r in out.values()), "calls": 0.0}
        if pairs:
            for k, name in enumerate(names + [ALL]):
                progress(f"{n} spiders: ticks with {name} off ({k + 1}/{len(names) + 1})")
                out[name]["ab_ms"] = tick_pairs(sim, name, ab_ticks, pairs)
    finally:
        sim.close()
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ecs_loco.bench.twins", description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1, 1000], help="crowd sizes (smallest and largest decide)")
    parser.add_argument("--record", type=int, nargs="+", default=[200, 10],
                        help="ticks recorded, one per size (the last repeats for more sizes)")
    parser.add_argument("--repeats", type=int, default=9, help="timings of each recorded call (the fastest counts)")
    parser.add_argument("--warmup", type=int, default=30)
    parser.add_argument("--cold", action="store_true",
                        help="flush the caches before each replayed call (the upper estimate for large crowds)")
    parser.add_argument("--ab", type=int, default=0, metavar="PAIRS",
                        help="also time whole ticks with each twin off, in this many pairs of blocks (0: skip)")
    parser.add_argument("--ab-ticks", type=int, nargs="+", default=[60, 12], help="ticks per block, one per size")
    parser.add_argument("--twins", nargs="*", default=None, help="registry names (default: every twin)")
    parser.add_argument("--keep-ms", type=float, default=0.1, help="saving at the largest size that keeps a twin")
    parser.add_argument("--keep-us", type=float, default=5.0, help="saving at the smallest size that keeps a twin")
    parser.add_argument("--out", default=None, help="JSON path for the figures")
    parser.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    args = parser.parse_args(argv)
    if not jit.AVAILABLE:
        parser.error("the twins need numba: pip install 'ecs-loco[fast]'")
    for label, values in (("--sizes", args.sizes), ("--record", args.record), ("--ab-ticks", args.ab_ticks),
                          ("--repeats", [args.repeats])):
        if any(v < 1 for v in values):
            parser.error(f"{label} must be positive, got {values}")
    if args.ab < 0:
        parser.error(f"--ab must be 0 or more, got {args.ab}")
    names = list(jit.TWINS) if args.twins is None else args.twins
    unknown = [name for name in names if name not in jit.TWINS]
    if unknown:
        parser.error(f"no twin named {', '.join(unknown)}; registered: {', '.join(jit.TWINS)}")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    progress = Progress(not args.quiet)
    sizes = sorted(set(args.sizes))
    results = {}
    for i, n in enumerate(sizes):
        pick = min(i, len(args.record) - 1), min(i, len(args.ab_ticks) - 1)
        results[n] = measure(n, names, args.record[pick[0]], args.repeats, args.warmup, args.ab_ticks[pick[1]],
                             args.ab, progress, args.cold)
    progress.done()

    small, large = sizes[0], sizes[-1]

    def cell(n: int, value: float) -> str:
        return f"{value * 1e3:.1f} µs" if n == small and n != large else f"{value:.3f} ms"

    print(f"saving of each twin per tick (replayed calls{', cold caches' if args.cold else ''}, fastest of {args.repeats}"
          + (f"; ticks: median of {args.ab} pairs of blocks" if args.ab else "")
          + f"; keep: >= {args.keep_ms} ms at {large} or >= {args.keep_us} µs at {small})")
    cols = "".join(f" | {n}: calls | {n}: saving" + (f" | {n}: ticks" if args.ab else "") for n in sizes)
    print(f"| twin{cols} | verdict |")
    print("|---" * (1 + len(sizes) * (3 if args.ab else 2) + 1) + "|")
    for name in names + [ALL]:
        cells = ""
        for n in sizes:
            r = results[n][name]
            cells += f" | {r['calls']:.1f} | {cell(n, r['saving_ms'])}"
            if args.ab:
                cells += f" | {cell(n, r['ab_ms'])}"
        keep = results[large][name]["saving_ms"] >= args.keep_ms or results[small][name]["saving_ms"] * 1e3 >= args.keep_us
        print(f"| {name.removeprefix('ecs_loco.core.')}{cells} | {'keep' if keep else 'drop'} |")
    if args.out:
        Path(args.out).write_text(json.dumps({"repeats": args.repeats, "cold": args.cold, "ab_pairs": args.ab,
                                              "results": results}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
