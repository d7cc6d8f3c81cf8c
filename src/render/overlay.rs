//! The egui layer: drawn with egui-ash-renderer over the resolved scene in a second render
//! pass of the same frame (egui draws single-sampled, the scene is multisampled).

use ash::vk;
use egui_ash_renderer::allocator::GpuAllocator;

use crate::render::RenderError;
use crate::render::context::{GpuContext, GpuHandle};
use crate::render::offscreen::{create_framebuffer, output_written_dependency};

/// What egui produced for one frame.
pub struct OverlayFrame {
    /// Tessellated shapes to draw.
    pub primitives: Vec<egui::ClippedPrimitive>,
    /// Texture changes to apply before drawing and after the frame.
    pub textures_delta: egui::TexturesDelta,
    /// Physical pixels per egui point.
    pub pixels_per_point: f32,
}

impl OverlayFrame {
    /// Runs `ui` in `context` for a screen of `width` x `height` pixels and tessellates it.
    pub fn run(
        context: &egui::Context,
        width: u32,
        height: u32,
        pixels_per_point: f32,
        ui: impl FnMut(&mut egui::Ui),
    ) -> OverlayFrame {
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(width as f32, height as f32) / pixels_per_point,
            )),
            ..Default::default()
        };
        context.set_pixels_per_point(pixels_per_point);
        let mut ui = ui;
        let mut output = context.run_ui(input.clone(), &mut ui);
        if context.cumulative_pass_nr() <= 1 {
            // egui sizes windows on their first frame and shows them on the next.
            let earlier = std::mem::take(&mut output.textures_delta);
            output = context.run_ui(input, &mut ui);
            let mut textures_delta = earlier;
            textures_delta.append(std::mem::take(&mut output.textures_delta));
            output.textures_delta = textures_delta;
        }
        Self::from_output(context, output)
    }

    /// Tessellates the output of a pass of `context`.
    pub fn from_output(context: &egui::Context, mut output: egui::FullOutput) -> OverlayFrame {
        OverlayFrame {
            primitives: context
                .tessellate(std::mem::take(&mut output.shapes), output.pixels_per_point),
            textures_delta: std::mem::take(&mut output.textures_delta),
            pixels_per_point: output.pixels_per_point,
        }
    }
}

impl Drop for OverlayFrame {
    fn drop(&mut self) {
        // A frame that was never drawn has nothing left to upload or free.
        self.textures_delta.clear();
    }
}

fn egui_error(error: egui_ash_renderer::RendererError) -> RenderError {
    RenderError::Overlay(error.to_string())
}

/// The egui renderer, the render pass it draws in and a framebuffer for each image it can
/// draw onto (one offscreen image, or every image of a swapchain).
pub(crate) struct Overlay {
    renderer: egui_ash_renderer::Renderer<GpuAllocator>,
    render_pass: vk::RenderPass,
    framebuffers: Vec<vk::Framebuffer>,
    extent: vk::Extent2D,
    gpu: GpuHandle,
}

/// The images an [`Overlay`] draws onto: views of sRGB colour images of one format and size.
pub(crate) struct OverlayTargets<'a> {
    /// One view per image.
    pub views: &'a [vk::ImageView],
    /// Their format.
    pub format: vk::Format,
    /// Their size.
    pub extent: vk::Extent2D,
    /// Their layout before the pass.
    pub initial_layout: vk::ImageLayout,
    /// Their layout after it.
    pub final_layout: vk::ImageLayout,
}

