//! [`EditCommand`], the changes a document can be asked for, [`EditError`], why one is
//! refused, and the checks a command passes before it changes anything.

use glam::Vec3;

use super::{Document, Pin};
use crate::edit::keys::{Falloff, Interpolation, Key};
use crate::motion::skeleton::{ChannelLayout, Joint, JointId, is_writable_name};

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
    /// channel; a time must be finite, from 0 to [`crate::edit::keys::MAX_FALLOFF_SECS`].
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
    /// Sets many keys of one channel at once, each replacing any key on its frame: what a
    /// clean-up makes, one command rather than a key at a time.
    SetKeys {
        /// Channel column.
        channel: usize,
        /// `(frame, value)` in strictly increasing frame order.
        keys: Vec<(usize, f32)>,
        /// How each key blends to the next.
        interpolation: Interpolation,
    },
    /// Removes every key of one channel on `frames` and sets `keys` there instead: what
    /// "simplify to keys" makes of a dense range (undo brings the dense keys back).
    ReplaceKeys {
        /// Channel column.
        channel: usize,
        /// The frames whose keys go (end exclusive, inside the clip).
        frames: std::ops::Range<usize>,
        /// `(frame, value)` in strictly increasing frame order, each inside `frames`.
        keys: Vec<(usize, f32)>,
        /// How each new key blends to the next.
        interpolation: Interpolation,
    },
    /// Sets pin `index` (replacing it), or adds one when `index` is the number of pins.
    SetPin {
        /// Which pin; the pin count adds one.
        index: usize,
        /// The pin.
        pin: Pin,
    },
    /// Removes a pin (its effect goes with it).
    RemovePin {
        /// Which pin.
        index: usize,
    },
    /// Turns every pin into keys on its chain (frames beyond its blends keep their values),
    /// and removes the pins.
    BakePins,
    /// Several commands applied in order as one: all of them, or none if any fails.
    Batch(Vec<EditCommand>),
}

/// Why a command was refused; a refused command changes nothing.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum EditError {
    /// Keys given at once are not in increasing frame order.
    #[error(
        "channel {channel}'s keys must be in increasing frame order: {frame} follows {previous}"
    )]
    KeysNotInOrder {
        /// The channel.
        channel: usize,
        /// The frame before.
        previous: usize,
        /// The frame that does not come after it.
        frame: usize,
    },
    /// A key given to replace a range of keys lies outside it.
    #[error(
        "channel {channel}'s key at frame {frame} lies outside the frames {start}..{end} it replaces"
    )]
    KeyOutsideFrames {
        /// The channel.
        channel: usize,
        /// The key's frame.
        frame: usize,
        /// First frame replaced.
        start: usize,
        /// One past the last.
        end: usize,
    },
    /// A range of frames that ends before it starts.
    #[error("the frames {start}..{end} end before they start")]
    FramesReversed {
        /// First frame asked for.
        start: usize,
        /// One past the last.
        end: usize,
    },
    /// A pin's frames are empty or run past the clip.
    #[error("a pin needs frames inside the clip: {start}..{end} against {frame_count} frames")]
    PinFrames {
        /// First frame asked for.
        start: usize,
        /// One past the last.
        end: usize,
        /// Frames in the clip.
        frame_count: usize,
    },
    /// A pin's chain is longer than the joints above its joint.
    #[error("a pin's chain of {bones} bones needs that many joints above it; it has {above}")]
    PinChain {
        /// Bones asked for.
        bones: usize,
        /// Joints above the pinned one.
        above: usize,
    },
    /// A pin's blend is longer than [`super::MAX_BLEND_FRAMES`].
    #[error("a pin blends over at most {max} frames, not {frames}", max = super::MAX_BLEND_FRAMES)]
    PinBlend {
        /// The blend asked for.
        frames: usize,
    },
    /// A pin's target is not a finite point.
    #[error("a pin's point must be finite")]
    PinTarget,
    /// There is no pin with that number.
    #[error("pin {index} does not exist; there are {pin_count} (at most {max})", max = super::MAX_PINS)]
    PinOutOfRange {
        /// Which pin.
        index: usize,
        /// Pins there are.
        pin_count: usize,
    },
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
    /// A falloff time that is not a finite number of seconds from 0 to
    /// [`crate::edit::keys::MAX_FALLOFF_SECS`].
    #[error(
        "a falloff of {secs} s is not a time from 0 to {max} s",
        max = crate::edit::keys::MAX_FALLOFF_SECS
    )]
    BadFalloff {
        /// The refused time in seconds, as Rust prints it.
        secs: String,
    },
    /// A frame time that is not a positive finite number of seconds.
    #[error("frame time {secs} s is not a positive finite number")]
    BadFrameTime {
        /// The refused frame time in seconds, as Rust prints it (text, so that errors stay
        /// `Eq`).
        secs: String,
    },
}

/// The checks commands pass before they change anything.
impl Document {
    /// The joint, or why there is none.
    pub(super) fn existing_joint(&self, joint: JointId) -> Result<&Joint, EditError> {
        let joints = self.clip.skeleton.joints();
        joints.get(joint.index()).ok_or(EditError::JointOutOfRange {
            joint,
            joint_count: joints.len(),
        })
    }

    /// The joint, if it is one that skeleton commands may add to, move or remove: not an End
    /// Site.
    pub(super) fn movable_joint(&self, joint: JointId) -> Result<Joint, EditError> {
        let loaded = self.existing_joint(joint)?;
        if loaded.is_end_site {
            return Err(EditError::EndSite {
                name: loaded.name.clone(),
            });
        }
        Ok(loaded.clone())
    }

    /// Checks that a new joint (`joint` is `None`) or `joint` may be called `name`.
    pub(super) fn check_free_name(
        &self,
        name: &str,
        joint: Option<JointId>,
    ) -> Result<(), EditError> {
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

    pub(super) fn check_channel(&self, channel: usize) -> Result<(), EditError> {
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

    pub(super) fn check_frame(&self, frame: usize) -> Result<(), EditError> {
        let frame_count = self.frame_count();
        if frame < frame_count {
            Ok(())
        } else {
            Err(EditError::FrameOutOfRange { frame, frame_count })
        }
    }

    /// The key on a channel and frame, or why there is none.
    pub(super) fn existing_key(&self, channel: usize, frame: usize) -> Result<&Key, EditError> {
        self.check_channel(channel)?;
        self.check_frame(frame)?;
        self.key_at(channel, frame)
            .ok_or(EditError::MissingKey { channel, frame })
    }

    /// Checks that `joint` may be called `name`, returning its name in the captured clip.
    pub(super) fn check_new_name(&self, joint: JointId, name: &str) -> Result<&str, EditError> {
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
pub(super) fn check_offset(name: &str, offset: Vec3) -> Result<(), EditError> {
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
