//! The texts of a picture, laid out once for every way of drawing it (the GPU renderer, the SVG
//! writer, and the window's egui text where the renderer draws none): the colour bar's quantity,
//! its ends and its round-number ticks; each joint's name beside its pin, on the side away from the
//! bodies at the joint, with a halo of the background so it reads over links and traces; and, on
//! request, link names, link lengths (dimensions), the scale bar's ends and instant centres' names. Sizes grow with the picture
//! ([`text_scale`]).

use glam::DVec2;

use super::camera::Camera;
use super::scene::{ColourBar, Rgba, Scene, text_scale};

/// A text to draw: its top-left corner in pixels, size and colour.
#[derive(Debug, Clone, PartialEq)]
pub struct Label {
    /// The text.
    pub text: String,
    /// Its top-left corner (pixels).
    pub at: DVec2,
    /// Font size (pixels).
    pub size: f32,
    /// Colour.
    pub colour: Rgba,
    /// A halo of this colour around the glyphs, so the text reads over what is under it.
    pub halo: Option<Rgba>,
}

/// The width of `text` at font size `size`, estimated (the layout is made before any font shapes
/// it): 0.62 em a character, a little over what Ubuntu Light and a viewer's sans-serif take, so a
/// label placed beside a pin clears it.
pub fn text_width(text: &str, size: f64) -> f64 {
    0.62 * size * text.chars().count() as f64
}

/// A label of `text` whose box has its point nearest direction `-dir` at `p` (so that the text lies
/// from `p` toward `dir`, screen axes).
fn placed(text: String, p: DVec2, dir: DVec2, size: f64, colour: Rgba, halo: Option<Rgba>) -> Label {
    let (w, h) = (text_width(&text, size), size);
    // The box's centre is moved from p along dir until the box just clears p.
    let reach = if dir.x.abs() * h > dir.y.abs() * w {
        0.5 * w / dir.x.abs().max(1e-9)
    } else {
        0.5 * h / dir.y.abs().max(1e-9)
    };
    let centre = p + dir * reach;
    Label {
        text,
        at: centre - DVec2::new(0.5 * w, 0.5 * h),
        size: size as f32,
        colour,
        halo,
    }
}

/// A length with four significant digits, trailing zeros kept to the digits shown.
fn length_text(x: f64) -> String {
    ColourBar::label(x)
}

/// The texts of `scene` through `camera`.
pub fn labels(scene: &Scene, camera: &Camera) -> Vec<Label> {
    let k = text_scale(camera.size);
    let ink = scene.theme.ink();
    let halo = Some(scene.theme.background());
    let mut out = Vec::new();
    if scene.labels.joints {
        let size = 13.0 * k;
        for p in &scene.pins {
            let c = camera.to_screen(p.at);
            let r = (p.radius * camera.scale).max(2.5);
            // Screen y is down.
            let dir = DVec2::new(p.away.x, -p.away.y).normalize_or(DVec2::new(0.7, -0.7));
            // Clear of the pin and, under a ground pin, of its symbol.
            let gap = if p.ground && dir.y > 0.3 {
                4.0 * r
            } else {
                r + 4.0 * k
            };
            out.push(placed(p.label.clone(), c + dir * gap, dir, size, ink, halo));
        }
    }
    if scene.labels.links || scene.labels.dimensions {
        let size = 11.5 * k;
        for l in &scene.links {
            let text = match (scene.labels.links, scene.labels.dimensions, l.length) {
                (true, true, Some(len)) => format!("{} = {}", l.name, length_text(len)),
                (false, true, Some(len)) => length_text(len),
                (true, _, _) => l.name.clone(),
                _ => continue,
            };
            let c = camera.to_screen(l.at);
            // Beside a binary link, off its left side; centred on a plate (no direction).
            let dir = DVec2::new(l.off.x, -l.off.y);
            let bar = 0.022 * scene.unit * camera.scale;
            out.push(placed(text, c + dir * (bar + 3.0 * k), dir, size, ink, halo));
        }
    }
    // Instant centres: the label up and to the right of the ring, in the centres' colour.
    let size = 17.0 * k;
    for c in &scene.centres {
        let dir = DVec2::new(0.7, -0.7);
        let at = camera.to_screen(c.at) + dir * 7.0 * k;
        out.push(placed(c.label.clone(), at, dir, size, scene.theme.centre(), halo));
    }
    if let Some((a, b, length)) = super::marks::scale_bar(scene, camera) {
        let size = 11.0 * k;
        let below = DVec2::new(0.0, 3.0 * k);
        let digits = (-length.log10().floor()).max(0.0) as usize;
        for (p, text) in [(a, "0".to_string()), (b, format!("{length:.digits$}"))] {
            let w = text_width(&text, size);
            out.push(Label {
                text,
                at: p + below - DVec2::new(0.5 * w, 0.0),
                size: size as f32,
                colour: ink,
                halo,
            });
        }
    }
    // A name at the picture's edge is moved in, whole, rather than cut off.
    let [w, h] = camera.size.map(f64::from);
    for l in &mut out {
        let (lw, lh) = (text_width(&l.text, f64::from(l.size)), f64::from(l.size) * 1.2);
        l.at =
            l.at.clamp(DVec2::ZERO, DVec2::new((w - lw).max(0.0), (h - lh).max(0.0)));
    }
    if let Some(cb) = &scene.colour_bar {
        let (x, y0, bw, bh) = ColourBar::rect(camera.size);
        let small = 11.0 * k;
        out.push(Label {
            text: format!("{} ({})", cb.quantity.name(), cb.quantity.unit()),
            at: DVec2::new(x - 14.0 * k, y0 - 24.0 * k),
            size: (12.0 * k) as f32,
            colour: ink,
            halo: None,
        });
        let y_of = |v: f64| y0 + bh * (cb.max - v) / (cb.max - cb.min);
        let mut mark = |text: String, y: f64| {
            out.push(Label {
                text,
                at: DVec2::new(x + bw + 6.0 * k, y - 0.55 * small),
                size: small as f32,
                colour: ink,
                halo: None,
            });
        };
        mark(ColourBar::label(cb.max), y0);
        mark(ColourBar::label(cb.min), y0 + bh);
        for v in cb.ticks() {
            mark(cb.tick_label(v), y_of(v));
        }
    }
    out
}
