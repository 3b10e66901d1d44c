"""GLSL for the character: skinning and morphs in the vertex shader, skin
lighting and the shader parameters' effects in the fragment shader."""

from __future__ import annotations

from embr_kernel.output import shading

MAX_MORPHS = 48  # active (non-zero) morphs per draw
MAX_JOINTS = 256  # joint matrices are a uniform array (256 mat4 = 4096 components, well within GL's limits)
MORPH_TEXTURE_WIDTH = 2048

VERTEX = (
    """
#version 330
uniform mat4 view_projection;
uniform mat4 joint_matrices[MAX_JOINTS];  // skinning matrices: bind space → world
uniform sampler2D morph_deltas;     // morph m, vertex v at (v % W, m * rows + v / W)
uniform int morph_rows;
uniform int morph_count;
uniform int morph_index[MAX_MORPHS];
uniform float morph_weight[MAX_MORPHS];

in vec3 position;
in vec3 normal;
in vec2 uv;
in vec4 joints;
in vec4 weights;
in vec4 masks;

out vec3 v_position;
out vec3 v_normal;
out vec2 v_uv;
out vec4 v_masks;

mat4 joint(float index) { return joint_matrices[int(index + 0.5)]; }

void main() {
    vec3 p = position;
    int v = gl_VertexID;
    for (int i = 0; i < morph_count; ++i) {
        ivec2 at = ivec2(v % MORPH_TEXTURE_WIDTH, morph_index[i] * morph_rows + v / MORPH_TEXTURE_WIDTH);
        p += morph_weight[i] * texelFetch(morph_deltas, at, 0).xyz;
    }
    mat4 skin = weights.x * joint(joints.x) + weights.y * joint(joints.y)
              + weights.z * joint(joints.z) + weights.w * joint(joints.w);
    vec4 world = skin * vec4(p, 1.0);
    v_position = world.xyz;
    v_normal = mat3(skin) * normal;
    v_uv = uv;
    v_masks = masks;
    gl_Position = view_projection * world;
}
""".replace("MAX_MORPHS", str(MAX_MORPHS))
    .replace("MORPH_TEXTURE_WIDTH", str(MORPH_TEXTURE_WIDTH))
    .replace("MAX_JOINTS", str(MAX_JOINTS))
)

FRAGMENT = """
#version 330
uniform sampler2D base_texture;
uniform vec4 base_color;
uniform float roughness;
uniform vec3 eye;
uniform float effect_value[4];

in vec3 v_position;
in vec3 v_normal;
in vec2 v_uv;
in vec4 v_masks;
out vec4 fragment;

// A soft three-point rig that suits skin: warm key from the front left and above, cool fill from
// the front right, a rim light from behind, and a sky/ground ambient.
const vec3 KEY_DIRECTION = normalize(vec3(0.70, -0.60, 0.50));
const vec3 KEY_COLOR = vec3(1.00, 0.95, 0.88) * 1.20;
const vec3 FILL_DIRECTION = normalize(vec3(-0.75, -0.55, 0.15));
const vec3 FILL_COLOR = vec3(0.70, 0.78, 0.95) * 0.25;
const vec3 RIM_DIRECTION = normalize(vec3(-0.2, 0.9, 0.5));
const vec3 RIM_COLOR = vec3(1.0, 1.0, 1.0) * 0.8;
const vec3 SKY = vec3(0.24, 0.26, 0.30);
const vec3 GROUND = vec3(0.10, 0.09, 0.08);

vec3 to_linear(vec3 c) { return c * c; }  // gamma 2: close to sRGB, and cheap on a software rasteriser

float wrap_diffuse(vec3 n, vec3 l, float wrap) { return max((dot(n, l) + wrap) / (1.0 + wrap), 0.0); }

void main() {
    vec3 n = normalize(v_normal);
    vec3 view = normalize(eye - v_position);
    if (!gl_FrontFacing) n = -n;
    vec3 colour = to_linear(texture(base_texture, v_uv).rgb * base_color.rgb);
EFFECTS
    float shininess = mix(60.0, 8.0, roughness);
    float specular_strength = mix(0.12, 0.02, roughness);
    vec3 light = mix(GROUND, SKY, 0.5 + 0.5 * n.z)
               + KEY_COLOR * wrap_diffuse(n, KEY_DIRECTION, 0.35)
               + FILL_COLOR * wrap_diffuse(n, FILL_DIRECTION, 0.35)
               + RIM_COLOR * 0.25 * max(dot(n, RIM_DIRECTION), 0.0);
    float key_specular = dot(n, KEY_DIRECTION) > 0.0
        ? pow(max(dot(n, normalize(KEY_DIRECTION + view)), 0.0), shininess) : 0.0;
    vec3 specular = KEY_COLOR * key_specular * specular_strength;
    float facing = 1.0 - max(dot(n, view), 0.0);
    float rim = facing * facing * facing * 0.10;
    vec3 result = colour * light + specular + colour * rim * RIM_COLOR * 0.5;
    float luminance = dot(result, vec3(0.2126, 0.7152, 0.0722));
    result *= (1.6 / (luminance + 1.0));   // a soft shoulder on luminance keeps the skin's saturation
    fragment = vec4(sqrt(clamp(result, 0.0, 1.0)), 1.0);
}
"""


def fragment_shader(effects: list[str]) -> str:
    """The fragment shader with each shader parameter's effect, in order (at most 4)."""
    blocks = []
    for i, code in enumerate(effects):
        blocks.append(f"    {{ float value = effect_value[{i}]; float mask = v_masks[{i}]; {code} }}")
    return FRAGMENT.replace("EFFECTS", "\n".join(blocks))


def effect_code(parameter) -> str | None:
    """GLSL for a character's shader parameter: its own, or the built-in of that name."""
    return parameter.glsl or shading.GLSL.get(parameter.name)


OVERLAY_VERTEX = """
#version 330
uniform vec4 rectangle;  // x, y, width, height in clip space
in vec2 corner;
out vec2 v_uv;
void main() {
    v_uv = vec2(corner.x, 1.0 - corner.y);
    gl_Position = vec4(rectangle.xy + corner * rectangle.zw, 0.0, 1.0);
}
"""

OVERLAY_FRAGMENT = """
#version 330
uniform sampler2D text;
in vec2 v_uv;
out vec4 fragment;
void main() { vec4 c = texture(text, v_uv); if (c.a < 0.5) discard; fragment = c; }
"""
