//! Which axis is up in a clip: a guess from the skeleton and its motion, so that Z-up files
//! stand up without the user having to say so.
//!
//! The guess looks, in turn, at which way the legs hang from the hips, where the head is and
//! across which axes the hips travel; the first that is clear decides, and BVH's usual Y up is
//! what remains. It reads at most [`GUESS_SAMPLE_FRAMES`] frames and does O(joints) work on
//! each, so it costs the same for any clip length.

use glam::Vec3;

use crate::motion::{Clip, ForwardKinematics, JointId, Pose, PositionChannels, Skeleton};

/// Which world axis of a file points up.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum UpAxis {
    /// +Y is up (BVH's usual convention); the floor is the xz plane.
    #[default]
    Y,
    /// +Z is up; the floor is the xy plane.
    Z,
}

impl UpAxis {
    /// `"y"` or `"z"`.
    pub fn name(self) -> &'static str {
        match self {
            UpAxis::Y => "y",
            UpAxis::Z => "z",
        }
    }
}

/// What decided an [`UpGuess`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UpReason {
    /// Two or more limbs hang from the hips the same way, the body reaching the other way.
    Legs,
    /// A joint named like a head lies that way from the hips.
    Head,
    /// The hips travel across the two other axes and hardly along this one.
    Travel,
    /// Nothing was clear: BVH's usual Y up.
    Convention,
}

impl UpReason {
    /// One word for machines: `legs`, `head`, `path` or `default`.
    pub fn name(self) -> &'static str {
        match self {
            UpReason::Legs => "legs",
            UpReason::Head => "head",
            UpReason::Travel => "path",
            UpReason::Convention => "default",
        }
    }

    /// A few words for people, after "guessed": "from the legs".
    pub fn describe(self) -> &'static str {
        match self {
            UpReason::Legs => "from the legs",
            UpReason::Head => "from the head",
            UpReason::Travel => "from the path",
            UpReason::Convention => "by default",
        }
    }
}

/// The guessed up axis and why.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct UpGuess {
    /// The axis.
    pub up: UpAxis,
    /// What decided it.
    pub reason: UpReason,
}

/// Most frames the guess evaluates; longer clips are sampled evenly.
pub const GUESS_SAMPLE_FRAMES: usize = 64;

/// The six signed axis directions, in the order the scores are kept.
const DIRECTIONS: [Vec3; 6] = [
    Vec3::X,
    Vec3::NEG_X,
    Vec3::Y,
    Vec3::NEG_Y,
    Vec3::Z,
    Vec3::NEG_Z,
];
const NEG_Y: usize = 3;
const NEG_Z: usize = 5;

