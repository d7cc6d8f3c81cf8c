//! The captured motion with the edit layer applied, one value, row or pose at a time.

use super::Document;
use crate::edit::keys::{Interpolation, KeySampler};
use crate::motion::pose::{ForwardKinematics, Pose};

/// Rows of a document's frames, edit layer applied, for frames asked for mostly in increasing
/// order: each keyed channel walks its keys instead of searching them (an earlier frame costs
/// a search). Made by [`Document::rows_in_order`].
#[derive(Clone, Debug)]
pub struct RowsInOrder<'a> {
    document: &'a Document,
    samplers: Vec<(usize, KeySampler<'a>)>,
}

impl<'a> RowsInOrder<'a> {
    /// `frame`'s values, as [`RowsInOrder::fill`] gives them: the captured row itself when no
    /// channel has keys (nothing copied), else `buffer` filled.
    pub fn row<'b>(&'b mut self, frame: usize, buffer: &'b mut Vec<f32>) -> &'b [f32]
    where
        'a: 'b,
    {
        let motion = &self.document.clip.motion;
        if self.samplers.is_empty() && frame < motion.frame_count() {
            return motion.frame(frame);
        }
        self.fill(frame, buffer);
        buffer
    }

    /// Fills `row` with `frame`'s values, as [`Document::evaluated_row`] gives them.
    pub fn fill(&mut self, frame: usize, row: &mut Vec<f32>) {
        let document = self.document;
        row.clear();
        let Some(last_frame) = document.frame_count().checked_sub(1) else {
            row.resize(document.channel_count(), 0.0);
            return;
        };
        let frame = frame.min(last_frame);
        row.extend_from_slice(document.clip.motion.frame(frame));
        for (channel, sampler) in &mut self.samplers {
            row[*channel] = sampler.value_at(frame, document.captured_column(*channel));
        }
    }
}

impl Document {
    /// The loaded value of a channel at a frame; `None` outside the clip.
    pub fn captured_value(&self, channel: usize, frame: usize) -> Option<f32> {
        if channel >= self.channel_count() || frame >= self.frame_count() {
            return None;
        }
        Some(self.clip.motion.frame(frame)[channel])
    }

    /// A channel's value at a frame with the edit layer applied; `None` outside the clip.
    pub fn value_at(&self, channel: usize, frame: usize) -> Option<f32> {
        let captured = self.captured_value(channel, frame)?;
        Some(match self.layer.keys.get(&channel) {
            Some(keys) => {
                keys.value_at(frame, self.falloff_frames(), self.captured_column(channel))
            }
            None => captured,
        })
    }

    /// How much the edit layer changes a channel at a frame (edited minus loaded value, in
    /// degrees or file units); `None` outside the clip.
    pub fn delta_at(&self, channel: usize, frame: usize) -> Option<f32> {
        let captured = self.captured_value(channel, frame)?;
        let value = self.value_at(channel, frame)?;
        Some((f64::from(value) - f64::from(captured)) as f32)
    }

