//! Frames in flight as an explicit ring: each slot has its command buffer, its fence, its
//! instance buffers (and readback buffer when headless) and a list of buffers to destroy once
//! its fence has passed, so the CPU prepares one frame while the GPU draws another.

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::render::RenderError;
use crate::render::context::{GpuContext, GpuHandle};
use crate::render::memory::Buffer;
use crate::render::owned::Owned;
use crate::render::pipelines::GpuLimb;
use crate::scene::LimbInstance;

/// Instances an instance buffer starts with room for.
const INITIAL_INSTANCES: usize = 256;

/// The per-frame resources of one slot of the ring.
pub(crate) struct RingSlot {
    /// The slot's command buffer, recording between [`FrameRing::begin`] and
    /// [`FrameRing::submit`].
    pub command_buffer: vk::CommandBuffer,
    fence: Owned<vk::Fence>,
    /// Limb box instances of this frame.
    pub limbs: Buffer,
    /// Joint sphere instances of this frame.
    pub spheres: Buffer,
    /// Where a headless frame's pixels are copied.
    pub readback: Option<Buffer>,
    /// The caller's tag for the frame in flight in this slot (a frame number).
    pub tag: Option<usize>,
    retired: Vec<Buffer>,
}

impl RingSlot {
    /// Keeps `buffer` alive until this slot's frame has finished, then destroys it.
    pub(crate) fn retire(&mut self, buffer: Buffer) {
        self.retired.push(buffer);
    }
}

/// A ring of [`RingSlot`]s used in turn; dropping it waits for every frame in flight.
pub(crate) struct FrameRing {
    slots: Vec<RingSlot>,
    next: usize,
    command_pool: vk::CommandPool,
    gpu: GpuHandle,
}

fn instance_buffer(context: &GpuContext, count: usize, name: &str) -> Result<Buffer, RenderError> {
    Buffer::new(
        context,
        (count.max(1) * std::mem::size_of::<GpuLimb>()) as u64,
        vk::BufferUsageFlags::VERTEX_BUFFER,
        MemoryLocation::CpuToGpu,
        name,
    )
}

impl FrameRing {
    /// A ring of `count` slots; with `readback_bytes`, each slot gets a readback buffer.
    pub(crate) fn new(
        context: &GpuContext,
        count: usize,
        readback_bytes: Option<u64>,
    ) -> Result<FrameRing, RenderError> {
        let mut ring = FrameRing {
            slots: Vec::with_capacity(count),
            next: 0,
            command_pool: context.command_pool,
            gpu: context.handle(),
        };
        for _ in 0..count.max(1) {
            // On failure the ring drops and frees the slots made so far.
            ring.slots.push(Self::new_slot(context, readback_bytes)?);
        }
        Ok(ring)
    }

