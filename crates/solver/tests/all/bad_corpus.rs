//! The bad-input corpus in `tests/bad-inputs/`: every file gives a typed error whose message names the
//! problem (the text listed for it in `EXPECTED`), never a panic, with the process's peak
//! memory bounded. Plus one generated file of 10⁵ links, too large to keep in the repository.
#![allow(clippy::unwrap_used)]

use nbar_solver::Mechanism;

fn corpus_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad-inputs")
}

/// Reads, plans and solves; returns the error message.
fn error_of(bytes: &[u8]) -> String {
    match Mechanism::from_bytes(bytes) {
        Err(e) => e.to_string(),
        Ok(m) => match m.initial_state() {
            Err(e) => e.to_string(),
            Ok(_) => panic!("accepted"),
        },
    }
}

fn check(name: &str, bytes: &[u8], expected: &str) {
    let result = std::panic::catch_unwind(|| error_of(bytes));
    let msg = result.unwrap_or_else(|_| panic!("{name}: panicked"));
    assert!(
        msg.contains(expected),
        "{name}: {msg:?} does not say {expected:?}"
    );
}

#[test]
fn every_bad_input_gives_a_clear_error() {
    let expected = std::fs::read_to_string(corpus_dir().join("EXPECTED")).unwrap();
    let mut count = 0;
    for line in expected
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
    {
        let (file, text) = line.split_once('\t').unwrap();
        let bytes = std::fs::read(corpus_dir().join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        check(file, &bytes, text);
        count += 1;
    }
    let files = std::fs::read_dir(corpus_dir())
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "json")
        })
        .count();
    assert_eq!(count, files, "every corpus file is listed in EXPECTED");
    assert!(count >= 40, "{count} files");
    assert_bounded_memory();
}

/// The process's peak resident memory stays far below what a runaway parse would take (the largest
/// corpus file is 200 kB; 10⁵ links are 7.6 MB of text).
fn assert_bounded_memory() {
    #[cfg(target_os = "linux")]
    {
        let status = std::fs::read_to_string("/proc/self/status").unwrap();
        let kb: u64 = status
            .lines()
            .find_map(|l| l.strip_prefix("VmHWM:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
            .unwrap();
        assert!(kb < 512 * 1024, "peak memory {kb} kB");
    }
}

#[test]
fn a_hundred_thousand_links_is_refused_quickly() {
    let n = 100_000;
    let mut text = String::from(r#"{"joints":[{"id":"g","x":0,"y":0,"ground":true}"#);
    for i in 0..n {
        text.push_str(&format!(r#",{{"id":"j{i}","x":{},"y":0}}"#, i + 1));
    }
    text.push_str(r#"],"links":["#);
    for i in 0..n {
        let from = if i == 0 {
            "g".to_string()
        } else {
            format!("j{}", i - 1)
        };
        text.push_str(&format!(
            r#"{}{{"id":"l{i}","joints":["{from}","j{i}"]}}"#,
            if i == 0 { "" } else { "," }
        ));
    }
    text.push_str("]}");
    check("10⁵ links", text.as_bytes(), "too large: joints (100001 > 20000)");
    assert_bounded_memory();
}
