//! The solve plan (paper §3.1.3), built once per mechanism: repeatedly take a loop with at most two
//! unknown scalars, solve it, mark them known, and continue — preferring loops that share a variable
//! with the loop just solved — until every variable is known. Each step records its loop, its paper
//! case and its unknowns, and how each of its terms enters the equations, so that solving a step at
//! run time is straight-line arithmetic with no search and no allocation.
//!
//! Per step, after the closed-form position (see [`PositionCase`]), velocity and acceleration are
//! linear in the same unknowns with the same coefficient columns (the loop's Jacobian):
//!
//! * velocity (paper eq. 3): Σ sₖ(ṙₖ + i rₖ ωₖ)e^{iθₖ} = 0; an unknown ω of angle variable φ has the
//!   column Σ_{θₖ = φ + cₖ} i sₖ rₖ e^{iθₖ}, an unknown ṙ of vector p the column s_p e^{iθ_p};
//! * acceleration (paper eq. 5): Σ sₖ((r̈ₖ − rₖωₖ²) + i(2ṙₖωₖ + rₖαₖ))e^{iθₖ} = 0, with the same columns for
//!   the unknown α and r̈.
//!
//! Each is a 2×2 system x₀c₀ + x₁c₁ = −R, solved by Cramer's rule with 2-D cross products:
//! x₀ = (c₁ × R)/(c₀ × c₁), x₁ = (R × c₀)/(c₀ × c₁); a vanishing c₀ × c₁ is a toggle position.

use std::collections::BTreeSet;

use glam::DVec2;

use crate::block::{LoopBlock, find_block, unknowns_of_loops};
use crate::cases::{self, CaseFailure, Root};
use crate::complex::{cross, i_times, mul, unit};
use crate::error::{PlanError, SolveError, StuckLoop};
use crate::system::{Angle, AngleVar, DriverTarget, JointPlacement, Length, LengthVar, LoopSystem, VarKind};
mod blocks;
mod build;
mod check;
mod kernel;
mod mobility;
mod order;
mod rates;
mod solve;
mod sweep;
#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests;

pub use crate::block::{BLOCK_TOLERANCE, MAX_BLOCK_LOOPS, MAX_ITERATIONS};
pub use crate::cases::PositionCase;
pub use crate::state::{Branching, Configuration, DriverValue, JointState, State, Unknown, VectorState};
use crate::state::{FIXED, VarState};
pub(crate) use order::default_driven_angles;
pub use sweep::{Sweep, SweepError};

/// A known moving term of a dyad step, its constant factors folded when the plan is built: the term
/// is `w · L[lslot] · e^{i·A[aslot]}`, with `w = sign · scale · e^{i·offset}` (a fixed length points
/// at the constant slot 0, whose value is 1 and rates 0).
#[derive(Debug, Clone, Copy)]
pub(super) struct KnownTerm {
    w: DVec2,
    lslot: u32,
    aslot: u32,
}

impl KnownTerm {
    fn of(sign: f64, s: &Source) -> KnownTerm {
        KnownTerm {
            w: sign * s.scale * s.unit,
            lslot: s.lslot as u32,
            aslot: s.aslot as u32,
        }
    }

    /// The term's vector z = w·r·e^{iθ} and its two derivatives ż = (ṙ + irω)·e, z̈ = ((r̈ − rω²) +
    /// i(2ṙω + rα))·e, with e = w·e^{iθ}, from its angle and length variables.
    ///
    /// A fixed length (the constant slot 0: r = 1, ṙ = r̈ = 0) takes the short forms ż = iωe and
    /// z̈ = iαe − ω²e, the same numbers (the terms dropped are exact zeros).
    #[inline]
    fn eval_of(&self, angle: &VarState, length: &VarState) -> [DVec2; 3] {
        let e = mul(angle.unit, self.w);
        let (omega, alpha) = (angle.rate, angle.accel);
        let ie = i_times(e);
        if self.lslot == 0 {
            return [e, omega * ie, alpha * ie - (omega * omega) * e];
        }
        let (r, rdot, rddot) = (length.value, length.rate, length.accel);
        let rw = r * omega;
        [
            r * e,
            rdot * e + rw * ie,
            (rddot - rw * omega) * e + (2.0 * rdot * omega + r * alpha) * ie,
        ]
    }

