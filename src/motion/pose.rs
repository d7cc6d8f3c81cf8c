//! Forward kinematics: channel values of a frame (or a fractional time) to every joint's
//! transform in world space.

use glam::{Affine3A, Quat, Vec3, Vec3A};

use crate::motion::clip::Motion;
use crate::motion::rotation::{axis_quat, half_angle_sin_cos};
use crate::motion::skeleton::Skeleton;

/// How position channels combine with a joint's OFFSET.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PositionChannels {
    /// A position channel replaces that component of the OFFSET (Blender, BVHView, assimp).
    #[default]
    Replace,
    /// A position channel is added to the OFFSET (three.js, the literal reading of the format).
    Add,
}

/// How a pose between two frames is found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Sampling {
    /// The frame nearest the time.
    #[default]
    Nearest,
    /// Linear blend of the two frames around the time: translations mixed, rotations slerped.
    Linear,
}

/// A rotation followed by a translation; joints carry no scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RigidTransform {
    /// Rotation part.
    pub rotation: Quat,
    /// Translation part, in file units.
    pub translation: Vec3A,
}

impl RigidTransform {
    /// The transform that changes nothing.
    pub const IDENTITY: RigidTransform = RigidTransform {
        rotation: Quat::IDENTITY,
        translation: Vec3A::ZERO,
    };

    /// `self * child`: first `child`, then `self`.
    #[inline(always)]
    pub fn then_child(&self, child: &RigidTransform) -> RigidTransform {
        RigidTransform {
            rotation: self.rotation * child.rotation,
            translation: self.translation + self.rotation.mul_vec3a(child.translation),
        }
    }

    /// Maps a point given in this transform's local space.
    pub fn transform_point(&self, point: Vec3) -> Vec3 {
        Vec3::from(self.translation + self.rotation.mul_vec3a(point.into()))
    }

    /// The same transform as an affine matrix.
    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_rotation_translation(self.rotation, self.translation.into())
    }

    /// Blends towards `other`: translation linearly, rotation by slerp.
    pub fn blend(&self, other: &RigidTransform, weight: f32) -> RigidTransform {
        RigidTransform {
            rotation: self.rotation.slerp(other.rotation, weight).normalize(),
            translation: self.translation.lerp(other.translation, weight),
        }
    }
}

/// Every joint's transform at one moment, reused from frame to frame.
#[derive(Clone, Debug, Default)]
pub struct Pose {
    /// `world_from_joint[joint]`: joint space to world space, in skeleton order.
    pub world_from_joint: Vec<RigidTransform>,
    parent_from_joint: Vec<RigidTransform>,
    blend_scratch: Vec<RigidTransform>,
}

impl Pose {
    /// World position of each joint (including End Sites), in skeleton order.
    pub fn positions(&self) -> impl Iterator<Item = Vec3> + '_ {
        self.world_from_joint
            .iter()
            .map(|transform| Vec3::from(transform.translation))
    }

    /// `parent_from_joint[joint]` of the last evaluated frame (blended when sampled between).
    pub fn parent_from_joint(&self) -> &[RigidTransform] {
        &self.parent_from_joint
    }
}

#[derive(Clone, Debug)]
struct JointRecipe {
    parent: Option<usize>,
    offset: Vec3A,
    /// Frame-row index of the x, y and z position channel, if present.
    position_channels: [Option<u32>; 3],
    rotations: std::ops::Range<usize>,
}

/// Precomputed forward kinematics for one skeleton: a flat loop over joints per frame.
#[derive(Clone, Debug)]
pub struct ForwardKinematics {
    recipes: Vec<JointRecipe>,
    position_channels: PositionChannels,
    /// Frame-row index and axis of every rotation channel, joint after joint.
    rotation_channel_index: Vec<usize>,
    rotation_axis: Vec<usize>,
    angle_scratch: Vec<f32>,
    sine_scratch: Vec<f32>,
    cosine_scratch: Vec<f32>,
}

