"""OpenGL 3.3 core rendering: frame uniforms, instanced drawables, the scene.

Import this only after ``pyglet.options['headless']`` is settled (importing
``pyglet.graphics`` opens a shadow window).

Extending the scene
-------------------
A :class:`Scene` is an ordered list of drawables. A drawable is any object
with ``draw(frame: FrameUniforms) -> None`` (see :class:`Drawable`); it binds
its own program and VAO, calls ``frame.apply(program)`` to set the shared
uniforms, draws, and leaves GL as it found it (program 0, VAO 0, depth test
on, depth writes on, blending off). Add one with ``scene.add(drawable,
before="shadows")`` or at the end. Shaders get the lighting model from
:data:`LIGHTING_GLSL` (uniform names in :class:`FrameUniforms`), so a new
drawable (e.g. a skinned mesh) is lit and fogged like everything else: paste
``LIGHTING_GLSL`` into its vertex shader and output
``mix(lit(albedo, normal, world_pos, specular), u_fog_colour, fog(world_pos))``
as :data:`LIT_VS` does.

Instanced meshes take rows of :data:`INSTANCE_FLOATS` float32 (see
:mod:`demo_game.instances`): a column-major model matrix (16), a colour (4)
and params (4: taper ratio, grid strength, emissive, unused). A model matrix
must have mutually orthogonal columns (rotation times per-axis scale), so the
shader can transform normals without an inverse.

The frame's uniforms, the drawable protocol and the buffer helpers live in
:mod:`demo_game.gl_base`, the GLSL sources in :mod:`demo_game.shaders`; this
module holds the drawables and the scene, and every one of those names is
importable from here too.
"""

from __future__ import annotations

import ctypes

import numpy as np
from pyglet import gl
from pyglet.graphics.shader import ShaderProgram

from demo_game import level as lv
from demo_game.gl_base import (
    SKY_HORIZON,
    SKY_ZENITH,
    SUN_COLOUR,
    Drawable,
    FrameUniforms,
    _mesh_vao,
    program,
    stream_upload,
)
from demo_game.meshes import Mesh, instance_bounds, level_of_detail, visible_boxes
from demo_game.shaders import (
    GRID_FS,
    GRID_GLSL,
    GRID_UV_GLSL,
    GRID_VS,
    LIGHTING_GLSL,
    LINE_FS,
    LINE_VS,
    LIT_FS,
    LIT_LO_VS,
    LIT_VS,
    SHADOW_FS,
    SHADOW_VS,
    SKY_FS,
    SKY_VS,
    TERRAIN_FS,
    TERRAIN_VS,
)
from demo_game.transforms import gl_mat

INSTANCE_FLOATS = 24


class InstancedMesh:
    """One mesh kind drawn for every instance in one ``glDrawElementsInstanced`` call.

    :meth:`set_instances` uploads a ``(N, INSTANCE_FLOATS)`` float32 array
    (the whole frame's instances of this kind) into one buffer.
    """

    def __init__(self, mesh: Mesh, prog: ShaderProgram, cull: bool = True) -> None:
        self.mesh = mesh
        self.program = prog
        self.cull = cull
        self.count = 0
        self._capacity = 0
        self.vao, self._vbo, self._ebo = _mesh_vao(mesh)
        self._ibo = gl.GLuint()
        gl.glGenBuffers(1, ctypes.byref(self._ibo))
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, self._ibo)
        stride = INSTANCE_FLOATS * 4
        for k in range(6):  # model matrix columns, colour, params
            loc = 2 + k
            gl.glEnableVertexAttribArray(loc)
            gl.glVertexAttribPointer(loc, 4, gl.GL_FLOAT, gl.GL_FALSE, stride, ctypes.c_void_p(16 * k))
            gl.glVertexAttribDivisor(loc, 1)
        gl.glBindVertexArray(0)

    def set_instances(self, rows: np.ndarray) -> None:
        rows = np.ascontiguousarray(rows, np.float32)
        if rows.ndim != 2 or rows.shape[1] != INSTANCE_FLOATS:
            raise ValueError(f"instance rows must be (N, {INSTANCE_FLOATS}) float32, got {rows.shape}")
        self.count = len(rows)
        if not self.count:
            return
        self._capacity = stream_upload(self._ibo, rows, self._capacity)

    def draw(self, frame: FrameUniforms) -> None:
        if not self.count:
            return
        self.program.use()
        frame.apply(self.program)
        if not self.cull:
            gl.glDisable(gl.GL_CULL_FACE)
        gl.glBindVertexArray(self.vao)
        gl.glDrawElementsInstanced(gl.GL_TRIANGLES, len(self.mesh.indices), gl.GL_UNSIGNED_INT, None, self.count)
        gl.glBindVertexArray(0)
        gl.glEnable(gl.GL_CULL_FACE)
        self.program.stop()


