#version 450
#extension GL_GOOGLE_include_directive : require
#include "frame.glsl"

layout(location = 0) in vec3 world_normal;
layout(location = 1) in vec4 base_color;
layout(location = 2) in vec3 world_position;
layout(location = 0) out vec4 out_color;

// A 4x4 ordered-dither threshold for the pixel: a colour with alpha below 1 (a ghost) covers
// that share of the pixels in a fixed screen pattern, so that the picture is stable frame to
// frame and needs no sorting.
float dither_threshold(vec2 pixel) {
    const float bayer[16] = float[16](
        0.0, 8.0, 2.0, 10.0,
        12.0, 4.0, 14.0, 6.0,
        3.0, 11.0, 1.0, 9.0,
        15.0, 7.0, 13.0, 5.0);
    ivec2 cell = ivec2(mod(floor(pixel), 4.0));
    return (bayer[cell.y * 4 + cell.x] + 0.5) / 16.0;
}

void main() {
    if (base_color.a < 1.0 && base_color.a <= dither_threshold(gl_FragCoord.xy)) {
        discard;
    }
    vec3 normal = normalize(world_normal);
    // Faces turned from the sun get no sun anyway; only lit faces look the shadow map up.
    float facing = dot(normal, frame.sun_direction.xyz);
    float visibility = facing > 0.0 ? sun_visibility(world_position) : 1.0;
    out_color = vec4(shade(base_color.rgb, normal, visibility), 1.0);
}
