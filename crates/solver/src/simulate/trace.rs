//! The traces of a run: the paths of joints and of points fixed on links.

use super::*;

/// A point whose path a run traces: a joint, or a point fixed on a link (a coupler point), given in
/// the link's frame (see [`crate::Body::point`]).
#[derive(Debug, Clone, PartialEq)]
pub enum TracePoint {
    /// A joint, by index.
    Joint(usize),
    /// A point of a body at local coordinates.
    OnBody(crate::links::Body, glam::DVec2),
}

impl TracePoint {
    /// The point's position at `state`.
    pub fn position(&self, mechanism: &Mechanism, state: &State) -> glam::DVec2 {
        match self {
            TracePoint::Joint(j) => state.joints.get(*j).map(|s| s.p).unwrap_or_default(),
            TracePoint::OnBody(body, local) => body.point(&mechanism.system, state, *local)[0],
        }
    }
}

/// Runs `options` and returns the path of each point (one position per step, the initial state
/// first), with the run's events.
///
/// # Errors
/// When the mechanism does not solve at a step.
pub fn trace(
    mechanism: &Mechanism,
    options: SimulationOptions,
    points: &[TracePoint],
) -> Result<(Vec<Vec<glam::DVec2>>, Vec<Event>), SolveError> {
    let mut sim = Simulation::new(mechanism, options)?;
    let mut paths: Vec<Vec<glam::DVec2>> = points
        .iter()
        .map(|p| {
            let mut v = Vec::with_capacity(sim.planned_steps() + 1);
            v.push(p.position(mechanism, sim.state()));
            v
        })
        .collect();
    while sim.advance()? {
        for (p, path) in points.iter().zip(&mut paths) {
            path.push(p.position(mechanism, sim.state()));
        }
    }
    Ok((paths, sim.events().to_vec()))
}
