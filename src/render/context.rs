//! The Vulkan instance, the chosen device, its queue, a command pool and the memory allocator,
//! owned together and destroyed together, with validation messages collected for tests.

use std::ffi::{CStr, CString, c_void};
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};

use crate::render::RenderError;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// How to create a [`GpuContext`].
#[derive(Clone, Debug, Default)]
pub struct ContextOptions {
    /// Enable `VK_LAYER_KHRONOS_validation`; creating the context fails if it is missing.
    pub validation: bool,
    /// Pick the first device whose name contains this text (case-insensitive) instead of the
    /// best one.
    pub preferred_device: Option<String>,
    /// Where the validation layer's messages go (a new log when `None`). A log given here
    /// keeps what the layer said even when creating the context or a renderer on it fails.
    pub validation_log: Option<ValidationLog>,
    /// For testing failure paths: the fallible step with this number (counted from 1, from
    /// the start of the context's creation, over every Vulkan object the context and the
    /// renderers made on it create) fails as if the driver had refused it.
    pub fail_at_step: Option<u64>,
}

/// Validation messages (warnings and errors) reported since the context was created.
#[derive(Clone, Debug, Default)]
pub struct ValidationLog(Arc<Mutex<Vec<String>>>);

impl ValidationLog {
    /// A copy of the messages so far.
    pub fn messages(&self) -> Vec<String> {
        self.0
            .lock()
            .map(|messages| messages.clone())
            .unwrap_or_default()
    }

    fn push(&self, message: String) {
        if let Ok(mut messages) = self.0.lock() {
            messages.push(message);
        }
    }
}

/// Whether `VK_LAYER_KHRONOS_validation` is installed (false when Vulkan itself is missing).
pub fn validation_layer_installed() -> bool {
    // SAFETY: loading the system's Vulkan loader; it is unloaded when `entry` drops, and
    // nothing made from it outlives this function.
    let Ok(entry) = (unsafe { ash::Entry::load() }) else {
        return false;
    };
    has_validation_layer(&entry).unwrap_or(false)
}

fn has_validation_layer(entry: &ash::Entry) -> Result<bool, RenderError> {
    // SAFETY: a plain query on a loaded entry.
    let available = unsafe { entry.enumerate_instance_layer_properties() }
        .map_err(|result| RenderError::vulkan(result, "listing instance layers"))?;
    Ok(available.iter().any(|layer| {
        layer
            .layer_name_as_c_str()
            .is_ok_and(|name| name == VALIDATION_LAYER)
    }))
}

/// Counts the fallible steps of building a context and its renderers, and fails the one
/// [`ContextOptions::fail_at_step`] names.
#[derive(Debug, Default)]
struct FaultPlan {
    fail_at_step: Option<u64>,
    steps_taken: AtomicU64,
}

impl FaultPlan {
    fn step(&self, doing: &'static str) -> Result<(), RenderError> {
        let step = self.steps_taken.fetch_add(1, Ordering::Relaxed) + 1;
        if self.fail_at_step == Some(step) {
            Err(RenderError::Simulated { step, doing })
        } else {
            Ok(())
        }
    }
}

/// A clone of the device owner, held by every object made from the device so that the device
/// (and the instance under it) is destroyed only once the last such object is gone, whatever
/// order things drop in.
#[derive(Clone)]
pub(crate) struct GpuHandle(Arc<DeviceOwner>);

impl GpuHandle {
    /// The logical device, alive for as long as this handle.
    pub(crate) fn device(&self) -> &ash::Device {
        &self.0.device.device
    }

    /// The allocator, locked.
    pub(crate) fn allocator(&self) -> Result<std::sync::MutexGuard<'_, Allocator>, RenderError> {
        self.0
            .allocator
            .lock()
            .map_err(|_| RenderError::Allocation("the allocator lock was poisoned".into()))
    }

    /// The owner itself, to check in tests when it is gone.
    #[cfg(test)]
    fn downgrade(&self) -> std::sync::Weak<DeviceOwner> {
        Arc::downgrade(&self.0)
    }
}

/// The loader, the instance, its debug messenger and its surface, the window the surface
/// belongs to, and the log the messenger writes into: destroyed together once the device is
/// gone, or all kept alive (leaked) when objects of the instance are still alive.
struct InstanceOwner {
    instance: ash::Instance,
    messenger: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    surface: Option<PendingSurface>,
    // Released only after the surface made for it is destroyed.
    window: ManuallyDrop<Option<Arc<dyn SurfaceSource>>>,
    // Boxed so its address stays fixed while the messengers point at it.
    log_for_callback: ManuallyDrop<Box<ValidationLog>>,
    // Unloading the library under live objects would pull their functions away.
    entry: ManuallyDrop<ash::Entry>,
    leak: bool,
}

