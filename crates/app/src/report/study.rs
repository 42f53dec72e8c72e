//! What a design report says, worked out from the mechanism before any of it is written: one turn
//! of the run (reversing at its limits), its four-bar loops' class and transmission angles, the
//! driver's effort and every pin's largest force (each step's forces checked by the power balance),
//! the clearances of its shapes, and its joints' tolerance bands. Every number comes from the
//! solver, and a step that fails a check is counted, never shown.

use nbar_solver::forces::{ForceError, ForceRun};
use nbar_solver::interference::{Build, Clearance, Run, clearances};
use nbar_solver::simulate::Event;
use nbar_solver::tolerance::{Tolerance, Widest};
use nbar_solver::{FourBar, Mechanism, Simulation, SimulationOptions, SolveError, State};

/// A run of one turn: its states, the drivers' values and the times.
pub struct Turn {
    /// The states, step by step.
    pub states: Vec<State>,
    /// The drivers' values at each step.
    pub inputs: Vec<Vec<nbar_solver::DriverValue>>,
    /// The time of each step.
    pub times: Vec<f64>,
    /// What happened on the way: limits, reversals, change points.
    pub events: Vec<Event>,
}

impl Turn {
    /// One turn of `m` in `steps` steps (the default run's otherwise), reversing at a limit.
    ///
    /// # Errors
    /// When the mechanism does not solve along the run.
    pub fn of(m: &Mechanism, steps: Option<usize>) -> Result<Turn, SolveError> {
        let mut sim = Simulation::new(m, SimulationOptions::turn(m, steps))?;
        let mut turn = Turn {
            states: vec![sim.state().clone()],
            inputs: vec![sim.input().to_vec()],
            times: vec![sim.time()],
            events: Vec::new(),
        };
        while sim.advance()? {
            turn.states.push(sim.state().clone());
            turn.inputs.push(sim.input().to_vec());
            turn.times.push(sim.time());
        }
        turn.events = sim.events().to_vec();
        Ok(turn)
    }

    /// The first driver's value at each step, in degrees for an angle.
    pub fn driver_axis(&self, m: &Mechanism) -> Vec<f64> {
        let angle = m
            .system()
            .drivers
            .first()
            .is_some_and(nbar_solver::Driver::is_angle);
        (self.inputs.iter())
            .map(|i| {
                i.first()
                    .map_or(f64::NAN, |d| if angle { d.value.to_degrees() } else { d.value })
            })
            .collect()
    }
}

/// A four-bar loop over the turn.
pub struct FourBarStudy {
    /// The loop and its class.
    pub four_bar: FourBar,
    /// Its transmission angle at each step (degrees).
    pub transmission: Vec<f64>,
}

impl FourBarStudy {
    /// The least and greatest transmission angle (degrees).
    pub fn range(&self) -> (f64, f64) {
        let min = self.transmission.iter().copied().fold(f64::INFINITY, f64::min);
        let max = self
            .transmission
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max);
        (min, max)
    }
}

/// The largest force at one pin over the turn.
pub struct PinMaximum {
    /// The joint.
    pub joint: String,
    /// The body it acts on.
    pub body: String,
    /// The largest magnitude.
    pub force: f64,
    /// The step where it is largest.
    pub step: usize,
}

/// The forces over the turn.
pub struct ForceStudy {
    /// Each driver's name and its effort at each step (NaN where the step has no forces).
    pub efforts: Vec<(String, Vec<f64>)>,
    /// Every pin's largest force, largest first.
    pub pins: Vec<PinMaximum>,
    /// Steps without forces at a dead centre (the equations are singular there).
    pub singular: usize,
    /// Steps whose forces failed a check (the power balance): none shown.
    pub failed: usize,
}

