//! `interference`: over one turn of the run, the least clearance of every pair of shapes that must
//! keep clear, where, and the first contact; and `suggest_layers`, the layers under which the
//! fewest pairs touch — as columns for a pandas DataFrame.

use nbar_solver::interference::{Build, Part, Run, clearances, suggest_layers};
use nbar_solver::{DriverValue, Simulation, SimulationOptions, State};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::mechanism::Mechanism;
use crate::to_py;

/// One turn of `m` in `steps` steps (default 360): its states and inputs.
fn turn(m: &nbar_solver::Mechanism, steps: Option<usize>) -> PyResult<(Vec<State>, Vec<Vec<DriverValue>>)> {
    if steps == Some(0) {
        return Err(PyValueError::new_err("steps: must be at least 1"));
    }
    let mut sim = Simulation::new(m, SimulationOptions::turn(m, steps)).map_err(|e| to_py(&e.into()))?;
    let (mut states, mut inputs) = (vec![sim.state().clone()], vec![sim.input().to_vec()]);
    while sim.advance().map_err(|e| to_py(&e.into()))? {
        states.push(sim.state().clone());
        inputs.push(sim.input().to_vec());
    }
    Ok((states, inputs))
}

fn build(m: &nbar_solver::Mechanism) -> PyResult<Build> {
    Build::new(m, m.sketch().and_then(|s| s.shapes.as_deref()))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// Every pair's clearance over a turn: columns `a`, `b`, `layer`, `least`, `step`, `between`,
/// `driver`, `x_a`, `y_a`, `x_b`, `y_b`, `contact`, `contact_step`, `contact_between`,
/// `contact_driver` (NaN and −1 where there is no contact).
#[pyfunction]
#[pyo3(signature = (mechanism, steps=None))]
pub(crate) fn interference<'py>(
    py: Python<'py>,
    mechanism: &Mechanism,
    steps: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = &mechanism.inner;
    let build = build(m)?;
    let (states, inputs) = turn(m, steps)?;
    let found = py.detach(|| {
        clearances(
            m,
            &build,
            Run {
                states: &states,
                inputs: &inputs,
            },
        )
    });
    let d = PyDict::new(py);
    let names =
        |f: &dyn Fn(&nbar_solver::interference::Clearance) -> String| found.iter().map(f).collect::<Vec<_>>();
    d.set_item("a", names(&|c| build.name(m, c.pair.0)))?;
    d.set_item("b", names(&|c| build.name(m, c.pair.1)))?;
    let layer = |c: &nbar_solver::interference::Clearance| match c.pair.1 {
        Part::Link(body) => build.links.iter().find(|l| l.body == body).map_or(0, |l| l.layer),
        Part::Pin(_) | Part::Block(_) => 0,
    };
    d.set_item("layer", found.iter().map(layer).collect::<Vec<_>>())?;
    let col =
        |f: &dyn Fn(&nbar_solver::interference::Clearance) -> f64| found.iter().map(f).collect::<Vec<f64>>();
    d.set_item("least", col(&|c| c.least.clearance))?;
    d.set_item("step", found.iter().map(|c| c.least.step).collect::<Vec<_>>())?;
    d.set_item("between", col(&|c| c.least.between))?;
    d.set_item("driver", col(&|c| c.least.driver))?;
    d.set_item("x_a", col(&|c| c.least.points.0.x))?;
    d.set_item("y_a", col(&|c| c.least.points.0.y))?;
    d.set_item("x_b", col(&|c| c.least.points.1.x))?;
    d.set_item("y_b", col(&|c| c.least.points.1.y))?;
    d.set_item(
        "contact",
        found.iter().map(|c| c.contact.is_some()).collect::<Vec<_>>(),
    )?;
    let contact_step = |c: &nbar_solver::interference::Clearance| c.contact.map_or(-1, |x| x.step as i64);
    d.set_item("contact_step", found.iter().map(contact_step).collect::<Vec<_>>())?;
    d.set_item(
        "contact_between",
        col(&|c| c.contact.map_or(f64::NAN, |x| x.between)),
    )?;
    d.set_item(
        "contact_driver",
        col(&|c| c.contact.map_or(f64::NAN, |x| x.driver)),
    )?;
    Ok(d)
}

/// The layers under which the fewest pairs touch over a turn: (`{link: layer}`, pairs still touching).
#[pyfunction]
#[pyo3(signature = (mechanism, steps=None))]
pub(crate) fn suggest<'py>(
    py: Python<'py>,
    mechanism: &Mechanism,
    steps: Option<usize>,
) -> PyResult<(Bound<'py, PyDict>, usize)> {
    let m = &mechanism.inner;
    let build = build(m)?;
    let (states, inputs) = turn(m, steps)?;
    let s = py.detach(|| {
        suggest_layers(
            m,
            &build,
            Run {
                states: &states,
                inputs: &inputs,
            },
        )
    });
    let d = PyDict::new(py);
    for (l, layer) in build.links.iter().zip(&s.layers) {
        d.set_item(&build.bodies[l.body].name, layer)?;
    }
    Ok((d, s.remaining))
}
