//! End-to-end tests of the `nbar` binary.
#![allow(clippy::unwrap_used)]

use crate::common;

// The generated chain of dyads, shared with the solver's tests (the tie chain unused here).
#[allow(dead_code)]
#[path = "../../crates/solver/tests/all/common/chains.rs"]
mod chains;

use common::{nbar, text};

#[test]
fn check_every_example() {
    let mut seen = 0;
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/assets/examples")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "json") {
            let o = nbar(&["check", path.to_str().unwrap()]);
            let (out, err) = text(&o);
            assert!(o.status.success(), "{}: {err}", path.display());
            for section in [
                "loops:",
                "mobility:",
                "solve plan:",
                "configurations at the start:",
                "vectors at t = 0",
                "loop-closure residuals",
            ] {
                assert!(
                    out.contains(section),
                    "{}: no {section:?} in\n{out}",
                    path.display()
                );
            }
            seen += 1;
        }
    }
    assert!(seen >= 8, "only {seen} examples");
}

#[test]
fn check_prints_the_default_four_bar_plan_and_values() {
    let o = nbar(&["check"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(out.contains("loop 1: +L2 +L3 −L4 −ground:O4 = 0"), "{out}");
    assert!(out.contains("mobility: 1"), "{out}");
    assert!(
        out.contains("Grübler–Kutzbach: 3(n − 1) − 2j₁ − j₂ = 3·3 − 2·4 − 0 = 1"),
        "{out}"
    );
    assert!(
        out.contains("1. loop 1: position case 4 (θ_p, θ_q), velocity case 4 (ω_p, ω_q), acceleration case 4 (α_p, α_q); unknowns θ(L3), θ(L4)"),
        "{out}"
    );
    // At θ₂ = 0: B = (0, √45), so θ₃ = atan2(√45, −2) = 106.6015495990° and ω₃ = ω₄ = −0.5 rad/s
    // (the velocity of A, (0, 2), is taken up by the two links equally at this pose).
    let vectors = out.split("vectors at t = 0").nth(1).unwrap();
    let l3 = vectors
        .lines()
        .find(|l| l.trim_start().starts_with("L3 "))
        .unwrap();
    assert!(
        l3.contains("106.6015495990") && l3.contains("-0.5000000000"),
        "{l3}"
    );
    let same_as_file = nbar(&["check", "assets/examples/fourbar-crank-rocker.json"]);
    let (file_out, _) = text(&same_as_file);
    assert_eq!(
        out.lines().skip(1).collect::<Vec<_>>(),
        file_out.lines().skip(1).collect::<Vec<_>>()
    );
}

#[test]
fn check_shows_a_block_of_loops_solved_together() {
    let o = nbar(&["check", "assets/examples/triad-tenbar.json"]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains("2. loops 1, 2 together: position block of loops (Newton–Raphson)"),
        "{out}"
    );
    assert!(
        out.contains("1. loop 3: position case 4") && out.contains("3. loop 4: position case 4"),
        "{out}"
    );
}

#[test]
fn check_of_an_unsolvable_mechanism_fails_with_the_reason() {
    let o = nbar(&["check", "tests/data/unsolvable.json"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        err.contains("unsolvable.json: configuration cannot be solved"),
        "{err}"
    );
    assert!(err.contains("loop 3 has 3 unknowns: θ(b), θ(c), θ(d)"), "{err}");
}

#[test]
fn check_of_a_missing_or_bad_file_fails_clearly() {
    let o = nbar(&["check", "no/such/file.json"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.contains("cannot read no/such/file.json"), "{err}");
    let dir = std::env::temp_dir().join(format!("nbar-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{\n \"joints\": [\n").unwrap();
    let o = nbar(&["check", bad.to_str().unwrap()]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1));
    assert!(err.contains("bad.json: line 3, column"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_flags_are_refused() {
    let o = nbar(&["check", "--frobnicate"]);
    assert!(!o.status.success());
    let o = nbar(&["launch"]);
    assert!(!o.status.success());
}

/// A chain of 17 dyads (2¹⁷ root choices, more than are enumerated) is checked, not refused: `check`
/// lists the first configurations and says how many there can be, as `simulate` runs it.
#[test]
fn check_lists_the_first_configurations_of_a_long_dyad_chain() {
    let mut sketch = chains::dyad_chain(17);
    sketch["name"] = "17 dyads".into();
    let path = std::env::temp_dir().join(format!("nbar-dyads-{}.json", std::process::id()));
    std::fs::write(&path, sketch.to_string()).unwrap();
    let p = path.to_str().unwrap();
    let o = nbar(&["check", p]);
    let (out, err) = text(&o);
    assert!(o.status.success(), "{err}");
    assert!(
        out.contains(
            "configurations at the start: up to 2^17 (17 two-root loops, too many to list); the first 8: ["
        ),
        "{out}"
    );
    let o = nbar(&["simulate", p, "--steps", "2"]);
    assert!(o.status.success(), "{}", text(&o).1);
    std::fs::remove_file(&path).unwrap();
}

/// Driver rates that doubles cannot follow are refused naming the driver and the cause: ω = 1e99
/// (accelerations ω²·size past 1e100); a subnormal ω makes the default time step infinite.
#[test]
fn driver_rates_beyond_doubles_are_refused_by_name() {
    let base: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/examples/fourbar-crank-rocker.json"
        ))
        .unwrap(),
    )
    .unwrap();
    for (omega, command, says) in [
        (
            1e99,
            "check",
            "driver `L2`: ω = 1e99 moves a mechanism of size 9.000e0 at 9.000e198",
        ),
        (1e99, "simulate", "give it a smaller rate"),
        (5e-324, "simulate", "driver L2 turns at ω = 5e-324 rad/s"),
    ] {
        let mut m = base.clone();
        m["drivers"] =
            serde_json::json!([{"kind": "angle", "link": "L2", "about": "O2", "omega": omega, "alpha": 0.0}]);
        let path = std::env::temp_dir().join(format!("nbar-rates-{}-{omega:e}.json", std::process::id()));
        std::fs::write(&path, m.to_string()).unwrap();
        let o = nbar(&[command, path.to_str().unwrap()]);
        let (_, err) = text(&o);
        assert_eq!(o.status.code(), Some(1), "{omega} {command}: {err}");
        assert!(err.contains(says), "{omega} {command}: {err}");
        assert!(err.starts_with(&format!("error: {}", path.display())), "{err}");
        std::fs::remove_file(&path).unwrap();
    }
}

/// `render --angle` on a mechanism driven by a length is refused with the unit (a length is not
/// degrees); `--step` draws it.
#[test]
fn render_angle_needs_an_angle_driver() {
    let mut m: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/assets/examples/slider-crank.json"
        ))
        .unwrap(),
    )
    .unwrap();
    m["drivers"] = serde_json::json!([{"kind": "length", "slider": "slider_B", "v": -0.5, "a": 0.0}]);
    let dir = std::env::temp_dir();
    let path = dir.join(format!("nbar-length-driven-{}.json", std::process::id()));
    let svg = dir.join(format!("nbar-length-driven-{}.svg", std::process::id()));
    std::fs::write(&path, m.to_string()).unwrap();
    let (p, s) = (path.to_str().unwrap(), svg.to_str().unwrap());
    let o = nbar(&["render", p, "--svg", s, "--angle", "500"]);
    let (_, err) = text(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--angle is in degrees, for an angle driver") && err.contains("slider_B is a length"),
        "{err}"
    );
    assert!(!svg.exists());
    let o = nbar(&["render", p, "--svg", s, "--step", "3"]);
    assert!(o.status.success(), "{}", text(&o).1);
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    std::fs::remove_file(&path).unwrap();
    std::fs::remove_file(&svg).unwrap();
}

/// `nbar check --tolerance`: every joint's band over one turn, widest first, as the solver's
/// bands give them at the widest step (recomputed here from the library over the same run), the
/// ground pivots' own ±t·√2 (worst case 2t: both coordinates); bad tolerances named.
#[test]
fn check_prints_each_joints_tolerance_band_over_the_run() {
    use nbar_solver::{Mechanism, Schedule, Simulation, SimulationOptions};
    let file = "assets/examples/fourbar-crank-rocker.json";
    let out = nbar(&["check", file, "--tolerance", "0.05"]);
    assert!(out.status.success(), "{}", text(&out).1);
    let stdout = String::from_utf8(out.stdout).unwrap();
    let table: Vec<&str> = (stdout.lines())
        .skip_while(|l| !l.starts_with("tolerance bands over the run"))
        .skip(2)
        .take_while(|l| !l.trim_start().starts_with("ranked"))
        .collect();
    assert_eq!(table.len(), 4, "{stdout}");
    let m = Mechanism::from_json(&std::fs::read_to_string(file).unwrap()).unwrap();
    let tols = m.uniform_tolerances(0.05, 0.05).unwrap();
    let dt = m.turn_dt();
    let options = SimulationOptions {
        schedule: Schedule::Time {
            dt,
            steps: m.turn_steps(dt),
        },
        ..SimulationOptions::default()
    };
    let mut sim = Simulation::new(&m, options).unwrap();
    let mut widest = vec![0.0f64; m.system().joints.len()];
    loop {
        let b = m.bands(sim.state(), &tols).unwrap();
        for (w, x) in widest.iter_mut().zip(&b.worst) {
            *w = w.max(*x);
        }
        if !sim.advance().unwrap() {
            break;
        }
    }
    let mut previous = f64::INFINITY;
    for line in table {
        let cells: Vec<&str> = line.split_whitespace().collect();
        let j = m.system().joint_index(cells[0]).unwrap();
        let printed: f64 = cells[1].parse().unwrap();
        assert!((printed - widest[j]).abs() <= 1e-9 * (1.0 + widest[j]), "{line}");
        assert!(printed <= previous, "widest first");
        previous = printed;
        if m.system().joints[j].ground {
            assert!((printed - 0.1).abs() <= 1e-12, "{line}");
        }
    }
    // The file's own tolerances, when --tolerance has no value.
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(file).unwrap()).unwrap();
    v["tolerances"] = serde_json::json!({ "holes": 0.05, "lengths": 0.05 });
    let own = std::env::temp_dir().join(format!("nbar-tol-{}.json", std::process::id()));
    std::fs::write(&own, v.to_string()).unwrap();
    let out = nbar(&["check", own.to_str().unwrap(), "--tolerance"]);
    std::fs::remove_file(&own).ok();
    assert!(out.status.success(), "{}", text(&out).1);
    let again = String::from_utf8(out.stdout).unwrap();
    assert!(
        again.contains("tolerance bands over the run (the file's tolerances;"),
        "{again}"
    );
    let rows = |s: &str| s.split("first order, widest first):").nth(1).unwrap().to_string();
    assert_eq!(rows(&again), rows(&stdout), "the same bands as --tolerance 0.05");
    let none = nbar(&["check", file, "--tolerance"]);
    assert!(
        !none.status.success() && text(&none).1.contains("the file gives no `tolerances`"),
        "{}",
        text(&none).1
    );
    let bad = nbar(&["check", file, "--tolerance=-0.1"]);
    assert!(
        !bad.status.success() && text(&bad).1.contains("is not a finite non-negative length"),
        "{}",
        text(&bad).1
    );
    let bad = nbar(&["check", file, "--tolerance", "0.01", "--length-tolerance", "50"]);
    assert!(
        text(&bad).1.contains("as large as the length itself"),
        "{}",
        text(&bad).1
    );
}

