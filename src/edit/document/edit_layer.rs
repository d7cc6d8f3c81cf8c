//! The edit layer (keys, falloff and renames over the captured clip) and the elementary
//! changes commands are made of: performing one gives the change that reverts it, which is
//! what undo steps hold.

use std::collections::BTreeMap;
use std::sync::Arc;

use glam::Vec3;

use super::Document;
use crate::edit::keys::{ChannelKeys, Falloff, Key};
use crate::motion::clip::Clip;
use crate::motion::skeleton::JointId;

/// Everything undo and redo act on, and what is saved.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Layer {
    /// Keys of every channel that has any, by channel column.
    pub(super) keys: BTreeMap<usize, ChannelKeys>,
    pub(super) falloff: Falloff,
    /// New names of the joints whose name differs from the clip's.
    pub(super) names: BTreeMap<JointId, String>,
    /// The pins, in the order they were made.
    pub(super) pins: Vec<super::Pin>,
}

/// One elementary change of the layer; performing it gives the change that reverts it.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Change {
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
    /// Replaces the pins.
    Pins(Vec<super::Pin>),
    /// Replaces every key of a channel (`None`: it has none).
    ChannelKeys {
        channel: usize,
        keys: Option<ChannelKeys>,
    },
}

/// What a skeleton change replaces.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct BaseState {
    pub(super) clip: Arc<Clip>,
    pub(super) keys: BTreeMap<usize, ChannelKeys>,
    pub(super) names: BTreeMap<JointId, String>,
    /// The pins (each on its joint's place in the new skeleton, its frames kept inside the
    /// clip).
    pub(super) pins: Vec<super::Pin>,
    /// Which captured clip this is, for dirty tracking.
    pub(super) version: u64,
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
            Change::ChannelKeys { channel, keys } => {
                let old = match keys {
                    Some(keys) if !keys.is_empty() => self.keys.insert(channel, keys),
                    _ => self.keys.remove(&channel),
                };
                let unchanged = old.as_ref() == self.keys.get(&channel);
                (!unchanged).then_some(Change::ChannelKeys { channel, keys: old })
            }
            Change::Pins(pins) => {
                (pins != self.pins).then(|| Change::Pins(std::mem::replace(&mut self.pins, pins)))
            }
            // Changes of the captured clip are the document's (`Document::perform_change`).
            Change::Base(_) | Change::Offset { .. } | Change::FrameTime { .. } => None,
        }
    }
}

/// Counts the changes of each channel's curve (its values with the layer applied), so that a
/// view of the curves works again only on what changed.
#[derive(Clone, Debug, Default)]
pub(super) struct CurveRevisions {
    /// The last number given.
    last: u64,
    /// Given when every curve may have changed (the falloff, the captured clip).
    every_channel: u64,
    /// Given to one channel when its keys changed.
    by_channel: BTreeMap<usize, u64>,
}

impl CurveRevisions {
    /// The last number given: it changes with every change.
    pub(super) fn last(&self) -> u64 {
        self.last
    }

    /// Notes the curves `change` is about to change.
    fn note(&mut self, change: &Change) {
        self.last += 1;
        match change {
            Change::PutKey { channel, .. }
            | Change::RemoveKey { channel, .. }
            | Change::ChannelKeys { channel, .. } => {
                self.by_channel.insert(*channel, self.last);
            }
            Change::Name { .. } | Change::Pins(_) => {}
            Change::Falloff(_)
            | Change::Base(_)
            | Change::Offset { .. }
            | Change::FrameTime { .. } => {
                self.every_channel = self.last;
                self.by_channel.clear();
            }
        }
    }

    /// A number that changes whenever `channel`'s curve may have changed.
    pub(super) fn of(&self, channel: usize) -> u64 {
        self.by_channel
            .get(&channel)
            .copied()
            .unwrap_or(0)
            .max(self.every_channel)
    }
}

impl Document {
    /// Performs `change`, noting how to revert it.
    pub(super) fn perform(&mut self, change: Change, reverting: &mut Vec<Change>) {
        if let Some(reverse) = self.perform_change(change) {
            reverting.push(reverse);
        }
    }

    /// Performs `change`, returning the change that reverts it, or `None` when it changed
    /// nothing.
    pub(super) fn perform_change(&mut self, change: Change) -> Option<Change> {
        self.curve_revisions.note(&change);
        match change {
            Change::Base(mut state) => {
                std::mem::swap(&mut self.clip, &mut state.clip);
                std::mem::swap(&mut self.layer.keys, &mut state.keys);
                std::mem::swap(&mut self.layer.names, &mut state.names);
                std::mem::swap(&mut self.layer.pins, &mut state.pins);
                std::mem::swap(&mut self.clip_version, &mut state.version);
                self.structure_revision += 1;
                self.motion_revision += 1;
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

    /// A number for a new captured clip.
    pub(super) fn new_clip_version(&mut self) -> u64 {
        self.last_clip_version += 1;
        self.last_clip_version
    }
}
