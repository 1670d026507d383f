"""Hash of the demo's crowd walking the demo's mesh level, on either kernel path.

``python tests/mesh_crowd_hash.py [N] [TICKS] [numba|numpy ...]`` builds the
demo level (:func:`demo_game.level.build_level`, its ground a
:class:`ecs_loco.MeshGround`), puts ``N`` spiders on it (default 100, no twins,
no gallery, seed 3), steps ``TICKS`` ticks (default 150) and prints one
SHA-256 per kernel path over every tick's joints (n_limbs, n_joints, 3, world
frame), body positions (n_bodies, 3) and rotations (n_bodies, 4), and tip
positions, planted flags and destinations (n_limbs, ...). A change meant to
leave the mesh ground queries bit-identical must leave this hash unchanged on
both paths.
"""

from __future__ import annotations

import hashlib
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

import numpy as np  # noqa: E402

from ecs_loco.components import TipConstraint, Transform  # noqa: E402
from ecs_loco.core import jit  # noqa: E402


def crowd_hash(n: int = 100, ticks: int = 150, fast: bool = True, seed: int = 3) -> str:
    """SHA-256 hex digest of ``ticks`` ticks of ``n`` spiders on the demo's mesh level."""
    from demo_game.level import build_level
    from demo_game.world import DemoWorld

    with jit.use(fast):
        w = DemoWorld(build_level(), crowd=n, twins=False, gallery=False, seed=seed)
        h = hashlib.sha256()
        for _ in range(ticks):
            w.tick()
            W = w.sim.world
            tips = W.limb[TipConstraint]
            for a in (W.joints, W.body[Transform].position, W.body[Transform].rotation, tips.position,
                      tips.planted, tips.destination):
                h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def main(argv: list[str]) -> None:
    """Print ``path n ticks digest seconds`` for each kernel path asked for (both by default)."""
    n = int(argv[0]) if len(argv) > 0 else 100
    ticks = int(argv[1]) if len(argv) > 1 else 150
    for path in argv[2:] or ["numba", "numpy"]:
        t0 = time.perf_counter()
        digest = crowd_hash(n, ticks, fast=path == "numba")
        print(path, n, ticks, digest, f"{time.perf_counter() - t0:.1f}s", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
