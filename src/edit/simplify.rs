//! Key reduction ("simplify to keys"): over a frame range, the chosen channels' dense values
//! (a capture, or a filter's key on every frame) become the fewest [`Interpolation::Curve`]
//! keys whose cubic reproduces them within a tolerance, so that from then on the range is
//! edited through those keys: moving or re-timing one reshapes the move. One undo step brings
//! the dense values back. Knows nothing of files, Vulkan, egui or winit.
#![forbid(unsafe_code)]

use std::collections::{BTreeMap, BinaryHeap};
use std::ops::Range;

use rayon::prelude::*;

use crate::edit::ChannelChoice;
use crate::edit::document::{Document, EditCommand, EditError};
use crate::edit::keys::{Interpolation, Key, curve_value};
use crate::motion::pose::{ForwardKinematics, Pose, PositionChannels};
use crate::motion::skeleton::JointId;

/// The largest difference the keys may leave, by kind of channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimplifyTolerance {
    /// For rotation channels, in degrees.
    pub degrees: f32,
    /// For position channels, in file units.
    pub units: f32,
}

/// The rotation tolerance when none is chosen, in degrees.
pub const DEFAULT_TOLERANCE_DEGREES: f32 = 0.5;
/// The position tolerance when none is chosen, as a share of the character's height.
pub const DEFAULT_TOLERANCE_HEIGHT_SHARE: f32 = 0.002;

/// What simplifying did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimplifyReport {
    /// The frames simplified (kept to the clip).
    pub frames: Range<usize>,
    /// The channels simplified.
    pub channels: usize,
    /// Keys the channels had on those frames before.
    pub keys_before: usize,
    /// Keys made.
    pub keys_made: usize,
    /// The largest difference left on a rotation channel, in degrees.
    pub largest_rotation_error_degrees: f32,
    /// The largest difference left on a position channel, in file units.
    pub largest_position_error: f32,
    /// The farthest any joint moved in the world at any frame, in file units.
    pub largest_joint_movement: f32,
}

/// A segment between two chosen keys and its largest error, ordered by the error.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Segment {
    error: f32,
    start_frame: usize,
    end_frame: usize,
    worst_frame: usize,
}

impl Eq for Segment {}

