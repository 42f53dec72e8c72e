//! The scene as an SVG vector drawing (no GPU needed), for reports and papers. Deterministic: the same
//! scene and camera give the same bytes.

use glam::DVec2;

use super::camera::Camera;
use super::scene::{Bar, ColourBar, Rgba, Scene};

/// Appends a formatted line to a `String` (which cannot fail, so nothing is returned to drop).
macro_rules! put {
    ($out:expr, $($arg:tt)*) => {{
        $out.push_str(&format!($($arg)*));
        $out.push('\n');
    }};
}

fn colour(c: Rgba) -> String {
    let to = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    format!("#{:02x}{:02x}{:02x}", to(c[0]), to(c[1]), to(c[2]))
}

fn opacity(c: Rgba) -> String {
    if c[3] >= 1.0 {
        String::new()
    } else {
        format!(" opacity=\"{:.3}\"", c[3])
    }
}

fn num(x: f64) -> String {
    // Two decimals of a pixel are plenty; −0 is written as 0.
    let s = format!("{x:.2}");
    if s == "-0.00" { "0.00".into() } else { s }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The stops of a bar's gradient: for a contour ramp the value, not the colour, is interpolated —
/// 17 stops on the map between the ends; a plain two-colour bar has two.
fn gradient_stops(b: &Bar) -> String {
    match b.ramp {
        Some(([t0, t1], map)) => (0..=16)
            .map(|i| {
                let s = i as f64 / 16.0;
                let [r, g, bl] = map.rgb(t0 + s * (t1 - t0));
                format!(
                    r#"<stop offset="{s:.4}" stop-color="{}"/>"#,
                    colour([r as f32, g as f32, bl as f32, 1.0])
                )
            })
            .collect(),
        None => format!(
            r#"<stop offset="0" stop-color="{}"/><stop offset="1" stop-color="{}"/>"#,
            colour(b.from),
            colour(b.to)
        ),
    }
}

/// An SVG being written: the scene, the camera, and the body and definitions so far.
struct Svg<'a> {
    scene: &'a Scene,
    camera: &'a Camera,
    /// Pixels per world unit.
    px: f64,
    body: String,
    defs: String,
}

