//! The editor's document: a captured clip, never modified, plus an edit layer of keys and
//! joint renames, changed only by [`EditCommand`]s applied in [`Document::apply`], with undo,
//! redo and dirty tracking. It knows nothing of files, Vulkan, egui or winit; saving bakes the
//! layer into a new clip ([`Document::baked_clip`]) for the BVH writer.
//!
//! Keys are per channel, a channel being identified by its column in a motion row
//! (`skeleton.first_channel(joint) + k`); see [`crate::edit::keys`] for how they change the
//! captured motion.
//!
//! Skeleton commands (adding, inserting, deleting and moving joints, offsets, channels, the
//! frame count and frame time) do not modify the captured clip either: they replace it with a
//! new one, built for the new skeleton, whose motion is the old one carried over (a kept
//! joint's channels keep their values, matched by joint and channel kind; a new rotation
//! channel starts at zero and a new position channel at the joint's OFFSET, so nothing moves).
//! Keys move with their channels; the keys of a removed channel go, and come back on undo.
//! The previous clip is kept in the undo step (one copy of the motion per skeleton step).
//! Joint ids change with the skeleton: find joints again by name ([`Document::find_joint`]),
//! and rebuild what depends on the skeleton when [`Document::structure_revision`] changes.
//!
//! Every call that changes a document is written down in its [`Journal`]: replaying the
//! journal on the clip the document started from ([`Document::replay`]) rebuilds it exactly,
//! undo and redo history included (what a recovery copy keeps).
//!
//! Where to read what: the commands and the checks they pass (`commands.rs`); applying
//! them, one function per command, grouped by family (`apply.rs`); the edit layer and the
//! reversible changes commands are made of (`edit_layer.rs`); undo, redo, groups, dirty
//! tracking and the journal (`history.rs`); the layer applied to the capture, frame by frame
//! (`evaluate.rs`) and baked into a new clip (`bake.rs`). Each file's tests sit at its end,
//! sharing a small capture (`fixtures.rs`); the property tests mixing every command are in
//! `properties.rs`.
#![forbid(unsafe_code)]

mod apply;
mod bake;
mod commands;
mod edit_layer;
mod evaluate;
mod history;
mod pins;

use std::collections::BTreeSet;
use std::sync::Arc;

use crate::edit::keys::{ChannelKeys, Falloff, FrameFalloff, Key};
use crate::edit::templates::{self, Template, Timing};
use crate::motion::clip::Clip;
use crate::motion::skeleton::{
    ChannelLayout, JointId, MAX_JOINT_NAME_BYTES, Skeleton, is_writable_name,
};

pub use commands::{EditCommand, EditError, MAX_MOTION_VALUES};
pub(crate) use commands::{check_frame_count, check_frame_time};
use edit_layer::{Change, Layer};
pub use evaluate::RowsInOrder;
use history::Step;
pub use history::{DocumentOrigin, Journal, JournalEntry};
pub use pins::{MAX_BLEND_FRAMES, MAX_PINS, Pin};

/// Gives every document made by this process its own number.
static NEXT_DOCUMENT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// A captured clip, never modified (skeleton commands replace it), with an edit layer of keys
/// and renames on top, its undo history and whether it has been saved.
#[derive(Clone, Debug)]
pub struct Document {
    clip: Arc<Clip>,
    layer: Layer,
    /// The layer as it was at the last [`Document::mark_saved`].
    saved: Layer,
    /// Which captured clip (skeleton, offsets, frames) this is: every change of it gets a new
    /// number and undo gives the old one back.
    clip_version: u64,
    /// `clip_version` at the last [`Document::mark_saved`].
    saved_clip_version: u64,
    /// The last number given to a captured clip.
    last_clip_version: u64,
    /// Counts every change of the captured clip, undo and redo included.
    structure_revision: u64,
    /// Counts the changes of the captured motion's layout (the skeleton's joints and
    /// channels, the frame count), undo and redo included.
    motion_revision: u64,
    undo_steps: Vec<Step>,
    redo_steps: Vec<Step>,
    /// The last number given to an undo step.
    last_step_number: u64,
    /// Open [`Document::begin_group`] calls not yet ended.
    group_depth: usize,
    /// Reverting changes collected while a group is open.
    group_changes: Vec<Change>,
    /// Row buffer reused by [`Document::evaluate_frame`].
    scratch_row: Vec<f32>,
    /// Every change since the document was made.
    journal: Journal,
    /// When each channel's curve last changed.
    curve_revisions: edit_layer::CurveRevisions,
    /// This process's number for the document (a clone keeps it).
    id: u64,
}