impl PartialOrd for Segment {
    fn partial_cmp(&self, other: &Segment) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Segment {
    fn cmp(&self, other: &Segment) -> std::cmp::Ordering {
        self.error
            .total_cmp(&other.error)
            .then(other.start_frame.cmp(&self.start_frame))
    }
}

/// The fewest curve keys (`(frame, value)`) over `first_frame..first_frame + values.len()`
/// whose cubic comes within `tolerance` of `values` at every frame, found by adding a key at
/// the worst frame of the worst segment until none is off by more (a tolerance of 0 or less
/// keys every frame). `before` and `after` are the keys just outside, which set the slopes at
/// the ends. Each key added costs a search and the segments it reshapes, so dense results stay
/// fast.
pub fn fit_curve_keys(
    values: &[f32],
    first_frame: usize,
    before: Option<(usize, f32)>,
    after: Option<(usize, f32)>,
    tolerance: f32,
) -> Vec<(usize, f32)> {
    let Some(last_offset) = values.len().checked_sub(1) else {
        return Vec::new();
    };
    let value_at = |frame: usize| values[frame - first_frame];
    let last_frame = first_frame + last_offset;
    if tolerance.is_nan() || tolerance <= 0.0 {
        return (first_frame..=last_frame)
            .map(|frame| (frame, value_at(frame)))
            .collect();
    }
    // The keys by frame, the context keys outside included.
    let mut keys: BTreeMap<usize, f32> = BTreeMap::new();
    keys.extend(before);
    keys.insert(first_frame, value_at(first_frame));
    keys.insert(last_frame, value_at(last_frame));
    keys.extend(after);
    let inside = |frame: usize| (first_frame..=last_frame).contains(&frame);
    // The worst frame of the segment starting at `start`: its cubic is set by the keys on
    // either side of it, two before and two after at most.
    let measure = |keys: &BTreeMap<usize, f32>, start: usize| -> Option<Segment> {
        let mut around: Vec<Key> = Vec::with_capacity(4);
        around.extend(
            keys.range(..start)
                .next_back()
                .map(|(&frame, &value)| curve_key(frame, value)),
        );
        let start_index = around.len();
        around.extend(
            keys.range(start..)
                .take(3)
                .map(|(&frame, &value)| curve_key(frame, value)),
        );
        let (segment_start, segment_end) = (around.get(start_index)?, around.get(start_index + 1)?);
        if !inside(segment_start.frame) || !inside(segment_end.frame) {
            return None;
        }
        let mut worst = Segment {
            error: 0.0,
            start_frame: segment_start.frame,
            end_frame: segment_end.frame,
            worst_frame: segment_start.frame,
        };
        for frame in segment_start.frame + 1..segment_end.frame {
            let error = (curve_value(&around, start_index, frame) - value_at(frame)).abs();
            if error > worst.error || !error.is_finite() {
                worst.error = if error.is_finite() { error } else { f32::MAX };
                worst.worst_frame = frame;
            }
        }
        Some(worst)
    };
    let mut heap: BinaryHeap<Segment> = keys
        .keys()
        .filter_map(|&frame| measure(&keys, frame))
        .collect();
    while let Some(segment) = heap.pop() {
        if segment.error <= tolerance {
            break;
        }
        // A segment split or reshaped since it was measured comes again as it is now.
        let now = measure(&keys, segment.start_frame);
        if now != Some(segment) {
            heap.extend(now.filter(|now| now.end_frame == segment.end_frame));
            continue;
        }
        keys.insert(segment.worst_frame, value_at(segment.worst_frame));
        // The new key changes the slopes of its neighbours: the two segments on each side.
        let before: Vec<usize> = keys
            .range(..segment.worst_frame)
            .rev()
            .take(2)
            .map(|(&frame, _)| frame)
            .collect();
        let after: Vec<usize> = keys
            .range(segment.worst_frame..)
            .take(2)
            .map(|(&frame, _)| frame)
            .collect();
        for start in before.into_iter().chain(after) {
            heap.extend(measure(&keys, start));
        }
    }
    keys.into_iter()
        .filter(|(frame, _)| inside(*frame))
        .collect()
}

/// A curve key.
fn curve_key(frame: usize, value: f32) -> Key {
    Key {
        frame,
        value,
        interpolation: Interpolation::Curve,
    }
}

/// Turns the `chosen` channels of `joints` (every joint when empty) over `frames` into curve keys
/// within `tolerance` of what they show now, as one undo step (keys outside the range that
/// hold the frames beyond, as a filter makes them, go in the same step).
pub fn simplify_document(
    document: &mut Document,
    joints: &[JointId],
    frames: Range<usize>,
    chosen: ChannelChoice,
    tolerance: SimplifyTolerance,
) -> Result<SimplifyReport, EditError> {
    let frame_count = document.frame_count();
    let frames = frames.start.min(frame_count)..frames.end.min(frame_count);
    let mut report = SimplifyReport {
        frames: frames.clone(),
        ..SimplifyReport::default()
    };
    if frames.is_empty() {
        return Ok(report);
    }
    let skeleton = document.skeleton();
    let joints: Vec<JointId> = if joints.is_empty() {
        skeleton.ids().collect()
    } else {
        joints.to_vec()
    };
    let mut channels: Vec<(usize, bool)> = Vec::new();
    for &joint in &joints {
        if joint.index() >= skeleton.joints().len() {
            return Err(EditError::JointOutOfRange {
                joint,
                joint_count: skeleton.joints().len(),
            });
        }
        let first = skeleton.first_channel(joint);
        for (offset, kind) in skeleton.joint(joint).channels.iter().enumerate() {
            if chosen.includes(*kind) {
                channels.push((first + offset, kind.is_rotation()));
            }
        }
    }
    channels.sort_unstable();
    channels.dedup();
    let shared: &Document = document;
    let before_values: Vec<Vec<f32>> = channels
        .par_iter()
        .map(|&(channel, _)| {
            let mut values = Vec::new();
            shared.channel_values(channel, true, &mut values);
            values
        })
        .collect();
    // Per channel: its command, the holds outside the range, and the keys it replaces.
    type Fitted = (EditCommand, Vec<(usize, f32)>, usize);
    let fitted: Vec<Fitted> = channels
        .par_iter()
        .zip(&before_values)
        .map(|(&(channel, is_rotation), values)| {
            let holds = shared.holding_keys(channel, frames.clone());
            let keys = shared.keys(channel);
            let key_before = keys
                .iter()
                .rev()
                .find(|key| key.frame < frames.start)
                .map(|key| (key.frame, key.value));
            let hold_before = holds.iter().rev().find(|(frame, _)| *frame < frames.start);
            let before = match (key_before, hold_before) {
                (Some(key), Some(&hold)) => Some(if hold.0 > key.0 { hold } else { key }),
                (key, hold) => key.or(hold.copied()),
            };
            let key_after = keys
                .iter()
                .find(|key| key.frame >= frames.end)
                .map(|key| (key.frame, key.value));
            let hold_after = holds.iter().find(|(frame, _)| *frame >= frames.end);
            let after = match (key_after, hold_after) {
                (Some(key), Some(&hold)) => Some(if hold.0 < key.0 { hold } else { key }),
                (key, hold) => key.or(hold.copied()),
            };
            let limit = if is_rotation {
                tolerance.degrees
            } else {
                tolerance.units
            };
            let made = fit_curve_keys(
                &values[frames.clone()],
                frames.start,
                before,
                after,
                limit.max(0.0),
            );
            let replaced = keys
                .iter()
                .filter(|key| frames.contains(&key.frame))
                .count();
            (
                EditCommand::ReplaceKeys {
                    channel,
                    frames: frames.clone(),
                    keys: made.clone(),
                    interpolation: Interpolation::Curve,
                },
                holds,
                replaced,
            )
        })
        .collect();
    let mut commands = Vec::with_capacity(fitted.len() * 2);
    for ((command, holds, replaced), &(channel, _)) in fitted.into_iter().zip(&channels) {
        if let EditCommand::ReplaceKeys { keys, .. } = &command {
            report.keys_made += keys.len();
        }
        report.keys_before += replaced;
        commands.push(command);
        if !holds.is_empty() {
            commands.push(EditCommand::SetKeys {
                channel,
                keys: holds,
                interpolation: Interpolation::Smooth,
            });
        }
    }
    report.channels = channels.len();
    document.apply(EditCommand::Batch(commands))?;
    // What the keys left: per channel, then as joint movement in the world.
    let mut after = Vec::new();
    for (&(channel, is_rotation), before) in channels.iter().zip(&before_values) {
        document.channel_values(channel, true, &mut after);
        let largest = frames
            .clone()
            .map(|frame| (after[frame] - before[frame]).abs())
            .fold(0.0f32, f32::max);
        if is_rotation {
            report.largest_rotation_error_degrees =
                report.largest_rotation_error_degrees.max(largest);
        } else {
            report.largest_position_error = report.largest_position_error.max(largest);
        }
    }
    report.largest_joint_movement =
        largest_joint_movement(document, &channels, &before_values, frames);
    Ok(report)
}

/// The farthest any joint of `document` is from where it was when `channels` held
/// `before_values`, over `frames` (forward kinematics on all cores, in chunks).
fn largest_joint_movement(
    document: &Document,
    channels: &[(usize, bool)],
    before_values: &[Vec<f32>],
    frames: Range<usize>,
) -> f32 {
    const CHUNK_FRAMES: usize = 2048;
    let kinematics = ForwardKinematics::new(document.skeleton(), PositionChannels::Replace);
    let starts: Vec<usize> = frames.clone().step_by(CHUNK_FRAMES).collect();
    starts
        .par_iter()
        .map(|&start| {
            let end = (start + CHUNK_FRAMES).min(frames.end);
            let mut kinematics = kinematics.clone();
            let (mut now, mut then) = (Pose::default(), Pose::default());
            let (mut row, mut old_row) = (Vec::new(), Vec::new());
            let mut largest = 0.0f32;
            for frame in start..end {
                document.evaluated_row(frame, &mut row);
                old_row.clone_from(&row);
                for (&(channel, _), values) in channels.iter().zip(before_values) {
                    old_row[channel] = values[frame];
                }
                kinematics.evaluate_row(&row, &mut now);
                kinematics.evaluate_row(&old_row, &mut then);
                for (a, b) in now.world_from_joint.iter().zip(&then.world_from_joint) {
                    largest = largest.max((a.translation - b.translation).length());
                }
            }
            largest
        })
        .reduce(|| 0.0, f32::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::edit::keys::FrameFalloff;

    fn wave(count: usize) -> Vec<f32> {
        (0..count)
            .map(|frame| {
                let t = frame as f32 / 30.0;
                40.0 * (t * 1.3).sin() + 10.0 * (t * 3.1).cos()
            })
            .collect()
    }

    /// The cubic through `keys` (as curve keys) at every frame of `frames`.
    fn through(keys: &[(usize, f32)], frames: Range<usize>) -> Vec<f32> {
        let list: Vec<Key> = keys
            .iter()
            .map(|&(frame, value)| Key {
                frame,
                value,
                interpolation: Interpolation::Curve,
            })
            .collect();
        let keys = crate::edit::keys::ChannelKeys::new(list).expect("sorted");
        frames
            .map(|frame| keys.value_at(frame, FrameFalloff::Hold, |_| 0.0))
            .collect()
    }

    #[test]
    fn a_smooth_curve_takes_few_keys_and_stays_within_the_tolerance() {
        let values = wave(600);
        // Fewer keys for a looser tolerance: from a fifteenth to a half of the frames.
        for (tolerance, most_keys) in [(5.0f32, 40), (0.5, 100), (0.05, 300)] {
            let keys = fit_curve_keys(&values, 0, None, None, tolerance);
            assert_eq!(keys.first().map(|key| key.0), Some(0));
            assert_eq!(keys.last().map(|key| key.0), Some(599));
            let rebuilt = through(&keys, 0..600);
            let largest = rebuilt
                .iter()
                .zip(&values)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            assert!(largest <= tolerance, "{largest} over {tolerance}");
            assert!(keys.len() < most_keys, "{} keys at {tolerance}", keys.len());
        }
        // A straight line needs only its ends; one frame, one key.
        let line: Vec<f32> = (0..100).map(|frame| frame as f32 * 0.25).collect();
        assert_eq!(fit_curve_keys(&line, 10, None, None, 1e-4).len(), 2);
        assert_eq!(fit_curve_keys(&[3.0], 5, None, None, 0.1), vec![(5, 3.0)]);
        assert!(fit_curve_keys(&[], 5, None, None, 0.1).is_empty());
        // A step needs keys where it steps, and is met within the tolerance all the same.
        let step: Vec<f32> = (0..100)
            .map(|frame| if frame < 50 { 0.0 } else { 90.0 })
            .collect();
        let keys = fit_curve_keys(&step, 0, None, None, 0.5);
        let rebuilt = through(&keys, 0..100);
        assert!(rebuilt.iter().zip(&step).all(|(a, b)| (a - b).abs() <= 0.5));
    }

    #[test]
    fn simplified_capture_is_edited_through_its_keys_and_undo_brings_it_back() {
        let clip = crate::demo::demo_clip();
        let mut document = Document::new(clip);
        let joint = document.find_joint("LeftUpLeg").expect("joint");
        let frames = 20..200;
        let channel = document.skeleton().first_channel(joint);
        let mut before = Vec::new();
        document.channel_values(channel, true, &mut before);
        let tolerance = SimplifyTolerance {
            degrees: 0.5,
            units: 0.1,
        };
        // A channel choice reaches only channels of its kinds.
        let root = document.skeleton().roots().next().expect("a root");
        assert_eq!(document.skeleton().joint(root).channels.len(), 6);
        let positions = simplify_document(
            &mut document,
            &[root],
            frames.clone(),
            ChannelChoice::POSITIONS,
            tolerance,
        )
        .expect("done");
        assert_eq!(positions.channels, 3);
        let first = document.skeleton().first_channel(root);
        assert!(
            document
                .keys(first)
                .iter()
                .any(|key| key.frame == frames.start)
        );
        assert!(document.keys(first + 3).is_empty());
        assert!(document.undo());
        let report = simplify_document(
            &mut document,
            &[joint],
            frames.clone(),
            ChannelChoice::ALL,
            tolerance,
        )
        .expect("done");
        assert_eq!(report.channels, 3);
        assert!(
            report.keys_made >= 6 && report.keys_made < 3 * 60,
            "{report:?}"
        );
        assert!(
            report.largest_rotation_error_degrees <= 0.5 + 1e-4,
            "{report:?}"
        );
        assert!(report.largest_joint_movement > 0.0);
        let mut after = Vec::new();
        document.channel_values(channel, true, &mut after);
        // Frames outside the range keep their values exactly.
        for frame in (0..frames.start).chain(frames.end..document.frame_count()) {
            assert_eq!(
                after[frame].to_bits(),
                before[frame].to_bits(),
                "frame {frame}"
            );
        }
        // Moving a middle key later re-times the move: the frames between change, nothing
        // outside the range does.
        let keys: Vec<Key> = document.keys(channel).to_vec();
        let inner: Vec<&Key> = keys
            .iter()
            .filter(|key| frames.contains(&key.frame))
            .collect();
        assert!(
            inner
                .iter()
                .all(|key| key.interpolation == Interpolation::Curve)
        );
        let middle = inner[inner.len() / 2];
        let next = inner[inner.len() / 2 + 1];
        let target = (middle.frame + next.frame) / 2;
        document
            .apply(EditCommand::MoveKey {
                channel,
                from_frame: middle.frame,
                to_frame: target,
            })
            .expect("moved");
        let mut moved = Vec::new();
        document.channel_values(channel, true, &mut moved);
        assert_eq!(moved[target], middle.value);
        assert!((middle.frame + 1..target).any(|frame| moved[frame] != after[frame]));
        for frame in (0..frames.start).chain(frames.end..document.frame_count()) {
            assert_eq!(moved[frame].to_bits(), before[frame].to_bits());
        }
        // Two undos: the move, then the simplification, and the capture is back bit for bit.
        assert!(document.undo() && document.undo());
        document.channel_values(channel, true, &mut moved);
        assert_eq!(moved, before);
        assert_eq!(document.key_count(), 0);
    }

    #[test]
    fn a_range_simplified_inside_another_leaves_the_frames_outside_it_alone() {
        let mut document = Document::new(crate::demo::demo_clip());
        let joint = document.find_joint("LeftUpLeg").expect("joint");
        let channel = document.skeleton().first_channel(joint);
        let tolerance = SimplifyTolerance {
            degrees: 2.0,
            units: 0.1,
        };
        simplify_document(
            &mut document,
            &[joint],
            0..200,
            ChannelChoice::ALL,
            tolerance,
        )
        .expect("simplified");
        let mut before = Vec::new();
        document.channel_values(channel, true, &mut before);
        // A second range inside one curve segment of the first, and a filter beside it.
        simplify_document(
            &mut document,
            &[joint],
            50..80,
            ChannelChoice::ALL,
            tolerance,
        )
        .expect("simplified");
        let settings = crate::edit::filters::FilterSettings {
            euler: false,
            smoothing: Some(crate::edit::filters::Smoothing::Gaussian { sigma_frames: 3.0 }),
            ..Default::default()
        };
        crate::edit::filters::filter_document(&mut document, &[joint], 120..140, &settings)
            .expect("filtered");
        let mut after = Vec::new();
        document.channel_values(channel, true, &mut after);
        for frame in (0..50).chain(80..120).chain(140..document.frame_count()) {
            assert_eq!(
                after[frame].to_bits(),
                before[frame].to_bits(),
                "frame {frame}"
            );
        }
    }

    #[test]
    fn dense_filter_keys_become_few_curve_keys() {
        use crate::edit::filters::{FilterSettings, Smoothing, filter_document};
        let mut document = Document::new(crate::demo::demo_clip());
        let frames = 0..document.frame_count();
        let settings = FilterSettings {
            euler: true,
            smoothing: Some(Smoothing::Gaussian { sigma_frames: 2.0 }),
            ..Default::default()
        };
        filter_document(&mut document, &[], frames.clone(), &settings).expect("filtered");
        let dense = document.key_count();
        let report = simplify_document(
            &mut document,
            &[],
            frames,
            ChannelChoice::ALL,
            SimplifyTolerance {
                degrees: 0.25,
                units: 0.01,
            },
        )
        .expect("simplified");
        assert_eq!(report.keys_before, dense);
        assert!(
            report.keys_made * 4 < dense,
            "{} keys from {dense}",
            report.keys_made
        );
        assert!(report.largest_rotation_error_degrees <= 0.25 + 1e-4);
        assert!(report.largest_position_error <= 0.01 + 1e-5);
        assert_eq!(document.key_count(), report.keys_made);
    }
}
