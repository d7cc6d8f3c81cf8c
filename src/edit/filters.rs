//! Curve filters for captured channels: the Euler filter (rotation curves made continuous,
//! every pose kept) and zero-phase low-pass smoothing (a Butterworth of order 2 or 4 run
//! forwards then backwards, and a Gaussian), both padded at the clip's ends by reflection so
//! that the ends do not droop. Pure maths over sampled curves: the document turns the results
//! into keys.
#![forbid(unsafe_code)]

use std::ops::Range;

use rayon::prelude::*;

use crate::edit::ChannelChoice;
use crate::edit::{Document, EditCommand, EditError, Interpolation};
use crate::motion::rotation::{quat_from_rotation_channels, rotation_channels_from_quat};
use crate::motion::{Clip, JointId};

/// The order of a Butterworth low-pass: how steeply it cuts above its cutoff.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ButterworthOrder {
    /// Two poles: 12 dB an octave each way, 24 forwards and backwards.
    #[default]
    Two,
    /// Four poles: 24 dB an octave each way.
    Four,
}

impl ButterworthOrder {
    /// The order for a number of poles, 2 or 4.
    pub fn from_poles(poles: usize) -> Option<ButterworthOrder> {
        match poles {
            2 => Some(ButterworthOrder::Two),
            4 => Some(ButterworthOrder::Four),
            _ => None,
        }
    }

    /// The number of poles.
    pub fn poles(self) -> usize {
        match self {
            ButterworthOrder::Two => 2,
            ButterworthOrder::Four => 4,
        }
    }

    /// The quality factor of each second-order section of the cascade.
    fn section_qualities(self) -> &'static [f64] {
        match self {
            ButterworthOrder::Two => &[std::f64::consts::FRAC_1_SQRT_2],
            // 1 / (2 cos(pi / 8)) and 1 / (2 cos(3 pi / 8)).
            ButterworthOrder::Four => &[0.541_196_100_146_197, 1.306_562_964_876_376_4],
        }
    }
}

/// The default cutoff for smoothing body capture, in hertz.
pub const DEFAULT_CUTOFF_HZ: f64 = 8.0;

/// The highest cutoff a Butterworth low-pass takes, as a share of the Nyquist rate (half the
/// frame rate): a higher one is brought down to it.
pub const MAX_CUTOFF_SHARE_OF_NYQUIST: f64 = 0.9;

/// The widest Gaussian, in frames: a wider one is brought down to it (its kernel spans three
/// sigmas each way).
pub const MAX_GAUSSIAN_SIGMA_FRAMES: f64 = 100.0;

/// `cutoff_hz` kept below the Nyquist rate of `sample_rate_hz` (at most
/// [`MAX_CUTOFF_SHARE_OF_NYQUIST`] of it) and above zero.
pub fn clamped_cutoff_hz(cutoff_hz: f64, sample_rate_hz: f64) -> f64 {
    let highest = MAX_CUTOFF_SHARE_OF_NYQUIST * 0.5 * sample_rate_hz;
    if cutoff_hz.is_nan() {
        return highest.min(DEFAULT_CUTOFF_HZ);
    }
    cutoff_hz.clamp(highest * 1e-6, highest)
}

/// How much a zero-phase Butterworth (forwards and backwards) keeps of a sine at
/// `frequency_hz`: `1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^(2 n))`, the bilinear design's
/// magnitude squared.
pub fn butterworth_gain(
    frequency_hz: f64,
    cutoff_hz: f64,
    sample_rate_hz: f64,
    order: ButterworthOrder,
) -> f64 {
    let cutoff_hz = clamped_cutoff_hz(cutoff_hz, sample_rate_hz);
    let warp = |hertz: f64| (std::f64::consts::PI * hertz / sample_rate_hz).tan();
    let ratio = warp(frequency_hz) / warp(cutoff_hz);
    1.0 / (1.0 + ratio.powi(2 * order.poles() as i32))
}

/// One second-order low-pass section (the bilinear transform of an analog one, its cutoff
/// prewarped), normalised so that `a0` is 1.
#[derive(Clone, Copy, Debug)]
struct Section {
    b: [f64; 3],
    a: [f64; 2],
}

impl Section {
    fn low_pass(cutoff_hz: f64, sample_rate_hz: f64, quality: f64) -> Section {
        let omega = std::f64::consts::TAU * cutoff_hz / sample_rate_hz;
        let (sine, cosine) = omega.sin_cos();
        let alpha = sine / (2.0 * quality);
        let a0 = 1.0 + alpha;
        let b1 = (1.0 - cosine) / a0;
        Section {
            b: [b1 / 2.0, b1, b1 / 2.0],
            a: [-2.0 * cosine / a0, (1.0 - alpha) / a0],
        }
    }

