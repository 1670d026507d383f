"""The HUD drawn once into a texture and composited each frame from the tiles it covers.

On a software rasteriser every draw call and every glyph quad costs CPU time,
and the HUD's text changes only a few times a second. :class:`HudCache`
renders a pyglet batch into an offscreen RGBA texture when it is refreshed
(nothing is read back, so the rasteriser is never waited for), and each frame
draws just the screen tiles (:data:`TILE` pixels square) that the refresh's
rectangles overlap, in one textured draw.

The texture holds premultiplied colour with the HUD's true coverage in alpha,
so it composites exactly as drawing the batch over the frame would. pyglet's
own text and shape groups blend alpha like colour (coverage squared), hence the
:class:`CachedLabel` and :class:`CachedRectangle` whose groups blend alpha
separately; draw everything the cache holds with them.

Import only after ``pyglet.options['headless']`` is settled (like :mod:`demo_game.render`).
"""

from __future__ import annotations

import ctypes

import numpy as np
import pyglet
from pyglet import gl
from pyglet.graphics.shader import Shader, ShaderProgram
from pyglet.image.buffer import Framebuffer
from pyglet.text.layout import TextLayoutGroup

#: Side (px) of the square screen tiles the cache composites: a tile is drawn when any of its pixels is covered.
TILE = 32


def _blend_coverage() -> None:
    """Colour blended over (premultiplied into a cleared target), alpha accumulated as coverage."""
    gl.glBlendFuncSeparate(gl.GL_SRC_ALPHA, gl.GL_ONE_MINUS_SRC_ALPHA, gl.GL_ONE, gl.GL_ONE_MINUS_SRC_ALPHA)


class _CoverageTextGroup(TextLayoutGroup):
    def set_state(self) -> None:
        super().set_state()
        _blend_coverage()


class _CoverageShapeGroup(pyglet.shapes.Rectangle.group_class):
    def set_state(self) -> None:
        super().set_state()
        _blend_coverage()


class CachedLabel(pyglet.text.Label):
    """A :class:`pyglet.text.Label` whose glyphs leave their true coverage in the target's alpha."""

    group_class = _CoverageTextGroup


class CachedRectangle(pyglet.shapes.Rectangle):
    """A :class:`pyglet.shapes.Rectangle` that leaves its true coverage in the target's alpha."""

    group_class = _CoverageShapeGroup


_VS = """#version 330 core
layout(location = 0) in vec2 a_pos;  // window pixels
uniform vec2 u_size;
out vec2 v_uv;
void main() {
    v_uv = a_pos / u_size;
    gl_Position = vec4(2.0 * v_uv - 1.0, 0.0, 1.0);
}
"""

_FS = """#version 330 core
in vec2 v_uv;
uniform sampler2D u_hud;
out vec4 frag;
void main() { frag = texture(u_hud, v_uv); }
"""


