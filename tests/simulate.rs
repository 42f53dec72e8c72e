//! End-to-end tests of `nbar simulate` and `nbar convert`: outputs read back and checked against
//! closed forms, limits, inversion, and errors.
#![allow(clippy::unwrap_used)]

mod common;

use common::nbar;

use std::path::{Path, PathBuf};
use std::process::Output;

use glam::DVec2;
use serde_json::Value;

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> TempDir {
        let d = std::env::temp_dir().join(format!("nbar-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        TempDir(d)
    }
    fn file(&self, name: &str) -> String {
        self.0.join(name).to_str().unwrap().to_string()
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A CSV table: header and rows of numbers.
struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn parse(text: &str) -> Table {
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(String::from)
            .collect::<Vec<_>>();
        let rows = lines
            .map(|l| {
                l.split(',')
                    .map(|x| x.parse::<f64>().unwrap_or_else(|_| panic!("not a number: {x}")))
                    .collect::<Vec<_>>()
            })
            .collect::<Vec<_>>();
        for r in &rows {
            assert_eq!(r.len(), header.len());
            assert!(r.iter().all(|x| x.is_finite()), "non-finite value in {r:?}");
        }
        Table { header, rows }
    }
    fn col(&self, name: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("no column {name}"))
    }
    fn get(&self, row: usize, name: &str) -> f64 {
        self.rows[row][self.col(name)]
    }
}

fn run_csv(args: &[&str]) -> Table {
    let mut all = vec!["simulate"];
    all.extend_from_slice(args);
    all.extend_from_slice(&["--csv", "-"]);
    let o = nbar(&all);
    assert!(o.status.success(), "{}", stderr(&o));
    Table::parse(&String::from_utf8(o.stdout).unwrap())
}

#[test]
fn crank_rocker_run_matches_the_closed_form() {
    let t = run_csv(&[
        "assets/examples/fourbar-crank-rocker.json",
        "--steps",
        "720",
        "--dt",
        "0.01",
    ]);
    assert_eq!(t.rows.len(), 721);
    let o4 = DVec2::new(6.0, 0.0);
    for k in 0..t.rows.len() {
        let th = 0.01 * k as f64;
        assert!((t.get(k, "t") - th).abs() < 1e-15);
        assert!((t.get(k, "driver.L2.value") - th).abs() < 1e-15);
        let a = 2.0 * DVec2::new(th.cos(), th.sin());
        let d = o4 - a;
        let dl = d.length();
        let x = (dl * dl + 49.0 - 81.0) / (2.0 * dl);
        let e = d / dl;
        let b = a + e * x + e.perp() * (49.0 - x * x).sqrt();
        assert!(
            (t.get(k, "B.x") - b.x).abs() < 1e-12 && (t.get(k, "B.y") - b.y).abs() < 1e-12,
            "row {k}"
        );
    }
}

#[test]
fn triple_rocker_reverse_stays_within_its_limits() {
    let lim = (3.0f64 / 8.0).acos();
    let t = run_csv(&[
        "assets/examples/triple-rocker.json",
        "--steps",
        "1000",
        "--dt",
        "0.01",
        "--on-limit",
        "reverse",
    ]);
    assert_eq!(t.rows.len(), 1001);
    let th: Vec<f64> = (0..t.rows.len())
        .map(|k| t.get(k, "driver.input.value"))
        .collect();
    assert!(th.iter().all(|x| x.abs() <= lim + 1e-9));
    assert!(th.iter().cloned().fold(0.0, f64::max) > lim - 0.01);
    assert!(th.iter().cloned().fold(0.0, f64::min) < -lim + 0.01);
}

#[test]
fn triple_rocker_stop_says_where_and_exits_2() {
    let o = nbar(&[
        "simulate",
        "assets/examples/triple-rocker.json",
        "--steps",
        "1000",
        "--dt",
        "0.01",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    // The limit is acos(3/8) = 67.97568716295…°, located to 1e-9 rad.
    let at = err.split("reached its limit at θ = ").nth(1).unwrap();
    let deg: f64 = at.split('°').next().unwrap().parse().unwrap();
    assert!((deg.to_radians() - (3.0f64 / 8.0).acos()).abs() <= 1e-9, "{deg}");
    assert!(err.contains("stopped at the limit"), "{err}");
}

#[test]
fn inversion_through_the_command_line_preserves_relative_motion() {
    for (file, links) in [
        (
            "assets/examples/fourbar-crank-rocker.json",
            vec!["L2", "L3", "L4"],
        ),
        (
            "assets/examples/watt2-sixbar.json",
            vec!["L2", "L3", "L4", "L5", "L6"],
        ),
    ] {
        let base = run_csv(&[file, "--steps", "90"]);
        for g in &links {
            let inv = run_csv(&[file, "--steps", "90", "--ground", g]);
            for k in 0..base.rows.len() {
                for a in &links {
                    for f in ["theta", "omega", "alpha"] {
                        let d0 = base.get(k, &format!("{a}.{f}")) - base.get(k, &format!("{g}.{f}"));
                        let d1 = inv.get(k, &format!("{a}.{f}")) - inv.get(k, &format!("{g}.{f}"));
                        assert!((d0 - d1).abs() < 1e-12, "{file} ground {g}: {a}.{f} row {k}");
                    }
                }
                assert!(inv.get(k, &format!("{g}.theta")).abs() < 1e-12);
                assert!(inv.get(k, &format!("{g}.omega")).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn csv_json_and_mcap_agree() {
    let dir = TempDir::new("outputs");
    let (csv, json, mcap) = (dir.file("j.csv"), dir.file("j.json"), dir.file("j.mcap"));
    let o = nbar(&[
        "simulate",
        "assets/examples/jansen.json",
        "--steps",
        "50",
        "--csv",
        &csv,
        "--json",
        &json,
        "--mcap",
        &mcap,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = Table::parse(&std::fs::read_to_string(&csv).unwrap());
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let steps = doc["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 51);
    assert_eq!(table.rows.len(), 51);
    for (k, s) in steps.iter().enumerate() {
        assert_eq!(s["step"].as_u64().unwrap() as usize, k);
        assert_eq!(s["joints"]["H"]["x"].as_f64().unwrap(), table.get(k, "H.x"));
        assert_eq!(
            s["vectors"]["f"]["omega"].as_f64().unwrap(),
            table.get(k, "f.omega")
        );
    }
    assert!(doc["events"].as_array().unwrap().is_empty());
    // MCAP, read back with the mcap crate: 51 state and 51 scene messages at t in ns.
    let bytes = std::fs::read(&mcap).unwrap();
    let mut states = Vec::new();
    let mut scenes = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        match m.channel.topic.as_str() {
            "/nbar/state" => states.push((m.log_time, serde_json::from_slice::<Value>(&m.data).unwrap())),
            "/nbar/scene" => {
                let v: Value = serde_json::from_slice(&m.data).unwrap();
                assert_eq!(v["entities"][0]["spheres"].as_array().unwrap().len(), 8);
                scenes += 1;
            }
            other => panic!("topic {other}"),
        }
    }
    assert_eq!((states.len(), scenes), (51, 51));
    for (k, (time, v)) in states.iter().enumerate() {
        assert_eq!(*time, (table.get(k, "t") * 1e9).round() as u64);
        assert_eq!(v["joints"]["H"]["y"].as_f64().unwrap(), table.get(k, "H.y"));
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.attachment_indexes.len(), 1);
    let att = mcap::read::attachment(&bytes, &summary.attachment_indexes[0]).unwrap();
    assert_eq!(att.name, "jansen.json");
    assert_eq!(
        &att.data[..],
        &std::fs::read("assets/examples/jansen.json").unwrap()[..]
    );
    let metas: Vec<_> = summary
        .metadata_indexes
        .iter()
        .map(|i| mcap::read::metadata(&bytes, i).unwrap())
        .collect();
    assert!(
        metas
            .iter()
            .any(|m| m.name == "nbar" && m.metadata["version"] == env!("CARGO_PKG_VERSION"))
    );
}

#[test]
fn a_failed_run_leaves_no_half_file() {
    let dir = TempDir::new("atomic");
    let out = dir.file("old.csv");
    std::fs::write(&out, "previous results\n").unwrap();
    // Singular at the start is not possible here, so fail on an unknown ground link instead: the run
    // does not start and the old file is untouched.
    let o = nbar(&[
        "simulate",
        "assets/examples/fourbar-crank-rocker.json",
        "--ground",
        "nope",
        "--csv",
        &out,
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--ground nope: no such link; the links are L2, L3, L4"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "previous results\n");
    assert_eq!(
        std::fs::read_dir(&dir.0).unwrap().count(),
        1,
        "no temporary file left"
    );
}

#[test]
fn bad_flags_and_files() {
    for (args, needle) in [
        (
            vec!["simulate", "assets/examples/jansen.json", "--dt=-1"],
            "--dt must be a positive number",
        ),
        (
            vec!["simulate", "assets/examples/jansen.json", "--sweep", "0-90"],
            "--sweep wants FROM:TO",
        ),
        (
            vec!["simulate", "assets/examples/jansen.json", "--sweep", "a:90"],
            "`a` is not a number",
        ),
        (
            vec!["simulate", "assets/examples/jansen.json", "--configuration", "99"],
            "has 8 configurations",
        ),
        (
            vec![
                "simulate",
                "assets/examples/jansen.json",
                "--csv",
                "-",
                "--json",
                "-",
            ],
            "only one output",
        ),
        (vec!["simulate", "tests/data/unsolvable.json"], "cannot be solved"),
        (vec!["simulate", "no/such.json"], "cannot read no/such.json"),
    ] {
        let o = nbar(&args);
        assert!(!o.status.success(), "{args:?}");
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
    let o = nbar(&["simulate", "assets/examples/jansen.json", "--on-limit", "bounce"]);
    assert_eq!(o.status.code(), Some(2), "clap refuses an unknown value");
}

#[test]
fn convert_round_trips_through_the_command_line() {
    let dir = TempDir::new("convert");
    let loops = dir.file("q.loops.json");
    let back = dir.file("q.sketch.json");
    for (args, out) in [
        (
            vec![
                "convert",
                "assets/examples/quick-return.json",
                "--to",
                "loop",
                "-o",
                &loops,
            ],
            &loops,
        ),
        (vec!["convert", &loops, "--to", "sketch", "-o", &back], &back),
    ] {
        let o = nbar(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(Path::new(out).exists());
    }
    let a = run_csv(&["assets/examples/quick-return.json", "--steps", "30"]);
    let b = run_csv(&[&back, "--steps", "30"]);
    for k in 0..a.rows.len() {
        for name in ["R.x", "Q.y", "A.vx"] {
            assert!((a.get(k, name) - b.get(k, name)).abs() < 1e-9, "{name} row {k}");
        }
    }
}
