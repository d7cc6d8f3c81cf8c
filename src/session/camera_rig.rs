//! The viewer's camera: an orbit camera whose centre of rotation is on the vertical axis
//! through the origin (so the arrow keys move the camera about the y axis, as the original
//! assignment asks), or a followed joint, plus a pan the user adds by dragging.
//!
//! The camera circles that axis but looks at the clip's middle (its aim): the first view
//! and F put the middle of a capture far from the origin in the centre of the picture, and
//! it stays there while the camera goes round. For a clip about the origin the aim is the
//! centre of rotation, an ordinary orbit. Following a joint centres and aims on it.

use glam::Vec3;

use crate::motion::JointId;
use crate::scene::{Bounds, OrbitCamera, UpAxis};

/// The viewer's camera and its orbit centre.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraRig {
    /// Width over height of the view it frames for.
    pub aspect: f32,
    /// Azimuth, elevation and distance; its target is the centre on the vertical axis.
    pub orbit: OrbitCamera,
    /// Added to the orbit centre by panning, in world units.
    pub pan: Vec3,
    /// What the camera looks at unless it follows a joint (the clip's middle when framed),
    /// before the pan.
    pub aim: Vec3,
    /// Whether the orbit centre follows [`CameraRig::followed`].
    pub follow: bool,
    /// The followed joint: `(character index, joint)`.
    pub followed: (usize, JointId),
    followed_position: Option<Vec3>,
}

/// Bounds centred on the vertical axis through the origin whose bounding sphere holds the
/// cylinder about that axis that holds `bounds`, so that a camera framing them from the axis
/// sees `bounds` whole from every side. (A square of half side `reach / sqrt(2)` has the
/// cylinder's radius `reach` as its half diagonal.)
fn about_vertical_axis(bounds: &Bounds) -> Bounds {
    if bounds.is_empty() {
        return Bounds::from_points([Vec3::new(-1.0, 0.0, -1.0), Vec3::new(1.0, 2.0, 1.0)]);
    }
    let reach = [
        bounds.min,
        bounds.max,
        Vec3::new(bounds.min.x, 0.0, bounds.max.z),
        Vec3::new(bounds.max.x, 0.0, bounds.min.z),
    ]
    .iter()
    .map(|corner| corner.with_y(0.0).length())
    .fold(0.0f32, f32::max);
    let half_side = reach * std::f32::consts::FRAC_1_SQRT_2;
    Bounds {
        min: Vec3::new(-half_side, bounds.min.y, -half_side),
        max: Vec3::new(half_side, bounds.max.y, half_side),
    }
}

/// What moved the centre of rotation off the vertical axis through the origin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CentreMoved {
    /// The camera follows a joint.
    Follow,
    /// The user panned across the floor.
    Pan,
}

/// The middle of `bounds`, or the framed orbit's centre when they are empty.
fn aim_at(bounds: &Bounds, framed: &OrbitCamera) -> Vec3 {
    if bounds.is_empty() {
        framed.target
    } else {
        bounds.center()
    }
}

impl CameraRig {
    /// The starting view of `bounds`: a three-quarter view of their middle from far enough
    /// away to see them whole while orbiting about the vertical axis through the origin.
    pub fn new(bounds: &Bounds, aspect: f32) -> CameraRig {
        let orbit = OrbitCamera::framing(&about_vertical_axis(bounds), aspect, UpAxis::Y);
        CameraRig {
            aspect,
            orbit,
            aim: aim_at(bounds, &orbit),
            pan: Vec3::ZERO,
            follow: false,
            followed: (0, JointId::ROOT),
            followed_position: None,
        }
    }

    /// The camera to draw with: on its orbit about [`CameraRig::orbit_centre`], looking at
    /// the aim (the followed joint when following), both moved by the pan.
    pub fn camera(&self) -> OrbitCamera {
        let mut around = self.orbit;
        around.target = self.orbit_centre();
        if self.aims_at_the_centre() {
            return around;
        }
        OrbitCamera::looking_at(around.eye(), self.aimed_at(), &around)
    }