impl Document {
    /// A document over `clip` with no edits and the default falloff.
    pub fn new(clip: Clip) -> Document {
        Document::with_falloff(clip, Falloff::default())
    }

    /// A document over `clip` with no edits and the given falloff (not an undo step).
    pub fn with_falloff(clip: Clip, falloff: Falloff) -> Document {
        let layer = Layer {
            falloff,
            ..Layer::default()
        };
        Document {
            clip: Arc::new(clip),
            saved: layer.clone(),
            layer,
            clip_version: 0,
            saved_clip_version: 0,
            last_clip_version: 0,
            structure_revision: 0,
            motion_revision: 0,
            undo_steps: Vec::new(),
            redo_steps: Vec::new(),
            last_step_number: 0,
            group_depth: 0,
            group_changes: Vec::new(),
            scratch_row: Vec::new(),
            journal: Journal {
                origin: DocumentOrigin::Clip,
                initial_falloff: falloff,
                entries: Vec::new(),
            },
            curve_revisions: Default::default(),
            id: NEXT_DOCUMENT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
        }
    }

    /// A new character from `template`, in its rest pose, with `timing`'s frames and the
    /// [`Falloff::Hold`] falloff, so that keys interpolate between each other and hold beyond
    /// the outer ones (plain keyframe animation). Nothing to undo, and clean.
    pub fn new_character(template: Template, timing: Timing) -> Result<Document, EditError> {
        let mut document =
            Document::with_falloff(templates::template_clip(template, timing)?, Falloff::Hold);
        document.journal.origin = DocumentOrigin::Template { template, timing };
        Ok(document)
    }

    /// A number for this document, unique in this process (a clone keeps it).
    pub fn id(&self) -> u64 {
        self.id
    }

    /// The captured motion without the edit layer: the clip as loaded, or, after skeleton
    /// commands, the clip they made for the new skeleton.
    pub fn captured(&self) -> &Clip {
        &self.clip
    }

    /// The document's skeleton: the loaded one until a skeleton command replaces it. Its names
    /// are the clip's (as of the last skeleton command, which takes the renames in); see
    /// [`Document::joint_name`] for renames since.
    pub fn skeleton(&self) -> &Skeleton {
        &self.clip.skeleton
    }

    /// A number that changes whenever [`Document::captured`] changes: the skeleton, an offset,
    /// the channels, the frame count or the frame time, by a command, undo or redo. It never
    /// goes back to an earlier value: when it differs from the last one seen, joint ids and
    /// channel columns may mean something else, and what was built for the skeleton (forward
    /// kinematics, bounds, selections by id) must be built again. Renames and keys do not
    /// change it.
    pub fn structure_revision(&self) -> u64 {
        self.structure_revision
    }

    /// A number that changes whenever the captured motion's layout may have changed: the
    /// joints, their channels or the frame count (not an OFFSET or the frame time, which
    /// [`Document::structure_revision`] also counts). Joint ids and channel columns keep their
    /// meaning while it stays the same; it never goes back to an earlier value.
    pub fn motion_revision(&self) -> u64 {
        self.motion_revision
    }

    /// A number that changes whenever a channel's values with the edit layer applied may have
    /// changed (its keys, the falloff, the captured clip), by a command, undo or redo, and
    /// never goes back: what a view of the curves compares to redo only what changed. It is
    /// the document's own (another document may give the same number).
    pub fn curve_revision(&self, channel: usize) -> u64 {
        self.curve_revisions.of(channel)
    }

    /// A number that changes with every change to the document (keys, pins, names, the
    /// captured clip), by a command, undo or redo, and never goes back: what is worked out
    /// from the document as shown compares it to know when to work it out again.
    pub fn revision(&self) -> u64 {
        self.curve_revisions.last()
    }

    /// The joint (not End Site) with this document name.
    pub fn find_joint(&self, name: &str) -> Option<JointId> {
        self.clip
            .skeleton
            .ids()
            .filter(|&joint| !self.clip.skeleton.joint(joint).is_end_site)
            .find(|&joint| self.joint_name(joint) == Some(name))
    }

    /// The End Site at the tip of a joint, if it has one.
    pub fn end_site_of(&self, joint: JointId) -> Option<JointId> {
        if joint.index() >= self.clip.skeleton.joints().len() {
            return None;
        }
        self.clip
            .skeleton
            .children(joint)
            .find(|&child| self.clip.skeleton.joint(child).is_end_site)
    }

