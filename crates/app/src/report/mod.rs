//! A design report: one self-contained HTML page a designer can hand on (`nbar report FILE --html
//! OUT`, and File → Report in the sketcher). It holds the mechanism drawn with its dimensions, its
//! mobility and Grashof class, its configurations, its motion (the frames of a turn, animated), plots
//! of the driver's effort and the transmission angles, the limits, each pin's largest force, the
//! clearances of its shapes, its joints' tolerance bands, and the file it was made from.
//!
//! The numbers are worked out first ([`study`]), each checked by the solver as it is everywhere
//! (closure of every step, the power balance of every step's forces); the page ([`page`]) only
//! writes them. Plots are SVG from `plotters` ([`plot`]).

pub mod page;
pub mod plot;
pub mod study;

use nbar_solver::simulate::Event;
use nbar_solver::{Mechanism, SolveError};

use crate::render::frame::{Film, FrameError, FrameOptions, frame};
use crate::render::scene::Labels;
use page::{Page, num};
use plot::{Axes, Series, line_chart};
use study::Study;

/// Why a report cannot be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// Occurs when the mechanism does not solve along its run.
    #[error("the run: {0}")]
    Solve(#[from] SolveError),
    /// Occurs when the mechanism cannot be drawn.
    #[error("the drawing: {0}")]
    Frame(#[from] FrameError),
}

/// How a report is made.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportOptions {
    /// Steps of the turn studied (`None`: the default run's).
    pub steps: Option<usize>,
    /// Frames of the motion shown.
    pub frames: usize,
    /// The name the page gives the file.
    pub source: String,
}

impl Default for ReportOptions {
    /// 360 steps, 24 frames, no file name.
    fn default() -> Self {
        ReportOptions {
            steps: Some(360),
            frames: 24,
            source: String::new(),
        }
    }
}

/// A report made: its page, and the study it was written from (for tests and callers that want
/// the numbers).
pub struct Report {
    /// The HTML page.
    pub html: String,
    /// The numbers it shows.
    pub study: Study,
}

/// The design report of `m`, made from the file text `input`.
///
/// # Errors
/// When the mechanism does not solve along its run or cannot be drawn.
pub fn report(m: &Mechanism, input: &str, options: &ReportOptions) -> Result<Report, ReportError> {
    let study = Study::of(m, options.steps)?;
    let name = m.system().name.clone().unwrap_or_else(|| "Mechanism".into());
    let mut page = Page::new(&format!("{name}: design report"));
    page.heading(1, "title", &name);
    let what = if options.source.is_empty() {
        "Design report".to_string()
    } else {
        format!("Design report of {}", options.source)
    };
    page.para(
        Some("note"),
        &format!("{what}, made by nbar {}.", env!("CARGO_PKG_VERSION")),
    );
    mechanism_section(&mut page, m, &study)?;
    four_bar_section(&mut page, m, &study);
    motion_section(&mut page, m, options.frames)?;
    limits_section(&mut page, m, &study);
    forces_section(&mut page, m, &study);
    interference_section(&mut page, m, &study);
    tolerance_section(&mut page, m, &study);
    page.heading(2, "inputs", "The file it was made from");
    page.pre("input", input);
    Ok(Report {
        html: page.finish(),
        study,
    })
}

/// The drawing with dimensions and the moving joints' paths; the counts, mobility and configurations.
fn mechanism_section(page: &mut Page, m: &Mechanism, study: &Study) -> Result<(), ReportError> {
    let sys = m.system();
    page.heading(2, "mechanism", "The mechanism");
    let options = FrameOptions {
        size: [900, 600],
        labels: Labels {
            joints: true,
            links: true,
            dimensions: true,
            scale_bar: true,
        },
        traces: (0..sys.joints.len()).filter(|&j| !sys.joints[j].ground).collect(),
        ..FrameOptions::default()
    };
    // The joints' tolerance bands drawn around their paths, where they can be found at every step.
    let banded = FrameOptions {
        tolerances: Some(study.tolerances.0.clone()),
        ..options.clone()
    };
    let (scene, camera, caption) = match frame(m, &banded) {
        Ok((scene, camera)) => (
            scene,
            camera,
            "At the start, with its links' lengths; the lines are the moving joints' paths over the turn, \
             the shading around them their tolerance bands (worst case, for the tolerances below).",
        ),
        Err(_) => {
            let (scene, camera) = frame(m, &options)?;
            (
                scene,
                camera,
                "At the start, with its links' lengths; the lines are the moving joints' paths over the turn \
                 (without tolerance bands: see below why they cannot be found over the whole turn).",
            )
        }
    };
    page.figure("drawing", &crate::render::svg::to_svg(&scene, &camera), caption);
    let mut rows = vec![
        vec!["joints".into(), sys.joints.len().to_string()],
        vec!["vectors".into(), sys.vectors.len().to_string()],
        vec!["loops".into(), sys.loops.len().to_string()],
        vec!["drivers".into(), sys.drivers.len().to_string()],
        vec![
            "mobility (free variables − 2 × loops)".into(),
            sys.mobility().to_string(),
        ],
    ];
    if let Some(g) = m.gruebler_kutzbach() {
        let extensible = if g.extensible > 0 {
            format!(" + {}", g.extensible)
        } else {
            String::new()
        };
        rows.push(vec![
            "Grübler–Kutzbach 3(n − 1) − 2j₁ − j₂".into(),
            format!(
                "3·{} − 2·{} − {}{extensible} = {}",
                g.bodies - 1,
                g.pins,
                g.slides,
                g.mobility()
            ),
        ]);
    }
    let start = &study.turn.states[0];
    let list =
        |c: &[nbar_solver::Configuration]| c.iter().map(|c| c.to_string()).collect::<Vec<_>>().join(", ");
    let configurations = match m.configurations(&study.turn.inputs[0]) {
        Ok(all) => format!("{} [{}]", all.len(), list(&all)),
        Err(_) => {
            let (first, n) = m.first_configurations(&study.turn.inputs[0], 16);
            format!(
                "up to 2^{n} ({n} two-root loops); the first {}: [{}]",
                first.len(),
                list(&first)
            )
        }
    };
    rows.push(vec!["configurations at the start".into(), configurations]);
    rows.push(vec!["configuration run".into(), start.configuration.to_string()]);
    page.table("facts", &["", "value"], &rows);
    Ok(())
}

