//! The solve plan (paper §3.1.3), built once per mechanism: repeatedly take a loop with at most two
//! unknown scalars, solve it, mark them known, and continue — preferring loops that share a variable
//! with the loop just solved — until every variable is known. Each step records its loop, its paper
//! case and its unknowns, and how each of its terms enters the equations, so that solving a step at
//! run time is straight-line arithmetic with no search and no allocation.
//!
//! Per step, after the closed-form position (see [`crate::cases`]), velocity and acceleration are
//! linear in the same unknowns with the same coefficient columns (the loop's Jacobian):
//!
//! * velocity (paper eq. 3): Σ sₖ(ṙₖ + i rₖ ωₖ)e^{iθₖ} = 0; an unknown ω of angle variable φ has the
//!   column Σ_{θₖ = φ + cₖ} i sₖ rₖ e^{iθₖ}, an unknown ṙ of vector p the column s_p e^{iθ_p};
//! * acceleration (paper eq. 5): Σ sₖ((r̈ₖ − rₖωₖ²) + i(2ṙₖωₖ + rₖαₖ))e^{iθₖ} = 0, with the same columns for
//!   the unknown α and r̈.
//!
//! Each is a 2×2 system x₀c₀ + x₁c₁ = −R, solved by Cramer's rule with 2-D cross products:
//! x₀ = (c₁ × R)/(c₀ × c₁), x₁ = (R × c₀)/(c₀ × c₁); a vanishing c₀ × c₁ is a toggle position.

use std::fmt;

use std::collections::BTreeSet;

use glam::DVec2;

use crate::block::{Block, find_block, unknowns_of_loops};
use crate::cases::{self, CaseFailure, PositionCase, Root};
use crate::complex::{cross, i_times, mul, unit};
use crate::error::{PlanError, SolveError, StuckLoop};
use crate::system::{Angle, DriverTarget, JointPlacement, Length, LoopSystem, VarKind};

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

/// Refuses a system whose scale doubles cannot carry: below [`MIN_SIZE`] the squares the closed forms
/// take (|A|², |K|²) leave the normal range of doubles; speeds |ω|·size and accelerations ω²·size,
/// |α|·size (angle drivers), |v|, |a| (lengths) must stay below the format's 1e100 so that no rate
/// of the solve overflows.
fn check_scales(system: &LoopSystem) -> Result<(), PlanError> {
    if system.size() < MIN_SIZE {
        return Err(PlanError::TooSmall {
            size: system.size(),
            min: MIN_SIZE,
        });
    }
    let size = system.size();
    for d in &system.drivers {
        let (scale, names) = match d.target {
            crate::system::DriverTarget::Angle(_) => (size, ("ω", "α")),
            crate::system::DriverTarget::Length(_) => (1.0, ("v", "a")),
        };
        let speed = d.rate.abs() * scale;
        let accel = (d.accel.abs() * scale).max(d.rate * d.rate * size);
        let too_large = |reached: f64| !(reached < crate::model::MAX_MAGNITUDE);
        let (what, value, reached) = if too_large(speed) {
            (names.0, d.rate, speed)
        } else if too_large(accel) {
            if d.accel.abs() * scale >= d.rate * d.rate * size {
                (names.1, d.accel, accel)
            } else {
                (names.0, d.rate, accel)
            }
        } else {
            continue;
        };
        return Err(PlanError::RatesTooLarge {
            driver: d.name.clone(),
            what,
            value,
            size,
            reached,
            limit: crate::model::MAX_MAGNITUDE,
        });
    }
    Ok(())
}

/// The constants a step folds from the geometry: K₀, the sum of its constant known terms; the
/// groups A₀, A₁ of its unknown-angle terms when they all have fixed lengths; and, for case 4 with
/// constant groups, the prepared pair (none when a group has zero length).
fn fold_step(
    system: &LoopSystem,
    terms: &[PlanTerm],
    case: PositionCase,
) -> (DVec2, Option<[DVec2; 2]>, Option<cases::Prepared4>) {
    let mut k_const = DVec2::ZERO;
    let mut a_sum = [DVec2::ZERO; 2];
    let mut a_fixed = true;
    for t in terms {
        let v = &system.vectors[t.vector as usize];
        match (t.class, v.r, v.theta) {
            (Class::Known, Length::Fixed(r), Angle::Fixed(th)) => k_const += t.sign * r * unit(th),
            (Class::Angle(g), Length::Fixed(r), Angle::Var { offset, .. }) => {
                a_sum[g as usize] += t.sign * r * unit(offset)
            }
            (Class::Angle(_), _, _) => a_fixed = false,
            _ => {}
        }
    }
    let a_const = a_fixed.then_some(a_sum);
    let prepared4 = match (case, a_const) {
        (PositionCase::Case4, Some(a)) => cases::Prepared4::new(a[0], a[1]).ok(),
        _ => None,
    };
    (k_const, a_const, prepared4)
}

/// Where each vector's length and angle come from, with its constant factors.
fn sources_of(system: &LoopSystem) -> Vec<Source> {
    system
        .vectors
        .iter()
        .map(|v| {
            let (lslot, scale) = match v.r {
                Length::Fixed(r) => (0, r),
                Length::Var(l) => (l + 1, 1.0),
            };
            let (aslot, offset) = match v.theta {
                Angle::Fixed(t) => (0, t),
                Angle::Var { var, offset } => (var + 1, offset),
            };
            Source {
                lslot,
                scale,
                aslot,
                offset,
                unit: unit(offset),
            }
        })
        .collect()
}

/// The constant slot of the variable arrays.
const FIXED: VarState = VarState {
    value: 0.0,
    unit: DVec2::X,
    rate: 0.0,
    accel: 0.0,
};

/// One unknown of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unknown {
    /// An angle variable (index into [`LoopSystem::angles`]).
    Angle(usize),
    /// A length variable (index into [`LoopSystem::lengths`]).
    Length(usize),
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
    /// For a case-4 step with constant groups: its known terms that move (into `SolvePlan::known`).
    fast: Option<(u32, u32)>,
}

/// Which root each two-root step takes: one assembly configuration of the mechanism.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default, PartialOrd, Ord)]
pub struct Configuration(pub Vec<u8>);

impl fmt::Display for Configuration {
    /// `+−+`: root 0 as `+`, root 1 as `−`, one sign per two-root step in plan order.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return write!(f, "(single)");
        }
        for r in &self.0 {
            write!(f, "{}", if *r == 0 { '+' } else { '−' })?;
        }
        Ok(())
    }
}

/// The value of one driver at an instant: θ (rad) or s, its rate and its acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DriverValue {
    /// θ or s.
    pub value: f64,
    /// ω or ṡ.
    pub rate: f64,
    /// α or s̈.
    pub accel: f64,
}

/// The kinematics of one vector: r, θ and their first and second time derivatives.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct VectorState {
    /// Length r (signed for a slider's travel).
    pub r: f64,
    /// Angle θ (rad, counter-clockwise from +x; continuous, not wrapped).
    pub theta: f64,
    /// ṙ.
    pub v: f64,
    /// ω = θ̇.
    pub omega: f64,
    /// r̈.
    pub a: f64,
    /// α = θ̈.
    pub alpha: f64,
}

/// Position, velocity and acceleration of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointState {
    /// Position.
    pub p: DVec2,
    /// Velocity.
    pub v: DVec2,
    /// Acceleration.
    pub a: DVec2,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct VarState {
    value: f64,
    unit: DVec2,
    rate: f64,
    accel: f64,
}

/// The mechanism's state at one input: every vector, every joint, the configuration. Allocated once
/// (by [`SolvePlan::seed_state`]) and overwritten by every solve. `clone_from` reuses the target's
/// buffers, so a run recomputed into the states of the last one allocates nothing per step.
#[derive(Debug, PartialEq)]
pub struct State {
    /// Per vector, in system order.
    pub vectors: Vec<VectorState>,
    /// Per joint, in system order.
    pub joints: Vec<JointState>,
    /// The roots taken.
    pub configuration: Configuration,
    angles: Vec<VarState>,
    lengths: Vec<VarState>,
    /// Working memory of the block solves, allocated once with the state.
    pub(crate) scratch: Vec<f64>,
    /// The time the first driver advanced by in this solve, at its previous rate (0 when unknown).
    pub(crate) step_hint: f64,
    /// The time to the next solve's input, when the caller knows it (a run does): used instead of the
    /// estimate from the first driver, then cleared.
    pub(crate) step_time: Option<f64>,
    /// The worst conditioning of the last solve's linear rate systems, squared: det²/(|c₀|²|c₁|²) of
    /// the 2×2 steps and (smallest/largest pivot)² of the blocks; 1 for none. Near 0 the pose is
    /// nearly singular and its rates carry few correct digits.
    pub(crate) conditioning: f64,
}