/// Guesses the up axis of `clip` (see the module documentation).
///
/// The legs are read three times: in the rest pose, in the first frame and summed over the
/// sampled frames; each reading that is clear votes, and the majority wins (the frames on a
/// tie). A take that spends most of its frames lying down (a Second Life pose after its
/// reference T-pose) still stands the way its rest pose and first frame do, and a file whose
/// rest pose is Y up but whose root rotation stands it Z up follows its frames.
pub fn guess_up_axis(clip: &Clip, position_channels: PositionChannels) -> UpGuess {
    let convention = UpGuess {
        up: UpAxis::Y,
        reason: UpReason::Convention,
    };
    let skeleton = &clip.skeleton;
    let Some(hips) = branching_joint(skeleton) else {
        return convention;
    };
    let mut reader = PoseReader {
        hips,
        head: head_joint(skeleton),
        branches: branch_of_each_joint(skeleton, hips),
        extremes: vec![[f32::NEG_INFINITY; 6]; skeleton.children(hips).count()],
    };
    let rest = reader.read(&skeleton.rest_positions());
    let mut kinematics = ForwardKinematics::new(skeleton, position_channels);
    let mut pose = Pose::default();
    let mut positions: Vec<Vec3> = Vec::new();
    let frames = clip.motion.frame_count();
    let samples = frames.clamp(1, GUESS_SAMPLE_FRAMES);
    let mut first: Option<PoseReading> = None;
    let mut total = PoseReading::default();
    let mut used = 0usize;
    let mut path_low = Vec3::INFINITY;
    let mut path_high = Vec3::NEG_INFINITY;
    for sample in 0..samples {
        let frame = if samples <= 1 {
            0
        } else {
            sample * (frames - 1) / (samples - 1)
        };
        kinematics.evaluate_frame(&clip.motion, frame, &mut pose);
        positions.clear();
        positions.extend(pose.positions());
        let Some(reading) = reader.read(&positions) else {
            continue;
        };
        if sample == 0 {
            first = Some(reading);
        }
        path_low = path_low.min(reading.hips_position);
        path_high = path_high.max(reading.hips_position);
        total.add(&reading);
        used += 1;
    }
    if used == 0 {
        return match rest.as_ref().and_then(PoseReading::legs) {
            Some(up) => UpGuess {
                up,
                reason: UpReason::Legs,
            },
            None => convention,
        };
    }
    let frames_reading = total.scaled(1.0 / used as f32);
    let frames_vote = frames_reading.legs();
    let votes = [
        rest.as_ref().and_then(PoseReading::legs),
        first.as_ref().and_then(PoseReading::legs),
        frames_vote,
    ];
    let count = |up: UpAxis| votes.iter().filter(|&&vote| vote == Some(up)).count();
    let (y_votes, z_votes) = (count(UpAxis::Y), count(UpAxis::Z));
    let by_legs = if y_votes > z_votes {
        Some(UpAxis::Y)
    } else if z_votes > y_votes {
        Some(UpAxis::Z)
    } else {
        frames_vote
    };
    if let Some(up) = by_legs {
        return UpGuess {
            up,
            reason: UpReason::Legs,
        };
    }
    if reader.head.is_some()
        && let Some(up) = up_from_head(frames_reading.head_offset, frames_reading.size)
    {
        return UpGuess {
            up,
            reason: UpReason::Head,
        };
    }
    if let Some(up) = up_from_travel(path_high - path_low, frames_reading.size) {
        return UpGuess {
            up,
            reason: UpReason::Travel,
        };
    }
    convention
}

/// What one pose says: per signed axis direction, how far the second-farthest and the
/// farthest limb of the hips reach that way, the pose's size, and where the head and hips are.
#[derive(Clone, Copy, Debug, Default)]
struct PoseReading {
    hang: [f32; 6],
    reach: [f32; 6],
    size: f32,
    head_offset: Vec3,
    hips_position: Vec3,
}

impl PoseReading {
    fn add(&mut self, other: &PoseReading) {
        for direction in 0..6 {
            self.hang[direction] += other.hang[direction];
            self.reach[direction] += other.reach[direction];
        }
        self.size += other.size;
        self.head_offset += other.head_offset;
    }

    fn scaled(&self, factor: f32) -> PoseReading {
        PoseReading {
            hang: self.hang.map(|value| value * factor),
            reach: self.reach.map(|value| value * factor),
            size: self.size * factor,
            head_offset: self.head_offset * factor,
            hips_position: self.hips_position,
        }
    }

    fn legs(&self) -> Option<UpAxis> {
        if !(self.size.is_finite() && self.size > 0.0) {
            return None;
        }
        up_from_legs(&self.hang, &self.reach, self.size)
    }
}

/// Reads poses of one skeleton; `extremes` is scratch space, one slot per limb of the hips.
struct PoseReader {
    hips: JointId,
    head: Option<JointId>,
    branches: Vec<Option<usize>>,
    extremes: Vec<[f32; 6]>,
}

impl PoseReader {
    /// Reads the joint positions of one pose; `None` when the hips are not finite.
    fn read(&mut self, positions: &[Vec3]) -> Option<PoseReading> {
        let hips_position = *positions.get(self.hips.index())?;
        if !hips_position.is_finite() {
            return None;
        }
        for slot in &mut self.extremes {
            *slot = [f32::NEG_INFINITY; 6];
        }
        let (mut low, mut high) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for (index, &position) in positions.iter().enumerate() {
            let relative = position - hips_position;
            if !relative.is_finite() {
                continue;
            }
            low = low.min(position);
            high = high.max(position);
            if let Some(&Some(branch)) = self.branches.get(index)
                && let Some(slot) = self.extremes.get_mut(branch)
            {
                for (extreme, direction) in slot.iter_mut().zip(DIRECTIONS) {
                    *extreme = extreme.max(relative.dot(direction));
                }
            }
        }
        if !low.cmple(high).all() {
            return None;
        }
        let mut reading = PoseReading {
            size: (high - low).max_element(),
            hips_position,
            ..PoseReading::default()
        };
        for direction in 0..6 {
            let (mut first, mut second) = (0.0f32, 0.0f32);
            for branch in &self.extremes {
                let value = branch[direction].max(0.0);
                if value > first {
                    second = first;
                    first = value;
                } else if value > second {
                    second = value;
                }
            }
            reading.hang[direction] = second;
            reading.reach[direction] = first;
        }
        if let Some(head) = self.head
            && let Some(&position) = positions.get(head.index())
        {
            let offset = position - hips_position;
            if offset.is_finite() {
                reading.head_offset = offset;
            }
        }
        Some(reading)
    }
}

