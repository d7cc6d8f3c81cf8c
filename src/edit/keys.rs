//! The edit layer's keys: one channel's sorted key list and how the change a key makes to the
//! captured motion is spread over the frames around it. Pure data and maths over frame
//! indices and channel values; it knows nothing of files, Vulkan, egui or winit.
//!
//! A key holds the channel's target value at its frame. What is interpolated is the key's
//! *delta*, its value minus the captured value at its frame, so that a key nudges the capture
//! around that frame instead of replacing it:
//! - between two keys the delta is blended by the interpolation of the key that starts the
//!   segment (linear, or smoothstep `3t² − 2t³`);
//! - except after a [`Interpolation::Curve`] key: there the segment is a cubic through the two
//!   keys' values themselves, its slopes set by the neighbouring keys, so the capture under it
//!   no longer shows (what "simplify to keys" makes: moving such a key reshapes the move);
//! - before the first and after the last key it fades back to the captured motion with a
//!   smooth weight over the [`Falloff`] (a time, or a number of frames), or is held with
//!   [`Falloff::Hold`]. Sampling takes the falloff in the clip's frames, a [`FrameFalloff`].
//!
//! Frames that no key reaches keep their captured value bit for bit.
#![forbid(unsafe_code)]

/// Seconds over which a key's change fades out when nothing else is chosen: long enough that a
/// key eases in and out rather than snapping (24 frames at 120 fps, 6 at 30).
pub const DEFAULT_FALLOFF_SECS: f64 = 0.2;

/// The longest falloff in seconds a document takes: an hour.
pub const MAX_FALLOFF_SECS: f64 = 3600.0;

/// How the change is blended from a key to the next key of its channel.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// Straight blend: the change moves at a constant rate between the keys.
    Linear,
    /// Smoothstep blend (`3t² − 2t³`): the change eases out of one key and into the next.
    #[default]
    Smooth,
    /// A cubic through this key's value and the next one's (Catmull-Rom slopes from the
    /// neighbouring keys), in place of the capture between them.
    Curve,
}

impl Interpolation {
    /// The share of the way to the next key at fraction `t` (0 to 1) of the segment.
    pub fn shape(self, t: f64) -> f64 {
        match self {
            Interpolation::Linear => t.clamp(0.0, 1.0),
            Interpolation::Smooth => smoothstep(t),
            // A curve segment does not blend a change; as a blend it eases like smoothstep.
            Interpolation::Curve => smoothstep(t),
        }
    }

    /// Every interpolation, in the order menus list them.
    pub const ALL: [Interpolation; 3] = [
        Interpolation::Smooth,
        Interpolation::Linear,
        Interpolation::Curve,
    ];

    /// The word menus and the command line use for it.
    pub fn name(self) -> &'static str {
        match self {
            Interpolation::Smooth => "smooth",
            Interpolation::Linear => "linear",
            Interpolation::Curve => "curve",
        }
    }
}

/// What happens to the change before the first and after the last key of a channel: a
/// document's setting, turned into the clip's frames ([`Falloff::in_frames`]) to sample keys.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Falloff {
    /// The change fades back to the captured motion over this many seconds (finite, 0 to
    /// [`MAX_FALLOFF_SECS`]). The frames it reaches follow the clip's frame time, so a
    /// resampled or retimed clip fades over the same time: 0.2 s is 24 frames at 120 fps and 6
    /// at 30.
    Seconds(f64),
    /// The change fades back to the captured motion: full at the key, none this many frames
    /// away, with a smooth weight in between, whatever the frame time. `Frames(0)` changes
    /// only the key frames.
    Frames(usize),
    /// The first key's change is kept before it and the last key's after it (on a rest-pose
    /// motion this is plain keyframe animation).
    Hold,
}

impl Default for Falloff {
    fn default() -> Falloff {
        Falloff::Seconds(DEFAULT_FALLOFF_SECS)
    }
}

