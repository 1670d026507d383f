"""The speed targets of a tick, checked against one bench run, and the two measurements only they need.

The targets (absolute times on a two-core machine, systems only, per-tick
metrics off): one spider at most :data:`ONE_SPIDER_MS` a tick; a scene like the
demo's default one (:func:`demo_like_scene`) at most :data:`SCENE_MS`; five
keyframe creatures at most :data:`FIVE_KEYFRAME_MS`; 1,000 spiders at most
:data:`CROWD_OVER_KEYFRAME` times the keyframe baseline at 1,000, which is at
most :data:`KEYFRAME_1000_MS`; 10,000 spiders at most :data:`TEN_THOUSAND_MS`
(60 Hz); the first start on a machine (an empty numba cache: every kernel the
first second of the scene runs is compiled) at most :data:`COLD_START_S` from
launch to the first tick (as the demo starts: compiling in the background
while the first ticks run on numpy), and a later start at most
:data:`WARM_OVER_NUMPY_S` more than on the numpy kernels (:func:`startup`).

:func:`evaluate` reads a bench JSON and gives one row per target: the limit,
the figure measured (None where the run did not measure it) and whether it is met.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time

from ecs_loco.bench.placing import placements
from ecs_loco.creatures import REFERENCE_CREATURES
from ecs_loco.simulation import Simulation

__all__ = ["TARGET_NAMES", "demo_like_scene", "evaluate", "startup"]

#: ms a tick of one spider.
ONE_SPIDER_MS = 0.2
#: ms a tick of the demo-like scene.
SCENE_MS = 1.5
#: ms a tick of five keyframe creatures.
FIVE_KEYFRAME_MS = 0.1
#: 1,000 spiders' tick over the keyframe baseline's at 1,000.
CROWD_OVER_KEYFRAME = 1.5
#: ms a tick of the keyframe baseline at 1,000.
KEYFRAME_1000_MS = 1.0
#: ms a tick of 10,000 spiders (60 Hz).
TEN_THOUSAND_MS = 16.0
#: s from launch to the first tick with an empty numba cache.
COLD_START_S = 20.0
#: s a start with the kernels cached may take beyond one on the numpy kernels.
WARM_OVER_NUMPY_S = 1.0

TARGET_NAMES = ("one spider", "demo-like scene", "five keyframe creatures", "1,000 spiders over keyframe",
                "keyframe at 1,000", "10,000 spiders", "cold start", "warm start over numpy")


def demo_like_scene(seed: int = 0, spacing: float = 6.0) -> Simulation:
    """The demo's default scene as far as the library goes: five procedural creatures walking and five keyframe
    twins playing their walk beside them, on the bench's hills.

    The player (a spider) and one of each reference creature, as the demo's gallery holds them; the demo's level
    adds rocks, trees and walls, which this scene leaves out (the bench's ground is hills).
    """
    names = ["spider", *REFERENCE_CREATURES]
    terrain, places = placements(2 * len(names), seed)
    sim = Simulation(terrain, seed=seed, record_metrics=False)
    for k, name in enumerate(names):
        x, z, heading, _turn = places[2 * k]
        b = sim.spawn(name, x=x, z=z, heading_deg=heading)
        sim.drive(b, forward=1.0)
        x, z, heading, _turn = places[2 * k + 1]
        sim.spawn_animated(name, clip="walk", x=x, z=z, heading_deg=heading)
    return sim


#: Run in a fresh interpreter by :func:`startup`: build the scene, tick, and say when.
_CHILD = """
import json, sys, time
from ecs_loco.bench.targets import demo_like_scene
sim = demo_like_scene()
sim.step(1)
print(json.dumps({"first": time.time()}), flush=True)
sim.step(59)
print(json.dumps({"second": time.time()}), flush=True)
"""


#: The same with the kernels compiled in the background (:func:`ecs_loco.core.jit.compile_in_background`), as the
#: demo starts: the first ticks run on numpy, at 60 Hz, until the compiled kernels take over ("switched"); the
#: 60 ticks after that are timed as "second".
_CHILD_BACKGROUND = """
import json, sys, time
from ecs_loco.bench.compile_cost import FILL_COMMAND
from ecs_loco.bench.targets import demo_like_scene
from ecs_loco.core import jit
started = jit.compile_in_background(FILL_COMMAND)
sim = demo_like_scene()
sim.step(1)
print(json.dumps({"first": time.time(), "started": started}), flush=True)
while jit.background_done() is False:
    t = time.perf_counter()
    sim.step(1)
    time.sleep(max(0.0, sim.dt - (time.perf_counter() - t)))
print(json.dumps({"switched": time.time()}), flush=True)
sim.step(60)
print(json.dumps({"second": time.time()}), flush=True)
"""


def _launch(env: dict[str, str], child: str = _CHILD) -> dict[str, float]:
    t0 = time.time()
    done = subprocess.run([sys.executable, "-c", child], env=env, capture_output=True, text=True, check=True)
    stamps = {}
    for line in done.stdout.splitlines():
        stamps.update(json.loads(line))
    out = {"first_tick_s": stamps["first"] - t0, "first_second_s": stamps["second"] - t0}
    if "switched" in stamps:
        out["compiled_s"] = stamps["switched"] - t0 if stamps["started"] else None
    return out


def startup() -> dict[str, object]:
    """Seconds from launching a Python process to the first tick (and to 60 ticks) of :func:`demo_like_scene`.

    Four launches: on the numpy kernels (``ECS_LOCO_JIT=0``), with numba and an empty cache (``NUMBA_CACHE_DIR``
    a fresh directory: everything the scene runs is compiled before its first tick), again with that cache
    filled, and with another empty cache compiled in the background as the demo starts ("background": its
    ``compiled_s`` is when the compiled kernels took over from numpy, ``first_second_s`` 60 ticks later).
    """
    base = {k: v for k, v in os.environ.items() if k not in ("ECS_LOCO_JIT", "NUMBA_CACHE_DIR")}
    out: dict[str, object] = {"numpy": _launch({**base, "ECS_LOCO_JIT": "0"})}
    with tempfile.TemporaryDirectory(prefix="ecs_loco_numba_") as cache:
        out["cold"] = _launch({**base, "NUMBA_CACHE_DIR": cache})
        out["warm"] = _launch({**base, "NUMBA_CACHE_DIR": cache})
    with tempfile.TemporaryDirectory(prefix="ecs_loco_numba_") as cache:
        out["background"] = _launch({**base, "NUMBA_CACHE_DIR": cache}, _CHILD_BACKGROUND)
    return out


def _row(out: dict, section: str, n: int) -> dict | None:
    return next((r for r in out.get(section) or [] if r.get("spiders") == n), None)


def evaluate(out: dict) -> list[dict[str, object]]:
    """One row per target of a bench JSON ``out``: ``{"target", "limit", "measured", "unit", "met"}``.

    ``measured`` and ``met`` are None where the run did not measure what the target needs.
    """
    def ms(section: str, n: int) -> float | None:
        r = _row(out, section, n)
        return None if r is None else r["tick_ms_median"]

    crowd, kf = ms("results", 1000), ms("keyframe", 1000)
    scene = out.get("scene")
    boot = out.get("startup")
    rows = [
        ("one spider", ONE_SPIDER_MS, ms("results", 1), "ms a tick"),
        ("demo-like scene", SCENE_MS, None if not scene else scene["tick_ms_median"], "ms a tick"),
        ("five keyframe creatures", FIVE_KEYFRAME_MS, ms("keyframe", 5), "ms a tick"),
        ("1,000 spiders over keyframe", CROWD_OVER_KEYFRAME, None if crowd is None or kf is None else crowd / kf,
         "times"),
        ("keyframe at 1,000", KEYFRAME_1000_MS, kf, "ms a tick"),
        ("10,000 spiders", TEN_THOUSAND_MS, ms("results", 10000), "ms a tick"),
        ("cold start", COLD_START_S, None if not boot else boot.get("background", boot["cold"])["first_tick_s"],
         "s to the first tick"),
        ("warm start over numpy", WARM_OVER_NUMPY_S,
         None if not boot else boot["warm"]["first_tick_s"] - boot["numpy"]["first_tick_s"], "s"),
    ]
    return [{"target": name, "limit": limit, "measured": value, "unit": unit,
             "met": None if value is None else bool(value <= limit)} for name, limit, value, unit in rows]
