//! Where a capture needs cleaning: per joint, its Euler flips (a rotation channel jumping more
//! than half a turn from one frame to the next) and its jitter (the mean squared second
//! difference of its world position, relative to the character's height), and for the clip
//! its ground level and height.
#![forbid(unsafe_code)]

use glam::Vec3;
use rayon::prelude::*;

use super::contacts::{character_height, feet_ground_level, vertical_axis};
use super::{Clip, ForwardKinematics, JointId, Pose, PositionChannels, UpAxis};

/// A jump larger than this between two frames of a rotation channel, in degrees, is a flip.
pub const FLIP_DEGREES: f32 = 180.0;

/// Frames one task of the forward kinematics takes.
const CHUNK_FRAMES: usize = 4096;

/// One joint's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct JointAnalysis {
    /// The joint.
    pub joint: JointId,
    /// Frames on which one of its rotation channels jumps more than [`FLIP_DEGREES`] from the
    /// frame before.
    pub flips: usize,
    /// The mean over the inner frames of `|p[t+1] - 2 p[t] + p[t-1]|^2 / height^2`, `p` its
    /// world position: 0 for a joint that stands still or moves at a steady speed, larger the
    /// noisier its path (a noise of `s` heights per frame gives about `6 s^2`).
    pub jitter: f64,
}

/// A clip's figures.
#[derive(Clone, Debug, PartialEq)]
pub struct ClipAnalysis {
    /// Every joint but the End Sites, in skeleton order.
    pub joints: Vec<JointAnalysis>,
    /// The ground's level along the up axis, in file units: where the feet come down to, or
    /// the lowest any joint goes when no joint is named like a foot.
    pub ground: f32,
    /// The character's height (its rest pose along the up axis), in file units.
    pub height: f32,
}

impl ClipAnalysis {
    /// The joints with the most flips, then the most jitter: where to look first.
    pub fn worst(&self, count: usize) -> Vec<&JointAnalysis> {
        let mut joints: Vec<&JointAnalysis> = self.joints.iter().collect();
        joints.sort_by(|a, b| b.flips.cmp(&a.flips).then(b.jitter.total_cmp(&a.jitter)));
        joints.truncate(count);
        joints
    }
}

/// The height of `clip`'s character (its rest pose along `up`), in file units.
pub fn character_height_of(clip: &Clip, up: UpAxis) -> f32 {
    character_height(&clip.skeleton, vertical_axis(up))
}

/// Flips and jitter of every joint of `clip` (shown with `up`), its ground and height. The
/// forward kinematics runs in chunks of frames on all cores.
pub fn analyze(clip: &Clip, up: UpAxis) -> ClipAnalysis {
    let skeleton = &clip.skeleton;
    let motion = &clip.motion;
    let vertical = vertical_axis(up);
    let height = character_height(skeleton, vertical);
    let frames = motion.frame_count();
    let joint_count = skeleton.joints().len();
    let kinematics = ForwardKinematics::new(skeleton, PositionChannels::Replace);
    // Per chunk: each joint's sum of squared second differences, and the lowest point.
    let starts: Vec<usize> = (0..frames).step_by(CHUNK_FRAMES).collect();
    let sums: Vec<(Vec<f64>, f32)> = starts
        .par_iter()
        .map(|&start| {
            let end = (start + CHUNK_FRAMES).min(frames);
            let mut kinematics = kinematics.clone();
            let mut pose = Pose::default();
            let mut sums = vec![0.0f64; joint_count];
            let mut lowest = f32::INFINITY;
            // The two frames before each one, to take differences across the chunk's start.
            let mut before: Vec<Vec3> = Vec::with_capacity(joint_count);
            let mut two_before: Vec<Vec3> = Vec::with_capacity(joint_count);
            for frame in start.saturating_sub(2)..end {
                kinematics.evaluate_frame(motion, frame, &mut pose);
                let positions = pose
                    .world_from_joint
                    .iter()
                    .map(|transform| Vec3::from(transform.translation));
                if frame >= start {
                    for position in positions.clone() {
                        lowest = lowest.min(position[vertical]);
                    }
                }
                if frame >= start.max(2) {
                    for ((sum, position), (&middle, &first)) in sums
                        .iter_mut()
                        .zip(positions.clone())
                        .zip(before.iter().zip(&two_before))
                    {
                        let second = position - 2.0 * middle + first;
                        *sum += f64::from(second.length_squared());
                    }
                }
                std::mem::swap(&mut before, &mut two_before);
                before.clear();
                before.extend(positions);
            }
            (sums, lowest)
        })
        .collect();
    let inner_frames = frames.saturating_sub(2);
    let scale = if height > 0.0 && inner_frames > 0 {
        1.0 / (f64::from(height) * f64::from(height) * inner_frames as f64)
    } else {
        0.0
    };
    let lowest = sums
        .iter()
        .map(|&(_, lowest)| lowest)
        .fold(f32::INFINITY, f32::min);
    let ground =
        feet_ground_level(clip, up).unwrap_or(if lowest.is_finite() { lowest } else { 0.0 });
    let joints = skeleton
        .ids()
        .filter(|&id| !skeleton.joint(id).is_end_site)
        .map(|id| {
            let sum: f64 = sums.iter().map(|(sums, _)| sums[id.index()]).sum();
            JointAnalysis {
                joint: id,
                flips: flips_of(clip, id),
                jitter: sum * scale,
            }
        })
        .collect();
    ClipAnalysis {
        joints,
        ground,
        height,
    }
}

