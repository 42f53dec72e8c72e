//! `nbar render --svg`: the scene of a mechanism as a vector drawing, checked for its content, its
//! colours (the contour values through the colour map), its framing and its determinism.
#![allow(clippy::unwrap_used)]

use crate::common;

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
    // Three links, each an outline and a fill, and the driver's arc; four pins; two ground symbols
    // with five hatch lines, and the driver's arrowhead.
    assert_eq!(count(&svg, r#"stroke-linecap="round"/>"#), 7, "{svg}");
    assert_eq!(count(&svg, "<circle "), 4);
    assert_eq!(count(&svg, " Z\" fill="), 3);
    assert_eq!(
        count(&svg, "<path d=\"M"),
        3,
        "two ground symbols and the driver's arrowhead"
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
                m.plan()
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

/// A picture as good as a textbook figure: every joint named beside its pin over a halo, link names
/// and lengths on request, text that grows with the picture, and a colour bar with round-number
/// ticks between its ends.
#[test]
fn figures_name_joints_dimension_links_and_tick_the_colour_bar() {
    let joints = ["O2", "O4", "A", "B"];
    let svg = render(
        "figure",
        &[
            "assets/examples/fourbar-crank-rocker.json",
            "--link-labels",
            "--dimensions",
            "--scale-bar",
            "--contour",
            "omega",
        ],
    );
    // The scale bar: 0 and a round length at its ends; at 800 pixels across the four-bar's 9-unit
    // span the quarter-width bar is 2 units (of 1, 2, 5 × 10ⁿ, the largest not over a quarter).
    assert!(
        svg.contains(">0</text>") && svg.contains(">2</text>"),
        "the scale bar's ends"
    );
    for j in joints {
        assert!(
            svg.contains(&format!(r#"paint-order="stroke">{j}</text>"#)),
            "{j} named over a halo"
        );
    }
    // The lengths of the sketch: |O2A| = 2, |AB| = 7, |O4B| = 9.
    for l in ["L2 = 2.000", "L3 = 7.000", "L4 = 9.000"] {
        assert!(svg.contains(&format!(">{l}</text>")), "{l}");
    }
    // ω runs from −0.5 to 1 rad/s over the turn: ticks every 0.2 between the ends.
    for t in ["-0.4", "-0.2", "0.0", "0.2", "0.4", "0.6", "0.8"] {
        assert!(svg.contains(&format!(">{t}</text>")), "tick {t}");
    }
    assert!(
        svg.contains(">1.000</text>") && svg.contains(">-0.5000</text>"),
        "the ends"
    );
    let plain = render(
        "figure-plain",
        &["assets/examples/fourbar-crank-rocker.json", "--no-joint-labels"],
    );
    assert_eq!(
        count(&plain, "<text"),
        0,
        "no joint names asked for, no contour: no text"
    );
    // Text grows with the picture: 13 px names at 800×600, twice that at 1600×1600.
    let big = render(
        "figure-big",
        &["assets/examples/fourbar-crank-rocker.json", "--size", "1600x1600"],
    );
    assert!(svg.contains(r#"font-size="13.00""#));
    assert!(big.contains(r#"font-size="26.00""#));
}

/// A joint's name lies beside its pin, clear of it, and whole inside the picture, for every example.
#[test]
fn joint_names_clear_their_pins() {
    use nbar_app::render::{FrameOptions, frame, labels::labels, labels::text_width};
    for file in [
        "fourbar-crank-rocker",
        "jansen",
        "stephenson3-sixbar",
        "slider-crank",
        "quick-return",
    ] {
        let m =
            Mechanism::from_json(&std::fs::read_to_string(format!("assets/examples/{file}.json")).unwrap())
                .unwrap();
        let options = FrameOptions {
            size: [800, 600],
            ..Default::default()
        };
        let (scene, camera) = frame(&m, &options).unwrap();
        let texts = labels(&scene, &camera);
        for pin in &scene.pins {
            let l = texts.iter().find(|l| l.text == pin.label).unwrap();
            let c = camera.to_screen(pin.at);
            let r = pin.radius * camera.scale;
            let (w, h) = (text_width(&l.text, f64::from(l.size)), f64::from(l.size));
            // The nearest point of the label's box to the pin's centre is outside the pin.
            let near = c.clamp(l.at, l.at + glam::DVec2::new(w, h));
            assert!((near - c).length() > r, "{file}: {} over its pin", pin.label);
            assert!(
                l.at.x >= 0.0 && l.at.y >= 0.0 && l.at.x + w <= 800.0 && l.at.y + h <= 600.0,
                "{file}: {} off the picture",
                pin.label
            );
        }
    }
}

/// Jansen's leg has seven assemblies at its start: the picture ghosts the nearest two by default,
/// one or all on request.
#[test]
fn ghosts_are_the_nearest_two_unless_more_are_asked_for() {
    let m = Mechanism::from_json(&std::fs::read_to_string("assets/examples/jansen.json").unwrap()).unwrap();
    let others = m.configurations(&m.initial_input()).unwrap().len() - 1;
    assert!(others >= 3, "{others}");
    let per_ghost: usize = m
        .system()
        .bodies()
        .iter()
        .filter(|b| b.name != "ground")
        .map(|b| b.joints.len() - 1)
        .sum();
    let ghosts = |args: &[&str]| {
        let mut all = vec!["assets/examples/jansen.json"];
        all.extend_from_slice(args);
        count(&render("ghosts", &all), r#"opacity="0.180""#) / per_ghost
    };
    assert_eq!(ghosts(&["--all-configurations"]), 2);
    assert_eq!(ghosts(&["--ghosts", "1"]), 1);
    assert_eq!(ghosts(&["--ghosts", "all"]), others);
    assert_eq!(ghosts(&[]), 0);
}

/// Distinct glyphs: an extensible link is a hydraulic cylinder whose barrel keeps its length over the
/// run; a slider line's reference point is a cross, not a pivot; a block carried by a moving link
/// has its rail end where that link ends; two plates of one mechanism differ in shade.
#[test]
fn glyphs_say_what_each_part_is() {
    use nbar_app::render::{FrameOptions, frame};
    let scene_at = |file: &str, step: usize| {
        let m =
            Mechanism::from_json(&std::fs::read_to_string(format!("assets/examples/{file}.json")).unwrap())
                .unwrap();
        let options = FrameOptions {
            size: [640, 480],
            step: Some(step),
            ..Default::default()
        };
        frame(&m, &options).unwrap().0
    };
    // crank-cylinder: two binary links; the cylinder is a barrel and a rod of under half its width.
    let (s0, s1) = (scene_at("crank-cylinder", 0), scene_at("crank-cylinder", 90));
    assert_eq!(s0.bars.len(), 3, "the crank, the rod, the barrel");
    let (rod, barrel) = (&s0.bars[1], &s0.bars[2]);
    assert!(rod.radius < 0.5 * barrel.radius);
    let length = |b: &nbar_app::render::scene::Bar| (b.b - b.a).length();
    assert!(
        (length(barrel) - length(&s1.bars[2])).abs() < 1e-12,
        "the barrel keeps its length"
    );
    assert!(
        (length(rod) - length(&s1.bars[1])).abs() > 1e-3,
        "the rod slides out and in"
    );
    // slider-crank: P only carries the slider's line.
    let sc = scene_at("slider-crank", 0);
    let pin =
        |s: &nbar_app::render::Scene, name: &str| s.pins.iter().find(|p| p.label == name).unwrap().clone();
    assert!(pin(&sc, "P").point && !pin(&sc, "O2").point && pin(&sc, "O2").ground);
    // quick-return: the block A slides on the rocker O4–Q; its rail spans the rocker, no more.
    let qr = scene_at("quick-return", 0);
    let (o4, q) = (pin(&qr, "O4").at, pin(&qr, "Q").at);
    let on_rocker = qr
        .sliders
        .iter()
        .find(|s| (s.at - pin(&qr, "A").at).length() < 1e-9)
        .unwrap();
    let ends = [o4, q];
    for end in on_rocker.rail {
        let nearest = ends
            .iter()
            .map(|e| (end - *e).length())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest < 1e-9 * (q - o4).length() || (end - on_rocker.at).length() <= on_rocker.half.x + 1e-9,
            "{end:?}"
        );
    }
    // Jansen's two plates.
    let j = scene_at("jansen", 0);
    assert_eq!(j.plates.len(), 2);
    assert_ne!(j.plates[0].fill, j.plates[1].fill);
}

/// `--forces` draws each pin's force: one arrow per loaded pin, along the force the solver gives
/// there (the ground's share at a ground pivot), the largest a quarter of the mechanism's size; a
/// file without `dynamics` is refused.
#[test]
fn force_arrows_follow_the_pin_forces() {
    let m = Mechanism::from_json(&std::fs::read_to_string("assets/examples/fourbar-weight.json").unwrap())
        .unwrap();
    let plan = std::sync::Arc::new(m.force_plan(true).unwrap());
    let state = m.initial_state().unwrap();
    let options = SceneOptions {
        forces: nbar_app::render::scene::SolvedForces::solve(plan.clone(), m.system(), &state, 0.0),
        force_arrows: true,
        ..SceneOptions::default()
    };
    let scene = build_scene(&m, &state, &[], &options);
    let mut f = nbar_solver::forces::Forces::default();
    plan.solve(m.system(), &state, 0.0, &mut f).unwrap();
    let joint = |n: &str| m.system().joint_index(n).unwrap();
    let want = [("O2", "ground"), ("O4", "ground"), ("A", "L3"), ("B", "L4")];
    assert_eq!(scene.arrows.len(), want.len(), "{:?}", scene.arrows);
    let longest = scene
        .arrows
        .iter()
        .map(|a| (a.to - a.from).length())
        .fold(0.0, f64::max);
    assert!((longest - 0.25 * m.system().size()).abs() <= 1e-12 * longest);
    for (j, body) in want {
        let force = f
            .reactions
            .iter()
            .find(|r| r.joint == joint(j) && plan.body_name(r.body) == body)
            .unwrap()
            .force;
        let at = state.joints[joint(j)].p;
        let arrow = scene
            .arrows
            .iter()
            .find(|a| (a.from - at).length() < 1e-12)
            .unwrap();
        let d = arrow.to - arrow.from;
        assert!(
            d.perp_dot(force).abs() <= 1e-9 * d.length() * force.length() && d.dot(force) > 0.0,
            "{j}: {d} vs {force}"
        );
    }
    let o = nbar(&[
        "render",
        "assets/examples/fourbar-crank-rocker.json",
        "--forces",
        "--svg",
        "/dev/null",
    ]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("no `dynamics`"));
}

/// `--contour force` colours each link by its largest pin force with the colour bar in force
/// units; a file without dynamics, or an inversion (the forces are the real ground's), is refused
/// by name.
#[test]
fn the_force_contour_needs_dynamics_and_the_real_ground() {
    let svg = render(
        "force-contour",
        &[
            "assets/examples/jansen-gravity.json",
            "--contour",
            "force",
            "--step",
            "40",
        ],
    );
    assert!(svg.contains("|F| (force)"), "the colour bar names the quantity");
    for (file, extra, needle) in [
        ("assets/examples/jansen.json", None, "no `dynamics`"),
        (
            "assets/examples/jansen-gravity.json",
            Some("bde"),
            "without --ground",
        ),
    ] {
        let mut args = vec![
            "render",
            file,
            "--contour",
            "force",
            "--svg",
            "/tmp/nbar-force-contour.svg",
        ];
        if let Some(g) = extra {
            args.extend(["--ground", g]);
        }
        let o = nbar(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && err.contains(needle), "{err}");
    }
}

/// Regression (the driver arrow read the file's rate): after a run turns back at a limit, the
/// driver's arrow points the way the driver turns now. The triple rocker's input rocks between its
/// limits; every state of the run is drawn and each arrow's sense compared with the state's θ̇,
/// and both senses occur.
#[test]
fn the_driver_arrow_turns_back_with_the_driver() {
    use nbar_solver::{OnLimit, Schedule, Simulation, SimulationOptions};
    let m = Mechanism::from_json(&std::fs::read_to_string("assets/examples/triple-rocker.json").unwrap())
        .unwrap();
    let nbar_solver::DriverTarget::Angle(a) = m.system().drivers[0].target else {
        panic!("the triple rocker is driven by an angle");
    };
    let file_ccw = m.system().drivers[0].rate >= 0.0;
    let options = SimulationOptions {
        schedule: Schedule::Time {
            dt: m.turn_dt(),
            steps: 500,
        },
        on_limit: OnLimit::Reverse,
        ..SimulationOptions::default()
    };
    let mut sim = Simulation::new(&m, options).unwrap();
    let (mut with_file, mut against_file) = (0, 0);
    loop {
        let state = sim.state();
        let rate = state.angle_var(a).1;
        let scene = build_scene(&m, state, &[], &SceneOptions::default());
        assert_eq!(scene.drivers.len(), 1);
        if rate != 0.0 {
            assert_eq!(
                scene.drivers[0].ccw,
                rate > 0.0,
                "step {}: θ̇ = {rate}",
                sim.step()
            );
            if scene.drivers[0].ccw == file_ccw {
                with_file += 1;
            } else {
                against_file += 1;
            }
        }
        if !sim.advance().unwrap() {
            break;
        }
    }
    assert!(
        sim.events()
            .iter()
            .any(|e| matches!(e, nbar_solver::Event::Reversed { .. }))
    );
    assert!(
        with_file > 10 && against_file > 10,
        "{with_file} steps one way, {against_file} the other"
    );
}

/// `--tolerance` draws each traced joint's worst-case band around its path: the band follows the
/// trace point for point, its radius at each point is the solver's band at that step of the turn
/// (found here over the same 360 steps), the SVG draws one round-capped line per segment as wide
/// as the band there, and an inversion or a missing `--trace` is refused.
#[test]
fn tolerance_bands_are_drawn_around_the_traces() {
    use nbar_app::render::frame::{FrameOptions, frame};
    use nbar_solver::{OnLimit, Schedule, Simulation, SimulationOptions};
    let m = Mechanism::from_json(&std::fs::read_to_string("assets/examples/jansen.json").unwrap()).unwrap();
    let h = m.system().joint_index("H").unwrap();
    let tolerances = m.uniform_tolerances(0.05, 0.05).unwrap();
    let options = FrameOptions {
        size: [800, 600],
        traces: vec![h],
        tolerances: Some(tolerances.clone()),
        ..FrameOptions::default()
    };
    let (scene, camera) = frame(&m, &options).unwrap();
    assert_eq!(scene.bands.len(), 1);
    let band = &scene.bands[0];
    assert_eq!(band.points, scene.traces[0].points);
    let run = SimulationOptions {
        schedule: Schedule::Time {
            dt: m.turn_dt(),
            steps: 360,
        },
        on_limit: OnLimit::Stop,
        ..SimulationOptions::default()
    };
    let mut sim = Simulation::new(&m, run).unwrap();
    let mut k = 0;
    loop {
        assert_eq!(sim.state().joints[h].p, band.points[k], "step {k}");
        let want = m.bands(sim.state(), &tolerances).unwrap().worst[h];
        assert_eq!(band.radii[k], want, "step {k}");
        k += 1;
        if !sim.advance().unwrap() {
            break;
        }
    }
    assert_eq!(k, band.points.len());
    // Wider than the trace where the foot is most sensitive; never narrower than a hole's own error.
    assert!(band.radii.iter().all(|&r| r >= 0.05));
    let svg = nbar_app::render::svg::to_svg(&scene, &camera);
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let group = (doc.descendants())
        .find(|n| n.has_tag_name("g") && n.attribute("stroke-linecap") == Some("round"))
        .unwrap();
    let widths: Vec<f64> = (group.children())
        .filter(|n| n.has_tag_name("line"))
        .map(|l| l.attribute("stroke-width").unwrap().parse().unwrap())
        .collect();
    assert_eq!(widths.len(), band.points.len() - 1);
    for (w, (r0, r1)) in widths.iter().zip(band.radii.iter().zip(&band.radii[1..])) {
        let want = 2.0 * r0.max(*r1) * camera.scale;
        assert!((w - want).abs() <= 1e-3 * want.max(1.0), "{w} vs {want}");
    }
    // Refused: in an inversion, and without a trace.
    let inverted = common::nbar(&[
        "render",
        "assets/examples/jansen.json",
        "--trace",
        "H",
        "--tolerance",
        "0.05",
        "--ground",
        "j",
        "--svg",
        "/dev/null",
    ]);
    assert!(!inverted.status.success());
    assert!(String::from_utf8_lossy(&inverted.stderr).contains("own ground only"));
    let untraced = nbar(&[
        "render",
        "assets/examples/jansen.json",
        "--tolerance",
        "0.05",
        "--svg",
        "/dev/null",
    ]);
    assert!(!untraced.status.success());
}
