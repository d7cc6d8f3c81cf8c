//! One frame's scene as the renderer draws it: camera matrices, sun, floor placement and the
//! limb boxes of every character.

use glam::{Mat4, Vec3, Vec4};

use crate::motion::{JointId, Pose, Skeleton};
use crate::scene::bounds::Bounds;
use crate::scene::camera::{MAX_FAR_OVER_NEAR, OrbitCamera};
use crate::scene::figure::FigureLinks;
use crate::scene::limbs::{LimbInstance, LimbStyle, limb_instances_coloured};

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

/// An sRGB colour byte in linear light (0 to 1).
pub fn linear_from_srgb_byte(value: u8) -> f32 {
    let c = f32::from(value) / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// The colour of the character at `index` in a scene.
pub fn character_color(index: usize) -> Vec4 {
    CHARACTER_COLORS[index % CHARACTER_COLORS.len()]
}

/// How far past the camera's distance the floor has faded into the horizon, in multiples of
/// the stage's reach (the larger of its radius and the characters' height).
pub const FLOOR_FADE_REACHES: f32 = 7.2;

/// Where the floor lies and how it looks. The floor is the whole plane: it reaches the
/// horizon, fading into the sky's colour there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FloorPlacement {
    /// Height (y) of the floor plane, in world units.
    pub height: f32,
    /// Side of one checker square.
    pub square_size: f32,
    /// Distance from the camera at which the floor has faded into the horizon.
    pub fade_distance: f32,
}

impl FloorPlacement {
    /// The floor at the stage's [`Stage::floor_height`], with checker squares half the
    /// characters' height, so that it looks the same in any unit, fading out
    /// [`FLOOR_FADE_REACHES`] past the camera's distance.
    pub fn under(stage: &Stage, camera: &OrbitCamera) -> FloorPlacement {
        let character_height = stage.laid_out_height(camera);
        let reach = stage.bounds.radius().max(character_height);
        FloorPlacement {
            height: if stage.floor_height.is_finite() {
                stage.floor_height
            } else {
                0.0
            },
            square_size: character_height * 0.5,
            fade_distance: camera.distance + reach * FLOOR_FADE_REACHES,
        }
    }
}

/// What the floor and the depth range are laid out by: every character on stage, shown or
/// hidden, so that hiding one changes neither.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stage {
    /// The characters' bounds over their whole clips.
    pub bounds: Bounds,
    /// The tallest character's height as shown (sets the checker size).
    pub character_height: f32,
    /// Where the floor lies (y): 0 in the viewer, which stands each character there by its
    /// own ground; the lowest point of `bounds` for characters drawn as they are.
    pub floor_height: f32,
}

/// The height an empty stage lays its floor out by, as a share of the camera's distance:
/// about that of a character the camera frames.
pub const EMPTY_STAGE_HEIGHT_PER_CAMERA_DISTANCE: f32 = 0.25;

