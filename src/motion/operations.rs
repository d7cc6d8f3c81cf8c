//! Whole-clip operations used by `convert`: trimming, scaling and resampling to a new frame rate.

use std::ops::Range;

use crate::motion::clip::{Clip, Motion};
use crate::motion::rotation::{quat_from_rotation_channels, rotation_channels_from_quat};

/// The clip's frames in `frames` (clamped to the clip).
pub fn trim(clip: &Clip, frames: Range<usize>) -> Clip {
    let motion = &clip.motion;
    let end = frames.end.min(motion.frame_count());
    let start = frames.start.min(end);
    let channels = motion.channel_count();
    let values = motion.values()[start * channels..end * channels].to_vec();
    Clip {
        skeleton: clip.skeleton.clone(),
        motion: Motion::new(motion.frame_time_secs(), channels, values)
            .expect("a slice of valid frames is valid"),
    }
}

/// Why a whole-clip operation cannot be done.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OperationError {
    /// Scaled lengths would not fit a 32-bit float.
    #[error("scaling by {factor} makes lengths too large to store")]
    ScaleOverflow {
        /// The requested factor.
        factor: f64,
    },
    /// Resampling gave no valid motion (a frame time that is not a positive number).
    #[error("cannot resample: {0}")]
    Resample(String),
}

/// The clip with every length (offsets and position channels) multiplied by `factor`.
pub fn scale(clip: &Clip, factor: f64) -> Result<Clip, OperationError> {
    // In f64, so that 10 * 0.01 is written as 0.1 and not 0.099999994.
    let scaled = |value: f32| (f64::from(value) * factor) as f32;
    let mut skeleton_joints = clip.skeleton.joints().to_vec();
    for joint in &mut skeleton_joints {
        joint.offset = glam::Vec3::from(joint.offset.to_array().map(scaled));
    }
    let skeleton = crate::motion::Skeleton::new(skeleton_joints)
        .expect("scaling offsets keeps a valid skeleton valid");
    let mut motion = clip.motion.clone();
    let position_channels: Vec<usize> = clip
        .skeleton
        .ids()
        .flat_map(|id| {
            let first = clip.skeleton.first_channel(id);
            clip.skeleton
                .joint(id)
                .channels
                .iter()
                .enumerate()
                .filter(|(_, channel)| !channel.is_rotation())
                .map(move |(index, _)| first + index)
        })
        .collect();
    for frame in 0..motion.frame_count() {
        let row = motion.frame_mut(frame);
        for &index in &position_channels {
            row[index] = scaled(row[index]);
        }
    }
    let offsets_finite = skeleton
        .joints()
        .iter()
        .all(|joint| joint.offset.is_finite());
    if !offsets_finite || motion.values().iter().any(|value| !value.is_finite()) {
        return Err(OperationError::ScaleOverflow { factor });
    }
    Ok(Clip { skeleton, motion })
}

/// How many frames [`resample`] makes: the original span of time divided by the new frame
/// time, plus the first frame.
pub fn resampled_frame_count(motion: &Motion, frame_time_secs: f64) -> f64 {
    match motion.frame_count() {
        0 => 0.0,
        count => ((count - 1) as f64 * motion.frame_time_secs() / frame_time_secs).round() + 1.0,
    }
}

