"""The path a climbing chain's head has taken, which its following sections walk (:mod:`ecs_loco.systems.climb_chain`).

While a chain (bodies joined by ``Follow``) is on the climb path, each tick
its head's position and up are kept, a point every ``ClimbTuning.path_step``
ride heights of the head's way, with the arc length along that way, for
twice as far back as the chain is long (the sum of its spacings) and a step
size more.
A following section is then led to the point of that path its chain's
spacings behind the head, so round a thin edge (the end of a slab walked from
its underside onto its top) the sections go round the edge where the head
went instead of cutting across to their leaders through the slab.

A chain that takes the climb path, or comes back to it after a tick off it,
starts its path as the line through its bodies from its tail to its head
(where they stand, they are on the way the head came). The paths are kept by
the entity id of each chain's head, so they outlast repacks and go into saves
(:meth:`ChainPaths.state`).

Batch contract: ``rows`` ``(n,)`` are the climbing bodies' world rows (whole
chains), per-row arrays are ``(n, ...)`` in that order, world frame, metres.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["ChainPaths", "chain_offsets"]


def chain_offsets(w: LocomotionWorld) -> np.ndarray:
    """``(B,)`` m how far behind its chain's head each body should be along the head's path: the sum of the
    ``spacing`` of it and of every leader between it and the head (0 for a head or a lone body)."""
    out = np.zeros(w.B)
    for level in w.follow_levels:
        out[level] = out[w.leader[level]] + w.spacing[level]
    return out


class ChainPaths:
    """Per climbing chain, by its head's entity id: the head's recent way (see the module docstring).

    ``paths[e] = (points (K, 3) m, ups (K, 3) unit, arc (K,) m increasing)``,
    oldest first; ``ticks[e]`` the world tick the path was last extended on.
    """

    #: The arrays :meth:`state` gives, in order.
    FIELDS = ("heads", "ticks", "counts", "points", "ups", "arc")

    def __init__(self) -> None:
        self.paths: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self.ticks: dict[int, int] = {}

    def record(self, w: LocomotionWorld, rows: np.ndarray, p: np.ndarray, R: np.ndarray) -> None:
        """Extend the paths of the chains among ``rows`` by their heads at ``p`` ``(n, 3)`` with frames ``R``
        ``(n, 3, 3)`` (columns left, up, forward), as the tick begins; drop the paths of chains not among them."""
        heads = rows[(w.leader[rows] < 0) & np.isin(rows, w.chain_root[w.leader >= 0])]
        keep = {int(w.body_entities[h]) for h in heads}
        for e in [e for e in self.paths if e not in keep]:
            del self.paths[e], self.ticks[e]
        if heads.size == 0:
            return
        slot = np.full(w.B, -1, np.int64)
        slot[rows] = np.arange(rows.size)
        behind = chain_offsets(w)
        C, P = w.tuning.climb, w.body[Body]
        for h in heads:
            e, k = int(w.body_entities[h]), slot[h]
            step = C.path_step * float(P.ride_height[h])
            if self.ticks.get(e) != w.tick - 1:
                self.paths[e] = self._seed(w, h, slot, p, R, behind)
            else:
                pts, ups, arc = self.paths[e]
                gap = float(np.linalg.norm(p[k] - pts[-1]))
                if gap >= step:
                    pts = np.concatenate([pts, p[k][None]])
                    ups = np.concatenate([ups, R[k][:, 1][None]])
                    arc = np.concatenate([arc, [arc[-1] + gap]])
                # The way more than twice the chain's length behind the head is walked by nobody (a section
                # that lags so far follows its leader).
                members = np.flatnonzero(w.chain_root == h)
                far = arc[-1] - (2.0 * behind[members].max() + float(P.step_size[h]) + step)
                first = max(int(np.searchsorted(arc, far, side="right")) - 1, 0)
                self.paths[e] = (pts[first:], ups[first:], arc[first:])
            self.ticks[e] = int(w.tick)

    @staticmethod
    def _seed(w: LocomotionWorld, h: int, slot: np.ndarray, p: np.ndarray, R: np.ndarray, behind: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The line through head ``h``'s chain from its tail to it (bodies by how far behind they should be)."""
        members = np.flatnonzero((w.chain_root == h) & (slot >= 0))
        members = members[np.argsort(-behind[members], kind="stable")]
        k = slot[members]
        pts, ups = p[k].copy(), R[k][:, :, 1].copy()
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
        return pts, ups, arc

    def extended(self, w: LocomotionWorld, rows: np.ndarray, after: np.ndarray
                 ) -> dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """The paths of the chains among ``rows``, by their head's row, each ended by the head's position after
        this tick's move ``after`` ``(n, 3)`` (the head's up there is its path's last)."""
        out = {}
        for k in np.flatnonzero(w.leader[rows] < 0):
            path = self.paths.get(int(w.body_entities[rows[k]]))
            if path is None:
                continue
            pts, ups, arc = path
            last = float(np.linalg.norm(after[k] - pts[-1]))
            if last > 0.0:
                pts = np.concatenate([pts, after[k][None]])
                ups = np.concatenate([ups, ups[-1:]])
                arc = np.concatenate([arc, [arc[-1] + last]])
            out[int(rows[k])] = (pts, ups, arc)
        return out

    @staticmethod
    def project(path: tuple[np.ndarray, np.ndarray, np.ndarray], q: np.ndarray) -> np.ndarray:
        """``(m,)`` m the arc length along ``path`` of the point of it nearest each of ``q`` ``(m, 3)``."""
        pts, _, arc = path
        if arc.size == 1:
            return np.full(len(q), arc[0])
        a, seg = pts[:-1], np.diff(pts, axis=0)
        span2 = np.maximum(np.einsum("si,si->s", seg, seg), 1e-24)
        t = np.clip(np.einsum("msi,si->ms", q[:, None] - a[None], seg) / span2, 0.0, 1.0)
        near = a[None] + t[:, :, None] * seg[None]
        i = np.argmin(np.linalg.norm(q[:, None] - near, axis=2), axis=1)
        m = np.arange(len(q))
        return arc[i] + t[m, i] * (arc[i + 1] - arc[i])

    @staticmethod
    def sample(path: tuple[np.ndarray, np.ndarray, np.ndarray], s: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(point (m, 3), up (m, 3), tangent (m, 3))`` of ``path`` at arc lengths ``s`` ``(m,)`` (clipped to the
        path): the point, the head's up there (unit) and the path's direction of travel (unit; 0 on a path of
        one point)."""
        pts, ups, arc = path
        s = np.clip(s, arc[0], arc[-1])
        if arc.size == 1:
            return np.repeat(pts, len(s), 0), np.repeat(ups, len(s), 0), np.zeros((len(s), 3))
        i = np.clip(np.searchsorted(arc, s, side="right") - 1, 0, arc.size - 2)
        span = np.maximum(arc[i + 1] - arc[i], 1e-12)
        t = ((s - arc[i]) / span)[:, None]
        n = ups[i] + (ups[i + 1] - ups[i]) * t
        return (pts[i] + (pts[i + 1] - pts[i]) * t, n / np.maximum(np.linalg.norm(n, axis=1), 1e-12)[:, None],
                (pts[i + 1] - pts[i]) / span[:, None])

    # ------------------------------------------------------------------ saves

    def state(self) -> dict[str, np.ndarray]:
        """The paths as flat arrays: ``heads`` ``(C,)`` int64 head entity ids, ``ticks`` ``(C,)`` int64, ``counts``
        ``(C,)`` int64 points per path, and ``points``/``ups`` ``(K, 3)``, ``arc`` ``(K,)`` all paths' points in
        that order."""
        heads = sorted(self.paths)
        cat = (lambda i, shape: np.concatenate([self.paths[e][i] for e in heads]) if heads else np.zeros(shape))
        return {
            "heads": np.array(heads, np.int64),
            "ticks": np.array([self.ticks[e] for e in heads], np.int64),
            "counts": np.array([len(self.paths[e][2]) for e in heads], np.int64),
            "points": cat(0, (0, 3)), "ups": cat(1, (0, 3)), "arc": cat(2, (0,)),
        }

    @classmethod
    def from_state(cls, state: dict[str, np.ndarray], entity: dict[int, int]) -> ChainPaths:
        """The paths :meth:`state` gave (already checked), head ids renamed by ``entity`` (old -> new; a head it
        lacks is dropped)."""
        out = cls()
        ends = np.cumsum(state["counts"])
        for e, tick, stop, n in zip(state["heads"], state["ticks"], ends, state["counts"]):
            if int(e) not in entity:
                continue
            sl = slice(int(stop - n), int(stop))
            new = entity[int(e)]
            out.paths[new] = tuple(np.array(state[name][sl], np.float64, copy=True) for name in ("points", "ups", "arc"))
            out.ticks[new] = int(tick)
        return out
