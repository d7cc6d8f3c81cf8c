//! The scene's render pass, and an offscreen target for it: a multisampled colour and depth
//! image resolved into an image that is copied into a host-visible buffer for reading back.

use ash::vk;

use crate::render::RenderError;
use crate::render::context::{GpuContext, GpuHandle};
use crate::render::memory::{Buffer, Image, ImageDescription};

/// Samples per pixel the renderer asks for.
pub(crate) const WANTED_SAMPLES: vk::SampleCountFlags = vk::SampleCountFlags::TYPE_4;

/// The colour format of offscreen renders (sRGB, so shaders write linear values).
pub(crate) const OFFSCREEN_COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_SRGB;

/// The best supported sample count up to [`WANTED_SAMPLES`] for colour and depth together.
pub(crate) fn choose_samples(context: &GpuContext) -> vk::SampleCountFlags {
    // SAFETY: a plain query on the context's physical device.
    let limits = unsafe {
        context
            .instance
            .get_physical_device_properties(context.physical_device)
    }
    .limits;
    let supported = limits.framebuffer_color_sample_counts & limits.framebuffer_depth_sample_counts;
    [vk::SampleCountFlags::TYPE_4, vk::SampleCountFlags::TYPE_2]
        .into_iter()
        .find(|&count| count.as_raw() <= WANTED_SAMPLES.as_raw() && supported.contains(count))
        .unwrap_or(vk::SampleCountFlags::TYPE_1)
}

/// The first depth format the device can use as a depth attachment.
pub(crate) fn choose_depth_format(context: &GpuContext) -> Result<vk::Format, RenderError> {
    [
        vk::Format::D32_SFLOAT,
        vk::Format::X8_D24_UNORM_PACK32,
        vk::Format::D16_UNORM,
    ]
    .into_iter()
    .find(|&format| {
        // SAFETY: a plain query on the context's physical device.
        let properties = unsafe {
            context
                .instance
                .get_physical_device_format_properties(context.physical_device, format)
        };
        properties
            .optimal_tiling_features
            .contains(vk::FormatFeatureFlags::DEPTH_STENCIL_ATTACHMENT)
    })
    .ok_or(RenderError::Unsupported("no depth attachment format"))
}

/// A framebuffer of `views` (which must match the pass's attachments and outlive it).
pub(crate) fn create_framebuffer(
    context: &GpuContext,
    render_pass: vk::RenderPass,
    views: &[vk::ImageView],
    extent: vk::Extent2D,
) -> Result<vk::Framebuffer, RenderError> {
    let info = vk::FramebufferCreateInfo::default()
        .render_pass(render_pass)
        .attachments(views)
        .width(extent.width)
        .height(extent.height)
        .layers(1);
    context.step("creating a framebuffer")?;
    // SAFETY: the caller passes views that match the render pass and outlive the framebuffer.
    unsafe { context.device.create_framebuffer(&info, None) }
        .map_err(|result| RenderError::vulkan(result, "creating a framebuffer"))
}

/// The dependency that makes a pass's colour output visible to the copy or presentation
/// that follows it.
pub(crate) fn output_written_dependency() -> vk::SubpassDependency {
    vk::SubpassDependency::default()
        .src_subpass(0)
        .dst_subpass(vk::SUBPASS_EXTERNAL)
        .src_stage_mask(vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT)
        .dst_stage_mask(vk::PipelineStageFlags::TRANSFER | vk::PipelineStageFlags::BOTTOM_OF_PIPE)
        .src_access_mask(vk::AccessFlags::COLOR_ATTACHMENT_WRITE)
        .dst_access_mask(vk::AccessFlags::TRANSFER_READ)
}