    /// [`KnownTerm::eval_of`] in `state`.
    #[inline]
    fn eval(&self, state: &State) -> [DVec2; 3] {
        self.eval_of(
            &state.angles[self.aslot as usize],
            &state.lengths[self.lslot as usize],
        )
    }

    /// The term's vector alone.
    #[inline]
    fn position_of(&self, angle: &VarState, length: &VarState) -> DVec2 {
        length.value * mul(angle.unit, self.w)
    }
}

/// A moving joint placed from its parent along a vector (the placement tree, parents first), the
/// vector's constant factors folded: p = p_parent + z, with z the [`KnownTerm`] of sign · vector.
#[derive(Debug, Clone, Copy)]
pub(super) struct JointTerm {
    joint: u32,
    parent: u32,
    term: KnownTerm,
}

/// The most two-root steps whose configurations [`SolvePlan::configurations`] enumerates (2ⁿ solves).
pub const MAX_ENUMERATED_BRANCHES: usize = 16;

/// How a loop term enters its step's equations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Class {
    /// Length and angle known.
    Known,
    /// Its angle is the step's unknown angle in this slot; its length is known.
    Angle(u8),
    /// Its length is the step's unknown length in this slot; its angle is known.
    Length(u8),
    /// Both its angle (first slot) and its length (second slot) are the step's unknowns.
    Both(u8, u8),
}

#[derive(Debug, Clone, Copy)]
struct PlanTerm {
    sign: f64,
    vector: u32,
    class: Class,
    /// Fixed length and fixed angle: a constant of the position equation, absent from the rates.
    constant: bool,
}

/// Where a vector's values come from, copied from the system so the plan runs on its own, without
/// branches: r = scale · L[lslot] and θ = A[aslot] + offset, where slot 0 of both variable arrays is
/// a constant (length 1, angle 0, rates 0) that fixed lengths and angles point to.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Source {
    lslot: usize,
    scale: f64,
    aslot: usize,
    offset: f64,
    /// e^{i·offset}.
    unit: DVec2,
}

/// One step of the plan: one loop solved for its unknowns.
#[derive(Debug, Clone)]
pub struct Step {
    /// The loop (index into [`LoopSystem::loops`]).
    pub loop_index: usize,
    /// The paper's case.
    pub case: PositionCase,
    /// Its unknowns: angles first, then lengths.
    pub unknowns: Vec<Unknown>,
    /// Its slot in a [`Configuration`], for a step with two roots.
    pub branch: Option<usize>,
    /// For a block of loops solved together: their indices (else empty).
    pub block_loops: Vec<usize>,
    block: Option<usize>,
    angles: [usize; 2],
    lengths: [usize; 2],
    n_angles: u8,
    n_lengths: u8,
    nonnegative: bool,
    terms: (u32, u32),
    /// Σ of the constant known terms.
    k_const: DVec2,
    /// When every unknown-angle term has a fixed length, the groups A₀, A₁ are constants.
    a_const: Option<[DVec2; 2]>,
    /// Case 4's prepared constants, when `a_const` is known.
    prepared4: Option<cases::Prepared4>,
    /// For a compiled dyad step (case 4 with constant groups): its known moving terms, a range of
    /// `SolvePlan::known` (see [`SolvePlan::compile`]).
    fast: Option<(u32, u32)>,
}

/// A virtual vector's free end, as the plan's messages name it.
#[derive(Debug, Clone)]
struct PlanEnd {
    /// The end's joint id.
    end: String,
    /// The first loop the virtual vector is a term of.
    loop_index: usize,
    /// Its length variable.
    length: Option<usize>,
    /// Whether a driver sets its length or angle (inverse kinematics): a loop through it that cannot
    /// close is then an end out of reach.
    driven: bool,
}