impl Svg<'_> {
    /// The other configurations (ghosts).
    /// The tolerance bands, under everything: a round-capped line per segment, as wide as the
    /// band there.
    fn bands(&mut self) {
        let Svg {
            scene,
            camera,
            px,
            body,
            ..
        } = self;
        let px = *px;
        let pt = |p: DVec2| camera.to_screen(p);
        for band in &scene.bands {
            put!(
                body,
                r#"<g stroke="{}" stroke-linecap="round">"#,
                colour(band.colour)
            );
            for (a, b, r) in band.segments() {
                let (a, b) = (pt(a), pt(b));
                put!(
                    body,
                    r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke-width="{}"/>"#,
                    num(a.x),
                    num(a.y),
                    num(b.x),
                    num(b.y),
                    num((2.0 * r * px).max(0.5))
                );
            }
            body.push_str("</g>");
        }
    }

    fn ghosts(&mut self) {
        let Svg {
            scene,
            camera,
            px,
            body,
            ..
        } = self;
        let px = *px;
        let pt = |p: DVec2| camera.to_screen(p);
        for g in &scene.ghosts {
            let (a, b) = (pt(g.a), pt(g.b));
            put!(
                body,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="{}" stroke-linecap="round"{}/>"#,
                num(a.x),
                num(a.y),
                num(b.x),
                num(b.y),
                colour(g.from),
                num(2.0 * g.radius * px),
                opacity(g.from)
            );
        }
    }

    /// The sliders' rails.
    fn rails(&mut self) {
        let Svg {
            scene,
            camera,
            px,
            body,
            ..
        } = self;
        let px = *px;
        let pt = |p: DVec2| camera.to_screen(p);
        for s in &scene.sliders {
            let (a, b) = (pt(s.rail[0]), pt(s.rail[1]));
            put!(
                body,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="{}" stroke-dasharray="6 3"/>"#,
                num(a.x),
                num(a.y),
                num(b.x),
                num(b.y),
                colour(scene.theme.ink()),
                num((0.004 * scene.unit * px).max(1.0))
            );
        }
    }

    /// The plates, then the bars with their outlines (a gradient per bar in the contour view), then the sliders' blocks.
    fn links(&mut self) {
        let Svg {
            scene,
            camera,
            px,
            body,
            defs,
            ..
        } = self;
        let px = *px;
        let pt = |p: DVec2| camera.to_screen(p);
        for p in &scene.plates {
            let pts: Vec<String> = p
                .corners
                .iter()
                .map(|&c| {
                    let s = pt(c);
                    format!("{},{}", num(s.x), num(s.y))
                })
                .collect();
            put!(
                body,
                r#"<polygon points="{}" fill="{}" fill-opacity="{:.3}" stroke="{}" stroke-width="{}" stroke-linejoin="round"/>"#,
                pts.join(" "),
                colour(p.fill),
                p.fill[3],
                colour(p.outline),
                num((0.3 * p.radius * px).clamp(1.0, 3.0))
            );
        }
        for (k, b) in scene.bars.iter().enumerate() {
            let (a, c) = (pt(b.a), pt(b.b));
            let wpx = 2.0 * b.radius * px;
            put!(
                body,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="{}" stroke-linecap="round"/>"#,
                num(a.x),
                num(a.y),
                num(c.x),
                num(c.y),
                colour(b.outline),
                num(wpx + 2.0)
            );
            let paint = if b.from == b.to {
                colour(b.from)
            } else {
                let stops = gradient_stops(b);
                put!(
                    defs,
                    r#"<linearGradient id="g{k}" gradientUnits="userSpaceOnUse" x1="{}" y1="{}" x2="{}" y2="{}">{stops}</linearGradient>"#,
                    num(a.x),
                    num(a.y),
                    num(c.x),
                    num(c.y)
                );
                format!("url(#g{k})")
            };
            put!(
                body,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{paint}" stroke-width="{}" stroke-linecap="round"/>"#,
                num(a.x),
                num(a.y),
                num(c.x),
                num(c.y),
                num(wpx)
            );
        }
        for s in &scene.sliders {
            let c = pt(s.at);
            let angle = -s.dir.y.atan2(s.dir.x).to_degrees();
            let (hw, hh) = (s.half.x * px, s.half.y * px);
            put!(
                body,
                r#"<rect x="{}" y="{}" width="{}" height="{}" rx="2" transform="rotate({} {} {})" fill="{}" stroke="{}" stroke-width="1.5"/>"#,
                num(c.x - hw),
                num(c.y - hh),
                num(2.0 * hw),
                num(2.0 * hh),
                num(angle),
                num(c.x),
                num(c.y),
                colour(scene.theme.link()),
                colour(scene.theme.ink())
            );
        }
    }

    /// The traced paths, over the bodies and under the pins.
    fn traces(&mut self) {
        let Svg {
            scene,
            camera,
            px,
            body,
            ..
        } = self;
        let px = *px;
        let pt = |p: DVec2| camera.to_screen(p);
        for t in scene
            .traces
            .iter()
            .chain(&scene.centrodes)
            .chain(&scene.construction)
        {
            let pts: Vec<String> = t
                .points
                .iter()
                .map(|&p| {
                    let s = pt(p);
                    format!("{},{}", num(s.x), num(s.y))
                })
                .collect();
            put!(
                body,
                r#"<polyline points="{}" fill="none" stroke="{}"{} stroke-width="{}" stroke-linejoin="round" stroke-linecap="round"/>"#,
                pts.join(" "),
                colour(t.colour),
                opacity(t.colour),
                num((2.0 * t.radius * px).max(1.0))
            );
        }
    }

    /// The driver marks: an arc about each driven pivot with an arrowhead the way it turns.
    fn drivers(&mut self) {
        let Svg {
            scene, camera, body, ..
        } = self;
        for d in &scene.drivers {
            let (arc, head) = super::marks::driver_arc(d, camera, scene.unit);
            let c = colour(scene.theme.driver());
            let pts: Vec<String> = arc.iter().map(|p| format!("{},{}", num(p.x), num(p.y))).collect();
            put!(
                body,
                r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="{}" stroke-linecap="round"/><path d="M {} {} L {} {} L {} {} Z" fill="{c}"/>"#,
                pts.join(" "),
                num(2.4 * crate::render::scene::text_scale(camera.size)),
                num(head[0].x),
                num(head[0].y),
                num(head[1].x),
                num(head[1].y),
                num(head[2].x),
                num(head[2].y),
            );
        }
    }

    /// The pins, with ground symbols under the ground pins.
    fn pins(&mut self) {
        let Svg {
            scene,
            camera,
            px,
            body,
            ..
        } = self;
        let px = *px;
        let pt = |p: DVec2| camera.to_screen(p);
        for p in &scene.pins {
            let c = pt(p.at);
            let r = (p.radius * px).max(2.5);
            if p.point {
                // A reference point of the frame: a small cross, not a pivot.
                put!(
                    body,
                    r#"<path d="M {} {} L {} {} M {} {} L {} {}" stroke="{}" stroke-width="1.5" fill="none"/>"#,
                    num(c.x - r),
                    num(c.y - r),
                    num(c.x + r),
                    num(c.y + r),
                    num(c.x - r),
                    num(c.y + r),
                    num(c.x + r),
                    num(c.y - r),
                    colour(scene.theme.ink())
                );
                continue;
            }
            if p.ground {
                let (tw, th) = (2.2 * r, 2.6 * r);
                put!(
                    body,
                    r#"<path d="M {} {} L {} {} L {} {} Z" fill="{}" stroke="{}" stroke-width="1.5"/>"#,
                    num(c.x),
                    num(c.y),
                    num(c.x - tw),
                    num(c.y + th),
                    num(c.x + tw),
                    num(c.y + th),
                    colour(scene.theme.background()),
                    colour(scene.theme.ink())
                );
                for i in 0..5 {
                    let x = c.x - tw + i as f64 * (2.0 * tw / 4.0);
                    put!(
                        body,
                        r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="1"/>"#,
                        num(x),
                        num(c.y + th),
                        num(x - 0.8 * r),
                        num(c.y + th + 0.8 * r),
                        colour(scene.theme.ink())
                    );
                }
            }
            put!(
                body,
                r#"<circle cx="{}" cy="{}" r="{}" fill="{}" stroke="{}" stroke-width="1.5"/>"#,
                num(c.x),
                num(c.y),
                num(r),
                colour(scene.theme.background()),
                colour(scene.theme.ink())
            );
        }
        // Instant centres: a ring in their colour with a dot.
        let r = 6.0 * super::scene::text_scale(camera.size);
        for k in &scene.centres {
            let c = pt(k.at);
            put!(
                body,
                r#"<circle cx="{}" cy="{}" r="{}" fill="none" stroke="{}" stroke-width="1.6"/><circle cx="{}" cy="{}" r="{}" fill="{}"/>"#,
                num(c.x),
                num(c.y),
                num(r),
                colour(scene.theme.centre()),
                num(c.x),
                num(c.y),
                num(0.3 * r),
                colour(scene.theme.centre())
            );
        }
    }

    /// The velocity and acceleration arrows.
    fn arrows(&mut self) {
        let Svg {
            scene, camera, body, ..
        } = self;
        let pt = |p: DVec2| camera.to_screen(p);
        for a in &scene.arrows {
            let (f, t) = (pt(a.from), pt(a.to));
            let d = (t - f).normalize_or_zero();
            let n = d.perp();
            let head = 8.0f64.min((t - f).length() * 0.4);
            let (l, r) = (t - d * head + n * head * 0.45, t - d * head - n * head * 0.45);
            put!(
                body,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{c}" stroke-width="1.5"/><path d="M {} {} L {} {} L {} {} Z" fill="{c}"/>"#,
                num(f.x),
                num(f.y),
                num(t.x),
                num(t.y),
                num(t.x),
                num(t.y),
                num(l.x),
                num(l.y),
                num(r.x),
                num(r.y),
                c = colour(a.colour)
            );
        }
    }

    /// The colour bar: eleven stops of the map, the quantity and its range.
    fn colour_bar(&mut self) {
        let Svg {
            scene,
            camera,
            body,
            defs,
            ..
        } = self;
        // The scale bar's line and end ticks, drawn with the colour bar's tick marks (below).
        let mut marks: Vec<(DVec2, DVec2)> = super::marks::scale_bar(scene, camera)
            .map(|(a, b, _)| {
                let up = DVec2::new(0.0, -5.0 * crate::render::scene::text_scale(camera.size));
                vec![(a, b), (a, a + up), (b, b + up)]
            })
            .unwrap_or_default();
        if let Some(cb) = &scene.colour_bar {
            let (x, y0, bw, bh) = ColourBar::rect(camera.size);
            let stops: String = (0..=10)
                .map(|i| {
                    let t = i as f64 / 10.0;
                    let [r, g, b] = cb.map.rgb(1.0 - t);
                    format!(
                        r#"<stop offset="{t:.1}" stop-color="{}"/>"#,
                        colour([r as f32, g as f32, b as f32, 1.0])
                    )
                })
                .collect();
            put!(
                defs,
                r#"<linearGradient id="colourbar" x1="0" y1="0" x2="0" y2="1">{stops}</linearGradient>"#
            );
            let ink = colour(scene.theme.ink());
            put!(
                body,
                r#"<rect x="{}" y="{}" width="{}" height="{}" fill="url(#colourbar)" stroke="{ink}" stroke-width="1"/>"#,
                num(x),
                num(y0),
                num(bw),
                num(bh)
            );
            marks.extend(super::marks::colour_bar_ticks(scene, camera));
        }
        let ink = colour(scene.theme.ink());
        for (from, to) in marks {
            put!(
                body,
                r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{ink}" stroke-width="1"/>"#,
                num(from.x),
                num(from.y),
                num(to.x),
                num(to.y)
            );
        }
    }
}

