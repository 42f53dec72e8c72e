//! `nbar report FILE --html OUT`: the page parsed as XML, each of its tables checked against an
//! answer found another way — the transmission angles from the law of cosines on the four-bar's
//! lengths and its input angle, the pins' largest forces from `nbar simulate --forces`' CSV of the
//! same run, the tolerance bands and clearances from `nbar check` — and the file never replaced
//! without `--force`. The page in a browser (its screenshot against a golden) is in
//! `scripts/web-e2e/report.mjs`.

#![allow(clippy::unwrap_used)]

use crate::common::{nbar, text};

/// A temporary path for this test.
fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("nbar-report-{}-{name}", std::process::id()))
}

/// The rows of table `id`: each row's cells' text.
fn table(doc: &roxmltree::Document<'_>, id: &str) -> Vec<Vec<String>> {
    let t = (doc.descendants())
        .find(|n| n.attribute("id") == Some(id) && n.has_tag_name("table"))
        .unwrap_or_else(|| panic!("no table {id}"));
    (t.descendants())
        .filter(|n| n.has_tag_name("tr"))
        .map(|tr| {
            (tr.children())
                .filter(|c| c.has_tag_name("td"))
                .map(|td| td.text().unwrap_or_default().to_string())
                .collect::<Vec<_>>()
        })
        .filter(|r| !r.is_empty())
        .collect()
}

/// The page as XML (its `<!DOCTYPE html>` allowed).
fn parse(html: &str) -> roxmltree::Document<'_> {
    let options = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    roxmltree::Document::parse_with_options(html, options).unwrap()
}

/// Whether `shown` (six significant digits) is `value`.
fn shows(shown: &str, value: f64) -> bool {
    let x: f64 = shown
        .parse()
        .unwrap_or_else(|_| panic!("{shown:?} is not a number"));
    (x - value).abs() <= 1e-5 * value.abs().max(1e-9)
}

/// Writes the report of `file` and returns the page.
fn report_of(file: &str) -> String {
    let out = temp(&format!("{}.html", file.replace('/', "-")));
    let run = nbar(&["report", file, "--html", out.to_str().unwrap(), "--force"]);
    assert!(run.status.success(), "{}", text(&run).1);
    let html = std::fs::read_to_string(&out).unwrap();
    std::fs::remove_file(&out).unwrap();
    html
}

/// The page of Jansen's leg under gravity: well-formed, every section and picture there, the
/// counts and classes right, the transmission angles and the pins' largest forces as found
/// independently, the input shown as given.
#[test]
fn the_report_shows_what_is_found_independently() {
    use nbar_solver::Mechanism;
    let file = "assets/examples/jansen-gravity.json";
    let html = report_of(file);
    let doc = parse(&html);
    for id in [
        "mechanism",
        "drawing",
        "facts",
        "four-bars",
        "grashof",
        "transmission",
        "motion",
        "frames",
        "limits",
        "forces",
        "effort",
        "pins",
        "interference",
        "clearances",
        "tolerances",
        "bands",
        "input",
    ] {
        assert!(
            doc.descendants().any(|n| n.attribute("id") == Some(id)),
            "no {id}"
        );
    }
    let svgs = doc.descendants().filter(|n| n.tag_name().name() == "svg").count();
    assert!(svgs >= 24 + 3, "{svgs} pictures");
    let source = std::fs::read_to_string(file).unwrap();
    let shown = (doc.descendants())
        .find(|n| n.attribute("id") == Some("input"))
        .unwrap();
    assert_eq!(shown.text().unwrap(), source, "the input as given");
    let m = Mechanism::from_json(&source).unwrap();
    let facts = table(&doc, "facts");
    let fact = |name: &str| facts.iter().find(|r| r[0].starts_with(name)).unwrap()[1].clone();
    assert_eq!(fact("mobility"), "1");
    assert_eq!(fact("loops"), m.system().loops.len().to_string());
    assert!(fact("Grübler").ends_with("= 1"), "{}", fact("Grübler"));
    check_transmission(&m, &table(&doc, "grashof"));
    check_pins(file, &table(&doc, "pins"));
}

/// Each four-bar loop's least and greatest transmission angle: μ from the law of cosines, d² = g² +
/// i² − 2gi cos φ (φ the input's angle from the ground vector) and cos μ = (c² + o² − d²)/(2co),
/// over the same 360 steps; and its Grashof class from s + l against p + q.
fn check_transmission(m: &nbar_solver::Mechanism, rows: &[Vec<String>]) {
    use nbar_solver::{Simulation, SimulationOptions};
    let fbs = m.system().four_bars();
    assert_eq!(rows.len(), fbs.len());
    let mut sim = Simulation::new(m, SimulationOptions::turn(m, Some(360))).unwrap();
    let mut range = vec![(f64::INFINITY, f64::NEG_INFINITY); fbs.len()];
    loop {
        let s = sim.state();
        for (fb, r) in fbs.iter().zip(&mut range) {
            let [g, i, c, o] = fb.lengths;
            let phi = s.vectors[fb.input].theta - s.vectors[fb.ground].theta;
            let d2 = g * g + i * i - 2.0 * g * i * phi.cos();
            let mu = ((c * c + o * o - d2) / (2.0 * c * o))
                .clamp(-1.0, 1.0)
                .acos()
                .to_degrees();
            *r = (r.0.min(mu), r.1.max(mu));
        }
        if !sim.advance().unwrap() {
            break;
        }
    }
    for ((row, fb), (lo, hi)) in rows.iter().zip(&fbs).zip(range) {
        assert!(shows(&row[3], lo) && shows(&row[4], hi), "{row:?}: {lo} {hi}");
        let mut l = fb.lengths;
        l.sort_by(f64::total_cmp);
        let grashof = l[0] + l[3] < l[1] + l[2];
        assert_eq!(grashof, !row[2].contains("triple"), "{row:?}");
    }
}

