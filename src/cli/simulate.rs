//! `nbar simulate`: a run over a schedule (times, a sweep, steps of a time step), every state
//! recorded into CSV, JSON and MCAP outputs (all or nothing), its events reported.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, bail};
use nbar_app::record::{self, AtomicFile, CsvRecorder, JsonRecorder, McapEncoding, McapRecorder, Recorder};
use nbar_solver::{
    AtChangePoint, Event, Inversion, Mechanism, OnLimit, RunSettings, Schedule, Simulation,
    SimulationOptions, State,
};

use super::args::{
    ChangePointChoice, EncodingChoice, LimitChoice, SimulateArgs, parse_live, parse_sweep, parse_times,
};
use super::input::{Loaded, driver_value, ground_link, load};
use super::output::{Output, file_output, open_output};
use crate::safety::{self, check_interrupt, check_outputs, is_stdout};

/// `nbar simulate`: the mechanism run over its schedule, every state recorded into the outputs
/// (all or nothing), the events reported; exit status 2 when a run stops at a limit.
pub(super) fn simulate(args: &SimulateArgs) -> anyhow::Result<ExitCode> {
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
    let Loaded {
        label,
        mechanism: m,
        bytes: file_bytes,
        ..
    } = load(Some(&args.file))?;
    let sys = m.system();
    let Some(first) = sys.drivers.first() else {
        bail!("{label}: the mechanism has no driver to run");
    };
    let options = options_of(args, &m, &label)?;
    let ground = args
        .ground
        .as_deref()
        .map(|name| ground_link(sys, name))
        .transpose()?;
    let on_limit = options.on_limit;
    let sweep = matches!(options.schedule, Schedule::Sweep { .. });
    let mut sim = Simulation::new(&m, options).with_context(|| format!("{label}: at the initial input"))?;
    check_space(args, sys, sim.planned_steps())?;
    let file_name = args
        .file
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut outputs = open_outputs(args, &m, &label, sweep, (&file_name, &file_bytes))?;
    if args.interference {
        if sim.planned_steps() > super::interference::MOST_STEPS {
            bail!(
                "{label}: --interference keeps every state until the run ends: at most {} steps, {} planned",
                super::interference::MOST_STEPS,
                sim.planned_steps()
            );
        }
        outputs.push(Output {
            recorder: Box::new(super::interference::InterferenceRecorder {
                mechanism: &m,
                states: Vec::new(),
                inputs: Vec::new(),
            }),
            prepare: None,
            commit: None,
        });
    }
    if let Some(live) = live_output(args, &m, sweep)? {
        outputs.push(live);
    }
    if let Some(e) = run(&mut sim, &mut outputs, ground.as_ref())? {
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
    Ok(report_events(&sim, first, &label, on_limit, sweep))
}

/// The live view (`--live`): its server started on the address given and a client subscribed
/// (the run waits for one, or for an interrupt), as an output without a file.
fn live_output<'a>(args: &SimulateArgs, m: &'a Mechanism, sweep: bool) -> anyhow::Result<Option<Output<'a>>> {
    use nbar_app::live::{LiveRecorder, LiveServer, Pace};
    let Some(text) = &args.live else {
        return Ok(None);
    };
    let addr = parse_live(text, args.live_any)?;
    let server = LiveServer::start(addr, m).with_context(|| format!("--live {text}"))?;
    eprintln!(
        "live view at ws://{} (Foxglove: Open connection → Foxglove WebSocket); waiting for a client…",
        server.addr()
    );
    if !server.wait_for_subscriber(&|| check_interrupt().is_err()) {
        return Err(crate::safety::Interrupted.into());
    }
    eprintln!("live view: a client subscribed; running");
    let pace = if args.live_fast {
        Pace::Fast
    } else {
        Pace::RealTime
    };
    let bodies = m.system().bodies();
    Ok(Some(Output {
        recorder: Box::new(LiveRecorder::new(server, m, &bodies, pace, sweep)),
        prepare: None,
        commit: None,
    }))
}

/// The run's options from the flags, through the solver's one mapping from run settings to
/// options ([`RunSettings`], which the sketcher uses too): the times given, a sweep of the first
/// driver, steps of `--dt` or of a 360th of the first driver's turn (360 steps unless `--steps`);
/// what to do at limits and change points; the configuration to start in.
fn options_of(args: &SimulateArgs, m: &Mechanism, label: &str) -> anyhow::Result<SimulationOptions> {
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
    let sweep = args.sweep.as_deref().map(parse_sweep).transpose()?;
    let dt = match args.dt {
        Some(dt) if !(dt.is_finite() && dt > 0.0) => {
            bail!("--dt must be a positive number of seconds, got {dt}")
        }
        Some(dt) => dt,
        None => 0.0,
    };
    let settings = RunSettings {
        dt,
        steps: args.steps.unwrap_or(360),
        sweep,
        reverse_at_limit: matches!(args.on_limit, LimitChoice::Reverse),
        switch_at_change_point: matches!(args.at_change_point, ChangePointChoice::Switch),
    };
    let mut options = match times {
        Some(times) => settings.with_schedule(Schedule::Times(times)),
        None => settings
            .options(m, usize::MAX)
            .map_err(|e| anyhow::anyhow!("{label}: {e} (--dt)"))?,
    };
    // `--steps 0` records the initial state alone (0 in the settings is a whole turn).
    if args.steps == Some(0)
        && let Schedule::Time { steps, .. } | Schedule::Sweep { steps, .. } = &mut options.schedule
    {
        *steps = 0;
    }
    options.configuration = configuration_of(args, m)?;
    Ok(options)
}