impl Svg<'_> {
    /// The labels ([`super::labels::labels`]), each over a halo of the background where it has one
    /// (the text's outline painted first).
    fn labels(&mut self) {
        let Svg {
            scene, camera, body, ..
        } = self;
        for l in super::labels::labels(scene, camera) {
            let halo = l.halo.map_or(String::new(), |h| {
                format!(
                    r#" stroke="{}" stroke-width="{}" stroke-linejoin="round" paint-order="stroke""#,
                    colour(h),
                    num(f64::from(l.size) / 5.0)
                )
            });
            put!(
                body,
                r#"<text x="{}" y="{}" font-family="sans-serif" font-size="{}" fill="{}"{halo}>{}</text>"#,
                num(l.at.x),
                // SVG places text by its baseline: about 0.8 em below the box's top.
                num(l.at.y + 0.8 * f64::from(l.size)),
                num(f64::from(l.size)),
                colour(l.colour),
                escape(&l.text)
            );
        }
    }
}

/// Writes `scene` through `camera` as an SVG document.
pub fn to_svg(scene: &Scene, camera: &Camera) -> String {
    let [w, h] = camera.size;
    let mut out = String::new();
    put!(
        out,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    );
    put!(
        out,
        r#"<rect width="{w}" height="{h}" fill="{}"/>"#,
        colour(scene.theme.background())
    );
    let mut svg = Svg {
        scene,
        camera,
        px: camera.scale,
        body: String::new(),
        defs: String::new(),
    };
    svg.bands();
    svg.ghosts();
    svg.rails();
    svg.links();
    svg.traces();
    svg.drivers();
    svg.pins();
    svg.arrows();
    svg.colour_bar();
    svg.labels();
    let Svg { body, defs, .. } = svg;
    if !defs.is_empty() {
        put!(out, "<defs>\n{defs}</defs>");
    }
    out.push_str(&body);
    out.push_str("</svg>\n");
    out
}

