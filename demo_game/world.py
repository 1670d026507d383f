"""Who lives in the level: the player's creature, keyframe twins, the gallery, a crowd (no GL).

:class:`DemoWorld` owns the :class:`ecs_loco.Simulation` and everything that
steers it between ticks:

- the *player*: one procedural creature driven by the keys, switched with 1-4;
- its keyframe *twin*: the same creature playing its baked clip beside it
  (``walk`` while the player walks, ``idle`` otherwise), put back beside the
  player when it has drifted away;
- the *gallery*: each reference creature walking a lane over the hills, with
  its keyframe twin in the next lane; both start over at the lane's end;
- the level's moving *platform* (when it has one), moved between ticks;
- a *crowd* of procedural spiders wandering the level (``--crowd N``), kept
  from walking through each other by the optional
  :class:`ecs_loco.systems.separation.Separation` system.

Twins (the player's and the gallery's) toggle together. The feature switches
(:mod:`demo_game.features`) hold for every procedural creature: a creature
spawned later (a new player, a gallery walker starting over) gets them too.
"""

from __future__ import annotations

import collections
import math

import esper
import numpy as np

from ecs_loco.components import MovementIntent, TipConstraint, Transform
from ecs_loco.systems.order import SEPARATION_PRIORITY
from ecs_loco.systems.separation import Separation
from demo_game import features as ft
from demo_game.dust import FootstepDust
from demo_game.instances import CreaturePlan, Pose, blend_poses
from demo_game.level import Level, crowd_spots
from ecs_loco import Simulation
from ecs_loco.creatures import REFERENCE_CREATURES

CREATURES = tuple(REFERENCE_CREATURES)  # keys 1-4 in this order

#: Run-time parameter steps: (name, step, lo, hi).
ADJUST = {
    "step_size_scale": (0.1, 0.3, 3.0),
    "step_height": (0.05, 0.0, 1.5),
    "body_weight": (0.25, 0.25, 10.0),
}
TWIN_DRIFT = 6.0
GALLERY_GAP = 4.0
#: Seconds of the player's footfalls kept for the footfall diagram.
FOOTFALL_SECONDS = 4.0


