//! Every fuzz reproducer replayed through the properties the fuzz targets check (the same source,
//! `fuzz/properties.rs`): the files in `fuzz/regressions/` (reproducers kept after their fixes) and
//! any crash a fuzz run left in `fuzz/artifacts/<target>/`, each through all three properties; the
//! shipped examples and the bad-input corpus too, as a floor of inputs that must pass.
#![allow(clippy::unwrap_used)]

#[path = "../../../../fuzz/properties.rs"]
mod properties;

use std::path::{Path, PathBuf};

/// A fuzz target's property: panics where it fails.
type Property = fn(&[u8]);

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The files directly in `dir` (none when it does not exist), sorted.
fn files_in(dir: &Path) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    out.sort();
    out
}

#[test]
fn every_fuzz_reproducer_passes_every_property() {
    let root = workspace();
    let mut inputs = files_in(&root.join("fuzz/regressions"));
    let regressions = inputs.len();
    for target in ["parse", "solve", "convert"] {
        inputs.extend(files_in(&root.join("fuzz/artifacts").join(target)));
    }
    inputs.extend(files_in(&root.join("assets/examples")));
    inputs.extend(files_in(&root.join("tests/bad-inputs")));
    assert!(regressions >= 4, "the regressions are missing: {regressions}");
    let properties: [(&str, Property); 3] = [
        ("parse", properties::parse),
        ("solve", properties::solve),
        ("convert", properties::convert),
    ];
    let mut failed = Vec::new();
    for path in &inputs {
        let bytes = std::fs::read(path).unwrap();
        for (name, property) in properties {
            if std::panic::catch_unwind(|| property(&bytes)).is_err() {
                failed.push(format!("{name}: {}", path.display()));
            }
        }
    }
    assert!(
        failed.is_empty(),
        "{} of {} inputs fail:\n{}",
        failed.len(),
        inputs.len(),
        failed.join("\n")
    );
}