/// The virtual vectors' free ends of `system`.
fn plan_ends(system: &LoopSystem) -> Vec<PlanEnd> {
    let driven = |kind: VarKind| matches!(kind, VarKind::Driven(_));
    (system.vectors.iter().enumerate())
        .filter_map(|(k, v)| {
            let crate::system::Role::Virtual { end } = &v.role else {
                return None;
            };
            let loop_index = (system.loops.iter()).position(|l| l.terms.iter().any(|t| t.vector == k))?;
            let length = match v.r {
                Length::Var(l) => Some(l),
                Length::Fixed(_) => None,
            };
            let angle_driven = matches!(v.theta, Angle::Var { var, .. } if driven(system.angles[var].kind));
            let length_driven = length.is_some_and(|l| driven(system.lengths[l].kind));
            Some(PlanEnd {
                end: end.clone(),
                loop_index,
                length: length.map(|l| l.0),
                driven: angle_driven || length_driven,
            })
        })
        .collect()
}

/// The solve plan of one mechanism.
#[derive(Debug, Clone)]
pub struct SolvePlan {
    steps: Vec<Step>,
    terms: Vec<PlanTerm>,
    sources: Vec<Source>,
    placement: Vec<(crate::system::JointId, JointPlacement)>,
    /// Joints placed along a vector: (joint, parent, vector, sign), parents first.
    moving_joints: Vec<(usize, usize, usize, f64)>,
    all_vectors: Vec<u32>,
    /// Vectors with a variable length or angle.
    moving_vectors: Vec<u32>,
    drivers: Vec<DriverTarget>,
    /// Each driver's path, for a [`DriverTarget::Path`].
    paths: Vec<Option<crate::system::EndPath>>,
    /// The virtual vectors' free ends, for messages.
    ends: Vec<PlanEnd>,
    loop_names: Vec<String>,
    size: f64,
    branches: usize,
    /// The tolerances it solves with.
    options: SolveOptions,
    pub(crate) blocks: Vec<LoopBlock>,
    /// The known moving terms of the compiled dyad steps, their constant factors folded.
    known: Vec<KnownTerm>,
    /// The moving joints, compiled from `moving_joints` (see [`SolvePlan::compile`]).
    joint_terms: Vec<JointTerm>,
    /// Every loop's moving terms, for the check of each solved state: loop l's are
    /// `check_terms[check_loops[l].terms.0..check_loops[l].terms.2]`, those of fixed length first
    /// (up to `terms.1`).
    check_terms: Vec<CheckTerm>,
    check_loops: Vec<CheckLoop>,
}

/// One moving term of the state check, with its constant factors folded when the plan is built:
/// the term is `w · L[lslot] · e^{i·A[aslot]}`, where `w = sign · scale · e^{i·offset}`.
#[derive(Debug, Clone, Copy)]
struct CheckTerm {
    w: DVec2,
    /// |scale|: the term's magnitude per unit of `L[lslot]`.
    scale: f64,
    lslot: u32,
    aslot: u32,
}

/// One loop of the state check: its moving terms (a range of `check_terms`, split where the terms
/// of variable length begin) and the sum and magnitude of its constant terms, folded when the plan
/// is built; the magnitude also holds the fixed lengths of the terms that only turn.
#[derive(Debug, Clone, Copy)]
struct CheckLoop {
    terms: (u32, u32, u32),
    sum: DVec2,
    magnitude: f64,
}

/// Relative tolerance of the check every solved state passes (the default of
/// [`SolveOptions::residual`]): each loop's position, velocity and acceleration sums must vanish to
/// this fraction of the sum of their terms' magnitudes.
pub const RESIDUAL_TOL: f64 = 1e-10;

