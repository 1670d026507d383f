"""Weight and AwarenessCircle: small per-entity values."""

from __future__ import annotations

import numpy as np

from ecs_loco.core.columns import Field, Packed, finite_in_range

#: Directions sampled around the awareness circle, evenly spaced in body frame.
ARC_SAMPLES = 32

WEIGHT_MAX = 10.0


class Weight(Packed):
    """How heavy a body part is, in [0, 10] (thesis §3.4); default 1.

    On a body it divides movement speed, turn smoothing and realignment speed;
    on a limb it lengthens that limb's step and weighs its joints in the
    centre of mass. Changing ``value`` at run time takes effect next tick.
    """

    __slots__ = ()
    value = Field(default=1.0, check=finite_in_range(0.0, WEIGHT_MAX))

    def __init__(self, value: float = 1.0) -> None:
        super().__init__(value=value)


class AwarenessCircle(Packed):
    """The ring around a body that looks for drops and walls (thesis §3.6.3).

    ``radius`` (m) is where the ground is probed, measured on the ground plane
    from the body origin. ``blocked`` ``(ARC_SAMPLES,)`` is written by the
    ArcLimit system: sample ``k`` looks along body-frame angle
    ``2*pi*k/ARC_SAMPLES`` measured from +Z (forward) toward +X (left), and is
    True when moving that way would go over a drop deeper than the legs reach,
    off the terrain, or into an untraversable obstacle.
    """

    __slots__ = ()
    radius = Field(default=1.5, check=finite_in_range(0.0, 1e3, lo_open=True))
    blocked = Field(shape=(ARC_SAMPLES,), dtype=np.bool_, default=False)

    def __init__(self, radius: float = 1.5) -> None:
        super().__init__(radius=radius)
