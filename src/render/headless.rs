//! Rendering without a window: the scene drawn into an offscreen target and read back as a
//! [`Picture`]. Tests, `bvh-studio render` and image sequences go through here.

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::render::context::{ContextOptions, GpuContext};
use crate::render::memory::Buffer;
use crate::render::offscreen::OffscreenTarget;
use crate::render::picture::Picture;
use crate::render::pipelines::{GpuLimb, ScenePipelines};
use crate::render::{RenderError, frame_uniforms};
use crate::scene::SceneView;

/// The GPU objects of a headless renderer, destroyed before the context.
struct Resources {
    target: OffscreenTarget,
    pipelines: ScenePipelines,
    limbs: Buffer,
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
        let pipelines = match ScenePipelines::new(&context, target.render_pass, target.samples, 1) {
            Ok(pipelines) => pipelines,
            Err(error) => {
                target.destroy(&context);
                return Err(error);
            }
        };
        let limbs = Self::limb_buffer(&context, 256);
        let limbs = match limbs {
            Ok(limbs) => limbs,
            Err(error) => {
                pipelines.destroy(&context);
                target.destroy(&context);
                return Err(error);
            }
        };
        Ok(HeadlessRenderer {
            resources: Some(Resources {
                target,
                pipelines,
                limbs,
            }),
            context,
        })
    }

    fn limb_buffer(context: &GpuContext, count: usize) -> Result<Buffer, RenderError> {
        Buffer::new(
            context,
            (count.max(1) * std::mem::size_of::<GpuLimb>()) as u64,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::CpuToGpu,
            "limb instances",
        )
    }

    /// The device rendering the pictures.
    pub fn device_name(&self) -> &str {
        &self.context.device_name
    }

    /// Validation messages reported so far (empty unless validation is on).
    pub fn validation_messages(&self) -> Vec<String> {
        self.context.validation_log().messages()
    }

    /// Draws `view` and reads the picture back.
    pub fn render(&mut self, view: &SceneView) -> Result<Picture, RenderError> {
        let context = &self.context;
        let resources = self
            .resources
            .as_mut()
            .ok_or(RenderError::Unsupported("rendering after a failed resize"))?;
        let limbs: Vec<GpuLimb> = view
            .limbs
            .iter()
            .map(|limb| GpuLimb {
                world_from_box: limb.world_from_box.to_cols_array(),
                color: limb.color.to_array(),
            })
            .collect();
        let needed = (limbs.len() * std::mem::size_of::<GpuLimb>()) as u64;
        if needed > resources.limbs.size {
            // The previous frame has finished: headless frames wait for their fence.
            let larger = Self::limb_buffer(context, limbs.len().next_power_of_two())?;
            std::mem::replace(&mut resources.limbs, larger).destroy(context);
        }
        resources.limbs.write(&limbs)?;
        resources.pipelines.write_frame(0, &frame_uniforms(view))?;
        let target = &resources.target;
        let pipelines = &resources.pipelines;
        let limb_buffer = &resources.limbs;
        let limb_count = limbs.len() as u32;
        context.submit_and_wait(|device, command_buffer| {
            let clear = [
                vk::ClearValue {
                    color: vk::ClearColorValue {
                        float32: [0.0, 0.0, 0.0, 1.0],
                    },
                },
                vk::ClearValue {
                    depth_stencil: vk::ClearDepthStencilValue {
                        depth: 1.0,
                        stencil: 0,
                    },
                },
                vk::ClearValue::default(),
            ];
            let begin = vk::RenderPassBeginInfo::default()
                .render_pass(target.render_pass)
                .framebuffer(target.framebuffer)
                .render_area(vk::Rect2D {
                    offset: vk::Offset2D { x: 0, y: 0 },
                    extent: target.extent,
                })
                .clear_values(&clear);
            pipelines.cmd_draw_shadows(device, command_buffer, 0, limb_buffer, limb_count);
            // SAFETY: recording into the frame's command buffer; the render pass and
            // framebuffer belong to the same target.
            unsafe {
                device.cmd_begin_render_pass(command_buffer, &begin, vk::SubpassContents::INLINE)
            };
            pipelines.cmd_draw(
                device,
                command_buffer,
                0,
                target.extent,
                limb_buffer,
                limb_count,
            );
            // SAFETY: closes the render pass begun above.
            unsafe { device.cmd_end_render_pass(command_buffer) };
            target.cmd_copy_to_readback(device, command_buffer);
        })?;
        Ok(Picture {
            width: target.extent.width,
            height: target.extent.height,
            rgba: target.read_rgba()?,
        })
    }
}

impl Drop for HeadlessRenderer {
    fn drop(&mut self) {
        // SAFETY: waiting for the device makes destroying its objects safe.
        unsafe {
            let _ = self.context.device.device_wait_idle();
        }
        if let Some(resources) = self.resources.take() {
            resources.limbs.destroy(&self.context);
            resources.pipelines.destroy(&self.context);
            resources.target.destroy(&self.context);
        }
    }
}
