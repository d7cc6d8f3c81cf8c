//! Curve filters for captured channels: the Euler filter (rotation curves made continuous,
//! every pose kept) and zero-phase low-pass smoothing (a Butterworth of order 2 or 4 run
//! forwards then backwards, and a Gaussian), both padded at the clip's ends by reflection so
//! that the ends do not droop. Pure maths over sampled curves: the document turns the results
//! into keys.
#![forbid(unsafe_code)]

use std::ops::Range;

use rayon::prelude::*;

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
    (-pad..=last + pad).map(at).collect()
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
}

/// The new values of the channels of `joints` of `clip` over `frames` (kept to the clip) that
/// `settings` change: `(column, values over the frames)` in column order, channels left as
/// they are not listed. Each joint on its own core.
pub fn filter_clip(
    clip: &Clip,
    joints: &[JointId],
    frames: Range<usize>,
    settings: &FilterSettings,
) -> Vec<(usize, Vec<f32>)> {
    let skeleton = &clip.skeleton;
    let motion = &clip.motion;
    let frames = frames.start.min(motion.frame_count())..frames.end.min(motion.frame_count());
    if frames.is_empty() || (!settings.euler && settings.smoothing.is_none()) {
        return Vec::new();
    }
    let frame_time_secs = motion.frame_time_secs();
    let column_values = |column: usize| -> Vec<f32> {
        frames
            .clone()
            .map(|frame| motion.frame(frame)[column])
            .collect()
    };
    let mut changed: Vec<(usize, Vec<f32>)> = joints
        .par_iter()
        .filter(|joint| joint.index() < skeleton.joints().len())
        .flat_map_iter(|&joint| {
            let mut curves: Vec<(usize, Vec<f32>)> = Vec::new();
            let rotations: Vec<(usize, usize)> = skeleton.rotation_channels(joint).collect();
            if !rotations.is_empty() {
                let mut angles: Vec<[f32; 3]> = frames
                    .clone()
                    .map(|frame| {
                        let row = motion.frame(frame);
                        let mut angles = [0.0f32; 3];
                        for (slot, &(column, _)) in angles.iter_mut().zip(&rotations) {
                            *slot = row[column];
                        }
                        angles
                    })
                    .collect();
                let axes: Vec<usize> = rotations.iter().map(|&(_, axis)| axis).collect();
                let distinct = axes.len() == 3
                    && axes[0] != axes[1]
                    && axes[1] != axes[2]
                    && axes[0] != axes[2];
                euler_filter(&mut angles, rotations.len(), distinct);
                for (slot, &(column, _)) in rotations.iter().enumerate() {
                    curves.push((column, angles.iter().map(|angles| angles[slot]).collect()));
                }
            }
            let first = skeleton.first_channel(joint);
            for (offset, channel) in skeleton.joint(joint).channels.iter().enumerate() {
                if !channel.is_rotation() {
                    curves.push((first + offset, column_values(first + offset)));
                }
            }
            if let Some(smoothing) = settings.smoothing {
                for (_, values) in &mut curves {
                    *values = smoothing.apply(values, frame_time_secs);
                }
            }
            curves
                .into_iter()
                .filter(|(column, values)| {
                    values.iter().zip(frames.clone()).any(|(value, frame)| {
                        value.to_bits() != motion.frame(frame)[*column].to_bits()
                    })
                })
                .collect::<Vec<_>>()
        })
        .collect();
    changed.sort_unstable_by_key(|&(column, _)| column);
    changed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::rotation::quat_from_rotation_channels;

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
}
