//! Optimal path generation by any sketch as a template: the user names which sketch coordinates
//! vary (joints and points, `JOINT.x` / `JOINT.y`, each within bounds), which joint or point is
//! to pass the targets, and the targets' timing in the first driver's value (its angle for a
//! crank); slider-cranks, Watt II and Stephenson III six-bars, Jansen's leg and any sketch a
//! person draws are searched alike.
//!
//! A point of the search is a sketch: the template with the varied coordinates set, rebuilt (the
//! plan refitted: [`Mechanism::rebuilt`]), assembled as sketched, and driven by nbar's own
//! continuation from the sketched pose to the first target and on through the others in order
//! (steps of at most [`MAX_STEP`], the nearest root each time): a design whose run cannot get
//! there on its branch is infeasible. The residuals are the traced point's distance to each
//! target, their Jacobian exact from [`Mechanism::sensitivities`] — ∂p/∂coordinate at each
//! target's state, and ∂p/∂driver carried through the timing (uniform: every θⁱ moves with the
//! start; free: θⁱ = θ¹ + direction·Σₖ₍ᵢ gapₖ). The design is written redrawn at its first
//! target's pose ([`Mechanism::sketch_at`]), so that its run starts there.

use glam::DVec2;

use super::engine::{self, Progress, SearchSettings};
use super::path::{Bound, Objective, Timing};
use crate::plan::State;
use crate::sensitivity::Dimension;
use crate::simulate::{Schedule, Simulation, SimulationOptions};
use crate::{Error, Mechanism, Sketch};

/// The largest turn of the driver between two solves of the continuation (rad): 5°.
pub const MAX_STEP: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// A path-generation problem over a template sketch.
#[derive(Debug, Clone)]
pub struct TemplateProblem {
    /// The template (built from a sketch; its first driver is the input).
    pub template: Mechanism,
    /// The joint or point that is to pass the targets.
    pub point: String,
    /// The targets, in order.
    pub targets: Vec<DVec2>,
    /// Their timing, in the first driver's value (rad for an angle).
    pub timing: Timing,
    /// The varied coordinates (`JOINT.x`, `JOINT.y`) and their bounds.
    pub vary: Vec<(String, Bound)>,
    /// What is minimised.
    pub objective: Objective,
    /// Angles a link is to take at the targets, beside the point's places (motion generation) or
    /// alone with no point targets (function generation).
    pub angles: Option<AngleTargets>,
    /// Whether the input must turn a whole revolution on the design's branch (a crank), back to
    /// the first target's pose: tested by the continuation, like the targets.
    pub full_turn: bool,
    /// The least transmission angle at a joint, over every pose the continuation passes through
    /// (from the sketch to the last target, and the whole turn when asked).
    pub transmission: Option<Transmission>,
}

/// A transmission-angle constraint: at `joint`, where two moving links meet (a four-bar's
/// coupler and rocker at their pin), the angle μ between them keeps min(μ, 180° − μ) ≥ `least`.
#[derive(Debug, Clone, PartialEq)]
pub struct Transmission {
    /// The joint.
    pub joint: String,
    /// The least angle (rad).
    pub least: f64,
}

/// The angles a link of the template is to take, one per target.
#[derive(Debug, Clone, PartialEq)]
pub struct AngleTargets {
    /// The link (its angle: that of its reference edge, as the sketch's driver of it would set).
    pub link: String,
    /// The angle at each target (rad).
    pub values: Vec<f64>,
    /// Whether only the turns from the first target count (function generation: the output's
    /// turn against the input's), else the angles themselves (motion: the pose's angle).
    pub relative: bool,
    /// The residual's weight: a length for motion (so that an angle's miss is compared with a
    /// point's), 1 for function generation (radians).
    pub weight: f64,
}