class DemoWorld:
    def __init__(self, level: Level, creature: str = "spider", crowd: int = 0, twins: bool = True,
                 gallery: bool = True, seed: int = 0, keyframe_clip: str | None = None,
                 spawn: tuple[float, float, float] | None = None, features: dict[str, bool] | None = None) -> None:
        """``keyframe_clip`` ("walk"/"idle") makes the player itself a keyframe creature playing
        that clip (for ``--bench``: it ignores driving and parameters); ``spawn`` (x, z,
        heading_deg) overrides the level's spawn point; ``features`` maps switch names of
        :data:`demo_game.features.SWITCHES` to bool (missing ones stay on)."""
        if creature not in CREATURES:
            raise ValueError(f"creature must be one of {', '.join(CREATURES)}, got {creature!r}")
        if isinstance(crowd, bool) or not isinstance(crowd, int) or crowd < 0:
            raise ValueError(f"crowd must be a whole number >= 0, got {crowd!r}")
        self.features = ft.default_state()
        for k, v in (features or {}).items():
            if k not in self.features:
                raise ValueError(f"features: unknown switch {k!r}; known: {', '.join(ft.SWITCHES)}")
            if not isinstance(v, (bool, np.bool_)):
                raise TypeError(f"features[{k!r}] must be a bool, got {v!r}")
            self.features[k] = bool(v)
        #: Footstep dust puffs, captured after every tick while ``dust_on``.
        self.dust = FootstepDust()
        self.dust_on = True
        self.level = level
        self.sim = Simulation(level.terrain, seed=seed, record_metrics=False)
        self.twins_on = twins and keyframe_clip is None
        self.keyframe_clip = keyframe_clip
        self.player: int | None = None
        self.player_name = creature
        self.twin: int | None = None
        self.twin_clip = ""
        self.adjusted = {"step_size_scale": 1.0}
        self.gallery: list[dict] = []
        self.crowd: list[int] = []
        self._plan: CreaturePlan | None = None
        self._crowd_rows = np.zeros(0, np.int64)
        self._crowd_phase = np.zeros(0)
        self._crowd_gen = -1
        #: The drawn state after the last tick but one and after the last tick (see :meth:`pose_at`).
        self._poses: list[Pose] = []
        self._blended: tuple | None = None
        #: The player's feet planted (``(F,)`` bool) after each of the last ticks, oldest first.
        self.footfalls: collections.deque = collections.deque(maxlen=max(1, round(FOOTFALL_SECONDS / self.sim.dt)))
        self._footfall_of: int | None = None
        x, z = level.spawn
        heading = level.spawn_heading_deg
        if spawn is not None:
            x, z, heading = spawn
        if keyframe_clip is not None:
            self.player = self.sim.spawn_animated(creature, clip=keyframe_clip, x=x, z=z, heading_deg=heading)
        elif crowd:
            with self.sim.esper_world():  # bodies of a crowd keep apart, bending the intent before Movement
                esper.add_processor(Separation(self.sim.world), priority=SEPARATION_PRIORITY)
            spots = crowd_spots(level, crowd, seed=seed)
            rng = np.random.default_rng(seed)
            for (cx, cz), h in zip(spots, rng.uniform(0, 360, len(spots))):
                b = self.sim.spawn("spider", x=float(cx), z=float(cz), heading_deg=float(h))
                self.sim.drive(b, forward=1.0)
                self._apply_features(b)
                self.crowd.append(b)
            self._crowd_phase = rng.uniform(0, 2 * math.pi, len(self.crowd))
            self.player = self.crowd[0]
            self.player_name = "spider"
            self.crowd = self.crowd[1:]
            self._crowd_phase = self._crowd_phase[1:]
        else:
            self.spawn_player(creature, x, z, heading)
        if gallery:
            for name, (x0, lz, x1) in zip(CREATURES, level.lanes):
                self.gallery.append({"name": name, "lane": (x0, lz, x1), "proc": None, "twin": None})
                self._restart_gallery(self.gallery[-1], proc=True, twin=twins)

    # ------------------------------------------------------------------ spawning

    def spawn_player(self, name: str, x: float, z: float, heading_deg: float) -> None:
        """Replace the player's creature with ``name`` at (x, z); falls back to the level's spawn
        point when that place is not valid ground."""
        if self.keyframe_clip is not None:
            return
        if name not in CREATURES:
            raise ValueError(f"creature must be one of {', '.join(CREATURES)}, got {name!r}")
        if self.player is not None:
            self.sim.despawn(self.player)
            self.player = None
        try:
            self.player = self.sim.spawn(name, x=x, z=z, heading_deg=heading_deg)
        except ValueError:
            sx, sz = self.level.spawn
            self.player = self.sim.spawn(name, x=sx, z=sz, heading_deg=heading_deg)
        self._apply_features(self.player)
        self.player_name = name
        self.adjusted = {"step_size_scale": 1.0}
        self._drop_twin()
        if self.twins_on:
            self._place_twin("idle")

    def _twin_spot(self) -> tuple[float, float, float]:
        pos, yaw = self.player_pose()
        side = 2.2 * max(p.radii[0] for p in self.sim.spec(self.player).parts) + 2.0
        left = np.array([math.cos(yaw), 0.0, -math.sin(yaw)])  # body +X in world
        p = pos + side * left
        return float(p[0]), float(p[2]), math.degrees(yaw)

    def _place_twin(self, clip: str) -> None:
        self._drop_twin()
        x, z, h = self._twin_spot()
        try:
            self.twin = self.sim.spawn_animated(self.player_name, clip=clip, x=x, z=z, heading_deg=h)
            self.twin_clip = clip
        except ValueError:  # beside the player is off the level
            self.twin = None

    def _drop_twin(self) -> None:
        if self.twin is not None:
            self.sim.despawn(self.twin)
            self.twin = None

    def _restart_gallery(self, g: dict, proc: bool, twin: bool) -> None:
        x0, lz, _x1 = g["lane"]
        if proc:
            if g["proc"] is not None:
                self.sim.despawn(g["proc"])
            g["proc"] = self.sim.spawn(g["name"], x=x0, z=lz, heading_deg=90.0)
            self.sim.drive(g["proc"], forward=1.0)
            self._apply_features(g["proc"])
        if twin:
            if g["twin"] is not None:
                self.sim.despawn(g["twin"])
            g["twin"] = self.sim.spawn_animated(g["name"], clip="walk", x=x0, z=lz + GALLERY_GAP, heading_deg=90.0)

    def set_twins(self, on: bool) -> None:
        """Show or hide every keyframe twin."""
        if self.keyframe_clip is not None:
            return
        self.twins_on = bool(on)
        for g in self.gallery:
            if g["twin"] is not None:
                self.sim.despawn(g["twin"])
                g["twin"] = None
            if on:
                self._restart_gallery(g, proc=False, twin=True)
        self._drop_twin()
        if on:
            self._place_twin("idle")

    # ------------------------------------------------------------------ feature switches

    def _apply_features(self, creature: int) -> None:
        if self.features != ft.default_state():  # a fresh creature has the defaults already
            self.sim.set_params(creature, **self.features)

    def set_feature(self, switch: str, on: bool) -> None:
        """Set one feature switch (a Body field: ``stable_lift``, ...) on every procedural creature.

        One ``Simulation.set_params`` per creature: about 5 ms for a crowd of
        100, once per key press, and it keeps the switch validated and recorded.
        """
        if switch not in self.features:
            raise ValueError(f"switch must be one of {', '.join(ft.SWITCHES)}, got {switch!r}")
        self.features[switch] = bool(on)
        if self.keyframe_clip is not None:
            return
        for c in self.sim.creatures():
            self.sim.set_params(c, **{switch: bool(on)})

    def toggle_feature(self, switch: str) -> bool:
        """Flip one switch on every procedural creature; returns its new state."""
        if switch not in self.features:
            raise ValueError(f"switch must be one of {', '.join(ft.SWITCHES)}, got {switch!r}")
        self.set_feature(switch, not self.features[switch])
        return self.features[switch]

    def set_dust(self, on: bool) -> None:
        """Footstep dust puffs on or off (off clears the live ones)."""
        self.dust_on = bool(on)
        if not self.dust_on:
            self.dust.clear()

    # ------------------------------------------------------------------ control

    def player_pose(self) -> tuple[np.ndarray, float]:
        """Player body position (3,) and yaw (rad)."""
        w = self.sim.world
        self.sim.sync()
        if self.keyframe_clip is not None:
            r = int(self.sim.animated_rows([self.player])[0])
            T = w.animated[Transform]
        else:
            r = int(self.sim.body_rows([self.player])[0])
            T = w.body[Transform]
        return T.position[r].copy(), float(T.yaw[r])

    def player_params(self) -> dict[str, float] | None:
        """The player's live parameters (None for a keyframe player)."""
        return None if self.keyframe_clip is not None else self.sim.params(self.player)

    def drive(self, forward: float, strafe: float, turn: float, sprint: bool) -> None:
        if self.keyframe_clip is None:
            self.sim.drive(self.player, forward=forward, strafe=strafe, turn=turn, sprint=sprint)

    def adjust(self, name: str, steps: int) -> float:
        """Change a player parameter by ``steps`` increments (clamped); returns the new value."""
        if self.keyframe_clip is not None:
            return float("nan")
        step, lo, hi = ADJUST[name]
        if name == "step_size_scale":
            current = self.adjusted["step_size_scale"]
        else:
            current = self.sim.params(self.player)[name]
        value = float(min(hi, max(lo, round(current + steps * step, 4))))
        self.sim.set_params(self.player, **{name: value})
        if name == "step_size_scale":
            self.adjusted[name] = value
        return value

    def tick(self) -> None:
        """One fixed tick: steer the crowd, step the simulation, look after twins and the gallery."""
        w = self.sim.world
        if self.crowd:
            self.sim.sync()
            if self._crowd_gen != w.generation:
                self._crowd_rows = self.sim.body_rows(self.crowd)
                self._crowd_gen = w.generation
            t = self.sim.time
            w.body[MovementIntent].turn[self._crowd_rows] = 0.45 * np.sin(0.3 * t + self._crowd_phase)
        self._move_platform(self.sim.time + self.sim.dt)
        self.sim.step(1)
        if self.dust_on:
            self.dust.advance(self.sim.dt)
            self.dust.capture(w)
        if self.sim.tick % 15 == 0:
            self._upkeep()
        self._poses = [*self._poses[-1:], self.plan().snapshot(w)]
        self._record_footfalls()

    def player_limb_rows(self) -> np.ndarray:
        """The limb rows of the player's creature (every section of it), ascending; empty for a keyframe player."""
        if self.keyframe_clip is not None or self.player is None:
            return np.zeros(0, np.int64)
        w = self.sim.world
        self.sim.sync()
        root = w.chain_root[int(self.sim.body_rows([self.player])[0])]
        return np.nonzero(w.chain_root[w.limb_body] == root)[0]

    def foot_names(self) -> list[str]:
        """The player's feet in :meth:`player_limb_rows` order, named by its spec's limbs where they match."""
        rows = self.player_limb_rows()
        names = [limb.name for limb in self.sim.spec(self.player).limbs] if len(rows) else []
        return names if len(names) == len(rows) else [f"leg {i}" for i in range(len(rows))]

    def _record_footfalls(self) -> None:
        rows = self.player_limb_rows()
        if self._footfall_of != self.player or (self.footfalls and len(self.footfalls[-1]) != len(rows)):
            self.footfalls.clear()
            self._footfall_of = self.player
        if len(rows):
            self.footfalls.append(self.sim.world.limb[TipConstraint].planted[rows].copy())

    def footfall_history(self) -> np.ndarray:
        """``(T, F)`` bool: the player's feet planted over the last :data:`FOOTFALL_SECONDS`, oldest first,
        padded at the start with swings (False) while fewer ticks have run."""
        T = self.footfalls.maxlen
        F = len(self.footfalls[-1]) if self.footfalls else len(self.player_limb_rows())
        out = np.zeros((T, F), bool)
        if self.footfalls:
            out[T - len(self.footfalls):] = np.array(self.footfalls, bool)
        return out

    def _move_platform(self, t: float) -> None:
        fs = self.level.features
        if fs is not None and fs.platform is not None:
            self.sim.terrain.set_transform(fs.named("platform").mesh_id, fs.platform.matrix(t))

    def platform_matrix(self, t: float) -> np.ndarray | None:
        """The moving platform's transform ``(4, 4)`` a fraction ``t`` in [0, 1] of a tick after the last tick
        but one, as :meth:`pose_at` blends the creatures (None for a level without one)."""
        fs = self.level.features
        if fs is None or fs.platform is None:
            return None
        return fs.platform.matrix(self.sim.time - (1.0 - float(t)) * self.sim.dt)

    def _upkeep(self) -> None:
        """A few times a second: restart gallery walkers at their lane's end, keep the twin beside the player."""
        w = self.sim.world
        self.sim.sync()
        for g in self.gallery:
            x1 = g["lane"][2]
            if g["proc"] is not None and w.body[Transform].position[self.sim.body_rows([g["proc"]])[0], 0] > x1:
                self._restart_gallery(g, proc=True, twin=False)
            if g["twin"] is not None:
                self.sim.sync()
                row = int(self.sim.animated_rows([g["twin"]])[0])
                if w.animated[Transform].position[row, 0] > x1:
                    self._restart_gallery(g, proc=False, twin=True)
        if self.twins_on and self.player is not None and self.keyframe_clip is None:
            moving = abs(float(w.body[MovementIntent].forward[self.sim.body_rows([self.player])[0]])) > 0.1
            want = "walk" if moving else "idle"
            drift = np.inf
            if self.twin is not None:
                self.sim.sync()
                row = int(self.sim.animated_rows([self.twin])[0])
                x, z, _ = self._twin_spot()
                p = w.animated[Transform].position[row]
                drift = math.hypot(p[0] - x, p[2] - z)
            if want != self.twin_clip or drift > TWIN_DRIFT:
                self._place_twin(want)

    # ------------------------------------------------------------------ drawing

    def plan(self) -> CreaturePlan:
        """The render plan, rebuilt when the world repacked."""
        self.sim.sync()
        w = self.sim.world
        if self._plan is None or self._plan.generation != w.generation:
            self._plan = CreaturePlan(w, lambda e: self.sim.spec(self.sim.creature_of(e)))
        return self._plan

    def pose_at(self, t: float) -> Pose:
        """The creatures' pose a fraction ``t`` in [0, 1] of a tick after the last tick but one (1: the last tick).

        Blended by rotations (:func:`demo_game.instances.blend_poses`). When the
        world repacked since (a creature spawned, a twin placed), or before two
        ticks have run, it is the world as it is now. Remembered for the last ``t``.
        """
        plan = self.plan()
        w = self.sim.world
        key = (self.sim.tick, w.generation, float(t), id(self._poses[-1]) if self._poses else None)
        if self._blended is not None and self._blended[0] == key:
            return self._blended[1]
        if len(self._poses) == 2 and self._poses[-1].generation == w.generation:
            pose = blend_poses(self._poses[0], self._poses[1], float(t))
        else:
            pose = plan.snapshot(w)
        self._blended = (key, pose)
        return pose

    def drawn_player_position(self, t: float) -> np.ndarray:
        """The player's body position ``(3,)`` as :meth:`pose_at` draws it (the live one for a keyframe player)."""
        if self.keyframe_clip is not None or self.player is None:
            return self.player_pose()[0]
        pose = self.pose_at(t)
        return pose.frame_position[int(self.sim.body_rows([self.player])[0])].copy()

    def drawn_player_rotation(self, t: float) -> np.ndarray | None:
        """The player's body-to-world rotation ``(3, 3)`` (columns left, up, forward) as :meth:`pose_at` draws
        it; None for a keyframe player."""
        if self.keyframe_clip is not None or self.player is None:
            return None
        pose = self.pose_at(t)
        return pose.body_rotation[int(self.sim.body_rows([self.player])[0])].copy()

    def counts(self) -> tuple[int, int]:
        """(procedural creatures, keyframe creatures)."""
        self.sim.sync()
        return len(self.sim.creatures()), len(self.sim.world.animated_entities)
