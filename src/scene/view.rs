//! One frame's scene as the renderer draws it: camera matrices, sun, floor placement and the
//! limb boxes of every character.

use glam::{Mat4, Vec3, Vec4};

use crate::motion::{Pose, Skeleton};
use crate::scene::bounds::Bounds;
use crate::scene::camera::OrbitCamera;
use crate::scene::limbs::{LimbInstance, LimbStyle, limb_instances};

/// Towards the sun: high, from the front left, so shadows fall back and to the right.
pub const DEFAULT_SUN_DIRECTION: Vec3 = Vec3::new(-0.35, 0.85, 0.4);

/// Shadow bias as a fraction of the characters' height (before slope-scaled bias).
const SHADOW_BIAS_FRACTION: f32 = 0.003;

/// Colours given to characters in turn (linear RGB): blue, orange, green, purple, red, teal.
pub const CHARACTER_COLORS: [Vec4; 6] = [
    Vec4::new(0.16, 0.32, 0.75, 1.0),
    Vec4::new(0.85, 0.40, 0.10, 1.0),
    Vec4::new(0.20, 0.55, 0.22, 1.0),
    Vec4::new(0.45, 0.22, 0.65, 1.0),
    Vec4::new(0.75, 0.15, 0.15, 1.0),
    Vec4::new(0.10, 0.55, 0.55, 1.0),
];

/// The colour of the character at `index` in a scene.
pub fn character_color(index: usize) -> Vec4 {
    CHARACTER_COLORS[index % CHARACTER_COLORS.len()]
}

/// Where the floor lies and how it looks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloorPlacement {
    /// Height (y) of the floor plane, in world units.
    pub height: f32,
    /// Centre of the floor square (its y is ignored).
    pub center: Vec3,
    /// Half the side of the floor square.
    pub half_extent: f32,
    /// Side of one checker square.
    pub square_size: f32,
    /// Distance from the camera at which the floor has faded into the horizon.
    pub fade_distance: f32,
}

impl FloorPlacement {
    /// A floor at the lowest point of `bounds`, reaching well past them, with checker squares
    /// sized from the characters' height so that it looks the same in any unit.
    pub fn under(bounds: &Bounds, character_height: f32, camera: &OrbitCamera) -> FloorPlacement {
        let reach = bounds.radius().max(character_height);
        let half_extent = reach * 12.0;
        FloorPlacement {
            height: bounds.min.y,
            center: bounds.center(),
            half_extent,
            square_size: character_height * 0.3,
            fade_distance: camera.distance + half_extent * 0.6,
        }
    }
}

/// A character to draw: its skeleton, its pose this frame, its size and colour.
pub struct Character<'a> {
    /// The skeleton.
    pub skeleton: &'a Skeleton,
    /// World transforms of this frame.
    pub pose: &'a Pose,
    /// Size measure (see [`crate::scene::skeleton_height`]) that sets limb thickness.
    pub height: f32,
    /// Linear RGBA colour.
    pub color: Vec4,
}

/// Everything one frame draws, in world space (Y up).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneView {
    /// Projection and view together, for Vulkan clip space.
    pub clip_from_world: Mat4,
    /// The camera's position.
    pub camera_position: Vec3,
    /// Unit vector towards the sun.
    pub sun_direction: Vec3,
    /// The floor.
    pub floor: FloorPlacement,
    /// Transform into the sun's shadow-map clip space (depth 0 nearest the sun).
    pub light_from_world: Mat4,
    /// How much nearer the sun a surface may be than the shadow map says and still be lit,
    /// in shadow-map depth units.
    pub shadow_depth_bias: f32,
    /// One box per bone of every character.
    pub limbs: Vec<LimbInstance>,
}

