//! nbar from Python: the native module `nbar._nbar` that the pure-Python package `nbar` wraps. It
//! holds a mechanism (`mechanism`), runs it into flat arrays that numpy takes without a copy
//! (`run`), evaluates many variants across the cores (`sweep`) and searches for designs
//! (`design`). Every error of the solver becomes an exception of the `NbarError` family carrying
//! the solver's message; the interpreter is released while Rust works.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

mod design;
mod interference;
mod mechanism;
mod render;
mod run;
mod sweep;
mod template;
mod tolerance;
mod variant;

create_exception!(
    _nbar,
    NbarError,
    PyException,
    "Every error nbar raises: the message names the item that is wrong."
);
create_exception!(
    _nbar,
    ModelError,
    NbarError,
    "The mechanism's description is wrong (its JSON, ids, numbers or topology)."
);
create_exception!(
    _nbar,
    PlanError,
    NbarError,
    "The mechanism's structure cannot be planned (its mobility, or loops that do not close in sequence)."
);
create_exception!(
    _nbar,
    SolveError,
    NbarError,
    "The mechanism cannot be solved at an input (it does not assemble there)."
);
create_exception!(
    _nbar,
    ScheduleError,
    NbarError,
    "A run's schedule is wrong (its times, time step or sweep)."
);
create_exception!(_nbar, SpecError, NbarError, "A synthesis spec is wrong.");
create_exception!(
    _nbar,
    ForceError,
    NbarError,
    "The forces cannot be planned or fail their power-balance check."
);

/// The exception of a solver error, by its kind, with the solver's message.
pub(crate) fn to_py(e: &nbar_solver::Error) -> PyErr {
    let message = e.to_string();
    match e {
        nbar_solver::Error::Model(_) => ModelError::new_err(message),
        nbar_solver::Error::Plan(_) => PlanError::new_err(message),
        nbar_solver::Error::Solve(_) => SolveError::new_err(message),
        _ => NbarError::new_err(message),
    }
}

/// The benchmarks' baselines: `steps` steps of the mechanism's run in Rust alone — nothing kept,
/// or (`collect`) every array kept as `Mechanism.simulate` keeps it, without handing it to Python.
/// Returns the steps taken.
#[pyfunction]
fn bench_steps(
    py: Python<'_>,
    mechanism: &mechanism::Mechanism,
    steps: usize,
    collect: bool,
) -> PyResult<usize> {
    let options = mechanism.options(Some(steps), None, None, None, "stop", "continue", None)?;
    py.detach(|| {
        if collect {
            return run::collect(&mechanism.inner, options, None, (None, None), run::Keep::ALL)
                .map(|c| c.steps);
        }
        let mut sim = nbar_solver::Simulation::new(&mechanism.inner, options)?;
        while sim.advance()? {
            std::hint::black_box(sim.state());
        }
        Ok(sim.step() + 1)
    })
    .map_err(|e: nbar_solver::Error| to_py(&e))
}

/// The native module.
#[pymodule]
fn _nbar(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("NbarError", py.get_type::<NbarError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("PlanError", py.get_type::<PlanError>())?;
    m.add("SolveError", py.get_type::<SolveError>())?;
    m.add("ScheduleError", py.get_type::<ScheduleError>())?;
    m.add("SpecError", py.get_type::<SpecError>())?;
    m.add("ForceError", py.get_type::<ForceError>())?;
    m.add_class::<mechanism::Mechanism>()?;
    m.add_function(wrap_pyfunction!(sweep::sweep_joints, m)?)?;
    m.add_function(wrap_pyfunction!(design::synthesize, m)?)?;
    m.add_function(wrap_pyfunction!(design::precision, m)?)?;
    m.add_function(wrap_pyfunction!(template::synthesize_template, m)?)?;
    m.add_function(wrap_pyfunction!(tolerance::tolerance_bands, m)?)?;
    m.add_function(wrap_pyfunction!(interference::interference, m)?)?;
    m.add_function(wrap_pyfunction!(interference::suggest, m)?)?;
    m.add_function(wrap_pyfunction!(bench_steps, m)?)?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
