//! The scene as a DXF drawing for fabrication (AutoCAD R12 ASCII, which every CAD program and DXF
//! library reads), in the mechanism's own units and axes (y up), on named layers:
//!
//! - `LINKS`: each link's outline — a binary link as a slot shape (two lines tangent to two end
//!   arcs), a plate as its rounded hull (each edge moved out by the corner radius, the corners
//!   arcs) — closed outlines a laser cutter or router can follow;
//! - `HOLES`: a pin hole at every joint a link is pinned to, a circle of the drawn pin's radius;
//! - `GROUND`: the ground pivots (a circle and a cross), reference points of the frame (a cross),
//!   the slider rails (lines) and blocks (closed polylines);
//! - `TRACES`: each trace (a coupler curve, a path) as a polyline;
//! - `LABELS`: the joints' names beside them.
//!
//! The drawing is the scene's, so it shows what the picture shows (the chosen ground, the state on
//! show); its sizes (link width, pin radius) are the picture's, scaled to the mechanism.

use std::fmt::Write;

use glam::DVec2;

use super::scene::{Plate, Scene};

/// The layers, with their AutoCAD colour numbers.
const LAYERS: [(&str, u8); 5] = [
    ("LINKS", 5),
    ("HOLES", 1),
    ("GROUND", 8),
    ("TRACES", 6),
    ("LABELS", 7),
];

/// Writes DXF group codes and values.
struct Dxf(String);

impl Dxf {
    fn pair(&mut self, code: u16, value: impl std::fmt::Display) {
        // Writing into a String cannot fail.
        writeln!(self.0, "{code:>3}\n{value}").unwrap_or_default();
    }

    /// A coordinate, shortest round-trip form (full precision).
    fn xy(&mut self, code: u16, p: DVec2) {
        self.pair(code, p.x);
        self.pair(code + 10, p.y);
    }

    fn entity(&mut self, kind: &str, layer: &str) {
        self.pair(0, kind);
        self.pair(8, layer);
    }

    fn line(&mut self, layer: &str, a: DVec2, b: DVec2) {
        self.entity("LINE", layer);
        self.xy(10, a);
        self.xy(11, b);
    }

    fn circle(&mut self, layer: &str, c: DVec2, r: f64) {
        self.entity("CIRCLE", layer);
        self.xy(10, c);
        self.pair(40, r);
    }

    /// An arc counter-clockwise from angle `from` to `to` (radians).
    fn arc(&mut self, layer: &str, c: DVec2, r: f64, from: f64, to: f64) {
        self.entity("ARC", layer);
        self.xy(10, c);
        self.pair(40, r);
        self.pair(50, from.to_degrees().rem_euclid(360.0));
        self.pair(51, to.to_degrees().rem_euclid(360.0));
    }

    fn polyline(&mut self, layer: &str, points: &[DVec2], closed: bool) {
        self.entity("POLYLINE", layer);
        self.pair(66, 1);
        self.xy(10, DVec2::ZERO);
        self.pair(70, u8::from(closed));
        for &p in points {
            self.entity("VERTEX", layer);
            self.xy(10, p);
        }
        self.entity("SEQEND", layer);
    }

    fn text(&mut self, layer: &str, at: DVec2, height: f64, text: &str) {
        self.entity("TEXT", layer);
        self.xy(10, at);
        self.pair(40, height);
        // DXF text is one line; group values end at a newline.
        self.pair(1, text.replace(['\n', '\r'], " "));
    }
}

/// The slot outline of a link from `a` to `b` of half-width `r`: two lines and two end arcs.
fn slot(d: &mut Dxf, a: DVec2, b: DVec2, r: f64) {
    let along = b - a;
    if along.length() <= 1e-12 * r.max(1.0) {
        d.circle("LINKS", a, r);
        return;
    }
    let angle = along.y.atan2(along.x);
    let n = along.normalize().perp() * r;
    d.line("LINKS", a - n, b - n);
    d.line("LINKS", b + n, a + n);
    let quarter = std::f64::consts::FRAC_PI_2;
    d.arc("LINKS", b, r, angle - quarter, angle + quarter);
    d.arc("LINKS", a, r, angle + quarter, angle + 3.0 * quarter);
}

