#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

layout(location = 0) out vec3 world_position;

// Two triangles covering the floor square, from the vertex index alone.
const vec2 CORNERS[6] = vec2[](
    vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(1.0, 1.0),
    vec2(-1.0, -1.0), vec2(1.0, 1.0), vec2(-1.0, 1.0));

void main() {
    vec2 corner = CORNERS[gl_VertexIndex] * frame.floor_params.z;
    world_position = vec3(frame.floor_center.x + corner.x, frame.floor_params.x, frame.floor_center.z + corner.y);
    gl_Position = frame.clip_from_world * vec4(world_position, 1.0);
}
