//! The wgpu renderer: one `Renderer::render(target, scene, camera)` for any target view (a window's
//! surface or an off-screen texture), drawing the scene as instanced signed-distance capsules (links,
//! pins, traces, hatching, arrows) and vertex-coloured triangles (plates, blocks, ground symbols, the
//! colour bar). Off-screen frames are read back into RGBA pixels and written as PNG.

use std::borrow::Cow;

use bytemuck::{Pod, Zeroable};
use thiserror::Error;

use super::camera::Camera;
use super::scene::Scene;
use super::tessellate::{CapsuleInstance, DrawLists, TriVertex};

/// The pixel format of off-screen frames (bytes are the scene's sRGB colours as they are).
pub const OFFSCREEN_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// Why a frame could not be drawn.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RenderError {
    /// Occurs when no adapter can be found.
    #[error(
        "no graphics adapter found ({0}): on a machine without a GPU install Mesa's lavapipe (`apt-get install mesa-vulkan-drivers`), or choose a backend with WGPU_BACKEND=vulkan|gl"
    )]
    NoAdapter(String),
    /// Occurs when the adapter refuses a device.
    #[error("the adapter {adapter} refused a device: {message}")]
    NoDevice {
        /// The adapter.
        adapter: String,
        /// Its reason.
        message: String,
    },
    /// Occurs when the frame cannot be read back.
    #[error("reading the frame back failed: {0}")]
    Readback(String),
    /// Occurs when a size is zero or too large for the adapter.
    #[error("image size {0}×{1} is not supported by the adapter (1 to {2} pixels a side)")]
    Size(u32, u32, u32),
    /// Occurs when a frame is too large to read back through one buffer of the adapter.
    #[error(
        "image size {width}×{height} needs {bytes} bytes to read back; this adapter allows {max} (at most about {side}×{side} pixels)"
    )]
    TooLarge {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
        /// The readback buffer it needs.
        bytes: u64,
        /// The adapter's largest buffer.
        max: u64,
        /// The side of the largest square frame that fits.
        side: u64,
    },
    /// Occurs when text cannot be prepared or drawn.
    #[error("drawing text failed: {0}")]
    Text(#[from] super::text::TextError),
    /// Occurs when the PNG cannot be encoded.
    #[error("PNG encoding failed: {0}")]
    Png(String),
}

/// An adapter, its device and queue.
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// What the adapter is, for messages.
    pub info: wgpu::AdapterInfo,
}

impl Gpu {
    /// Opens the adapter wgpu prefers (a real GPU first, honouring `WGPU_BACKEND`), falling back to
    /// any adapter, such as Mesa's lavapipe on a machine without a GPU.
    ///
    /// # Errors
    /// When no adapter (GPU, or Mesa's lavapipe on the CPU) is found or it gives no device.
    pub fn new() -> Result<Gpu, RenderError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .or_else(|_| {
            pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::None,
                force_fallback_adapter: true,
                compatible_surface: None,
                ..Default::default()
            }))
        })
        .map_err(|e| RenderError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("nbar"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            experimental_features: wgpu::ExperimentalFeatures::default(),
            memory_hints: wgpu::MemoryHints::default(),
            trace: wgpu::Trace::default(),
        }))
        .map_err(|e| RenderError::NoDevice {
            adapter: info.name.clone(),
            message: e.to_string(),
        })?;
        Ok(Gpu { device, queue, info })
    }

    /// "llvmpipe (LLVM 15.0.6, 256 bits), Vulkan, Cpu".
    pub fn describe(&self) -> String {
        format!(
            "{}, {:?}, {:?}",
            self.info.name, self.info.backend, self.info.device_type
        )
    }
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct ViewUniform {
    size: [f32; 2],
    pad: [f32; 2],
}

/// The long-lived part of drawing: pipelines and layouts, made once per device and target format,
/// and one `Slot` of growable GPU buffers per view (the window's canvas, each small inversion
/// view, the off-screen target), so a frame uploads into existing buffers instead of making new ones.
pub struct Renderer {
    capsules: wgpu::RenderPipeline,
    triangles: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    format: wgpu::TextureFormat,
    text: super::text::SharedText,
    slots: std::collections::BTreeMap<u64, Slot>,
    /// The last failure of a frame drawn from a paint callback, which has no one to return it to:
    /// kept here until the app takes it for its status line.
    failure: std::sync::Mutex<Option<String>>,
}

