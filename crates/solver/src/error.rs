//! Typed errors: what went wrong in a mechanism file or model, in building a solve plan, or in a solve.
//!
//! Every variant names the offending item (file position, joint, link, vector, loop or value) so that a
//! user can find and fix it; none of them is ever replaced by a panic or a non-finite number.

use thiserror::Error;

/// An error in a mechanism description: its JSON, its ids, its numbers or its topology.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ModelError {
    /// Occurs when the file is empty or holds only white space.
    #[error("the file is empty: expected a JSON object describing a mechanism")]
    Empty,
    /// Occurs when the file is not UTF-8 text.
    #[error("the file is not UTF-8 text (invalid byte at offset {0})")]
    NotUtf8(usize),
    /// Occurs when the text is not valid JSON or does not match the file format.
    #[error("line {line}, column {column}: {message}")]
    Json {
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// What the reader expected.
        message: String,
    },
    /// Occurs when the `form` field names neither `sketch` nor `loops`.
    #[error("unknown form `{0}`: expected \"sketch\" or \"loops\"")]
    UnknownForm(String),
    /// Occurs when two items of one kind share an id.
    #[error("duplicate {kind} id `{id}`")]
    DuplicateId {
        /// The kind of item: joint, link, slider, vector, loop or driver.
        kind: &'static str,
        /// The repeated id.
        id: String,
    },
    /// Occurs when an item refers to an id that does not exist.
    #[error("{referrer} refers to unknown {kind} `{id}`")]
    UnknownId {
        /// The kind of item looked for.
        kind: &'static str,
        /// The id that was not found.
        id: String,
        /// The item holding the reference.
        referrer: String,
    },
    /// Occurs when an id is empty.
    #[error("{entry} has an empty id (a {kind} needs a name)")]
    EmptyId {
        /// The kind of item.
        kind: &'static str,
        /// Where it is in the file: `joints[3]`.
        entry: String,
    },
    /// Occurs when a number is NaN or infinite (for example a value too large for a double).
    #[error("{item}: {field} is not a finite number ({value:e})")]
    NonFinite {
        /// The item holding the number.
        item: String,
        /// The field.
        field: &'static str,
        /// The value read.
        value: f64,
    },
    /// Occurs when a fixed length is zero, negative or too small to define a direction.
    #[error("{item}: length must be positive, got {value}")]
    BadLength {
        /// The vector or link.
        item: String,
        /// The length given or implied by the joint positions.
        value: f64,
    },
    /// Occurs when a number lies outside the range the solver can represent safely.
    #[error("{item}: {field} = {value:e} is out of range (|value| must be below {limit:e})")]
    OutOfRange {
        /// The item holding the number.
        item: String,
        /// The field.
        field: &'static str,
        /// The value read.
        value: f64,
        /// The bound.
        limit: f64,
    },
    /// Occurs when a field holds a value of a shape the format does not allow.
    #[error("{item}: {field}: {message}")]
    BadValue {
        /// The item.
        item: String,
        /// The field.
        field: &'static str,
        /// What is allowed.
        message: String,
    },
    /// Occurs when a link lists fewer than two joints, or one joint twice.
    #[error("link `{link}` must join two or more distinct joints, got {count}")]
    LinkJoints {
        /// The link.
        link: String,
        /// The number of distinct joints listed.
        count: usize,
    },
    /// Occurs when the mechanism has no ground joint (nothing is fixed).
    #[error("no ground: mark at least one joint `\"ground\": true`")]
    NoGround,
    /// Occurs when a joint is linked to nothing or cannot be reached from the ground.
    #[error("joint `{0}` is not connected to the ground through links or sliders")]
    Disconnected(String),
    /// Occurs when a slider's line is carried by the very link its joint belongs to, or a line point is not on the carrier.
    #[error("slider `{slider}`: {message}")]
    BadSlider {
        /// The slider.
        slider: String,
        /// What is wrong.
        message: String,
    },
    /// Occurs when a driver acts on the ground, drives something twice, or names a joint not on its link.
    #[error("driver `{driver}`: {message}")]
    BadDriver {
        /// The driver.
        driver: String,
        /// What is wrong.
        message: String,
    },
    /// Occurs when an edge of a sketch is shorter than a billionth of the sketch's span while its
    /// joints do not coincide: the mechanism's sizes spread over more than nbar solves to full
    /// accuracy (a coordinate of 2⁶⁴ beside links of a few units).
    #[error(
        "{item}: joints `{from}` and `{to}` are {length} apart, under {ratio:e} of the sketch's span {size:.3e}: nbar solves a mechanism whose links are from {ratio:e} of its size up; redraw the far joint, or draw the mechanism at one scale"
    )]
    TooShort {
        /// The link, the ground or the slider.
        item: String,
        /// One joint of the edge.
        from: String,
        /// The edge's other joint.
        to: String,
        /// Their distance.
        length: f64,
        /// The sketch's span (the larger side of its joints' bounding box).
        size: f64,
        /// The smallest edge as a fraction of the span.
        ratio: f64,
    },
    /// Occurs when a whole sketch is smaller than nbar solves (its span below 1e-100), before its
    /// lengths underflow into coincident joints.
    #[error(
        "the sketch spans {size:.3e}, below {min:e}: scale it up (sizes from 1e-100 to 1e100 are solved to full accuracy)"
    )]
    SketchTooSmall {
        /// The sketch's span.
        size: f64,
        /// The smallest span accepted.
        min: f64,
    },
    /// Occurs when a loop-form file's `vectors` or `loops` list is empty.
    #[error("`{0}` is empty: a loop-form file lists its vectors and the loops they close")]
    EmptyList(&'static str),
    /// Occurs when every term of a loop cancels another (`+r5` and `−r5`): the loop has no equation.
    #[error("loop `{loop_id}`: {terms} cancel, so the loop is no equation at all")]
    CancellingLoop {
        /// The loop.
        loop_id: String,
        /// The cancelling pairs, as `+r5 and −r5`.
        terms: String,
    },
    /// Occurs when angle ties between vectors form a cycle.
    #[error("vector `{0}`: its angle tie forms a cycle")]
    TieCycle(String),
    /// Occurs when a loop lists no vectors, or fewer than two.
    #[error("loop `{0}` must list at least two vectors")]
    ShortLoop(String),
    /// Occurs when a mechanism has no loop to solve: nothing moves (an open chain is closed by its
    /// virtual vector, so it is not this).
    #[error("the mechanism has no loop to solve: it has no moving link")]
    NoLoops,
    /// Occurs when the description is larger than the solver accepts.
    #[error("too large: {what} ({count} > {limit})")]
    TooLarge {
        /// What is counted.
        what: &'static str,
        /// How many were given.
        count: usize,
        /// The limit.
        limit: usize,
    },
    /// Occurs when a loop-form file cannot be turned into a sketch.
    #[error("cannot convert to a sketch: {0}")]
    NotSketchable(String),
}

