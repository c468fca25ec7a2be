//! The GPU side of the renderer: adapter and device, the two pipelines (disks and lines) built
//! from `shaders/*.wgsl`, instance buffers that grow but are not re-created while the counts fit,
//! and an offscreen target with read-back into an image.
//!
//! `SceneRenderer` draws into any render pass of a given colour format — an offscreen texture
//! here, an egui paint callback in the GUI. `Offscreen` owns a device and a target and returns
//! finished pictures (scene plus legend strip).

use super::{overlay, Camera, DrawList, Snapshot, Style, BACKGROUND_RGB};
use image::RgbaImage;
use std::time::Instant;
use wgpu::util::DeviceExt;

/// The WGSL sources, as the pipelines compile them (the common part prepended to each).
pub const COMMON_WGSL: &str = include_str!("../../../shaders/common.wgsl");
pub const DISKS_WGSL: &str = include_str!("../../../shaders/disks.wgsl");
pub const LINES_WGSL: &str = include_str!("../../../shaders/lines.wgsl");

/// A pipeline's full shader source.
pub fn shader_source(own: &str) -> String {
    format!("{COMMON_WGSL}\n{own}")
}

#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    #[error("no GPU adapter found ({0}). rockdem renders on any Vulkan or OpenGL driver; on a machine without a GPU install Mesa's software drivers (Debian: `apt-get install mesa-vulkan-drivers libvulkan1 libegl1 libgl1-mesa-dri`), or pick a backend with WGPU_BACKEND=vulkan|gl")]
    NoAdapter(String),
    #[error("cannot open a device on the adapter {adapter}: {message}")]
    Device { adapter: String, message: String },
    #[error("reading the picture back from the GPU failed: {0}")]
    Readback(String),
}

/// An adapter, its device and queue.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
}

impl GpuContext {
    /// Opens the first adapter the system offers (the backends and adapter can be chosen with
    /// wgpu's environment variables WGPU_BACKEND and WGPU_ADAPTER_NAME).
    pub fn new() -> Result<GpuContext, RenderError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter =
            pollster::block_on(
                instance.request_adapter(&wgpu::RequestAdapterOptions {
                    power_preference: wgpu::PowerPreference::from_env()
                        .unwrap_or(wgpu::PowerPreference::HighPerformance),
                    force_fallback_adapter: false,
                    compatible_surface: None,
                    apply_limit_buckets: false,
                }),
            )
            .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("rockdem"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| RenderError::Device {
            adapter: info.name.clone(),
            message: e.to_string(),
        })?;
        Ok(GpuContext {
            device,
            queue,
            info,
        })
    }

    /// "llvmpipe (LLVM 15.0.6, 256 bits) — Vulkan, Cpu": what the log line names.
    pub fn describe(&self) -> String {
        format!(
            "{} — {:?}, {:?}",
            self.info.name, self.info.backend, self.info.device_type
        )
    }
}

/// The view uniform (`View` in shaders/common.wgsl).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct ViewUniform {
    centre: [f32; 2],
    px_per_m: f32,
    srgb_target: u32,
    viewport: [f32; 2],
    outline_px: f32,
    _pad: f32,
}

/// An instance buffer that grows by doubling and is otherwise reused.
struct InstanceBuffer {
    buffer: wgpu::Buffer,
    capacity: usize,
    stride: usize,
    len: u32,
    label: &'static str,
}

impl InstanceBuffer {
    fn new(device: &wgpu::Device, stride: usize, label: &'static str) -> Self {
        let capacity = 1024;
        Self {
            buffer: Self::create(device, capacity * stride, label),
            capacity,
            stride,
            len: 0,
            label,
        }
    }

    fn create(device: &wgpu::Device, bytes: usize, label: &str) -> wgpu::Buffer {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        })
    }

    /// Uploads `data`; returns true when the buffer had to be re-created (grown).
    fn upload(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, data: &[u8]) -> bool {
        let count = data.len() / self.stride;
        let mut grew = false;
        if count > self.capacity {
            self.capacity = count.next_power_of_two();
            self.buffer = Self::create(device, self.capacity * self.stride, self.label);
            grew = true;
        }
        if !data.is_empty() {
            queue.write_buffer(&self.buffer, 0, data);
        }
        self.len = count as u32;
        grew
    }
}

