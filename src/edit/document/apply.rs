//! Applying commands: [`Document::apply`] checks a command and performs it as changes that
//! note how to revert them, one function per command, grouped by family: keys, renames and
//! the falloff, the skeleton, the clip's timing, and batches.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::Vec3;

use super::commands::{check_frame_count, check_frame_time, check_offset};
use super::edit_layer::BaseState;
use super::{Change, Document, EditCommand, EditError};
use crate::edit::keys::{ChannelKeys, Falloff, Interpolation, Key};
use crate::edit::structure::{self, Tree};
use crate::motion::clip::Clip;
use crate::motion::skeleton::{ChannelLayout, Joint, JointId, RotationOrder};

impl Document {
    /// Changes the document as `command` says, as one undo step (or part of the open group).
    /// A refused command changes nothing; one that changes nothing records no step. Any change
    /// clears the redo steps.
    pub fn apply(&mut self, command: EditCommand) -> Result<(), EditError> {
        let mut reverting = Vec::new();
        self.apply_command(&command, &mut reverting)?;
        self.record(command, reverting);
        Ok(())
    }

    /// Checks and performs one command; on an error nothing is left changed.
    fn apply_command(
        &mut self,
        command: &EditCommand,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        match *command {
            // Keys.
            EditCommand::SetKey {
                channel,
                frame,
                value,
                interpolation,
            } => self.set_key(channel, frame, value, interpolation, reverting),
            EditCommand::MoveKey {
                channel,
                from_frame,
                to_frame,
            } => self.move_key(channel, from_frame, to_frame, reverting),
            EditCommand::SetKeys {
                channel,
                ref keys,
                interpolation,
            } => self.set_keys(channel, keys, interpolation, reverting),
            EditCommand::ReplaceKeys {
                channel,
                ref frames,
                ref keys,
                interpolation,
            } => self.replace_keys(channel, frames.clone(), keys, interpolation, reverting),
            EditCommand::DeleteKey { channel, frame } => self.delete_key(channel, frame, reverting),
            EditCommand::SetKeyInterpolation {
                channel,
                frame,
                interpolation,
            } => self.set_key_interpolation(channel, frame, interpolation, reverting),
            // Renames and the falloff.
            EditCommand::SetFalloff(falloff) => self.set_falloff(falloff, reverting),
            EditCommand::RenameJoint { joint, ref name } => {
                self.rename_joint(joint, name, reverting)
            }
            // The skeleton.
            EditCommand::AddJoint {
                parent,
                ref name,
                offset,
                channels,
            } => self.add_joint(parent, name, offset, channels, reverting),
            EditCommand::InsertJoint { above, ref name } => {
                self.insert_joint(above, name, reverting)
            }
            EditCommand::DeleteJoint { joint } => self.delete_joint(joint, reverting),
            EditCommand::SetOffset { joint, offset } => self.set_offset(joint, offset, reverting),
            EditCommand::SetChannels { joint, channels } => {
                self.set_channels(joint, channels, reverting)
            }
            EditCommand::MoveJoint { joint, to_index } => {
                self.move_joint(joint, to_index, reverting)
            }
            // The clip's timing.
            EditCommand::SetFrameCount(frame_count) => self.set_frame_count(frame_count, reverting),
            EditCommand::SetFrameTime(secs) => self.set_frame_time(secs, reverting),
            // Pins.
            EditCommand::SetPin { index, ref pin } => self.set_pin(index, pin, reverting),
            EditCommand::RemovePin { index } => self.remove_pin(index, reverting),
            EditCommand::BakePins => self.bake_pins(reverting),
            // Batches.
            EditCommand::Batch(ref commands) => self.apply_batch(commands, reverting),
        }
    }
}

/// Key commands: a key's channel and frame are checked, and so is its value.
impl Document {
    /// [`EditCommand::SetKey`].
    fn set_key(
        &mut self,
        channel: usize,
        frame: usize,
        value: f32,
        interpolation: Interpolation,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        self.check_channel(channel)?;
        self.check_frame(frame)?;
        if !value.is_finite() {
            return Err(EditError::NotFinite { channel, frame });
        }
        let key = Key {
            frame,
            value,
            interpolation,
        };
        self.perform(Change::PutKey { channel, key }, reverting);
        Ok(())
    }

