//! Buffers and images with their memory, created through the context's allocator and
//! destroyed by consuming them, so a destroyed resource cannot be used again.

use ash::vk;
use gpu_allocator::MemoryLocation;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};

use crate::render::RenderError;
use crate::render::context::{GpuContext, GpuHandle};

/// Memory from the context's allocator for a resource with these requirements.
fn allocate(
    context: &GpuHandle,
    requirements: vk::MemoryRequirements,
    location: MemoryLocation,
    linear: bool,
    name: &str,
) -> Result<Allocation, RenderError> {
    context
        .allocator()?
        .allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })
        .map_err(|error| RenderError::Allocation(error.to_string()))
}

/// A buffer and its memory, freed on drop (the GPU must be done with it by then).
pub(crate) struct Buffer {
    /// The Vulkan handle.
    pub(crate) raw: vk::Buffer,
    /// Size in bytes.
    pub(crate) size: u64,
    allocation: Option<Allocation>,
    gpu: GpuHandle,
}

impl Buffer {
    /// A buffer of `size` bytes (at least one) for `usage`, in `location`.
    pub(crate) fn new(
        context: &GpuContext,
        size: u64,
        usage: vk::BufferUsageFlags,
        location: MemoryLocation,
        name: &str,
    ) -> Result<Buffer, RenderError> {
        let size = size.max(1);
        let info = vk::BufferCreateInfo::default()
            .size(size)
            .usage(usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        let device = &context.device;
        context.step("creating a buffer")?;
        // SAFETY: a valid device and create info.
        let raw = unsafe { device.create_buffer(&info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating a buffer"))?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.get_buffer_memory_requirements(raw) };
        let gpu = context.handle();
        let allocation = match context
            .step("allocating buffer memory")
            .and_then(|()| allocate(&gpu, requirements, location, true, name))
        {
            Ok(allocation) => allocation,
            Err(error) => {
                // SAFETY: the buffer is unused and has no memory bound.
                unsafe { device.destroy_buffer(raw, None) };
                return Err(error);
            }
        };
        // SAFETY: the allocation satisfies the buffer's requirements and is bound once.
        let bound =
            unsafe { device.bind_buffer_memory(raw, allocation.memory(), allocation.offset()) };
        let buffer = Buffer {
            raw,
            size,
            allocation: Some(allocation),
            gpu,
        };
        bound.map_err(|result| RenderError::vulkan(result, "binding buffer memory"))?;
        Ok(buffer)
    }

    /// Copies `data` to the start of a host-visible buffer.
    pub(crate) fn write<T: bytemuck::Pod>(&mut self, data: &[T]) -> Result<(), RenderError> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let mapped = self
            .allocation
            .as_mut()
            .and_then(Allocation::mapped_slice_mut)
            .ok_or_else(|| RenderError::Allocation("the buffer is not host-visible".into()))?;
        let target = mapped
            .get_mut(..bytes.len())
            .ok_or_else(|| RenderError::Allocation("data larger than the buffer".into()))?;
        target.copy_from_slice(bytes);
        Ok(())
    }

    /// The contents of a host-visible buffer.
    pub(crate) fn bytes(&self) -> Result<&[u8], RenderError> {
        self.allocation
            .as_ref()
            .and_then(Allocation::mapped_slice)
            .ok_or_else(|| RenderError::Allocation("the buffer is not host-visible".into()))
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: the owner drops a buffer only once the GPU no longer uses it (frames keep
        // theirs in their ring slot until the slot's fence has passed).
        unsafe { self.gpu.device().destroy_buffer(self.raw, None) };
        if let (Some(allocation), Ok(mut allocator)) =
            (self.allocation.take(), self.gpu.allocator())
        {
            let _ = allocator.free(allocation);
        }
    }
}

/// What an [`Image`] is made for.
pub(crate) struct ImageDescription {
    /// Width and height in pixels.
    pub extent: vk::Extent2D,
    /// Pixel format.
    pub format: vk::Format,
    /// Ways the image is used.
    pub usage: vk::ImageUsageFlags,
    /// Samples per pixel.
    pub samples: vk::SampleCountFlags,
    /// Mip levels.
    pub mip_levels: u32,
    /// Color or depth.
    pub aspect: vk::ImageAspectFlags,
}

/// A 2D image, its memory and a view of all its mip levels, freed on drop.
pub(crate) struct Image {
    /// The Vulkan handle.
    pub(crate) raw: vk::Image,
    /// A view of the whole image.
    pub(crate) view: vk::ImageView,
    allocation: Option<Allocation>,
    gpu: GpuHandle,
}

impl Image {
    /// A device-local image.
    pub(crate) fn new(
        context: &GpuContext,
        description: &ImageDescription,
        name: &str,
    ) -> Result<Image, RenderError> {
        let device = &context.device;
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(description.format)
            .extent(vk::Extent3D {
                width: description.extent.width,
                height: description.extent.height,
                depth: 1,
            })
            .mip_levels(description.mip_levels)
            .array_layers(1)
            .samples(description.samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(description.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        context.step("creating an image")?;
        // SAFETY: a valid device and create info.
        let raw = unsafe { device.create_image(&info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating an image"))?;
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.get_image_memory_requirements(raw) };
        let gpu = context.handle();
        let allocation = match context
            .step("allocating image memory")
            .and_then(|()| allocate(&gpu, requirements, MemoryLocation::GpuOnly, false, name))
        {
            Ok(allocation) => allocation,
            Err(error) => {
                // SAFETY: the image is unused and has no memory bound.
                unsafe { device.destroy_image(raw, None) };
                return Err(error);
            }
        };
        // SAFETY: the allocation satisfies the image's requirements and is bound once.
        let bound =
            unsafe { device.bind_image_memory(raw, allocation.memory(), allocation.offset()) };
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(description.format)
            .subresource_range(vk::ImageSubresourceRange {
                aspect_mask: description.aspect,
                base_mip_level: 0,
                level_count: description.mip_levels,
                base_array_layer: 0,
                layer_count: 1,
            });
        // Owned from here on, so that a failure below frees what exists.
        let mut image = Image {
            raw,
            view: vk::ImageView::null(),
            allocation: Some(allocation),
            gpu,
        };
        bound.map_err(|result| RenderError::vulkan(result, "binding image memory"))?;
        context.step("creating an image view")?;
        // SAFETY: the image has memory bound and the view matches its format and levels.
        image.view = unsafe { device.create_image_view(&view_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating an image view"))?;
        Ok(image)
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: the owner drops an image only once the GPU no longer uses it; destroying a
        // null view is allowed.
        unsafe {
            self.gpu.device().destroy_image_view(self.view, None);
            self.gpu.device().destroy_image(self.raw, None);
        }
        if let (Some(allocation), Ok(mut allocator)) =
            (self.allocation.take(), self.gpu.allocator())
        {
            let _ = allocator.free(allocation);
        }
    }
}
