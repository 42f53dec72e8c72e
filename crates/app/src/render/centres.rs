//! The instant-centre layer of a picture: the chosen pairs' centres at the state drawn, as labelled
//! marks (`I₁₃`, bodies numbered from the ground as 1), and their fixed and moving centrodes over a
//! run, drawn like traces (the fixed one solid, the moving one lighter).

use glam::DVec2;
use nbar_solver::{Centres, InstantCentre, Mechanism, State};

use super::geometry::Polyline;
use super::theme::{Rgba, Theme};

/// One centre to mark.
#[derive(Debug, Clone, PartialEq)]
pub struct CentreMark {
    /// Where it is.
    pub at: DVec2,
    /// `I₁₃`.
    pub label: String,
    /// A pin's (or slide's) centre, known without computing it.
    pub primary: bool,
    /// Its pair (an index into [`Centres::pairs`]).
    pub pair: usize,
}

/// The instant-centre layer of a scene: the mechanism's bodies and pairs (found once for it) and the
/// pairs marked; `None` for no layer.
pub type CentreLayer = Option<(std::sync::Arc<Centres>, Vec<usize>)>;

/// How far from the mechanism's centre, in its sizes, centres are marked and centrodes drawn: a
/// centre far away says little in a picture of the mechanism (`nbar check` lists them all).
pub const CENTRE_REACH: f64 = 4.0;

/// The pairs a layer shows: `spec` as [`Centres::parse_pairs`] takes it, or with `None` the secondary
/// pairs (those that are not a pin or a slide, whose centres are the ones worth drawing).
///
/// # Errors
/// When `spec` names no pair of the mechanism's bodies.
pub fn chosen_pairs(
    centres: &Centres,
    spec: Option<&str>,
) -> Result<Vec<usize>, nbar_solver::centres::PairError> {
    match spec {
        Some(s) if !s.trim().is_empty() && s.trim() != "secondary" => centres.parse_pairs(s),
        _ => Ok((0..centres.pairs.len())
            .filter(|&k| centres.pairs[k].primary.is_none())
            .collect()),
    }
}

/// The middle of the joints at `state` and the mechanism's size: where "near" is measured from.
fn middle(m: &Mechanism, state: &State) -> (DVec2, f64) {
    let n = state.joints.len().max(1) as f64;
    (
        state.joints.iter().map(|j| j.p).sum::<DVec2>() / n,
        m.system().size(),
    )
}

/// The marks of the centres of `pairs` at `state` (those at infinity or farther than
/// [`CENTRE_REACH`] sizes are left out).
pub fn centre_marks(m: &Mechanism, centres: &Centres, pairs: &[usize], state: &State) -> Vec<CentreMark> {
    let (mid, size) = middle(m, state);
    let mut at = Vec::with_capacity(pairs.len());
    centres.compute_some(state, pairs, &mut at);
    pairs
        .iter()
        .zip(at)
        .filter_map(|(&k, c)| match c {
            InstantCentre::At(p) if (p - mid).length() <= CENTRE_REACH * size => Some(CentreMark {
                at: p,
                label: centres.label(k),
                primary: centres.pairs[k].primary.is_some(),
                pair: k,
            }),
            _ => None,
        })
        .collect()
}

/// The fixed and moving centrodes of `pairs` over `states`, drawn at `now`, as polylines in world
/// coordinates: fixed ones first (see [`Centres::centrodes`]).
pub fn centrode_paths(
    m: &Mechanism,
    centres: &Centres,
    pairs: &[usize],
    states: &[State],
    now: &State,
) -> [Vec<Vec<DVec2>>; 2] {
    let (mid, size) = middle(m, now);
    let mut out: [Vec<Vec<DVec2>>; 2] = [Vec::new(), Vec::new()];
    for &k in pairs {
        let [fixed, moving] = centres.centrodes(k, states, now, mid, CENTRE_REACH * size);
        out[0].extend(fixed);
        out[1].extend(moving);
    }
    out
}

/// The centrode polylines of a scene: fixed ones in the centre colour, moving ones halfway to the
/// background (opaque, so that overlapping segments do not bead).
pub(super) fn centrode_lines(paths: &[Vec<Vec<DVec2>>; 2], theme: Theme, unit: f64) -> Vec<Polyline> {
    let (colour, bg) = (theme.centre(), theme.background());
    let lighter: Rgba = std::array::from_fn(|i| if i == 3 { 1.0 } else { 0.5 * (colour[i] + bg[i]) });
    paths[0]
        .iter()
        .map(|p| (p, colour))
        .chain(paths[1].iter().map(|p| (p, lighter)))
        .map(|(p, c)| Polyline {
            points: p.clone(),
            radius: 0.004 * unit,
            colour: c,
        })
        .collect()
}