impl Falloff {
    /// The falloff in the frames of a clip `frame_time_secs` apart (a positive frame time): a
    /// time becomes the nearest whole number of frames.
    pub fn in_frames(self, frame_time_secs: f64) -> FrameFalloff {
        match self {
            Falloff::Seconds(secs) => FrameFalloff::Frames(frames_in_secs(secs, frame_time_secs)),
            Falloff::Frames(frames) => FrameFalloff::Frames(frames),
            Falloff::Hold => FrameFalloff::Hold,
        }
    }

    /// Whether a document takes it: a time must be finite, from 0 to [`MAX_FALLOFF_SECS`].
    pub fn is_valid(self) -> bool {
        match self {
            Falloff::Seconds(secs) => (0.0..=MAX_FALLOFF_SECS).contains(&secs),
            Falloff::Frames(_) | Falloff::Hold => true,
        }
    }
}

/// The nearest whole number of frames `frame_time_secs` apart in `secs` (0 for a time or a
/// frame time that is not a positive number), at most `u32::MAX`.
pub fn frames_in_secs(secs: f64, frame_time_secs: f64) -> usize {
    let frames = secs / frame_time_secs;
    if frames > 0.0 {
        frames.round().min(f64::from(u32::MAX)) as usize
    } else {
        0
    }
}

/// A falloff in a clip's frames: what sampling keys uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FrameFalloff {
    /// The change fades out over this many frames (`Frames(0)`: only the key frames change).
    Frames(usize),
    /// The outer keys' changes are held.
    Hold,
}

impl FrameFalloff {
    /// How much of an outer key's change is left `distance_frames` before the first key or
    /// after the last: 1 at the key, falling smoothly to 0 at the falloff distance and beyond.
    pub fn weight(self, distance_frames: usize) -> f64 {
        match self {
            FrameFalloff::Hold => 1.0,
            FrameFalloff::Frames(falloff_frames) => {
                if distance_frames >= falloff_frames {
                    if distance_frames == 0 { 1.0 } else { 0.0 }
                } else {
                    smoothstep(1.0 - distance_frames as f64 / falloff_frames as f64)
                }
            }
        }
    }
}

/// `3t² − 2t³` for `t` clamped to 0..=1: 0 and 1 at the ends, flat at both.
pub fn smoothstep(t: f64) -> f64 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// One key of a channel: the channel's target value at a frame.
#[derive(Clone, Copy, Debug)]
pub struct Key {
    /// The frame the key sits on.
    pub frame: usize,
    /// The channel's value at that frame: degrees for rotations, file units for positions.
    pub value: f32,
    /// How the change blends from this key to the next one.
    pub interpolation: Interpolation,
}

/// Keys compare by the bits of their value, so that `0.0` and `-0.0` are different keys (they
/// are written differently).
impl PartialEq for Key {
    fn eq(&self, other: &Key) -> bool {
        self.frame == other.frame
            && self.value.to_bits() == other.value.to_bits()
            && self.interpolation == other.interpolation
    }
}

impl Eq for Key {}

/// Why a list of keys cannot be a channel's keys.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum KeyListError {
    /// Key frames are not strictly increasing (out of order, or two keys on one frame).
    #[error("key frames must increase: frame {frame} follows frame {previous}")]
    NotIncreasing {
        /// The frame of the key before.
        previous: usize,
        /// The frame of the key that does not come after it.
        frame: usize,
    },
    /// A key's value is NaN or infinite.
    #[error("the key at frame {frame} holds a value that is not a finite number")]
    NotFinite {
        /// The frame of the bad key.
        frame: usize,
    },
}

/// One channel's keys: sorted by frame, at most one per frame, all values finite.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ChannelKeys {
    keys: Vec<Key>,
}

impl ChannelKeys {
    /// Checks that the keys are in strictly increasing frame order with finite values.
    pub fn new(keys: Vec<Key>) -> Result<ChannelKeys, KeyListError> {
        for pair in keys.windows(2) {
            if pair[1].frame <= pair[0].frame {
                return Err(KeyListError::NotIncreasing {
                    previous: pair[0].frame,
                    frame: pair[1].frame,
                });
            }
        }
        if let Some(key) = keys.iter().find(|key| !key.value.is_finite()) {
            return Err(KeyListError::NotFinite { frame: key.frame });
        }
        Ok(ChannelKeys { keys })
    }