/// `nbar check --interference`: a drag link whose crank sweeps over the pin O4 reports the contact
/// where the closed form puts it (θ = 2π − asin(R/d) after a turn from π/2, R the bar's half-width
/// and the pin's radius, d = 1), and the least clearance −R; Jansen's leg keeps clear as drawn;
/// bad shapes are refused by name.
#[test]
fn check_reports_interference() {
    let dir = std::env::temp_dir().join(format!("nbar-interference-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let drag = std::path::Path::new("tests/data/drag-link-interference.json");
    let out = nbar(&["check", drag.to_str().unwrap(), "--interference"]);
    let (stdout, stderr) = text(&out);
    assert!(out.status.success(), "{stderr}");
    let line = stdout
        .lines()
        .find(|l| l.starts_with("  pin O4 – L2"))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(line.contains("least clearance -0.1500000000"), "{line}");
    let contact = stdout
        .lines()
        .skip_while(|l| !l.starts_with("  pin O4 – L2"))
        .nth(1)
        .unwrap();
    let want = (std::f64::consts::TAU - 0.15f64.asin()).to_degrees();
    let got: f64 = contact
        .split("θ = ")
        .nth(1)
        .unwrap()
        .split('°')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((got - want).abs() < 1e-8, "{contact}: {want}° expected");
    let jansen = nbar(&["check", "assets/examples/jansen.json", "--interference"]);
    let (stdout, _) = text(&jansen);
    assert!(
        stdout.contains("34 pairs checked: 34 keep clear, 0 touch"),
        "{stdout}"
    );
    let bad = dir.join("bad.json");
    let mut v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(drag).unwrap()).unwrap();
    v["shapes"]["links"] = serde_json::json!({"L3": {"layer": 2.5}});
    std::fs::write(&bad, v.to_string()).unwrap();
    let out = nbar(&["check", bad.to_str().unwrap(), "--interference"]);
    let (_, stderr) = text(&out);
    assert!(
        !out.status.success() && stderr.contains("shapes.links.L3: layer: 2.5 is not a whole number"),
        "{stderr}"
    );
    drop(std::fs::remove_dir_all(&dir));
}

/// `nbar check --tolerance T --bands OUT`: every joint's band at every step, as CSV and as JSON.
/// The positions are `nbar simulate`'s over the same turn, bit for bit; each joint's widest worst
/// case is what the printed table says; the JSON holds the same numbers as the CSV.
#[test]
fn check_writes_every_joints_band_at_every_step() {
    let file = "assets/examples/fourbar-crank-rocker.json";
    let dir = std::env::temp_dir().join(format!("nbar-bands-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (csv, json, run) = (dir.join("b.csv"), dir.join("b.json"), dir.join("run.csv"));
    let out = nbar(&[
        "check",
        file,
        "--tolerance",
        "0.05",
        "--bands",
        csv.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out).1);
    let printed = String::from_utf8(out.stdout).unwrap();
    let out = nbar(&[
        "check",
        file,
        "--tolerance",
        "0.05",
        "--bands",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out).1);
    let sim = nbar(&["simulate", file, "--csv", run.to_str().unwrap()]);
    assert!(sim.status.success(), "{}", text(&sim).1);
    let read = |p: &std::path::Path| {
        let body = std::fs::read_to_string(p).unwrap();
        let mut lines = body.lines();
        let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
        let rows: Vec<Vec<f64>> = lines
            .map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect())
            .collect();
        (header, rows)
    };
    let (bh, bands) = read(&csv);
    let (rh, rows) = read(&run);
    assert_eq!(bands.len(), rows.len());
    let col = |h: &[String], name: &str| {
        h.iter()
            .position(|x| x == name)
            .unwrap_or_else(|| panic!("no {name}"))
    };
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for (j, joint) in ["O2", "O4", "A", "B"].iter().enumerate() {
        assert_eq!(doc["joints"][j], *joint);
        for axis in ["x", "y"] {
            let (a, b) = (
                col(&bh, &format!("{joint}.{axis}")),
                col(&rh, &format!("{joint}.{axis}")),
            );
            assert!(
                bands.iter().zip(&rows).all(|(x, y)| x[a] == y[b]),
                "{joint}.{axis}"
            );
        }
        let w = col(&bh, &format!("{joint}.worst"));
        let widest = bands.iter().map(|r| r[w]).fold(0.0, f64::max);
        let line = (printed.lines())
            .skip_while(|l| !l.starts_with("tolerance bands over the run"))
            .find(|l| l.trim_start().starts_with(&format!("{joint} ")))
            .unwrap();
        let shown: f64 = line.split_whitespace().nth(1).unwrap().parse().unwrap();
        assert!((shown - widest).abs() <= 1e-9 * (1.0 + widest), "{line}");
        for (k, r) in bands.iter().enumerate() {
            assert_eq!(doc["steps"][k]["worst"][j].as_f64().unwrap(), r[w]);
            assert_eq!(doc["steps"][k]["rss"][j].as_f64().unwrap(), r[w + 1]);
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
    // --bands needs --tolerance.
    assert!(!nbar(&["check", file, "--bands", "x.csv"]).status.success());
}

/// `nbar check --tolerance` ranks each moving joint's dimensions at its widest step: the first is
/// the table's "most sensitive to", the shares fall, and each is tₖ|∂p/∂xₖ| over the worst case,
/// the sensitivities found here from the library at that step.
#[test]
fn check_ranks_the_dimensions_of_each_band() {
    use nbar_solver::{Mechanism, Simulation, SimulationOptions};
    let file = "assets/examples/watt2-sixbar.json";
    let out = nbar(&["check", file, "--tolerance", "0.05", "--length-tolerance", "0.02"]);
    assert!(out.status.success(), "{}", text(&out).1);
    let stdout = String::from_utf8(out.stdout).unwrap();
    let table: Vec<&str> = (stdout.lines())
        .skip_while(|l| !l.starts_with("tolerance bands over the run"))
        .skip(2)
        .take_while(|l| !l.trim_start().starts_with("ranked"))
        .collect();
    let ranked: Vec<&str> = (stdout.lines())
        .skip_while(|l| !l.trim_start().starts_with("ranked at each joint"))
        .skip(1)
        .collect();
    let m = Mechanism::from_json(&std::fs::read_to_string(file).unwrap()).unwrap();
    let tols = m.uniform_tolerances(0.05, 0.02).unwrap();
    let dims: Vec<_> = tols.iter().map(|t| t.dimension).collect();
    let mut sim = Simulation::new(&m, SimulationOptions::turn(&m, None)).unwrap();
    let mut states = vec![sim.state().clone()];
    while sim.advance().unwrap() {
        states.push(sim.state().clone());
    }
    let moving = m.system().joints.iter().filter(|j| !j.ground).count();
    assert_eq!(ranked.len(), moving, "{stdout}");
    for line in ranked {
        let (joint, list) = line.trim().split_once(": ").unwrap();
        let row: Vec<&str> = table
            .iter()
            .find(|l| l.split_whitespace().next() == Some(joint))
            .unwrap()
            .split_whitespace()
            .collect();
        let (worst, step): (f64, usize) = (row[1].parse().unwrap(), row[3].parse().unwrap());
        let j = m.system().joint_index(joint).unwrap();
        let sens = m.sensitivities(&states[step], &dims).unwrap();
        let mut previous = f64::INFINITY;
        for (n, entry) in list.trim_end_matches(", …").split(", ").enumerate() {
            let (name, share) = entry
                .rsplit_once(' ')
                .map(|(a, _)| a.rsplit_once(' ').unwrap())
                .unwrap();
            let share: f64 = share.parse().unwrap();
            if n == 0 {
                assert_eq!(name, row[5], "{line}");
            }
            assert!(share <= previous + 1e-9, "{line}");
            previous = share;
            let k = (0..tols.len())
                .find(|&k| m.dimension_name(dims[k]) == name)
                .unwrap();
            let want = 100.0 * tols[k].plus_minus * sens[k].joints[j].length() / worst;
            assert!(
                (share - want).abs() <= 0.051 + 1e-6 * want,
                "{line}: {name} {want}"
            );
        }
    }
}
