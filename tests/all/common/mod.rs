//! Helpers shared by the end-to-end tests of the `nbar` binary.
#![allow(dead_code, clippy::unwrap_used)]

use std::process::{Command, Output};

/// Runs the built `nbar` in the repository root.
pub fn nbar(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nbar"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// Standard output and standard error as text.
pub fn text(o: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}
