//! The BVH file format: a tolerant reader that reports what it fixed, and a faithful writer
//! that reproduces an unedited file byte for byte. Builds on [`crate::motion`]; knows nothing
//! of Vulkan, egui or winit.
#![forbid(unsafe_code)]

pub mod error;
mod number;
pub mod read;
pub mod source;
pub mod write;

pub use error::{BvhError, Location, ReadFileError, Warning};
pub use read::{LoadedBvh, ReadOptions, read_bvh, read_bvh_with, read_file};
pub use source::SourceText;
pub use write::{FrameOrigin, save_atomically, write_bvh};
