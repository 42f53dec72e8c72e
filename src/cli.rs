//! The `nbar` command line: its arguments ([`Cli`]), the commands, and [`run`], which carries one
//! out in-process (so that the CLI fuzz test can call it a million times without a process each).

use std::ffi::OsString;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::safety::{self, check_interrupt, check_outputs, is_stdout};
use anyhow::{Context, bail};
use clap::{Parser, Subcommand, ValueEnum};
use nbar_app::record::{self, AtomicFile, CsvRecorder, JsonRecorder, McapRecorder, Recorder};
use nbar_app::render::{AnimationEncoder, AnimationFormat, Film};

use nbar_solver::{
    AtChangePoint, DriverTarget, Event, Frame, Mechanism, MechanismFile, OnLimit, Schedule, Simulation,
    SimulationOptions, State, Unknown,
};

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
    },
    /// Runs the mechanism over time (or sweeps its first driver) and writes every vector's r, θ, v, ω,
    /// a, α and every joint's position, velocity and acceleration per step.
    Simulate(SimulateArgs),
    /// Draws the mechanism at one step of a turn of its driver as an SVG vector drawing.
    Render(RenderArgs),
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

#[derive(Clone, Copy, ValueEnum)]
enum ContourChoice {
    /// Angular velocity.
    Omega,
    /// Angular acceleration.
    Alpha,
    /// Speed |v|.
    V,
    /// Acceleration magnitude |a|.
    A,
    /// The largest pin force on each link (kinetostatics from the file's `dynamics`).
    Force,
}

#[derive(Clone, Copy, ValueEnum)]
enum MapChoice {
    /// The paper's scale: blue (low), green, orange, red (high).
    Paper,
    /// Turbo, a perceptual rainbow.
    Turbo,
}

#[derive(Clone, Copy, ValueEnum)]
enum ThemeChoice {
    /// Dark on white.
    Light,
    /// Light on near-black.
    Dark,
}

