//! The scene tessellated for the GPU, on the CPU: capsule instances (links, pins, traces, hatching,
//! arrows, drawn as signed-distance capsules by the shader) and vertex-coloured triangles (plates,
//! blocks, ground symbols, the colour bar), in pixels, in drawing order.

use bytemuck::{Pod, Zeroable};
use glam::DVec2;

use super::camera::Camera;
use nbar_solver::contour::ColourMap;

use super::scene::{ColourBar, Rgba, Scene};

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct CapsuleInstance {
    a: [f32; 2],
    b: [f32; 2],
    radius_outline: [f32; 2],
    colour_a: [f32; 4],
    colour_b: [f32; 4],
    outline: [f32; 4],
    /// A contour ramp: the values at `a` and `b`, the map (0: none, mix the colours; 1: the
    /// paper's; 2: turbo), unused.
    ramp: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(super) struct TriVertex {
    p: [f32; 2],
    colour: [f32; 4],
}

/// What one frame draws, in pixels, in three layers: capsules under, triangles, capsules over.
#[derive(Default)]
pub(super) struct DrawLists {
    pub(super) under: Vec<CapsuleInstance>,
    pub(super) triangles: Vec<TriVertex>,
    pub(super) over: Vec<CapsuleInstance>,
}

fn f2(p: DVec2) -> [f32; 2] {
    [p.x as f32, p.y as f32]
}

impl DrawLists {
    fn capsule(
        list: &mut Vec<CapsuleInstance>,
        a: DVec2,
        b: DVec2,
        r: f64,
        colours: (Rgba, Rgba),
        outline: Option<(f64, Rgba)>,
    ) {
        let (w, oc) = outline.unwrap_or((0.0, [0.0; 4]));
        list.push(CapsuleInstance {
            a: f2(a),
            b: f2(b),
            radius_outline: [r as f32, w as f32],
            colour_a: colours.0,
            colour_b: colours.1,
            outline: oc,
            ramp: [0.0; 4],
        });
    }

    fn triangle(&mut self, p: [DVec2; 3], c: [Rgba; 3]) {
        for k in 0..3 {
            self.triangles.push(TriVertex {
                p: f2(p[k]),
                colour: c[k],
            });
        }
    }

    /// The scene through the camera, in drawing order.
    pub(super) fn of(scene: &Scene, camera: &Camera) -> DrawLists {
        let mut d = DrawLists::default();
        d.under(scene, camera);
        d.links(scene, camera);
        d.traces(scene, camera);
        d.pins(scene, camera);
        d.arrows_and_colour_bar(scene, camera);
        d
    }

    /// The layer under the rest: tolerance bands, ghosts, slider rails, and plates (their rounded edges, then their
    /// fill).
    fn under(&mut self, scene: &Scene, camera: &Camera) {
        let px = camera.scale;
        let s = |p: DVec2| camera.to_screen(p);
        let ink = scene.theme.ink();
        for band in &scene.bands {
            for (a, b, r) in band.segments() {
                let c = band.colour;
                Self::capsule(&mut self.under, s(a), s(b), (r * px).max(0.5), (c, c), None);
            }
        }
        for g in &scene.ghosts {
            Self::capsule(
                &mut self.under,
                s(g.a),
                s(g.b),
                g.radius * px,
                (g.from, g.to),
                None,
            );
        }
        for sl in &scene.sliders {
            let r = (0.002 * scene.unit * px).max(0.6);
            Self::capsule(&mut self.under, s(sl.rail[0]), s(sl.rail[1]), r, (ink, ink), None);
        }
        for p in &scene.plates {
            // A rounded plate: each edge a capsule of the corner radius with the outline, then the
            // polygon filled over them, which hides the capsules' inner halves.
            let c: Vec<DVec2> = p.corners.iter().map(|&c| s(c)).collect();
            let r = p.radius * px + 1.0;
            for k in 0..c.len() {
                Self::capsule(
                    &mut self.under,
                    c[k],
                    c[(k + 1) % c.len()],
                    r,
                    (p.fill, p.fill),
                    Some((1.2, p.outline)),
                );
            }
            for k in 1..c.len().saturating_sub(1) {
                self.triangle([c[0], c[k], c[k + 1]], [p.fill; 3]);
            }
        }
    }

    /// The bars, the sliders' blocks and the driver marks.
    fn links(&mut self, scene: &Scene, camera: &Camera) {
        let px = camera.scale;
        let s = |p: DVec2| camera.to_screen(p);
        let ink = scene.theme.ink();
        for b in &scene.bars {
            let r = b.radius * px;
            Self::capsule(
                &mut self.over,
                s(b.a),
                s(b.b),
                r + 1.0,
                (b.from, b.to),
                Some((1.2, b.outline)),
            );
            if let (Some(([t0, t1], map)), Some(last)) = (b.ramp, self.over.last_mut()) {
                let id = match map {
                    ColourMap::Paper => 1.0,
                    ColourMap::Turbo => 2.0,
                };
                last.ramp = [t0 as f32, t1 as f32, id, 0.0];
            }
        }
        for sl in &scene.sliders {
            let c = s(sl.at);
            let dir = DVec2::new(sl.dir.x, -sl.dir.y);
            let n = dir.perp();
            let (hx, hy) = (sl.half.x * px, sl.half.y * px);
            let q = [
                c - dir * hx - n * hy,
                c + dir * hx - n * hy,
                c + dir * hx + n * hy,
                c - dir * hx + n * hy,
            ];
            let fill = scene.theme.link();
            self.triangles
                .extend([q[0], q[1], q[2], q[0], q[2], q[3]].map(|p| TriVertex {
                    p: f2(p),
                    colour: fill,
                }));
            for k in 0..4 {
                Self::capsule(&mut self.over, q[k], q[(k + 1) % 4], 0.75, (ink, ink), None);
            }
        }
        for d in &scene.drivers {
            let (arc, head) = super::marks::driver_arc(d, camera, scene.unit);
            let col = scene.theme.driver();
            let w = (1.2 * super::scene::text_scale(camera.size)).max(1.2);
            for seg in arc.windows(2) {
                Self::capsule(&mut self.over, seg[0], seg[1], w, (col, col), None);
            }
            self.triangle(head, [col; 3]);
        }
    }

    /// The traced paths, over the bodies (a coupler point's path inside its plate stays visible)
    /// and under the pins.
    fn traces(&mut self, scene: &Scene, camera: &Camera) {
        let px = camera.scale;
        let s = |p: DVec2| camera.to_screen(p);
        for t in scene
            .traces
            .iter()
            .chain(&scene.centrodes)
            .chain(&scene.construction)
        {
            let r = (t.radius * px).max(0.75);
            for w in t.points.windows(2) {
                Self::capsule(&mut self.over, s(w[0]), s(w[1]), r, (t.colour, t.colour), None);
            }
        }
    }

    /// The pins, with ground symbols under the ground pins.
    fn pins(&mut self, scene: &Scene, camera: &Camera) {
        let px = camera.scale;
        let s = |p: DVec2| camera.to_screen(p);
        let ink = scene.theme.ink();
        let bg = scene.theme.background();
        for p in &scene.pins {
            let c = s(p.at);
            let r = (p.radius * px).max(2.5);
            if p.point {
                // A reference point of the frame: a small cross, not a pivot.
                for d in [DVec2::new(1.0, 1.0), DVec2::new(1.0, -1.0)] {
                    Self::capsule(&mut self.over, c - d * r, c + d * r, 0.9, (ink, ink), None);
                }
                continue;
            }
            if p.ground {
                let (tw, th) = (2.2 * r, 2.6 * r);
                self.triangle([c, c + DVec2::new(-tw, th), c + DVec2::new(tw, th)], [bg; 3]);
                for (a, b) in [
                    (c, c + DVec2::new(-tw, th)),
                    (c, c + DVec2::new(tw, th)),
                    (c + DVec2::new(-tw, th), c + DVec2::new(tw, th)),
                ] {
                    Self::capsule(&mut self.over, a, b, 0.75, (ink, ink), None);
                }
                for i in 0..5 {
                    let x = c.x - tw + i as f64 * (2.0 * tw / 4.0);
                    let top = DVec2::new(x, c.y + th);
                    Self::capsule(
                        &mut self.over,
                        top,
                        top + DVec2::new(-0.8 * r, 0.8 * r),
                        0.5,
                        (ink, ink),
                        None,
                    );
                }
            }
            Self::capsule(&mut self.over, c, c, r, (bg, bg), Some((1.5, ink)));
        }
        // Instant centres: a ring in their colour with a dot, over the pins.
        let colour = scene.theme.centre();
        let r = 6.0 * super::scene::text_scale(camera.size);
        for k in &scene.centres {
            let c = s(k.at);
            Self::capsule(&mut self.over, c, c, r, ([0.0; 4], [0.0; 4]), Some((1.6, colour)));
            Self::capsule(&mut self.over, c, c, 0.3 * r, (colour, colour), None);
        }
    }

    /// The arrows and the colour bar.
    fn arrows_and_colour_bar(&mut self, scene: &Scene, camera: &Camera) {
        let s = |p: DVec2| camera.to_screen(p);
        for a in &scene.arrows {
            let (f, t) = (s(a.from), s(a.to));
            let dir = (t - f).normalize_or_zero();
            let n = dir.perp();
            let head = 8.0f64.min((t - f).length() * 0.4);
            Self::capsule(
                &mut self.over,
                f,
                t - dir * head * 0.8,
                0.75,
                (a.colour, a.colour),
                None,
            );
            self.triangle(
                [
                    t,
                    t - dir * head + n * head * 0.45,
                    t - dir * head - n * head * 0.45,
                ],
                [a.colour; 3],
            );
        }
        if let Some(cb) = &scene.colour_bar {
            let (x, y0, bw, bh) = ColourBar::rect(camera.size);
            for k in 0..20 {
                let (t0, t1) = (k as f64 / 20.0, (k + 1) as f64 / 20.0);
                let c0 = cb.map.rgb(1.0 - t0).map(|v| v as f32);
                let c1 = cb.map.rgb(1.0 - t1).map(|v| v as f32);
                let (c0, c1) = ([c0[0], c0[1], c0[2], 1.0], [c1[0], c1[1], c1[2], 1.0]);
                let (ya, yb) = (y0 + t0 * bh, y0 + t1 * bh);
                let q = [
                    DVec2::new(x, ya),
                    DVec2::new(x + bw, ya),
                    DVec2::new(x + bw, yb),
                    DVec2::new(x, yb),
                ];
                self.triangle([q[0], q[1], q[2]], [c0, c0, c1]);
                self.triangle([q[0], q[2], q[3]], [c0, c1, c1]);
            }
            let ink = scene.theme.ink();
            for (a, b) in super::marks::colour_bar_ticks(scene, camera) {
                Self::capsule(&mut self.over, a, b, 0.6, (ink, ink), None);
            }
        }
        if let Some((a, b, _)) = super::marks::scale_bar(scene, camera) {
            let ink = scene.theme.ink();
            let up = DVec2::new(0.0, -5.0 * super::scene::text_scale(camera.size));
            for (p, q) in [(a, b), (a, a + up), (b, b + up)] {
                Self::capsule(&mut self.over, p, q, 1.0, (ink, ink), None);
            }
        }
    }
}
