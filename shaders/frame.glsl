// Per-frame values shared by every pipeline, as push constants (128 bytes).
layout(push_constant) uniform Frame {
    mat4 clip_from_world;
    // xyz: unit vector towards the sun; w: sun strength.
    vec4 sun_direction;
    // xyz: camera position; w: distance at which the floor has faded into the horizon.
    vec4 camera_position;
    // x: floor height; y: checker square size; z: floor half extent; w: unused.
    vec4 floor_params;
    // xyz: floor centre; w: unused.
    vec4 floor_center;
} frame;

const vec3 SKY_ZENITH = vec3(0.20, 0.36, 0.66);
const vec3 SKY_HORIZON = vec3(0.70, 0.78, 0.86);
const vec3 GROUND_BOUNCE = vec3(0.30, 0.27, 0.23);
const vec3 SUN_COLOR = vec3(1.00, 0.95, 0.86);

// Sun plus a sky/ground hemisphere ambient, for a surface of this colour and normal.
vec3 shade(vec3 albedo, vec3 normal) {
    float sun = max(dot(normal, frame.sun_direction.xyz), 0.0) * frame.sun_direction.w;
    vec3 ambient = mix(GROUND_BOUNCE, SKY_HORIZON, 0.5 + 0.5 * normal.y) * 0.55;
    return albedo * (ambient + SUN_COLOR * sun);
}
