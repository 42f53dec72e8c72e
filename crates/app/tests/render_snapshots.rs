//! Off-screen render snapshots: each picture is rendered by the GPU renderer (Mesa's lavapipe on a
//! machine without a GPU; the test command installs it) and compared with its golden in
//! `crates/app/tests/snapshots/` (beside the sketcher's UI snapshots). A pixel differs when a channel
//! is off by more than 16 of 255; up to 0.5 % of the pixels may differ (llvmpipe is deterministic on one machine — the same input gives the same bytes —
//! and the slack covers another llvmpipe build's antialiasing). On a failure `NAME.new.png` and
//! `NAME.diff.png` are written beside the golden; `UPDATE_SNAPSHOTS=1` rewrites only the goldens that
//! fail (or are missing), `UPDATE_SNAPSHOTS=force` every one — as the sketcher's UI snapshots do. A
//! missing golden fails unless updating; a missing adapter fails.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;

use nbar_app::render::gpu::{Gpu, OFFSCREEN_FORMAT, Renderer};
use nbar_app::render::readback::{encode_png, render_offscreen};
use nbar_app::render::scene::{ContourOptions, Labels};
use nbar_app::render::{FrameOptions, Theme, frame};
use nbar_solver::Mechanism;
use nbar_solver::contour::{ColourMap, Quantity, Range};

const THRESHOLD: u8 = 16;
const MAX_DIFFERING: f64 = 0.005;

