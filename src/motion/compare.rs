//! Take against take: two clips' joints matched by name, and their world positions compared
//! frame by frame on the shared clock in seconds.

use std::collections::HashMap;

use glam::{Quat, Vec3};
use rayon::prelude::*;

use crate::motion::pose::{ForwardKinematics, Pose, PositionChannels, Sampling};
use crate::motion::{Clip, JointId, Skeleton};

/// A joint name as matching reads it: without an exporter's namespace (`mixamorig:Hips`,
/// `Character1:Hips`, `Armature|Hips` are all `hips`), in lower case.
pub fn comparable_name(name: &str) -> String {
    let after_namespace = name.rsplit([':', '|']).next().unwrap_or(name);
    after_namespace.trim().to_lowercase()
}

/// Which joint of one skeleton is which of the other's.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct JointMatching {
    /// `(joint of a, joint of b)`, in a's skeleton order.
    pub pairs: Vec<(JointId, JointId)>,
    /// Joints of a with no joint of b to match, in skeleton order.
    pub only_in_a: Vec<JointId>,
    /// Joints of b with no joint of a to match, in skeleton order.
    pub only_in_b: Vec<JointId>,
}

/// Matches the joints of `a` and `b` by name: the same name, or else the same
/// [`comparable_name`] when only one joint of each has it. Names two joints of a skeleton
/// share are not guessed at: those joints are listed as unmatched.
pub fn match_joints(a: &Skeleton, b: &Skeleton) -> JointMatching {
    let mut taken = vec![false; b.joints().len()];
    let mut by_name: HashMap<&str, Vec<JointId>> = HashMap::new();
    let mut by_comparable: HashMap<String, Vec<JointId>> = HashMap::new();
    for joint in b.ids() {
        let name = b.joint(joint).name.as_str();
        by_name.entry(name).or_default().push(joint);
        by_comparable
            .entry(comparable_name(name))
            .or_default()
            .push(joint);
    }
    let mut a_comparable: HashMap<String, usize> = HashMap::new();
    for joint in a.ids() {
        *a_comparable
            .entry(comparable_name(&a.joint(joint).name))
            .or_default() += 1;
    }
    let mut a_names: HashMap<&str, usize> = HashMap::new();
    for joint in a.ids() {
        *a_names.entry(a.joint(joint).name.as_str()).or_default() += 1;
    }
    let mut matching = JointMatching::default();
    for joint in a.ids() {
        let name = a.joint(joint).name.as_str();
        let comparable = comparable_name(name);
        let exact = by_name
            .get(name)
            .filter(|joints| joints.len() == 1 && a_names.get(name) == Some(&1))
            .map(|joints| joints[0]);
        let loose = || {
            by_comparable
                .get(&comparable)
                .filter(|joints| joints.len() == 1 && a_comparable.get(&comparable) == Some(&1))
                .map(|joints| joints[0])
        };
        match exact.or_else(loose) {
            Some(other) if !taken[other.index()] => {
                taken[other.index()] = true;
                matching.pairs.push((joint, other));
            }
            _ => matching.only_in_a.push(joint),
        }
    }
    matching.only_in_b = b.ids().filter(|joint| !taken[joint.index()]).collect();
    matching
}

/// How two clips are compared.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompareSettings {
    /// Move b so that its root is where a's is at frame 0.
    pub align_roots: bool,
    /// b's lengths in a's units: b's positions are multiplied by it.
    pub b_units_in_a: f32,
    /// Turns a's positions the way the view stands it up (Z up to Y up, say).
    pub a_turn: Quat,
    /// The same for b.
    pub b_turn: Quat,
}

impl Default for CompareSettings {
    fn default() -> CompareSettings {
        CompareSettings {
            align_roots: false,
            b_units_in_a: 1.0,
            a_turn: Quat::IDENTITY,
            b_turn: Quat::IDENTITY,
        }
    }
}

/// The most joint-frames a comparison works out (each a joint's position in both takes): a
/// longer clip is compared every few frames.
pub const MAX_COMPARED_JOINT_FRAMES: usize = 1 << 24;

