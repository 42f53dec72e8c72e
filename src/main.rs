//! `nbar`: the command-line tool of the nbar planar-linkage solver.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, Subcommand};
use nbar_solver::{DriverTarget, Mechanism, MechanismFile, State, Unknown};

/// Planar-linkage kinematics by closed-loop vector equations.
#[derive(Parser)]
#[command(name = "nbar", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reads a mechanism file and prints its joints, links, loops, mobility, solve plan and the state
    /// at the initial input; exits non-zero if it cannot be solved.
    Check {
        /// A mechanism file (sketch or loop form); omit for the default four-bar.
        file: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Check { file } => check(file.as_deref()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Print the whole cause chain; a closed pipe is not worth a message.
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            {
                return ExitCode::SUCCESS;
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

fn load(path: Option<&Path>) -> anyhow::Result<(String, Mechanism, &'static str)> {
    let Some(path) = path else {
        return Ok((
            "(default four-bar)".into(),
            Mechanism::default_four_bar(),
            "sketch",
        ));
    };
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let file = MechanismFile::from_bytes(&bytes).with_context(|| format!("{}", path.display()))?;
    let form = match file {
        MechanismFile::Sketch(_) => "sketch",
        MechanismFile::Loops(_) => "loop",
    };
    let mechanism = Mechanism::from_file(&file).with_context(|| format!("{}", path.display()))?;
    Ok((path.display().to_string(), mechanism, form))
}

fn fmt(x: f64) -> String {
    // Trim −0 and tiny rounding residue for reading; the numbers keep 10 significant digits.
    let x = if x.abs() < 1e-13 { 0.0 } else { x };
    format!("{x:.10}")
}

fn check(path: Option<&Path>) -> anyhow::Result<()> {
    use std::io::Write;
    let (label, m, form) = load(path)?;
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
        writeln!(
            out,
            "  {}. loop {}: position {}, velocity {}, acceleration {}; unknowns {}{}",
            k + 1,
            sys.loops[step.loop_index].name,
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
    let state = m.initial_state().context("at the initial input")?;
    let configs = m.configurations(&m.initial_input())?;
    writeln!(
        out,
        "configurations at the start: {} [{}]; chosen: {}",
        configs.len(),
        configs
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(", "),
        state.configuration
    )?;
    print_state(&mut out, &m, &state)?;
    Ok(())
}

fn print_state(out: &mut impl std::io::Write, m: &Mechanism, state: &State) -> std::io::Result<()> {
    let sys = &m.system;
    writeln!(out, "vectors at t = 0 (θ in degrees, ω in rad/s, α in rad/s²):")?;
    writeln!(
        out,
        "  {:<12} {:>16} {:>16} {:>16} {:>16} {:>16} {:>16}",
        "vector", "r", "θ", "v", "ω", "a", "α"
    )?;
    for (v, s) in sys.vectors.iter().zip(&state.vectors) {
        writeln!(
            out,
            "  {:<12} {:>16} {:>16} {:>16} {:>16} {:>16} {:>16}",
            v.name,
            fmt(s.r),
            fmt(s.theta.to_degrees()),
            fmt(s.v),
            fmt(s.omega),
            fmt(s.a),
            fmt(s.alpha)
        )?;
    }
    writeln!(out, "joints at t = 0:")?;
    writeln!(
        out,
        "  {:<10} {:>16} {:>16} {:>16} {:>16} {:>16} {:>16}",
        "joint", "x", "y", "vx", "vy", "ax", "ay"
    )?;
    for (j, s) in sys.joints.iter().zip(&state.joints) {
        writeln!(
            out,
            "  {:<10} {:>16} {:>16} {:>16} {:>16} {:>16} {:>16}",
            j.name,
            fmt(s.p.x),
            fmt(s.p.y),
            fmt(s.v.x),
            fmt(s.v.y),
            fmt(s.a.x),
            fmt(s.a.y)
        )?;
    }
    let [p, v, a] = m.plan.residuals(sys, state);
    writeln!(
        out,
        "loop-closure residuals: position {p:.2e}, velocity {v:.2e}, acceleration {a:.2e}"
    )?;
    Ok(())
}