    /// Keys already checked to be in strictly increasing frame order with finite values (a
    /// merge of checked lists); checked again in debug builds.
    pub(crate) fn from_checked(keys: Vec<Key>) -> ChannelKeys {
        debug_assert!(
            keys.windows(2).all(|pair| pair[0].frame < pair[1].frame)
                && keys.iter().all(|key| key.value.is_finite())
        );
        ChannelKeys { keys }
    }

    /// The keys, in frame order.
    pub fn keys(&self) -> &[Key] {
        &self.keys
    }

    /// Number of keys.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Whether there are no keys.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// The key on `frame`, if there is one.
    pub fn key_at(&self, frame: usize) -> Option<&Key> {
        self.keys
            .binary_search_by_key(&frame, |key| key.frame)
            .ok()
            .map(|index| &self.keys[index])
    }

    /// Adds `key`, or replaces the key on its frame, returning the replaced key. A value that
    /// is not finite is refused and changes nothing.
    pub fn set(&mut self, key: Key) -> Result<Option<Key>, KeyListError> {
        if !key.value.is_finite() {
            return Err(KeyListError::NotFinite { frame: key.frame });
        }
        // Keys set in frame order (a batch of them) go on the end without a search.
        if self.keys.last().is_none_or(|last| last.frame < key.frame) {
            self.keys.push(key);
            return Ok(None);
        }
        match self.keys.binary_search_by_key(&key.frame, |key| key.frame) {
            Ok(index) => Ok(Some(std::mem::replace(&mut self.keys[index], key))),
            Err(index) => {
                self.keys.insert(index, key);
                Ok(None)
            }
        }
    }

    /// Removes the key on `frame`, returning it.
    pub fn remove(&mut self, frame: usize) -> Option<Key> {
        let index = self
            .keys
            .binary_search_by_key(&frame, |key| key.frame)
            .ok()?;
        Some(self.keys.remove(index))
    }

    /// The channel's value at `frame`: the key's value on a key frame, otherwise the captured
    /// value plus the blended change. `captured(frame)` gives the channel's captured value at
    /// any frame (it is read at `frame` and at key frames). Found by binary search.
    pub fn value_at(
        &self,
        frame: usize,
        falloff: FrameFalloff,
        captured: impl Fn(usize) -> f32,
    ) -> f32 {
        let keys_up_to_frame = self.keys.partition_point(|key| key.frame <= frame);
        sample(&self.keys, frame, keys_up_to_frame, falloff, &captured)
    }

    /// The change to the captured value at `frame` (target minus captured), in channel units.
    pub fn delta_at(
        &self,
        frame: usize,
        falloff: FrameFalloff,
        captured: impl Fn(usize) -> f32,
    ) -> f64 {
        let value = self.value_at(frame, falloff, &captured);
        f64::from(value) - f64::from(captured(frame))
    }

    /// A sampler for frames visited in increasing order (baking): it walks the keys instead of
    /// searching them.
    pub fn sampler(&self, falloff: FrameFalloff) -> KeySampler<'_> {
        KeySampler {
            keys: &self.keys,
            falloff,
            keys_up_to_frame: 0,
            last_frame: None,
        }
    }
}

/// Samples one channel's keys at frames in increasing order, walking from key to key; a frame
/// before the previous one falls back to a binary search.
#[derive(Clone, Debug)]
pub struct KeySampler<'a> {
    keys: &'a [Key],
    falloff: FrameFalloff,
    /// Number of keys on or before the last sampled frame.
    keys_up_to_frame: usize,
    last_frame: Option<usize>,
}