#[derive(clap::Args)]
struct RenderArgs {
    /// The mechanism file.
    file: PathBuf,
    /// Write the drawing here as SVG (no GPU needed; `-`: standard output).
    #[arg(long, value_name = "OUT", required_unless_present_any = ["png", "gif", "apng", "dxf"])]
    svg: Option<PathBuf>,
    /// Write the drawing here as PNG, rendered off-screen on the GPU (or Mesa's lavapipe).
    #[arg(long, value_name = "OUT")]
    png: Option<PathBuf>,
    /// Write the drawing here as DXF for fabrication (R12: link outlines, pin holes, ground, rails,
    /// traces and labels on layers of their own, in the file's units; no GPU needed).
    #[arg(long, value_name = "OUT")]
    dxf: Option<PathBuf>,
    /// Write an animation of the run here as an animated GIF, looping forever (every drawing flag
    /// applies; the colour range and the view are the whole run's).
    #[arg(long, value_name = "OUT")]
    gif: Option<PathBuf>,
    /// Write the same animation here as an animated PNG (lossless).
    #[arg(long, value_name = "OUT")]
    apng: Option<PathBuf>,
    /// Frames a second of the run's time, for --gif and --apng.
    #[arg(long, default_value_t = 30.0, value_name = "N")]
    fps: f64,
    /// Turns of the first driver an animation shows (the last frame is one step before the first
    /// comes round again, so a crank's animation loops seamlessly).
    #[arg(long, default_value_t = 1.0, value_name = "N")]
    turns: f64,
    /// Image size in pixels, WxH.
    #[arg(long, default_value = "800x600", value_name = "WxH")]
    size: String,
    /// Draw step K of a turn of the first driver in 360 steps (0 is the initial state).
    #[arg(long, value_name = "K", conflicts_with = "angle")]
    step: Option<usize>,
    /// Draw the mechanism with its first driver at this angle (degrees).
    #[arg(long, value_name = "DEG")]
    angle: Option<f64>,
    /// Colour the links by a quantity.
    #[arg(long, value_enum)]
    contour: Option<ContourChoice>,
    /// One colour per link (the default with --contour).
    #[arg(long, conflicts_with = "gradient")]
    per_link: bool,
    /// A gradient along each link from its joints' values (|v| and |a|).
    #[arg(long)]
    gradient: bool,
    /// The colour map.
    #[arg(long, value_enum, default_value = "paper")]
    map: MapChoice,
    /// Draw the other configurations at the same input as faint ghosts: the nearest two (see
    /// --ghosts).
    #[arg(long)]
    all_configurations: bool,
    /// How many ghosts --all-configurations draws, the nearest first: a number, or `all`
    /// (implies --all-configurations).
    #[arg(long, value_name = "N|all", value_parser = parse_ghosts)]
    ghosts: Option<usize>,
    /// Leave the joints' names off.
    #[arg(long)]
    no_joint_labels: bool,
    /// Name the links.
    #[arg(long)]
    link_labels: bool,
    /// Write each binary link's length beside it, like a drawing's dimensions.
    #[arg(long)]
    dimensions: bool,
    /// A scale bar of a round length (in the file's units) at the foot of the picture.
    #[arg(long)]
    scale_bar: bool,
    /// Draw with this link as the ground (kinematic inversion).
    #[arg(long, value_name = "LINK")]
    ground: Option<String>,
    /// Trace these joints over the turn.
    #[arg(long, value_name = "JOINT", num_args = 1..)]
    trace: Vec<String>,
    /// Velocity arrows at the joints (green), the fastest a quarter of the mechanism's size.
    #[arg(long)]
    arrows: bool,
    /// Acceleration arrows at the joints (orange), scaled the same way.
    #[arg(long)]
    acceleration_arrows: bool,
    /// Light or dark.
    #[arg(long, value_enum, default_value = "light")]
    theme: ThemeChoice,
    /// Mark the instant centres of these pairs of bodies (`1:3,2:4`, by number — the ground is 1, as
    /// `nbar check` lists them — or name; `all`), labelled I₁₃…; without a value, every pair that is not
    /// a pin or a slide. Centres at infinity or beyond four sizes of the mechanism are not drawn.
    #[arg(long, value_name = "PAIRS", num_args = 0..=1, default_missing_value = "secondary")]
    centres: Option<String>,
    /// Draw the fixed and moving centrodes of those pairs over the turn (the fixed one solid, the
    /// moving one, carried by the second body, lighter).
    #[arg(long)]
    centrodes: bool,
    /// Draw each pin's force (kinetostatics from the file's `dynamics`) as a red arrow: the bearing
    /// load at a ground pivot, the force on the first body at a moving pin; the largest a quarter
    /// of the mechanism's size.
    #[arg(long)]
    forces: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum Form {
    /// Joints, links, sliders, drivers.
    Sketch,
    /// Vectors and loops.
    Loop,
}

#[derive(Clone, Copy, ValueEnum)]
enum LimitChoice {
    /// End the run at the limit with a message (exit status 2).
    Stop,
    /// Rock the driver back.
    Reverse,
}

#[derive(Clone, Copy, ValueEnum)]
enum ChangePointChoice {
    /// Follow the branch on which the velocities are continuous (a parallelogram stays one).
    Continue,
    /// Take the other branch (a parallelogram turns into an anti-parallelogram).
    Switch,
}

#[derive(clap::Args)]
struct SimulateArgs {
    /// The mechanism file (sketch or loop form).
    file: PathBuf,
    /// Steps after the initial state (default 360).
    #[arg(long)]
    steps: Option<usize>,
    /// Time step in seconds (default: 1/360 of a turn of the first driver, or 0.01 s).
    #[arg(long, conflicts_with = "sweep")]
    dt: Option<f64>,
    /// Sweep the first driver from FROM to TO (degrees, or length for a length driver) in the steps.
    #[arg(long, value_name = "FROM:TO", allow_hyphen_values = true)]
    sweep: Option<String>,
    /// Start in the K-th configuration listed by `nbar check` (0-based).
    #[arg(long, value_name = "K")]
    configuration: Option<usize>,
    /// Report the motion with this link as the ground (kinematic inversion).
    #[arg(long, value_name = "LINK")]
    ground: Option<String>,
    /// Solve at these times only (seconds, comma-separated, increasing): step k is at the k-th. The
    /// run starts from the sketch at t = 0 and follows the branch to the first time.
    #[arg(long, value_name = "T1,T2,…", conflicts_with_all = ["dt", "sweep", "steps", "times_file"])]
    times: Option<String>,
    /// As --times, the times read from a file (separated by commas, spaces or new lines; `#` starts a
    /// comment that runs to the end of its line).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["dt", "sweep", "steps"])]
    times_file: Option<PathBuf>,
    /// What to do when the driver reaches a limit (toggle) position.
    #[arg(long, value_enum, default_value = "stop")]
    on_limit: LimitChoice,
    /// Which branch to take where two branches meet (a change point: a parallelogram or kite with
    /// all its links in line).
    #[arg(long, value_enum, default_value = "continue")]
    at_change_point: ChangePointChoice,
    /// Write CSV here (`-`: standard output).
    #[arg(long, value_name = "OUT")]
    csv: Option<PathBuf>,
    /// Write JSON here (`-`: standard output).
    #[arg(long, value_name = "OUT")]
    json: Option<PathBuf>,
    /// Write an MCAP recording here (`-`: standard output); its chunks compressed with zstd.
    #[arg(long, value_name = "OUT")]
    mcap: Option<PathBuf>,
    /// Leave the MCAP recording's chunks uncompressed (larger, for readers without zstd).
    #[arg(long, requires = "mcap")]
    mcap_uncompressed: bool,
    /// Add the instant centres of these pairs of bodies to every output: `1:3,2:4` (bodies by number,
    /// the ground 1, as `nbar check` lists them) or by name (`ground:coupler`); every pair when given
    /// without a value.
    #[arg(long, value_name = "PAIRS", num_args = 0..=1, default_missing_value = "all")]
    centres: Option<String>,
    /// Add the forces to the CSV, JSON and MCAP outputs: each driver's effort, every pin's force on every
    /// body at it, slider normal forces and moments, spring tensions, damper forces, the mechanical
    /// advantage, the drivers' power and the kinetic energy (kinetostatics, from the file's
    /// `dynamics`); each step's power balance checked. MCAP's scene draws the pins' forces as arrows.
    #[arg(long)]
    forces: bool,
    /// With `--forces`: statics (the inertia terms off).
    #[arg(long, requires = "forces")]
    statics: bool,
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
        Command::Check { file } => check(file.as_deref()).map(|()| ExitCode::SUCCESS),
        Command::Simulate(args) => simulate(&args),
        Command::Render(args) => render(&args).map(|()| ExitCode::SUCCESS),
        Command::Convert {
            file,
            to,
            output,
            in_place,
        } => convert(&file, to, output.as_deref(), in_place).map(|()| ExitCode::SUCCESS),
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

/// Reads and builds a mechanism (the default four-bar without a path): its label for messages, the
/// mechanism, its form, and the file's bytes, read once (a FIFO cannot be read twice).
fn load(path: Option<&Path>) -> anyhow::Result<(String, Mechanism, &'static str, Vec<u8>)> {
    let Some(path) = path else {
        return Ok((
            "(default four-bar)".into(),
            Mechanism::default_four_bar(),
            "sketch",
            Vec::new(),
        ));
    };
    let bytes = record::read_input(path).with_context(|| format!("cannot read {}", path.display()))?;
    let file = MechanismFile::from_bytes(&bytes).with_context(|| format!("{}", path.display()))?;
    let form = match file {
        MechanismFile::Sketch(_) => "sketch",
        MechanismFile::Loops(_) => "loop",
    };
    let mechanism = Mechanism::from_file(&file).with_context(|| format!("{}", path.display()))?;
    Ok((path.display().to_string(), mechanism, form, bytes))
}

/// A point for a message: `(x, y)`, each as [`fmt`] writes it.
fn fmt_point(x: f64, y: f64) -> String {
    format!("({}, {})", fmt(x), fmt(y))
}

fn fmt(x: f64) -> String {
    // Trim −0 and tiny rounding residue for reading; the numbers keep 10 significant digits.
    let x = if x.abs() < 1e-13 { 0.0 } else { x };
    format!("{x:.10}")
}

fn check(path: Option<&Path>) -> anyhow::Result<()> {
    use std::io::Write;
    let (label, m, form, _) = load(path)?;
    let sys = &m.system;
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "{label}: {} ({form} form)",
        sys.name.as_deref().unwrap_or("unnamed mechanism")
    )?;
    let grounds = sys.joints.iter().filter(|j| j.ground).count();
    writeln!(out, "joints: {} ({} ground)", sys.joints.len(), grounds)?;
    for j in &sys.joints {
        writeln!(
            out,
            "  {:<10} ({}, {}){}",
            j.name,
            fmt(j.seed.x),
            fmt(j.seed.y),
            if j.ground { "  ground" } else { "" }
        )?;
    }
    if let Some(s) = &m.sketch {
        writeln!(out, "links: {}", s.links.len())?;
        for l in &s.links {
            writeln!(
                out,
                "  {:<10} {}{}{}",
                l.id,
                l.joints.join("–"),
                if l.ground { "  ground" } else { "" },
                if l.extensible { "  extensible" } else { "" }
            )?;
        }
        if !s.sliders.is_empty() {
            writeln!(out, "sliders: {}", s.sliders.len())?;
            for sl in &s.sliders {
                writeln!(
                    out,
                    "  {:<10} joint {} on {} through {}",
                    sl.id, sl.joint, sl.on, sl.through
                )?;
            }
        }
    }
    writeln!(out, "loops: {}", sys.loops.len())?;
    for l in &sys.loops {
        let terms: Vec<String> = l
            .terms
            .iter()
            .map(|t| {
                format!(
                    "{}{}",
                    if t.sign < 0.0 { "−" } else { "+" },
                    sys.vectors[t.vector].name
                )
            })
            .collect();
        writeln!(out, "  loop {}: {} = 0", l.name, terms.join(" "))?;
    }
    writeln!(
        out,
        "mobility: {} ({} free variables − 2 × {} loops); drivers: {}",
        sys.mobility(),
        sys.free_variables(),
        sys.loops.len(),
        sys.drivers.len()
    )?;
    if let Some(sk) = &m.sketch {
        // Grübler–Kutzbach over the sketch: n bodies (the ground and every link), j₁ pin joints (a joint
        // shared by k bodies counts k − 1), j₂ sliders (a pin in a slot removes one freedom), and one
        // freedom back per extensible link.
        let bodies = sys.bodies();
        let n = bodies.len() as i64;
        let mut bodies_at = vec![0i64; sys.joints.len()];
        for b in &bodies {
            for &j in &b.joints {
                bodies_at[j] += 1;
            }
        }
        let j1: i64 = bodies_at.iter().map(|&k| (k - 1).max(0)).sum();
        let j2 = sk.sliders.len() as i64;
        let x = sk.links.iter().filter(|l| l.extensible).count() as i64;
        writeln!(
            out,
            "  Grübler–Kutzbach: 3(n − 1) − 2j₁ − j₂{} = 3·{} − 2·{j1} − {j2}{} = {}",
            if x > 0 { " + extensible" } else { "" },
            n - 1,
            if x > 0 { format!(" + {x}") } else { String::new() },
            3 * (n - 1) - 2 * j1 - j2 + x
        )?;
    }
    for d in &sys.drivers {
        match d.target {
            DriverTarget::Angle(a) => writeln!(
                out,
                "  driver {}: {} from {}°, ω = {} rad/s, α = {} rad/s²",
                d.name,
                sys.angles[a].name,
                fmt(d.value.to_degrees()),
                fmt(d.rate),
                fmt(d.accel)
            )?,
            DriverTarget::Length(l) => writeln!(
                out,
                "  driver {}: {} from {}, v = {}/s, a = {}/s²",
                d.name,
                sys.lengths[l].name,
                fmt(d.value),
                fmt(d.rate),
                fmt(d.accel)
            )?,
            DriverTarget::Path { angle, .. } => {
                let end = sys.vectors[sys.angles[angle].root].name.clone();
                let length_law = format!(
                    "s from {}, v = {}/s, a = {}/s²",
                    fmt(d.value),
                    fmt(d.rate),
                    fmt(d.accel)
                );
                let (what, law) = match &d.path {
                    Some(nbar_solver::EndPath::Points(spline)) => (
                        format!(
                            "the {} curve through {} points ({} long by its chords)",
                            if spline.closed { "closed" } else { "open" },
                            spline.points.len(),
                            fmt(spline.length())
                        ),
                        length_law,
                    ),
                    Some(nbar_solver::EndPath::Circle { centre, radius }) => (
                        format!(
                            "a circle of radius {} about {} from the base",
                            fmt(*radius),
                            fmt_point(centre.x, centre.y)
                        ),
                        format!(
                            "ψ from {}°, ω = {} rad/s, α = {} rad/s²",
                            fmt(d.value.to_degrees()),
                            fmt(d.rate),
                            fmt(d.accel)
                        ),
                    ),
                    Some(nbar_solver::EndPath::Line { start, dir }) => (
                        format!(
                            "a line at {}° through {} from the base",
                            fmt(dir.y.atan2(dir.x).to_degrees()),
                            fmt_point(start.x, start.y)
                        ),
                        length_law,
                    ),
                    None => (String::from("its path"), String::new()),
                };
                writeln!(out, "  driver {}: {end} along {what}, {law}", d.name)?
            }
        }
    }
    writeln!(out, "solve plan:")?;
    for (k, step) in m.plan.steps().iter().enumerate() {
        let unknowns: Vec<&str> = step
            .unknowns
            .iter()
            .map(|u| match *u {
                Unknown::Angle(a) => sys.angles[a].name.as_str(),
                Unknown::Length(l) => sys.lengths[l].name.as_str(),
            })
            .collect();
        let which = if step.block_loops.is_empty() {
            format!("loop {}", sys.loops[step.loop_index].name)
        } else {
            let names: Vec<&str> = step
                .block_loops
                .iter()
                .map(|&l| sys.loops[l].name.as_str())
                .collect();
            format!("loops {} together", names.join(", "))
        };
        writeln!(
            out,
            "  {}. {which}: position {}, velocity {}, acceleration {}; unknowns {}{}",
            k + 1,
            step.case.position_name(),
            step.case.velocity_name(),
            step.case.acceleration_name(),
            if unknowns.is_empty() {
                "none".to_string()
            } else {
                unknowns.join(", ")
            },
            if step.branch.is_some() { "; two roots" } else { "" }
        )?;
    }
    let state = m
        .initial_state()
        .with_context(|| format!("{label}: at the initial input"))?;
    let list = |configs: &[nbar_solver::Configuration]| {
        configs
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    match m.configurations(&m.initial_input()) {
        Ok(configs) => writeln!(
            out,
            "configurations at the start: {} [{}]; chosen: {}",
            configs.len(),
            list(&configs),
            state.configuration
        )?,
        Err(nbar_solver::PlanError::TooManyBranches(_)) => {
            let (first, n) = m.first_configurations(&m.initial_input(), 8);
            writeln!(
                out,
                "configurations at the start: up to 2^{n} ({n} two-root loops, too many to list); the first {}: [{}]; chosen: {}",
                first.len(),
                list(&first),
                state.configuration
            )?
        }
        Err(e) => return Err(anyhow::Error::new(e).context(label.clone())),
    }
    for fb in sys.four_bars() {
        writeln!(
            out,
            "four-bar loop {}: {} (ground {}, input {}, coupler {}, output {}); transmission angle at the start {:.6}°",
            sys.loops[fb.loop_index].name,
            fb.class,
            fmt(fb.lengths[0]),
            fmt(fb.lengths[1]),
            fmt(fb.lengths[2]),
            fmt(fb.lengths[3]),
            fb.transmission_angle(&state).to_degrees()
        )?;
    }
    let inversions: Vec<String> = sys.inversions().into_iter().map(|b| b.name).collect();
    writeln!(out, "inversions (--ground LINK): {}", inversions.join(", "))?;
    print_state(&mut out, &m, &state)?;
    print_centres(&mut out, sys, &state)?;
    if m.dynamics.is_some() {
        print_forces(&mut out, &m, &state).with_context(|| label.clone())?;
    }
    Ok(())
}

/// One row of a state table: a name and six right-aligned columns.
fn table_row(
    out: &mut impl std::io::Write,
    width: usize,
    name: &str,
    cells: [&str; 6],
) -> std::io::Result<()> {
    write!(out, "  {name:<width$}")?;
    for c in cells {
        write!(out, " {c:>16}")?;
    }
    writeln!(out)
}

fn print_state(out: &mut impl std::io::Write, m: &Mechanism, state: &State) -> std::io::Result<()> {
    let sys = &m.system;
    writeln!(out, "vectors at t = 0 (θ in degrees, ω in rad/s, α in rad/s²):")?;
    table_row(out, 12, "vector", ["r", "θ", "v", "ω", "a", "α"])?;
    for (v, s) in sys.vectors.iter().zip(&state.vectors) {
        let cells = [s.r, s.theta.to_degrees(), s.v, s.omega, s.a, s.alpha].map(fmt);
        table_row(out, 12, &v.name, cells.each_ref().map(|c| c.as_str()))?;
    }
    writeln!(out, "joints at t = 0:")?;
    table_row(out, 10, "joint", ["x", "y", "vx", "vy", "ax", "ay"])?;
    for (j, s) in sys.joints.iter().zip(&state.joints) {
        let cells = [s.p.x, s.p.y, s.v.x, s.v.y, s.a.x, s.a.y].map(fmt);
        table_row(out, 10, &j.name, cells.each_ref().map(|c| c.as_str()))?;
    }
    let [p, v, a] = m.plan.residuals(sys, state);
    writeln!(
        out,
        "loop-closure residuals: position {p:.2e}, velocity {v:.2e}, acceleration {a:.2e}"
    )?;
    Ok(())
}

fn convert(path: &Path, to: Form, output: Option<&Path>, in_place: bool) -> anyhow::Result<()> {
    let output = match (output, in_place) {
        (Some(_), true) => bail!("--in-place writes the input file itself; leave out --output"),
        (None, true) => Some(path),
        (Some(out), false) => {
            check_outputs(&[path], &[("--output", out)])?;
            Some(out)
        }
        (None, false) => None,
    };
    let (_, m, _, _) = load(Some(path))?;
    let file = match to {
        Form::Loop => MechanismFile::Loops(m.to_loop_file()),
        Form::Sketch => MechanismFile::Sketch(m.to_sketch().with_context(|| format!("{}", path.display()))?),
    };
    let text = file.to_json();
    write_all_or_nothing(&[(output.unwrap_or(Path::new("-")), text.into_bytes())])
}

/// Parses `FROM:TO`.
fn parse_sweep(s: &str) -> anyhow::Result<(f64, f64)> {
    let Some((a, b)) = s.split_once(':') else {
        bail!("--sweep wants FROM:TO, got `{s}`");
    };
    let parse = |x: &str| -> anyhow::Result<f64> {
        let v: f64 = x
            .trim()
            .parse()
            .with_context(|| format!("--sweep: `{x}` is not a number"))?;
        if !v.is_finite() {
            bail!("--sweep: `{x}` is not finite");
        }
        Ok(v)
    };
    Ok((parse(a)?, parse(b)?))
}

/// An output in progress: its recorder and, for a file, how to prepare it (flush and sync) and commit
/// it (rename it over its target). Every output of a command is prepared before any is committed.
struct Output<'a> {
    recorder: Box<dyn Recorder + 'a>,
    prepare: Option<Box<dyn FnMut() -> std::io::Result<()> + 'a>>,
    commit: Option<Box<dyn FnOnce() -> std::io::Result<()> + 'a>>,
}

/// An atomic file at `path` for a recorder: the writer, and the output's prepare and commit steps.
#[allow(clippy::type_complexity)]
fn file_output<'a>(
    path: &Path,
) -> anyhow::Result<(
    SharedFile,
    Box<dyn FnMut() -> std::io::Result<()> + 'a>,
    Box<dyn FnOnce() -> std::io::Result<()> + 'a>,
)> {
    let file = AtomicFile::create(path).with_context(|| format!("cannot write {}", path.display()))?;
    let cell = std::rc::Rc::new(std::cell::RefCell::new(Some(file)));
    let prepared = cell.clone();
    let committed = cell.clone();
    Ok((
        SharedFile(cell),
        Box::new(move || match prepared.borrow_mut().as_mut() {
            Some(f) => f.prepare(),
            None => Ok(()),
        }),
        Box::new(move || match committed.borrow_mut().take() {
            Some(f) => f.commit(),
            None => Ok(()),
        }),
    ))
}

