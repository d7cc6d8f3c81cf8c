//! The scene: pure maths between the motion model and the renderer, with no Vulkan, egui or
//! winit in it.
//!
//! - [`limbs`]: one box per bone, as instance transforms of the unit cube, and a marker at
//!   a joint no bone shows;
//! - [`bounds`]: axis-aligned bounds of a pose or a whole clip;
//! - [`figure`]: which links of a clip are limbs and how big its body is, decided once per
//!   clip;
//! - [`camera`]: an orbit camera that frames bounds, with a right-handed view and a Vulkan
//!   projection;
//! - [`view`]: one frame's scene as the renderer draws it;
//! - [`pick`]: the ray under a point of the view and the joint whose limb it meets;
//! - [`placement`]: a character's unit guess, display scale and in-place display;
//! - [`trails`]: motion trails and ghosts as limb instances;
//! - [`handle`]: the rotation handle's rings around the selected joint, and what a drag on
//!   one does to the joint's channels.
//!
//! Conventions are the motion model's (right-handed, lengths in the file's own units, angles
//! in degrees outside the maths). Y is up unless a camera is told [`UpAxis::Z`].
#![forbid(unsafe_code)]

pub mod bounds;
pub mod camera;
pub mod figure;
pub mod handle;
pub mod limbs;
pub mod pick;
pub mod placement;
pub mod trails;
pub mod view;

pub use bounds::{
    Bounds, MAX_BOUNDS_FRAMES, clip_bounds, clip_bounds_of_body, clip_bounds_of_body_in_place,
    clip_bounds_shown, framed_clip_bounds, framed_clip_bounds_in_place,
};
pub use camera::{OrbitCamera, UpAxis};
pub use figure::{ClipFigure, FigureLinks, clip_figure};
pub use limbs::{
    LimbInstance, LimbStyle, clip_height, limb_instances, limb_instances_coloured, skeleton_height,
};
pub use placement::{InPlace, UnitGuess, sane_display_scale};
pub use view::{
    Character, DrawOptions, FigureStyle, FloorPlacement, SceneView, Stage, character_color,
    ghost_limbs, linear_from_srgb_byte,
};
