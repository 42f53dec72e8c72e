//! `nbar render --svg`: the scene of a mechanism as a vector drawing, checked for its content, its
//! colours (the contour values through the colour map), its framing and its determinism.
#![allow(clippy::unwrap_used)]

mod common;

use common::nbar;

use nbar_app::render::{SceneOptions, build_scene, fit_camera};
use nbar_solver::Mechanism;

fn render(tag: &str, args: &[&str]) -> String {
    let out = std::env::temp_dir().join(format!("nbar-render-{tag}-{}.svg", std::process::id()));
    let mut all = vec!["render"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--svg", out.to_str().unwrap()]);
    let o = nbar(&all);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    std::fs::remove_file(&out).unwrap();
    text
}

fn count(text: &str, needle: &str) -> usize {
    text.matches(needle).count()
}

#[test]
fn the_default_four_bar_is_drawn_whole() {
    let svg = render("four-bar", &["assets/examples/fourbar-crank-rocker.json"]);
    assert!(svg.starts_with("<svg ") && svg.trim_end().ends_with("</svg>"));
    // Three links, each an outline and a fill; four pins; two ground symbols with five hatch lines.
    assert_eq!(count(&svg, r#"stroke-linecap="round"/>"#), 6, "{svg}");
    assert_eq!(count(&svg, "<circle "), 4);
    assert_eq!(count(&svg, " Z\" fill="), 2);
    assert_eq!(
        count(&svg, "<path d=\"M"),
        3,
        "two ground symbols and the driver mark"
    );
}

#[test]
fn rendering_is_deterministic() {
    let args = [
        "assets/examples/jansen.json",
        "--trace",
        "H",
        "--contour",
        "v",
        "--gradient",
    ];
    assert_eq!(render("det-1", &args), render("det-2", &args));
}

#[test]
fn contour_colours_follow_the_paper_scale() {
    // At θ₂ = 0: ω = 1 for the crank (the highest: red), −0.5 for coupler and rocker (the lowest:
    // blue), 0 for the ground; the colour bar reads −0.5000 to 1.000 rad/s.
    let svg = render(
        "contour",
        &["assets/examples/fourbar-crank-rocker.json", "--contour", "omega"],
    );
    assert_eq!(count(&svg, r##"stroke="#ff0000" stroke-width"##), 1, "{svg}");
    assert_eq!(count(&svg, r##"stroke="#0000ff" stroke-width"##), 2, "{svg}");
    assert!(
        svg.contains("ω (rad/s)") && svg.contains(">1.000<") && svg.contains(">-0.5000<"),
        "{svg}"
    );
    let turbo = render(
        "turbo",
        &[
            "assets/examples/fourbar-crank-rocker.json",
            "--contour",
            "omega",
            "--map",
            "turbo",
        ],
    );
    assert_ne!(svg, turbo);
}

#[test]
fn gradients_traces_ghosts_and_arrows() {
    let svg = render(
        "extras",
        &[
            "assets/examples/fourbar-crank-rocker.json",
            "--contour",
            "v",
            "--gradient",
            "--trace",
            "B",
            "--all-configurations",
            "--arrows",
            "--theme",
            "dark",
        ],
    );
    assert_eq!(
        count(&svg, "<linearGradient id=\"g"),
        3,
        "every link has its gradient"
    );
    let trace = svg
        .split("<polyline points=\"")
        .nth(1)
        .unwrap()
        .split('"')
        .next()
        .unwrap();
    assert_eq!(trace.split(' ').count(), 361, "one turn in 360 steps");
    assert_eq!(
        count(&svg, r#"opacity="0.180""#),
        3,
        "the crossed configuration as a ghost"
    );
    assert!(count(&svg, "<path d=\"M") >= 3 + 2, "arrows at the moving joints");
    assert!(svg.contains(r##"fill="#171a1f""##), "dark background");
}

#[test]
fn the_camera_holds_the_whole_turn() {
    let m = Mechanism::from_json(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/examples/jansen.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let states = {
        let mut s = m.initial_state().unwrap();
        (0..360)
            .map(|k| {
                m.plan
                    .solve(
                        &m.input_at(k as f64 * std::f64::consts::TAU / 360.0),
                        nbar_solver::Branching::Nearest,
                        &mut s,
                    )
                    .unwrap();
                s.clone()
            })
            .collect::<Vec<_>>()
    };
    let scenes: Vec<_> = states
        .iter()
        .map(|s| build_scene(&m, s, &[], &SceneOptions::default()))
        .collect();
    let (mut lo, mut hi) = scenes[0].bounds();
    for sc in &scenes {
        let (a, b) = sc.bounds();
        lo = lo.min(a);
        hi = hi.max(b);
    }
    let cam = fit_camera((lo, hi), [400, 300], 0.05, 0.0);
    for sc in &scenes {
        for p in &sc.pins {
            let q = cam.to_screen(p.at);
            assert!(q.x >= 20.0 && q.x <= 380.0 && q.y >= 15.0 && q.y <= 285.0, "{q}");
        }
    }
    // y is up in the world and down in the image; scales are equal.
    let a = cam.to_screen(glam::DVec2::new(0.0, 0.0));
    let b = cam.to_screen(glam::DVec2::new(1.0, 1.0));
    assert!((b.x - a.x - cam.scale).abs() < 1e-9 && (a.y - b.y - cam.scale).abs() < 1e-9);
}

#[test]
fn bad_render_flags() {
    for (args, needle) in [
        (
            vec![
                "render",
                "assets/examples/jansen.json",
                "--svg",
                "/tmp/x.svg",
                "--size",
                "10x10",
            ],
            "outside 16 to 16384",
        ),
        (
            vec![
                "render",
                "assets/examples/jansen.json",
                "--svg",
                "/tmp/x.svg",
                "--size",
                "big",
            ],
            "--size wants WxH",
        ),
        (
            vec![
                "render",
                "assets/examples/jansen.json",
                "--svg",
                "/tmp/x.svg",
                "--trace",
                "Z",
            ],
            "the joints are O, B, A",
        ),
        (
            vec![
                "render",
                "assets/examples/jansen.json",
                "--svg",
                "/tmp/x.svg",
                "--ground",
                "zz",
            ],
            "no such link",
        ),
        (
            vec![
                "render",
                "assets/examples/jansen.json",
                "--svg",
                "/tmp/x.svg",
                "--step",
                "999",
            ],
            "steps 0 to 360",
        ),
    ] {
        let o = nbar(&args);
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn png_rendering_is_byte_identical_across_runs() {
    let out = |tag: &str| {
        let p = std::env::temp_dir().join(format!("nbar-png-{tag}-{}.png", std::process::id()));
        let o = nbar(&[
            "render",
            "assets/examples/jansen.json",
            "--png",
            p.to_str().unwrap(),
            "--trace",
            "H",
            "--contour",
            "a",
            "--gradient",
            "--size",
            "200x160",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(err.contains("rendering on "), "the adapter is reported: {err}");
        let bytes = std::fs::read(&p).unwrap();
        std::fs::remove_file(&p).unwrap();
        bytes
    };
    let (a, b) = (out("1"), out("2"));
    assert!(a.starts_with(b"\x89PNG"));
    assert_eq!(a, b);
}