impl Overlay {
    /// An overlay drawing onto `targets`, with `frames_in_flight`.
    pub(crate) fn new(
        context: &GpuContext,
        targets: &OverlayTargets<'_>,
        frames_in_flight: usize,
    ) -> Result<Overlay, RenderError> {
        let device = &context.device;
        let attachment = [vk::AttachmentDescription::default()
            .format(targets.format)
            .samples(vk::SampleCountFlags::TYPE_1)
            .load_op(vk::AttachmentLoadOp::LOAD)
            .store_op(vk::AttachmentStoreOp::STORE)
            .initial_layout(targets.initial_layout)
            .final_layout(targets.final_layout)];
        let color_reference = [vk::AttachmentReference {
            attachment: 0,
            layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
        }];
        let subpass = [vk::SubpassDescription::default()
            .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
            .color_attachments(&color_reference)];
        let dependencies = [
            // The scene pass's resolve finishes before egui blends over it.
            vk::SubpassDependency::default()
                .src_subpass(vk::SUBPASS_EXTERNAL)
                .dst_subpass(0)
                .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
                .dst_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
                .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
                .dst_access_mask(
                    vk::AccessFlags::COLOR_ATTACHMENT_READ
                        | vk::AccessFlags::COLOR_ATTACHMENT_WRITE,
                ),
            // egui's pixels are written before they are copied or presented.
            output_written_dependency(),
        ];
        let pass_info = vk::RenderPassCreateInfo::default()
            .attachments(&attachment)
            .subpasses(&subpass)
            .dependencies(&dependencies);
        context.step("creating the overlay pass")?;
        // SAFETY: a valid device; the infos outlive the call.
        let render_pass = unsafe { device.create_render_pass(&pass_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating the overlay pass"))?;
        let renderer = context.step("creating the egui renderer").and_then(|()| {
            egui_ash_renderer::Renderer::with_gpu_allocator(
                context.shared_allocator(),
                device.clone(),
                egui_ash_renderer::RenderMode::RenderPass(render_pass),
                egui_ash_renderer::Options {
                    in_flight_frames: frames_in_flight,
                    enable_depth_test: false,
                    enable_depth_write: false,
                    // The target is sRGB: egui's shader writes linear colour.
                    srgb_framebuffer: true,
                },
            )
            .map_err(egui_error)
        });
        let renderer = match renderer {
            Ok(renderer) => renderer,
            Err(error) => {
                // SAFETY: the render pass is unused.
                unsafe { device.destroy_render_pass(render_pass, None) };
                return Err(error);
            }
        };
        let mut overlay = Overlay {
            renderer,
            render_pass,
            framebuffers: Vec::new(),
            extent: targets.extent,
            gpu: context.handle(),
        };
        // On failure the overlay drops and destroys what it made.
        overlay.set_targets(context, targets.views, targets.extent)?;
        Ok(overlay)
    }

    /// Draws onto `views` of `extent` from now on (same format and layouts as before), as
    /// after a swapchain was recreated. No frame in flight may use the old framebuffers.
    pub(crate) fn set_targets(
        &mut self,
        context: &GpuContext,
        views: &[vk::ImageView],
        extent: vk::Extent2D,
    ) -> Result<(), RenderError> {
        self.destroy_framebuffers();
        for view in views {
            let framebuffer = create_framebuffer(context, self.render_pass, &[*view], extent)?;
            self.framebuffers.push(framebuffer);
        }
        self.extent = extent;
        Ok(())
    }

    fn destroy_framebuffers(&mut self) {
        for framebuffer in self.framebuffers.drain(..) {
            // SAFETY: the caller guarantees no pending command buffer uses the framebuffers.
            unsafe { self.gpu.device().destroy_framebuffer(framebuffer, None) };
        }
    }

    /// Uploads the frame's new textures. It waits on the queue, so call it before recording.
    pub(crate) fn upload_textures(
        &mut self,
        context: &GpuContext,
        frame: &OverlayFrame,
    ) -> Result<(), RenderError> {
        for (id, deltas) in &frame.textures_delta.set {
            for delta in deltas {
                self.renderer
                    .set_texture(context.queue, context.command_pool, *id, delta)
                    .map_err(egui_error)?;
            }
        }
        Ok(())
    }

    /// Records the overlay pass drawing `frame` onto target `target` (after the scene pass).
    pub(crate) fn cmd_draw(
        &mut self,
        device: &ash::Device,
        command_buffer: vk::CommandBuffer,
        target: usize,
        frame: &OverlayFrame,
    ) -> Result<(), RenderError> {
        let framebuffer = *self
            .framebuffers
            .get(target)
            .ok_or(RenderError::Unsupported(
                "an overlay target that does not exist",
            ))?;
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(self.render_pass)
            .framebuffer(framebuffer)
            .render_area(vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent: self.extent,
            });
        // SAFETY: recording outside any render pass; the framebuffer belongs to this pass.
        unsafe {
            device.cmd_begin_render_pass(command_buffer, &begin, vk::SubpassContents::INLINE)
        };
        let drawn = self
            .renderer
            .cmd_draw(
                command_buffer,
                self.extent,
                frame.pixels_per_point,
                &frame.primitives,
            )
            .map_err(egui_error);
        // SAFETY: closes the pass begun above.
        unsafe { device.cmd_end_render_pass(command_buffer) };
        drawn
    }

    /// Frees the textures egui no longer needs; call once the frame has finished.
    pub(crate) fn free_textures(&mut self, frame: &mut OverlayFrame) -> Result<(), RenderError> {
        frame.textures_delta.set.clear();
        let ids: Vec<egui::TextureId> = frame.textures_delta.free.drain().collect();
        self.free_texture_ids(&ids)
    }

    /// Frees textures by id; call once no frame in flight draws them.
    pub(crate) fn free_texture_ids(&mut self, ids: &[egui::TextureId]) -> Result<(), RenderError> {
        for id in ids {
            self.renderer.free_texture(*id).map_err(egui_error)?;
        }
        Ok(())
    }
}

impl Drop for Overlay {
    fn drop(&mut self) {
        self.destroy_framebuffers();
        // SAFETY: the owner drops the overlay only once no pending command buffer uses it;
        // pipelines made for a render pass do not need it to live on, and egui's renderer is
        // dropped after this.
        unsafe {
            self.gpu
                .device()
                .destroy_render_pass(self.render_pass, None)
        };
    }
}
