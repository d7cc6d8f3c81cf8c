//! A skeleton with its motion: frames of channel values at a fixed frame time.

use crate::motion::skeleton::Skeleton;

/// Why channel values do not fit a skeleton.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MotionError {
    /// The value array is not a whole number of frames.
    #[error("{values} values do not make whole frames of {channels} channels")]
    PartialFrame {
        /// Length of the value array.
        values: usize,
        /// Channels in one frame.
        channels: usize,
    },
    /// A value is NaN or infinite.
    #[error("frame {frame} channel {channel} is not a finite number")]
    NotFinite {
        /// Frame of the bad value.
        frame: usize,
        /// Channel of the bad value.
        channel: usize,
    },
    /// The frame time is not a positive finite number of seconds.
    #[error("frame time {0} s is not a positive number")]
    BadFrameTime(f64),
}

/// Frames of channel values: `values[frame * channel_count + channel]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Motion {
    frame_time_secs: f64,
    channel_count: usize,
    values: Vec<f32>,
}

impl Motion {
    /// Wraps a flat value array, checking it holds whole, finite frames.
    pub fn new(
        frame_time_secs: f64,
        channel_count: usize,
        values: Vec<f32>,
    ) -> Result<Motion, MotionError> {
        if !(frame_time_secs.is_finite() && frame_time_secs > 0.0) {
            return Err(MotionError::BadFrameTime(frame_time_secs));
        }
        let partial = if channel_count == 0 {
            !values.is_empty()
        } else {
            !values.len().is_multiple_of(channel_count)
        };
        if partial {
            return Err(MotionError::PartialFrame {
                values: values.len(),
                channels: channel_count,
            });
        }
        if let Some(position) = values.iter().position(|value| !value.is_finite()) {
            return Err(MotionError::NotFinite {
                frame: position / channel_count,
                channel: position % channel_count,
            });
        }
        Ok(Motion {
            frame_time_secs,
            channel_count,
            values,
        })
    }

    /// Seconds between frames.
    pub fn frame_time_secs(&self) -> f64 {
        self.frame_time_secs
    }

    /// Channels in one frame.
    pub fn channel_count(&self) -> usize {
        self.channel_count
    }

    /// Number of frames. A skeleton without channels has frames only in name, so this is 0.
    pub fn frame_count(&self) -> usize {
        self.values
            .len()
            .checked_div(self.channel_count)
            .unwrap_or(0)
    }

    /// Time covered by the frames: each frame lasts one frame time.
    pub fn duration_secs(&self) -> f64 {
        self.frame_count() as f64 * self.frame_time_secs
    }

    /// One frame's channel values.
    pub fn frame(&self, frame: usize) -> &[f32] {
        let start = frame * self.channel_count;
        &self.values[start..start + self.channel_count]
    }

    /// One frame's channel values, for editing. Values must stay finite.
    pub fn frame_mut(&mut self, frame: usize) -> &mut [f32] {
        let start = frame * self.channel_count;
        &mut self.values[start..start + self.channel_count]
    }

    /// All values, frame after frame.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// Changes the frame time; non-positive or non-finite times are refused.
    pub fn set_frame_time_secs(&mut self, frame_time_secs: f64) -> Result<(), MotionError> {
        if !(frame_time_secs.is_finite() && frame_time_secs > 0.0) {
            return Err(MotionError::BadFrameTime(frame_time_secs));
        }
        self.frame_time_secs = frame_time_secs;
        Ok(())
    }
}

/// A skeleton and its motion: what one BVH file holds.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    /// Joints and channel layout.
    pub skeleton: Skeleton,
    /// Frames of channel values laid out as the skeleton says.
    pub motion: Motion,
}

impl Clip {
    /// Pairs a skeleton with motion of the same channel count.
    pub fn new(skeleton: Skeleton, motion: Motion) -> Result<Clip, MotionError> {
        if skeleton.channel_count() != motion.channel_count() {
            return Err(MotionError::PartialFrame {
                values: motion.channel_count(),
                channels: skeleton.channel_count(),
            });
        }
        Ok(Clip { skeleton, motion })
    }
}

/// The frame rate as people say it: `60 fps` when `frame_time_secs` is 1/60 to within the
/// last decimal it is written with (0.016667 gives 60, not 59.999), else the rate to two
/// decimals at most (`29.97 fps`, `30.3 fps` for 0.033).
pub fn frame_rate_text(frame_time_secs: f64) -> String {
    match frame_rate_number_text(frame_time_secs) {
        Some(number) => format!("{number} fps"),
        None => "no frame rate".to_owned(),
    }
}

/// The number of [`frame_rate_text`] (`60`, `29.97`), or `None` for a frame time that gives
/// no rate (zero, negative, not finite).
pub fn frame_rate_number_text(frame_time_secs: f64) -> Option<String> {
    let frames_per_second = 1.0 / frame_time_secs;
    if !(frames_per_second.is_finite() && frames_per_second > 0.0) {
        return None;
    }
    let whole = frames_per_second.round();
    if whole >= 1.0 {
        // The shortest text that reads back as this value: what a file wrote, or as many
        // decimals as a computed value needs.
        let written = frame_time_secs.to_string();
        let decimals = written
            .split_once('.')
            .map_or(0, |(_, digits)| digits.len());
        let half_last_decimal = 0.5 * 10f64.powi(-(decimals.min(300) as i32));
        let within_rounding =
            (frame_time_secs - 1.0 / whole).abs() <= half_last_decimal * 1.000_001;
        let near = ((frames_per_second - whole) / whole).abs() <= 2e-3;
        if within_rounding && near {
            return Some(format!("{whole:.0}"));
        }
    }
    let text = format!("{frames_per_second:.2}");
    Some(text.trim_end_matches('0').trim_end_matches('.').to_owned())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_must_fill_whole_frames() {
        assert!(Motion::new(0.1, 3, vec![0.0; 7]).is_err());
        let motion = Motion::new(0.1, 3, vec![0.0; 6]).expect("two frames");
        assert_eq!(motion.frame_count(), 2);
        assert!((motion.duration_secs() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn non_finite_values_and_frame_times_are_refused() {
        assert!(matches!(
            Motion::new(0.1, 2, vec![0.0, f32::NAN]),
            Err(MotionError::NotFinite {
                frame: 0,
                channel: 1
            })
        ));
        assert!(Motion::new(0.0, 1, vec![]).is_err());
        assert!(Motion::new(f64::INFINITY, 1, vec![]).is_err());
    }

    #[test]
    fn a_frame_time_written_to_six_decimals_reads_as_a_whole_rate() {
        assert_eq!(frame_rate_text(0.016667), "60 fps");
        assert_eq!(frame_rate_text(1.0 / 60.0), "60 fps");
        assert_eq!(frame_rate_text(0.033333), "30 fps");
        assert_eq!(frame_rate_text(0.0333333333), "30 fps");
        assert_eq!(frame_rate_text(0.008333), "120 fps");
        assert_eq!(frame_rate_text(0.04), "25 fps");
        assert_eq!(frame_rate_text(1.0 / 29.97), "29.97 fps");
        assert_eq!(frame_rate_text(0.033367), "29.97 fps");
        assert_eq!(frame_rate_text(0.033), "30.3 fps");
        assert_eq!(frame_rate_text(0.0166), "60.24 fps");
        assert_eq!(frame_rate_text(2.0), "0.5 fps");
        assert_eq!(frame_rate_text(0.0), "no frame rate");
    }
}
