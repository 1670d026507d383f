"""How far a body may move before a planted leg is over-stretched.

A planted tip ``p`` must stay within ``radius`` of its hip while the hip moves
from ``h0`` to ``h1``. :func:`max_fraction_within` returns the largest ``t``
in [0, 1] such that ``|h0 + t·(h1 − h0) − p| <= radius`` (hip motion taken as
linear over one tick). A hip already outside the radius may move only inward:
``t = 1`` if the move brings it closer, else 0.
Batch contract: points ``(..., 3)``, ``radius`` ``(...)``; result ``(...)``.
"""

from __future__ import annotations

import numpy as np


def max_fraction_within(h0, h1, p, radius) -> np.ndarray:
    e = np.asarray(h0, np.float64) - p
    f = np.asarray(h1, np.float64) - h0
    a = (f * f).sum(-1)
    b = 2.0 * (e * f).sum(-1)
    c = (e * e).sum(-1) - np.asarray(radius, np.float64) ** 2
    disc = np.maximum(b * b - 4.0 * a * c, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t_exit = (-b + np.sqrt(disc)) / (2.0 * a)
    t_inside = np.where(a > 1e-18, np.clip(t_exit, 0.0, 1.0), 1.0)
    # End position already inside: the whole move is fine when the segment
    # never leaves the ball (convexity: both ends inside is enough).
    end_inside = (((e + f) ** 2).sum(-1) - np.asarray(radius, np.float64) ** 2) <= 0.0
    t_inside = np.where(end_inside, 1.0, t_inside)
    t_outside = np.where(b < 0.0, 1.0, 0.0)
    return np.where(c <= 0.0, t_inside, t_outside)
