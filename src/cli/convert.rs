//! `nbar convert`: a mechanism file written in the other form (sketch to loop, loop to sketch), to
//! standard output, a new file, or the input itself atomically.

use std::path::Path;

use anyhow::{Context, bail};
use nbar_solver::MechanismFile;

use super::args::Form;
use super::input::{Loaded, load};
use super::output::write_all_or_nothing;
use crate::safety::check_outputs;

/// Converts the file at `path` to the form `to`.
pub(super) fn convert(path: &Path, to: Form, output: Option<&Path>, in_place: bool) -> anyhow::Result<()> {
    let output = match (output, in_place) {
        (Some(_), true) => bail!("--in-place writes the input file itself; leave out --output"),
        (None, true) => Some(path),
        (Some(out), false) => {
            check_outputs(&[path], &[("--output", out)])?;
            Some(out)
        }
        (None, false) => None,
    };
    let Loaded { mechanism: m, .. } = load(Some(path))?;
    let file = match to {
        Form::Loop => MechanismFile::Loops(m.to_loop_file()),
        Form::Sketch => MechanismFile::Sketch(m.to_sketch().with_context(|| format!("{}", path.display()))?),
    };
    let text = file.to_json();
    write_all_or_nothing(&[(output.unwrap_or(Path::new("-")), text.into_bytes())])
}
