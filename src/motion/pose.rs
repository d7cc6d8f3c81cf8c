//! Forward kinematics: channel values of a frame (or a fractional time) to every joint's
//! transform in world space.

use glam::{Affine3A, Quat, Vec3, Vec3A};

use crate::motion::clip::Motion;
use crate::motion::rotation::half_angle_sin_cos;
use crate::motion::skeleton::{JointId, Skeleton};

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

    /// `self * T(translation)`: a child that only moves, like an End Site.
    #[inline(always)]
    pub fn then_translation(&self, translation: Vec3A) -> RigidTransform {
        RigidTransform {
            rotation: self.rotation,
            translation: self.translation + self.rotation.mul_vec3a(translation),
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
    /// Moves the whole pose: every `world_from_joint` becomes `new_world_from_world *
    /// world_from_joint` (for example to show a Z-up file Y up).
    pub fn transform_world(&mut self, new_world_from_world: &RigidTransform) {
        for transform in &mut self.world_from_joint {
            *transform = new_world_from_world.then_child(transform);
        }
    }

    /// Scales the whole pose about the world origin by `factor` (to show it at another
    /// size): every joint's position is multiplied, its rotation kept.
    pub fn scale_world(&mut self, factor: f32) {
        for transform in &mut self.world_from_joint {
            transform.translation *= factor;
        }
    }

    /// World position of each joint (including End Sites), in skeleton order.
    pub fn positions(&self) -> impl Iterator<Item = Vec3> + '_ {
        self.world_from_joint
            .iter()
            .map(|transform| Vec3::from(transform.translation))
    }
}

/// Joints processed together in the vectorised rotation loop.
const LANES: usize = 8;

#[derive(Clone, Debug)]
struct JointRecipe {
    /// The joint's index in the skeleton (and in the pose).
    joint: usize,
    parent: Option<usize>,
    offset: Vec3A,
    /// Frame-row index of the x, y and z position channel, if present.
    position_channels: [Option<u32>; 3],
    has_position_channels: bool,
    /// The joint's lane in the rotation arrays; `None` for joints without rotation channels
    /// (End Sites), whose rotation is the identity.
    lane: Option<usize>,
}

/// Precomputed forward kinematics for one skeleton: a flat loop over joints per frame.
///
/// Every joint with rotation channels gets a lane with three rotation slots `a, b, c` (its
/// rotation channels in file order, then the unused axes at angle zero), so that its rotation
/// `R(a) R(b) R(c)` has one closed form, computed for all lanes at once in vectorisable loops.
#[derive(Clone, Debug)]
pub struct ForwardKinematics {
    /// The joints evaluated, parents first: every joint, or a subset closed under parents.
    recipes: Vec<JointRecipe>,
    /// Joints in the skeleton: the length of a pose's arrays.
    joint_count: usize,
    position_channels: PositionChannels,
    /// `(slot * stride + lane, frame-row index)` of every rotation channel; unused slots
    /// keep the angle zero.
    slot_channel: Vec<(usize, usize)>,
    /// Length of each slot's section of the scratch arrays: the lane count rounded up to a
    /// whole number of vector lanes.
    stride: usize,
    /// +1 when a lane's slot axes `a, b, c` are a cyclic order of x, y, z, -1 otherwise.
    slot_parity: Vec<f32>,
    /// `slot_is_axis[slot][axis][lane]`: 1 when that slot of the lane turns about `axis`.
    slot_is_axis: [[Vec<f32>; 3]; 3],
    scratch: RotationScratch,
}

/// Per-frame working arrays: three slot sections of `stride` lanes each.
#[derive(Clone, Debug, Default)]
struct RotationScratch {
    angles: Vec<f32>,
    sines: Vec<f32>,
    cosines: Vec<f32>,
    /// Local rotation quaternion components x, y, z, w of every lane.
    quaternion: [Vec<f32>; 4],
}

impl ForwardKinematics {
    /// Prepares forward kinematics for `skeleton` with the given position-channel rule.
    pub fn new(skeleton: &Skeleton, position_channels: PositionChannels) -> ForwardKinematics {
        ForwardKinematics::with_joints(
            skeleton,
            position_channels,
            &vec![true; skeleton.joints().len()],
        )
    }

