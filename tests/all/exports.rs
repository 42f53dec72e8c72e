//! `nbar render --gif/--apng`: animations of a run, decoded back and checked for their frame count,
//! delays, looping, size and for closing seamlessly over a turn; and their errors.
#![allow(clippy::unwrap_used)]

use crate::common;

use common::nbar;
use nbar_solver::Mechanism;

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("nbar-export-{}-{name}", std::process::id()))
}

/// The frames of one turn of `file`'s first driver at `fps`, as `nbar render` counts them.
fn frames_of_a_turn(file: &str, fps: f64) -> usize {
    let m = Mechanism::from_json(&std::fs::read_to_string(file).unwrap()).unwrap();
    (360.0 * m.turn_dt() * fps).round() as usize
}

/// How many pixels differ between two RGBA frames.
fn differing(a: &[u8], b: &[u8]) -> usize {
    a.chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| p != q)
        .count()
}

/// A decoded GIF: how it repeats, each frame's delay (cs) and RGBA pixels, its size.
type Decoded = (gif::Repeat, Vec<(u16, Vec<u8>)>, [u16; 2]);

fn decode_gif(bytes: &[u8]) -> Decoded {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut d = options.read_info(bytes).unwrap();
    let size = [d.width(), d.height()];
    let mut frames = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!(
            [f.width, f.height, f.left, f.top],
            [size[0], size[1], 0, 0],
            "every frame is whole"
        );
        frames.push((f.delay, f.buffer.to_vec()));
    }
    (d.repeat(), frames, size)
}

/// The first frame follows the last as smoothly as any frame follows the one before: the animation
/// loops without a jump.
fn assert_seamless(frames: &[Vec<u8>], half_turn: usize) {
    let steps: Vec<usize> = frames.windows(2).map(|w| differing(&w[0], &w[1])).collect();
    let largest = *steps.iter().max().unwrap();
    let wrap = differing(frames.last().unwrap(), &frames[0]);
    assert!(largest > 0, "the mechanism moves");
    assert!(
        wrap <= 2 * largest,
        "last → first changes {wrap} pixels; the largest step between frames changes {largest}"
    );
    assert!(
        differing(&frames[0], &frames[half_turn]) > 0,
        "half a turn on, the picture differs"
    );
}