impl Stage {
    /// The height the floor's checker and horizon are laid out by: the tallest character's,
    /// or, on a stage with nothing of any height, that of a character `camera` would frame
    /// (a checker sized by nothing would be too fine to draw).
    pub fn laid_out_height(&self, camera: &OrbitCamera) -> f32 {
        if self.character_height.is_finite() && self.character_height > f32::MIN_POSITIVE {
            return self.character_height;
        }
        let distance = if camera.distance.is_finite() && camera.distance > 0.0 {
            camera.distance
        } else {
            1.0
        };
        (distance * EMPTY_STAGE_HEIGHT_PER_CAMERA_DISTANCE).max(f32::MIN_POSITIVE)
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
    /// Which links are limbs (see [`crate::scene::figure::clip_figure`]);
    /// [`FigureLinks::RIGID`] makes every link one.
    pub links: &'a FigureLinks,
    /// A colour per joint for its limb in place of `color` (a comparison's errors), or
    /// `None`.
    pub joint_colors: Option<&'a [Vec4]>,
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
    /// One box per bone of every character (and joint axes, when drawn), then the thin
    /// lines of links that vary in length.
    pub limbs: Vec<LimbInstance>,
    /// How many of the first `limbs` cast shadows (the varying links' lines do not).
    pub shadow_casting_limbs: usize,
    /// Joint spheres: transforms of the unit-diameter sphere.
    pub spheres: Vec<LimbInstance>,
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
    // A box around nothing (no casters) or one point still spans some depth and width, so
    // that the transform stays finite.
    let smallest = 1e-4 * (1.0 + center.abs().max_element());
    let margin = ((high - low).max_element() * 0.02).max(smallest);
    let (low, high) = (low - Vec3::splat(margin), high + Vec3::splat(margin));
    // The view looks along -z: the nearest point to the sun has the largest z.
    let (near, far) = (-high.z, -low.z);
    let projection =
        glam::camera::rh::proj::vulkan::orthographic(low.x, high.x, low.y, high.y, near, far);
    (projection * light_from_world_view, far - near)
}

/// How characters are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FigureStyle {
    /// A shaded box along every bone.
    #[default]
    Boxes,
    /// Spheres at the joints with thin sticks between them.
    Stick,
}

/// What to draw of each character.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DrawOptions {
    /// Boxes or stick figure.
    pub figure: FigureStyle,
    /// Spheres at the joints (always on for the stick figure).
    pub joints: bool,
    /// Bones to End Sites.
    pub end_sites: bool,
    /// Each joint's local x, y and z axes as short red, green and blue sticks.
    pub axes: bool,
    /// The selected joint of one character (`(character index, joint)`), drawn highlighted.
    pub selected: Option<(usize, JointId)>,
}

impl Default for DrawOptions {
    fn default() -> DrawOptions {
        DrawOptions {
            figure: FigureStyle::Boxes,
            joints: false,
            end_sites: true,
            axes: false,
            selected: None,
        }
    }
}

/// Colour of a selected joint and its bones (linear RGB): a warm yellow, apart from the IK
/// chain's magenta, the comparison's green, orange and red and every character's colour.
pub const SELECTION_COLOR: Vec4 = Vec4::new(1.0, 0.72, 0.05, 1.0);

/// Stick thickness and joint sphere size, as fractions of the character's height.
const STICK_THICKNESS_FRACTION: f32 = 0.009;
const JOINT_DIAMETER_FRACTION: f32 = 0.03;
const AXIS_LENGTH_FRACTION: f32 = 0.07;
const AXIS_THICKNESS_FRACTION: f32 = 0.005;
/// Side of the line drawn along a link that varies in length, as a fraction of the height.
const VARYING_LINK_THICKNESS_FRACTION: f32 = 0.004;
/// Colour of those lines (linear RGB): a mid grey.
pub const VARYING_LINK_COLOR: Vec4 = Vec4::new(0.35, 0.35, 0.35, 1.0);