impl KeySampler<'_> {
    /// The channel's value at `frame`, as [`ChannelKeys::value_at`] gives it.
    pub fn value_at(&mut self, frame: usize, captured: impl Fn(usize) -> f32) -> f32 {
        if self.last_frame.is_some_and(|last| frame < last) {
            self.keys_up_to_frame = self.keys.partition_point(|key| key.frame <= frame);
        } else {
            while self
                .keys
                .get(self.keys_up_to_frame)
                .is_some_and(|key| key.frame <= frame)
            {
                self.keys_up_to_frame += 1;
            }
        }
        self.last_frame = Some(frame);
        sample(
            self.keys,
            frame,
            self.keys_up_to_frame,
            self.falloff,
            &captured,
        )
    }
}

/// The value at `frame`, given how many keys lie on or before it.
fn sample(
    keys: &[Key],
    frame: usize,
    keys_up_to_frame: usize,
    falloff: FrameFalloff,
    captured: &impl Fn(usize) -> f32,
) -> f32 {
    let delta_of = |key: &Key| f64::from(key.value) - f64::from(captured(key.frame));
    let delta = match (
        keys.get(keys_up_to_frame.wrapping_sub(1)),
        keys.get(keys_up_to_frame),
    ) {
        (None, None) => 0.0,
        (Some(key), _) if key.frame == frame => return key.value,
        (None, Some(first)) => outer_delta(first, first.frame - frame, falloff, delta_of),
        (Some(last), None) => outer_delta(last, frame - last.frame, falloff, delta_of),
        (Some(start), Some(_)) if start.interpolation == Interpolation::Curve => {
            return curve_value(keys, keys_up_to_frame - 1, frame);
        }
        (Some(start), Some(end)) => {
            let t = (frame - start.frame) as f64 / (end.frame - start.frame) as f64;
            let start_delta = delta_of(start);
            start_delta + (delta_of(end) - start_delta) * start.interpolation.shape(t)
        }
    };
    with_delta(captured(frame), delta)
}

/// The slope (channel units per frame) a curve takes at `keys[index]`: the Catmull-Rom slope
/// between its neighbours, or the slope to its one neighbour at either end.
fn curve_slope(keys: &[Key], index: usize) -> f64 {
    let at = |index: usize| {
        keys.get(index)
            .map(|key| (key.frame as f64, f64::from(key.value)))
    };
    let here = at(index);
    let before = index.checked_sub(1).and_then(at).or(here);
    let after = at(index + 1).or(here);
    match (before, after) {
        (Some((frame_before, value_before)), Some((frame_after, value_after)))
            if frame_after > frame_before =>
        {
            (value_after - value_before) / (frame_after - frame_before)
        }
        _ => 0.0,
    }
}

/// The value at `frame` of the cubic segment from `keys[start]` to `keys[start + 1]` (cubic
/// Hermite through both values with [`curve_slope`]s), kept within the range of `f32`.
pub(crate) fn curve_value(keys: &[Key], start: usize, frame: usize) -> f32 {
    let (Some(first), Some(second)) = (keys.get(start), keys.get(start + 1)) else {
        return keys.get(start).map_or(0.0, |key| key.value);
    };
    let span = (second.frame - first.frame) as f64;
    let t = (frame.saturating_sub(first.frame) as f64 / span).clamp(0.0, 1.0);
    let (t2, t3) = (t * t, t * t * t);
    let value = (2.0 * t3 - 3.0 * t2 + 1.0) * f64::from(first.value)
        + (t3 - 2.0 * t2 + t) * span * curve_slope(keys, start)
        + (-2.0 * t3 + 3.0 * t2) * f64::from(second.value)
        + (t3 - t2) * span * curve_slope(keys, start + 1);
    let largest = f64::from(f32::MAX);
    value.clamp(-largest, largest) as f32
}

/// An outer key's change `distance_frames` away from it, weighted by the falloff.
fn outer_delta(
    key: &Key,
    distance_frames: usize,
    falloff: FrameFalloff,
    delta_of: impl Fn(&Key) -> f64,
) -> f64 {
    let weight = falloff.weight(distance_frames);
    if weight == 0.0 {
        0.0
    } else {
        weight * delta_of(key)
    }
}