    /// Whether the camera looks at its centre of rotation (to within a millionth of its
    /// distance): an ordinary orbit.
    fn aims_at_the_centre(&self) -> bool {
        (self.aimed_at() - self.orbit_centre()).length() <= self.orbit.distance * 1e-6
    }

    /// The centre of rotation: on the vertical axis through the origin, or the followed joint
    /// when following, moved by the pan.
    pub fn orbit_centre(&self) -> Vec3 {
        self.followed_now().unwrap_or(self.orbit.target) + self.pan
    }

    /// The point in the centre of the picture: the aim, or the followed joint when following,
    /// moved by the pan.
    pub fn aimed_at(&self) -> Vec3 {
        self.followed_now().unwrap_or(self.aim) + self.pan
    }

    /// Where the followed joint is, when following it.
    fn followed_now(&self) -> Option<Vec3> {
        self.followed_position.filter(|_| self.follow)
    }

    /// What moved the centre of rotation off the vertical axis through the origin, if
    /// anything did: following a joint, or a pan across the floor.
    pub fn centre_moved(&self) -> Option<CentreMoved> {
        if self.followed_now().is_some() {
            return Some(CentreMoved::Follow);
        }
        let across = self.pan.with_y(0.0).length();
        (across > self.orbit.distance * 1e-5).then_some(CentreMoved::Pan)
    }

    /// Turns the camera about the orbit centre (elevation stays short of the poles).
    pub fn orbit(&mut self, azimuth_degrees: f32, elevation_degrees: f32) {
        self.orbit.orbit(azimuth_degrees, elevation_degrees);
    }

    /// Multiplies the distance to what the camera looks at (it never gets there); the camera
    /// stays on an orbit about the same centre.
    pub fn zoom(&mut self, factor: f32) {
        if self.aims_at_the_centre() {
            self.orbit.zoom(factor);
            return;
        }
        let centre = self.orbit_centre();
        let mut towards_aim = self.camera();
        towards_aim.zoom(factor);
        let moved = OrbitCamera::looking_at(towards_aim.eye(), centre, &self.orbit);
        self.orbit = OrbitCamera {
            target: self.orbit.target,
            ..moved
        };
    }

    /// Slides the orbit centre and the aim across the screen by fractions of the distance to
    /// what the camera looks at.
    pub fn pan(&mut self, right: f32, up: f32) {
        if !(right.is_finite() && up.is_finite()) {
            return;
        }
        let camera = self.camera();
        let view_from_world = camera.view_from_world();
        let right_axis = view_from_world.row(0).truncate();
        let up_axis = view_from_world.row(1).truncate();
        self.pan += (right_axis * right + up_axis * up) * camera.distance;
    }

    /// Fits `bounds` in view from the current direction, aimed at their middle, with no pan.
    pub fn frame(&mut self, bounds: &Bounds) {
        let framed = OrbitCamera::framing(&about_vertical_axis(bounds), self.aspect, UpAxis::Y);
        self.orbit.target = framed.target;
        self.orbit.distance = framed.distance;
        self.aim = aim_at(bounds, &framed);
        self.pan = Vec3::ZERO;
    }

