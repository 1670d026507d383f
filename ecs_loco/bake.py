"""Bake a creature's procedural walk (or stance) into a looping keyframe clip.

The creature walks forward on flat ground in a private esper world with the
locomotion systems installed (what a :class:`~ecs_loco.Simulation` runs); after
a warm-up its pose is recorded in the root frame (the head's yaw frame) every
tick. The loop length is the lag at which the pose best repeats itself; the
small residual at the seam is spread linearly over the cycle so the clip
loops without a pop. The result is what an animator's prepackaged walk would
be: right on flat ground, blind to terrain.
"""

from __future__ import annotations

import itertools

import esper
import numpy as np

from ecs_loco.components import MovementIntent, Transform
from ecs_loco.core.clip import Clip
from ecs_loco.core.frames import to_body_yaw, yaw_rotation
from ecs_loco.core.terrain import Terrain
from ecs_loco.creatures import CreatureSpec
from ecs_loco.setup import SpawnedCreature, spawn_creature
from ecs_loco.systems.order import install
from ecs_loco.systems.resources import LocomotionWorld
from ecs_loco.systems.tuning import Tuning

__all__ = ["MIN_LOOP_S", "RECORD_S", "WARMUP_S", "bake_clip"]

#: Seconds walked (or stood, for ``"idle"``: 0.5 s) before recording starts.
WARMUP_S = 3.0
#: Seconds of walk recorded (the idle records 1 s); the loop is found inside it.
RECORD_S = 6.0
#: Shortest loop (s) the walk's cycle may be.
MIN_LOOP_S = 0.3

_worlds = itertools.count()


def bake_clip(spec: CreatureSpec, clip: str = "walk", dt: float = 1.0 / 60.0, tuning: Tuning | None = None) -> Clip:
    """Record ``clip`` (``"walk"`` or ``"idle"``) for ``spec`` at tick ``dt`` (s) with ``tuning`` (default ``Tuning()``).

    Raises TypeError for a spec that is not a CreatureSpec, ValueError for other
    clip names and for a spec that does not validate.
    """
    if clip not in ("walk", "idle"):
        raise ValueError(f"can bake 'walk' or 'idle', got {clip!r}")
    if not isinstance(spec, CreatureSpec):
        raise TypeError(f"spec must be a CreatureSpec, got {type(spec).__name__}")
    spec = spec.validated()
    span = 4.0 * (WARMUP_S + RECORD_S) * float(spec.params.get("movement_speed", 3.0)) + 40.0
    name = f"ecs_loco.bake.{next(_worlds)}"
    previous = esper.current_world
    esper.switch_world(name)
    try:
        world = LocomotionWorld(Terrain.flat(span), dt=dt, seed=0, tuning=tuning)
        install(world)
        made = spawn_creature(spec, world.terrain, 0.0, -span / 2 + 10.0 if clip == "walk" else 0.0, 0.0,
                              rng=world.rng)
        if clip == "walk":
            esper.component_for_entity(made.head, MovementIntent).forward = 1.0
        for _ in range(round((WARMUP_S if clip == "walk" else 0.5) / world.dt)):
            esper.process()
        frames = []
        n = int(round((RECORD_S if clip == "walk" else 1.0) / dt))
        for _ in range(n + 1):
            world.sync()
            frames.append(_frame(world, made))
            esper.process()
    finally:
        esper.switch_world(previous)
        esper.delete_world(name)
    joints = np.stack([f[0] for f in frames])
    root = np.stack([f[1] for f in frames])
    sec_pos = np.stack([f[2] for f in frames])
    sec_yaw = np.stack([f[3] for f in frames])
    sec_rot = np.stack([f[4] for f in frames])
    root -= root[0] * [1.0, 0.0, 1.0]

    if clip == "walk":
        k = _loop_length(joints, dt)
        joints, root, sec_pos, sec_yaw = joints[: k + 1], root[: k + 1], sec_pos[: k + 1], sec_yaw[: k + 1]
        sec_rot = sec_rot[: k + 1].copy()
        sec_rot[-1] = sec_rot[0]  # the loop closes on the first frame's body attitude
        # Spread the seam residual over the cycle so frame k equals frame 0 exactly.
        ramp = np.linspace(0.0, 1.0, k + 1)
        joints = joints + (joints[0] - joints[-1])[None] * ramp[:, None, None, None]
        sec_pos = sec_pos + (sec_pos[0] - sec_pos[-1])[None] * ramp[:, None, None]
        sec_yaw = sec_yaw + (sec_yaw[0] - sec_yaw[-1])[None] * ramp[:, None]
        root[:, 1] += (root[0, 1] - root[-1, 1]) * ramp
    times = np.arange(len(joints)) * dt
    return Clip(clip, times, joints, root, sec_pos, sec_yaw, loop=True, section_rotation=sec_rot)


def _frame(w: LocomotionWorld, made: SpawnedCreature):
    """The creature's pose in its head's yaw frame: joints ``(L, J, 3)``, root, sections, their yaw and rotation."""
    rows = np.array([w.limb_row[e] for e in made.limbs])
    brows = np.array([w.body_row[b] for b in made.bodies])
    T = w.body[Transform]
    origin = T.position[brows[0]].copy()
    rotation = T.rotation[brows[0]]
    yaw = float(np.arctan2(rotation[0, 2], rotation[2, 2]))
    chains = [w.joints[r, : w.joint_count[r]] for r in rows]
    jmax = max(len(j) for j in chains)
    joints = np.stack([np.concatenate([j, np.repeat(j[-1:], jmax - len(j), 0)]) for j in chains])
    local = to_body_yaw(yaw, joints - origin)
    sec = to_body_yaw(yaw, T.position[brows] - origin)
    sec_rot = T.rotation[brows]
    sec_yaw = np.arctan2(sec_rot[:, 0, 2], sec_rot[:, 2, 2]) - yaw
    ground = w.terrain.height_at(np.array([origin[0]]), np.array([origin[2]]))[0]
    root = np.array([origin[0], origin[1] - ground, origin[2]])
    return local, root, sec, sec_yaw, yaw_rotation(yaw).T @ sec_rot


def _loop_length(joints: np.ndarray, dt: float) -> int:
    """Frames in one cycle: the lag where the pose repeats best (the shortest near-best one)."""
    n = len(joints)
    flat = joints.reshape(n, -1)
    lo = max(2, int(MIN_LOOP_S / dt))
    hi = n // 2
    window = n - hi
    err = np.array([np.abs(flat[:window] - flat[k : k + window]).mean() for k in range(lo, hi)])
    best = err.min()
    k = lo + int(np.flatnonzero(err <= best * 1.05 + 1e-9)[0])
    return k
