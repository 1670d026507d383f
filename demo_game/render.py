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
"""

from __future__ import annotations

import ctypes
import itertools
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from pyglet import gl
from pyglet.graphics.shader import Shader, ShaderProgram

from demo_game import level as lv
from demo_game.meshes import Mesh, instance_bounds, level_of_detail, visible_boxes
from demo_game.transforms import gl_mat

INSTANCE_FLOATS = 24

# Scene colours (linear RGB).
SKY_ZENITH = (0.30, 0.50, 0.80)
SKY_HORIZON = (0.78, 0.85, 0.92)
SUN_COLOUR = (1.0, 0.95, 0.85)


def stream_upload(buffer, data: np.ndarray, capacity: int) -> int:
    """Copy ``data`` into a stream-draw array buffer of ``capacity`` bytes; returns its capacity after.

    The storage doubles when data outgrows it, so a growing crowd reallocates
    only a few times. Each upload first orphans the old storage (``glBufferData``
    with no data): the driver may still be drawing the last frame from it, and
    a fresh block lets this frame's rows go in without waiting for that.
    """
    gl.glBindBuffer(gl.GL_ARRAY_BUFFER, buffer)
    capacity = max(data.nbytes, 2 * capacity) if data.nbytes > capacity else capacity
    gl.glBufferData(gl.GL_ARRAY_BUFFER, capacity, None, gl.GL_STREAM_DRAW)
    gl.glBufferSubData(gl.GL_ARRAY_BUFFER, 0, data.nbytes, data.ctypes.data)
    gl.glBindBuffer(gl.GL_ARRAY_BUFFER, 0)
    return capacity


_FRAME_SERIALS = itertools.count()
#: The serial of the frame whose uniforms each program (by id; programs live as long as the app) holds.
_APPLIED: dict[int, int] = {}


@dataclass
class FrameUniforms:
    """The uniforms every drawable shares in one frame (set by :meth:`apply`).

    ``view_proj`` (4, 4) world to clip; ``camera_pos`` (3,) world; ``light_dir``
    (3,) unit, pointing *toward* the sun; colours linear RGB; ``fog`` (start,
    end) metres from the camera. GLSL names: ``u_view_proj``, ``u_camera_pos``,
    ``u_light_dir``, ``u_sun``, ``u_sky``, ``u_bounce``, ``u_fog_colour``,
    ``u_fog``. Each instance sets them on a program once: drawables sharing a
    program in one frame skip the repeat (``serial`` tells frames apart).
    """

    view_proj: np.ndarray
    camera_pos: np.ndarray
    light_dir: np.ndarray = field(default_factory=lambda: _unit((0.45, 0.8, 0.3)))
    sun: tuple = SUN_COLOUR
    sky: tuple = (0.34, 0.40, 0.50)
    bounce: tuple = (0.16, 0.14, 0.11)
    fog_colour: tuple = SKY_HORIZON
    fog: tuple = (45.0, 140.0)
    viewport: tuple = (1280, 720)
    serial: int = field(default_factory=lambda: next(_FRAME_SERIALS), compare=False, repr=False)

    def apply(self, program: ShaderProgram) -> None:
        """Set those shared uniforms that ``program`` declares (unused ones are optimised away)."""
        if _APPLIED.get(id(program)) == self.serial:
            return
        values = {
            "u_view_proj": gl_mat(self.view_proj),
            "u_camera_pos": tuple(float(v) for v in self.camera_pos),
            "u_light_dir": tuple(float(v) for v in self.light_dir),
            "u_sun": tuple(self.sun),
            "u_sky": tuple(self.sky),
            "u_bounce": tuple(self.bounce),
            "u_fog_colour": tuple(self.fog_colour),
            "u_fog": tuple(self.fog),
        }
        names = program.uniforms
        for k, v in values.items():
            if k in names:
                program[k] = v
        _APPLIED[id(program)] = self.serial


class Drawable(Protocol):
    def draw(self, frame: FrameUniforms) -> None: ...


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


LIGHTING_GLSL = """
uniform vec3 u_camera_pos;
uniform vec3 u_light_dir;
uniform vec3 u_sun;
uniform vec3 u_sky;
uniform vec3 u_bounce;
uniform vec3 u_fog_colour;
uniform vec2 u_fog;

// Sun (diffuse + a Blinn highlight) and sky/ground hemisphere light on a surface point.
// Meant for vertex shaders: llvmpipe renders on the CPU, and per-vertex lighting with
// few varyings is what keeps a crowd at interactive rates there.
vec3 lit(vec3 albedo, vec3 n, vec3 world, float spec) {
    float d = max(dot(n, u_light_dir), 0.0);
    vec3 hemi = mix(u_bounce, u_sky, 0.5 + 0.5 * n.y);
    vec3 v = normalize(u_camera_pos - world);
    float s = max(dot(n, normalize(u_light_dir + v)), 0.0);
    s *= s; s *= s; s *= s; s *= s;  // ^16
    return albedo * (u_sun * d + hemi) + u_sun * (spec * s);
}