/// One matched joint's error over the compared frames, in a's units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointError {
    /// The joint in a.
    pub a: JointId,
    /// The joint in b.
    pub b: JointId,
    /// Mean distance between the two.
    pub mean: f32,
    /// Largest distance.
    pub max: f32,
    /// a's frame of the largest (the first, when several are as large).
    pub frame: usize,
}

/// What comparing two clips found: the joints matched, and every matched joint's position
/// error at every compared frame, in a's units.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Comparison {
    /// Which joints were compared.
    pub matching: JointMatching,
    /// How many of a's frames lie in the overlap (from frame 0 on).
    pub frames: usize,
    /// Every how many of those frames one was compared (1 unless the clip is so long that
    /// comparing every frame would pass [`MAX_COMPARED_JOINT_FRAMES`]); the per-frame figures
    /// are of frames `0, frame_stride, 2 * frame_stride, ...`.
    pub frame_stride: usize,
    /// a's frame time: compared frame `n` is at `n * frame_time_secs`.
    pub frame_time_secs: f64,
    /// Per pair of [`JointMatching::pairs`], its figures.
    pub joints: Vec<JointError>,
    /// Per compared frame (see [`Comparison::frame_stride`]), the mean error over the matched
    /// joints.
    pub mean_per_frame: Vec<f32>,
    /// Per compared frame, the largest error over the matched joints.
    pub max_per_frame: Vec<f32>,
    /// The mean over every matched joint and compared frame.
    pub mean: f32,
    /// The largest.
    pub max: f32,
    /// A row of one error per pair for each compared frame.
    errors: Vec<f32>,
}

impl Comparison {
    /// Which compared frame stands for a's `frame`: the one at or before it.
    pub fn compared_index(&self, frame: usize) -> usize {
        frame / self.frame_stride.max(1)
    }

    /// The errors of the matched pairs at a's `frame` (of the compared frame at or before
    /// it), in the pairs' order; empty past the overlap.
    pub fn errors_at(&self, frame: usize) -> &[f32] {
        if frame >= self.frames {
            return &[];
        }
        let pairs = self.matching.pairs.len();
        let row = self.compared_index(frame);
        row.checked_mul(pairs)
            .and_then(|start| self.errors.get(start..start + pairs))
            .unwrap_or_default()
    }
}

/// How many frames the compared poses are worked out in at a time, on one core each.
const CHUNK_FRAMES: usize = 512;

