"""The behaviour fingerprint: one hash of how every reference creature walks.

``python tests/fingerprint.py`` prints one SHA-256 per kernel path (numpy and,
where numba imports, compiled). A refactor that must not change behaviour keeps
both hashes; a behaviour change changes them, and the commit says why.

It drives only the public facade (``ecs_loco.Simulation``, ``ecs_loco.Terrain``,
``ecs_loco.core.jit.use``), so the same script measures the code before and after
a change of internal layout. Each run hashes the drawn pose after every tick and
the metrics at the end:

- the four reference creatures on flat ground with obstacles and on hills, under
  seven intents (walk, sprint, turn right and left, strafe, diagonal back, stand
  then walk): 56 runs of 240 ticks;
- a crowd of twelve creatures on autopilot through boxes and spheres;
- a snapshot taken mid-walk and restored into a fresh simulation, walked on.

``--quick`` runs the first intent only (a few seconds); ``--sprint`` the first two
(walk and sprint) and the crowd on flat ground and on the hills, which reach the
quadrupeds' trot, strained legs and the rhythm's due legs that ``--quick`` misses; ``--path numpy|numba`` one path only.
"""

from __future__ import annotations

import argparse
import hashlib
import sys

import numpy as np

import ecs_loco
from ecs_loco.core import jit

CREATURES = ("spider", "mech_spider", "alien_crab", "centipede")
INTENTS = (
    {"forward": 1.0},
    {"forward": 1.0, "sprint": True},
    {"forward": 0.6, "turn": 1.0},
    {"forward": 0.6, "turn": -1.0},
    {"strafe": 1.0},
    {"forward": -0.7, "strafe": 0.7},
    None,  # stand for a second, then walk
)
TICKS = 240


def _terrains():
    flat = ecs_loco.Terrain.flat(60.0)
    flat.add_box((1.5, 0.2, 4.0), (1.0, 0.4, 1.0), untraversable=False)
    flat.add_box((-3.0, 1.0, 7.0), (2.0, 2.0, 0.4), untraversable=True)
    flat.add_sphere((0.5, -0.2, 2.5), 0.6)
    hills = ecs_loco.Terrain.hills(60.0, amplitude=1.2, wavelength=11.0, seed=5)
    return {"flat": flat, "hills": hills}


def _feed(h, sim, body) -> None:
    p = sim.pose(body)
    for a in (p.body_position, p.body_rotation, p.tips, p.targets, p.planted, p.sections, p.section_rotations):
        h.update(np.ascontiguousarray(a).tobytes())
    for j in p.joints:
        h.update(np.ascontiguousarray(j).tobytes())


def _feed_metrics(h, sim, body) -> None:
    h.update(repr(sorted(sim.metrics(body).items())).encode())


def _walks(h, intents: int) -> None:
    for tname, terrain in _terrains().items():
        for creature in CREATURES:
            for intent in INTENTS[:intents]:
                sim = ecs_loco.Simulation(terrain, dt=1.0 / 60.0, seed=7)
                body = sim.spawn(creature, x=0.0, z=-6.0, heading_deg=10.0)
                for t in range(TICKS):
                    drive = intent if intent is not None else ({} if t < 60 else {"forward": 0.8})
                    sim.drive(body, **drive)
                    sim.step()
                    _feed(h, sim, body)
                _feed_metrics(h, sim, body)
                sim.close()


def _crowd(h, ground: str = "flat") -> None:
    terrain = _terrains()[ground]
    sim = ecs_loco.Simulation(terrain, dt=1.0 / 60.0, seed=3)
    bodies = [
        sim.spawn(CREATURES[i % 4], x=-8.0 + 3.0 * (i % 6), z=-10.0 + 6.0 * (i // 6), heading_deg=30.0 * i)
        for i in range(12)
    ]
    for i, b in enumerate(bodies):
        sim.autopilot(b, [(6.0 - i, 10.0), (-6.0 + i, -10.0)])
    for _ in range(300):
        sim.step()
        for b in bodies:
            _feed(h, sim, b)
    for b in bodies:
        _feed_metrics(h, sim, b)
    sim.close()


def _snapshot(h) -> None:
    terrain = _terrains()["hills"]
    sim = ecs_loco.Simulation(terrain, dt=1.0 / 60.0, seed=11)
    body = sim.spawn("spider", x=1.0, z=-4.0)
    sim.drive(body, forward=1.0, turn=0.3)
    sim.step(90)
    snap = sim.snapshot()
    sim.close()
    again = ecs_loco.Simulation.from_snapshot(snap)
    for _ in range(120):
        again.step()
        _feed(h, again, body)
    _feed_metrics(h, again, body)
    again.close()


def fingerprint(quick: bool = False, sprint: bool = False) -> str:
    h = hashlib.sha256()
    _walks(h, 1 if quick else 2 if sprint else len(INTENTS))
    if not quick:
        _crowd(h)
    if sprint:
        _crowd(h, "hills")  # legs run out of reach most often in a crowd crossing hills
    if not (quick or sprint):
        _snapshot(h)
    return h.hexdigest()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the first intent only")
    parser.add_argument("--sprint", action="store_true", help="walk and sprint, and the crowd on flat ground and hills")
    parser.add_argument("--path", choices=("numpy", "numba"), action="append", help="only this kernel path")
    args = parser.parse_args(argv)
    paths = args.path or (["numpy", "numba"] if jit.AVAILABLE else ["numpy"])
    for path in paths:
        with jit.use(path == "numba"):
            print(f"{path:6} {fingerprint(args.quick, args.sprint)}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