    /// [`EditCommand::SetKeys`]: checked whole, then merged with the channel's keys in one
    /// pass (the new key wins on a shared frame), one change reverting it all.
    fn set_keys(
        &mut self,
        channel: usize,
        keys: &[(usize, f32)],
        interpolation: Interpolation,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        self.check_channel(channel)?;
        // Reported in this order: frames strictly increasing, the last one inside the clip,
        // values finite.
        let first_not_finite = keys_in_order(channel, keys)?;
        let Some(&(last_frame, _)) = keys.last() else {
            return Ok(());
        };
        self.check_frame(last_frame)?;
        if let Some(frame) = first_not_finite {
            return Err(EditError::NotFinite { channel, frame });
        }
        let key = |&(frame, value): &(usize, f32)| Key {
            frame,
            value,
            interpolation,
        };
        let old = self
            .layer
            .keys
            .get(&channel)
            .map_or(&[][..], ChannelKeys::keys);
        let merged = if old.is_empty() {
            keys.iter().map(key).collect()
        } else {
            let mut merged = Vec::with_capacity(old.len() + keys.len());
            let mut old_keys = old.iter().peekable();
            for new_key in keys {
                while let Some(key) = old_keys.next_if(|key| key.frame < new_key.0) {
                    merged.push(*key);
                }
                old_keys.next_if(|key| key.frame == new_key.0);
                merged.push(key(new_key));
            }
            merged.extend(old_keys.copied());
            merged
        };
        self.perform(
            Change::ChannelKeys {
                channel,
                keys: Some(ChannelKeys::from_checked(merged)),
            },
            reverting,
        );
        Ok(())
    }

    /// [`EditCommand::ReplaceKeys`]: checked whole, then the channel's keys outside `frames`
    /// and the new ones inside, in one change.
    fn replace_keys(
        &mut self,
        channel: usize,
        frames: std::ops::Range<usize>,
        keys: &[(usize, f32)],
        interpolation: Interpolation,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        self.check_channel(channel)?;
        if frames.start > frames.end {
            return Err(EditError::FramesReversed {
                start: frames.start,
                end: frames.end,
            });
        }
        if let Some(last) = frames.end.checked_sub(1) {
            self.check_frame(last)?;
        }
        // Frames strictly increasing, inside `frames` (the first and the last, then), values
        // finite.
        let first_not_finite = keys_in_order(channel, keys)?;
        for &(frame, _) in keys.first().into_iter().chain(keys.last()) {
            if !frames.contains(&frame) {
                return Err(EditError::KeyOutsideFrames {
                    channel,
                    frame,
                    start: frames.start,
                    end: frames.end,
                });
            }
        }
        if let Some(frame) = first_not_finite {
            return Err(EditError::NotFinite { channel, frame });
        }
        let old = self
            .layer
            .keys
            .get(&channel)
            .map_or(&[][..], ChannelKeys::keys);
        let before = old.partition_point(|key| key.frame < frames.start);
        let after = old.partition_point(|key| key.frame < frames.end);
        let mut merged = Vec::with_capacity(before + keys.len() + old.len() - after);
        merged.extend_from_slice(&old[..before]);
        merged.extend(keys.iter().map(|&(frame, value)| Key {
            frame,
            value,
            interpolation,
        }));
        merged.extend_from_slice(&old[after..]);
        self.perform(
            Change::ChannelKeys {
                channel,
                keys: Some(ChannelKeys::from_checked(merged)),
            },
            reverting,
        );
        Ok(())
    }

    /// [`EditCommand::MoveKey`].
    fn move_key(
        &mut self,
        channel: usize,
        from_frame: usize,
        to_frame: usize,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        let key = *self.existing_key(channel, from_frame)?;
        self.check_frame(to_frame)?;
        if to_frame == from_frame {
            return Ok(());
        }
        if self.key_at(channel, to_frame).is_some() {
            return Err(EditError::KeyExists {
                channel,
                frame: to_frame,
            });
        }
        self.perform(
            Change::RemoveKey {
                channel,
                frame: from_frame,
            },
            reverting,
        );
        let moved = Key {
            frame: to_frame,
            ..key
        };
        self.perform(
            Change::PutKey {
                channel,
                key: moved,
            },
            reverting,
        );
        Ok(())
    }