    fn new_slot(
        context: &GpuContext,
        readback_bytes: Option<u64>,
    ) -> Result<RingSlot, RenderError> {
        let device = &context.device;
        // Each object is owned as soon as it exists, so a failure destroys what came before.
        let limbs = instance_buffer(context, INITIAL_INSTANCES, "limb instances")?;
        let spheres = instance_buffer(context, INITIAL_INSTANCES, "sphere instances")?;
        let readback = match readback_bytes {
            Some(bytes) => Some(Buffer::new(
                context,
                bytes,
                vk::BufferUsageFlags::TRANSFER_DST,
                MemoryLocation::GpuToCpu,
                "frame readback",
            )?),
            None => None,
        };
        let fence_info = vk::FenceCreateInfo::default();
        context.step("creating a fence")?;
        // SAFETY: a valid device and create info.
        let fence = unsafe { device.create_fence(&fence_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating a fence"))?;
        let fence = Owned::new(context, fence);
        let allocate_info = vk::CommandBufferAllocateInfo::default()
            .command_pool(context.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        context.step("allocating a command buffer")?;
        // SAFETY: the pool belongs to this device and is used from this thread only; the
        // ring frees the buffer (the last step: nothing can fail after it).
        let command_buffer = unsafe { device.allocate_command_buffers(&allocate_info) }
            .map_err(|result| RenderError::vulkan(result, "allocating a command buffer"))?[0];
        Ok(RingSlot {
            command_buffer,
            fence,
            limbs,
            spheres,
            readback,
            tag: None,
            retired: Vec::new(),
        })
    }

    /// Number of slots.
    pub(crate) fn len(&self) -> usize {
        self.slots.len()
    }

    /// The slot [`FrameRing::begin`] will use next.
    pub(crate) fn next_index(&self) -> usize {
        self.next
    }

    /// One slot.
    pub(crate) fn slot(&self, index: usize) -> &RingSlot {
        &self.slots[index]
    }

    /// One slot, for writing its buffers (only when its frame has finished).
    pub(crate) fn slot_mut(&mut self, index: usize) -> &mut RingSlot {
        &mut self.slots[index]
    }

    /// Waits until the frame in slot `index` has finished (if one is in flight) and destroys
    /// what it retired. Returns the finished frame's tag.
    pub(crate) fn wait_for(
        &mut self,
        context: &GpuContext,
        index: usize,
    ) -> Result<Option<usize>, RenderError> {
        let slot = &mut self.slots[index];
        let Some(tag) = slot.tag.take() else {
            return Ok(None);
        };
        // SAFETY: the fence belongs to this device and was submitted with the slot's frame.
        unsafe {
            context
                .device
                .wait_for_fences(&[slot.fence.raw()], true, u64::MAX)
        }
        .map_err(|result| RenderError::vulkan(result, "waiting for a frame"))?;
        // The frame is done with what it retired.
        slot.retired.clear();
        Ok(Some(tag))
    }

    /// Waits for the next slot to be free and begins recording its command buffer.
    pub(crate) fn begin(&mut self, context: &GpuContext) -> Result<usize, RenderError> {
        let index = self.next;
        self.wait_for(context, index)?;
        let slot = &self.slots[index];
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the slot's previous frame has finished, so its command buffer may be reset
        // and recorded again.
        unsafe {
            context
                .device
                .reset_command_buffer(slot.command_buffer, vk::CommandBufferResetFlags::empty())
                .and_then(|()| {
                    context
                        .device
                        .begin_command_buffer(slot.command_buffer, &begin)
                })
        }
        .map_err(|result| RenderError::vulkan(result, "beginning a frame"))?;
        Ok(index)
    }

    /// Ends recording of slot `index` and submits it, tagged `tag`; the ring moves on.
    pub(crate) fn submit(
        &mut self,
        context: &GpuContext,
        index: usize,
        tag: usize,
    ) -> Result<(), RenderError> {
        self.submit_with(context, index, tag, None)
    }

    /// As [`FrameRing::submit`], for a frame drawn into a swapchain image: its colour output
    /// waits for `image_acquired`, and `rendered` is signalled for presentation.
    pub(crate) fn submit_presenting(
        &mut self,
        context: &GpuContext,
        index: usize,
        tag: usize,
        image_acquired: vk::Semaphore,
        rendered: vk::Semaphore,
    ) -> Result<(), RenderError> {
        self.submit_with(context, index, tag, Some((image_acquired, rendered)))
    }

    fn submit_with(
        &mut self,
        context: &GpuContext,
        index: usize,
        tag: usize,
        semaphores: Option<(vk::Semaphore, vk::Semaphore)>,
    ) -> Result<(), RenderError> {
        let slot = &mut self.slots[index];
        let device = &context.device;
        let buffers = [slot.command_buffer];
        let (waits, signals) = match semaphores {
            Some((wait, signal)) => (vec![wait], vec![signal]),
            None => (Vec::new(), Vec::new()),
        };
        let wait_stages = vec![vk::PipelineStageFlags::COLOR_ATTACHMENT_OUTPUT; waits.len()];
        let submit = [vk::SubmitInfo::default()
            .command_buffers(&buffers)
            .wait_semaphores(&waits)
            .wait_dst_stage_mask(&wait_stages)
            .signal_semaphores(&signals)];
        // SAFETY: the command buffer was begun by `begin`; the fence is unsignalled after the
        // reset, and no frame using it is in flight (`begin` waited); the semaphores are the
        // caller's, a pending acquire's and an unsignalled one.
        unsafe {
            device
                .end_command_buffer(slot.command_buffer)
                .and_then(|()| device.reset_fences(&[slot.fence.raw()]))
                .and_then(|()| device.queue_submit(context.queue, &submit, slot.fence.raw()))
        }
        .map_err(|result| RenderError::vulkan(result, "submitting a frame"))?;
        slot.tag = Some(tag);
        self.next = (index + 1) % self.slots.len();
        Ok(())
    }
}

impl FrameRing {
    /// Gives up the frame of slot `index` after `image_acquired` was given to an image
    /// acquire but before any submission waited on it: an empty batch waits on the semaphore
    /// (so it is unsignalled again before its next acquire) and signals the slot's fence,
    /// which the slot's next use waits for. The slot's command buffer is reset when next
    /// begun. No frame may be in flight in the slot.
    pub(crate) fn abandon_acquired(
        &mut self,
        context: &GpuContext,
        index: usize,
        image_acquired: vk::Semaphore,
    ) -> Result<(), RenderError> {
        let slot = &mut self.slots[index];
        let device = &context.device;
        let waits = [image_acquired];
        let stages = [vk::PipelineStageFlags::ALL_COMMANDS];
        let submit = [vk::SubmitInfo::default()
            .wait_semaphores(&waits)
            .wait_dst_stage_mask(&stages)];
        // SAFETY: no frame of this slot is in flight, so its fence may be reset; the
        // semaphore has a pending signal from the acquire and no wait yet.
        unsafe {
            device
                .reset_fences(&[slot.fence.raw()])
                .and_then(|()| device.queue_submit(context.queue, &submit, slot.fence.raw()))
        }
        .map_err(|result| RenderError::vulkan(result, "giving up a frame"))?;
        slot.tag = Some(usize::MAX);
        Ok(())
    }
}

impl Drop for FrameRing {
    fn drop(&mut self) {
        let device = self.gpu.device();
        // SAFETY: waiting for every slot's fence makes its objects unused.
        unsafe {
            for slot in &self.slots {
                if slot.tag.is_some() {
                    let _ = device.wait_for_fences(&[slot.fence.raw()], true, u64::MAX);
                }
            }
        }
        for slot in &self.slots {
            // SAFETY: every frame has finished (waited above), so nothing uses the command
            // buffer; the slot's fence and buffers are destroyed as the slots drop after this.
            unsafe { device.free_command_buffers(self.command_pool, &[slot.command_buffer]) };
        }
    }
}

/// Writes instances into `buffer`, replacing it by a larger one when needed (the old one is
/// retired to `slot`); returns how many were written. The slot's frame must have finished.
pub(crate) fn upload_instances(
    context: &GpuContext,
    slot: &mut RingSlot,
    which: fn(&mut RingSlot) -> &mut Buffer,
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
    if needed > which(slot).size {
        let larger = instance_buffer(context, gpu.len().next_power_of_two(), "instances")?;
        let old = std::mem::replace(which(slot), larger);
        slot.retire(old);
    }
    which(slot).write(&gpu)?;
    Ok(gpu.len() as u32)
}