#[test]
fn a_gif_of_jansens_leg_loops_over_one_turn() {
    let out = temp("jansen.gif");
    let o = nbar(&[
        "render",
        "assets/examples/jansen.json",
        "--gif",
        out.to_str().unwrap(),
        "--fps",
        "8",
        "--size",
        "240x180",
        "--trace",
        "H",
        "--contour",
        "v",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&out).unwrap();
    std::fs::remove_file(&out).unwrap();
    assert!(bytes.starts_with(b"GIF89a"));
    let (repeat, frames, size) = decode_gif(&bytes);
    assert_eq!(size, [240, 180]);
    assert_eq!(repeat, gif::Repeat::Infinite);
    let n = frames_of_a_turn("assets/examples/jansen.json", 8.0);
    assert!(n >= 10, "a turn has {n} frames");
    assert_eq!(frames.len(), n, "one turn at 8 frames a second");
    let m = Mechanism::from_json(&std::fs::read_to_string("assets/examples/jansen.json").unwrap()).unwrap();
    let delay = (360.0 * m.turn_dt() / n as f64 * 100.0).round() as u16;
    assert!(
        frames.iter().all(|(d, _)| *d == delay),
        "every frame shows {delay} cs"
    );
    let pixels: Vec<Vec<u8>> = frames.into_iter().map(|(_, p)| p).collect();
    assert_seamless(&pixels, n / 2);
}

#[test]
fn an_apng_is_lossless_and_loops_like_the_gif() {
    let (gif_out, png_out) = (temp("four-bar.gif"), temp("four-bar.png"));
    let o = nbar(&[
        "render",
        "assets/examples/fourbar-crank-rocker.json",
        "--gif",
        gif_out.to_str().unwrap(),
        "--apng",
        png_out.to_str().unwrap(),
        "--fps",
        "6",
        "--turns",
        "2",
        "--size",
        "160x120",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let n = 2 * frames_of_a_turn("assets/examples/fourbar-crank-rocker.json", 6.0);
    let (_, gif_frames, _) = decode_gif(&std::fs::read(&gif_out).unwrap());
    assert_eq!(gif_frames.len(), n, "two turns");
    let decoder = png::Decoder::new(std::io::Cursor::new(std::fs::read(&png_out).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let control = reader.info().animation_control.unwrap();
    assert_eq!(
        (control.num_frames as usize, control.num_plays),
        (n, 0),
        "n frames, looping forever"
    );
    let mut frames = Vec::new();
    for _ in 0..n {
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        reader.next_frame(&mut buf).unwrap();
        frames.push(buf);
    }
    assert!(
        reader.next_frame(&mut vec![0; 160 * 120 * 4]).is_err(),
        "no more frames than announced"
    );
    assert_seamless(&frames, n / 4);
    // The second turn repeats the first: a crank's run is periodic, and so is its picture (to a few
    // pixels of rounding at the edges).
    for k in 0..n / 2 {
        let d = differing(&frames[k], &frames[k + n / 2]);
        assert!(
            d < 160 * 120 / 100,
            "frame {k} and the one a turn later differ in {d} pixels"
        );
    }
    for p in [gif_out, png_out] {
        std::fs::remove_file(p).unwrap();
    }
}

#[test]
fn bad_animation_flags_are_refused_and_write_nothing() {
    let out = temp("bad.gif");
    let path = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--fps", "0"], "--fps must be a positive number"),
        (vec!["--fps", "nan"], "--fps must be a positive number"),
        (vec!["--turns=-1"], "--turns must be a positive number"),
        (vec!["--fps", "100000"], "frames; at most 3600"),
        (vec!["--apng", "/nonexistent-dir/x.png"], "/nonexistent-dir/x.png"),
    ] {
        let mut all = vec![
            "render",
            "assets/examples/fourbar-crank-rocker.json",
            "--gif",
            path,
            "--size",
            "64x48",
        ];
        all.extend(args.iter().copied());
        let o = nbar(&all);
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(
            !out.exists(),
            "{args:?}: nothing is written when one output fails"
        );
    }
}

/// The state one frame after an animation's last is its first again (a crank's turn closes), so the
/// loop has no jump: checked on the states the frames are drawn from, to 1e-9 of the mechanism's
/// size, for every example that turns a full turn.
#[test]
fn the_frame_after_the_last_is_the_first() {
    use nbar_app::render::{Film, FrameOptions};
    use nbar_solver::{OnLimit, Schedule, Simulation, SimulationOptions};
    for file in [
        "jansen",
        "fourbar-crank-rocker",
        "slider-crank",
        "quick-return",
        "watt2-sixbar",
    ] {
        let path = format!("assets/examples/{file}.json");
        let m = Mechanism::from_json(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let options = FrameOptions {
            size: [64, 48],
            ..Default::default()
        };
        let film = Film::new(&m, &options, 12.0, 1.0).unwrap();
        let n = film.len();
        let mut sim = Simulation::new(
            &m,
            SimulationOptions {
                schedule: Schedule::Time {
                    dt: film.delay(),
                    steps: n,
                },
                on_limit: OnLimit::Reverse,
                ..Default::default()
            },
        )
        .unwrap();
        let mut states = vec![sim.state().clone()];
        while sim.advance().unwrap() {
            states.push(sim.state().clone());
        }
        assert_eq!(states.len(), n + 1, "{file}");
        let size = m.system().size();
        for (k, s) in film.states().iter().enumerate() {
            for (a, b) in s.joints.iter().zip(&states[k].joints) {
                assert!(
                    (a.p - b.p).length() < 1e-12 * size,
                    "{file}: frame {k} is the run's step {k}"
                );
            }
        }
        for (a, b) in states[n].joints.iter().zip(&states[0].joints) {
            assert!(
                (a.p - b.p).length() < 1e-9 * size,
                "{file}: one frame past the last ({n}), the joints are back where they started"
            );
        }
    }
}

/// The DXF of the four-bar, read as group-code pairs: a well-formed R12 file (sections closed, EOF
/// last), each link a closed slot outline (two lines, two arcs), a hole at every joint, the ground
/// pivots marked, the trace a polyline of the run's points. (The test command reads the same files
/// with ezdxf, an independent DXF library: scripts/dxf-check/validate.py.)
#[test]
fn a_dxf_of_the_four_bar_has_every_link_hole_and_trace() {
    let out = temp("four-bar.dxf");
    let o = nbar(&[
        "render",
        "assets/examples/fourbar-crank-rocker.json",
        "--dxf",
        out.to_str().unwrap(),
        "--trace",
        "B",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    std::fs::remove_file(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len() % 2, 0, "group codes and values in pairs");
    let pairs: Vec<(u16, &str)> = lines
        .chunks(2)
        .map(|p| (p[0].trim().parse().unwrap(), p[1]))
        .collect();
    assert_eq!(pairs.last(), Some(&(0, "EOF")));
    assert_eq!(pairs.iter().filter(|p| **p == (0, "SECTION")).count(), 3);
    assert_eq!(pairs.iter().filter(|p| **p == (0, "ENDSEC")).count(), 3);
    // Entities as (kind, layer).
    let mut entities: Vec<(String, String)> = Vec::new();
    let start = pairs.iter().position(|p| *p == (2, "ENTITIES")).unwrap();
    for (i, (code, value)) in pairs.iter().enumerate().skip(start) {
        if *code == 0 && !["ENDSEC", "EOF"].contains(value) {
            let layer = pairs[i + 1..].iter().find(|p| p.0 == 8).unwrap().1;
            entities.push(((*value).to_string(), layer.to_string()));
        }
    }
    let count = |kind: &str, layer: &str| entities.iter().filter(|(k, l)| k == kind && l == layer).count();
    let m =
        Mechanism::from_json(&std::fs::read_to_string("assets/examples/fourbar-crank-rocker.json").unwrap())
            .unwrap();
    let moving = m.system().bodies().len() - 1;
    assert_eq!(count("LINE", "LINKS"), 2 * moving, "two sides a link");
    assert_eq!(count("ARC", "LINKS"), 2 * moving, "two ends a link");
    assert_eq!(count("CIRCLE", "HOLES"), m.system().joints.len());
    assert_eq!(count("CIRCLE", "GROUND"), 2, "O2 and O4");
    assert_eq!(count("POLYLINE", "TRACES"), 1);
    assert_eq!(count("TEXT", "LABELS"), m.system().joints.len());
    // The trace's vertices are the run's 361 positions of B.
    let trace = entities.iter().position(|e| e.0 == "POLYLINE").unwrap();
    let vertices = entities[trace + 1..]
        .iter()
        .take_while(|e| e.0 == "VERTEX")
        .count();
    assert_eq!(vertices, 361);
}