    /// Filters `samples` in place (transposed direct form II), starting as if the first
    /// sample had always been there, so that a steady start stays steady.
    fn run(&self, samples: &mut [f64]) {
        let Some(&first) = samples.first() else {
            return;
        };
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        // The state a constant input `first` settles to (the gain at rest is 1).
        let mut z2 = (b2 - a2) * first;
        let mut z1 = (b1 - a1) * first + z2;
        for sample in samples {
            let input = *sample;
            let output = b0 * input + z1;
            z1 = b1 * input - a1 * output + z2;
            z2 = b2 * input - a2 * output;
            *sample = output;
        }
    }
}

/// `samples` with `pad` samples before and after, reflected through the end samples
/// (`2 x[0] - x[i]`, and again from the other end where the clip is shorter than the pad), so
/// that a curve's value and slope carry on past its ends and a straight line stays straight.
fn padded(samples: &[f32], pad: usize) -> Vec<f64> {
    let (Some(&first), Some(&last_value)) = (samples.first(), samples.last()) else {
        return Vec::new();
    };
    let (first, last_value) = (f64::from(first), f64::from(last_value));
    let last = samples.len() as i64 - 1;
    // The value at `index`, reflecting it back into the clip as often as it takes.
    let at = |index: i64| -> f64 {
        if last == 0 {
            return first;
        }
        let (mut index, mut offset, mut sign) = (index, 0.0, 1.0);
        loop {
            if index < 0 {
                offset += sign * 2.0 * first;
                index = -index;
            } else if index > last {
                offset += sign * 2.0 * last_value;
                index = 2 * last - index;
            } else {
                return offset + sign * f64::from(samples[index as usize]);
            }
            sign = -sign;
        }
    };
    let pad = pad as i64;
    let mut out = Vec::with_capacity(samples.len() + 2 * pad as usize);
    out.extend((-pad..0).map(at));
    out.extend(samples.iter().map(|&value| f64::from(value)));
    out.extend((last + 1..=last + pad).map(at));
    out
}

/// The middle `count` samples of `padded`, back to `f32`.
fn unpadded(padded: &[f64], count: usize) -> Vec<f32> {
    let pad = (padded.len() - count) / 2;
    padded[pad..pad + count]
        .iter()
        .map(|&value| value as f32)
        .collect()
}

/// `samples` (one every `1 / sample_rate_hz` seconds) through a Butterworth low-pass of
/// `order` at `cutoff_hz` (kept below the Nyquist rate by [`clamped_cutoff_hz`]), forwards and
/// then backwards, so that nothing is delayed; padded at both ends by reflection over six
/// periods of the cutoff.
pub fn butterworth_low_pass(
    samples: &[f32],
    sample_rate_hz: f64,
    cutoff_hz: f64,
    order: ButterworthOrder,
) -> Vec<f32> {
    if samples.len() < 2 || !(sample_rate_hz > 0.0 && sample_rate_hz.is_finite()) {
        return samples.to_vec();
    }
    let cutoff_hz = clamped_cutoff_hz(cutoff_hz, sample_rate_hz);
    let sections: Vec<Section> = order
        .section_qualities()
        .iter()
        .map(|&quality| Section::low_pass(cutoff_hz, sample_rate_hz, quality))
        .collect();
    // Six periods of the cutoff: the start of each pass has died away by then (at most ten
    // clip lengths, so that the padding stays in proportion to the clip).
    let pad = (6.0 * sample_rate_hz / cutoff_hz)
        .ceil()
        .min(10.0 * samples.len() as f64 + 100.0) as usize;
    let mut values = padded(samples, pad.max(6));
    for pass in 0..2 {
        for section in &sections {
            section.run(&mut values);
        }
        if pass == 0 {
            values.reverse();
        }
    }
    values.reverse();
    unpadded(&values, samples.len())
}