impl Clone for State {
    fn clone(&self) -> State {
        State {
            vectors: self.vectors.clone(),
            joints: self.joints.clone(),
            configuration: self.configuration.clone(),
            angles: self.angles.clone(),
            lengths: self.lengths.clone(),
            scratch: self.scratch.clone(),
            step_hint: self.step_hint,
            step_time: self.step_time,
            conditioning: self.conditioning,
        }
    }

    fn clone_from(&mut self, source: &State) {
        self.vectors.clone_from(&source.vectors);
        self.joints.clone_from(&source.joints);
        self.configuration.0.clone_from(&source.configuration.0);
        self.angles.clone_from(&source.angles);
        self.lengths.clone_from(&source.lengths);
        self.scratch.clone_from(&source.scratch);
        self.step_hint = source.step_hint;
        self.step_time = source.step_time;
        self.conditioning = source.conditioning;
    }
}

impl State {
    pub(crate) fn set_angle(&mut self, var: usize, value: f64, unit: DVec2) {
        let v = &mut self.angles[var + 1];
        v.value = value;
        v.unit = unit;
    }
    pub(crate) fn set_length(&mut self, var: usize, value: f64) {
        self.lengths[var + 1].value = value;
    }
    pub(crate) fn set_angle_rate(&mut self, var: usize, x: f64) {
        self.angles[var + 1].rate = x;
    }
    pub(crate) fn set_angle_accel(&mut self, var: usize, x: f64) {
        self.angles[var + 1].accel = x;
    }
    pub(crate) fn set_length_rate(&mut self, var: usize, x: f64) {
        self.lengths[var + 1].rate = x;
    }
    pub(crate) fn set_length_accel(&mut self, var: usize, x: f64) {
        self.lengths[var + 1].accel = x;
    }

    /// The angle variable's value, rate and acceleration.
    pub fn angle_var(&self, var: usize) -> (f64, f64, f64) {
        let s = self.angles[var + 1];
        (s.value, s.rate, s.accel)
    }

    /// The length variable's value, rate and acceleration.
    pub fn length_var(&self, var: usize) -> (f64, f64, f64) {
        let s = self.lengths[var + 1];
        (s.value, s.rate, s.accel)
    }
}

/// How a solve chooses between the roots of a two-root step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Branching {
    /// The root nearest the state's current values (the previous step, or the sketch), recorded in
    /// the state's configuration: continuous stepping.
    Nearest,
    /// The roots of the state's configuration.
    Keep,
}

/// The largest turn (rad; for lengths, this fraction of the size) a root choice predicts over.
const MAX_PREDICTED_TURN: f64 = 0.5;

/// e^{iδ}, by its Taylor series for the small turns of one step (a prediction needs no more than
/// that) and by `sin_cos` beyond.
#[inline]
fn turn(delta: f64) -> DVec2 {
    if delta.abs() < 0.25 {
        let d2 = delta * delta;
        DVec2::new(
            1.0 - d2 * (0.5 - d2 * (1.0 / 24.0 - d2 / 720.0)),
            delta * (1.0 - d2 * (1.0 / 6.0 - d2 / 120.0)),
        )
    } else {
        unit(delta)
    }
}

/// The solve plan of one mechanism.
#[derive(Debug, Clone)]
pub struct SolvePlan {
    steps: Vec<Step>,
    terms: Vec<PlanTerm>,
    sources: Vec<Source>,
    placement: Vec<(usize, JointPlacement)>,
    /// Joints placed along a vector: (joint, parent, vector, sign), parents first.
    moving_joints: Vec<(usize, usize, usize, f64)>,
    all_vectors: Vec<u32>,
    /// Vectors with a variable length or angle.
    moving_vectors: Vec<u32>,
    drivers: Vec<DriverTarget>,
    loop_names: Vec<String>,
    size: f64,
    branches: usize,
    pub(crate) blocks: Vec<Block>,
    /// The moving known terms of the fast case-4 steps.
    known: Vec<PlanTerm>,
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

/// The state check's terms and loops (see [`SolvePlan::verify`]): each loop's moving terms, those of
/// fixed length first, with their constant factors folded, and its constant terms summed.
fn check_of(
    system: &LoopSystem,
    sources: &[Source],
    constant: &dyn Fn(usize) -> bool,
) -> (Vec<CheckTerm>, Vec<CheckLoop>) {
    let mut terms = Vec::new();
    let mut loops = Vec::with_capacity(system.loops.len());
    for l in &system.loops {
        let from = terms.len() as u32;
        let (mut sum, mut magnitude) = (DVec2::ZERO, 0.0f64);
        for t in l.terms.iter().filter(|t| constant(t.vector)) {
            let v = &system.vectors[t.vector];
            if let (Length::Fixed(r), Angle::Fixed(th)) = (v.r, v.theta) {
                sum += t.sign * r * unit(th);
                magnitude += r.abs();
            }
        }
        let term = |t: &crate::system::Term| {
            let s = &sources[t.vector];
            CheckTerm {
                w: t.sign * s.scale * s.unit,
                scale: s.scale.abs(),
                lslot: s.lslot as u32,
                aslot: s.aslot as u32,
            }
        };
        let moving = || l.terms.iter().filter(|t| !constant(t.vector));
        for t in moving().filter(|t| sources[t.vector].lslot == 0) {
            terms.push(term(t));
            magnitude += sources[t.vector].scale.abs();
        }
        let split = terms.len() as u32;
        terms.extend(moving().filter(|t| sources[t.vector].lslot != 0).map(term));
        loops.push(CheckLoop {
            terms: (from, split, terms.len() as u32),
            sum,
            magnitude,
        });
    }
    (terms, loops)
}

/// Relative tolerance of the check every solved state passes: each loop's position, velocity and
/// acceleration sums must vanish to this fraction of the sum of their terms' magnitudes.
pub const RESIDUAL_TOL: f64 = 1e-10;

/// Relative tolerance of a closure check on a loop with fewer than two unknowns.
const CLOSURE_TOL: f64 = 1e-9;
/// The smallest mechanism solved (its largest vector length); the largest is bounded by the file
/// format's 1e100.
pub const MIN_SIZE: f64 = 1e-100;

/// Relative size of c₀ × c₁ below which the velocity equations count as singular.
const SINGULAR_TOL: f64 = 1e-12;

/// Chooses the next loop to solve as the plan is built: one with two unknowns not yet known, else
/// one, else none (a check) — among those, the first (by index) that shares a variable the last step
/// solved, else the first. The loops' counts of unknowns are kept up to date as variables become
/// known (each variable lists its loops), so building a plan is near-linear in the mechanism's size
/// rather than quadratic in its loops.
struct Picker {
    /// Each remaining loop's number of distinct variables not yet known; `None` once it is solved.
    count: Vec<Option<usize>>,
    /// The remaining loops with 0, 1, 2 and 3 unknowns, by index (3: where a default driver goes
    /// when the order sticks).
    with: [BTreeSet<usize>; 4],
    /// The loops each angle variable, and each length variable, appears in (each loop once).
    angle_loops: Vec<Vec<usize>>,
    length_loops: Vec<Vec<usize>>,
    /// The remaining loops whose unknowns changed since the last block search that found none, and
    /// whether that search must look everywhere (at the start, and after one found a block).
    changed: Vec<usize>,
    search_all: bool,
}

impl Picker {
    fn new(system: &LoopSystem, known_angle: &[bool], known_length: &[bool]) -> Picker {
        let mut angle_loops = vec![Vec::new(); system.angles.len()];
        let mut length_loops = vec![Vec::new(); system.lengths.len()];
        let mut picker = Picker {
            count: vec![Some(0); system.loops.len()],
            with: Default::default(),
            angle_loops: Vec::new(),
            length_loops: Vec::new(),
            changed: Vec::new(),
            search_all: true,
        };
        for (l, lp) in system.loops.iter().enumerate() {
            let mut n = 0;
            for t in &lp.terms {
                let v = &system.vectors[t.vector];
                if let Angle::Var { var, .. } = v.theta
                    && angle_loops[var].last() != Some(&l)
                {
                    angle_loops[var].push(l);
                    n += usize::from(!known_angle[var]);
                }
                if let Length::Var(var) = v.r
                    && length_loops[var].last() != Some(&l)
                {
                    length_loops[var].push(l);
                    n += usize::from(!known_length[var]);
                }
            }
            picker.count[l] = Some(n);
            if n <= 3 {
                picker.with[n].insert(l);
            }
        }
        picker.angle_loops = angle_loops;
        picker.length_loops = length_loops;
        picker
    }

