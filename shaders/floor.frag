#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

layout(set = 0, binding = 1) uniform sampler2D checker;
layout(location = 0) in vec4 near_point;
layout(location = 1) in vec4 far_point;
layout(location = 0) out vec4 out_color;

// The floor plane y = floor height, all of it: each pixel's view ray meets it (or not, above
// the horizon) and writes that point's depth. Far away it fades into the sky's horizon
// colour, which is the sky's own colour at the horizon, so no edge shows.
void main() {
    vec3 start = near_point.xyz / near_point.w;
    vec3 ray = far_point.xyz / far_point.w - start;
    float height = frame.floor_params.x;
    // Rays that go down from above the floor meet it; the others are the sky. The misses
    // still get a point (far along the ray) so that the derivatives below stay defined.
    bool meets = ray.y < 0.0 && start.y > height;
    float along = meets ? (height - start.y) / ray.y : 1.0e6;
    vec3 world_position = start + ray * along;
    // The texture holds 2 x 2 squares.
    vec2 uv = world_position.xz / (2.0 * frame.floor_params.y);
    vec2 uv_dx = dFdx(uv);
    vec2 uv_dy = dFdy(uv);
    if (!meets) {
        discard;
    }
    vec4 clip = frame.clip_from_world * vec4(world_position, 1.0);
    gl_FragDepth = clamp(clip.z / clip.w, 0.0, 1.0);
    float distance_to_camera = length(world_position - frame.camera_position.xyz);
    float fade = smoothstep(0.35, 1.0, distance_to_camera / frame.camera_position.w);
    // Past the fade the floor is the horizon's colour: no texture or shadow to look up.
    if (fade >= 1.0) {
        out_color = vec4(SKY_HORIZON, 1.0);
        return;
    }
    vec3 albedo = textureGrad(checker, uv, uv_dx, uv_dy).rgb;
    vec3 lit = shade(albedo, vec3(0.0, 1.0, 0.0), sun_visibility(world_position));
    out_color = vec4(mix(lit, SKY_HORIZON, fade), 1.0);
}