/// `samples` smoothed by a Gaussian of `sigma_frames` (at most [`MAX_GAUSSIAN_SIGMA_FRAMES`];
/// its kernel spans three sigmas each way), padded at both ends by reflection. A sigma under a
/// hundredth of a frame changes nothing.
pub fn gaussian_smooth(samples: &[f32], sigma_frames: f64) -> Vec<f32> {
    if samples.len() < 2 || sigma_frames.is_nan() || sigma_frames < 0.01 {
        return samples.to_vec();
    }
    let sigma = sigma_frames.min(MAX_GAUSSIAN_SIGMA_FRAMES);
    let radius = (3.0 * sigma).ceil() as usize;
    let mut kernel: Vec<f64> = (0..=2 * radius)
        .map(|i| {
            let offset = i as f64 - radius as f64;
            (-0.5 * (offset / sigma).powi(2)).exp()
        })
        .collect();
    let total: f64 = kernel.iter().sum();
    for weight in &mut kernel {
        *weight /= total;
    }
    padded(samples, radius)
        .windows(kernel.len())
        .map(|window| {
            window
                .iter()
                .zip(&kernel)
                .map(|(value, weight)| value * weight)
                .sum::<f64>() as f32
        })
        .collect()
}

/// Makes a joint's rotation curves continuous without changing any pose: frame by frame, of
/// the angle sets that give the same rotation (each angle plus whole turns, and for three
/// distinct axes the other set `(a + 180, 180 - b, c + 180)`), takes the one nearest the
/// frame before. `frames` holds the joint's rotation channels per frame in the file's order,
/// the first `channel_count` (1 to 3) of each used. Returns how many frames changed.
pub fn euler_filter(frames: &mut [[f32; 3]], channel_count: usize, distinct_axes: bool) -> usize {
    let count = channel_count.min(3);
    let alternate = count == 3 && distinct_axes;
    let mut changed = 0;
    for index in 1..frames.len() {
        let previous = frames[index - 1];
        let now = frames[index];
        let near = |angles: [f32; 3]| -> [f32; 3] {
            let mut out = angles;
            for (angle, before) in out.iter_mut().zip(previous).take(count) {
                *angle += crate::motion::rotation::whole_turns(before - *angle) * 360.0;
            }
            out
        };
        let distance = |angles: &[f32; 3]| -> f32 {
            angles
                .iter()
                .zip(previous)
                .take(count)
                .map(|(angle, before)| (angle - before).powi(2))
                .sum()
        };
        let mut best = near(now);
        if alternate {
            let other = near([now[0] + 180.0, 180.0 - now[1], now[2] + 180.0]);
            if distance(&other) < distance(&best) {
                best = other;
            }
        }
        if best[..count] != now[..count] && best[..count].iter().all(|angle| angle.is_finite()) {
            frames[index][..count].copy_from_slice(&best[..count]);
            changed += 1;
        }
    }
    changed
}

/// A low-pass smoothing of channel curves.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Smoothing {
    /// A zero-phase Butterworth at `cutoff_hz`.
    Butterworth {
        /// The cutoff, in hertz (kept below the clip's Nyquist rate).
        cutoff_hz: f64,
        /// How steeply it cuts.
        order: ButterworthOrder,
    },
    /// A Gaussian of `sigma_frames`.
    Gaussian {
        /// Its width, in frames.
        sigma_frames: f64,
    },
}

impl Smoothing {
    /// `samples`, one a frame at `frame_time_secs`, smoothed.
    pub fn apply(&self, samples: &[f32], frame_time_secs: f64) -> Vec<f32> {
        match *self {
            Smoothing::Butterworth { cutoff_hz, order } => {
                butterworth_low_pass(samples, 1.0 / frame_time_secs, cutoff_hz, order)
            }
            Smoothing::Gaussian { sigma_frames } => gaussian_smooth(samples, sigma_frames),
        }
    }
}

/// What a filter does to the chosen channels.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FilterSettings {
    /// Make the rotation curves continuous ([`euler_filter`]).
    pub euler: bool,
    /// Smooth every chosen channel, rotations on their continuous (Euler-filtered) curves so
    /// that smoothing never flips a joint.
    pub smoothing: Option<Smoothing>,
    /// The kinds of channel the filter reaches; the chosen joints' other channels keep their
    /// values. A joint with only some of its rotations chosen has those unwrapped and smoothed
    /// one by one (a whole turn at a time, which keeps the pose), not as a rotation.
    pub channels: ChannelChoice,
}

/// What [`filter_clip`] found.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FilteredChannels {
    /// `(column, values over the frames)` of every channel the filter changes, in column
    /// order; channels left as they are not listed.
    pub changed: Vec<(usize, Vec<f32>)>,
    /// Jumps of more than half a turn between frames of the joints' rotation channels over
    /// the frames, before the filter.
    pub jumps_before: usize,
    /// The same after.
    pub jumps_after: usize,
}

