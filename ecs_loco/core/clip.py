"""Keyframe clips: joint positions over time, looping, with root motion.

A clip stores, for ``T`` keyframes at ``times`` (seconds, from 0, strictly
increasing), every limb's joints in the *root frame* (the creature's yaw-only
body frame at that instant, origin at the root): ``joints`` ``(T, L, J, 3)``;
the root's own path in the clip's start frame, ``root`` ``(T, 3)`` (y is the
root's height above the ground); and, for creatures of several body
sections, each section's position ``(T, S, 3)`` and yaw ``(T, S)`` in the
root frame; optionally each section's full rotation ``(T, S, 3, 3)`` in the
root frame (its tilt as well as its yaw), kept for export and not sampled.
A looping clip repeats every ``duration`` seconds and carries its
root forward by the net root motion of one cycle (clips must not turn over a
cycle). Sampling is linear between keyframes and batched over playback times.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ecs_loco.core import jit

__all__ = ["Clip", "locate", "play_joints", "play_root"]


@dataclass(frozen=True, eq=False)
class Clip:
    name: str
    times: np.ndarray
    joints: np.ndarray
    root: np.ndarray
    section_pos: np.ndarray
    section_yaw: np.ndarray
    loop: bool = True
    section_rotation: np.ndarray | None = None

    def __post_init__(self) -> None:
        t = np.asarray(self.times, np.float64)
        if t.ndim != 1 or len(t) < 2 or t[0] != 0.0 or np.any(np.diff(t) <= 0):
            raise ValueError(f"Clip {self.name!r}: times must start at 0 and increase strictly, got {t[:5]}...")
        n = len(t)
        j = np.asarray(self.joints, np.float64)
        if j.ndim != 4 or j.shape[0] != n or j.shape[-1] != 3:
            raise ValueError(f"Clip {self.name!r}: joints must be (T={n}, L, J, 3), got {j.shape}")
        r = np.asarray(self.root, np.float64)
        if r.shape != (n, 3):
            raise ValueError(f"Clip {self.name!r}: root must be ({n}, 3), got {r.shape}")
        for name, arr in (("joints", j), ("root", r), ("times", t)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"Clip {self.name!r}: {name} must be finite")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "joints", j)
        object.__setattr__(self, "root", r)
        sp = np.asarray(self.section_pos, np.float64)
        sy = np.asarray(self.section_yaw, np.float64)
        if sp.ndim != 3 or sp.shape[0] != n or sp.shape[2] != 3:
            raise ValueError(f"Clip {self.name!r}: section_pos must be (T={n}, S, 3), got {sp.shape}")
        if sy.shape != sp.shape[:2]:
            raise ValueError(
                f"Clip {self.name!r}: section_yaw must be (T={n}, S={sp.shape[1]}) to match section_pos "
                f"{sp.shape}, got {sy.shape}"
            )
        for name, arr in (("section_pos", sp), ("section_yaw", sy)):
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"Clip {self.name!r}: {name} must be finite")
        object.__setattr__(self, "section_pos", sp)
        object.__setattr__(self, "section_yaw", sy)
        if self.section_rotation is not None:
            sr = np.asarray(self.section_rotation, np.float64)
            if sr.shape != sp.shape[:2] + (3, 3):
                raise ValueError(
                    f"Clip {self.name!r}: section_rotation must be (T={n}, S={sp.shape[1]}, 3, 3) to match "
                    f"section_pos {sp.shape}, got {sr.shape}"
                )
            if not np.all(np.isfinite(sr)):
                raise ValueError(f"Clip {self.name!r}: section_rotation must be finite")
            object.__setattr__(self, "section_rotation", sr)

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    @property
    def cycle_motion(self) -> np.ndarray:
        """Root displacement over one cycle, ``(3,)`` with y = 0."""
        d = self.root[-1] - self.root[0]
        d[1] = 0.0
        return d

    def _locate(self, t):
        return locate(self.times, self.loop, t)

    def sample(self, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Pose at playback times ``t`` ``(n,)``.

        Returns ``joints`` ``(n, L, J, 3)`` root frame, ``root`` ``(n, 3)``
        start frame (accumulating whole cycles), ``section_pos`` ``(n, S, 3)``
        and ``section_yaw`` ``(n, S)`` root frame.
        """
        i, a, cycles = self._locate(t)
        a4 = a[:, None, None, None]
        joints = self.joints[i] * (1.0 - a4) + self.joints[i + 1] * a4
        a1 = a[:, None]
        root = self.root[i] * (1.0 - a1) + self.root[i + 1] * a1 + cycles[:, None] * self.cycle_motion
        sp = self.section_pos[i] * (1.0 - a[:, None, None]) + self.section_pos[i + 1] * a[:, None, None]
        sy = self.section_yaw[i] * (1.0 - a1) + self.section_yaw[i + 1] * a1
        return joints, root, sp, sy