    fn loops_of(&self, u: Unknown) -> &[usize] {
        match u {
            Unknown::Angle(a) => &self.angle_loops[a],
            Unknown::Length(a) => &self.length_loops[a],
        }
    }

    /// The next loop to solve, given the unknowns the last step solved.
    fn pick(&self, last: &[Unknown]) -> Option<usize> {
        for n in [2usize, 1, 0] {
            if n > 0 {
                let sharing = last
                    .iter()
                    .flat_map(|&u| self.loops_of(u).iter().copied())
                    .filter(|l| self.with[n].contains(l))
                    .min();
                if sharing.is_some() {
                    return sharing;
                }
            }
            if let Some(&l) = self.with[n].first() {
                return Some(l);
            }
        }
        None
    }

    /// A block of the remaining loops ([`find_block`]), searched only where one can have appeared:
    /// a block that none of the loops changed since the last search that found none belongs to
    /// was not there then either, and a block of at most [`crate::block::MAX_BLOCK_LOOPS`] loops
    /// that holds a changed loop lies within that many steps of it (through shared unknowns). So a
    /// chain or ladder that sticks at every cell costs a search near that cell, not one over all its
    /// loops.
    fn block(
        &mut self,
        system: &LoopSystem,
        known_angle: &[bool],
        known_length: &[bool],
    ) -> Option<(Vec<usize>, Vec<Unknown>)> {
        let candidates = if self.search_all {
            self.remaining()
        } else {
            let mut seen: BTreeSet<usize> = BTreeSet::new();
            let mut frontier: Vec<usize> = std::mem::take(&mut self.changed)
                .into_iter()
                .filter(|&l| self.count[l].is_some() && seen.insert(l))
                .collect();
            for _ in 1..crate::block::MAX_BLOCK_LOOPS {
                let mut next = Vec::new();
                for &l in &frontier {
                    for u in unknowns_of_loops(system, &[l], known_angle, known_length) {
                        for &m in self.loops_of(u) {
                            if self.count[m].is_some() && seen.insert(m) {
                                next.push(m);
                            }
                        }
                    }
                }
                frontier = next;
            }
            seen.into_iter().collect()
        };
        self.changed.clear();
        let found = find_block(system, &candidates, known_angle, known_length);
        self.search_all = found.is_some();
        found
    }

    /// The loops not yet solved, by index.
    fn remaining(&self) -> Vec<usize> {
        (0..self.count.len())
            .filter(|&l| self.count[l].is_some())
            .collect()
    }

    /// The remaining loop with the fewest unknowns (the lowest index among them).
    fn fewest_unknowns(&self) -> Option<usize> {
        if let Some(l) = self.with.iter().find_map(|w| w.first()) {
            return Some(*l);
        }
        (0..self.count.len())
            .filter_map(|l| self.count[l].map(|n| (n, l)))
            .min()
            .map(|(_, l)| l)
    }

    /// Takes loop `l` out (solved).
    fn remove(&mut self, l: usize) {
        if let Some(n) = self.count[l].take()
            && n <= 3
        {
            self.with[n].remove(&l);
        }
    }

    /// Variable `u` is now known: each remaining loop it appears in has one unknown fewer.
    fn now_known(&mut self, u: Unknown) {
        let loops = match u {
            Unknown::Angle(a) => std::mem::take(&mut self.angle_loops[a]),
            Unknown::Length(a) => std::mem::take(&mut self.length_loops[a]),
        };
        for &l in &loops {
            if let Some(n) = self.count[l] {
                if n <= 3 {
                    self.with[n].remove(&l);
                }
                let n = n.saturating_sub(1);
                self.count[l] = Some(n);
                self.changed.push(l);
                if n <= 3 {
                    self.with[n].insert(l);
                }
            }
        }
        match u {
            Unknown::Angle(a) => self.angle_loops[a] = loops,
            Unknown::Length(a) => self.length_loops[a] = loops,
        }
    }
}

/// Which angle and length variables are known before any loop is solved (fixed or driven).
fn known_variables(system: &LoopSystem) -> (Vec<bool>, Vec<bool>) {
    let known = |kind: VarKind| kind != VarKind::Unknown;
    (
        system.angles.iter().map(|v| known(v.kind)).collect(),
        system.lengths.iter().map(|v| known(v.kind)).collect(),
    )
}

/// What makes a mobility count wrong, where it can be named (at most 8 items):
/// - an unknown variable in no loop's equations — its vectors appear in no loop, or only as +v and
///   −v in one loop, which cancel — counts as a degree of freedom that nothing fixes;
/// - a loop with no unknown at all (every vector fixed or driven) adds two equations and solves
///   nothing; when its vectors are all fixed, how far they miss closing is given too.
fn mobility_culprits(system: &LoopSystem) -> Vec<String> {
    const MOST: usize = 8;
    let mut out = Vec::new();
    // Whether each variable appears in some loop with a net coefficient (its vector's signs in that
    // loop do not cancel), and where a vector cancels.
    let mut in_angle = vec![false; system.angles.len()];
    let mut in_length = vec![false; system.lengths.len()];
    let mut cancelled: Vec<(usize, usize)> = Vec::new();
    for (l, lp) in system.loops.iter().enumerate() {
        let mut net: std::collections::BTreeMap<usize, f64> = std::collections::BTreeMap::new();
        for t in &lp.terms {
            *net.entry(t.vector).or_default() += t.sign;
        }
        for (&k, &sum) in &net {
            let v = &system.vectors[k];
            if sum == 0.0 {
                cancelled.push((l, k));
                continue;
            }
            if let Angle::Var { var, .. } = v.theta {
                in_angle[var] = true;
            }
            if let Length::Var(var) = v.r {
                in_length[var] = true;
            }
        }
    }
    let vectors_of = |angle: Option<usize>, length: Option<usize>| -> Vec<usize> {
        (0..system.vectors.len())
            .filter(|&k| {
                let v = &system.vectors[k];
                matches!(v.theta, Angle::Var { var, .. } if Some(var) == angle)
                    || matches!(v.r, Length::Var(var) if Some(var) == length)
            })
            .collect()
    };
    let unused = |name: &str, vectors: Vec<usize>, out: &mut Vec<String>| {
        let cancels: Vec<String> = (cancelled.iter())
            .filter(|(_, k)| vectors.contains(k))
            .map(|&(l, k)| {
                let v = &system.vectors[k].name;
                format!("loop {} has +{v} and −{v}, which cancel", system.loops[l].name)
            })
            .collect();
        let of: Vec<&str> = vectors.iter().map(|&k| system.vectors[k].name.as_str()).collect();
        let of = of.join(", ");
        out.push(if cancels.is_empty() {
            format!("{name} (of {of}) is in no loop, so nothing determines it")
        } else {
            format!(
                "{name} (of {of}) is in no loop's equations ({})",
                cancels.join(", ")
            )
        });
    };
    for (a, var) in system.angles.iter().enumerate() {
        if var.kind == VarKind::Unknown && !in_angle[a] && out.len() < MOST {
            unused(&var.name, vectors_of(Some(a), None), &mut out);
        }
    }
    for (a, var) in system.lengths.iter().enumerate() {
        if var.kind == VarKind::Unknown && !in_length[a] && out.len() < MOST {
            unused(&var.name, vectors_of(None, Some(a)), &mut out);
        }
    }
    // Only the unknowns count as not known.
    let (no_angle, no_length) = known_variables(system);
    for (l, lp) in system.loops.iter().enumerate() {
        if out.len() >= MOST {
            break;
        }
        let unknown = lp.terms.iter().any(|t| {
            let v = &system.vectors[t.vector];
            matches!(v.theta, Angle::Var { var, .. } if system.angles[var].kind == VarKind::Unknown)
                || matches!(v.r, Length::Var(var) if system.lengths[var].kind == VarKind::Unknown)
        });
        if unknown {
            // With fewer than two unknowns a loop over-determines them.
            let u = unknowns_of_loops(system, &[l], &no_angle, &no_length);
            if u.len() == 1 && system.mobility() < system.drivers.len() as i64 {
                let name = match u[0] {
                    Unknown::Angle(a) => &system.angles[a].name,
                    Unknown::Length(a) => &system.lengths[a].name,
                };
                out.push(format!(
                    "loop {} has one unknown, {name}, for its two equations",
                    lp.name
                ));
            }
            continue;
        }
        let fixed = |t: &crate::system::Term| {
            let v = &system.vectors[t.vector];
            match (v.r, v.theta) {
                (Length::Fixed(r), Angle::Fixed(th)) => Some(t.sign * r * unit(th)),
                _ => None,
            }
        };
        let sums: Option<Vec<DVec2>> = lp.terms.iter().map(fixed).collect();
        let miss = sums.map(|s| {
            let size = s.iter().map(|x| x.length()).sum::<f64>();
            (s.iter().copied().sum::<DVec2>().length(), size)
        });
        out.push(match miss {
            Some((miss, size)) if miss > 1e-9 * size => format!(
                "loop {} has no unknown: its vectors are all fixed, and they miss closing by {miss:.6e}",
                lp.name
            ),
            Some(_) => format!(
                "loop {} has no unknown: its vectors are all fixed, so it adds two equations and solves nothing",
                lp.name
            ),
            None => format!(
                "loop {} has no unknown (its vectors are fixed or driven): it adds two equations and solves nothing",
                lp.name
            ),
        });
    }
    out
}

/// The angle variables that `count` default drivers should drive so that every part of the
/// mechanism is driven: the loops are taken in the plan's order (a loop with at most two unknowns,
/// else a block of loops with two unknowns a loop), and wherever that order sticks, the next driver
/// goes to the remaining loop with the fewest unknowns, to its first unknown angle in the loop's
/// order (loops are walked from the ground, so that is a crank where the loop has one). A single
/// loop of n links gets its first n − 3 moving links, the paper's rule; a ladder of cells, one link
/// of each cell, instead of every driver landing in the first cell.
///
/// Returns at most `count` variables, fewer where the loops are all solved first (a part outside
/// every loop) or a stuck loop has no unknown angle.
pub(crate) fn default_driven_angles(system: &LoopSystem, count: usize) -> Vec<usize> {
    let (mut known_angle, mut known_length) = known_variables(system);
    let mut picker = Picker::new(system, &known_angle, &known_length);
    let mut solved = vec![false; system.loops.len()];
    let mut left = system.loops.len();
    let mut chosen = Vec::new();
    let mut last: Vec<Unknown> = Vec::new();
    let learn = |u: &[Unknown], picker: &mut Picker, ka: &mut [bool], kl: &mut [bool]| {
        for &x in u {
            match x {
                Unknown::Angle(a) => ka[a] = true,
                Unknown::Length(a) => kl[a] = true,
            }
            picker.now_known(x);
        }
    };
    while left > 0 {
        if let Some(l) = picker.pick(&last) {
            let u = unknowns_of_loops(system, &[l], &known_angle, &known_length);
            learn(&u, &mut picker, &mut known_angle, &mut known_length);
            picker.remove(l);
            solved[l] = true;
            left -= 1;
            last = u;
            continue;
        }
        if let Some((loops, u)) = picker.block(system, &known_angle, &known_length) {
            learn(&u, &mut picker, &mut known_angle, &mut known_length);
            for &l in &loops {
                picker.remove(l);
                solved[l] = true;
                left -= 1;
            }
            last = u;
            continue;
        }
        if chosen.len() == count {
            break;
        }
        let angle = picker.fewest_unknowns().and_then(|l| {
            let u = unknowns_of_loops(system, &[l], &known_angle, &known_length);
            u.iter().find_map(|x| match *x {
                Unknown::Angle(a) => Some(a),
                Unknown::Length(_) => None,
            })
        });
        let Some(a) = angle else { break };
        chosen.push(a);
        learn(
            &[Unknown::Angle(a)],
            &mut picker,
            &mut known_angle,
            &mut known_length,
        );
        last = vec![Unknown::Angle(a)];
    }
    chosen
}

impl SolvePlan {
    /// The plan for `system`, a loop system of the same structure as the one this plan was built
    /// from ([`LoopSystem::same_structure`]: the same loops, vectors, variables, drivers and joints,
    /// with other lengths, angles and positions — a sketch whose joints moved), without planning
    /// again: the loop order, the cases, the blocks and the configuration slots are kept, and only
    /// what the plan folded from the geometry is computed anew (each step's constant sums and
    /// prepared case-4 pairs, the sources, the fixed joints, the size, the state check's
    /// constants). `None` when the new geometry changes a choice the plan made from it (a case-4
    /// pair whose length became zero): the caller then plans afresh with [`SolvePlan::new`].
    ///
    /// # Errors
    /// As [`SolvePlan::new`] for a system whose size or rates doubles cannot carry.
    pub fn refit(&self, system: &LoopSystem) -> Result<Option<SolvePlan>, PlanError> {
        check_scales(system)?;
        let mut plan = self.clone();
        for step in &mut plan.steps {
            if step.block.is_some() {
                // A block's terms are structural; its Newton solve reads the geometry as it runs.
                continue;
            }
            let terms = &self.terms[step.terms.0 as usize..step.terms.1 as usize];
            let (k_const, a_const, prepared4) = fold_step(system, terms, step.case);
            if prepared4.is_some() != step.prepared4.is_some() {
                return Ok(None);
            }
            (step.k_const, step.a_const, step.prepared4) = (k_const, a_const, prepared4);
        }
        plan.sources = sources_of(system);
        plan.placement.clone_from(&system.placement);
        plan.size = system.size();
        let constant = |k: usize| {
            let v = &system.vectors[k];
            matches!((v.r, v.theta), (Length::Fixed(_), Angle::Fixed(_)))
        };
        (plan.check_terms, plan.check_loops) = check_of(system, &plan.sources, &constant);
        Ok(Some(plan))
    }

