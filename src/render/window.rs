//! Rendering into a window: the same scene recording as the headless path, drawn into the
//! images of a swapchain and presented. The swapchain is rebuilt when the window changes size
//! or the surface reports it out of date; a minimised window draws nothing and costs nothing
//! until it is resized; a frame that fails after acquiring its image gives the image's
//! semaphore back unsignalled; a lost device is reported as [`RenderError::DeviceLost`] so
//! the owner can build a new renderer.

use std::sync::Arc;

use ash::vk;

use crate::render::context::{ContextOptions, GpuContext, GpuHandle, SurfaceSource};
use crate::render::draw::{SceneTarget, record_scene};
use crate::render::frame::FrameRing;
use crate::render::offscreen::{
    RenderPass, choose_depth_format, choose_samples, scene_render_pass,
};
use crate::render::overlay::{Overlay, OverlayFrame, OverlayTargets};
use crate::render::pipelines::ScenePipelines;
use crate::render::swapchain::{Swapchain, SwapchainLayout, choose_surface_format};
use crate::render::{RenderError, started};
use crate::scene::SceneView;

/// Frames the window keeps in flight.
const FRAMES_IN_FLIGHT: usize = 2;

/// What became of a frame handed to [`WindowRenderer::render`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameOutcome {
    /// Drawn and queued for presentation.
    Presented,
    /// Not drawn: its swapchain had to be rebuilt. Drawing the next frame is safe.
    Skipped,
    /// Not drawn: the window has no area (minimised). Nothing is drawn, rebuilt or waited
    /// for until [`WindowRenderer::resize`] gives it an area again, so there is no need to
    /// draw again before then.
    NoArea,
}

/// A rectangle of the window in physical pixels, from its top left corner.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PixelRect {
    /// Left edge.
    pub x: u32,
    /// Top edge.
    pub y: u32,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

impl PixelRect {
    /// The part of this rectangle inside `extent`; all of `extent` when that part is empty.
    fn clamped_to(self, extent: vk::Extent2D) -> vk::Rect2D {
        let x = self.x.min(extent.width);
        let y = self.y.min(extent.height);
        let width = self.width.min(extent.width - x);
        let height = self.height.min(extent.height - y);
        if width == 0 || height == 0 {
            return vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent,
            };
        }
        vk::Rect2D {
            offset: vk::Offset2D {
                x: x as i32,
                y: y as i32,
            },
            extent: vk::Extent2D { width, height },
        }
    }
}

/// One "image acquired" semaphore per ring slot, destroyed on drop.
struct AcquireSemaphores {
    semaphores: Vec<vk::Semaphore>,
    gpu: GpuHandle,
}

impl AcquireSemaphores {
    fn new(context: &GpuContext, count: usize) -> Result<AcquireSemaphores, RenderError> {
        let mut owned = AcquireSemaphores {
            semaphores: Vec::with_capacity(count),
            gpu: context.handle(),
        };
        for _ in 0..count {
            context.step("creating a semaphore")?;
            // SAFETY: a valid device and create info.
            let semaphore = unsafe {
                context
                    .device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            }
            .map_err(|result| RenderError::vulkan(result, "creating a semaphore"))?;
            owned.semaphores.push(semaphore);
        }
        Ok(owned)
    }
}

impl Drop for AcquireSemaphores {
    fn drop(&mut self) {
        for &semaphore in &self.semaphores {
            // SAFETY: the owner drops these once the device is idle.
            unsafe { self.gpu.device().destroy_semaphore(semaphore, None) };
        }
    }
}

/// What a frame does about the swapchain before drawing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum SwapchainWork {
    /// Replace it (the window changed size, or the surface said it is out of date).
    Rebuild,
    /// Draw into it.
    Draw,
    /// Nothing: the window has no area, and only a resize (which makes the swapchain
    /// stale) can give it one. No rebuild and no wait on the device for each redraw.
    NoArea,
}

fn swapchain_work(stale: bool, has_swapchain: bool) -> SwapchainWork {
    match (stale, has_swapchain) {
        (true, _) => SwapchainWork::Rebuild,
        (false, true) => SwapchainWork::Draw,
        (false, false) => SwapchainWork::NoArea,
    }
}

/// A swapchain image acquired for a frame, and the semaphore its acquire signals.
struct AcquiredImage {
    image: usize,
    image_acquired: vk::Semaphore,
}

