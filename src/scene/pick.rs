//! Picking: the ray under a point of the view, and the joint whose limb box it meets first.

use glam::{Mat4, Vec2, Vec3};

use crate::motion::JointId;
use crate::scene::limbs::{LimbStyle, limb_boxes};
use crate::scene::view::Character;

/// A half-line from `origin` along the unit vector `direction`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where it starts.
    pub origin: Vec3,
    /// Where it goes (unit length).
    pub direction: Vec3,
}

impl Ray {
    /// The ray from `eye` through the point at `ndc` (Vulkan normalised device coordinates:
    /// x from -1 at the left to 1 at the right, y from -1 at the top to 1 at the bottom) of a
    /// view drawn with `clip_from_world`. `None` when the matrix cannot be inverted.
    pub fn through(eye: Vec3, clip_from_world: Mat4, ndc: Vec2) -> Option<Ray> {
        let world_from_clip = clip_from_world.inverse();
        let far = world_from_clip.project_point3(ndc.extend(1.0));
        let direction = (far - eye).normalize_or_zero();
        (direction != Vec3::ZERO && direction.is_finite() && eye.is_finite()).then_some(Ray {
            origin: eye,
            direction,
        })
    }

    /// How far along the ray it enters the box `world_from_box` (the unit cube's transform),
    /// if it meets it in front of the origin.
    pub fn box_distance(&self, world_from_box: Mat4) -> Option<f32> {
        let box_from_world = world_from_box.inverse();
        if !box_from_world.is_finite() {
            return None;
        }
        // An affine map keeps the ray's parameter: a point at t stays at t.
        let origin = box_from_world.transform_point3(self.origin);
        let direction = box_from_world.transform_vector3(self.direction);
        let (mut near, mut far) = (0.0f32, f32::INFINITY);
        for axis in 0..3 {
            let (start, step) = (origin[axis], direction[axis]);
            if step.abs() < 1e-12 {
                if start.abs() > 0.5 {
                    return None;
                }
                continue;
            }
            let (a, b) = ((-0.5 - start) / step, (0.5 - start) / step);
            near = near.max(a.min(b));
            far = far.min(a.max(b));
            if near > far {
                return None;
            }
        }
        Some(near)
    }
}

/// The character and joint whose limb box (drawn with `style`, fattened to at least
/// `min_thickness_fraction` of the character's height so thin limbs can be hit) `ray` meets
/// first, as `(index in characters, joint)`.
pub fn pick_joint(
    ray: &Ray,
    characters: &[Character<'_>],
    style: &LimbStyle,
    min_thickness_fraction: f32,
) -> Option<(usize, JointId, f32)> {
    let style = LimbStyle {
        thickness_fraction: style.thickness_fraction.max(min_thickness_fraction),
        ..*style
    };
    let mut best: Option<(usize, JointId, f32)> = None;
    for (index, character) in characters.iter().enumerate() {
        for (joint, world_from_box) in limb_boxes(
            character.skeleton,
            character.pose,
            character.height,
            &style,
            character.links,
        ) {
            if let Some(distance) = ray.box_distance(world_from_box)
                && best.is_none_or(|(_, _, nearest)| distance < nearest)
            {
                best = Some((index, joint, distance));
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_ray_meets_a_box_where_it_enters_it() {
        let ray = Ray {
            origin: Vec3::new(0.0, 0.0, 10.0),
            direction: Vec3::NEG_Z,
        };
        let cube = Mat4::from_translation(Vec3::new(0.0, 0.0, 2.0));
        assert_eq!(ray.box_distance(cube), Some(7.5));
        let beside = Mat4::from_translation(Vec3::new(3.0, 0.0, 2.0));
        assert_eq!(ray.box_distance(beside), None);
        let behind = Mat4::from_translation(Vec3::new(0.0, 0.0, 20.0));
        assert_eq!(ray.box_distance(behind), None);
        // A long thin box along x, turned and stretched.
        let stretched = Mat4::from_scale_rotation_translation(
            Vec3::new(4.0, 0.1, 0.1),
            glam::Quat::from_rotation_y(std::f32::consts::FRAC_PI_2),
            Vec3::ZERO,
        );
        let distance = ray.box_distance(stretched).expect("hits the stick end on");
        assert!((distance - 8.0).abs() < 1e-4, "{distance}");
        assert_eq!(ray.box_distance(Mat4::ZERO), None);
    }

    #[test]
    fn the_ray_through_the_middle_of_the_view_looks_at_the_target() {
        let camera = crate::scene::OrbitCamera {
            target: Vec3::new(1.0, 1.0, 0.0),
            azimuth_degrees: 30.0,
            elevation_degrees: 20.0,
            distance: 5.0,
            vertical_fov_degrees: 45.0,
            up: crate::scene::UpAxis::Y,
        };
        let clip_from_world = camera.clip_from_world(1.5, 0.1, 100.0);
        let ray = Ray::through(camera.eye(), clip_from_world, Vec2::ZERO).expect("a ray");
        let to_target = (camera.target - camera.eye()).normalize();
        assert!(ray.direction.dot(to_target) > 0.9999);
        // The top of the view is above the middle.
        let up = Ray::through(camera.eye(), clip_from_world, Vec2::new(0.0, -1.0)).expect("a ray");
        assert!(up.direction.y > ray.direction.y);
    }
}