/// Frames of `curve` more than half a turn from the frame before.
fn jumps_in(curve: &[f32]) -> usize {
    curve
        .windows(2)
        .filter(|pair| (pair[1] - pair[0]).abs() > 180.0)
        .count()
}

/// The channels of `joints` of `clip` over `frames` (kept to the clip) as `settings` filter
/// them. The motion is read into a curve per channel (chunks of rows on all cores); then each
/// joint is filtered on its own core.
pub fn filter_clip(
    clip: &Clip,
    joints: &[JointId],
    frames: Range<usize>,
    settings: &FilterSettings,
) -> FilteredChannels {
    let skeleton = &clip.skeleton;
    let motion = &clip.motion;
    let frames = frames.start.min(motion.frame_count())..frames.end.min(motion.frame_count());
    let mut joints: Vec<JointId> = joints
        .iter()
        .copied()
        .filter(|joint| joint.index() < skeleton.joints().len())
        .collect();
    joints.sort_unstable();
    joints.dedup();
    if frames.is_empty() || joints.is_empty() {
        return FilteredChannels::default();
    }
    // Each chosen joint's channels as curves over the frames, in one pass over the rows.
    let columns: Vec<usize> = joints
        .iter()
        .flat_map(|&joint| {
            let first = skeleton.first_channel(joint);
            first..first + skeleton.joint(joint).channels.len()
        })
        .collect();
    // Chunks of rows on all cores, each into pieces of the curves, joined after.
    const CHUNK_FRAMES: usize = 4096;
    let starts: Vec<usize> = frames.clone().step_by(CHUNK_FRAMES).collect();
    let pieces: Vec<Vec<Vec<f32>>> = starts
        .par_iter()
        .map(|&start| {
            let end = (start + CHUNK_FRAMES).min(frames.end);
            let mut pieces: Vec<Vec<f32>> = columns
                .iter()
                .map(|_| Vec::with_capacity(end - start))
                .collect();
            for frame in start..end {
                let row = motion.frame(frame);
                for (piece, &column) in pieces.iter_mut().zip(&columns) {
                    piece.push(row[column]);
                }
            }
            pieces
        })
        .collect();
    let curves: Vec<Vec<f32>> = (0..columns.len())
        .into_par_iter()
        .map(|index| {
            let mut curve = Vec::with_capacity(frames.len());
            for piece in &pieces {
                curve.extend_from_slice(&piece[index]);
            }
            curve
        })
        .collect();
    drop(pieces);
    // Each column's curve (a joint chosen twice reads the same one).
    let mut curve_index = vec![None; motion.channel_count()];
    for (index, &column) in columns.iter().enumerate() {
        curve_index[column].get_or_insert(index);
    }
    let curve_of = |column: usize| -> &[f32] {
        curve_index
            .get(column)
            .copied()
            .flatten()
            .map_or(&[][..], |index| &curves[index])
    };
    let frame_time_secs = motion.frame_time_secs();
    let filtering = settings.euler || settings.smoothing.is_some();
    // Per joint: its changed channels, and its rotations' jumps before and after.
    let per_joint: Vec<FilteredChannels> = joints
        .par_iter()
        .map(|&joint| {
            let rotations: Vec<(usize, usize)> = skeleton.rotation_channels(joint).collect();
            let jumps_before: usize = rotations
                .iter()
                .map(|&(column, _)| jumps_in(curve_of(column)))
                .sum();
            if !filtering {
                return FilteredChannels {
                    changed: Vec::new(),
                    jumps_before,
                    jumps_after: jumps_before,
                };
            }
            let mut filtered: Vec<(usize, Vec<f32>)> = Vec::new();
            let chosen_rotations = skeleton
                .joint(joint)
                .channels
                .iter()
                .filter(|&&channel| channel.is_rotation() && settings.channels.includes(channel))
                .count();
            if chosen_rotations > 0 {
                let mut angles: Vec<[f32; 3]> = vec![[0.0; 3]; frames.len()];
                for (slot, &(column, _)) in rotations.iter().enumerate() {
                    for (angles, &value) in angles.iter_mut().zip(curve_of(column)) {
                        angles[slot] = value;
                    }
                }
                let axes: Vec<usize> = rotations.iter().map(|&(_, axis)| axis).collect();
                // The alternate angle set and smoothing as a rotation change all three angles.
                let distinct = chosen_rotations == rotations.len()
                    && axes.len() == 3
                    && axes[0] != axes[1]
                    && axes[1] != axes[2]
                    && axes[0] != axes[2];
                if let (Some(smoothing), true) = (settings.smoothing, distinct) {
                    // Three axes are smoothed as a rotation, not as three angles (which near
                    // gimbal lock spin fast in opposite directions while the joint barely
                    // turns).
                    smooth_rotations(
                        &mut angles,
                        [axes[0], axes[1], axes[2]],
                        &smoothing,
                        frame_time_secs,
                    );
                }
                euler_filter(&mut angles, rotations.len(), distinct);
                for (slot, &(column, _)) in rotations.iter().enumerate() {
                    let offset = column - skeleton.first_channel(joint);
                    let kind = skeleton.joint(joint).channels[offset];
                    if !settings.channels.includes(kind) {
                        continue;
                    }
                    let mut curve: Vec<f32> = angles.iter().map(|angles| angles[slot]).collect();
                    if let (Some(smoothing), false) = (settings.smoothing, distinct) {
                        curve = smoothing.apply(&curve, frame_time_secs);
                    }
                    filtered.push((column, curve));
                }
            }
            let first = skeleton.first_channel(joint);
            for (offset, channel) in skeleton.joint(joint).channels.iter().enumerate() {
                if !channel.is_rotation() && settings.channels.includes(*channel) {
                    let curve = curve_of(first + offset);
                    filtered.push((
                        first + offset,
                        match settings.smoothing {
                            Some(smoothing) => smoothing.apply(curve, frame_time_secs),
                            None => curve.to_vec(),
                        },
                    ));
                }
            }
            let is_rotation = |column: usize| rotations.iter().any(|&(other, _)| other == column);
            let mut jumps_after = jumps_before;
            filtered.retain(|(column, values)| {
                let before = curve_of(*column);
                let changed = values
                    .iter()
                    .zip(before)
                    .any(|(value, was)| value.to_bits() != was.to_bits());
                if changed && is_rotation(*column) {
                    jumps_after = jumps_after + jumps_in(values) - jumps_in(before);
                }
                changed
            });
            FilteredChannels {
                changed: filtered,
                jumps_before,
                jumps_after,
            }
        })
        .collect();
    let mut result = FilteredChannels::default();
    for joint in per_joint {
        result.changed.extend(joint.changed);
        result.jumps_before += joint.jumps_before;
        result.jumps_after += joint.jumps_after;
    }
    result.changed.sort_unstable_by_key(|&(column, _)| column);
    result
}

