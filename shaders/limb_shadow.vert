#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

// The limb boxes seen from the sun, depth only.
layout(location = 0) in vec3 box_position;
layout(location = 2) in vec4 world_from_box_0;
layout(location = 3) in vec4 world_from_box_1;
layout(location = 4) in vec4 world_from_box_2;
layout(location = 5) in vec4 world_from_box_3;

void main() {
    mat4 world_from_box = mat4(world_from_box_0, world_from_box_1, world_from_box_2, world_from_box_3);
    gl_Position = frame.light_from_world * (world_from_box * vec4(box_position, 1.0));
}