fn simulate(args: &SimulateArgs) -> anyhow::Result<ExitCode> {
    let mut inputs = vec![args.file.as_path()];
    inputs.extend(args.times_file.as_deref());
    let outputs: Vec<(&str, &Path)> = [
        ("--csv", &args.csv),
        ("--json", &args.json),
        ("--mcap", &args.mcap),
    ]
    .into_iter()
    .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
    .collect();
    check_outputs(&inputs, &outputs)?;
    let (label, m, _, file_bytes) = load(Some(&args.file))?;
    let sys = &m.system;
    let Some(first) = sys.drivers.first() else {
        bail!("{label}: the mechanism has no driver to run");
    };
    let steps = args.steps.unwrap_or(360);
    let times = match (&args.times, &args.times_file) {
        (Some(list), _) => Some(parse_times(list).context("--times")?),
        (None, Some(path)) => {
            let bytes = record::read_input(path)
                .with_context(|| format!("--times-file: cannot read {}", path.display()))?;
            let text = String::from_utf8(bytes)
                .with_context(|| format!("--times-file {}: not a text file", path.display()))?;
            Some(parse_times(&text).with_context(|| format!("--times-file {}", path.display()))?)
        }
        (None, None) => None,
    };
    let schedule = match (&args.sweep, args.dt) {
        _ if times.is_some() => Schedule::Times(times.unwrap_or_default()),
        (Some(s), _) => {
            let (from, to) = parse_sweep(s)?;
            let (from, to) = if first.is_angle() {
                (from.to_radians(), to.to_radians())
            } else {
                (from, to)
            };
            Schedule::Sweep { from, to, steps }
        }
        (None, Some(dt)) => {
            if !(dt.is_finite() && dt > 0.0) {
                bail!("--dt must be a positive number of seconds, got {dt}");
            }
            Schedule::Time { dt, steps }
        }
        (None, None) => {
            let dt = m.turn_dt();
            if !(dt.is_finite() && dt > 0.0) {
                bail!(
                    "{label}: driver {} turns at ω = {:e} rad/s: a 360th of its turn takes {dt:e} s, which cannot be stepped; give --dt",
                    first.name,
                    first.rate
                );
            }
            Schedule::Time { dt, steps }
        }
    };
    let configuration = match args.configuration {
        None => None,
        Some(k) => {
            let all = m.configurations(&m.initial_input())?;
            match all.get(k) {
                Some(c) => Some(c.clone()),
                None => bail!(
                    "--configuration {k}: the mechanism has {} configurations at the start (0 to {})",
                    all.len(),
                    all.len().saturating_sub(1)
                ),
            }
        }
    };
    let ground = args
        .ground
        .as_deref()
        .map(|name| ground_link(sys, name))
        .transpose()?;
    let on_limit = match args.on_limit {
        LimitChoice::Stop => OnLimit::Stop,
        LimitChoice::Reverse => OnLimit::Reverse,
    };
    let at_change_point = match args.at_change_point {
        ChangePointChoice::Continue => AtChangePoint::Continue,
        ChangePointChoice::Switch => AtChangePoint::Switch,
    };
    let sweep = matches!(schedule, Schedule::Sweep { .. });
    let options = SimulationOptions {
        schedule,
        on_limit,
        configuration,
        at_change_point,
        start: None,
    };
    let mut sim = Simulation::new(&m, options).with_context(|| format!("{label}: at the initial input"))?;

    let file_name = args
        .file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    // What the outputs will take, against the free space where they go.
    let columns = record::columns(sys).len() as u64;
    let rows = sim.planned_steps() as u64 + 1;
    let estimates: Vec<(&str, &Path, u64)> = [(&args.csv, 0), (&args.json, 1), (&args.mcap, 2)]
        .into_iter()
        .filter_map(|(p, k)| {
            let (flag, per_column) = safety::BYTES_PER_COLUMN[k];
            p.as_deref()
                .map(|p| (flag, p, rows.saturating_mul(columns).saturating_mul(per_column)))
        })
        .collect();
    safety::check_space(&estimates)?;
    let centres = args
        .centres
        .as_deref()
        .map(|spec| centre_columns(sys, spec))
        .transpose()
        .with_context(|| format!("{label}: --centres"))?;
    let mut outputs: Vec<Output<'_>> = Vec::new();
    let m_ref = &m;
    let forces = args
        .forces
        .then(|| record::ForceColumns::new(&m, args.statics))
        .transpose()
        .with_context(|| format!("{label}: --forces"))?;
    if forces.is_some() && args.csv.is_none() && args.json.is_none() && args.mcap.is_none() {
        bail!(
            "{label}: --forces adds the forces to the CSV, JSON and MCAP outputs: give --csv, --json or --mcap"
        );
    }
    if let Some(path) = &args.csv {
        outputs.push(open_output(path, |w| {
            Ok(Box::new(CsvRecorder::with_forces(
                w,
                &m_ref.system,
                centres.clone(),
                forces.clone(),
            )?))
        })?);
    }
    if let Some(path) = &args.json {
        outputs.push(open_output(path, |w| {
            Ok(Box::new(JsonRecorder::with_forces(
                w,
                &m_ref.system,
                centres.clone(),
                forces.clone(),
            )?))
        })?);
    }
    if let Some(path) = &args.mcap {
        let bodies = sys.bodies();
        let how = nbar_app::record::McapOptions {
            sweep,
            compressed: !args.mcap_uncompressed,
            centres: centres.clone(),
            forces: forces.clone(),
        };
        if is_stdout(path) {
            // Standard output cannot seek: the recording streams, chunk by chunk.
            let out = std::io::BufWriter::new(std::io::stdout());
            let recorder = McapRecorder::streaming(out, m_ref, (&file_name, &file_bytes), how, bodies)?;
            outputs.push(Output {
                recorder: Box::new(recorder),
                prepare: None,
                commit: None,
            });
        } else {
            let (writer, prepare, commit) = file_output(path)?;
            let in_place = writer
                .0
                .borrow()
                .as_ref()
                .is_some_and(AtomicFile::writes_in_place);
            let recorder: Box<dyn Recorder> = if in_place {
                // A device or a FIFO cannot seek either: stream.
                Box::new(McapRecorder::streaming(
                    writer,
                    m_ref,
                    (&file_name, &file_bytes),
                    how.clone(),
                    bodies,
                )?)
            } else {
                Box::new(McapRecorder::new(
                    writer,
                    m_ref,
                    (&file_name, &file_bytes),
                    how,
                    bodies,
                )?)
            };
            outputs.push(Output {
                recorder,
                prepare: Some(prepare),
                commit: Some(commit),
            });
        }
    }

    let progress = if std::io::IsTerminal::is_terminal(&std::io::stderr()) && sim.planned_steps() >= 10_000 {
        let bar = indicatif::ProgressBar::new(sim.planned_steps() as u64);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "{elapsed_precise} [{wide_bar}] {pos}/{len} steps, {eta} left",
        ) {
            bar.set_style(style);
        }
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let frame_of = |s: &State| ground.as_ref().map(|g| Frame::of(sys, g, s));
    let write_step = |sim: &Simulation, outputs: &mut Vec<Output>| -> anyhow::Result<()> {
        let state = sim.state();
        let shown = match frame_of(state) {
            Some(f) => std::borrow::Cow::Owned(f.invert(state)),
            None => std::borrow::Cow::Borrowed(state),
        };
        for o in outputs.iter_mut() {
            o.recorder.record(sim.step(), sim.time(), sim.input(), &shown)?;
        }
        Ok(())
    };
    write_step(&sim, &mut outputs)?;
    let failure = loop {
        match sim.advance() {
            Ok(true) => {
                check_interrupt()?;
                write_step(&sim, &mut outputs)?;
                if sim.step() % 1024 == 0 {
                    progress.set_position(sim.step() as u64);
                }
            }
            Ok(false) => break None,
            Err(e) => break Some(e),
        }
    };
    progress.finish_and_clear();
    if let Some(e) = failure {
        // Outputs are dropped uncommitted: their temporary files are removed.
        return Err(anyhow::Error::new(e).context(format!("{label}: at step {}", sim.step() + 1)));
    }
    // All or nothing: every output finished and synced before any replaces its target.
    let mut commits = Vec::new();
    for o in outputs {
        o.recorder.finish(sim.events())?;
        if let Some(mut prepare) = o.prepare {
            prepare()?;
        }
        commits.extend(o.commit);
    }
    for commit in commits {
        commit()?;
    }
    let mut code = ExitCode::SUCCESS;
    for e in sim.events() {
        match e {
            Event::Limit {
                step, value, reason, ..
            } => {
                let value = driver_value(first, *value);
                // An end driven out of its chain's reach: the workspace's boundary.
                let why = match reason {
                    nbar_solver::SolveError::OutOfReach { end, .. } => {
                        format!(
                            " (the edge of the workspace: beyond it the free end `{end}` is out of reach)"
                        )
                    }
                    nbar_solver::SolveError::PastPathEnd { end, .. } => {
                        format!(" (the free end `{end}` is at the end of its path of points)")
                    }
                    _ => String::new(),
                };
                eprintln!(
                    "{label}: after step {step}, driver {} reached its limit at {value}{why}",
                    first.name
                );
                if matches!(on_limit, OnLimit::Stop) {
                    eprintln!(
                        "{label}: stopped at the limit (use --on-limit reverse to rock the driver back)"
                    );
                    code = ExitCode::from(2);
                } else if sweep {
                    eprintln!(
                        "{label}: stopped at the limit (a sweep always stops there; --on-limit reverse rocks the driver back in a run over time)"
                    );
                    code = ExitCode::from(2);
                }
            }
            Event::Reversed { step } => eprintln!("{label}: reversed the driver after step {step}"),
            Event::ChangePoint {
                step,
                value,
                from,
                to,
                taken,
                ..
            } => {
                let value = driver_value(first, *value);
                let branch = match taken {
                    AtChangePoint::Continue => "following the branch on which the velocities are continuous",
                    AtChangePoint::Switch => "taking the other branch (--at-change-point switch)",
                };
                let configuration = if from == to {
                    format!("configuration {from} kept")
                } else {
                    format!("configuration {from} → {to}")
                };
                eprintln!(
                    "{label}: change point at {value} before step {step}: two branches meet; {branch} ({configuration})"
                )
            }
            Event::Failed { value, reason, .. } => {
                let value = driver_value(first, *value);
                eprintln!("{label}: failed at {value}: {reason}")
            }
            _ => {}
        }
    }
    eprintln!("{label}: {} steps", sim.step());
    Ok(code)
}

