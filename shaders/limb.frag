#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

layout(location = 0) in vec3 world_normal;
layout(location = 1) in vec4 base_color;
layout(location = 2) in vec3 world_position;
layout(location = 0) out vec4 out_color;

void main() {
    vec3 normal = normalize(world_normal);
    // Faces turned from the sun get no sun anyway; only lit faces look the shadow map up.
    float facing = dot(normal, frame.sun_direction.xyz);
    float visibility = facing > 0.0 ? sun_visibility(world_position) : 1.0;
    out_color = vec4(shade(base_color.rgb, normal, visibility), 1.0);
}
