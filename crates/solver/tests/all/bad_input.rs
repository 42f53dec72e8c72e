//! Bad input gives a typed error whose message names the offending item — never a panic.
#![allow(clippy::unwrap_used)]

use nbar_solver::{Error, Mechanism, ModelError, PlanError};

const FOUR_BAR_JOINTS: &str = r#"[{"id":"O2","x":0,"y":0,"ground":true},{"id":"O4","x":6,"y":0,"ground":true},
    {"id":"A","x":2,"y":0},{"id":"B","x":0,"y":6.708203932499369}]"#;
const FOUR_BAR_LINKS: &str =
    r#"[{"id":"L2","joints":["O2","A"]},{"id":"L3","joints":["A","B"]},{"id":"L4","joints":["O4","B"]}]"#;

fn four_bar_with(joints: &str, links: &str, extra: &str) -> String {
    format!(r#"{{"joints":{joints},"links":{links}{extra}}}"#)
}

fn loops_with(vectors: &str, loops: &str) -> String {
    format!(
        r#"{{"form":"loops","vectors":{vectors},"loops":{loops},
            "drivers":[{{"kind":"angle","vector":"r2","theta0_deg":0,"omega":1}}]}}"#
    )
}

const VECTORS: &str = r#"[{"id":"r1","r":6,"theta_deg":0},{"id":"r2","r":2,"theta_deg":"driven"},
    {"id":"r3","r":7,"theta_deg":"unknown"},{"id":"r4","r":9,"theta_deg":"unknown"}]"#;

fn expect(bytes: &[u8], needles: &[&str]) -> Error {
    let err = match Mechanism::from_bytes(bytes) {
        Ok(_) => panic!("accepted: {}", String::from_utf8_lossy(bytes)),
        Err(e) => e,
    };
    let msg = err.to_string();
    for n in needles {
        assert!(msg.contains(n), "message {msg:?} does not mention {n:?}");
    }
    err
}

#[test]
fn malformed_json_reports_line_and_column() {
    let e = expect(
        b"{\n  \"joints\": [\n    {\"id\": \"A\", \"x\": 1,,\n",
        &["line 3, column"],
    );
    assert!(
        matches!(e, Error::Model(ModelError::Json { line: 3, .. })),
        "{e:?}"
    );
}

#[test]
fn empty_file() {
    let e = expect(b"", &["empty"]);
    assert_eq!(e, Error::Model(ModelError::Empty));
    expect(b"   \n\t ", &["empty"]);
}

#[test]
fn not_an_object() {
    expect(b"[1, 2, 3]", &["line 1, column 1", "JSON object"]);
}

#[test]
fn non_utf8_bytes() {
    let e = expect(b"{\"joints\": \xff\xfe}", &["UTF-8", "offset 11"]);
    assert_eq!(e, Error::Model(ModelError::NotUtf8(11)));
}

