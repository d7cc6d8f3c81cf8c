//! The editor's document: a captured clip, never modified, plus an edit layer of keys and
//! joint renames, changed only by [`EditCommand`]s applied in [`Document::apply`], with undo,
//! redo and dirty tracking. It knows nothing of files, Vulkan, egui or winit; saving bakes the
//! layer into a new clip ([`Document::baked_clip`]) for the BVH writer.
//!
//! Keys are per channel, a channel being identified by its column in a motion row
//! (`skeleton.first_channel(joint) + k`); see [`crate::motion::edit`] for how they change the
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
#![forbid(unsafe_code)]

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

use glam::Vec3;

use crate::motion::clip::Clip;
use crate::motion::edit::{ChannelKeys, Falloff, Interpolation, Key, KeySampler};
use crate::motion::pose::{ForwardKinematics, Pose};
use crate::motion::skeleton::{
    ChannelLayout, Joint, JointId, RotationOrder, Skeleton, is_writable_name,
};
use crate::motion::structure::{self, Tree};
use crate::motion::templates::{self, Template, Timing};

/// Most channel values (frames times channels) a [`EditCommand::SetFrameCount`] or a new
/// character may make: 1 GiB of `f32`.
pub const MAX_MOTION_VALUES: usize = 1 << 28;

/// "the clip has frames 0 to N", for error messages.
fn frames_held(frame_count: usize) -> String {
    match frame_count {
        0 => "the clip has no frames".to_owned(),
        count => format!("the clip has frames 0 to {}", count - 1),
    }
}

/// One change to a document, as the interface asks for it.
#[derive(Clone, Debug, PartialEq)]
pub enum EditCommand {
    /// Adds a key, or replaces the key on that channel and frame.
    SetKey {
        /// Column of the channel in a motion row.
        channel: usize,
        /// The key's frame.
        frame: usize,
        /// The channel's target value there: degrees for rotations, file units for positions.
        value: f32,
        /// How the change blends from this key to the next.
        interpolation: Interpolation,
    },
    /// Moves a key to another frame; it keeps its value (the target there) and interpolation.
    MoveKey {
        /// Column of the channel in a motion row.
        channel: usize,
        /// The frame the key is on.
        from_frame: usize,
        /// The frame it goes to; no other key may be there.
        to_frame: usize,
    },
    /// Removes a key.
    DeleteKey {
        /// Column of the channel in a motion row.
        channel: usize,
        /// The key's frame.
        frame: usize,
    },
    /// Changes how the change blends from an existing key to the next.
    SetKeyInterpolation {
        /// Column of the channel in a motion row.
        channel: usize,
        /// The key's frame.
        frame: usize,
        /// The new interpolation.
        interpolation: Interpolation,
    },
    /// Changes how the change fades out before the first and after the last key, for every
    /// channel.
    SetFalloff(Falloff),
    /// Renames a joint in the document (the loaded clip keeps its names until saved).
    RenameJoint {
        /// The joint (End Sites have no name of their own and cannot be renamed).
        joint: JointId,
        /// The new name: one line, not empty, no surrounding spaces or braces, unique.
        name: String,
    },
    /// Adds a joint as the last child of `parent`, with an End Site at its tip (as far again
    /// as `offset`, or straight up when `offset` is zero); `parent` loses its End Site. The
    /// new joint's channels start at rest: rotations at zero, position channels at `offset`
    /// (they replace the OFFSET here and in Blender; three.js adds them, so position channels
    /// read the same everywhere only on joints at their parent's place, such as a root).
    AddJoint {
        /// The parent joint (not an End Site).
        parent: JointId,
        /// The new joint's name: writable ([`is_writable_name`]) and unique.
        name: String,
        /// Its offset from the parent, in file units.
        offset: Vec3,
        /// Its channels.
        channels: ChannelLayout,
    },
    /// Puts a new joint between `above` and its parent (or above a root, as the new root), in
    /// `above`'s place among its siblings. The new joint takes `above`'s offset and `above`
    /// keeps none (along the axes of its own position channels it keeps its offset, which
    /// those channels replace), so no pose moves. The new joint has rotation channels only,
    /// in `above`'s rotation order (ZXY when `above` has not all three), at zero.
    InsertJoint {
        /// The joint that gets the new one as its parent (not an End Site).
        above: JointId,
        /// The new joint's name: writable and unique.
        name: String,
    },
    /// Removes a joint with its channels. Its children take its place among its siblings, in
    /// order, their offsets gaining its offset so the rest pose does not move; a parent left
    /// without joint children gets an End Site (the removed joint's own, when it had one). A
    /// root can be removed only when it has exactly one joint child, which becomes the root.
    DeleteJoint {
        /// The joint (not an End Site).
        joint: JointId,
    },
    /// Changes a joint's or an End Site's OFFSET.
    SetOffset {
        /// The joint or End Site.
        joint: JointId,
        /// The new offset, in file units.
        offset: Vec3,
    },
    /// Gives a joint new channels. Channels it keeps (by kind: a new rotation order keeps
    /// each axis's angles) keep their values and keys; new ones start at rest.
    SetChannels {
        /// The joint (not an End Site).
        joint: JointId,
        /// The new channels.
        channels: ChannelLayout,
    },
    /// Moves a joint to another place among its siblings (the children of its parent that
    /// are not End Sites, or the roots), taking its subtree with it.
    MoveJoint {
        /// The joint (not an End Site).
        joint: JointId,
        /// Its new place: 0 is first, less than [`Document::sibling_place`]'s count.
        to_index: usize,
    },
    /// Changes the number of frames: cuts the clip short (keys past the end go, and come back
    /// on undo) or makes it longer by repeating the last frame.
    SetFrameCount(usize),
    /// Changes the time between frames, in seconds.
    SetFrameTime(f64),
    /// Several commands applied in order as one: all of them, or none if any fails.
    Batch(Vec<EditCommand>),
}