/// The most pairs `--centres` takes without a list: beyond, the columns would dwarf the rest.
const MAX_CENTRE_PAIRS: usize = 1000;

/// The centre columns of `--centres SPEC`.
fn centre_columns(sys: &nbar_solver::LoopSystem, spec: &str) -> anyhow::Result<record::CentreColumns> {
    let columns = record::CentreColumns::new(sys, spec)?;
    if columns.names().len() > MAX_CENTRE_PAIRS {
        bail!(
            "the mechanism's bodies make {} pairs, more than {MAX_CENTRE_PAIRS} to record: name the pairs (--centres 1:3,2:4)",
            columns.names().len()
        );
    }
    Ok(columns)
}

/// Writes the forces at `state` (kinetostatics from the file's `dynamics`): each driver's effort,
/// every pin's force on each body at it, each slider's normal force and moment, each spring's
/// tension, each damper's force or torque, the mechanical advantage, the drivers' power against the power the motion needs, and the kinetic energy.
fn print_forces(out: &mut impl std::io::Write, m: &Mechanism, state: &State) -> anyhow::Result<()> {
    let sys = &m.system;
    let plan = m.force_plan(true).context("forces")?;
    let mut f = nbar_solver::forces::Forces::default();
    plan.solve_checked(sys, state, 0.0, &mut f)
        .context("forces at t = 0")?;
    writeln!(
        out,
        "forces at t = 0 (kinetostatics; {} unknown forces):",
        plan.unknowns()
    )?;
    for (d, e) in sys.drivers.iter().zip(&f.efforts) {
        let what = if d.is_angle() { "torque" } else { "force" };
        writeln!(out, "  driver {}: {what} {}", d.name, fmt(*e))?;
    }
    for (j, body, r) in &f.reactions {
        writeln!(
            out,
            "  pin {} on {}: ({}, {}), |F| = {}",
            sys.joints[*j].name,
            plan.body_name(*body),
            fmt(r.x),
            fmt(r.y),
            fmt(r.length())
        )?;
    }
    for (k, n, mo) in &f.sliders {
        writeln!(
            out,
            "  slider {}: normal force {}, moment {}",
            sys.vectors[*k].name,
            fmt(*n),
            fmt(*mo)
        )?;
    }
    for (s, t) in m.dynamics.iter().flat_map(|d| &d.springs).zip(&f.springs) {
        writeln!(out, "  spring {}: tension {}", s.id, fmt(*t))?;
    }
    for (d, x) in m.dynamics.iter().flat_map(|d| &d.dampers).zip(&f.dampers) {
        let what = if d.links.is_some() { "torque" } else { "force" };
        writeln!(out, "  damper {}: {what} {}", d.id, fmt(*x))?;
    }
    if let Some(ma) = f.mechanical_advantage {
        writeln!(out, "  mechanical advantage {}", fmt(ma))?;
    }
    writeln!(
        out,
        "  power in {} (the motion needs {}), kinetic energy {}",
        fmt(f.input_power),
        fmt(plan.power_needed(state, sys, 0.0)),
        fmt(f.kinetic_energy)
    )?;
    Ok(())
}

