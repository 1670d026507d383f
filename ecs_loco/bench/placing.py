"""Where the bench's creatures stand: a grid over rolling hills (shared by the crowds and the demo-like scene)."""

from __future__ import annotations

import math

import numpy as np

from ecs_loco.core.terrain import Terrain

__all__ = ["SPACING", "placements"]

#: Metres between neighbours on the grid.
SPACING = 4.0


def placements(n: int, seed: int = 0) -> tuple[Terrain, list[tuple[float, float, float, float]]]:
    """Hills big enough for ``n`` creatures on a grid, and ``(x, z, heading_deg, turn)`` for each."""
    side = max(1, math.ceil(math.sqrt(n)))
    terrain = Terrain.hills(side * SPACING + 40.0, amplitude=1.0, wavelength=14.0, seed=seed)
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        i, j = divmod(k, side)
        out.append(((j - (side - 1) / 2) * SPACING, (i - (side - 1) / 2) * SPACING,
                    float(rng.uniform(0, 360)), float(rng.uniform(-0.3, 0.3))))
    return terrain, out
