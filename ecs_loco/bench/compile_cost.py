"""``python -m ecs_loco.bench.compile_cost``: what each compiled twin adds to a cold start (its first compile).

Launches a fresh process with an empty numba cache (``NUMBA_CACHE_DIR`` a new
temporary directory), wraps every twin of :data:`ecs_loco.core.jit.TWINS` so
its first call is timed, and walks the demo-like scene
(:func:`ecs_loco.bench.targets.demo_like_scene`) ``--ticks`` ticks. A twin's
first call compiles it, and with it any inner kernel not compiled yet (a
kernel shared by several twins counts for the first of them to run). Prints
the CPU seconds of each twin's first call, slowest first, their sum, and
the CPU seconds from importing the package to the end of the first tick. Needs numba.

``--fill`` instead walks the scene in this process with the cache as it is
(:func:`fill_cache`): the child a cold start launches with
:func:`ecs_loco.core.jit.compile_in_background` to compile the kernels the
demo's first ticks run while they run on numpy.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator

__all__ = ["FILL_COMMAND", "fill_cache", "first_calls", "main"]

#: The command that fills the cache for the demo-like scene: the argument of ``jit.compile_in_background``.
FILL_COMMAND = (sys.executable, "-m", "ecs_loco.bench.compile_cost", "--fill")


def first_calls(ticks: int) -> dict[str, object]:
    """In this process: ``{"twins": {name: CPU seconds of its first call}, "first_tick_s": ...}`` over ``ticks`` ticks.

    ``first_tick_s``: CPU seconds from the import of the package to the end of the first tick.

    Raises:
        RuntimeError: numba is not installed.
    """
    clock = time.process_time  # compiling is one thread's work: CPU time, which a busy machine perturbs least
    t0 = clock()
    from ecs_loco.bench.targets import demo_like_scene
    from ecs_loco.core import jit

    if not jit.AVAILABLE:
        raise RuntimeError("the compile cost needs numba: pip install 'ecs-loco[fast]'")
    seconds: dict[str, float] = {}

    def timed(name, fn):
        def first(*args, **kwargs):
            a = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                if name not in seconds:
                    seconds[name] = clock() - a
        return first

    for name, twin in jit.TWINS.items():
        if twin.compiled is not None:
            twin.compiled = timed(name, twin.compiled)
    sim = demo_like_scene(0)
    sim.step(1)
    first_tick = clock() - t0
    sim.step(max(0, ticks - 1))
    return {"twins": seconds, "first_tick_s": first_tick}


@contextlib.contextmanager
def _common_cases_off() -> Iterator[None]:
    """Every system's compiled common case off (their numpy paths run every tick), for a ``with`` block.

    Those paths run only on the ticks a common case hands back (Movement's ``ecs_loco.core.full_move``,
    Gait's ``ecs_loco.systems.gait_ride``, Stepping's ``ecs_loco.systems.stepping.quiet`` and
    ``ecs_loco.systems.stepping.lift_pass``, IK's ``ecs_loco.systems.ik_fused``), which a short walk
    need not have: a tick with them off compiles their twins too.
    """
    from ecs_loco.core import jit
    from ecs_loco.systems import gait_ride, ik_fused
    from ecs_loco.systems.stepping import lift_pass, quiet

    switches = (gait_ride, quiet, lift_pass, ik_fused)
    before = [m.ENABLED for m in switches]
    try:
        for m in switches:
            m.ENABLED = False
        with jit.without("ecs_loco.core.full_move.full_motion"):
            yield
    finally:
        for m, flag in zip(switches, before):
            m.ENABLED = flag


def fill_cache(ticks: int = 2) -> None:
    """Walk the demo-like scene ``ticks`` ticks on the compiled kernels, and a fresh one a tick with every
    system's compiled common case off (:func:`_common_cases_off`), compiling (and caching) what they run, then
    mark the cache filled (:func:`ecs_loco.core.jit.mark_filled`).

    Raises:
        ValueError: ``ticks`` is below 1.
        RuntimeError: numba is not installed or the compiled kernels are switched off.
    """
    if isinstance(ticks, bool) or not isinstance(ticks, int) or ticks < 1:
        raise ValueError(f"ticks must be an int of at least 1, got {ticks!r}")
    from ecs_loco.bench.targets import demo_like_scene
    from ecs_loco.core import jit

    if not jit.ENABLED:
        raise RuntimeError("filling the cache needs the compiled kernels: numba installed and ECS_LOCO_JIT not 0")
    demo_like_scene(0).step(ticks)
    with _common_cases_off():
        demo_like_scene(0).step(1)
    jit.mark_filled()


def main(argv: list[str] | None = None) -> int:
    """Run the measurement in a fresh process with an empty cache; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m ecs_loco.bench.compile_cost", description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=None,
                    help="ticks of the demo-like scene (default 60; with --fill 2)")
    ap.add_argument("--fill", action="store_true",
                    help="compile into the cache as it is (NUMBA_CACHE_DIR or beside the package) and print nothing: "
                         "what a cold start runs in the background")
    ap.add_argument("--nice", type=int, default=10,
                    help="with --fill: how much lower this process's priority is made (default 10; 0 keeps it), so "
                         "on a busy machine the ticks it compiles for come first")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.fill:
        if args.nice < 0:
            ap.error(f"--nice must be at least 0, got {args.nice}")
        if args.nice and hasattr(os, "nice"):
            os.nice(args.nice)
        fill_cache(2 if args.ticks is None else args.ticks)
        return 0
    if args.ticks is None:
        args.ticks = 60
    if args.child:
        print(json.dumps(first_calls(args.ticks)))
        return 0
    with tempfile.TemporaryDirectory(prefix="ecs_loco_numba_") as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        env.pop("ECS_LOCO_JIT", None)
        done = subprocess.run([sys.executable, "-m", "ecs_loco.bench.compile_cost", "--child", "--ticks",
                               str(args.ticks)], env=env, capture_output=True, text=True, check=True)
    out = json.loads(done.stdout.strip().splitlines()[-1])
    rows = sorted(out["twins"].items(), key=lambda kv: -kv[1])
    for name, s in rows:
        print(f"{s:8.2f} s  {name}")
    print(f"{sum(out['twins'].values()):8.2f} s  all first calls; {out['first_tick_s']:.1f} s CPU from the import to the end of the first tick")
    return 0


if __name__ == "__main__":
    sys.exit(main())
