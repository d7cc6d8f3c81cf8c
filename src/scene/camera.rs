//! An orbit camera: a point looked at from a distance, an azimuth and an elevation, with a
//! right-handed view matrix and a Vulkan perspective projection.
//!
//! Conventions (Y up; with [`UpAxis::Z`] everything is the same turned so that +Z is up):
//! - The orbit turns about the up axis through [`OrbitCamera::target`]. Azimuth 0 puts the
//!   camera on the +Z side of the target ([`UpAxis::front`]), looking towards −Z; a positive
//!   azimuth turns it by the right-hand rule about the up axis, which seen from above is
//!   counter-clockwise, from +Z towards +X: azimuth 90° is on the +X side. Elevation is the
//!   angle above the horizontal plane through the target, positive looking down on it.
//! - View space is right-handed with x to the right, y up and the camera looking along −z
//!   (as `glam::camera::rh`).
//! - Clip space is Vulkan's: depth 0 at the near plane and 1 at the far plane, and y pointing
//!   down the framebuffer: the projection negates y, so a point above the target has a
//!   negative clip y and appears in the upper half of the screen with a standard (positive
//!   height) viewport.

use glam::{Mat4, Vec3, Vec4};

use crate::scene::bounds::Bounds;

/// Lowest elevation an orbit reaches, degrees: never straight up, where the view would flip.
pub const MIN_ELEVATION_DEGREES: f32 = -89.0;
/// Highest elevation an orbit reaches, degrees: never straight down.
pub const MAX_ELEVATION_DEGREES: f32 = 89.0;
/// Closest the camera comes to its target, in file units.
pub const MIN_DISTANCE: f32 = 1e-4;
/// Farthest the camera goes from its target, in file units.
pub const MAX_DISTANCE: f32 = 1e12;
/// Azimuth of [`OrbitCamera::framing`], degrees: a three-quarter view.
pub const FRAMING_AZIMUTH_DEGREES: f32 = 30.0;
/// Elevation of [`OrbitCamera::framing`], degrees above the horizon.
pub const FRAMING_ELEVATION_DEGREES: f32 = 15.0;
/// Vertical field of view of [`OrbitCamera::framing`], degrees.
pub const DEFAULT_VERTICAL_FOV_DEGREES: f32 = 45.0;
/// How much room [`OrbitCamera::framing`] leaves: the bounding sphere is fitted with its
/// radius multiplied by this.
pub const FRAMING_MARGIN: f32 = 1.1;
/// [`OrbitCamera::near_far`] makes room for the bounds grown on every side by this fraction
/// of their radius, for a floor drawn under and around the figure.
pub const FLOOR_MARGIN_FRACTION: f32 = 0.5;
/// [`OrbitCamera::near_far`] keeps `far / near` at most this, for depth precision.
pub const MAX_FAR_OVER_NEAR: f32 = 10_000.0;

pub use crate::motion::UpAxis;

impl UpAxis {
    /// The unit vector pointing up.
    pub fn up(self) -> Vec3 {
        match self {
            UpAxis::Y => Vec3::Y,
            UpAxis::Z => Vec3::Z,
        }
    }

    /// The rotation that shows a file with this up axis Y up: identity for Y, -90 degrees
    /// about x for Z (so +Z becomes +Y and -Y becomes +Z).
    pub fn display_from_file(self) -> crate::motion::RigidTransform {
        let rotation = match self {
            UpAxis::Y => glam::Quat::IDENTITY,
            UpAxis::Z => glam::Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
        };
        crate::motion::RigidTransform {
            rotation,
            translation: glam::Vec3A::ZERO,
        }
    }

    /// Where azimuth 0 puts the camera, seen from its target: +Z for Y up, −Y for Z up (the
    /// Y-up layout turned +90° about x).
    pub fn front(self) -> Vec3 {
        match self {
            UpAxis::Y => Vec3::Z,
            UpAxis::Z => Vec3::NEG_Y,
        }
    }

    /// Where azimuth 90° puts the camera, seen from its target: +X for either up axis.
    /// `side × up = front`.
    pub fn side(self) -> Vec3 {
        Vec3::X
    }
}

