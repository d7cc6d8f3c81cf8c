#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

layout(set = 0, binding = 1) uniform sampler2D checker;
layout(location = 0) in vec3 world_position;
layout(location = 0) out vec4 out_color;

void main() {
    float distance_to_camera = length(world_position - frame.camera_position.xyz);
    float fade = smoothstep(0.35, 1.0, distance_to_camera / frame.camera_position.w);
    // Past the fade the floor is the horizon's colour: no texture or shadow to look up.
    if (fade >= 1.0) {
        out_color = vec4(SKY_HORIZON, 1.0);
        return;
    }
    // The texture holds 2 x 2 squares.
    vec2 uv = world_position.xz / (2.0 * frame.floor_params.y);
    vec3 albedo = texture(checker, uv).rgb;
    vec3 lit = shade(albedo, vec3(0.0, 1.0, 0.0), sun_visibility(world_position));
    out_color = vec4(mix(lit, SKY_HORIZON, fade), 1.0);
}
