//! The plotted series: what a series shows (a vector's θ, ω, α, r, v, a; a joint's x, y; a
//! driver's effort, a pin's force, a spring's tension, the mechanical advantage, the power in and
//! the kinetic energy), the horizontal axis, the values of a run, and their CSV. No egui: the plot
//! panel draws them.

use nbar_solver::Mechanism;

use super::force_run::ForceRun;
use super::run::Run;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Value {
    /// A vector's θ (degrees).
    Theta(usize),
    /// A vector's ω.
    Omega(usize),
    /// A vector's α.
    Alpha(usize),
    /// A vector's r.
    R(usize),
    /// A vector's ṙ.
    V(usize),
    /// A vector's r̈.
    A(usize),
    /// A joint's x.
    X(usize),
    /// A joint's y.
    Y(usize),
    /// The transmission angle μ of a four-bar loop (degrees): the angle between its coupler and
    /// output vectors, folded into [0°, 180°].
    Transmission {
        /// The coupler's vector.
        coupler: usize,
        /// The output link's vector.
        output: usize,
    },
    /// The ideal mechanical advantage of a four-bar loop, T_out/T_in = ω_in/ω_out (power balance
    /// without losses; the same ratio as the instant centres' I₁₄I₂₄/I₁₂I₂₄, which the solver's tests
    /// check): none where the output stands still (a toggle, where it is unbounded).
    Advantage {
        /// The input link's vector.
        input: usize,
        /// The output link's vector.
        output: usize,
    },
    /// A driver's effort (torque or force), from the forces.
    Effort(usize),
    /// The magnitude of a reaction (a pin's force on one body at it), by its index in the force
    /// plan's order.
    Reaction(usize),
    /// A spring's tension.
    Tension(usize),
    /// The output load over the first driver's effort (the file's `dynamics.output`).
    LoadAdvantage,
    /// The drivers' power.
    Power,
    /// The kinetic energy.
    Energy,
}

impl Value {
    /// Whether the value names a vector or joint of `m`.
    pub fn fits(self, m: &Mechanism) -> bool {
        match self {
            Value::Theta(k) | Value::Omega(k) | Value::Alpha(k) | Value::R(k) | Value::V(k) | Value::A(k) => {
                k < m.system().vectors.len()
            }
            Value::X(k) | Value::Y(k) => k < m.system().joints.len(),
            Value::Transmission {
                coupler: a,
                output: b,
            }
            | Value::Advantage { input: a, output: b } => a.max(b) < m.system().vectors.len(),
            Value::Effort(d) => d < m.system().drivers.len() && m.dynamics().is_some(),
            Value::Tension(k) => m.dynamics().is_some_and(|d| k < d.springs.len()),
            Value::Reaction(_) | Value::LoadAdvantage | Value::Power | Value::Energy => {
                m.dynamics().is_some()
            }
        }
    }

    /// Whether it is read from the forces.
    pub fn is_force(self) -> bool {
        matches!(
            self,
            Value::Effort(_)
                | Value::Reaction(_)
                | Value::Tension(_)
                | Value::LoadAdvantage
                | Value::Power
                | Value::Energy
        )
    }

    /// Its value at step `k` of `run` (the force values from `forces`, the run's forces); NaN where
    /// it is undefined (no forces at a dead centre, an advantage at a toggle).
    pub fn at(self, run: &Run, forces: Option<&ForceRun>, k: usize) -> f64 {
        if !self.is_force() {
            return run.states.get(k).map_or(f64::NAN, |s| self.of(s));
        }
        let Some(f) = forces.and_then(|f| f.at(k)) else {
            return f64::NAN;
        };
        let get = |v: &[f64], i: usize| v.get(i).copied().unwrap_or(f64::NAN);
        match self {
            Value::Effort(d) => get(&f.efforts, d),
            Value::Reaction(r) => f.reactions.get(r).map_or(f64::NAN, |v| v.length()),
            Value::Tension(s) => get(&f.springs, s),
            Value::LoadAdvantage => f.mechanical_advantage.unwrap_or(f64::NAN),
            Value::Power => f.input_power,
            Value::Energy => f.kinetic_energy,
            _ => f64::NAN,
        }
    }

