//! Open chains as they move: the reachable region (an annulus) of a serial chain's free end, drawn
//! around the end and checked against its drivers' paths. (Closing open chains with the paper's
//! virtual ground vector is part of compiling a sketch: `compile::open`.)

use glam::DVec2;

use crate::system::{Angle, AngleVar, Length, LoopSystem, Role};

/// The reachable region of an open chain's free end, where it is an annulus: a serial chain of
/// rigid links turning at revolute joints (from a ground pivot, possibly reached from the virtual
/// vector's base through fixed ground vectors), no link of it in any other loop and no length of
/// it variable. Its links' lengths l₁ … lₙ (a plate's the distance across it between the chain's
/// joints) give the annulus max(0, 2·max lₖ − Σ lₖ) ≤ |E − C| ≤ Σ lₖ about the pivot C: the outer
/// radius with the chain stretched straight, the inner with the longest link folded back on the rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Workspace {
    /// The virtual vector of the end.
    pub vector: usize,
    /// The chain's ground pivot.
    pub centre: DVec2,
    /// The inner radius (0 when the end reaches its pivot).
    pub inner: f64,
    /// The outer radius.
    pub outer: f64,
}

/// The workspaces of `system`'s open chains that are annuli (see [`Workspace`]).
pub fn workspaces(system: &LoopSystem) -> Vec<Workspace> {
    let mut out = Vec::new();
    for (k, v) in system.vectors.iter().enumerate() {
        if !matches!(v.role, Role::Virtual { .. }) {
            continue;
        }
        let Some(lp) = system
            .loops
            .iter()
            .find(|l| l.terms.iter().any(|t| t.vector == k))
        else {
            continue;
        };
        let sign = lp.terms.iter().find(|t| t.vector == k).map_or(1.0, |t| t.sign);
        // Walking the loop the other way from the virtual vector's term: E − base = Σ −sign·sₜ·zₜ.
        let mut offset = DVec2::ZERO;
        let mut links: Vec<(AngleVar, DVec2)> = Vec::new();
        let mut annulus = true;
        for t in lp.terms.iter().filter(|t| t.vector != k) {
            let w = &system.vectors[t.vector];
            let s = -sign * t.sign;
            match (w.r, w.theta) {
                (Length::Fixed(r), Angle::Fixed(th)) => offset += s * r * crate::complex::unit(th),
                (Length::Fixed(r), Angle::Var { var, offset: c }) => {
                    let z = s * r * crate::complex::unit(c);
                    match links.iter_mut().find(|(a, _)| *a == var) {
                        Some((_, sum)) => *sum += z,
                        None => links.push((var, z)),
                    }
                }
                _ => annulus = false,
            }
        }
        // Each link turns freely: its angle is in no other loop.
        let other_loop = |var: AngleVar| {
            system.loops.iter().filter(|l| !std::ptr::eq(*l, lp)).any(|l| {
                l.terms
                    .iter()
                    .any(|t| matches!(system.vectors[t.vector].theta, Angle::Var { var: w, .. } if w == var))
            })
        };
        if !annulus || links.is_empty() || links.iter().any(|&(var, _)| other_loop(var)) {
            continue;
        }
        let lengths: Vec<f64> = links.iter().map(|(_, z)| z.length()).collect();
        let total: f64 = lengths.iter().sum();
        let longest = lengths.iter().copied().fold(0.0, f64::max);
        let base = v.from.map_or(DVec2::ZERO, |b| system.joints[b].seed);
        out.push(Workspace {
            vector: k,
            centre: base + offset,
            inner: (2.0 * longest - total).max(0.0),
            outer: total,
        });
    }
    out
}