    /// Builds the plan: checks mobility against the drivers, then orders the loops.
    ///
    /// # Errors
    /// When the system is too small or its rates too large for doubles, its mobility differs from its drivers, or its loops cannot be solved in sequence (the error names the loops and unknowns).
    pub fn new(system: &LoopSystem) -> Result<SolvePlan, PlanError> {
        check_scales(system)?;
        let mobility = system.mobility();
        if mobility != system.drivers.len() as i64 {
            return Err(PlanError::Mobility {
                mobility,
                variables: system.free_variables(),
                loops: system.loops.len(),
                drivers: system.drivers.len(),
                culprits: mobility_culprits(system),
            });
        }
        let (mut known_angle, mut known_length) = known_variables(system);
        let unknowns_of = |l: usize, ka: &[bool], kl: &[bool]| -> Vec<Unknown> {
            let mut u = unknowns_of_loops(system, &[l], ka, kl);
            // Angles first, then lengths.
            u.sort_by_key(|x| matches!(x, Unknown::Length(_)));
            u
        };
        let mut remaining: Vec<usize> = (0..system.loops.len()).collect();
        let mut steps = Vec::new();
        let mut terms = Vec::new();
        let mut last: Vec<Unknown> = Vec::new();
        let mut branches = 0;
        let mut blocks: Vec<Block> = Vec::new();
        let mut known: Vec<PlanTerm> = Vec::new();
        let mut picker = Picker::new(system, &known_angle, &known_length);
        while !remaining.is_empty() {
            let pick = picker
                .pick(&last)
                .map(|l| (l, unknowns_of(l, &known_angle, &known_length)));
            if pick.is_none()
                && let Some((loops, unknowns)) = picker.block(system, &known_angle, &known_length)
            {
                for u in &unknowns {
                    match *u {
                        Unknown::Angle(a) => known_angle[a] = true,
                        Unknown::Length(a) => known_length[a] = true,
                    }
                    picker.now_known(*u);
                }
                for &l in &loops {
                    picker.remove(l);
                }
                remaining.retain(|x| !loops.contains(x));
                last = unknowns.clone();
                blocks.push(Block::new(system, loops.clone(), unknowns.clone()));
                steps.push(Step {
                    loop_index: loops[0],
                    case: PositionCase::Block,
                    unknowns,
                    branch: None,
                    block_loops: loops,
                    block: Some(blocks.len() - 1),
                    angles: [usize::MAX; 2],
                    lengths: [usize::MAX; 2],
                    n_angles: 0,
                    n_lengths: 0,
                    nonnegative: false,
                    terms: (0, 0),
                    k_const: DVec2::ZERO,
                    a_const: None,
                    prepared4: None,
                    fast: None,
                });
                continue;
            }
            let Some((l, unknowns)) = pick else {
                return Err(PlanError::NotSequential(
                    remaining
                        .iter()
                        .map(|&l| (l, unknowns_of(l, &known_angle, &known_length)))
                        .map(|(l, u)| StuckLoop {
                            name: system.loops[l].name.clone(),
                            unknowns: u
                                .iter()
                                .map(|x| match *x {
                                    Unknown::Angle(a) => system.angles[a].name.clone(),
                                    Unknown::Length(a) => system.lengths[a].name.clone(),
                                })
                                .collect(),
                        })
                        .collect(),
                ));
            };
            remaining.retain(|&x| x != l);
            picker.remove(l);
            let mut angles = [usize::MAX; 2];
            let mut lengths = [usize::MAX; 2];
            let (mut na, mut nl) = (0u8, 0u8);
            for u in &unknowns {
                match *u {
                    Unknown::Angle(a) => {
                        angles[na as usize] = a;
                        na += 1;
                    }
                    Unknown::Length(a) => {
                        lengths[nl as usize] = a;
                        nl += 1;
                    }
                }
            }
            let start = terms.len() as u32;
            let mut length_in_group = false;
            for t in &system.loops[l].terms {
                let v = &system.vectors[t.vector];
                let a_slot = match v.theta {
                    Angle::Var { var, .. } => angles.iter().position(|&x| x == var).map(|p| p as u8),
                    Angle::Fixed(_) => None,
                };
                let l_slot = match v.r {
                    Length::Var(var) => lengths.iter().position(|&x| x == var).map(|p| p as u8),
                    Length::Fixed(_) => None,
                };
                let class = match (a_slot, l_slot) {
                    (None, None) => Class::Known,
                    (Some(a), None) => Class::Angle(a),
                    (None, Some(b)) => Class::Length(b),
                    (Some(a), Some(b)) => {
                        length_in_group = true;
                        Class::Both(a, b)
                    }
                };
                let constant = matches!((v.r, v.theta), (Length::Fixed(_), Angle::Fixed(_)));
                terms.push(PlanTerm {
                    sign: t.sign,
                    vector: t.vector as u32,
                    class,
                    constant,
                });
            }
            let end = terms.len() as u32;
            let nonnegative = nl == 1 && system.lengths[lengths[0]].nonnegative;
            let case = match (na, nl) {
                (2, 0) => PositionCase::Case4,
                (0, 2) => PositionCase::Case3,
                (1, 1) if length_in_group => PositionCase::Case1,
                (1, 1) => PositionCase::Case2,
                (1, 0) => PositionCase::OneAngle,
                (0, 1) => PositionCase::OneLength,
                _ => PositionCase::Closure,
            };
            let group_has_fixed_length = terms[start as usize..end as usize]
                .iter()
                .any(|t| matches!(t.class, Class::Angle(_)));
            let two_roots = match case {
                PositionCase::Case2 | PositionCase::Case4 => true,
                PositionCase::Case1 => group_has_fixed_length || !nonnegative,
                _ => false,
            };
            let branch = two_roots.then(|| {
                branches += 1;
                branches - 1
            });
            for u in &unknowns {
                match *u {
                    Unknown::Angle(a) => known_angle[a] = true,
                    Unknown::Length(a) => known_length[a] = true,
                }
                picker.now_known(*u);
            }
            last = unknowns.clone();
            let (k_const, a_const, prepared4) = fold_step(system, &terms[start as usize..end as usize], case);
            let fast = prepared4.map(|_| {
                let from = known.len() as u32;
                known.extend(
                    terms[start as usize..end as usize]
                        .iter()
                        .filter(|t| t.class == Class::Known && !t.constant)
                        .copied(),
                );
                (from, known.len() as u32)
            });
            steps.push(Step {
                loop_index: l,
                case,
                unknowns,
                branch,
                block_loops: Vec::new(),
                block: None,
                angles,
                lengths,
                n_angles: na,
                n_lengths: nl,
                nonnegative,
                terms: (start, end),
                k_const,
                a_const,
                prepared4,
                fast,
            });
        }
        let sources = sources_of(system);
        let constant = |k: usize| {
            let v = &system.vectors[k];
            matches!((v.r, v.theta), (Length::Fixed(_), Angle::Fixed(_)))
        };
        let (check_terms, check_loops) = check_of(system, &sources, &constant);
        Ok(SolvePlan {
            steps,
            terms,
            sources,
            placement: system.placement.clone(),
            moving_joints: system
                .placement
                .iter()
                .filter_map(|&(j, p)| match p {
                    JointPlacement::Along { parent, vector, sign } => Some((j, parent, vector, sign)),
                    JointPlacement::Fixed(_) => None,
                })
                .collect(),
            all_vectors: (0..system.vectors.len() as u32).collect(),
            moving_vectors: (0..system.vectors.len() as u32)
                .filter(|&k| {
                    let v = &system.vectors[k as usize];
                    !matches!((v.r, v.theta), (Length::Fixed(_), Angle::Fixed(_)))
                })
                .collect(),
            drivers: system.drivers.iter().map(|d| d.target).collect(),
            loop_names: system.loops.iter().map(|l| l.name.clone()).collect(),
            size: system.size(),
            branches,
            blocks,
            known,
            check_terms,
            check_loops,
        })
    }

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