    /// Forward kinematics of `joints` and the joints above them only (a foot needs its leg,
    /// the hips and the root, not the arms): a pose it fills has every joint's slot, but only
    /// those joints' transforms are computed; the others keep what the pose held (the
    /// identity in a new pose). Joints not in the skeleton are ignored.
    pub fn for_joints(
        skeleton: &Skeleton,
        position_channels: PositionChannels,
        joints: &[JointId],
    ) -> ForwardKinematics {
        let mut needed = vec![false; skeleton.joints().len()];
        for &joint in joints {
            if joint.index() >= needed.len() {
                continue;
            }
            needed[joint.index()] = true;
            for above in skeleton.ancestors(joint) {
                needed[above.index()] = true;
            }
        }
        ForwardKinematics::with_joints(skeleton, position_channels, &needed)
    }

    /// Forward kinematics of the joints marked in `needed` (closed under parents).
    fn with_joints(
        skeleton: &Skeleton,
        position_channels: PositionChannels,
        needed: &[bool],
    ) -> ForwardKinematics {
        let evaluated = |id: &JointId| needed.get(id.index()).copied().unwrap_or(false);
        let lane_count = skeleton
            .ids()
            .filter(evaluated)
            .filter(|&id| {
                skeleton
                    .joint(id)
                    .channels
                    .iter()
                    .any(|channel| channel.is_rotation())
            })
            .count();
        let stride = lane_count.div_ceil(LANES) * LANES;
        let mut recipes = Vec::with_capacity(skeleton.joints().len());
        let mut slot_channel = Vec::new();
        let mut slot_parity = Vec::with_capacity(stride);
        let mut slot_is_axis: [[Vec<f32>; 3]; 3] = Default::default();
        for id in skeleton.ids().filter(evaluated) {
            let joint = skeleton.joint(id);
            let first = skeleton.first_channel(id);
            let mut positions = [None; 3];
            let mut slot_axes: Vec<usize> = Vec::with_capacity(3);
            for (offset_in_joint, channel) in joint.channels.iter().enumerate() {
                let row_index = first + offset_in_joint;
                if channel.is_rotation() {
                    slot_channel.push((slot_axes.len() * stride + slot_parity.len(), row_index));
                    slot_axes.push(channel.axis());
                } else {
                    positions[channel.axis()] = Some(row_index as u32);
                }
            }
            let lane = (!slot_axes.is_empty()).then_some(slot_parity.len());
            if lane.is_some() {
                // One channel per axis (the skeleton checks it): the unused axes fill the slots.
                for axis in 0..3 {
                    if !slot_axes.contains(&axis) {
                        slot_axes.push(axis);
                    }
                }
                for (slot, &axis) in slot_axes.iter().enumerate() {
                    for (candidate, weights) in slot_is_axis[slot].iter_mut().enumerate() {
                        weights.push(if candidate == axis { 1.0 } else { 0.0 });
                    }
                }
                let cyclic = matches!(slot_axes[..], [0, 1, 2] | [1, 2, 0] | [2, 0, 1]);
                slot_parity.push(if cyclic { 1.0 } else { -1.0 });
            }
            recipes.push(JointRecipe {
                joint: id.index(),
                parent: joint.parent.map(|parent| parent.index()),
                offset: joint.offset.into(),
                position_channels: positions,
                has_position_channels: positions.iter().any(Option::is_some),
                lane,
            });
        }
        slot_parity.resize(stride, 1.0);
        for weights in slot_is_axis.iter_mut().flatten() {
            weights.resize(stride, 0.0);
        }
        let zeros = |length: usize| vec![0.0f32; length];
        ForwardKinematics {
            recipes,
            joint_count: skeleton.joints().len(),
            position_channels,
            slot_channel,
            stride,
            slot_parity,
            slot_is_axis,
            scratch: RotationScratch {
                angles: zeros(3 * stride),
                sines: zeros(3 * stride),
                cosines: zeros(3 * stride),
                quaternion: [zeros(stride), zeros(stride), zeros(stride), zeros(stride)],
            },
        }
    }