/// Each four-bar loop's lengths, Grashof class and transmission angles, with a plot of them.
fn four_bar_section(page: &mut Page, m: &Mechanism, study: &Study) {
    if study.four_bars.is_empty() {
        return;
    }
    let sys = m.system();
    page.heading(2, "four-bars", "Four-bar loops");
    let rows: Vec<Vec<String>> = (study.four_bars.iter())
        .map(|f| {
            let fb = &f.four_bar;
            let (lo, hi) = f.range();
            vec![
                sys.loops[fb.loop_index].name.clone(),
                fb.lengths.map(num).join(" / "),
                fb.class.to_string(),
                num(lo),
                num(hi),
                num((90.0 - lo).abs().max((hi - 90.0).abs())),
            ]
        })
        .collect();
    page.table(
        "grashof",
        &[
            "loop",
            "ground / input / coupler / output",
            "class",
            "μ least (°)",
            "μ greatest (°)",
            "worst |90° − μ|",
        ],
        &rows,
    );
    page.para(
        Some("note"),
        "μ is the transmission angle between the coupler and the output link; 40° to 140° is the rule of thumb for a smooth drive.",
    );
    let x = study.turn.driver_axis(m);
    let names: Vec<String> = sys.loops.iter().map(|l| format!("loop {}", l.name)).collect();
    let series: Vec<Series<'_>> = (study.four_bars.iter())
        .map(|f| Series {
            name: &names[f.four_bar.loop_index],
            points: x.iter().copied().zip(f.transmission.iter().copied()).collect(),
        })
        .collect();
    let axes = Axes {
        title: "Transmission angle over the turn",
        x: &driver_label(m),
        y: "μ (°)",
    };
    if let Some(svg) = line_chart(&axes, &series, (800, 360)) {
        page.figure(
            "transmission",
            &svg,
            "The transmission angle of each four-bar loop.",
        );
    }
}

/// The first driver's axis label.
fn driver_label(m: &Mechanism) -> String {
    match m.system().drivers.first() {
        Some(d) if d.is_angle() => format!("{} (°)", d.name),
        Some(d) => d.name.clone(),
        None => "step".into(),
    }
}

/// The frames of one turn, animated.
fn motion_section(page: &mut Page, m: &Mechanism, frames: usize) -> Result<(), ReportError> {
    page.heading(2, "motion", "The motion");
    let options = FrameOptions {
        size: [640, 420],
        ..FrameOptions::default()
    };
    let period = 360.0 * m.turn_dt();
    let film = Film::new(m, &options, frames.max(2) as f64 / period, 1.0)?;
    let mut svgs = Vec::with_capacity(film.len());
    for k in 0..film.len() {
        svgs.push(crate::render::svg::to_svg(&film.scene(m, k)?, film.camera()));
    }
    let seconds = 4.0;
    page.motion(
        "frames",
        &svgs,
        seconds,
        &format!(
            "One turn in {} frames, shown over {seconds} s (the first alone in print).",
            svgs.len()
        ),
    );
    Ok(())
}

/// The limits, reversals and change points the run met.
fn limits_section(page: &mut Page, m: &Mechanism, study: &Study) {
    page.heading(2, "limits", "Limits and change points");
    if study.turn.events.is_empty() {
        page.para(
            None,
            "None: the run turns through without a limit or a change point.",
        );
        return;
    }
    let value = |v: f64| match m.system().drivers.first() {
        Some(d) if d.is_angle() => format!("{}°", num(v.to_degrees())),
        _ => num(v),
    };
    let rows: Vec<Vec<String>> = (study.turn.events.iter())
        .map(|e| match e {
            Event::Limit {
                step,
                value: v,
                reason,
                ..
            } => {
                vec!["limit".into(), step.to_string(), value(*v), reason.to_string()]
            }
            Event::Reversed { step } => {
                vec!["reversed".into(), step.to_string(), String::new(), String::new()]
            }
            Event::ChangePoint {
                step,
                value: v,
                from,
                to,
                ..
            } => {
                vec![
                    "change point".into(),
                    step.to_string(),
                    value(*v),
                    format!("{from} to {to}"),
                ]
            }
            other => vec![format!("{other:?}"), String::new(), String::new(), String::new()],
        })
        .collect();
    page.table("events", &["event", "step", "driver", "what"], &rows);
}