/// An unknown scalar of the loop system, named for messages: `θ(L3)` or `r(slider_B)`.
pub type UnknownName = String;

/// A loop that the sequential plan could not solve, with its remaining unknowns.
#[derive(Debug, Clone, PartialEq)]
pub struct StuckLoop {
    /// The loop's name.
    pub name: String,
    /// Its unknowns that remain once every solvable loop is solved.
    pub unknowns: Vec<UnknownName>,
}

/// An error in building a solve plan: the mechanism's structure cannot be solved loop by loop.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum PlanError {
    /// Occurs when the mechanism is smaller than the range solved to full accuracy.
    #[error(
        "the mechanism's largest link is {size:.3e} long, below {min:e}: scale it up (sizes from 1e-100 to 1e100 are solved to full accuracy)"
    )]
    TooSmall {
        /// Its largest vector length.
        size: f64,
        /// The smallest size accepted.
        min: f64,
    },
    /// Occurs when a driver's rate or acceleration moves the mechanism faster than doubles can follow
    /// (its speeds, or its accelerations ω²·size, would reach 1e100).
    #[error(
        "driver `{driver}`: {what} = {value:e} moves a mechanism of size {size:.3e} at {reached:.3e} (speeds and accelerations must stay below {limit:e}); give it a smaller rate"
    )]
    RatesTooLarge {
        /// The driver.
        driver: String,
        /// `ω`, `α`, `v` or `a`.
        what: &'static str,
        /// Its value.
        value: f64,
        /// The mechanism's size.
        size: f64,
        /// The speed or acceleration it gives.
        reached: f64,
        /// The limit.
        limit: f64,
    },
    /// Occurs when the number of drivers differs from the mobility. `culprits` names what makes the
    /// count wrong where it can be found: a variable in no loop's equations, a loop that solves
    /// nothing.
    #[error("{}", mobility_message(*mobility, *variables, *loops, *drivers, culprits))]
    Mobility {
        /// Degrees of freedom: free (unknown or driven) scalars minus two per loop.
        mobility: i64,
        /// Free scalars.
        variables: usize,
        /// Independent loops.
        loops: usize,
        /// Drivers given (a path driver counts twice: it sets a length and an angle).
        drivers: usize,
        /// What makes the count wrong, where it can be named (see [`crate::SolvePlan::new`]).
        culprits: Vec<String>,
    },
    /// Occurs when no remaining loop has at most two unknowns and no set of remaining loops has exactly
    /// two unknowns per loop (the paper's "configuration cannot be solved"): with the mobility matching
    /// the drivers, one part of the mechanism is under-constrained and another over-constrained.
    #[error(
        "configuration cannot be solved: no loop has at most two unknowns and no set of loops has exactly two per loop, so this part is under-constrained (it needs another driver, or another part has a redundant link): {}",
        describe_stuck(.0)
    )]
    NotSequential(Vec<StuckLoop>),
    /// Occurs when the system has more assembly branches than the solver enumerates.
    #[error("too many two-root loops ({0}) to enumerate configurations")]
    TooManyBranches(usize),
}

