"""On-screen text: frame timings, the creature and its live parameters, the feature switches,
the help panel (H) and the feature explanation panel (I; its text is :mod:`demo_game.features`)."""

from __future__ import annotations

import pyglet

from demo_game import features as ft
import numpy as np

from demo_game.debug import APP_VIEWS, VIEWS

HELP = [
    ("W / S", "walk forward / back"),
    ("A / D", "strafe left / right"),
    ("Q / E", "turn left / right"),
    ("Shift", "sprint"),
    ("mouse drag", "orbit the camera"),
    ("wheel", "zoom"),
    ("1 2 3 4", "spider, mech spider, alien crab, centipede (at the camera focus)"),
    ("K", "keyframe twins on/off (bluish tint)"),
    ("M", "--model creature: procedural beside its own clip, on/off"),
    ("L", "--model creature: its first clip layered on the procedural one's body, on/off"),
    ("Z / X", "step size - / +"),
    ("C / V", "step height - / +"),
    ("B / N", "body weight - / +"),
    (f"{ft.FEATURES[0].key}-{ft.FEATURES[-1].key}", "switches on every creature: " + ", ".join(f.label for f in ft.FEATURES)),
    ("I", "what each switch does, what to look at"),
    ("G", "footstep dust puffs on/off"),
    ("Space", "pause"),
    (".", "one tick while paused"),
] + [(k, d) for _, k, d in VIEWS + APP_VIEWS] + [
    ("H", "this help"),
    ("Esc", "quit"),
]

#: Status lines at the top, and the height of their backdrop (px).
LINES = 5
TOP = 22 + 20 * LINES - 12
#: The help panel: bottom of its last row, right edge of the key column, gap to the descriptions, row pitch (px).
HELP_BOTTOM = 22
HELP_KEY_RIGHT = 112
HELP_GAP_PX = 14
HELP_ROW_PX = 18
#: Width of the explanation panel (px).
PANEL_WIDTH = 600
#: The footfall diagram: screen pixels per tick, room for the foot names on its left, margin (px).
FOOTFALL_PX_PER_TICK = 1.5
FOOTFALL_LABEL_PX = 110
FOOTFALL_MARGIN = 12


