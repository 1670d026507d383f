"""The demo's GLSL 3.30 shaders: the shared lighting model and each drawable's vertex and fragment stages.

Every lit shader pastes :data:`LIGHTING_GLSL` (its uniforms are those of
:class:`demo_game.gl_base.FrameUniforms`), so whatever it draws is lit and
fogged like the rest of the scene. Instanced shaders read the instance row
layout of :mod:`demo_game.instances` through ``_INSTANCE_INPUTS``.
"""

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
