//! How a character is placed on stage for display only: the unit its file seems to be in,
//! its display scale, and "in place", which hides each root's travel across the floor.
//! Nothing here changes what is saved.

use glam::{Vec2, Vec3};

use crate::motion::{Pose, Skeleton};
use crate::scene::figure::FigureLinks;

/// Smallest display scale a character is shown at.
pub const MIN_DISPLAY_SCALE: f32 = 1e-6;
/// Largest display scale a character is shown at.
pub const MAX_DISPLAY_SCALE: f32 = 1e6;

/// The length unit a file's numbers seem to be in, guessed from how tall its figure is,
/// taking it to be a person between [`UnitGuess::PERSON_METRES`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UnitGuess {
    /// Metres.
    Metres,
    /// Centimetres.
    Centimetres,
    /// Inches.
    Inches,
    /// None of those: shown as the file has it.
    AsIs,
}

impl UnitGuess {
    /// The heights, in metres, a person's figure is taken to have: a crouch or a child at the
    /// low end, a raised arm at the high end.
    pub const PERSON_METRES: std::ops::RangeInclusive<f32> = 1.0..=2.5;

    /// The unit in which a figure `height` file units tall is a person; `AsIs` when no unit
    /// makes it one (or the height is not a positive number).
    pub fn from_height(height: f32) -> UnitGuess {
        [UnitGuess::Metres, UnitGuess::Centimetres, UnitGuess::Inches]
            .into_iter()
            .find(|unit| {
                let metres = height * unit.metres_per_unit();
                height.is_finite() && UnitGuess::PERSON_METRES.contains(&metres)
            })
            .unwrap_or(UnitGuess::AsIs)
    }

    /// How many metres one unit is (1 for `AsIs`).
    pub fn metres_per_unit(self) -> f32 {
        match self {
            UnitGuess::Metres | UnitGuess::AsIs => 1.0,
            UnitGuess::Centimetres => 0.01,
            UnitGuess::Inches => 0.0254,
        }
    }

    /// What a length in unit `b` is in unit `a`: 1 unless both are guessed and differ.
    pub fn ratio(a: UnitGuess, b: UnitGuess) -> f32 {
        match (a, b) {
            (UnitGuess::AsIs, _) | (_, UnitGuess::AsIs) => 1.0,
            (a, b) => b.metres_per_unit() / a.metres_per_unit(),
        }
    }

    /// What the characters panel calls it: `m`, `cm`, `inch` or `as is`.
    pub fn name(self) -> &'static str {
        match self {
            UnitGuess::Metres => "m",
            UnitGuess::Centimetres => "cm",
            UnitGuess::Inches => "inch",
            UnitGuess::AsIs => "as is",
        }
    }
}

/// A display scale kept within [`MIN_DISPLAY_SCALE`]..=[`MAX_DISPLAY_SCALE`]; anything not a
/// positive number is 1.
pub fn sane_display_scale(scale: f32) -> f32 {
    if scale.is_finite() && scale > 0.0 {
        scale.clamp(MIN_DISPLAY_SCALE, MAX_DISPLAY_SCALE)
    } else {
        1.0
    }
}

/// Shows a pose in place: each root's tree is shifted across the floor (x and z, Y up) so
/// that its anchor joint stays where it was at the start, keeping its height and turning.
/// The anchor is the tree's first joint of the body, so a static ground root joined to
/// moving hips pins the hips.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InPlace {
    /// Per joint, the index of its tree in `anchors`.
    tree_of_joint: Vec<usize>,
    /// Per tree: the anchor joint and where it stands on the floor (x, z) at the start.
    anchors: Vec<(usize, Vec2)>,
}

impl InPlace {
    /// The rule for `skeleton` whose body `links` tells, pinning each anchor where
    /// `start` (a pose shown Y up, usually the first frame's) has it. O(joints).
    pub fn new(skeleton: &Skeleton, links: &FigureLinks, start: &Pose) -> InPlace {
        let mut tree_of_joint = Vec::with_capacity(skeleton.joints().len());
        let mut anchors: Vec<(usize, Vec2)> = Vec::new();
        // Whether each tree's anchor is still its root, waiting for a joint of the body.
        let mut anchor_is_detached: Vec<bool> = Vec::new();
        for (index, joint) in skeleton.joints().iter().enumerate() {
            let tree = match joint
                .parent
                .and_then(|parent| tree_of_joint.get(parent.index()))
            {
                Some(&tree) => tree,
                None => {
                    anchors.push((index, Vec2::ZERO));
                    anchor_is_detached.push(true);
                    anchors.len() - 1
                }
            };
            tree_of_joint.push(tree);
            if anchor_is_detached[tree] && !links.is_detached(index) {
                anchors[tree].0 = index;
                anchor_is_detached[tree] = false;
            }
        }
        for (joint, at_start) in &mut anchors {
            *at_start = start
                .world_from_joint
                .get(*joint)
                .map_or(Vec2::ZERO, |transform| {
                    floor_position(transform.translation.into())
                });
        }
        InPlace {
            tree_of_joint,
            anchors,
        }
    }

