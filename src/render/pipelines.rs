//! The scene's pipelines (sky, floor, instanced limb boxes), their shared layout and push
//! constants, the unit-cube mesh and the mipmapped checker texture of the floor.

use std::io::Cursor;

use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::render::RenderError;
use crate::render::context::GpuContext;
use crate::render::memory::{Buffer, Image, ImageDescription};
use crate::render::owned::Owned;
use crate::render::shadow::{SHADOW_MAP_SIZE, ShadowMap};

/// Per-frame values every shader reads (`shaders/frame.glsl`), as a uniform buffer (std140).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct FrameUniforms {
    /// Column-major `clip_from_world`.
    pub clip_from_world: [f32; 16],
    /// Column-major transform into the shadow map's clip space.
    pub light_from_world: [f32; 16],
    /// Towards the sun (xyz) and its strength (w).
    pub sun_direction: [f32; 4],
    /// Camera position (xyz) and the distance at which the floor fades out (w).
    pub camera_position: [f32; 4],
    /// Floor height, checker square size, unused, unused.
    pub floor_params: [f32; 4],
    /// Column-major inverse of `clip_from_world`, to cast the rays of the sky and the floor.
    pub world_from_clip: [f32; 16],
    /// Shadow map size in texels, depth bias, unused, unused.
    pub shadow_params: [f32; 4],
}

/// One limb box as the vertex shader reads it: column-major `world_from_box`, then colour.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct GpuLimb {
    /// Column-major transform of the unit cube.
    pub world_from_box: [f32; 16],
    /// Linear RGBA.
    pub color: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct CubeVertex {
    position: [f32; 3],
    normal: [f32; 3],
}

/// The unit cube [-0.5, 0.5]^3: four vertices per face so each face has its own normal.
fn cube_mesh() -> (Vec<CubeVertex>, Vec<u16>) {
    let mut vertices = Vec::with_capacity(24);
    let mut indices = Vec::with_capacity(36);
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut normal = [0.0; 3];
            normal[axis] = sign;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = vertices.len() as u16;
            for (a, b) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
                let mut position = [0.0; 3];
                position[axis] = 0.5 * sign;
                position[u] = a;
                position[v] = b;
                vertices.push(CubeVertex { position, normal });
            }
            // Counter-clockwise seen from outside the face, so back faces can be culled.
            if sign > 0.0 {
                indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
            } else {
                indices.extend_from_slice(&[base, base + 2, base + 1, base, base + 3, base + 2]);
            }
        }
    }
    (vertices, indices)
}

/// A sphere of diameter 1 around the origin: `rings` bands of `segments` quads.
fn sphere_mesh(segments: u16, rings: u16) -> (Vec<CubeVertex>, Vec<u16>) {
    let mut vertices = Vec::new();
    for ring in 0..=rings {
        let polar = std::f32::consts::PI * f32::from(ring) / f32::from(rings);
        for segment in 0..=segments {
            let azimuth = std::f32::consts::TAU * f32::from(segment) / f32::from(segments);
            let normal = [
                polar.sin() * azimuth.cos(),
                polar.cos(),
                polar.sin() * azimuth.sin(),
            ];
            vertices.push(CubeVertex {
                position: normal.map(|component| component * 0.5),
                normal,
            });
        }
    }
    let mut indices = Vec::new();
    let row = segments + 1;
    for ring in 0..rings {
        for segment in 0..segments {
            let a = ring * row + segment;
            let b = a + row;
            indices.extend_from_slice(&[a, a + 1, b, a + 1, b + 1, b]);
        }
    }
    (vertices, indices)
}

/// The meshes limb and joint instances are drawn with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Mesh {
    /// The unit cube [-0.5, 0.5]^3.
    Cube,
    /// The sphere of diameter 1.
    Sphere,
}

/// Vertex and index buffers of one mesh.
struct MeshBuffers {
    vertices: Buffer,
    indices: Buffer,
    index_count: u32,
}