/// The configuration `--configuration K` names among those at the start.
fn configuration_of(
    args: &SimulateArgs,
    m: &Mechanism,
) -> anyhow::Result<Option<nbar_solver::Configuration>> {
    Ok(match args.configuration {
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
    })
}

/// What the outputs will take, against the free space where they go.
fn check_space(
    args: &SimulateArgs,
    sys: &nbar_solver::LoopSystem,
    planned_steps: usize,
) -> anyhow::Result<()> {
    let columns = record::columns(sys).len() as u64;
    let rows = planned_steps as u64 + 1;
    let estimates: Vec<(&str, &Path, u64)> = [(&args.csv, 0), (&args.json, 1), (&args.mcap, 2)]
        .into_iter()
        .filter_map(|(p, k)| {
            let (flag, per_column) = safety::BYTES_PER_COLUMN[k];
            p.as_deref()
                .map(|p| (flag, p, rows.saturating_mul(columns).saturating_mul(per_column)))
        })
        .collect();
    safety::check_space(&estimates)?;
    Ok(())
}

/// The outputs asked for, each opened (an atomic file, or standard output) with its recorder: CSV,
/// JSON and MCAP, with the instant centres and the forces when asked.
fn open_outputs<'a>(
    args: &SimulateArgs,
    m: &'a Mechanism,
    label: &str,
    sweep: bool,
    (file_name, file_bytes): (&'a str, &'a [u8]),
) -> anyhow::Result<Vec<Output<'a>>> {
    let sys = m.system();
    let centres = args
        .centres
        .as_deref()
        .map(|spec| centre_columns(sys, spec))
        .transpose()
        .with_context(|| format!("{label}: --centres"))?;
    let mut outputs: Vec<Output<'_>> = Vec::new();
    let m_ref = m;
    let forces = args
        .forces
        .then(|| record::ForceColumns::new(m, args.statics))
        .transpose()
        .with_context(|| format!("{label}: --forces"))?;
    if forces.is_some() && args.csv.is_none() && args.json.is_none() && args.mcap.is_none() {
        bail!(
            "{label}: --forces adds the forces to the CSV, JSON and MCAP outputs: give --csv, --json or --mcap"
        );
    }
    if let Some(path) = &args.csv {
        outputs.push(open_output(path, |w| {
            Ok(Box::new(CsvRecorder::with_metadata(
                w,
                m_ref.system(),
                centres.clone(),
                forces.clone(),
                args.csv_metadata,
            )?))
        })?);
    }
    if let Some(path) = &args.json {
        outputs.push(open_output(path, |w| {
            Ok(Box::new(JsonRecorder::with_forces(
                w,
                m_ref.system(),
                centres.clone(),
                forces.clone(),
            )?))
        })?);
    }
    if let Some(path) = &args.mcap {
        let how = nbar_app::record::McapOptions {
            sweep,
            compressed: !args.mcap_uncompressed,
            centres: centres.clone(),
            forces: forces.clone(),
            encoding: match args.mcap_encoding {
                EncodingChoice::Json => McapEncoding::Json,
                EncodingChoice::Protobuf => McapEncoding::Protobuf,
            },
        };
        outputs.push(mcap_output(path, m_ref, (file_name, file_bytes), how)?);
    }
    Ok(outputs)
}

/// The MCAP output at `path`: streamed where it cannot seek (standard output, a device or a FIFO),
/// else indexed.
fn mcap_output<'a>(
    path: &Path,
    m_ref: &'a Mechanism,
    (file_name, file_bytes): (&'a str, &'a [u8]),
    how: nbar_app::record::McapOptions,
) -> anyhow::Result<Output<'a>> {
    let bodies = m_ref.system().bodies();
    if is_stdout(path) {
        // Standard output cannot seek: the recording streams, chunk by chunk.
        let out = std::io::BufWriter::new(std::io::stdout());
        let recorder = McapRecorder::streaming(out, m_ref, (file_name, file_bytes), how, bodies)?;
        return Ok(Output {
            recorder: Box::new(recorder),
            prepare: None,
            commit: None,
        });
    }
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
            (file_name, file_bytes),
            how.clone(),
            bodies,
        )?)
    } else {
        Box::new(McapRecorder::new(
            writer,
            m_ref,
            (file_name, file_bytes),
            how,
            bodies,
        )?)
    };
    Ok(Output {
        recorder,
        prepare: Some(prepare),
        commit: Some(commit),
    })
}

/// Steps the run to its end, each state (seen from `ground` when given) recorded into every output;
/// an interrupt stops it between steps. Returns the solve that failed, if one did.
fn run(
    sim: &mut Simulation,
    outputs: &mut Vec<Output>,
    ground: Option<&nbar_solver::Body>,
) -> anyhow::Result<Option<nbar_solver::SolveError>> {
    let sys = &sim.mechanism().system();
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
    let frame_of = |s: &State| ground.map(|g| Inversion::of(sys, g, s));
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
    write_step(sim, outputs)?;
    let failure = loop {
        match sim.advance() {
            Ok(true) => {
                check_interrupt()?;
                write_step(sim, outputs)?;
                if sim.step() % 1024 == 0 {
                    progress.set_position(sim.step() as u64);
                }
            }
            Ok(false) => break None,
            Err(e) => break Some(e),
        }
    };
    progress.finish_and_clear();
    Ok(failure)
}

/// The run's events on standard error (limits, reversals, change points, failures) and its steps;
/// the exit status: 2 when it stopped at a limit.
fn report_events(
    sim: &Simulation,
    first: &nbar_solver::Driver,
    label: &str,
    on_limit: OnLimit,
    sweep: bool,
) -> ExitCode {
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
    code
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