/// Smooths a joint's rotations over frames (`angles` in the order of `axes`, three distinct
/// ones) as quaternions: each frame's rotation on the same side as the frame before, the four
/// components smoothed, normalised, and written back as the angle set nearest the frame's own.
fn smooth_rotations(
    angles: &mut [[f32; 3]],
    axes: [usize; 3],
    smoothing: &Smoothing,
    frame_time_secs: f64,
) {
    let mut components: [Vec<f32>; 4] = Default::default();
    let mut previous: Option<glam::Quat> = None;
    for frame_angles in angles.iter() {
        let mut rotation = quat_from_rotation_channels(&[
            (axes[0], frame_angles[0]),
            (axes[1], frame_angles[1]),
            (axes[2], frame_angles[2]),
        ]);
        if previous.is_some_and(|previous| previous.dot(rotation) < 0.0) {
            rotation = -rotation;
        }
        previous = Some(rotation);
        for (component, value) in components.iter_mut().zip(rotation.to_array()) {
            component.push(value);
        }
    }
    let smoothed = components.map(|component| smoothing.apply(&component, frame_time_secs));
    for (frame, frame_angles) in angles.iter_mut().enumerate() {
        let rotation = glam::Quat::from_xyzw(
            smoothed[0][frame],
            smoothed[1][frame],
            smoothed[2][frame],
            smoothed[3][frame],
        );
        let length = rotation.length();
        if !(length.is_finite() && length > 1e-6) {
            continue;
        }
        let rotation = rotation / length;
        if let Some(back) = rotation_channels_from_quat(axes, rotation, *frame_angles)
            && back.iter().all(|angle| angle.is_finite())
        {
            *frame_angles = back;
        }
    }
}

/// What filtering a document did.
#[derive(Clone, Debug, PartialEq)]
pub struct FilterReport {
    /// The frames filtered (kept to the clip).
    pub frames: Range<usize>,
    /// The channels whose values changed.
    pub channels: usize,
    /// Jumps of more than half a turn between frames of the chosen joints' rotation channels
    /// over the frames, before the filter.
    pub jumps_before: usize,
    /// The same after.
    pub jumps_after: usize,
}

