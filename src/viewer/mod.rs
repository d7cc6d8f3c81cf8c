//! The viewer window: winit for the window and its events, egui for the interface, the
//! renderer for the scene. The interface reads the [`crate::session::Session`] and sends it
//! commands; nothing here changes the session any other way.

mod app;
pub mod compare_panel;
pub mod contact_bars;
pub mod curves_panel;
pub mod editor_panel;
pub mod export;
pub mod feet_panel;
pub mod graph_editor;
pub mod handle_overlay;
pub mod input;
pub mod joint_tree;
pub mod labels;
pub mod loading;
pub mod numbers;
pub mod panels;
pub mod pins_panel;
pub mod recovery;
pub mod redraw;
pub mod settings;
pub mod shortcuts;
pub mod skeleton_panel;
pub mod timeline;

use std::path::PathBuf;

use anyhow::Context as _;

/// How to start the viewer.
#[derive(Clone, Debug, Default)]
pub struct ViewerOptions {
    /// Files to open as characters; none shows the demo clip.
    pub files: Vec<PathBuf>,
    /// Turn on the Vulkan validation layer (required: starting fails without it).
    pub validation: bool,
    /// Pick the first device whose name contains this text.
    pub preferred_device: Option<String>,
    /// Make the first renderer report a lost device after this many frames (to test that
    /// the window recovers).
    pub simulate_device_loss_after_frames: Option<u64>,
    /// Make the first renderer's construction fail at this step (to test its failure paths).
    pub fail_at_step: Option<u64>,
    /// Make the first renderer fail one frame after this many, between acquiring its image
    /// and submitting it (to test that drawing goes on).
    pub simulate_frame_failure_after_frames: Option<u64>,
}

/// Opens the window and runs until it is closed.
pub fn run(options: ViewerOptions) -> anyhow::Result<()> {
    let event_loop = winit::event_loop::EventLoop::new().context(
        "cannot open a window: no display was found (is DISPLAY or WAYLAND_DISPLAY set?)",
    )?;
    let validation = options.validation;
    let mut app = app::App::new(
        options,
        settings::Settings::migrated_path(),
        settings::recovery_folder(),
    );
    event_loop
        .run_app(&mut app)
        .context("the window's event loop failed")?;
    let messages = app.validation_messages();
    if let Some(error) = app.fatal.take() {
        // What the layer saw on the way to the error (a renderer that failed to start).
        return match crate::render::validation_failure(messages) {
            Err(problems) if validation => Err(error.context(problems.to_string())),
            _ => Err(error),
        };
    }
    if validation {
        crate::render::validation_failure(messages)?;
    }
    Ok(())
}