    /// [`EditCommand::DeleteKey`].
    fn delete_key(
        &mut self,
        channel: usize,
        frame: usize,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        self.existing_key(channel, frame)?;
        self.perform(Change::RemoveKey { channel, frame }, reverting);
        Ok(())
    }

    /// [`EditCommand::SetKeyInterpolation`].
    fn set_key_interpolation(
        &mut self,
        channel: usize,
        frame: usize,
        interpolation: Interpolation,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        let key = *self.existing_key(channel, frame)?;
        let key = Key {
            interpolation,
            ..key
        };
        self.perform(Change::PutKey { channel, key }, reverting);
        Ok(())
    }
}

/// Renames and the falloff: the edit layer's other parts, which leave the captured clip alone.
impl Document {
    /// [`EditCommand::SetFalloff`]: a time must be finite, from 0 to
    /// [`crate::edit::keys::MAX_FALLOFF_SECS`].
    fn set_falloff(
        &mut self,
        falloff: Falloff,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        if let Falloff::Seconds(secs) = falloff
            && !falloff.is_valid()
        {
            return Err(EditError::BadFalloff {
                secs: secs.to_string(),
            });
        }
        self.perform(Change::Falloff(falloff), reverting);
        Ok(())
    }

    /// [`EditCommand::RenameJoint`]: going back to the captured name removes the rename.
    fn rename_joint(
        &mut self,
        joint: JointId,
        name: &str,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        let loaded_name = self.check_new_name(joint, name)?;
        let name = (name != loaded_name).then(|| name.to_owned());
        self.perform(Change::Name { joint, name }, reverting);
        Ok(())
    }
}

/// Skeleton commands: each changes the skeleton as a [`Tree`] and replaces the captured clip
/// by one made for the new skeleton, the motion and keys carried over (an offset alone is
/// changed in place).
impl Document {
    /// [`EditCommand::AddJoint`].
    fn add_joint(
        &mut self,
        parent: JointId,
        name: &str,
        offset: Vec3,
        channels: ChannelLayout,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        self.movable_joint(parent)?;
        self.check_free_name(name, None)?;
        check_offset(name, offset)?;
        let mut tree = self.tree();
        let joint = Joint {
            name: name.to_owned(),
            parent: None,
            offset,
            channels: channels.channels(),
            is_end_site: false,
        };
        tree.add_child(parent.index(), joint);
        self.restructure(tree, reverting);
        Ok(())
    }

    /// [`EditCommand::InsertJoint`].
    fn insert_joint(
        &mut self,
        above: JointId,
        name: &str,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        let below = self.movable_joint(above)?;
        self.check_free_name(name, None)?;
        let order = RotationOrder::of_channels(&below.channels).unwrap_or_default();
        // Along the axes of its position channels, which replace the offset, `above`
        // keeps its offset; the rest moves up to the new joint.
        let mut kept = [false; 3];
        for channel in below
            .channels
            .iter()
            .filter(|channel| !channel.is_rotation())
        {
            kept[channel.axis()] = true;
        }
        let mut taken = below.offset;
        let mut left = Vec3::ZERO;
        for axis in (0..3).filter(|&axis| kept[axis]) {
            taken[axis] = 0.0;
            left[axis] = below.offset[axis];
        }
        let mut tree = self.tree();
        tree.joint_mut(above.index()).offset = left;
        let joint = Joint {
            name: name.to_owned(),
            parent: None,
            offset: taken,
            channels: order.channels().to_vec(),
            is_end_site: false,
        };
        tree.insert_above(above.index(), joint);
        self.restructure(tree, reverting);
        Ok(())
    }

    /// [`EditCommand::DeleteJoint`].
    fn delete_joint(
        &mut self,
        joint: JointId,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        let loaded = self.movable_joint(joint)?;
        // Its children's offsets gain its offset, which must stay finite.
        let (offset, skeleton) = (loaded.offset, &self.clip.skeleton);
        if skeleton
            .children(joint)
            .any(|child| !(skeleton.joint(child).offset + offset).is_finite())
        {
            return Err(EditError::OffsetNotFinite {
                name: self.document_name(joint),
            });
        }
        let mut tree = self.tree();
        if loaded.parent.is_none() {
            let joint_children = tree.joint_children(joint.index()).len();
            if joint_children != 1 {
                return Err(EditError::RootNotDeletable {
                    name: self.document_name(joint),
                    joint_children,
                });
            }
        }
        tree.remove(joint.index());
        self.restructure(tree, reverting);
        Ok(())
    }

