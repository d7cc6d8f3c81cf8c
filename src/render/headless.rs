//! Rendering without a window: the scene drawn into an offscreen target and read back as a
//! [`Picture`]. Tests, `bvh-studio render` and image sequences go through here.

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::render::context::{ContextOptions, GpuContext};
use crate::render::memory::Buffer;
use crate::render::offscreen::OffscreenTarget;
use crate::render::picture::Picture;
use crate::render::pipelines::{GpuLimb, InstanceBatch, Mesh, ScenePipelines};
use crate::render::{RenderError, frame_uniforms};
use crate::scene::LimbInstance;
use crate::scene::SceneView;

/// The GPU objects of a headless renderer, destroyed before the context.
struct Resources {
    target: OffscreenTarget,
    pipelines: ScenePipelines,
    limbs: Buffer,
    spheres: Buffer,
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
        let buffers = Self::limb_buffer(&context, 256)
            .and_then(|limbs| Ok((limbs, Self::limb_buffer(&context, 256)?)));
        let (limbs, spheres) = match buffers {
            Ok(buffers) => buffers,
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
                spheres,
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
        let limb_count = upload_instances(context, &mut resources.limbs, &view.limbs)?;
        let sphere_count = upload_instances(context, &mut resources.spheres, &view.spheres)?;
        resources.pipelines.write_frame(0, &frame_uniforms(view))?;
        let target = &resources.target;
        let pipelines = &resources.pipelines;
        let batches = [
            InstanceBatch {
                mesh: Mesh::Cube,
                instances: &resources.limbs,
                count: limb_count,
            },
            InstanceBatch {
                mesh: Mesh::Sphere,
                instances: &resources.spheres,
                count: sphere_count,
            },
        ];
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
            pipelines.cmd_draw_shadows(device, command_buffer, 0, &batches);
            // SAFETY: recording into the frame's command buffer; the render pass and
            // framebuffer belong to the same target.
            unsafe {
                device.cmd_begin_render_pass(command_buffer, &begin, vk::SubpassContents::INLINE)
            };
            pipelines.cmd_draw(device, command_buffer, 0, target.extent, &batches);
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

/// Writes instances into `buffer`, growing it when needed (the GPU must be done with it);
/// returns how many were written.
fn upload_instances(
    context: &GpuContext,
    buffer: &mut Buffer,
    instances: &[LimbInstance],
) -> Result<u32, RenderError> {
    let gpu: Vec<GpuLimb> = instances
        .iter()
        .map(|instance| GpuLimb {
            world_from_box: instance.world_from_box.to_cols_array(),
            color: instance.color.to_array(),
        })
        .collect();
    let needed = std::mem::size_of_val(&gpu[..]) as u64;
    if needed > buffer.size {
        let larger = HeadlessRenderer::limb_buffer(context, gpu.len().next_power_of_two())?;
        std::mem::replace(buffer, larger).destroy(context);
    }
    buffer.write(&gpu)?;
    Ok(gpu.len() as u32)
}

impl Drop for HeadlessRenderer {
    fn drop(&mut self) {
        // SAFETY: waiting for the device makes destroying its objects safe.
        unsafe {
            let _ = self.context.device.device_wait_idle();
        }
        if let Some(resources) = self.resources.take() {
            resources.limbs.destroy(&self.context);
            resources.spheres.destroy(&self.context);
            resources.pipelines.destroy(&self.context);
            resources.target.destroy(&self.context);
        }
    }
}
