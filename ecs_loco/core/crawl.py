"""The crawl: a four-legged body's statically stable walk (numpy only, batched over bodies).

A crawl lifts one leg at a time in a fixed order, left hind, left fore, right
hind, right fore (the lateral-sequence creeping gait), so three feet always
carry the body. A hind leg's step lands forward beside the fore leg, which
puts the centre of mass behind the diagonal the fore leg's step then leaves;
between a fore leg's landing and the opposite hind leg's lift-off all four
feet are down while the centre of mass crosses the other diagonal. Each body's
turn is read from its feet, not from a stored clock (a snapshot restores it
with them): the leg after the one that moved last, which is the one in the air
or, with all four down, the one that landed last (a crawling leg's swing
progress keeps counting while it stands).
"""

from __future__ import annotations

import numpy as np

__all__ = ["CRAWL_ORDER", "crawl_admitted", "crawl_sequence", "lean_goal", "next_in_sequence"]

#: The order legs take their turns in (positions in the sequence arrays below); it names the order
#: :func:`crawl_sequence` builds, it does not set it.
CRAWL_ORDER = ("left hind", "left fore", "right hind", "right fore")


def crawl_sequence(rest_xz: np.ndarray) -> np.ndarray:
    """``(n, 4)`` int: the column of ``rest_xz`` that takes each turn of :data:`CRAWL_ORDER`.

    ``rest_xz`` ``(n, 4, 2)``: the four rest foot positions of each body in
    its own frame, ``(x, z)`` with +X to the body's left and +Z forward. The
    two feet farthest to +X are the left ones; of each side the one farther
    forward is the fore leg (ties go to the lower column, so any layout gets
    an order).
    """
    rest_xz = np.asarray(rest_xz, dtype=np.float64)
    if rest_xz.ndim != 3 or rest_xz.shape[1:] != (4, 2):
        raise ValueError(f"rest_xz must have shape (n, 4, 2), got {rest_xz.shape}")
    n = len(rest_xz)
    by_x = np.argsort(-rest_xz[..., 0], axis=1, kind="stable")
    rows = np.arange(n)[:, None]
    left, right = by_x[:, :2], by_x[:, 2:]

    def hind_fore(side):
        z = rest_xz[rows, side, 1]
        fore_first = z[:, 1] > z[:, 0]
        hind = np.where(fore_first, side[:, 0], side[:, 1])
        fore = np.where(fore_first, side[:, 1], side[:, 0])
        return hind, fore

    lh, lf = hind_fore(left)
    rh, rf = hind_fore(right)
    return np.stack([lh, lf, rh, rf], axis=1)


def crawl_admitted(turn: np.ndarray, strafe: np.ndarray, forward: np.ndarray, asked_speed: np.ndarray,
                   max_turn: float, max_speed: np.ndarray | None = None) -> np.ndarray:
    """``(n,)`` bool: quadrupeds whose intent admits the crawl.

    ``turn``, ``strafe``, ``forward`` ``(n,)``: the intent's axes; ``asked_speed``
    ``(n,)`` m/s the ground speed it asks. A body asked to turn harder than
    ``max_turn`` does not crawl (the crawl's stops would make the turn stutter;
    a steering correction is gentler), nor one asked to strafe as much as or
    more than to walk (sideways its sway would run along the body's short
    axis), nor one asked to stand (a crawl is a walk: standing, the feet settle
    as without it), nor one asked for more than ``max_speed`` ``(n,)`` m/s where
    given (the crawl is the slowest, most careful walk; faster, a quadruped
    walks a lateral-sequence walk or trots).
    """
    turning = np.abs(turn) > max_turn
    turning |= (np.abs(strafe) >= np.abs(forward)) | (asked_speed <= 0.0)
    if max_speed is not None:
        turning |= asked_speed > max_speed
    return ~turning


def next_in_sequence(planted: np.ndarray, progress: np.ndarray, lag: np.ndarray | None = None) -> np.ndarray:
    """``(n,)`` int in 0..3: the sequence position whose turn it is, for ``n`` crawling bodies.

    ``planted`` and ``progress`` are ``(n, 4)`` in sequence order; progress
    runs 0 to 1 over a swing and, for a standing leg, counts on in step
    durations since it landed. The leg that moved last is the one in the air
    (the later lifted if two are: less progress), else the standing leg with
    the least progress; the next is its successor in the order. A body whose
    legs have not stepped yet (all keys equal) starts with the leg of the
    largest ``lag`` ``(n, 4)`` (metres behind its target), if given.
    """
    air = ~np.asarray(planted, dtype=bool)
    # Legs in the air rank before every planted one (keys below -1), latest lifted first.
    progress = np.asarray(progress, dtype=np.float64)
    key = np.where(air, progress - 2.0, progress)
    # Ties (a body that has not stepped yet) count the last in the order as the last moved,
    # so the first turn is the left hind leg's; with ``lag`` given, the leg farthest behind
    # its target goes first instead.
    last = 3 - np.argmin(key[:, ::-1], axis=1)
    out = (last + 1) % 4
    if lag is not None:
        fresh = np.all(key == key[:, :1], axis=1)
        out = np.where(fresh, np.argmax(np.asarray(lag, dtype=np.float64), axis=1), out)
    return out


def lean_goal(tri: np.ndarray, point: np.ndarray, clear: np.ndarray) -> np.ndarray:
    """``(n, 2)`` the nearest point to ``point`` that triangle ``tri`` holds by ``clear`` metres.

    ``tri`` ``(n, 3, 2)`` ground-plane corners (either winding), ``point``
    ``(n, 2)``, ``clear`` ``(n,)`` metres. The points a triangle holds by a
    margin ``d`` form the triangle shrunk about its incentre by ``1 - d / r``
    (``r`` its inradius); the answer is the nearest point of that smaller
    triangle (``point`` itself when inside), or the incentre when ``d >= r``
    (nothing holds it by that much: the incentre comes closest). Moving there
    is the least sway that gives the margin, which for a wide, short body is
    mostly along it, not toward the centroid of the feet.
    """
    tri = np.asarray(tri, dtype=np.float64)
    point = np.asarray(point, dtype=np.float64)
    a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
    la = np.hypot(*(c - b).T)
    lb = np.hypot(*(a - c).T)
    lc = np.hypot(*(b - a).T)
    per = np.maximum(la + lb + lc, 1e-12)
    incentre = (a * la[:, None] + b * lb[:, None] + c * lc[:, None]) / per[:, None]
    area = 0.5 * np.abs((b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0])
    r = 2.0 * area / per
    k = np.clip(1.0 - np.asarray(clear, dtype=np.float64) / np.maximum(r, 1e-12), 0.0, 1.0)
    small = incentre[:, None, :] + (tri - incentre[:, None, :]) * k[:, None, None]
    # Inside the shrunk triangle (same side of all three edges): the point itself.
    nxt = np.roll(small, -1, axis=1)
    edge = nxt - small
    rel = point[:, None, :] - small
    cross = edge[..., 0] * rel[..., 1] - edge[..., 1] * rel[..., 0]
    inside = np.all(cross >= 0.0, axis=1) | np.all(cross <= 0.0, axis=1)
    # Else the nearest point of its three edges.
    t = np.clip((rel * edge).sum(-1) / np.maximum((edge * edge).sum(-1), 1e-24), 0.0, 1.0)
    near = small + edge * t[..., None]
    d2 = ((near - point[:, None, :]) ** 2).sum(-1)
    best = near[np.arange(len(point)), np.argmin(d2, axis=1)]
    return np.where(inside[:, None] & (k > 0.0)[:, None], point, best)