    /// Solves positions, velocities and accelerations at the drivers' values `input` (one per driver,
    /// in system order), overwriting `state`. Allocates nothing.
    ///
    /// # Errors
    /// When a loop cannot close at this input (a limit, a singular pose), or the solved state fails the loop check at position, velocity or acceleration level.
    pub fn solve(
        &self,
        input: &[DriverValue],
        branching: Branching,
        state: &mut State,
    ) -> Result<(), SolveError> {
        self.run(input, branching, state, true)
    }

    /// As [`SolvePlan::solve`], positions only (velocities and accelerations are left as they were).
    ///
    /// # Errors
    /// When a loop cannot close at this input, or the solved positions fail the loop check.
    pub fn solve_position(
        &self,
        input: &[DriverValue],
        branching: Branching,
        state: &mut State,
    ) -> Result<(), SolveError> {
        self.run(input, branching, state, false)
    }

    fn run(
        &self,
        input: &[DriverValue],
        branching: Branching,
        state: &mut State,
        rates: bool,
    ) -> Result<(), SolveError> {
        if input.len() != self.drivers.len() {
            return Err(SolveError::InputCount {
                expected: self.drivers.len(),
                got: input.len(),
            });
        }
        if state.configuration.0.len() != self.branches {
            return Err(SolveError::ConfigurationSize {
                expected: self.branches,
                got: state.configuration.0.len(),
            });
        }
        // How long the drivers take to move to `input` at their previous rates: the time over which a
        // two-root step predicts its unknowns (u + u̇·τ + ½ü·τ²) to choose the root that continues the
        // motion, and from which the blocks start Newton. From the first driver that was moving.
        state.step_hint = 0.0;
        state.conditioning = 1.0;
        if let Some(tau) = state.step_time.take() {
            state.step_hint = if tau.is_finite() { tau } else { 0.0 };
        } else {
            for (d, target) in input.iter().zip(&self.drivers) {
                let old = match *target {
                    DriverTarget::Angle(a) => state.angles[a + 1],
                    DriverTarget::Length(l) => state.lengths[l + 1],
                };
                if old.rate != 0.0 {
                    let tau = (d.value - old.value) / old.rate;
                    state.step_hint = if tau.is_finite() { tau } else { 0.0 };
                    break;
                }
            }
        }
        for (k, (d, target)) in input.iter().zip(&self.drivers).enumerate() {
            if !(d.value.is_finite() && d.rate.is_finite() && d.accel.is_finite()) {
                return Err(SolveError::NonFinite {
                    what: format!("the value of driver {}", k + 1),
                });
            }
            match *target {
                DriverTarget::Angle(a) => {
                    state.angles[a + 1] = VarState {
                        value: d.value,
                        unit: unit(d.value),
                        rate: d.rate,
                        accel: d.accel,
                    }
                }
                DriverTarget::Length(l) => {
                    state.lengths[l + 1] = VarState {
                        value: d.value,
                        unit: DVec2::X,
                        rate: d.rate,
                        accel: d.accel,
                    }
                }
            }
        }
        for step in &self.steps {
            if let Some(b) = step.block {
                self.block_step(&self.blocks[b], state, rates)?;
                continue;
            }
            self.position_step(step, branching, state)?;
            if rates {
                match step.fast {
                    Some(range) => self.rate_steps_fast4(step, range, state)?,
                    None => self.rate_steps(step, state)?,
                }
            }
        }
        // Never hand out a non-finite value.
        if let Some(bad) = state
            .angles
            .iter()
            .chain(&state.lengths)
            .position(|v| !(v.value.is_finite() && v.rate.is_finite() && v.accel.is_finite()))
        {
            return Err(SolveError::NonFinite {
                what: format!("solved variable {}", bad + 1),
            });
        }
        self.verify(state, rates, RESIDUAL_TOL)?;
        self.write_outputs(state, false);
        Ok(())
    }

