//! bvh-studio: read, play, edit and save BVH motion capture.
//!
//! Layers, each in its own folder, depending only downwards:
//! - [`motion`]: the model (skeleton, motion, forward kinematics, playback clock);
//! - [`bvh`]: the file format (tolerant reader, faithful writer), built on the model;
//! - [`cli`]: the command line over both.

pub mod bvh;
pub mod cli;
pub mod motion;