    /// The frames outside `reach` that must be keyed to what they show (`(frame, value)`, in
    /// frame order) so that keys set inside `reach` on `channel` change nothing beyond it: the
    /// frame on each side when the channel has no keys; with keys, every frame out to the
    /// nearest key on each side, or, past the outermost key, out to the first frame the keys
    /// no longer change (to the clip's end under [`crate::edit::Falloff::Hold`]). A curve
    /// between keys ([`Interpolation::Curve`]) takes its slopes from the keys beside it, so
    /// the frames of every curve segment the new keys would reshape are held too, on past
    /// such keys to one whose curves they no longer reach.
    pub fn holding_keys(&self, channel: usize, reach: std::ops::Range<usize>) -> Vec<(usize, f32)> {
        let frame_count = self.frame_count();
        if channel >= self.channel_count() || reach.start >= reach.end {
            return Vec::new();
        }
        let keys = self.keys(channel);
        let value = |frame: usize| self.value_at(channel, frame).unwrap_or_default();
        let mut held = Vec::new();
        if keys.is_empty() {
            if let Some(before) = reach.start.checked_sub(1) {
                held.push((before, value(before)));
            }
            if reach.end < frame_count {
                held.push((reach.end, value(reach.end)));
            }
            return held;
        }
        let key_index = |frame: usize| keys.binary_search_by_key(&frame, |key| key.frame).ok();
        let unchanged = |frame: usize| {
            self.delta_at(channel, frame)
                .is_some_and(|delta| delta.to_bits() == 0.0f32.to_bits())
        };
        let first_key = keys.first().map_or(0, |key| key.frame);
        let last_key = keys.last().map_or(0, |key| key.frame);
        // A curve segment's shape depends on the keys on either side of it, so past a key
        // whose curve the new keys reshape, the frames are held on to the next key.
        let is_curve = |index: usize| keys[index].interpolation == Interpolation::Curve;
        let mut frame = reach.start;
        while let Some(before) = frame.checked_sub(1) {
            if let Some(index) = key_index(before) {
                // The segment ending at this key is a curve: its shape moves with the key's
                // slope, which the new keys change.
                if index > 0 && is_curve(index - 1) {
                    frame = before;
                    continue;
                }
                break;
            }
            held.push((before, value(before)));
            if before < first_key && unchanged(before) {
                break;
            }
            frame = before;
        }
        held.reverse();
        let mut after = reach.end;
        while after < frame_count {
            if let Some(index) = key_index(after) {
                // A curve leaving this key moves with its slope.
                if is_curve(index) {
                    after += 1;
                    continue;
                }
                break;
            }
            held.push((after, value(after)));
            if after > last_key && unchanged(after) {
                break;
            }
            after += 1;
        }
        held
    }

    /// Fills `row` with a frame's channel values, edit layer applied. Frames past the end give
    /// the last frame; a clip without frames gives zeros. Costs one binary search per keyed
    /// channel and allocates only if `row` must grow.
    pub fn evaluated_row(&self, frame: usize, row: &mut Vec<f32>) {
        row.clear();
        let Some(last_frame) = self.frame_count().checked_sub(1) else {
            row.resize(self.channel_count(), 0.0);
            return;
        };
        let frame = frame.min(last_frame);
        row.extend_from_slice(self.clip.motion.frame(frame));
        for (&channel, keys) in &self.layer.keys {
            row[channel] =
                keys.value_at(frame, self.falloff_frames(), self.captured_column(channel));
        }
    }

