//! What every command reads: the mechanism file (its label for messages, the mechanism, its form,
//! its bytes), the link `--ground` names, and numbers and driver values as messages write them.

use std::path::Path;

use anyhow::{Context, bail};
use nbar_app::record;
use nbar_solver::{DriverTarget, Mechanism, MechanismFile};

/// A mechanism file read and built.
pub(super) struct Loaded {
    /// The file's path as messages name it (or `(default four-bar)`).
    pub(super) label: String,
    /// The mechanism built from it.
    pub(super) mechanism: Mechanism,
    /// `sketch` or `loop`.
    pub(super) form: &'static str,
    /// The file's bytes (empty for the default four-bar), recorded into MCAP files.
    pub(super) bytes: Vec<u8>,
}

/// Reads and builds a mechanism (the default four-bar without a path), the file's bytes read once
/// (a FIFO cannot be read twice).
pub(super) fn load(path: Option<&Path>) -> anyhow::Result<Loaded> {
    let Some(path) = path else {
        return Ok(Loaded {
            label: "(default four-bar)".into(),
            mechanism: Mechanism::default_four_bar(),
            form: "sketch",
            bytes: Vec::new(),
        });
    };
    let bytes = record::read_input(path).with_context(|| format!("cannot read {}", path.display()))?;
    let file = MechanismFile::from_bytes(&bytes).with_context(|| format!("{}", path.display()))?;
    let form = match file {
        MechanismFile::Sketch(_) => "sketch",
        MechanismFile::Loops(_) => "loop",
    };
    let mechanism = Mechanism::from_file(&file).with_context(|| format!("{}", path.display()))?;
    Ok(Loaded {
        label: path.display().to_string(),
        mechanism,
        form,
        bytes,
    })
}

/// A point for a message: `(x, y)`, each as [`fmt`] writes it.
pub(super) fn fmt_point(x: f64, y: f64) -> String {
    format!("({}, {})", fmt(x), fmt(y))
}

/// A number for a message: 10 decimals, with -0 and rounding residue below 1e-13 shown as 0.
pub(super) fn fmt(x: f64) -> String {
    // Trim −0 and tiny rounding residue for reading; the numbers keep 10 significant digits.
    let x = if x.abs() < 1e-13 { 0.0 } else { x };
    format!("{x:.10}")
}

/// A driver's value for a message: `θ = …°` for an angle, `s = …` for a length.
pub(super) fn driver_value(driver: &nbar_solver::Driver, value: f64) -> String {
    match driver.target {
        DriverTarget::Angle(_) => format!("θ = {:.9}°", value.to_degrees()),
        DriverTarget::Path { .. } if driver.is_angle() => format!("ψ = {:.9}°", value.to_degrees()),
        DriverTarget::Length(_) | DriverTarget::Path { .. } => format!("s = {value:.9}"),
    }
}

/// The link named by `--ground` (`ground` itself leaves the frame as it is), or an error listing the
/// links.
pub(super) fn ground_link(sys: &nbar_solver::LoopSystem, name: &str) -> anyhow::Result<nbar_solver::Body> {
    match sys.body(name) {
        Some(b) => Ok(b),
        _ => bail!(
            "--ground {name}: no such link; the links are {}",
            sys.inversions()
                .iter()
                .map(|b| b.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