/// The scene's render pass: cleared colour and depth, multisampled when `samples` > 1 and then
/// resolved; the output ends in `final_layout`.
pub(crate) fn scene_render_pass(
    context: &GpuContext,
    color_format: vk::Format,
    depth_format: vk::Format,
    samples: vk::SampleCountFlags,
    final_layout: vk::ImageLayout,
) -> Result<vk::RenderPass, RenderError> {
    let multisampled = samples != vk::SampleCountFlags::TYPE_1;
    let color = vk::AttachmentDescription::default()
        .format(color_format)
        .samples(samples)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(if multisampled {
            vk::AttachmentStoreOp::DONT_CARE
        } else {
            vk::AttachmentStoreOp::STORE
        })
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(if multisampled {
            vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL
        } else {
            final_layout
        });
    let depth = vk::AttachmentDescription::default()
        .format(depth_format)
        .samples(samples)
        .load_op(vk::AttachmentLoadOp::CLEAR)
        .store_op(vk::AttachmentStoreOp::DONT_CARE)
        .stencil_load_op(vk::AttachmentLoadOp::DONT_CARE)
        .stencil_store_op(vk::AttachmentStoreOp::DONT_CARE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL);
    let resolve = vk::AttachmentDescription::default()
        .format(color_format)
        .samples(vk::SampleCountFlags::TYPE_1)
        .load_op(vk::AttachmentLoadOp::DONT_CARE)
        .store_op(vk::AttachmentStoreOp::STORE)
        .initial_layout(vk::ImageLayout::UNDEFINED)
        .final_layout(final_layout);
    let color_reference = [vk::AttachmentReference {
        attachment: 0,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let depth_reference = vk::AttachmentReference {
        attachment: 1,
        layout: vk::ImageLayout::DEPTH_STENCIL_ATTACHMENT_OPTIMAL,
    };
    let resolve_reference = [vk::AttachmentReference {
        attachment: 2,
        layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
    }];
    let mut subpass = vk::SubpassDescription::default()
        .pipeline_bind_point(vk::PipelineBindPoint::GRAPHICS)
        .color_attachments(&color_reference)
        .depth_stencil_attachment(&depth_reference);
    if multisampled {
        subpass = subpass.resolve_attachments(&resolve_reference);
    }
    let attachment_stages = vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT
        | vk::PipelineStageFlags::EARLY_FRAGMENT_TESTS
        | vk::PipelineStageFlags::LATE_FRAGMENT_TESTS;
    let dependencies = [
        // Earlier frames' attachment writes and reads finish before this frame writes.
        vk::SubpassDependency::default()
            .src_subpass(vk::SUBPASS_EXTERNAL)
            .dst_subpass(0)
            .src_stage_mask(attachment_stages | vk::PipelineStageFlags::TRANSFER)
            .dst_stage_mask(attachment_stages)
            .src_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE
                    | vk::AccessFlags::TRANSFER_READ,
            )
            .dst_access_mask(
                vk::AccessFlags::COLOR_ATTACHMENT_WRITE
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_READ
                    | vk::AccessFlags::DEPTH_STENCIL_ATTACHMENT_WRITE,
            ),
        output_written_dependency(),
    ];
    let attachments_all = [color, depth, resolve];
    let attachments = if multisampled {
        &attachments_all[..]
    } else {
        &attachments_all[..2]
    };
    let subpasses = [subpass];
    let info = vk::RenderPassCreateInfo::default()
        .attachments(attachments)
        .subpasses(&subpasses)
        .dependencies(&dependencies);
    context.step("creating the scene render pass")?;
    // SAFETY: a valid device; the infos and the arrays they point at outlive the call.
    unsafe { context.device.create_render_pass(&info, None) }
        .map_err(|result| RenderError::vulkan(result, "creating the scene render pass"))
}

/// The scene pass's own images for one output size: the multisampled colour image (when
/// multisampling) and the depth image. Their contents never outlive a frame.
pub(crate) struct SceneAttachments {
    /// The multisampled colour image, resolved into the output.
    pub multisampled_color: Option<Image>,
    /// The depth image.
    pub depth: Image,
}

impl SceneAttachments {
    /// Attachments of `extent` for an output of `color_format` drawn with `samples`.
    pub(crate) fn new(
        context: &GpuContext,
        extent: vk::Extent2D,
        color_format: vk::Format,
        samples: vk::SampleCountFlags,
        depth_format: vk::Format,
    ) -> Result<SceneAttachments, RenderError> {
        let multisampled_color = if samples != vk::SampleCountFlags::TYPE_1 {
            Some(Image::new(
                context,
                &ImageDescription {
                    extent,
                    format: color_format,
                    usage: vk::ImageUsageFlags::COLOR_ATTACHMENT
                        | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
                    samples,
                    mip_levels: 1,
                    aspect: vk::ImageAspectFlags::COLOR,
                },
                "multisampled colour",
            )?)
        } else {
            None
        };
        let depth = Image::new(
            context,
            &ImageDescription {
                extent,
                format: depth_format,
                usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
                    | vk::ImageUsageFlags::TRANSIENT_ATTACHMENT,
                samples,
                mip_levels: 1,
                aspect: vk::ImageAspectFlags::DEPTH,
            },
            "depth",
        )?;
        Ok(SceneAttachments {
            multisampled_color,
            depth,
        })
    }

    /// The framebuffer views, in the scene pass's attachment order, drawing into `output`.
    pub(crate) fn views(&self, output: vk::ImageView) -> Vec<vk::ImageView> {
        match &self.multisampled_color {
            Some(color) => vec![color.view, self.depth.view, output],
            None => vec![output, self.depth.view],
        }
    }
}

/// A render pass, destroyed on drop (pipelines made for it do not need it to live on).
pub(crate) struct RenderPass {
    /// The Vulkan handle.
    pub raw: vk::RenderPass,
    gpu: GpuHandle,
}

impl RenderPass {
    /// Takes ownership of `raw`, made on `context`'s device.
    pub(crate) fn new(context: &GpuContext, raw: vk::RenderPass) -> RenderPass {
        RenderPass {
            raw,
            gpu: context.handle(),
        }
    }
}

impl Drop for RenderPass {
    fn drop(&mut self) {
        // SAFETY: the owner drops the pass once no framebuffer or pending frame uses it.
        unsafe { self.gpu.device().destroy_render_pass(self.raw, None) };
    }
}

/// Colour and depth images, render pass and framebuffer of an offscreen render.
pub(crate) struct OffscreenTarget {
    /// Size in pixels.
    pub extent: vk::Extent2D,
    /// Samples per pixel.
    pub samples: vk::SampleCountFlags,
    /// The framebuffer of the images below.
    pub framebuffer: vk::Framebuffer,
    // Held for the framebuffer, which refers to them.
    _attachments: SceneAttachments,
    output: Image,
    render_pass: RenderPass,
    gpu: GpuHandle,
}

impl OffscreenTarget {
    /// A target of `extent` pixels.
    pub(crate) fn new(
        context: &GpuContext,
        extent: vk::Extent2D,
    ) -> Result<OffscreenTarget, RenderError> {
        if extent.width == 0 || extent.height == 0 || extent.width > 16384 || extent.height > 16384
        {
            return Err(RenderError::BadSize(extent.width, extent.height));
        }
        let samples = choose_samples(context);
        let depth_format = choose_depth_format(context)?;
        let output = Image::new(
            context,
            &ImageDescription {
                extent,
                format: OFFSCREEN_COLOR_FORMAT,
                usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
                samples: vk::SampleCountFlags::TYPE_1,
                mip_levels: 1,
                aspect: vk::ImageAspectFlags::COLOR,
            },
            "offscreen output",
        )?;
        let attachments = SceneAttachments::new(
            context,
            extent,
            OFFSCREEN_COLOR_FORMAT,
            samples,
            depth_format,
        )?;
        let render_pass = RenderPass::new(
            context,
            scene_render_pass(
                context,
                OFFSCREEN_COLOR_FORMAT,
                depth_format,
                samples,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            )?,
        );
        let framebuffer = create_framebuffer(
            context,
            render_pass.raw,
            &attachments.views(output.view),
            extent,
        )?;
        Ok(OffscreenTarget {
            extent,
            samples,
            framebuffer,
            _attachments: attachments,
            output,
            render_pass,
            gpu: context.handle(),
        })
    }

    /// The scene render pass for this target.
    pub(crate) fn render_pass(&self) -> vk::RenderPass {
        self.render_pass.raw
    }

    /// The single-sampled image the frame ends in (for layers drawn after the scene).
    pub(crate) fn output_view(&self) -> vk::ImageView {
        self.output.view
    }

    /// Bytes of one RGBA picture of this target.
    pub(crate) fn picture_bytes(&self) -> u64 {
        u64::from(self.extent.width) * u64::from(self.extent.height) * 4
    }

    /// Records the copy of the rendered image into `readback` (after the render pass).
    pub(crate) fn cmd_copy_to(
        &self,
        device: &ash::Device,
        command_buffer: vk::CommandBuffer,
        readback: &Buffer,
    ) {
        let region = vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: self.extent.width,
                height: self.extent.height,
                depth: 1,
            });
        let host_read = vk::BufferMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(readback.raw)
            .size(vk::WHOLE_SIZE);
        // SAFETY: recording into a command buffer in the recording state; the image is in
        // TRANSFER_SRC_OPTIMAL after the render pass and the buffer is large enough.
        unsafe {
            device.cmd_copy_image_to_buffer(
                command_buffer,
                self.output.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                readback.raw,
                &[region],
            );
            device.cmd_pipeline_barrier(
                command_buffer,
                vk::PipelineStageFlags::TRANSFER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[],
                &[host_read],
                &[],
            );
        }
    }

    /// The pixels copied into `readback`, as RGBA rows from the top (once the GPU is done).
    pub(crate) fn read_rgba(&self, readback: &Buffer) -> Result<Vec<u8>, RenderError> {
        let length = self.picture_bytes() as usize;
        readback
            .bytes()?
            .get(..length)
            .map(<[u8]>::to_vec)
            .ok_or_else(|| RenderError::Allocation("the readback buffer is too small".into()))
    }
}

impl Drop for OffscreenTarget {
    fn drop(&mut self) {
        // SAFETY: the owner drops the target only once the GPU is done with it; the images
        // and the pass the framebuffer refers to are dropped after it.
        unsafe {
            self.gpu
                .device()
                .destroy_framebuffer(self.framebuffer, None)
        };
    }
}
