//! The window's swapchain and everything sized with it: a view, a scene framebuffer and a
//! "rendered" semaphore per image, plus the scene pass's multisampled colour and depth images.
//! It is replaced whole when the window changes size or the surface reports it out of date.

use ash::vk;

use crate::render::RenderError;
use crate::render::context::{GpuContext, GpuHandle, Presentation};
use crate::render::offscreen::{SceneAttachments, create_framebuffer};

/// The sRGB surface formats the renderer draws into, best first (the shaders write linear
/// colour and rely on the format to encode it).
const WANTED_FORMATS: [vk::Format; 2] = [vk::Format::B8G8R8A8_SRGB, vk::Format::R8G8B8A8_SRGB];

fn presentation(context: &GpuContext) -> Result<&Presentation, RenderError> {
    context
        .presentation
        .as_ref()
        .ok_or(RenderError::Unsupported(
            "presenting from a context without a window",
        ))
}

/// The sRGB format of the window's surface the renderer will draw into.
pub(crate) fn choose_surface_format(
    context: &GpuContext,
) -> Result<vk::SurfaceFormatKHR, RenderError> {
    let presentation = presentation(context)?;
    // SAFETY: a plain query; the surface belongs to the context's instance.
    let formats = unsafe {
        presentation
            .surface_functions
            .get_physical_device_surface_formats(context.physical_device, presentation.surface)
    }
    .map_err(|result| RenderError::vulkan(result, "listing surface formats"))?;
    WANTED_FORMATS
        .iter()
        .find_map(|wanted| {
            formats.iter().copied().find(|format| {
                format.format == *wanted && format.color_space == vk::ColorSpaceKHR::SRGB_NONLINEAR
            })
        })
        .ok_or(RenderError::Unsupported("an sRGB swapchain format"))
}

/// How the swapchain's images are laid out and drawn.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SwapchainLayout {
    /// The surface format of the images.
    pub surface_format: vk::SurfaceFormatKHR,
    /// The depth format of the scene pass.
    pub depth_format: vk::Format,
    /// Samples per pixel of the scene pass.
    pub samples: vk::SampleCountFlags,
    /// The scene pass that the framebuffers are made for.
    pub scene_pass: vk::RenderPass,
}

/// A swapchain with its per-image views, framebuffers and semaphores.
pub(crate) struct Swapchain {
    /// The Vulkan handle.
    pub raw: vk::SwapchainKHR,
    /// Size of its images in pixels.
    pub extent: vk::Extent2D,
    /// A view of each image.
    pub views: Vec<vk::ImageView>,
    /// The scene framebuffer drawing into each image.
    pub framebuffers: Vec<vk::Framebuffer>,
    /// Signalled when the frame drawn into each image is ready to present.
    pub rendered: Vec<vk::Semaphore>,
    _attachments: SceneAttachments,
    functions: ash::khr::swapchain::Device,
    gpu: GpuHandle,
}

