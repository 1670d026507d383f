"""GPU linear-blend skinning for rigged creatures (imported glTF models or generated meshes).

A :class:`SkinnedModel` uploads a :class:`ecs_loco.gltf.rig.Rig`'s meshes
once (positions, normals, UVs, four joint indices and weights per vertex,
base-colour texture) and draws any number of poses of it: each pose is
``(N, 4, 4)`` world joint matrices, times the rig's inverse bind matrices,
sent as ``uniform mat4 u_bones[N]`` (OpenGL 3.3 core). Lighting is a simple
sun-plus-ambient lambert term.

Poses come from the locomotion world (:func:`procedural_matrices`: the legs'
joints from IK, the rest of the skeleton in bind pose relative to the body)
or from the model's own clip (:func:`clip_matrices`). Import this module only
after ``pyglet.options['headless']`` is settled.

A drawable for the demo's scene: ``draw(frame)`` reads ``frame.view_proj``
(4, 4) and, if present, ``frame.light_dir``; it leaves GL as it found it
(program 0, VAO 0, depth test on).
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass, field

import numpy as np
from pyglet import gl
from pyglet.graphics.shader import Shader, ShaderProgram

from ecs_loco.components import Transform
from ecs_loco.gltf.rig import Rig, clip_joint_matrices, solved_joint_matrices

__all__ = [
    "MAX_BONES",
    "ModelShowcase",
    "SkinFrame",
    "SkinnedModel",
    "clip_matrices",
    "procedural_matrices",
    "view_projection",
    "walk_clip_name",
]

#: Largest skeleton one draw call skins (uniform storage: 16 floats per bone).
MAX_BONES = 256
_FLOATS = 3 + 3 + 2 + 4 + 4

_VS = """#version 330 core
layout(location = 0) in vec3 a_pos;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in vec4 a_joints;
layout(location = 4) in vec4 a_weights;
uniform mat4 u_view_proj;
uniform mat4 u_bones[%d];
out vec3 v_normal;
out vec2 v_uv;
void main() {
    mat4 skin = a_weights.x * u_bones[int(a_joints.x)] + a_weights.y * u_bones[int(a_joints.y)]
              + a_weights.z * u_bones[int(a_joints.z)] + a_weights.w * u_bones[int(a_joints.w)];
    vec4 world = skin * vec4(a_pos, 1.0);
    v_normal = mat3(skin) * a_normal;
    v_uv = a_uv;
    gl_Position = u_view_proj * world;
}
"""

_FS = """#version 330 core
in vec3 v_normal;
in vec2 v_uv;
uniform sampler2D u_texture;
uniform vec4 u_base_color;
uniform vec3 u_light_dir;
uniform float u_ambient;
out vec4 frag;
void main() {
    vec3 n = normalize(v_normal);
    float diffuse = max(dot(n, u_light_dir), 0.0);
    vec4 albedo = texture(u_texture, v_uv) * u_base_color;
    frag = vec4(albedo.rgb * (u_ambient + (1.0 - u_ambient) * diffuse), 1.0);
}
"""


@dataclass
class SkinFrame:
    """The little a skinned draw needs from a frame: ``view_proj`` (4, 4) and a unit ``light_dir`` toward the sun."""

    view_proj: np.ndarray
    light_dir: np.ndarray = field(default_factory=lambda: np.array([0.45, 0.8, 0.3]) / np.linalg.norm([0.45, 0.8, 0.3]))


class _Part:
    def __init__(self, part) -> None:
        V = len(part.positions)
        data = np.zeros((V, _FLOATS), np.float32)
        data[:, 0:3] = part.positions
        data[:, 3:6] = part.normals
        data[:, 6:8] = part.uvs
        data[:, 8:12] = part.joints
        data[:, 12:16] = part.weights
        idx = np.ascontiguousarray(part.indices, np.uint32)
        self.count = len(idx)
        self.base_color = tuple(float(c) for c in part.base_color)
        vao, vbo, ebo = gl.GLuint(), gl.GLuint(), gl.GLuint()
        gl.glGenVertexArrays(1, ctypes.byref(vao))
        gl.glGenBuffers(1, ctypes.byref(vbo))
        gl.glGenBuffers(1, ctypes.byref(ebo))
        self.vao, self.vbo, self.ebo = vao, vbo, ebo
        gl.glBindVertexArray(vao)
        gl.glBindBuffer(gl.GL_ARRAY_BUFFER, vbo)
        gl.glBufferData(gl.GL_ARRAY_BUFFER, data.nbytes, data.ctypes.data, gl.GL_STATIC_DRAW)
        stride = _FLOATS * 4
        for loc, (offset, size) in enumerate(((0, 3), (3, 3), (6, 2), (8, 4), (12, 4))):
            gl.glEnableVertexAttribArray(loc)
            gl.glVertexAttribPointer(loc, size, gl.GL_FLOAT, gl.GL_FALSE, stride, ctypes.c_void_p(offset * 4))
        gl.glBindBuffer(gl.GL_ELEMENT_ARRAY_BUFFER, ebo)
        gl.glBufferData(gl.GL_ELEMENT_ARRAY_BUFFER, idx.nbytes, idx.ctypes.data, gl.GL_STATIC_DRAW)
        gl.glBindVertexArray(0)
        image = part.image if part.image is not None else np.full((1, 1, 4), 255, np.uint8)
        image = np.ascontiguousarray(image, np.uint8)
        tex = gl.GLuint()
        gl.glGenTextures(1, ctypes.byref(tex))
        self.texture = tex
        gl.glBindTexture(gl.GL_TEXTURE_2D, tex)
        # glTF UVs start at the image's top-left and so does the first uploaded row: no flip.
        gl.glPixelStorei(gl.GL_UNPACK_ALIGNMENT, 1)
        gl.glTexImage2D(gl.GL_TEXTURE_2D, 0, gl.GL_RGBA8, image.shape[1], image.shape[0], 0, gl.GL_RGBA,
                        gl.GL_UNSIGNED_BYTE, image.ctypes.data)
        gl.glGenerateMipmap(gl.GL_TEXTURE_2D)
        gl.glTexParameteri(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_MIN_FILTER, gl.GL_LINEAR_MIPMAP_LINEAR)
        gl.glTexParameteri(gl.GL_TEXTURE_2D, gl.GL_TEXTURE_MAG_FILTER, gl.GL_LINEAR)
        gl.glBindTexture(gl.GL_TEXTURE_2D, 0)

    def delete(self) -> None:
        gl.glDeleteVertexArrays(1, ctypes.byref(self.vao))
        gl.glDeleteBuffers(1, ctypes.byref(self.vbo))
        gl.glDeleteBuffers(1, ctypes.byref(self.ebo))
        gl.glDeleteTextures(1, ctypes.byref(self.texture))


class SkinnedModel:
    """A rig's meshes on the GPU, drawn at any number of poses per frame.

    ``poses`` (set it, or pass to :meth:`draw`) is ``(C, N, 4, 4)`` world
    joint matrices, one skeleton per creature. Raises ValueError for a rig of
    more than :data:`MAX_BONES` joints or without meshes.
    """

    def __init__(self, rig: Rig, ambient: float = 0.35) -> None:
        if not isinstance(rig, Rig):
            raise TypeError(f"rig must be an ecs_loco.gltf.rig.Rig, got {type(rig).__name__}")
        if rig.joint_count > MAX_BONES:
            raise ValueError(f"rig has {rig.joint_count} joints; SkinnedModel skins at most {MAX_BONES}")
        if not rig.meshes:
            raise ValueError("rig has no meshes to draw")
        self.rig = rig
        self.ambient = float(ambient)
        self.program = ShaderProgram(Shader(_VS % rig.joint_count, "vertex"), Shader(_FS, "fragment"))
        self._bones_loc = gl.glGetUniformLocation(self.program.id, b"u_bones")
        self.parts = [_Part(p) for p in rig.meshes]
        self.poses = np.zeros((0, rig.joint_count, 4, 4))
        self._inverse_bind = rig.inverse_bind.astype(np.float64)

    def draw(self, frame, poses=None) -> None:
        poses = self.poses if poses is None else np.asarray(poses, np.float64)
        if poses.ndim == 3:
            poses = poses[None]
        if not len(poses):
            return
        # Skin matrices, column-major for GL: one upload per creature.
        skin = (poses @ self._inverse_bind[None]).transpose(0, 1, 3, 2).astype(np.float32)
        skin = np.ascontiguousarray(skin)
        p = self.program
        p.use()
        p["u_view_proj"] = tuple(float(v) for v in np.asarray(frame.view_proj, np.float64).T.ravel())
        light = getattr(frame, "light_dir", SkinFrame(np.eye(4)).light_dir)
        p["u_light_dir"] = tuple(float(v) for v in light)
        p["u_ambient"] = self.ambient
        p["u_texture"] = 0
        gl.glActiveTexture(gl.GL_TEXTURE0)
        n = self.rig.joint_count
        for part in self.parts:
            p["u_base_color"] = part.base_color
            gl.glBindTexture(gl.GL_TEXTURE_2D, part.texture)
            gl.glBindVertexArray(part.vao)
            for c in range(len(skin)):
                gl.glUniformMatrix4fv(self._bones_loc, n, gl.GL_FALSE, skin[c].ctypes.data_as(ctypes.POINTER(gl.GLfloat)))
                gl.glDrawElements(gl.GL_TRIANGLES, part.count, gl.GL_UNSIGNED_INT, ctypes.c_void_p(0))
        gl.glBindVertexArray(0)
        gl.glBindTexture(gl.GL_TEXTURE_2D, 0)
        p.stop()

    def delete(self) -> None:
        for part in self.parts:
            part.delete()
        self.parts = []


def procedural_matrices(sim, spec, bodies) -> np.ndarray:
    """World joint matrices ``(C, N, 4, 4)`` of procedural creatures of one ``spec``, from the packed world.

    ``sim`` the :class:`ecs_loco.Simulation` (after at least one tick),
    ``bodies`` the creatures' ids from ``sim.spawn``. One
    batched solve for all of them: the legs' bones follow their solved
    joints, the rest of the skeleton rides on the body.
    """
    from ecs_loco.components import Transform

    world = sim.world
    brow = sim.body_rows(list(bodies))
    rows = np.stack([np.flatnonzero(world.limb_body == b) for b in brow])
    T = world.body[Transform]
    names = tuple(l.name for l in spec.limbs)
    jmax = world.joints.shape[1]
    rest = np.zeros((len(names), jmax, 3))
    for i, l in enumerate(spec.limbs):
        r = np.asarray(l.rest_joints, np.float64)
        rest[i, : len(r)] = r
        rest[i, len(r):] = r[-1]
    return solved_joint_matrices(spec.rig, names, T.rotation[brow], T.position[brow], world.joints[rows], rest)


def clip_matrices(sim, spec, ids, clip: str) -> np.ndarray:
    """World joint matrices ``(C, N, 4, 4)`` of keyframe creatures (ids from ``sim.spawn_animated``) playing ``clip``."""
    from ecs_loco.components import KeyframeAnimation, Transform

    world = sim.world
    rows = sim.animated_rows(list(ids))
    A, T = world.animated[KeyframeAnimation], world.animated[Transform]
    return clip_joint_matrices(spec.rig, clip, A.time[rows], T.position[rows], T.yaw[rows])


def view_projection(eye, target, fov_deg: float = 45.0, aspect: float = 16 / 9, near: float = 0.05, far: float = 200.0):
    """A ``(4, 4)`` world-to-clip matrix: perspective times a look-at from ``eye`` to ``target`` (+Y up)."""
    eye, target = np.asarray(eye, np.float64), np.asarray(target, np.float64)
    f = target - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, [0.0, 1.0, 0.0])
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = s, u, -f
    view[:3, 3] = -view[:3, :3] @ eye
    t = 1.0 / np.tan(np.radians(fov_deg) / 2.0)
    proj = np.zeros((4, 4))
    proj[0, 0], proj[1, 1] = t / aspect, t
    proj[2, 2], proj[2, 3] = (far + near) / (near - far), 2.0 * far * near / (near - far)
    proj[3, 2] = -1.0
    return proj @ view


def walk_clip_name(spec) -> str:
    """The spec's own walking clip: "Walk" if present, else one whose name has "walk", else the first; else "walk" (baked)."""
    if "Walk" in spec.clips:
        return "Walk"
    walking = [n for n in spec.clips if "walk" in n.lower()]
    if walking:
        return walking[0]
    return next(iter(spec.clips), "walk")