class CulledInstances:
    """Instances that do not move (the level's rocks, trees, walls), drawn only where they may be in view.

    ``rows`` ``(N, INSTANCE_FLOATS)`` are kept; each frame the instances whose
    bounding spheres lie outside the view frustum are left out, and, given a
    ``coarse`` mesh, those subtending less than ``coarse_below`` radians are
    drawn from it (a few pixels wide, the two look the same). The subsets are
    uploaded again only when they change.
    """

    def __init__(self, rows: np.ndarray, mesh: Mesh, prog: ShaderProgram, coarse: Mesh | None = None,
                 coarse_below: float = 0.015) -> None:
        self.rows = np.ascontiguousarray(rows, np.float32).reshape(-1, INSTANCE_FLOATS)
        self.centres, self.radii = instance_bounds(self.rows, mesh)
        self.fine = InstancedMesh(mesh, prog)
        self.coarse = InstancedMesh(coarse, prog) if coarse is not None else None
        self.coarse_below = float(coarse_below) if coarse is not None else 0.0
        self._selection = None

    @property
    def count(self) -> int:
        """Instances drawn in the last frame (fine and coarse)."""
        return self.fine.count + (self.coarse.count if self.coarse is not None else 0)

    def draw(self, frame: FrameUniforms) -> None:
        if not len(self.rows):
            return
        fine, coarse = level_of_detail(frame.view_proj, frame.camera_pos, self.centres, self.radii, self.coarse_below)
        key = (fine.tobytes(), coarse.tobytes())
        if key != self._selection:
            self._selection = key
            self.fine.set_instances(self.rows[fine])
            if self.coarse is not None:
                self.coarse.set_instances(self.rows[coarse])
        self.fine.draw(frame)
        if self.coarse is not None:
            self.coarse.draw(frame)


class BlobShadows(InstancedMesh):
    """Soft dark discs on the ground (alpha-blended, no depth writes, pulled toward the camera)."""

    def draw(self, frame: FrameUniforms) -> None:
        if not self.count:
            return
        gl.glEnable(gl.GL_BLEND)
        gl.glBlendFunc(gl.GL_SRC_ALPHA, gl.GL_ONE_MINUS_SRC_ALPHA)
        gl.glDepthMask(gl.GL_FALSE)
        gl.glEnable(gl.GL_POLYGON_OFFSET_FILL)
        gl.glPolygonOffset(-2.0, -4.0)
        super().draw(frame)
        gl.glDisable(gl.GL_POLYGON_OFFSET_FILL)
        gl.glDepthMask(gl.GL_TRUE)
        gl.glDisable(gl.GL_BLEND)


class TranslucentMesh(InstancedMesh):
    """Lit instances blended by their colour's alpha (dust puffs): depth-tested, no depth writes.

    Add it after the opaque drawables and the sky, so what lies behind a puff is already drawn.
    """

    def draw(self, frame: FrameUniforms) -> None:
        if not self.count:
            return
        gl.glEnable(gl.GL_BLEND)
        gl.glBlendFunc(gl.GL_SRC_ALPHA, gl.GL_ONE_MINUS_SRC_ALPHA)
        gl.glDepthMask(gl.GL_FALSE)
        super().draw(frame)
        gl.glDepthMask(gl.GL_TRUE)
        gl.glDisable(gl.GL_BLEND)


