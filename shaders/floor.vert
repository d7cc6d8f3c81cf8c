#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

// The points of the near and far planes under this vertex, in homogeneous world space (linear
// across the screen, so they interpolate exactly).
layout(location = 0) out vec4 near_point;
layout(location = 1) out vec4 far_point;

// Two triangles covering the screen: the floor is the whole plane, cast per pixel.
const vec2 CORNERS[6] = vec2[](
    vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(1.0, 1.0),
    vec2(-1.0, -1.0), vec2(1.0, 1.0), vec2(-1.0, 1.0));

void main() {
    vec2 corner = CORNERS[gl_VertexIndex];
    near_point = frame.world_from_clip * vec4(corner, 0.0, 1.0);
    far_point = frame.world_from_clip * vec4(corner, 1.0, 1.0);
    gl_Position = vec4(corner, 0.5, 1.0);
}