// Fog amount in [0, 1] between u_fog.x and u_fog.y metres from the camera.
float fog(vec3 world) {
    vec3 d = world - u_camera_pos;
    return clamp((sqrt(dot(d, d)) - u_fog.x) / (u_fog.y - u_fog.x), 0.0, 1.0);
}
"""

#: The world grid: a 1 m checker with darker cell borders. Cheap on purpose (llvmpipe shades
#: on the CPU): no derivatives; instead the vertex shader fades the lines out with distance,
#: where they would alias. ``grid_uv`` picks the plane to project on (vertex side).
GRID_GLSL = """
float grid(vec2 p, float line) {
    vec2 f = abs(fract(p) - 0.5);
    vec2 c = floor(p);
    float checker = mod(c.x + c.y, 2.0) < 0.5 ? 1.0 : 0.9;
    return checker * (max(f.x, f.y) > 0.47 ? 1.0 - line : 1.0);
}
"""

GRID_UV_GLSL = """
vec2 grid_uv(vec3 world, vec3 n) {
    return abs(n.y) > 0.6 ? world.xz : (abs(n.x) > abs(n.z) ? world.zy : world.xy);
}
float grid_line(vec3 world) {
    return 0.28 * (1.0 - smoothstep(12.0, 30.0, distance(world, u_camera_pos)));
}
"""

_INSTANCE_INPUTS = """
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 i_m0;
layout(location = 3) in vec4 i_m1;
layout(location = 4) in vec4 i_m2;
layout(location = 5) in vec4 i_m3;
layout(location = 6) in vec4 i_colour;
layout(location = 7) in vec4 i_params;
uniform mat4 u_view_proj;
"""

_INSTANCE_PLACE = """
    mat4 m = mat4(i_m0, i_m1, i_m2, i_m3);
    float s = mix(1.0, i_params.x, clamp(a_pos.y, 0.0, 1.0));  // taper: narrow the top ring
    vec4 w = m * vec4(a_pos.x * s, a_pos.y, a_pos.z * s, 1.0);
    mat3 b = mat3(m);  // orthogonal columns: the inverse transpose is b with columns over squared length
    vec3 n = normalize(b * (a_normal / vec3(dot(b[0], b[0]), dot(b[1], b[1]), dot(b[2], b[2]))));
    gl_Position = u_view_proj * w;
