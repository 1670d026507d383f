"""The bench's timed stages: one crowd size of the procedural walk, on a mesh, as keyframes, the demo-like
scene, the naive per-leg reference, and the ground casts.

Each stage builds its world, warms it up, times its ticks (:mod:`ecs_loco.bench.timing`)
and closes it; the result is one row of the bench's JSON.
"""

from __future__ import annotations

import math
import statistics
import time
from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.bench import targets
from ecs_loco.bench.crowds import animated_crowd, crowd
from ecs_loco.bench.naive import NaiveCrowd
from ecs_loco.bench.placing import placements
from ecs_loco.bench.timing import Progress, _timed_blocks
from ecs_loco.creatures import reference_creature
from ecs_loco.levels import MeshGround

if TYPE_CHECKING:
    from collections.abc import Callable

__all__ = ["bench_keyframe", "bench_mesh", "bench_naive", "bench_scene", "bench_size", "ground_casts"]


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
