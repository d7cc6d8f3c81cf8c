#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

layout(location = 0) in vec3 world_normal;
layout(location = 1) in vec4 base_color;
layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(shade(base_color.rgb, normalize(world_normal)), 1.0);
}