fn example(name: &str) -> Mechanism {
    let path = format!("{}/../../assets/examples/{name}", env!("CARGO_MANIFEST_DIR"));
    Mechanism::from_json(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

fn contour(quantity: Quantity, gradient: bool) -> Option<ContourOptions> {
    Some(ContourOptions {
        quantity,
        gradient,
        map: ColourMap::Paper,
        range: Range::Auto,
    })
}

fn decode(bytes: &[u8]) -> (Vec<u8>, [u32; 2]) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (buf, [info.width, info.height])
}

#[test]
fn render_snapshots() {
    let gpu = match Gpu::new() {
        Ok(g) => g,
        Err(e) => panic!("{e}"),
    };
    eprintln!("snapshots rendered on {}", gpu.describe());
    let mut renderer = Renderer::new(&gpu.device, &gpu.queue, OFFSCREEN_FORMAT);
    let size = [320, 240];
    let base = FrameOptions {
        size,
        ..Default::default()
    };
    let watt = example("watt2-sixbar.json");
    let l4 = watt.system().body("L4").unwrap();
    let jansen = example("jansen.json");
    let foot = jansen.system().joint_index("H").unwrap();
    let cases: Vec<(&str, Mechanism, FrameOptions)> = vec![
        ("four-bar", Mechanism::default_four_bar(), base.clone()),
        (
            "four-bar-configurations",
            Mechanism::default_four_bar(),
            FrameOptions {
                all_configurations: true,
                ..base.clone()
            },
        ),
        (
            "four-bar-dark",
            Mechanism::default_four_bar(),
            FrameOptions {
                theme: Theme::Dark,
                arrows: true,
                ..base.clone()
            },
        ),
        ("slider-crank", example("slider-crank.json"), base.clone()),
        (
            "jansen-foot-trace",
            example("jansen.json"),
            FrameOptions {
                traces: vec![foot],
                ..base.clone()
            },
        ),
        (
            "watt-omega",
            example("watt2-sixbar.json"),
            FrameOptions {
                contour: contour(Quantity::Omega, false),
                ..base.clone()
            },
        ),
        (
            "watt-alpha",
            example("watt2-sixbar.json"),
            FrameOptions {
                contour: contour(Quantity::Alpha, false),
                ..base.clone()
            },
        ),
        (
            "watt-v-gradient",
            example("watt2-sixbar.json"),
            FrameOptions {
                contour: contour(Quantity::Speed, true),
                ..base.clone()
            },
        ),
        (
            "watt-v-per-link",
            example("watt2-sixbar.json"),
            FrameOptions {
                contour: contour(Quantity::Speed, false),
                ..base.clone()
            },
        ),
        (
            "watt-a-per-link",
            example("watt2-sixbar.json"),
            FrameOptions {
                contour: contour(Quantity::Acceleration, false),
                ..base.clone()
            },
        ),
        (
            "four-bar-acceleration-arrows",
            Mechanism::default_four_bar(),
            FrameOptions {
                acceleration_arrows: true,
                arrows: true,
                ..base.clone()
            },
        ),
        (
            "watt-a-gradient",
            example("watt2-sixbar.json"),
            FrameOptions {
                contour: contour(Quantity::Acceleration, true),
                ..base.clone()
            },
        ),
        (
            "four-bar-centres",
            Mechanism::default_four_bar(),
            FrameOptions {
                step: Some(50),
                centres: Some(secondary(&Mechanism::default_four_bar())),
                centrodes: true,
                ..base.clone()
            },
        ),
        (
            "jansen-centres",
            example("jansen.json"),
            FrameOptions {
                size: [480, 360],
                step: Some(30),
                centres: Some(jansen_pairs()),
                centrodes: true,
                ..base.clone()
            },
        ),
        // Open chains: the virtual vector dashed, the workspace's rings; the arm drawing a line in
        // both elbows (the other one a ghost) with the end's straight path.
        (
            "arm-2r",
            example("arm-2r.json"),
            FrameOptions {
                step: Some(40),
                ..base.clone()
            },
        ),
        (
            "arm-2r-line",
            example("arm-2r-line.json"),
            FrameOptions {
                step: Some(100),
                all_configurations: true,
                traces: vec![example("arm-2r-line.json").system().joint_index("E").unwrap()],
                labels: Labels {
                    links: true,
                    ..Labels::default()
                },
                ..base.clone()
            },
        ),
        // Each pin's force (bearing loads at the ground pivots) on the weight-lifting four-bar.
        (
            "four-bar-weight-forces",
            example("fourbar-weight.json"),
            FrameOptions {
                step: Some(30),
                forces: true,
                ..base.clone()
            },
        ),
        // Jansen's leg under gravity coloured by each link's largest pin force (the whole run's range).
        (
            "jansen-gravity-force-contour",
            example("jansen-gravity.json"),
            FrameOptions {
                step: Some(40),
                contour: Some(ContourOptions {
                    quantity: Quantity::Force,
                    gradient: true,
                    map: nbar_solver::contour::ColourMap::Paper,
                    range: nbar_solver::contour::Range::Auto,
                }),
                ..base.clone()
            },
        ),
        (
            "watt-inverted-on-L4",
            watt,
            FrameOptions {
                ground: Some(l4),
                ..base.clone()
            },
        ),
    ];
    // As egui_kittest reads it: `1`/`true`/`yes`/`on` rewrites the failing goldens, `force` all.
    let mode = std::env::var("UPDATE_SNAPSHOTS").unwrap_or_default();
    let force = mode == "force";
    let update = force || matches!(mode.as_str(), "1" | "true" | "yes" | "on");
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots");
    let mut failures = Vec::new();
    for (name, m, options) in &cases {
        let (scene, camera) = frame(m, options).unwrap();
        let pixels = render_offscreen(&gpu, &mut renderer, &scene, &camera).unwrap();
        // Deterministic: a second render gives the same bytes.
        assert_eq!(
            pixels,
            render_offscreen(&gpu, &mut renderer, &scene, &camera).unwrap(),
            "{name}: not deterministic"
        );
        let png = encode_png(&pixels, camera.size).unwrap();
        let golden = dir.join(format!("{name}.png"));
        if force {
            std::fs::write(&golden, &png).unwrap();
            continue;
        }
        let Ok(expected) = std::fs::read(&golden) else {
            if update {
                std::fs::write(&golden, &png).unwrap();
                continue;
            }
            failures.push(format!(
                "{name}: no golden {} (run with UPDATE_SNAPSHOTS=1 to create it)",
                golden.display()
            ));
            std::fs::write(dir.join(format!("{name}.new.png")), &png).unwrap();
            continue;
        };
        let (want, want_size) = decode(&expected);
        if want_size != camera.size {
            if update {
                std::fs::write(&golden, &png).unwrap();
                continue;
            }
            failures.push(format!(
                "{name}: golden is {want_size:?}, rendered {:?}",
                camera.size
            ));
            continue;
        }
        let mut diff = vec![0u8; pixels.len()];
        let mut differing = 0usize;
        for (k, (a, b)) in pixels.chunks(4).zip(want.chunks(4)).enumerate() {
            if a.iter().zip(b).any(|(x, y)| x.abs_diff(*y) > THRESHOLD) {
                differing += 1;
                diff[4 * k..4 * k + 4].copy_from_slice(&[255, 0, 255, 255]);
            } else {
                diff[4 * k..4 * k + 4].copy_from_slice(&[
                    a[0] / 3 + 170,
                    a[1] / 3 + 170,
                    a[2] / 3 + 170,
                    255,
                ]);
            }
        }
        let total = pixels.len() / 4;
        if differing as f64 > MAX_DIFFERING * total as f64 {
            if update {
                std::fs::write(&golden, &png).unwrap();
                continue;
            }
            std::fs::write(dir.join(format!("{name}.new.png")), &png).unwrap();
            std::fs::write(
                dir.join(format!("{name}.diff.png")),
                encode_png(&diff, camera.size).unwrap(),
            )
            .unwrap();
            failures.push(format!(
                "{name}: {differing} of {total} pixels differ by more than {THRESHOLD} (see {name}.new.png and {name}.diff.png; UPDATE_SNAPSHOTS=1 cargo test -p nbar-app --test render_snapshots to accept)"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Jansen's leg: the crank's and the foot link's centres with the ground.
fn jansen_pairs() -> Vec<usize> {
    let m = example("jansen.json");
    let c = nbar_solver::Centres::new(m.system());
    c.parse_pairs("ground:j,ground:ghi").unwrap()
}

/// The pairs that are not pins or slides.
fn secondary(m: &Mechanism) -> Vec<usize> {
    let c = nbar_solver::Centres::new(m.system());
    nbar_app::render::centres::chosen_pairs(&c, None).unwrap()
}

/// Each secondary centre of the four-bar and of Watt II is marked where it is: the pixel at
/// its computed place has the centres' colour (the mark's dot, over the links; where no other label
/// covers it), and it is labelled with its pair; the centrodes pass through it.
#[test]
fn instant_centres_are_marked_where_they_are() {
    let gpu = Gpu::new().unwrap();
    let mut renderer = Renderer::new(&gpu.device, &gpu.queue, OFFSCREEN_FORMAT);
    for (name, step) in [
        ("fourbar-crank-rocker.json", 40),
        ("fourbar-crank-rocker.json", 120),
        ("watt2-sixbar.json", 40),
    ] {
        let m = example(name);
        let options = FrameOptions {
            size: [640, 480],
            step: Some(step),
            centres: Some(secondary(&m)),
            centrodes: true,
            ..Default::default()
        };
        let (scene, camera) = frame(&m, &options).unwrap();
        assert!(!scene.centres.is_empty() && !scene.centrodes.is_empty(), "{name}");
        let pixels = render_offscreen(&gpu, &mut renderer, &scene, &camera).unwrap();
        let want = scene.theme.centre().map(|c| (c * 255.0).round() as i32);
        let labels = nbar_app::render::labels::labels(&scene, &camera);
        let mut checked = 0;
        for c in &scene.centres {
            let s = camera.to_screen(c.at);
            let under_text = labels.iter().filter(|l| l.text != c.label).any(|l| {
                let w = nbar_app::render::labels::text_width(&l.text, f64::from(l.size));
                let (lo, hi) = (l.at, l.at + glam::DVec2::new(w, 1.2 * f64::from(l.size)));
                s.x >= lo.x - 3.0 && s.x <= hi.x + 3.0 && s.y >= lo.y - 3.0 && s.y <= hi.y + 3.0
            });
            if under_text || !(0.0..640.0).contains(&s.x) || !(0.0..480.0).contains(&s.y) {
                continue;
            }
            let k = 4 * (s.y.round() as usize * 640 + s.x.round() as usize);
            let off = (0..3)
                .map(|i| (pixels[k + i] as i32 - want[i]).abs())
                .max()
                .unwrap();
            assert!(off <= 40, "{name}: {} at {s}: {:?}", c.label, &pixels[k..k + 3]);
            checked += 1;
            assert!(
                labels.iter().any(|l| l.text == c.label),
                "{name}: {} labelled",
                c.label
            );
            let on_centrode = scene
                .centrodes
                .iter()
                .flat_map(|l| &l.points)
                .any(|p| (*p - c.at).length() < 1e-6 * scene.unit);
            assert!(on_centrode, "{name}: a centrode passes through {}", c.label);
        }
        assert!(checked >= 1, "{name}: no centre clear of the labels to check");
    }
}

/// A traced path is drawn over the bodies: where Stephenson III's trace of C crosses a plate (away
/// from every pin), the pixel has the trace's colour, not the plate's or a bar's.
#[test]
fn traces_are_drawn_over_plates() {
    use nbar_app::ui::view::inside_polygon;
    let gpu = Gpu::new().unwrap();
    let mut renderer = Renderer::new(&gpu.device, &gpu.queue, OFFSCREEN_FORMAT);
    let m = example("stephenson3-sixbar.json");
    let c = m.system().joint_index("C").unwrap();
    let options = FrameOptions {
        size: [640, 480],
        traces: vec![c],
        ..Default::default()
    };
    let (scene, camera) = frame(&m, &options).unwrap();
    let pixels = render_offscreen(&gpu, &mut renderer, &scene, &camera).unwrap();
    let colour = scene.traces[0].colour;
    // Only the pins are drawn over the traces (bars and plates are under them).
    let clear = |p: glam::DVec2| scene.pins.iter().all(|q| (q.at - p).length() > 3.0 * q.radius);
    let mut checked = 0;
    for p in &scene.traces[0].points {
        let in_plate = scene.plates.iter().any(|pl| inside_polygon(*p, &pl.corners));
        if !in_plate || !clear(*p) {
            continue;
        }
        let s = camera.to_screen(*p);
        let (x, y) = (s.x.round() as usize, s.y.round() as usize);
        let k = 4 * (y * 640 + x);
        let px = [pixels[k], pixels[k + 1], pixels[k + 2]];
        let want = colour.map(|c| (c * 255.0).round() as i32);
        let off = (0..3).map(|i| (px[i] as i32 - want[i]).abs()).max().unwrap();
        assert!(
            off <= 40,
            "trace point {p} at pixel ({x}, {y}): {px:?}, want the trace's {want:?}"
        );
        checked += 1;
    }
    assert!(
        checked >= 5,
        "only {checked} trace points inside a plate to check"
    );
}

/// A contour gradient maps the value along each bar: at fractions along the bar's centre line the
/// pixel is the map's colour of the interpolated value (not a mix of the two end colours, which
/// leaves the map: red to blue through purple), for both maps, on every bar whose ends differ.
#[test]
fn gradients_map_the_value_along_each_bar() {
    let gpu = Gpu::new().unwrap();
    let mut renderer = Renderer::new(&gpu.device, &gpu.queue, OFFSCREEN_FORMAT);
    let m = example("watt2-sixbar.json");
    for map in [ColourMap::Paper, ColourMap::Turbo] {
        let options = FrameOptions {
            size: [640, 480],
            contour: Some(ContourOptions {
                quantity: Quantity::Acceleration,
                gradient: true,
                map,
                range: Range::Auto,
            }),
            ..Default::default()
        };
        let (scene, camera) = frame(&m, &options).unwrap();
        let pixels = render_offscreen(&gpu, &mut renderer, &scene, &camera).unwrap();
        let mut checked = 0;
        for b in &scene.bars {
            let Some(([t0, t1], _)) = b.ramp else { continue };
            if (t1 - t0).abs() < 0.2 {
                continue;
            }
            // Away from the rounded ends and the pins on them.
            for s in [0.3, 0.5, 0.7] {
                let p = camera.to_screen(b.a + (b.b - b.a) * s);
                let (x, y) = (p.x.round() as usize, p.y.round() as usize);
                let k = 4 * (y * 640 + x);
                let got = [pixels[k], pixels[k + 1], pixels[k + 2]];
                let want = map.rgb8(t0 + s * (t1 - t0));
                let off = (0..3)
                    .map(|i| (got[i] as i32 - want[i] as i32).abs())
                    .max()
                    .unwrap();
                assert!(
                    off <= 24,
                    "{map:?}: at {s} along a bar {got:?}, the map gives {want:?}"
                );
                checked += 1;
            }
        }
        assert!(checked >= 6, "{map:?}: only {checked} points checked");
    }
}
