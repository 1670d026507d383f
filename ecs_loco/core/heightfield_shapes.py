"""Generated height grids: level, inclined and rolling squares centred on the origin.

Each function checks its arguments (ValueError naming the argument and the
value) and returns ``(heights, size)``: an ``(n + 1, n + 1)`` float64 grid of
samples spanning ``[-size/2, size/2]`` on both axes (row ``i`` is ``z``,
column ``j`` is ``x``) and the validated side ``size`` in metres.
"""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np

from ecs_loco.core.ground_args import nonnegative, positive, real

__all__ = [
    "DEFAULT_CELLS_PER_SIDE",
    "MAX_DEFAULT_CELLS_PER_SIDE",
    "MAX_CELLS_PER_SIDE",
    "HILLS_SAMPLES_PER_WAVELENGTH",
    "HILLS_COMPONENTS",
    "flat_heights",
    "slope_heights",
    "hills_heights",
]

#: Default grid resolution of ``flat`` and ``slope``: ``size / 256`` per cell.
#: (Both surfaces are planes, which bilinear interpolation reproduces exactly,
#: so resolution only matters for whoever renders ``heights``.)
DEFAULT_CELLS_PER_SIDE = 256

#: ``hills`` uses ``min(size / 256, wavelength / HILLS_SAMPLES_PER_WAVELENGTH)``
#: by default, but never more than this many cells per side.
MAX_DEFAULT_CELLS_PER_SIDE = 1024

#: Hard limit for any generated square grid (an explicit ``cell_size`` that
#: would need more cells per side raises ``ValueError``).
MAX_CELLS_PER_SIDE = 4096

#: Default sampling density of ``hills``: cells per (nominal) wavelength.
HILLS_SAMPLES_PER_WAVELENGTH = 8

#: Number of random plane waves summed by ``hills``.
HILLS_COMPONENTS = 8


def _cells_per_side(size: float, cell_size: float) -> int:
    """Cells needed so that each is at most ``cell_size`` (tolerating rounding)."""
    ratio = size / cell_size
    nearest = round(ratio)
    n = nearest if abs(ratio - nearest) <= 1e-9 * max(1.0, ratio) else math.ceil(ratio)
    return max(1, int(n))


def _square_cells(size: float, cell_size: Any) -> int:
    if cell_size is None:
        return DEFAULT_CELLS_PER_SIDE
    cell = positive("cell_size", cell_size)
    n = _cells_per_side(size, cell)
    if n > MAX_CELLS_PER_SIDE:
        raise ValueError(
            f"cell_size {cell_size!r} needs {n} cells per side for size {size!r}; "
            f"the limit is {MAX_CELLS_PER_SIDE}"
        )
    return n


def _axis(size: float, n: int) -> np.ndarray:
    return np.linspace(-0.5 * size, 0.5 * size, n + 1)


def flat_heights(size: Any, height: Any = 0.0, cell_size: Any = None) -> tuple[np.ndarray, float]:
    """A level grid at ``height`` (m). Default ``cell_size`` is ``size / 256``;
    an explicit one is rounded down so a whole number of cells spans ``size``."""
    size_f = positive("size", size)
    y = real("height", height)
    n = _square_cells(size_f, cell_size)
    return np.full((n + 1, n + 1), y), size_f


def slope_heights(size: Any, angle_deg: Any, axis: str = "z", cell_size: Any = None) -> tuple[np.ndarray, float]:
    """A plane through the origin inclined by ``angle_deg`` (strictly between -90
    and 90; negative descends) rising along ``+axis`` (``"x"`` or ``"z"``)."""
    size_f = positive("size", size)
    try:
        ang = real("angle_deg", angle_deg)
    except ValueError:
        ang = None
    if ang is None or not -90.0 < ang < 90.0:
        raise ValueError(f"angle_deg must be a finite number in (-90, 90), got {angle_deg!r}")
    if not isinstance(axis, str) or axis not in ("x", "z"):
        raise ValueError(f"axis must be 'x' or 'z', got {axis!r}")
    n = _square_cells(size_f, cell_size)
    coord = _axis(size_f, n) * math.tan(math.radians(ang))
    heights = np.broadcast_to(coord[None, :] if axis == "x" else coord[:, None], (n + 1, n + 1))
    return np.array(heights), size_f


def hills_heights(
    size: Any, amplitude: Any, wavelength: Any, seed: Any = 0, cell_size: Any = None
) -> tuple[np.ndarray, float]:
    """Smooth rolling hills: a sum of ``HILLS_COMPONENTS`` random plane waves.

    Directions, phases and weights are random, wavelengths drawn from
    ``[0.6, 1.6] * wavelength`` (``numpy.random.default_rng(seed)``, so a seed
    always gives the same grid); the grid is scaled so that its largest
    ``|height|`` is exactly ``amplitude``. Default ``cell_size``:
    ``min(size / 256, wavelength / 8)``, but no finer than ``size / 1024``.
    """
    size_f = positive("size", size)
    amp = nonnegative("amplitude", amplitude)
    lam = positive("wavelength", wavelength)
    if (
        isinstance(seed, (bool, np.bool_))
        or not isinstance(seed, (numbers.Integral, np.integer))
        or int(seed) < 0
    ):
        raise ValueError(f"seed must be an int >= 0, got {seed!r}")
    if cell_size is None:
        cell = min(size_f / DEFAULT_CELLS_PER_SIDE, lam / HILLS_SAMPLES_PER_WAVELENGTH)
        n = min(_cells_per_side(size_f, cell), MAX_DEFAULT_CELLS_PER_SIDE)
    else:
        n = _square_cells(size_f, cell_size)

    rng = np.random.default_rng(int(seed))
    k = HILLS_COMPONENTS
    direction = rng.uniform(0.0, 2.0 * np.pi, k)
    wave = lam * rng.uniform(0.6, 1.6, k)
    phase = rng.uniform(0.0, 2.0 * np.pi, k)
    weight = rng.uniform(0.5, 1.0, k) * (wave / lam)  # longer waves a little taller
    kx = 2.0 * np.pi / wave * np.sin(direction)
    kz = 2.0 * np.pi / wave * np.cos(direction)

    axis = _axis(size_f, n)
    heights = np.zeros((n + 1, n + 1))
    for m in range(k):  # a handful of grid-wide passes, not a per-point loop
        heights += weight[m] * np.sin((kx[m] * axis)[None, :] + (kz[m] * axis + phase[m])[:, None])
    peak = float(np.max(np.abs(heights)))
    heights *= (amp / peak) if peak > 0.0 else 0.0
    return heights, size_f