/// The pipelines and buffers that draw a `DrawList` into a render pass.
pub struct SceneRenderer {
    disk_pipeline: wgpu::RenderPipeline,
    line_pipeline: wgpu::RenderPipeline,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    disks: InstanceBuffer,
    lines: InstanceBuffer,
    srgb_target: bool,
    /// Instance buffers re-created so far (they grow only when the counts outgrow them).
    pub buffer_creations: usize,
}

impl SceneRenderer {
    /// Pipelines for a colour target of `format`.
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> SceneRenderer {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("rockdem view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("rockdem view"),
            contents: bytemuck::bytes_of(&ViewUniform::zeroed()),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("rockdem view"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("rockdem"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let disk_attributes = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32, 2 => Uint32];
        let line_attributes = wgpu::vertex_attr_array![
            0 => Float32x2, 1 => Float32x2, 2 => Float32, 3 => Float32, 4 => Uint32
        ];
        let pipeline = |name: &str,
                        own: &str,
                        vs: &str,
                        fs: &str,
                        attrs: &[wgpu::VertexAttribute],
                        stride: usize| {
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(name),
                source: wgpu::ShaderSource::Wgsl(shader_source(own).into()),
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(name),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &[Some(wgpu::VertexBufferLayout {
                        array_stride: stride as u64,
                        step_mode: wgpu::VertexStepMode::Instance,
                        attributes: attrs,
                    })],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let disk_stride = std::mem::size_of::<super::DiskInstance>();
        let line_stride = std::mem::size_of::<super::LineInstance>();
        SceneRenderer {
            disk_pipeline: pipeline(
                "rockdem disks",
                DISKS_WGSL,
                "vs_disk",
                "fs_disk",
                &disk_attributes,
                disk_stride,
            ),
            line_pipeline: pipeline(
                "rockdem lines",
                LINES_WGSL,
                "vs_line",
                "fs_line",
                &line_attributes,
                line_stride,
            ),
            uniform,
            bind_group,
            disks: InstanceBuffer::new(device, disk_stride, "rockdem disk instances"),
            lines: InstanceBuffer::new(device, line_stride, "rockdem line instances"),
            srgb_target: format.is_srgb(),
            buffer_creations: 0,
        }
    }

    /// Uploads the geometry and the view for a viewport of `viewport_px` pixels.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        geometry: &DrawList,
        camera: &Camera,
        viewport_px: (f32, f32),
        outline_px: f32,
    ) {
        let view = ViewUniform {
            centre: [camera.centre.x as f32, camera.centre.y as f32],
            px_per_m: camera.px_per_m as f32,
            srgb_target: self.srgb_target as u32,
            viewport: [viewport_px.0, viewport_px.1],
            outline_px,
            _pad: 0.0,
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&view));
        let grew_disks = self
            .disks
            .upload(device, queue, bytemuck::cast_slice(&geometry.disks));
        let grew_lines = self
            .lines
            .upload(device, queue, bytemuck::cast_slice(&geometry.lines));
        self.buffer_creations += grew_disks as usize + grew_lines as usize;
    }

    /// Draws what `prepare` uploaded.
    pub fn paint(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_bind_group(0, &self.bind_group, &[]);
        if self.disks.len > 0 {
            pass.set_pipeline(&self.disk_pipeline);
            pass.set_vertex_buffer(0, self.disks.buffer.slice(..));
            pass.draw(0..6, 0..self.disks.len);
        }
        if self.lines.len > 0 {
            pass.set_pipeline(&self.line_pipeline);
            pass.set_vertex_buffer(0, self.lines.buffer.slice(..));
            pass.draw(0..6, 0..self.lines.len);
        }
    }
}

use bytemuck::Zeroable;

/// Timings of the last offscreen picture, ms.
#[derive(Debug, Clone, Copy, Default)]
pub struct FrameTimes {
    /// Building instance lists on the CPU.
    pub geometry_ms: f64,
    /// Upload, draw and wait for the GPU.
    pub draw_ms: f64,
    /// Copy to a buffer, map and unpack into an image.
    pub readback_ms: f64,
    /// The legend strip.
    pub overlay_ms: f64,
}

/// A target texture and its read-back buffer, for one picture size.
struct Target {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    readback: wgpu::Buffer,
    width: u32,
    height: u32,
    padded_row: u32,
}

/// Renders pictures offscreen: a device, the scene renderer and a target reused while the
/// picture size stays the same.
pub struct Offscreen {
    pub ctx: GpuContext,
    pub scene: SceneRenderer,
    target: Option<Target>,
    geometry: DrawList,
    pub times: FrameTimes,
    /// Targets created so far (one per picture size).
    pub target_creations: usize,
}

/// Offscreen pictures are drawn into an sRGB texture, so blending happens in linear light.
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

impl Offscreen {
    pub fn new() -> Result<Offscreen, RenderError> {
        let ctx = GpuContext::new()?;
        let scene = SceneRenderer::new(&ctx.device, OFFSCREEN_FORMAT);
        Ok(Offscreen {
            ctx,
            scene,
            target: None,
            geometry: DrawList::default(),
            times: FrameTimes::default(),
            target_creations: 0,
        })
    }