/// Compares `a` and `b` over their overlap: at each of a's frames, b at the same time (its
/// own frame when the frame times are equal, else blended between its two frames), every
/// matched joint's distance in world space.
pub fn compare_clips(a: &Clip, b: &Clip, settings: &CompareSettings) -> Comparison {
    let matching = match_joints(&a.skeleton, &b.skeleton);
    let frame_time_secs = a.motion.frame_time_secs();
    let same_clock = a.motion.frame_time_secs().to_bits() == b.motion.frame_time_secs().to_bits();
    let (a_frames, b_frames) = (a.motion.frame_count(), b.motion.frame_count());
    let frames = if a_frames == 0 || b_frames == 0 {
        0
    } else if same_clock {
        a_frames.min(b_frames)
    } else {
        // a's frames no later than b's last, with a little room for rounding (b reaching past
        // all of a's gives them all).
        let b_end_secs = (b_frames - 1) as f64 * b.motion.frame_time_secs();
        let last = ((b_end_secs / frame_time_secs) + 1e-6).floor();
        if last.is_nan() {
            1
        } else {
            (last.clamp(0.0, (a_frames - 1) as f64) as usize + 1).min(a_frames)
        }
    };
    let joints_per_frame = (a.skeleton.joints().len() + b.skeleton.joints().len()).max(1);
    let frame_stride = frames
        .saturating_mul(joints_per_frame)
        .div_ceil(MAX_COMPARED_JOINT_FRAMES)
        .max(1);
    let compared: Vec<usize> = (0..frames).step_by(frame_stride).collect();
    let pairs = &matching.pairs;
    let b_scale = if settings.b_units_in_a.is_finite() && settings.b_units_in_a > 0.0 {
        settings.b_units_in_a
    } else {
        1.0
    };
    // b's offset that puts its root on a's at frame 0.
    let offset = if settings.align_roots && frames > 0 {
        let root_a = a.skeleton.roots().next();
        let root_b = root_a
            .and_then(|root| pairs.iter().find(|(joint, _)| *joint == root))
            .map(|&(_, other)| other)
            .or_else(|| b.skeleton.roots().next());
        match (root_a, root_b) {
            (Some(root_a), Some(root_b)) => {
                let mut kinematics = ForwardKinematics::new(&a.skeleton, PositionChannels::Replace);
                let mut pose = Pose::default();
                kinematics.evaluate_frame(&a.motion, 0, &mut pose);
                let at_a =
                    settings.a_turn * Vec3::from(pose.world_from_joint[root_a.index()].translation);
                let mut kinematics = ForwardKinematics::new(&b.skeleton, PositionChannels::Replace);
                kinematics.evaluate_frame(&b.motion, 0, &mut pose);
                let at_b =
                    settings.b_turn * Vec3::from(pose.world_from_joint[root_b.index()].translation);
                at_a - at_b * b_scale
            }
            _ => Vec3::ZERO,
        }
    } else {
        Vec3::ZERO
    };
    let a_joints: Vec<JointId> = pairs.iter().map(|&(joint, _)| joint).collect();
    let b_joints: Vec<JointId> = pairs.iter().map(|&(_, joint)| joint).collect();
    let chunks: Vec<Vec<f32>> = compared
        .par_chunks(CHUNK_FRAMES)
        .map(|chunk| {
            let mut a_kinematics =
                ForwardKinematics::for_joints(&a.skeleton, PositionChannels::Replace, &a_joints);
            let mut b_kinematics =
                ForwardKinematics::for_joints(&b.skeleton, PositionChannels::Replace, &b_joints);
            let (mut a_pose, mut b_pose) = (Pose::default(), Pose::default());
            let mut errors = Vec::with_capacity(chunk.len() * pairs.len());
            for &frame in chunk {
                a_kinematics.evaluate_frame(&a.motion, frame, &mut a_pose);
                if same_clock {
                    b_kinematics.evaluate_frame(&b.motion, frame, &mut b_pose);
                } else {
                    b_kinematics.evaluate_time(
                        &b.motion,
                        frame as f64 * frame_time_secs,
                        Sampling::Linear,
                        &mut b_pose,
                    );
                }
                for &(joint_a, joint_b) in pairs {
                    let at_a = settings.a_turn
                        * Vec3::from(a_pose.world_from_joint[joint_a.index()].translation);
                    let at_b = settings.b_turn
                        * Vec3::from(b_pose.world_from_joint[joint_b.index()].translation)
                        * b_scale
                        + offset;
                    errors.push(at_a.distance(at_b));
                }
            }
            errors
        })
        .collect();
    let errors: Vec<f32> = chunks.concat();
    let mut joints: Vec<JointError> = pairs
        .iter()
        .map(|&(a, b)| JointError {
            a,
            b,
            mean: 0.0,
            max: 0.0,
            frame: 0,
        })
        .collect();
    let mut sums = vec![0.0f64; pairs.len()];
    let mut mean_per_frame = Vec::with_capacity(compared.len());
    let mut max_per_frame = Vec::with_capacity(compared.len());
    let mut total = 0.0f64;
    for (&frame, row) in compared.iter().zip(errors.chunks_exact(pairs.len().max(1))) {
        let mut frame_sum = 0.0f64;
        let mut frame_max = 0.0f32;
        for ((error, joint), sum) in row.iter().zip(&mut joints).zip(&mut sums) {
            *sum += f64::from(*error);
            frame_sum += f64::from(*error);
            frame_max = frame_max.max(*error);
            if *error > joint.max {
                joint.max = *error;
                joint.frame = frame;
            }
        }
        total += frame_sum;
        mean_per_frame.push((frame_sum / row.len().max(1) as f64) as f32);
        max_per_frame.push(frame_max);
    }
    if pairs.is_empty() {
        mean_per_frame = vec![0.0; compared.len()];
        max_per_frame = vec![0.0; compared.len()];
    }
    for (joint, sum) in joints.iter_mut().zip(&sums) {
        joint.mean = if compared.is_empty() {
            0.0
        } else {
            (sum / compared.len() as f64) as f32
        };
    }
    let count = compared.len() * pairs.len();
    Comparison {
        mean: if count == 0 {
            0.0
        } else {
            (total / count as f64) as f32
        },
        max: max_per_frame.iter().copied().fold(0.0, f32::max),
        matching,
        frames,
        frame_stride,
        frame_time_secs,
        joints,
        mean_per_frame,
        max_per_frame,
        errors,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::{Channel, Joint, Motion};

    fn chain(names: &[&str]) -> Skeleton {
        Skeleton::new(
            names
                .iter()
                .enumerate()
                .map(|(index, name)| Joint {
                    name: (*name).to_owned(),
                    parent: index.checked_sub(1).map(|parent| JointId(parent as u32)),
                    offset: Vec3::Y,
                    channels: vec![Channel::RotationZ],
                    is_end_site: false,
                })
                .collect(),
        )
        .expect("a chain")
    }

    #[test]
    fn joints_match_by_name_through_namespaces_and_shared_names_are_not_guessed() {
        assert_eq!(comparable_name("mixamorig:LeftHand"), "lefthand");
        assert_eq!(comparable_name("Character1:Hips"), "hips");
        assert_eq!(comparable_name("Armature|Spine"), "spine");
        let a = chain(&["Hips", "Spine", "Neck", "Tail"]);
        let b = chain(&[
            "mixamorig:Hips",
            "mixamorig:spine",
            "a:Neck",
            "b:Neck",
            "Head",
        ]);
        let matching = match_joints(&a, &b);
        assert_eq!(
            matching.pairs,
            vec![(JointId(0), JointId(0)), (JointId(1), JointId(1))]
        );
        assert_eq!(matching.only_in_a, vec![JointId(2), JointId(3)]);
        assert_eq!(matching.only_in_b, vec![JointId(2), JointId(3), JointId(4)]);
        // An exact name wins over a loose one.
        let c = chain(&["hips", "Hips"]);
        let matching = match_joints(&a, &c);
        assert_eq!(matching.pairs, vec![(JointId(0), JointId(1))]);
    }

    #[test]
    fn a_clip_against_itself_is_zero_and_a_shifted_copy_is_its_shift() {
        let clip = crate::demo::demo_clip();
        let same = compare_clips(&clip, &clip, &CompareSettings::default());
        assert_eq!(same.frames, clip.motion.frame_count());
        assert_eq!(same.matching.pairs.len(), clip.skeleton.joints().len());
        assert_eq!((same.mean, same.max), (0.0, 0.0));
        // A copy moved along x by 3 units is 3 units off everywhere, and nothing once the
        // roots are aligned.
        let mut moved = clip.clone();
        let first = moved.skeleton.first_channel(JointId(0));
        let x = moved.skeleton.joint(JointId(0)).channels[..]
            .iter()
            .position(|&channel| channel == Channel::PositionX)
            .expect("an x position");
        let channels = moved.motion.channel_count();
        let mut values = moved.motion.values().to_vec();
        for row in values.chunks_exact_mut(channels) {
            row[first + x] += 3.0;
        }
        moved.motion =
            Motion::new(moved.motion.frame_time_secs(), channels, values).expect("frames");
        // A turn of the left thigh over frames 10 to 19 moves the joints below it on those
        // frames only.
        let mut turned = clip.clone();
        let thigh = turned.skeleton.find("LeftUpLeg").expect("a thigh");
        let column = turned.skeleton.first_channel(thigh) + 1;
        for frame in 10..20 {
            turned.motion.frame_mut(frame)[column] += 20.0;
        }
        let edited = compare_clips(&clip, &turned, &CompareSettings::default());
        for frame in 0..edited.frames {
            for (&(joint, _), &error) in edited.matching.pairs.iter().zip(edited.errors_at(frame)) {
                let below = clip.skeleton.ancestors(joint).any(|above| above == thigh);
                if below && (10..20).contains(&frame) {
                    assert!(error > 0.0, "frame {frame} joint {joint:?}");
                } else {
                    assert_eq!(error, 0.0, "frame {frame} joint {joint:?}");
                }
            }
        }
        let apart = compare_clips(&clip, &moved, &CompareSettings::default());
        assert!((apart.mean - 3.0).abs() < 1e-3 && (apart.max - 3.0).abs() < 1e-3);
        let aligned = compare_clips(
            &clip,
            &moved,
            &CompareSettings {
                align_roots: true,
                ..CompareSettings::default()
            },
        );
        assert!(aligned.max < 1e-3, "{}", aligned.max);
        // Half the size in b's units, doubled back.
        let halved = compare_clips(
            &clip,
            &clip,
            &CompareSettings {
                b_units_in_a: 0.5,
                ..CompareSettings::default()
            },
        );
        assert!(halved.max > 0.0);
    }

    #[test]
    fn different_frame_rates_meet_on_the_clock_over_their_overlap() {
        let skeleton = chain(&["Root", "Arm"]);
        // a: 11 frames at 10 fps turning 9 degrees a frame; b: the same turn at 20 fps over
        // 0.4 s only.
        let a = Clip::new(
            skeleton.clone(),
            Motion::new(
                0.1,
                2,
                (0..11).flat_map(|f| [f as f32 * 9.0, 0.0]).collect(),
            )
            .expect("frames"),
        )
        .expect("a clip");
        let b = Clip::new(
            skeleton,
            Motion::new(
                0.05,
                2,
                (0..9).flat_map(|f| [f as f32 * 4.5, 0.0]).collect(),
            )
            .expect("frames"),
        )
        .expect("a clip");
        let comparison = compare_clips(&a, &b, &CompareSettings::default());
        assert_eq!(
            comparison.frames, 5,
            "a's frames 0 to 4 lie within b's 0.4 s"
        );
        assert!(comparison.max < 1e-4, "{}", comparison.max);
        assert_eq!(comparison.errors_at(4).len(), 2);
        assert!(comparison.errors_at(5).is_empty());
    }

    #[test]
    fn a_comparison_too_large_to_work_out_whole_compares_every_few_frames() {
        // 2 000 joints (one channel between them) over 5 000 frames: twenty million
        // joint-frames, more than the budget.
        let joints: Vec<Joint> = (0..2000usize)
            .map(|index| Joint {
                name: format!("J{index}"),
                parent: index.checked_sub(1).map(|parent| JointId(parent as u32)),
                offset: Vec3::Y,
                channels: if index == 0 {
                    vec![Channel::PositionX]
                } else {
                    Vec::new()
                },
                is_end_site: false,
            })
            .collect();
        let skeleton = Skeleton::new(joints).expect("a chain");
        let clip = Clip::new(
            skeleton,
            Motion::new(1.0 / 30.0, 1, (0..5000).map(|f| f as f32).collect()).expect("frames"),
        )
        .expect("a clip");
        let comparison = compare_clips(&clip, &clip, &CompareSettings::default());
        assert_eq!(comparison.frames, 5000);
        assert_eq!(comparison.frame_stride, 2);
        assert_eq!(comparison.max_per_frame.len(), 2500);
        assert_eq!(comparison.errors_at(4999).len(), 2000);
        assert_eq!(comparison.compared_index(4999), 2499);
        assert!(comparison.errors_at(5000).is_empty());
        assert_eq!(comparison.max, 0.0);
    }

    #[test]
    fn frame_times_far_apart_give_an_overlap_without_overflow() {
        let skeleton = chain(&["Root", "Arm"]);
        let clip = |frame_time: f64, frames: usize| {
            Clip::new(
                skeleton.clone(),
                Motion::new(frame_time, 2, vec![0.0; 2 * frames]).expect("frames"),
            )
            .expect("a clip")
        };
        let (tiny, huge) = (clip(1e-10, 4), clip(1e10, 3));
        assert_eq!(
            compare_clips(&tiny, &huge, &CompareSettings::default()).frames,
            4
        );
        assert_eq!(
            compare_clips(&huge, &tiny, &CompareSettings::default()).frames,
            1
        );
    }
}
