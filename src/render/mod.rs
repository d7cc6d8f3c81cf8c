//! The renderer: explicit Vulkan through `ash`, shared by the window and the headless path.
//! It owns every `unsafe` block of the program, each behind a safe type that destroys what it
//! owns; it reads the scene (`crate::scene`) and never changes the document. Its modules are
//! private: outside it only the types re-exported here can be named, none of which lets safe
//! code break a GPU-lifetime rule (every object made from the device holds the device's owner,
//! so the device goes last whatever order things drop in).
#![allow(unsafe_code)]

mod context;
mod draw;
mod frame;
mod gif_writer;
mod headless;
mod memory;
mod offscreen;
mod overlay;
mod owned;
mod picture;
mod pipelines;
mod shadow;
mod swapchain;
mod video_writer;
mod window;

use ash::vk;
use glam::Vec3;

pub use context::{
    ContextOptions, GpuContext, SurfaceSource, ValidationLog, validation_layer_installed,
};
pub use gif_writer::{
    GifError, GifWriter, MAX_GIF_FPS, PaletteSamples, gif_fps_for, palette_sample_frames,
};
pub use headless::HeadlessRenderer;
pub use overlay::OverlayFrame;
pub use picture::{Picture, PictureError};
pub use video_writer::{VideoError, VideoWriter};
pub use window::{FrameOutcome, PixelRect, WindowRenderer};

use crate::scene::SceneView;

/// Why rendering failed.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// No Vulkan loader or driver.
    #[error("Vulkan is not available: {0}")]
    NoVulkan(String),
    /// Vulkan works but offers no device that can draw.
    #[error(
        "no Vulkan device with graphics support was found (install mesa-vulkan-drivers for lavapipe)"
    )]
    NoDevice,
    /// Validation was asked for but the layer is not installed.
    #[error("VK_LAYER_KHRONOS_validation is not installed (package vulkan-validationlayers)")]
    NoValidation,
    /// A Vulkan call failed.
    #[error("Vulkan error {result:?} while {doing}")]
    Vulkan {
        /// The result code.
        result: vk::Result,
        /// What was being done.
        doing: &'static str,
    },
    /// The device was lost (driver reset or crash).
    #[error("the Vulkan device was lost")]
    DeviceLost,
    /// GPU memory could not be allocated.
    #[error("GPU memory: {0}")]
    Allocation(String),
    /// The device lacks something the renderer needs.
    #[error("the Vulkan device does not support {0}")]
    Unsupported(&'static str),
    /// Embedded SPIR-V could not be read.
    #[error("shader: {0}")]
    Shader(String),
    /// The egui renderer failed.
    #[error("egui layer: {0}")]
    Overlay(String),
    /// The window system refused what the renderer needs from a window.
    #[error("window: {0}")]
    Window(String),
    /// The validation layer reported problems (in debug builds and tests, a failure).
    #[error("the Vulkan validation layer reported {} problems:\n{}", .0.len(), .0.join("\n"))]
    Validation(Vec<String>),
    /// A failure asked for by [`ContextOptions::fail_at_step`] (or another test hook).
    #[error("simulated failure of step {step} ({doing})")]
    Simulated {
        /// The step's number, counted from 1 from the start of the context's creation.
        step: u64,
        /// What the step was doing.
        doing: &'static str,
    },
    /// A frame failure asked for by [`WindowRenderer::simulate_frame_failure_after`].
    #[error("simulated failure of a frame between acquiring its image and submitting it")]
    SimulatedFrameFailure,
    /// An image size the renderer cannot make.
    #[error("cannot render an image of {0} x {1} pixels")]
    BadSize(u32, u32),
}

impl RenderError {
    /// A failed call, with what was being done.
    pub(crate) fn vulkan(result: vk::Result, doing: &'static str) -> RenderError {
        match result {
            vk::Result::ERROR_DEVICE_LOST => RenderError::DeviceLost,
            result => RenderError::Vulkan { result, doing },
        }
    }
}

/// A renderer's resources, which exist unless its start failed half way.
fn started<T>(resources: &mut Option<T>) -> Result<&mut T, RenderError> {
    resources
        .as_mut()
        .ok_or(RenderError::Unsupported("rendering after a failed start"))
}

/// An error holding the validation messages, if there are any.
pub fn validation_failure(messages: Vec<String>) -> Result<(), RenderError> {
    if messages.is_empty() {
        Ok(())
    } else {
        Err(RenderError::Validation(messages))
    }
}

/// The uniforms of a view.
pub(crate) fn frame_uniforms(view: &SceneView) -> pipelines::FrameUniforms {
    let floor = &view.floor;
    pipelines::FrameUniforms {
        clip_from_world: view.clip_from_world.to_cols_array(),
        light_from_world: view.light_from_world.to_cols_array(),
        sun_direction: view
            .sun_direction
            .normalize_or(Vec3::Y)
            .extend(1.0)
            .to_array(),
        camera_position: view.camera_position.extend(floor.fade_distance).to_array(),
        floor_params: [floor.height, floor.square_size, 0.0, 0.0],
        world_from_clip: view.clip_from_world.inverse().to_cols_array(),
        shadow_params: [
            shadow::SHADOW_MAP_SIZE as f32,
            view.shadow_depth_bias,
            0.0,
            0.0,
        ],
    }
}
