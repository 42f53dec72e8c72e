//! Off-screen frames: rendered into a texture of their own, copied back into RGBA pixels (at once
//! after a blocking poll natively; at a later frame in a browser, where the GPU cannot be waited
//! on), and encoded as PNG.

use super::camera::Camera;
use super::gpu::{Gpu, OFFSCREEN_FORMAT, RenderError, Renderer};
use super::scene::Scene;

/// A frame rendered off-screen and being copied back: the mapping is started; [`Readback::pixels`]
/// reads it once the map has completed (at once after a blocking poll natively; a later frame in a
/// browser, where the GPU cannot be waited on).
pub struct Readback {
    buffer: wgpu::Buffer,
    padded: u32,
    size: [u32; 2],
    done: std::sync::Arc<std::sync::Mutex<Option<Result<(), wgpu::BufferAsyncError>>>>,
}

impl Readback {
    /// Renders `scene` into a new texture at the camera's size, copies it into a mappable buffer and
    /// starts mapping it.
    ///
    /// # Errors
    /// When the size exceeds the adapter's texture or buffer limits, or the frame cannot be drawn.
    pub fn start(
        gpu: &Gpu,
        renderer: &mut Renderer,
        scene: &Scene,
        camera: &Camera,
    ) -> Result<Readback, RenderError> {
        let [w, h] = camera.size;
        let limits = gpu.device.limits();
        let max = limits.max_texture_dimension_2d;
        if w == 0 || h == 0 || w > max || h > max {
            return Err(RenderError::Size(w, h, max));
        }
        // The frame is read back through one buffer of padded rows, which the adapter bounds too.
        let bytes = u64::from((4 * w).div_ceil(256) * 256) * u64::from(h);
        if bytes > limits.max_buffer_size {
            // The largest square whose padded rows fit (4 bytes a pixel, rows padded to 256).
            let side = ((limits.max_buffer_size / 4) as f64).sqrt() as u64 / 64 * 64;
            return Err(RenderError::TooLarge {
                width: w,
                height: h,
                bytes,
                max: limits.max_buffer_size,
                side: side.min(u64::from(max)),
            });
        }
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("nbar frame"),
            size: wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: OFFSCREEN_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        renderer.render(gpu, &view, scene, camera)?;
        // Rows padded to 256 bytes for the copy.
        let padded = (4 * w).div_ceil(256) * 256;
        let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("nbar readback"),
            size: padded as u64 * h as u64,
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        let mut encoder = gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("nbar readback"),
            });
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(h),
                },
            },
            wgpu::Extent3d {
                width: w,
                height: h,
                depth_or_array_layers: 1,
            },
        );
        gpu.queue.submit([encoder.finish()]);
        let done = std::sync::Arc::new(std::sync::Mutex::new(None));
        let flag = done.clone();
        buffer.slice(..).map_async(wgpu::MapMode::Read, move |r| {
            if let Ok(mut d) = flag.lock() {
                *d = Some(r);
            }
        });
        Ok(Readback {
            buffer,
            padded,
            size: [w, h],
            done,
        })
    }

    /// The image size.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }

    /// The RGBA8 pixels, row by row, once mapped; `Ok(None)` while the map is pending.
    ///
    /// # Errors
    /// When the copy back from the GPU failed.
    pub fn pixels(&self) -> Result<Option<Vec<u8>>, RenderError> {
        let state = self.done.lock().map(|d| d.clone()).unwrap_or(None);
        match state {
            None => Ok(None),
            Some(Err(e)) => Err(RenderError::Readback(e.to_string())),
            Some(Ok(())) => {
                let [w, h] = self.size;
                let row = 4 * w as usize;
                let slice = self.buffer.slice(..);
                let data = slice
                    .get_mapped_range()
                    .map_err(|e| RenderError::Readback(e.to_string()))?;
                let mut pixels = Vec::with_capacity(row * h as usize);
                for y in 0..h as usize {
                    let start = y * self.padded as usize;
                    pixels.extend_from_slice(&data[start..start + row]);
                }
                Ok(Some(pixels))
            }
        }
    }
}

/// Renders `scene` off-screen at the camera's size and returns the RGBA8 pixels, row by row, waiting
/// for the GPU (native only: a browser cannot wait; use [`Readback`] there).
///
/// # Errors
/// When the size exceeds the adapter's limits, or the frame cannot be drawn or read back.
pub fn render_offscreen(
    gpu: &Gpu,
    renderer: &mut Renderer,
    scene: &Scene,
    camera: &Camera,
) -> Result<Vec<u8>, RenderError> {
    let readback = Readback::start(gpu, renderer, scene, camera)?;
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| RenderError::Readback(e.to_string()))?;
    readback
        .pixels()?
        .ok_or_else(|| RenderError::Readback("the frame was not mapped after waiting".into()))
}

/// Encodes RGBA8 pixels as a PNG.
///
/// # Errors
/// When `pixels` does not hold `size` RGBA pixels or the PNG encoder fails.
pub fn encode_png(pixels: &[u8], size: [u32; 2]) -> Result<Vec<u8>, RenderError> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, size[0], size[1]);
        enc.set_color(png::ColorType::Rgba);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| RenderError::Png(e.to_string()))?;
        writer
            .write_image_data(pixels)
            .map_err(|e| RenderError::Png(e.to_string()))?;
    }
    Ok(out)
}