    /// Its value in state `s`.
    pub fn of(self, s: &nbar_solver::State) -> f64 {
        let vec = |k: usize| s.vectors.get(k).copied().unwrap_or_default();
        let joint = |k: usize| s.joints.get(k).copied().unwrap_or_default();
        match self {
            Value::Theta(k) => vec(k).theta.to_degrees(),
            Value::Omega(k) => vec(k).omega,
            Value::Alpha(k) => vec(k).alpha,
            Value::R(k) => vec(k).r,
            Value::V(k) => vec(k).v,
            Value::A(k) => vec(k).a,
            Value::X(k) => joint(k).p.x,
            Value::Y(k) => joint(k).p.y,
            Value::Transmission { coupler, output } => {
                let d = vec(coupler).theta - vec(output).theta;
                d.sin().atan2(d.cos()).abs().to_degrees()
            }
            Value::Advantage { input, output } => {
                let (wi, wo) = (vec(input).omega, vec(output).omega);
                if wo.abs() > 1e-9 * wi.abs() {
                    wi / wo
                } else {
                    f64::NAN
                }
            }
            // Read from the forces, not the state (see `Value::at`).
            _ => f64::NAN,
        }
    }

    /// Its unit, which names the subplot it is drawn in: series of one unit share a y axis.
    pub fn unit(self) -> &'static str {
        match self {
            Value::Theta(_) | Value::Transmission { .. } => "angle (°)",
            Value::Advantage { .. } | Value::LoadAdvantage => "ratio",
            Value::Effort(_) | Value::Reaction(_) | Value::Tension(_) => "force, torque",
            Value::Power => "power",
            Value::Energy => "energy",
            Value::Omega(_) => "rad/s",
            Value::Alpha(_) => "rad/s²",
            Value::R(_) | Value::X(_) | Value::Y(_) => "length",
            Value::V(_) => "length/s",
            Value::A(_) => "length/s²",
        }
    }

    /// "θ(r3) (°)"; a reaction named from `forces` (its joint and body).
    pub fn label(self, m: &Mechanism, forces: Option<&ForceRun>) -> String {
        let v = |k: usize| m.system().vectors.get(k).map_or("?".into(), |v| v.name.clone());
        let j = |k: usize| m.system().joints.get(k).map_or("?".into(), |v| v.name.clone());
        match self {
            Value::Theta(k) => format!("θ({}) (°)", v(k)),
            Value::Omega(k) => format!("ω({}) (rad/s)", v(k)),
            Value::Alpha(k) => format!("α({}) (rad/s²)", v(k)),
            Value::R(k) => format!("r({})", v(k)),
            Value::V(k) => format!("v({})", v(k)),
            Value::A(k) => format!("a({})", v(k)),
            Value::X(k) => format!("x({})", j(k)),
            Value::Y(k) => format!("y({})", j(k)),
            Value::Transmission { coupler, output } => format!("μ({}, {}) (°)", v(coupler), v(output)),
            Value::Advantage { input, output } => format!("MA = ω({})/ω({})", v(input), v(output)),
            Value::Effort(d) => {
                let driver = m.system().drivers.get(d);
                let what = if driver.is_some_and(|d| d.is_angle()) {
                    "torque"
                } else {
                    "force"
                };
                format!("{what}({})", driver.map_or("?", |d| d.name.as_str()))
            }
            Value::Reaction(r) => match forces.and_then(|f| f.reactions.get(r)) {
                Some((j, b)) => format!("|F| pin {j} on {b}"),
                None => "|F| pin ?".into(),
            },
            Value::Tension(s) => {
                let spring = m.dynamics().and_then(|d| d.springs.get(s));
                format!("tension({})", spring.map_or("?", |s| s.id.as_str()))
            }
            Value::LoadAdvantage => "MA = load/effort".into(),
            Value::Power => "power in".into(),
            Value::Energy => "kinetic energy".into(),
        }
    }
}

/// `series` grouped by unit, in the order each unit first appears: one subplot each.
pub fn by_unit(series: &[Value]) -> Vec<(&'static str, Vec<Value>)> {
    let mut groups: Vec<(&'static str, Vec<Value>)> = Vec::new();
    for &s in series {
        match groups.iter_mut().find(|(u, _)| *u == s.unit()) {
            Some((_, g)) => g.push(s),
            None => groups.push((s.unit(), vec![s])),
        }
    }
    groups
}

/// The plot's horizontal axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Axis {
    /// Time (s).
    #[default]
    Time,
    /// The first driver's value (degrees for an angle).
    Driver,
    /// The step number.
    Step,
}

/// The plotted series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Plots {
    /// The series.
    pub series: Vec<Value>,
    /// The horizontal axis.
    pub axis: Axis,
    /// The bottom panel shows the plot (else the loop table).
    pub show_plot: bool,
    /// The sketch name the series were chosen for.
    pub for_sketch: Option<String>,
}