class TerrainDrawable:
    """The heightfield, shaded with slope colouring and the world grid.

    ``levels`` are ``(mesh, ranges, boxes, skirts)`` from :func:`meshes.terrain_grid`
    for the same tile layout at falling resolution (or ``(mesh, ranges, boxes)``,
    as :func:`meshes.level_mesh` gives, without skirts), ``near`` the distances
    (m) up to which each but the last is used. Each frame, tiles outside the
    view frustum are skipped, a tile's skirt is drawn only on the sides where
    the tile across is drawn at another level of detail or where the grid ends
    (elsewhere the two tiles share their edge and no crack can open), and each
    level's tiles go in one ``glMultiDrawElements``.
    """

    def __init__(self, levels, near=(14.0, 36.0)) -> None:
        if len(near) != len(levels) - 1:
            raise ValueError(f"need one near distance per level but the last: {len(levels)} levels, near={near!r}")
        self.program = program(TERRAIN_VS, TERRAIN_FS)
        self.near = tuple(near)
        self.levels = []
        for mesh, ranges, boxes, *rest in levels:
            skirts = rest[0] if rest else np.zeros((len(ranges), 4, 3), np.int64)
            vao, vbo, ebo = _mesh_vao(mesh)
            self.levels.append((mesh, ranges, boxes, skirts, vao, vbo, ebo))
        gl.glBindVertexArray(0)
        self.tiles_drawn = (0, 0)
        #: Skirt strips drawn in the last frame, per level.
        self.skirts_drawn = (0, 0)

    def selection(self, view_proj: np.ndarray, eye: np.ndarray) -> list[np.ndarray]:
        """Per level, the ``(K, 2)`` index ranges (first, count) to draw from the camera ``view_proj``
        (4, 4) at world ``eye`` (3,): the visible tiles of that level and the skirts they need."""
        _m, _r, boxes, *_ = self.levels[0]
        eye = np.asarray(eye, float)
        vis = visible_boxes(view_proj, boxes)
        nearest = np.clip(eye[None, :], boxes[:, 0], boxes[:, 1])
        dist = np.linalg.norm(nearest - eye[None, :], axis=1)
        level = np.searchsorted(np.array(self.near), dist)
        out = []
        for k, (_mesh, ranges, _b, skirts, *_gl) in enumerate(self.levels):
            mine = vis & (level == k)
            across = skirts[:, :, 2]
            neighbour = np.where(across >= 0, across, 0)
            differs = (across < 0) | (vis[neighbour] & (level[neighbour] != k))
            need = mine[:, None] & differs & (skirts[:, :, 1] > 0)
            out.append(np.concatenate([ranges[mine], skirts[need][:, :2]]))
        self.tiles_drawn = tuple(int(np.sum(vis & (level == k))) for k in range(len(self.levels)))
        self.skirts_drawn = tuple(len(sel) - n for sel, n in zip(out, self.tiles_drawn))
        return out

    def draw(self, frame: FrameUniforms) -> None:
        picks = self.selection(frame.view_proj, frame.camera_pos)
        self.program.use()
        frame.apply(self.program)
        self.program["u_grass"] = lv.GRASS
        self.program["u_cliff"] = lv.CLIFF
        for (_mesh, _ranges, _b, _s, vao, _vbo, _ebo), sel in zip(self.levels, picks):
            if not len(sel):
                continue
            counts = (gl.GLsizei * len(sel))(*sel[:, 1].tolist())
            offsets = (ctypes.c_void_p * len(sel))(*(4 * sel[:, 0]).tolist())
            gl.glBindVertexArray(vao)
            gl.glMultiDrawElements(gl.GL_TRIANGLES, counts, gl.GL_UNSIGNED_INT, offsets, len(sel))
        gl.glBindVertexArray(0)
        self.program.stop()


class LineBatch:
    """All debug lines of a frame in one ``GL_LINES`` draw, over everything (no depth test).

    :meth:`set_lines` takes ``(2K, 3)`` end points and ``(2K, 4)`` colours.
    """

    def __init__(self) -> None:
        self.program = program(LINE_VS, LINE_FS)
        self.count = 0
        self._capacity = 0
        self.vao = gl.GLuint()
        gl.glGenVertexArrays(1, ctypes.byref(self.vao))
        gl.glBindVertexArray(self.vao)
        self._vbo = gl.GLuint()
        gl.glGenBuffers(1, ctypes.byref(self._vbo))
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, self._vbo)
        gl.glEnableVertexAttribArray(0)
        gl.glVertexAttribPointer(0, 3, gl.GL_FLOAT, gl.GL_FALSE, 28, ctypes.c_void_p(0))
        gl.glEnableVertexAttribArray(1)
        gl.glVertexAttribPointer(1, 4, gl.GL_FLOAT, gl.GL_FALSE, 28, ctypes.c_void_p(12))
        gl.glBindVertexArray(0)

    def set_lines(self, points: np.ndarray, colours: np.ndarray) -> None:
        data = np.ascontiguousarray(np.concatenate([points, colours], axis=1), np.float32)
        self.count = len(data)
        if not self.count:
            return
        self._capacity = stream_upload(self._vbo, data, self._capacity)

    def draw(self, frame: FrameUniforms) -> None:
        if not self.count:
            return
        self.program.use()
        frame.apply(self.program)
        gl.glDisable(gl.GL_DEPTH_TEST)
        gl.glBindVertexArray(self.vao)
        gl.glDrawArrays(gl.GL_LINES, 0, self.count)
        gl.glBindVertexArray(0)
        gl.glEnable(gl.GL_DEPTH_TEST)
        self.program.stop()