/// A camera circling a target point. Angles in degrees, distance in file units.
///
/// The fields may be set freely; the methods read them through the same limits that
/// [`OrbitCamera::orbit`] and [`OrbitCamera::zoom`] keep (elevation within ±89°, distance
/// within [`MIN_DISTANCE`]..=[`MAX_DISTANCE`], NaN angles as 0), so every matrix is finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OrbitCamera {
    /// The point looked at and orbited, in world space.
    pub target: Vec3,
    /// Angle about the up axis, degrees; 0 looks from [`UpAxis::front`], 90 from +X.
    pub azimuth_degrees: f32,
    /// Angle above the horizontal plane through the target, degrees.
    pub elevation_degrees: f32,
    /// From the camera to the target, in file units.
    pub distance: f32,
    /// Field of view from the bottom to the top of the screen, degrees.
    pub vertical_fov_degrees: f32,
    /// Which world axis is up.
    pub up: UpAxis,
}

impl Default for OrbitCamera {
    /// The framing view of the origin from 5 units away.
    fn default() -> OrbitCamera {
        OrbitCamera {
            target: Vec3::ZERO,
            azimuth_degrees: FRAMING_AZIMUTH_DEGREES,
            elevation_degrees: FRAMING_ELEVATION_DEGREES,
            distance: 5.0,
            vertical_fov_degrees: DEFAULT_VERTICAL_FOV_DEGREES,
            up: UpAxis::Y,
        }
    }
}

/// The camera's unit axes in world space.
struct ViewAxes {
    right: Vec3,
    up: Vec3,
    /// From the target towards the camera (view +z).
    back: Vec3,
}

impl OrbitCamera {
    /// A three-quarter view ([`FRAMING_AZIMUTH_DEGREES`], [`FRAMING_ELEVATION_DEGREES`]) of the
    /// centre of `bounds`, far enough away that their bounding sphere, with
    /// [`FRAMING_MARGIN`], fits both the vertical and the horizontal field of view of a
    /// screen `aspect` (width / height) wide. Empty or single-point bounds are framed as a
    /// sphere of radius 1 (file units).
    pub fn framing(bounds: &Bounds, aspect: f32, up: UpAxis) -> OrbitCamera {
        let radius = bounds.radius();
        let radius = if radius.is_finite() && radius > 0.0 {
            radius
        } else {
            1.0
        };
        let half_vertical = (DEFAULT_VERTICAL_FOV_DEGREES * 0.5).to_radians();
        let half_horizontal = (sane_aspect(aspect) * half_vertical.tan()).atan();
        let half_angle = half_vertical.min(half_horizontal);
        OrbitCamera {
            target: bounds.center(),
            azimuth_degrees: FRAMING_AZIMUTH_DEGREES,
            elevation_degrees: FRAMING_ELEVATION_DEGREES,
            distance: sane_distance(FRAMING_MARGIN * radius / half_angle.sin()),
            vertical_fov_degrees: DEFAULT_VERTICAL_FOV_DEGREES,
            up,
        }
    }

    /// The camera position: `target + distance * (cos(elevation) * (sin(azimuth) * side +
    /// cos(azimuth) * front) + sin(elevation) * up)` with the vectors of [`UpAxis`]. For Y up,
    /// azimuth 0 and elevation 0 that is `target + distance * Z`, azimuth 90° gives
    /// `target + distance * X`, and positive elevations are above the target.
    pub fn eye(&self) -> Vec3 {
        self.target + self.view_axes().back * sane_distance(self.distance)
    }

    fn view_axes(&self) -> ViewAxes {
        let azimuth = finite_or_zero(self.azimuth_degrees).to_radians();
        let elevation = finite_or_zero(self.elevation_degrees)
            .clamp(MIN_ELEVATION_DEGREES, MAX_ELEVATION_DEGREES)
            .to_radians();
        let (sin_azimuth, cos_azimuth) = azimuth.sin_cos();
        let (sin_elevation, cos_elevation) = elevation.sin_cos();
        let (side, front, up) = (self.up.side(), self.up.front(), self.up.up());
        let horizontal = side * sin_azimuth + front * cos_azimuth;
        let back = horizontal * cos_elevation + up * sin_elevation;
        // The derivative of `horizontal` with azimuth: horizontal, unit, and never parallel
        // to `back` since |elevation| < 90°.
        let right = side * cos_azimuth - front * sin_azimuth;
        ViewAxes {
            right,
            up: back.cross(right),
            back,
        }
    }