/// Why a template problem cannot be searched, naming the item.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TemplateError {
    /// Occurs when the template was not built from a sketch.
    #[error("the template is in loop form: a template is a sketch")]
    NoSketch,
    /// Occurs when the traced point is not a joint or point of the sketch.
    #[error("point: no joint or point `{0}` in the template")]
    UnknownPoint(String),
    /// Occurs when a varied name is not a coordinate of the sketch.
    #[error("vary: {0}")]
    Dimension(#[from] crate::SensitivityError),
    /// Occurs when the template has no driver or its first drives a path.
    #[error("the template's first driver must set an angle or a length (it has {0})")]
    Driver(String),
    /// Occurs when the angle targets' link is not a moving link of the template.
    #[error("output: no moving link `{0}` in the template")]
    UnknownLink(String),
    /// Occurs when the transmission angle's joint is not where exactly two moving links meet.
    #[error("transmission_at: `{joint}` {message}")]
    TransmissionJoint {
        /// The joint given.
        joint: String,
        /// What is wrong with it.
        message: String,
    },
    /// Occurs when the targets' counts disagree.
    #[error("{points} point targets and {angles} angle targets: one of each per position, or angles alone")]
    Counts {
        /// Point targets.
        points: usize,
        /// Angle targets.
        angles: usize,
    },
    /// Occurs when the template does not assemble as sketched.
    #[error("the template does not assemble as sketched: {0}")]
    Template(#[from] Error),
}

/// A design found.
#[derive(Debug, Clone, PartialEq)]
pub struct TemplateCandidate {
    /// The design, drawn at its first target's pose.
    pub sketch: Sketch,
    /// The varied coordinates' values (in the template's pose).
    pub values: Vec<(String, f64)>,
    /// The first driver's value at each target.
    pub inputs: Vec<f64>,
    /// Where the traced point is at each target.
    pub reached: Vec<DVec2>,
    /// The distance from it to each target.
    pub errors: Vec<f64>,
    /// With a transmission constraint: the least transmission angle over the run (rad).
    pub least_transmission: Option<f64>,
    /// With angle targets: the link's angle at each target (rad), as the search's run has it.
    pub angles: Vec<f64>,
    /// With angle targets: each angle's miss (rad; of the turn from the first, for function
    /// generation).
    pub angle_errors: Vec<f64>,
    /// The objective.
    pub objective: f64,
    /// Whether it reaches every target on its branch in order, within every constraint.
    pub feasible: bool,
}

/// What a template search found.
#[derive(Debug, Clone, PartialEq)]
pub struct TemplateReport {
    /// The designs, best first (feasible first), at most the settings' `candidates`.
    pub candidates: Vec<TemplateCandidate>,
    /// Designs evaluated.
    pub evaluations: u64,
    /// Whether the caller stopped it before the end.
    pub stopped: bool,
}

/// A template search under way (see [`TemplateProblem::start`]).
pub struct TemplateSearch {
    run: engine::Run<Land>,
    candidates: usize,
}

impl TemplateSearch {
    /// Runs up to `generations` generations; `progress` is called after each and stops the search
    /// when it returns `false`. Returns whether the search is over.
    pub fn step(&mut self, generations: usize, progress: &mut dyn FnMut(Progress) -> bool) -> bool {
        self.run.step(generations, progress)
    }

    /// How far it has come.
    pub fn progress(&self) -> Progress {
        self.run.progress()
    }

    /// Whether it is over.
    pub fn is_done(&self) -> bool {
        self.run.is_done()
    }

    /// Stops it (the start under way is polished from where it is).
    pub fn stop(&mut self) {
        self.run.stop();
    }

    /// The designs found, best first (feasible first), the same design found twice listed once.
    pub fn report(self) -> TemplateReport {
        let wanted = self.candidates;
        let mut candidates: Vec<TemplateCandidate> = (self.run.outcome_ref().iter())
            .map(|(m, direction)| self.run.problem.candidate(m, *direction))
            .collect();
        let size = self.run.problem.size;
        candidates.sort_by(|a, b| {
            (!a.feasible)
                .cmp(&!b.feasible)
                .then(a.objective.total_cmp(&b.objective))
        });
        candidates.dedup_by(|a, b| {
            a.values
                .iter()
                .zip(&b.values)
                .all(|((_, x), (_, y))| (x - y).abs() <= 1e-6 * size)
        });
        candidates.truncate(wanted.max(1));
        let outcome = self.run.outcome();
        TemplateReport {
            candidates,
            evaluations: outcome.evaluations,
            stopped: outcome.stopped,
        }
    }
}

impl TemplateProblem {
    /// Searches for the best designs (see the module's documentation); `progress` as for
    /// [`super::PathProblem::search`].
    ///
    /// # Errors
    /// When the template, its point, its varied names or its driver are not usable, named.
    pub fn search(
        &self,
        settings: &SearchSettings,
        progress: &mut dyn FnMut(Progress) -> bool,
    ) -> Result<TemplateReport, TemplateError> {
        let mut run = self.start(settings)?;
        while !run.step(usize::MAX, progress) {}
        Ok(run.report())
    }

    /// A search to run in pieces ([`TemplateSearch::step`]): for a window that stays responsive
    /// and can cancel. The same designs as [`TemplateProblem::search`] for the same settings.
    ///
    /// # Errors
    /// As [`TemplateProblem::search`].
    pub fn start(&self, settings: &SearchSettings) -> Result<TemplateSearch, TemplateError> {
        let land = self.land()?;
        let branches: Vec<f64> = match self.timing {
            Timing::Free { .. } => vec![1.0, -1.0],
            _ => vec![1.0],
        };
        Ok(TemplateSearch {
            run: engine::Run::new(land, &branches, settings),
            candidates: settings.candidates,
        })
    }

    /// Checks the problem and lays out its free variables: the coordinates whose bounds differ,
    /// then the timing's.
    fn land(&self) -> Result<Land, TemplateError> {
        let m = &self.template;
        let sketch = m.sketch().ok_or(TemplateError::NoSketch)?.clone();
        let point = if self.targets.is_empty() && self.angles.is_some() {
            0
        } else {
            (m.system().joint_index(&self.point))
                .filter(|_| {
                    sketch.joints.iter().any(|j| j.id == self.point)
                        || sketch.points.iter().any(|p| p.id == self.point)
                })
                .ok_or_else(|| TemplateError::UnknownPoint(self.point.clone()))?
        };
        let link = match &self.angles {
            None => None,
            Some(a) => {
                let k = (m.system().vectors.iter())
                    .position(|v| {
                        v.name == a.link
                            && matches!(v.role, crate::system::Role::Link { .. })
                            && matches!(v.theta, crate::system::Angle::Var { .. })
                    })
                    .ok_or_else(|| TemplateError::UnknownLink(a.link.clone()))?;
                if !self.targets.is_empty() && a.values.len() != self.targets.len() {
                    return Err(TemplateError::Counts {
                        points: self.targets.len(),
                        angles: a.values.len(),
                    });
                }
                Some(k)
            }
        };
        let n = (self.targets.len()).max(self.angles.as_ref().map_or(0, |a| a.values.len()));
        match m.system().drivers.first().map(|d| d.target) {
            Some(crate::DriverTarget::Angle(_) | crate::DriverTarget::Length(_)) => {}
            Some(crate::DriverTarget::Path { .. }) => {
                return Err(TemplateError::Driver("a path driver".into()));
            }
            None => return Err(TemplateError::Driver("none".into())),
        }
        m.initial_state().map_err(Error::from)?;
        let mut land = Land {
            problem: self.clone(),
            sketch,
            slots: Vec::new(),
            lo: Vec::new(),
            hi: Vec::new(),
            dims: Vec::new(),
            point,
            link,
            n,
            transmission: match &self.transmission {
                None => None,
                Some(t) => Some((transmission_vectors(m, &t.joint)?, t.least)),
            },
            size: m.plan().size(),
        };
        for (k, (name, b)) in self.vary.iter().enumerate() {
            let Dimension::Coordinate { joint, x } = m.dimension(name)? else {
                return Err(TemplateError::Dimension(
                    crate::SensitivityError::UnknownDimension {
                        name: name.clone(),
                        message: "a template varies sketch coordinates (JOINT.x, JOINT.y)".into(),
                    },
                ));
            };
            land.dims.push((m.system().joints[joint].name.clone(), x));
            if b.is_fixed() {
                *land.coordinate(k) = b.lo;
            } else {
                land.push(Slot::Coordinate(k), *b);
            }
        }
        match &self.timing {
            Timing::Prescribed(_) => {}
            Timing::Uniform { start, .. } => land.push(Slot::Start, *start),
            Timing::Free { start } => {
                land.push(Slot::Start, *start);
                for i in 0..n.saturating_sub(1) {
                    land.push(Slot::Gap(i), Bound::new(0.0, std::f64::consts::TAU));
                }
            }
        }
        Ok(land)
    }

    /// The objective of residuals (x, y per target).
    fn objective_of(&self, residuals: &[f64]) -> f64 {
        self.objective.of(residuals)
    }
}

impl TemplateProblem {
    /// +1 where the driver's value increases from the first target to the last, −1 where it
    /// decreases.
    fn timing_direction(&self, inputs: &[f64]) -> f64 {
        match (inputs.first(), inputs.last()) {
            (Some(a), Some(b)) if b < a => -1.0,
            _ => 1.0,
        }
    }

    /// Re-checks a candidate with the solver's run: its sketch compiled like any file and run by
    /// the simulation (its own stepping, limits and branch continuity) through the targets' times;
    /// the traced point must be where the search put it, to [`super::CHECK_TOLERANCE`] of the
    /// size. Returns the largest deviation over the size.
    ///
    /// # Errors
    /// When the sketch does not compile, the run stops before a target, or lands elsewhere.
    pub fn verify(&self, c: &TemplateCandidate) -> Result<f64, super::CheckError> {
        use super::CheckError;
        let m = Mechanism::from_sketch(&c.sketch)?;
        // Function generation traces no point: the search recorded the first joint, as here.
        let point = if self.targets.is_empty() {
            0
        } else {
            (m.system().joint_index(&self.point)).ok_or(CheckError::Solver(Error::Model(
                crate::ModelError::Disconnected(self.point.clone()),
            )))?
        };
        let link =
            (self.angles.as_ref()).and_then(|a| m.system().vectors.iter().position(|v| v.name == a.link));
        let rate = m.system().drivers[0].rate.abs().max(f64::MIN_POSITIVE);
        let times: Vec<f64> = c.inputs.iter().map(|t| (t - c.inputs[0]).abs() / rate).collect();
        let options = SimulationOptions {
            schedule: Schedule::Times(times),
            ..SimulationOptions::default()
        };
        let mut sim = Simulation::new(&m, options).map_err(Error::from)?;
        let size = m.plan().size();
        let mut worst = 0.0f64;
        for (k, want) in c.reached.iter().enumerate() {
            if (k > 0 && !sim.advance().map_err(Error::from)?) || sim.step() != k {
                return Err(CheckError::Stopped { target: k + 1 });
            }
            let mut d = (sim.state().joints[point].p - *want).length() / size;
            if let (Some(link), Some(a)) = (link, c.angles.get(k)) {
                // The same angle, whole turns apart at most (the sketch's pose is read modulo 2π).
                let miss = sim.state().vectors[link].theta - a;
                let tau = std::f64::consts::TAU;
                d = d.max((miss - tau * (miss / tau).round()).abs());
            }
            if !(d <= super::CHECK_TOLERANCE) {
                return Err(CheckError::Deviates {
                    target: k + 1,
                    deviation: d,
                });
            }
            worst = worst.max(d);
        }
        Ok(worst)
    }
}

mod land;
#[cfg(test)]
mod tests;

/// What a free variable stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    /// A varied coordinate (index into `vary`).
    Coordinate(usize),
    /// The driver's value at the first target.
    Start,
    /// The driver's turn from target i to i + 1 (free timing).
    Gap(usize),
}

