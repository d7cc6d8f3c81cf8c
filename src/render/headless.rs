//! Rendering without a window: the scene drawn into an offscreen target and read back as a
//! [`Picture`]. Tests, `bvh-studio render` and image sequences go through here; sequences keep
//! two frames in flight so the CPU prepares one while the GPU draws the other.

use ash::vk;

use crate::render::context::{ContextOptions, GpuContext};
use crate::render::draw::{SceneTarget, record_scene};
use crate::render::frame::{FrameRing, RingSlot};
use crate::render::offscreen::{OFFSCREEN_COLOR_FORMAT, OffscreenTarget};
use crate::render::overlay::{Overlay, OverlayFrame, OverlayTargets};
use crate::render::picture::Picture;
use crate::render::pipelines::ScenePipelines;
use crate::render::{RenderError, started};
use crate::scene::SceneView;

/// Frames a headless renderer keeps in flight.
const FRAMES_IN_FLIGHT: usize = 2;

/// The GPU objects of a headless renderer, dropped before the context (the ring first, so
/// that frames in flight finish before anything they use goes).
struct Resources {
    ring: FrameRing,
    target: OffscreenTarget,
    pipelines: ScenePipelines,
    overlay: Overlay,
}

/// Renders [`SceneView`]s to pictures of a fixed size.
pub struct HeadlessRenderer {
    resources: Option<Resources>,
    context: GpuContext,
}

impl HeadlessRenderer {
    /// A renderer for pictures of `width` x `height` pixels.
    pub fn new(
        options: &ContextOptions,
        width: u32,
        height: u32,
    ) -> Result<HeadlessRenderer, RenderError> {
        let context = GpuContext::new(options)?;
        let target = OffscreenTarget::new(&context, vk::Extent2D { width, height })?;
        let pipelines = ScenePipelines::new(
            &context,
            target.render_pass(),
            target.samples,
            FRAMES_IN_FLIGHT,
        )?;
        // On failure, what was made so far drops before the context (locals drop in reverse).
        let ring = FrameRing::new(&context, FRAMES_IN_FLIGHT, Some(target.picture_bytes()))?;
        let overlay = Overlay::new(
            &context,
            &OverlayTargets {
                views: &[target.output_view()],
                format: OFFSCREEN_COLOR_FORMAT,
                extent: target.extent,
                initial_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                final_layout: vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            },
            FRAMES_IN_FLIGHT,
        )?;
        Ok(HeadlessRenderer {
            resources: Some(Resources {
                ring,
                target,
                pipelines,
                overlay,
            }),
            context,
        })
    }

    /// The device rendering the pictures.
    pub fn device_name(&self) -> &str {
        self.context.device_name()
    }

    /// Validation messages reported so far (empty unless validation is on).
    pub fn validation_messages(&self) -> Vec<String> {
        self.context.validation_log().messages()
    }

    /// The validation log itself, which outlives the renderer (to check its destruction).
    pub fn validation_log(&self) -> crate::render::ValidationLog {
        self.context.validation_log().clone()
    }

    /// Draws `view` with the egui layer `overlay` on top, and reads the picture back.
    pub fn render_with_overlay(
        &mut self,
        view: &SceneView,
        overlay: &mut OverlayFrame,
    ) -> Result<Picture, RenderError> {
        let context = &self.context;
        let resources = started(&mut self.resources)?;
        // Texture uploads wait on the queue: before recording.
        resources.overlay.upload_textures(context, overlay)?;
        let index = resources.ring.next_index();
        if resources.ring.wait_for(context, index)?.is_some() {
            return Err(RenderError::Unsupported(
                "an overlay frame while a sequence is in flight",
            ));
        }
        Self::record_and_submit(context, resources, view, 0, Some(overlay))?;
        resources.ring.wait_for(context, index)?;
        let picture = read_picture(&resources.target, resources.ring.slot(index))?;
        resources.overlay.free_textures(overlay)?;
        Ok(picture)
    }

    /// Draws `view` and reads the picture back.
    pub fn render(&mut self, view: &SceneView) -> Result<Picture, RenderError> {
        let mut picture = None;
        self.render_sequence(
            1,
            |_| view.clone(),
            |_, rendered| {
                picture = Some(rendered);
                Ok(())
            },
        )?;
        picture.ok_or(RenderError::Unsupported("a frame that was never read back"))
    }