    /// World space to right-handed view space (x right, y up, looking along −z), the same
    /// matrix as `glam::camera::rh::view::look_at_mat4(eye, target, up)`, built so that it
    /// never degenerates.
    pub fn view_from_world(&self) -> Mat4 {
        let ViewAxes { right, up, back } = self.view_axes();
        let eye = self.eye();
        Mat4::from_cols(
            Vec4::new(right.x, up.x, back.x, 0.0),
            Vec4::new(right.y, up.y, back.y, 0.0),
            Vec4::new(right.z, up.z, back.z, 0.0),
            Vec4::new(-right.dot(eye), -up.dot(eye), -back.dot(eye), 1.0),
        )
    }

    /// View space to Vulkan clip space for a screen `aspect` (width / height) wide, with the
    /// near and far planes at those distances: depth 0 at `near` and 1 at `far`, and clip y
    /// negated, so that view +y (world up) is towards the top of the framebuffer.
    ///
    /// Out-of-range arguments are replaced by usable ones: the field of view is kept within
    /// 1°..=179°, a non-positive aspect becomes 1, a non-positive `near` becomes
    /// [`MIN_DISTANCE`], and a `far` not beyond `near` becomes `near * MAX_FAR_OVER_NEAR`.
    pub fn clip_from_view(&self, aspect: f32, near: f32, far: f32) -> Mat4 {
        let fov = if self.vertical_fov_degrees.is_finite() {
            self.vertical_fov_degrees.clamp(1.0, 179.0)
        } else {
            DEFAULT_VERTICAL_FOV_DEGREES
        };
        let near = if near.is_finite() && near > 0.0 {
            near
        } else {
            MIN_DISTANCE
        };
        let far = if far.is_finite() && far > near {
            far
        } else {
            near * MAX_FAR_OVER_NEAR
        };
        glam::camera::rh::proj::vulkan::perspective(
            fov.to_radians(),
            sane_aspect(aspect),
            near,
            far,
        )
    }

    /// `clip_from_view(aspect, near, far) * view_from_world()`.
    pub fn clip_from_world(&self, aspect: f32, near: f32, far: f32) -> Mat4 {
        self.clip_from_view(aspect, near, far) * self.view_from_world()
    }

    /// Near and far plane distances that hold `bounds` grown by [`FLOOR_MARGIN_FRACTION`] of
    /// their radius on every side, and the target. Always `0 < near < far`, with `far / near`
    /// at most [`MAX_FAR_OVER_NEAR`] (so near is pulled in no further than that when the
    /// camera is inside the bounds). Empty bounds give planes around the target.
    pub fn near_far(&self, bounds: &Bounds) -> (f32, f32) {
        let distance = sane_distance(self.distance);
        let fallback = (distance * 0.01, distance * 100.0);
        if bounds.is_empty() {
            return fallback;
        }
        let grown = bounds.expanded(FLOOR_MARGIN_FRACTION * bounds.radius());
        let eye = self.eye();
        let forward = -self.view_axes().back;
        let (closest, farthest) = grown
            .corners()
            .iter()
            .map(|&corner| (corner - eye).dot(forward))
            .fold((distance, distance), |(closest, farthest), depth| {
                (closest.min(depth), farthest.max(depth))
            });
        let far = farthest * 1.01;
        let near = (closest * 0.99).max(far / MAX_FAR_OVER_NEAR);
        if near.is_finite() && far.is_finite() && 0.0 < near && near < far {
            (near, far)
        } else {
            fallback
        }
    }

    /// The camera at `eye` looking at `target`, with the field of view and up axis of
    /// `like`; `like` itself moved to `target` when the eye is (nearly) there.
    pub fn looking_at(eye: Vec3, target: Vec3, like: &OrbitCamera) -> OrbitCamera {
        let back = eye - target;
        let distance = back.length();
        if !(distance.is_finite() && distance >= MIN_DISTANCE) {
            return OrbitCamera { target, ..*like };
        }
        let back = back / distance;
        let up = like.up;
        let elevation = back.dot(up.up()).clamp(-1.0, 1.0).asin().to_degrees();
        let azimuth = back
            .dot(up.side())
            .atan2(back.dot(up.front()))
            .to_degrees()
            .rem_euclid(360.0);
        OrbitCamera {
            target,
            azimuth_degrees: azimuth,
            elevation_degrees: elevation.clamp(MIN_ELEVATION_DEGREES, MAX_ELEVATION_DEGREES),
            distance: sane_distance(distance),
            ..*like
        }
    }