/// The tolerances a plan solves with, fixed when it is built ([`SolvePlan::with_options`]); the
/// defaults are the ones every test and every output of nbar is held to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolveOptions {
    /// The state check: each loop's position, velocity and acceleration sums must vanish to this
    /// fraction of the sum of their terms' magnitudes ([`RESIDUAL_TOL`]).
    pub residual: f64,
    /// A loop with fewer than two unknowns (or a closed-form root) must close to this fraction of
    /// its terms' magnitudes (at least of the mechanism's size); else it cannot close there.
    pub closure: f64,
    /// The relative size of a step's c₀ × c₁ below which its rate equations count as singular (a
    /// toggle position).
    pub singular: f64,
    /// A block's Newton–Raphson stops when its residual is below this fraction of the size
    /// ([`BLOCK_TOLERANCE`])…
    pub block_tolerance: f64,
    /// …or fails after this many iterations ([`MAX_ITERATIONS`]).
    pub block_iterations: usize,
}

impl Default for SolveOptions {
    fn default() -> Self {
        SolveOptions {
            residual: RESIDUAL_TOL,
            closure: 1e-9,
            singular: 1e-12,
            block_tolerance: crate::block::BLOCK_TOLERANCE,
            block_iterations: crate::block::MAX_ITERATIONS,
        }
    }
}
pub(crate) use crate::format::MIN_SIZE;

impl SolvePlan {
    /// The steps, in solve order.
    pub fn steps(&self) -> &[Step] {
        &self.steps
    }

    /// The number of two-root steps: a configuration has one root per such step.
    pub fn branch_count(&self) -> usize {
        self.branches
    }

    /// A state holding the sketch's values (the seeds), to solve from with [`Branching::Nearest`].
    pub fn seed_state(&self, system: &LoopSystem) -> State {
        let angles = std::iter::once(FIXED)
            .chain(system.angles.iter().map(|v| VarState {
                value: v.seed,
                unit: unit(v.seed),
                rate: 0.0,
                accel: 0.0,
            }))
            .collect();
        let lengths = std::iter::once(VarState { value: 1.0, ..FIXED })
            .chain(system.lengths.iter().map(|v| VarState {
                value: v.seed,
                unit: DVec2::X,
                rate: 0.0,
                accel: 0.0,
            }))
            .collect();
        let mut state = State {
            vectors: vec![VectorState::default(); system.vectors.len()],
            joints: system
                .joints
                .iter()
                .map(|j| JointState {
                    p: j.seed,
                    ..Default::default()
                })
                .collect(),
            configuration: Configuration(vec![0; self.branches]),
            angles,
            lengths,
            scratch: vec![0.0; self.blocks.iter().map(|b| b.scratch_len()).max().unwrap_or(0)],
            step_hint: 0.0,
            step_time: None,
            conditioning: 1.0,
        };
        self.write_outputs(&mut state, true);
        self.write_joints(&mut state);
        state
    }

    #[inline]
    pub(crate) fn source(&self, vector: usize) -> &Source {
        &self.sources[vector]
    }

    #[inline]
    pub(crate) fn r_of(&self, s: &Source, state: &State) -> (f64, f64, f64) {
        let v = state.lengths[s.lslot];
        (s.scale * v.value, s.scale * v.rate, s.scale * v.accel)
    }

    #[inline]
    pub(crate) fn theta_of(&self, s: &Source, state: &State) -> (DVec2, f64, f64) {
        let v = state.angles[s.aslot];
        (mul(v.unit, s.unit), v.rate, v.accel)
    }

    /// Every configuration that assembles at `input`, found by solving the positions for each choice of
    /// roots (2ⁿ solves for n two-root steps, n ≤ [`MAX_ENUMERATED_BRANCHES`]). Choices that give the
    /// same pose (at a toggle both roots coincide) are listed once.
    ///
    /// # Errors
    /// When the plan has more two-root steps than can be enumerated.
    pub fn configurations(
        &self,
        system: &LoopSystem,
        input: &[DriverValue],
    ) -> Result<Vec<Configuration>, PlanError> {
        if self.branches > MAX_ENUMERATED_BRANCHES {
            return Err(PlanError::TooManyBranches(self.branches));
        }
        let mut found: Vec<(Configuration, Vec<DVec2>)> = Vec::new();
        let mut state = self.seed_state(system);
        for mask in 0u32..(1u32 << self.branches) {
            let config = Configuration((0..self.branches).map(|b| ((mask >> b) & 1) as u8).collect());
            self.add_if_new(input, config, &mut state, &mut found);
        }
        Ok(found.into_iter().map(|(c, _)| c).collect())
    }