impl ForwardKinematics {
    /// Prepares forward kinematics for `skeleton` with the given position-channel rule.
    pub fn new(skeleton: &Skeleton, position_channels: PositionChannels) -> ForwardKinematics {
        let mut recipes = Vec::with_capacity(skeleton.joints().len());
        let mut rotation_channel_index = Vec::new();
        let mut rotation_axis = Vec::new();
        for id in skeleton.ids() {
            let joint = skeleton.joint(id);
            let first = skeleton.first_channel(id);
            let mut positions = [None; 3];
            let rotation_start = rotation_channel_index.len();
            for (offset_in_joint, channel) in joint.channels.iter().enumerate() {
                let row_index = first + offset_in_joint;
                if channel.is_rotation() {
                    rotation_channel_index.push(row_index);
                    rotation_axis.push(channel.axis());
                } else {
                    positions[channel.axis()] = Some(row_index as u32);
                }
            }
            recipes.push(JointRecipe {
                parent: joint.parent.map(|parent| parent.index()),
                offset: joint.offset.into(),
                position_channels: positions,
                rotations: rotation_start..rotation_channel_index.len(),
            });
        }
        let rotation_count = rotation_channel_index.len();
        ForwardKinematics {
            recipes,
            position_channels,
            rotation_channel_index,
            rotation_axis,
            angle_scratch: vec![0.0; rotation_count],
            sine_scratch: vec![0.0; rotation_count],
            cosine_scratch: vec![0.0; rotation_count],
        }
    }

    /// The position-channel rule this was built with.
    pub fn position_channels(&self) -> PositionChannels {
        self.position_channels
    }

    /// Local transforms of every joint for one frame row.
    fn fill_parent_from_joint(&mut self, row: &[f32], parent_from_joint: &mut Vec<RigidTransform>) {
        for (angle, &index) in self.angle_scratch.iter_mut().zip(&self.rotation_channel_index) {
            *angle = row[index];
        }
        half_angle_sin_cos(
            &self.angle_scratch,
            &mut self.sine_scratch,
            &mut self.cosine_scratch,
        );
        parent_from_joint.clear();
        let add = self.position_channels == PositionChannels::Add;
        for recipe in &self.recipes {
            let mut translation = recipe.offset;
            for (axis, channel) in recipe.position_channels.iter().enumerate() {
                if let Some(index) = channel {
                    let value = row[*index as usize];
                    translation[axis] = if add { translation[axis] + value } else { value };
                }
            }
            let mut rotation = Quat::IDENTITY;
            for k in recipe.rotations.clone() {
                rotation *= axis_quat(
                    self.rotation_axis[k],
                    self.sine_scratch[k],
                    self.cosine_scratch[k],
                );
            }
            parent_from_joint.push(RigidTransform {
                rotation,
                translation,
            });
        }
    }

    fn compose(&self, parent_from_joint: &[RigidTransform], world_from_joint: &mut Vec<RigidTransform>) {
        world_from_joint.clear();
        for (recipe, local) in self.recipes.iter().zip(parent_from_joint) {
            let world = match recipe.parent {
                Some(parent) => world_from_joint[parent].then_child(local),
                None => *local,
            };
            world_from_joint.push(world);
        }
    }

    /// Evaluates one frame row (its length must be the skeleton's channel count).
    pub fn evaluate_row(&mut self, row: &[f32], pose: &mut Pose) {
        let mut locals = std::mem::take(&mut pose.parent_from_joint);
        self.fill_parent_from_joint(row, &mut locals);
        self.compose(&locals, &mut pose.world_from_joint);
        pose.parent_from_joint = locals;
    }

    /// Evaluates a whole frame of `motion` (clamped to the last frame). A motion without
    /// frames gives the rest pose.
    pub fn evaluate_frame(&mut self, motion: &Motion, frame: usize, pose: &mut Pose) {
        if motion.frame_count() == 0 {
            let zeros = vec![0.0; motion.channel_count()];
            self.evaluate_row(&zeros, pose);
        } else {
            self.evaluate_row(motion.frame(frame.min(motion.frame_count() - 1)), pose);
        }
    }

