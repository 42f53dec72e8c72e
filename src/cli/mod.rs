//! The `nbar` command line: its arguments ([`Cli`]), the commands (a file each: `check`,
//! `simulate`, `render`, `synthesize`, `convert`), their shared input and outputs, and [`run`], which carries one
//! out in-process (so that the CLI fuzz test can call it a million times without a process each).

mod args;
mod check;
mod convert;
mod input;
mod interference;
mod output;
mod render;
mod report;
mod simulate;
mod synthesize;
mod tolerance;

use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;
use clap::{Parser, Subcommand};

use crate::safety;
use args::{Form, RenderArgs, SimulateArgs};

/// Planar-linkage kinematics by closed-loop vector equations.
#[derive(Parser)]
#[command(name = "nbar", version, about)]
pub struct Cli {
    /// Without a command: opens the sketcher.
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Opens the interactive sketcher (the default): on FILE, else on the autosaved sketch, else on
    /// the default four-bar.
    Gui {
        /// A mechanism file (sketch or loop form).
        file: Option<PathBuf>,
    },
    /// Reads a mechanism file and prints its joints, links, loops, mobility, solve plan and the state
    /// at the initial input; exits non-zero if it cannot be solved.
    Check {
        /// A mechanism file (sketch or loop form); omit for the default four-bar.
        file: Option<PathBuf>,
        /// Also print every joint's tolerance band over one turn of the run, with every hole
        /// (joint and point coordinate) within ±T and every link length within ±T; without T,
        /// the file's own `tolerances`.
        #[arg(long, value_name = "T", num_args = 0..=1)]
        tolerance: Option<Option<f64>>,
        /// The link lengths' tolerance, when it is not --tolerance's (0: holes only).
        #[arg(long, value_name = "T", requires = "tolerance")]
        length_tolerance: Option<f64>,
        /// Also check interference over one turn of the run: the least clearance of every pair of
        /// links on one layer and of every pin against the links it passes, and the first contact,
        /// with the file's `shapes` (widths, pin radii, layers) or as drawn.
        #[arg(long)]
        interference: bool,
        /// With --tolerance: also write every joint's band at every step of the turn to OUT, as
        /// CSV (`step, t`, then each joint's `x, y, worst, rss`) or, for a `.json` name, JSON.
        #[arg(long, value_name = "OUT", requires = "tolerance")]
        bands: Option<PathBuf>,
    },
    /// Runs the mechanism over time (or sweeps its first driver) and writes every vector's r, θ, v, ω,
    /// a, α and every joint's position, velocity and acceleration per step.
    Simulate(SimulateArgs),
    /// Draws the mechanism at one step of a turn of its driver as an SVG vector drawing.
    Render(RenderArgs),
    /// Finds four-bars whose coupler point passes through a spec's targets (dimensional synthesis)
    /// and writes the ranked designs as sketch files with a summary.json; exits 3 when none is
    /// feasible (the best is still written).
    Synthesize(synthesize::SynthesizeArgs),
    /// Writes a design report: one self-contained HTML page with the mechanism drawn with its
    /// dimensions, its mobility, Grashof class and configurations, its motion, the driver's effort
    /// and transmission angles, the limits, each pin's largest force, interference clearances,
    /// tolerance bands and the file it was made from.
    Report {
        /// The mechanism file.
        file: PathBuf,
        /// Where to write the page (`-`: standard output).
        #[arg(long, value_name = "OUT")]
        html: PathBuf,
        /// Steps of the turn studied.
        #[arg(long, default_value_t = 360)]
        steps: usize,
        /// Replace OUT when it exists.
        #[arg(long)]
        force: bool,
    },
    /// Converts a mechanism file between the sketch form and the loop form.
    Convert {
        /// The mechanism file.
        file: PathBuf,
        /// The form to write.
        #[arg(long, value_enum)]
        to: Form,
        /// Where to write it (default: standard output; `-` is standard output too). Never the input
        /// file itself: see --in-place.
        #[arg(long, short)]
        output: Option<PathBuf>,
        /// Replace the input file with the converted one (atomically).
        #[arg(long)]
        in_place: bool,
    },
}

/// The process's entry: parses the arguments (clap prints usage errors and exits 2), catches
/// SIGINT/SIGTERM for the commands that write files, runs the command and prints its error with the
/// whole cause chain. Exit status: 0, 1 on an error, 2 for a run stopped at a limit, 130 when
/// interrupted.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    if !matches!(cli.command, None | Some(Command::Gui { .. })) {
        safety::catch_interrupts();
    }
    report(execute(cli))
}

/// Parses `args` (the first is the program's name) and carries out the command in this process,
/// as `main` does but without exiting on a usage error and without catching signals: what the CLI
/// fuzz test calls. The sketcher (`gui`, or no command) is refused here: it opens a window.
///
/// # Errors
/// When the arguments do not parse, or the command fails (a bad file, a failed solve, an output that cannot be written).
pub fn run<I, T>(args: I) -> anyhow::Result<ExitCode>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = Cli::try_parse_from(args)?;
    if matches!(cli.command, None | Some(Command::Gui { .. })) {
        bail!("the sketcher is not run in-process");
    }
    execute(cli)
}

fn execute(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command.unwrap_or(Command::Gui { file: None }) {
        #[cfg(feature = "gui")]
        Command::Gui { file } => nbar_app::native::run_native(file.as_deref())
            .map_err(anyhow::Error::from)
            .map(|()| ExitCode::SUCCESS),
        #[cfg(not(feature = "gui"))]
        Command::Gui { .. } => {
            bail!(
                "this nbar was built without the sketcher (the `gui` feature): use check, simulate, render or convert"
            )
        }
        Command::Check {
            file,
            tolerance,
            length_tolerance,
            interference,
            bands,
        } => {
            let asked = tolerance.map(|t| t.map(|t| (t, length_tolerance.unwrap_or(t))));
            check::check(file.as_deref(), asked, interference, bands.as_deref()).map(|()| ExitCode::SUCCESS)
        }
        Command::Simulate(args) => simulate::simulate(&args),
        Command::Render(args) => render::render(&args).map(|()| ExitCode::SUCCESS),
        Command::Synthesize(args) => synthesize::synthesize(&args),
        Command::Report {
            file,
            html,
            steps,
            force,
        } => report::write_report(&file, &html, steps, force).map(|()| ExitCode::SUCCESS),
        Command::Convert {
            file,
            to,
            output,
            in_place,
        } => convert::convert(&file, to, output.as_deref(), in_place).map(|()| ExitCode::SUCCESS),
    }
}

/// The exit status of a command's result, its error printed to standard error.
fn report(result: anyhow::Result<ExitCode>) -> ExitCode {
    match result {
        Ok(code) => code,
        Err(e) => {
            // Print the whole cause chain; a closed pipe is not worth a message.
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            {
                return ExitCode::SUCCESS;
            }
            if e.downcast_ref::<safety::Interrupted>().is_some() {
                eprintln!("nbar: {e}");
                return ExitCode::from(130);
            }
            eprint!("error: {e}");
            for cause in e.chain().skip(1) {
                eprint!(": {cause}");
            }
            eprintln!();
            ExitCode::FAILURE
        }
    }
}