    /// The check every solved state passes before it leaves the solver: for each loop the position
    /// sum Σ sₖ rₖ e^{iθₖ}, and with `rates` the velocity sum Σ sₖ(ṙₖ + i rₖωₖ)e^{iθₖ} and the
    /// acceleration sum Σ sₖ((r̈ₖ − rₖωₖ²) + i(2ṙₖωₖ + rₖαₖ))e^{iθₖ}, evaluated from the solved variables
    /// over every term of the loop (the closed forms and the blocks only ever see their own unknowns'
    /// equations, so this also checks the plan's bookkeeping). Each must be at most [`RESIDUAL_TOL`] ×
    /// the sum of its terms' magnitudes — a scale-free bound, since the sums' rounding error is
    /// proportional to those magnitudes — else the state is a [`SolveError::Residual`]. (`tol` is
    /// [`RESIDUAL_TOL`] but for rates obtained by continuity, see [`SolvePlan::blend_rates`].)
    fn verify(&self, state: &State, rates: bool, tol: f64) -> Result<(), SolveError> {
        for (l, check) in self.check_loops.iter().enumerate() {
            let (from, split, to) = (
                check.terms.0 as usize,
                check.terms.1 as usize,
                check.terms.2 as usize,
            );
            let (mut p, mut v, mut a) = (check.sum, DVec2::ZERO, DVec2::ZERO);
            let (mut mp, mut mv, mut ma) = (check.magnitude, 0.0f64, 0.0f64);
            // Terms of fixed length r that turn: z = r e^{iθ}, ż = iωz, z̈ = (iα − ω²)z, so that
            // Σż = iΣωz and Σz̈ = iΣαz − Σω²z, the factors i applied once per loop; their position
            // magnitudes are folded into the loop's.
            let (mut zw, mut za, mut zww) = (DVec2::ZERO, DVec2::ZERO, DVec2::ZERO);
            for t in &self.check_terms[from..split] {
                let angle = &state.angles[t.aslot as usize];
                let z = mul(angle.unit, t.w);
                p += z;
                if rates {
                    let (omega, alpha) = (angle.rate, angle.accel);
                    let ww = omega * omega;
                    zw += omega * z;
                    za += alpha * z;
                    zww += ww * z;
                    mv += t.scale * omega.abs();
                    ma += t.scale * (ww + alpha.abs());
                }
            }
            v += i_times(zw);
            a += i_times(za) - zww;
            // Terms of variable length: the full expressions, with e = w e^{iθ}.
            for t in &self.check_terms[split..to] {
                let angle = &state.angles[t.aslot as usize];
                let length = &state.lengths[t.lslot as usize];
                let e = mul(angle.unit, t.w);
                let (r, rdot, rddot) = (length.value, length.rate, length.accel);
                p += r * e;
                mp += t.scale * r.abs();
                if rates {
                    let (omega, alpha) = (angle.rate, angle.accel);
                    let ie = i_times(e);
                    let rw = r * omega;
                    v += rdot * e + rw * ie;
                    mv += t.scale * (rdot.abs() + rw.abs());
                    let tangential = 2.0 * rdot * omega + r * alpha;
                    a += (rddot - rw * omega) * e + tangential * ie;
                    ma += t.scale
                        * (rddot.abs() + (rw * omega).abs() + (2.0 * rdot * omega).abs() + (r * alpha).abs());
                }
            }
            let check_level = |level: &'static str, sum: DVec2, magnitude: f64| {
                let residual = sum.length();
                let tolerance = tol * magnitude;
                if residual <= tolerance {
                    Ok(())
                } else {
                    Err(SolveError::Residual {
                        loop_name: self.loop_names[l].clone(),
                        level,
                        residual,
                        tolerance,
                    })
                }
            };
            check_level("position", p, mp)?;
            if rates {
                check_level("velocity", v, mv)?;
                check_level("acceleration", a, ma)?;
            }
        }
        Ok(())
    }

    /// Sets every variable's value, rate and acceleration in `state` to Σ wᵢ·(that of `parts[i]`), then
    /// checks the loops and writes the outputs as a solve does. This gives a pose at or next to a
    /// change point — where the loops do not determine the rates, and determine the positions only to
    /// ~√ε — the positions and rates of the branch through it, from states solved on either side
    /// (weights of a central difference stencil, Σ wᵢ = 1).
    ///
    /// # Errors
    /// When the blended rates fail the loop check at velocity or acceleration level.
    pub fn blend_rates(&self, state: &mut State, parts: &[(f64, &State)]) -> Result<(), SolveError> {
        self.blend(state, parts);
        // The combination is exact to its order and to the neighbours' own accuracy, not to rounding:
        // it is held to a hundred times the solver's tolerance.
        self.verify(state, true, 100.0 * RESIDUAL_TOL)?;
        self.write_outputs(state, false);
        Ok(())
    }

    /// [`Self::blend_rates`] without the loops' check: a lower-order combination whose difference from
    /// the checked one estimates that one's error. Its outputs are written, never returned to a caller
    /// of the crate.
    pub(crate) fn blend_unchecked(&self, state: &mut State, parts: &[(f64, &State)]) {
        self.blend(state, parts);
        self.write_outputs(state, false);
    }

    fn blend(&self, state: &mut State, parts: &[(f64, &State)]) {
        let blend = |pick: &dyn Fn(&State) -> VarState| {
            parts.iter().fold((0.0, 0.0, 0.0), |(x, r, a), (w, p)| {
                let v = pick(p);
                (x + w * v.value, r + w * v.rate, a + w * v.accel)
            })
        };
        for k in 1..state.angles.len() {
            let (value, rate, accel) = blend(&|p: &State| p.angles[k]);
            state.angles[k] = VarState {
                value,
                unit: unit(value),
                rate,
                accel,
            };
        }
        for k in 1..state.lengths.len() {
            let (value, rate, accel) = blend(&|p: &State| p.lengths[k]);
            state.lengths[k] = VarState {
                value,
                unit: DVec2::X,
                rate,
                accel,
            };
        }
    }

    fn fail(&self, step: &Step, f: CaseFailure) -> SolveError {
        let loop_name = self.loop_names[step.loop_index].clone();
        match f {
            CaseFailure::Gap(gap) => SolveError::CannotClose { loop_name, gap },
            CaseFailure::Degenerate(what) => SolveError::Degenerate { loop_name, what },
        }
    }

    #[inline]
    fn position_step(&self, step: &Step, branching: Branching, state: &mut State) -> Result<(), SolveError> {
        if let (Some((from, to)), Some(p)) = (step.fast, &step.prepared4) {
            let mut k = step.k_const;
            for t in &self.known[from as usize..to as usize] {
                let s = &self.sources[t.vector as usize];
                let (r, _, _) = self.r_of(s, state);
                let (u, _, _) = self.theta_of(s, state);
                k += t.sign * r * u;
            }
            let roots = cases::case4_prepared(k, p).map_err(|f| self.fail(step, f))?;
            return self.take_root(step, &roots, branching, state);
        }
        let mut k = step.k_const;
        let mut a = step.a_const.unwrap_or([DVec2::ZERO; 2]);
        let a_known = step.a_const.is_some();
        let mut b = [DVec2::ZERO; 2];
        for t in &self.terms[step.terms.0 as usize..step.terms.1 as usize] {
            let s = &self.sources[t.vector as usize];
            match t.class {
                Class::Known if t.constant => {}
                Class::Known => {
                    let (r, _, _) = self.r_of(s, state);
                    let (u, _, _) = self.theta_of(s, state);
                    k += t.sign * r * u;
                }
                Class::Angle(_) if a_known => {}
                Class::Angle(g) => {
                    let (r, _, _) = self.r_of(s, state);
                    a[g as usize] += t.sign * r * s.unit;
                }
                Class::Length(l) => {
                    let (u, _, _) = self.theta_of(s, state);
                    b[l as usize] += t.sign * u;
                }
                Class::Both(_, l) => b[l as usize] += t.sign * s.unit,
            }
        }
        let roots: [Root; 2] = match step.case {
            PositionCase::Case1 => {
                let (r, _) = cases::case1(k, a[0], b[0], step.nonnegative).map_err(|f| self.fail(step, f))?;
                r
            }
            PositionCase::Case2 => cases::case2(k, a[0], b[0]).map_err(|f| self.fail(step, f))?,
            PositionCase::Case3 => {
                let r = cases::case3(k, b[0], b[1]).map_err(|f| self.fail(step, f))?;
                [r, r]
            }
            PositionCase::Case4 => match &step.prepared4 {
                Some(p) => cases::case4_prepared(k, p),
                None => cases::case4(k, a[0], a[1]),
            }
            .map_err(|f| self.fail(step, f))?,
            PositionCase::OneAngle => {
                let (u, miss) = cases::one_angle(k, a[0]).map_err(|f| self.fail(step, f))?;
                self.check_closure(step, miss, self.position_tolerance(step, state))?;
                let r = Root {
                    len: [0.0; 2],
                    unit: [u, DVec2::ZERO],
                };
                [r, r]
            }
            PositionCase::OneLength => {
                let (rho, miss) = cases::one_length(k, b[0]).map_err(|f| self.fail(step, f))?;
                self.check_closure(step, miss, self.position_tolerance(step, state))?;
                let r = Root {
                    len: [rho, 0.0],
                    unit: [DVec2::ZERO; 2],
                };
                [r, r]
            }
            // Blocks are solved by `block_step`; a plain loop never has this case.
            PositionCase::Closure | PositionCase::Block => {
                self.check_closure(step, k.length(), self.position_tolerance(step, state))?;
                return Ok(());
            }
        };
        self.take_root(step, &roots, branching, state)
    }