/// The opposite of a direction index (`+X` and `-X`, ...).
fn opposite(direction: usize) -> usize {
    direction ^ 1
}

/// Legs: the direction in which a second limb reaches farthest from the hips (so at least two
/// hang that way) is down, when it reaches a good part of the figure's size, clearly farther
/// than along any other direction, and something (the body) reaches the other way too.
fn up_from_legs(hang: &[f32; 6], reach: &[f32; 6], size: f32) -> Option<UpAxis> {
    let (best, &best_hang) = hang.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    let runner_up = hang
        .iter()
        .enumerate()
        .filter(|&(direction, _)| direction != best)
        .map(|(_, &value)| value)
        .fold(0.0f32, f32::max);
    let clear = best_hang > 0.2 * size && best_hang > 1.3 * runner_up;
    let body_above = reach[opposite(best)] > 0.15 * size;
    if !(clear && body_above) {
        return None;
    }
    match best {
        NEG_Y => Some(UpAxis::Y),
        NEG_Z => Some(UpAxis::Z),
        _ => None,
    }
}

/// Head: the axis the head lies along from the hips, when that is clearly +Y or +Z.
fn up_from_head(offset: Vec3, size: f32) -> Option<UpAxis> {
    if offset.length().is_nan() || offset.length() <= 0.15 * size {
        return None;
    }
    let along = offset.abs();
    if offset.y > 0.0 && along.y > 1.5 * along.x.max(along.z) {
        Some(UpAxis::Y)
    } else if offset.z > 0.0 && along.z > 1.5 * along.x.max(along.y) {
        Some(UpAxis::Z)
    } else {
        None
    }
}

/// Travel: when the hips cover ground, the one of Y and Z they hardly move along is up.
fn up_from_travel(range: Vec3, size: f32) -> Option<UpAxis> {
    if !range.is_finite() || range.max_element() < size {
        return None;
    }
    if range.z > 4.0 * range.y && range.z >= 0.5 * range.max_element() {
        Some(UpAxis::Y)
    } else if range.y > 4.0 * range.z && range.y >= 0.5 * range.max_element() {
        Some(UpAxis::Z)
    } else {
        None
    }
}

/// The hips: from the root of the largest tree down its chain of only children, the first
/// joint with two or more children. `None` for a single chain.
fn branching_joint(skeleton: &Skeleton) -> Option<JointId> {
    let joints = skeleton.joints();
    let mut child_count = vec![0usize; joints.len()];
    let mut only_child: Vec<Option<JointId>> = vec![None; joints.len()];
    let mut tree_size = vec![1usize; joints.len()];
    for (index, joint) in joints.iter().enumerate() {
        if let Some(parent) = joint.parent {
            child_count[parent.index()] += 1;
            only_child[parent.index()] = Some(JointId(index as u32));
        }
    }
    // Children come after their parents: adding sizes backwards sums every subtree.
    for index in (0..joints.len()).rev() {
        if let Some(parent) = joints[index].parent {
            tree_size[parent.index()] += tree_size[index];
        }
    }
    let mut joint = skeleton
        .roots()
        .max_by_key(|root| (tree_size[root.index()], std::cmp::Reverse(root.index())))?;
    loop {
        match child_count[joint.index()] {
            0 => return None,
            1 => joint = only_child[joint.index()]?,
            _ => return Some(joint),
        }
    }
}