    /// The position-channel rule this was built with.
    pub fn position_channels(&self) -> PositionChannels {
        self.position_channels
    }
    /// Fills the scratch quaternion components of every lane's local rotation.
    fn local_rotations(&mut self, row: &[f32]) {
        let scratch = &mut self.scratch;
        for &(slot, index) in &self.slot_channel {
            scratch.angles[slot] = row[index];
        }
        half_angle_sin_cos(&scratch.angles, &mut scratch.sines, &mut scratch.cosines);
        // (ca + sa ea)(cb + sb eb)(cc + sc ec) with ea x eb = sigma ec, expanded.
        let stride = self.stride;
        let (sa, rest) = scratch.sines.split_at(stride);
        let (sb, sc) = rest.split_at(stride);
        let (ca, rest) = scratch.cosines.split_at(stride);
        let (cb, cc) = rest.split_at(stride);
        let [qx, qy, qz, qw] = &mut scratch.quaternion;
        let [weights_a, weights_b, weights_c] = &self.slot_is_axis;
        // Eight joints at a time: fixed-size lanes compile to vector instructions.
        for lane_start in (0..stride).step_by(LANES) {
            let lanes = lane_start..lane_start + LANES;
            let lane = |values: &[f32]| -> [f32; LANES] {
                values[lanes.clone()]
                    .try_into()
                    .expect("arrays are padded to whole lanes")
            };
            let (sa, sb, sc, ca, cb, cc) =
                (lane(sa), lane(sb), lane(sc), lane(ca), lane(cb), lane(cc));
            let sigma = lane(&self.slot_parity);
            let weights = |slot: &[Vec<f32>; 3], axis: usize| lane(&slot[axis]);
            let (xa, xb, xc) = (
                weights(weights_a, 0),
                weights(weights_b, 0),
                weights(weights_c, 0),
            );
            let (ya, yb, yc) = (
                weights(weights_a, 1),
                weights(weights_b, 1),
                weights(weights_c, 1),
            );
            let (za, zb, zc) = (
                weights(weights_a, 2),
                weights(weights_b, 2),
                weights(weights_c, 2),
            );
            let mut out = [[0.0f32; LANES]; 4];
            for i in 0..LANES {
                let w1 = ca[i] * cb[i];
                let a1 = sa[i] * cb[i];
                let b1 = ca[i] * sb[i];
                let c1 = sigma[i] * sa[i] * sb[i];
                let along_a = a1 * cc[i] + sigma[i] * b1 * sc[i];
                let along_b = b1 * cc[i] - sigma[i] * a1 * sc[i];
                let along_c = w1 * sc[i] + c1 * cc[i];
                // Scatter the slot parts onto x, y and z without branches.
                out[0][i] = along_a * xa[i] + along_b * xb[i] + along_c * xc[i];
                out[1][i] = along_a * ya[i] + along_b * yb[i] + along_c * yc[i];
                out[2][i] = along_a * za[i] + along_b * zb[i] + along_c * zc[i];
                out[3][i] = w1 * cc[i] - c1 * sc[i];
            }
            qx[lanes.clone()].copy_from_slice(&out[0]);
            qy[lanes.clone()].copy_from_slice(&out[1]);
            qz[lanes.clone()].copy_from_slice(&out[2]);
            qw[lanes].copy_from_slice(&out[3]);
        }
    }

    /// A joint's local transform from the row and the scratch rotations.
    #[inline(always)]
    fn local_transform(&self, recipe: &JointRecipe, row: &[f32]) -> RigidTransform {
        let mut translation = recipe.offset;
        if recipe.has_position_channels {
            let add = self.position_channels == PositionChannels::Add;
            for (axis, channel) in recipe.position_channels.iter().enumerate() {
                if let Some(index) = channel {
                    let value = row[*index as usize];
                    translation[axis] = if add {
                        translation[axis] + value
                    } else {
                        value
                    };
                }
            }
        }
        let [qx, qy, qz, qw] = &self.scratch.quaternion;
        let rotation = recipe.lane.map_or(Quat::IDENTITY, |lane| {
            Quat::from_xyzw(qx[lane], qy[lane], qz[lane], qw[lane])
        });
        RigidTransform {
            rotation,
            translation,
        }
    }

    /// Local transforms of every joint for one frame row.
    fn fill_parent_from_joint(&mut self, row: &[f32], parent_from_joint: &mut Vec<RigidTransform>) {
        self.local_rotations(row);
        parent_from_joint.clear();
        for recipe in &self.recipes {
            parent_from_joint.push(self.local_transform(recipe, row));
        }
    }

    fn compose(
        &self,
        parent_from_joint: &[RigidTransform],
        world_from_joint: &mut Vec<RigidTransform>,
    ) {
        world_from_joint.clear();
        world_from_joint.resize(self.joint_count, RigidTransform::IDENTITY);
        for (recipe, local) in self.recipes.iter().zip(parent_from_joint) {
            world_from_joint[recipe.joint] = match recipe.parent {
                Some(parent) => world_from_joint[parent].then_child(local),
                None => *local,
            };
        }
    }

