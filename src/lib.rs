//! bvh-studio: read, play, edit and save BVH motion capture.
//!
//! Layers, each in its own folder, depending only downwards:
//! - [`motion`]: the model (skeleton, motion, forward kinematics, playback clock);
//! - [`bvh`]: the file format (tolerant reader, faithful writer), built on the model;
//! - [`scene`]: pure maths between the model and the renderer (limb boxes, bounds, camera);
//! - [`render`]: explicit Vulkan, the only place with `unsafe`;
//! - [`session`]: the viewer's state (characters, clock, camera), changed only by commands;
//! - [`viewer`]: the window and its egui interface, which read the session and send commands;
//! - [`cli`]: the command line over all of them.

pub mod bvh;
pub mod cli;
pub mod demo;
pub mod edit;
pub mod motion;
pub mod render;
pub mod scene;
pub mod session;
pub mod viewer;
