"""A creature built by hand from ecs-loco's components in your own esper world, no Simulation.

Demonstrates: one body entity and six limb entities created with esper directly; the helpers that pair the
legs (`link_limbs`) and put the feet on the ground (`plant_feet`); the locomotion systems installed into the
game's current esper world with one call; and the realism metrics measured on the result.

Run: python examples/hand_built_creature.py   (prints one JSON line)
"""

import json

import esper
import numpy as np

from ecs_loco.components import (
    AwarenessCircle,
    Body,
    Limb,
    Motion,
    MovementIntent,
    Target,
    TipConstraint,
    Transform,
    Weight,
)
from ecs_loco import MetricsRecorder, Terrain
from ecs_loco.assembly import link_limbs, plant_feet, rest_chain
from ecs_loco.systems import LocomotionWorld, install, uninstall


def build_hexapod(terrain: Terrain) -> tuple[int, list[int]]:
    """A small six-legged creature at the origin, facing +Z: (body entity, limb entities)."""
    body = esper.create_entity(
        Body(step_size=0.3, step_height=0.1, movement_speed=0.8, ride_height=0.3),
        Transform(position=(0.0, 0.0, 0.0)),
        Motion(),
        MovementIntent(forward=1.0),
        Weight(1.5),
        AwarenessCircle(radius=0.8),
    )
    legs = []
    for z in (0.25, 0.0, -0.25):  # three legs a side, front to hind
        for side, x in (("left", 0.12), ("right", -0.12)):
            chain = rest_chain(hip=(x, 0.0, z), lengths=(0.22, 0.35))
            name = f"{side}_{'front' if z > 0 else 'middle' if z == 0 else 'hind'}"
            legs.append(esper.create_entity(Limb(body, chain, side, name=name), TipConstraint(), Target(), Weight(1.0)))
    link_limbs(legs)  # opposites and same-side neighbours, by mirror position
    plant_feet(body, terrain)  # feet on the ground under the rest pose, body at its ride height
    return body, legs


def main(seconds: float = 5.0) -> dict:
    esper.switch_world("hand_built_example")
    try:
        terrain = Terrain.hills(40, amplitude=0.3, wavelength=10, seed=1)
        loco = LocomotionWorld(terrain, dt=1 / 60)
        install(loco)
        body, legs = build_hexapod(terrain)
        recorder = MetricsRecorder(loco)
        recorder.add(body, (body,), tuple(legs))
        start = np.array(esper.component_for_entity(body, Transform).position)
        for _ in range(round(seconds / loco.dt)):
            esper.process()
            recorder.record()
        end = np.array(esper.component_for_entity(body, Transform).position)
        m = recorder.result(body)
        uninstall()
        return {
            "distance_m": round(float(np.hypot(*(end - start)[[0, 2]])), 4),
            "foot_skate_max_m": m["foot_skate_max_m"],
            "neighbour_violations": m["neighbour_violations"],
            "penetration_max_m": m["penetration_max_m"],
            "float_max_m": m["float_max_m"],
            "finite": bool(np.all(np.isfinite(loco.joints))),
        }
    finally:
        esper.switch_world("default")
        esper.delete_world("hand_built_example")


if __name__ == "__main__":
    print(json.dumps(main()))