#[cfg(test)]
mod tests {
    use super::super::scene::{Bar, Pin, Plate, Polyline, Theme};
    use super::*;

    /// Traces come after the plates and bars in the document (drawn over them) and before the pins.
    #[test]
    fn traces_are_written_over_the_bodies_and_under_the_pins() {
        let theme = Theme::Light;
        let scene = Scene {
            theme,
            unit: 1.0,
            plates: vec![Plate {
                corners: vec![DVec2::ZERO, DVec2::X, DVec2::Y],
                radius: 0.02,
                fill: theme.link(),
                outline: theme.ink(),
            }],
            bars: vec![Bar {
                a: DVec2::ZERO,
                b: DVec2::X,
                radius: 0.02,
                from: theme.link(),
                to: theme.link(),
                outline: theme.ink(),
                ramp: None,
            }],
            traces: vec![Polyline {
                points: vec![DVec2::ZERO, DVec2::splat(0.3)],
                radius: 0.01,
                colour: theme.trace(),
            }],
            pins: vec![Pin {
                at: DVec2::ZERO,
                radius: 0.01,
                ground: false,
                label: "A".into(),
                away: DVec2::X,
                point: false,
            }],
            ..Default::default()
        };
        let camera = Camera {
            centre: DVec2::splat(0.5),
            scale: 100.0,
            size: [200, 200],
        };
        let svg = to_svg(&scene, &camera);
        let at = |what: &str| svg.find(what).unwrap_or_else(|| panic!("no {what} in {svg}"));
        assert!(at("<polygon") < at("<polyline"));
        assert!(at("<line") < at("<polyline"));
        assert!(at("<polyline") < at("<circle"));
        // A contour gradient writes the map's colours along the bar, not two end colours.
        let mut ramped = scene.clone();
        ramped.bars[0].from = [1.0, 0.0, 0.0, 1.0];
        ramped.bars[0].ramp = Some(([1.0, 0.0], nbar_solver::contour::ColourMap::Paper));
        let svg = to_svg(&ramped, &camera);
        assert_eq!(svg.matches("<stop ").count(), 17, "{svg}");
        // Halfway from red (t = 1) to blue (t = 0) the paper's map is green, not purple.
        assert!(
            svg.contains(r##"<stop offset="0.5000" stop-color="#00ff00"/>"##),
            "{svg}"
        );
    }
}
