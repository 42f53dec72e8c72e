//! `nbar report FILE --html OUT`: the design report, one self-contained HTML page (see
//! `nbar_app::report`), written atomically; an existing OUT is replaced only with `--force`.

use std::path::Path;

use anyhow::{Context, bail};
use nbar_app::report::{ReportOptions, report};

use super::input::load;
use super::output::write_all_or_nothing;
use crate::safety::{check_interrupt, check_outputs, is_stdout};

/// Writes the report of the mechanism at `file` to `out` (`-`: standard output), over one turn of
/// `steps` steps.
pub(super) fn write_report(file: &Path, out: &Path, steps: usize, force: bool) -> anyhow::Result<()> {
    check_outputs(&[file], &[("--html", out)])?;
    if !is_stdout(out) && out.exists() && !force {
        bail!(
            "--html {}: the file exists; nbar replaces it only with --force",
            out.display()
        );
    }
    if steps == 0 {
        bail!("--steps must be at least 1");
    }
    let loaded = load(Some(file))?;
    let input = String::from_utf8_lossy(&loaded.bytes);
    let options = ReportOptions {
        steps: Some(steps),
        source: loaded.label.clone(),
        ..ReportOptions::default()
    };
    let made = report(&loaded.mechanism, &input, &options).with_context(|| loaded.label.clone())?;
    check_interrupt()?;
    if is_stdout(out) {
        use std::io::Write;
        let mut stdout = std::io::stdout().lock();
        stdout.write_all(made.html.as_bytes())?;
        return Ok(stdout.flush()?);
    }
    write_all_or_nothing(&[(out, made.html.into_bytes())])
}