    /// [`EditCommand::SetOffset`]: the same offset, to the bit, changes nothing.
    fn set_offset(
        &mut self,
        joint: JointId,
        offset: Vec3,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        let loaded = self.existing_joint(joint)?;
        check_offset(&self.document_name(joint), offset)?;
        let unchanged = (0..3).all(|axis| offset[axis].to_bits() == loaded.offset[axis].to_bits());
        if !unchanged {
            let version = self.new_clip_version();
            self.perform(
                Change::Offset {
                    joint,
                    offset,
                    version,
                },
                reverting,
            );
        }
        Ok(())
    }

    /// [`EditCommand::SetChannels`].
    fn set_channels(
        &mut self,
        joint: JointId,
        channels: ChannelLayout,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        let loaded = self.movable_joint(joint)?;
        let channels = channels.channels();
        if channels != loaded.channels {
            let mut tree = self.tree();
            tree.joint_mut(joint.index()).channels = channels;
            self.restructure(tree, reverting);
        }
        Ok(())
    }

    /// [`EditCommand::MoveJoint`].
    fn move_joint(
        &mut self,
        joint: JointId,
        to_index: usize,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        self.movable_joint(joint)?;
        let tree = self.tree();
        let siblings = tree.joint_siblings(joint.index());
        if to_index >= siblings.len() {
            return Err(EditError::SiblingPlaceOutOfRange {
                index: to_index,
                sibling_count: siblings.len(),
            });
        }
        if siblings[to_index] != joint.index() {
            let mut tree = tree;
            tree.move_among_siblings(joint.index(), to_index);
            self.restructure(tree, reverting);
        }
        Ok(())
    }

    /// The skeleton as a tree to change, with the document's names.
    fn tree(&self) -> Tree {
        Tree::new(&self.clip.skeleton, |joint| self.document_name(joint))
    }

    /// Replaces the captured clip by the one for `tree`, carrying the motion and keys over
    /// and taking the renames in.
    fn restructure(&mut self, tree: Tree, reverting: &mut Vec<Change>) {
        let flattened = tree.flatten();
        let (clip, old_to_new) =
            structure::carry_over(&self.clip, flattened.joints, &flattened.sources);
        let keys = structure::carry_keys(&self.layer.keys, &old_to_new);
        // Each old joint's place in the new skeleton (none for a deleted one): what pins follow,
        // so that of two joints with one name each keeps its own.
        let mut joint_of_old = vec![None; self.clip.skeleton.joints().len()];
        for (new, source) in clip.skeleton.ids().zip(&flattened.sources) {
            if let Some(slot) = source.and_then(|old| joint_of_old.get_mut(old.index())) {
                *slot = Some(new);
            }
        }
        self.replace_clip(clip, keys, BTreeMap::new(), &joint_of_old, reverting);
    }

    /// Replaces the captured clip, keys and names as one change; `joint_of_old` gives each
    /// old joint's id in the new clip's skeleton.
    fn replace_clip(
        &mut self,
        clip: Clip,
        keys: BTreeMap<usize, ChannelKeys>,
        names: BTreeMap<JointId, String>,
        joint_of_old: &[Option<JointId>],
        reverting: &mut Vec<Change>,
    ) {
        let version = self.new_clip_version();
        // Pins follow their joints and keep their frames inside the new clip.
        let pins = self
            .layer
            .pins
            .iter()
            .filter_map(|pin| {
                let joint = joint_of_old.get(pin.joint.index()).copied().flatten()?;
                let frames = pin.frames.start..pin.frames.end.min(clip.motion.frame_count());
                let above = clip.skeleton.ancestors(joint).count();
                (!frames.is_empty() && pin.bones <= above).then(|| super::Pin {
                    joint,
                    frames,
                    ..pin.clone()
                })
            })
            .collect();
        let state = BaseState {
            clip: Arc::new(clip),
            keys,
            names,
            pins,
            version,
        };
        self.perform(Change::Base(Box::new(state)), reverting);
    }
}