"""

#: Instanced meshes, lit per vertex; params.z mixes toward the flat colour (emissive).
LIT_VS = """#version 330 core
""" + _INSTANCE_INPUTS + """
out vec4 v_colour;
""" + LIGHTING_GLSL + """
void main() {
""" + _INSTANCE_PLACE + """
    vec3 c = mix(lit(i_colour.rgb, n, w.xyz, 0.35), i_colour.rgb, i_params.z);
    v_colour = vec4(mix(c, u_fog_colour, fog(w.xyz)), i_colour.a);
}
"""

#: The same for far, coarse meshes: no highlight (the compiler drops its maths).
LIT_LO_VS = LIT_VS.replace("lit(i_colour.rgb, n, w.xyz, 0.35)", "lit(i_colour.rgb, n, w.xyz, 0.0)")

LIT_FS = """#version 330 core
in vec4 v_colour;
out vec4 frag;
void main() { frag = v_colour; }
"""

#: Instanced meshes with the world grid (params.y = grid strength): static level pieces.
GRID_VS = """#version 330 core
""" + _INSTANCE_INPUTS + """
out vec3 v_lit;
out vec3 v_fogged;
out vec2 v_uv;
out float v_line;
out float v_grid;
""" + LIGHTING_GLSL + GRID_UV_GLSL + """
void main() {
""" + _INSTANCE_PLACE + """
    float f = fog(w.xyz);
    v_lit = lit(i_colour.rgb, n, w.xyz, 0.1) * (1.0 - f);
    v_fogged = u_fog_colour * f;
    v_uv = grid_uv(w.xyz, n);
    v_line = grid_line(w.xyz);
    v_grid = i_params.y;
}
"""

GRID_FS = """#version 330 core
in vec3 v_lit;
in vec3 v_fogged;
in vec2 v_uv;
in float v_line;
in float v_grid;
out vec4 frag;
""" + GRID_GLSL + """
void main() {
    frag = vec4(v_lit * mix(1.0, grid(v_uv, v_line), v_grid) + v_fogged, 1.0);
}
"""

TERRAIN_VS = """#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
uniform mat4 u_view_proj;
uniform vec3 u_grass;
uniform vec3 u_cliff;
out vec3 v_lit;
out float v_fog;  // the fog colour is a uniform: one float to interpolate, not three
out vec2 v_uv;
out float v_line;
""" + LIGHTING_GLSL + GRID_UV_GLSL + """
void main() {
    float steep = 1.0 - smoothstep(0.55, 0.8, a_normal.y);
    vec3 albedo = mix(u_grass * (0.92 + 0.08 * clamp(a_pos.y * 0.5, -1.0, 1.0)), u_cliff, steep);
    float f = fog(a_pos);
    v_lit = lit(albedo, a_normal, a_pos, 0.0) * (1.0 - f);
    v_fog = f;
    v_uv = a_pos.xz;  // cliffs show the ground grid stretched down their faces, which reads fine
    v_line = grid_line(a_pos);
    gl_Position = u_view_proj * vec4(a_pos, 1.0);
}
"""

TERRAIN_FS = """#version 330 core
in vec3 v_lit;
in float v_fog;
uniform vec3 u_fog_colour;
in vec2 v_uv;
in float v_line;
out vec4 frag;
""" + GRID_GLSL + """
void main() {
    frag = vec4(v_lit * grid(v_uv, v_line) + u_fog_colour * v_fog, 1.0);
}
"""

SHADOW_VS = """#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec4 i_m0;
layout(location = 3) in vec4 i_m1;
layout(location = 4) in vec4 i_m2;
layout(location = 5) in vec4 i_m3;
layout(location = 6) in vec4 i_colour;
uniform mat4 u_view_proj;
out float v_alpha;
void main() {
    mat4 m = mat4(i_m0, i_m1, i_m2, i_m3);
    // Opaque-ish centre, clear rim: interpolated across the fan, so no fragment maths.
    v_alpha = i_colour.a * (1.0 - a_normal.x);
    gl_Position = u_view_proj * (m * vec4(a_pos, 1.0));
}
"""

SHADOW_FS = """#version 330 core
in float v_alpha;
out vec4 frag;
void main() {
    frag = vec4(0.05, 0.05, 0.08, v_alpha);
}
"""

LINE_VS = """#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec4 a_colour;
uniform mat4 u_view_proj;
out vec4 v_colour;
void main() {
    v_colour = a_colour;
    gl_Position = u_view_proj * vec4(a_pos, 1.0);
}
"""

#: Lines are coloured per vertex, like lit meshes: the same pass-through fragment shader.
LINE_FS = LIT_FS

SKY_VS = """#version 330 core
uniform mat4 u_inv_view_proj;
uniform vec3 u_light_dir;
uniform float u_ray_scale;  // 1 / length of the view ray through the screen centre
out float v_up;
out float v_sun;
void main() {
    vec2 p = vec2((gl_VertexID == 1) ? 3.0 : -1.0, (gl_VertexID == 2) ? 3.0 : -1.0);
    // Near- and far-plane points have a constant w across the screen, so the view ray
    // between them is affine in screen position: its height and its dot with the sun
    // interpolate exactly, and the fragment shader only blends.
    vec4 a = u_inv_view_proj * vec4(p, -1.0, 1.0);
    vec4 b = u_inv_view_proj * vec4(p, 1.0, 1.0);
    vec3 d = b.xyz / b.w - a.xyz / a.w;
    v_up = d.y * u_ray_scale;
    v_sun = dot(d, u_light_dir) * u_ray_scale;
    gl_Position = vec4(p, 1.0, 1.0);
}
"""

SKY_FS = """#version 330 core
in float v_up;
in float v_sun;
out vec4 frag;
uniform vec3 u_zenith;
uniform vec3 u_horizon;
void main() {
    float sun = clamp(v_sun, 0.0, 1.0);
    float up = clamp(v_up * 2.5, 0.0, 1.0);
    frag = vec4(mix(u_horizon, u_zenith, up * (2.0 - up)) + vec3(0.3, 0.25, 0.15) * sun * sun * sun, 1.0);
}
"""


def program(vs: str, fs: str) -> ShaderProgram:
    return ShaderProgram(Shader(vs, "vertex"), Shader(fs, "fragment"))


def _buffer(target, data: np.ndarray, usage=gl.GL_STATIC_DRAW) -> gl.GLuint:
    buf = gl.GLuint()
    gl.glGenBuffers(1, ctypes.byref(buf))
    gl.glBindBuffer(target, buf)
    gl.glBufferData(target, data.nbytes, data.ctypes.data, usage)
    return buf


def _mesh_vao(mesh: Mesh):
    vao = gl.GLuint()
    gl.glGenVertexArrays(1, ctypes.byref(vao))
    gl.glBindVertexArray(vao)
    vbo = _buffer(gl.GL_ARRAY_BUFFER, mesh.vertices)
    for loc, off in ((0, 0), (1, 12)):
        gl.glEnableVertexAttribArray(loc)
        gl.glVertexAttribPointer(loc, 3, gl.GL_FLOAT, gl.GL_FALSE, 24, ctypes.c_void_p(off))
    ebo = _buffer(gl.GL_ELEMENT_ARRAY_BUFFER, mesh.indices)
    return vao, vbo, ebo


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