    /// Evaluates the pose at `time_secs` (clamped to the clip), frame `n` being at
    /// `n * frame_time_secs`.
    pub fn evaluate_time(&mut self, motion: &Motion, time_secs: f64, sampling: Sampling, pose: &mut Pose) {
        let last = motion.frame_count().saturating_sub(1);
        let position = (time_secs / motion.frame_time_secs()).clamp(0.0, last as f64);
        match sampling {
            Sampling::Nearest => self.evaluate_frame(motion, position.round() as usize, pose),
            Sampling::Linear => {
                let before = position.floor() as usize;
                let after = (before + 1).min(last);
                let weight = (position - before as f64) as f32;
                if after == before || weight == 0.0 {
                    self.evaluate_frame(motion, before, pose);
                    return;
                }
                let mut before_locals = std::mem::take(&mut pose.parent_from_joint);
                let mut after_locals = std::mem::take(&mut pose.blend_scratch);
                self.fill_parent_from_joint(motion.frame(before), &mut before_locals);
                self.fill_parent_from_joint(motion.frame(after), &mut after_locals);
                for (a, b) in before_locals.iter_mut().zip(&after_locals) {
                    *a = a.blend(b, weight);
                }
                self.compose(&before_locals, &mut pose.world_from_joint);
                pose.parent_from_joint = before_locals;
                pose.blend_scratch = after_locals;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::skeleton::{Channel, Joint, JointId};

    fn chain(channels: Vec<Channel>) -> Skeleton {
        Skeleton::new(vec![
            Joint {
                name: "Root".into(),
                parent: None,
                offset: Vec3::new(1.0, 2.0, 3.0),
                channels,
                is_end_site: false,
            },
            Joint {
                name: "Tip".into(),
                parent: Some(JointId(0)),
                offset: Vec3::new(0.0, 10.0, 0.0),
                channels: vec![],
                is_end_site: true,
            },
        ])
        .expect("valid chain")
    }

    fn assert_close(actual: Vec3, expected: Vec3) {
        assert!((actual - expected).length() < 1e-4, "{actual} != {expected}");
    }

    #[test]
    fn position_channels_replace_or_add_to_the_offset() {
        let skeleton = chain(vec![Channel::PositionX, Channel::PositionZ]);
        let motion = Motion::new(0.1, 2, vec![5.0, 7.0]).expect("one frame");
        let mut pose = Pose::default();
        ForwardKinematics::new(&skeleton, PositionChannels::Replace).evaluate_frame(&motion, 0, &mut pose);
        assert_close(pose.positions().next().expect("root"), Vec3::new(5.0, 2.0, 7.0));
        ForwardKinematics::new(&skeleton, PositionChannels::Add).evaluate_frame(&motion, 0, &mut pose);
        assert_close(pose.positions().next().expect("root"), Vec3::new(6.0, 2.0, 10.0));
    }

    #[test]
    fn linear_sampling_blends_halfway_between_frames() {
        let skeleton = chain(vec![Channel::PositionX, Channel::RotationZ]);
        let motion = Motion::new(0.5, 2, vec![0.0, 0.0, 10.0, 90.0]).expect("two frames");
        let mut fk = ForwardKinematics::new(&skeleton, PositionChannels::Replace);
        let mut pose = Pose::default();
        fk.evaluate_time(&motion, 0.25, Sampling::Linear, &mut pose);
        let positions: Vec<Vec3> = pose.positions().collect();
        assert_close(positions[0], Vec3::new(5.0, 2.0, 3.0));
        let angle = 45f32.to_radians();
        assert_close(positions[1], Vec3::new(5.0 - 10.0 * angle.sin(), 2.0 + 10.0 * angle.cos(), 3.0));
        fk.evaluate_time(&motion, 0.3, Sampling::Nearest, &mut pose);
        assert_close(pose.positions().next().expect("root"), Vec3::new(10.0, 2.0, 3.0));
        fk.evaluate_time(&motion, 99.0, Sampling::Linear, &mut pose);
        assert_close(pose.positions().next().expect("root"), Vec3::new(10.0, 2.0, 3.0));
    }
}
