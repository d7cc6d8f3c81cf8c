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
            values.len() % channel_count != 0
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
}
