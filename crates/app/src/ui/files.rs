//! The file commands: open (a file, its text, a share link), save, exports (PNG, the run as CSV or
//! MCAP, the plot's CSV) and share links, each through the [`Platform`](super::platform::Platform)
//! so that the same code serves the desktop and the browser. A failure goes to the status line,
//! named once, here.

use super::command::Export;
use super::examples::sketch_of;
use super::platform::{Target, Written};
use super::share;
use super::state::NbarApp;
use crate::render::gpu::{self, RenderError};
use crate::render::readback;
use crate::render::{Camera, ColourBar, Scene, fit_camera};

/// The size of a PNG export of the canvas.
pub const PNG_SIZE: [u32; 2] = [1280, 800];

/// Why an export produced nothing.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    /// Occurs when the sketch does not solve: there is no run.
    #[error("the sketch does not solve, so there is no run to export")]
    NoRun,
    /// Occurs when the picture cannot be drawn or encoded.
    #[error("PNG export: {0}")]
    Render(#[from] RenderError),
    /// Occurs when the run cannot be recorded.
    #[error("{kind} export: {source}")]
    Record {
        /// "CSV", "MCAP".
        kind: &'static str,
        /// Why.
        source: std::io::Error,
    },
    /// Occurs when an animation cannot be encoded.
    #[error(transparent)]
    Animation(#[from] crate::render::AnimationError),
    /// Occurs when the design report cannot be made.
    #[error("report: {0}")]
    Report(#[from] crate::report::ReportError),
    /// Occurs when the sketch cannot be serialised (a number the format cannot hold).
    #[error("the sketch cannot be written as JSON: {0}")]
    Json(#[from] serde_json::Error),
}

impl NbarApp {
    /// Opens a mechanism file's text; a bad file leaves the current sketch and says why.
    pub(crate) fn open_text(&mut self, name: &str, text: &str, path: Option<String>) {
        match sketch_of(text) {
            Ok(s) => {
                self.open_sketch(s, path, &format!("open {name}"));
                self.status.clear();
            }
            Err(e) => self.status = format!("{name}: {e}"),
        }
    }

    /// Opens an example from the gallery.
    pub fn open_example(&mut self, name: &str, text: &str) {
        match sketch_of(text) {
            Ok(s) => self.open_sketch(s, None, &format!("open {name}")),
            Err(e) => self.status = format!("example {name}: {e}"),
        }
    }

    /// Opens the sketch a share link's fragment carries; a damaged link says why.
    pub(crate) fn open_share_link(&mut self, fragment: &str) {
        match share::decode(fragment) {
            Ok(s) => {
                self.open_sketch(s, None, "open shared sketch");
                self.status.clear();
            }
            Err(e) => self.status = e.to_string(),
        }
    }

    /// Asks for a file to open (in a browser it arrives at a later frame).
    pub(crate) fn open_dialog(&mut self) {
        match self.platform.open_dialog() {
            Ok(Some(f)) => self.open_text(&f.name, &f.text, f.path),
            Ok(None) => {}
            Err(e) => self.status = e.to_string(),
        }
    }

    /// Opens a file dropped on the window.
    pub(crate) fn open_dropped(&mut self, file: eframe::egui::DroppedFileHandle) {
        match self.platform.read_dropped(file) {
            Ok(Some(f)) => self.open_text(&f.name, &f.text, f.path),
            Ok(None) => {}
            Err(e) => self.status = e.to_string(),
        }
    }

    /// The sketch as its file's bytes (pretty JSON, the sketch form).
    ///
    /// # Errors
    /// When a value of the sketch cannot be written as JSON.
    pub fn sketch_bytes(&self) -> Result<Vec<u8>, serde_json::Error> {
        let mut s = self.doc.sketch.clone();
        s.form = Some("sketch".into());
        serde_json::to_vec_pretty(&s)
    }

    /// Saves to the document's file atomically (the old file stays whole if writing fails), or asks
    /// where (always with `ask`); in a browser downloads the file.
    pub(crate) fn save(&mut self, ask: bool) {
        let bytes = match self.sketch_bytes() {
            Ok(b) => b,
            Err(e) => {
                self.status = ExportError::from(e).to_string();
                return;
            }
        };
        let name = format!(
            "{}.json",
            self.doc
                .sketch
                .name
                .as_deref()
                .unwrap_or("mechanism")
                .replace(['/', '\\', ' '], "-")
        );
        let path = self.doc.path.clone().filter(|_| !ask);
        let target = Target {
            name: &name,
            kind: "mechanism",
            ext: "json",
            path: path.as_deref(),
        };
        match self.platform.write(target, &bytes) {
            Ok(Written::To(p)) => {
                self.status = format!("saved {p}");
                self.doc.path = Some(p);
                self.doc.dirty = false;
            }
            Ok(Written::Downloaded(n)) => {
                self.status = format!("downloaded {n}");
                self.doc.dirty = false;
            }
            Ok(Written::Cancelled) => {}
            Err(e) => self.status = e.to_string(),
        }
    }

    /// Asks where to write `bytes` and writes them atomically (in a browser: downloads them).
    pub(crate) fn write_file(&mut self, name: &str, kind: &str, ext: &str, bytes: &[u8]) {
        let target = Target {
            name,
            kind,
            ext,
            path: None,
        };
        match self.platform.write(target, bytes) {
            Ok(Written::To(p)) => self.status = format!("wrote {p}"),
            Ok(Written::Downloaded(n)) => self.status = format!("downloaded {n}"),
            Ok(Written::Cancelled) => {}
            Err(e) => self.status = e.to_string(),
        }
    }

    /// Copies a link carrying the sketch: the web sketcher's address with the sketch in its
    /// fragment — in a browser the page's own (also put in the address bar), natively the address
    /// in `NBAR_WEB_URL` or where `scripts/web.sh` serves it. The frame puts it on the clipboard.
    pub(crate) fn copy_share_link(&mut self) {
        let fragment = match share::encode(&self.doc.sketch) {
            Ok(f) => f,
            Err(e) => {
                self.status = ExportError::from(e).to_string();
                return;
            }
        };
        let link = self.platform.share_link(&fragment);
        self.status = format!("share link copied ({} characters)", link.len());
        self.clipboard = Some(link);
    }

    /// The scene and camera of a PNG export: the canvas as drawn, framed on the whole run.
    pub fn export_frame(&self) -> (Scene, Camera) {
        let scene = self.build_scene();
        let reserve = if scene.colour_bar.is_some() {
            ColourBar::reserve(PNG_SIZE)
        } else {
            0.0
        };
        let camera = fit_camera(self.run_bounds(), PNG_SIZE, 0.05, reserve);
        (scene, camera)
    }

    /// The bytes of an export, made at once: the PNG off-screen on a device of its own, the run as
    /// `nbar simulate` writes it, the plot's CSV.
    ///
    /// # Errors
    /// When there is no run, or it cannot be drawn or recorded.
    pub fn export_bytes(&self, kind: Export) -> Result<Vec<u8>, ExportError> {
        if kind == Export::Gif {
            return self.animation_bytes();
        }
        if kind == Export::Dxf {
            // The canvas as drawn, the step on show (an unsolved sketch too).
            return Ok(crate::render::dxf::to_dxf(&self.build_scene()).into_bytes());
        }
        if kind == Export::Png {
            let (scene, camera) = self.export_frame();
            let gpu = gpu::Gpu::new()?;
            let mut r = gpu::Renderer::new(&gpu.device, &gpu.queue, gpu::OFFSCREEN_FORMAT);
            let px = readback::render_offscreen(&gpu, &mut r, &scene, &camera)?;
            return Ok(readback::encode_png(&px, PNG_SIZE)?);
        }
        let s = self
            .solved
            .as_ref()
            .filter(|_| self.is_current())
            .ok_or(ExportError::NoRun)?;
        // With the centre layer on, the run's outputs carry the centres it shows.
        let centres = self.settings.centres.show.then(|| {
            let pairs = self.settings.centres.chosen(&s.centres);
            crate::record::CentreColumns::with_pairs(s.mechanism.system(), (*s.centres).clone(), pairs)
        });
        // The forces, when the sketch has dynamics whose equations can be planned.
        let forces =
            (s.mechanism.dynamics()).and_then(|_| crate::record::ForceColumns::new(&s.mechanism, false).ok());
        match kind {
            Export::Report => {
                let bytes = self.sketch_bytes()?;
                let options = crate::report::ReportOptions {
                    source: self.doc.path.clone().unwrap_or_else(|| "the sketch".into()),
                    ..crate::report::ReportOptions::default()
                };
                let made = crate::report::report(&s.mechanism, &String::from_utf8_lossy(&bytes), &options)?;
                Ok(made.html.into_bytes())
            }
            Export::PlotCsv => {
                let forces = (self.plots.series.iter().any(|v| v.is_force()))
                    .then(|| s.force_run())
                    .flatten();
                Ok(self
                    .plots
                    .csv(&s.mechanism, &s.run, forces.as_deref())
                    .into_bytes())
            }
            Export::Csv => {
                let mut out = Vec::new();
                let rec =
                    crate::record::CsvRecorder::with_forces(&mut out, s.mechanism.system(), centres, forces);
                let record = |source| ExportError::Record { kind: "CSV", source };
                s.run.record(Box::new(rec.map_err(record)?)).map_err(record)?;
                Ok(out)
            }
            _ => {
                let bytes = self.sketch_bytes()?;
                let mut out = std::io::Cursor::new(Vec::new());
                let record = |source| ExportError::Record { kind: "MCAP", source };
                let rec = crate::record::McapRecorder::new(
                    &mut out,
                    &s.mechanism,
                    ("mechanism.json", &bytes),
                    crate::record::McapOptions {
                        sweep: self.settings.run.sweep.is_some(),
                        compressed: true,
                        centres,
                        forces,
                        encoding: crate::record::McapEncoding::Protobuf,
                    },
                    s.mechanism.system().bodies(),
                )
                .map_err(record)?;
                s.run.record(Box::new(rec)).map_err(record)?;
                Ok(out.into_inner())
            }
        }
    }

    /// Exports the picture, the run or the plot, asking where.
    pub(crate) fn export(&mut self, kind: Export) {
        if kind == Export::Png && self.gpu.device.is_some() {
            self.export_png();
            return;
        }
        if kind == Export::Gif && self.gpu.device.is_some() {
            self.start_animation();
            return;
        }
        let (name, label, ext) = match kind {
            Export::Png => ("nbar.png", "PNG", "png"),
            Export::Gif => ("nbar.gif", "GIF", "gif"),
            Export::Dxf => ("nbar.dxf", "DXF", "dxf"),
            Export::Csv => ("nbar.csv", "CSV", "csv"),
            Export::Mcap => ("nbar.mcap", "MCAP", "mcap"),
            Export::PlotCsv => ("plot.csv", "CSV", "csv"),
            Export::Report => ("report.html", "HTML", "html"),
        };
        match self.export_bytes(kind) {
            Ok(bytes) => self.write_file(name, label, ext, &bytes),
            Err(e) => self.status = e.to_string(),
        }
    }

    /// Starts a PNG export of the canvas as drawn on the window's own device; the file is written
    /// (natively) or downloaded (in a browser) when the frame is back ([`NbarApp::poll_png`]).
    fn export_png(&mut self) {
        let Some(device) = &self.gpu.device else { return };
        let (scene, camera) = self.export_frame();
        let mut r = gpu::Renderer::new(&device.device, &device.queue, gpu::OFFSCREEN_FORMAT);
        match readback::Readback::start(device, &mut r, &scene, &camera) {
            Ok(rb) => {
                if !self.platform.in_browser()
                    && let Err(e) = device.device.poll(wgpu::PollType::wait_indefinitely())
                {
                    self.status = format!("PNG export: the GPU did not finish the frame: {e}");
                }
                self.gpu.pending_png = Some(rb);
                self.poll_png();
            }
            Err(e) => self.status = ExportError::from(e).to_string(),
        }
    }

    /// Checks whether the PNG export's frame is back from the GPU, and writes it when it is.
    pub(crate) fn poll_png(&mut self) {
        let Some(rb) = &self.gpu.pending_png else { return };
        if let Some(device) = &self.gpu.device
            && let Err(e) = device.device.poll(wgpu::PollType::Poll)
        {
            self.status = format!("PNG export: the GPU did not answer: {e}");
        }
        match rb.pixels() {
            Ok(None) => {}
            Ok(Some(px)) => {
                let size = rb.size();
                self.gpu.pending_png = None;
                match readback::encode_png(&px, size) {
                    Ok(b) => self.write_file("nbar.png", "PNG", "png", &b),
                    Err(e) => self.status = ExportError::from(e).to_string(),
                }
            }
            Err(e) => {
                self.gpu.pending_png = None;
                self.status = ExportError::from(e).to_string();
            }
        }
    }
}