    /// Draws `count` frames, `view_at(frame)` each, and hands every picture to
    /// `on_picture(frame, picture)` in order, with frames in flight overlapping.
    pub fn render_sequence<E: From<RenderError>>(
        &mut self,
        count: usize,
        mut view_at: impl FnMut(usize) -> SceneView,
        mut on_picture: impl FnMut(usize, Picture) -> Result<(), E>,
    ) -> Result<(), E> {
        let context = &self.context;
        let resources = started(&mut self.resources)?;
        for frame in 0..count {
            let index = resources.ring.next_index();
            if let Some(finished) = resources.ring.wait_for(context, index)? {
                let picture = read_picture(&resources.target, resources.ring.slot(index))?;
                on_picture(finished, picture)?;
            }
            let view = view_at(frame);
            Self::record_and_submit(context, resources, &view, frame, None)?;
        }
        // Read back what is still in flight, oldest first.
        for step in 0..resources.ring.len() {
            let index = (resources.ring.next_index() + step) % resources.ring.len();
            if let Some(finished) = resources.ring.wait_for(context, index)? {
                let picture = read_picture(&resources.target, resources.ring.slot(index))?;
                on_picture(finished, picture)?;
            }
        }
        Ok(())
    }

    /// Does the CPU side of a frame of `view` (instance upload, uniforms, command recording)
    /// without submitting it, to measure what a frame costs the CPU. The next frame records
    /// over it.
    pub fn record_without_submitting(&mut self, view: &SceneView) -> Result<(), RenderError> {
        let context = &self.context;
        let resources = started(&mut self.resources)?;
        let (_, command_buffer) = Self::begin_and_record(context, resources, view)?;
        // SAFETY: the command buffer is recording (begun above) and is never submitted.
        unsafe { context.device.end_command_buffer(command_buffer) }
            .map_err(|result| RenderError::vulkan(result, "ending a frame"))
    }

    /// Begins the next ring slot and records `view`'s scene into it.
    fn begin_and_record(
        context: &GpuContext,
        resources: &mut Resources,
        view: &SceneView,
    ) -> Result<(usize, vk::CommandBuffer), RenderError> {
        let index = resources.ring.begin(context)?;
        let target = &resources.target;
        let command_buffer = record_scene(
            context,
            &mut resources.ring,
            index,
            &mut resources.pipelines,
            view,
            SceneTarget::whole(target.render_pass(), target.framebuffer, target.extent),
        )?;
        Ok((index, command_buffer))
    }

    fn record_and_submit(
        context: &GpuContext,
        resources: &mut Resources,
        view: &SceneView,
        frame: usize,
        overlay: Option<&OverlayFrame>,
    ) -> Result<(), RenderError> {
        let (index, command_buffer) = Self::begin_and_record(context, resources, view)?;
        let target = &resources.target;
        if let Some(overlay) = overlay {
            resources
                .overlay
                .cmd_draw(&context.device, command_buffer, 0, overlay)?;
        }
        let readback =
            resources
                .ring
                .slot(index)
                .readback
                .as_ref()
                .ok_or(RenderError::Unsupported(
                    "a headless frame without readback",
                ))?;
        target.cmd_copy_to(&context.device, command_buffer, readback);
        resources.ring.submit(context, index, frame)
    }
}

fn read_picture(target: &OffscreenTarget, slot: &RingSlot) -> Result<Picture, RenderError> {
    let readback = slot.readback.as_ref().ok_or(RenderError::Unsupported(
        "a headless frame without readback",
    ))?;
    Ok(Picture {
        width: target.extent.width,
        height: target.extent.height,
        rgba: target.read_rgba(readback)?,
    })
}

impl Drop for HeadlessRenderer {
    fn drop(&mut self) {
        // SAFETY: waiting for the device makes dropping everything made from it safe.
        unsafe {
            let _ = self.context.device.device_wait_idle();
        }
        // The ring waits for its frames, then everything is freed, before the context.
        drop(self.resources.take());
    }
}