class Sky:
    """The sky gradient with a sun glow; add it after the opaque drawables (it fills only the empty pixels)."""

    def __init__(self) -> None:
        self.program = program(SKY_VS, SKY_FS)
        self.vao = gl.GLuint()
        gl.glGenVertexArrays(1, ctypes.byref(self.vao))

    def draw(self, frame: FrameUniforms) -> None:
        self.program.use()
        inv = np.linalg.inv(frame.view_proj)
        a, b = inv @ (0.0, 0.0, -1.0, 1.0), inv @ (0.0, 0.0, 1.0, 1.0)
        self.program["u_inv_view_proj"] = gl_mat(inv)
        self.program["u_ray_scale"] = float(1.0 / np.linalg.norm(b[:3] / b[3] - a[:3] / a[3]))
        self.program["u_light_dir"] = tuple(float(v) for v in frame.light_dir)
        self.program["u_zenith"] = SKY_ZENITH
        self.program["u_horizon"] = SKY_HORIZON
        gl.glDepthMask(gl.GL_FALSE)  # at the far plane with LEQUAL: drawn only where nothing else is
        gl.glBindVertexArray(self.vao)
        gl.glDrawArrays(gl.GL_TRIANGLES, 0, 3)
        gl.glBindVertexArray(0)
        gl.glDepthMask(gl.GL_TRUE)
        self.program.stop()


class Scene:
    """Named drawables drawn in order each frame (see the module docstring to add one)."""

    def __init__(self) -> None:
        self._items: list[tuple[str, Drawable]] = []
        #: Names of drawables to skip (e.g. to compare an image with and without the creatures).
        self.hidden: set[str] = set()

    def add(self, drawable: Drawable, name: str | None = None, before: str | None = None) -> None:
        """Add ``drawable`` under ``name``, at the end or just before the drawable named ``before``."""
        name = name or f"drawable{len(self._items)}"
        if any(n == name for n, _ in self._items):
            raise ValueError(f"a drawable named {name!r} is already in the scene")
        if before is None:
            self._items.append((name, drawable))
            return
        names = [n for n, _ in self._items]
        if before not in names:
            raise ValueError(f"before={before!r} names no drawable; have {names}")
        self._items.insert(names.index(before), (name, drawable))

    def __getitem__(self, name: str) -> Drawable:
        for n, d in self._items:
            if n == name:
                return d
        raise KeyError(name)

    @property
    def names(self) -> list[str]:
        return [n for n, _ in self._items]

    def draw(self, frame: FrameUniforms) -> None:
        gl.glViewport(0, 0, *frame.viewport)
        gl.glEnable(gl.GL_DEPTH_TEST)
        gl.glDepthFunc(gl.GL_LEQUAL)
        gl.glEnable(gl.GL_CULL_FACE)
        gl.glCullFace(gl.GL_BACK)
        gl.glFrontFace(gl.GL_CCW)
        for name, d in self._items:
            if name not in self.hidden:
                d.draw(frame)
        gl.glDisable(gl.GL_CULL_FACE)
        gl.glDisable(gl.GL_DEPTH_TEST)


def read_pixels(width: int, height: int) -> np.ndarray:
    """The default framebuffer's colour as ``(height, width, 3)`` uint8, top row first."""
    buf = np.empty((height, width, 4), np.uint8)
    gl.glPixelStorei(gl.GL_PACK_ALIGNMENT, 1)
    gl.glReadPixels(0, 0, width, height, gl.GL_RGBA, gl.GL_UNSIGNED_BYTE, buf.ctypes.data)
    return buf[::-1, :, :3].copy()
