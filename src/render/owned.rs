//! Small owning guards for Vulkan handles made from a device: each destroys its handle when
//! it drops, so a constructor that fails half way (`?`) destroys everything it made so far,
//! and a struct built from guards needs no `Drop` of its own.

use ash::vk;

use crate::render::context::{GpuContext, GpuHandle};

/// A handle that a device can destroy.
pub(crate) trait DeviceChild: Copy {
    /// Destroys `self` on `device`.
    ///
    /// # Safety
    /// `self` was made from `device`, is not null unless destroying null is allowed, and no
    /// pending GPU work uses it.
    unsafe fn destroy(self, device: &ash::Device);
}

macro_rules! device_child {
    ($handle:ty, $destroy:ident) => {
        impl DeviceChild for $handle {
            unsafe fn destroy(self, device: &ash::Device) {
                // SAFETY: the caller guarantees the handle is this device's and unused.
                unsafe { device.$destroy(self, None) };
            }
        }
    };
}

device_child!(vk::Pipeline, destroy_pipeline);
device_child!(vk::PipelineLayout, destroy_pipeline_layout);
device_child!(vk::DescriptorSetLayout, destroy_descriptor_set_layout);
device_child!(vk::DescriptorPool, destroy_descriptor_pool);
device_child!(vk::Sampler, destroy_sampler);
device_child!(vk::Fence, destroy_fence);
device_child!(vk::Semaphore, destroy_semaphore);
device_child!(vk::RenderPass, destroy_render_pass);
device_child!(vk::Framebuffer, destroy_framebuffer);
device_child!(vk::ImageView, destroy_image_view);
device_child!(vk::ShaderModule, destroy_shader_module);

/// A handle of the context's device, destroyed on drop. The owner must drop it only once no
/// pending GPU work uses it (after waiting for the frames that used it, or before it was ever
/// used); the guard keeps the device alive until then.
pub(crate) struct Owned<H: DeviceChild> {
    raw: H,
    gpu: GpuHandle,
}

impl<H: DeviceChild> Owned<H> {
    /// Takes ownership of `raw`, made from `context`'s device.
    pub(crate) fn new(context: &GpuContext, raw: H) -> Owned<H> {
        Owned {
            raw,
            gpu: context.handle(),
        }
    }

    /// The handle (still owned by the guard).
    pub(crate) fn raw(&self) -> H {
        self.raw
    }
}

impl<H: DeviceChild> Drop for Owned<H> {
    fn drop(&mut self) {
        // SAFETY: the handle was made from this device, which the guard keeps alive, and the
        // owner drops the guard only once no pending GPU work uses it.
        unsafe { self.raw.destroy(self.gpu.device()) };
    }
}
