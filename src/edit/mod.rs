//! The editor's document over the motion model: keys per channel that blend into the captured
//! motion with a falloff or hold (`keys.rs`), commands with undo, redo, grouping, dirty
//! tracking and a journal, baked into a new clip for saving (`document/`), skeleton edits
//! that carry the motion and keys over to a new skeleton (`structure.rs`), Left/Right pairing
//! and reflection for mirrored edits (`mirror.rs`), inverse kinematics that turns a chain so
//! its end reaches a point (`ik.rs`), foot clean-up that pins each foot contact with it
//! (`cleanup.rs`), curve filters that make rotations continuous and smooth noise
//! (`filters.rs`), key reduction that turns dense curves into a few curve keys
//! (`simplify.rs`), and new characters' templates (`templates.rs`). It knows nothing of files,
//! the scene, the session, Vulkan, egui or winit.
#![forbid(unsafe_code)]

pub mod channel_choice;
pub mod cleanup;
pub mod document;
pub mod filters;
pub mod ik;
pub mod keys;
pub mod mirror;
pub mod simplify;
mod structure;
pub mod templates;

pub use channel_choice::ChannelChoice;
pub use document::{
    Document, DocumentOrigin, EditCommand, EditError, Journal, JournalEntry, MAX_BLEND_FRAMES,
    MAX_MOTION_VALUES, MAX_PINS, Pin, RowsInOrder,
};
pub use keys::{ChannelKeys, Falloff, FrameFalloff, Interpolation, Key, KeyListError};
pub use mirror::{Mirror, opposite_name};
pub use templates::{Template, Timing};
