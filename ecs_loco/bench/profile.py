"""``python -m ecs_loco.bench.profile``: where one system's tick goes, by function (cProfile).

``--cpu-table 1 10 1000`` prints only each system's CPU time a tick (median) at
those crowd sizes and in the demo-like scene, no profile; with ``--without
NAME ...`` it times two worlds made alike in lock-step, one with those passes
or twins off and one with them on, each system's mean CPU ms a tick (a fair
comparison on a busy machine: :func:`paired_cpu_ms`; ``--without`` alone: every
registered pass, :func:`ecs_loco.core.jit.passes`).

Builds the bench's crowd of spiders on hills (:func:`ecs_loco.bench.crowd`) or
the demo-like scene (``--scene``), walks it ``--warmup`` ticks, then profiles
``--ticks`` ticks of the systems named by ``--systems`` (all by default), the
others running unprofiled between them so the world stays as a tick leaves
it. Prints the functions by own time (``--sort tottime``) or cumulative
time, with their call counts per tick, and each profiled system's CPU time a
tick measured apart, without the profiler (median over the ticks).

A tick of a few creatures is mostly Python calling numpy on small arrays: the
call counts per tick say how many calls a system makes, which is what a
compiled pass removes.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import pstats
import statistics
import sys
import time
from collections.abc import Callable

import esper

from ecs_loco.bench import crowd
from ecs_loco.bench.targets import demo_like_scene
from ecs_loco.core import jit
from ecs_loco.simulation import Simulation

__all__ = ["alternating_cpu_ms", "calls_per_tick", "main", "paired_cpu_ms", "profile_systems", "system_cpu_ms"]


def _timed_ticks(sim: Simulation, ticks: int, out: dict[str, list[float]]) -> None:
    """Tick ``sim`` ``ticks`` times, appending each system's CPU ms of each tick to ``out`` by class name."""
    clock = time.process_time
    with sim._active():
        procs = list(esper._processors)
        for _ in range(ticks):
            esper.clear_dead_entities()
            for p in procs:
                a = clock()
                p.process()
                out.setdefault(type(p).__name__, []).append((clock() - a) * 1e3)


def system_cpu_ms(sim: Simulation, ticks: int) -> dict[str, float]:
    """Median CPU ms a tick of each system over ``ticks`` ticks of ``sim`` (process time, no profiler)."""
    out: dict[str, list[float]] = {}
    _timed_ticks(sim, ticks, out)
    return {k: statistics.median(v) for k, v in out.items()}


