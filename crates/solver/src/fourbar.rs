//! Facts about the four-bar loops of a mechanism: Grashof class and transmission angle.
//!
//! A loop of four fixed-length vectors, one of them fixed (the ground, length g), is a four-bar. With
//! s and l its shortest and longest links and p, q the others, Grashof's condition s + l < p + q means
//! the shortest link can turn fully relative to the others: the four-bar is a double-crank when the
//! shortest is the ground, a crank-rocker when it is next to the ground, a double-rocker when it is the
//! coupler. s + l = p + q is a change-point mechanism (it can fold flat); s + l > p + q a triple-rocker.

use std::fmt;

use crate::plan::State;
use crate::system::{Angle, AngleVar, DriverTarget, JointId, Length, LoopSystem};

/// The Grashof class of a four-bar.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grashof {
    /// Shortest link next to the ground: it turns fully, the opposite one rocks.
    CrankRocker,
    /// Shortest link is the ground: both links next to it turn fully.
    DoubleCrank,
    /// Shortest link is the coupler: neither link next to the ground turns fully.
    DoubleRocker,
    /// s + l = p + q: passes through a flat (change-point) position.
    ChangePoint,
    /// s + l > p + q: no link turns fully.
    TripleRocker,
}

impl fmt::Display for Grashof {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Grashof::CrankRocker => "crank-rocker",
            Grashof::DoubleCrank => "double-crank",
            Grashof::DoubleRocker => "double-rocker",
            Grashof::ChangePoint => "change-point",
            Grashof::TripleRocker => "triple-rocker",
        })
    }
}

/// A four-bar loop: which vectors play which part.
#[derive(Debug, Clone, PartialEq)]
pub struct FourBar {
    /// The loop's index.
    pub loop_index: usize,
    /// Vectors (indices into [`LoopSystem::vectors`]): ground, input (the driven one when a link next to
    /// the ground is driven), coupler, output.
    pub ground: usize,
    /// See `ground`.
    pub input: usize,
    /// See `ground`.
    pub coupler: usize,
    /// See `ground`.
    pub output: usize,
    /// Link lengths in that order.
    pub lengths: [f64; 4],
    /// Its class.
    pub class: Grashof,
}

impl FourBar {
    /// The transmission angle μ ∈ [0, π]: the angle between the coupler and the output link.
    pub fn transmission_angle(&self, state: &State) -> f64 {
        let d = state.vectors[self.coupler].theta - state.vectors[self.output].theta;
        d.sin().atan2(d.cos()).abs()
    }

    /// ω_out/ω_in from the instant centres, from the positions alone: the centre I of the input and
    /// output links lies on the line of the ground pivots A₀B₀ and on the coupler's line AB (Kennedy),
    /// and moves with both links, ω_in J(I − A₀) = ω_out J(I − B₀), so along d = B₀ − A₀
    ///
    /// ω_out/ω_in = (I − A₀)·d / (I − B₀)·d,
    ///
    /// which is 1 when the coupler is parallel to the ground (I at infinity). The ideal (lossless)
    /// mechanical advantage T_out/T_in is its inverse, by power balance. `None` when the output link
    /// lines up with the coupler (I at B₀: the input cannot move) or the loop's joints are unknown.
    pub fn velocity_ratio(&self, system: &LoopSystem, state: &State) -> Option<f64> {
        let ends = |v: usize| (system.vectors[v].from, system.vectors[v].to);
        let (g, i, o) = (ends(self.ground), ends(self.input), ends(self.output));
        let split = |link: (Option<JointId>, Option<JointId>)| -> Option<(JointId, JointId)> {
            let (x, y) = (link.0?, link.1?);
            let on_ground = |j| Some(j) == g.0 || Some(j) == g.1;
            if on_ground(x) {
                Some((x, y))
            } else if on_ground(y) {
                Some((y, x))
            } else {
                None
            }
        };
        let ((a0, a), (b0, b)) = (split(i)?, split(o)?);
        let p = |j: JointId| state.joints[j].p;
        let d = p(b0) - p(a0);
        let Some(centre) = crate::centres::intersect(p(a0), d, p(a), p(b) - p(a)) else {
            return Some(1.0);
        };
        let den = (centre - p(b0)).dot(d);
        if den.abs() <= 1e-12 * d.length_squared() {
            return None;
        }
        Some((centre - p(a0)).dot(d) / den)
    }
}

/// Classifies lengths [ground, input, coupler, output].
pub fn grashof(lengths: [f64; 4]) -> Grashof {
    let mut sorted = lengths;
    sorted.sort_by(f64::total_cmp);
    let (s, p, q, l) = (sorted[0], sorted[1], sorted[2], sorted[3]);
    let tol = 1e-12 * l;
    if (s + l - (p + q)).abs() <= tol {
        return Grashof::ChangePoint;
    }
    if s + l > p + q {
        return Grashof::TripleRocker;
    }
    let shortest = (0..4)
        .min_by(|&a, &b| lengths[a].total_cmp(&lengths[b]))
        .unwrap_or(0);
    match shortest {
        0 => Grashof::DoubleCrank,
        2 => Grashof::DoubleRocker,
        _ => Grashof::CrankRocker,
    }
}

impl LoopSystem {
    /// Every loop that is a four-bar: four fixed-length vectors, exactly one of them fixed in angle.
    pub fn four_bars(&self) -> Vec<FourBar> {
        let driven: Vec<AngleVar> = self
            .drivers
            .iter()
            .filter_map(|d| match d.target {
                DriverTarget::Angle(a) => Some(a),
                DriverTarget::Length(_) | DriverTarget::Path { .. } => None,
            })
            .collect();
        let mut out = Vec::new();
        for (li, l) in self.loops.iter().enumerate() {
            if l.terms.len() != 4 {
                continue;
            }
            let vs: Vec<usize> = l.terms.iter().map(|t| t.vector.0).collect();
            let fixed_length = vs.iter().all(|&v| matches!(self.vectors[v].r, Length::Fixed(_)));
            let grounds: Vec<usize> = (0..4)
                .filter(|&k| matches!(self.vectors[vs[k]].theta, Angle::Fixed(_)))
                .collect();
            if !fixed_length || grounds.len() != 1 {
                continue;
            }
            let g = grounds[0];
            let (a, c, b) = ((g + 1) % 4, (g + 2) % 4, (g + 3) % 4);
            let is_driven = |k: usize| matches!(self.vectors[vs[k]].theta, Angle::Var { var, .. } if driven.contains(&var));
            let (input, output) = if is_driven(b) && !is_driven(a) {
                (b, a)
            } else {
                (a, b)
            };
            let len = |k: usize| match self.vectors[vs[k]].r {
                Length::Fixed(r) => r,
                Length::Var(_) => 0.0,
            };
            let lengths = [len(g), len(input), len(c), len(output)];
            out.push(FourBar {
                loop_index: li,
                ground: vs[g],
                input: vs[input],
                coupler: vs[c],
                output: vs[output],
                lengths,
                class: grashof(lengths),
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn classes() {
        assert_eq!(grashof([6.0, 2.0, 7.0, 9.0]), Grashof::CrankRocker);
        assert_eq!(grashof([2.0, 6.0, 7.0, 9.0]), Grashof::DoubleCrank);
        assert_eq!(grashof([6.0, 7.0, 2.0, 9.0]), Grashof::DoubleRocker);
        assert_eq!(grashof([4.0, 2.0, 4.0, 2.0]), Grashof::ChangePoint);
        assert_eq!(grashof([4.0, 3.0, 2.0, 2.0]), Grashof::TripleRocker);
    }
}
