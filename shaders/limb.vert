#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

// A corner of the unit cube [-0.5, 0.5]^3 and its face normal.
layout(location = 0) in vec3 box_position;
layout(location = 1) in vec3 box_normal;
// Per instance: the box's transform and colour.
layout(location = 2) in vec4 world_from_box_0;
layout(location = 3) in vec4 world_from_box_1;
layout(location = 4) in vec4 world_from_box_2;
layout(location = 5) in vec4 world_from_box_3;
layout(location = 6) in vec4 color;

layout(location = 0) out vec3 world_normal;
layout(location = 1) out vec4 base_color;
layout(location = 2) out vec3 world_position;

void main() {
    mat4 world_from_box = mat4(world_from_box_0, world_from_box_1, world_from_box_2, world_from_box_3);
    vec4 position = world_from_box * vec4(box_position, 1.0);
    // A box is rotated and scaled along its own axes, so the inverse transpose turns a face
    // normal (a box axis) the same way as the transform itself; spheres scale evenly.
    world_normal = normalize(mat3(world_from_box) * box_normal);
    base_color = color;
    world_position = position.xyz;
    gl_Position = frame.clip_from_world * position;
}
