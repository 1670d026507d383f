"""Bake a creature's procedural walk (or stance) into a looping keyframe clip.

The creature walks forward on flat ground in a private Simulation; after a
warm-up its pose is recorded in the root frame (the head's yaw frame) every
tick. The loop length is the lag at which the pose best repeats itself; the
small residual at the seam is spread linearly over the cycle so the clip
loops without a pop. The result is what an animator's prepackaged walk would
be: right on flat ground, blind to terrain.
"""

from __future__ import annotations

import numpy as np

from ecs_loco.core.clip import Clip
from ecs_loco.core.frames import to_body_yaw
from ecs_loco.creatures import CreatureSpec

WARMUP_S = 3.0
RECORD_S = 6.0
MIN_LOOP_S = 0.3


def bake_clip(spec: CreatureSpec, clip: str = "walk", dt: float = 1.0 / 60.0) -> Clip:
    """Record ``clip`` (``"walk"`` or ``"idle"``) for ``spec``. ValueError for other names."""
    from ecs_loco.core.terrain import Terrain
    from ecs_loco.simulation import Simulation

    if clip not in ("walk", "idle"):
        raise ValueError(f"can bake 'walk' or 'idle', got {clip!r}")
    span = 4.0 * (WARMUP_S + RECORD_S) * float(spec.params.get("movement_speed", 3.0)) + 40.0
    sim = Simulation(Terrain.flat(span), dt=dt, seed=0, record_metrics=False)
    try:
        body = sim.spawn(spec, x=0.0, z=-span / 2 + 10.0 if clip == "walk" else 0.0)
        if clip == "walk":
            sim.drive(body, forward=1.0)
        sim.run(WARMUP_S if clip == "walk" else 0.5)
        frames = []
        n = int(round((RECORD_S if clip == "walk" else 1.0) / dt))
        for _ in range(n + 1):
            frames.append(_frame(sim, body))
            sim.step(1)
    finally:
        sim.close()
    joints = np.stack([f[0] for f in frames])
    root = np.stack([f[1] for f in frames])
    sec_pos = np.stack([f[2] for f in frames])
    sec_yaw = np.stack([f[3] for f in frames])
    root -= root[0] * [1.0, 0.0, 1.0]

    if clip == "walk":
        k = _loop_length(joints, dt)
        joints, root, sec_pos, sec_yaw = joints[: k + 1], root[: k + 1], sec_pos[: k + 1], sec_yaw[: k + 1]
        # Spread the seam residual over the cycle so frame k equals frame 0 exactly.
        ramp = np.linspace(0.0, 1.0, k + 1)
        joints = joints + (joints[0] - joints[-1])[None] * ramp[:, None, None, None]
        sec_pos = sec_pos + (sec_pos[0] - sec_pos[-1])[None] * ramp[:, None, None]
        sec_yaw = sec_yaw + (sec_yaw[0] - sec_yaw[-1])[None] * ramp[:, None]
        root[:, 1] += (root[0, 1] - root[-1, 1]) * ramp
    times = np.arange(len(joints)) * dt
    return Clip(clip, times, joints, root, sec_pos, sec_yaw, loop=True)


def _frame(sim, body):
    p = sim.pose(body)
    yaw = float(np.arctan2(p.body_rotation[0, 2], p.body_rotation[2, 2]))
    origin = p.body_position
    jmax = max(len(j) for j in p.joints)
    joints = np.stack([np.concatenate([j, np.repeat(j[-1:], jmax - len(j), 0)]) for j in p.joints])
    local = to_body_yaw(yaw, joints - origin)
    sec = to_body_yaw(yaw, p.sections - origin)
    sec_yaw = np.arctan2(p.section_rotations[:, 0, 2], p.section_rotations[:, 2, 2]) - yaw
    ground = sim.terrain.height_at(np.array([origin[0]]), np.array([origin[2]]))[0]
    root = np.array([origin[0], origin[1] - ground, origin[2]])
    return local, root, sec, sec_yaw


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
