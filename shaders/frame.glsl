// Per-frame values shared by every pipeline (a uniform buffer), the shadow map, and lighting.
layout(set = 0, binding = 0) uniform Frame {
    mat4 clip_from_world;
    // The sun's shadow-map clip space.
    mat4 light_from_world;
    // xyz: unit vector towards the sun; w: sun strength.
    vec4 sun_direction;
    // xyz: camera position; w: distance at which the floor has faded into the horizon.
    vec4 camera_position;
    // x: floor height; y: checker square size; zw: unused.
    vec4 floor_params;
    // The inverse of clip_from_world, to cast the rays of the sky and the floor.
    mat4 world_from_clip;
    // x: shadow map size in texels; y: depth bias in shadow-map depth units; zw: unused.
    vec4 shadow_params;
} frame;

layout(set = 0, binding = 2) uniform sampler2D shadow_map;

const vec3 SKY_ZENITH = vec3(0.20, 0.36, 0.66);
const vec3 SKY_HORIZON = vec3(0.70, 0.78, 0.86);
const vec3 GROUND_BOUNCE = vec3(0.30, 0.27, 0.23);
const vec3 SUN_COLOR = vec3(1.00, 0.95, 0.86);

// The sky's colour in the direction `direction` (unit): the horizon's colour at and below the
// horizon, rising to the zenith's.
vec3 sky_color(vec3 direction) {
    return mix(SKY_HORIZON, SKY_ZENITH, 1.0 - exp(-30.0 * max(direction.y, 0.0)));
}

// How much of the sun reaches this point: 1 lit, 0 in shadow, soft in between. Percentage-
// closer filtering by hand (depth formats cannot be filtered linearly everywhere): three by
// three bilinear taps, which weigh a four by four block of texels, read as four gathers of
// two by two texels (the sampler clamps to the edge).
float sun_visibility(vec3 world_position) {
    vec4 light = frame.light_from_world * vec4(world_position, 1.0);
    vec3 ndc = light.xyz / light.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))) || ndc.z >= 1.0) {
        return 1.0;
    }
    float size = frame.shadow_params.x;
    float depth = ndc.z - frame.shadow_params.y;
    vec2 texel_position = uv * size - 0.5;
    vec2 base = floor(texel_position);
    vec2 f = texel_position - base;
    // The block's texels are base - 1 .. base + 2 on each axis. A gather at the corner
    // shared by texels (a, b) and (a + 1, b + 1) returns them as
    // w = (a, b), z = (a + 1, b), x = (a, b + 1), y = (a + 1, b + 1).
    float inverse_size = 1.0 / size;
    vec4 near_near = step(vec4(depth), textureGather(shadow_map, (base + vec2(0.0, 0.0)) * inverse_size));
    vec4 far_near = step(vec4(depth), textureGather(shadow_map, (base + vec2(2.0, 0.0)) * inverse_size));
    vec4 near_far = step(vec4(depth), textureGather(shadow_map, (base + vec2(0.0, 2.0)) * inverse_size));
    vec4 far_far = step(vec4(depth), textureGather(shadow_map, (base + vec2(2.0, 2.0)) * inverse_size));
    // Column weights 1 - f.x, 1, 1, f.x and row weights 1 - f.y, 1, 1, f.y.
    vec2 low = vec2(1.0 - f.x, 1.0);
    vec2 high = vec2(1.0, f.x);
    float row0 = dot(near_near.wz, low) + dot(far_near.wz, high);
    float row1 = dot(near_near.xy, low) + dot(far_near.xy, high);
    float row2 = dot(near_far.wz, low) + dot(far_far.wz, high);
    float row3 = dot(near_far.xy, low) + dot(far_far.xy, high);
    float lit = row0 * (1.0 - f.y) + row1 + row2 + row3 * f.y;
    return lit / 9.0;
}

// Sun plus a sky/ground hemisphere ambient, for a surface of this colour and normal.
vec3 shade(vec3 albedo, vec3 normal, float visibility) {
    float sun = max(dot(normal, frame.sun_direction.xyz), 0.0) * frame.sun_direction.w;
    vec3 ambient = mix(GROUND_BOUNCE, SKY_HORIZON, 0.5 + 0.5 * normal.y) * 0.55;
    return albedo * (ambient + SUN_COLOR * sun * visibility);
}