impl Swapchain {
    /// A swapchain for the context's window at `wanted` pixels (the surface may insist on
    /// another size), replacing `old` if given. `None` when the window has no area (minimised).
    pub(crate) fn new(
        context: &GpuContext,
        layout: &SwapchainLayout,
        wanted: vk::Extent2D,
        old: Option<&Swapchain>,
    ) -> Result<Option<Swapchain>, RenderError> {
        let presentation = presentation(context)?;
        if wanted.width == 0 || wanted.height == 0 {
            // The window has no area (minimised): there is nothing to draw into.
            return Ok(None);
        }
        // SAFETY: a plain query; the surface belongs to the context's instance.
        let capabilities = unsafe {
            presentation
                .surface_functions
                .get_physical_device_surface_capabilities(
                    context.physical_device,
                    presentation.surface,
                )
        }
        .map_err(|result| RenderError::vulkan(result, "reading the surface's capabilities"))?;
        let extent = if capabilities.current_extent.width != u32::MAX {
            capabilities.current_extent
        } else {
            vk::Extent2D {
                width: wanted.width.clamp(
                    capabilities.min_image_extent.width,
                    capabilities.max_image_extent.width,
                ),
                height: wanted.height.clamp(
                    capabilities.min_image_extent.height,
                    capabilities.max_image_extent.height,
                ),
            }
        };
        if extent.width == 0 || extent.height == 0 {
            return Ok(None);
        }
        let mut image_count = capabilities.min_image_count + 1;
        if capabilities.max_image_count > 0 {
            image_count = image_count.min(capabilities.max_image_count);
        }
        let composite_alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|mode| capabilities.supported_composite_alpha.contains(*mode))
        .ok_or(RenderError::Unsupported("any composite alpha mode"))?;
        if !capabilities
            .supported_usage_flags
            .contains(vk::ImageUsageFlags::COLOR_ATTACHMENT)
        {
            return Err(RenderError::Unsupported(
                "drawing into swapchain images (colour attachment usage)",
            ));
        }
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(presentation.surface)
            .min_image_count(image_count)
            .image_format(layout.surface_format.format)
            .image_color_space(layout.surface_format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::COLOR_ATTACHMENT)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(capabilities.current_transform)
            .composite_alpha(composite_alpha)
            // FIFO is always there: it paces frames to the display's refresh rate.
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true)
            .old_swapchain(old.map_or(vk::SwapchainKHR::null(), |old| old.raw));
        let functions = presentation.swapchain_functions.clone();
        context.step("creating the swapchain")?;
        // SAFETY: the surface belongs to this device's instance; the old swapchain, if any,
        // is retired by this call and destroyed by its owner once idle.
        let raw = unsafe { functions.create_swapchain(&info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating the swapchain"))?;
        let attachments = match SceneAttachments::new(
            context,
            extent,
            layout.surface_format.format,
            layout.samples,
            layout.depth_format,
        ) {
            Ok(attachments) => attachments,
            Err(error) => {
                // SAFETY: the swapchain is unused.
                unsafe { functions.destroy_swapchain(raw, None) };
                return Err(error);
            }
        };
        let mut swapchain = Swapchain {
            raw,
            extent,
            views: Vec::new(),
            framebuffers: Vec::new(),
            rendered: Vec::new(),
            _attachments: attachments,
            functions,
            gpu: context.handle(),
        };
        // From here on, a failure drops the swapchain, which destroys what was made.
        swapchain.create_per_image(context, layout)?;
        Ok(Some(swapchain))
    }

    fn create_per_image(
        &mut self,
        context: &GpuContext,
        layout: &SwapchainLayout,
    ) -> Result<(), RenderError> {
        let device = &context.device;
        // SAFETY: a plain query on a swapchain of this device.
        let images = unsafe { self.functions.get_swapchain_images(self.raw) }
            .map_err(|result| RenderError::vulkan(result, "listing swapchain images"))?;
        for image in images {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(layout.surface_format.format)
                .subresource_range(vk::ImageSubresourceRange {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    base_mip_level: 0,
                    level_count: 1,
                    base_array_layer: 0,
                    layer_count: 1,
                });
            context.step("creating a swapchain view")?;
            // SAFETY: the image belongs to this device's swapchain and outlives the view.
            let view = unsafe { device.create_image_view(&view_info, None) }
                .map_err(|result| RenderError::vulkan(result, "creating a swapchain view"))?;
            self.views.push(view);
            let views = self._attachments.views(view);
            let framebuffer = create_framebuffer(context, layout.scene_pass, &views, self.extent)?;
            self.framebuffers.push(framebuffer);
            context.step("creating a semaphore")?;
            // SAFETY: a valid device and create info.
            let semaphore =
                unsafe { device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }
                    .map_err(|result| RenderError::vulkan(result, "creating a semaphore"))?;
            self.rendered.push(semaphore);
        }
        Ok(())
    }

    /// The functions of `VK_KHR_swapchain` on this device.
    pub(crate) fn functions(&self) -> &ash::khr::swapchain::Device {
        &self.functions
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        let device = self.gpu.device();
        // SAFETY: the owner drops the swapchain once the device is idle, so no frame uses
        // its framebuffers, views or semaphores; the attachments are dropped after this.
        unsafe {
            for &semaphore in &self.rendered {
                device.destroy_semaphore(semaphore, None);
            }
            for &framebuffer in &self.framebuffers {
                device.destroy_framebuffer(framebuffer, None);
            }
            for &view in &self.views {
                device.destroy_image_view(view, None);
            }
            self.functions.destroy_swapchain(self.raw, None);
        }
    }
}