    /// Where the followed joint is now (none when it does not exist).
    pub fn update_follow(&mut self, position: Option<Vec3>) {
        self.followed_position = position.filter(|position| position.is_finite());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn walker_bounds() -> Bounds {
        // Somewhere off to the side of the origin.
        Bounds::from_points([Vec3::new(2.0, 0.0, 1.0), Vec3::new(3.0, 1.8, 2.0)])
    }

    fn assert_close(actual: Vec3, expected: Vec3) {
        assert!(
            (actual - expected).length() < 1e-4 * expected.length().max(1.0),
            "{actual} != {expected}"
        );
    }

    #[test]
    fn the_camera_circles_the_vertical_axis_through_the_origin_aimed_at_the_clip_s_middle() {
        let mut rig = CameraRig::new(&walker_bounds(), 1.5);
        assert_eq!(rig.orbit_centre(), Vec3::new(0.0, 0.9, 0.0));
        assert_eq!(rig.centre_moved(), None);
        let camera = rig.camera();
        // The middle of the clip is what the camera looks at: the centre of the picture.
        assert_close(camera.target, walker_bounds().center());
        let eye = camera.eye();
        // Far enough to see the bounds from every side.
        assert!((eye - rig.orbit_centre()).length() > 3.0_f32.hypot(2.0));
        // Orbiting moves the eye about the y axis through the origin, by the right-hand rule
        // (positive azimuth from +z towards +x), and the middle stays in the centre.
        rig.orbit(90.0, 0.0);
        let turned = glam::Quat::from_rotation_y(std::f32::consts::FRAC_PI_2) * eye;
        assert_close(rig.camera().eye(), turned);
        assert_close(rig.camera().target, walker_bounds().center());
        // A clip about the origin is an ordinary orbit.
        let centred = Bounds::from_points([Vec3::new(-0.3, 0.0, -0.3), Vec3::new(0.3, 1.8, 0.3)]);
        let rig = CameraRig::new(&centred, 1.5);
        assert_eq!(
            rig.camera(),
            OrbitCamera {
                target: rig.orbit.target,
                ..rig.orbit
            }
        );
    }

    #[test]
    fn zooming_moves_towards_the_aim_and_keeps_the_centre() {
        let mut rig = CameraRig::new(&walker_bounds(), 1.5);
        let before = rig.camera();
        rig.zoom(0.5);
        let closer = rig.camera();
        assert_close(closer.target, before.target);
        assert!((closer.distance - before.distance * 0.5).abs() < 1e-3 * before.distance);
        assert_eq!(rig.orbit_centre(), Vec3::new(0.0, 0.9, 0.0));
        rig.zoom(2.0);
        assert_close(rig.camera().eye(), before.eye());
    }

    #[test]
    fn panning_moves_the_centre_across_the_screen_and_framing_undoes_it() {
        let centred = Bounds::from_points([Vec3::new(-0.3, 0.0, -0.3), Vec3::new(0.3, 1.8, 0.3)]);
        let mut rig = CameraRig::new(&centred, 1.0);
        rig.orbit.azimuth_degrees = 0.0;
        rig.orbit.elevation_degrees = 0.0;
        let distance = rig.orbit.distance;
        rig.pan(0.0, 0.2);
        // Up the screen keeps the centre on the vertical axis.
        assert_eq!(rig.centre_moved(), None);
        assert!((rig.orbit_centre().y - (0.9 + 0.2 * distance)).abs() < 1e-4);
        rig.pan(0.1, 0.0);
        // Looking along -z, screen right is +x.
        assert!((rig.orbit_centre().x - 0.1 * distance).abs() < 1e-4);
        assert!((rig.camera().target.x - 0.1 * distance).abs() < 1e-4);
        assert_eq!(rig.centre_moved(), Some(CentreMoved::Pan));
        rig.frame(&walker_bounds());
        assert_eq!(rig.orbit_centre(), Vec3::new(0.0, 0.9, 0.0));
        assert_close(rig.camera().target, walker_bounds().center());
        assert_eq!(rig.centre_moved(), None);
    }

    #[test]
    fn following_a_joint_centres_on_it() {
        let mut rig = CameraRig::new(&walker_bounds(), 1.0);
        rig.update_follow(Some(Vec3::new(2.5, 1.0, 1.5)));
        assert_eq!(rig.orbit_centre().x, 0.0);
        rig.follow = true;
        assert_eq!(rig.orbit_centre(), Vec3::new(2.5, 1.0, 1.5));
        assert_eq!(rig.camera().target, Vec3::new(2.5, 1.0, 1.5));
        assert_eq!(rig.centre_moved(), Some(CentreMoved::Follow));
        rig.update_follow(Some(Vec3::NAN));
        assert_eq!(rig.orbit_centre().x, 0.0);
        assert_eq!(rig.centre_moved(), None);
    }
}
