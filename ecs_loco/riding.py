"""Riding moving surfaces: planted feet on a mesh that moved between ticks move with it, and so does the body.

A ground whose surfaces move (:class:`ecs_loco.MeshGround`: a platform, a
door) says which surface a point rests on and where a point fixed on a
surface is now: the optional members ``surface_under(points) -> (surface,
local)`` and ``surface_points(surface, local) -> points`` (see
:mod:`ecs_loco.core.ground`). After each tick :class:`Riding` remembers, for
every planted foot, the surface under it and the foot in that surface's
frame; before the next tick, a planted foot whose surface has moved is put
where its point on the surface is now (it stays still in the surface's frame:
no skate there), and each body is carried by the mean carry of its planted
feet (the share of them riding), so the legs keep their stance and the
creature keeps walking where it is driven. A body with feet on and off the
moving surface is carried only as far (all, a half, a quarter or none of
that mean) as takes none of its legs past its reach or into its fold: the
foot left behind stays in its hold, drawn where it is planted. A foot in the air aimed at a
foothold on a moving surface has that foothold carried the same way, so it
lands on the surface where the surface is now (not where it was at
lift-off, which a rising platform has since covered). A ground without the members is
never carried (a :class:`ecs_loco.Terrain` does not move).

A climber's foot (on the climb path, :mod:`ecs_loco.systems.climbing`) rests
on the face its foot stands on at any angle: it is found against that face's
normal, so feet planted on the wall of a moving mesh ride it too.

The body's heading is not turned with a turning surface; a creature on a
turntable walks on, its feet carried round, and re-aims its steps.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ecs_loco.components import TipConstraint, Transform

if TYPE_CHECKING:
    from ecs_loco.metrics import MetricsRecorder
    from ecs_loco.setup import SpawnedCreature
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["Riding"]


class Riding:
    """What each planted foot stood on after the last tick (see the module docstring)."""

    __slots__ = ("_rows", "_mesh", "_local", "_tips", "_air")

    def __init__(self) -> None:
        self._rows: np.ndarray | None = None
        self._mesh = self._local = self._tips = np.zeros(0)
        self._air: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None = None

    def forget(self) -> None:
        """Drop what was remembered (the creatures or the ground changed wholesale)."""
        self._rows = None
        self._air = None

    def state(self) -> dict[str, Any] | None:
        """What is remembered, as copies of plain arrays (for a save); None when nothing is.

        ``rows``, ``mesh`` ``(n,)`` int, ``local``, ``tips`` ``(n, 3)``: the
        planted feet and where each stood; ``air``: the same of feet in the air
        (``rows``, ``mesh``, ``local``, ``destination``), or None.
        """
        if self._rows is None:
            return None
        air = None
        if self._air is not None:
            a_rows, a_mesh, a_local, a_dest = self._air
            air = {"rows": a_rows.astype(np.int64), "mesh": a_mesh.astype(np.int64),
                   "local": np.array(a_local, np.float64).reshape(-1, 3),
                   "destination": np.array(a_dest, np.float64).reshape(-1, 3)}
        return {"rows": self._rows.astype(np.int64), "mesh": self._mesh.astype(np.int64),
                "local": np.array(self._local, np.float64).reshape(-1, 3),
                "tips": np.array(self._tips, np.float64).reshape(-1, 3), "air": air}

    def set_state(self, state: dict[str, Any] | None) -> None:
        """Remember what :meth:`state` gave (already checked; None forgets)."""
        if state is None:
            self.forget()
            return
        self._rows, self._mesh = state["rows"].copy(), state["mesh"].copy()
        self._local, self._tips = state["local"].copy(), state["tips"].copy()
        a = state["air"]
        self._air = None if a is None else (a["rows"].copy(), a["mesh"].copy(), a["local"].copy(),
                                            a["destination"].copy())

    def remember(self, w: LocomotionWorld, ground: Any) -> None:
        """After a tick of world ``w`` on ``ground``: the surface under each planted foot and the foot in its frame."""
        under = getattr(ground, "surface_under", None)
        if under is None or not w.L:
            self._rows = self._air = None
            return
        tc = w.limb[TipConstraint]
        st = getattr(w, "climb", None)
        climbing = st.climbing[w.limb_body] if st is not None and st.climbing.any() else None
        rows = np.flatnonzero(tc.planted)
        mesh, local = self._under(under, tc.position, rows, climbing, None if climbing is None else st.foot_normal)
        riding = mesh >= 0
        self._rows, self._mesh, self._local = rows[riding], mesh[riding], local[riding]
        self._tips = tc.position[self._rows].copy()
        air = np.flatnonzero(~tc.planted)
        mesh, local = self._under(under, tc.destination, air, climbing, None if climbing is None else st.dest_normal)
        riding = mesh >= 0
        air = air[riding]
        self._air = (air, mesh[riding], local[riding], tc.destination[air].copy())

    @staticmethod
    def _under(under: Any, points: np.ndarray, rows: np.ndarray, climbing: np.ndarray | None,
               normals: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """``under(points[rows])``; a climbing limb's point (``climbing`` ``(L,)``) found against the normal of
        the face it stands on (``normals`` ``(L, 3)``: on a wall or a ceiling, not straight down)."""
        mesh, local = under(points[rows])
        if climbing is None:
            return mesh, local
        k = np.flatnonzero(climbing[rows] & (mesh < 0))
        if k.size:
            mesh[k], local[k] = under(points[rows[k]], normals[rows[k]])
        return mesh, local

    def carry(self, w: LocomotionWorld, ground: Any, creatures: dict[int, SpawnedCreature],
              metrics: MetricsRecorder) -> None:
        """Before a tick: planted feet whose surface moved go with it; bodies follow their feet.

        ``creatures`` (id to entities) and ``metrics`` are the simulation's:
        the carry is told to the metrics so that it counts as neither skate
        nor progress.
        """
        points = getattr(ground, "surface_points", None)
        if self._rows is None or points is None:
            return
        self._carry_footholds(w, points)
        if not len(self._rows) or self._rows.max() >= w.L:
            return
        tc = w.limb[TipConstraint]
        rows = self._rows
        now = points(self._mesh, self._local)
        d = now - self._tips
        still = tc.planted[rows] & np.all(tc.position[rows] == self._tips, axis=1) & np.isfinite(d).all(axis=1)
        moved = still & np.any(d != 0.0, axis=1)
        if not moved.any():
            return
        rows, d = rows[moved], d[moved]
        tc.position[rows] += d
        planted = np.bincount(w.limb_body, weights=tc.planted.astype(float), minlength=w.B)
        b = w.limb_body[rows]
        carry = np.zeros((w.B, 3))
        np.add.at(carry, b, d)
        carry /= np.maximum(planted, 1.0)[:, None]
        limb_d = np.zeros((w.L, 3))
        limb_d[rows] = d
        carry *= self._carry_share(w, limb_d, carry)[:, None]
        w.body[Transform].position[:] += carry
        w.com += carry
        w.support_dirty = True
        for cid, made in creatures.items():
            lrows = np.array([w.limb_row[e] for e in made.limbs], np.int64)
            metrics.moved(cid, lrows, limb_d[lrows], carry[w.body_row[made.bodies[0]]])

    @staticmethod
    def _carry_share(w: LocomotionWorld, limb_d: np.ndarray, carry: np.ndarray) -> np.ndarray:
        """``(B,)`` the share (1, 1/2, 1/4 or 0) of each body's carry ``carry`` ``(B, 3)`` m to apply.

        ``limb_d`` ``(L, 3)`` m: how far each foot's anchor was carried (0
        where its surface did not move). A body with feet on the moving
        surface and feet off it is carried by their mean, which can pull a leg
        whose foot stays put past its reach (or fold it): the drawn foot would
        then leave its hold. The largest share that takes no leg past its
        reach (nor within its fold) further than the carry of the feet left it
        is applied; where none does, the share that overstretches least.
        """
        share = np.ones(w.B)
        if not np.any(carry):
            return share
        hips = w.poses.hips()
        after = w.anchors()
        before = np.linalg.norm(hips - (after - limb_d), axis=1)
        best = np.full(w.B, np.inf)
        for s in (1.0, 0.5, 0.25, 0.0):
            d1 = np.linalg.norm(hips + s * carry[w.limb_body] - after, axis=1)
            excess = (np.maximum(d1 - np.maximum(w.reach, before), 0.0)
                      + np.maximum(np.minimum(w.min_reach, before) - d1, 0.0))
            worst = np.zeros(w.B)
            np.maximum.at(worst, w.limb_body, excess)
            better = worst < best - 1e-12
            share[better], best[better] = s, worst[better]
        return share

    def _carry_footholds(self, w: LocomotionWorld, points: Any) -> None:
        """Feet still in the air toward the same foothold on a moving surface: the foothold moves with it."""
        if self._air is None or not len(self._air[0]) or self._air[0].max() >= w.L:
            return
        rows, mesh, local, dest = self._air
        tc = w.limb[TipConstraint]
        d = points(mesh, local) - dest
        keep = ~tc.planted[rows] & np.all(tc.destination[rows] == dest, axis=1) & np.isfinite(d).all(axis=1)
        tc.destination[rows[keep]] += d[keep]
