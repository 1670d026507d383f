"""The climb path's state, kept per world across ticks and repacks (:mod:`ecs_loco.systems.climbing`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ecs_loco.components import Transform
from ecs_loco.core.mesh.ground import TriangleGround
from ecs_loco.systems.chain_path import ChainPaths

if TYPE_CHECKING:  # annotations only
    from ecs_loco.systems.resources import LocomotionWorld

__all__ = ["ClimbState", "climbable_table"]


class ClimbState:
    """The climb path's per-world state (``LocomotionWorld.climb``), kept across repacks by entity.

    ``climbing`` ``(B,)`` bool: the body is on the climb path; ``upright_s``
    ``(B,)`` s it has stood upright on level ground; per limb ``(L, 3)`` unit
    world normals of the face its foot stands on (``foot_normal``), of its
    step's lift-off and destination faces, and of its target's face
    (``target_normal``); ``target_ok`` ``(L,)`` bool: its target found a foothold.
    ``paths``: the way each climbing chain's head has gone, which its sections
    follow (:class:`ecs_loco.systems.chain_path.ChainPaths`).
    ``held``: the climbing rows and their state as the tick began (ClimbHold), or None.
    """

    def __init__(self) -> None:
        self.generation = -1
        self.bodies = np.zeros(0, np.int64)
        self.limbs = np.zeros(0, np.int64)
        self.climbing = np.zeros(0, bool)
        self.upright_s = np.zeros(0)
        self.foot_normal = np.zeros((0, 3))
        self.lift_normal = np.zeros((0, 3))
        self.dest_normal = np.zeros((0, 3))
        self.target_normal = np.zeros((0, 3))
        self.target_ok = np.zeros(0, bool)
        self.paths = ChainPaths()
        self.held: tuple | None = None
        self._tables: tuple | None = None

    #: The per-body and per-limb arrays a save keeps (see :meth:`state`).
    BODY_FIELDS = ("climbing", "upright_s")
    LIMB_FIELDS = ("foot_normal", "lift_normal", "dest_normal", "target_normal", "target_ok")

    def state(self) -> dict[str, np.ndarray]:
        """Copies of the state a save keeps: ``bodies`` and ``limbs`` ``(B,)``/``(L,)`` int64 entity ids, the
        arrays of :data:`BODY_FIELDS` and :data:`LIMB_FIELDS` in their order, and the chains' paths
        (:meth:`ChainPaths.state`, each array's name prefixed ``path_``; ``held`` is only ever set within a
        tick)."""
        out = {"bodies": self.bodies.astype(np.int64), "limbs": self.limbs.astype(np.int64)}
        for name in (*self.BODY_FIELDS, *self.LIMB_FIELDS):
            out[name] = getattr(self, name).copy()
        out.update({f"path_{k}": v for k, v in self.paths.state().items()})
        return out

    @classmethod
    def from_state(cls, state: dict[str, np.ndarray], entity: dict[int, int]) -> ClimbState:
        """The state :meth:`state` gave (already checked), its entity ids renamed by ``entity`` (old id -> new;
        an id it lacks is dropped). The next :meth:`fit` re-keys it to the world's rows."""
        out = cls()
        for group, names in (("bodies", cls.BODY_FIELDS), ("limbs", cls.LIMB_FIELDS)):
            ids = [int(e) for e in state[group]]
            keep = np.array([e in entity for e in ids], bool)
            setattr(out, group, np.array([entity[e] for e, k in zip(ids, keep) if k], np.int64))
            for name in names:
                setattr(out, name, np.array(state[name][keep], copy=True))
        if "path_heads" in state:  # a save from before chains kept their head's path has none
            out.paths = ChainPaths.from_state({k: state[f"path_{k}"] for k in ChainPaths.FIELDS}, entity)
        return out

    def tables(self, ground: TriangleGround) -> tuple[np.ndarray, np.ndarray]:
        """:func:`climbable_table` of ``ground``, remembered while its set of meshes stays (flags are fixed per mesh)."""
        ids = ground.mesh_ids
        if self._tables is None or self._tables[0] != ids:
            self._tables = (ids, climbable_table(ground))
        return self._tables[1]

    def fit(self, w: LocomotionWorld) -> None:
        """Re-key the arrays to the world's rows after a repack (new rows start off the climb path)."""
        if self.generation == w.generation:
            return
        ob = {int(e): i for i, e in enumerate(self.bodies)}
        ol = {int(e): i for i, e in enumerate(self.limbs)}
        bsrc = np.array([ob.get(int(e), -1) for e in w.body_entities], np.int64)
        lsrc = np.array([ol.get(int(e), -1) for e in w.limb_entities], np.int64)

        def take(old: np.ndarray, src: np.ndarray, default: np.ndarray) -> np.ndarray:
            out = np.array(default, copy=True)
            keep = src >= 0
            out[keep] = old[src[keep]]
            return out

        up = w.body[Transform].rotation[w.limb_body][:, :, 1] if w.L else np.zeros((0, 3))
        self.climbing = take(self.climbing, bsrc, np.zeros(w.B, bool))
        self.upright_s = take(self.upright_s, bsrc, np.zeros(w.B))
        self.foot_normal = take(self.foot_normal, lsrc, up)
        self.lift_normal = take(self.lift_normal, lsrc, up)
        self.dest_normal = take(self.dest_normal, lsrc, up)
        self.target_normal = take(self.target_normal, lsrc, up)
        self.target_ok = take(self.target_ok, lsrc, np.ones(w.L, bool))
        self.bodies, self.limbs = w.body_entities.copy(), w.limb_entities.copy()
        self.generation = w.generation


def climbable_table(ground: TriangleGround) -> tuple[np.ndarray, np.ndarray]:
    """``(climbable, walkable)`` read-only bool arrays indexed by mesh id (index -1, a miss, is False in both)."""
    ids = ground.mesh_ids
    n = (max(ids) + 2) if ids else 1
    climb, walk = np.zeros(n, bool), np.zeros(n, bool)
    for i in ids:
        walk[i] = not ground.untraversable(i)
        climb[i] = walk[i] and ground.climbable(i)
    climb.setflags(write=False)
    walk.setflags(write=False)
    return climb, walk