/// The clip sampled every `frame_time_secs`, covering the same time as the original.
///
/// Positions are interpolated linearly. Rotations of joints with all three rotation channels
/// are slerped and converted back to the joint's order, choosing the angles nearest the
/// original curves; joints with fewer rotation channels interpolate each channel linearly.
pub fn resample(clip: &Clip, frame_time_secs: f64) -> Result<Clip, OperationError> {
    let motion = &clip.motion;
    let skeleton = &clip.skeleton;
    let channels = motion.channel_count();
    let old_count = motion.frame_count();
    let new_count = resampled_frame_count(motion, frame_time_secs) as usize;
    // Joints whose three rotation channels are slerped: their channel indices and axes.
    let slerped: Vec<([usize; 3], [usize; 3])> = skeleton
        .ids()
        .filter_map(|id| {
            let first = skeleton.first_channel(id);
            let rotations: Vec<(usize, usize)> = skeleton
                .joint(id)
                .channels
                .iter()
                .enumerate()
                .filter(|(_, channel)| channel.is_rotation())
                .map(|(index, channel)| (first + index, channel.axis()))
                .collect();
            (rotations.len() == 3).then(|| {
                (
                    [rotations[0].0, rotations[1].0, rotations[2].0],
                    [rotations[0].1, rotations[1].1, rotations[2].1],
                )
            })
        })
        .collect();
    let mut values = Vec::with_capacity(new_count * channels);
    let last = old_count.saturating_sub(1);
    for frame in 0..new_count {
        let position = (frame as f64 * frame_time_secs / motion.frame_time_secs()).min(last as f64);
        let before = position.floor() as usize;
        let after = (before + 1).min(last);
        let weight = (position - before as f64) as f32;
        let (a, b) = (motion.frame(before), motion.frame(after));
        let row_start = values.len();
        values.extend(a.iter().zip(b).map(|(&x, &y)| x + (y - x) * weight));
        if weight > 0.0 {
            let row = &mut values[row_start..];
            for (indices, axes) in &slerped {
                let rotation_at = |values: &[f32]| {
                    quat_from_rotation_channels(&[
                        (axes[0], values[indices[0]]),
                        (axes[1], values[indices[1]]),
                        (axes[2], values[indices[2]]),
                    ])
                };
                let rotation = rotation_at(a).slerp(rotation_at(b), weight);
                let near = [row[indices[0]], row[indices[1]], row[indices[2]]];
                if let Some(angles) = rotation_channels_from_quat(*axes, rotation, near) {
                    for (index, angle) in indices.iter().zip(angles) {
                        row[*index] = angle;
                    }
                }
            }
        }
    }
    let motion = Motion::new(frame_time_secs, channels, values)
        .map_err(|error| OperationError::Resample(error.to_string()))?;
    Ok(Clip {
        skeleton: skeleton.clone(),
        motion,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::skeleton::{Channel, Joint, Skeleton};
    use glam::Vec3;

    fn clip(values: Vec<f32>, frame_time: f64) -> Clip {
        let skeleton = Skeleton::new(vec![Joint {
            name: "Hips".into(),
            parent: None,
            offset: Vec3::new(1.0, 2.0, 3.0),
            channels: vec![
                Channel::PositionY,
                Channel::RotationZ,
                Channel::RotationX,
                Channel::RotationY,
            ],
            is_end_site: false,
        }])
        .expect("valid");
        Clip::new(
            skeleton,
            Motion::new(frame_time, 4, values).expect("frames"),
        )
        .expect("fits")
    }

    #[test]
    fn trimming_keeps_the_chosen_frames() {
        let trimmed = trim(&clip((0..12).map(|v| v as f32).collect(), 0.1), 1..2);
        assert_eq!(trimmed.motion.values(), &[4.0, 5.0, 6.0, 7.0]);
        assert_eq!(trim(&trimmed, 5..9).motion.frame_count(), 0);
    }

    #[test]
    fn scaling_multiplies_offsets_and_positions_but_not_rotations() {
        let scaled = scale(&clip(vec![10.0, 20.0, 30.0, 40.0], 0.1), 0.5).expect("fits");
        assert_eq!(scaled.skeleton.joints()[0].offset, Vec3::new(0.5, 1.0, 1.5));
        assert_eq!(scaled.motion.values(), &[5.0, 20.0, 30.0, 40.0]);
        assert!(scale(&scaled, 1e38).is_err());
    }

    #[test]
    fn resampling_doubles_the_frames_and_blends_between_them() {
        let original = clip(vec![0.0, 0.0, 0.0, 0.0, 10.0, 40.0, 0.0, 0.0], 0.1);
        let doubled = resample(&original, 0.05).expect("valid frame time");
        assert_eq!(doubled.motion.frame_count(), 3);
        let middle = doubled.motion.frame(1);
        assert!((middle[0] - 5.0).abs() < 1e-5);
        assert!((middle[1] - 20.0).abs() < 1e-3, "{middle:?}");
        assert_eq!(doubled.motion.frame(2), original.motion.frame(1));
    }
}
