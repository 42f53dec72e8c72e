//! The other configurations a picture shows beside the one on show: the nearest few, so that a
//! mechanism with many assemblies stays readable.

use nbar_solver::State;

/// The `n` of `ghosts` nearest `state` (by the largest distance of a joint), nearest first: a
/// picture of a mechanism with many assemblies stays readable with the one or two nearest.
pub fn nearest_ghosts(state: &State, mut ghosts: Vec<State>, n: usize) -> Vec<State> {
    let far = |g: &State| {
        g.joints
            .iter()
            .zip(&state.joints)
            .map(|(a, b)| (a.p - b.p).length())
            .fold(0.0, f64::max)
    };
    ghosts.sort_by(|a, b| far(a).total_cmp(&far(b)));
    ghosts.truncate(n);
    ghosts
}

/// The ghosts a picture shows unless asked for all.
pub const DEFAULT_GHOSTS: usize = 2;