impl MeshBuffers {
    fn new(
        context: &GpuContext,
        (vertices, indices): (Vec<CubeVertex>, Vec<u16>),
        name: &str,
    ) -> Result<MeshBuffers, RenderError> {
        let mut vertex_buffer = Buffer::new(
            context,
            std::mem::size_of_val(&vertices[..]) as u64,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            MemoryLocation::CpuToGpu,
            name,
        )?;
        vertex_buffer.write(&vertices)?;
        let mut index_buffer = Buffer::new(
            context,
            std::mem::size_of_val(&indices[..]) as u64,
            vk::BufferUsageFlags::INDEX_BUFFER,
            MemoryLocation::CpuToGpu,
            name,
        )?;
        index_buffer.write(&indices)?;
        Ok(MeshBuffers {
            vertices: vertex_buffer,
            indices: index_buffer,
            index_count: indices.len() as u32,
        })
    }
}

/// Instances of one mesh to draw: the mesh, the instance buffer and how many.
pub(crate) struct InstanceBatch<'a> {
    /// Which mesh.
    pub mesh: Mesh,
    /// `GpuLimb` instances.
    pub instances: &'a Buffer,
    /// How many instances.
    pub count: u32,
}

/// Size of the checker texture's top level (it holds 2 x 2 squares).
const CHECKER_SIZE: u32 = 64;

/// The checker's two colours in sRGB bytes.
const CHECKER_LIGHT: u8 = 206;
const CHECKER_DARK: u8 = 158;

fn linear_to_srgb(value: f32) -> u8 {
    let c = if value <= 0.003_130_8 {
        value * 12.92
    } else {
        1.055 * value.powf(1.0 / 2.4) - 0.055
    };
    (c * 255.0).round().clamp(0.0, 255.0) as u8
}

/// Every mip level of the checker, largest first, each averaged in linear light.
fn checker_mips() -> Vec<(u32, Vec<u8>)> {
    let mut level: Vec<f32> = (0..CHECKER_SIZE * CHECKER_SIZE)
        .map(|i| {
            let (x, y) = (i % CHECKER_SIZE, i / CHECKER_SIZE);
            let light = (x < CHECKER_SIZE / 2) == (y < CHECKER_SIZE / 2);
            crate::scene::linear_from_srgb_byte(if light { CHECKER_LIGHT } else { CHECKER_DARK })
        })
        .collect();
    let mut size = CHECKER_SIZE;
    let mut mips = Vec::new();
    loop {
        let bytes = level
            .iter()
            .flat_map(|&value| {
                let byte = linear_to_srgb(value);
                [byte, byte, byte, 255]
            })
            .collect();
        mips.push((size, bytes));
        if size == 1 {
            return mips;
        }
        let half = size / 2;
        level = (0..half * half)
            .map(|i| {
                let (x, y) = (2 * (i % half), 2 * (i / half));
                let at = |x: u32, y: u32| level[(y * size + x) as usize];
                0.25 * (at(x, y) + at(x + 1, y) + at(x, y + 1) + at(x + 1, y + 1))
            })
            .collect();
        size = half;
    }
}

fn shader_module(
    context: &GpuContext,
    spirv: &[u8],
) -> Result<Owned<vk::ShaderModule>, RenderError> {
    let words = ash::util::read_spv(&mut Cursor::new(spirv))
        .map_err(|error| RenderError::Shader(error.to_string()))?;
    let info = vk::ShaderModuleCreateInfo::default().code(&words);
    context.step("creating a shader module")?;
    // SAFETY: the words are SPIR-V compiled by build.rs for this renderer.
    let module = unsafe { context.device.create_shader_module(&info, None) }
        .map_err(|result| RenderError::vulkan(result, "creating a shader module"))?;
    Ok(Owned::new(context, module))
}

macro_rules! spirv {
    ($name:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))
    };
}

