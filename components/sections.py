"""Follow: a body section that trails another along its path."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(slots=True, eq=False)
class Follow:
    """Makes this body trail ``leader`` (a body entity) at ``spacing`` metres.

    Movement places a following section on the segment from its leader back
    toward its own previous position, ``spacing`` behind, and turns it to face
    the leader, so a chain of sections follows the head's path (a centipede)
    instead of moving as one rigid block. While the chain's head is asked to
    strafe, the sideways part of its move is given to every section first, so
    the chain walks sideways beside the head instead of swinging round behind
    it. Its own MovementIntent is ignored.
    """

    leader: int
    spacing: float

    def __post_init__(self) -> None:
        if isinstance(self.leader, bool) or not isinstance(self.leader, (int, np.integer)):
            raise TypeError(f"Follow.leader must be an entity id (int), got {self.leader!r}")
        if isinstance(self.spacing, (bool, np.bool_)) or not isinstance(self.spacing, (int, float, np.integer, np.floating)):
            raise TypeError(f"Follow.spacing must be a number of metres, got {self.spacing!r}")
        if not np.isfinite(self.spacing) or self.spacing <= 0:
            raise ValueError(f"Follow.spacing must be a finite number > 0, got {self.spacing!r}")