fn describe_stuck(loops: &[StuckLoop]) -> String {
    loops
        .iter()
        .map(|l| {
            format!(
                "loop {} has {} unknown{}: {}",
                l.name,
                l.unknowns.len(),
                if l.unknowns.len() == 1 { "" } else { "s" },
                l.unknowns.join(", ")
            )
        })
        .collect::<Vec<_>>()
        .join("; ")
}

/// An error in solving the mechanism at one input.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum SolveError {
    /// Occurs when a loop cannot close at this input: its links are too short or too long.
    #[error("loop {loop_name} cannot close at this input: it misses closing by {gap:.6e}")]
    CannotClose {
        /// The loop.
        loop_name: String,
        /// The distance by which the loop fails to close (length units).
        gap: f64,
    },
    /// Occurs when an open chain's free end, driven along a path or by its virtual vector, is out of
    /// the chain's reach: the loop its virtual vector closes cannot close.
    #[error(
        "the free end `{end}` is out of reach: loop {loop_name} (the chain and its virtual vector) misses closing by {gap:.6e}"
    )]
    OutOfReach {
        /// The free end's joint.
        end: String,
        /// The loop of its virtual vector.
        loop_name: String,
        /// The distance by which the loop fails to close (length units).
        gap: f64,
    },
    /// Occurs when an open chain's free end, driven along a table of points that does not close,
    /// is taken past its first or last point.
    #[error("the free end `{end}` has reached the end of its path of points (loop {loop_name})")]
    PastPathEnd {
        /// The free end's joint.
        end: String,
        /// The loop of its virtual vector.
        loop_name: String,
    },
    /// Occurs when a loop's unknowns are not determined at this input (coincident joints, parallel sliders).
    #[error("loop {loop_name} is degenerate at this input: {what}")]
    Degenerate {
        /// The loop.
        loop_name: String,
        /// What degenerates.
        what: &'static str,
    },
    /// Occurs when the velocity equations of a loop are singular: a toggle or dead-centre position.
    #[error("loop {loop_name} is at a toggle (dead-centre) position: its velocity equations are singular")]
    Singular {
        /// The loop.
        loop_name: String,
    },
    /// Occurs when a loop whose unknowns are all known does not close: the mechanism is over-constrained.
    #[error(
        "loop {loop_name} is over-constrained: with every other loop solved it misses closing by {residual:.6e}"
    )]
    OverConstrained {
        /// The loop.
        loop_name: String,
        /// The closure residual.
        residual: f64,
    },
    /// Occurs when the simultaneous solve of a block of loops does not converge within its iterations.
    #[error(
        "loops {loop_names} did not close together: Newton–Raphson stopped after {iterations} iterations with residual {residual:.3e}"
    )]
    NoConvergence {
        /// The block's loops.
        loop_names: String,
        /// Iterations made.
        iterations: usize,
        /// The residual |F| reached.
        residual: f64,
    },
    /// Occurs when one step of a `reverse` run would take the drivers from limit to limit more
    /// often than [`crate::simulate::MAX_REVERSALS`]: the time step is far longer than the motion
    /// between the limits.
    #[error(
        "the drivers reached their limits {reversals} times within one step: the time step is too long for this motion; take a shorter one"
    )]
    TooManyReversals {
        /// Reversals made within the step.
        reversals: usize,
    },
    /// Occurs when a solved state fails its own check: a loop's position, velocity or acceleration
    /// sum is not zero to the tolerance (relative to the loop's terms). Such a state is never output.
    #[error(
        "loop {loop_name} fails its {level} check at this input: residual {residual:.3e} exceeds the tolerance {tolerance:.3e}"
    )]
    Residual {
        /// The loop.
        loop_name: String,
        /// `position`, `velocity` or `acceleration`.
        level: &'static str,
        /// |Σ| of the loop at that level.
        residual: f64,
        /// The tolerance it was held to.
        tolerance: f64,
    },
    /// Occurs when an input or result is NaN or infinite.
    #[error("{what} is not finite")]
    NonFinite {
        /// The value.
        what: String,
    },
    /// Occurs when an input lists the wrong number of driver values.
    #[error("expected {expected} driver values, got {got}")]
    InputCount {
        /// Drivers of the mechanism.
        expected: usize,
        /// Values given.
        got: usize,
    },
    /// Occurs when a run is asked to start from a state of another mechanism (other joints, vectors
    /// or two-root loops).
    #[error("the start state is not a state of this mechanism")]
    ForeignState,
    /// Occurs when a configuration does not belong to this plan.
    #[error("configuration has {got} roots but the plan has {expected} two-root loops")]
    ConfigurationSize {
        /// Two-root steps in the plan.
        expected: usize,
        /// Roots in the configuration.
        got: usize,
    },
    /// Occurs when a run's schedule makes no run: a time step that is not positive, times that do
    /// not increase, a sweep between values that are not numbers.
    #[error(transparent)]
    Schedule(#[from] ScheduleError),
}

