//! The forces of a run: every step's kinetostatics from the sketch's dynamics, solved once when a
//! plot, a readout or a contour first asks, each step's power balance checked. No egui.

use glam::DVec2;
use nbar_solver::Mechanism;
use nbar_solver::forces::{ForceError, ForcePlan, Forces};

use super::run::Run;

/// One step's forces: what the plots and the force contour read.
#[derive(Debug, Clone, PartialEq)]
pub struct StepForces {
    /// Each driver's effort.
    pub efforts: Vec<f64>,
    /// Each reaction (in the plan's order, [`ForceRun::reactions`]): the force on its body.
    pub reactions: Vec<DVec2>,
    /// Each spring's tension.
    pub springs: Vec<f64>,
    /// The output load over the first driver's effort.
    pub mechanical_advantage: Option<f64>,
    /// The drivers' power.
    pub input_power: f64,
    /// The kinetic energy.
    pub kinetic_energy: f64,
}

/// The forces of every step of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceRun {
    /// Per step: its forces, or why there are none (a dead centre: singular).
    pub steps: Vec<Result<StepForces, ForceError>>,
    /// The reactions' (joint, body) names, in the plan's order.
    pub reactions: Vec<(String, String)>,
}

impl ForceRun {
    /// Solves the forces of every step of `run` with `plan`, checked by the power balance.
    pub fn new(m: &Mechanism, plan: &ForcePlan, run: &Run) -> ForceRun {
        let sys = m.system();
        let mut f = Forces::default();
        let steps = (run.states.iter().zip(&run.times))
            .map(|(s, &t)| {
                plan.solve_checked(sys, s, t, &mut f)?;
                Ok(StepForces {
                    efforts: f.efforts.clone(),
                    reactions: f.reactions.iter().map(|r| r.2).collect(),
                    springs: f.springs.clone(),
                    mechanical_advantage: f.mechanical_advantage,
                    input_power: f.input_power,
                    kinetic_energy: f.kinetic_energy,
                })
            })
            .collect();
        ForceRun {
            steps,
            reactions: plan.reaction_names(sys),
        }
    }

    /// Step `k`'s forces, if it has them.
    pub fn at(&self, k: usize) -> Option<&StepForces> {
        self.steps.get(k).and_then(|s| s.as_ref().ok())
    }

    /// How many steps have no forces because they failed a check (not a dead centre).
    pub fn failed(&self) -> usize {
        (self.steps.iter())
            .filter(|s| matches!(s, Err(e) if !matches!(e, ForceError::Singular(_))))
            .count()
    }
}