/// Writes the instant centres at `state`: each pair's label, bodies and point (or direction), the
/// primary ones (pins, slides) marked; at most `MAX_LISTED` pairs.
fn print_centres(
    out: &mut impl std::io::Write,
    sys: &nbar_solver::LoopSystem,
    state: &State,
) -> std::io::Result<()> {
    const MAX_LISTED: usize = 66;
    let centres = nbar_solver::Centres::new(sys);
    let bodies: Vec<String> = centres
        .bodies
        .iter()
        .enumerate()
        .map(|(k, b)| format!("{} {}", k + 1, b.name))
        .collect();
    writeln!(
        out,
        "instant centres at t = 0 ({} pairs of the bodies {}):",
        centres.pairs.len(),
        bodies.join(", ")
    )?;
    for k in 0..centres.pairs.len().min(MAX_LISTED) {
        let at = match centres.centre(k, state) {
            nbar_solver::InstantCentre::At(p) => format!("({}, {})", fmt(p.x), fmt(p.y)),
            nbar_solver::InstantCentre::Infinity(d) => {
                format!("at infinity, direction ({}, {})", fmt(d.x), fmt(d.y))
            }
            nbar_solver::InstantCentre::Undefined => "none: no relative motion at this instant".into(),
        };
        let primary = if centres.pairs[k].primary.is_some() {
            "  primary"
        } else {
            ""
        };
        writeln!(
            out,
            "  {:<8} {:<32} {at}{primary}",
            centres.label(k),
            centres.describe(sys, k)
        )?;
    }
    if centres.pairs.len() > MAX_LISTED {
        writeln!(
            out,
            "  … and {} more (nbar simulate --centres PAIRS records any of them)",
            centres.pairs.len() - MAX_LISTED
        )?;
    }
    Ok(())
}

