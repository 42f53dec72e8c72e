//! The camera: world to pixels, fitted so that a run's whole motion stays in the picture (one
//! fit for the CLI's drawings, the exports and the sketcher's view).

use glam::DVec2;
use nbar_solver::{Mechanism, State};

use super::scene::{Scene, SceneOptions, build_scene};

/// Maps world coordinates (y up) to pixels (y down) with equal scales on both axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// The world point at the centre of the image.
    pub centre: DVec2,
    /// Pixels per world unit.
    pub scale: f64,
    /// Image size in pixels.
    pub size: [u32; 2],
}

impl Camera {
    /// The pixel position of a world point.
    pub fn to_screen(&self, p: DVec2) -> DVec2 {
        let half = DVec2::new(self.size[0] as f64, self.size[1] as f64) * 0.5;
        let d = (p - self.centre) * self.scale;
        DVec2::new(half.x + d.x, half.y - d.y)
    }
}

/// The world box a run sweeps: `scene` (the step on show, with its traces and ghosts) together with
/// the bare mechanism at each of `states` (seen from `ground`), so that a camera fitted to it holds
/// the whole motion. One function for the CLI's drawings and the sketcher's fit.
pub fn motion_bounds<S: std::borrow::Borrow<State>>(
    m: &Mechanism,
    scene: &Scene,
    states: impl IntoIterator<Item = S>,
    ground: Option<String>,
) -> (DVec2, DVec2) {
    let (mut lo, mut hi) = scene.bounds();
    let plain = SceneOptions {
        theme: scene.theme,
        ground,
        ..Default::default()
    };
    for s in states {
        let (a, b) = build_scene(m, s.borrow(), &[], &plain).bounds();
        lo = lo.min(a);
        hi = hi.max(b);
    }
    (lo, hi)
}

/// A camera showing the world box `bounds` whole in an image of `size` pixels, with `margin` (a
/// fraction of the image) on every side, and `reserve_right` pixels kept free (for a colour bar).
pub fn fit_camera(bounds: (DVec2, DVec2), size: [u32; 2], margin: f64, reserve_right: f64) -> Camera {
    let (lo, hi) = bounds;
    let extent = (hi - lo).max(DVec2::splat(1e-9));
    let w = (size[0] as f64 - reserve_right).max(1.0) * (1.0 - 2.0 * margin);
    let h = size[1] as f64 * (1.0 - 2.0 * margin);
    let scale = (w / extent.x).min(h / extent.y);
    let centre = (lo + hi) * 0.5 + DVec2::new(reserve_right * 0.5 / scale, 0.0);
    Camera { centre, scale, size }
}