    /// Solves the positions at `input` in `config` and adds it to `found` if it assembles into a pose
    /// (every vector to 1e-9 of the size) that no configuration found so far gives.
    pub(super) fn add_if_new(
        &self,
        input: &[DriverValue],
        config: Configuration,
        state: &mut State,
        found: &mut Vec<(Configuration, Vec<DVec2>)>,
    ) {
        state.configuration = config.clone();
        if self.solve_position(input, Branching::Keep, state).is_err() {
            return;
        }
        let pose: Vec<DVec2> = state.vectors.iter().map(|v| v.r * unit(v.theta)).collect();
        let same = found.iter().any(|(_, p)| {
            p.iter()
                .zip(&pose)
                .all(|(a, b)| (*a - *b).length() <= 1e-9 * self.size)
        });
        if !same {
            found.push((config, pose));
        }
    }

    /// The first `limit` distinct configurations that assemble at `input`, trying the choices of roots
    /// in order (the last two-root loop solved varying fastest) — at most 16 × `limit` solves,
    /// however many two-root loops there are — and the number of two-root loops, n: there are at
    /// most 2ⁿ configurations. For mechanisms with more than [`MAX_ENUMERATED_BRANCHES`] two-root
    /// loops, whose configurations are too many to list.
    pub fn first_configurations(
        &self,
        system: &LoopSystem,
        input: &[DriverValue],
        limit: usize,
    ) -> (Vec<Configuration>, usize) {
        let n = self.branches;
        let mut found: Vec<(Configuration, Vec<DVec2>)> = Vec::new();
        let mut state = self.seed_state(system);
        let mut choice = vec![0u8; n];
        for _ in 0..16 * limit.max(1) {
            if found.len() >= limit {
                break;
            }
            self.add_if_new(input, Configuration(choice.clone()), &mut state, &mut found);
            // The next choice, counting in binary with the last loop solved as the lowest digit:
            // the loops solved last change no other loop's pose, so their choices assemble most often.
            let Some(k) = choice.iter().rposition(|&c| c == 0) else {
                break;
            };
            choice[k + 1..].fill(0);
            choice[k] = 1;
        }
        (found.into_iter().map(|(c, _)| c).collect(), n)
    }

    /// The largest loop-closure residuals |Σ sₖ rₖ e^{iθₖ}| at position, velocity and acceleration level.
    pub fn residuals(&self, system: &LoopSystem, state: &State) -> [f64; 3] {
        let mut worst = [0.0f64; 3];
        for l in &system.loops {
            let mut sum = [DVec2::ZERO; 3];
            for t in &l.terms {
                let v = state.vectors[t.vector];
                let su = t.sign * unit(v.theta);
                sum[0] += su * v.r;
                sum[1] += mul(su, DVec2::new(v.v, v.r * v.omega));
                sum[2] += mul(
                    su,
                    DVec2::new(v.a - v.r * v.omega * v.omega, 2.0 * v.v * v.omega + v.r * v.alpha),
                );
            }
            for k in 0..3 {
                worst[k] = worst[k].max(sum[k].length());
            }
        }
        worst
    }

    /// The number of two-root steps, n: there are at most 2ⁿ configurations.
    pub fn branches(&self) -> usize {
        self.branches
    }

    /// The number of blocks (loops solved together by Newton–Raphson), whose assemblies no
    /// configuration names.
    pub fn blocks(&self) -> usize {
        self.blocks.len()
    }

    /// The tolerances the plan solves with.
    pub fn options(&self) -> &SolveOptions {
        &self.options
    }

    /// The mechanism's size used by the relative tolerances.
    pub fn size(&self) -> f64 {
        self.size
    }
}
