//! A tolerance band around a trace, as a scene holds it: the path and the band's radius at each
//! point (the solver's worst case there), drawn under everything by the SVG writer and the GPU.

use glam::DVec2;

use super::theme::Rgba;

/// The band a traced joint may stray within when the mechanism is built within its tolerances:
/// at each point of the path, a disc of the worst-case band's radius there; drawn as capsules
/// between successive points (the union of the discs swept along the path).
#[derive(Debug, Clone, PartialEq)]
pub struct Band {
    /// The nominal path.
    pub points: Vec<DVec2>,
    /// The band's radius at each point (world units).
    pub radii: Vec<f64>,
    /// Its colour.
    pub colour: Rgba,
}

impl Band {
    /// Each segment of the band: its ends and the larger of their radii.
    pub fn segments(&self) -> impl Iterator<Item = (DVec2, DVec2, f64)> + '_ {
        (self.points.windows(2).zip(self.radii.windows(2))).map(|(p, r)| (p[0], p[1], r[0].max(r[1])))
    }
}