#[test]
fn wrong_type_and_unknown_field() {
    expect(
        four_bar_with(r#"[{"id":"O2","x":"zero","y":0}]"#, "[]", "").as_bytes(),
        &["line 1", "invalid type: string \"zero\""],
    );
    expect(
        four_bar_with(r#"[{"id":"O2","x":0,"y":0,"grund":true}]"#, "[]", "").as_bytes(),
        &["unknown field `grund`"],
    );
}

#[test]
fn unknown_and_duplicate_ids() {
    expect(
        four_bar_with(FOUR_BAR_JOINTS, r#"[{"id":"L2","joints":["O2","Z"]}]"#, "").as_bytes(),
        &["link `L2`", "unknown joint `Z`"],
    );
    expect(
        four_bar_with(
            r#"[{"id":"O2","x":0,"y":0,"ground":true},{"id":"O2","x":1,"y":0}]"#,
            FOUR_BAR_LINKS,
            "",
        )
        .as_bytes(),
        &["duplicate joint id `O2`"],
    );
    expect(
        four_bar_with(
            FOUR_BAR_JOINTS,
            r#"[{"id":"L2","joints":["O2","A"]},{"id":"L2","joints":["A","B"]}]"#,
            "",
        )
        .as_bytes(),
        &["duplicate link or slider id `L2`"],
    );
    expect(
        four_bar_with(
            FOUR_BAR_JOINTS,
            FOUR_BAR_LINKS,
            r#","drivers":[{"kind":"angle","link":"L9"}]"#,
        )
        .as_bytes(),
        &["unknown link `L9`"],
    );
    expect(
        loops_with(VECTORS, r#"[{"id":"1","terms":["+r2","+r3","-r4","-r9"]}]"#).as_bytes(),
        &["loop `1`", "unknown vector `r9`"],
    );
}

#[test]
fn bad_lengths() {
    // Coincident joints make a zero-length link.
    expect(
        four_bar_with(
            r#"[{"id":"O2","x":0,"y":0,"ground":true},{"id":"O4","x":6,"y":0,"ground":true},{"id":"A","x":0,"y":0},{"id":"B","x":0,"y":6}]"#,
            FOUR_BAR_LINKS,
            "",
        )
        .as_bytes(),
        &["link `L2`", "`O2` and `A` coincide", "length must be positive, got 0"],
    );
    for (r, needle) in [("0", "got 0"), ("-2", "got -2"), ("5e-324", "positive")] {
        let v = VECTORS.replace(r#""r":2,"#, &format!(r#""r":{r},"#));
        expect(
            loops_with(&v, r#"[{"id":"1","terms":["+r2","+r3","-r4","-r1"]}]"#).as_bytes(),
            &["vector `r2`", needle],
        );
    }
    // NaN and infinity cannot be written in JSON: as strings they are named, as overflowing numbers the
    // reader reports the position.
    let v = VECTORS.replace(r#""r":2,"#, r#""r":"NaN","#);
    expect(
        loops_with(&v, r#"[{"id":"1","terms":["+r2","+r3","-r4","-r1"]}]"#).as_bytes(),
        &["vector `r2`", "r:", "\"NaN\""],
    );
    let v = VECTORS.replace(r#""r":2,"#, r#""r":1e999,"#);
    expect(
        loops_with(&v, r#"[{"id":"1","terms":["+r2","+r3","-r4","-r1"]}]"#).as_bytes(),
        &["line 1", "column"],
    );
    expect(
        four_bar_with(
            r#"[{"id":"O2","x":1e200,"y":0,"ground":true}]"#,
            r#"[{"id":"L2","joints":["O2","A"]}]"#,
            "",
        )
        .as_bytes(),
        &["joint `O2`", "x = 1e200", "out of range"],
    );
}

#[test]
fn a_link_with_one_joint() {
    expect(
        four_bar_with(FOUR_BAR_JOINTS, r#"[{"id":"L2","joints":["O2"]}]"#, "").as_bytes(),
        &["link `L2`", "two or more distinct joints, got 1"],
    );
    expect(
        four_bar_with(FOUR_BAR_JOINTS, r#"[{"id":"L2","joints":["A","A"]}]"#, "").as_bytes(),
        &["link `L2`"],
    );
}

#[test]
fn structural_errors() {
    // No ground.
    expect(
        four_bar_with(
            r#"[{"id":"A","x":0,"y":0},{"id":"B","x":1,"y":0}]"#,
            r#"[{"id":"L","joints":["A","B"]}]"#,
            "",
        )
        .as_bytes(),
        &["no ground"],
    );
    // Two drivers on a one-degree-of-freedom four-bar.
    let e = expect(
        four_bar_with(
            FOUR_BAR_JOINTS,
            FOUR_BAR_LINKS,
            r#","drivers":[{"kind":"angle","link":"L2"},{"kind":"angle","link":"L4"}]"#,
        )
        .as_bytes(),
        &["mobility is 1", "2 drivers"],
    );
    assert!(matches!(
        e,
        Error::Plan(PlanError::Mobility {
            mobility: 1,
            drivers: 2,
            ..
        })
    ));
    // A driver on the ground.
    expect(
        four_bar_with(
            FOUR_BAR_JOINTS,
            r#"[{"id":"base","joints":["O2","O4"],"ground":true},{"id":"L2","joints":["O2","A"]},{"id":"L3","joints":["A","B"]},{"id":"L4","joints":["O4","B"]}]"#,
            r#","drivers":[{"kind":"angle","link":"base"}]"#,
        )
        .as_bytes(),
        &["driver `base`", "is the ground"],
    );
    // A slider on its own link.
    expect(
        four_bar_with(
            FOUR_BAR_JOINTS,
            FOUR_BAR_LINKS,
            r#","sliders":[{"id":"s","joint":"B","on":"L3","through":"A","toward":"B"}]"#,
        )
        .as_bytes(),
        &["slider `s`", "own carrier `L3`"],
    );
    // A joint hanging from nothing.
    let joints = FOUR_BAR_JOINTS.replace("]", r#",{"id":"loose","x":9,"y":9}]"#);
    expect(
        four_bar_with(&joints, FOUR_BAR_LINKS, "").as_bytes(),
        &["joint `loose`", "not connected"],
    );
}

#[test]
fn angle_tie_cycle() {
    let v = r#"[{"id":"r1","r":6,"theta_deg":0},{"id":"r2","r":2,"theta_deg":"driven"},
        {"id":"r3","r":7,"theta_deg":{"tie":"r4","plus_deg":10}},{"id":"r4","r":9,"theta_deg":{"tie":"r3","plus_deg":5}}]"#;
    expect(
        loops_with(v, r#"[{"id":"1","terms":["+r2","+r3","-r4","-r1"]}]"#).as_bytes(),
        &["vector `r3`", "cycle"],
    );
}

#[test]
fn driven_without_a_driver_and_bad_values() {
    let v = VECTORS.replace(
        r#""theta_deg":"unknown"},{"id":"r4""#,
        r#""theta_deg":"driven"},{"id":"r4""#,
    );
    expect(
        loops_with(&v, r#"[{"id":"1","terms":["+r2","+r3","-r4","-r1"]}]"#).as_bytes(),
        &["vector `r3`", "no angle driver"],
    );
    let v = VECTORS.replace(r#""theta_deg":0}"#, r#""theta_deg":[1,2]}"#);
    expect(
        loops_with(&v, r#"[{"id":"1","terms":["+r2","+r3","-r4","-r1"]}]"#).as_bytes(),
        &["vector `r1`", "theta_deg", "[1,2]"],
    );
    expect(
        br#"{"form":"truss","joints":[],"links":[]}"#,
        &["unknown form `truss`"],
    );
}

#[test]
fn deeply_nested_json_is_an_error_not_a_stack_overflow() {
    for field in ["joints", "description", "nested"] {
        let text = format!("{{\"{field}\": {}{}}}", "[".repeat(100_000), "]".repeat(100_000));
        expect(text.as_bytes(), &["line 1, column"]);
    }
}

/// A loop-form mobility error names what makes the count wrong: an unknown in no loop, a vector
/// whose +v and −v cancel, a loop of fixed vectors that does not close, a loop with one unknown.
#[test]
fn loop_form_mobility_errors_name_the_culprit() {
    let loops = r#"[{"id":"1","terms":["+r2","+r3","-r4","-r1"]}]"#;
    let extra = VECTORS.replace(
        r#"{"id":"r1""#,
        r#"{"id":"r5","r":2,"theta_deg":"unknown"},{"id":"r1""#,
    );
    expect(
        loops_with(&extra, loops).as_bytes(),
        &["mobility is 2", "r5", "is in no loop"],
    );
    expect(
        loops_with(
            &extra,
            r#"[{"id":"1","terms":["+r2","+r3","-r4","-r1","+r5","-r5"]}]"#,
        )
        .as_bytes(),
        &["mobility is 2", "(of r5)", "loop 1 has +r5 and −r5, which cancel"],
    );
    let closed_by_r6 = VECTORS.replace(r#"{"id":"r1""#, r#"{"id":"r6","r":5,"theta_deg":180},{"id":"r1""#);
    expect(
        loops_with(
            &closed_by_r6,
            r#"[{"id":"1","terms":["+r2","+r3","-r4","-r1"]},{"id":"2","terms":["+r1","+r6"]}]"#,
        )
        .as_bytes(),
        &["mobility is -1", "loop 2 has no unknown", "miss closing by 1.0"],
    );
    let one_unknown = VECTORS.replace(r#""theta_deg":"unknown"}]"#, r#""theta_deg":131.8}]"#);
    expect(
        loops_with(&one_unknown, loops).as_bytes(),
        &["mobility is 0", "loop 1 has one unknown"],
    );
}

/// 100 plates over the same 1 000 joints (0.9 MB, 100 000 vectors to be) are refused at once, by
/// the joints the links list, before any vector or loop is built (they took 2 GB and 15 s).
#[test]
fn plates_listing_more_joints_than_the_item_limit_are_refused_at_once() {
    let joints: Vec<String> = (0..1000)
        .map(|i| {
            format!(
                r#"{{"id":"J{i}","x":{},"y":{},"ground":{}}}"#,
                i as f64 * 0.5,
                (i % 7) as f64,
                i < 2
            )
        })
        .collect();
    let list: Vec<String> = (0..1000).map(|i| format!("\"J{i}\"")).collect();
    let links: Vec<String> = (0..100)
        .map(|k| format!(r#"{{"id":"P{k}","joints":[{}]}}"#, list.join(",")))
        .collect();
    let text = format!(
        r#"{{"joints":[{}],"links":[{}]}}"#,
        joints.join(","),
        links.join(",")
    );
    // Refused by the count of the vectors the links would make, before any is built.
    expect(
        text.as_bytes(),
        &["too large", "vectors the links make", "99900 > 20000"],
    );
}
