//! The forces of a run, as the sketcher keeps them: the solver's [`ForceRun`] of every state of the
//! run, solved once when a plot, a readout or a contour first asks. No egui.

use nbar_solver::Mechanism;
pub use nbar_solver::forces::{ForcePlan, ForceRun, StepForces};

use super::run::Run;

/// The forces of every step of `run`, with `plan`, each checked by the power balance.
pub fn force_run(m: &Mechanism, plan: &ForcePlan, run: &Run) -> ForceRun {
    ForceRun::new(m.system(), plan, &run.states, &run.times)
}