/// Fixed-function choices that differ between the scene's pipelines.
struct PipelineRecipe<'a> {
    vertex: &'a [u8],
    fragment: &'a [u8],
    bindings: &'a [vk::VertexInputBindingDescription],
    attributes: &'a [vk::VertexInputAttributeDescription],
    depth_test: bool,
    /// A depth-only pipeline for the shadow pass (no fragment shader, depth bias).
    shadow_caster: bool,
}

/// The uniform buffer and descriptor set of one frame in flight.
struct UniformSlot {
    uniforms: Buffer,
    set: vk::DescriptorSet,
}

/// The sky, floor, limb and shadow pipelines, and the resources they draw with. Every
/// object is owned by a field that destroys it; they drop in this order once no pending
/// command buffer uses them.
pub(crate) struct ScenePipelines {
    sky: Owned<vk::Pipeline>,
    floor: Owned<vk::Pipeline>,
    limbs: Owned<vk::Pipeline>,
    limb_shadows: Owned<vk::Pipeline>,
    layout: Owned<vk::PipelineLayout>,
    // Frees the slots' descriptor sets.
    _descriptor_pool: Owned<vk::DescriptorPool>,
    _set_layout: Owned<vk::DescriptorSetLayout>,
    slots: Vec<UniformSlot>,
    shadow_map: ShadowMap,
    cube: MeshBuffers,
    sphere: MeshBuffers,
    // Held for the descriptor sets, which refer to them.
    _checker: Image,
    _sampler: Owned<vk::Sampler>,
}

