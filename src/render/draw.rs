//! Recording one frame's scene, the same for the window and the headless path: the frame's
//! instances and uniforms are written into its ring slot, then the shadow pass and the scene
//! pass are recorded into the slot's command buffer.

use ash::vk;

use crate::render::context::GpuContext;
use crate::render::frame::{FrameRing, upload_instances};
use crate::render::pipelines::{InstanceBatch, Mesh, ScenePipelines};
use crate::render::{RenderError, frame_uniforms};
use crate::scene::SceneView;

/// Where the scene pass of a frame draws.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SceneTarget {
    /// The scene render pass the pipelines were made for (or one compatible with it).
    pub render_pass: vk::RenderPass,
    /// The framebuffer of this frame's images.
    pub framebuffer: vk::Framebuffer,
    /// Their size.
    pub extent: vk::Extent2D,
    /// The part of them the scene is drawn into (all of them, or the window's viewport
    /// between the panels); the rest is cleared.
    pub viewport: vk::Rect2D,
}

impl SceneTarget {
    /// A target drawn over all of `extent`.
    pub(crate) fn whole(
        render_pass: vk::RenderPass,
        framebuffer: vk::Framebuffer,
        extent: vk::Extent2D,
    ) -> SceneTarget {
        SceneTarget {
            render_pass,
            framebuffer,
            extent,
            viewport: vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent,
            },
        }
    }
}

/// Uploads `view` into ring slot `index` (begun, its frame finished) and records its shadow
/// and scene passes into the slot's command buffer, which is returned.
pub(crate) fn record_scene(
    context: &GpuContext,
    ring: &mut FrameRing,
    index: usize,
    pipelines: &mut ScenePipelines,
    view: &SceneView,
    target: SceneTarget,
) -> Result<vk::CommandBuffer, RenderError> {
    let slot = ring.slot_mut(index);
    let limb_count = upload_instances(context, slot, |slot| &mut slot.limbs, &view.limbs)?;
    let sphere_count = upload_instances(context, slot, |slot| &mut slot.spheres, &view.spheres)?;
    pipelines.write_frame(index, &frame_uniforms(view))?;
    let slot = ring.slot(index);
    let batches = [
        InstanceBatch {
            mesh: Mesh::Cube,
            instances: &slot.limbs,
            count: limb_count,
        },
        InstanceBatch {
            mesh: Mesh::Sphere,
            instances: &slot.spheres,
            count: sphere_count,
        },
    ];
    let device = &context.device;
    let command_buffer = slot.command_buffer;
    // The thin lines of links that vary in length come last among the limbs and cast no
    // shadow.
    let shadow_limbs = u32::try_from(view.shadow_casting_limbs)
        .map_or(limb_count, |casting| casting.min(limb_count));
    let shadow_batches = [
        InstanceBatch {
            mesh: Mesh::Cube,
            instances: &slot.limbs,
            count: shadow_limbs,
        },
        InstanceBatch {
            mesh: Mesh::Sphere,
            instances: &slot.spheres,
            count: sphere_count,
        },
    ];
    pipelines.cmd_draw_shadows(device, command_buffer, index, &shadow_batches);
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
    // SAFETY: recording into the slot's command buffer, begun by the ring; the framebuffer
    // was made for the render pass, and the pipelines for a compatible one.
    unsafe { device.cmd_begin_render_pass(command_buffer, &begin, vk::SubpassContents::INLINE) };
    pipelines.cmd_draw(device, command_buffer, index, target.viewport, &batches);
    // SAFETY: closes the render pass begun above.
    unsafe { device.cmd_end_render_pass(command_buffer) };
    Ok(command_buffer)
}