/// Filters the channels of `joints` (every joint when empty) of the document as it is (its
/// keys applied; pins stay on top) over `frames`, as keys on every changed channel over those
/// frames, held at their edges so that nothing beyond moves, in one undo step.
pub fn filter_document(
    document: &mut Document,
    joints: &[JointId],
    frames: Range<usize>,
    settings: &FilterSettings,
) -> Result<FilterReport, EditError> {
    let frame_count = document.frame_count();
    let frames = frames.start.min(frame_count)..frames.end.min(frame_count);
    let joints: Vec<JointId> = if joints.is_empty() {
        document.skeleton().ids().collect()
    } else {
        joints.to_vec()
    };
    let keyed;
    let source: &Clip = if document.key_count() == 0 {
        document.captured()
    } else {
        keyed = Clip {
            skeleton: document.skeleton().clone(),
            motion: document.keyed_motion(),
        };
        &keyed
    };
    let FilteredChannels {
        changed,
        jumps_before,
        jumps_after,
    } = filter_clip(source, &joints, frames.clone(), settings);
    let channels = changed.len();
    let shared: &Document = document;
    let commands: Vec<EditCommand> = changed
        .into_par_iter()
        .map(|(column, values)| {
            let mut keys: Vec<(usize, f32)> = frames.clone().zip(values).collect();
            keys.extend(shared.holding_keys(column, frames.clone()));
            // The filtered frames win over a hold on the same frame: they come first, and the
            // sort is stable.
            keys.sort_by_key(|&(frame, _)| frame);
            keys.dedup_by_key(|&mut (frame, _)| frame);
            EditCommand::SetKeys {
                channel: column,
                keys,
                interpolation: Interpolation::Linear,
            }
        })
        .collect();
    if !commands.is_empty() {
        document.apply(EditCommand::Batch(commands))?;
    }
    Ok(FilterReport {
        frames,
        channels,
        jumps_before,
        jumps_after,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const RATE: f64 = 120.0;

    fn sine(frequency_hz: f64, count: usize) -> Vec<f32> {
        (0..count)
            .map(|i| (std::f64::consts::TAU * frequency_hz * i as f64 / RATE).sin() as f32)
            .collect()
    }

    /// The amplitude of the sine at `frequency_hz` in the middle half (a whole number of its
    /// periods in the tests), projected on a sine and a cosine.
    fn middle_amplitude(samples: &[f32], frequency_hz: f64) -> f64 {
        let quarter = samples.len() / 4;
        let (mut along_sine, mut along_cosine) = (0.0, 0.0);
        for (i, &value) in samples.iter().enumerate().take(3 * quarter).skip(quarter) {
            let phase = std::f64::consts::TAU * frequency_hz * i as f64 / RATE;
            along_sine += f64::from(value) * phase.sin();
            along_cosine += f64::from(value) * phase.cos();
        }
        let count = (2 * quarter) as f64;
        2.0 * (along_sine.powi(2) + along_cosine.powi(2)).sqrt() / count
    }

    #[test]
    fn butterworth_keeps_a_slow_sine_and_cuts_a_fast_one_as_designed() {
        for order in [ButterworthOrder::Two, ButterworthOrder::Four] {
            for (frequency, cutoff) in [(1.0, 8.0), (8.0, 8.0), (20.0, 8.0), (30.0, 6.0)] {
                let filtered = butterworth_low_pass(&sine(frequency, 2400), RATE, cutoff, order);
                let expected = butterworth_gain(frequency, cutoff, RATE, order);
                let amplitude = middle_amplitude(&filtered, frequency);
                assert!(
                    (amplitude - expected).abs() < 2e-3,
                    "{order:?} {frequency} Hz through {cutoff} Hz: {amplitude}, not {expected}"
                );
            }
        }
        // At the cutoff, half the amplitude (each pass takes 3 dB).
        let half = butterworth_gain(8.0, 8.0, RATE, ButterworthOrder::Four);
        assert!((half - 0.5).abs() < 1e-9);
    }

    #[test]
    fn butterworth_steps_are_symmetric_and_the_ends_do_not_droop() {
        let count = 600;
        let step: Vec<f32> = (0..count)
            .map(|i| if i >= count / 2 { 1.0 } else { 0.0 })
            .collect();
        for order in [ButterworthOrder::Two, ButterworthOrder::Four] {
            let filtered = butterworth_low_pass(&step, RATE, 8.0, order);
            // Zero phase: the response mirrors about the step.
            for k in 0..count / 2 {
                let sum = filtered[count / 2 + k] + filtered[count / 2 - 1 - k];
                assert!((sum - 1.0).abs() < 1e-4, "{order:?} at {k}: {sum}");
            }
            assert!(filtered[0].abs() < 1e-4 && (filtered[count - 1] - 1.0).abs() < 1e-4);
            // It rises over a few frames, not at once.
            assert!(filtered[count / 2] > 0.5 && filtered[count / 2] < 0.9);
        }
        // A ramp keeps its ends: reflection carries the slope on.
        let ramp: Vec<f32> = (0..200).map(|i| i as f32 * 0.5).collect();
        let filtered = butterworth_low_pass(&ramp, RATE, 4.0, ButterworthOrder::Four);
        for (before, after) in ramp.iter().zip(&filtered) {
            assert!((before - after).abs() < 1e-3, "{before} {after}");
        }
        // A cutoff past the Nyquist rate is brought under it.
        assert_eq!(clamped_cutoff_hz(500.0, RATE), 54.0);
        let passed = butterworth_low_pass(&sine(2.0, 600), RATE, 500.0, ButterworthOrder::Two);
        assert!(passed.iter().all(|value| value.is_finite()));
    }

    #[test]
    fn gaussian_keeps_lines_and_smooths_noise() {
        let ramp: Vec<f32> = (0..50).map(|i| 3.0 - i as f32 * 0.25).collect();
        for sigma in [0.5, 2.0, 40.0] {
            let smoothed = gaussian_smooth(&ramp, sigma);
            for (before, after) in ramp.iter().zip(&smoothed) {
                assert!(
                    (before - after).abs() < 1e-4,
                    "sigma {sigma}: {before} {after}"
                );
            }
        }
        // A sine's amplitude falls as the kernel's transform says.
        let sigma = 2.0;
        let smoothed = gaussian_smooth(&sine(10.0, 1200), sigma);
        let omega = std::f64::consts::TAU * 10.0 / RATE;
        let expected = (-0.5 * (omega * sigma).powi(2)).exp();
        let amplitude = middle_amplitude(&smoothed, 10.0);
        assert!(
            (amplitude - expected).abs() < 5e-3,
            "{amplitude} {expected}"
        );
        assert_eq!(gaussian_smooth(&ramp, 0.0), ramp);
        assert_eq!(gaussian_smooth(&[1.0], 3.0), [1.0]);
    }

    #[test]
    fn filtering_a_document_keys_only_what_changes_and_undoes_in_one_step() {
        let (clip, column) = crate::demo::demo_with_a_flip();
        let mut document = Document::new(clip.clone());
        let euler = FilterSettings {
            euler: true,
            smoothing: None,
            ..Default::default()
        };
        let report = filter_document(&mut document, &[], 0..clip.motion.frame_count(), &euler)
            .expect("filtered");
        assert_eq!(
            (report.jumps_before, report.jumps_after, report.channels),
            (1, 0, 1)
        );
        let baked = document.baked_clip();
        for frame in 0..clip.motion.frame_count() {
            for (index, (a, b)) in clip
                .motion
                .frame(frame)
                .iter()
                .zip(baked.motion.frame(frame))
                .enumerate()
            {
                if index == column && frame >= 10 {
                    assert_eq!(*b, *a - 360.0, "frame {frame}");
                } else {
                    assert_eq!(a.to_bits(), b.to_bits(), "frame {frame} column {index}");
                }
            }
        }
        assert!(document.undo());
        assert_eq!(document.key_count(), 0);
        // Smoothing a range: the frames outside it keep their bits, the ones inside move.
        let smooth = FilterSettings {
            euler: false,
            smoothing: Some(Smoothing::Butterworth {
                cutoff_hz: 3.0,
                order: ButterworthOrder::Four,
            }),
            ..Default::default()
        };
        let report = filter_document(&mut document, &[], 20..60, &smooth).expect("smoothed");
        assert!(report.channels > 10, "{report:?}");
        let baked = document.baked_clip();
        let mut moved_inside = 0;
        for frame in 0..clip.motion.frame_count() {
            let same = clip.motion.frame(frame) == baked.motion.frame(frame);
            if (20..60).contains(&frame) {
                moved_inside += usize::from(!same);
            } else {
                assert!(same, "frame {frame} is outside the range");
            }
        }
        assert!(moved_inside >= 38, "{moved_inside}");
        // No step where the range meets the frames outside: reflection keeps its first and
        // last frames where they were.
        for frame in [20, 59] {
            for (a, b) in clip
                .motion
                .frame(frame)
                .iter()
                .zip(baked.motion.frame(frame))
            {
                assert!((a - b).abs() < 1e-3, "frame {frame}: {a} -> {b}");
            }
        }
        assert!(document.undo());
        assert_eq!(document.baked_clip().motion, clip.motion);
    }

    #[test]
    fn the_euler_filter_makes_curves_continuous_and_keeps_every_pose() {
        let axes = [2, 0, 1];
        // A turn about z going past 180 and wrapped by the exporter, then the other angle set.
        let mut frames: Vec<[f32; 3]> = (0..40)
            .map(|i| {
                let z = 150.0 + i as f32 * 2.0;
                [z - 360.0 * ((z + 180.0) / 360.0).floor(), 10.0, -5.0]
            })
            .collect();
        frames[30] = [frames[30][0] + 180.0, 180.0 - 10.0, -5.0 + 180.0];
        let rotation = |angles: &[f32; 3]| {
            quat_from_rotation_channels(&[
                (axes[0], angles[0]),
                (axes[1], angles[1]),
                (axes[2], angles[2]),
            ])
        };
        let before: Vec<glam::Quat> = frames.iter().map(rotation).collect();
        let changed = euler_filter(&mut frames, 3, true);
        assert!(changed > 0);
        for pair in frames.windows(2) {
            for channel in 0..3 {
                assert!(
                    (pair[1][channel] - pair[0][channel]).abs() < 5.0,
                    "{pair:?}"
                );
            }
        }
        for (angles, rotation_before) in frames.iter().zip(&before) {
            let after = rotation(angles);
            assert!(after.dot(*rotation_before).abs() > 1.0 - 1e-6, "{angles:?}");
        }
        // Fewer channels take whole turns only.
        let mut twist = vec![[170.0, 0.0, 0.0], [-175.0, 0.0, 0.0], [-160.0, 0.0, 0.0]];
        assert_eq!(euler_filter(&mut twist, 1, false), 2);
        assert_eq!(twist[1][0], 185.0);
        assert_eq!(twist[2][0], 200.0);
    }

    #[test]
    fn a_channel_choice_filters_only_channels_of_those_kinds() {
        use crate::motion::Channel;
        let (clip, flipped_column) = crate::demo::demo_with_a_flip();
        let skeleton = &clip.skeleton;
        let kind_of = |column: usize| {
            let joint = skeleton
                .ids()
                .filter(|&joint| skeleton.first_channel(joint) <= column)
                .last()
                .expect("a joint");
            skeleton.joint(joint).channels[column - skeleton.first_channel(joint)]
        };
        let frames = 0..clip.motion.frame_count();
        let all_joints: Vec<JointId> = skeleton.ids().collect();
        let smooth = |channels| FilterSettings {
            euler: false,
            smoothing: Some(Smoothing::Gaussian { sigma_frames: 3.0 }),
            channels,
        };
        let single = ChannelChoice::NONE.with(Channel::RotationY, true);
        for choice in [ChannelChoice::ROTATIONS, ChannelChoice::POSITIONS, single] {
            let filtered = filter_clip(&clip, &all_joints, frames.clone(), &smooth(choice));
            assert!(!filtered.changed.is_empty(), "{choice:?}");
            for (column, _) in &filtered.changed {
                assert!(choice.includes(kind_of(*column)), "{choice:?} {column}");
            }
        }
        assert!(
            filter_clip(
                &clip,
                &all_joints,
                frames.clone(),
                &smooth(ChannelChoice::NONE)
            )
            .changed
            .is_empty()
        );
        // The Euler filter on the flipped channel's kind alone takes the jump out in whole
        // turns, touching nothing else.
        let kind = kind_of(flipped_column);
        let euler = FilterSettings {
            euler: true,
            smoothing: None,
            channels: ChannelChoice::NONE.with(kind, true),
        };
        let filtered = filter_clip(&clip, &all_joints, frames.clone(), &euler);
        assert_eq!((filtered.jumps_before, filtered.jumps_after), (1, 0));
        assert_eq!(filtered.changed.len(), 1);
        assert_eq!(filtered.changed[0].0, flipped_column);
        let other = Channel::ALL
            .into_iter()
            .find(|&channel| channel.is_rotation() && channel != kind)
            .expect("another rotation");
        let euler = FilterSettings {
            channels: ChannelChoice::NONE.with(other, true),
            ..euler
        };
        let filtered = filter_clip(&clip, &all_joints, frames, &euler);
        assert!(filtered.changed.is_empty());
        assert_eq!(filtered.jumps_after, 1);
    }
}
