"""A custom system between two of ecs-loco's: footstep events for dust puffs and sounds.

Demonstrates: a `LocomotionSystem` subclass added to the game's own esper world with
`esper.add_processor(..., priority=priority_between(Stepping, Gait))`, the point of
the tick where this tick's touch-downs are known (`LocomotionWorld.landed`) and the landed tips sit exactly on
their footholds; reading whole columns with no per-limb loop; and handing the result to the game through
esper's event system (`esper.dispatch_event` / `esper.set_handler`), once per tick with all feet batched.

Run: python examples/footsteps.py   (prints one JSON line)
"""

import json

import esper
import numpy as np

from components import MovementIntent, TipConstraint
from ecs_loco import Terrain, reference_creature, spawn_creature
from systems import (
    Gait,
    LocomotionSystem,
    LocomotionWorld,
    Stepping,
    install,
    priority_between,
)


class Footsteps(LocomotionSystem):
    """Dispatches ``"footstep"`` with the limb entities and world positions of every foot that landed this tick."""

    reads = ("LocomotionWorld.landed", "TipConstraint.position")
    writes = ()

    def run(self, w) -> None:
        if w.landed.any():
            rows = np.flatnonzero(w.landed)
            esper.dispatch_event("footstep", w.limb_entities[rows], w.limb[TipConstraint].position[rows].copy())


class DustPuffs:
    """The game's side: one puff of dust per footstep (a renderer would spawn particles here)."""

    def __init__(self) -> None:
        self.puffs: list[tuple[int, np.ndarray]] = []

    def on_footstep(self, entities: np.ndarray, positions: np.ndarray) -> None:
        self.puffs.extend(zip(entities.tolist(), positions))


def main(seconds: float = 4.0) -> dict:
    esper.switch_world("footsteps_example")
    try:
        terrain = Terrain.hills(40, amplitude=0.6, wavelength=10, seed=4)
        loco = LocomotionWorld(terrain)
        install(loco)
        esper.add_processor(Footsteps(loco), priority=priority_between(Stepping, Gait))
        spider = spawn_creature(reference_creature("spider"), terrain, rng=loco.rng)
        esper.component_for_entity(spider.head, MovementIntent).forward = 1.0
        dust = DustPuffs()
        # esper keeps a weak reference to the handler: the bound method lives as long as `dust`.
        esper.set_handler("footstep", dust.on_footstep)
        landings = 0
        for _ in range(round(seconds / loco.dt)):
            esper.process()
            landings += int(loco.landed.sum())
        positions = np.array([p for _, p in dust.puffs]).reshape(-1, 3)
        ground = terrain.height_at(positions[:, 0], positions[:, 2])
        return {
            "footsteps": len(dust.puffs),
            "landings": landings,
            "limbs": len(spider.limbs),
            "limbs_that_stepped": len({e for e, _ in dust.puffs}),
            "max_height_above_ground_m": float(np.max(np.abs(positions[:, 1] - ground))) if len(positions) else None,
        }
    finally:
        esper.switch_world("default")
        esper.delete_world("footsteps_example")


if __name__ == "__main__":
    print(json.dumps(main()))
