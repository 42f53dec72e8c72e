//! `nbar check --tolerance`: every joint's first-order tolerance band over one turn of the run
//! (worst case and root-sum-square, from the exact sensitivities), where it is widest, the
//! dimension it is most sensitive to there, and the dimensions ranked by their share of it.

use std::io::Write;
use std::path::Path;

use anyhow::Context;
use nbar_app::record::{csv_field, push_number};
use nbar_solver::tolerance::Tolerance;
use nbar_solver::{Mechanism, Simulation, SimulationOptions, State};

use super::input::fmt;
use super::output::write_all_or_nothing;

/// Prints the bands of `m` built with every hole within ±holes and every link edge within
/// ±lengths (`asked`), or within the file's own tolerances (`None`), widest first.
pub(super) fn print_tolerance(
    out: &mut impl Write,
    m: &Mechanism,
    asked: Option<(f64, f64)>,
    bands_out: Option<&Path>,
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
    if let Some(path) = bands_out {
        write_bands(path, m, (&states, &times), (&tols, &what))?;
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
    print_ranked(out, m, (&states, &tols), &widest)
}

/// Each moving joint's dimensions ranked at its widest step: the four it is most sensitive to,
/// each with its share of the worst case there.
fn print_ranked(
    out: &mut impl Write,
    m: &Mechanism,
    (states, tols): (&[State], &[Tolerance]),
    widest: &[nbar_solver::tolerance::Widest],
) -> anyhow::Result<()> {
    writeln!(
        out,
        "  ranked at each joint's widest step (the share of its worst case):"
    )?;
    for (j, w) in widest.iter().enumerate() {
        if m.system().joints[j].ground || !(w.worst > 0.0) {
            continue;
        }
        let ranked = m.ranked_dimensions(&states[w.step], tols, j)?;
        let shown: Vec<String> = (ranked.iter().take(4))
            .map(|&(k, c)| {
                format!(
                    "{} {:.1} %",
                    m.dimension_name(tols[k].dimension),
                    100.0 * c / w.worst
                )
            })
            .collect();
        let more = if ranked.len() > 4 { ", …" } else { "" };
        writeln!(
            out,
            "    {}: {}{more}",
            m.system().joints[j].name,
            shown.join(", ")
        )?;
    }
    Ok(())
}

/// Writes every joint's band at every step of the run to `path` (`--bands`): CSV (a header `step,
/// t`, then `J.x, J.y, J.worst, J.rss` for each joint J) or, for a `.json` name, one object with the
/// tolerances, the joints and a list of steps (each with its positions, bands and the dimension
/// each joint is most sensitive to). Written atomically.
fn write_bands(
    path: &Path,
    m: &Mechanism,
    (states, times): (&[State], &[f64]),
    (tols, what): (&[Tolerance], &str),
) -> anyhow::Result<()> {
    let sys = m.system();
    let mut per_step = Vec::with_capacity(states.len());
    let plan = m.band_plan(tols)?;
    for (step, s) in states.iter().enumerate() {
        per_step.push(plan.bands(s).map_err(|e| {
            anyhow::Error::new(e).context(format!(
                "the tolerance bands at step {step} (t = {})",
                fmt(times[step])
            ))
        })?);
    }
    let json = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("json"));
    let bytes = if json {
        let steps: Vec<serde_json::Value> = (per_step.iter().enumerate())
            .map(|(k, b)| {
                let leading: Vec<serde_json::Value> = (b.leading.iter())
                    .map(|l| {
                        l.map_or(serde_json::Value::Null, |d| {
                            m.dimension_name(tols[d].dimension).into()
                        })
                    })
                    .collect();
                serde_json::json!({
                    "step": k,
                    "t": times[k],
                    "p": states[k].joints.iter().map(|j| [j.p.x, j.p.y]).collect::<Vec<_>>(),
                    "worst": b.worst,
                    "rss": b.rss,
                    "leading": leading,
                })
            })
            .collect();
        let doc = serde_json::json!({
            "tolerances": what,
            "joints": sys.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>(),
            "steps": steps,
        });
        (serde_json::to_string_pretty(&doc)? + "\n").into_bytes()
    } else {
        let mut text = String::from("step,t");
        for j in &sys.joints {
            for q in ["x", "y", "worst", "rss"] {
                text.push(',');
                text.push_str(&csv_field(&format!("{}.{q}", j.name)));
            }
        }
        text.push('\n');
        for (k, b) in per_step.iter().enumerate() {
            text.push_str(&k.to_string());
            text.push(',');
            push_number(&mut text, times[k]);
            for (j, joint) in states[k].joints.iter().enumerate() {
                for x in [joint.p.x, joint.p.y, b.worst[j], b.rss[j]] {
                    text.push(',');
                    push_number(&mut text, x);
                }
            }
            text.push('\n');
        }
        text.into_bytes()
    };
    write_all_or_nothing(&[(path, bytes)])
}