def covered_tiles(rects: np.ndarray, size: tuple[int, int], tile: int = TILE) -> np.ndarray:
    """``(K, 4)`` float32 rectangles ``(x0, y0, x1, y1)`` in pixels of the ``tile``-square tiles of a
    ``size`` (width, height) image that any of ``rects`` ``(N, 4)`` (same form, origin bottom left) overlaps;
    tiles at the right and top edges are cut to the image.

    Neighbouring covered tiles of one tile row are merged into one rectangle.
    """
    r = np.asarray(rects, float).reshape(-1, 4) if len(rects) else np.zeros((0, 4))
    w, h = (int(v) for v in size)
    if w < 1 or h < 1:
        raise ValueError(f"size must be at least 1 x 1 pixels, got {size!r}")
    rows, cols = -(-h // tile), -(-w // tile)
    hit = np.zeros((rows, cols), bool)
    for x0, y0, x1, y1 in r:
        c0, c1 = max(int(x0 // tile), 0), min(int(np.ceil(x1 / tile)), cols)
        r0, r1 = max(int(y0 // tile), 0), min(int(np.ceil(y1 / tile)), rows)
        hit[r0:r1, c0:c1] = True
    out = []
    for row in range(rows):
        edges = np.flatnonzero(np.diff(np.r_[0, hit[row].astype(np.int8), 0]))
        for c0, c1 in zip(edges[::2], edges[1::2]):
            out.append((c0 * tile, row * tile, min(c1 * tile, w), min((row + 1) * tile, h)))
    return np.array(out, np.float32).reshape(-1, 4)


class HudCache:
    """An offscreen copy of a HUD batch, refreshed on demand and composited from the tiles it covers.

    :meth:`refresh` draws ``batch`` into the texture (window size ``width`` x
    ``height``); :meth:`draw` composites it over whatever the frame holds, with
    GL left as it found it apart from blending (left off).
    """

    def __init__(self, width: int, height: int) -> None:
        self.program = ShaderProgram(Shader(_VS, "vertex"), Shader(_FS, "fragment"))
        self.vao = gl.GLuint()
        gl.glGenVertexArrays(1, ctypes.byref(self.vao))
        self._vbo = gl.GLuint()
        gl.glGenBuffers(1, ctypes.byref(self._vbo))
        gl.glBindVertexArray(self.vao)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, self._vbo)
        gl.glEnableVertexAttribArray(0)
        gl.glVertexAttribPointer(0, 2, gl.GL_FLOAT, gl.GL_FALSE, 8, ctypes.c_void_p(0))
        gl.glBindVertexArray(0)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, 0)
        self.texture = None
        self.fbo = None
        self.tiles = np.zeros((0, 4), np.float32)
        self.vertices = 0
        self.resize(width, height)

    def resize(self, width: int, height: int) -> None:
        """Make the textures ``width`` x ``height`` (window pixels); empty until the next :meth:`refresh`.

        There are two, refreshed in turn: a refresh then never draws into the
        texture the frame still being rasterised reads from, which would make it
        wait for that frame.
        """
        width, height = max(int(width), 1), max(int(height), 1)
        if self.texture is not None and (self.texture.width, self.texture.height) == (width, height):
            return
        for _tex, fbo in getattr(self, "_targets", ()):
            fbo.delete()
        self._targets = []
        for _ in range(2):
            tex = pyglet.image.Texture.create(width, height, min_filter=gl.GL_NEAREST, mag_filter=gl.GL_NEAREST)
            fbo = Framebuffer()
            fbo.attach_texture(tex)
            self._targets.append((tex, fbo))
        self.texture, self.fbo = self._targets[0]
        self.size = (width, height)
        self._set_tiles(np.zeros((0, 4), np.float32))

    def refresh(self, batch: pyglet.graphics.Batch, rects: np.ndarray) -> None:
        """Draw ``batch`` into the other, cleared texture; ``rects`` ``(N, 4)`` ``(x0, y0, x1, y1)`` (window
        pixels, origin bottom left) bound what it draws, and only the tiles they overlap are composited."""
        w, h = self.size
        viewport = (gl.GLint * 4)()
        gl.glGetIntegerv(gl.GL_VIEWPORT, viewport)
        self.texture, self.fbo = self._targets[1] if self.texture is self._targets[0][0] else self._targets[0]
        self.fbo.bind()
        gl.glViewport(0, 0, w, h)
        gl.glClearColor(0.0, 0.0, 0.0, 0.0)
        gl.glClear(gl.GL_COLOR_BUFFER_BIT)
        batch.draw()
        self.fbo.unbind()
        gl.glViewport(*viewport)
        gl.glDisable(gl.GL_BLEND)
        self._set_tiles(covered_tiles(rects, self.size))

    def _set_tiles(self, tiles: np.ndarray) -> None:
        self.tiles = tiles
        x0, y0, x1, y1 = tiles.T
        quads = np.stack([x0, y0, x1, y0, x1, y1, x0, y0, x1, y1, x0, y1], axis=1)
        data = np.ascontiguousarray(quads, np.float32)
        self.vertices = 6 * len(tiles)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, self._vbo)
        gl.glBufferData(gl.GL_ARRAY_BUFFER, max(data.nbytes, 4), data.ctypes.data if data.nbytes else None,
                        gl.GL_DYNAMIC_DRAW)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, 0)

    def draw(self) -> None:
        """Composite the cached HUD over the frame (premultiplied over)."""
        if not self.vertices:
            return
        self.program.use()
        self.program["u_size"] = (float(self.size[0]), float(self.size[1]))
        self.program["u_hud"] = 0
        gl.glActiveTexture(gl.GL_TEXTURE0)
        gl.glBindTexture(self.texture.target, self.texture.id)
        gl.glEnable(gl.GL_BLEND)
        gl.glBlendFunc(gl.GL_ONE, gl.GL_ONE_MINUS_SRC_ALPHA)
        gl.glBindVertexArray(self.vao)
        gl.glDrawArrays(gl.GL_TRIANGLES, 0, self.vertices)
        gl.glBindVertexArray(0)
        gl.glDisable(gl.GL_BLEND)
        gl.glBindTexture(self.texture.target, 0)
        self.program.stop()
