//! `nbar check --tolerance`: every joint's first-order tolerance band over one turn of the run
//! (worst case and root-sum-square, from the exact sensitivities), where it is widest, and the
//! dimension it is most sensitive to there.

use std::io::Write;

use anyhow::Context;
use nbar_solver::{Mechanism, Simulation, SimulationOptions};

use super::input::fmt;

/// Prints the bands of `m` built with every hole within ±holes and every link edge within
/// ±lengths (`asked`), or within the file's own tolerances (`None`), widest first.
pub(super) fn print_tolerance(
    out: &mut impl Write,
    m: &Mechanism,
    asked: Option<(f64, f64)>,
) -> anyhow::Result<()> {
    let (tols, what) = match asked {
        Some((holes, lengths)) => (
            m.uniform_tolerances(holes, lengths)?,
            format!("holes ±{}, link lengths ±{}", fmt(holes), fmt(lengths)),
        ),
        None => (
            m.file_tolerances()?
                .ok_or_else(|| anyhow::anyhow!("the file gives no `tolerances`: give --tolerance T"))?,
            "the file's tolerances".to_string(),
        ),
    };
    let mut sim =
        Simulation::new(m, SimulationOptions::turn(m, None)).context("the run for the tolerance bands")?;
    let (mut states, mut times) = (vec![sim.state().clone()], vec![sim.time()]);
    while sim.advance()? {
        states.push(sim.state().clone());
        times.push(sim.time());
    }
    let n = m.system().joints.len();
    let widest = m.widest_bands(&states, &tols).map_err(|(step, e)| {
        anyhow::Error::new(e).context(format!(
            "the tolerance bands at step {step} (t = {})",
            fmt(times[step])
        ))
    })?;
    writeln!(
        out,
        "tolerance bands over the run ({what}; first order, widest first):"
    )?;
    writeln!(
        out,
        "  {:<10} {:>14} {:>14} {:>8} {:>12}  most sensitive to",
        "joint", "worst case", "RSS", "step", "t"
    )?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| widest[b].worst.total_cmp(&widest[a].worst));
    for j in order {
        let nbar_solver::tolerance::Widest {
            worst,
            rss,
            step,
            leading,
        } = widest[j];
        let t = times[step];
        let lead = leading.map_or("(nothing: it does not move)".to_string(), |k| {
            m.dimension_name(tols[k].dimension)
        });
        writeln!(
            out,
            "  {:<10} {:>14} {:>14} {step:>8} {:>12}  {lead}",
            m.system().joints[j].name,
            fmt(worst),
            fmt(rss),
            fmt(t)
        )?;
    }
    Ok(())
}