    /// A joint's place among its siblings (the children of its parent that are not End Sites,
    /// or the roots) and how many there are, itself included: what [`EditCommand::MoveJoint`]
    /// counts in. `None` for End Sites and past the skeleton.
    pub fn sibling_place(&self, joint: JointId) -> Option<(usize, usize)> {
        let skeleton = &self.clip.skeleton;
        let parent = skeleton.joints().get(joint.index())?.parent;
        if skeleton.joint(joint).is_end_site {
            return None;
        }
        let siblings: Vec<JointId> = match parent {
            Some(parent) => skeleton
                .children(parent)
                .filter(|&child| !skeleton.joint(child).is_end_site)
                .collect(),
            None => skeleton.roots().collect(),
        };
        let place = siblings.iter().position(|&sibling| sibling == joint)?;
        Some((place, siblings.len()))
    }

    /// The joint's channels as a [`ChannelLayout`], when they are one (a captured joint may
    /// have others, such as a single rotation); `None` for End Sites and past the skeleton.
    pub fn channel_layout(&self, joint: JointId) -> Option<ChannelLayout> {
        let loaded = self.clip.skeleton.joints().get(joint.index())?;
        ChannelLayout::of_channels(&loaded.channels)
    }

    /// `stem` if no joint has that name, otherwise `stem` with the first number from 2 on
    /// that makes it free (`Joint2`, `Joint3`...): a default name for a new joint. A stem a
    /// BVH file cannot hold becomes `Joint`.
    pub fn free_joint_name(&self, stem: &str) -> String {
        // Room for the number a taken name gets.
        let stem = if is_writable_name(stem) && stem.len() + 20 <= MAX_JOINT_NAME_BYTES {
            stem
        } else {
            "Joint"
        };
        let taken = |name: &str| {
            self.clip
                .skeleton
                .ids()
                .any(|joint| self.joint_name(joint) == Some(name))
        };
        if !taken(stem) {
            return stem.to_owned();
        }
        (2u64..)
            .map(|number| format!("{stem}{number}"))
            .find(|name| !taken(name))
            .unwrap_or_else(|| stem.to_owned())
    }

    /// Frames in the clip.
    pub fn frame_count(&self) -> usize {
        self.clip.motion.frame_count()
    }

    /// Channels in one frame row.
    pub fn channel_count(&self) -> usize {
        self.clip.motion.channel_count()
    }

    /// How keys' changes fade out beyond the outer keys: a time, frames or hold.
    pub fn falloff(&self) -> Falloff {
        self.layer.falloff
    }

    /// The falloff in the captured clip's frames: a falloff in seconds reaches the frames
    /// that time covers at the clip's frame time now (another after a Frame Time change).
    pub fn falloff_frames(&self) -> FrameFalloff {
        self.layer
            .falloff
            .in_frames(self.clip.motion.frame_time_secs())
    }

    /// The joint's name in the document (renamed or as loaded); `None` past the skeleton.
    pub fn joint_name(&self, joint: JointId) -> Option<&str> {
        let loaded = self.clip.skeleton.joints().get(joint.index())?;
        Some(self.layer.names.get(&joint).unwrap_or(&loaded.name))
    }

    /// The joint's document name, owned (empty past the skeleton).
    pub(super) fn document_name(&self, joint: JointId) -> String {
        self.joint_name(joint).unwrap_or_default().to_owned()
    }

    /// Keys of one channel, in frame order; empty when it has none or does not exist.
    pub fn keys(&self, channel: usize) -> &[Key] {
        self.layer
            .keys
            .get(&channel)
            .map_or(&[], |keys| keys.keys())
    }

    /// The key on a channel and frame, if there is one.
    pub fn key_at(&self, channel: usize, frame: usize) -> Option<&Key> {
        self.layer.keys.get(&channel)?.key_at(frame)
    }

