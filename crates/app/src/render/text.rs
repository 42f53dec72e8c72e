//! The renderer's text: the scene's labels ([`labels`](super::labels): joint and link names,
//! dimensions, the colour bar's quantity, range and ticks), each with its halo, drawn with
//! glyphon from a font built into the binary (Ubuntu Light, taken from egui's fonts so the file is
//! there once), so that labels look the same on every machine. Without the `gpu-text` feature (the
//! browser bundle, where glyphon would add a second font stack) these are no-ops and the window draws
//! the labels with egui instead.

/// Whether labels are drawn by the renderer.
pub const DRAWS_TEXT: bool = cfg!(feature = "gpu-text");

pub use imp::TextError;

#[cfg(feature = "gpu-text")]
mod imp {
    use super::super::gpu::Label;

    /// Why text could not be drawn.
    #[derive(Debug, thiserror::Error)]
    #[non_exhaustive]
    pub enum TextError {
        /// Occurs when the labels' glyphs cannot be shaped or uploaded (the atlas is full).
        #[error("preparing the labels failed: {0}")]
        Prepare(#[from] glyphon::PrepareError),
        /// Occurs when the prepared labels cannot be drawn.
        #[error("drawing the labels failed: {0}")]
        Render(#[from] glyphon::RenderError),
    }

    /// The font family of all text.
    const FONT: &str = "Ubuntu";

    /// The offsets of a halo's copies of a text (in units of its thickness).
    const HALO: [(f32, f32); 8] = [
        (-1.0, -1.0),
        (0.0, -1.0),
        (1.0, -1.0),
        (-1.0, 0.0),
        (1.0, 0.0),
        (-1.0, 1.0),
        (0.0, 1.0),
        (1.0, 1.0),
    ];

    /// The bytes of Ubuntu Light, egui's built-in font (from its font crate, so that the renderer
    /// needs no egui).
    fn ubuntu_light() -> Vec<u8> {
        epaint_default_fonts::UBUNTU_LIGHT.to_vec()
    }

    /// The font system, glyph cache and atlas, shared by all views.
    pub(crate) struct SharedText {
        fonts: glyphon::FontSystem,
        swash: glyphon::SwashCache,
        cache: glyphon::Cache,
        atlas: glyphon::TextAtlas,
    }

    impl SharedText {
        pub(crate) fn new(device: &wgpu::Device, queue: &wgpu::Queue, format: wgpu::TextureFormat) -> Self {
            let mut db = glyphon::fontdb::Database::new();
            db.load_font_data(ubuntu_light());
            let fonts = glyphon::FontSystem::new_with_locale_and_db("en-US".into(), db);
            let cache = glyphon::Cache::new(device);
            let atlas = glyphon::TextAtlas::new(device, queue, &cache, format);
            SharedText {
                fonts,
                swash: glyphon::SwashCache::new(),
                cache,
                atlas,
            }
        }

        /// Frees glyphs not used since the last call.
        pub(crate) fn trim(&mut self) {
            self.atlas.trim();
        }
    }

    /// One view's text: its viewport and text renderer.
    pub(crate) struct ViewText {
        viewport: glyphon::Viewport,
        renderer: glyphon::TextRenderer,
    }

    impl ViewText {
        pub(crate) fn new(device: &wgpu::Device, shared: &mut SharedText) -> Self {
            ViewText {
                viewport: glyphon::Viewport::new(device, &shared.cache),
                renderer: glyphon::TextRenderer::new(
                    &mut shared.atlas,
                    device,
                    wgpu::MultisampleState::default(),
                    None,
                ),
            }
        }

        /// Shapes `labels` on the CPU and uploads their glyphs for an image of `size` pixels.
        pub(crate) fn prepare(
            &mut self,
            device: &wgpu::Device,
            queue: &wgpu::Queue,
            shared: &mut SharedText,
            labels: &[Label],
            size: [u32; 2],
        ) -> Result<(), TextError> {
            let mut buffers: Vec<(glyphon::Buffer, &Label)> = Vec::new();
            for l in labels {
                let mut b =
                    glyphon::Buffer::new(&mut shared.fonts, glyphon::Metrics::new(l.size, l.size * 1.25));
                b.set_size(Some(size[0] as f32), Some(l.size * 2.0));
                b.set_text(
                    &l.text,
                    &glyphon::Attrs::new().family(glyphon::Family::Name(FONT)),
                    glyphon::Shaping::Advanced,
                    None,
                );
                b.shape_until_scroll(&mut shared.fonts, false);
                buffers.push((b, l));
            }
            self.viewport.update(
                queue,
                glyphon::Resolution {
                    width: size[0],
                    height: size[1],
                },
            );
            let to8 = |c: f32| (c.clamp(0.0, 1.0) * 255.0).round() as u8;
            let rgba = |c: [f32; 4]| glyphon::Color::rgba(to8(c[0]), to8(c[1]), to8(c[2]), to8(c[3]));
            // A halo: the text in the halo's colour at eight offsets around it, under the text.
            let mut placed: Vec<(&glyphon::Buffer, f32, f32, glyphon::Color)> = Vec::new();
            for (b, l) in &buffers {
                let (x, y) = (l.at.x as f32, l.at.y as f32);
                if let Some(h) = l.halo {
                    let d = (l.size / 12.0).clamp(1.0, 3.0);
                    for (dx, dy) in HALO {
                        placed.push((b, x + dx * d, y + dy * d, rgba(h)));
                    }
                }
                placed.push((b, x, y, rgba(l.colour)));
            }
            let areas = placed
                .iter()
                .map(|&(buffer, left, top, colour)| glyphon::TextArea {
                    buffer,
                    left,
                    top,
                    scale: 1.0,
                    bounds: glyphon::TextBounds {
                        left: 0,
                        top: 0,
                        right: size[0] as i32,
                        bottom: size[1] as i32,
                    },
                    default_color: colour,
                    custom_glyphs: &[],
                });
            self.renderer
                .prepare(
                    device,
                    queue,
                    &mut shared.fonts,
                    &mut shared.atlas,
                    &self.viewport,
                    areas,
                    &mut shared.swash,
                )
                .map_err(TextError::from)
        }

        /// Draws the prepared text.
        pub(crate) fn paint(
            &self,
            shared: &SharedText,
            pass: &mut wgpu::RenderPass<'_>,
        ) -> Result<(), TextError> {
            self.renderer
                .render(&shared.atlas, &self.viewport, pass)
                .map_err(TextError::from)
        }
    }
}

#[cfg(not(feature = "gpu-text"))]
mod imp {
    use super::super::gpu::Label;

    /// Why text could not be drawn: never, in a build that draws none.
    #[derive(Debug, thiserror::Error)]
    pub enum TextError {}

    /// No text stack in this build.
    pub(crate) struct SharedText;

    impl SharedText {
        pub(crate) fn new(_: &wgpu::Device, _: &wgpu::Queue, _: wgpu::TextureFormat) -> Self {
            SharedText
        }
        pub(crate) fn trim(&mut self) {}
    }

    /// No text stack in this build.
    pub(crate) struct ViewText;

    impl ViewText {
        pub(crate) fn new(_: &wgpu::Device, _: &mut SharedText) -> Self {
            ViewText
        }
        pub(crate) fn prepare(
            &mut self,
            _: &wgpu::Device,
            _: &wgpu::Queue,
            _: &mut SharedText,
            _: &[Label],
            _: [u32; 2],
        ) -> Result<(), TextError> {
            Ok(())
        }
        pub(crate) fn paint(&self, _: &SharedText, _: &mut wgpu::RenderPass<'_>) -> Result<(), TextError> {
            Ok(())
        }
    }
}

pub(crate) use imp::{SharedText, ViewText};