/// The GPU objects of a window renderer, in the order they are dropped (the ring first, so
/// that frames in flight finish before anything they use goes).
struct Resources {
    ring: FrameRing,
    acquired: AcquireSemaphores,
    swapchain: Option<Swapchain>,
    overlay: Overlay,
    pipelines: ScenePipelines,
    scene_pass: RenderPass,
    layout: SwapchainLayout,
    /// egui textures to free once each slot's frame has finished.
    textures_to_free: Vec<Vec<egui::TextureId>>,
}

/// Draws [`SceneView`]s with an egui layer into a window.
pub struct WindowRenderer {
    resources: Option<Resources>,
    context: GpuContext,
    wanted_extent: vk::Extent2D,
    swapchain_stale: bool,
    /// Frames left before a simulated device loss (for testing the owner's recovery).
    frames_until_simulated_loss: Option<u64>,
    /// Frames left before one fails between acquiring its image and submitting.
    frames_until_simulated_failure: Option<u64>,
    /// How many times the swapchain was (re)built, or found to have no area.
    swapchain_builds: u64,
}

impl WindowRenderer {
    /// A renderer for `window`, whose drawable area is `width` x `height` pixels now.
    pub fn new(
        options: &ContextOptions,
        window: Arc<dyn SurfaceSource>,
        width: u32,
        height: u32,
    ) -> Result<WindowRenderer, RenderError> {
        // The context's device owner keeps the window until its surface is destroyed.
        let context = GpuContext::for_window(options, window)?;
        Self::with_context(context, width, height)
    }

    fn with_context(
        context: GpuContext,
        width: u32,
        height: u32,
    ) -> Result<WindowRenderer, RenderError> {
        let resources = Self::create_resources(&context)?;
        let mut renderer = WindowRenderer {
            resources: Some(resources),
            context,
            wanted_extent: vk::Extent2D { width, height },
            swapchain_stale: true,
            frames_until_simulated_loss: None,
            frames_until_simulated_failure: None,
            swapchain_builds: 0,
        };
        // On failure the renderer drops: its resources, then the context; the device, its
        // surface and the window go with the last of them.
        renderer.rebuild_swapchain()?;
        Ok(renderer)
    }

    fn create_resources(context: &GpuContext) -> Result<Resources, RenderError> {
        let surface_format = choose_surface_format(context)?;
        let samples = choose_samples(context);
        let depth_format = choose_depth_format(context)?;
        let scene_pass = RenderPass::new(
            context,
            scene_render_pass(
                context,
                surface_format.format,
                depth_format,
                samples,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            )?,
        );
        let pipelines = ScenePipelines::new(context, scene_pass.raw, samples, FRAMES_IN_FLIGHT)?;
        let overlay = Overlay::new(
            context,
            &OverlayTargets {
                views: &[],
                format: surface_format.format,
                extent: vk::Extent2D::default(),
                initial_layout: vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
                final_layout: vk::ImageLayout::PRESENT_SRC_KHR,
            },
            FRAMES_IN_FLIGHT,
        )?;
        let acquired = AcquireSemaphores::new(context, FRAMES_IN_FLIGHT)?;
        let ring = FrameRing::new(context, FRAMES_IN_FLIGHT, None)?;
        Ok(Resources {
            ring,
            acquired,
            swapchain: None,
            overlay,
            pipelines,
            layout: SwapchainLayout {
                surface_format,
                depth_format,
                samples,
                scene_pass: scene_pass.raw,
            },
            scene_pass,
            textures_to_free: vec![Vec::new(); FRAMES_IN_FLIGHT],
        })
    }

    /// The context: the device's name and the validation log.
    pub fn context(&self) -> &GpuContext {
        &self.context
    }

    /// The size of the images being presented, once there is a swapchain.
    pub fn extent(&self) -> Option<(u32, u32)> {
        let swapchain = self.resources.as_ref()?.swapchain.as_ref()?;
        Some((swapchain.extent.width, swapchain.extent.height))
    }

    /// Makes [`WindowRenderer::render`] report [`RenderError::DeviceLost`] after `frames`
    /// more frames, as a driver reset would, so that recovery can be tested on any device.
    pub fn simulate_device_loss_after(&mut self, frames: u64) {
        self.frames_until_simulated_loss = Some(frames);
    }

