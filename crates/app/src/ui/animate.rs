//! File → Export animation: the run as the canvas shows it (contours over the run's range, traces,
//! ghosts, arrows, the frame seen from the chosen ground), one frame of the run every 1/30 s of its
//! time, as a looping GIF. On the window's own device the frames are drawn and read back one at a
//! time, a frame of the sketcher each ([`AnimationJob`]; in a browser the GPU cannot be waited on),
//! so the sketcher stays live and the status line counts the frames; only the encoded file grows.

use super::files::ExportError;
use super::state::NbarApp;
use crate::render::animation::{AnimationEncoder, AnimationFormat, AnimationJob};
use crate::render::gpu::{self, Renderer};
use crate::render::readback;
use crate::render::{Camera, ColourBar, fit_camera};

/// The size of an animation export.
pub const ANIMATION_SIZE: [u32; 2] = [640, 400];

/// Frames a second of the run's time an animation shows.
const FPS: f64 = 30.0;

/// The most frames of a sketcher animation (20 s at 30 frames a second); a longer run is shown at
/// fewer frames a second.
const MAX_FRAMES: usize = 600;

impl NbarApp {
    /// The steps of the run an animation shows and how long each frame shows (s): a frame every
    /// 1/30 s of the run's time (every step when the steps are longer), at most 600 frames; the
    /// last step is left out when the run has come round to its first pose (a crank's whole turn),
    /// so that the loop has no repeated frame.
    ///
    /// # Errors
    /// When the sketch does not solve (there is no run).
    pub fn animation_steps(&self) -> Result<(Vec<usize>, f64), ExportError> {
        let s = self.current().ok_or(ExportError::NoRun)?;
        let run = &s.run;
        let size = s.mechanism.system().size();
        let mut last = run.last();
        let (first, end) = (&run.states[0], &run.states[last]);
        let closed = last > 1
            && first
                .joints
                .iter()
                .zip(&end.joints)
                .all(|(a, b)| (a.p - b.p).length() <= 1e-9 * size);
        if closed {
            last -= 1;
        }
        let dt = if run.dt > 0.0 { run.dt } else { 1.0 / FPS };
        let mut stride = ((1.0 / FPS) / dt).round().max(1.0) as usize;
        while (last / stride + 1) > MAX_FRAMES {
            stride *= 2;
        }
        Ok(((0..=last).step_by(stride).collect(), stride as f64 * dt))
    }

    /// The camera of an animation: the canvas's framing of the whole run at [`ANIMATION_SIZE`].
    fn animation_camera(&self) -> Camera {
        let reserve = if self.settings.contour.on {
            ColourBar::reserve(ANIMATION_SIZE)
        } else {
            0.0
        };
        fit_camera(self.run_bounds(), ANIMATION_SIZE, 0.05, reserve)
    }

    /// The animation as GIF bytes, made at once on a device of its own (natively, without a window:
    /// the tests and the headless build).
    ///
    /// # Errors
    /// When there is no run, or a frame cannot be drawn or encoded.
    pub fn animation_bytes(&self) -> Result<Vec<u8>, ExportError> {
        let (steps, delay) = self.animation_steps()?;
        let camera = self.animation_camera();
        let gpu = gpu::Gpu::new()?;
        let mut r = Renderer::new(&gpu.device, &gpu.queue, gpu::OFFSCREEN_FORMAT);
        let mut enc = AnimationEncoder::new(AnimationFormat::Gif, camera.size, steps.len(), delay)?;
        for &k in &steps {
            let mut px = readback::render_offscreen(&gpu, &mut r, &self.scene_at(k), &camera)?;
            enc.add(&mut px)?;
        }
        Ok(enc.finish()?)
    }

    /// Starts the animation export on the window's device ([`NbarApp::poll_animation`] draws it).
    pub(crate) fn start_animation(&mut self) {
        let Some(device) = &self.gpu.device else { return };
        let started = self.animation_steps().and_then(|(steps, delay)| {
            let camera = self.animation_camera();
            Ok(AnimationJob::new(
                device,
                AnimationFormat::Gif,
                steps,
                camera,
                delay,
            )?)
        });
        match started {
            Ok(job) => {
                self.gpu.animation = Some(job);
                self.poll_animation();
            }
            Err(e) => self.status = e.to_string(),
        }
    }

    /// Advances the animation export by a frame: collects the frame that is back from the GPU,
    /// starts the next, and writes (or downloads) the file after the last.
    pub(crate) fn poll_animation(&mut self) {
        let (Some(mut job), Some(device)) = (self.gpu.animation.take(), self.gpu.device.as_ref()) else {
            return;
        };
        let wait = !self.platform.in_browser();
        match job.poll(device, wait, |k| self.scene_at(k)) {
            Ok(Some(bytes)) => self.write_file("nbar.gif", "GIF", "gif", &bytes),
            Ok(None) => {
                self.status = format!(
                    "exporting the animation: frame {} of {}",
                    job.written(),
                    job.len()
                );
                self.gpu.animation = Some(job);
            }
            Err(e) => self.status = ExportError::from(e).to_string(),
        }
    }
}