impl Drop for InstanceOwner {
    fn drop(&mut self) {
        if self.leak {
            // Something made from this instance lives on: the instance, the messenger, the
            // log it writes into, the window and the loader all stay (the `ManuallyDrop`s
            // are not dropped).
            return;
        }
        // SAFETY: the device and everything made from it are gone; the surface and the
        // messenger belong to this instance; the instance's own messenger (chained at its
        // creation) still writes into the boxed log, which is dropped only after it; the
        // window is released only after its surface is destroyed.
        unsafe {
            if let Some((functions, surface)) = self.surface.take() {
                functions.destroy_surface(surface, None);
            }
            if let Some((loader, messenger)) = self.messenger.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
            ManuallyDrop::drop(&mut self.window);
            ManuallyDrop::drop(&mut self.log_for_callback);
            ManuallyDrop::drop(&mut self.entry);
        }
    }
}

/// The logical device and the command pool made from it, destroyed on drop unless leaked.
struct LogicalDevice {
    device: ash::Device,
    command_pool: vk::CommandPool,
    leak: bool,
}

impl Drop for LogicalDevice {
    fn drop(&mut self) {
        if self.leak {
            return;
        }
        // SAFETY: the device is idle and every object made from it has been dropped (each
        // holds the device owner, which drops this); destroying a null pool is allowed.
        unsafe {
            self.device.destroy_command_pool(self.command_pool, None);
            self.device.destroy_device(None);
        }
    }
}

/// The one owner of the device: the allocator, then the device and its command pool, then
/// the instance (with its surface and window), destroyed in that order when the last
/// [`GpuHandle`] (and so the last object made from the device) is gone.
struct DeviceOwner {
    allocator: ManuallyDrop<Arc<Mutex<Allocator>>>,
    log: ValidationLog,
    // Dropped in this order, after the allocator: the device, then the instance.
    device: LogicalDevice,
    instance: InstanceOwner,
}

impl Drop for DeviceOwner {
    fn drop(&mut self) {
        // SAFETY: no object made from the device is left (each holds this owner); waiting for
        // idle makes destroying the device itself safe.
        unsafe {
            let _ = self.device.device.device_wait_idle();
        }
        if Arc::strong_count(&self.allocator) > 1 {
            // A library still holds the allocator (and so memory of this device): destroying
            // the device would pull it from under that holder, so the device, the instance,
            // the loader and the log the messengers write into are leaked rather than
            // destroyed under it.
            self.log
                .push("the device was dropped while GPU memory was still owned".to_owned());
            self.device.leak = true;
            self.instance.leak = true;
        }
        // SAFETY: the allocator is not used again through this owner; its last holder frees
        // it (and its memory) while the device still exists.
        unsafe { ManuallyDrop::drop(&mut self.allocator) };
        // The device, then the instance, are destroyed (or leaked) as the fields drop.
    }
}

/// The instance, device, queue, command pool and allocator of one renderer. Objects made on
/// it keep the device alive, so it may be dropped before them.
pub struct GpuContext {
    /// The Vulkan instance.
    pub(crate) instance: ash::Instance,
    log: ValidationLog,
    faults: FaultPlan,
    /// The chosen physical device.
    pub(crate) physical_device: vk::PhysicalDevice,
    device_name: String,
    /// The logical device (owned by `gpu`, which this context holds).
    pub(crate) device: ash::Device,
    /// A queue that supports graphics and transfers.
    pub(crate) queue: vk::Queue,
    /// Pool for short-lived command buffers (uploads, headless frames).
    pub(crate) command_pool: vk::CommandPool,
    /// Whether anisotropic filtering was enabled on the device (never on a CPU device).
    pub(crate) anisotropy: bool,
    /// The window surface and the swapchain functions, for a context made for a window.
    pub(crate) presentation: Option<Presentation>,
    gpu: GpuHandle,
}

/// What a context made for a window has besides: the window's surface and the functions of
/// `VK_KHR_surface` and `VK_KHR_swapchain`. The surface is destroyed with the instance.
pub(crate) struct Presentation {
    /// The window's surface.
    pub(crate) surface: vk::SurfaceKHR,
    /// `VK_KHR_surface` functions.
    pub(crate) surface_functions: ash::khr::surface::Instance,
    /// `VK_KHR_swapchain` functions.
    pub(crate) swapchain_functions: ash::khr::swapchain::Device,
}

