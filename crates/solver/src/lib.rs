//! nbar-solver: kinematics of planar closed-loop mechanisms with any number of loops and links, by
//! closed-loop vector equations in Euler complex form.
//!
//! A mechanism is a set of closed loops of link vectors, Σ rₖ e^{iθₖ} = 0; their time derivatives give
//! the velocity loops Σ (ṙₖ + i rₖ ωₖ) e^{iθₖ} = 0 and the acceleration loops
//! Σ ((r̈ₖ − rₖ ωₖ²) + i(2ṙₖ ωₖ + rₖ αₖ)) e^{iθₖ} = 0. A [`SolvePlan`] orders the loops so that each is
//! solved for at most two unknowns by one of the twelve closed-form cases ([`cases`]).
//!
//! Data flows one way: file ([`MechanismFile`]: a [`Sketch`] or a [`LoopFile`]) → [`LoopSystem`] →
//! [`SolvePlan`] (built once) → [`State`] per input, or a [`Sweep`] of many inputs at once
//! ([`SolvePlan::sweep`]: the variables in columns, vectors and joints on demand).
//!
//! ```
//! use nbar_solver::Mechanism;
//! let m = Mechanism::default_four_bar();
//! let state = m.initial_state().unwrap();
//! let [p, v, a] = m.plan.residuals(&m.system, &state);
//! assert!(p < 1e-12 && v < 1e-12 && a < 1e-12);
//! ```

mod block;
pub mod cases;
mod centres;
mod compile;
mod complex;
pub mod contour;
mod defaults;
pub mod error;
pub mod forces;
mod format;
mod fourbar;
mod gruebler;
mod invert;
mod links;
mod mechanism;
pub mod open;
mod plan;
mod simulate;
pub mod spline;
mod state;
mod system;

pub use block::{BLOCK_TOLERANCE, MAX_BLOCK_LOOPS, MAX_ITERATIONS, lu_factor, lu_solve};
pub use centres::{
    BodyKind, CentreBody, CentrePair, Centres, INFINITY_RATIO, InstantCentre, PairError, Primary, REST_RATIO,
    collinearity, intersect,
};
pub use error::{Error, ModelError, PlanError, SolveError, StuckLoop};
pub use format::{
    DriverKind, DriverSpec, LinePoint, LoopFile, LoopSpec, LoopVector, MAX_FILE_BYTES, MechanismFile, Origin,
    Sketch, SketchEnd, SketchJoint, SketchLink, SketchPoint, SketchSlider, end_base_name, line_point_name,
    virtual_name,
};
pub use fourbar::{FourBar, Grashof, grashof};
pub use gruebler::GrueblerKutzbach;
pub use invert::Frame;
pub use links::Body;
pub use mechanism::{DEFAULT_DT, Mechanism};
pub use plan::{
    Branching, Configuration, DriverValue, JointState, MAX_ENUMERATED_BRANCHES, RESIDUAL_TOL, SolveOptions,
    SolvePlan, State, Step, Sweep, SweepError, Unknown, VectorState,
};
pub use simulate::{
    AtChangePoint, Event, LIMIT_TOLERANCE, MAX_REVERSALS, MAX_TIMES, OnLimit, RunSettings, Schedule,
    ScheduleError, Simulation, SimulationOptions, TracePoint, check_times, trace,
};
pub use system::{
    Angle, Driver, DriverTarget, EndPath, Joint, JointPlacement, Length, Loop, LoopSystem, PathStop, Role,
    Term, Var, VarKind, Vector,
};
