//! The force layer of a picture (`nbar render --forces`): at every pin the force it carries — on
//! the ground at a ground pivot (the bearing's load), else on the first body there — from the
//! kinetostatics of the state drawn; and the force contour's values.

use glam::DVec2;
use nbar_solver::forces::{ForcePlan, Forces};
use nbar_solver::{LoopSystem, State};

/// The forces of the state a scene draws, solved once by whoever builds the scene's options (the
/// command line's picture, each frame of an animation, the sketcher's step on show) and read by
/// both the pins' arrows and a force contour: the scene solves nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct SolvedForces {
    /// The force equations they were solved from (which name the bodies).
    pub plan: std::sync::Arc<ForcePlan>,
    /// The forces, checked by the power balance.
    pub forces: Forces,
}

impl SolvedForces {
    /// The forces of `plan` at `state` and `time`; `None` where the equations are singular (a dead
    /// centre) or the step fails its power balance.
    pub fn solve(
        plan: std::sync::Arc<ForcePlan>,
        system: &LoopSystem,
        state: &State,
        time: f64,
    ) -> Option<SolvedForces> {
        let mut forces = Forces::default();
        plan.solve_checked(system, state, time, &mut forces).ok()?;
        Some(SolvedForces { plan, forces })
    }
}

/// Each pin's (position, force) in solved forces `f` at `state`: at a ground pivot the ground's
/// share (the bearing's load), else the first body's.
pub fn pins_of(system: &LoopSystem, f: &Forces, state: &State) -> Vec<(DVec2, DVec2)> {
    let mut out: Vec<(usize, DVec2)> = Vec::new();
    for r in &f.reactions {
        let ground = system.joints[r.joint].ground;
        match out.iter_mut().find(|(k, _)| *k == r.joint) {
            // At a ground pivot the ground's share replaces the first body's.
            Some(entry) if ground && r.body.is_none() => entry.1 = r.force,
            Some(_) => {}
            None => out.push((r.joint, r.force)),
        }
    }
    out.into_iter()
        .map(|(j, force)| (state.joints[j].p, force))
        .collect()
}

/// The contour values of `state` for `quantity` over `range`: a force contour from the pins' forces
/// in `forces` (unknown without them), any other from the state.
pub fn contour(
    bodies: &[nbar_solver::Body],
    state: &State,
    (quantity, range): (nbar_solver::contour::Quantity, nbar_solver::contour::Range),
    forces: Option<&SolvedForces>,
) -> nbar_solver::contour::Contour {
    use nbar_solver::contour::Quantity;
    let solved = forces
        .filter(|_| quantity == Quantity::Force)
        .map(|f| (&*f.plan, &f.forces));
    nbar_solver::contour::contour_of(bodies, state, quantity, range, solved)
}
