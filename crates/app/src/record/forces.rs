//! The forces a recording carries (`nbar simulate --forces`): the plan of the force equations,
//! solved at each step into a buffer kept for the run, each step's power balance checked, and
//! written as CSV columns or a JSON object.

use nbar_solver::forces::{ForceError, ForcePlan, Forces};
use nbar_solver::{LoopSystem, Mechanism, State};

use super::number::push_number;

/// The relative tolerance of the power balance every recorded step passes.
pub use nbar_solver::forces::POWER_TOLERANCE;

/// The forces of one run.
#[derive(Debug, Clone)]
pub struct ForceColumns {
    plan: ForcePlan,
    system: LoopSystem,
    dynamics: Option<nbar_solver::forces::Dynamics>,
    names: Vec<String>,
    forces: Forces,
    /// Whether the last update solved (false at a singular pose: the fields are left empty).
    solved: bool,
}

impl ForceColumns {
    /// The force columns of `m` (its file's `dynamics`; kinetostatic unless `statics`).
    ///
    /// # Errors
    /// When the force equations cannot be planned (see [`ForcePlan::new`]).
    pub fn new(m: &Mechanism, statics: bool) -> Result<ForceColumns, ForceError> {
        let plan = m.force_plan(!statics)?;
        let sys = m.system();
        let names = plan.names(sys, m.dynamics());
        Ok(ForceColumns {
            plan,
            system: sys.clone(),
            dynamics: m.dynamics().cloned(),
            names,
            forces: Forces::default(),
            solved: false,
        })
    }

    /// A JSON Schema of the `forces` object [`ForceColumns::push_json`] writes: a number per name
    /// (`null` for a mechanical advantage where the effort is zero), or `null` at a singular pose.
    pub fn schema(&self) -> serde_json::Value {
        let props: serde_json::Map<String, serde_json::Value> = (self.names.iter())
            .map(|n| (n.clone(), serde_json::json!({"type": ["number", "null"]})))
            .collect();
        serde_json::json!({
            "type": ["object", "null"],
            "properties": props,
            "required": self.names,
            "additionalProperties": false,
        })
    }

    /// Each pin's (position, force) at the last update (see [`crate::render::forces::pins_of`]);
    /// none at a singular pose.
    pub fn pin_forces(&self, state: &State) -> Vec<(glam::DVec2, glam::DVec2)> {
        if !self.solved {
            return Vec::new();
        }
        crate::render::forces::pins_of(&self.system, &self.forces, state)
    }

    /// The CSV header fields.
    pub fn csv_header(&self) -> &[String] {
        &self.names
    }

    /// Solves the forces at `state` (at `time`) and checks the power balance.
    ///
    /// # Errors
    /// When the step's forces fail the power balance: an error, not an output.
    pub fn update(&mut self, state: &State, time: f64) -> std::io::Result<()> {
        match (self.plan).solve_checked(&self.system, state, time, &mut self.forces) {
            Ok(()) => self.solved = true,
            // A singular pose (a dead centre) has no forces: its fields are left empty.
            Err(ForceError::Singular(_)) => self.solved = false,
            Err(e) => return Err(std::io::Error::other(e)),
        }
        Ok(())
    }

    /// The values of the last update, in the order of the header (none at a singular pose).
    fn values(&self) -> Option<Vec<f64>> {
        let mut v = Vec::with_capacity(self.names.len());
        self.values_into(&mut v).then_some(v)
    }

    /// Writes the values of the last update into `out` (its buffer reused), in the order of the
    /// header; false, and `out` empty, at a singular pose. A value that has none (a mechanical
    /// advantage where the effort is zero) is not finite.
    pub fn values_into(&self, out: &mut Vec<f64>) -> bool {
        out.clear();
        if self.solved {
            self.forces.values(self.dynamics.as_ref(), out);
        }
        self.solved
    }

    /// Appends the CSV fields of the last update (empty at a singular pose, where the force
    /// equations have no solution: a dead centre, or redundant joints).
    pub fn push_csv(&self, line: &mut String) {
        match self.values() {
            Some(v) => {
                for x in v {
                    line.push(',');
                    if x.is_finite() {
                        push_number(line, x);
                    }
                }
            }
            None => (0..self.names.len()).for_each(|_| line.push(',')),
        }
    }

    /// Solves the forces at `state` (at `time`, checked as [`ForceColumns::update`] does) and writes
    /// them into the step's JSON object that ends `buf`, as its `"forces"` member.
    ///
    /// # Errors
    /// As [`ForceColumns::update`].
    pub fn update_into_object(&mut self, buf: &mut String, state: &State, time: f64) -> std::io::Result<()> {
        self.update(state, time)?;
        if buf.ends_with('}') {
            buf.pop();
            self.push_json(buf);
            buf.push('}');
        }
        Ok(())
    }

    /// Appends `,"forces":{name: value, …}` (or `,"forces":null` at a singular pose).
    pub fn push_json(&self, buf: &mut String) {
        let Some(v) = self.values() else {
            buf.push_str(",\"forces\":null");
            return;
        };
        buf.push_str(",\"forces\":{");
        for (i, (n, x)) in self.names.iter().zip(v).enumerate() {
            if i > 0 {
                buf.push(',');
            }
            buf.push_str(&serde_json::to_string(n).unwrap_or_default());
            buf.push(':');
            if x.is_finite() {
                push_number(buf, x);
            } else {
                buf.push_str("null");
            }
        }
        buf.push('}');
    }
}
