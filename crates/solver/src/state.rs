//! The state of a mechanism at one input — every vector's r, θ and their rates, every joint's
//! position, velocity and acceleration, the configuration (which root each two-root step takes) —
//! and the values that drive it. Allocated once by a plan ([`SolvePlan::seed_state`]) and
//! overwritten by every solve.
//!
//! [`SolvePlan::seed_state`]: crate::SolvePlan::seed_state

use std::fmt;

use glam::DVec2;

use crate::index::{AngleVar, LengthVar};

/// The constant slot of the variable arrays.
pub(crate) const FIXED: VarState = VarState {
    value: 0.0,
    unit: DVec2::X,
    rate: 0.0,
    accel: 0.0,
};

/// One unknown of a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unknown {
    /// An angle variable.
    Angle(AngleVar),
    /// A length variable.
    Length(LengthVar),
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
pub(crate) struct VarState {
    pub(crate) value: f64,
    pub(crate) unit: DVec2,
    pub(crate) rate: f64,
    pub(crate) accel: f64,
}

/// The mechanism's state at one input: every vector, every joint, the configuration. Allocated once
/// (by [`SolvePlan::seed_state`](crate::SolvePlan::seed_state)) and overwritten by every solve. `clone_from` reuses the target's
/// buffers, so a run recomputed into the states of the last one allocates nothing per step.
#[derive(Debug, PartialEq)]
pub struct State {
    /// Per vector, in system order.
    pub vectors: Vec<VectorState>,
    /// Per joint, in system order.
    pub joints: Vec<JointState>,
    /// The roots taken.
    pub configuration: Configuration,
    pub(crate) angles: Vec<VarState>,
    pub(crate) lengths: Vec<VarState>,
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
        self.copy_variables_from(source);
    }
}

impl State {
    /// Copies what a solve starts from — the variables, the configuration, the hints — but not the
    /// outputs (vectors and joints), which a successful solve overwrites: every moving vector and
    /// joint is written by it, and the constant ones are the same in every state of one mechanism.
    /// For a run's trial solves, which start from the same state many times and read a trial's
    /// outputs only after its solve succeeded.
    pub(crate) fn copy_variables_from(&mut self, source: &State) {
        self.configuration.0.clone_from(&source.configuration.0);
        self.angles.clone_from(&source.angles);
        self.lengths.clone_from(&source.lengths);
        self.scratch.clone_from(&source.scratch);
        self.step_hint = source.step_hint;
        self.step_time = source.step_time;
        self.conditioning = source.conditioning;
    }

    pub(crate) fn set_angle(&mut self, var: AngleVar, value: f64, unit: DVec2) {
        let v = &mut self.angles[var.0 + 1];
        v.value = value;
        v.unit = unit;
    }
    pub(crate) fn set_length(&mut self, var: LengthVar, value: f64) {
        self.lengths[var.0 + 1].value = value;
    }
    pub(crate) fn set_angle_rate(&mut self, var: AngleVar, x: f64) {
        self.angles[var.0 + 1].rate = x;
    }
    pub(crate) fn set_angle_accel(&mut self, var: AngleVar, x: f64) {
        self.angles[var.0 + 1].accel = x;
    }
    pub(crate) fn set_length_rate(&mut self, var: LengthVar, x: f64) {
        self.lengths[var.0 + 1].rate = x;
    }
    pub(crate) fn set_length_accel(&mut self, var: LengthVar, x: f64) {
        self.lengths[var.0 + 1].accel = x;
    }

    /// The angle variable's value, rate and acceleration.
    pub fn angle_var(&self, var: AngleVar) -> (f64, f64, f64) {
        let s = self.angles[var.0 + 1];
        (s.value, s.rate, s.accel)
    }

    /// The length variable's value, rate and acceleration.
    pub fn length_var(&self, var: LengthVar) -> (f64, f64, f64) {
        let s = self.lengths[var.0 + 1];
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
