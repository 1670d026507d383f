"""The crowds the bench times: spiders on a grid over hills, walking procedurally or playing a baked walk.

Both kinds stand at the same places (:func:`ecs_loco.bench.placing.placements`),
so the procedural crowd and its keyframe baseline differ only in how they
move. :func:`metrics_pass` reads the realism metrics of a procedural crowd in a
run of its own, untimed.
"""

from __future__ import annotations

import statistics
from dataclasses import replace

from ecs_loco.bake import bake_clip
from ecs_loco.bench.placing import placements
from ecs_loco.creatures import reference_creature
from ecs_loco.levels import MeshGround
from ecs_loco.simulation import Simulation

__all__ = ["animated_crowd", "crowd", "metrics_pass"]


def crowd(n: int, seed: int = 0, record_metrics: bool = False, creature: str = "spider",
          mesh: bool = False) -> tuple[Simulation, list[int]]:
    """A Simulation with ``n`` creatures on a grid over hills, each walking forward and turning gently.

    ``mesh``: on the hills' triangle copy (:meth:`ecs_loco.MeshGround.from_terrain`) instead.
    """
    terrain, places = placements(n, seed)
    sim = Simulation(MeshGround.from_terrain(terrain) if mesh else terrain, seed=seed, record_metrics=record_metrics)
    ids = []
    for x, z, heading, turn in places:
        b = sim.spawn(creature, x=x, z=z, heading_deg=heading)
        sim.drive(b, forward=1.0, turn=turn)
        ids.append(b)
    return sim, ids


_BAKED: dict[str, object] = {}


def animated_crowd(n: int, seed: int = 0, creature: str = "spider") -> tuple[Simulation, list[int]]:
    """The keyframe baseline: ``n`` creatures playing the baked walk at the same places.

    The walk is baked once per process (baking is the same for every crowd).
    """
    spec = reference_creature(creature)
    if creature not in _BAKED:
        _BAKED[creature] = bake_clip(spec.validated(), "walk")
    spec = replace(spec, clips={**spec.clips, "walk": _BAKED[creature]})
    terrain, places = placements(n, seed)
    sim = Simulation(terrain, seed=seed, record_metrics=False)
    ids = [sim.spawn_animated(spec, "walk", x=x, z=z, heading_deg=h) for x, z, h, _ in places]
    return sim, ids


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