    /// Every channel that has keys, in column order, with its keys.
    pub fn keyed_channels(&self) -> impl Iterator<Item = (usize, &ChannelKeys)> + '_ {
        self.layer
            .keys
            .iter()
            .map(|(&channel, keys)| (channel, keys))
    }

    /// The joint's channels that have keys, in column order; nothing past the skeleton.
    pub fn keys_of_joint(
        &self,
        joint: JointId,
    ) -> impl Iterator<Item = (usize, &ChannelKeys)> + '_ {
        let columns = match self.clip.skeleton.joints().get(joint.index()) {
            Some(loaded) => {
                let first = self.clip.skeleton.first_channel(joint);
                first..first + loaded.channels.len()
            }
            None => 0..0,
        };
        self.layer
            .keys
            .range(columns)
            .map(|(&channel, keys)| (channel, keys))
    }

    /// Every frame with a key on any channel, in order, each once (timeline markers).
    pub fn keyed_frames(&self) -> Vec<usize> {
        let frames: BTreeSet<usize> = self
            .layer
            .keys
            .values()
            .flat_map(|keys| keys.keys().iter().map(|key| key.frame))
            .collect();
        frames.into_iter().collect()
    }

    /// The keyed frames of the channel columns `channels`, at most one in each of `spans`
    /// equal spans of the clip (the first keyed frame there), in order: what a timeline can
    /// show of them however dense the keys are. Costs a search per span a channel has keys
    /// in, not a step per key.
    pub fn keyed_frames_in_spans(
        &self,
        channels: std::ops::Range<usize>,
        spans: usize,
    ) -> Vec<usize> {
        let frame_count = self.frame_count();
        let spans = spans.clamp(1, frame_count.max(1));
        let span_of =
            |frame: usize| (frame as u128 * spans as u128 / frame_count.max(1) as u128) as usize;
        let mut first_in_span: Vec<Option<usize>> = vec![None; spans];
        for (_, keys) in self.layer.keys.range(channels) {
            let keys = keys.keys();
            let mut index = 0;
            while let Some(key) = keys.get(index) {
                let span = span_of(key.frame).min(spans - 1);
                let first = &mut first_in_span[span];
                *first = Some(first.map_or(key.frame, |frame| frame.min(key.frame)));
                let next_span_start =
                    ((span as u128 + 1) * frame_count as u128).div_ceil(spans as u128) as usize;
                index += keys[index..]
                    .partition_point(|key| key.frame < next_span_start)
                    .max(1);
            }
        }
        first_in_span.into_iter().flatten().collect()
    }

    /// Number of keys on all channels.
    pub fn key_count(&self) -> usize {
        self.layer.keys.values().map(ChannelKeys::len).sum()
    }
}

#[cfg(test)]
mod fixtures;
#[cfg(test)]
mod properties;

#[cfg(test)]
mod tests {
    use super::fixtures::*;
    use super::*;
    use crate::edit::keys::Interpolation;

    #[test]
    fn keyed_frames_in_spans_keep_the_first_of_each_span() {
        let mut document = Document::new(captured_clip());
        let keys: Vec<(usize, f32)> = (0..FRAMES).map(|frame| (frame, 1.0)).collect();
        document
            .apply(EditCommand::SetKeys {
                channel: 1,
                keys,
                interpolation: Interpolation::Linear,
            })
            .expect("keys");
        document
            .apply(set_key(3, 7, 2.0, Interpolation::Smooth))
            .expect("a key");
        let all = 0..document.channel_count();
        // As many spans as frames: every keyed frame.
        assert_eq!(
            document.keyed_frames_in_spans(all.clone(), FRAMES),
            document.keyed_frames()
        );
        // Four spans: one frame each, the first keyed one.
        let span = FRAMES.div_ceil(4);
        let four = document.keyed_frames_in_spans(all, 4);
        assert_eq!(four.len(), 4);
        assert_eq!(four[0], 0);
        assert!(four.windows(2).all(|pair| pair[1] >= pair[0] + span - 1));
        // One channel alone.
        assert_eq!(document.keyed_frames_in_spans(3..4, FRAMES), [7]);
        assert!(document.keyed_frames_in_spans(4..5, FRAMES).is_empty());
    }

    #[test]
    fn keyed_frames_and_joint_keys_list_what_is_keyed() {
        let mut document = Document::new(captured_clip());
        document
            .apply(EditCommand::Batch(vec![
                set_key(4, 30, 1.0, Interpolation::Smooth),
                set_key(0, 5, 1.0, Interpolation::Smooth),
                set_key(3, 5, 1.0, Interpolation::Smooth),
                set_key(3, 12, 1.0, Interpolation::Smooth),
            ]))
            .expect("valid keys");
        assert_eq!(document.keyed_frames(), [5, 12, 30]);
        assert_eq!(document.key_count(), 4);
        let spine: Vec<(usize, Vec<usize>)> = document
            .keys_of_joint(SPINE)
            .map(|(channel, keys)| (channel, keys.keys().iter().map(|key| key.frame).collect()))
            .collect();
        assert_eq!(spine, [(3, vec![5, 12]), (4, vec![30])]);
        let hips: Vec<usize> = document
            .keys_of_joint(JointId::ROOT)
            .map(|(channel, _)| channel)
            .collect();
        assert_eq!(hips, [0]);
        assert_eq!(document.keys_of_joint(SPINE_END).count(), 0);
        assert_eq!(document.keys_of_joint(JointId(40)).count(), 0);
        assert!(document.keys(2).is_empty());
        assert!(document.keys(99).is_empty());
    }
}
