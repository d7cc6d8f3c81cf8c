//! The viewer's camera: an orbit camera whose centre of rotation is on the vertical axis
//! through the origin (so the arrow keys turn the view about the y axis, as the original
//! assignment asks), or a followed joint, plus a pan the user adds by dragging.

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

impl CameraRig {
    /// The starting view of `bounds`: a three-quarter view from far enough away to see them
    /// whole while orbiting about the vertical axis through the origin.
    pub fn new(bounds: &Bounds, aspect: f32) -> CameraRig {
        CameraRig {
            aspect,
            orbit: OrbitCamera::framing(&about_vertical_axis(bounds), aspect, UpAxis::Y),
            pan: Vec3::ZERO,
            follow: false,
            followed: (0, JointId::ROOT),
            followed_position: None,
        }
    }

    /// The camera to draw with.
    pub fn camera(&self) -> OrbitCamera {
        let mut camera = self.orbit;
        if self.follow
            && let Some(position) = self.followed_position
        {
            camera.target = position;
        }
        camera.target += self.pan;
        camera
    }

    /// Turns the camera about the orbit centre (elevation stays short of the poles).
    pub fn orbit(&mut self, azimuth_degrees: f32, elevation_degrees: f32) {
        self.orbit.orbit(azimuth_degrees, elevation_degrees);
    }

    /// Multiplies the distance (it never reaches the centre).
    pub fn zoom(&mut self, factor: f32) {
        self.orbit.zoom(factor);
    }

    /// Slides the orbit centre across the screen by fractions of the distance.
    pub fn pan(&mut self, right: f32, up: f32) {
        if !(right.is_finite() && up.is_finite()) {
            return;
        }
        let view_from_world = self.orbit.view_from_world();
        let right_axis = view_from_world.row(0).truncate();
        let up_axis = view_from_world.row(1).truncate();
        self.pan += (right_axis * right + up_axis * up) * self.orbit.distance;
    }

    /// Fits `bounds` in view from the current direction, with no pan.
    pub fn frame(&mut self, bounds: &Bounds) {
        let framed = OrbitCamera::framing(&about_vertical_axis(bounds), self.aspect, UpAxis::Y);
        self.orbit.target = framed.target;
        self.orbit.distance = framed.distance;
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

    #[test]
    fn the_orbit_centre_is_on_the_vertical_axis_through_the_origin() {
        let rig = CameraRig::new(&walker_bounds(), 1.5);
        let camera = rig.camera();
        assert_eq!((camera.target.x, camera.target.z), (0.0, 0.0));
        assert!((camera.target.y - 0.9).abs() < 1e-5);
        // Far enough to see the bounds from every side.
        assert!(camera.distance > 3.0_f32.hypot(2.0));
    }

    #[test]
    fn panning_moves_the_centre_across_the_screen_and_framing_undoes_it() {
        let mut rig = CameraRig::new(&walker_bounds(), 1.0);
        rig.orbit.azimuth_degrees = 0.0;
        rig.orbit.elevation_degrees = 0.0;
        let distance = rig.orbit.distance;
        rig.pan(0.1, 0.0);
        // Looking along -z, screen right is +x.
        assert!((rig.camera().target.x - 0.1 * distance).abs() < 1e-4);
        rig.pan(0.0, 0.2);
        assert!((rig.camera().target.y - (0.9 + 0.2 * distance)).abs() < 1e-4);
        rig.frame(&walker_bounds());
        assert_eq!(rig.camera().target, Vec3::new(0.0, 0.9, 0.0));
    }

    #[test]
    fn following_a_joint_centres_on_it() {
        let mut rig = CameraRig::new(&walker_bounds(), 1.0);
        rig.update_follow(Some(Vec3::new(2.5, 1.0, 1.5)));
        assert_eq!(rig.camera().target.x, 0.0);
        rig.follow = true;
        assert_eq!(rig.camera().target, Vec3::new(2.5, 1.0, 1.5));
        rig.update_follow(Some(Vec3::NAN));
        assert_eq!(rig.camera().target.x, 0.0);
    }
}