/// Something a surface can be made for: a window that also names its display.
pub trait SurfaceSource: HasWindowHandle + HasDisplayHandle + Send + Sync {}

impl<T: HasWindowHandle + HasDisplayHandle + Send + Sync> SurfaceSource for T {}

/// A surface before the device exists: destroyed with the instance on a failed start.
type PendingSurface = (ash::khr::surface::Instance, vk::SurfaceKHR);

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    let important = severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::WARNING)
        || severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR);
    if important && !data.is_null() && !user_data.is_null() {
        // SAFETY: the layer passes a valid callback-data pointer for the duration of the call,
        // and `user_data` is the boxed `ValidationLog` that outlives the messengers.
        let (data, log) = unsafe { (&*data, &*(user_data as *const ValidationLog)) };
        let message = if data.p_message.is_null() {
            String::from("(no message)")
        } else {
            // SAFETY: a non-null `p_message` is a NUL-terminated string owned by the layer.
            unsafe { CStr::from_ptr(data.p_message) }
                .to_string_lossy()
                .into_owned()
        };
        log.push(format!("{severity:?}: {message}"));
    }
    vk::FALSE
}

fn device_rank(kind: vk::PhysicalDeviceType) -> u32 {
    match kind {
        vk::PhysicalDeviceType::DISCRETE_GPU => 4,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 3,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 1,
        _ => 0,
    }
}

fn messenger_info(
    log: &ValidationLog,
    types: vk::DebugUtilsMessageTypeFlagsEXT,
) -> vk::DebugUtilsMessengerCreateInfoEXT<'static> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(
            vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
        )
        .message_type(types)
        .pfn_user_callback(Some(debug_callback))
        .user_data(log as *const ValidationLog as *mut c_void)
}

impl GpuContext {
    /// Loads Vulkan, picks a device (discrete, then integrated, then virtual, then CPU, unless
    /// one is preferred by name) and creates everything a headless renderer needs.
    pub fn new(options: &ContextOptions) -> Result<GpuContext, RenderError> {
        Self::create(options, None)
    }

    /// As [`GpuContext::new`], for drawing into `window`: the instance gets the surface
    /// extensions, the device must be able to present to the window's surface, and the
    /// device owner keeps the window until that surface is destroyed.
    pub(crate) fn for_window(
        options: &ContextOptions,
        window: Arc<dyn SurfaceSource>,
    ) -> Result<GpuContext, RenderError> {
        Self::create(options, Some(window))
    }

    /// Counts one fallible step of building something on this context; fails the step that
    /// [`ContextOptions::fail_at_step`] names. Call it just before the step.
    pub(crate) fn step(&self, doing: &'static str) -> Result<(), RenderError> {
        self.faults.step(doing)
    }