/// Each pin's largest force and its step, from the CSV of `nbar simulate --forces` over the same
/// run (its `reaction.JOINT.BODY.x/.y` columns).
fn check_pins(file: &str, rows: &[Vec<String>]) {
    let csv = temp("forces.csv");
    let run = nbar(&[
        "simulate",
        file,
        "--steps",
        "360",
        "--forces",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", text(&run).1);
    let body = std::fs::read_to_string(&csv).unwrap();
    std::fs::remove_file(&csv).unwrap();
    let mut lines = body.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let data: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect())
        .collect();
    assert_eq!(data.len(), 361);
    assert!(rows.len() >= 10, "{} pins", rows.len());
    for row in rows {
        let x = format!("reaction.{}.{}.x", row[0], row[1]);
        let k = header
            .iter()
            .position(|h| *h == x)
            .unwrap_or_else(|| panic!("no {x}"));
        let (step, most) = (data.iter().enumerate())
            .map(|(s, r)| (s, r[k].hypot(r[k + 1])))
            .filter(|(_, f)| f.is_finite())
            .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
        assert!(shows(&row[2], most), "{row:?}: {most}");
        assert_eq!(row[3], step.to_string(), "{row:?}");
    }
}

/// The tolerance bands and the tightest clearances are those `nbar check --tolerance` and
/// `nbar check --interference` print for the same run.
#[test]
fn the_reports_bands_and_clearances_are_checks() {
    use nbar_solver::Mechanism;
    let file = "assets/examples/jansen.json";
    let html = report_of(file);
    let doc = parse(&html);
    let m = Mechanism::from_json(&std::fs::read_to_string(file).unwrap()).unwrap();
    let t = 1e-3 * m.system().size();
    let out = nbar(&[
        "check",
        file,
        "--tolerance",
        &t.to_string(),
        "--length-tolerance",
        "0",
        "--interference",
    ]);
    assert!(out.status.success(), "{}", text(&out).1);
    let stdout = String::from_utf8(out.stdout).unwrap();
    let printed: Vec<Vec<&str>> = (stdout.lines())
        .skip_while(|l| !l.starts_with("tolerance bands over the run"))
        .skip(2)
        .take_while(|l| l.starts_with("  "))
        .map(|l| l.split_whitespace().collect())
        .collect();
    let bands = table(&doc, "bands");
    assert!(!bands.is_empty());
    for (row, line) in bands.iter().zip(&printed) {
        assert_eq!(row[0], line[0]);
        assert!(shows(&row[1], line[1].parse().unwrap()), "{row:?} {line:?}");
        assert!(shows(&row[2], line[2].parse().unwrap()), "{row:?} {line:?}");
        assert_eq!(row[3], line[3]);
        assert_eq!(row[4], line[5]);
    }
    let clear = table(&doc, "clearances");
    let pairs = (stdout.lines())
        .skip_while(|l| !l.starts_with("interference over the run"))
        .find_map(|l| l.trim().strip_suffix(" touch").map(String::from))
        .unwrap();
    let count: usize = pairs.split_whitespace().next().unwrap().parse().unwrap();
    assert_eq!(clear.len(), count.min(16), "{pairs}");
    // Row by row, tightest first: the same pairs and least clearances as `check` prints.
    let listed: Vec<(String, String, f64)> = (stdout.lines())
        .skip_while(|l| !l.starts_with("interference over the run"))
        .filter_map(|l| {
            let (pair, rest) = l.trim().split_once(" (layer ")?;
            let (a, b) = pair.split_once(" – ")?;
            let x = rest.split("least clearance ").nth(1)?.split_whitespace().next()?;
            Some((a.to_string(), b.to_string(), x.parse().ok()?))
        })
        .collect();
    assert_eq!(listed.len(), count, "{stdout}");
    for (row, (a, b, least)) in clear.iter().zip(&listed) {
        assert_eq!((&row[0], &row[1]), (a, b), "{row:?}");
        assert!(shows(&row[2], *least), "{row:?}: {least}");
    }
}

/// A report to an existing file is refused without `--force` (the file kept as it was), written
/// with it; a report over its own input is refused.
#[test]
fn a_report_never_replaces_a_file_unasked() {
    let out = temp("kept.html");
    std::fs::write(&out, "mine").unwrap();
    let path = out.to_str().unwrap();
    let refused = nbar(&[
        "report",
        "assets/examples/fourbar-crank-rocker.json",
        "--html",
        path,
    ]);
    assert!(!refused.status.success());
    assert!(
        text(&refused).1.contains("replaces it only with --force"),
        "{}",
        text(&refused).1
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap(), "mine");
    let forced = nbar(&[
        "report",
        "assets/examples/fourbar-crank-rocker.json",
        "--html",
        path,
        "--force",
    ]);
    assert!(forced.status.success(), "{}", text(&forced).1);
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .starts_with("<!DOCTYPE html>")
    );
    std::fs::remove_file(&out).unwrap();
    let input = temp("input.json");
    std::fs::copy("assets/examples/fourbar-crank-rocker.json", &input).unwrap();
    let own = nbar(&[
        "report",
        input.to_str().unwrap(),
        "--html",
        input.to_str().unwrap(),
        "--force",
    ]);
    assert!(!own.status.success());
    assert!(
        text(&own).1.contains("never writes over its input"),
        "{}",
        text(&own).1
    );
    std::fs::remove_file(&input).unwrap();
}