    /// Takes the root of a two-root step that the branching asks for and writes the unknowns.
    #[inline]
    fn take_root(
        &self,
        step: &Step,
        roots: &[Root; 2],
        branching: Branching,
        state: &mut State,
    ) -> Result<(), SolveError> {
        let choice = match step.branch {
            None => 0,
            Some(slot) => match branching {
                Branching::Keep => state.configuration.0[slot].min(1) as usize,
                Branching::Nearest => {
                    let tau = state.step_hint;
                    let d0 = self.distance(step, &roots[0], state, tau);
                    let d1 = self.distance(step, &roots[1], state, tau);
                    let c = usize::from(d1 < d0);
                    state.configuration.0[slot] = c as u8;
                    c
                }
            },
        };
        let root = roots[choice];
        for g in 0..step.n_angles as usize {
            let v = &mut state.angles[step.angles[g] + 1];
            let u = root.unit[g];
            // The continuous angle is the principal angle of u plus the whole turns that put it nearest
            // the previous value: continuous for steps below half a turn, and exact however long the
            // run (no increments accumulate).
            let principal = u.y.atan2(u.x);
            let d = v.value - principal;
            let turns = if d.abs() < std::f64::consts::PI {
                0.0
            } else {
                (d / std::f64::consts::TAU).round()
            };
            v.value = principal + std::f64::consts::TAU * turns;
            v.unit = u;
        }
        for l in 0..step.n_lengths as usize {
            state.lengths[step.lengths[l] + 1].value = root.len[l];
        }
        Ok(())
    }

    /// The closure tolerance of a loop with fewer than two unknowns: relative to the sum of its known
    /// lengths (and at least to the mechanism's size).
    fn position_tolerance(&self, step: &Step, state: &State) -> f64 {
        let sum: f64 = self.terms[step.terms.0 as usize..step.terms.1 as usize]
            .iter()
            .map(|t| self.r_of(&self.sources[t.vector as usize], state).0.abs())
            .sum();
        CLOSURE_TOL * sum.max(self.size)
    }

    fn check_closure(&self, step: &Step, miss: f64, tol: f64) -> Result<(), SolveError> {
        if miss > tol || !miss.is_finite() {
            return Err(SolveError::OverConstrained {
                loop_name: self.loop_names[step.loop_index].clone(),
                residual: miss,
            });
        }
        Ok(())
    }

    /// How far a root is from where the motion so far predicts the step's unknowns, τ later:
    /// Σ |e^{iφ} − e^{iφ̂}|² + Σ ((ρ − ρ̂)/size)² with φ̂ = φ + ωτ + ½ατ² and ρ̂ = ρ + ṙτ + ½r̈τ² (the
    /// previous values themselves when τ = 0 or the rates are unknown). Away from a singular pose the
    /// root that continues the motion is O(τ³) from the prediction and the other root a finite distance;
    /// at a change point, where both roots meet and cross, the prediction still tells the branch whose
    /// velocity is continuous (O(τ²) away) from the one that turns off (O(τ) away).
    #[inline]
    fn distance(&self, step: &Step, root: &Root, state: &State, tau: f64) -> f64 {
        let mut d = 0.0;
        for g in 0..step.n_angles as usize {
            let v = &state.angles[step.angles[g] + 1];
            let delta = tau * (v.rate + 0.5 * tau * v.accel);
            // A prediction over more than a fraction of a turn means nothing (the input jumped):
            // then the previous value is the reference.
            let predicted = if tau == 0.0 || !(delta.abs() < MAX_PREDICTED_TURN) {
                v.unit
            } else {
                mul(v.unit, turn(delta))
            };
            d += (root.unit[g] - predicted).length_squared();
        }
        for l in 0..step.n_lengths as usize {
            let v = &state.lengths[step.lengths[l] + 1];
            let change = tau * (v.rate + 0.5 * tau * v.accel);
            let predicted = if change.abs() < MAX_PREDICTED_TURN * self.size {
                v.value + change
            } else {
                v.value
            };
            let e = (root.len[l] - predicted) / self.size;
            d += e * e;
        }
        d
    }

    /// Velocity and acceleration of one step in a single pass over its terms.
    ///
    /// Each term sₖ(ṙ + i r ω)e^{iθ} (velocity) and sₖ((r̈ − rω²) + i(2ṙω + rα))e^{iθ} (acceleration) is
    /// split into what is known now and what depends on the step's unknowns. The unknown α and r̈ enter
    /// through the columns, as ω and ṙ do for the velocity. The acceleration terms that depend on the
    /// still-unknown ω_g and ṙ_l are gathered as P_g = Σ r sₖe^{iθ} and Q_g = Σ ṙ i sₖe^{iθ} (unknown angle),
    /// W_l = Σ ω i sₖe^{iθ} (unknown length) and Y = i sₖe^{iθ} (both unknown), and added once the velocity
    /// is solved: R_a += Σ_g (2ω_g Q_g − ω_g² P_g) + Σ_l 2ṙ_l W_l + 2ṙ_l ω_g Y.
    #[inline]
    fn rate_steps(&self, step: &Step, state: &mut State) -> Result<(), SolveError> {
        let na = step.n_angles as usize;
        let n = na + step.n_lengths as usize;
        let mut col = [DVec2::ZERO; 2];
        let (mut rv, mut ra) = (DVec2::ZERO, DVec2::ZERO);
        let (mut p, mut q, mut w) = ([DVec2::ZERO; 2], [DVec2::ZERO; 2], [DVec2::ZERO; 2]);
        let mut y = DVec2::ZERO;
        let (mut mag_v, mut mag_a) = (0.0, 0.0);
        for t in self.terms[step.terms.0 as usize..step.terms.1 as usize]
            .iter()
            .filter(|t| !t.constant)
        {
            let s = &self.sources[t.vector as usize];
            let (r, rdot, rddot) = self.r_of(s, state);
            let (u, omega, alpha) = self.theta_of(s, state);
            let su = t.sign * u;
            let isu = i_times(su);
            match t.class {
                Class::Known => {
                    rv += mul(su, DVec2::new(rdot, r * omega));
                    ra += mul(
                        su,
                        DVec2::new(rddot - r * omega * omega, 2.0 * rdot * omega + r * alpha),
                    );
                }
                Class::Angle(g) => {
                    let g = g as usize;
                    col[g] += r * isu;
                    rv += rdot * su;
                    ra += rddot * su;
                    p[g] += r * su;
                    q[g] += rdot * isu;
                }
                Class::Length(l) => {
                    col[na + l as usize] += su;
                    rv += (r * omega) * isu;
                    ra += mul(su, DVec2::new(-r * omega * omega, r * alpha));
                    w[l as usize] += omega * isu;
                }
                Class::Both(g, l) => {
                    col[g as usize] += r * isu;
                    col[na + l as usize] += su;
                    p[g as usize] += r * su;
                    y = isu;
                }
            }
            if n < 2 {
                // Only a closure check needs the size of the terms.
                mag_v += rdot.abs() + (r * omega).abs();
                mag_a += rddot.abs() + (r * omega * omega).abs() + (rdot * omega).abs() + (r * alpha).abs();
            }
        }
        let x = self.solve_linear(step, n, &col, rv, mag_v, &mut state.conditioning)?;
        self.assign(step, &x, true, state);
        for g in 0..na {
            ra += 2.0 * x[g] * q[g] - x[g] * x[g] * p[g];
        }
        for l in 0..step.n_lengths as usize {
            ra += 2.0 * x[na + l] * w[l];
        }
        if step.case == PositionCase::Case1 {
            ra += 2.0 * x[1] * x[0] * y;
        }
        let x = self.solve_linear(step, n, &col, ra, mag_a, &mut state.conditioning)?;
        self.assign(step, &x, false, state);
        Ok(())
    }

