//! The forces of a state listed by name, in one order that every reader takes (the CSV columns and
//! the JSON and MCAP fields, `nbar check`, the sketcher's tables and plots): each driver's effort,
//! each pin's force on each body at it (x, y), each slider's normal force and moment, each spring's
//! tension, each damper's force or torque, the mechanical advantage (with an output), the drivers'
//! power and the kinetic energy. And the forces of every state of a run, each checked.

use glam::DVec2;

use super::{Dynamics, ForceError, ForcePlan, Forces};
use crate::state::State;
use crate::system::{LoopSystem, Role};

impl ForcePlan {
    /// The names of the forces of a state, in the order [`Forces::values`] gives them:
    /// `effort.DRIVER`, `reaction.JOINT.BODY.x` and `.y`, `slider.VECTOR.normal` and `.moment`,
    /// `spring.ID.tension`, `damper.ID.torque` or `.force`, `mechanical_advantage` (with an output
    /// load), `power.input`, `energy.kinetic`.
    pub fn names(&self, system: &LoopSystem, dynamics: Option<&Dynamics>) -> Vec<String> {
        let mut names: Vec<String> = (system.drivers.iter())
            .map(|d| format!("effort.{}", d.name))
            .collect();
        for (j, b) in self.reaction_names(system) {
            names.push(format!("reaction.{j}.{b}.x"));
            names.push(format!("reaction.{j}.{b}.y"));
        }
        for v in &system.vectors {
            if matches!(v.role, Role::Slider { .. }) {
                names.push(format!("slider.{}.normal", v.name));
                names.push(format!("slider.{}.moment", v.name));
            }
        }
        for s in dynamics.iter().flat_map(|d| &d.springs) {
            names.push(format!("spring.{}.tension", s.id));
        }
        for d in dynamics.iter().flat_map(|d| &d.dampers) {
            let what = if d.links.is_some() { "torque" } else { "force" };
            names.push(format!("damper.{}.{what}", d.id));
        }
        if dynamics.is_some_and(|d| d.output.is_some()) {
            names.push("mechanical_advantage".into());
        }
        names.push("power.input".into());
        names.push("energy.kinetic".into());
        names
    }
}

impl Forces {
    /// The values, in the order of [`ForcePlan::names`], into `out` (cleared first): a mechanical
    /// advantage where the effort is zero is NaN, which writers show as an empty field.
    pub fn values(&self, dynamics: Option<&Dynamics>, out: &mut Vec<f64>) {
        out.clear();
        out.extend(&self.efforts);
        for r in &self.reactions {
            out.extend([r.force.x, r.force.y]);
        }
        for s in &self.sliders {
            out.extend([s.normal, s.moment]);
        }
        out.extend(&self.springs);
        out.extend(&self.dampers);
        if dynamics.is_some_and(|d| d.output.is_some()) {
            out.push(self.mechanical_advantage.unwrap_or(f64::NAN));
        }
        out.extend([self.input_power, self.kinetic_energy]);
    }
}

/// One step's forces, as a run keeps them: what the plots, the tables and the force contour read.
#[derive(Debug, Clone, PartialEq)]
pub struct StepForces {
    /// Each driver's effort.
    pub efforts: Vec<f64>,
    /// Each reaction's force (in the plan's order, [`ForceRun::reactions`]).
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

/// The forces of every state of a run, each solved once and checked by the power balance.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceRun {
    /// Per step: its forces, or why there are none (singular at a dead centre; a failed check).
    pub steps: Vec<Result<StepForces, ForceError>>,
    /// The reactions' (joint, body) names, in the plan's order.
    pub reactions: Vec<(String, String)>,
}

impl ForceRun {
    /// Solves the forces of each of `states` (at its time in `times`) with `plan`, each checked by
    /// the power balance.
    pub fn new(system: &LoopSystem, plan: &ForcePlan, states: &[State], times: &[f64]) -> ForceRun {
        let mut f = Forces::default();
        let steps = (states.iter().zip(times))
            .map(|(s, &t)| {
                plan.solve_checked(system, s, t, &mut f)?;
                Ok(StepForces {
                    efforts: f.efforts.clone(),
                    reactions: f.reactions.iter().map(|r| r.force).collect(),
                    springs: f.springs.clone(),
                    mechanical_advantage: f.mechanical_advantage,
                    input_power: f.input_power,
                    kinetic_energy: f.kinetic_energy,
                })
            })
            .collect();
        ForceRun {
            steps,
            reactions: plan.reaction_names(system),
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
