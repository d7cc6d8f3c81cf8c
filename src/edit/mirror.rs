//! Mirroring a pose edit to the other side of a character: which joint is a joint's opposite
//! (by its Left/Right name), which axis crosses the character from side to side, and how a
//! channel's change maps onto the opposite joint's channel.
//!
//! A mirror is the reflection across the plane through the character's middle that is normal to
//! its side-to-side axis `s`. It maps a rotation about `s` to the same rotation, a rotation about
//! either other axis to its opposite, a move along `s` to its opposite and any other move to
//! itself. BVH joints' rest frames are all aligned with the file's axes, so this holds channel
//! by channel for skeletons built symmetric.
#![forbid(unsafe_code)]

use crate::motion::skeleton::{Channel, JointId, Skeleton};

/// The name of the joint on the other side: `LeftArm` ↔ `RightArm`, `mixamorig:LeftHand` ↔
/// `mixamorig:RightHand`, `lShldr` ↔ `rShldr`, `L_Hip` ↔ `R_Hip`, `upperarm_l` ↔ `upperarm_r`,
/// `hand.L` ↔ `hand.R`. `None` when the name names no side.
pub fn opposite_name(name: &str) -> Option<String> {
    for (from, to) in [
        ("Left", "Right"),
        ("Right", "Left"),
        ("left", "right"),
        ("right", "left"),
        ("LEFT", "RIGHT"),
        ("RIGHT", "LEFT"),
    ] {
        if let Some(at) = name.find(from) {
            return Some(format!("{}{to}{}", &name[..at], &name[at + from.len()..]));
        }
    }
    let swap = |side: char| match side {
        'L' => Some('R'),
        'R' => Some('L'),
        'l' => Some('r'),
        'r' => Some('l'),
        _ => None,
    };
    let mut characters = name.chars();
    // A side letter in front of a capital, a digit or a separator: `lShldr`, `L_Hip`, `R.Arm`.
    if let (Some(first), Some(second)) = (characters.next(), characters.next())
        && let Some(other) = swap(first)
        && (second.is_uppercase() || second.is_ascii_digit() || "_.-: ".contains(second))
    {
        return Some(format!("{other}{}", &name[first.len_utf8()..]));
    }
    // A side letter after a separator at the end: `upperarm_l`, `hand.R`, `Foot L`.
    let mut backwards = name.chars().rev();
    if let (Some(last), Some(before)) = (backwards.next(), backwards.next())
        && let Some(other) = swap(last)
        && "_.-: ".contains(before)
    {
        return Some(format!("{}{other}", &name[..name.len() - last.len_utf8()]));
    }
    None
}

/// Which joint mirrors which in one skeleton, and across which axis.
#[derive(Clone, Debug, PartialEq)]
pub struct Mirror {
    /// `opposite[joint]`: the joint on the other side, if it has one.
    opposite: Vec<Option<JointId>>,
    /// The axis (0 x, 1 y, 2 z) that crosses the character from side to side.
    side_axis: usize,
}