/// Everything the report says.
pub struct Study {
    /// The run.
    pub turn: Turn,
    /// The four-bar loops.
    pub four_bars: Vec<FourBarStudy>,
    /// The forces, or why there are none.
    pub forces: Result<ForceStudy, ForceError>,
    /// The shapes as built and their clearances, tightest first, or why the shapes could not be
    /// built.
    pub interference: Result<(Build, Vec<Clearance>), String>,
    /// The tolerances the bands are for, and what they are in words.
    pub tolerances: (Vec<Tolerance>, String),
    /// Every joint's widest band, or why there are none.
    pub bands: Result<Vec<Widest>, String>,
}

impl Study {
    /// Works out the report of `m` over one turn of `steps` steps.
    ///
    /// # Errors
    /// When the mechanism does not solve along its run.
    pub fn of(m: &Mechanism, steps: Option<usize>) -> Result<Study, SolveError> {
        let turn = Turn::of(m, steps)?;
        let four_bars = (m.system().four_bars().into_iter())
            .map(|four_bar| FourBarStudy {
                transmission: (turn.states.iter())
                    .map(|s| four_bar.transmission_angle(s).to_degrees())
                    .collect(),
                four_bar,
            })
            .collect();
        let forces = force_study(m, &turn);
        let interference = Build::new(m, m.sketch().and_then(|s| s.shapes.as_deref()))
            .map(|build| {
                let run = Run {
                    states: &turn.states,
                    inputs: &turn.inputs,
                };
                let mut found = clearances(m, &build, run);
                found.sort_by(|a, b| a.least.clearance.total_cmp(&b.least.clearance));
                (build, found)
            })
            .map_err(|e| e.to_string());
        let tolerances = tolerances_of(m);
        let bands = m
            .widest_bands(&turn.states, &tolerances.0)
            .map_err(|(step, e)| format!("at step {step}: {e}"));
        Ok(Study {
            turn,
            four_bars,
            forces,
            interference,
            tolerances,
            bands,
        })
    }
}

/// The file's tolerances, else every hole within ±0.1 % of the mechanism's size.
fn tolerances_of(m: &Mechanism) -> (Vec<Tolerance>, String) {
    if let Ok(Some(t)) = m.file_tolerances() {
        return (t, "the file's tolerances".into());
    }
    let holes = 1e-3 * m.system().size();
    match m.uniform_tolerances(holes, 0.0) {
        Ok(t) => (
            t,
            format!(
                "every hole within ±{} (0.1 % of the mechanism's size; the file gives none)",
                super::page::num(holes)
            ),
        ),
        Err(_) => (Vec::new(), "none".into()),
    }
}

/// The forces of every step of `turn`, from the file's dynamics (masses, loads, springs).
fn force_study(m: &Mechanism, turn: &Turn) -> Result<ForceStudy, ForceError> {
    let plan = m.force_plan(true)?;
    let run = ForceRun::new(m.system(), &plan, &turn.states, &turn.times);
    let sys = m.system();
    let efforts = (sys.drivers.iter().enumerate())
        .map(|(d, driver)| {
            let values = (0..turn.states.len())
                .map(|k| run.at(k).map_or(f64::NAN, |f| f.efforts[d]))
                .collect();
            (driver.name.clone(), values)
        })
        .collect();
    let mut pins: Vec<PinMaximum> = (run.reactions.iter().enumerate())
        .map(|(r, (joint, body))| {
            let (step, force) = (0..turn.states.len())
                .filter_map(|k| run.at(k).map(|f| (k, f.reactions[r].length())))
                .fold((0, 0.0), |best, x| if x.1 > best.1 { x } else { best });
            PinMaximum {
                joint: joint.clone(),
                body: body.clone(),
                force,
                step,
            }
        })
        .collect();
    pins.sort_by(|a, b| b.force.total_cmp(&a.force));
    let singular = (run.steps.iter())
        .filter(|s| matches!(s, Err(ForceError::Singular(_))))
        .count();
    Ok(ForceStudy {
        efforts,
        pins,
        singular,
        failed: run.failed(),
    })
}
