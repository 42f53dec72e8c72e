//! `tolerance_bands`: every joint's first-order tolerance band at each step of one turn of the run
//! (worst case and root-sum-square, from the exact sensitivities), with the dimension each joint
//! is most sensitive to, as numpy arrays.

use nbar_solver::tolerance::ToleranceError;
use nbar_solver::{Simulation, SimulationOptions};
use numpy::IntoPyArray;
use numpy::ndarray::{Array1, Array2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::mechanism::Mechanism;
use crate::{SolveError, to_py};

/// The bands of `mechanism` built with every hole within ±`holes` and every link length within
/// ±`lengths` (default `holes`), over `steps` steps of one turn (default 360).
#[pyfunction]
#[pyo3(signature = (mechanism, holes, lengths=None, steps=None))]
pub(crate) fn tolerance_bands<'py>(
    py: Python<'py>,
    mechanism: &Mechanism,
    holes: f64,
    lengths: Option<f64>,
    steps: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let m = &mechanism.inner;
    let err = |e: ToleranceError| match e {
        ToleranceError::Sensitivity(s) => SolveError::new_err(s.to_string()),
        other => PyValueError::new_err(other.to_string()),
    };
    let tols = m
        .uniform_tolerances(holes, lengths.unwrap_or(holes))
        .map_err(err)?;
    if steps == Some(0) {
        return Err(PyValueError::new_err("steps: must be at least 1"));
    }
    let options = SimulationOptions::turn(m, steps);
    let n = m.system().joints.len();
    let (t, worst, rss, leading) = py.detach(|| -> Result<_, PyErr> {
        let mut sim = Simulation::new(m, options).map_err(|e| to_py(&e.into()))?;
        let plan = m.band_plan(&tols).map_err(err)?;
        let (mut t, mut worst, mut rss, mut leading) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        loop {
            let b = plan.bands(sim.state()).map_err(err)?;
            t.push(sim.time());
            worst.extend(b.worst);
            rss.extend(b.rss);
            leading.extend(b.leading.iter().map(|k| k.map_or(-1, |k| k as i64)));
            if !sim.advance().map_err(|e| to_py(&e.into()))? {
                break;
            }
        }
        Ok((t, worst, rss, leading))
    })?;
    let rows = t.len();
    let d = PyDict::new(py);
    d.set_item(
        "joints",
        m.system()
            .joints
            .iter()
            .map(|j| j.name.clone())
            .collect::<Vec<_>>(),
    )?;
    d.set_item(
        "dimensions",
        tols.iter()
            .map(|t| m.dimension_name(t.dimension))
            .collect::<Vec<_>>(),
    )?;
    d.set_item("t", Array1::from_vec(t).into_pyarray(py))?;
    let shaped =
        |v: Vec<f64>| Array2::from_shape_vec((rows, n), v).map_err(|e| PyValueError::new_err(e.to_string()));
    d.set_item("worst", shaped(worst)?.into_pyarray(py))?;
    d.set_item("rss", shaped(rss)?.into_pyarray(py))?;
    let lead =
        Array2::from_shape_vec((rows, n), leading).map_err(|e| PyValueError::new_err(e.to_string()))?;
    d.set_item("leading", lead.into_pyarray(py))?;
    Ok(d)
}
