"""How the bench times ticks: every processor separately, wall and process CPU time, in blocks.

A tick is timed with ``time.perf_counter`` around each processor (esper's own
``timed_process`` rounds to whole milliseconds) and the process CPU time of the
whole tick beside its wall time; the garbage collector is off inside a timed
block. :class:`Progress` is the status line the stages write to stderr.
"""

from __future__ import annotations

import gc
import statistics
import sys
import time
from typing import TYPE_CHECKING

import esper
import numpy as np

if TYPE_CHECKING:
    from ecs_loco.simulation import Simulation

__all__ = ["Progress", "time_ticks"]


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
