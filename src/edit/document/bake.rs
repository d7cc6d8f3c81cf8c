//! Baking: the edit layer applied to every frame and the renames to the skeleton, as a new
//! clip for the BVH writer.

use super::Document;
use crate::edit::keys::KeySampler;
use crate::motion::clip::{Clip, Motion};
use crate::motion::pose::{ForwardKinematics, Pose, PositionChannels};
use crate::motion::skeleton::Skeleton;

impl Document {
    /// The skeleton with the document's names.
    pub fn renamed_skeleton(&self) -> Skeleton {
        if self.layer.names.is_empty() {
            return self.clip.skeleton.clone();
        }
        let mut joints = self.clip.skeleton.joints().to_vec();
        for (joint, name) in &self.layer.names {
            joints[joint.index()].name = name.clone();
        }
        Skeleton::new(joints)
            .expect("renames are checked with the skeleton's own name rule and keep its structure")
    }

    /// A new clip with the edit layer applied to every frame and the joints renamed, ready
    /// for the BVH writer (its frames correspond one to one with the loaded clip's, so a
    /// faithful write uses `FrameOrigin::Same`). Frames no key reaches are copied bit for bit.
    /// Walks the frames in order, each keyed channel walking its keys.
    pub fn baked_clip(&self) -> Clip {
        let skeleton = self.renamed_skeleton();
        let mut motion = self.keyed_motion();
        if !self.layer.pins.is_empty() {
            // Pins on top of the keys, on the frames they reach.
            let mut kinematics =
                ForwardKinematics::new(&self.clip.skeleton, PositionChannels::Replace);
            let mut pose = Pose::default();
            for frame in self.pinned_frames() {
                self.apply_pins(frame, &mut kinematics, &mut pose, motion.frame_mut(frame));
            }
        }
        Clip { skeleton, motion }
    }

    /// The captured motion with the keys applied, without the pins: what a filter smooths.
    pub fn keyed_motion(&self) -> Motion {
        let mut motion = self.clip.motion.clone();
        if !self.layer.keys.is_empty() {
            let captured = self.clip.motion.values();
            let channel_count = self.channel_count();
            let mut samplers: Vec<(usize, KeySampler<'_>)> = self
                .layer
                .keys
                .iter()
                .map(|(&channel, keys)| (channel, keys.sampler(self.falloff_frames())))
                .collect();
            for frame in 0..motion.frame_count() {
                let row = motion.frame_mut(frame);
                for (channel, sampler) in &mut samplers {
                    let channel = *channel;
                    row[channel] =
                        sampler.value_at(frame, |frame| captured[frame * channel_count + channel]);
                }
            }
        }
        motion
    }
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use crate::edit::document::{Document, EditCommand};
    use crate::edit::keys::{Falloff, Interpolation};

    #[test]
    fn baking_applies_the_layer_to_every_frame() {
        let mut document = Document::with_falloff(captured_clip(), Falloff::Frames(6));
        document
            .apply(EditCommand::Batch(vec![
                set_key(0, 4, 40.0, Interpolation::Smooth),
                set_key(0, 30, -4.0, Interpolation::Linear),
                set_key(2, 17, 1.5, Interpolation::Linear),
                set_key(4, 39, 9.0, Interpolation::Smooth),
            ]))
            .expect("valid keys");
        let baked = document.baked_clip();
        assert_eq!(baked.motion.frame_count(), FRAMES);
        assert_eq!(
            baked.motion.frame_time_secs(),
            document.captured().motion.frame_time_secs()
        );
        let mut row = Vec::new();
        for frame in 0..FRAMES {
            document.evaluated_row(frame, &mut row);
            let baked_bits: Vec<u32> = baked
                .motion
                .frame(frame)
                .iter()
                .map(|v| v.to_bits())
                .collect();
            let row_bits: Vec<u32> = row.iter().map(|v| v.to_bits()).collect();
            assert_eq!(baked_bits, row_bits, "frame {frame}");
        }
        assert_eq!(baked.motion.frame(4)[0], 40.0);
    }

    #[test]
    fn baked_frames_beyond_the_falloff_are_bit_identical_to_the_capture() {
        let falloff_frames = 3;
        let mut document = Document::with_falloff(captured_clip(), Falloff::Frames(falloff_frames));
        document
            .apply(EditCommand::Batch(vec![
                set_key(1, 10, 5.0, Interpolation::Smooth),
                set_key(1, 14, 5.0, Interpolation::Smooth),
                set_key(3, 30, -5.0, Interpolation::Smooth),
            ]))
            .expect("valid keys");
        let keyed = document.keyed_frames();
        let baked = document.baked_clip();
        let captured = &document.captured().motion;
        let mut untouched = 0;
        for frame in 0..FRAMES {
            let near_a_key = keyed
                .iter()
                .any(|&key| frame.abs_diff(key) < falloff_frames)
                || (10..=14).contains(&frame);
            if !near_a_key {
                untouched += 1;
                let baked_bits: Vec<u32> = baked
                    .motion
                    .frame(frame)
                    .iter()
                    .map(|v| v.to_bits())
                    .collect();
                let captured_bits: Vec<u32> =
                    captured.frame(frame).iter().map(|v| v.to_bits()).collect();
                assert_eq!(baked_bits, captured_bits, "frame {frame}");
            }
        }
        assert!(untouched > 20);
        // Keys and falloff make no difference to the untouched channels anywhere.
        for frame in 0..FRAMES {
            for channel in [0, 2, 4] {
                assert_eq!(
                    baked.motion.frame(frame)[channel].to_bits(),
                    captured.frame(frame)[channel].to_bits()
                );
            }
        }
        // With no keys at all, baking copies the clip.
        assert_eq!(Document::new(captured_clip()).baked_clip(), captured_clip());
    }
}