/// The times of `--times` or `--times-file`: numbers separated by commas, spaces or new lines, `#`
/// to the end of a line a comment; they must increase (see [`nbar_solver::check_times`]).
fn parse_times(text: &str) -> anyhow::Result<Vec<f64>> {
    let mut times = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("");
        for word in line.split(|c: char| c == ',' || c.is_whitespace()) {
            if word.is_empty() {
                continue;
            }
            let t: f64 = word
                .parse()
                .map_err(|_| anyhow::anyhow!("line {}: `{word}` is not a number of seconds", n + 1))?;
            times.push(t);
        }
    }
    nbar_solver::check_times(&times).map_err(anyhow::Error::msg)?;
    Ok(times)
}

/// A driver's value for a message: `θ = …°` for an angle, `s = …` for a length.
fn driver_value(driver: &nbar_solver::Driver, value: f64) -> String {
    match driver.target {
        DriverTarget::Angle(_) => format!("θ = {:.9}°", value.to_degrees()),
        DriverTarget::Path { .. } if driver.is_angle() => format!("ψ = {:.9}°", value.to_degrees()),
        DriverTarget::Length(_) | DriverTarget::Path { .. } => format!("s = {value:.9}"),
    }
}

fn open_output<'a>(
    path: &Path,
    make: impl FnOnce(Box<dyn std::io::Write>) -> std::io::Result<Box<dyn Recorder + 'a>>,
) -> anyhow::Result<Output<'a>> {
    if is_stdout(path) {
        let out: Box<dyn std::io::Write> = Box::new(std::io::BufWriter::new(std::io::stdout()));
        return Ok(Output {
            recorder: make(out)?,
            prepare: None,
            commit: None,
        });
    }
    let (writer, prepare, commit) = file_output(path)?;
    Ok(Output {
        recorder: make(Box::new(writer))?,
        prepare: Some(prepare),
        commit: Some(commit),
    })
}

