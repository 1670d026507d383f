"""Changing a walking creature from outside: the autopilot, removing a limb, teleporting and pushing.

Part of :class:`~ecs_loco.simulation.Simulation`; each call validates first
and changes nothing when it refuses.
"""

from __future__ import annotations

from typing import Any

import esper
import numpy as np
import numpy.typing as npt

from ecs_loco.components import Autopilot, Body, Limb, MovementIntent, Target, TipConstraint, Transform
from ecs_loco.core.reach import max_fraction_in_annulus
from ecs_loco.creatures import limb_index
from ecs_loco.setup import _finite
from ecs_loco.sim_base import SimulationBase
from ecs_loco.systems.autopilot import AutopilotSystem
from ecs_loco.systems.order import AUTOPILOT_PRIORITY


class SimulationInterventions(SimulationBase):
    """The autopilot and fault calls of :class:`~ecs_loco.simulation.Simulation` (documented there)."""

    def _ensure_autopilot(self) -> None:
        if self._autopilot is None:
            self._autopilot = AutopilotSystem(self.world)
            with self._active():
                esper.add_processor(self._autopilot, priority=AUTOPILOT_PRIORITY)

    def autopilot(
        self,
        body: int,
        waypoints: npt.ArrayLike,
        radius: float = 0.5,
        speed: float = 1.0,
        sprint: bool = False,
        give_up_seconds: float = 0.0,
        loop: bool = False,
    ) -> None:
        """Walk a creature along ``waypoints`` (``(N, 2)`` world x, z) by writing its intent each tick.

        See :class:`components.Autopilot` for the arguments. Replaces any path
        the creature had; :meth:`drive` calls are overridden until the path is
        done (then the intent is zero and yours again) or :meth:`clear_autopilot`.
        ValueError/TypeError naming the argument for bad input; nothing changes then.
        """
        made = self._creature(body)
        if not isinstance(sprint, (bool, np.bool_)):
            raise TypeError(f"sprint must be a bool, got {sprint!r}")
        if not isinstance(loop, (bool, np.bool_)):
            raise TypeError(f"loop must be a bool, got {loop!r}")
        comp = Autopilot(waypoints, radius=radius, speed=speed, sprint=sprint, give_up_seconds=give_up_seconds,
                         loop=loop)
        with self._active():
            esper.add_component(made.head, comp)
        self._ensure_autopilot()
        args = {"waypoints": np.array(comp.waypoints), "radius": radius, "speed": speed, "sprint": sprint,
                "give_up_seconds": give_up_seconds, "loop": loop}
        self._record("autopilot", (int(body),), args)

    def autopilot_state(self, body: int) -> dict[str, Any] | None:
        """``index``, ``count``, ``done``, ``skipped`` of a creature's path, or None without one."""
        made = self._creature(body)
        with self._active():
            ap = esper.try_component(made.head, Autopilot)
        if ap is None:
            return None
        return {"index": ap.index, "count": len(ap.waypoints), "done": ap.done, "skipped": ap.skipped}

    def clear_autopilot(self, body: int) -> None:
        """Take a creature off its path and stop it (intent zero). No-op without a path."""
        made = self._creature(body)
        with self._active():
            if esper.try_remove_component(made.head, Autopilot) is not None:
                intent = esper.component_for_entity(made.head, MovementIntent)
                intent.forward = intent.strafe = intent.turn = 0.0
                intent.sprint = False
        self._record("clear_autopilot", (int(body),))

    def remove_limb(self, body: int, limb: int | str) -> None:
        """Remove one limb of a creature at run time; it walks on with the rest.

        ``limb`` is a name (``"L2"``) or an index into :meth:`limbs`. Limbs
        whose opposite it was are paired with the nearest remaining limb on the
        other side, on the same body section when there is one, else on another
        section of the creature; its front and hind neighbours become neighbours
        of each other, so the rule that linked limbs are never in the air
        together keeps holding. ValueError for an unknown limb, when fewer than
        two limbs would remain, or when a limb would be left with no limb on the
        other side to pair with; nothing changes then.
        """
        made = self._creature(body)
        with self._active():
            objs = {e: esper.component_for_entity(e, Limb) for e in made.limbs}
        names = [objs[e].name for e in made.limbs]
        i = limb_index(names, limb)
        if len(names) <= 2:
            raise ValueError(f"limb {names[i]!r} cannot be removed: a creature keeps at least two limbs")
        gone = made.limbs[i]
        X = objs[gone]
        rest = [e for e in made.limbs if e != gone]
        # Pick every new opposite before changing anything, so a refusal leaves the creature as it was.
        repaired = {}
        for e in rest:
            Y = objs[e]
            if Y.opposite == gone:
                across = [c for c in rest if c != e and objs[c].side != Y.side]
                if not across:
                    raise ValueError(
                        f"limb {names[i]!r} cannot be removed: limb {Y.name!r} would have no limb on the "
                        f"other side to pair with"
                    )
                same_section = [c for c in across if objs[c].body == Y.body] or across
                repaired[e] = min(same_section, key=lambda c: float(np.linalg.norm(objs[c].root - Y.root)))
        for e in rest:
            Y = objs[e]
            if gone in Y.neighbours:
                bridged = tuple(n for n in X.neighbours if n != e and n not in Y.neighbours)
                Y.neighbours = tuple(n for n in Y.neighbours if n != gone) + bridged
        for e, opposite in repaired.items():
            objs[e].opposite = opposite
        with self._active():
            esper.delete_entity(gone, immediate=True)
        made.limbs = tuple(rest)
        self._metrics.update(int(body), made.bodies, made.limbs)
        self._record("remove_limb", (int(body), limb))

    def teleport(self, body: int, x: float | None = None, z: float | None = None, height: float = 0.0) -> None:
        """Move a whole creature (body sections and feet, rigidly) so its head is over (x, z), ``height`` m up.

        ``x``/``z`` default to where it is; ``height`` >= 0 lifts it above where
        it would stand: feet left in the air drop onto the ground and the body
        settles at its ride height (a creature spawned high). ValueError naming
        the argument for non-finite values or a place outside the terrain.
        """
        made = self._creature(body)
        self._sync()
        w = self.world
        brows = np.array([w.body_row[b] for b in made.bodies])
        lrows = np.array([w.limb_row[e] for e in made.limbs])
        T = w.body[Transform]
        head = T.position[brows[0]]
        x = float(head[0]) if x is None else _finite("x", x)
        z = float(head[2]) if z is None else _finite("z", z)
        height = _finite("height", height)
        if height < 0:
            raise ValueError(f"height must be >= 0, got {height!r}")
        d = np.array([x - head[0], 0.0, z - head[2]])
        moved = T.position[brows] + d
        _, inside = self.terrain.ground_at(moved[:, 0], moved[:, 2])
        if not np.all(inside):
            raise ValueError(f"teleport to x={x}, z={z} puts the creature outside the terrain {self.terrain.footprint()}")
        # The ground change under the head carries the whole creature, then the lift on top.
        g0 = self.terrain.height_at(head[0], head[2])
        g1 = self.terrain.height_at(x, z)
        d[1] = float(g1 - g0) + height
        self._shift(brows, lrows, d, feet=True)
        self._metrics.moved(int(body), lrows, d)
        self._record("teleport", (int(body),), {"x": x, "z": z, "height": height})

    def push(self, body: int, dx: float, dz: float) -> tuple[float, float]:
        """Shove a creature's body (all sections) by up to (dx, dz); its feet stay where they are.

        Planted feet hold: the shove goes only as far as no planted leg is
        stretched past its ``stretch_limit`` (or folded shut), so feet never
        slide and never reach where there is no ground; the legs then catch up
        as usual. Returns the (dx, dz) applied. ValueError for non-finite values.
        """
        made = self._creature(body)
        dx, dz = _finite("dx", dx), _finite("dz", dz)
        self._sync()
        w = self.world
        brows = np.array([w.body_row[b] for b in made.bodies])
        lrows = np.array([w.limb_row[e] for e in made.limbs])
        T, P = w.body[Transform], w.body[Body]
        d = np.array([dx, 0.0, dz])
        moved = T.position.copy()
        moved[brows] += d
        hips0, hips1 = w.poses.hips()[lrows], w.poses.hips(moved, T.rotation)[lrows]
        r_min, r_max = w.reach_band(P.stretch_limit[w.limb_body])
        t = float(np.min(max_fraction_in_annulus(hips0, hips1, w.anchors()[lrows], r_min[lrows], r_max[lrows])))
        self._shift(brows, np.zeros(0, np.int64), d * t, feet=False)
        self._record("push", (int(body), dx, dz))
        return dx * t, dz * t

    def _shift(self, brows: np.ndarray, lrows: np.ndarray, d: np.ndarray, feet: bool) -> None:
        w = self.world
        w.body[Transform].position[brows] += d
        w.com[brows] += d
        if feet and len(lrows):
            tc, tg, limb = w.limb[TipConstraint], w.limb[Target], w.limb[Limb]
            for col in (tc.position, tc.lift_off, tc.destination, tg.position, limb.root, limb.mid, limb.tip):
                col[lrows] += d
            w.joints[lrows] += d
            w.support_dirty = True  # Stepping drops feet left in the air