    /// Evaluates one frame row (its length must be the skeleton's channel count).
    pub fn evaluate_row(&mut self, row: &[f32], pose: &mut Pose) {
        self.local_rotations(row);
        let world = &mut pose.world_from_joint;
        world.resize(self.joint_count, RigidTransform::IDENTITY);
        for recipe in &self.recipes {
            let local = self.local_transform(recipe, row);
            // Parents come first, so `world[parent]` is already this frame's.
            world[recipe.joint] = match (recipe.parent, recipe.lane) {
                (Some(parent), Some(_)) => world[parent].then_child(&local),
                (Some(parent), None) => world[parent].then_translation(local.translation),
                (None, _) => local,
            };
        }
    }

    /// Evaluates the pose `weight` of the way from row `before` to row `after` (both of the
    /// skeleton's channel count): each joint's local translation mixed linearly and its local
    /// rotation slerped, then composed down the skeleton. A weight of 0 gives `before`
    /// exactly, 1 gives `after`.
    pub fn evaluate_blend(&mut self, before: &[f32], after: &[f32], weight: f32, pose: &mut Pose) {
        if weight <= 0.0 || !weight.is_finite() {
            self.evaluate_row(before, pose);
            return;
        }
        if weight >= 1.0 {
            self.evaluate_row(after, pose);
            return;
        }
        let mut before_locals = std::mem::take(&mut pose.parent_from_joint);
        let mut after_locals = std::mem::take(&mut pose.blend_scratch);
        self.fill_parent_from_joint(before, &mut before_locals);
        self.fill_parent_from_joint(after, &mut after_locals);
        for (local, target) in before_locals.iter_mut().zip(&after_locals) {
            *local = local.blend(target, weight);
        }
        self.compose(&before_locals, &mut pose.world_from_joint);
        pose.parent_from_joint = before_locals;
        pose.blend_scratch = after_locals;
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
    pub fn evaluate_time(
        &mut self,
        motion: &Motion,
        time_secs: f64,
        sampling: Sampling,
        pose: &mut Pose,
    ) {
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
                self.evaluate_blend(motion.frame(before), motion.frame(after), weight, pose);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::skeleton::{Channel, Joint};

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
        assert!(
            (actual - expected).length() < 1e-4,
            "{actual} != {expected}"
        );
    }

    #[test]
    fn position_channels_replace_or_add_to_the_offset() {
        let skeleton = chain(vec![Channel::PositionX, Channel::PositionZ]);
        let motion = Motion::new(0.1, 2, vec![5.0, 7.0]).expect("one frame");
        let mut pose = Pose::default();
        ForwardKinematics::new(&skeleton, PositionChannels::Replace)
            .evaluate_frame(&motion, 0, &mut pose);
        assert_close(
            pose.positions().next().expect("root"),
            Vec3::new(5.0, 2.0, 7.0),
        );
        ForwardKinematics::new(&skeleton, PositionChannels::Add)
            .evaluate_frame(&motion, 0, &mut pose);
        assert_close(
            pose.positions().next().expect("root"),
            Vec3::new(6.0, 2.0, 10.0),
        );
    }

    #[test]
    fn forward_kinematics_of_some_joints_matches_the_whole_skeleton_on_them() {
        // Root, a branch of two and another branch: only the first branch is asked for.
        let joint = |name: &str, parent: Option<u32>, offset: Vec3, channels: Vec<Channel>| Joint {
            name: name.into(),
            parent: parent.map(JointId),
            offset,
            channels,
            is_end_site: false,
        };
        let rotations = || vec![Channel::RotationZ, Channel::RotationX, Channel::RotationY];
        let skeleton = Skeleton::new(vec![
            joint(
                "Root",
                None,
                Vec3::ZERO,
                vec![
                    Channel::PositionX,
                    Channel::PositionY,
                    Channel::PositionZ,
                    Channel::RotationY,
                ],
            ),
            joint("Arm", Some(0), Vec3::new(0.0, 5.0, 0.0), rotations()),
            joint("Thigh", Some(0), Vec3::new(1.0, -1.0, 0.0), rotations()),
            joint("Shin", Some(2), Vec3::new(0.0, -4.0, 0.0), rotations()),
        ])
        .expect("valid skeleton");
        let row = [
            1.0, 2.0, 3.0, 30.0, 10.0, 20.0, 30.0, -40.0, 15.0, 5.0, 70.0, -10.0, 25.0,
        ];
        let mut whole = Pose::default();
        ForwardKinematics::new(&skeleton, PositionChannels::Replace).evaluate_row(&row, &mut whole);
        let mut leg = Pose::default();
        ForwardKinematics::for_joints(
            &skeleton,
            PositionChannels::Replace,
            &[JointId(3), JointId(9)],
        )
        .evaluate_row(&row, &mut leg);
        assert_eq!(leg.world_from_joint.len(), 4);
        for joint in [0, 2, 3] {
            assert_eq!(leg.world_from_joint[joint], whole.world_from_joint[joint]);
        }
        assert_eq!(leg.world_from_joint[1], RigidTransform::IDENTITY);
        assert_ne!(whole.world_from_joint[1], RigidTransform::IDENTITY);
    }

    #[test]
    fn a_pose_can_be_moved_as_a_whole() {
        let skeleton = chain(vec![]);
        let motion = Motion::new(0.1, 0, vec![]).expect("no channels");
        let mut pose = Pose::default();
        ForwardKinematics::new(&skeleton, PositionChannels::Replace)
            .evaluate_frame(&motion, 0, &mut pose);
        let quarter_turn = RigidTransform {
            rotation: Quat::from_rotation_x(-std::f32::consts::FRAC_PI_2),
            translation: Vec3A::new(0.0, 0.0, 1.0),
        };
        pose.transform_world(&quarter_turn);
        let positions: Vec<Vec3> = pose.positions().collect();
        // (1, 2, 3) -> (1, 3, -2), then up by 1 in z.
        assert_close(positions[0], Vec3::new(1.0, 3.0, -1.0));
        assert_close(positions[1], Vec3::new(1.0, 3.0, -11.0));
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
        assert_close(
            positions[1],
            Vec3::new(5.0 - 10.0 * angle.sin(), 2.0 + 10.0 * angle.cos(), 3.0),
        );
        fk.evaluate_time(&motion, 0.3, Sampling::Nearest, &mut pose);
        assert_close(
            pose.positions().next().expect("root"),
            Vec3::new(10.0, 2.0, 3.0),
        );
        fk.evaluate_time(&motion, 99.0, Sampling::Linear, &mut pose);
        assert_close(
            pose.positions().next().expect("root"),
            Vec3::new(10.0, 2.0, 3.0),
        );
    }

    #[test]
    fn a_blend_of_two_rows_is_exact_at_its_ends_and_slerps_between() {
        let skeleton = chain(vec![
            Channel::PositionX,
            Channel::PositionY,
            Channel::PositionZ,
            Channel::RotationZ,
            Channel::RotationX,
        ]);
        let before = [0.0, 0.0, 0.0, 0.0, 0.0];
        // A quarter turn about z then x: halfway, mixing the angles would give 45 degrees
        // about each, which is not on the shortest path that a slerp follows.
        let after = [10.0, 20.0, 30.0, 90.0, 90.0];
        let mut fk = ForwardKinematics::new(&skeleton, PositionChannels::Replace);
        let mut exact = Pose::default();
        let mut blended = Pose::default();
        for (weight, row) in [(0.0, &before), (1.0, &after)] {
            fk.evaluate_row(row, &mut exact);
            fk.evaluate_blend(&before, &after, weight, &mut blended);
            assert_eq!(blended.world_from_joint, exact.world_from_joint);
        }
        fk.evaluate_blend(&before, &after, 0.25, &mut blended);
        let root = blended.world_from_joint[0];
        assert_close(Vec3::from(root.translation), Vec3::new(2.5, 5.0, 7.5));
        let full =
            Quat::from_rotation_z(90f32.to_radians()) * Quat::from_rotation_x(90f32.to_radians());
        let expected = Quat::IDENTITY.slerp(full, 0.25);
        assert!(
            root.rotation.dot(expected).abs() > 1.0 - 1e-6,
            "{}",
            root.rotation
        );
        let mixed_angles = Quat::from_rotation_z(22.5f32.to_radians())
            * Quat::from_rotation_x(22.5f32.to_radians());
        assert!(root.rotation.dot(mixed_angles).abs() < 1.0 - 1e-4);
        // The tip follows its parent's blended transform.
        let tip = Vec3::from(blended.world_from_joint[1].translation);
        assert_close(tip, root.transform_point(Vec3::new(0.0, 10.0, 0.0)));
        // Rotations nearly a whole turn apart in their angles go the short way.
        let near_turn = [0.0, 0.0, 0.0, 350.0, 0.0];
        // (halfway the long way would be 175 degrees)
        fk.evaluate_blend(&before, &near_turn, 0.5, &mut blended);
        let angle = blended.world_from_joint[0]
            .rotation
            .angle_between(Quat::IDENTITY);
        assert!(angle.to_degrees() < 5.1, "{}", angle.to_degrees());
    }
}