/// Commands on the clip's timing: the frame count and the frame time.
impl Document {
    /// [`EditCommand::SetFrameCount`]: keys past a new end go (and come back on undo).
    fn set_frame_count(
        &mut self,
        frame_count: usize,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        check_frame_count(frame_count, self.channel_count())?;
        if frame_count != self.frame_count() {
            let motion = structure::with_frame_count(&self.clip.motion, frame_count);
            let clip = Clip {
                skeleton: self.clip.skeleton.clone(),
                motion,
            };
            let keys = self
                .layer
                .keys
                .iter()
                .filter_map(|(&channel, keys)| {
                    let kept: Vec<Key> = keys
                        .keys()
                        .iter()
                        .copied()
                        .filter(|key| key.frame < frame_count)
                        .collect();
                    let kept = ChannelKeys::new(kept).ok()?;
                    (!kept.is_empty()).then_some((channel, kept))
                })
                .collect();
            let names = self.layer.names.clone();
            // The same skeleton: every joint stays where it is.
            let same_joints: Vec<Option<JointId>> = clip.skeleton.ids().map(Some).collect();
            self.replace_clip(clip, keys, names, &same_joints, reverting);
        }
        Ok(())
    }

    /// [`EditCommand::SetFrameTime`]: the same frame time, to the bit, changes nothing.
    fn set_frame_time(&mut self, secs: f64, reverting: &mut Vec<Change>) -> Result<(), EditError> {
        check_frame_time(secs)?;
        if secs.to_bits() != self.clip.motion.frame_time_secs().to_bits() {
            let version = self.new_clip_version();
            self.perform(Change::FrameTime { secs, version }, reverting);
        }
        Ok(())
    }
}

/// Batches: several commands as one.
impl Document {
    /// [`EditCommand::Batch`]: each command sees the ones before it; when one is refused, the
    /// ones before it are reverted, last first, so that the batch changes nothing.
    fn apply_batch(
        &mut self,
        commands: &[EditCommand],
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        let start = reverting.len();
        // Most commands of a large batch (a clean-up's keys) revert with one change each.
        reverting.reserve(commands.len());
        for command in commands {
            if let Err(error) = self.apply_command(command, reverting) {
                for reverse in reverting.drain(start..).rev() {
                    self.perform_change(reverse);
                }
                return Err(error);
            }
        }
        Ok(())
    }
}

/// Checks that `keys` (new keys for `channel`) are in strictly increasing frames; the first
/// frame whose value is not finite, if any.
fn keys_in_order(channel: usize, keys: &[(usize, f32)]) -> Result<Option<usize>, EditError> {
    let mut previous: Option<usize> = None;
    let mut first_not_finite = None;
    for &(frame, value) in keys {
        if let Some(previous) = previous
            && frame <= previous
        {
            return Err(EditError::KeysNotInOrder {
                channel,
                previous,
                frame,
            });
        }
        if !value.is_finite() {
            first_not_finite = first_not_finite.or(Some(frame));
        }
        previous = Some(frame);
    }
    Ok(first_not_finite)
}

#[cfg(test)]
mod tests {
    use super::super::fixtures::*;
    use crate::edit::document::{Document, EditCommand, EditError};
    use crate::edit::keys::{Falloff, Interpolation, Key, smoothstep};
    use crate::motion::skeleton::JointId;

    #[test]
    fn keys_set_at_once_merge_with_the_channels_keys_in_one_undo_step() {
        let mut document = Document::new(captured_clip());
        for (frame, value) in [(5, 10.0), (20, 30.0)] {
            document
                .apply(set_key(3, frame, value, Interpolation::Smooth))
                .expect("a key");
        }
        let keys = |document: &Document| -> Vec<(usize, f32)> {
            document
                .keys(3)
                .iter()
                .map(|key| (key.frame, key.value))
                .collect()
        };
        document
            .apply(EditCommand::SetKeys {
                channel: 3,
                keys: vec![(2, 1.0), (5, 11.0), (30, 3.0)],
                interpolation: Interpolation::Linear,
            })
            .expect("in order, inside the clip");
        assert_eq!(
            keys(&document),
            [(2, 1.0), (5, 11.0), (20, 30.0), (30, 3.0)],
            "merged, the new key winning on frame 5"
        );
        assert!(document.undo());
        assert_eq!(keys(&document), [(5, 10.0), (20, 30.0)]);
        // Refused whole: out of order, past the end, not finite.
        let refused = |document: &mut Document, keys: Vec<(usize, f32)>| {
            document.apply(EditCommand::SetKeys {
                channel: 3,
                keys,
                interpolation: Interpolation::Smooth,
            })
        };
        assert!(matches!(
            refused(&mut document, vec![(4, 1.0), (4, 2.0)]),
            Err(EditError::KeysNotInOrder {
                previous: 4,
                frame: 4,
                ..
            })
        ));
        assert!(matches!(
            refused(&mut document, vec![(1, 1.0), (FRAMES, 2.0)]),
            Err(EditError::FrameOutOfRange { .. })
        ));
        assert!(matches!(
            refused(&mut document, vec![(1, 1.0), (2, f32::NAN)]),
            Err(EditError::NotFinite { frame: 2, .. })
        ));
        assert_eq!(keys(&document), [(5, 10.0), (20, 30.0)]);
    }