/// Any error of reading, planning or solving a mechanism.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum Error {
    /// The description is wrong.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// The structure cannot be planned.
    #[error(transparent)]
    Plan(#[from] PlanError),
    /// The mechanism cannot be solved at its initial input.
    #[error(transparent)]
    Solve(#[from] SolveError),
}

/// The mobility error's words: what makes the count wrong first, where it is known, then the count.
fn mobility_message(
    mobility: i64,
    variables: usize,
    loops: usize,
    drivers: usize,
    culprits: &[String],
) -> String {
    let count = format!(
        "mobility is {mobility} (degrees of freedom: {variables} free variables − 2 × {loops} loop equations) but there {} {drivers} driver{}",
        if drivers == 1 { "is" } else { "are" },
        if drivers == 1 { "" } else { "s" },
    );
    if culprits.is_empty() {
        count
    } else {
        format!("{}; the {count}", culprits.join("; "))
    }
}

/// Why a schedule makes no run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScheduleError {
    /// Occurs when a list of times is empty.
    #[error("no times given")]
    NoTimes,
    /// Occurs when a list of times is longer than [`crate::simulate::MAX_TIMES`].
    #[error("{count} times given; at most {limit}")]
    TooManyTimes {
        /// The times given.
        count: usize,
        /// The most accepted.
        limit: usize,
    },
    /// Occurs when a time is not a finite number.
    #[error("time {index} is {value}: times must be finite numbers of seconds")]
    NonFiniteTime {
        /// Its index (from 0).
        index: usize,
        /// The time given.
        value: f64,
    },
    /// Occurs when a time is not after the one before it.
    #[error("time {index} ({value} s) is not after time {} ({previous} s): times must increase", index - 1)]
    NotIncreasing {
        /// Its index (from 1).
        index: usize,
        /// The time given.
        value: f64,
        /// The time before it.
        previous: f64,
    },
    /// Occurs when a time step is not a positive number of seconds.
    #[error("the time step must be a positive number of seconds, got {0}")]
    TimeStep(f64),
    /// Occurs when no time step is given and a 360th of the first driver's turn is not a time a run
    /// can step by (a driver turning at a subnormal rate).
    #[error(
        "driver {driver} turns at ω = {rate:e} rad/s: a 360th of its turn takes {dt:e} s, which cannot be stepped; give a time step"
    )]
    Unsteppable {
        /// The first driver.
        driver: String,
        /// Its rate.
        rate: f64,
        /// A 360th of its turn.
        dt: f64,
    },
    /// Occurs when a sweep's ends are not finite numbers.
    #[error("a sweep runs between finite values, got {from} to {to}")]
    Sweep {
        /// Its start, as given.
        from: f64,
        /// Its end, as given.
        to: f64,
    },
}