impl ScenePipelines {
    /// Builds the pipelines for `render_pass` drawn with `samples` per pixel, with
    /// `frame_slots` frames in flight (each has its own uniform buffer and descriptor set).
    pub(crate) fn new(
        context: &GpuContext,
        render_pass: vk::RenderPass,
        samples: vk::SampleCountFlags,
        frame_slots: usize,
    ) -> Result<ScenePipelines, RenderError> {
        let device = &context.device;
        let binding = |index, kind, stages| {
            vk::DescriptorSetLayoutBinding::default()
                .binding(index)
                .descriptor_type(kind)
                .descriptor_count(1)
                .stage_flags(stages)
        };
        let bindings = [
            binding(
                0,
                vk::DescriptorType::UNIFORM_BUFFER,
                vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
            ),
            binding(
                1,
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                vk::ShaderStageFlags::FRAGMENT,
            ),
            binding(
                2,
                vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                vk::ShaderStageFlags::FRAGMENT,
            ),
        ];
        let set_layout_info = vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings);
        context.step("creating a descriptor set layout")?;
        // SAFETY: a valid device and create info.
        let set_layout = unsafe { device.create_descriptor_set_layout(&set_layout_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating a descriptor set layout"))?;
        // Owned from here on: a failure below destroys it, and so on for each object.
        let set_layout = Owned::new(context, set_layout);
        let set_layouts = [set_layout.raw()];
        let layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        context.step("creating the pipeline layout")?;
        // SAFETY: a valid device; the set layout lives as long as the pipeline layout.
        let layout = unsafe { device.create_pipeline_layout(&layout_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating the pipeline layout"))?;
        let layout = Owned::new(context, layout);

        let per_vertex = vk::VertexInputBindingDescription {
            binding: 0,
            stride: std::mem::size_of::<CubeVertex>() as u32,
            input_rate: vk::VertexInputRate::VERTEX,
        };
        let per_instance = vk::VertexInputBindingDescription {
            binding: 1,
            stride: std::mem::size_of::<GpuLimb>() as u32,
            input_rate: vk::VertexInputRate::INSTANCE,
        };
        let vec3 = vk::Format::R32G32B32_SFLOAT;
        let vec4 = vk::Format::R32G32B32A32_SFLOAT;
        let attribute = |location, binding, format, offset| vk::VertexInputAttributeDescription {
            location,
            binding,
            format,
            offset,
        };
        let limb_attributes = [
            attribute(0, 0, vec3, 0),
            attribute(1, 0, vec3, 12),
            attribute(2, 1, vec4, 0),
            attribute(3, 1, vec4, 16),
            attribute(4, 1, vec4, 32),
            attribute(5, 1, vec4, 48),
            attribute(6, 1, vec4, 64),
        ];
        let shadow_attributes = [
            limb_attributes[0],
            limb_attributes[2],
            limb_attributes[3],
            limb_attributes[4],
            limb_attributes[5],
        ];
        let recipes = [
            PipelineRecipe {
                vertex: spirv!("sky.vert"),
                fragment: spirv!("sky.frag"),
                bindings: &[],
                attributes: &[],
                depth_test: false,
                shadow_caster: false,
            },
            PipelineRecipe {
                vertex: spirv!("floor.vert"),
                fragment: spirv!("floor.frag"),
                bindings: &[],
                attributes: &[],
                depth_test: true,
                shadow_caster: false,
            },
            PipelineRecipe {
                vertex: spirv!("limb.vert"),
                fragment: spirv!("limb.frag"),
                bindings: &[per_vertex, per_instance],
                attributes: &limb_attributes,
                depth_test: true,
                shadow_caster: false,
            },
        ];
        let shadow_map = ShadowMap::new(context)?;
        let mut pipelines = Vec::with_capacity(recipes.len() + 1);
        for recipe in &recipes {
            pipelines.push(Self::pipeline(
                context,
                render_pass,
                samples,
                layout.raw(),
                recipe,
            )?);
        }
        pipelines.push(Self::pipeline(
            context,
            shadow_map.render_pass.raw(),
            vk::SampleCountFlags::TYPE_1,
            layout.raw(),
            &PipelineRecipe {
                vertex: spirv!("limb_shadow.vert"),
                fragment: &[],
                bindings: &[per_vertex, per_instance],
                attributes: &shadow_attributes,
                depth_test: true,
                shadow_caster: true,
            },
        )?);

        let cube = MeshBuffers::new(context, cube_mesh(), "cube")?;
        let sphere = MeshBuffers::new(context, sphere_mesh(16, 10), "sphere")?;

        let checker = Self::upload_checker(context)?;
        let mip_count = checker_mips().len() as f32;
        let sampler_info = vk::SamplerCreateInfo::default()
            .mag_filter(vk::Filter::LINEAR)
            .min_filter(vk::Filter::LINEAR)
            .mipmap_mode(vk::SamplerMipmapMode::LINEAR)
            .address_mode_u(vk::SamplerAddressMode::REPEAT)
            .address_mode_v(vk::SamplerAddressMode::REPEAT)
            .address_mode_w(vk::SamplerAddressMode::REPEAT)
            .anisotropy_enable(context.anisotropy)
            .max_anisotropy(if context.anisotropy { 8.0 } else { 1.0 })
            .max_lod(mip_count);
        context.step("creating a sampler")?;
        // SAFETY: a valid device; anisotropy is enabled only when the device feature is on.
        let sampler = unsafe { device.create_sampler(&sampler_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating a sampler"))?;
        let sampler = Owned::new(context, sampler);
        let slot_count = frame_slots.max(1) as u32;
        let pool_sizes = [
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::UNIFORM_BUFFER,
                descriptor_count: slot_count,
            },
            vk::DescriptorPoolSize {
                ty: vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
                descriptor_count: 2 * slot_count,
            },
        ];
        let pool_info = vk::DescriptorPoolCreateInfo::default()
            .max_sets(slot_count)
            .pool_sizes(&pool_sizes);
        context.step("creating a descriptor pool")?;
        // SAFETY: a valid device and create info.
        let descriptor_pool = unsafe { device.create_descriptor_pool(&pool_info, None) }
            .map_err(|result| RenderError::vulkan(result, "creating a descriptor pool"))?;
        let descriptor_pool = Owned::new(context, descriptor_pool);
        let mut slots = Vec::with_capacity(slot_count as usize);
        for _ in 0..slot_count {
            let uniforms = Buffer::new(
                context,
                std::mem::size_of::<FrameUniforms>() as u64,
                vk::BufferUsageFlags::UNIFORM_BUFFER,
                MemoryLocation::CpuToGpu,
                "frame uniforms",
            )?;
            let allocate_info = vk::DescriptorSetAllocateInfo::default()
                .descriptor_pool(descriptor_pool.raw())
                .set_layouts(&set_layouts);
            context.step("allocating a descriptor set")?;
            // SAFETY: the pool has room for one set per slot; the pool frees the set.
            let set = unsafe { device.allocate_descriptor_sets(&allocate_info) }
                .map_err(|result| RenderError::vulkan(result, "allocating a descriptor set"))?[0];
            let buffer_info = [vk::DescriptorBufferInfo {
                buffer: uniforms.raw,
                offset: 0,
                range: std::mem::size_of::<FrameUniforms>() as u64,
            }];
            let checker_info = [vk::DescriptorImageInfo {
                sampler: sampler.raw(),
                image_view: checker.view,
                image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
            }];
            let shadow_info = [vk::DescriptorImageInfo {
                sampler: shadow_map.sampler.raw(),
                image_view: shadow_map.image.view,
                image_layout: vk::ImageLayout::DEPTH_STENCIL_READ_ONLY_OPTIMAL,
            }];
            let writes = [
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(0)
                    .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                    .buffer_info(&buffer_info),
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(1)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(&checker_info),
                vk::WriteDescriptorSet::default()
                    .dst_set(set)
                    .dst_binding(2)
                    .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                    .image_info(&shadow_info),
            ];
            // SAFETY: the new set is not in use by any command buffer.
            unsafe { device.update_descriptor_sets(&writes, &[]) };
            slots.push(UniformSlot { uniforms, set });
        }

        let mut pipelines = pipelines.into_iter();
        let mut next_pipeline = || {
            pipelines
                .next()
                .ok_or(RenderError::Unsupported("a pipeline that was not made"))
        };
        Ok(ScenePipelines {
            sky: next_pipeline()?,
            floor: next_pipeline()?,
            limbs: next_pipeline()?,
            limb_shadows: next_pipeline()?,
            layout,
            _descriptor_pool: descriptor_pool,
            _set_layout: set_layout,
            slots,
            shadow_map,
            cube,
            sphere,
            _checker: checker,
            _sampler: sampler,
        })
    }

    fn pipeline(
        context: &GpuContext,
        render_pass: vk::RenderPass,
        samples: vk::SampleCountFlags,
        layout: vk::PipelineLayout,
        recipe: &PipelineRecipe<'_>,
    ) -> Result<Owned<vk::Pipeline>, RenderError> {
        let device = &context.device;
        // The modules are destroyed when they drop, once the pipeline is made (or not).
        let vertex = shader_module(context, recipe.vertex)?;
        let fragment = if recipe.shadow_caster {
            None
        } else {
            Some(shader_module(context, recipe.fragment)?)
        };
        let all_stages = [
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::VERTEX)
                .module(vertex.raw())
                .name(c"main"),
            vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::FRAGMENT)
                .module(
                    fragment
                        .as_ref()
                        .map_or(vk::ShaderModule::null(), Owned::raw),
                )
                .name(c"main"),
        ];
        let stages = if recipe.shadow_caster {
            &all_stages[..1]
        } else {
            &all_stages[..]
        };
        let vertex_input = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(recipe.bindings)
            .vertex_attribute_descriptions(recipe.attributes);
        let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
            .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default()
            .viewport_count(1)
            .scissor_count(1);
        let rasterization = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            // The sky and floor are single-sided anyway; closed meshes lose their back faces.
            .cull_mode(if recipe.bindings.is_empty() {
                vk::CullModeFlags::NONE
            } else {
                vk::CullModeFlags::BACK
            })
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0)
            // Casters are pushed away from the sun so lit surfaces do not shadow themselves.
            .depth_bias_enable(recipe.shadow_caster)
            .depth_bias_constant_factor(1.5)
            .depth_bias_slope_factor(2.0);
        let multisample =
            vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(samples);
        let depth = vk::PipelineDepthStencilStateCreateInfo::default()
            .depth_test_enable(recipe.depth_test)
            .depth_write_enable(recipe.depth_test)
            .depth_compare_op(vk::CompareOp::LESS_OR_EQUAL);
        let blend_attachment = [vk::PipelineColorBlendAttachmentState::default()
            .color_write_mask(vk::ColorComponentFlags::RGBA)];
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(&blend_attachment);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let info = [vk::GraphicsPipelineCreateInfo::default()
            .stages(stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&input_assembly)
            .viewport_state(&viewport)
            .rasterization_state(&rasterization)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout)
            .render_pass(render_pass)
            .subpass(0)];
        context.step("creating a pipeline")?;
        // SAFETY: every state struct outlives the call; the layout and render pass are valid.
        let created =
            unsafe { device.create_graphics_pipelines(vk::PipelineCache::null(), &info, None) };
        match created {
            Ok(pipelines) => pipelines
                .first()
                .map(|&pipeline| Owned::new(context, pipeline))
                .ok_or(RenderError::Unsupported(
                    "a pipeline the driver did not return",
                )),
            Err((pipelines, result)) => {
                // Any pipeline made before the failure is destroyed with its guard.
                drop(
                    pipelines
                        .into_iter()
                        .filter(|pipeline| *pipeline != vk::Pipeline::null())
                        .map(|pipeline| Owned::new(context, pipeline))
                        .collect::<Vec<_>>(),
                );
                Err(RenderError::vulkan(result, "creating a pipeline"))
            }
        }
    }

