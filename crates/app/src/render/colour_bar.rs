//! The colour bar of a contour view: where it sits in a picture, the numbers at its ends and its
//! round-number ticks, and how text grows with the picture's size.

use nbar_solver::contour::{ColourMap, Quantity};

/// The colour bar of a contour view.
#[derive(Debug, Clone, PartialEq)]
pub struct ColourBar {
    /// The quantity shown.
    pub quantity: Quantity,
    /// Its colour map.
    pub map: ColourMap,
    /// The value at the bottom (blue) and at the top (red).
    pub min: f64,
    /// See `min`.
    pub max: f64,
}

impl ColourBar {
    /// Width in pixels kept for the colour bar at the right of a picture of up to 800 pixels a side
    /// (the camera fits the mechanism in the rest); it grows with the text ([`text_scale`]).
    pub const WIDTH: f64 = 90.0;

    /// The width kept for the colour bar in a picture of `size` pixels.
    pub fn reserve(size: [u32; 2]) -> f64 {
        Self::WIDTH * text_scale(size)
    }

    /// Where the colour bar sits in a picture of `size` pixels: its left edge, top, width and height
    /// (the same for the GPU renderer and the SVG writer).
    pub fn rect(size: [u32; 2]) -> (f64, f64, f64, f64) {
        let (w, h) = (size[0] as f64, size[1] as f64);
        let k = text_scale(size);
        (
            w - Self::reserve(size) + 20.0 * k,
            30.0 * k,
            16.0 * k,
            (h - 70.0 * k).max(20.0),
        )
    }

    /// The distance between ticks: the round number (1, 2 or 5 × 10ⁿ) that gives four to ten of
    /// them over the range; `None` for an empty range.
    fn tick_step(&self) -> Option<f64> {
        let span = (self.max - self.min).abs();
        if !(span > 0.0) || !span.is_finite() {
            return None;
        }
        let p = 10f64.powf((span / 5.0).log10().floor());
        [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .map(|m| m * p)
            .find(|s| span / s <= 10.0)
    }

    /// A tick's number as short as its step allows (0.2, not 0.2000).
    pub fn tick_label(&self, v: f64) -> String {
        let step = self.tick_step().unwrap_or(1.0);
        let a = v.abs();
        if a != 0.0 && !(1e-3..1e5).contains(&a) {
            return format!("{v:.1e}");
        }
        let digits = (-step.log10().floor()).max(0.0) as usize;
        format!("{v:.digits$}")
    }

    /// The values the bar marks between its ends: round numbers (1, 2 or 5 × 10ⁿ apart), four to
    /// ten of them, leaving out any too near an end to be read beside its label.
    pub fn ticks(&self) -> Vec<f64> {
        let (lo, hi) = (self.min.min(self.max), self.min.max(self.max));
        let span = hi - lo;
        let Some(step) = self.tick_step() else {
            return Vec::new();
        };
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        (first..=last)
            .map(|k| k as f64 * step)
            .filter(|v| (v - lo) > 0.06 * span && (hi - v) > 0.06 * span)
            .map(|v| if v.abs() < 1e-9 * step { 0.0 } else { v })
            .collect()
    }

    /// A number at an end of the bar, with four significant digits.
    pub fn label(x: f64) -> String {
        if x == 0.0 {
            return "0".into();
        }
        let a = x.abs();
        if (1e-3..1e4).contains(&a) {
            let digits = (3 - a.log10().floor() as i32).max(0) as usize;
            format!("{x:.digits$}")
        } else {
            format!("{x:.3e}")
        }
    }
}

/// How much text and the marks sized with it grow in a picture of `size` pixels: 1 up to 800 pixels
/// on the shorter side, in proportion above (so `--size 3200x2400` has text three times as large),
/// at most 6.
pub fn text_scale(size: [u32; 2]) -> f64 {
    (f64::from(size[0].min(size[1])) / 800.0).clamp(1.0, 6.0)
}