/// The tallest of `characters` (a tiny positive number for none).
fn tallest(characters: &[Character<'_>]) -> f32 {
    characters
        .iter()
        .map(|character| character.height)
        .fold(0.0f32, f32::max)
        .max(f32::MIN_POSITIVE)
}

/// Depth (along the view direction) of the nearest floor point in view: where the ray along
/// the bottom edge of the field of view meets the floor at `floor_height`. `None` when the
/// camera is not above the floor or that ray does not go down.
fn nearest_floor_depth(camera: &OrbitCamera, floor_height: f32) -> Option<f32> {
    let eye = camera.eye();
    let height = eye.y - floor_height;
    let half_fov = (camera.vertical_fov_degrees.clamp(1.0, 179.0) * 0.5).to_radians();
    let forward = (camera.target - eye).normalize_or_zero();
    let below_horizon = (-forward.y).clamp(-1.0, 1.0).asin() + half_fov;
    if height <= 0.0 || below_horizon <= 0.0 || !height.is_finite() {
        return None;
    }
    let along_ray = height / below_horizon.min(std::f32::consts::FRAC_PI_2).sin();
    let depth = along_ray * half_fov.cos();
    (depth.is_finite() && depth > 0.0).then_some(depth)
}

/// Thin grey lines along the links of `character` that vary in length.
fn varying_link_lines(character: &Character<'_>, height: f32, lines: &mut Vec<LimbInstance>) {
    let side = height * VARYING_LINK_THICKNESS_FRACTION;
    let transforms = &character.pose.world_from_joint;
    for (index, joint) in character.skeleton.joints().iter().enumerate() {
        let Some(parent) = joint.parent else {
            continue;
        };
        if !character.links.is_varying(index) {
            continue;
        }
        let (Some(start), Some(end)) = (transforms.get(parent.index()), transforms.get(index))
        else {
            continue;
        };
        let (start, end) = (Vec3::from(start.translation), Vec3::from(end.translation));
        if let Some(line) = crate::scene::limbs::thin_box(start, end, side) {
            lines.push(LimbInstance {
                world_from_box: line,
                color: VARYING_LINK_COLOR,
            });
        }
    }
}

/// The limb boxes, joint spheres and varying links' lines of one character.
fn character_geometry(
    character: &Character<'_>,
    index: usize,
    options: &DrawOptions,
    style: &LimbStyle,
    limbs: &mut Vec<LimbInstance>,
    spheres: &mut Vec<LimbInstance>,
    lines: &mut Vec<LimbInstance>,
) {
    let selected = options
        .selected
        .filter(|(selected_character, _)| *selected_character == index)
        .map(|(_, joint)| joint);
    let color_of = |joint: JointId| {
        if Some(joint) == selected {
            SELECTION_COLOR
        } else {
            character
                .joint_colors
                .and_then(|colors| colors.get(joint.index()))
                .copied()
                .unwrap_or(character.color)
        }
    };
    let height = character.height;
    let bone_style = match options.figure {
        FigureStyle::Boxes => LimbStyle {
            end_sites: options.end_sites,
            ..*style
        },
        FigureStyle::Stick => LimbStyle {
            thickness_fraction: STICK_THICKNESS_FRACTION,
            max_thickness_per_length: style.max_thickness_per_length,
            end_sites: options.end_sites,
        },
    };
    limb_instances_coloured(
        character.skeleton,
        character.pose,
        height,
        &bone_style,
        character.links,
        &color_of,
        limbs,
    );
    let with_spheres = options.joints || options.figure == FigureStyle::Stick;
    if with_spheres {
        varying_link_lines(character, height, lines);
    }
    for (joint, transform) in character
        .skeleton
        .ids()
        .zip(&character.pose.world_from_joint)
    {
        let is_end_site = character.skeleton.joint(joint).is_end_site;
        let is_selected = Some(joint) == selected;
        if (with_spheres && (!is_end_site || options.end_sites)) || is_selected {
            let grow = if is_selected { 1.6 } else { 1.0 };
            let diameter = height * JOINT_DIAMETER_FRACTION * grow;
            spheres.push(LimbInstance {
                world_from_box: Mat4::from_scale_rotation_translation(
                    Vec3::splat(diameter),
                    transform.rotation,
                    Vec3::from(transform.translation),
                ),
                color: color_of(joint),
            });
        }
        if options.axes && !is_end_site {
            let length = height * AXIS_LENGTH_FRACTION;
            let thickness = height * AXIS_THICKNESS_FRACTION;
            for (axis, color) in [
                (Vec3::X, Vec4::new(0.85, 0.1, 0.1, 1.0)),
                (Vec3::Y, Vec4::new(0.1, 0.7, 0.1, 1.0)),
                (Vec3::Z, Vec4::new(0.1, 0.2, 0.9, 1.0)),
            ] {
                // A box from the joint along the rotated axis.
                let scale = Vec3::splat(thickness) + axis * (length - thickness);
                let centre = transform.transform_point(axis * (length * 0.5));
                limbs.push(LimbInstance {
                    world_from_box: Mat4::from_scale_rotation_translation(
                        scale,
                        transform.rotation,
                        centre,
                    ),
                    color,
                });
            }
        }
    }
}

/// The limbs of `character` as a ghost: the boxes or sticks of `options`' figure style in the
/// character's colour (its alpha below 1 makes them see-through), without joint spheres, axes
/// or the selection.
pub fn ghost_limbs(character: &Character<'_>, options: &DrawOptions, out: &mut Vec<LimbInstance>) {
    let options = DrawOptions {
        joints: false,
        axes: false,
        selected: None,
        ..*options
    };
    // Joint spheres and the varying links' grey lines are left out: they would be solid.
    let (mut spheres, mut lines) = (Vec::new(), Vec::new());
    character_geometry(
        character,
        0,
        &options,
        &LimbStyle::default(),
        out,
        &mut spheres,
        &mut lines,
    );
}

impl SceneView {
    /// The view of `characters` from `camera` on a picture of `aspect` (width / height),
    /// with the floor at the lowest point of `bounds` (the characters' bounds over the whole
    /// clip), for characters drawn where their files put them.
    pub fn new(
        camera: &OrbitCamera,
        aspect: f32,
        bounds: &Bounds,
        characters: &[Character<'_>],
        options: &DrawOptions,
    ) -> SceneView {
        Self::with_sun(
            camera,
            aspect,
            bounds,
            characters,
            options,
            DEFAULT_SUN_DIRECTION,
        )
    }

    /// [`SceneView::new`] with the sun in another direction (`towards_sun`, any length).
    pub fn with_sun(
        camera: &OrbitCamera,
        aspect: f32,
        bounds: &Bounds,
        characters: &[Character<'_>],
        options: &DrawOptions,
        towards_sun: Vec3,
    ) -> SceneView {
        let stage = Stage {
            bounds: *bounds,
            character_height: tallest(characters),
            floor_height: if bounds.is_empty() { 0.0 } else { bounds.min.y },
        };
        Self::build(camera, aspect, &stage, characters, options, towards_sun)
    }

    /// The view of `characters` (those shown) from `camera` on a picture of `aspect`, with
    /// the floor and depth range laid out by `stage` (every character, hidden ones too).
    pub fn on_stage(
        camera: &OrbitCamera,
        aspect: f32,
        stage: &Stage,
        characters: &[Character<'_>],
        options: &DrawOptions,
    ) -> SceneView {
        Self::build(
            camera,
            aspect,
            stage,
            characters,
            options,
            DEFAULT_SUN_DIRECTION,
        )
    }

    fn build(
        camera: &OrbitCamera,
        aspect: f32,
        stage: &Stage,
        characters: &[Character<'_>],
        options: &DrawOptions,
        towards_sun: Vec3,
    ) -> SceneView {
        let style = LimbStyle::default();
        let tallest = tallest(characters);
        let bounds = &stage.bounds;
        let floor = FloorPlacement::under(stage, camera);
        let (near, far) = camera.near_far(bounds);
        // The floor reaches nearer and further than the characters: keep what is in view of
        // it inside the near and far planes.
        let near = nearest_floor_depth(camera, floor.height)
            .map_or(near, |floor_depth| near.min(floor_depth * 0.9));
        let far = far.max(floor.fade_distance * 1.05);
        let near = near.max(far / MAX_FAR_OVER_NEAR);
        let mut limbs = Vec::new();
        let mut spheres = Vec::new();
        let mut lines = Vec::new();
        let mut casters = Bounds::empty();
        for (index, character) in characters.iter().enumerate() {
            for (joint, position) in character.pose.positions().enumerate() {
                if !character.links.is_detached(joint) {
                    casters.include(position);
                }
            }
            character_geometry(
                character,
                index,
                options,
                &style,
                &mut limbs,
                &mut spheres,
                &mut lines,
            );
        }
        let shadow_casting_limbs = limbs.len();
        limbs.append(&mut lines);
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
            shadow_casting_limbs,
            spheres,
        }
    }
}