/// An atomic file shared between its recorder (which writes) and the commit (which renames it).
struct SharedFile(std::rc::Rc<std::cell::RefCell<Option<AtomicFile>>>);

impl std::io::Write for SharedFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.0.borrow_mut().as_mut() {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("output already committed")),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self.0.borrow_mut().as_mut() {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl std::io::Seek for SharedFile {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        match self.0.borrow_mut().as_mut() {
            Some(f) => f.seek(pos),
            None => Err(std::io::Error::other("output already committed")),
        }
    }
}

/// `--ghosts`: a count, or `all`.
fn parse_ghosts(s: &str) -> Result<usize, String> {
    match s {
        "all" => Ok(usize::MAX),
        n => n
            .parse()
            .map_err(|_| format!("`{n}` is not a number of ghosts or `all`")),
    }
}

fn parse_size(s: &str) -> anyhow::Result<[u32; 2]> {
    let Some((w, h)) = s.split_once(['x', 'X']) else {
        bail!("--size wants WxH, got `{s}`");
    };
    let parse = |x: &str| -> anyhow::Result<u32> {
        let v: u32 = x
            .trim()
            .parse()
            .with_context(|| format!("--size: `{x}` is not a whole number"))?;
        if !(16..=16384).contains(&v) {
            bail!("--size: {v} is outside 16 to 16384 pixels");
        }
        Ok(v)
    };
    Ok([parse(w)?, parse(h)?])
}

