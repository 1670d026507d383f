"""The climb path's first system of the tick: which bodies climb, and their state as the tick begins.

:class:`ClimbHold` runs first in the tick on a ground that can carry the
climb path (:func:`climbs_on`): it notes which bodies with ``Body.climb`` take
the path this tick (a climber starts it where a climbable face or edge lies
ahead, :func:`ecs_loco.systems.climb_ahead.way_ahead`; a chain of bodies as
one creature) and keeps the rows of their tables
(:data:`HELD_BODY_TABLES`, :data:`HELD_LIMB_TABLES`) as the tick began, so
that :class:`ecs_loco.systems.climbing.Climbing`, after the level-ground
systems have run over every body, puts them back and advances them by the
climb path. Both names are importable from :mod:`ecs_loco.systems.climbing` too.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Body, Motion, Target, TipConstraint, Transform
from ecs_loco.systems.base import LocomotionSystem
from ecs_loco.systems.climb_ahead import way_ahead
from ecs_loco.systems.climb_chain import chain_any
from ecs_loco.systems.climb_state import ClimbState
from ecs_loco.systems.walls import casts_rays

if TYPE_CHECKING:
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["ClimbHold", "HELD_BODY_TABLES", "HELD_LIMB_TABLES", "climbs_on"]

#: The tables whose rows of climbing bodies ClimbHold keeps and Climbing puts back.
HELD_BODY_TABLES = (Transform, Motion)
#: The tables whose rows of climbing bodies' limbs ClimbHold keeps and Climbing puts back.
HELD_LIMB_TABLES = (TipConstraint, Target)


def climbs_on(ground: object) -> bool:
    """Whether ``ground`` can carry the climb path: it answers ray and sphere casts and says which meshes are
    climbable (a ground of meshes, :class:`ecs_loco.MeshGround`; never a heightfield)."""
    return all(callable(getattr(ground, name, None)) for name in ("climbable", "untraversable")) \
        and casts_rays(ground) and callable(getattr(ground, "spherecast", None)) \
        and getattr(ground, "mesh_ids", None) is not None



class ClimbHold(LocomotionSystem):
    """First in the tick: which bodies take the climb path, and their state as the tick begins."""

    reads = (
        "Body.climb",
        "Body.ride_height",
        "Transform.position",
        "Transform.rotation",
        "Motion.velocity",
        "Transform.* (kept for Climbing)",
        "Motion.* (kept for Climbing)",
        "TipConstraint.* (kept for Climbing)",
        "Target.* (kept for Climbing)",
        "LocomotionWorld.com",
        "LocomotionWorld.climb",
        "LocomotionWorld.tuning.climb",
    )
    writes = ("LocomotionWorld.climb",)

    def run(self, w: LocomotionWorld) -> None:
        if not climbs_on(w.terrain):
            return
        if w.climb is None:
            w.climb = ClimbState()
        st = w.climb
        st.fit(w)
        st.held = None
        climber = w.body[Body].climb
        climb_ids, _ = st.tables(w.terrain)
        if not climber.any() or not climb_ids.any():
            st.climbing[:] = False
            return
        start = climber & ~st.climbing
        if start.any():
            rows = np.flatnonzero(start)
            st.climbing[rows] = way_ahead(w, rows, climb_ids)
            st.climbing = chain_any(w, st.climbing) & climber
            entered = rows[st.climbing[rows]]
            if entered.size:
                lrows = np.flatnonzero(np.isin(w.limb_body, entered))
                up = w.body[Transform].rotation[w.limb_body[lrows]][:, :, 1]
                for a in (st.foot_normal, st.lift_normal, st.dest_normal, st.target_normal):
                    a[lrows] = up
                st.target_ok[lrows] = True
                st.upright_s[entered] = 0.0
        st.climbing &= climber
        rows = np.flatnonzero(st.climbing)
        if rows.size == 0:
            return
        lrows = np.flatnonzero(st.climbing[w.limb_body])
        kept = [{k: v[rows].copy() for k, v in w.body[c].columns.items()} for c in HELD_BODY_TABLES]
        kept += [{k: v[lrows].copy() for k, v in w.limb[c].columns.items()} for c in HELD_LIMB_TABLES]
        st.held = (rows, lrows, kept, w.com[rows].copy())
