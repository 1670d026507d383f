"""What the demo's HUD says: its text lines (timings, the player's parameters, the status) and the
footfall diagram.

:class:`Readout` is a part of :class:`demo_game.app.App` (its base): it reads
the app's ``timings``, ``world``, ``paused``, ``compiling``, ``debug_views``
and ``pace()``, and writes to its ``hud``.
"""

from __future__ import annotations

import statistics

from demo_game import debug
from demo_game import features as ft

__all__ = ["FOOTFALL_HEIGHT", "FOOTFALL_ROW_MAX", "FOOTFALL_ROW_MIN", "SLOW_MOTION_BELOW", "Readout"]

#: The HUD reports slow motion when the game advanced less than this fraction of real time over the
#: last :data:`demo_game.app.PACE_WINDOW` seconds.
SLOW_MOTION_BELOW = 0.97
#: The footfall diagram's height (px) shared by the feet, and the most and fewest pixels one foot's band gets.
FOOTFALL_HEIGHT = 150
FOOTFALL_ROW_MAX, FOOTFALL_ROW_MIN = 12, 3


class Readout:
    """The App's HUD lines and footfall diagram, refreshed by its frames."""

    def show_footfall(self) -> None:
        """The footfall diagram of the player's feet on the HUD while its view is on (hidden otherwise)."""
        history = self.world.footfall_history() if "footfall" in self.debug_views else None
        if history is None or not history.shape[1]:
            self.hud.set_footfall(None)
            return
        row = int(min(FOOTFALL_ROW_MAX, max(FOOTFALL_ROW_MIN, FOOTFALL_HEIGHT // history.shape[1] - 2)))
        self.hud.set_footfall(debug.footfall_image(history, row_px=row, gap_px=2), self.world.foot_names())

    def hud_text(self) -> list[str]:
        recent = self.timings[-30:]
        if recent:
            fps = 1000.0 / max(statistics.fmean(r[0] for r in recent), 1e-6)
            sim = statistics.fmean(r[1] for r in recent)
            ren = statistics.fmean(r[2] for r in recent)
        else:
            fps = sim = ren = 0.0
        p = self.world.player_params()
        n_proc, n_anim = self.world.counts()
        twins = "on" if self.world.twins_on else "off"
        head = (f"FPS {fps:5.1f}    sim {sim:5.2f} ms    render {ren:5.2f} ms    "
                f"{n_proc} procedural + {n_anim} keyframe creatures")
        status = []
        pace = self.pace()
        if not self.paused and pace < SLOW_MOTION_BELOW:
            status.append(f"SLOW MOTION \u00d7{pace:.2f}: ticks behind real time")
        if self.compiling:
            status.append("COMPILING kernels (numpy until done)")
        if self.paused:
            status.append("PAUSED (Space resumes, . steps one tick)")
        if self.debug_views:
            status.append("debug: " + ", ".join(sorted(self.debug_views)))
        if p is None:
            return [head, f"{self.world.player_name} (keyframe clip: {self.world.keyframe_clip})", "", "",
                    "    ".join(status)]
        speed = p["movement_speed"] / max(p["body_weight"], 0.1)
        return [
            head,
            f"{self.world.player_name} (procedural)    keyframe twins [K]: {twins}",
            (f"step size {p['step_size']:.2f} m [Z/X]    step height {p['step_height']:.2f} m [C/V]    "
             f"body weight {p['body_weight']:.2f} [B/N]    speed {speed:.2f} m/s"),
            self.feature_line(),
            "    ".join(status),
        ]

    def feature_line(self) -> str:
        """The feature switches and the demo's dust, compactly (the HUD's fourth line)."""
        dust = "on" if self.world.dust_on else "off"
        return f"{ft.status_line(self.world.features)}    G dust {dust}    I explains"