    fn create(
        options: &ContextOptions,
        window: Option<Arc<dyn SurfaceSource>>,
    ) -> Result<GpuContext, RenderError> {
        let faults = FaultPlan {
            fail_at_step: options.fail_at_step,
            steps_taken: AtomicU64::new(0),
        };
        faults.step("loading the Vulkan loader")?;
        // SAFETY: loading the system's Vulkan loader; the context keeps it loaded (or leaks
        // it) for as long as anything made from it lives.
        let entry = unsafe { ash::Entry::load() }.map_err(|error| {
            RenderError::NoVulkan(format!(
                "the Vulkan loader could not be loaded ({error}); install libvulkan1 and a driver \
                 (mesa-vulkan-drivers provides lavapipe)"
            ))
        })?;

        let mut layers: Vec<*const i8> = Vec::new();
        let mut extensions: Vec<*const i8> = Vec::new();
        if options.validation {
            faults.step("listing instance layers")?;
            if !has_validation_layer(&entry)? {
                return Err(RenderError::NoValidation);
            }
            layers.push(VALIDATION_LAYER.as_ptr());
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        }
        let handles = match &window {
            Some(window) => {
                let display = window
                    .display_handle()
                    .map_err(|error| RenderError::Window(error.to_string()))?
                    .as_raw();
                let window = window
                    .window_handle()
                    .map_err(|error| RenderError::Window(error.to_string()))?
                    .as_raw();
                let needed = ash_window::enumerate_required_extensions(display)
                    .map_err(|result| RenderError::vulkan(result, "listing surface extensions"))?;
                extensions.extend_from_slice(needed);
                Some((display, window))
            }
            None => None,
        };

        let log = options.validation_log.clone().unwrap_or_default();
        let log_for_callback = Box::new(log.clone());
        // Reports what happens while the instance is created and destroyed (objects left
        // alive show up at its destruction).
        let mut instance_messenger = messenger_info(
            &log_for_callback,
            vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION,
        );
        let application_name = CString::from(c"bvh-studio");
        let application = vk::ApplicationInfo::default()
            .application_name(&application_name)
            .application_version(vk::make_api_version(0, 0, 1, 0))
            .engine_name(&application_name)
            .api_version(vk::API_VERSION_1_1);
        let mut instance_info = vk::InstanceCreateInfo::default()
            .application_info(&application)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if options.validation {
            instance_info = instance_info.push_next(&mut instance_messenger);
        }
        faults.step("creating the Vulkan instance")?;
        // SAFETY: the create info and everything it points at live until the call returns;
        // the chained messenger's log is owned by the instance's owner below.
        let instance = unsafe { entry.create_instance(&instance_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating the Vulkan instance"))?;
        // From here on, a failure drops the owner, which destroys what exists.
        let mut instance_owner = InstanceOwner {
            instance: instance.clone(),
            messenger: None,
            surface: None,
            window: ManuallyDrop::new(window),
            log_for_callback: ManuallyDrop::new(log_for_callback),
            entry: ManuallyDrop::new(entry),
            leak: false,
        };
        let entry = &ash::Entry::clone(&instance_owner.entry);

        if options.validation {
            let loader = ash::ext::debug_utils::Instance::new(entry, &instance);
            let info = messenger_info(
                &instance_owner.log_for_callback,
                vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                    | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                    | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
            );
            faults.step("creating the debug messenger")?;
            // SAFETY: the user data is the boxed log, kept alive by the owner until after the
            // messenger is destroyed.
            let messenger = unsafe { loader.create_debug_utils_messenger(&info, None) }
                .map_err(|result| RenderError::vulkan(result, "creating the debug messenger"))?;
            instance_owner.messenger = Some((loader, messenger));
        }

        let surface_functions = ash::khr::surface::Instance::new(entry, &instance);
        let surface = match handles {
            Some((display, window)) => {
                faults.step("creating the window surface")?;
                // SAFETY: the handles come from a live window, which the instance's owner
                // keeps alive until the surface is destroyed.
                let surface =
                    unsafe { ash_window::create_surface(entry, &instance, display, window, None) }
                        .map_err(|result| {
                            RenderError::vulkan(result, "creating the window surface")
                        })?;
                Some(surface)
            }
            None => None,
        };
        instance_owner.surface = surface.map(|surface| (surface_functions.clone(), surface));

        faults.step("choosing a device")?;
        let (physical_device, queue_family_index, device_name) =
            Self::choose_device(&instance, options, instance_owner.surface.as_ref())?;

        // SAFETY: plain queries on a valid physical device.
        let (features, device_type) = unsafe {
            (
                instance.get_physical_device_features(physical_device),
                instance
                    .get_physical_device_properties(physical_device)
                    .device_type,
            )
        };
        // Anisotropic filtering is nearly free on a GPU; on a CPU driver (lavapipe) it makes
        // every grazing floor pixel many times dearer, so it stays off there.
        let anisotropy =
            features.sampler_anisotropy == vk::TRUE && device_type != vk::PhysicalDeviceType::CPU;
        let enabled_features = vk::PhysicalDeviceFeatures::default().sampler_anisotropy(anisotropy);
        let priorities = [1.0f32];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family_index)
            .queue_priorities(&priorities)];
        let device_extensions = [ash::khr::swapchain::NAME.as_ptr()];
        let device_extensions = if surface.is_some() {
            &device_extensions[..]
        } else {
            &[]
        };
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(device_extensions)
            .enabled_features(&enabled_features);
        faults.step("creating the logical device")?;
        // SAFETY: the physical device belongs to this instance and the infos outlive the call.
        let device = unsafe { instance.create_device(physical_device, &device_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating the logical device"))?;
        let mut logical_device = LogicalDevice {
            device: device.clone(),
            command_pool: vk::CommandPool::null(),
            leak: false,
        };
        // SAFETY: the queue family and index were requested at device creation.
        let queue = unsafe { device.get_device_queue(queue_family_index, 0) };
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family_index)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        faults.step("creating a command pool")?;
        // SAFETY: a valid device and create info.
        let command_pool = unsafe { device.create_command_pool(&pool_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating a command pool"))?;
        logical_device.command_pool = command_pool;
        faults.step("creating the memory allocator")?;
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.clone(),
            device: device.clone(),
            physical_device,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        })
        .map_err(|error| RenderError::Allocation(error.to_string()))?;
        let presentation = surface.map(|surface| Presentation {
            surface,
            surface_functions,
            swapchain_functions: ash::khr::swapchain::Device::new(&instance, &device),
        });
        let gpu = GpuHandle(Arc::new(DeviceOwner {
            allocator: ManuallyDrop::new(Arc::new(Mutex::new(allocator))),
            log: log.clone(),
            device: logical_device,
            instance: instance_owner,
        }));
        Ok(GpuContext {
            instance,
            log,
            faults,
            physical_device,
            device_name,
            device,
            queue,
            command_pool,
            anisotropy,
            presentation,
            gpu,
        })
    }

    fn choose_device(
        instance: &ash::Instance,
        options: &ContextOptions,
        surface: Option<&PendingSurface>,
    ) -> Result<(vk::PhysicalDevice, u32, String), RenderError> {
        // SAFETY: a plain query on a valid instance.
        let devices = unsafe { instance.enumerate_physical_devices() }
            .map_err(|result| RenderError::vulkan(result, "listing Vulkan devices"))?;
        let mut candidates = Vec::new();
        for device in devices {
            // SAFETY: plain queries on a device of this instance.
            let (properties, families) = unsafe {
                (
                    instance.get_physical_device_properties(device),
                    instance.get_physical_device_queue_family_properties(device),
                )
            };
            let name = properties
                .device_name_as_c_str()
                .map(|name| name.to_string_lossy().into_owned())
                .unwrap_or_else(|_| String::from("unnamed device"));
            let presents = |index: usize| match surface {
                // SAFETY: a plain query; the surface belongs to this instance.
                Some((functions, surface)) => unsafe {
                    functions.get_physical_device_surface_support(device, index as u32, *surface)
                }
                .unwrap_or(false),
                None => true,
            };
            let family = families.iter().enumerate().position(|(index, family)| {
                family.queue_flags.contains(vk::QueueFlags::GRAPHICS) && presents(index)
            });
            if surface.is_some() && !Self::has_swapchain_extension(instance, device) {
                continue;
            }
            if let Some(family) = family {
                candidates.push((
                    device,
                    family as u32,
                    name,
                    device_rank(properties.device_type),
                ));
            }
        }
        if let Some(wanted) = &options.preferred_device {
            let wanted = wanted.to_lowercase();
            if let Some((device, family, name, _)) = candidates
                .iter()
                .find(|(_, _, name, _)| name.to_lowercase().contains(&wanted))
            {
                return Ok((*device, *family, name.clone()));
            }
        }
        candidates
            .into_iter()
            .max_by_key(|(_, _, _, rank)| *rank)
            .map(|(device, family, name, _)| (device, family, name))
            .ok_or(RenderError::NoDevice)
    }

    fn has_swapchain_extension(instance: &ash::Instance, device: vk::PhysicalDevice) -> bool {
        // SAFETY: a plain query on a device of this instance.
        let extensions = unsafe { instance.enumerate_device_extension_properties(device) };
        extensions.is_ok_and(|extensions| {
            extensions.iter().any(|extension| {
                extension
                    .extension_name_as_c_str()
                    .is_ok_and(|name| name == ash::khr::swapchain::NAME)
            })
        })
    }

    /// The validation messages so far (empty without validation).
    pub fn validation_log(&self) -> &ValidationLog {
        &self.log
    }

    /// The name of the chosen device, as the driver reports it.
    pub fn device_name(&self) -> &str {
        &self.device_name
    }

    /// The allocator, for libraries that allocate through it (the egui renderer). The
    /// holder must also hold a [`GpuHandle`] and free everything, and drop the allocator,
    /// before it drops that handle.
    pub(crate) fn shared_allocator(&self) -> Arc<Mutex<Allocator>> {
        Arc::clone(&self.gpu.0.allocator)
    }

    /// The device owner, for objects that destroy themselves: the device lives until the
    /// last handle is gone.
    pub(crate) fn handle(&self) -> GpuHandle {
        self.gpu.clone()
    }

    /// Records commands with `record`, submits them and waits until the GPU has run them.
    pub(crate) fn submit_and_wait(
        &self,
        record: impl FnOnce(&ash::Device, vk::CommandBuffer),
    ) -> Result<(), RenderError> {
        let allocate_info = vk::CommandBufferAllocateInfo::default()
            .command_pool(self.command_pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        self.step("allocating a command buffer")?;
        // SAFETY: the pool belongs to this device and is used from this thread only.
        let command_buffer = unsafe { self.device.allocate_command_buffers(&allocate_info) }
            .map_err(|result| RenderError::vulkan(result, "allocating a command buffer"))?[0];
        let result = (|| {
            let begin = vk::CommandBufferBeginInfo::default()
                .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
            // SAFETY: a freshly allocated command buffer in the initial state.
            unsafe { self.device.begin_command_buffer(command_buffer, &begin) }
                .map_err(|result| RenderError::vulkan(result, "beginning commands"))?;
            record(&self.device, command_buffer);
            // SAFETY: the buffer is recording; `record` only recorded commands into it.
            unsafe { self.device.end_command_buffer(command_buffer) }
                .map_err(|result| RenderError::vulkan(result, "ending commands"))?;
            let fence_info = vk::FenceCreateInfo::default();
            self.step("creating a fence")?;
            // SAFETY: a valid device.
            let fence = unsafe { self.device.create_fence(&fence_info, None) }
                .map_err(|result| RenderError::vulkan(result, "creating a fence"))?;
            let buffers = [command_buffer];
            let submit = [vk::SubmitInfo::default().command_buffers(&buffers)];
            // SAFETY: the command buffer is executable and the fence unsignalled; we wait for
            // the fence before touching either again.
            let submitted = unsafe {
                self.device
                    .queue_submit(self.queue, &submit, fence)
                    .and_then(|()| self.device.wait_for_fences(&[fence], true, u64::MAX))
            };
            // SAFETY: the fence has signalled (or the submit failed), so it is not in use.
            unsafe { self.device.destroy_fence(fence, None) };
            submitted.map_err(|result| match result {
                vk::Result::ERROR_DEVICE_LOST => RenderError::DeviceLost,
                result => RenderError::vulkan(result, "running commands"),
            })
        })();
        // SAFETY: the GPU has finished with the command buffer (or never received it).
        unsafe {
            self.device
                .free_command_buffers(self.command_pool, &[command_buffer])
        };
        result
    }
}

#[cfg(test)]
mod tests {
    use gpu_allocator::MemoryLocation;

    use super::*;
    use crate::render::memory::Buffer;

    /// Validation required, on lavapipe unless `BVH_STUDIO_GPU` names another device (as in
    /// `tests/render.rs`), writing into `log`.
    fn test_options(log: &ValidationLog) -> ContextOptions {
        ContextOptions {
            validation: true,
            preferred_device: Some(
                std::env::var("BVH_STUDIO_GPU").unwrap_or_else(|_| "llvmpipe".to_owned()),
            ),
            validation_log: Some(log.clone()),
            fail_at_step: None,
        }
    }

    #[test]
    fn a_context_dropped_before_an_object_made_on_it_keeps_the_device_until_that_object_goes() {
        let log = ValidationLog::default();
        let context = GpuContext::new(&test_options(&log))
            .unwrap_or_else(|error| panic!("a Vulkan device with validation is required: {error}"));
        let mut buffer = Buffer::new(
            &context,
            16,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::CpuToGpu,
            "outliving its context",
        )
        .expect("a buffer");
        let owner = context.handle().downgrade();
        drop(context);
        // The buffer's memory, and the device it lives on, are still there.
        buffer.write(&[7u32, 8, 9, 10]).expect("a mapped buffer");
        let bytes = buffer.bytes().expect("a mapped buffer");
        assert_eq!(bytes.get(..4), Some(&7u32.to_ne_bytes()[..]));
        assert!(
            owner.upgrade().is_some(),
            "the device lives on with the buffer"
        );
        assert!(log.messages().is_empty(), "{:?}", log.messages());
        drop(buffer);
        // The device went with the last object made on it, and was destroyed, not leaked:
        // anything left alive would have been reported at vkDestroyDevice or
        // vkDestroyInstance.
        assert!(
            owner.upgrade().is_none(),
            "the device outlived its last object"
        );
        assert!(log.messages().is_empty(), "{:?}", log.messages());
    }
}
