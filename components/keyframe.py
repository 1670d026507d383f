"""KeyframeAnimation: a baseline creature that plays a clip instead of walking."""

from __future__ import annotations

from typing import Any

import numpy as np

from ecs_loco.core.columns import Field, Packed, finite_in_range


class KeyframeAnimation(Packed):
    """Plays ``clip`` (an :class:`ecs_loco.core.clip.Clip`) on this entity.

    ``time`` (s) is the playback position, ``rate`` the playback speed (1 =
    as recorded). With the entity's :class:`Transform` as the root, the
    KeyframePlayback system advances ``time``, moves the root by the clip's
    root motion (yaw fixed, height kept on the ground: a keyframed creature
    slides its root over terrain; its legs do not adapt) and writes ``pose``:
    ``(L, J, 3)`` world joint positions, each limb's joints hip first.
    ``origin`` (3,) world: where the clip's root path starts.
    """

    __slots__ = ("clip", "pose")
    time = Field(check=finite_in_range(0.0, 1e12))
    rate = Field(default=1.0, check=finite_in_range(0.0, 100.0))
    origin = Field(shape=(3,))

    def __init__(self, clip: Any, origin=(0.0, 0.0, 0.0), time: float = 0.0, rate: float = 1.0) -> None:
        super().__init__(time=time, rate=rate, origin=origin)
        self.clip = clip
        self.pose = np.array(clip.joints[0], dtype=np.float64)