impl Mirror {
    /// Pairs the joints of `skeleton` by name (`names(joint)` gives a joint's current name) and
    /// finds the side axis from the rest positions of the pairs: the axis along which paired
    /// joints lie furthest apart (x when no pair is apart).
    pub fn new<'a>(skeleton: &Skeleton, names: impl Fn(JointId) -> &'a str) -> Mirror {
        let index_of_name: std::collections::HashMap<&str, JointId> = skeleton
            .ids()
            .filter(|&id| !skeleton.joint(id).is_end_site)
            .map(|id| (names(id), id))
            .collect();
        let opposite: Vec<Option<JointId>> = skeleton
            .ids()
            .map(|id| {
                if skeleton.joint(id).is_end_site {
                    return None;
                }
                let other = index_of_name.get(opposite_name(names(id))?.as_str())?;
                (*other != id).then_some(*other)
            })
            .collect();
        let rest = skeleton.rest_positions();
        let mut spread = [0.0f32; 3];
        for (joint, other) in opposite.iter().enumerate() {
            if let Some(other) = other {
                let apart = (rest[joint] - rest[other.index()]).abs();
                for (axis, total) in spread.iter_mut().enumerate() {
                    *total += apart[axis];
                }
            }
        }
        let side_axis = (0..3)
            .max_by(|&a, &b| spread[a].total_cmp(&spread[b]).then(b.cmp(&a)))
            .unwrap_or(0);
        Mirror {
            opposite,
            side_axis,
        }
    }

    /// The joint on the other side of `joint`.
    pub fn opposite(&self, joint: JointId) -> Option<JointId> {
        self.opposite.get(joint.index()).copied().flatten()
    }

    /// The axis (0 x, 1 y, 2 z) that crosses the character from side to side.
    pub fn side_axis(&self) -> usize {
        self.side_axis
    }

    /// How a change of `channel` looks on the other side: `1` or `-1`.
    pub fn sign(&self, channel: Channel) -> f32 {
        let along_side = channel.axis() == self.side_axis;
        if along_side == channel.is_rotation() {
            1.0
        } else {
            -1.0
        }
    }

    /// The channel column on the opposite joint that mirrors column `column` of `skeleton`,
    /// and the sign its change takes there; `None` for a joint without an opposite or a
    /// channel the opposite joint does not have.
    pub fn mirrored_column(&self, skeleton: &Skeleton, column: usize) -> Option<(usize, f32)> {
        let joint = skeleton.ids().find(|&id| {
            let first = skeleton.first_channel(id);
            (first..first + skeleton.joint(id).channels.len()).contains(&column)
        })?;
        let channel = skeleton.joint(joint).channels[column - skeleton.first_channel(joint)];
        let other = self.opposite(joint)?;
        let other_column = skeleton.channel_index(other, channel)?;
        Some((other_column, self.sign(channel)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;

    #[test]
    fn names_swap_sides_in_every_exporter_style() {
        for (name, other) in [
            ("LeftArm", "RightArm"),
            ("RightUpLeg", "LeftUpLeg"),
            ("mixamorig:LeftHand", "mixamorig:RightHand"),
            ("ShoulderLeft", "ShoulderRight"),
            ("left_knee", "right_knee"),
            ("lShldr", "rShldr"),
            ("rThigh", "lThigh"),
            ("L_Hip", "R_Hip"),
            ("R.Arm", "L.Arm"),
            ("upperarm_l", "upperarm_r"),
            ("hand.R", "hand.L"),
            ("Foot L", "Foot R"),
            ("l1", "r1"),
        ] {
            assert_eq!(opposite_name(name).as_deref(), Some(other), "{name}");
        }
        for name in [
            "Hips",
            "Spine",
            "Head",
            "lowerback",
            "Root",
            "neck",
            "R",
            "leftover",
        ] {
            if name == "leftover" {
                // A side word anywhere counts, as in `ShoulderLeft`.
                assert_eq!(opposite_name(name).as_deref(), Some("rightover"));
            } else {
                assert_eq!(opposite_name(name), None, "{name}");
            }
        }
    }

    #[test]
    fn the_demo_pairs_left_with_right_across_x() {
        let clip = demo_clip();
        let skeleton = &clip.skeleton;
        let mirror = Mirror::new(skeleton, |id| skeleton.joint(id).name.as_str());
        assert_eq!(mirror.side_axis(), 0);
        let left = skeleton.find("LeftUpLeg").expect("LeftUpLeg");
        let right = skeleton.find("RightUpLeg").expect("RightUpLeg");
        assert_eq!(mirror.opposite(left), Some(right));
        assert_eq!(mirror.opposite(right), Some(left));
        let hips = skeleton.find("Hips").expect("Hips");
        assert_eq!(mirror.opposite(hips), None);
        let z_rotation = skeleton
            .channel_index(left, Channel::RotationZ)
            .expect("Zrotation");
        let (column, sign) = mirror
            .mirrored_column(skeleton, z_rotation)
            .expect("a mirrored column");
        assert_eq!(
            Some(column),
            skeleton.channel_index(right, Channel::RotationZ)
        );
        assert_eq!(sign, -1.0);
        let x_rotation = skeleton
            .channel_index(left, Channel::RotationX)
            .expect("Xrotation");
        assert_eq!(
            mirror.mirrored_column(skeleton, x_rotation),
            skeleton
                .channel_index(right, Channel::RotationX)
                .map(|column| (column, 1.0))
        );
        let hips_rotation = skeleton
            .channel_index(hips, Channel::RotationY)
            .expect("Yrotation");
        assert_eq!(mirror.mirrored_column(skeleton, hips_rotation), None);
    }

    #[test]
    fn mirrored_rotations_are_reflections_of_the_original() {
        use crate::motion::rotation::quat_from_rotation_channels;
        use glam::{Mat3, Vec3};
        // The reflection across x = 0 conjugates a rotation: M R M.
        let reflection = Mat3::from_diagonal(Vec3::new(-1.0, 1.0, 1.0));
        let mirror = Mirror {
            opposite: Vec::new(),
            side_axis: 0,
        };
        let angles = [(2, 25.0f32), (0, -40.0), (1, 70.0)];
        let channels = [Channel::RotationZ, Channel::RotationX, Channel::RotationY];
        let mirrored: Vec<(usize, f32)> = angles
            .iter()
            .zip(channels)
            .map(|(&(axis, degrees), channel)| (axis, degrees * mirror.sign(channel)))
            .collect();
        let original = Mat3::from_quat(quat_from_rotation_channels(&angles));
        let expected = reflection * original * reflection;
        let got = Mat3::from_quat(quat_from_rotation_channels(&mirrored));
        assert!(
            (expected - got)
                .abs()
                .to_cols_array()
                .iter()
                .all(|d| *d < 1e-5),
            "{expected} vs {got}"
        );
        assert_eq!(mirror.sign(Channel::PositionX), -1.0);
        assert_eq!(mirror.sign(Channel::PositionY), 1.0);
    }
}