/// The view slot [`Renderer::render`] uses.
pub const OFFSCREEN_SLOT: u64 = u64::MAX;

/// The buffers of one view: the view uniform, the three draw lists (grown by doubling, never
/// shrunk) and the view's text.
struct Slot {
    uniform: wgpu::Buffer,
    bind: wgpu::BindGroup,
    under: GrowBuffer,
    triangles: GrowBuffer,
    over: GrowBuffer,
    counts: [u32; 3],
    text: super::text::ViewText,
}

/// A vertex buffer that grows to fit.
struct GrowBuffer {
    buffer: wgpu::Buffer,
    capacity: u64,
}

impl GrowBuffer {
    fn new(device: &wgpu::Device, capacity: u64) -> GrowBuffer {
        GrowBuffer {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("nbar shapes"),
                size: capacity,
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            capacity,
        }
    }

    fn write(&mut self, device: &wgpu::Device, queue: &wgpu::Queue, bytes: &[u8]) {
        let need = bytes.len() as u64;
        if need > self.capacity {
            *self = GrowBuffer::new(device, need.next_power_of_two().max(1024));
        }
        if !bytes.is_empty() {
            queue.write_buffer(&self.buffer, 0, bytes);
        }
    }
}

pub use super::labels::{Label, labels};

impl Renderer {
    /// Builds the pipelines for targets of `format`.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue, format: wgpu::TextureFormat) -> Renderer {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("nbar shapes"),
            source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(include_str!("shapes.wgsl"))),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("nbar view"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("nbar"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let blend = Some(wgpu::BlendState::ALPHA_BLENDING);
        let targets = [Some(wgpu::ColorTargetState {
            format,
            blend,
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let capsule_attrs = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x2, 2 => Float32x2, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4, 6 => Float32x4];
        let tri_attrs = wgpu::vertex_attr_array![0 => Float32x2, 1 => Float32x4];
        let make = |label: &str, vs: &str, fs: &str, layout: wgpu::VertexBufferLayout| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(label),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(vs),
                    compilation_options: Default::default(),
                    buffers: &[Some(layout)],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(fs),
                    compilation_options: Default::default(),
                    targets: &targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let capsules = make(
            "nbar capsules",
            "capsule_vs",
            "capsule_fs",
            wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<CapsuleInstance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &capsule_attrs,
            },
        );
        let triangles = make(
            "nbar triangles",
            "tri_vs",
            "tri_fs",
            wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<TriVertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &tri_attrs,
            },
        );
        Renderer {
            capsules,
            triangles,
            layout,
            format,
            text: super::text::SharedText::new(device, queue, format),
            slots: Default::default(),
            failure: std::sync::Mutex::new(None),
        }
    }

    /// The texture format this renderer draws to.
    pub fn format(&self) -> wgpu::TextureFormat {
        self.format
    }

    fn slot(&mut self, device: &wgpu::Device, id: u64) -> &mut Slot {
        let (layout, text) = (&self.layout, &mut self.text);
        self.slots.entry(id).or_insert_with(|| {
            let uniform = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("nbar view"),
                size: std::mem::size_of::<ViewUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let bind = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("nbar view"),
                layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniform.as_entire_binding(),
                }],
            });
            Slot {
                uniform,
                bind,
                under: GrowBuffer::new(device, 4096),
                triangles: GrowBuffer::new(device, 4096),
                over: GrowBuffer::new(device, 4096),
                counts: [0; 3],
                text: super::text::ViewText::new(device, text),
            }
        })
    }

    /// Uploads what `scene` through `camera` draws into the buffers of view `slot` (created on first
    /// use); [`Renderer::paint`] then draws it into a render pass whose viewport is the camera's
    /// image. The egui canvas calls this from its paint callback's `prepare`.
    ///
    /// # Errors
    /// When the scene's text cannot be laid out or uploaded.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        slot: u64,
        scene: &Scene,
        camera: &Camera,
    ) -> Result<(), RenderError> {
        let lists = DrawLists::of(scene, camera);
        let view = ViewUniform {
            size: [camera.size[0] as f32, camera.size[1] as f32],
            pad: [0.0; 2],
        };
        let labels = labels(scene, camera);
        self.slot(device, slot);
        let Some(s) = self.slots.get_mut(&slot) else {
            return Ok(());
        };
        queue.write_buffer(&s.uniform, 0, bytemuck::bytes_of(&view));
        s.under.write(device, queue, bytemuck::cast_slice(&lists.under));
        s.triangles
            .write(device, queue, bytemuck::cast_slice(&lists.triangles));
        s.over.write(device, queue, bytemuck::cast_slice(&lists.over));
        s.counts = [
            lists.under.len() as u32,
            lists.triangles.len() as u32,
            lists.over.len() as u32,
        ];
        s.text
            .prepare(device, queue, &mut self.text, &labels, camera.size)
            .map_err(RenderError::Text)
    }

    /// Draws what [`Renderer::prepare`] uploaded for view `slot` into `pass` (nothing when the slot
    /// was never prepared). The pass's viewport must be the camera's image.
    ///
    /// # Errors
    /// When the slot was never prepared, or its text cannot be drawn.
    pub fn paint(&self, slot: u64, pass: &mut wgpu::RenderPass<'_>) -> Result<(), RenderError> {
        let Some(s) = self.slots.get(&slot) else {
            return Ok(());
        };
        let [under, tris, over] = s.counts;
        pass.set_bind_group(0, &s.bind, &[]);
        if under > 0 {
            pass.set_pipeline(&self.capsules);
            pass.set_vertex_buffer(0, s.under.buffer.slice(..));
            pass.draw(0..6, 0..under);
        }
        if tris > 0 {
            pass.set_pipeline(&self.triangles);
            pass.set_vertex_buffer(0, s.triangles.buffer.slice(..));
            pass.draw(0..tris, 0..1);
        }
        if over > 0 {
            pass.set_pipeline(&self.capsules);
            pass.set_vertex_buffer(0, s.over.buffer.slice(..));
            pass.draw(0..6, 0..over);
        }
        s.text.paint(&self.text, pass).map_err(RenderError::Text)
    }

    /// Forgets the buffers of views no longer shown (all but `keep`).
    pub fn retain_slots(&mut self, keep: impl Fn(u64) -> bool) {
        self.slots.retain(|id, _| *id == OFFSCREEN_SLOT || keep(*id));
    }

    /// Draws `scene` through `camera` into `target`, clearing it to the theme's background.
    ///
    /// # Errors
    /// When the scene cannot be prepared or drawn into `target`.
    pub fn render(
        &mut self,
        gpu: &Gpu,
        target: &wgpu::TextureView,
        scene: &Scene,
        camera: &Camera,
    ) -> Result<(), RenderError> {
        self.prepare(&gpu.device, &gpu.queue, OFFSCREEN_SLOT, scene, camera)?;
        let bg = scene.theme.background();
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("nbar") });
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("nbar"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: bg[0] as f64,
                            g: bg[1] as f64,
                            b: bg[2] as f64,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            self.paint(OFFSCREEN_SLOT, &mut pass)?;
        }
        gpu.queue.submit([encoder.finish()]);
        self.text.trim();
        Ok(())
    }

    /// Keeps `e`, a failure of a frame drawn from a paint callback, for [`Renderer::take_failure`]
    /// (a later one replaces an earlier one not yet taken).
    pub fn note_failure(&self, e: &RenderError) {
        if let Ok(mut f) = self.failure.lock() {
            *f = Some(e.to_string());
        }
    }

    /// The failure noted since the last call, if any.
    pub fn take_failure(&self) -> Option<String> {
        self.failure.lock().ok().and_then(|mut f| f.take())
    }

    /// Frees glyphs not used since the last call (once per displayed frame).
    pub fn trim(&mut self) {
        self.text.trim();
    }

    /// Whether this build draws the scene's labels itself (feature `gpu-text`); when not, the window
    /// draws them over the canvas.
    pub const DRAWS_TEXT: bool = super::text::DRAWS_TEXT;
}