/// The sun's view of what casts and receives shadows: an orthographic box around the casters
/// and the floor area their shadows can reach, so shadows stay sharp at any scale. Returns the
/// transform and the depth range it spans.
pub fn fit_sun(sun_direction: Vec3, casters: &Bounds, floor_height: f32) -> (Mat4, f32) {
    let towards_sun = sun_direction.normalize_or(Vec3::Y);
    // Light travels along -towards_sun; keep it from grazing so the footprint stays finite.
    let travel = -Vec3::new(towards_sun.x, towards_sun.y.max(0.2), towards_sun.z).normalize();
    let mut points: Vec<Vec3> = Vec::with_capacity(16);
    if !casters.is_empty() {
        for corner in casters.corners() {
            points.push(corner);
            let drop = (corner.y - floor_height).max(0.0) / -travel.y;
            points.push(corner + travel * drop);
        }
    }
    if points.is_empty() {
        points.push(Vec3::new(0.0, floor_height, 0.0));
    }
    let center = points.iter().copied().sum::<Vec3>() / points.len() as f32;
    let up = if travel.cross(Vec3::Z).length() > 1e-3 {
        Vec3::Z
    } else {
        Vec3::X
    };
    let light_from_world_view = glam::camera::rh::view::look_at_mat4(center - travel, center, up);
    let (mut low, mut high) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
    for point in &points {
        let in_light = light_from_world_view.transform_point3(*point);
        low = low.min(in_light);
        high = high.max(in_light);
    }
    let margin = ((high - low).max_element() * 0.02).max(f32::MIN_POSITIVE);
    let (low, high) = (low - Vec3::splat(margin), high + Vec3::splat(margin));
    // The view looks along -z: the nearest point to the sun has the largest z.
    let (near, far) = (-high.z, -low.z);
    let projection =
        glam::camera::rh::proj::vulkan::orthographic(low.x, high.x, low.y, high.y, near, far);
    (projection * light_from_world_view, far - near)
}

impl SceneView {
    /// The view of `characters` from `camera` on a picture of `aspect` (width / height),
    /// with the floor under `bounds` (the characters' bounds over the whole clip).
    pub fn new(
        camera: &OrbitCamera,
        aspect: f32,
        bounds: &Bounds,
        characters: &[Character<'_>],
        style: &LimbStyle,
    ) -> SceneView {
        Self::with_sun(
            camera,
            aspect,
            bounds,
            characters,
            style,
            DEFAULT_SUN_DIRECTION,
        )
    }

    /// [`SceneView::new`] with the sun in another direction (`towards_sun`, any length).
    pub fn with_sun(
        camera: &OrbitCamera,
        aspect: f32,
        bounds: &Bounds,
        characters: &[Character<'_>],
        style: &LimbStyle,
        towards_sun: Vec3,
    ) -> SceneView {
        let tallest = characters
            .iter()
            .map(|character| character.height)
            .fold(0.0f32, f32::max)
            .max(f32::MIN_POSITIVE);
        let floor = FloorPlacement::under(bounds, tallest, camera);
        let (near, far) = camera.near_far(bounds);
        // The floor reaches further than the characters; keep it inside the far plane.
        let far = far.max(floor.fade_distance * 1.05).min(near * 10_000.0);
        let mut limbs = Vec::new();
        let mut casters = Bounds::empty();
        for character in characters {
            casters.include_pose(character.pose);
            limb_instances(
                character.skeleton,
                character.pose,
                character.height,
                style,
                character.color,
                &mut limbs,
            );
        }
        let casters = casters.expanded(tallest * style.thickness_fraction);
        let sun_direction = towards_sun.normalize_or(DEFAULT_SUN_DIRECTION.normalize());
        let (light_from_world, depth_range) = fit_sun(sun_direction, &casters, floor.height);
        SceneView {
            clip_from_world: camera.clip_from_world(aspect, near, far),
            camera_position: camera.eye(),
            sun_direction,
            floor,
            light_from_world,
            shadow_depth_bias: SHADOW_BIAS_FRACTION * tallest / depth_range.max(f32::MIN_POSITIVE),
            limbs,
        }
    }
}