    /// Shifts each tree of `pose` (shown Y up) across the floor so that its anchor is where
    /// it started. O(joints).
    pub fn apply(&self, pose: &mut Pose) {
        let shifts: Vec<Vec3> = self
            .anchors
            .iter()
            .map(|&(joint, at_start)| {
                pose.world_from_joint
                    .get(joint)
                    .map_or(Vec3::ZERO, |transform| {
                        let travel = floor_position(transform.translation.into()) - at_start;
                        Vec3::new(-travel.x, 0.0, -travel.y)
                    })
            })
            .collect();
        for (transform, tree) in pose.world_from_joint.iter_mut().zip(&self.tree_of_joint) {
            if let Some(shift) = shifts.get(*tree).filter(|shift| shift.is_finite()) {
                transform.translation += glam::Vec3A::from(*shift);
            }
        }
    }
}

/// Where a point stands on the floor: its x and z.
fn floor_position(point: Vec3) -> Vec2 {
    Vec2::new(point.x, point.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{Channel, ForwardKinematics, Joint, JointId, PositionChannels};

    #[test]
    fn a_person_s_height_tells_the_unit() {
        assert_eq!(UnitGuess::from_height(1.75), UnitGuess::Metres);
        assert_eq!(UnitGuess::from_height(172.0), UnitGuess::Centimetres);
        assert_eq!(UnitGuess::from_height(68.0), UnitGuess::Inches);
        // CMU's converted files are about 20 units tall: no unit makes that a person.
        assert_eq!(UnitGuess::from_height(20.0), UnitGuess::AsIs);
        assert_eq!(UnitGuess::from_height(390.0), UnitGuess::AsIs);
        assert_eq!(UnitGuess::from_height(0.0), UnitGuess::AsIs);
        assert_eq!(UnitGuess::from_height(f32::NAN), UnitGuess::AsIs);
        assert_eq!(UnitGuess::from_height(f32::INFINITY), UnitGuess::AsIs);
        let names: Vec<_> = [172.0, 1.7, 68.0, 20.0]
            .map(|height| UnitGuess::from_height(height).name())
            .to_vec();
        assert_eq!(names, ["cm", "m", "inch", "as is"]);
    }

    #[test]
    fn display_scales_are_positive_and_bounded() {
        assert_eq!(sane_display_scale(0.05), 0.05);
        assert_eq!(sane_display_scale(0.0), 1.0);
        assert_eq!(sane_display_scale(-2.0), 1.0);
        assert_eq!(sane_display_scale(f32::NAN), 1.0);
        assert_eq!(sane_display_scale(1e30), MAX_DISPLAY_SCALE);
    }

    fn joint(name: &str, parent: Option<usize>, offset: Vec3, channels: Vec<Channel>) -> Joint {
        Joint {
            name: name.to_owned(),
            parent: parent.map(|parent| JointId(parent as u32)),
            offset,
            channels,
            is_end_site: false,
        }
    }

    #[test]
    fn in_place_keeps_the_height_and_turning_but_not_the_travel() {
        use Channel::*;
        let skeleton = Skeleton::new(vec![
            joint(
                "Hips",
                None,
                Vec3::ZERO,
                vec![PositionX, PositionY, PositionZ, RotationY],
            ),
            joint("Head", Some(0), Vec3::new(0.0, 0.0, 1.0), Vec::new()),
        ])
        .expect("a skeleton");
        let mut kinematics = ForwardKinematics::new(&skeleton, PositionChannels::Replace);
        let mut start = Pose::default();
        kinematics.evaluate_row(&[2.0, 1.0, 3.0, 0.0], &mut start);
        let in_place = InPlace::new(&skeleton, FigureLinks::rigid(), &start);
        let mut later = Pose::default();
        // Walked 5 along x, rose by 0.5 and turned 90° about y.
        kinematics.evaluate_row(&[7.0, 1.5, 3.0, 90.0], &mut later);
        in_place.apply(&mut later);
        let positions: Vec<Vec3> = later.positions().collect();
        assert!((positions[0] - Vec3::new(2.0, 1.5, 3.0)).length() < 1e-5);
        // The head still turns with the hips: +z turned 90° about y is +x.
        assert!((positions[1] - Vec3::new(3.0, 1.5, 3.0)).length() < 1e-5);
    }
}
