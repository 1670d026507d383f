"""What every drawable of the demo shares: the frame's uniforms, the drawable protocol, buffers and programs.

Import this only after ``pyglet.options['headless']`` is settled (importing
``pyglet.graphics`` opens a shadow window).
"""

from __future__ import annotations

import ctypes
import itertools
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from pyglet import gl
from pyglet.graphics.shader import Shader, ShaderProgram

from demo_game.meshes import Mesh
from demo_game.transforms import gl_mat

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
