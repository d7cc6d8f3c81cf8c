//! The sun's shadow map: a depth image the limbs are drawn into from the sun, then sampled by
//! the floor and limb shaders with hand-made percentage-closer filtering.

use ash::vk;

use crate::render::RenderError;
use crate::render::context::GpuContext;
use crate::render::memory::{Image, ImageDescription};
use crate::render::owned::Owned;

/// Texels along each side of the shadow map.
pub(crate) const SHADOW_MAP_SIZE: u32 = 2048;

/// The shadow map image, its render pass, framebuffer and the sampler that reads it, each
/// destroyed as it drops (in this order) once no pending command buffer uses them.
pub(crate) struct ShadowMap {
    /// Nearest-texel sampler (filtering happens in the shader).
    pub sampler: Owned<vk::Sampler>,
    /// The framebuffer of the image.
    pub framebuffer: Owned<vk::Framebuffer>,
    /// Clears depth, draws casters, leaves the image ready for sampling.
    pub render_pass: Owned<vk::RenderPass>,
    /// The depth image (sampled after the shadow pass).
    pub image: Image,
}

fn sampled_depth_format(context: &GpuContext) -> Result<vk::Format, RenderError> {
    [vk::Format::D32_SFLOAT, vk::Format::D16_UNORM]
        .into_iter()
        .find(|&format| {
            // SAFETY: a plain query on the context's physical device.
            let features = unsafe {
                context
                    .instance
                    .get_physical_device_format_properties(context.physical_device, format)
            }
            .optimal_tiling_features;
            features.contains(
                vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT
                    | vk::FormatFeatureFlags::SAMPLED_IMAGE,
            )
        })
        .ok_or(RenderError::Unsupported(
            "a depth format that can be sampled",
        ))
}

impl ShadowMap {
    /// A square shadow map of [`SHADOW_MAP_SIZE`] texels.
    pub(crate) fn new(context: &GpuContext) -> Result<ShadowMap, RenderError> {
        let device = &context.device;
        let format = sampled_depth_format(context)?;
        let extent = vk::Extent2D {
            width: SHADOW_MAP_SIZE,
            height: SHADOW_MAP_SIZE,
        };
        let image = Image::new(
            context,
            &ImageDescription {
                extent,
                format,
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED,
                samples: vk::SampleCountFlags::TYPE_1,
                mip_levels: 1,
                aspect: vk::ImageAspectFlags::DEPTH,
            },
            "shadow map",
        )?;
        let attachment = [vk::AttachmentDescription::default()
            .format(format)
            .samples(vk::SampleCountFlags::TYPE_1)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
            .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
            .initial_layout(vk::ImageLayout::UNDEFINED)
            .final_layout(vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL)];
        let depth_reference = vk::AttachmentReference {
            attachment: 0,
            layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
        };
        let subpass = [vk::SubpassDescription::default()
            .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
            .depth_stencil_attachment(&depth_reference)];
        let depth_stages = vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
            | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
        let dependencies = [
            // The previous frame's sampling finishes before the map is drawn again.
            vk::SubpassDependency::default()
                .src_subpass(vk::SUBPASS_EXTERNAL)
                .dst_subpass(0)
                .src_stage_mask(vk::PipelineStageFlags::FRAGMENT_SHADER)
                .dst_stage_mask(depth_stages)
                .src_access_mask(vk::AccessFlags::SHADER_READ)
                .dst_access_mask(vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE),
            // The map is written before the scene pass samples it.
            vk::SubpassDependency::default()
                .src_subpass(0)
                .dst_subpass(vk::SUBPASS_EXTERNAL)
                .src_stage_mask(depth_stages)
                .dst_stage_mask(vk::PipelineStageFlags::FRAGMENT_SHADER)
                .src_access_mask(vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE)
                .dst_access_mask(vk::AccessFlags::SHADER_READ),
        ];
        let pass_info = vk::RenderPassCreateInfo::default()
            .attachments(&attachment)
            .subpasses(&subpass)
            .dependencies(&dependencies);
        let sampler_info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::NEAREST)
            .min_filter(vk::Filter::NEAREST)
            .mipmap_mode(vk::SamplerMipmapMode::NEAREST)
            .address_mode_u(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_v(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .address_mode_w(vk::SamplerAddressMode::CLAMP_TO_EDGE)
            .max_lod(0.0);
        context.step("creating the shadow pass")?;
        // SAFETY: a valid device; the create info and what it points at outlive the call.
        let render_pass = unsafe { device.create_render_pass(&pass_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating the shadow pass"))?;
        // Each object is owned as soon as it exists, so a failure destroys what came before.
        let render_pass = Owned::new(context, render_pass);
        let views = [image.view];
        let framebuffer_info = vk::FramebufferCreateInfo::default()
            .render_pass(render_pass.raw())
            .attachments(&views)
            .width(SHADOW_MAP_SIZE)
            .height(SHADOW_MAP_SIZE)
            .layers(1);
        context.step("creating the shadow framebuffer")?;
        // SAFETY: the view matches the render pass's attachment and outlives the framebuffer.
        let framebuffer = unsafe { device.create_framebuffer(&framebuffer_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating the shadow framebuffer"))?;
        let framebuffer = Owned::new(context, framebuffer);
        context.step("creating the shadow sampler")?;
        // SAFETY: a valid device and create info.
        let sampler = unsafe { device.create_sampler(&sampler_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating the shadow sampler"))?;
        Ok(ShadowMap {
            sampler: Owned::new(context, sampler),
            framebuffer,
            render_pass,
            image,
        })
    }

    /// Records the start of the shadow pass (depth cleared to the far plane).
    pub(crate) fn cmd_begin(&self, device: &ash::Device, command_buffer: vk::CommandBuffer) {
        let clear = [vk::ClearValue {
            depth_stencil: vk::ClearDepthStencilValue {
                depth: 1.0,
                stencil: 0,
            },
        }];
        let begin = vk::RenderPassBeginInfo::default()
            .render_pass(self.render_pass.raw())
            .framebuffer(self.framebuffer.raw())
            .render_area(vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent: vk::Extent2D {
                    width: SHADOW_MAP_SIZE,
                    height: SHADOW_MAP_SIZE,
                },
            })
            .clear_values(&clear);
        // SAFETY: recording outside any render pass into a command buffer in recording state.
        unsafe {
            device.cmd_begin_render_pass(command_buffer, &begin, vk::SubpassContents::INLINE)
        };
    }
}