/// The captured value changed by `delta`; with no change, the captured value itself (bit for
/// bit, so `-0.0` stays `-0.0`). Kept within the range of `f32`, so the result is finite.
fn with_delta(captured: f32, delta: f64) -> f32 {
    if delta == 0.0 {
        captured
    } else {
        let largest = f64::from(f32::MAX);
        (f64::from(captured) + delta).clamp(-largest, largest) as f32
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn key(frame: usize, value: f32, interpolation: Interpolation) -> Key {
        Key {
            frame,
            value,
            interpolation,
        }
    }

    fn keys(list: &[(usize, f32, Interpolation)]) -> ChannelKeys {
        ChannelKeys::new(
            list.iter()
                .map(|&(frame, value, interpolation)| key(frame, value, interpolation))
                .collect(),
        )
        .expect("sorted keys")
    }

    /// A capture that rises by one unit per frame.
    fn ramp(frame: usize) -> f32 {
        frame as f32
    }

    fn assert_close(actual: f32, expected: f64) {
        assert!(
            (f64::from(actual) - expected).abs() < 1e-4,
            "{actual} != {expected}"
        );
    }

    #[test]
    fn key_lists_must_be_sorted_unique_and_finite() {
        let linear = Interpolation::Linear;
        assert_eq!(
            ChannelKeys::new(vec![key(3, 0.0, linear), key(1, 0.0, linear)]),
            Err(KeyListError::NotIncreasing {
                previous: 3,
                frame: 1
            })
        );
        assert_eq!(
            ChannelKeys::new(vec![key(2, 0.0, linear), key(2, 1.0, linear)]),
            Err(KeyListError::NotIncreasing {
                previous: 2,
                frame: 2
            })
        );
        assert_eq!(
            ChannelKeys::new(vec![key(2, f32::INFINITY, linear)]),
            Err(KeyListError::NotFinite { frame: 2 })
        );
        let mut list = keys(&[(1, 1.0, linear)]);
        assert_eq!(
            list.set(key(4, f32::NAN, linear)),
            Err(KeyListError::NotFinite { frame: 4 })
        );
        assert_eq!(list.len(), 1);
    }

    #[test]
    fn set_keeps_keys_sorted_and_replaces_on_the_same_frame() {
        let smooth = Interpolation::Smooth;
        let mut list = ChannelKeys::default();
        assert_eq!(list.set(key(5, 1.0, smooth)), Ok(None));
        assert_eq!(list.set(key(2, 2.0, smooth)), Ok(None));
        assert_eq!(list.set(key(9, 3.0, smooth)), Ok(None));
        assert_eq!(list.set(key(5, 4.0, smooth)), Ok(Some(key(5, 1.0, smooth))));
        let frames: Vec<usize> = list.keys().iter().map(|key| key.frame).collect();
        assert_eq!(frames, [2, 5, 9]);
        assert_eq!(list.key_at(5).map(|key| key.value), Some(4.0));
        assert_eq!(list.remove(2), Some(key(2, 2.0, smooth)));
        assert_eq!(list.remove(2), None);
        assert_eq!(list.key_at(2), None);
    }

    #[test]
    fn keys_with_zero_and_negative_zero_are_different() {
        let smooth = Interpolation::Smooth;
        assert_ne!(key(1, 0.0, smooth), key(1, -0.0, smooth));
    }

    #[test]
    fn smoothstep_is_flat_at_both_ends_and_half_in_the_middle() {
        assert_eq!(smoothstep(0.0), 0.0);
        assert_eq!(smoothstep(1.0), 1.0);
        assert_eq!(smoothstep(0.5), 0.5);
        assert!((smoothstep(0.25) - 0.15625).abs() < 1e-12);
        assert_eq!(smoothstep(-1.0), 0.0);
        assert_eq!(smoothstep(2.0), 1.0);
        assert_eq!(Interpolation::Linear.shape(0.25), 0.25);
    }

    #[test]
    fn falloff_weight_falls_smoothly_from_one_at_the_key_to_zero_at_the_falloff() {
        let falloff = FrameFalloff::Frames(4);
        assert_eq!(falloff.weight(0), 1.0);
        assert!((falloff.weight(1) - smoothstep(0.75)).abs() < 1e-12);
        assert_eq!(falloff.weight(2), 0.5);
        assert_eq!(falloff.weight(4), 0.0);
        assert_eq!(falloff.weight(100), 0.0);
        assert_eq!(FrameFalloff::Frames(0).weight(0), 1.0);
        assert_eq!(FrameFalloff::Frames(0).weight(1), 0.0);
        assert_eq!(FrameFalloff::Hold.weight(1_000_000), 1.0);
    }

    #[test]
    fn a_falloff_in_seconds_reaches_the_nearest_whole_number_of_frames() {
        let default = Falloff::default();
        assert_eq!(default, Falloff::Seconds(DEFAULT_FALLOFF_SECS));
        assert_eq!(default.in_frames(1.0 / 120.0), FrameFalloff::Frames(24));
        assert_eq!(default.in_frames(1.0 / 30.0), FrameFalloff::Frames(6));
        // A Frame Time as files round it.
        assert_eq!(default.in_frames(0.008333), FrameFalloff::Frames(24));
        assert_eq!(default.in_frames(0.033333), FrameFalloff::Frames(6));
        assert_eq!(
            Falloff::Seconds(0.25).in_frames(0.1),
            FrameFalloff::Frames(3),
            "2.5 frames round up"
        );
        assert_eq!(
            Falloff::Seconds(0.0).in_frames(0.1),
            FrameFalloff::Frames(0)
        );
        // Frames and Hold do not depend on the frame time.
        assert_eq!(Falloff::Frames(12).in_frames(0.5), FrameFalloff::Frames(12));
        assert_eq!(Falloff::Hold.in_frames(0.5), FrameFalloff::Hold);
        // A tiny frame time gives a bounded number, and nonsense gives none.
        assert_eq!(frames_in_secs(MAX_FALLOFF_SECS, 1e-300), u32::MAX as usize);
        assert_eq!(frames_in_secs(f64::NAN, 0.1), 0);
        assert_eq!(frames_in_secs(1.0, 0.0 - 1.0), 0);
        assert!(Falloff::Seconds(MAX_FALLOFF_SECS).is_valid());
        for refused in [-0.1, MAX_FALLOFF_SECS * 2.0, f64::NAN, f64::INFINITY] {
            assert!(!Falloff::Seconds(refused).is_valid(), "{refused}");
        }
    }

    #[test]
    fn curve_keys_replace_the_capture_between_them_with_a_cubic_through_their_values() {
        let curve = Interpolation::Curve;
        // On a line, Catmull-Rom slopes are the line's: the curve is the line, whatever the
        // capture under it does.
        let line = keys(&[(0, 0.0, curve), (10, 20.0, curve), (30, 60.0, curve)]);
        let wild = |frame: usize| ((frame * 7919) % 13) as f32 * 100.0;
        for frame in 0..=30 {
            assert_close(
                line.value_at(frame, FrameFalloff::Hold, wild),
                2.0 * frame as f64,
            );
        }
        // A peak: a cubic through three values, flat at the top, passing through each key.
        let peak = keys(&[(0, 0.0, curve), (10, 10.0, curve), (20, 0.0, curve)]);
        assert_eq!(peak.value_at(10, FrameFalloff::Hold, ramp), 10.0);
        let near_top = peak.value_at(9, FrameFalloff::Hold, ramp);
        assert!(near_top > 9.0 && near_top < 10.0, "{near_top}");
        // The slope at the first key points at the second (1 per frame) and the top's is 0:
        // halfway, the Hermite weights are 1/2, 1/8, 1/2 and -1/8.
        let expected_5 = 0.5 * 0.0 + 0.125 * 10.0 * 1.0 + 0.5 * 10.0 - 0.125 * 10.0 * 0.0;
        assert_close(peak.value_at(5, FrameFalloff::Hold, ramp), expected_5);
        // A curve key followed by a smooth one: the segment after the smooth one blends the
        // change over the capture again.
        let mixed = keys(&[
            (0, 0.0, curve),
            (10, 10.0, Interpolation::Linear),
            (20, 30.0, curve),
        ]);
        assert_close(mixed.value_at(15, FrameFalloff::Hold, ramp), 15.0 + 5.0);
    }

    #[test]
    fn moving_a_curve_key_reshapes_the_move() {
        let curve = Interpolation::Curve;
        let before = keys(&[(0, 0.0, curve), (10, 10.0, curve), (20, 0.0, curve)]);
        let after = keys(&[(0, 0.0, curve), (15, 10.0, curve), (20, 0.0, curve)]);
        let zero = |_| 0.0;
        // The top arrives later: frame 10 is lower, frame 15 is the top.
        assert!(after.value_at(10, FrameFalloff::Hold, zero) < 10.0);
        assert_eq!(after.value_at(15, FrameFalloff::Hold, zero), 10.0);
        assert_eq!(before.value_at(10, FrameFalloff::Hold, zero), 10.0);
    }

    #[test]
    fn a_key_frame_gives_the_key_value_exactly() {
        let list = keys(&[(3, 0.1, Interpolation::Smooth)]);
        // 0.1 - 3 + 3 in f32 arithmetic is not 0.1; the key itself must come back.
        assert_eq!(list.value_at(3, FrameFalloff::Frames(5), ramp), 0.1);
    }

    #[test]
    fn linear_keys_blend_the_change_at_a_constant_rate() {
        // Deltas +10 at frame 10 and +30 at frame 20 over a ramp capture.
        let list = keys(&[
            (10, 20.0, Interpolation::Linear),
            (20, 50.0, Interpolation::Linear),
        ]);
        let falloff = FrameFalloff::Frames(0);
        assert_close(list.value_at(15, falloff, ramp), 15.0 + 20.0);
        assert_close(list.value_at(12, falloff, ramp), 12.0 + 14.0);
        assert_close(list.delta_at(18, falloff, ramp) as f32, 26.0);
    }

    #[test]
    fn smooth_keys_follow_smoothstep_between_them() {
        let list = keys(&[
            (0, 0.0, Interpolation::Smooth),
            (8, 10.0, Interpolation::Smooth),
        ]);
        let captured = |_| 0.0;
        assert_close(list.value_at(2, FrameFalloff::Hold, captured), 1.5625);
        assert_close(list.value_at(4, FrameFalloff::Hold, captured), 5.0);
        assert_close(list.value_at(6, FrameFalloff::Hold, captured), 8.4375);
    }

    #[test]
    fn the_key_that_starts_a_segment_chooses_its_interpolation() {
        let list = keys(&[
            (0, 0.0, Interpolation::Linear),
            (4, 4.0, Interpolation::Smooth),
            (8, 0.0, Interpolation::Linear),
        ]);
        let captured = |_| 0.0;
        assert_close(list.value_at(1, FrameFalloff::Hold, captured), 1.0);
        assert_close(
            list.value_at(5, FrameFalloff::Hold, captured),
            4.0 - 4.0 * 0.15625,
        );
    }

    #[test]
    fn the_change_fades_out_over_the_falloff_on_both_sides() {
        // Delta +8 at frame 10 over a ramp capture.
        let list = keys(&[(10, 18.0, Interpolation::Linear)]);
        let falloff = FrameFalloff::Frames(4);
        assert_close(
            list.value_at(9, falloff, ramp),
            9.0 + 8.0 * smoothstep(0.75),
        );
        assert_close(list.value_at(8, falloff, ramp), 8.0 + 4.0);
        assert_close(list.value_at(12, falloff, ramp), 12.0 + 4.0);
        assert_eq!(list.value_at(6, falloff, ramp), 6.0);
        assert_eq!(list.value_at(14, falloff, ramp), 14.0);
        assert_eq!(list.value_at(0, falloff, ramp), 0.0);
    }

    #[test]
    fn hold_keeps_the_outer_changes_before_and_after_the_keys() {
        let list = keys(&[
            (10, 15.0, Interpolation::Linear),
            (20, 10.0, Interpolation::Linear),
        ]);
        assert_close(list.value_at(0, FrameFalloff::Hold, ramp), 5.0);
        assert_close(list.value_at(30, FrameFalloff::Hold, ramp), 30.0 - 10.0);
    }

    #[test]
    fn untouched_values_keep_their_bits() {
        let list = keys(&[(10, 1.0, Interpolation::Smooth)]);
        let captured = |_| -0.0f32;
        let value = list.value_at(2, FrameFalloff::Frames(3), captured);
        assert_eq!(value.to_bits(), (-0.0f32).to_bits());
        // A key equal to the capture changes nothing either, even inside the falloff.
        let same = keys(&[(10, -0.0, Interpolation::Smooth)]);
        let value = same.value_at(9, FrameFalloff::Frames(3), captured);
        assert_eq!(value.to_bits(), (-0.0f32).to_bits());
    }

    #[test]
    fn results_stay_finite_at_the_edge_of_the_f32_range() {
        let list = keys(&[(1, f32::MAX, Interpolation::Linear)]);
        let captured = |frame| if frame == 1 { -f32::MAX } else { f32::MAX };
        let value = list.value_at(0, FrameFalloff::Hold, captured);
        assert_eq!(value, f32::MAX);
    }

    fn key_list() -> impl Strategy<Value = ChannelKeys> {
        proptest::collection::btree_map(0..60usize, (-100.0f32..100.0, 0..3usize), 0..6).prop_map(
            |map| {
                let list = map
                    .into_iter()
                    .map(|(frame, (value, kind))| Key {
                        frame,
                        value,
                        interpolation: Interpolation::ALL[kind],
                    })
                    .collect();
                ChannelKeys::new(list).expect("a map's keys are sorted and unique")
            },
        )
    }

    fn falloff() -> impl Strategy<Value = FrameFalloff> {
        prop_oneof![
            (0..8usize).prop_map(FrameFalloff::Frames),
            Just(FrameFalloff::Hold)
        ]
    }

    proptest! {
        #[test]
        fn keys_are_hit_exactly_and_far_frames_are_untouched(
            list in key_list(),
            falloff in falloff(),
            capture in proptest::collection::vec(-1000.0f32..1000.0, 70),
        ) {
            let captured = |frame: usize| capture[frame];
            for key in list.keys() {
                prop_assert_eq!(list.value_at(key.frame, falloff, captured).to_bits(),
                    key.value.to_bits());
            }
            if let (FrameFalloff::Frames(reach), Some(first), Some(last)) =
                (falloff, list.keys().first(), list.keys().last())
            {
                for (frame, captured_value) in capture.iter().enumerate() {
                    let unreached = frame + reach <= first.frame || frame >= last.frame + reach;
                    if unreached && frame != first.frame && frame != last.frame {
                        prop_assert_eq!(list.value_at(frame, falloff, captured).to_bits(),
                            captured_value.to_bits());
                    }
                }
            }
        }

        #[test]
        fn walking_the_frames_gives_what_searching_gives(
            list in key_list(),
            falloff in falloff(),
            capture in proptest::collection::vec(-1000.0f32..1000.0, 70),
            revisit in 0..70usize,
        ) {
            let captured = |frame: usize| capture[frame];
            let mut sampler = list.sampler(falloff);
            for frame in 0..70 {
                prop_assert_eq!(sampler.value_at(frame, captured).to_bits(),
                    list.value_at(frame, falloff, captured).to_bits());
            }
            // Going back in time still gives the right value.
            prop_assert_eq!(sampler.value_at(revisit, captured).to_bits(),
                list.value_at(revisit, falloff, captured).to_bits());
        }
    }
}