/// Why a command was refused; a refused command changes nothing.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EditError {
    /// The channel is past the end of a motion row.
    #[error("channel {channel} does not exist; a frame has {channel_count} channels")]
    ChannelOutOfRange {
        /// The requested channel.
        channel: usize,
        /// Channels in one frame.
        channel_count: usize,
    },
    /// The frame is past the end of the clip.
    #[error("frame {frame} does not exist; {}", frames_held(*frame_count))]
    FrameOutOfRange {
        /// The requested frame.
        frame: usize,
        /// Frames in the clip.
        frame_count: usize,
    },
    /// A key value is NaN or infinite.
    #[error("the value for channel {channel} at frame {frame} is not a finite number")]
    NotFinite {
        /// The key's channel.
        channel: usize,
        /// The key's frame.
        frame: usize,
    },
    /// A key would move onto a frame that already has one.
    #[error("channel {channel} already has a key at frame {frame}")]
    KeyExists {
        /// The channel.
        channel: usize,
        /// The occupied frame.
        frame: usize,
    },
    /// There is no key where one was named.
    #[error("channel {channel} has no key at frame {frame}")]
    MissingKey {
        /// The channel.
        channel: usize,
        /// The frame without a key.
        frame: usize,
    },
    /// The joint is past the end of the skeleton.
    #[error("joint {} does not exist; the skeleton has {joint_count} joints", .joint.index())]
    JointOutOfRange {
        /// The requested joint.
        joint: JointId,
        /// Joints (End Sites included) in the skeleton.
        joint_count: usize,
    },
    /// End Sites are named after their parent in a BVH file and have no name to change.
    #[error("{name:?} is an End Site, which has no name of its own in a BVH file")]
    EndSiteRename {
        /// The End Site's name.
        name: String,
    },
    /// A name a BVH file cannot hold.
    #[error(
        "joint name {name:?} must be one line, not empty, without surrounding spaces or braces"
    )]
    BadName {
        /// The refused name.
        name: String,
    },
    /// Another joint already has the name.
    #[error("another joint is already named {name:?}")]
    DuplicateName {
        /// The refused name.
        name: String,
    },
    /// End Sites come and go with their joint's children; only their offset can be set.
    #[error(
        "{name:?} is an End Site; End Sites come and go with their joint's children, and only their offset can be changed"
    )]
    EndSite {
        /// The End Site's name.
        name: String,
    },
    /// An offset with a NaN or infinite coordinate, given or made (deleting a joint adds its
    /// offset to its children's).
    #[error("the offset for {name:?} is not three finite numbers")]
    OffsetNotFinite {
        /// The joint's (or new joint's) name.
        name: String,
    },
    /// A root without exactly one joint child, which would have to take its place.
    #[error(
        "the root {name:?} has {joint_children} joint children; only a root with exactly one can be deleted (that child becomes the root)"
    )]
    RootNotDeletable {
        /// The root's name.
        name: String,
        /// Its children that are joints.
        joint_children: usize,
    },
    /// A sibling place past the last.
    #[error(
        "place {index} does not exist; the joint has {sibling_count} siblings, itself included"
    )]
    SiblingPlaceOutOfRange {
        /// The requested place.
        index: usize,
        /// The joint and its siblings.
        sibling_count: usize,
    },
    /// A clip needs a frame.
    #[error("a clip needs at least one frame")]
    NoFrames,
    /// More channel values than the document makes.
    #[error(
        "{frame_count} frames of {channel_count} channels are more than {MAX_MOTION_VALUES} values"
    )]
    TooManyFrames {
        /// The requested frame count.
        frame_count: usize,
        /// Channels in one frame.
        channel_count: usize,
    },
    /// A skeleton without channels holds no frames.
    #[error("the skeleton has no channels, so it holds no frames")]
    NoChannels,
    /// A frame time that is not a positive finite number of seconds.
    #[error("frame time {secs} s is not a positive finite number")]
    BadFrameTime {
        /// The refused frame time in seconds, as Rust prints it (text, so that errors stay
        /// `Eq`).
        secs: String,
    },
}

/// Everything undo and redo act on, and what is saved.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
struct Layer {
    /// Keys of every channel that has any, by channel column.
    keys: BTreeMap<usize, ChannelKeys>,
    falloff: Falloff,
    /// New names of the joints whose name differs from the clip's.
    names: BTreeMap<JointId, String>,
}

/// One elementary change of the layer; performing it gives the change that reverts it.
#[derive(Clone, Debug, PartialEq)]
enum Change {
    /// Adds or replaces a key.
    PutKey { channel: usize, key: Key },
    /// Removes the key on a frame.
    RemoveKey { channel: usize, frame: usize },
    /// Sets the falloff.
    Falloff(Falloff),
    /// Sets a joint's document name; `None` goes back to the clip's name.
    Name {
        joint: JointId,
        name: Option<String>,
    },
    /// Replaces the captured clip, the keys and the names (a skeleton change); performed by
    /// the document, not the layer.
    Base(Box<BaseState>),
    /// Sets one OFFSET of the captured skeleton; performed by the document.
    Offset {
        joint: JointId,
        offset: Vec3,
        version: u64,
    },
    /// Sets the captured clip's frame time; performed by the document.
    FrameTime { secs: f64, version: u64 },
}

/// What a skeleton change replaces.
#[derive(Clone, Debug, PartialEq)]
struct BaseState {
    clip: Arc<Clip>,
    keys: BTreeMap<usize, ChannelKeys>,
    names: BTreeMap<JointId, String>,
    /// Which captured clip this is, for dirty tracking.
    version: u64,
}

impl Layer {
    /// Performs `change`, returning the change that reverts it, or `None` when it changed
    /// nothing.
    fn perform(&mut self, change: Change) -> Option<Change> {
        match change {
            Change::PutKey { channel, key } => {
                let keys = self.keys.entry(channel).or_default();
                let replaced = keys.set(key);
                if keys.is_empty() {
                    self.keys.remove(&channel);
                }
                match replaced {
                    Ok(Some(old)) if old == key => None,
                    Ok(Some(old)) => Some(Change::PutKey { channel, key: old }),
                    Ok(None) => Some(Change::RemoveKey {
                        channel,
                        frame: key.frame,
                    }),
                    // Values are checked before a command gets here; a refused key changed
                    // nothing.
                    Err(_) => None,
                }
            }
            Change::RemoveKey { channel, frame } => {
                let keys = self.keys.get_mut(&channel)?;
                let old = keys.remove(frame);
                if keys.is_empty() {
                    self.keys.remove(&channel);
                }
                old.map(|key| Change::PutKey { channel, key })
            }
            Change::Falloff(falloff) => (falloff != self.falloff)
                .then(|| Change::Falloff(std::mem::replace(&mut self.falloff, falloff))),
            Change::Name { joint, name } => {
                let old = match name {
                    Some(name) => self.names.insert(joint, name.clone()),
                    None => self.names.remove(&joint),
                };
                let unchanged = old.as_ref() == self.names.get(&joint);
                (!unchanged).then_some(Change::Name { joint, name: old })
            }
            // Changes of the captured clip are the document's (`Document::perform_change`).
            Change::Base(_) | Change::Offset { .. } | Change::FrameTime { .. } => None,
        }
    }
}

