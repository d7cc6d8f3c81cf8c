//! The motion model: skeletons, channel values, forward kinematics, sampling, whole-clip
//! operations (trim, scale, resample), the up-axis guess, foot contacts, the flips and jitter
//! analysis, take-against-take comparison and the playback clock. It knows nothing of files, editing, Vulkan, egui or winit.
//!
//! Conventions, shared by everything built on this model:
//! - Y is up, the coordinate system is right-handed, lengths are in the file's own units.
//! - Rotation channel values are degrees, as in the file; radians appear only inside maths.
//! - A joint's local transform is its translation (OFFSET, with position channels applied)
//!   followed by its rotation channels composed in the order they are listed:
//!   `parent_from_joint = T(offset) * R(first) * R(second) * R(third)`.
//! - Joints are stored parent before child, in file order; End Sites are joints without
//!   channels or children, flagged as such.
#![forbid(unsafe_code)]

pub mod analysis;
pub mod clip;
pub mod clock;
pub mod compare;
pub mod contacts;
pub mod operations;
pub mod pose;
pub mod rotation;
pub mod skeleton;
pub mod up_axis;

pub use clip::{Clip, Motion, MotionError, frame_rate_number_text, frame_rate_text};
pub use clock::{PlaybackClock, PlaybackRange};
pub use pose::{ForwardKinematics, Pose, PositionChannels, RigidTransform, Sampling};
pub use skeleton::{
    Channel, ChannelLayout, Joint, JointId, RotationOrder, Skeleton, SkeletonError,
};
pub use up_axis::{UpAxis, UpGuess, UpReason, guess_up_axis};