    /// Makes the frame after `frames` more drawn frames fail with
    /// [`RenderError::SimulatedFrameFailure`] after it acquired its swapchain image and
    /// before it is submitted, as a failed allocation while recording would; the renderer
    /// stays usable.
    pub fn simulate_frame_failure_after(&mut self, frames: u64) {
        self.frames_until_simulated_failure = Some(frames);
    }

    /// How many times the swapchain has been built (or found to have no area) so far.
    pub fn swapchain_builds(&self) -> u64 {
        self.swapchain_builds
    }

    /// The window's drawable area is now `width` x `height` pixels: the swapchain is rebuilt
    /// before the next frame.
    pub fn resize(&mut self, width: u32, height: u32) {
        let extent = vk::Extent2D { width, height };
        if extent != self.wanted_extent {
            self.wanted_extent = extent;
            self.swapchain_stale = true;
        }
    }

    fn wait_idle(&self) -> Result<(), RenderError> {
        // SAFETY: waiting on the context's own device.
        unsafe { self.context.device.device_wait_idle() }
            .map_err(|result| RenderError::vulkan(result, "waiting for the device"))
    }

    /// Replaces the swapchain by one of the wanted size (none while the window has no area).
    fn rebuild_swapchain(&mut self) -> Result<(), RenderError> {
        self.swapchain_builds += 1;
        self.wait_idle()?;
        let context = &self.context;
        let resources = started(&mut self.resources)?;
        // Every frame has finished: free what the frames retired.
        for index in 0..resources.ring.len() {
            resources.ring.wait_for(context, index)?;
            let ids = std::mem::take(&mut resources.textures_to_free[index]);
            resources.overlay.free_texture_ids(&ids)?;
        }
        let old = resources.swapchain.take();
        let new = Swapchain::new(context, &resources.layout, self.wanted_extent, old.as_ref())?;
        drop(old);
        if let Some(swapchain) = &new {
            resources
                .overlay
                .set_targets(context, &swapchain.views, swapchain.extent)?;
        }
        resources.swapchain = new;
        self.swapchain_stale = false;
        Ok(())
    }

    /// Draws `view` into `viewport` of the window, with the egui layer `overlay` on top of
    /// the whole window, and presents it.
    pub fn render(
        &mut self,
        view: &SceneView,
        viewport: PixelRect,
        overlay: &mut OverlayFrame,
    ) -> Result<FrameOutcome, RenderError> {
        if let Some(frames) = self.frames_until_simulated_loss {
            if frames == 0 {
                overlay.textures_delta.clear();
                return Err(RenderError::DeviceLost);
            }
            self.frames_until_simulated_loss = Some(frames - 1);
        }
        let outcome = self.render_frame(view, viewport, overlay);
        // Whatever happened, the frame's texture changes have been consumed.
        overlay.textures_delta.clear();
        outcome
    }