    fn upload_checker(context: &GpuContext) -> Result<Image, RenderError> {
        let mips = checker_mips();
        let bytes: Vec<u8> = mips
            .iter()
            .flat_map(|(_, level)| level.iter().copied())
            .collect();
        let mut staging = Buffer::new(
            context,
            bytes.len() as u64,
            vk::BufferUsageFlags::TRANSFER_SRC,
            MemoryLocation::CpuToGpu,
            "checker staging",
        )?;
        staging.write(&bytes)?;
        let image = Image::new(
            context,
            &ImageDescription {
                extent: vk::Extent2D {
                    width: CHECKER_SIZE,
                    height: CHECKER_SIZE,
                },
                format: vk::Format::R8G8B8A8_SRGB,
                usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST,
                samples: vk::SampleCountFlags::TYPE_1,
                mip_levels: mips.len() as u32,
                aspect: vk::ImageAspectFlags::COLOR,
            },
            "floor checker",
        )?;
        let mut offset = 0u64;
        let regions: Vec<vk::BufferImageCopy> = mips
            .iter()
            .enumerate()
            .map(|(level, (size, data))| {
                let region = vk::BufferImageCopy::default()
                    .buffer_offset(offset)
                    .image_subresource(vk::ImageSubresourceLayers {
                        aspect_mask: vk::ImageAspectFlags::COLOR,
                        mip_level: level as u32,
                        base_array_layer: 0,
                        layer_count: 1,
                    })
                    .image_extent(vk::Extent3D {
                        width: *size,
                        height: *size,
                        depth: 1,
                    });
                offset += data.len() as u64;
                region
            })
            .collect();
        let range = vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: mips.len() as u32,
            base_array_layer: 0,
            layer_count: 1,
        };
        let result = context.submit_and_wait(|device, command_buffer| {
            let to_transfer = vk::ImageMemoryBarrier::default()
                .old_layout(vk::ImageLayout::UNDEFINED)
                .new_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                .dst_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(image.raw)
                .subresource_range(range);
            let to_shader = vk::ImageMemoryBarrier::default()
                .old_layout(vk::ImageLayout::TRANSFER_DST_OPTIMAL)
                .new_layout(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL)
                .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
                .dst_access_mask(vk::AccessFlags::SHADER_READ)
                .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                .image(image.raw)
                .subresource_range(range);
            // SAFETY: recording into the upload command buffer; the barriers cover the whole
            // image and the regions lie inside the staging buffer and the mip levels.
            unsafe {
                device.cmd_pipeline_barrier(
                    command_buffer,
                    vk::PipelineStageFlags::TOP_OF_PIPE,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[to_transfer],
                );
                device.cmd_copy_buffer_to_image(
                    command_buffer,
                    staging.raw,
                    image.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &regions,
                );
                device.cmd_pipeline_barrier(
                    command_buffer,
                    vk::PipelineStageFlags::TRANSFER,
                    vk::PipelineStageFlags::FRAGMENT_SHADER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[to_shader],
                );
            }
        });
        result.map(|()| image)
    }

    /// Writes the uniforms of frame slot `slot` (whose previous frame must have finished).
    pub(crate) fn write_frame(
        &mut self,
        slot: usize,
        uniforms: &FrameUniforms,
    ) -> Result<(), RenderError> {
        let slot = self
            .slots
            .get_mut(slot)
            .ok_or(RenderError::Unsupported("a frame slot past the ring"))?;
        slot.uniforms.write(std::slice::from_ref(uniforms))
    }

    fn cmd_bind_frame(&self, device: &ash::Device, command_buffer: vk::CommandBuffer, slot: usize) {
        let set = self.slots[slot % self.slots.len()].set;
        // SAFETY: recording into a command buffer in the recording state; the set matches the
        // shared layout and lives as long as the pipelines.
        unsafe {
            device.cmd_bind_descriptor_sets(
                command_buffer,
                vk::PipelineBindPoint::GRAPHICS,
                self.layout.raw(),
                0,
                &[set],
                &[],
            )
        };
    }

    fn cmd_viewport(device: &ash::Device, command_buffer: vk::CommandBuffer, area: vk::Rect2D) {
        let viewport = vk::Viewport {
            x: area.offset.x as f32,
            y: area.offset.y as f32,
            width: area.extent.width as f32,
            height: area.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        };
        let scissor = area;
        // SAFETY: recording into a command buffer in the recording state.
        unsafe {
            device.cmd_set_viewport(command_buffer, 0, &[viewport]);
            device.cmd_set_scissor(command_buffer, 0, &[scissor]);
        }
    }

    fn cmd_draw_instances(
        &self,
        device: &ash::Device,
        command_buffer: vk::CommandBuffer,
        pipeline: vk::Pipeline,
        batches: &[InstanceBatch<'_>],
    ) {
        // SAFETY: recording inside a render pass the pipeline was built for.
        unsafe {
            device.cmd_bind_pipeline(command_buffer, vk::PipelineBindPoint::GRAPHICS, pipeline)
        };
        for batch in batches.iter().filter(|batch| batch.count > 0) {
            let mesh = match batch.mesh {
                Mesh::Cube => &self.cube,
                Mesh::Sphere => &self.sphere,
            };
            // SAFETY: the buffers live until the frame's fence has signalled; the instance
            // buffer holds `count` instances.
            unsafe {
                device.cmd_bind_vertex_buffers(
                    command_buffer,
                    0,
                    &[mesh.vertices.raw, batch.instances.raw],
                    &[0, 0],
                );
                device.cmd_bind_index_buffer(
                    command_buffer,
                    mesh.indices.raw,
                    0,
                    vk::IndexType::UINT16,
                );
                device.cmd_draw_indexed(command_buffer, mesh.index_count, batch.count, 0, 0, 0);
            }
        }
    }

    /// Records the whole shadow pass: the limbs drawn from the sun into the shadow map. Must be
    /// recorded outside a render pass, before [`ScenePipelines::cmd_draw`].
    pub(crate) fn cmd_draw_shadows(
        &self,
        device: &ash::Device,
        command_buffer: vk::CommandBuffer,
        slot: usize,
        batches: &[InstanceBatch<'_>],
    ) {
        self.shadow_map.cmd_begin(device, command_buffer);
        Self::cmd_viewport(
            device,
            command_buffer,
            vk::Rect2D {
                offset: vk::Offset2D { x: 0, y: 0 },
                extent: vk::Extent2D {
                    width: SHADOW_MAP_SIZE,
                    height: SHADOW_MAP_SIZE,
                },
            },
        );
        self.cmd_bind_frame(device, command_buffer, slot);
        self.cmd_draw_instances(device, command_buffer, self.limb_shadows.raw(), batches);
        // SAFETY: ends the shadow render pass begun above.
        unsafe { device.cmd_end_render_pass(command_buffer) };
    }

    /// Records the sky, the floor and the instance batches into `viewport`, inside the scene
    /// render pass.
    pub(crate) fn cmd_draw(
        &self,
        device: &ash::Device,
        command_buffer: vk::CommandBuffer,
        slot: usize,
        viewport: vk::Rect2D,
        batches: &[InstanceBatch<'_>],
    ) {
        Self::cmd_viewport(device, command_buffer, viewport);
        self.cmd_bind_frame(device, command_buffer, slot);
        // SAFETY: recording inside the scene render pass these pipelines were built for.
        unsafe {
            let graphics = vk::PipelineBindPoint::GRAPHICS;
            device.cmd_bind_pipeline(command_buffer, graphics, self.sky.raw());
            device.cmd_draw(command_buffer, 3, 1, 0, 0);
            device.cmd_bind_pipeline(command_buffer, graphics, self.floor.raw());
            device.cmd_draw(command_buffer, 6, 1, 0, 0);
        }
        self.cmd_draw_instances(device, command_buffer, self.limbs.raw(), batches);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_checker_has_a_mip_chain_down_to_one_pixel_of_the_average_colour() {
        let mips = checker_mips();
        assert_eq!(mips.len(), 7);
        assert_eq!(mips[0].0, CHECKER_SIZE);
        let (size, last) = mips.last().expect("levels");
        assert_eq!(*size, 1);
        let average = 0.5
            * (crate::scene::linear_from_srgb_byte(CHECKER_LIGHT)
                + crate::scene::linear_from_srgb_byte(CHECKER_DARK));
        assert_eq!(last[0], linear_to_srgb(average));
    }

    #[test]
    fn the_cube_has_outward_normals_and_every_face() {
        let (vertices, indices) = cube_mesh();
        assert_eq!((vertices.len(), indices.len()), (24, 36));
        for vertex in &vertices {
            let along: f32 = (0..3).map(|i| vertex.position[i] * vertex.normal[i]).sum();
            assert!((along - 0.5).abs() < 1e-6);
        }
        assert_counter_clockwise_from_outside(&vertices, &indices);
    }

    /// Every triangle's winding normal points the way its vertices' normals do.
    fn assert_counter_clockwise_from_outside(vertices: &[CubeVertex], indices: &[u16]) {
        for triangle in indices.chunks_exact(3) {
            let [a, b, c] =
                [0, 1, 2].map(|k| glam::Vec3::from(vertices[triangle[k] as usize].position));
            let winding = (b - a).cross(c - a);
            let outward = glam::Vec3::from(vertices[triangle[0] as usize].normal);
            // Triangles at the poles have no area; allow their rounding.
            assert!(
                winding.dot(outward) >= -1e-6,
                "triangle {triangle:?} faces inwards"
            );
        }
    }

    #[test]
    fn the_sphere_has_unit_diameter_and_outward_normals() {
        let (vertices, indices) = sphere_mesh(16, 10);
        assert_eq!(indices.len(), 16 * 10 * 6);
        assert_counter_clockwise_from_outside(&vertices, &indices);
        assert!(
            indices
                .iter()
                .all(|&index| (index as usize) < vertices.len())
        );
        for vertex in &vertices {
            let radius: f32 = vertex.position.iter().map(|c| c * c).sum::<f32>().sqrt();
            assert!((radius - 0.5).abs() < 1e-5);
        }
    }

    #[test]
    fn gpu_structs_have_the_shaders_layout() {
        assert_eq!(std::mem::size_of::<FrameUniforms>(), 256);
        assert_eq!(std::mem::size_of::<GpuLimb>(), 80);
    }
}