/// Frames on which one of `joint`'s rotation channels jumps more than [`FLIP_DEGREES`].
fn flips_of(clip: &Clip, joint: JointId) -> usize {
    let columns: Vec<usize> = clip
        .skeleton
        .rotation_channels(joint)
        .map(|(column, _)| column)
        .collect();
    let motion = &clip.motion;
    (1..motion.frame_count())
        .filter(|&frame| {
            let (before, now) = (motion.frame(frame - 1), motion.frame(frame));
            columns
                .iter()
                .any(|&column| (now[column] - before[column]).abs() > FLIP_DEGREES)
        })
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::demo_clip;
    use crate::motion::Motion;

    #[test]
    fn a_flip_is_counted_on_its_joint_and_noise_raises_its_jitter() {
        let clip = demo_clip();
        let clean = analyze(&clip, UpAxis::Y);
        assert!(clean.height > 0.0);
        assert!(clean.joints.iter().all(|joint| joint.flips == 0));
        // The forearm flipped once, the hips shaken by a millimetre-scale noise.
        let (flipped, _) = crate::demo::demo_with_a_flip();
        let channels = clip.motion.channel_count();
        let skeleton = clip.skeleton.clone();
        let forearm = skeleton.find("LeftForeArm").expect("a forearm");
        let mut values = flipped.motion.values().to_vec();
        let mut noise = 0x2545_f491_u32;
        for frame in 0..clip.motion.frame_count() {
            noise ^= noise << 13;
            noise ^= noise >> 17;
            noise ^= noise << 5;
            values[frame * channels] += (noise as f32 / u32::MAX as f32 - 0.5) * 0.5;
        }
        let motion = Motion::new(clip.motion.frame_time_secs(), channels, values).expect("rows");
        let noisy = Clip::new(skeleton.clone(), motion).expect("the same layout");
        let analysis = analyze(&noisy, UpAxis::Y);
        let of = |analysis: &ClipAnalysis, joint: JointId| {
            analysis
                .joints
                .iter()
                .find(|figures| figures.joint == joint)
                .cloned()
                .expect("listed")
        };
        assert_eq!(of(&analysis, forearm).flips, 1);
        assert_eq!(analysis.worst(1)[0].joint, forearm);
        let hips = JointId::ROOT;
        assert!(
            of(&analysis, hips).jitter > 10.0 * of(&clean, hips).jitter,
            "{} against {}",
            of(&analysis, hips).jitter,
            of(&clean, hips).jitter
        );
        // The ground is where the feet rest, the same with or without the noise.
        assert!((analysis.ground - clean.ground).abs() < 0.01 * clean.height);
    }

    #[test]
    fn jitter_is_the_mean_squared_second_difference_over_the_height_squared() {
        // A root moving along x at frames 0, 1, 4 (squared steps): second differences 2 then
        // ... computed by hand.
        let clip = demo_clip();
        let channels = clip.motion.channel_count();
        let xs = [0.0f32, 1.0, 4.0, 9.0];
        let mut values = Vec::new();
        for &x in &xs {
            let mut row = clip.motion.frame(0).to_vec();
            row[0] = x;
            values.extend(row);
        }
        let motion = Motion::new(0.1, channels, values).expect("rows");
        let clip = Clip::new(clip.skeleton.clone(), motion).expect("the same layout");
        let analysis = analyze(&clip, UpAxis::Y);
        let height = f64::from(analysis.height);
        // Every joint moves with the root: x'' = 2 on both inner frames.
        for joint in &analysis.joints {
            assert!(
                (joint.jitter - 4.0 / (height * height)).abs() < 1e-6,
                "{joint:?}"
            );
        }
    }
}