    #[test]
    fn setting_a_key_on_a_keyed_frame_replaces_it() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(0, 5, 1.0, Interpolation::Smooth))
            .expect("valid key");
        document
            .apply(set_key(0, 5, 2.0, Interpolation::Linear))
            .expect("valid key");
        assert_eq!(
            document.keys(0),
            [Key {
                frame: 5,
                value: 2.0,
                interpolation: Interpolation::Linear
            }]
        );
        assert_eq!(document.undo_step_count(), 2);
        assert!(document.undo());
        assert_eq!(document.keys(0)[0].value, 1.0);
    }

    #[test]
    fn moving_a_key_keeps_its_value_and_interpolation_at_the_new_frame() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(3, 5, 12.5, Interpolation::Linear))
            .expect("valid key");
        document
            .apply(EditCommand::MoveKey {
                channel: 3,
                from_frame: 5,
                to_frame: 9,
            })
            .expect("valid move");
        assert_eq!(document.key_at(3, 5), None);
        assert_eq!(
            document.key_at(3, 9),
            Some(&Key {
                frame: 9,
                value: 12.5,
                interpolation: Interpolation::Linear
            })
        );
        assert_eq!(value(&document, 3, 9), 12.5);
        assert_eq!(document.undo_step_count(), 2);
        assert!(document.undo());
        assert_eq!(document.keyed_frames(), [5]);
    }

    #[test]
    fn bad_moves_are_refused_and_change_nothing() {
        let mut document = Document::new(captured_clip());
        document
            .apply(EditCommand::Batch(vec![
                set_key(3, 5, 1.0, Interpolation::Linear),
                set_key(3, 9, 2.0, Interpolation::Linear),
            ]))
            .expect("valid keys");
        document.mark_saved();
        let before = snapshot(&document);
        let move_key = |from_frame, to_frame| EditCommand::MoveKey {
            channel: 3,
            from_frame,
            to_frame,
        };
        assert_eq!(
            document.apply(move_key(5, 9)),
            Err(EditError::KeyExists {
                channel: 3,
                frame: 9
            })
        );
        assert_eq!(
            document.apply(move_key(6, 7)),
            Err(EditError::MissingKey {
                channel: 3,
                frame: 6
            })
        );
        assert_eq!(
            document.apply(move_key(5, FRAMES)),
            Err(EditError::FrameOutOfRange {
                frame: FRAMES,
                frame_count: FRAMES
            })
        );
        assert_eq!(
            document.apply(EditCommand::MoveKey {
                channel: CHANNELS,
                from_frame: 5,
                to_frame: 6
            }),
            Err(EditError::ChannelOutOfRange {
                channel: CHANNELS,
                channel_count: CHANNELS
            })
        );
        // Moving a key onto its own frame is allowed and changes nothing.
        assert_eq!(document.apply(move_key(5, 5)), Ok(()));
        assert_eq!(snapshot(&document), before);
        assert_eq!(document.undo_step_count(), 1);
        assert!(!document.is_dirty());
    }

    #[test]
    fn deleting_a_key_gives_back_the_capture() {
        let mut document = Document::new(captured_clip());
        let untouched = snapshot(&document);
        document
            .apply(set_key(1, 20, -3.0, Interpolation::Smooth))
            .expect("valid key");
        assert_eq!(
            document.apply(EditCommand::DeleteKey {
                channel: 1,
                frame: 21
            }),
            Err(EditError::MissingKey {
                channel: 1,
                frame: 21
            })
        );
        assert_eq!(
            document.apply(EditCommand::DeleteKey {
                channel: 0,
                frame: 20
            }),
            Err(EditError::MissingKey {
                channel: 0,
                frame: 20
            })
        );
        document
            .apply(EditCommand::DeleteKey {
                channel: 1,
                frame: 20,
            })
            .expect("the key exists");
        assert_eq!(snapshot(&document), untouched);
        assert_eq!(document.keyed_channels().count(), 0);
        assert!(!document.is_dirty());
        assert_eq!(document.undo_step_count(), 2);
    }

    #[test]
    fn key_interpolation_can_be_changed_on_existing_keys_only() {
        let mut document = Document::with_falloff(rest_clip(), Falloff::Hold);
        document
            .apply(EditCommand::Batch(vec![
                set_key(0, 0, 0.0, Interpolation::Smooth),
                set_key(0, 10, 10.0, Interpolation::Smooth),
            ]))
            .expect("valid keys");
        assert_close(value(&document, 0, 2), 10.0 * smoothstep(0.2));
        document
            .apply(EditCommand::SetKeyInterpolation {
                channel: 0,
                frame: 0,
                interpolation: Interpolation::Linear,
            })
            .expect("the key exists");
        assert_close(value(&document, 0, 2), 2.0);
        assert_eq!(
            document.apply(EditCommand::SetKeyInterpolation {
                channel: 0,
                frame: 1,
                interpolation: Interpolation::Linear,
            }),
            Err(EditError::MissingKey {
                channel: 0,
                frame: 1
            })
        );
    }

    #[test]
    fn invalid_keys_are_refused_and_change_nothing() {
        let mut document = Document::new(captured_clip());
        let before = snapshot(&document);
        assert_eq!(
            document.apply(set_key(CHANNELS, 0, 1.0, Interpolation::Smooth)),
            Err(EditError::ChannelOutOfRange {
                channel: CHANNELS,
                channel_count: CHANNELS
            })
        );
        assert_eq!(
            document.apply(set_key(0, FRAMES, 1.0, Interpolation::Smooth)),
            Err(EditError::FrameOutOfRange {
                frame: FRAMES,
                frame_count: FRAMES
            })
        );
        assert_eq!(
            document.apply(set_key(0, 1, f32::NAN, Interpolation::Smooth)),
            Err(EditError::NotFinite {
                channel: 0,
                frame: 1
            })
        );
        assert_eq!(
            document.apply(set_key(0, 1, f32::NEG_INFINITY, Interpolation::Smooth)),
            Err(EditError::NotFinite {
                channel: 0,
                frame: 1
            })
        );
        assert_eq!(snapshot(&document), before);
        assert!(!document.can_undo());
        assert!(!document.is_dirty());
    }

    #[test]
    fn renames_live_in_the_document_and_the_baked_skeleton() {
        let mut document = Document::new(captured_clip());
        document
            .apply(EditCommand::RenameJoint {
                joint: SPINE,
                name: "Chest".into(),
            })
            .expect("a good name");
        assert_eq!(document.joint_name(SPINE), Some("Chest"));
        assert_eq!(document.skeleton().joint(SPINE).name, "Spine");
        assert_eq!(document.captured().skeleton.joint(SPINE).name, "Spine");
        let baked = document.baked_clip();
        assert_eq!(baked.skeleton.joint(SPINE).name, "Chest");
        assert!(baked.skeleton.same_structure(document.skeleton()));
        assert_eq!(document.joint_name(JointId(9)), None);
        // Renaming back to the loaded name is the loaded state again.
        document
            .apply(EditCommand::RenameJoint {
                joint: SPINE,
                name: "Spine".into(),
            })
            .expect("its own name");
        assert!(!document.is_dirty());
        assert_eq!(document.renamed_skeleton(), document.captured().skeleton);
    }

    #[test]
    fn bad_joint_names_are_refused() {
        let mut document = Document::new(captured_clip());
        let rename = |joint, name: &str| EditCommand::RenameJoint {
            joint,
            name: name.to_owned(),
        };
        for bad in [
            "",
            "Two\nlines",
            "Carriage\rreturn",
            " Padded",
            "Brace{",
            "Brace}",
        ] {
            assert_eq!(
                document.apply(rename(SPINE, bad)),
                Err(EditError::BadName { name: bad.into() }),
                "{bad:?}"
            );
        }
        assert_eq!(
            document.apply(rename(SPINE, "Hips")),
            Err(EditError::DuplicateName {
                name: "Hips".into()
            })
        );
        assert_eq!(
            document.apply(rename(SPINE_END, "Tip")),
            Err(EditError::EndSiteRename {
                name: "Spine End".into()
            })
        );
        assert_eq!(
            document.apply(rename(JointId(3), "Extra")),
            Err(EditError::JointOutOfRange {
                joint: JointId(3),
                joint_count: 3
            })
        );
        // A renamed joint's new name is taken; its old one is free.
        document
            .apply(rename(JointId::ROOT, "Pelvis"))
            .expect("a free name");
        assert_eq!(
            document.apply(rename(SPINE, "Pelvis")),
            Err(EditError::DuplicateName {
                name: "Pelvis".into()
            })
        );
        document.apply(rename(SPINE, "Hips")).expect("free again");
        // Keeping one's own name is no change.
        document.apply(rename(SPINE, "Hips")).expect("its own name");
        assert_eq!(document.undo_step_count(), 2);
    }

    #[test]
    fn a_failing_batch_changes_nothing() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(0, 3, 1.0, Interpolation::Smooth))
            .expect("valid key");
        let before = snapshot(&document);
        let result = document.apply(EditCommand::Batch(vec![
            set_key(1, 4, 2.0, Interpolation::Smooth),
            EditCommand::MoveKey {
                channel: 0,
                from_frame: 3,
                to_frame: 8,
            },
            EditCommand::SetFalloff(Falloff::Hold),
            EditCommand::RenameJoint {
                joint: SPINE,
                name: "Chest".into(),
            },
            EditCommand::Batch(vec![EditCommand::DeleteKey {
                channel: 2,
                frame: 0,
            }]),
        ]));
        assert_eq!(
            result,
            Err(EditError::MissingKey {
                channel: 2,
                frame: 0
            })
        );
        assert_eq!(snapshot(&document), before);
        assert_eq!(document.undo_step_count(), 1);
    }

    #[test]
    fn a_batch_sees_its_own_earlier_commands_and_is_one_step() {
        let mut document = Document::new(captured_clip());
        let before = snapshot(&document);
        document
            .apply(EditCommand::Batch(vec![
                set_key(2, 10, 1.0, Interpolation::Smooth),
                EditCommand::MoveKey {
                    channel: 2,
                    from_frame: 10,
                    to_frame: 11,
                },
                set_key(3, 11, 2.0, Interpolation::Smooth),
            ]))
            .expect("valid batch");
        assert_eq!(document.keyed_frames(), [11]);
        assert_eq!(document.undo_step_count(), 1);
        assert!(document.undo());
        assert_eq!(snapshot(&document), before);
    }

    #[test]
    fn replacing_keys_takes_those_inside_the_frames_and_refuses_bad_ranges() {
        let mut document = Document::new(captured_clip());
        let keys: Vec<(usize, f32)> = (0..20).map(|frame| (frame, frame as f32)).collect();
        document
            .apply(EditCommand::SetKeys {
                channel: 2,
                keys,
                interpolation: Interpolation::Linear,
            })
            .expect("keys");
        let replace =
            |frames: std::ops::Range<usize>, keys: Vec<(usize, f32)>| EditCommand::ReplaceKeys {
                channel: 2,
                frames,
                keys,
                interpolation: Interpolation::Curve,
            };
        // A range that ends before it starts, as a damaged recovery copy may hold.
        let (start, end) = (10, 5);
        assert_eq!(
            document.apply(replace(start..end, Vec::new())),
            Err(EditError::FramesReversed { start: 10, end: 5 })
        );
        assert_eq!(
            document.apply(replace(5..10, vec![(12, 1.0)])),
            Err(EditError::KeyOutsideFrames {
                channel: 2,
                frame: 12,
                start: 5,
                end: 10
            })
        );
        assert_eq!(document.keys(2).len(), 20);
        document
            .apply(replace(5..10, vec![(5, -1.0), (9, -2.0)]))
            .expect("replaced");
        let frames: Vec<usize> = document.keys(2).iter().map(|key| key.frame).collect();
        assert_eq!(
            frames,
            [0, 1, 2, 3, 4, 5, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
        );
        assert_eq!(
            document.key_at(2, 9).map(|key| key.interpolation),
            Some(Interpolation::Curve)
        );
        assert!(document.undo());
        assert_eq!(document.keys(2).len(), 20);
    }
}
