"""``python -m ecs_loco.bench.profile``: where one system's tick goes, by function (cProfile).

Builds the bench's crowd of ``--spiders`` spiders on hills (:func:`ecs_loco.bench.crowd`), or the
demo-like scene (``--scene``, :func:`ecs_loco.bench.targets.demo_like_scene`), ticks it ``--warmup``
times, then ticks it ``--ticks`` more times with cProfile switched on only around the processors
named by ``--systems`` (all of them without it), and prints the functions by internal time
(``--sort``, ``--top`` rows). The per-call counts are what a tick of a few creatures pays for:
each numpy call on a tiny array costs microseconds whatever it computes.

``--time`` profiles nothing: it prints each system's median CPU ms a tick (process time, which a
busy shared machine perturbs less than wall time) for every crowd size in ``--spiders`` (and the
demo-like scene with ``--scene``), as ``name=ms`` pairs: the least over ``--repeats`` blocks of
``--ticks`` ticks of each block's median, the figure a burst of other work disturbs least.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import statistics
import time

import esper

from ecs_loco.bench import crowd
from ecs_loco.bench.targets import demo_like_scene
from ecs_loco.core import jit
from ecs_loco.simulation import Simulation

__all__ = ["main", "profile_systems", "system_cpu_ms"]


def system_cpu_ms(sim: Simulation, ticks: int) -> dict[str, float]:
    """Tick ``sim`` ``ticks`` times; each processor's median CPU ms a tick (process time), by class name."""
    per: dict[str, list[float]] = {}
    clock = time.process_time
    with sim._active():
        procs = list(esper._processors)
        for _ in range(ticks):
            esper.clear_dead_entities()
            for p in procs:
                c0 = clock()
                p.process()
                per.setdefault(type(p).__name__, []).append((clock() - c0) * 1e3)
    return {k: statistics.median(v) for k, v in per.items()}


def profile_systems(sim: Simulation, ticks: int, systems: list[str] | None = None) -> tuple[cProfile.Profile, dict[str, float]]:
    """Tick ``sim`` ``ticks`` times, profiling only the processors whose class names are in ``systems``.

    Returns the profile and each profiled processor's CPU ms a tick (process time, profiler on).

    Raises:
        ValueError: a name in ``systems`` is not a processor of the world.
    """
    prof = cProfile.Profile()
    cpu: dict[str, float] = {}
    with sim._active():
        procs = list(esper._processors)
        names = {type(p).__name__ for p in procs}
        if systems is not None:
            unknown = sorted(set(systems) - names)
            if unknown:
                raise ValueError(f"systems {unknown} are not processors of this world; it runs {sorted(names)}")
        for _ in range(ticks):
            esper.clear_dead_entities()
            for p in procs:
                name = type(p).__name__
                if systems is None or name in systems:
                    c0 = time.process_time()
                    prof.enable()
                    p.process()
                    prof.disable()
                    cpu[name] = cpu.get(name, 0.0) + (time.process_time() - c0) * 1e3 / ticks
                else:
                    p.process()
    return prof, cpu


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m ecs_loco.bench.profile", description=__doc__.splitlines()[0])
    ap.add_argument("--spiders", type=int, nargs="+", default=[1],
                    help="crowd size (default 1; with --time, one or more)")
    ap.add_argument("--scene", action="store_true", help="the demo-like scene instead of a crowd (with --time: as well)")
    ap.add_argument("--time", action="store_true", help="no profile: each system's median CPU ms a tick")
    ap.add_argument("--systems", nargs="*", default=None, help="processor class names to profile (default: all)")
    ap.add_argument("--ticks", type=int, default=200, help="profiled ticks (default 200; with --time, a block's)")
    ap.add_argument("--repeats", type=int, default=3, help="with --time: blocks of --ticks ticks (default 3)")
    ap.add_argument("--warmup", type=int, default=30, help="untimed ticks first (default 30; compiles the kernels)")
    ap.add_argument("--sort", default="tottime", help="pstats sort key (default tottime)")
    ap.add_argument("--top", type=int, default=40, help="rows printed (default 40)")
    ap.add_argument("--kernels", choices=["auto", "numpy", "numba"], default="auto",
                    help="which kernels run (auto: the compiled twins when numba is installed)")
    args = ap.parse_args(argv)
    if min(args.spiders) < 1:
        ap.error(f"--spiders must be at least 1, got {args.spiders}")
    if args.kernels != "auto":
        jit.set_enabled(args.kernels == "numba")
    if args.time:
        runs = [(f"{n} spiders", lambda n=n: crowd(n)[0]) for n in args.spiders]
        runs += [("demo-like scene", demo_like_scene)] if args.scene else []
        print(f"kernels: {jit.backend()}; median CPU ms a tick per system")
        for label, make in runs:
            sim = make()
            try:
                sim.step(1 + args.warmup)
                blocks = [system_cpu_ms(sim, args.ticks) for _ in range(max(1, args.repeats))]
                ms = {k: min(b[k] for b in blocks) for k in blocks[0]}
            finally:
                sim.close()
            print(f"{label}: " + " ".join(f"{k}={v:.3f}" for k, v in ms.items()), flush=True)
        return 0
    if len(args.spiders) > 1:
        ap.error("--spiders takes one size unless --time is given")
    sim = demo_like_scene() if args.scene else crowd(args.spiders[0])[0]
    try:
        sim.step(1 + args.warmup)
        prof, cpu = profile_systems(sim, args.ticks, args.systems)
    finally:
        sim.close()
    print(f"kernels: {jit.backend()}; CPU ms a tick with the profiler on: "
          + ", ".join(f"{k} {v:.3f}" for k, v in cpu.items()))
    pstats.Stats(prof, stream=sys.stdout).sort_stats(args.sort).print_stats(args.top)
    return 0


if __name__ == "__main__":
    sys.exit(main())