/// Writes each (path, bytes) — `-` is standard output — so that either every file is replaced or
/// none is: all are written and synced under temporary names first, then renamed.
fn write_all_or_nothing(outputs: &[(&Path, Vec<u8>)]) -> anyhow::Result<()> {
    use std::io::Write;
    let mut files = Vec::new();
    for (path, bytes) in outputs {
        if is_stdout(path) {
            continue;
        }
        let mut f = AtomicFile::create(path).with_context(|| format!("cannot write {}", path.display()))?;
        f.write_all(bytes)
            .and_then(|()| f.prepare())
            .with_context(|| format!("cannot write {}", path.display()))?;
        files.push((path, f));
    }
    for (path, bytes) in outputs {
        if is_stdout(path) {
            std::io::stdout().lock().write_all(bytes)?;
        }
    }
    for (path, f) in files {
        f.commit()
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

fn render(args: &RenderArgs) -> anyhow::Result<()> {
    use nbar_app::render::{FrameOptions, Theme, frame, svg};
    use nbar_solver::contour::{ColourMap, Quantity, Range};
    let outputs: Vec<(&str, &Path)> = [
        ("--svg", &args.svg),
        ("--png", &args.png),
        ("--gif", &args.gif),
        ("--apng", &args.apng),
        ("--dxf", &args.dxf),
    ]
    .into_iter()
    .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
    .collect();
    check_outputs(&[args.file.as_path()], &outputs)?;
    let (label, m, _, _) = load(Some(&args.file))?;
    let sys = &m.system;
    let size = parse_size(&args.size)?;
    let ground = args
        .ground
        .as_deref()
        .map(|name| ground_link(sys, name))
        .transpose()?;
    let traces: Vec<usize> = args
        .trace
        .iter()
        .map(|name| {
            sys.joint_index(name).with_context(|| {
                format!(
                    "--trace {name}: no such joint; the joints are {}",
                    sys.joints
                        .iter()
                        .map(|j| j.name.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })
        })
        .collect::<anyhow::Result<_>>()?;
    if args.angle.is_some_and(|deg| !deg.is_finite()) {
        bail!("--angle must be a number of degrees");
    }
    if let (Some(_), Some(d)) = (args.angle, sys.drivers.first())
        && matches!(d.target, DriverTarget::Length(_))
    {
        bail!(
            "--angle is in degrees, for an angle driver; {label}'s first driver {} is a length: use --step",
            d.name
        );
    }
    let contour = args.contour.map(|c| nbar_app::render::scene::ContourOptions {
        quantity: match c {
            ContourChoice::Omega => Quantity::Omega,
            ContourChoice::Alpha => Quantity::Alpha,
            ContourChoice::V => Quantity::Speed,
            ContourChoice::A => Quantity::Acceleration,
            ContourChoice::Force => Quantity::Force,
        },
        gradient: args.gradient,
        map: match args.map {
            MapChoice::Paper => ColourMap::Paper,
            MapChoice::Turbo => ColourMap::Turbo,
        },
        range: Range::Auto,
    });
    let theme = match args.theme {
        ThemeChoice::Light => Theme::Light,
        ThemeChoice::Dark => Theme::Dark,
    };
    let spec = match (&args.centres, args.centrodes) {
        (Some(spec), _) => Some(spec.as_str()),
        (None, true) => Some("secondary"),
        (None, false) => None,
    };
    let centres = spec
        .map(|spec| {
            let all = nbar_solver::Centres::new(sys);
            nbar_app::render::centres::chosen_pairs(&all, Some(spec))
        })
        .transpose()
        .with_context(|| format!("{label}: --centres"))?;
    let options = FrameOptions {
        size,
        step: args.step,
        angle: args.angle.map(f64::to_radians),
        contour,
        all_configurations: args.all_configurations || args.ghosts.is_some(),
        ghost_limit: args.ghosts,
        labels: nbar_app::render::scene::Labels {
            joints: !args.no_joint_labels,
            links: args.link_labels,
            dimensions: args.dimensions,
            scale_bar: args.scale_bar,
        },
        ground,
        traces,
        arrows: args.arrows,
        acceleration_arrows: args.acceleration_arrows,
        theme,
        centres,
        centrodes: args.centrodes,
        forces: args.forces,
    };
    let force_contour = matches!(args.contour, Some(ContourChoice::Force));
    if args.forces || force_contour {
        let what = if args.forces {
            "--forces"
        } else {
            "--contour force"
        };
        if m.dynamics.is_none() {
            bail!(
                "{label}: {what}: the file has no `dynamics` (masses, gravity, loads): there are no forces to draw"
            );
        }
        if force_contour && options.ground.is_some() {
            bail!("{label}: --contour force: the forces are the real ground's; draw them without --ground");
        }
        m.force_plan(true).with_context(|| format!("{label}: {what}"))?;
    }
    let (scene, camera) = frame(&m, &options).with_context(|| label.clone())?;
    // Both drawings are made before either is written, and written before either replaces its target.
    let mut drawings: Vec<(&Path, Vec<u8>)> = Vec::new();
    if let Some(out) = &args.svg {
        drawings.push((out, svg::to_svg(&scene, &camera).into_bytes()));
    }
    if let Some(out) = &args.dxf {
        drawings.push((out, nbar_app::render::dxf::to_dxf(&scene).into_bytes()));
    }
    let animations = [
        (&args.gif, AnimationFormat::Gif),
        (&args.apng, AnimationFormat::Apng),
    ];
    if args.png.is_some() || animations.iter().any(|(p, _)| p.is_some()) {
        use nbar_app::render::{gpu, readback};
        let device = gpu::Gpu::new()?;
        eprintln!("{label}: rendering on {}", device.describe());
        let mut renderer = gpu::Renderer::new(&device.device, &device.queue, gpu::OFFSCREEN_FORMAT);
        if let Some(out) = &args.png {
            let pixels = readback::render_offscreen(&device, &mut renderer, &scene, &camera)?;
            drawings.push((out, readback::encode_png(&pixels, camera.size)?));
        }
        let film = animations
            .iter()
            .any(|(p, _)| p.is_some())
            .then(|| Film::new(&m, &options, args.fps, args.turns))
            .transpose()
            .with_context(|| label.clone())?;
        for (out, format) in animations {
            if let (Some(out), Some(film)) = (out, &film) {
                let bytes =
                    animate(&m, film, format, &device, &mut renderer).with_context(|| label.clone())?;
                drawings.push((out, bytes));
            }
        }
    }
    check_interrupt()?;
    write_all_or_nothing(&drawings)
}

/// Draws every frame of `film` off-screen and streams it into an animation of `format`; an
/// interrupt stops it between frames.
fn animate(
    m: &Mechanism,
    film: &Film,
    format: AnimationFormat,
    device: &nbar_app::render::gpu::Gpu,
    renderer: &mut nbar_app::render::gpu::Renderer,
) -> anyhow::Result<Vec<u8>> {
    let camera = film.camera();
    let mut encoder = AnimationEncoder::new(format, camera.size, film.len(), film.delay())?;
    for k in 0..film.len() {
        check_interrupt()?;
        let scene = film.scene(m, k)?;
        let mut pixels = nbar_app::render::readback::render_offscreen(device, renderer, &scene, camera)?;
        encoder.add(&mut pixels)?;
    }
    Ok(encoder.finish()?)
}

/// The link named by `--ground` (`ground` itself leaves the frame as it is), or an error listing the
/// links.
fn ground_link(sys: &nbar_solver::LoopSystem, name: &str) -> anyhow::Result<nbar_solver::Body> {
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
