//! `nbar check`: a mechanism's structure, mobility, drivers and solve plan, and its state at the
//! initial input with configurations, four-bars, inversions, instant centres and forces.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use nbar_solver::{DriverTarget, Mechanism, State, Unknown};

use super::input::{Loaded, fmt, fmt_point, load};

/// `nbar check`: the mechanism's joints, links, loops, mobility, drivers, solve plan and the state
/// at the initial input (with its configurations, four-bars, inversions, instant centres and, with
/// `dynamics`, forces).
/// With `tolerance`, also every joint's tolerance band over the run: `Some((holes, lengths))`
/// for the same on every dimension, `None` for the file's own; with `interference`, the clearances
/// over the run. With `bands`, every joint's band at every step is written there (CSV or JSON).
pub(super) fn check(
    path: Option<&Path>,
    tolerance: Option<Option<(f64, f64)>>,
    interference: bool,
    bands: Option<&Path>,
) -> anyhow::Result<()> {
    if let (Some(out), Some(input)) = (bands, path) {
        crate::safety::check_outputs(&[input], &[("--bands", out)])?;
    }
    let Loaded {
        label,
        mechanism: m,
        form,
        ..
    } = load(path)?;
    let sys = m.system();
    let mut out = std::io::stdout().lock();
    print_structure(&mut out, &m, &label, form)?;
    print_drivers(&mut out, sys)?;
    print_plan(&mut out, &m)?;
    let state = m
        .initial_state()
        .with_context(|| format!("{label}: at the initial input"))?;
    print_configurations(&mut out, &m, &state, &label)?;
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
    if m.dynamics().is_some() {
        print_forces(&mut out, &m, &state).with_context(|| label.clone())?;
    }
    if let Some(asked) = tolerance {
        super::tolerance::print_tolerance(&mut out, &m, asked, bands).with_context(|| label.clone())?;
    }
    if interference {
        super::interference::print_interference(&mut out, &m).with_context(|| label.clone())?;
    }
    Ok(())
}

/// The name and form, the joints, links, sliders and loops, and the mobility (by the loops and, for
/// a sketch, by Grübler–Kutzbach).
fn print_structure(out: &mut impl Write, m: &Mechanism, label: &str, form: &str) -> anyhow::Result<()> {
    let sys = m.system();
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
    if let Some(s) = &m.sketch() {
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
    if let Some(gk) = m.gruebler_kutzbach() {
        writeln!(
            out,
            "  Grübler–Kutzbach: 3(n − 1) − 2j₁ − j₂{} = 3·{} − 2·{} − {}{} = {}",
            if gk.extensible > 0 { " + extensible" } else { "" },
            gk.bodies - 1,
            gk.pins,
            gk.slides,
            if gk.extensible > 0 {
                format!(" + {}", gk.extensible)
            } else {
                String::new()
            },
            gk.mobility()
        )?;
    }
    Ok(())
}

/// Each driver: what it drives and its law (an end's path described).
fn print_drivers(out: &mut impl Write, sys: &nbar_solver::LoopSystem) -> anyhow::Result<()> {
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
                    Some(nbar_solver::system::EndPath::Points(spline)) => (
                        format!(
                            "the {} curve through {} points ({} long by its chords)",
                            if spline.closed { "closed" } else { "open" },
                            spline.points.len(),
                            fmt(spline.length())
                        ),
                        length_law,
                    ),
                    Some(nbar_solver::system::EndPath::Circle { centre, radius }) => (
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
                    Some(nbar_solver::system::EndPath::Line { start, dir }) => (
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
    Ok(())
}

/// The solve plan: each step's loop or block, its cases and unknowns, whether it has two roots.
fn print_plan(out: &mut impl Write, m: &Mechanism) -> anyhow::Result<()> {
    let sys = m.system();
    writeln!(out, "solve plan:")?;
    for (k, step) in m.plan().steps().iter().enumerate() {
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
    Ok(())
}

/// The configurations at the start (the first few when there are too many to list) and the one
/// chosen.
fn print_configurations(
    out: &mut impl Write,
    m: &Mechanism,
    state: &State,
    label: &str,
) -> anyhow::Result<()> {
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
        Err(e) => return Err(anyhow::Error::new(e).context(label.to_string())),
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

/// The vectors' and joints' values at t = 0 and the loop-closure residuals.
fn print_state(out: &mut impl std::io::Write, m: &Mechanism, state: &State) -> std::io::Result<()> {
    let sys = m.system();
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
    let [p, v, a] = m.plan().residuals(sys, state);
    writeln!(
        out,
        "loop-closure residuals: position {p:.2e}, velocity {v:.2e}, acceleration {a:.2e}"
    )?;
    Ok(())
}

/// Writes the forces at `state` (kinetostatics from the file's `dynamics`): each driver's effort,
/// every pin's force on each body at it, each slider's normal force and moment, each spring's
/// tension, each damper's force or torque, the mechanical advantage, the drivers' power against the power the motion needs, and the kinetic energy.
fn print_forces(out: &mut impl std::io::Write, m: &Mechanism, state: &State) -> anyhow::Result<()> {
    let sys = m.system();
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
    for r in &f.reactions {
        writeln!(
            out,
            "  pin {} on {}: ({}, {}), |F| = {}",
            sys.joints[r.joint].name,
            plan.body_name(r.body),
            fmt(r.force.x),
            fmt(r.force.y),
            fmt(r.force.length())
        )?;
    }
    for s in &f.sliders {
        writeln!(
            out,
            "  slider {}: normal force {}, moment {}",
            sys.vectors[s.vector].name,
            fmt(s.normal),
            fmt(s.moment)
        )?;
    }
    for (s, t) in m.dynamics().iter().flat_map(|d| &d.springs).zip(&f.springs) {
        writeln!(out, "  spring {}: tension {}", s.id, fmt(*t))?;
    }
    for (d, x) in m.dynamics().iter().flat_map(|d| &d.dampers).zip(&f.dampers) {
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
