"""Where a foot may stand: walkable ground that is not too steep.

Batch contract: ``x``, ``z`` broadcast; results have their shape.
"""

from __future__ import annotations

import numpy as np

#: Ground steeper than this is a face, not a foothold (degrees from level).
MAX_FOOTHOLD_SLOPE_DEG = 55.0
_MIN_NORMAL_Y = float(np.cos(np.radians(MAX_FOOTHOLD_SLOPE_DEG)))


def foothold(terrain, x, z) -> tuple[np.ndarray, np.ndarray]:
    """``(height, ok)``: walkable ground height at (x, z) and whether a foot may stand there.

    ``ok`` is False off the terrain and where the heightfield is steeper than
    :data:`MAX_FOOTHOLD_SLOPE_DEG` (walkable box tops and rock caps count as level).
    """
    y, hit, field, normal = terrain.ground_and_field(x, z)
    on_field = np.abs(y - field) < 1e-9
    steep = normal[..., 1] < _MIN_NORMAL_Y
    return y, hit & ~(on_field & steep)
