"""Hashes of two spider walks that lean on the strained-leg rule: a sprint, and ten spiders on hills.

``python tests/strain_hash.py`` prints one SHA-256 per walk (numpy kernel path,
or ``--path numba``). The quick fingerprint (``tests/fingerprint.py --quick``)
walks each reference creature once; these add the walks where planted legs run
out of reach most often (a sprint, a crowd crossing hills), so a change to when
a leg counts as strained shows in them before it shows anywhere else.
"""

from __future__ import annotations

import argparse
import hashlib

import numpy as np

import ecs_loco
from ecs_loco.core import jit


def _feed(h, sim, body) -> None:
    p = sim.pose(body)
    for a in (p.body_position, p.body_rotation, p.tips, p.planted):
        h.update(np.ascontiguousarray(a).tobytes())
    for j in p.joints:
        h.update(np.ascontiguousarray(j).tobytes())


def sprint() -> str:
    """One spider sprinting over flat ground for 300 ticks."""
    h = hashlib.sha256()
    sim = ecs_loco.Simulation(ecs_loco.Terrain.flat(80.0), dt=1.0 / 60.0, seed=7)
    body = sim.spawn("spider", x=0.0, z=-20.0, heading_deg=5.0)
    sim.drive(body, forward=1.0, sprint=True)
    for _ in range(300):
        sim.step()
        _feed(h, sim, body)
    h.update(repr(sorted(sim.metrics(body).items())).encode())
    sim.close()
    return h.hexdigest()


def crowd() -> str:
    """Ten spiders on autopilot across hills for 240 ticks."""
    h = hashlib.sha256()
    sim = ecs_loco.Simulation(ecs_loco.Terrain.hills(60.0, amplitude=1.2, wavelength=11.0, seed=5), dt=1.0 / 60.0,
                              seed=3)
    bodies = [sim.spawn("spider", x=-10.0 + 4.0 * (i % 5), z=-12.0 + 5.0 * (i // 5), heading_deg=20.0 * i)
              for i in range(10)]
    for i, b in enumerate(bodies):
        sim.autopilot(b, [(8.0 - 2.0 * i, 12.0), (-8.0 + 2.0 * i, -12.0)])
    for _ in range(240):
        sim.step()
        for b in bodies:
            _feed(h, sim, b)
    for b in bodies:
        h.update(repr(sorted(sim.metrics(b).items())).encode())
    sim.close()
    return h.hexdigest()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--path", choices=("numpy", "numba"), default="numpy")
    args = parser.parse_args()
    with jit.use(args.path == "numba"):
        print(f"sprint {sprint()}")
        print(f"crowd  {crowd()}")


if __name__ == "__main__":
    main()