/// For each joint, which child of `hips` its subtree belongs to (the child's position among
/// `hips`'s children), or `None` outside them.
fn branch_of_each_joint(skeleton: &Skeleton, hips: JointId) -> Vec<Option<usize>> {
    let mut branches: Vec<Option<usize>> = vec![None; skeleton.joints().len()];
    let mut next_branch = 0;
    for (index, joint) in skeleton.joints().iter().enumerate() {
        let Some(parent) = joint.parent else {
            continue;
        };
        if parent == hips {
            branches[index] = Some(next_branch);
            next_branch += 1;
        } else {
            branches[index] = branches[parent.index()];
        }
    }
    branches
}

/// The first joint (not an End Site) whose name, without any `namespace:` prefix, reads like a
/// head: `Head`, `head`, `HEAD_JNT`, but not `Forehead`.
fn head_joint(skeleton: &Skeleton) -> Option<JointId> {
    skeleton.ids().find(|&id| {
        let joint = skeleton.joint(id);
        if joint.is_end_site {
            return false;
        }
        let name = joint.name.rsplit(':').next().unwrap_or(&joint.name);
        let name = name.to_ascii_lowercase();
        let name = name.trim_start_matches(|c: char| !c.is_ascii_alphabetic());
        name.starts_with("head")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::motion::{Channel, Joint, Motion};

    /// The demo's skeleton turned so that +Z is up (+90° about x), in its rest pose.
    fn z_up_demo() -> Clip {
        let clip = demo_clip();
        let mut joints = clip.skeleton.joints().to_vec();
        let turn = glam::Quat::from_rotation_x(std::f32::consts::FRAC_PI_2);
        for joint in &mut joints {
            joint.offset = turn * joint.offset;
        }
        let skeleton = Skeleton::new(joints).expect("same structure");
        let channels = skeleton.channel_count();
        let motion = Motion::new(0.1, channels, vec![0.0; channels]).expect("one row");
        Clip::new(skeleton, motion).expect("fits")
    }

    #[test]
    fn the_demo_is_y_up_from_its_legs() {
        let guess = guess_up_axis(&demo_clip(), PositionChannels::Replace);
        assert_eq!(guess.up, UpAxis::Y);
        assert_eq!(guess.reason, UpReason::Legs);
    }

    #[test]
    fn the_demo_turned_z_up_is_z_up() {
        let guess = guess_up_axis(&z_up_demo(), PositionChannels::Replace);
        assert_eq!(guess.up, UpAxis::Z);
        assert_eq!(guess.reason, UpReason::Legs);
    }

    #[test]
    fn a_lone_joint_or_chain_falls_back_to_y() {
        let skeleton = Skeleton::new(vec![Joint {
            name: "Cup".into(),
            parent: None,
            offset: Vec3::ZERO,
            channels: vec![Channel::PositionX, Channel::PositionY, Channel::PositionZ],
            is_end_site: false,
        }])
        .expect("valid");
        let motion = Motion::new(0.1, 3, vec![0.0, 0.0, 0.0, 1.0, 2.0, 3.0]).expect("rows");
        let clip = Clip::new(skeleton, motion).expect("fits");
        let guess = guess_up_axis(&clip, PositionChannels::Replace);
        assert_eq!(guess.up, UpAxis::Y);
        assert_eq!(guess.reason, UpReason::Convention);
    }

    #[test]
    fn the_path_decides_when_the_body_says_nothing() {
        assert_eq!(
            up_from_travel(Vec3::new(300.0, 250.0, 5.0), 170.0),
            Some(UpAxis::Z)
        );
        assert_eq!(
            up_from_travel(Vec3::new(300.0, 5.0, 250.0), 170.0),
            Some(UpAxis::Y)
        );
        // Along x only, or hardly moving: no answer.
        assert_eq!(up_from_travel(Vec3::new(300.0, 5.0, 4.0), 170.0), None);
        assert_eq!(up_from_travel(Vec3::new(10.0, 1.0, 8.0), 170.0), None);
    }

    #[test]
    fn the_head_decides_when_it_is_clearly_above() {
        assert_eq!(
            up_from_head(Vec3::new(2.0, 5.0, 60.0), 100.0),
            Some(UpAxis::Z)
        );
        assert_eq!(
            up_from_head(Vec3::new(2.0, 60.0, 5.0), 100.0),
            Some(UpAxis::Y)
        );
        assert_eq!(up_from_head(Vec3::new(0.0, 0.0, -60.0), 100.0), None);
        assert_eq!(up_from_head(Vec3::new(40.0, 40.0, 0.0), 100.0), None);
    }
}
