"""What a Simulation draws besides procedural legs: keyframe baseline creatures and whole imported rigs.

The keyframe baseline (:meth:`~SimulationAnimation.spawn_animated`, clips
baked from the procedural walk) and the skeleton of an imported glTF rig
(bone and skinning matrices, looking, layered clips, IK weights: drawing only,
posed by :mod:`ecs_loco.rig_pose`). Part of :class:`~ecs_loco.simulation.Simulation`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import esper
import numpy as np
import numpy.typing as npt

from ecs_loco.bake import bake_clip
from ecs_loco.components import KeyframeAnimation, Transform
from ecs_loco.core.clip import Clip
from ecs_loco.creatures import CreatureSpec
from ecs_loco.gltf.rig import RigAnimation
from ecs_loco.rig_pose import LIVING_PRIORITY, LivingBodies
from ecs_loco.setup import AnimatedCreature, _finite
from ecs_loco.sim_base import SimulationBase, _new_creature_id
from ecs_loco.systems.keyframe_playback import pose_at


class SimulationAnimation(SimulationBase):
    """The drawing calls of :class:`~ecs_loco.simulation.Simulation` (documented there)."""

    # ------------------------------------------------------------------ baseline

    def clip(self, creature: str | CreatureSpec, clip: str = "walk") -> Clip:
        """The keyframe clip for a creature: from its spec, or baked from the procedural walk."""
        spec = self._spec(creature)
        if clip in spec.clips:
            return spec.clips[clip]
        key = (spec.name, clip, self.tuning)
        if key not in self._clip_cache:
            self._clip_cache[key] = bake_clip(spec, clip, dt=self.dt, tuning=self.tuning)
        return self._clip_cache[key]

    def spawn_animated(
        self, creature: str | CreatureSpec, clip: str = "walk", x: float = 0.0, z: float = 0.0, heading_deg: float = 0.0
    ) -> int:
        """Add a keyframe-animated baseline creature playing ``clip``; returns its entity.

        Reference creatures get ``"walk"`` and ``"idle"`` clips baked from the
        procedural system on flat ground (once per Simulation). ValueError for
        an unknown clip or a place outside the terrain.
        """
        spec = self._spec(creature)
        if clip not in ("walk", "idle") and clip not in spec.clips:
            raise ValueError(f"unknown clip {clip!r} for {spec.name!r}; have: walk, idle, {', '.join(spec.clips)}")
        x, z, heading_deg = _finite("x", x), _finite("z", z), _finite("heading_deg", heading_deg)
        g, hit = self.terrain.ground_at(np.array([x]), np.array([z]))
        if not hit[0]:
            raise ValueError(f"spawn_animated at x={x}, z={z} is outside the terrain {self.terrain.footprint()}")
        c = self.clip(spec, clip)
        yaw = math.radians(heading_deg)
        anim = KeyframeAnimation(c, origin=(x, float(g[0]), z))
        pos, joints = pose_at(c, np.zeros(1), np.array([[x, float(g[0]), z]]), np.array([yaw]), self.terrain)
        anim.pose = joints[0]
        with self._active():
            e = esper.create_entity(anim, Transform(pos[0], yaw=yaw))
        cid = _new_creature_id()
        self._animated[cid] = AnimatedCreature(spec, e, c)
        self._record("spawn_animated", (creature, clip, x, z, heading_deg), result=cid)
        return cid

    def animated_pose(self, entity: int) -> dict[str, np.ndarray]:
        """World joints ``(L, J, 3)`` and root ``position`` of a baseline creature."""
        if isinstance(entity, bool) or not isinstance(entity, (int, np.integer)):
            raise TypeError(f"entity must be an id returned by spawn_animated, got {entity!r}")
        if int(entity) not in self._animated:
            raise ValueError(f"entity {entity!r} is not a live animated creature of this Simulation")
        e = self._animated[int(entity)].entity
        self._sync()
        with self._active():
            anim = esper.component_for_entity(e, KeyframeAnimation)
            T = esper.component_for_entity(e, Transform)
        return {"joints": np.array(anim.pose), "position": np.array(T.position), "time": anim.time}

    # ------------------------------------------------------------------ imported rigs: the whole skeleton

    def _living_bodies(self) -> LivingBodies:
        """The processor that poses imported rigs, installed on first use (see :mod:`ecs_loco.rig_pose`)."""
        living = self.__dict__.get("_living")
        if living is None:
            living = self._living = LivingBodies(self)
            with self._active():
                esper.add_processor(living, priority=LIVING_PRIORITY)
        return living

    def bone_matrices(self, creature: int) -> np.ndarray:
        """World matrices ``(J, 4, 4)`` of every joint of an imported creature's rig, after the last tick.

        ``creature``: an id from :meth:`spawn` of a spec from :func:`ecs_loco.load_gltf`
        (or from :meth:`spawn_animated` playing one of the file's own clips).
        Rows follow ``spec.rig.names`` (the file's joints, all skins merged);
        each is a joint's frame in the world (metres, +Y up, right-handed;
        column vectors, translation in the last column): the file's own joint
        axes and orientation, scaled to metres and placed where the creature is.
        Legs are their IK solution; the rest of the body is alive (bent along
        the path, looking, trailing and bobbing; :mod:`ecs_loco.rig_pose`,
        ``Tuning.living``), with any clip layered by :meth:`layer_clip`.
        Raises TypeError/ValueError for an id that is no live creature here,
        ValueError for a creature without a rig (the reference creatures).
        """
        return self._living_bodies().bone_matrices(self, creature)

    def skinning_matrices(self, creature: int) -> np.ndarray:
        """The ``(J, 4, 4)`` matrices a linear-blend skinning shader wants: ``bone_matrices @ rig.inverse_bind``.

        They take a vertex of ``spec.rig.meshes`` (the rig's bind pose, body
        frame, metres) to the world: ``world = sum_i w_i M[j_i] @ (v, 1)``
        over the vertex's four joints ``j_i`` and weights ``w_i``. Upload them
        transposed for a column-major API (OpenGL). Raises as :meth:`bone_matrices`.
        """
        return self.bone_matrices(creature) @ self.spec(creature).rig.inverse_bind

    def look_at(self, creature: int, point: npt.ArrayLike | None) -> None:
        """Make an imported creature's head look at a world ``point`` (x, y, z), or where it heads (None).

        The head eases toward it within ``Tuning.living``'s yaw and pitch limits
        (a rig with no head reaching past its front hips has nothing to turn).
        Drawing only: the creature walks as before. ValueError for a
        non-finite point or a creature without a rig.
        """
        self._living_bodies().look_at(self, creature, point)
        self._record("look_at", (int(creature), None if point is None else np.asarray(point, np.float64).copy()))

    def layer_clip(self, creature: int, clip: str | Clip | RigAnimation | None, bones: Iterable[str] | None = None,
                   weight: float = 1.0) -> None:
        """Play one of the file's clips on an imported creature's bones that are not procedural legs.

        ``clip``: a name in ``spec.clips`` (the Fox's ``"Survey"``), that
        :class:`~ecs_loco.core.clip.Clip`, a :class:`~ecs_loco.gltf.rig.RigAnimation`
        of the rig, or None to remove the layer. It loops from this tick; calling
        again with the same clip (to fade its weight) keeps its playback time.
        ``bones``: joint names it drives (default: every joint below the body
        bone that is not a leg; legs are handed over with :meth:`set_ik_weight`).
        ``weight`` in [0, 1] blends those bones' rotations from the living pose
        (0) to the clip's (1); bone lengths are the rig's. One layer per creature;
        a new call replaces it. Drawing only. TypeError/ValueError naming a bad
        argument (an unknown clip or bone, a leg or body bone in ``bones``).
        """
        bones = None if bones is None else list(bones)
        self._living_bodies().layer_clip(self, creature, clip, bones, weight)
        # A Clip is played by its name; a RigAnimation is logged as it is (a recording holding one replays in
        # memory, and its archive refuses it with TypeError).
        logged = clip.name if isinstance(clip, Clip) else clip
        self._record("layer_clip", (int(creature), logged, None if bones is None else tuple(bones), float(weight)))

    def set_ik_weight(self, creature: int, limb: int | str, weight: float, seconds: float = 0.0) -> None:
        """Blend an imported creature's drawn leg between its layered clip (0) and its IK pose (1, the default).

        ``limb``: a name or an index into :meth:`limbs`; the weight moves
        there linearly over ``seconds`` (0: at once), so a game hands a leg to
        an attack clip and takes it back smoothly. It blends each leg bone's
        rotation relative to its parent (lengths kept); without a layered clip
        the leg stays procedural. Drawing only: the leg keeps stepping underneath.
        ValueError/TypeError naming a bad argument.
        """
        self._living_bodies().set_ik_weight(self, creature, limb, weight, seconds)
        self._record("set_ik_weight", (int(creature), limb, float(weight), float(seconds)))

    def ik_weights(self, creature: int) -> np.ndarray:
        """The imported creature's current per-limb IK weights ``(L,)`` in :meth:`limbs` order."""
        return self._living_bodies().ik_weights(self, creature)