    /// A finished picture: the snapshot seen by `camera`, with the style's legend strip.
    pub fn picture(
        &mut self,
        snap: &Snapshot,
        style: &Style,
        camera: &Camera,
    ) -> Result<RgbaImage, RenderError> {
        let t = Instant::now();
        self.geometry.rebuild(snap, style);
        self.times.geometry_ms = t.elapsed().as_secs_f64() * 1e3;
        let scene = self.draw(camera, style)?;
        let t = Instant::now();
        let out = if style.legend {
            overlay::with_legend(scene, snap, style, camera, self.geometry.range)
        } else {
            scene
        };
        self.times.overlay_ms = t.elapsed().as_secs_f64() * 1e3;
        Ok(out)
    }

    /// The scene alone (no legend) from the geometry already built.
    fn draw(&mut self, camera: &Camera, style: &Style) -> Result<RgbaImage, RenderError> {
        let t = Instant::now();
        let (w, h) = (camera.width, camera.height);
        if self
            .target
            .as_ref()
            .is_none_or(|t| t.width != w || t.height != h)
        {
            self.target = Some(self.create_target(w, h));
            self.target_creations += 1;
        }
        let device = &self.ctx.device;
        let queue = &self.ctx.queue;
        let outline = if style.outlines {
            (style.long_side_px as f32 / 1024.0).max(0.75)
        } else {
            0.0
        };
        self.scene.prepare(
            device,
            queue,
            &self.geometry,
            camera,
            (w as f32, h as f32),
            outline,
        );
        let target = self.target.as_ref().expect("created above");
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("rockdem frame"),
        });
        {
            let [r, g, b] = BACKGROUND_RGB.map(|c| srgb_to_linear(c as f64 / 255.0));
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("rockdem scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &target.view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color { r, g, b, a: 1.0 }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            self.scene.paint(&mut pass);
        }
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &target.texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &target.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(target.padded_row),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        queue.submit([encoder.finish()]);
        let slice = target.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| RenderError::Readback(e.to_string()))?
            .map_err(|e| RenderError::Readback(e.to_string()))?;
        self.times.draw_ms = t.elapsed().as_secs_f64() * 1e3;
        let t = Instant::now();
        let mut image = RgbaImage::new(w, h);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| RenderError::Readback(e.to_string()))?;
            let row = (w * 4) as usize;
            for (y, out) in image.chunks_exact_mut(row).enumerate() {
                let start = y * target.padded_row as usize;
                out.copy_from_slice(&data[start..start + row]);
            }
        }
        target.readback.unmap();
        self.times.readback_ms = t.elapsed().as_secs_f64() * 1e3;
        Ok(image)
    }

    fn create_target(&self, width: u32, height: u32) -> Target {
        let device = &self.ctx.device;
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("rockdem offscreen"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (width * 4).div_ceil(align) * align;
        let readback = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("rockdem read-back"),
            size: padded_row as u64 * height as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Target {
            texture,
            view,
            readback,
            width,
            height,
            padded_row,
        }
    }
}

fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}
