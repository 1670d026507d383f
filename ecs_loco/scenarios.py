"""Standard scenarios: each reference creature on flat ground, hills, a slope, turning, a wall and a cliff.

One definition serves the headless walk (``python -m ecs_loco``), the
scenario tests and the benchmarks, so the numbers they report are of the same runs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import CreatureSpec
from ecs_loco.simulation import Simulation


def _wall() -> Terrain:
    t = Terrain.flat(60.0)
    t.add_box((0.0, 1.0, 0.0), (24.0, 2.0, 0.4), untraversable=True)
    return t


def _cliff() -> Terrain:
    # A plateau for z < 0 and a 4 m drop beyond: deeper than any reference leg reaches.
    cell = 0.25
    n = 241
    z = -30.0 + np.arange(n) * cell
    h = np.where(z[:, None] > 0.0, -4.0, 0.0) * np.ones((1, n))
    return Terrain.from_heights(h, cell, origin=(-30.0, -30.0))


@dataclass(frozen=True)
class Scenario:
    """A terrain, a start (x, z, heading) and a held intent for some seconds."""

    name: str
    terrain: Callable[[], Terrain]
    seconds: float
    drive: dict = field(default_factory=dict)
    start: tuple[float, float, float] = (0.0, -8.0, 0.0)
    description: str = ""


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("flat", lambda: Terrain.flat(80.0), 8.0, {"forward": 1.0}, description="walk forward on flat ground"),
        Scenario(
            "hills",
            lambda: Terrain.hills(80.0, amplitude=1.5, wavelength=14.0, seed=3),
            10.0,
            {"forward": 1.0},
            description="rolling hills, 1.5 m amplitude, 14 m wavelength",
        ),
        Scenario("slope", lambda: Terrain.slope(80.0, 20.0), 8.0, {"forward": 1.0}, description="straight up a 20° slope"),
        Scenario(
            "turn", lambda: Terrain.flat(80.0), 8.0, {"forward": 0.5, "turn": 1.0}, description="walk while turning right"
        ),
        Scenario(
            "sprint", lambda: Terrain.flat(80.0), 6.0, {"forward": 1.0, "sprint": True}, description="sprint forward"
        ),
        Scenario("strafe", lambda: Terrain.flat(80.0), 6.0, {"strafe": 1.0}, description="strafe right, no spin"),
        Scenario("wall", _wall, 10.0, {"forward": 1.0}, description="walk into an untraversable wall 8 m ahead"),
        Scenario("cliff", _cliff, 10.0, {"forward": 1.0}, description="walk to a 4 m cliff edge 8 m ahead"),
    )
}


def run_scenario(creature: str | CreatureSpec, scenario: str | Scenario, seed: int = 0, dt: float = 1.0 / 60.0,
                 params: dict[str, Any] | None = None) -> tuple[Simulation, int]:
    """Run one scenario; returns ``(simulation, creature id)`` after it finished.

    ``params``: keywords for ``Simulation.set_params`` applied right after spawning
    (e.g. :data:`ecs_loco.creatures.THESIS_RULES`).
    """
    sc = SCENARIOS[scenario] if isinstance(scenario, str) else scenario
    sim = Simulation(sc.terrain(), dt=dt, seed=seed)
    x, z, heading = sc.start
    body = sim.spawn(creature, x=x, z=z, heading_deg=heading)
    if params:
        sim.set_params(body, **params)
    sim.drive(body, **sc.drive)
    sim.run(sc.seconds)
    return sim, body