#: Time constant (s) of the procedural copy's measured ground speed in :class:`ModelShowcase`.
SPEED_SMOOTHING_S = 0.5
#: Time (s) in which :class:`ModelShowcase`'s clip copy makes up the distance it trails the procedural copy by.
CATCH_UP_S = 0.5


class ModelShowcase:
    """A rigged model in a game: one copy walking procedurally, one playing the file's own walk beside it.

    The thesis's comparison, for an imported model. Both live in a private
    :class:`~ecs_loco.Simulation` on ``terrain`` (so a game's own creature
    renderer never sees them) that :meth:`tick` steps once per game tick;
    both walk straight ahead from (x, z) along ``heading_deg`` at the clip's
    clip's own speed (as far as its feet allow; the clip's playback rate
    follows the procedural copy's measured pace so they stay level), the
    keyframe one ``gap`` metres to the procedural one's left, and both start
    over after ``lap`` metres. :meth:`draw` draws both skinned
    (a scene drawable): the procedural copy with its living body
    (:meth:`ecs_loco.Simulation.bone_matrices`: legs from IK, spine, head and
    tail alive), optionally with the file's first clip layered on the bones
    that are not legs (:meth:`toggle_layer`), the clip copy as the file
    animates it.
    """

    def __init__(self, terrain, spec, x: float, z: float, heading_deg: float = 0.0, gap: float | None = None,
                 lap: float = 12.0, dt: float = 1.0 / 60.0) -> None:
        from ecs_loco import Simulation

        if getattr(spec, "rig", None) is None:
            raise ValueError(f"spec {spec.name!r} has no rig to draw (load it with ecs_loco.load_gltf)")
        self.spec = spec
        self.sim = Simulation(terrain, dt=dt, record_metrics=False)
        self.clip = walk_clip_name(spec)
        self.model = SkinnedModel(spec.rig)
        self.start = (float(x), float(z), float(heading_deg))
        width = max(2.0 * max(p.radii[0] for p in spec.parts), 0.5) if spec.parts else 1.0
        self.gap = float(gap) if gap is not None else 1.5 * width + 0.3
        self.lap = float(lap)
        self.proc = self.anim = None
        #: The beyond-the-thesis Body switches (``demo_game.features``) given to the procedural copy at every restart.
        self.features: dict[str, bool] = {}
        #: The file's first clip, the one :meth:`toggle_layer` layers on the procedural copy (None: no clips).
        self.layer_name: str | None = next(iter(spec.clips), None)
        #: Whether that clip is layered now (kept over restarts).
        self.layered = False
        self.restart()

    def restart(self) -> None:
        """Both copies back at the start."""
        x, z, h = self.start
        for e in (self.proc, self.anim):
            if e is not None:
                self.sim.despawn(e)
        yaw = np.radians(h)
        left = np.array([np.cos(yaw), -np.sin(yaw)]) * self.gap  # the body's +X in world x, z
        self.proc = self.sim.spawn(self.spec, x=x, z=z, heading_deg=h)
        if self.features:
            self.sim.set_params(self.proc, **self.features)
        self.anim = self.sim.spawn_animated(self.spec, self.clip, x=x + left[0], z=z + left[1], heading_deg=h)
        c = self.sim.clip(self.spec, self.clip)
        self._clip_speed = float(np.linalg.norm(c.cycle_motion) / max(c.duration, 1e-9))
        if self._clip_speed > 0:
            # Ask the procedural copy for the clip's own pace.
            weight = self.sim.params(self.proc)["body_weight"]
            self.sim.set_params(self.proc, movement_speed=min(self._clip_speed * weight, 1e3))
        self._speed = 0.0
        self._walked = self._played = 0.0  # metres the procedural copy walked and the clip played since the start
        self.sim.drive(self.proc, forward=1.0)
        if self.layered:  # the respawned copy is a new creature: give it the layer again
            self.sim.layer_clip(self.proc, self.layer_name)

    def toggle_layer(self) -> bool:
        """Layer the file's first clip on the procedural copy's non-leg bones, or take it off; returns whether on.

        Does nothing (returns False) for a model without clips.
        """
        if self.layer_name is None:
            return False
        self.layered = not self.layered
        self.sim.layer_clip(self.proc, self.layer_name if self.layered else None)
        return self.layered

    def centre(self) -> np.ndarray:
        """``(3,)`` the point between the two copies' bodies (world, metres): what a camera frames."""
        self.sim.sync()
        row = int(self.sim.animated_rows([self.anim])[0])
        anim = self.sim.world.animated[Transform].position[row]
        return 0.5 * (self.sim.pose(self.proc).body_position + anim)

    def span(self) -> float:
        """The largest extent (m) of the box around both copies' joints: how far back a camera must stand."""
        joints = self.poses()[:, :, :3, 3].reshape(-1, 3)
        return float(np.ptp(joints, axis=0).max())

    def set_features(self, features: dict[str, bool]) -> None:
        """Set the feature switches (Body fields) of the procedural copy, now and after every restart."""
        self.features = dict(features)
        if self.features:
            self.sim.set_params(self.proc, **self.features)

    def tick(self, n: int = 1) -> None:
        """Advance ``n`` ticks; the clip's playback rate follows the procedural copy's pace and position."""
        from ecs_loco.components import KeyframeAnimation

        for _ in range(int(n)):
            before = self.sim.pose(self.proc).body_position
            self.sim.step(1)
            p = self.sim.pose(self.proc).body_position
            # The procedural walk only goes as fast as its feet allow (stability, reach): the clip
            # is played at the same ground speed, and the smoothed speed's lag behind a quick start
            # is made up within CATCH_UP_S, so the two stay side by side.
            v = float(np.hypot(*(p - before)[[0, 2]])) / self.sim.dt
            self._walked += v * self.sim.dt
            a = self.sim.dt / (self.sim.dt + SPEED_SMOOTHING_S)
            self._speed += a * (v - self._speed)
            if self._clip_speed > 0:
                w = self.sim.world
                row = int(self.sim.animated_rows([self.anim])[0])
                rates = w.animated[KeyframeAnimation].rate
                self._played += float(rates[row]) * self._clip_speed * self.sim.dt
                wanted = self._speed + (self._walked - self._played) / CATCH_UP_S
                rates[row] = float(np.clip(wanted / self._clip_speed, 0.0, 2.0))
            if np.hypot(p[0] - self.start[0], p[2] - self.start[1]) > self.lap:
                self.restart()

    def poses(self) -> np.ndarray:
        """``(2, N, 4, 4)`` world joint matrices: the procedural copy (living body), then the clip copy."""
        self.sim.pose(self.proc)  # brings the packed columns up to date after a respawn
        if self.clip in self.spec.clips:
            anim = self.sim.bone_matrices(self.anim)[None]
        else:  # a model without clips plays the baked walk, which is not one of the rig's clips
            anim = clip_matrices(self.sim, self.spec, [self.anim], self.clip)
        return np.concatenate([self.sim.bone_matrices(self.proc)[None], anim])

    def draw(self, frame) -> None:
        self.model.draw(frame, self.poses())

    def close(self) -> None:
        self.model.delete()
        self.sim.close()
