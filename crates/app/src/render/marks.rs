//! Marks drawn in the picture's pixels, the same for the GPU renderer and the SVG writer: the
//! drivers' arcs with their arrowheads, the colour bar's tick marks and the scale bar.

use glam::DVec2;

use super::camera::Camera;
use super::scene::{ColourBar, DriverMark, Scene, text_scale};

/// A driver's mark in the pixels of `camera` for a mechanism of size `unit`: the arc's points (a fifth
/// of a turn about the pivot, starting a little past the driven link) and its arrowhead, at the
/// end the driver turns toward.
pub fn driver_arc(mark: &DriverMark, camera: &Camera, unit: f64) -> (Vec<DVec2>, [DVec2; 3]) {
    let c = camera.to_screen(mark.pivot);
    let r = (0.08 * unit * camera.scale).max(6.0);
    let d = mark.moving - mark.pivot;
    let a0 = d.y.atan2(d.x) + 0.35;
    let at = |a: f64| DVec2::new(c.x + r * a.cos(), c.y - r * a.sin());
    let arc: Vec<DVec2> = (0..=16).map(|k| at(a0 + 1.2 * f64::from(k) / 16.0)).collect();
    // The tip at the end the driver turns toward, pointing along the arc (screen y is down).
    let (end, sign) = if mark.ccw { (a0 + 1.2, 1.0) } else { (a0, -1.0) };
    let tip = at(end);
    let along = DVec2::new(-end.sin(), -end.cos()) * sign;
    let head = (0.45 * r).clamp(5.0, 14.0);
    let n = along.perp();
    let arrow = [
        tip + along * head * 0.6,
        tip - along * head * 0.5 + n * head * 0.5,
        tip - along * head * 0.5 - n * head * 0.5,
    ];
    (arc, arrow)
}

/// The tick marks of the colour bar in pixels: a short line at the bar's right edge for each end and
/// each tick, as (from, to).
pub fn colour_bar_ticks(scene: &Scene, camera: &Camera) -> Vec<(DVec2, DVec2)> {
    let Some(cb) = &scene.colour_bar else {
        return Vec::new();
    };
    let k = text_scale(camera.size);
    let (x, y0, bw, bh) = ColourBar::rect(camera.size);
    let y_of = |v: f64| {
        if cb.max == cb.min {
            y0
        } else {
            y0 + bh * (cb.max - v) / (cb.max - cb.min)
        }
    };
    [cb.max, cb.min]
        .into_iter()
        .chain(cb.ticks())
        .map(|v| {
            let y = y_of(v);
            (DVec2::new(x + bw, y), DVec2::new(x + bw + 4.0 * k, y))
        })
        .collect()
}

/// The scale bar, when the picture has one: its ends in pixels (at the foot of the picture, on the
/// left) and the length it stands for, a round number (1, 2 or 5 × 10ⁿ in the file's units) drawn
/// a fifth to a half of a quarter of the picture's width long.
pub fn scale_bar(scene: &Scene, camera: &Camera) -> Option<(DVec2, DVec2, f64)> {
    if !scene.labels.scale_bar || !(camera.scale > 0.0) {
        return None;
    }
    let k = text_scale(camera.size);
    let [w, h] = camera.size.map(f64::from);
    let world = 0.25 * w / camera.scale;
    let p = 10f64.powf(world.log10().floor());
    let length = [5.0, 2.0, 1.0].into_iter().map(|m| m * p).find(|l| *l <= world)?;
    let from = DVec2::new(16.0 * k, h - 22.0 * k);
    Some((from, from + DVec2::X * (length * camera.scale), length))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The arrowhead sits at the end of the arc the driver turns toward and points along it.
    #[test]
    fn the_driver_arrow_points_the_way_the_driver_turns() {
        let camera = Camera {
            centre: DVec2::ZERO,
            scale: 100.0,
            size: [400, 400],
        };
        for ccw in [true, false] {
            let mark = DriverMark {
                pivot: DVec2::ZERO,
                moving: DVec2::X,
                ccw,
            };
            let (arc, head) = driver_arc(&mark, &camera, 1.0);
            let (start, end) = (arc[0], *arc.last().unwrap());
            let (tip, base) = (head[0], (head[1] + head[2]) * 0.5);
            let toward = if ccw { end } else { start };
            let away = if ccw { start } else { end };
            assert!(
                (tip - toward).length() < (tip - away).length(),
                "ccw {ccw}: the tip at the far end"
            );
            // Screen y is down: counter-clockwise in the world is clockwise on screen.
            let centre = camera.to_screen(DVec2::ZERO);
            let turn = (base - centre).perp_dot(tip - base);
            assert!(
                if ccw { turn < 0.0 } else { turn > 0.0 },
                "ccw {ccw}: turn {turn}"
            );
        }
    }

    /// Ticks are round numbers (1, 2 or 5 × 10ⁿ apart), strictly inside the range, two to ten of
    /// them, over ranges of every scale and sign.
    #[test]
    fn colour_bar_ticks_are_round_and_inside() {
        let mut x = 0.123_f64;
        for _ in 0..500 {
            // A cheap deterministic spread of ranges over 1e-6 … 1e6.
            x = (x * 9301.0 + 49297.0) % 233_280.0;
            let span = 10f64.powf((x / 233_280.0) * 12.0 - 6.0);
            let lo = (f64::from(x as i32 % 17) / 8.0 - 1.0) * 3.0 * span;
            let cb = ColourBar {
                quantity: nbar_solver::contour::Quantity::Omega,
                map: nbar_solver::contour::ColourMap::Paper,
                min: lo,
                max: lo + span,
            };
            let ticks = cb.ticks();
            assert!((1..=10).contains(&ticks.len()), "{lo} {span}: {ticks:?}");
            let step = if ticks.len() > 1 {
                ticks[1] - ticks[0]
            } else {
                span
            };
            let power_of_ten = |v: f64| (v.log10() - v.log10().round()).abs() < 1e-6;
            assert!(
                ticks.len() < 2 || [1.0, 2.0, 5.0].iter().any(|m| power_of_ten(step / m)),
                "{lo} {span}: step {step}"
            );
            for t in &ticks {
                assert!(*t > cb.min && *t < cb.max, "{t} inside {lo}..{}", lo + span);
                let k = t / step;
                assert!((k - k.round()).abs() < 1e-6, "{t} a multiple of {step}");
            }
        }
    }
}
