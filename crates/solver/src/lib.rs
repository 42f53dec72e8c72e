//! nbar-solver: kinematics of planar closed-loop mechanisms with any number of loops and links, by
//! closed-loop vector equations in Euler complex form.
//!
//! A mechanism is a set of closed loops of link vectors, Σ rₖ e^{iθₖ} = 0; their time derivatives give
//! the velocity loops Σ (ṙₖ + i rₖ ωₖ) e^{iθₖ} = 0 and the acceleration loops
//! Σ ((r̈ₖ − rₖ ωₖ²) + i(2ṙₖ ωₖ + rₖ αₖ)) e^{iθₖ} = 0. A [`SolvePlan`] orders the loops so that each is
//! solved for at most two unknowns by one of the twelve closed-form cases ([`plan::PositionCase`]).
//!
//! Data flows one way: file ([`MechanismFile`]: a [`Sketch`] or a [`LoopFile`]) → [`LoopSystem`] →
//! [`SolvePlan`] (built once) → [`State`] per input, or a [`Sweep`] of many inputs at once
//! ([`SolvePlan::sweep`]: the variables in columns, vectors and joints on demand).
//!
//! ```
//! use nbar_solver::Mechanism;
//! let m = Mechanism::default_four_bar();
//! let state = m.initial_state().unwrap();
//! let [p, v, a] = m.plan().residuals(m.system(), &state);
//! assert!(p < 1e-12 && v < 1e-12 && a < 1e-12);
//! ```

#![warn(missing_docs)]

mod block;
pub(crate) mod cases;
pub mod centres;
mod compile;
mod complex;
pub mod contour;
mod defaults;
pub mod error;
pub mod forces;
pub mod format;
mod fourbar;
mod gruebler;
mod index;
pub mod interference;
mod invert;
mod links;
mod mechanism;
pub mod open;
pub mod plan;
pub mod sensitivity;
pub mod simulate;
pub mod spline;
mod state;
pub mod synthesis;
pub mod system;
pub mod tolerance;

pub use centres::{Centres, InstantCentre};
pub use error::{Error, ModelError, PlanError, SolveError};
pub use format::{DriverSpec, LoopFile, MechanismFile, Sketch};
pub use fourbar::{FourBar, Grashof};
pub use gruebler::GrueblerKutzbach;
pub use invert::Inversion;
pub use links::Body;
pub use mechanism::Mechanism;
pub use plan::{
    Branching, Configuration, DriverValue, JointState, SolveOptions, SolvePlan, State, Step, Sweep, Unknown,
    VectorState,
};
pub use sensitivity::{Dimension, Sensitivity, SensitivityError};
pub use simulate::{
    AtChangePoint, Event, OnLimit, RunSettings, Schedule, ScheduleError, Simulation, SimulationOptions,
    TracePoint, trace,
};
pub use system::{Driver, DriverTarget, LoopSystem};