    /// Turns the camera about its target: azimuth by `delta_azimuth_degrees` (kept within
    /// 0..360°), elevation by `delta_elevation_degrees`, clamped to
    /// [`MIN_ELEVATION_DEGREES`]..=[`MAX_ELEVATION_DEGREES`] so the view never flips over the
    /// poles. Non-finite deltas are ignored.
    pub fn orbit(&mut self, delta_azimuth_degrees: f32, delta_elevation_degrees: f32) {
        if delta_azimuth_degrees.is_finite() {
            self.azimuth_degrees =
                (finite_or_zero(self.azimuth_degrees) + delta_azimuth_degrees).rem_euclid(360.0);
        }
        let elevation =
            finite_or_zero(self.elevation_degrees) + finite_or_zero(delta_elevation_degrees);
        self.elevation_degrees = elevation.clamp(MIN_ELEVATION_DEGREES, MAX_ELEVATION_DEGREES);
    }

    /// Multiplies the distance to the target by `factor` (below 1 moves closer), keeping it
    /// within [`MIN_DISTANCE`]..=[`MAX_DISTANCE`], so zooming never reaches or passes the
    /// target. A factor that is not positive and finite is ignored.
    pub fn zoom(&mut self, factor: f32) {
        let distance = sane_distance(self.distance);
        self.distance = if factor.is_finite() && factor > 0.0 {
            sane_distance(distance * factor)
        } else {
            distance
        };
    }
}

fn finite_or_zero(value: f32) -> f32 {
    if value.is_finite() { value } else { 0.0 }
}

fn sane_distance(distance: f32) -> f32 {
    if distance.is_nan() {
        MIN_DISTANCE
    } else {
        distance.clamp(MIN_DISTANCE, MAX_DISTANCE)
    }
}

