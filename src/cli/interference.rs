//! `nbar check --interference` (and `nbar simulate --interference`, over its run): over one turn of the run, the least clearance of every pair of
//! shapes that must keep clear (links on one layer that share no pin, and each pin against the links
//! of the layers it passes through), where it happens, and the first contact located between steps.

use std::io::Write;

use anyhow::Context;
use nbar_solver::interference::{Build, Clearance, Part, Run, clearances, suggest_layers};
use nbar_solver::{Mechanism, Simulation, SimulationOptions};

use super::input::{driver_value, fmt, fmt_point};

/// Prints the clearances of `m` built as its file's `shapes` say (or as drawn) over one turn,
/// tightest first.
pub(super) fn print_interference(out: &mut impl Write, m: &Mechanism) -> anyhow::Result<()> {
    let options = SimulationOptions::turn(m, None);
    let mut sim = Simulation::new(m, options).context("the run for the interference check")?;
    let (mut states, mut inputs) = (vec![sim.state().clone()], vec![sim.input().to_vec()]);
    while sim.advance()? {
        states.push(sim.state().clone());
        inputs.push(sim.input().to_vec());
    }
    print_over(out, m, &states, &inputs)
}

/// Prints the clearances of `m` over a run's `states` (at the drivers' `inputs`), tightest first,
/// and the layers that would leave the fewest touching.
pub(super) fn print_over(
    out: &mut impl Write,
    m: &Mechanism,
    states: &[nbar_solver::State],
    inputs: &[Vec<nbar_solver::DriverValue>],
) -> anyhow::Result<()> {
    let build = Build::new(m, m.sketch().and_then(|s| s.shapes.as_deref()))?;
    let mut found = clearances(m, &build, Run { states, inputs });
    found.sort_by(|a, b| a.least.clearance.total_cmp(&b.least.clearance));
    let layers: Vec<String> = (build.links.iter())
        .map(|l| format!("{} {}", build.bodies[l.body].name, l.layer))
        .collect();
    writeln!(
        out,
        "interference over the run ({} steps; layers: {}):",
        states.len() - 1,
        layers.join(", ")
    )?;
    print_rows(out, m, &build, &found)?;
    let touching = found.iter().filter(|c| c.contact.is_some()).count();
    writeln!(
        out,
        "  {} pairs checked: {} keep clear, {touching} touch",
        found.len(),
        found.len() - touching
    )?;
    if touching > 0 {
        let s = suggest_layers(m, &build, Run { states, inputs });
        let named: Vec<String> = (build.links.iter().zip(&s.layers))
            .map(|(l, layer)| format!("{} {layer}", build.bodies[l.body].name))
            .collect();
        if s.remaining == 0 {
            writeln!(
                out,
                "  layers under which nothing touches: {} (set them in the file's shapes.links)",
                named.join(", ")
            )?;
        } else if s.remaining < touching {
            writeln!(
                out,
                "  layers under which {} still touch (no layers keep those apart): {} (set them in the file's shapes.links)",
                s.remaining,
                named.join(", ")
            )?;
        } else {
            writeln!(
                out,
                "  no layers keep these apart: change the shapes or the geometry"
            )?;
        }
    }
    Ok(())
}

/// A line per pair (and one per contact).
fn print_rows(out: &mut impl Write, m: &Mechanism, build: &Build, found: &[Clearance]) -> anyhow::Result<()> {
    let driver = m.system().drivers.first();
    let at = |step: usize, between: f64, value: f64| {
        let place = match driver {
            Some(d) => driver_value(d, value),
            None => String::new(),
        };
        if between == 0.0 {
            format!("step {step} ({place})")
        } else {
            format!("between steps {step} and {} ({place})", step + 1)
        }
    };
    for c in found {
        let (a, b) = (build.name(m, c.pair.0), build.name(m, c.pair.1));
        let layer = match c.pair.1 {
            Part::Link(body) => build.links.iter().find(|l| l.body == body).map_or(0, |l| l.layer),
            Part::Pin(_) | Part::Block(_) => 0,
        };
        let l = &c.least;
        writeln!(
            out,
            "  {a} – {b} (layer {layer}): least clearance {} at {}, between {} and {}",
            fmt(l.clearance),
            at(l.step, l.between, l.driver),
            fmt_point(l.points.0.x, l.points.0.y),
            fmt_point(l.points.1.x, l.points.1.y)
        )?;
        if let Some(x) = &c.contact {
            writeln!(
                out,
                "    CONTACT: first at {}, at {}",
                at(x.step, x.between, x.driver),
                fmt_point(x.points.0.x, x.points.0.y)
            )?;
        }
    }
    Ok(())
}

/// The most steps `nbar simulate --interference` keeps (it holds every state until the run ends).
pub(super) const MOST_STEPS: usize = 100_000;

/// `nbar simulate --interference`: keeps the run's states (in the frame recorded) and, when the
/// run has ended, prints the clearances over it to standard error.
pub(super) struct InterferenceRecorder<'m> {
    pub(super) mechanism: &'m Mechanism,
    pub(super) states: Vec<nbar_solver::State>,
    pub(super) inputs: Vec<Vec<nbar_solver::DriverValue>>,
}

impl nbar_app::record::Recorder for InterferenceRecorder<'_> {
    fn record(
        &mut self,
        _step: usize,
        _t: f64,
        input: &[nbar_solver::DriverValue],
        state: &nbar_solver::State,
    ) -> std::io::Result<()> {
        self.states.push(state.clone());
        self.inputs.push(input.to_vec());
        Ok(())
    }

    fn finish(self: Box<Self>, _events: &[nbar_solver::Event]) -> std::io::Result<()> {
        let mut err = std::io::stderr().lock();
        print_over(&mut err, self.mechanism, &self.states, &self.inputs).map_err(std::io::Error::other)
    }
}
