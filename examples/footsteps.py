"""Footstep events for dust puffs and sounds, from ecs-loco's own Footsteps system.

Demonstrates: listening to the ``"footstep"`` event that `systems.Footsteps` (installed by
`install`, after IK, so the drawn pose is final) dispatches once per tick with every foot that
touched down, batched in one `FootstepBatch` (limb and body entity ids, world positions, the
body's ground speed, the tick), through esper's event system (`esper.set_handler`), with no
per-limb loop on the library's side. `Simulation.on_footstep` gives the same as `Footstep`
tuples with creature ids and limb names.

Run: python examples/footsteps.py   (prints one JSON line)
"""

import json

import esper
import numpy as np

from ecs_loco.components import MovementIntent
from ecs_loco import Terrain, reference_creature, spawn_creature
from ecs_loco.systems import FootstepBatch, LocomotionWorld, install


class DustPuffs:
    """The game's side: one puff of dust per footstep (a renderer would spawn particles here)."""

    def __init__(self) -> None:
        self.puffs: list[tuple[int, np.ndarray]] = []
        self.loudness: list[float] = []

    def on_footstep(self, batch: FootstepBatch) -> None:
        self.puffs.extend(zip(batch.limbs.tolist(), batch.positions))
        # A faster body stamps harder: a sound engine would scale its volume by this.
        self.loudness.extend(np.minimum(batch.speeds / 3.0, 1.0).tolist())


def main(seconds: float = 4.0) -> dict:
    esper.switch_world("footsteps_example")
    try:
        terrain = Terrain.hills(40, amplitude=0.6, wavelength=10, seed=4)
        loco = LocomotionWorld(terrain)
        install(loco)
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
