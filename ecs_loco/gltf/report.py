"""What automatic set-up decided about a rig, and why (``spec.rig.setup``; ``python -m ecs_loco inspect``)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["LegReport", "SetupReport"]


@dataclass
class LegReport:
    """One leg: its name (root bone), side, the side its name says, its bones root first (None: a tip set-up
    added), its rest tip ``(3,)`` body frame (metres) and why it is a leg."""

    name: str
    side: str
    named_side: str | None
    bones: list[str | None]
    tip: np.ndarray
    reason: str


@dataclass
class SetupReport:
    """Set-up's decisions on one file: body bone, facing, legs, control bones, stance and parameters.

    ``candidates``: one line per chain set-up looked at, with its verdict;
    ``notes``: anything set-up chose that a user may want to override;
    ``helpers`` the control bones left out with the reason, ``helper_bones`` their names.
    """

    source: str
    scale: float
    body: str
    body_reason: str
    forward: str
    facing_reasons: list[str]
    legs: list[LegReport]
    candidates: str
    helpers: list[str]
    ride_height: float
    ride_reason: str
    params: dict[str, float]
    clips: list[str]
    notes: list[str] = field(default_factory=list)
    helper_bones: list[str] = field(default_factory=list)

    def text(self) -> str:
        """The report as the lines ``python -m ecs_loco inspect`` prints."""
        out = [f"model: {self.source} (scale {self.scale:g})",
               f"body: {self.body} ({self.body_reason})",
               *self.facing_reasons,
               f"legs: {len(self.legs)}"]
        for leg in self.legs:
            named = "" if leg.named_side is None else f" (named {leg.named_side})"
            bones = " > ".join(b if b is not None else "(tip)" for b in leg.bones)
            tip = ", ".join(f"{v:+.3f}" for v in leg.tip)
            out.append(f"  {leg.name}: {leg.side}{named}, {len(leg.bones) - 1} bones: {bones}; tip ({tip}) m")
        out.append("chains seen:")
        out.append(self.candidates or "  (none)")
        if self.helpers:
            more = f", ... ({len(self.helpers)} in all)" if len(self.helpers) > 12 else ""
            shown = ", ".join(self.helpers[:12]) + more
            out.append(f"control bones left out: {shown}")
        out.append(f"ride height: {self.ride_height:.3f} m ({self.ride_reason})")
        out.append("parameters: " + ", ".join(f"{k} {v:g}" for k, v in self.params.items()))
        out.append(f"clips: {', '.join(self.clips) if self.clips else '(none)'}")
        out += [f"note: {n}" for n in self.notes]
        return "\n".join(out)
