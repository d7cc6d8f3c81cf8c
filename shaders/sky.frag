#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

layout(location = 0) in float height_on_screen;
layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(mix(SKY_HORIZON, SKY_ZENITH, clamp(height_on_screen, 0.0, 1.0)), 1.0);
}