/// The driver's effort over the turn and each pin's largest force.
fn forces_section(page: &mut Page, m: &Mechanism, study: &Study) {
    page.heading(2, "forces", "Forces");
    let f = match &study.forces {
        Ok(f) => f,
        Err(e) => {
            page.para(Some("note"), &format!("No forces: {e}."));
            return;
        }
    };
    if m.dynamics().is_none() {
        page.para(
            Some("note"),
            "The file gives no masses, loads or springs (its `dynamics`): every force is zero.",
        );
        return;
    }
    let x = study.turn.driver_axis(m);
    let series: Vec<Series<'_>> = (f.efforts.iter())
        .map(|(name, e)| Series {
            name,
            points: x.iter().copied().zip(e.iter().copied()).collect(),
        })
        .collect();
    let axes = Axes {
        title: "The drivers' effort over the turn",
        x: &driver_label(m),
        y: "torque or force",
    };
    if let Some(svg) = line_chart(&axes, &series, (800, 360)) {
        page.figure(
            "effort",
            &svg,
            "The torque (or force) each driver must give, from the kinetostatics.",
        );
    }
    let rows: Vec<Vec<String>> = (f.pins.iter())
        .map(|p| vec![p.joint.clone(), p.body.clone(), num(p.force), p.step.to_string()])
        .collect();
    page.table("pins", &["joint", "on", "largest force", "step"], &rows);
    if f.singular > 0 {
        page.para(
            Some("note"),
            &format!(
                "{} steps are at a dead centre, where the forces are unbounded; they are left out.",
                f.singular
            ),
        );
    }
    if f.failed > 0 {
        page.para(
            Some("bad"),
            &format!(
                "{} steps failed the power balance; their forces are not shown.",
                f.failed
            ),
        );
    }
}

/// The most pairs the interference table lists.
const SHOWN: usize = 16;

/// The least clearance of every pair that must keep clear, tightest first.
fn interference_section(page: &mut Page, m: &Mechanism, study: &Study) {
    page.heading(2, "interference", "Interference");
    let (build, found) = match &study.interference {
        Ok((b, c)) => (b, c),
        Err(e) => {
            page.para(Some("note"), &format!("No shapes: {e}."));
            return;
        }
    };
    let touching = found.iter().filter(|c| c.contact.is_some()).count();
    page.para(
        Some(if touching > 0 { "bad" } else { "ok" }),
        &format!(
            "{} pairs checked: {} keep clear, {touching} touch.",
            found.len(),
            found.len() - touching
        ),
    );
    let rows: Vec<Vec<String>> = (found.iter().take(SHOWN))
        .map(|c| {
            vec![
                build.name(m, c.pair.0),
                build.name(m, c.pair.1),
                num(c.least.clearance),
                c.least.step.to_string(),
                c.contact.as_ref().map_or("—".into(), |a| a.step.to_string()),
            ]
        })
        .collect();
    page.table(
        "clearances",
        &["part", "part", "least clearance", "step", "first contact at step"],
        &rows,
    );
    if found.len() > SHOWN {
        page.para(
            Some("note"),
            &format!(
                "The {SHOWN} tightest pairs of {}; the others keep clearer.",
                found.len()
            ),
        );
    }
}

/// Every joint's widest first-order band over the turn, widest first.
fn tolerance_section(page: &mut Page, m: &Mechanism, study: &Study) {
    page.heading(2, "tolerances", "Tolerance bands");
    let bands = match &study.bands {
        Ok(b) => b,
        Err(e) => {
            page.para(Some("note"), &format!("No bands: {e}."));
            return;
        }
    };
    page.para(None, &format!("First order, for {}.", study.tolerances.1));
    let mut order: Vec<usize> = (0..bands.len()).collect();
    order.sort_by(|&a, &b| bands[b].worst.total_cmp(&bands[a].worst));
    let tols = &study.tolerances.0;
    let rows: Vec<Vec<String>> = (order.into_iter())
        .filter(|&j| bands[j].worst > 0.0)
        .map(|j| {
            let b = &bands[j];
            vec![
                m.system().joints[j].name.clone(),
                num(b.worst),
                num(b.rss),
                b.step.to_string(),
                b.leading
                    .map_or("—".into(), |k| m.dimension_name(tols[k].dimension)),
            ]
        })
        .collect();
    page.table(
        "bands",
        &[
            "joint",
            "worst case",
            "root-sum-square",
            "step",
            "most sensitive to",
        ],
        &rows,
    );
}