    fn render_frame(
        &mut self,
        view: &SceneView,
        viewport: PixelRect,
        overlay: &mut OverlayFrame,
    ) -> Result<FrameOutcome, RenderError> {
        if swapchain_work(self.swapchain_stale, self.extent().is_some()) == SwapchainWork::Rebuild {
            self.rebuild_swapchain()?;
        }
        let context = &self.context;
        let resources = started(&mut self.resources)?;
        // Texture uploads wait on the queue: before recording. They happen even when the
        // frame is skipped, since egui will not send them again.
        resources.overlay.upload_textures(context, overlay)?;
        overlay.textures_delta.set.clear();
        let index = resources.ring.next_index();
        resources.ring.wait_for(context, index)?;
        let finished = std::mem::take(&mut resources.textures_to_free[index]);
        resources.overlay.free_texture_ids(&finished)?;
        resources.textures_to_free[index].extend(overlay.textures_delta.free.drain());
        let Some(swapchain) = resources.swapchain.as_ref() else {
            return Ok(FrameOutcome::NoArea);
        };
        let image_acquired = resources.acquired.semaphores[index];
        // SAFETY: the semaphore is unsignalled: its last acquire was waited on by the slot's
        // finished frame (or it was never used).
        let acquired = unsafe {
            swapchain.functions().acquire_next_image(
                swapchain.raw,
                u64::MAX,
                image_acquired,
                vk::Fence::null(),
            )
        };
        let image = match acquired {
            Ok((image, suboptimal)) => {
                if suboptimal {
                    self.swapchain_stale = true;
                }
                image as usize
            }
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.swapchain_stale = true;
                return Ok(FrameOutcome::Skipped);
            }
            Err(result) => return Err(RenderError::vulkan(result, "acquiring a swapchain image")),
        };
        // The semaphore now has a signal pending: until a submission waits on it, a failure
        // must give it back unsignalled, or its next acquire would find it signalled.
        let submitted = Self::draw_acquired(
            context,
            resources,
            &mut self.frames_until_simulated_failure,
            AcquiredImage {
                image,
                image_acquired,
            },
            view,
            viewport,
            overlay,
        );
        let (swapchain_raw, rendered) = match submitted {
            Ok(submitted) => submitted,
            Err(error) => {
                if !matches!(error, RenderError::DeviceLost) {
                    // The frame's own error says what went wrong; this only cleans up.
                    let _ = resources
                        .ring
                        .abandon_acquired(context, index, image_acquired);
                }
                // The image stays acquired: the next frame retires this swapchain.
                self.swapchain_stale = true;
                return Err(error);
            }
        };
        let swapchains = [swapchain_raw];
        let images = [image as u32];
        let waits = [rendered];
        let present = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&images);
        let functions = resources
            .swapchain
            .as_ref()
            .map(|swapchain| swapchain.functions().clone())
            .ok_or(RenderError::Unsupported("a swapchain that vanished"))?;
        // SAFETY: the image was acquired above and its frame signals `rendered`.
        match unsafe { functions.queue_present(context.queue, &present) } {
            Ok(false) => {}
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.swapchain_stale = true,
            Err(result) => {
                // Its `rendered` semaphore may stay signalled: the swapchain is replaced.
                self.swapchain_stale = true;
                return Err(RenderError::vulkan(result, "presenting a frame"));
            }
        }
        Ok(FrameOutcome::Presented)
    }

    /// Records the frame into the acquired image and submits it; returns the swapchain and
    /// the semaphore the presentation waits for.
    fn draw_acquired(
        context: &GpuContext,
        resources: &mut Resources,
        frames_until_simulated_failure: &mut Option<u64>,
        acquired: AcquiredImage,
        view: &SceneView,
        viewport: PixelRect,
        overlay: &OverlayFrame,
    ) -> Result<(vk::SwapchainKHR, vk::Semaphore), RenderError> {
        let AcquiredImage {
            image,
            image_acquired,
        } = acquired;
        if let Some(frames) = *frames_until_simulated_failure {
            if frames == 0 {
                *frames_until_simulated_failure = None;
                return Err(RenderError::SimulatedFrameFailure);
            }
            *frames_until_simulated_failure = Some(frames - 1);
        }
        let swapchain = resources
            .swapchain
            .as_ref()
            .ok_or(RenderError::Unsupported("a swapchain that vanished"))?;
        let (framebuffer, rendered) = match (
            swapchain.framebuffers.get(image),
            swapchain.rendered.get(image),
        ) {
            (Some(framebuffer), Some(rendered)) => (*framebuffer, *rendered),
            _ => {
                return Err(RenderError::Unsupported(
                    "a swapchain image it did not list",
                ));
            }
        };
        let extent = swapchain.extent;
        let swapchain_raw = swapchain.raw;
        let index = resources.ring.begin(context)?;
        let command_buffer = record_scene(
            context,
            &mut resources.ring,
            index,
            &mut resources.pipelines,
            view,
            SceneTarget {
                render_pass: resources.scene_pass.raw,
                framebuffer,
                extent,
                viewport: viewport.clamped_to(extent),
            },
        )?;
        resources
            .overlay
            .cmd_draw(&context.device, command_buffer, image, overlay)?;
        resources
            .ring
            .submit_presenting(context, index, 0, image_acquired, rendered)?;
        Ok((swapchain_raw, rendered))
    }
}

impl Drop for WindowRenderer {
    fn drop(&mut self) {
        // SAFETY: waiting for the device makes dropping everything made from it safe.
        unsafe {
            let _ = self.context.device.device_wait_idle();
        }
        // The ring waits for its frames, then everything is freed, before the context.
        drop(self.resources.take());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_window_without_area_rebuilds_nothing_until_a_resize_makes_the_swapchain_stale() {
        assert_eq!(swapchain_work(false, false), SwapchainWork::NoArea);
        assert_eq!(swapchain_work(true, false), SwapchainWork::Rebuild);
        assert_eq!(swapchain_work(false, true), SwapchainWork::Draw);
        assert_eq!(swapchain_work(true, true), SwapchainWork::Rebuild);
    }
}
