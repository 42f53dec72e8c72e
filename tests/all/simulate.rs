//! End-to-end tests of `nbar simulate` and `nbar convert`: outputs read back and checked against
//! closed forms, limits, inversion, and errors.
#![allow(clippy::unwrap_used)]

use crate::common;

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
        drop(std::fs::remove_dir_all(&self.0));
    }
}

/// A CSV table: header and rows of numbers.
struct Table {
    /// The `#` lines before the header, without their `# `.
    comments: Vec<String>,
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    fn parse(text: &str) -> Table {
        let comments = text
            .lines()
            .take_while(|l| l.starts_with('#'))
            .map(|l| l.trim_start_matches('#').trim_start().to_string())
            .collect::<Vec<_>>();
        let mut lines = text.lines().skip(comments.len());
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
        Table {
            comments,
            header,
            rows,
        }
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
        "--mcap-encoding",
        "json",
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
                let entity = &v["entities"][0];
                assert_eq!(entity["spheres"].as_array().unwrap().len(), 8);
                // The links: one line list over the joints (in system order, drawn to within a
                // millionth of the mechanism's size), a segment a link and a plate's outline
                // closed: Jansen's seven links (two of them plates of three joints) are 11 segments.
                let lines = entity["lines"].as_array().unwrap();
                assert_eq!(lines.len(), 1);
                assert_eq!(lines[0]["type"], 2);
                assert_eq!(lines[0]["indices"].as_array().unwrap().len(), 22);
                let points = lines[0]["points"].as_array().unwrap();
                for (j, name) in ["O", "B", "A", "C", "F", "E", "G", "H"].iter().enumerate() {
                    for axis in ["x", "y"] {
                        let drawn = points[j][axis].as_f64().unwrap();
                        let sphere = entity["spheres"][j]["pose"]["position"][axis].as_f64().unwrap();
                        let exact = table.get(scenes, &format!("{name}.{axis}"));
                        // 10⁻⁶ × the mechanism's size (its longest vector, k: 61.9).
                        assert!((drawn - exact).abs() <= 1e-6 * 61.9, "{name}.{axis} at {scenes}");
                        assert_eq!(drawn, sphere);
                    }
                }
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

/// Every output says what each vector stands for (tail and head joints, body, slider, kind), the same
/// in CSV, JSON and MCAP, and it is true: at every step of a run of each example, each vector that
/// names its joints runs from its tail to its head (to 1e-12 of the mechanism's size), and a link
/// vector turns with its body's other vectors.
#[test]
fn outputs_name_what_each_vector_stands_for() {
    let dir = TempDir::new("vector-info");
    let examples: Vec<_> = std::fs::read_dir("assets/examples")
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(examples.len() >= 10);
    for path in examples {
        let file = path.to_str().unwrap();
        let (csv, json, mcap) = (dir.file("v.csv"), dir.file("v.json"), dir.file("v.mcap"));
        let o = nbar(&[
            "simulate",
            file,
            "--steps",
            "40",
            "--csv",
            &csv,
            "--csv-metadata",
            "--json",
            &json,
            "--mcap",
            &mcap,
        ]);
        assert!(o.status.code() != Some(1), "{file}: {}", stderr(&o));
        let table = Table::parse(&std::fs::read_to_string(&csv).unwrap());
        let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let info = doc["vectors"].as_array().unwrap();
        let bytes = std::fs::read(&mcap).unwrap();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let meta = summary
            .metadata_indexes
            .iter()
            .map(|i| mcap::read::metadata(&bytes, i).unwrap())
            .find(|m| m.name == "nbar")
            .unwrap();
        let from_mcap: Value = serde_json::from_str(&meta.metadata["vectors"]).unwrap();
        assert_eq!(&from_mcap, &doc["vectors"], "{file}");
        // The CSV's comment lines: the mechanism, then one per vector in the same order.
        assert!(
            table.comments[0].starts_with("nbar "),
            "{file}: {:?}",
            table.comments
        );
        assert_eq!(table.comments.len(), 1 + info.len(), "{file}");
        let size = doc["steps"][0]["joints"]
            .as_object()
            .unwrap()
            .values()
            .map(|j| j["x"].as_f64().unwrap().abs().max(j["y"].as_f64().unwrap().abs()))
            .fold(0.0f64, f64::max);
        for (v, line) in info.iter().zip(&table.comments[1..]) {
            let name = v["name"].as_str().unwrap();
            let field = |k: &str| v[k].as_str().unwrap_or("-").to_string();
            assert_eq!(
                line,
                &format!(
                    "vector {name}: from {} to {}, body {}, slider {}, kind {}",
                    field("from"),
                    field("to"),
                    field("body"),
                    field("slider"),
                    field("kind")
                ),
                "{file}"
            );
            assert!(
                ["ground", "link", "slider", "extensible", "virtual"].contains(&v["kind"].as_str().unwrap())
            );
            // A virtual vector (an open chain's closing vector) belongs to no body.
            assert_eq!(v["body"].is_null(), v["kind"] == "virtual", "{file}: {v}");
            assert_eq!(v["slider"].is_null(), v["kind"] != "slider", "{file}: {v}");
            let (Some(a), Some(b)) = (v["from"].as_str(), v["to"].as_str()) else {
                continue;
            };
            for k in 0..table.rows.len() {
                let (r, th) = (
                    table.get(k, &format!("{name}.r")),
                    table.get(k, &format!("{name}.theta")),
                );
                let dx = table.get(k, &format!("{b}.x")) - table.get(k, &format!("{a}.x"));
                let dy = table.get(k, &format!("{b}.y")) - table.get(k, &format!("{a}.y"));
                let miss = (dx - r * th.cos()).hypot(dy - r * th.sin());
                assert!(
                    miss <= 1e-12 * size.max(1.0),
                    "{file} step {k}: {name} from {a} to {b} misses by {miss:e}"
                );
            }
        }
        // Link vectors of one body turn together.
        for (i, v) in info.iter().enumerate() {
            for w in &info[i + 1..] {
                if v["kind"] == "link" && w["kind"] == "link" && v["body"] == w["body"] {
                    let (p, q) = (v["name"].as_str().unwrap(), w["name"].as_str().unwrap());
                    for k in 0..table.rows.len() {
                        let (a, b) = (
                            table.get(k, &format!("{p}.omega")),
                            table.get(k, &format!("{q}.omega")),
                        );
                        assert!(
                            (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
                            "{file} step {k}: {p} and {q}"
                        );
                    }
                }
            }
        }
    }
}

/// `--times` solves at the times given, uneven ones included, and agrees with a uniform run where the
/// times coincide; it starts from the sketch at t = 0 when the first time is later; bad lists are
/// refused by position; `--times-file` reads the same list with comments.
#[test]
fn explicit_times() {
    let file = "assets/examples/stephenson3-sixbar.json";
    let uniform = run_csv(&[file, "--dt", "0.05", "--steps", "100"]);
    let picked = [3usize, 4, 17, 40, 41, 99];
    let list: Vec<String> = picked
        .iter()
        .map(|k| format!("{}", uniform.get(*k, "t")))
        .collect();
    let t = run_csv(&[file, "--times", &list.join(",")]);
    assert_eq!(t.rows.len(), picked.len());
    for (row, &k) in picked.iter().enumerate() {
        assert_eq!(t.get(row, "step"), row as f64);
        assert_eq!(t.get(row, "t"), uniform.get(k, "t"));
        for c in &uniform.header[2..] {
            let (a, b) = (t.get(row, c), uniform.get(k, c));
            assert!(
                (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                "t = {}: {c} {a} vs {b}",
                list[row]
            );
        }
    }
    let dir = TempDir::new("times");
    let path = dir.file("times.txt");
    std::fs::write(
        &path,
        format!(
            "# picked steps\n{}\n{}  # the rest\n",
            list[0],
            list[1..].join(" , ")
        ),
    )
    .unwrap();
    let f = run_csv(&[file, "--times-file", &path]);
    assert_eq!(f.rows, t.rows);
    for (bad, says) in [
        ("0.1,0.1", "time 1 (0.1 s) is not after time 0"),
        ("0.2,x", "`x` is not a number"),
        ("", "no times given"),
        ("1,inf", "time 1 is inf"),
    ] {
        let o = nbar(&["simulate", file, "--times", bad, "--csv", "-"]);
        assert_eq!(o.status.code(), Some(1), "{bad}");
        assert!(stderr(&o).contains(says), "{bad}: {}", stderr(&o));
    }
    let o = nbar(&["simulate", file, "--times", "1", "--steps", "3"]);
    assert!(!o.status.success());
}

/// At a parallelogram's change points `--at-change-point continue` (the default) keeps the
/// parallelogram — the coupler stays parallel to the ground — and `switch` takes the other branch
/// there: after the first change point the coupler turns (an anti-parallelogram); both are reported.
#[test]
fn at_change_point_continue_or_switch() {
    let dir = TempDir::new("change-point");
    let path = dir.file("parallelogram.json");
    std::fs::write(
        &path,
        r#"{"form":"sketch","name":"parallelogram","joints":[{"id":"O2","x":0,"y":0,"ground":true},{"id":"O4","x":4,"y":0,"ground":true},{"id":"A","x":0,"y":1.5},{"id":"B","x":4,"y":1.5}],"links":[{"id":"crank","joints":["O2","A"]},{"id":"coupler","joints":["A","B"]},{"id":"rocker","joints":["O4","B"]}],"drivers":[{"kind":"angle","link":"crank","about":"O2","omega":1.0,"alpha":0.0}]}"#,
    )
    .unwrap();
    let coupler_turn = |t: &Table, k: usize| {
        let dy = t.get(k, "B.y") - t.get(k, "A.y");
        let dx = t.get(k, "B.x") - t.get(k, "A.x");
        dy.atan2(dx).abs()
    };
    for (choice, says) in [
        (
            "continue",
            "following the branch on which the velocities are continuous",
        ),
        ("switch", "taking the other branch"),
    ] {
        let o = nbar(&[
            "simulate",
            &path,
            "--steps",
            "360",
            "--at-change-point",
            choice,
            "--csv",
            "-",
        ]);
        assert!(o.status.success(), "{choice}: {}", stderr(&o));
        let t = Table::parse(&String::from_utf8(o.stdout.clone()).unwrap());
        assert_eq!(t.rows.len(), 361, "{choice}");
        assert!(stderr(&o).contains(says), "{choice}: {}", stderr(&o));
        // Two change points in the turn (at 180° and 360°), placed to 1e-6°.
        let at: Vec<f64> = stderr(&o)
            .lines()
            .filter_map(|l| l.split("change point at θ = ").nth(1))
            .map(|r| r.split('°').next().unwrap().parse().unwrap())
            .collect();
        assert_eq!(at.len(), 2, "{choice}: {}", stderr(&o));
        for (k, a) in at.iter().enumerate() {
            assert!(
                (a - 180.0 * (k + 1) as f64).abs() <= 1e-6,
                "{choice}: change point at {a}°"
            );
        }
        let turned = (0..t.rows.len())
            .map(|k| coupler_turn(&t, k))
            .fold(0.0f64, f64::max);
        match choice {
            "continue" => assert!(turned <= 1e-9, "continue: the coupler turned {turned}"),
            _ => assert!(turned > 0.5, "switch: the coupler stayed parallel ({turned})"),
        }
    }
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

/// `--sweep` takes negative values as values (`--sweep -30:60`, not only `--sweep=-30:60`); a sweep
/// that reaches a limit stops there with status 2 and says so, whatever `--on-limit` asks.
#[test]
fn sweeps_from_negative_values_and_their_limits() {
    let t = run_csv(&["assets/examples/jansen.json", "--sweep", "-30:60", "--steps", "9"]);
    assert_eq!(t.rows.len(), 10);
    assert!((t.get(0, "driver.crank.value") + 30f64.to_radians()).abs() <= 1e-12);
    for limit in ["stop", "reverse"] {
        let o = nbar(&[
            "simulate",
            "assets/examples/triple-rocker.json",
            "--sweep",
            "-10:180",
            "--steps",
            "10",
            "--on-limit",
            limit,
        ]);
        assert_eq!(o.status.code(), Some(2), "{limit}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("reached its limit at θ = 67.97"),
            "{limit}: {}",
            stderr(&o)
        );
        assert!(
            stderr(&o).contains("stopped at the limit"),
            "{limit}: {}",
            stderr(&o)
        );
    }
}

/// An MCAP recording's chunks are zstd-compressed unless `--mcap-uncompressed`: the same messages,
/// byte for byte, in a file several times smaller; every chunk says which (read back with the mcap
/// crate's linear reader).
#[test]
fn mcap_chunks_are_compressed_unless_asked_not_to_be() {
    let d = TempDir::new("mcap-compression");
    let (packed, plain) = (d.file("packed.mcap"), d.file("plain.mcap"));
    for (out, extra) in [(&packed, None), (&plain, Some("--mcap-uncompressed"))] {
        let mut args = vec![
            "simulate",
            "assets/examples/jansen.json",
            "--steps",
            "360",
            "--mcap",
            out,
        ];
        args.extend(extra);
        let o = nbar(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let (a, b) = (std::fs::read(&packed).unwrap(), std::fs::read(&plain).unwrap());
    // Protobuf's doubles are eight bytes each, of which the changing ones compress little.
    assert!(
        a.len() * 3 < b.len(),
        "{} bytes compressed, {} plain",
        a.len(),
        b.len()
    );
    let chunks = |bytes: &[u8]| -> Vec<String> {
        mcap::read::LinearReader::new(bytes)
            .unwrap()
            .filter_map(|r| match r.unwrap() {
                mcap::records::Record::Chunk { header, .. } => Some(header.compression),
                _ => None,
            })
            .collect()
    };
    let (ca, cb) = (chunks(&a), chunks(&b));
    assert!(!ca.is_empty() && ca.iter().all(|c| c == "zstd"), "{ca:?}");
    assert!(!cb.is_empty() && cb.iter().all(|c| c.is_empty()), "{cb:?}");
    let messages = |bytes: &[u8]| -> Vec<(u64, Vec<u8>)> {
        mcap::MessageStream::new(bytes)
            .unwrap()
            .map(|m| m.unwrap())
            .map(|m| (m.log_time, m.data.into_owned()))
            .collect()
    };
    assert_eq!(messages(&a), messages(&b));
}

/// `--centres`: the four-bar's I₁₃ (where the crank and rocker lines cross, computed here from the
/// recorded joints) and I₂₄ (where the coupler line crosses the ground line) in CSV, the same numbers
/// in JSON and MCAP; a pair that names no body is refused before anything is written.
#[test]
fn instant_centres_in_every_output() {
    let dir = TempDir::new("centres");
    let (csv, json, mcap) = (dir.file("c.csv"), dir.file("c.json"), dir.file("c.mcap"));
    let file = "assets/examples/fourbar-crank-rocker.json";
    let o = nbar(&[
        "simulate",
        file,
        "--steps",
        "90",
        "--centres",
        "1:3,L2:L4",
        "--csv",
        &csv,
        "--csv-metadata",
        "--json",
        &json,
        "--mcap",
        &mcap,
        "--mcap-encoding",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let t = Table::parse(&std::fs::read_to_string(&csv).unwrap());
    assert!(
        t.comments
            .iter()
            .any(|c| c.starts_with("centre I1_3: ground – L3;")),
        "{:?}",
        t.comments
    );
    let cross = |p: DVec2, d: DVec2, q: DVec2, e: DVec2| p + d * ((q - p).perp_dot(e) / d.perp_dot(e));
    let at = |k: usize, j: &str| DVec2::new(t.get(k, &format!("{j}.x")), t.get(k, &format!("{j}.y")));
    for k in 0..t.rows.len() {
        let (o2, o4, a, b) = (at(k, "O2"), at(k, "O4"), at(k, "A"), at(k, "B"));
        for (name, want) in [
            ("I1_3", cross(o2, a - o2, o4, b - o4)),
            ("I2_4", cross(o2, o4 - o2, a, b - a)),
        ] {
            assert_eq!(t.get(k, &format!("{name}.at_infinity")), 0.0);
            let got = at(k, name);
            assert!(
                (got - want).length() <= 1e-9 * want.length().max(1.0),
                "step {k}: {name} {got} vs {want}"
            );
        }
    }
    let doc: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["bodies"].as_array().unwrap().len(), 4);
    assert_eq!(doc["centres"][1]["pair"], "L2 – L4");
    for (k, s) in doc["steps"].as_array().unwrap().iter().enumerate() {
        assert_eq!(s["centres"]["I1_3"]["x"].as_f64().unwrap(), t.get(k, "I1_3.x"));
        assert_eq!(s["centres"]["I2_4"]["y"].as_f64().unwrap(), t.get(k, "I2_4.y"));
    }
    let bytes = std::fs::read(&mcap).unwrap();
    let mut n = 0;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        if m.channel.topic == "/nbar/state" {
            let v: Value = serde_json::from_slice(&m.data).unwrap();
            assert_eq!(v["centres"]["I1_3"]["x"].as_f64().unwrap(), t.get(n, "I1_3.x"));
            n += 1;
        }
    }
    assert_eq!(n, t.rows.len());

    let out = dir.file("refused.csv");
    for (spec, says) in [
        ("1:9", "`1:9`: no body `9`"),
        ("2:2", "`2:2` is not a pair"),
        ("L3", "`L3` is not a pair"),
    ] {
        let o = nbar(&["simulate", file, "--centres", spec, "--csv", &out]);
        assert_eq!(o.status.code(), Some(1), "{spec}");
        assert!(stderr(&o).contains(says), "{spec}: {}", stderr(&o));
        assert!(!Path::new(&out).exists(), "{spec}: nothing is written");
    }
}

/// `--forces` adds the forces to the CSV: the crank torque, every pin force, the spring's tension,
/// the power in and the kinetic energy, at every step of the weight-lifting four-bar; the spring's
/// tension is k(l − l₀) of its ends' distance in the same rows, each pin's forces on its two bodies
/// are opposite, and the drivers' power equals the torque times ω. Without `--csv`, or with a
/// `dynamics` naming no link, it says why.
#[test]
fn forces_in_the_csv() {
    let t = run_csv(&[
        "assets/examples/fourbar-weight.json",
        "--forces",
        "--steps",
        "90",
        "--csv-metadata",
    ]);
    assert_eq!(t.rows.len(), 91);
    for k in 0..t.rows.len() {
        let torque = t.get(k, "effort.L2");
        let omega = t.get(k, "L2.omega");
        assert!((t.get(k, "power.input") - torque * omega).abs() <= 1e-9 * torque.abs().max(1.0));
        let (ax, ay) = (t.get(k, "A.x"), t.get(k, "A.y"));
        let l = (ax - 0.0).hypot(ay - 4.0);
        assert!((t.get(k, "spring.counterbalance.tension") - 40.0 * (l - 2.0)).abs() <= 1e-9 * 40.0 * l);
        // A massless pin: its forces on the bodies at it sum to the load on it (none at O2, the
        // spring's pull toward C at A).
        let pull = 40.0 * (l - 2.0) * DVec2::new(0.0 - ax, 4.0 - ay) / l;
        for (a, b, load) in [
            ("reaction.A.L3", "reaction.A.L2", pull),
            ("reaction.O2.L2", "reaction.O2.ground", DVec2::ZERO),
        ] {
            for (c, want) in [("x", load.x), ("y", load.y)] {
                let (p, q) = (t.get(k, &format!("{a}.{c}")), t.get(k, &format!("{b}.{c}")));
                assert!(
                    (p + q - want).abs() <= 1e-9 * p.abs().max(1.0),
                    "{a} {p} + {b} {q} vs {want}"
                );
            }
        }
    }
    assert!(t.comments.iter().any(|c| c.starts_with("forces:")));
    let o = nbar(&["simulate", "assets/examples/fourbar-weight.json", "--forces"]);
    assert!(
        !o.status.success() && stderr(&o).contains("give --csv"),
        "{}",
        stderr(&o)
    );
    let dir = TempDir::new("forces-bad");
    let bad = dir.file("bad.json");
    let text = std::fs::read_to_string("assets/examples/fourbar-weight.json")
        .unwrap()
        .replace("\"link\": \"L4\"", "\"link\": \"L9\"");
    std::fs::write(&bad, text).unwrap();
    let o = nbar(&["simulate", &bad, "--forces", "--csv", "-"]);
    assert!(
        !o.status.success() && stderr(&o).contains("`L9`"),
        "{}",
        stderr(&o)
    );
    // A spring's end that is neither a joint nor a point of a link, and a table whose x does not
    // grow: refused by `check`, naming the file and what is wrong.
    let doc: Value =
        serde_json::from_str(&std::fs::read_to_string("assets/examples/fourbar-weight.json").unwrap())
            .unwrap();
    for (edit, needle) in [
        (("springs", "from", serde_json::json!(5)), "a joint's id, or"),
        (
            ("loads", "time_table", serde_json::json!([[0, 1], [0, 2]])),
            "time_table: row 1",
        ),
    ] {
        let mut d = doc.clone();
        d["dynamics"][edit.0][0][edit.1] = edit.2;
        std::fs::write(&bad, d.to_string()).unwrap();
        let o = nbar(&["check", &bad]);
        let err = stderr(&o);
        assert!(
            !o.status.success() && err.contains(needle) && err.contains("bad.json"),
            "{err}"
        );
    }
}

/// `--forces` with `--mcap`: every state message carries the forces the CSV has (the same
/// numbers), and every scene draws one arrow per pin along its force, the lengths at one scale over
/// the run.
#[test]
fn forces_in_the_mcap() {
    let dir = TempDir::new("forces-mcap");
    let (csv, mcap) = (dir.file("f.csv"), dir.file("f.mcap"));
    let o = nbar(&[
        "simulate",
        "assets/examples/fourbar-weight.json",
        "--forces",
        "--steps",
        "40",
        "--csv",
        &csv,
        "--mcap",
        &mcap,
        "--mcap-encoding",
        "json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = Table::parse(&std::fs::read_to_string(&csv).unwrap());
    let bytes = std::fs::read(&mcap).unwrap();
    let (mut states, mut scale) = (0, None::<f64>);
    let mut pending: Option<Value> = None;
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let v: Value = serde_json::from_slice(&m.data).unwrap();
        match m.channel.topic.as_str() {
            "/nbar/state" => {
                let k = v["step"].as_u64().unwrap() as usize;
                let f = &v["forces"];
                for name in [
                    "effort.L2",
                    "reaction.A.L3.x",
                    "spring.counterbalance.tension",
                    "power.input",
                ] {
                    assert_eq!(f[name].as_f64().unwrap(), table.get(k, name), "{name} at {k}");
                }
                states += 1;
                pending = Some(v);
            }
            "/nbar/scene" => {
                let state = pending.take().unwrap();
                let arrows = v["entities"][0]["arrows"].as_array().unwrap();
                // The ground pivots' bearing loads and the moving pins': O2, O4, A, B.
                assert_eq!(arrows.len(), 4, "{arrows:?}");
                let k = state["step"].as_u64().unwrap() as usize;
                let a = &arrows[2];
                let (x, y) = (
                    a["pose"]["position"]["x"].as_f64().unwrap(),
                    a["pose"]["position"]["y"].as_f64().unwrap(),
                );
                // Drawn to 10⁻⁶ × the mechanism's size (its longest vector, the rocker: 9 m).
                let tolerance = 1e-6 * 9.0;
                assert!(
                    (x - table.get(k, "A.x")).abs() <= tolerance
                        && (y - table.get(k, "A.y")).abs() <= tolerance
                );
                // Along the force on the first body listed at A (L3).
                let q = &a["pose"]["orientation"];
                let angle = 2.0 * q["z"].as_f64().unwrap().atan2(q["w"].as_f64().unwrap());
                let f = DVec2::new(table.get(k, "reaction.A.L3.x"), table.get(k, "reaction.A.L3.y"));
                let len = a["shaft_length"].as_f64().unwrap() + a["head_length"].as_f64().unwrap();
                let here = len / f.length();
                let s = *scale.get_or_insert(here);
                assert!((here - s).abs() <= 1e-9 * s, "one scale: {here} vs {s}");
                let d = DVec2::from_angle(angle);
                assert!((d.perp_dot(f.normalize())).abs() < 1e-9, "direction {d} vs {f}");
            }
            other => panic!("topic {other}"),
        }
    }
    assert_eq!(states, 41);
}

/// The CSV is plain RFC 4180 by default — its first line the header, every row as many fields as
/// the header, no comment lines — so that Python's `csv`, R's `read.csv` and spreadsheets read it as
/// pandas does; `--csv-metadata` puts the comment lines back before the same header and rows, and
/// is refused without `--csv`.
#[test]
fn the_csv_is_plain_unless_metadata_is_asked_for() {
    let dir = TempDir::new("plain-csv");
    let (plain, noted) = (dir.file("plain.csv"), dir.file("noted.csv"));
    for example in ["fourbar-crank-rocker.json", "jansen.json", "slider-crank.json"] {
        let file = format!("assets/examples/{example}");
        let o = nbar(&["simulate", &file, "--steps", "30", "--csv", &plain]);
        assert!(o.status.success(), "{example}: {}", stderr(&o));
        let o = nbar(&[
            "simulate",
            &file,
            "--steps",
            "30",
            "--csv",
            &noted,
            "--csv-metadata",
        ]);
        assert!(o.status.success(), "{example}: {}", stderr(&o));
        let plain = std::fs::read_to_string(&plain).unwrap();
        let noted = std::fs::read_to_string(&noted).unwrap();
        let mut lines = plain.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(&header[..2], ["step", "t"], "{example}");
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), 31, "{example}");
        assert!(
            rows.iter().all(|r| r.split(',').count() == header.len()),
            "{example}"
        );
        assert!(!plain.contains('#'), "{example}: a comment in the plain CSV");
        // The metadata file is the same table after its comment lines.
        let comments = noted.lines().take_while(|l| l.starts_with('#')).count();
        assert!(comments > 1, "{example}");
        assert_eq!(
            noted.lines().skip(comments).collect::<Vec<_>>(),
            plain.lines().collect::<Vec<_>>()
        );
    }
    let o = nbar(&["simulate", "assets/examples/jansen.json", "--csv-metadata"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--csv"), "{}", stderr(&o));
}