/// One undo (or redo) step: reverting changes, performed last to first.
#[derive(Clone, Debug, Default)]
struct Step {
    changes: Vec<Change>,
}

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
    undo_steps: Vec<Step>,
    redo_steps: Vec<Step>,
    /// Open [`Document::begin_group`] calls not yet ended.
    group_depth: usize,
    /// Reverting changes collected while a group is open.
    group_changes: Vec<Change>,
    /// Row buffer reused by [`Document::evaluate_frame`].
    scratch_row: Vec<f32>,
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
            undo_steps: Vec::new(),
            redo_steps: Vec::new(),
            group_depth: 0,
            group_changes: Vec::new(),
            scratch_row: Vec::new(),
        }
    }

    /// A new character from `template`, in its rest pose, with `timing`'s frames and the
    /// [`Falloff::Hold`] falloff, so that keys interpolate between each other and hold beyond
    /// the outer ones (plain keyframe animation). Nothing to undo, and clean.
    pub fn new_character(template: Template, timing: Timing) -> Result<Document, EditError> {
        Ok(Document::with_falloff(
            templates::template_clip(template, timing)?,
            Falloff::Hold,
        ))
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
        let stem = if is_writable_name(stem) {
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

    /// How keys' changes fade out beyond the outer keys.
    pub fn falloff(&self) -> Falloff {
        self.layer.falloff
    }

    /// The joint's name in the document (renamed or as loaded); `None` past the skeleton.
    pub fn joint_name(&self, joint: JointId) -> Option<&str> {
        let loaded = self.clip.skeleton.joints().get(joint.index())?;
        Some(self.layer.names.get(&joint).unwrap_or(&loaded.name))
    }

    /// Changes the document as `command` says, as one undo step (or part of the open group).
    /// A refused command changes nothing; one that changes nothing records no step. Any change
    /// clears the redo steps.
    pub fn apply(&mut self, command: EditCommand) -> Result<(), EditError> {
        let mut reverting = Vec::new();
        self.apply_command(&command, &mut reverting)?;
        if reverting.is_empty() {
            return Ok(());
        }
        self.redo_steps.clear();
        if self.group_depth > 0 {
            for change in reverting {
                // A drag records one copy of what it started from, not one per movement: an
                // earlier snapshot right before this one already reverts it.
                let superseded = match (&change, self.group_changes.last()) {
                    (Change::Base(_), Some(Change::Base(_))) => true,
                    (Change::Offset { joint, .. }, Some(Change::Offset { joint: last, .. })) => {
                        joint == last
                    }
                    (Change::FrameTime { .. }, Some(Change::FrameTime { .. })) => true,
                    _ => false,
                };
                if !superseded {
                    self.group_changes.push(change);
                }
            }
        } else {
            self.undo_steps.push(Step { changes: reverting });
        }
        Ok(())
    }

    /// Starts a group: everything applied until the matching [`Document::end_group`] is one
    /// undo step (a whole slider drag). Groups nest; the outermost one makes the step.
    pub fn begin_group(&mut self) {
        self.group_depth += 1;
    }

    /// Ends the innermost open group; ending the outermost records its changes as one undo
    /// step (none when nothing changed). Without an open group it does nothing.
    pub fn end_group(&mut self) {
        match self.group_depth {
            0 => {}
            1 => self.close_groups(),
            _ => self.group_depth -= 1,
        }
    }

    /// Whether a group is open.
    pub fn is_grouping(&self) -> bool {
        self.group_depth > 0
    }

    /// Reverts the last undo step, closing any open group first. False when there is none.
    pub fn undo(&mut self) -> bool {
        self.close_groups();
        let Some(step) = self.undo_steps.pop() else {
            return false;
        };
        let redo = self.replay(step);
        self.redo_steps.push(redo);
        true
    }

    /// Performs the last undone step again, closing any open group first. False when there is
    /// none.
    pub fn redo(&mut self) -> bool {
        self.close_groups();
        let Some(step) = self.redo_steps.pop() else {
            return false;
        };
        let undo = self.replay(step);
        self.undo_steps.push(undo);
        true
    }

    /// Whether [`Document::undo`] would change something (an open group counts).
    pub fn can_undo(&self) -> bool {
        !self.undo_steps.is_empty() || !self.group_changes.is_empty()
    }

    /// Whether [`Document::redo`] would change something.
    pub fn can_redo(&self) -> bool {
        !self.redo_steps.is_empty()
    }

    /// Number of steps [`Document::undo`] can revert (an open group is not counted yet).
    pub fn undo_step_count(&self) -> usize {
        self.undo_steps.len()
    }

    /// Number of steps [`Document::redo`] can perform again.
    pub fn redo_step_count(&self) -> usize {
        self.redo_steps.len()
    }

    /// Whether the keys, falloff, names or skeleton differ from the last
    /// [`Document::mark_saved`] (or from the loaded clip before any save). Undoing back to the
    /// saved state is clean again. A skeleton change is compared by which change made it, not
    /// by content: changing an offset back by hand, rather than by undo, still counts as a
    /// change.
    pub fn is_dirty(&self) -> bool {
        self.layer != self.saved || self.clip_version != self.saved_clip_version
    }

    /// Records the current state as saved.
    pub fn mark_saved(&mut self) {
        self.saved = self.layer.clone();
        self.saved_clip_version = self.clip_version;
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

    /// Number of keys on all channels.
    pub fn key_count(&self) -> usize {
        self.layer.keys.values().map(ChannelKeys::len).sum()
    }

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
            Some(keys) => keys.value_at(frame, self.layer.falloff, self.captured_column(channel)),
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
            row[channel] = keys.value_at(frame, self.layer.falloff, self.captured_column(channel));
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

    /// [`Document::evaluate_frame`] for a shared document, with the caller's row buffer.
    pub fn evaluate_frame_with_row(
        &self,
        frame: usize,
        kinematics: &mut ForwardKinematics,
        pose: &mut Pose,
        row: &mut Vec<f32>,
    ) {
        self.evaluated_row(frame, row);
        kinematics.evaluate_row(row, pose);
    }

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
        let mut motion = self.clip.motion.clone();
        if !self.layer.keys.is_empty() {
            let captured = self.clip.motion.values();
            let channel_count = self.channel_count();
            let mut samplers: Vec<(usize, KeySampler<'_>)> = self
                .layer
                .keys
                .iter()
                .map(|(&channel, keys)| (channel, keys.sampler(self.layer.falloff)))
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
        Clip { skeleton, motion }
    }

    /// The loaded values of one column, by frame (frames are checked before they get here).
    fn captured_column(&self, channel: usize) -> impl Fn(usize) -> f32 + '_ {
        let values = self.clip.motion.values();
        let channel_count = self.channel_count();
        move |frame| values[frame * channel_count + channel]
    }

    /// Records the open group, if any, as one undo step and closes every level of it.
    fn close_groups(&mut self) {
        self.group_depth = 0;
        if !self.group_changes.is_empty() {
            let changes = std::mem::take(&mut self.group_changes);
            self.undo_steps.push(Step { changes });
        }
    }

    /// Performs a step's changes last to first, returning the step that reverts that.
    fn replay(&mut self, step: Step) -> Step {
        let mut reverting = Vec::with_capacity(step.changes.len());
        for change in step.changes.into_iter().rev() {
            if let Some(reverse) = self.perform_change(change) {
                reverting.push(reverse);
            }
        }
        Step { changes: reverting }
    }

    /// Performs `change`, noting how to revert it.
    fn perform(&mut self, change: Change, reverting: &mut Vec<Change>) {
        if let Some(reverse) = self.perform_change(change) {
            reverting.push(reverse);
        }
    }

    /// Performs `change`, returning the change that reverts it, or `None` when it changed
    /// nothing.
    fn perform_change(&mut self, change: Change) -> Option<Change> {
        match change {
            Change::Base(mut state) => {
                std::mem::swap(&mut self.clip, &mut state.clip);
                std::mem::swap(&mut self.layer.keys, &mut state.keys);
                std::mem::swap(&mut self.layer.names, &mut state.names);
                std::mem::swap(&mut self.clip_version, &mut state.version);
                self.structure_revision += 1;
                Some(Change::Base(state))
            }
            Change::Offset {
                joint,
                offset,
                version,
            } => {
                let clip = Arc::make_mut(&mut self.clip);
                let old = clip.skeleton.joint(joint).offset;
                clip.skeleton.set_offset(joint, offset);
                let old_version = std::mem::replace(&mut self.clip_version, version);
                self.structure_revision += 1;
                Some(Change::Offset {
                    joint,
                    offset: old,
                    version: old_version,
                })
            }
            Change::FrameTime { secs, version } => {
                let clip = Arc::make_mut(&mut self.clip);
                let old = clip.motion.frame_time_secs();
                // Frame times are checked before they get here.
                clip.motion.set_frame_time_secs(secs).ok()?;
                let old_version = std::mem::replace(&mut self.clip_version, version);
                self.structure_revision += 1;
                Some(Change::FrameTime {
                    secs: old,
                    version: old_version,
                })
            }
            change => self.layer.perform(change),
        }
    }

    /// Changes recorded in the last undo step (tests check that drags keep few).
    #[cfg(test)]
    pub(crate) fn last_undo_step_len(&self) -> Option<usize> {
        self.undo_steps.last().map(|step| step.changes.len())
    }

    /// A number for a new captured clip.
    fn new_clip_version(&mut self) -> u64 {
        self.last_clip_version += 1;
        self.last_clip_version
    }

    /// Checks and performs one command; on an error nothing is left changed.
    fn apply_command(
        &mut self,
        command: &EditCommand,
        reverting: &mut Vec<Change>,
    ) -> Result<(), EditError> {
        match *command {
            EditCommand::SetKey {
                channel,
                frame,
                value,
                interpolation,
            } => {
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
            }
            EditCommand::MoveKey {
                channel,
                from_frame,
                to_frame,
            } => {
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
            }
            EditCommand::DeleteKey { channel, frame } => {
                self.existing_key(channel, frame)?;
                self.perform(Change::RemoveKey { channel, frame }, reverting);
            }
            EditCommand::SetKeyInterpolation {
                channel,
                frame,
                interpolation,
            } => {
                let key = *self.existing_key(channel, frame)?;
                let key = Key {
                    interpolation,
                    ..key
                };
                self.perform(Change::PutKey { channel, key }, reverting);
            }
            EditCommand::SetFalloff(falloff) => {
                self.perform(Change::Falloff(falloff), reverting);
            }
            EditCommand::RenameJoint { joint, ref name } => {
                let loaded_name = self.check_new_name(joint, name)?;
                let name = (name != loaded_name).then(|| name.clone());
                self.perform(Change::Name { joint, name }, reverting);
            }
            EditCommand::AddJoint {
                parent,
                ref name,
                offset,
                channels,
            } => {
                self.movable_joint(parent)?;
                self.check_free_name(name, None)?;
                check_offset(name, offset)?;
                let mut tree = self.tree();
                let joint = Joint {
                    name: name.clone(),
                    parent: None,
                    offset,
                    channels: channels.channels(),
                    is_end_site: false,
                };
                tree.add_child(parent.index(), joint);
                self.restructure(tree, reverting);
            }
            EditCommand::InsertJoint { above, ref name } => {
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
                    name: name.clone(),
                    parent: None,
                    offset: taken,
                    channels: order.channels().to_vec(),
                    is_end_site: false,
                };
                tree.insert_above(above.index(), joint);
                self.restructure(tree, reverting);
            }
            EditCommand::DeleteJoint { joint } => {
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
            }
            EditCommand::SetOffset { joint, offset } => {
                let loaded = self.existing_joint(joint)?;
                check_offset(&self.document_name(joint), offset)?;
                let unchanged =
                    (0..3).all(|axis| offset[axis].to_bits() == loaded.offset[axis].to_bits());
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
            }
            EditCommand::SetChannels { joint, channels } => {
                let loaded = self.movable_joint(joint)?;
                let channels = channels.channels();
                if channels != loaded.channels {
                    let mut tree = self.tree();
                    tree.joint_mut(joint.index()).channels = channels;
                    self.restructure(tree, reverting);
                }
            }
            EditCommand::MoveJoint { joint, to_index } => {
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
            }
            EditCommand::SetFrameCount(frame_count) => {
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
                    self.replace_clip(clip, keys, names, reverting);
                }
            }
            EditCommand::SetFrameTime(secs) => {
                check_frame_time(secs)?;
                if secs.to_bits() != self.clip.motion.frame_time_secs().to_bits() {
                    let version = self.new_clip_version();
                    self.perform(Change::FrameTime { secs, version }, reverting);
                }
            }
            EditCommand::Batch(ref commands) => {
                let start = reverting.len();
                for command in commands {
                    if let Err(error) = self.apply_command(command, reverting) {
                        for reverse in reverting.drain(start..).rev() {
                            self.perform_change(reverse);
                        }
                        return Err(error);
                    }
                }
            }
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
        self.replace_clip(clip, keys, BTreeMap::new(), reverting);
    }

    /// Replaces the captured clip, keys and names as one change.
    fn replace_clip(
        &mut self,
        clip: Clip,
        keys: BTreeMap<usize, ChannelKeys>,
        names: BTreeMap<JointId, String>,
        reverting: &mut Vec<Change>,
    ) {
        let version = self.new_clip_version();
        let state = BaseState {
            clip: Arc::new(clip),
            keys,
            names,
            version,
        };
        self.perform(Change::Base(Box::new(state)), reverting);
    }

    /// The joint's document name, owned (empty past the skeleton).
    fn document_name(&self, joint: JointId) -> String {
        self.joint_name(joint).unwrap_or_default().to_owned()
    }

    /// The joint, or why there is none.
    fn existing_joint(&self, joint: JointId) -> Result<&Joint, EditError> {
        let joints = self.clip.skeleton.joints();
        joints.get(joint.index()).ok_or(EditError::JointOutOfRange {
            joint,
            joint_count: joints.len(),
        })
    }

    /// The joint, if it is one that skeleton commands may add to, move or remove: not an End
    /// Site.
    fn movable_joint(&self, joint: JointId) -> Result<Joint, EditError> {
        let loaded = self.existing_joint(joint)?;
        if loaded.is_end_site {
            return Err(EditError::EndSite {
                name: loaded.name.clone(),
            });
        }
        Ok(loaded.clone())
    }

    /// Checks that a new joint (`joint` is `None`) or `joint` may be called `name`.
    fn check_free_name(&self, name: &str, joint: Option<JointId>) -> Result<(), EditError> {
        if !is_writable_name(name) {
            return Err(EditError::BadName {
                name: name.to_owned(),
            });
        }
        let taken = self
            .clip
            .skeleton
            .ids()
            .filter(|&other| Some(other) != joint)
            .any(|other| self.joint_name(other) == Some(name));
        if taken {
            return Err(EditError::DuplicateName {
                name: name.to_owned(),
            });
        }
        Ok(())
    }

    fn check_channel(&self, channel: usize) -> Result<(), EditError> {
        let channel_count = self.channel_count();
        if channel < channel_count {
            Ok(())
        } else {
            Err(EditError::ChannelOutOfRange {
                channel,
                channel_count,
            })
        }
    }

    fn check_frame(&self, frame: usize) -> Result<(), EditError> {
        let frame_count = self.frame_count();
        if frame < frame_count {
            Ok(())
        } else {
            Err(EditError::FrameOutOfRange { frame, frame_count })
        }
    }

    /// The key on a channel and frame, or why there is none.
    fn existing_key(&self, channel: usize, frame: usize) -> Result<&Key, EditError> {
        self.check_channel(channel)?;
        self.check_frame(frame)?;
        self.key_at(channel, frame)
            .ok_or(EditError::MissingKey { channel, frame })
    }

    /// Checks that `joint` may be called `name`, returning its name in the captured clip.
    fn check_new_name(&self, joint: JointId, name: &str) -> Result<&str, EditError> {
        let loaded = self.existing_joint(joint)?;
        if loaded.is_end_site {
            return Err(EditError::EndSiteRename {
                name: loaded.name.clone(),
            });
        }
        self.check_free_name(name, Some(joint))?;
        Ok(&loaded.name)
    }
}

/// Checks that an offset is finite.
fn check_offset(name: &str, offset: Vec3) -> Result<(), EditError> {
    if offset.is_finite() {
        Ok(())
    } else {
        Err(EditError::OffsetNotFinite {
            name: name.to_owned(),
        })
    }
}

/// Checks that a clip may have `frame_count` frames of `channel_count` channels.
pub(crate) fn check_frame_count(frame_count: usize, channel_count: usize) -> Result<(), EditError> {
    if frame_count == 0 {
        return Err(EditError::NoFrames);
    }
    if channel_count == 0 {
        return Err(EditError::NoChannels);
    }
    if frame_count
        .checked_mul(channel_count)
        .is_none_or(|values| values > MAX_MOTION_VALUES)
    {
        return Err(EditError::TooManyFrames {
            frame_count,
            channel_count,
        });
    }
    Ok(())
}

/// Checks that a frame time is a positive finite number of seconds.
pub(crate) fn check_frame_time(secs: f64) -> Result<(), EditError> {
    if secs.is_finite() && secs > 0.0 {
        Ok(())
    } else {
        Err(EditError::BadFrameTime {
            secs: secs.to_string(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motion::clip::Motion;
    use crate::motion::edit::smoothstep;
    use crate::motion::pose::PositionChannels;
    use crate::motion::skeleton::{Channel, Joint};
    use glam::Vec3;
    use proptest::prelude::*;

    const FRAMES: usize = 40;
    /// Hips: PositionX, PositionY, RotationZ (columns 0 to 2); Spine: RotationX, RotationY
    /// (columns 3 and 4); then Spine's End Site.
    const CHANNELS: usize = 5;
    const SPINE: JointId = JointId(1);
    const SPINE_END: JointId = JointId(2);

    fn skeleton() -> Skeleton {
        let joint = |name: &str, parent: Option<u32>, channels: Vec<Channel>| Joint {
            name: name.to_owned(),
            parent: parent.map(JointId),
            offset: Vec3::new(0.0, 10.0, 0.0),
            channels,
            is_end_site: false,
        };
        Skeleton::new(vec![
            joint(
                "Hips",
                None,
                vec![Channel::PositionX, Channel::PositionY, Channel::RotationZ],
            ),
            joint(
                "Spine",
                Some(0),
                vec![Channel::RotationX, Channel::RotationY],
            ),
            Joint {
                is_end_site: true,
                ..joint("Spine End", Some(1), vec![])
            },
        ])
        .expect("valid skeleton")
    }

    fn clip_of(frame_count: usize, value: impl Fn(usize, usize) -> f32) -> Clip {
        let values = (0..frame_count)
            .flat_map(|frame| (0..CHANNELS).map(move |channel| (frame, channel)))
            .map(|(frame, channel)| value(frame, channel))
            .collect();
        let motion = Motion::new(1.0 / 30.0, CHANNELS, values).expect("whole frames");
        Clip::new(skeleton(), motion).expect("matching channels")
    }

    /// A capture where every channel moves: channel `c` at frame `f` is `f + 100 c + 0.1`,
    /// except frames 34 and 36, which hold `-0.0` (bits a careless copy would lose).
    fn captured_clip() -> Clip {
        clip_of(FRAMES, |frame, channel| {
            if frame == 34 || frame == 36 {
                -0.0
            } else {
                frame as f32 + 100.0 * channel as f32 + 0.1
            }
        })
    }

    fn rest_clip() -> Clip {
        clip_of(FRAMES, |_, _| 0.0)
    }

    fn set_key(
        channel: usize,
        frame: usize,
        value: f32,
        interpolation: Interpolation,
    ) -> EditCommand {
        EditCommand::SetKey {
            channel,
            frame,
            value,
            interpolation,
        }
    }

    fn value(document: &Document, channel: usize, frame: usize) -> f32 {
        document.value_at(channel, frame).expect("inside the clip")
    }

    fn captured(document: &Document, channel: usize, frame: usize) -> f32 {
        document
            .captured_value(channel, frame)
            .expect("inside the clip")
    }

    fn assert_close(actual: f32, expected: f64) {
        assert!(
            (f64::from(actual) - expected).abs() < 1e-3,
            "{actual} != {expected}"
        );
    }

    /// Everything a document shows: every evaluated row (as bits), names, falloff and keys.
    #[derive(Debug, PartialEq)]
    struct Snapshot {
        rows: Vec<Vec<u32>>,
        names: Vec<String>,
        falloff: Falloff,
        keys: Vec<Vec<Key>>,
        skeleton: Skeleton,
        frame_time_bits: u64,
    }

    fn snapshot(document: &Document) -> Snapshot {
        let mut row = Vec::new();
        let rows = (0..document.frame_count())
            .map(|frame| {
                document.evaluated_row(frame, &mut row);
                row.iter().map(|value| value.to_bits()).collect()
            })
            .collect();
        let names = document
            .skeleton()
            .ids()
            .map(|joint| document.joint_name(joint).expect("joint").to_owned())
            .collect();
        let keys = (0..document.channel_count())
            .map(|channel| document.keys(channel).to_vec())
            .collect();
        Snapshot {
            rows,
            names,
            falloff: document.falloff(),
            keys,
            skeleton: document.skeleton().clone(),
            frame_time_bits: document.captured().motion.frame_time_secs().to_bits(),
        }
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
    fn undo_and_redo_walk_the_history_both_ways() {
        let mut document = Document::new(captured_clip());
        let mut states = vec![snapshot(&document)];
        let commands = [
            set_key(0, 10, 5.0, Interpolation::Smooth),
            set_key(0, 20, 6.0, Interpolation::Linear),
            EditCommand::MoveKey {
                channel: 0,
                from_frame: 20,
                to_frame: 25,
            },
            EditCommand::SetFalloff(Falloff::Hold),
            EditCommand::SetKeyInterpolation {
                channel: 0,
                frame: 10,
                interpolation: Interpolation::Linear,
            },
            EditCommand::RenameJoint {
                joint: SPINE,
                name: "Chest".into(),
            },
            EditCommand::DeleteKey {
                channel: 0,
                frame: 10,
            },
        ];
        for command in commands {
            document.apply(command).expect("valid command");
            states.push(snapshot(&document));
        }
        assert_eq!(document.undo_step_count(), 7);
        for expected in states.iter().rev().skip(1) {
            assert!(document.undo());
            assert_eq!(&snapshot(&document), expected);
        }
        assert!(!document.undo());
        assert!(!document.can_undo());
        assert_eq!(document.redo_step_count(), 7);
        for expected in states.iter().skip(1) {
            assert!(document.redo());
            assert_eq!(&snapshot(&document), expected);
        }
        assert!(!document.redo());
    }

    #[test]
    fn a_new_change_after_undo_clears_redo() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(0, 10, 5.0, Interpolation::Smooth))
            .expect("valid key");
        document
            .apply(set_key(0, 20, 5.0, Interpolation::Smooth))
            .expect("valid key");
        assert!(document.undo());
        assert!(document.can_redo());
        // A refused command or one that changes nothing keeps the redo step.
        assert!(
            document
                .apply(set_key(9, 0, 0.0, Interpolation::Smooth))
                .is_err()
        );
        document
            .apply(set_key(0, 10, 5.0, Interpolation::Smooth))
            .expect("the same key");
        assert!(document.can_redo());
        document
            .apply(set_key(1, 10, 5.0, Interpolation::Smooth))
            .expect("valid key");
        assert!(!document.can_redo());
        assert!(!document.redo());
        assert_eq!(document.keyed_frames(), [10]);
    }

    #[test]
    fn a_group_is_one_undo_step() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(4, 0, 1.0, Interpolation::Smooth))
            .expect("valid key");
        let before = snapshot(&document);
        // A slider drag: one key set to many values.
        document.begin_group();
        assert!(document.is_grouping());
        for step in 0..20 {
            document
                .apply(set_key(4, 15, step as f32, Interpolation::Smooth))
                .expect("valid key");
        }
        document
            .apply(EditCommand::SetFalloff(Falloff::Frames(2)))
            .expect("valid");
        assert!(document.can_undo());
        assert!(document.is_dirty());
        document.end_group();
        assert!(!document.is_grouping());
        let after = snapshot(&document);
        assert_eq!(document.undo_step_count(), 2);
        assert!(document.undo());
        assert_eq!(snapshot(&document), before);
        assert!(document.redo());
        assert_eq!(snapshot(&document), after);
        assert_eq!(document.keys(4)[1].value, 19.0);
    }

    #[test]
    fn groups_nest_and_the_outermost_makes_the_step() {
        let mut document = Document::new(captured_clip());
        document.begin_group();
        document
            .apply(set_key(0, 1, 1.0, Interpolation::Smooth))
            .expect("valid key");
        document.begin_group();
        document
            .apply(set_key(0, 2, 1.0, Interpolation::Smooth))
            .expect("valid key");
        document.end_group();
        assert!(document.is_grouping());
        assert_eq!(document.undo_step_count(), 0);
        document.end_group();
        assert_eq!(document.undo_step_count(), 1);
        // An extra end, or a group with no change, records nothing.
        document.end_group();
        document.begin_group();
        document.end_group();
        assert_eq!(document.undo_step_count(), 1);
        assert!(document.undo());
        assert_eq!(document.key_count(), 0);
    }

    #[test]
    fn undo_during_a_group_closes_it_first() {
        let mut document = Document::new(captured_clip());
        document
            .apply(set_key(0, 1, 1.0, Interpolation::Smooth))
            .expect("valid key");
        document.begin_group();
        document
            .apply(set_key(0, 2, 1.0, Interpolation::Smooth))
            .expect("valid key");
        document
            .apply(set_key(0, 3, 1.0, Interpolation::Smooth))
            .expect("valid key");
        assert!(document.undo());
        assert!(!document.is_grouping());
        assert_eq!(document.keyed_frames(), [1]);
        // The group's end after that has nothing left to close.
        document.end_group();
        assert_eq!(document.undo_step_count(), 1);
        assert!(document.redo());
        assert_eq!(document.keyed_frames(), [1, 2, 3]);
    }

    #[test]
    fn dirty_follows_the_saved_state_through_undo_and_redo() {
        let mut document = Document::new(captured_clip());
        assert!(!document.is_dirty());
        document
            .apply(set_key(0, 1, 1.0, Interpolation::Smooth))
            .expect("valid key");
        assert!(document.is_dirty());
        document.mark_saved();
        assert!(!document.is_dirty());
        document
            .apply(EditCommand::SetFalloff(Falloff::Hold))
            .expect("valid falloff");
        assert!(document.is_dirty());
        assert!(document.undo());
        assert!(!document.is_dirty());
        assert!(document.undo());
        assert!(document.is_dirty());
        assert!(document.redo());
        assert!(!document.is_dirty());
        assert!(document.redo());
        assert!(document.is_dirty());
        // Undoing and making the same change by hand is the same state.
        assert!(document.undo());
        document
            .apply(EditCommand::SetFalloff(Falloff::Hold))
            .expect("valid falloff");
        document
            .apply(EditCommand::SetFalloff(Falloff::default()))
            .expect("valid falloff");
        assert!(!document.is_dirty());
    }

    #[test]
    fn commands_that_change_nothing_record_no_step() {
        let mut document = Document::new(captured_clip());
        document
            .apply(EditCommand::SetFalloff(Falloff::default()))
            .expect("valid falloff");
        document
            .apply(EditCommand::Batch(vec![]))
            .expect("empty batch");
        document
            .apply(EditCommand::RenameJoint {
                joint: SPINE,
                name: "Spine".into(),
            })
            .expect("its own name");
        assert_eq!(document.undo_step_count(), 0);
        document
            .apply(set_key(0, 1, -0.0, Interpolation::Smooth))
            .expect("valid key");
        // 0.0 is a different value from -0.0 (it is written differently).
        document
            .apply(set_key(0, 1, 0.0, Interpolation::Smooth))
            .expect("valid key");
        document
            .apply(set_key(0, 1, 0.0, Interpolation::Smooth))
            .expect("valid key");
        assert_eq!(document.undo_step_count(), 2);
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

    /// A command as random testing makes it: often valid, sometimes not.
    fn command() -> impl Strategy<Value = EditCommand> {
        key_command().prop_recursive(2, 12, 4, |inner| {
            proptest::collection::vec(inner, 0..4).prop_map(EditCommand::Batch)
        })
    }

    /// A key, falloff or rename command, no batch.
    fn key_command() -> BoxedStrategy<EditCommand> {
        let channel = 0..CHANNELS + 1;
        let frame = 0..FRAMES + 2;
        let interpolation = prop_oneof![Just(Interpolation::Linear), Just(Interpolation::Smooth)];
        let value = prop_oneof![-200.0f32..200.0, Just(0.0f32), Just(-0.0f32)];
        let leaf = prop_oneof![
            4 => (channel.clone(), frame.clone(), value, interpolation.clone()).prop_map(
                |(channel, frame, value, interpolation)| EditCommand::SetKey {
                    channel,
                    frame,
                    value,
                    interpolation,
                }
            ),
            2 => (channel.clone(), frame.clone(), frame.clone()).prop_map(
                |(channel, from_frame, to_frame)| EditCommand::MoveKey {
                    channel,
                    from_frame,
                    to_frame,
                }
            ),
            2 => (channel.clone(), frame.clone())
                .prop_map(|(channel, frame)| EditCommand::DeleteKey { channel, frame }),
            1 => (channel, frame, interpolation).prop_map(|(channel, frame, interpolation)| {
                EditCommand::SetKeyInterpolation {
                    channel,
                    frame,
                    interpolation,
                }
            }),
            1 => prop_oneof![(0..6usize).prop_map(Falloff::Frames), Just(Falloff::Hold)]
                .prop_map(EditCommand::SetFalloff),
            1 => (
                0..4u32,
                proptest::sample::select(vec!["Hips", "Spine", "Chest", "Neck", "", "A\nB", " x"])
            )
                .prop_map(|(joint, name)| EditCommand::RenameJoint {
                    joint: JointId(joint),
                    name: name.to_owned(),
                }),
        ];
        leaf.boxed()
    }

    /// A skeleton command as random testing makes it: often valid, sometimes not.
    fn skeleton_command() -> BoxedStrategy<EditCommand> {
        let joint = (0..6u32).prop_map(JointId);
        let name = proptest::sample::select(vec!["Hips", "Spine", "Arm", "Leg", "Tail", "", "x}"])
            .prop_map(str::to_owned);
        let offset = prop_oneof![
            Just(Vec3::ZERO),
            (-20.0f32..20.0, -20.0f32..20.0, -20.0f32..20.0)
                .prop_map(|(x, y, z)| Vec3::new(x, y, z)),
            Just(Vec3::new(f32::NAN, 0.0, 0.0)),
        ];
        let layout = (
            any::<bool>(),
            proptest::sample::select(RotationOrder::ALL.to_vec()),
        )
            .prop_map(|(positions, rotation_order)| ChannelLayout {
                positions,
                rotation_order,
            });
        prop_oneof![
            3 => (joint.clone(), name.clone(), offset.clone(), layout.clone()).prop_map(
                |(parent, name, offset, channels)| EditCommand::AddJoint {
                    parent,
                    name,
                    offset,
                    channels,
                }
            ),
            1 => (joint.clone(), name)
                .prop_map(|(above, name)| EditCommand::InsertJoint { above, name }),
            2 => joint.clone().prop_map(|joint| EditCommand::DeleteJoint { joint }),
            1 => (joint.clone(), offset)
                .prop_map(|(joint, offset)| EditCommand::SetOffset { joint, offset }),
            1 => (joint.clone(), layout)
                .prop_map(|(joint, channels)| EditCommand::SetChannels { joint, channels }),
            1 => (joint, 0..3usize)
                .prop_map(|(joint, to_index)| EditCommand::MoveJoint { joint, to_index }),
            1 => (0..FRAMES + 5).prop_map(EditCommand::SetFrameCount),
            1 => prop_oneof![Just(0.01f64), Just(0.5), Just(0.0)].prop_map(EditCommand::SetFrameTime),
        ]
        .boxed()
    }

    /// Any command, skeleton commands included, in batches too.
    fn any_command() -> impl Strategy<Value = EditCommand> {
        prop_oneof![3 => key_command(), 2 => skeleton_command()].prop_recursive(2, 12, 4, |inner| {
            proptest::collection::vec(inner, 0..4).prop_map(EditCommand::Batch)
        })
    }

    /// What random testing does to a document.
    #[derive(Clone, Debug)]
    enum Action {
        Apply(EditCommand),
        BeginGroup,
        EndGroup,
        Undo,
        Redo,
    }

    fn action() -> impl Strategy<Value = Action> {
        prop_oneof![
            8 => any_command().prop_map(Action::Apply),
            1 => Just(Action::BeginGroup),
            1 => Just(Action::EndGroup),
            1 => Just(Action::Undo),
            1 => Just(Action::Redo),
        ]
    }

    fn perform(document: &mut Document, action: &Action) {
        match action {
            Action::Apply(command) => {
                let _ = document.apply(command.clone());
            }
            Action::BeginGroup => document.begin_group(),
            Action::EndGroup => document.end_group(),
            Action::Undo => {
                document.undo();
            }
            Action::Redo => {
                document.redo();
            }
        }
    }

    fn random_capture() -> impl Strategy<Value = Clip> {
        proptest::collection::vec(
            prop_oneof![-1000.0f32..1000.0, Just(0.0f32), Just(-0.0f32)],
            FRAMES * CHANNELS,
        )
        .prop_map(|values| {
            let motion = Motion::new(1.0 / 30.0, CHANNELS, values).expect("whole frames");
            Clip::new(skeleton(), motion).expect("matching channels")
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(128))]

        #[test]
        fn as_many_undos_as_commands_give_back_the_original(
            clip in random_capture(),
            actions in proptest::collection::vec(action(), 0..30),
        ) {
            let mut document = Document::new(clip);
            let original = snapshot(&document);
            let original_layer = document.layer.clone();
            for action in &actions {
                perform(&mut document, action);
            }
            for _ in &actions {
                document.undo();
            }
            prop_assert_eq!(snapshot(&document), original);
            prop_assert_eq!(&document.layer, &original_layer);
            prop_assert!(!document.is_dirty());
            prop_assert!(!document.can_undo());
        }

        #[test]
        fn redo_after_undo_restores_the_same_state(
            clip in random_capture(),
            actions in proptest::collection::vec(action(), 0..30),
        ) {
            let mut document = Document::new(clip);
            for action in &actions {
                perform(&mut document, action);
            }
            document.end_group();
            let edited = snapshot(&document);
            let baked = document.baked_clip();
            let mut undone = 0;
            while document.undo() {
                undone += 1;
            }
            for _ in 0..undone {
                prop_assert!(document.redo());
            }
            prop_assert_eq!(snapshot(&document), edited);
            prop_assert_eq!(document.baked_clip(), baked);
        }

        #[test]
        fn skeleton_commands_keep_end_sites_on_leaves_and_names_unique(
            clip in random_capture(),
            actions in proptest::collection::vec(action(), 0..30),
        ) {
            let mut document = Document::new(clip);
            for action in &actions {
                perform(&mut document, action);
            }
            let skeleton = document.skeleton();
            let mut names = BTreeSet::new();
            for joint in skeleton.ids().filter(|&joint| !skeleton.joint(joint).is_end_site) {
                let (end_sites, joints): (Vec<JointId>, Vec<JointId>) = skeleton
                    .children(joint)
                    .partition(|&child| skeleton.joint(child).is_end_site);
                prop_assert_eq!(end_sites.len(), usize::from(joints.is_empty()));
                let name = document.joint_name(joint).expect("joint").to_owned();
                prop_assert!(is_writable_name(&name));
                prop_assert!(names.insert(name));
            }
            // The keys sit on channels and frames that exist.
            for (channel, keys) in document.keyed_channels() {
                prop_assert!(channel < document.channel_count());
                for key in keys.keys() {
                    prop_assert!(key.frame < document.frame_count());
                }
            }
            prop_assert_eq!(document.baked_clip().skeleton, document.renamed_skeleton());
        }

        #[test]
        fn baking_matches_evaluation_and_leaves_unreached_frames_alone(
            clip in random_capture(),
            actions in proptest::collection::vec(command(), 0..12),
        ) {
            let mut document = Document::new(clip);
            for command in actions {
                let _ = document.apply(command);
            }
            let baked = document.baked_clip();
            let reach = match document.falloff() {
                Falloff::Frames(frames) => Some(frames),
                Falloff::Hold => None,
            };
            let mut row = Vec::new();
            for frame in 0..FRAMES {
                document.evaluated_row(frame, &mut row);
                for (channel, evaluated) in row.iter().enumerate() {
                    let baked_value = baked.motion.frame(frame)[channel];
                    prop_assert_eq!(baked_value.to_bits(), evaluated.to_bits());
                    let keys = document.keys(channel);
                    let unreached = match (reach, keys.first(), keys.last()) {
                        (_, None, _) | (_, _, None) => true,
                        (Some(reach), Some(first), Some(last)) => {
                            frame + reach <= first.frame && frame != first.frame
                                || frame >= last.frame + reach && frame != last.frame
                        }
                        (None, _, _) => false,
                    };
                    if unreached {
                        prop_assert_eq!(
                            baked_value.to_bits(),
                            document.captured().motion.frame(frame)[channel].to_bits()
                        );
                    }
                }
            }
        }
    }
}