    /// Velocity and acceleration of a case-4 step whose two unknown-angle groups have fixed lengths:
    /// with Pg = e^{iφg}·Ag (the groups' vector sums), the columns are i·Pg, the velocity right-hand
    /// side is the known terms' Σ s(ṙ + i r ω)e^{iθ}, and the acceleration one adds −ωg²·Pg to the known
    /// terms' sum — no pass over the unknown groups' terms is needed.
    #[inline]
    fn rate_steps_fast4(
        &self,
        step: &Step,
        (from, to): (u32, u32),
        state: &mut State,
    ) -> Result<(), SolveError> {
        let (Some(a), Some(_)) = (step.a_const, step.prepared4) else {
            return self.rate_steps(step, state);
        };
        let pg = [
            mul(state.angles[step.angles[0] + 1].unit, a[0]),
            mul(state.angles[step.angles[1] + 1].unit, a[1]),
        ];
        let col = [i_times(pg[0]), i_times(pg[1])];
        let (mut rv, mut ra) = (DVec2::ZERO, DVec2::ZERO);
        for t in &self.known[from as usize..to as usize] {
            let s = &self.sources[t.vector as usize];
            let (r, rdot, rddot) = self.r_of(s, state);
            let (u, omega, alpha) = self.theta_of(s, state);
            let su = t.sign * u;
            rv += mul(su, DVec2::new(rdot, r * omega));
            ra += mul(
                su,
                DVec2::new(rddot - r * omega * omega, 2.0 * rdot * omega + r * alpha),
            );
        }
        let x = self.solve_linear(step, 2, &col, rv, 0.0, &mut state.conditioning)?;
        self.assign(step, &x, true, state);
        ra -= x[0] * x[0] * pg[0] + x[1] * x[1] * pg[1];
        let x = self.solve_linear(step, 2, &col, ra, 0.0, &mut state.conditioning)?;
        self.assign(step, &x, false, state);
        Ok(())
    }

    /// Solves x₀c₀ + x₁c₁ = −R (or the one- and no-unknown checks).
    #[inline]
    fn solve_linear(
        &self,
        step: &Step,
        n: usize,
        col: &[DVec2; 2],
        rhs: DVec2,
        magnitude: f64,
        conditioning: &mut f64,
    ) -> Result<[f64; 2], SolveError> {
        let tol = CLOSURE_TOL * magnitude;
        match n {
            2 => {
                let det = cross(col[0], col[1]);
                // Relative to the columns' lengths (not their squares' product, which overflows for
                // a mechanism of size 1e77 and underflows for one of 1e-77): scale-free.
                let rel = det / (col[0].length() * col[1].length());
                *conditioning = conditioning.min(rel * rel);
                if !(rel.abs() > SINGULAR_TOL) {
                    return Err(SolveError::Singular {
                        loop_name: self.loop_names[step.loop_index].clone(),
                    });
                }
                let inv = 1.0 / det;
                Ok([cross(col[1], rhs) * inv, cross(rhs, col[0]) * inv])
            }
            1 => {
                let c2 = col[0].length_squared();
                if !(c2 > 0.0) {
                    return Err(SolveError::Singular {
                        loop_name: self.loop_names[step.loop_index].clone(),
                    });
                }
                let x = -rhs.dot(col[0]) / c2;
                self.check_closure(step, (rhs + x * col[0]).length(), tol)?;
                Ok([x, 0.0])
            }
            _ => {
                self.check_closure(step, rhs.length(), tol)?;
                Ok([0.0; 2])
            }
        }
    }

    #[inline]
    fn assign(&self, step: &Step, x: &[f64; 2], velocity: bool, state: &mut State) {
        let (na, nl) = (step.n_angles as usize, step.n_lengths as usize);
        for (&var, &value) in step.angles[..na].iter().zip(&x[..na]) {
            let v = &mut state.angles[var + 1];
            *(if velocity { &mut v.rate } else { &mut v.accel }) = value;
        }
        for (&var, &value) in step.lengths[..nl].iter().zip(&x[na..na + nl]) {
            let v = &mut state.lengths[var + 1];
            *(if velocity { &mut v.rate } else { &mut v.accel }) = value;
        }
    }

    /// Fills the per-vector and per-joint outputs from the variables.
    /// Fills the per-vector and per-joint outputs from the variables, skipping those that never
    /// change (constant vectors, ground joints) unless `all`.
    #[inline]
    fn write_outputs(&self, state: &mut State, all: bool) {
        let vectors: &[u32] = if all {
            &self.all_vectors
        } else {
            &self.moving_vectors
        };
        for &k in vectors {
            let s = &self.sources[k as usize];
            let (r, v, a) = self.r_of(s, state);
            let x = state.angles[s.aslot];
            state.vectors[k as usize] = VectorState {
                r,
                theta: x.value + s.offset,
                v,
                omega: x.rate,
                a,
                alpha: x.accel,
            };
        }
        if all {
            for &(j, placement) in &self.placement {
                if let JointPlacement::Fixed(p) = placement {
                    state.joints[j] = JointState {
                        p,
                        v: DVec2::ZERO,
                        a: DVec2::ZERO,
                    };
                }
            }
        }
        for &(j, parent, vector, sign) in &self.moving_joints {
            let s = &self.sources[vector];
            let (r, rdot, rddot) = self.r_of(s, state);
            let (u, omega, alpha) = self.theta_of(s, state);
            let su = sign * u;
            let base = state.joints[parent];
            state.joints[j] = JointState {
                p: base.p + su * r,
                v: base.v + mul(su, DVec2::new(rdot, r * omega)),
                a: base.a
                    + mul(
                        su,
                        DVec2::new(rddot - r * omega * omega, 2.0 * rdot * omega + r * alpha),
                    ),
            };
        }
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
    fn add_if_new(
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

    /// The mechanism's size used by the relative tolerances.
    pub fn size(&self) -> f64 {
        self.size
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::Mechanism;

    /// The state check is not a check that cannot fail: a solved state with one variable's value,
    /// rate or acceleration moved by a part in 10⁶ is refused, naming the loop and the level — for
    /// terms that only turn (the four-bar, Jansen's plates) and for terms that also slide (the
    /// slider-crank's slider, the quick-return's sliding block).
    /// `clone_from` gives a state equal to its source, into buffers of any size (a run recomputed
    /// over the states of another mechanism's).
    #[test]
    fn clone_from_copies_into_buffers_of_any_size() {
        let four = crate::Mechanism::default_four_bar();
        let six =
            crate::Mechanism::from_json(include_str!("../../../assets/examples/watt2-sixbar.json")).unwrap();
        let (a, b) = (four.initial_state().unwrap(), six.initial_state().unwrap());
        let mut into = a.clone();
        into.clone_from(&b);
        assert_eq!(into, b);
        into.clone_from(&a);
        assert_eq!(into, a);
    }

    #[test]
    fn the_state_check_refuses_a_state_that_does_not_close() {
        let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/examples/");
        for name in ["fourbar-crank-rocker", "jansen", "slider-crank", "quick-return"] {
            let text = std::fs::read_to_string(format!("{root}{name}.json")).unwrap();
            let m = Mechanism::from_json(&text).unwrap();
            let plan = &m.plan;
            let mut good = m.initial_state().unwrap();
            plan.solve(&m.input_at(0.3), Branching::Nearest, &mut good)
                .unwrap();
            assert!(plan.verify(&good, true, RESIDUAL_TOL).is_ok(), "{name}");
            // Every unknown angle and length, at every level.
            let mut refused = 0;
            let angles = (0..m.system.angles.len())
                .filter(|&k| m.system.angles[k].kind == VarKind::Unknown)
                .map(|k| (true, k));
            let lengths = (0..m.system.lengths.len())
                .filter(|&k| m.system.lengths[k].kind == VarKind::Unknown)
                .map(|k| (false, k));
            for (angle, k) in angles.chain(lengths) {
                for level in ["position", "velocity", "acceleration"] {
                    let mut bad = good.clone();
                    let var = if angle {
                        &mut bad.angles[k + 1]
                    } else {
                        &mut bad.lengths[k + 1]
                    };
                    let nudge = |x: &mut f64| *x += 1e-6 * x.abs().max(1.0);
                    match level {
                        "position" => {
                            nudge(&mut var.value);
                            if angle {
                                var.unit = unit(var.value);
                            }
                        }
                        "velocity" => nudge(&mut var.rate),
                        _ => nudge(&mut var.accel),
                    }
                    match plan.verify(&bad, true, RESIDUAL_TOL) {
                        Err(SolveError::Residual {
                            loop_name,
                            level: found,
                            residual,
                            tolerance,
                        }) => {
                            assert_eq!(found, level, "{name}: variable {k} (angle {angle})");
                            assert!(residual > tolerance, "{name}");
                            assert!(plan.loop_names.contains(&loop_name), "{name}: {loop_name}");
                            refused += 1;
                        }
                        other => panic!("{name}: {level} of variable {k} (angle {angle}) moved: {other:?}"),
                    }
                }
            }
            assert!(refused >= 3, "{name}: {refused}");
        }
    }
}