def alternating_cpu_ms(sim: Simulation, ticks: int, names: list[str] | tuple[str, ...],
                       blocks: int | None = None) -> tuple[dict[str, float], dict[str, float]]:
    """``(off, on)``: each system's mean CPU ms a tick with the passes or twins ``names`` off and on.

    ``ticks`` ticks of each, in ``blocks`` alternating blocks of the same world (None: the switch flips at
    every tick), so both see the same load and the same walk. The mean, not the median: a system's tick
    cost is often two-valued (Stepping's is ~0.2 ms on a tick no foot lands or lifts and ~2-4 ms on one
    that does, about half the ticks each in the demo-like scene), and a median of such ticks lands on
    either value by which ticks a block happened to hold, so it showed a system ten times slower with a
    pass off that it does not even call. Raises ``KeyError`` for a name that is neither a registered pass
    nor a twin.
    """
    blocks = ticks if blocks is None else blocks
    per = max(1, ticks // blocks)
    runs: dict[bool, dict[str, list[float]]] = {False: {}, True: {}}
    for b in range(2 * blocks):
        on = b % 2 == 1
        with contextlib.ExitStack() as stack:
            if not on:
                stack.enter_context(jit.without(*names))
            _timed_ticks(sim, per, runs[on])
    mean = {flag: {k: statistics.fmean(v) for k, v in r.items()} for flag, r in runs.items()}
    return mean[False], mean[True]


def paired_cpu_ms(off: Simulation, on: Simulation, ticks: int,
                  names: list[str] | tuple[str, ...]) -> tuple[dict[str, float], dict[str, float]]:
    """``(off, on)``: each system's mean CPU ms a tick of two worlds made alike, ticked in lock-step ``ticks``
    ticks, ``off`` with the passes or twins ``names`` off and ``on`` with them on.

    The passes are bit-identical, so the two worlds walk the same walk: each tick of one costs its
    systems what the same tick of the other does but for the passes, however much the cost changes from
    tick to tick (a tick where feet land costs Stepping ten times one where none do). Which world goes
    first flips every tick, so both see the same load. Raises ``KeyError`` as :func:`jit.without`.
    """
    runs: dict[bool, dict[str, list[float]]] = {False: {}, True: {}}
    for t in range(ticks):
        for flag in ((False, True) if t % 2 == 0 else (True, False)):
            with contextlib.ExitStack() as stack:
                if not flag:
                    stack.enter_context(jit.without(*names))
                _timed_ticks(on if flag else off, 1, runs[flag])
    mean = {flag: {k: statistics.fmean(v) for k, v in r.items()} for flag, r in runs.items()}
    return mean[False], mean[True]


def profile_systems(sim: Simulation, ticks: int, systems: set[str] | None = None) -> cProfile.Profile:
    """Profile ``ticks`` ticks of the systems named in ``systems`` (None: all), the others run unprofiled."""
    prof = cProfile.Profile()
    with sim._active():
        procs = list(esper._processors)
        for _ in range(ticks):
            esper.clear_dead_entities()
            for p in procs:
                if systems is None or type(p).__name__ in systems:
                    prof.enable()
                    p.process()
                    prof.disable()
                else:
                    p.process()
    return prof


def calls_per_tick(make: Callable[[], Simulation], warmup: int, ticks: int) -> dict[str, float]:
    """Python-level function calls a tick (cProfile's count, the same on any machine) of each system, by class name.

    Each system is counted on a world of its own made by ``make``, walked ``warmup`` ticks, then ``ticks``
    ticks with only that system profiled (one profiler at a time: the counts never mix).
    """
    sim = make()
    with sim._active():
        names = [type(p).__name__ for p in esper._processors]
    out: dict[str, float] = {}
    for name in names:
        sim = make()
        sim.step(warmup)
        out[name] = pstats.Stats(profile_systems(sim, ticks, {name})).total_calls / ticks
    return out


def main(argv: list[str] | None = None) -> int:
    """Run the profile; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m ecs_loco.bench.profile", description=__doc__.splitlines()[0])
    ap.add_argument("--spiders", type=int, default=1, help="crowd size (default 1)")
    ap.add_argument("--scene", action="store_true", help="the demo-like scene instead of a crowd")
    ap.add_argument("--systems", nargs="*", default=None, help="system class names to profile (default: all)")
    ap.add_argument("--ticks", type=int, default=100, help="profiled ticks (default 100)")
    ap.add_argument("--warmup", type=int, default=30, help="ticks before (default 30)")
    ap.add_argument("--top", type=int, default=40, help="functions listed (default 40)")
    ap.add_argument("--sort", choices=("tottime", "cumulative"), default="tottime")
    ap.add_argument("--kernels", choices=("auto", "numpy", "numba"), default="auto")
    ap.add_argument("--cpu-table", nargs="*", type=int, default=None, metavar="N",
                    help="no profile: each system's median CPU ms a tick for these crowd sizes and the scene")
    ap.add_argument("--without", nargs="*", default=None, metavar="NAME",
                    help="with --cpu-table: also time these passes or twins switched off (the numpy paths run), in "
                         "two worlds made alike ticked in lock-step, and print each system's mean CPU ms a tick of both; "
                         "no name: every pass ("
                         + ", ".join(jit.passes()) + ")")
    ap.add_argument("--calls", action="store_true",
                    help="no profile: each system's Python function calls a tick (deterministic, machine-independent)")
    args = ap.parse_args(argv)
    if args.ticks < 1 or args.warmup < 0:
        ap.error(f"--ticks must be at least 1 and --warmup at least 0, got {args.ticks} and {args.warmup}")
    if args.kernels != "auto":
        jit.set_enabled(args.kernels == "numba")
    if args.without is not None:
        args.without = args.without or list(jit.passes())
        unknown = [name for name in args.without if name not in jit.passes() and name not in jit.TWINS]
        if unknown:
            ap.error(f"--without: no pass or twin named {', '.join(unknown)}; passes: {', '.join(jit.passes())}")
    if args.cpu_table is not None:
        for n in [*args.cpu_table, "scene"]:
            def build(n: int | str = n) -> Simulation:
                made = demo_like_scene(0) if n == "scene" else crowd(n, seed=0)[0]
                made.step(1 + args.warmup)
                return made

            sim = build()
            label = "demo-like scene" if n == "scene" else f"{n} spiders"
            if args.without:
                twin = build()
                off, on = paired_cpu_ms(sim, twin, args.ticks, args.without)
                twin.close()
                for tag, cpu in (("off", off), ("on", on)):
                    print(f"{label:>16} {tag} (mean): " + "  ".join(f"{k} {v:.3f}" for k, v in cpu.items())
                          + f"  total {sum(cpu.values()):.3f}", flush=True)
                continue
            cpu = system_cpu_ms(sim, args.ticks)
            print(f"{label:>16}: " + "  ".join(f"{k} {v:.3f}" for k, v in cpu.items())
                  + f"  total {sum(cpu.values()):.3f}", flush=True)
        return 0
    if args.calls:
        def make() -> Simulation:
            return demo_like_scene(0) if args.scene else crowd(args.spiders, seed=0)[0]

        calls = calls_per_tick(make, 1 + args.warmup, args.ticks)
        label = "demo-like scene" if args.scene else f"{args.spiders} spiders"
        print(f"{label}, kernels {jit.backend()}, Python calls a tick (mean of {args.ticks}):")
        print("  " + "  ".join(f"{k} {v:.1f}" for k, v in calls.items()) + f"  total {sum(calls.values()):.1f}")
        return 0
    sim = demo_like_scene(0) if args.scene else crowd(args.spiders, seed=0)[0]
    sim.step(1 + args.warmup)
    cpu = system_cpu_ms(sim, args.ticks)
    prof = profile_systems(sim, args.ticks, set(args.systems) if args.systems else None)
    label = "demo-like scene" if args.scene else f"{args.spiders} spiders"
    print(f"{label}, kernels {jit.backend()}, CPU ms a tick (median of {args.ticks}, unprofiled):")
    print("  " + "  ".join(f"{k} {v:.3f}" for k, v in cpu.items()) + f"  total {sum(cpu.values()):.3f}")
    stream = io.StringIO()
    stats = pstats.Stats(prof, stream=stream)
    stats.sort_stats(args.sort).print_stats(args.top)
    print(f"(call counts are over {args.ticks} ticks)")
    print(stream.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())