class Hud:
    def __init__(self, width: int, height: int) -> None:
        self.batch = pyglet.graphics.Batch()
        self.font = {"font_name": None, "font_size": 12, "batch": self.batch}
        self.lines = [
            pyglet.text.Label("", x=12, y=height - 22 - 20 * i, color=(255, 255, 255, 235), **self.font)
            for i in range(LINES)
        ]
        self.shadow_lines = [
            pyglet.text.Label("", x=13, y=height - 23 - 20 * i, color=(0, 0, 0, 160), **self.font)
            for i in range(LINES)
        ]
        self.top_back = pyglet.shapes.Rectangle(0, height - TOP, 860, TOP, color=(10, 14, 24, 90), batch=self.batch,
                                                group=pyglet.graphics.Group(order=0))
        for s in self.shadow_lines:  # drawn first: a drop shadow keeps the text readable on the sky
            s.group = pyglet.graphics.Group(order=0)
        for lab in self.lines:
            lab.group = pyglet.graphics.Group(order=1)
        back, front = pyglet.graphics.Group(order=0), pyglet.graphics.Group(order=1)
        # One row per entry, key right-aligned beside what it does, each row its own pair of one-line labels: a
        # long description never wraps, so a key can never slip off its row.
        style = {"anchor_y": "bottom", "font_name": None, "font_size": 11, "batch": self.batch, "group": front}
        rows = len(HELP)
        self.help_rows = [
            (pyglet.text.Label(k, x=HELP_KEY_RIGHT, y=HELP_BOTTOM + HELP_ROW_PX * (rows - 1 - i), anchor_x="right",
                               color=(255, 225, 140, 255), **style),
             pyglet.text.Label(d, x=HELP_KEY_RIGHT + HELP_GAP_PX, y=HELP_BOTTOM + HELP_ROW_PX * (rows - 1 - i),
                               color=(255, 255, 255, 245), **style))
            for i, (k, d) in enumerate(HELP)
        ]
        width = HELP_KEY_RIGHT + HELP_GAP_PX + max(d.content_width for _, d in self.help_rows) + 12
        self.help_back = pyglet.shapes.Rectangle(8, HELP_BOTTOM - 10, width - 8, HELP_ROW_PX * rows + 16,
                                                 color=(10, 14, 24, 170), batch=self.batch, group=back)
        self.hint = pyglet.text.Label("H: help    I: what the F1-F6 switches do", x=12, y=12, color=(255, 255, 255, 220), font_name=None,
                                      font_size=11, batch=self.batch, group=pyglet.graphics.Group(order=1))
        self.show_help = False
        self._show_help(False)
        # The explanation panel: top right, under the status lines' height.
        text = ft.panel_text()
        self.features = pyglet.text.Label("\n".join(text), x=0, y=0, anchor_y="top", multiline=True,
                                          width=PANEL_WIDTH - 24, font_name=None, font_size=10,
                                          color=(255, 255, 255, 245), batch=self.batch, group=front)
        self.features_back = pyglet.shapes.Rectangle(0, 0, PANEL_WIDTH, self.features.content_height + 20,
                                                     color=(10, 14, 24, 185), batch=self.batch, group=back)
        self.show_features = False
        self._show_features(False)
        # The footfall diagram (bottom right), built on first use.
        self._groups = (back, front)
        self.footfall_tex = None
        self.footfall_sprite = None
        self.footfall_back = None
        self.footfall_title = None
        self.footfall_labels: list = []
        self._foot_names: list[str] = []
        self.size = (width, height)
        self.resize(width, height)

    def resize(self, width: int, height: int) -> None:
        self.size = (width, height)
        self._place_footfall()
        if hasattr(self, "features"):
            x0 = max(width - PANEL_WIDTH - 8, 8)
            top = height - TOP - 8
            self.features_back.x, self.features_back.y = x0, top - self.features_back.height
            self.features.x, self.features.y = x0 + 12, top - 10
        if hasattr(self, "top_back"):
            self.top_back.y = height - TOP
        for i, (lab, sh) in enumerate(zip(self.lines, self.shadow_lines)):
            lab.y = height - 22 - 20 * i
            sh.y = lab.y - 1

    def set_lines(self, texts: list[str]) -> None:
        for i, lab in enumerate(self.lines):
            t = texts[i] if i < len(texts) else ""
            if lab.text != t:
                lab.text = t
                self.shadow_lines[i].text = t

    def _show_help(self, on: bool) -> None:
        for key, what in self.help_rows:
            key.visible = what.visible = on
        self.help_back.visible = on
        self.hint.visible = not on

    def _show_features(self, on: bool) -> None:
        self.features.visible = self.features_back.visible = on

    def toggle_features(self) -> None:
        """The I panel: what each feature switch does and what to look at."""
        self.show_features = not self.show_features
        self._show_features(self.show_features)

    def toggle_help(self) -> None:
        self.show_help = not self.show_help
        self._show_help(self.show_help)

    # ------------------------------------------------------------------ footfall diagram

    def set_footfall(self, image: np.ndarray | None, names: list[str] | None = None) -> None:
        """Show the footfall diagram ``image`` (``(H, T, 4)`` uint8 RGBA, top row first, as
        :func:`demo_game.debug.footfall_image` makes it) with a name per foot band, or hide it (None)."""
        on = image is not None
        if on:
            H, T = image.shape[:2]
            if self.footfall_tex is None or (self.footfall_tex.width, self.footfall_tex.height) != (T, H):
                self._make_footfall(T, H)
            data = np.ascontiguousarray(image[::-1])  # GL rows run bottom first
            self.footfall_tex.blit_into(pyglet.image.ImageData(T, H, "RGBA", data.tobytes()), 0, 0, 0)
            if list(names or []) != self._foot_names:
                self._name_feet(list(names or []), H)
        for item in (self.footfall_sprite, self.footfall_back, self.footfall_title, *self.footfall_labels):
            if item is not None:
                item.visible = on

    def _make_footfall(self, T: int, H: int) -> None:
        back, front = self._groups
        self.footfall_tex = pyglet.image.Texture.create(T, H)
        if self.footfall_sprite is not None:
            self.footfall_sprite.delete()
        self.footfall_sprite = pyglet.sprite.Sprite(self.footfall_tex, batch=self.batch, group=front)
        self.footfall_sprite.scale_x = FOOTFALL_PX_PER_TICK
        if self.footfall_back is None:
            self.footfall_back = pyglet.shapes.Rectangle(0, 0, 1, 1, color=(10, 14, 24, 170), batch=self.batch,
                                                         group=back)
            self.footfall_title = pyglet.text.Label("footfalls, last seconds (bars: planted; now at the right)",
                                                    font_name=None, font_size=9, color=(255, 255, 255, 230),
                                                    batch=self.batch, group=front)
        self._foot_names = []
        self._place_footfall()

    def _name_feet(self, names: list[str], H: int) -> None:
        for lab in self.footfall_labels:
            lab.delete()
        _back, front = self._groups
        band = H / max(len(names), 1)
        self.footfall_labels = [pyglet.text.Label(n, font_name=None, font_size=8, color=(255, 225, 140, 255),
                                                  anchor_x="right", anchor_y="center", batch=self.batch,
                                                  group=front) for n in names]
        self._foot_names = names
        self._band = band
        self._place_footfall()

    def _place_footfall(self) -> None:
        if self.footfall_sprite is None:
            return
        width, _height = self.size
        w = self.footfall_tex.width * FOOTFALL_PX_PER_TICK
        h = self.footfall_tex.height
        x = width - FOOTFALL_MARGIN - w
        y = FOOTFALL_MARGIN + 8
        self.footfall_sprite.position = (x, y, 0)
        self.footfall_back.x, self.footfall_back.y = x - FOOTFALL_LABEL_PX, y - 8
        self.footfall_back.width, self.footfall_back.height = w + FOOTFALL_LABEL_PX + 8, h + 30
        self.footfall_title.x, self.footfall_title.y = x - FOOTFALL_LABEL_PX + 8, y + h + 6
        band = getattr(self, "_band", 0.0)
        for i, lab in enumerate(self.footfall_labels):
            lab.x, lab.y = x - 6, y + h - (i + 0.5) * band

    @property
    def footfall_rect(self) -> tuple[int, int, int, int] | None:
        """Where the diagram's bars are drawn: (x, y, width, height) in window pixels, origin bottom left
        (None until it has been shown)."""
        if self.footfall_sprite is None:
            return None
        x, y, _ = self.footfall_sprite.position
        return (int(x), int(y), int(self.footfall_tex.width * FOOTFALL_PX_PER_TICK), int(self.footfall_tex.height))

    def draw(self) -> None:
        self.batch.draw()
