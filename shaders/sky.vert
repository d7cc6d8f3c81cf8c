#version 450

layout(location = 0) out float height_on_screen;

// One triangle that covers the screen.
void main() {
    vec2 position = vec2(float((gl_VertexIndex << 1) & 2), float(gl_VertexIndex & 2)) * 2.0 - 1.0;
    // Vulkan clip space: y = -1 is the top of the screen.
    height_on_screen = 0.5 - 0.5 * position.y;
    gl_Position = vec4(position, 1.0, 1.0);
}