    /// Rows of frames visited in increasing order, the keys applied (not the pins), walking
    /// the keys (what baking does, a frame at a time, without a copy of the clip).
    pub fn rows_in_order(&self) -> RowsInOrder<'_> {
        RowsInOrder {
            document: self,
            samplers: self
                .layer
                .keys
                .iter()
                .map(|(&channel, keys)| (channel, keys.sampler(self.falloff_frames())))
                .collect(),
        }
    }

    /// Poses a frame with the edit layer applied, using a row buffer kept in the document.
    /// `kinematics` must have been made for [`Document::skeleton`].
    pub fn evaluate_frame(
        &mut self,
        frame: usize,
        kinematics: &mut ForwardKinematics,
        pose: &mut Pose,
    ) {
        let mut row = std::mem::take(&mut self.scratch_row);
        self.evaluate_frame_with_row(frame, kinematics, pose, &mut row);
        self.scratch_row = row;
    }

    /// [`Document::evaluate_frame`] for a shared document, with the caller's row buffer:
    /// the keys applied, then the pins.
    pub fn evaluate_frame_with_row(
        &self,
        frame: usize,
        kinematics: &mut ForwardKinematics,
        pose: &mut Pose,
        row: &mut Vec<f32>,
    ) {
        self.evaluated_row(frame, row);
        self.apply_pins(
            frame.min(self.frame_count().saturating_sub(1)),
            kinematics,
            pose,
            row,
        );
        kinematics.evaluate_row(row, pose);
    }

    /// Every frame's value of one channel, as loaded (`edited` false) or with the edit layer
    /// applied, into `values` (cleared first); nothing past the last channel.
    pub fn channel_values(&self, channel: usize, edited: bool, values: &mut Vec<f32>) {
        values.clear();
        if channel >= self.channel_count() {
            return;
        }
        let captured = self.captured_column(channel);
        let frames = 0..self.frame_count();
        match self.layer.keys.get(&channel).filter(|_| edited) {
            Some(keys) => {
                let mut sampler = keys.sampler(self.falloff_frames());
                values.extend(frames.map(|frame| sampler.value_at(frame, &captured)));
            }
            None => values.extend(frames.map(&captured)),
        }
    }

    /// The loaded values of one column, by frame (frames are checked before they get here).
    fn captured_column(&self, channel: usize) -> impl Fn(usize) -> f32 + '_ {
        let values = self.clip.motion.values();
        let channel_count = self.channel_count();
        move |frame| values[frame * channel_count + channel]
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use crate::edit::document::{Document, EditCommand, EditError};
    use crate::edit::keys::{
        DEFAULT_FALLOFF_SECS, Falloff, FrameFalloff, Interpolation, smoothstep,
    };
    use crate::motion::pose::{ForwardKinematics, Pose, PositionChannels};

    #[test]
    fn rows_in_order_are_the_evaluated_rows_in_any_order() {
        let mut document = Document::with_falloff(captured_clip(), Falloff::Frames(4));
        document
            .apply(EditCommand::Batch(vec![
                set_key(1, 10, 5.0, Interpolation::Linear),
                set_key(1, 20, -5.0, Interpolation::Smooth),
                set_key(3, 2, 7.5, Interpolation::Smooth),
            ]))
            .expect("valid keys");
        let mut rows = document.rows_in_order();
        let (mut walked, mut searched) = (Vec::new(), Vec::new());
        let bits = |row: &[f32]| row.iter().map(|value| value.to_bits()).collect::<Vec<_>>();
        // Forwards, then back to an earlier frame, then past the end.
        for frame in (0..FRAMES).chain([3, 12, 11, FRAMES + 5]) {
            rows.fill(frame, &mut walked);
            document.evaluated_row(frame, &mut searched);
            assert_eq!(bits(&walked), bits(&searched), "frame {frame}");
        }
        rows.fill(12, &mut walked);
        assert_ne!(walked[1], captured(&document, 1, 12));
        // Borrowed rows are the same rows, keyed or not.
        let unkeyed = Document::new(captured_clip());
        for document in [&document, &unkeyed] {
            let mut rows = document.rows_in_order();
            let mut buffer = Vec::new();
            for frame in (0..FRAMES).chain([4, FRAMES + 2]) {
                document.evaluated_row(frame, &mut searched);
                assert_eq!(bits(rows.row(frame, &mut buffer)), bits(&searched));
            }
        }
    }

    #[test]
    fn channel_values_are_each_frames_value_and_curve_revisions_follow_the_keys() {
        let mut document = Document::new(captured_clip());
        let (untouched, keyed) = (document.curve_revision(0), document.curve_revision(1));
        document
            .apply(set_key(1, 10, 5.0, Interpolation::Curve))
            .expect("a key");
        assert_eq!(document.curve_revision(0), untouched);
        assert_ne!(document.curve_revision(1), keyed);
        let after_key = document.curve_revision(1);
        assert!(document.undo());
        assert_ne!(document.curve_revision(1), after_key);
        assert!(document.redo());
        let mut values = Vec::new();
        for channel in 0..document.channel_count() {
            document.channel_values(channel, true, &mut values);
            let expected: Vec<f32> = (0..FRAMES)
                .map(|frame| document.value_at(channel, frame).expect("inside"))
                .collect();
            assert_eq!(values, expected, "channel {channel}");
            document.channel_values(channel, false, &mut values);
            let loaded: Vec<f32> = (0..FRAMES)
                .map(|frame| captured(&document, channel, frame))
                .collect();
            assert_eq!(values, loaded);
        }
        document.channel_values(document.channel_count(), true, &mut values);
        assert!(values.is_empty());
    }

    #[test]
    fn a_key_gives_its_exact_value_on_its_frame() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(2, 10, 0.3, Interpolation::Smooth))
            .expect("valid key");
        assert_eq!(value(&document, 2, 10), 0.3);
        assert_eq!(document.key_at(2, 10).map(|key| key.value), Some(0.3));
        assert_close(
            document.delta_at(2, 10).expect("inside"),
            0.3 - f64::from(captured(&document, 2, 10)),
        );
        // The loaded clip itself is untouched.
        assert_eq!(captured(&document, 2, 10), 210.1);
    }

    #[test]
    fn linear_keys_blend_the_change_between_them() {
        let mut document = Document::with_falloff(captured_clip(), Falloff::Frames(0));
        let base = |frame: usize| frame as f64 + 100.0 + 0.1;
        document
            .apply(EditCommand::Batch(vec![
                set_key(1, 10, (base(10) + 10.0) as f32, Interpolation::Linear),
                set_key(1, 20, (base(20) + 30.0) as f32, Interpolation::Linear),
            ]))
            .expect("valid keys");
        assert_close(value(&document, 1, 15), base(15) + 20.0);
        assert_close(value(&document, 1, 12), base(12) + 14.0);
        assert_close(document.delta_at(1, 18).expect("inside"), 26.0);
    }

    #[test]
    fn smooth_keys_follow_smoothstep_between_them() {
        let mut document = Document::with_falloff(captured_clip(), Falloff::Frames(0));
        let base = |frame: usize| frame as f64 + 0.1;
        document
            .apply(EditCommand::Batch(vec![
                set_key(0, 0, base(0) as f32, Interpolation::Smooth),
                set_key(0, 8, (base(8) + 16.0) as f32, Interpolation::Smooth),
            ]))
            .expect("valid keys");
        assert_close(value(&document, 0, 2), base(2) + 16.0 * smoothstep(0.25));
        assert_close(value(&document, 0, 4), base(4) + 8.0);
        assert_close(value(&document, 0, 6), base(6) + 16.0 * smoothstep(0.75));
    }

    #[test]
    fn the_falloff_fades_the_change_before_and_after_the_keys() {
        let mut document = Document::with_falloff(captured_clip(), Falloff::Frames(4));
        let base = |frame: usize| frame as f64 + 400.0 + 0.1;
        document
            .apply(set_key(
                4,
                20,
                (base(20) + 8.0) as f32,
                Interpolation::Linear,
            ))
            .expect("valid key");
        assert_close(value(&document, 4, 19), base(19) + 8.0 * smoothstep(0.75));
        assert_close(value(&document, 4, 18), base(18) + 4.0);
        assert_close(value(&document, 4, 22), base(22) + 4.0);
        for frame in [0, 15, 16, 24, 25, 39] {
            assert_eq!(value(&document, 4, frame), captured(&document, 4, frame));
        }
        // A wider falloff reaches further.
        document
            .apply(EditCommand::SetFalloff(Falloff::Frames(8)))
            .expect("valid falloff");
        assert_close(value(&document, 4, 16), base(16) + 4.0);
    }

    /// Asserts that the key's change of +10 on channel 3 at frame 30 fades out over `reach`
    /// frames on both sides, and that frames beyond it keep their captured bits.
    fn assert_fades_over(document: &Document, reach: usize) {
        for frame in 0..document.frame_count() {
            let distance = frame.abs_diff(30);
            let (edited, loaded) = (value(document, 3, frame), captured(document, 3, frame));
            if distance >= reach {
                assert_eq!(edited.to_bits(), loaded.to_bits(), "frame {frame}");
            } else {
                let weight = smoothstep(1.0 - distance as f64 / reach as f64);
                assert_close(edited, f64::from(loaded) + 10.0 * weight);
                assert!(edited > loaded, "frame {frame} is reached");
            }
        }
    }

    #[test]
    fn a_falloff_in_seconds_fades_over_the_frames_its_time_covers_at_the_frame_time_now() {
        // A new document's falloff is 0.2 s: 6 frames at 30 fps, 24 at 120.
        let clip = clip_of(60, |frame, channel| frame as f32 + 100.0 * channel as f32);
        let mut document = Document::new(clip);
        assert_eq!(document.falloff(), Falloff::Seconds(DEFAULT_FALLOFF_SECS));
        let key = (captured(&document, 3, 30) + 10.0, Interpolation::Linear);
        document.apply(set_key(3, 30, key.0, key.1)).expect("a key");
        assert_eq!(document.falloff_frames(), FrameFalloff::Frames(6));
        assert_fades_over(&document, 6);
        // The same frames played four times as fast (a Frame Time edit): the change still
        // fades over 0.2 s, now 24 frames, and undo brings the 6 back.
        document
            .apply(EditCommand::SetFrameTime(1.0 / 120.0))
            .expect("a frame time");
        assert_eq!(document.falloff_frames(), FrameFalloff::Frames(24));
        assert_fades_over(&document, 24);
        assert!(document.undo());
        assert_fades_over(&document, 6);
        // A falloff in frames stays in frames whatever the frame time.
        document
            .apply(EditCommand::SetFalloff(Falloff::Frames(12)))
            .expect("valid falloff");
        document
            .apply(EditCommand::SetFrameTime(1.0 / 120.0))
            .expect("a frame time");
        assert_fades_over(&document, 12);
    }

    #[test]
    fn a_falloff_time_that_is_not_a_time_from_zero_to_an_hour_is_refused() {
        let mut document = Document::new(captured_clip());
        for secs in [-0.5, f64::NAN, f64::INFINITY, 3601.0] {
            let refused = document.apply(EditCommand::SetFalloff(Falloff::Seconds(secs)));
            assert_eq!(
                refused,
                Err(EditError::BadFalloff {
                    secs: secs.to_string()
                })
            );
        }
        assert_eq!(document.falloff(), Falloff::default());
        assert!(!document.can_undo());
        document
            .apply(EditCommand::SetFalloff(Falloff::Seconds(0.0)))
            .expect("no fade is a time");
        assert_eq!(document.falloff_frames(), FrameFalloff::Frames(0));
    }

    #[test]
    fn falloff_zero_changes_only_the_key_frame() {
        let mut document = Document::with_falloff(captured_clip(), Falloff::Frames(0));
        document
            .apply(set_key(3, 20, 1000.0, Interpolation::Smooth))
            .expect("valid key");
        assert_eq!(value(&document, 3, 20), 1000.0);
        for frame in [0, 19, 21, 39] {
            assert_eq!(
                value(&document, 3, frame).to_bits(),
                captured(&document, 3, frame).to_bits()
            );
        }
    }

    #[test]
    fn hold_keeps_the_outer_keys_changes() {
        let mut document = Document::with_falloff(captured_clip(), Falloff::Hold);
        let base = |frame: usize| frame as f64 + 0.1;
        document
            .apply(EditCommand::Batch(vec![
                set_key(0, 10, (base(10) + 5.0) as f32, Interpolation::Linear),
                set_key(0, 20, (base(20) - 7.0) as f32, Interpolation::Linear),
            ]))
            .expect("valid keys");
        assert_close(value(&document, 0, 0), base(0) + 5.0);
        assert_close(value(&document, 0, 9), base(9) + 5.0);
        assert_close(value(&document, 0, 21), base(21) - 7.0);
        assert_close(value(&document, 0, 39), base(39) - 7.0);
    }

    #[test]
    fn keys_on_a_rest_motion_with_hold_are_keyframe_animation() {
        let mut document = Document::with_falloff(rest_clip(), Falloff::Hold);
        document
            .apply(EditCommand::Batch(vec![
                set_key(2, 5, 30.0, Interpolation::Linear),
                set_key(2, 15, 90.0, Interpolation::Smooth),
                set_key(2, 25, -10.0, Interpolation::Linear),
            ]))
            .expect("valid keys");
        let expected = |frame: usize| -> f64 {
            match frame {
                0..=5 => 30.0,
                6..=15 => 30.0 + 60.0 * (frame - 5) as f64 / 10.0,
                16..=25 => 90.0 - 100.0 * smoothstep((frame - 15) as f64 / 10.0),
                _ => -10.0,
            }
        };
        for frame in 0..FRAMES {
            assert_close(value(&document, 2, frame), expected(frame));
        }
        // The other channels stay at rest.
        let mut row = Vec::new();
        document.evaluated_row(12, &mut row);
        assert_eq!(row[..2], [0.0, 0.0]);
        assert_eq!(row[3..], [0.0, 0.0]);
    }

    #[test]
    fn keys_on_several_channels_change_only_their_channels() {
        let mut document = Document::with_falloff(captured_clip(), Falloff::Frames(3));
        document
            .apply(EditCommand::Batch(vec![
                set_key(0, 10, 50.0, Interpolation::Smooth),
                set_key(4, 10, -50.0, Interpolation::Smooth),
                set_key(4, 30, 0.0, Interpolation::Linear),
            ]))
            .expect("valid keys");
        let mut row = Vec::new();
        document.evaluated_row(10, &mut row);
        assert_eq!(row[0], 50.0);
        assert_eq!(row[4], -50.0);
        for (channel, edited) in row.iter().enumerate().take(4).skip(1) {
            assert_eq!(edited.to_bits(), captured(&document, channel, 10).to_bits());
        }
        for frame in 0..FRAMES {
            document.evaluated_row(frame, &mut row);
            for (channel, edited) in row.iter().enumerate() {
                assert_eq!(edited.to_bits(), value(&document, channel, frame).to_bits());
            }
        }
    }

    #[test]
    fn rows_past_the_end_are_the_last_frame_and_outside_values_are_none() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(1, FRAMES - 1, 7.0, Interpolation::Smooth))
            .expect("valid key");
        let mut row = Vec::new();
        document.evaluated_row(FRAMES + 100, &mut row);
        assert_eq!(row.len(), CHANNELS);
        assert_eq!(row[1], 7.0);
        assert_eq!(document.value_at(CHANNELS, 0), None);
        assert_eq!(document.value_at(0, FRAMES), None);
        assert_eq!(document.captured_value(0, FRAMES), None);
        assert_eq!(document.delta_at(CHANNELS, 0), None);
    }

    #[test]
    fn evaluating_a_frame_poses_the_evaluated_row() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(2, 12, 45.0, Interpolation::Smooth))
            .expect("valid key");
        let mut kinematics = ForwardKinematics::new(document.skeleton(), PositionChannels::Replace);
        let mut pose = Pose::default();
        document.evaluate_frame(12, &mut kinematics, &mut pose);
        let mut row = Vec::new();
        document.evaluated_row(12, &mut row);
        let mut expected = Pose::default();
        kinematics.evaluate_row(&row, &mut expected);
        assert_eq!(pose.world_from_joint, expected.world_from_joint);
        let mut unedited = Pose::default();
        kinematics.evaluate_frame(&document.captured().motion, 12, &mut unedited);
        assert_ne!(pose.world_from_joint, unedited.world_from_joint);
    }

    #[test]
    fn a_clip_without_frames_takes_no_keys_and_evaluates_to_zeros() {
        let mut document = Document::new(clip_of(0, |_, _| 1.0));
        assert_eq!(
            document.apply(set_key(0, 0, 1.0, Interpolation::Smooth)),
            Err(EditError::FrameOutOfRange {
                frame: 0,
                frame_count: 0
            })
        );
        let mut row = vec![5.0; 2];
        document.evaluated_row(3, &mut row);
        assert_eq!(row, vec![0.0; CHANNELS]);
        assert_eq!(document.baked_clip(), *document.captured());
    }
}
