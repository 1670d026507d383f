"""ecs-loco's systems in a game's own esper world, run by the game's own pyglet clock.

Demonstrates: `ecs_loco.systems.install()` adding the locomotion systems to the current esper world beside the game's own
processors without changing their priorities or order; a fixed-step accumulator driven by
`pyglet.clock.schedule_interval`, so the simulation advances in whole 1/60 s ticks whatever the frame rate
(the first, long frame clamped); and `ecs_loco.systems.uninstall()` leaving the game's processors in place.
It runs pyglet's real event loop headless (no window) for a couple of seconds of wall-clock time.

Run: python examples/own_clock.py   (prints one JSON line)
"""

import json
import time

import pyglet

pyglet.options["headless"] = True  # no window is opened; set before pyglet.window is imported anywhere

import esper
import pyglet.app
import pyglet.clock

from ecs_loco.components import MovementIntent, Transform
from ecs_loco import Terrain, reference_creature, spawn_creature
from ecs_loco.systems import SYSTEM_ORDER, LocomotionWorld, install, uninstall

#: Longest frame time fed to the accumulator: a stall (or pyglet's long first frame) must not
#: turn into a burst of catch-up ticks.
MAX_FRAME = 0.25


class Steer(esper.Processor):
    """The game's input handling: runs first (priority 9000), before every locomotion system."""

    def __init__(self, body: int) -> None:
        self.body = body
        self.ticks = 0

    def process(self, *args) -> None:
        self.ticks += 1
        intent = esper.component_for_entity(self.body, MovementIntent)
        intent.forward = 1.0
        intent.turn = 0.3 if (self.ticks // 60) % 2 else -0.3  # weave left and right every second


class Scoreboard(esper.Processor):
    """The game's own bookkeeping at the default priority 0: runs after the whole locomotion tick."""

    def __init__(self) -> None:
        self.ticks = 0

    def process(self, *args) -> None:
        self.ticks += 1


def processor_names() -> list[str]:
    """Processors present in the current world, in the order esper runs them (descending priority)."""
    present = [p for cls in (Steer, *SYSTEM_ORDER, Scoreboard) if (p := esper.get_processor(cls)) is not None]
    return [type(p).__name__ for p in sorted(present, key=lambda p: -p.priority)]


def main(seconds: float = 2.0) -> dict:
    esper.switch_world("own_clock_example")
    try:
        terrain = Terrain.hills(40, amplitude=0.5, wavelength=10, seed=2)
        spider = spawn_creature(reference_creature("spider"), terrain).head
        steer, score = Steer(spider), Scoreboard()
        esper.add_processor(steer, priority=9000)
        esper.add_processor(score)  # priority 0
        before = processor_names()

        loco = LocomotionWorld(terrain, dt=1 / 60)
        install(loco)
        installed = processor_names()

        accumulator = 0.0
        frames = []

        def update(frame_dt: float) -> None:
            nonlocal accumulator
            frames.append(frame_dt)
            accumulator += min(frame_dt, MAX_FRAME)
            while accumulator >= loco.dt:  # whole fixed ticks only
                esper.process()
                accumulator -= loco.dt

        pyglet.clock.schedule_interval(update, 1 / 60)
        pyglet.clock.schedule_once(lambda dt: pyglet.app.exit(), seconds)
        started = time.perf_counter()
        pyglet.app.run()
        wall = time.perf_counter() - started
        pyglet.clock.unschedule(update)

        uninstall()
        after = processor_names()
        position = esper.component_for_entity(spider, Transform).position
        return {
            "wall_s": round(wall, 3),
            "callbacks": len(frames),
            "clamped_frame_time_s": sum(min(f, MAX_FRAME) for f in frames),
            "ticks": loco.tick,
            "game_ticks": score.ticks,
            "processors_before": before,
            "processors_installed": installed,
            "processors_after": after,
            "locomotion_order": [cls.__name__ for cls in SYSTEM_ORDER],
            "distance_m": round(float((position[0] ** 2 + position[2] ** 2) ** 0.5), 3),
        }
    finally:
        esper.switch_world("default")
        esper.delete_world("own_clock_example")


if __name__ == "__main__":
    print(json.dumps(main()))