/// A design evaluated: its mechanism, the driver's value and the state at each target.
struct Evaluated {
    mechanism: Mechanism,
    inputs: Vec<f64>,
    states: Vec<State>,
    /// The least transmission angle over the poses passed (π/2 without a constraint).
    least_transmission: f64,
}

/// The problem laid out for the engine.
struct Land {
    problem: TemplateProblem,
    sketch: Sketch,
    slots: Vec<Slot>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    dims: Vec<(String, bool)>,
    point: usize,
    /// The angle targets' link's reference vector.
    link: Option<usize>,
    /// The number of positions (targets).
    n: usize,
    /// The transmission constraint: each link's vector at the joint with the sign that points it
    /// away from the joint, and the least angle.
    transmission: Option<([(usize, f64); 2], f64)>,
    size: f64,
}

/// The vectors of the two moving links that meet at `joint`, each with the sign that points it
/// away from the joint.
fn transmission_vectors(m: &Mechanism, joint: &str) -> Result<[(usize, f64); 2], TemplateError> {
    let bad = |message: String| TemplateError::TransmissionJoint {
        joint: joint.to_string(),
        message,
    };
    let system = m.system();
    let j = system
        .joint_index(joint)
        .ok_or_else(|| bad("is not a joint of the template".into()))?;
    let mut found: Vec<(String, usize, f64)> = Vec::new();
    for (k, v) in system.vectors.iter().enumerate() {
        let crate::system::Role::Link { link } = &v.role else {
            continue;
        };
        if !matches!(v.theta, crate::system::Angle::Var { .. }) || found.iter().any(|(l, _, _)| l == link) {
            continue;
        }
        let sign = if v.from.is_some_and(|f| f == j) {
            1.0
        } else if v.to.is_some_and(|t| t == j) {
            -1.0
        } else {
            continue;
        };
        found.push((link.clone(), k, sign));
    }
    match found.as_slice() {
        [(_, a, sa), (_, b, sb)] => Ok([(*a, *sa), (*b, *sb)]),
        other => Err(bad(format!(
            "joins {} moving link(s); the transmission angle is between two",
            other.len()
        ))),
    }
}