def locate(times: np.ndarray, loop: bool, t: npt.ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(i, a, cycles)``, each ``(n,)``: playback times ``t`` ``(n,)`` s between keyframes ``i`` and ``i + 1``.

    ``times`` ``(T,)`` the keyframe times (from 0, increasing); ``a`` the
    fraction in [0, 1] of the way to keyframe ``i + 1``; ``cycles`` the whole
    cycles played (looping clips; otherwise the time is held in the clip).
    """
    t = np.asarray(t, np.float64)
    duration = float(times[-1])
    if loop:
        cycles = np.floor(t / duration)
        phase = t - cycles * duration
    else:
        cycles = np.zeros_like(t)
        phase = np.clip(t, 0.0, duration)
    i = np.clip(np.searchsorted(times, phase, side="right") - 1, 0, len(times) - 2)
    a = (phase - times[i]) / (times[i + 1] - times[i])
    return i, np.clip(a, 0.0, 1.0), cycles


@jit.twinned
def play_root(times: np.ndarray, root: np.ndarray, loop: bool, t: np.ndarray, origin: np.ndarray,
              R: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Where a clip's root is at playback times ``t`` ``(n,)`` s: ``(i, a, height, pos)``.

    ``times`` ``(T,)`` and ``root`` ``(T, 3)`` the clip's keyframe times and
    root path (:class:`Clip`), ``origin`` ``(n, 3)`` world points where each
    path starts, ``R`` ``(n, 3, 3)`` each player's heading. ``i``, ``a``
    ``(n,)`` as :func:`locate` gives them, ``height`` ``(n,)`` m the root over
    the ground, ``pos`` ``(n, 3)`` world, its ``y`` that of the path start
    only (the caller puts it on the ground).
    """
    i, a, cycles = locate(times, loop, t)
    a1 = a[:, None]
    motion = root[-1] - root[0]
    motion[1] = 0.0
    r = root[i] * (1.0 - a1) + root[i + 1] * a1 + cycles[:, None] * motion
    return i, a, r[:, 1], origin + np.einsum("nij,nj->ni", R, r * [1.0, 0.0, 1.0])


@jit.twinned
def play_joints(joints: np.ndarray, i: np.ndarray, a: np.ndarray, pos: np.ndarray, R: np.ndarray) -> np.ndarray:
    """``(n, L, J, 3)`` world joints of a clip's ``joints`` ``(T, L, J, 3)`` between keyframes ``i`` and ``i + 1``.

    ``a`` ``(n,)`` the fraction of the way (:func:`play_root`), ``pos``
    ``(n, 3)`` the world roots and ``R`` ``(n, 3, 3)`` the headings.
    """
    a4 = a[:, None, None, None]
    local = joints[i] * (1.0 - a4) + joints[i + 1] * a4
    return pos[:, None, None, :] + np.einsum("nij,nlkj->nlki", R, local)
