#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

layout(location = 0) in vec4 near_point;
layout(location = 1) in vec4 far_point;
layout(location = 0) out vec4 out_color;

// The sky by the direction of the view ray, so that its horizon colour meets the floor's
// faded edge exactly at the horizon.
void main() {
    vec3 direction = far_point.xyz / far_point.w - near_point.xyz / near_point.w;
    out_color = vec4(sky_color(normalize(direction)), 1.0);
}
