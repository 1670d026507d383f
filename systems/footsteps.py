"""Footsteps: one ``"footstep"`` event a tick with every foot that touched down.

Runs after IK (priority 900), so the pose a game draws this frame is final and
every landed tip sits exactly on its foothold; before KeyframePlayback. On a
tick in which at least one foot landed (``LocomotionWorld.landed``), it calls
``esper.dispatch_event("footstep", batch)`` once with a :class:`FootstepBatch`
holding all of them; on a tick without landings it dispatches nothing. A game
listens with ``esper.set_handler("footstep", handler)`` (esper keeps a weak
reference: keep the handler alive) or, through the facade,
``Simulation.on_footstep``. Planted feet and feet in the air produce nothing.
Each landing carries the material name of the surface under it when the
ground names one (the ground's optional ``material_at``, see
:mod:`ecs_loco.core.ground`), so a game can play the right sound.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import esper
import numpy as np

from ecs_loco.components import Motion, TipConstraint
from ecs_loco.systems.base import LocomotionSystem

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

#: The esper event name the system dispatches.
EVENT = "footstep"


@dataclass(frozen=True, slots=True, eq=False)
class FootstepBatch:
    """Every foot that landed in one tick; row ``k`` of each array is one landing.

    ``limbs`` ``(n,)`` int64 limb entity ids; ``bodies`` ``(n,)`` int64 body
    entity ids (the section the limb hangs from); ``positions`` ``(n, 3)`` world
    metres, the tip on its foothold; ``speeds`` ``(n,)`` the body's ground speed
    in m/s (``Motion.velocity`` on the ground plane times this tick's
    ``speed_scale``: how fast it really moved); ``tick`` the world tick the
    landings belong to (``Simulation.tick`` right after that step);
    ``materials`` ``(n,)`` object array, the material name of the surface
    under each foot (None where the ground names none). The arrays are copies
    and read-only: keep them as long as you like.
    """

    limbs: np.ndarray
    bodies: np.ndarray
    positions: np.ndarray
    speeds: np.ndarray
    tick: int
    materials: np.ndarray

    def __len__(self) -> int:
        return len(self.limbs)


class Footsteps(LocomotionSystem):
    """Dispatches a :class:`FootstepBatch` of this tick's landings (see the module docstring)."""

    reads = ("LocomotionWorld.landed", "LocomotionWorld.tick", "TipConstraint.position", "Motion.velocity",
             "Motion.speed_scale")
    writes = ()

    def run(self, w: LocomotionWorld) -> None:
        landed = w.landed
        if w.L == 0 or len(landed) != w.L or not landed.any():
            return
        rows = np.flatnonzero(landed)
        b = w.limb_body[rows]
        M = w.body[Motion]
        speed = np.hypot(M.velocity[b, 0], M.velocity[b, 2]) * M.speed_scale[b]
        tips = w.limb[TipConstraint].position[rows]
        names = getattr(w.terrain, "material_at", None)  # optional: a ground may name no materials
        materials = np.full(len(rows), None, object) if names is None else np.asarray(names(tips), object)
        batch = FootstepBatch(
            limbs=_frozen(w.limb_entities[rows]),
            bodies=_frozen(w.body_entities[b]),
            positions=_frozen(tips),
            speeds=_frozen(speed),
            tick=int(w.tick),
            materials=_frozen(materials),
        )
        esper.dispatch_event(EVENT, batch)


def _frozen(a: np.ndarray) -> np.ndarray:
    out = np.array(a)
    out.setflags(write=False)
    return out
