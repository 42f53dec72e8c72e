//! The canvas's geometry, free of any GPU: the view transform (pan, zoom, fit), the grid, snapping
//! and the hit tests of joints and links.

use eframe::egui;
use glam::DVec2;

use crate::render::Camera;

/// What the canvas shows: the world point at its centre and the zoom in points per world unit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct View {
    /// World point at the centre of the canvas.
    pub centre: [f64; 2],
    /// Points per world unit.
    pub zoom: f64,
}

impl Default for View {
    fn default() -> Self {
        View {
            centre: [3.0, 2.0],
            zoom: 40.0,
        }
    }
}

impl View {
    /// The world point under screen point `pos` of canvas `rect` (y up in the world).
    pub fn to_world(&self, rect: egui::Rect, pos: egui::Pos2) -> DVec2 {
        let c = rect.center();
        DVec2::new(
            self.centre[0] + (pos.x - c.x) as f64 / self.zoom,
            self.centre[1] - (pos.y - c.y) as f64 / self.zoom,
        )
    }

    /// The screen point of world point `p`.
    pub fn to_screen(&self, rect: egui::Rect, p: DVec2) -> egui::Pos2 {
        let c = rect.center();
        egui::pos2(
            c.x + ((p.x - self.centre[0]) * self.zoom) as f32,
            c.y - ((p.y - self.centre[1]) * self.zoom) as f32,
        )
    }

    /// The renderer's camera for `rect` at `pixels_per_point`.
    pub fn camera(&self, rect: egui::Rect, pixels_per_point: f32) -> Camera {
        let size = rect.size() * pixels_per_point;
        Camera {
            centre: DVec2::from(self.centre),
            scale: self.zoom * pixels_per_point as f64,
            size: [size.x.round().max(1.0) as u32, size.y.round().max(1.0) as u32],
        }
    }

    /// Zooms by `factor` keeping the world point under `pos` where it is.
    pub fn zoom_about(&mut self, rect: egui::Rect, pos: egui::Pos2, factor: f64) {
        let before = self.to_world(rect, pos);
        self.zoom = (self.zoom * factor).clamp(1e-6, 1e9);
        let after = self.to_world(rect, pos);
        self.centre[0] += before.x - after.x;
        self.centre[1] += before.y - after.y;
    }

    /// Shows the world box `bounds` whole in `rect`, with a 6 % margin and `reserve_right` points
    /// kept free for the colour bar.
    pub fn fit(&mut self, rect: egui::Rect, bounds: (DVec2, DVec2), reserve_right: f32) {
        let extent = bounds.1 - bounds.0;
        if !extent.is_finite() || extent.max_element() < 1e-9 {
            // Nothing (or one point) to fit: centre on it and keep the zoom.
            if bounds.0.is_finite() {
                self.centre = ((bounds.0 + bounds.1) * 0.5).into();
            }
            return;
        }
        let cam = crate::render::fit_camera(
            bounds,
            [rect.width().max(1.0) as u32, rect.height().max(1.0) as u32],
            0.06,
            reserve_right as f64,
        );
        if cam.scale.is_finite() && cam.scale > 0.0 && cam.centre.is_finite() {
            self.zoom = cam.scale;
            self.centre = cam.centre.into();
        }
    }

    /// A grid spacing of 1, 2 or 5 × 10ⁿ world units that is at least 24 points on screen.
    pub fn grid_step(&self) -> f64 {
        let min = 24.0 / self.zoom;
        let e = 10f64.powf(min.log10().floor());
        [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .map(|m| m * e)
            .find(|s| *s >= min)
            .unwrap_or(10.0 * e)
    }
}

/// Rounds `p` to the nearest grid point.
pub fn snap_to_grid(p: DVec2, step: f64) -> DVec2 {
    (p / step).round() * step
}

/// The distance from `p` to the segment a–b.
pub fn distance_to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let t = if d.length_squared() > 0.0 {
        ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + d * t - p).length()
}

/// Whether `p` is inside the triangle/convex polygon `corners` (any winding).
pub fn inside_polygon(p: DVec2, corners: &[DVec2]) -> bool {
    if corners.len() < 3 {
        return false;
    }
    let mut sign = 0.0f64;
    for k in 0..corners.len() {
        let (a, b) = (corners[k], corners[(k + 1) % corners.len()]);
        let c = (b - a).perp_dot(p - a);
        if c != 0.0 {
            if sign != 0.0 && c.signum() != sign {
                return false;
            }
            sign = c.signum();
        }
    }
    true
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn view_round_trips_and_zooms_about_the_pointer() {
        let rect = egui::Rect::from_min_size(egui::pos2(10.0, 20.0), egui::vec2(400.0, 300.0));
        let mut v = View::default();
        let p = egui::pos2(123.0, 77.0);
        let w = v.to_world(rect, p);
        let back = v.to_screen(rect, w);
        assert!((back - p).length() < 1e-3);
        v.zoom_about(rect, p, 2.5);
        assert!((v.to_world(rect, p) - w).length() < 1e-9);
        assert_eq!(View { zoom: 40.0, ..v }.grid_step(), 1.0);
    }

    #[test]
    fn hit_tests() {
        let (a, b) = (DVec2::ZERO, DVec2::new(2.0, 0.0));
        assert!((distance_to_segment(DVec2::new(1.0, 0.5), a, b) - 0.5).abs() < 1e-15);
        assert!((distance_to_segment(DVec2::new(3.0, 0.0), a, b) - 1.0).abs() < 1e-15);
        let tri = [DVec2::ZERO, DVec2::new(1.0, 0.0), DVec2::new(0.0, 1.0)];
        assert!(inside_polygon(DVec2::splat(0.2), &tri));
        assert!(!inside_polygon(DVec2::splat(0.8), &tri));
        assert_eq!(snap_to_grid(DVec2::new(1.26, -0.74), 0.5), DVec2::new(1.5, -0.5));
    }
}