/// The series a new mechanism starts with: the angles of its first two unknown-angle vectors (for a
/// four-bar θ of the coupler and the rocker, as in the paper's Fig. 6).
pub fn default_series(m: &Mechanism) -> Vec<Value> {
    use nbar_solver::{system::Angle, system::VarKind};
    m.system()
        .vectors
        .iter()
        .enumerate()
        .filter(|(_, v)| match v.theta {
            Angle::Var { var, offset } => {
                offset == 0.0
                    && m.system()
                        .angles
                        .get(var.0)
                        .is_some_and(|a| a.kind == VarKind::Unknown)
            }
            Angle::Fixed(_) => false,
        })
        .take(2)
        .map(|(k, _)| Value::Theta(k))
        .collect()
}

impl Plots {
    /// The x values of the run.
    pub fn xs(&self, m: &Mechanism, run: &Run) -> Vec<f64> {
        let angle = m.first_driver_is_angle();
        (0..run.states.len())
            .map(|k| match self.axis {
                Axis::Time => run.times[k],
                Axis::Step => k as f64,
                Axis::Driver if angle => run.input(k).to_degrees(),
                Axis::Driver => run.input(k),
            })
            .collect()
    }

    /// The plotted data as CSV: a header of the axis and series labels, one row per step, numbers
    /// that read back to the same doubles (`forces`: the run's forces, for the force series).
    pub fn csv(&self, m: &Mechanism, run: &Run, forces: Option<&ForceRun>) -> String {
        let axis = match self.axis {
            Axis::Time => "t (s)",
            Axis::Step => "step",
            Axis::Driver => "driver",
        };
        let mut out = crate::record::csv_field(axis);
        for s in &self.series {
            out.push(',');
            out.push_str(&crate::record::csv_field(&s.label(m, forces)));
        }
        out.push('\n');
        for (k, x) in self.xs(m, run).into_iter().enumerate() {
            crate::record::push_number(&mut out, x);
            for s in &self.series {
                out.push(',');
                // An empty field where the value is undefined (an advantage at a toggle).
                let value = s.at(run, forces, k);
                if value.is_finite() {
                    crate::record::push_number(&mut out, value);
                }
            }
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use nbar_solver::{DriverSpec, Sketch, format::AngleOf};

    /// Series of one unit share a subplot; the subplots come in the order their units first appear.
    #[test]
    fn series_are_grouped_by_unit() {
        let series = [
            Value::Theta(1),
            Value::Omega(1),
            Value::X(0),
            Value::Theta(2),
            Value::R(3),
            Value::Omega(2),
        ];
        let groups = by_unit(&series);
        let units: Vec<&str> = groups.iter().map(|(u, _)| *u).collect();
        assert_eq!(units, ["angle (°)", "rad/s", "length"]);
        assert_eq!(groups[0].1, [Value::Theta(1), Value::Theta(2)]);
        assert_eq!(groups[1].1, [Value::Omega(1), Value::Omega(2)]);
        assert_eq!(
            groups[2].1,
            [Value::X(0), Value::R(3)],
            "positions and lengths on one axis"
        );
        assert!(by_unit(&[]).is_empty());
    }

    /// The plot export: a header of the axis and the series' labels, quoted where a field needs it
    /// (a link named with a comma or a quote), and one row per step whose numbers read back exactly.
    #[test]
    fn the_plot_csv_quotes_fields_that_need_it_and_reads_back() {
        let mut sketch = Sketch::default_four_bar();
        let old = sketch.links[1].id.clone();
        let new = "coupler, \"long\"".to_string();
        sketch.links[1].id = new.clone();
        for d in &mut sketch.drivers {
            if let DriverSpec::Angle {
                of: AngleOf::Link { link, .. },
                ..
            } = d
                && *link == old
            {
                *link = new.clone();
            }
        }
        let m = Mechanism::from_sketch(&sketch).unwrap();
        let run = Run::compute(&m, &super::super::run::RunSettings::default(), 0.0, None).unwrap();
        let plots = Plots {
            series: default_series(&m),
            ..Plots::default()
        };
        let csv = plots.csv(&m, &run, None);
        let mut lines = csv.lines();
        let header = lines.next().unwrap();
        assert!(header.starts_with("t (s),"), "{header}");
        assert!(header.contains("\"θ(coupler, \"\"long\"\") (°)\""), "{header}");
        let rows: Vec<&str> = lines.collect();
        assert_eq!(rows.len(), run.states.len());
        let first: Vec<f64> = rows[1].split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(first.len(), plots.series.len() + 1);
        assert_eq!(first[0], run.times[1]);
        assert_eq!(first[1], plots.series[0].of(&run.states[1]));
    }
}
