"""A steering system: creatures walk to a point because a system writes their movement intent.

Demonstrates: a game component of your own (`SteerTo`, a plain dataclass) on ecs-loco body entities; a
`LocomotionSystem` that turns it into `MovementIntent` (the same input a player gives) for every steered
creature in a few numpy calls, inserted before Movement with `priority_between(ArcLimit, Movement)` through
`Simulation.add_system`; and arrival: the creatures slow down and stop at their points.

Run: python examples/steering.py   (prints one JSON line)
"""

import json
import math
from dataclasses import dataclass

import esper
import numpy as np

from ecs_loco.components import MovementIntent, Transform
from ecs_loco import Simulation, Terrain
from ecs_loco.systems import ArcLimit, LocomotionSystem, Movement, priority_between


@dataclass(slots=True)
class SteerTo:
    """Walk to ``point`` (x, z) in the world and stop within ``radius`` metres of it."""

    point: tuple[float, float]
    radius: float = 0.3


class Steering(LocomotionSystem):
    """Writes forward and turn intent toward each body's ``SteerTo`` point."""

    reads = ("Transform.position", "Transform.yaw", "SteerTo")
    writes = ("MovementIntent.forward", "MovementIntent.turn")

    #: Distance (m) inside which the creature slows down; turn gain per radian of heading error.
    SLOW_RADIUS = 1.5
    TURN_GAIN = 2.0

    def __init__(self, world) -> None:
        super().__init__(world)
        self._query = None

    def run(self, w) -> None:
        query = esper.get_component(SteerTo)  # esper returns the same cached list until entities change
        if query is not self._query or self._generation != w.generation:
            self._query, self._generation = query, w.generation
            self._rows = np.array([w.body_row[e] for e, _ in query], np.int64)
            self._steer = [s for _, s in query]
        if not len(self._rows):
            return
        goal = np.array([s.point for s in self._steer], np.float64)
        radius = np.array([s.radius for s in self._steer], np.float64)
        tf, intent = w.body[Transform], w.body[MovementIntent]
        to_goal = goal - tf.position[self._rows][:, [0, 2]]
        distance = np.hypot(to_goal[:, 0], to_goal[:, 1])
        bearing = np.arctan2(to_goal[:, 0], to_goal[:, 1])  # heading that faces the goal
        error = (bearing - tf.yaw[self._rows] + math.pi) % (2 * math.pi) - math.pi
        # A positive turn intent turns right, i.e. decreases the heading.
        intent.turn[self._rows] = np.clip(-self.TURN_GAIN * error, -1.0, 1.0)
        facing = np.cos(error).clip(0.0, 1.0)  # turn on the spot first when the goal is behind
        arriving = np.clip((distance - radius) / self.SLOW_RADIUS, 0.0, 1.0)
        intent.forward[self._rows] = facing * arriving


def main(seconds: float = 14.0) -> dict:
    sim = Simulation(Terrain.hills(50, amplitude=0.6, wavelength=12, seed=5))
    goals = {"spider": (6.0, 6.0), "alien_crab": (-5.0, -4.0)}
    bodies = {name: sim.spawn(name, x=0.0 if name == "spider" else 3.0, z=0.0) for name in goals}
    with sim.esper_world():
        for name, body in bodies.items():
            head = sim.entities(body)["bodies"][0]  # creature ids are the Simulation's; esper wants the entity
            esper.add_component(head, SteerTo(goals[name]))
    sim.add_system(Steering(sim.world), priority=priority_between(ArcLimit, Movement))
    sim.run(seconds=seconds)
    out = {}
    for name, body in bodies.items():
        p = sim.pose(body).body_position
        out[name] = {
            "goal": goals[name],
            "final_xz": [round(float(p[0]), 3), round(float(p[2]), 3)],
            "miss_m": round(float(math.hypot(p[0] - goals[name][0], p[2] - goals[name][1])), 3),
            "foot_skate_max_m": sim.metrics(body)["foot_skate_max_m"],
        }
    sim.close()
    return out


if __name__ == "__main__":
    print(json.dumps(main()))