/// The outline of a plate: its hull (counter-clockwise) grown by the corner radius — each edge moved
/// out along its normal, joined by arcs about the corners.
fn plate(d: &mut Dxf, p: &Plate) {
    let c = &p.corners;
    let n = c.len();
    let out = |i: usize| -> DVec2 {
        let e = c[(i + 1) % n] - c[i];
        // The hull is counter-clockwise: the outward normal is the edge turned clockwise.
        DVec2::new(e.y, -e.x).normalize_or_zero() * p.radius
    };
    for i in 0..n {
        let o = out(i);
        d.line("LINKS", c[i] + o, c[(i + 1) % n] + o);
        let prev = out((i + n - 1) % n);
        d.arc("LINKS", c[i], p.radius, prev.y.atan2(prev.x), o.y.atan2(o.x));
    }
}

/// The scene as the text of a DXF file (R12 ASCII).
pub fn to_dxf(scene: &Scene) -> String {
    let mut d = Dxf(String::new());
    d.pair(0, "SECTION");
    d.pair(2, "HEADER");
    d.pair(9, "$ACADVER");
    d.pair(1, "AC1009");
    let (lo, hi) = scene.bounds();
    d.pair(9, "$EXTMIN");
    d.xy(10, lo);
    d.pair(9, "$EXTMAX");
    d.xy(10, hi);
    d.pair(0, "ENDSEC");
    d.pair(0, "SECTION");
    d.pair(2, "TABLES");
    d.pair(0, "TABLE");
    d.pair(2, "LTYPE");
    d.pair(70, 1);
    d.pair(0, "LTYPE");
    d.pair(2, "CONTINUOUS");
    d.pair(70, 0);
    d.pair(3, "Solid line");
    d.pair(72, 65);
    d.pair(73, 0);
    d.pair(40, 0.0);
    d.pair(0, "ENDTAB");
    d.pair(0, "TABLE");
    d.pair(2, "LAYER");
    d.pair(70, LAYERS.len());
    for (name, colour) in LAYERS {
        d.pair(0, "LAYER");
        d.pair(2, name);
        d.pair(70, 0);
        d.pair(62, colour);
        d.pair(6, "CONTINUOUS");
    }
    d.pair(0, "ENDTAB");
    d.pair(0, "ENDSEC");
    d.pair(0, "SECTION");
    d.pair(2, "ENTITIES");
    for b in &scene.bars {
        slot(&mut d, b.a, b.b, b.radius);
    }
    for p in &scene.plates {
        plate(&mut d, p);
    }
    for s in &scene.sliders {
        d.line("GROUND", s.rail[0], s.rail[1]);
        let (u, v) = (s.dir * s.half.x, s.dir.perp() * s.half.y);
        let block = [s.at - u - v, s.at + u - v, s.at + u + v, s.at - u + v];
        d.polyline("GROUND", &block, true);
    }
    for pin in &scene.pins {
        if pin.point {
            // A reference point of the frame (a slider line's): a cross, no hole.
            let r = pin.radius;
            d.line("GROUND", pin.at - DVec2::new(r, r), pin.at + DVec2::new(r, r));
            d.line("GROUND", pin.at - DVec2::new(r, -r), pin.at + DVec2::new(r, -r));
            continue;
        }
        d.circle("HOLES", pin.at, pin.radius);
        if pin.ground {
            let r = pin.radius * 2.5;
            d.circle("GROUND", pin.at, r);
            d.line("GROUND", pin.at - DVec2::X * r, pin.at + DVec2::X * r);
            d.line("GROUND", pin.at - DVec2::Y * r, pin.at + DVec2::Y * r);
        }
        let h = pin.radius * 2.0;
        d.text("LABELS", pin.at + DVec2::new(1.5, 1.5) * h, h, &pin.label);
    }
    for t in &scene.traces {
        if t.points.len() >= 2 {
            d.polyline("TRACES", &t.points, false);
        }
    }
    d.pair(0, "ENDSEC");
    d.pair(0, "EOF");
    d.0
}
