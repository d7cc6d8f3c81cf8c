#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

// The points of the near and far planes under this vertex, in homogeneous world space (linear
// across the screen, so they interpolate exactly).
layout(location = 0) out vec4 near_point;
layout(location = 1) out vec4 far_point;

// One triangle that covers the screen.
void main() {
    vec2 position = vec2(float((gl_VertexIndex << 1) & 2), float(gl_VertexIndex & 2)) * 2.0 - 1.0;
    near_point = frame.world_from_clip * vec4(position, 0.0, 1.0);
    far_point = frame.world_from_clip * vec4(position, 1.0, 1.0);
    gl_Position = vec4(position, 1.0, 1.0);
}