fn sane_aspect(aspect: f32) -> f32 {
    if aspect.is_finite() && aspect > 0.0 {
        aspect
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::motion::PositionChannels;
    use crate::scene::bounds::clip_bounds;

    fn assert_close(actual: Vec3, expected: Vec3) {
        assert!(
            (actual - expected).length() < 1e-4 * expected.length().max(1.0),
            "{actual} != {expected}"
        );
    }

    fn project(camera: &OrbitCamera, aspect: f32, near: f32, far: f32, point: Vec3) -> Vec4 {
        camera.clip_from_world(aspect, near, far) * point.extend(1.0)
    }

    fn inside_clip_volume(clip: Vec4) -> bool {
        clip.w > 0.0
            && -clip.w <= clip.x
            && clip.x <= clip.w
            && -clip.w <= clip.y
            && clip.y <= clip.w
            && 0.0 <= clip.z
            && clip.z <= clip.w
    }

    fn test_bounds() -> Vec<Bounds> {
        vec![
            clip_bounds(&demo_clip(), PositionChannels::Replace),
            Bounds::from_points([Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 0.01, 1.0)]),
            Bounds::from_points([Vec3::new(5.0, 0.0, 5.0), Vec3::new(5.1, 30.0, 5.1)]),
            Bounds::from_points([Vec3::new(0.0, 0.0, -0.5), Vec3::new(0.002, 0.001, 0.0)]),
            Bounds::from_points([Vec3::new(-3.0, 2.0, 7.0)]),
            Bounds::empty(),
        ]
    }

    #[test]
    fn the_framing_camera_sees_every_corner_of_the_bounds() {
        for bounds in test_bounds() {
            for up in [UpAxis::Y, UpAxis::Z] {
                for aspect in [0.3, 0.75, 1.0, 16.0 / 9.0, 4.0] {
                    let camera = OrbitCamera::framing(&bounds, aspect, up);
                    let (near, far) = camera.near_far(&bounds);
                    assert!(0.0 < near && near < far, "{near} {far}");
                    let corners = if bounds.is_empty() {
                        [Vec3::ZERO; 8]
                    } else {
                        bounds.corners()
                    };
                    let mut widest = 0.0f32;
                    for corner in corners {
                        let clip = project(&camera, aspect, near, far, corner);
                        assert!(
                            inside_clip_volume(clip),
                            "{bounds:?} {up:?} {aspect}: {clip}"
                        );
                        widest = widest
                            .max((clip.x / clip.w).abs())
                            .max((clip.y / clip.w).abs());
                    }
                    // Not absurdly far either: something reaches a fair way to an edge.
                    if bounds.radius() > 0.0 {
                        assert!(widest > 0.2, "{bounds:?} {up:?} {aspect}: {widest}");
                    }
                }
            }
        }
    }

    #[test]
    fn the_framing_view_is_a_three_quarter_view_from_above() {
        let bounds = clip_bounds(&demo_clip(), PositionChannels::Replace);
        let camera = OrbitCamera::framing(&bounds, 16.0 / 9.0, UpAxis::Y);
        assert_eq!(camera.target, bounds.center());
        let offset = camera.eye() - camera.target;
        assert!(
            offset.x > 0.0 && offset.y > 0.0 && offset.z > 0.0,
            "{offset}"
        );
        assert!((offset.length() - camera.distance).abs() < 1e-3);
    }

    #[test]
    fn azimuth_turns_counter_clockwise_seen_from_above() {
        let mut camera = OrbitCamera {
            target: Vec3::new(1.0, 2.0, 3.0),
            azimuth_degrees: 0.0,
            elevation_degrees: 0.0,
            distance: 10.0,
            ..OrbitCamera::default()
        };
        let target = camera.target;
        assert_close(camera.eye(), target + Vec3::new(0.0, 0.0, 10.0));
        camera.azimuth_degrees = 90.0;
        assert_close(camera.eye(), target + Vec3::new(10.0, 0.0, 0.0));
        camera.azimuth_degrees = 180.0;
        assert_close(camera.eye(), target + Vec3::new(0.0, 0.0, -10.0));
        camera.elevation_degrees = 30.0;
        let eye = camera.eye() - target;
        assert!((eye.y - 5.0).abs() < 1e-4, "{eye}");
        camera.up = UpAxis::Z;
        camera.elevation_degrees = 0.0;
        camera.azimuth_degrees = 0.0;
        assert_close(camera.eye(), target + Vec3::new(0.0, -10.0, 0.0));
        camera.azimuth_degrees = 90.0;
        assert_close(camera.eye(), target + Vec3::new(10.0, 0.0, 0.0));
        camera.elevation_degrees = 30.0;
        assert!((camera.eye().z - target.z - 5.0).abs() < 1e-4);
    }

    #[test]
    fn the_view_matches_glams_right_handed_look_at() {
        for up in [UpAxis::Y, UpAxis::Z] {
            for (azimuth, elevation) in [(0.0, 0.0), (30.0, 15.0), (-120.0, 80.0), (200.0, -60.0)] {
                let camera = OrbitCamera {
                    target: Vec3::new(-4.0, 1.0, 2.5),
                    azimuth_degrees: azimuth,
                    elevation_degrees: elevation,
                    distance: 7.0,
                    vertical_fov_degrees: 50.0,
                    up,
                };
                let expected =
                    glam::camera::rh::view::look_at_mat4(camera.eye(), camera.target, up.up());
                assert!(
                    camera.view_from_world().abs_diff_eq(expected, 1e-4),
                    "{up:?} {azimuth} {elevation}: {} != {expected}",
                    camera.view_from_world()
                );
                let target_in_view = camera.view_from_world().transform_point3(camera.target);
                assert_close(target_in_view, Vec3::new(0.0, 0.0, -7.0));
            }
        }
    }

    #[test]
    fn a_point_above_the_target_is_in_the_upper_half_of_the_screen() {
        // Vulkan: clip y is negated, so up on screen is negative y (framebuffer row 0 at the top).
        for up in [UpAxis::Y, UpAxis::Z] {
            for elevation in [-60.0, 0.0, 15.0, 60.0] {
                let camera = OrbitCamera {
                    elevation_degrees: elevation,
                    up,
                    ..OrbitCamera::default()
                };
                let above = project(&camera, 1.5, 0.1, 100.0, camera.target + up.up() * 0.5);
                assert!(above.y / above.w < 0.0, "{up:?} {elevation}: {above}");
                // up × back is the camera's right (horizontal) for any elevation.
                let back = camera.eye() - camera.target;
                let to_the_right = camera.target + up.up().cross(back).normalize() * 0.5;
                let right = project(&camera, 1.5, 0.1, 100.0, to_the_right);
                assert!(right.x / right.w > 0.0, "{up:?} {elevation}: {right}");
            }
        }
    }

    #[test]
    fn depth_runs_from_zero_at_near_to_one_at_far() {
        let camera = OrbitCamera::default();
        let forward = (camera.target - camera.eye()).normalize();
        let at_near = project(&camera, 1.0, 2.0, 50.0, camera.eye() + forward * 2.0);
        let at_far = project(&camera, 1.0, 2.0, 50.0, camera.eye() + forward * 50.0);
        assert!((at_near.z / at_near.w).abs() < 1e-5, "{at_near}");
        assert!((at_far.z / at_far.w - 1.0).abs() < 1e-5, "{at_far}");
        let broken = camera.clip_from_view(f32::NAN, -1.0, -5.0);
        assert!(broken.is_finite(), "{broken}");
    }

    #[test]
    fn near_is_positive_even_with_the_camera_inside_the_bounds() {
        let bounds = Bounds::from_points([Vec3::splat(-100.0), Vec3::splat(100.0)]);
        let mut camera = OrbitCamera::framing(&bounds, 1.0, UpAxis::Y);
        camera.zoom(1e-6);
        let (near, far) = camera.near_far(&bounds);
        assert!(
            0.0 < near && near < far && far / near <= MAX_FAR_OVER_NEAR * 1.001,
            "{near} {far}"
        );
        let (near, far) = camera.near_far(&Bounds::empty());
        assert!(0.0 < near && near < far, "{near} {far}");
    }

    #[test]
    fn a_camera_looking_at_a_point_from_an_eye_has_that_eye() {
        for up in [UpAxis::Y, UpAxis::Z] {
            let like = OrbitCamera {
                up,
                ..OrbitCamera::default()
            };
            let eye = Vec3::new(3.0, 2.0, -4.0);
            let target = Vec3::new(-1.0, 0.5, 2.0);
            let camera = OrbitCamera::looking_at(eye, target, &like);
            assert_close(camera.eye(), eye);
            assert_eq!(camera.target, target);
            assert_eq!(camera.vertical_fov_degrees, like.vertical_fov_degrees);
            // An eye at the target keeps the direction of `like`.
            let same = OrbitCamera::looking_at(target, target, &like);
            assert_eq!(same.azimuth_degrees, like.azimuth_degrees);
            assert_eq!(same.target, target);
        }
    }

    #[test]
    fn orbit_clamps_the_elevation_short_of_the_poles() {
        let mut camera = OrbitCamera::default();
        camera.orbit(0.0, 500.0);
        assert_eq!(camera.elevation_degrees, MAX_ELEVATION_DEGREES);
        assert!(camera.view_from_world().is_finite());
        camera.orbit(0.0, -1000.0);
        assert_eq!(camera.elevation_degrees, MIN_ELEVATION_DEGREES);
        assert!(camera.view_from_world().is_finite());
        camera.orbit(-45.0, f32::NAN);
        assert_eq!(camera.elevation_degrees, MIN_ELEVATION_DEGREES);
        assert!((camera.azimuth_degrees - (FRAMING_AZIMUTH_DEGREES - 45.0 + 360.0)).abs() < 1e-4);
        camera.orbit(720.0, 0.0);
        assert!((0.0..360.0).contains(&camera.azimuth_degrees));
        // Fields set beyond the poles by hand are read through the same clamp.
        camera.elevation_degrees = 90.0;
        assert!(camera.view_from_world().is_finite());
    }

    #[test]
    fn zoom_never_reaches_the_target() {
        let mut camera = OrbitCamera::default();
        for _ in 0..100 {
            camera.zoom(0.01);
        }
        assert_eq!(camera.distance, MIN_DISTANCE);
        for factor in [0.0, -2.0, f32::NAN, f32::INFINITY] {
            camera.zoom(factor);
            assert_eq!(camera.distance, MIN_DISTANCE, "{factor}");
        }
        assert!((camera.eye() - camera.target).length() > 0.0);
        assert!(camera.view_from_world().is_finite());
        camera.zoom(2.0);
        assert!((camera.distance - 2.0 * MIN_DISTANCE).abs() < 1e-9);
        camera.distance = 0.0;
        assert!(camera.view_from_world().is_finite());
        for _ in 0..100 {
            camera.zoom(1e10);
        }
        assert_eq!(camera.distance, MAX_DISTANCE);
    }
}
