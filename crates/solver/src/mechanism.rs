//! A mechanism ready to solve: its loop system and its solve plan, built once, with the file it came
//! from and conversion between the two file forms.

use std::collections::BTreeMap;

use crate::compile::Target;
use crate::error::{Error, ModelError, PlanError, SolveError};
use crate::format::GROUND;
use crate::format::LoopFile;
use crate::format::MechanismFile;
use crate::format::{AngleOf, DriverSpec, Dynamics, Sketch, SketchJoint, SketchLink, SketchSlider};
use crate::plan::{Branching, Configuration, DriverValue, SolvePlan, State};
use crate::system::{Driver, DriverTarget, EndPath, JointId, LoopSystem, Role};

/// A mechanism: loop system plus solve plan.
#[derive(Debug, Clone)]
pub struct Mechanism {
    /// The loops, vectors, variables, drivers and joints.
    pub(crate) system: LoopSystem,
    /// The plan built from them.
    pub(crate) plan: SolvePlan,
    /// The sketch it was built from (with default drivers applied), if any.
    pub(crate) sketch: Option<Sketch>,
    /// The file's masses, gravity, loads, springs and dampers, for the forces.
    pub(crate) dynamics: Option<Dynamics>,
}

impl Driver {
    /// The driver at time t: θ = θ₀ + ωt + ½αt², θ̇ = ω + αt, θ̈ = α (likewise for a length).
    pub fn at(&self, t: f64) -> DriverValue {
        DriverValue {
            value: self.value + self.rate * t + 0.5 * self.accel * t * t,
            rate: self.rate + self.accel * t,
            accel: self.accel,
        }
    }

    /// Whether its value is an angle (an angle, or a circle's parameter; else a length).
    pub fn is_angle(&self) -> bool {
        matches!(self.target, DriverTarget::Angle(_)) || self.path.as_ref().is_some_and(EndPath::is_angle)
    }

    /// The time of one turn, 2π/|ω|, for an angle driver that turns; `None` for a length driver or
    /// one at rest.
    pub fn turn_time(&self) -> Option<f64> {
        (self.is_angle() && self.rate != 0.0).then(|| std::f64::consts::TAU / self.rate.abs())
    }
}

/// The time step of the default run when the first driver is not a turning angle (s).
pub const DEFAULT_DT: f64 = 0.01;

impl Mechanism {
    /// Its loop system: the loops, vectors, variables, drivers and joints.
    pub fn system(&self) -> &LoopSystem {
        &self.system
    }

    /// Its solve plan, built once from the system.
    pub fn plan(&self) -> &SolvePlan {
        &self.plan
    }

    /// The sketch it was built from (with the default drivers applied); `None` for a loop-form file.
    pub fn sketch(&self) -> Option<&Sketch> {
        self.sketch.as_ref()
    }

    /// The file's masses, gravity, loads, springs and dampers, for the forces; `None` when it has
    /// none.
    pub fn dynamics(&self) -> Option<&Dynamics> {
        self.dynamics.as_ref()
    }

    /// Whether its first driver drives an angle (the sweep and the plots' axis are then in degrees).
    pub fn first_driver_is_angle(&self) -> bool {
        self.system.drivers.first().is_some_and(Driver::is_angle)
    }

    /// The default time step: a 360th of a turn of the first driver, or [`DEFAULT_DT`] when it is not
    /// a turning angle. (Infinite for a driver turning at a subnormal rate: callers refuse that.)
    pub fn turn_dt(&self) -> f64 {
        self.system
            .drivers
            .first()
            .and_then(Driver::turn_time)
            .map_or(DEFAULT_DT, |t| t / 360.0)
    }

    /// The steps of one turn of the first driver at time step `dt` (at least 1), or 360 when it is
    /// not a turning angle.
    pub fn turn_steps(&self, dt: f64) -> usize {
        self.system
            .drivers
            .first()
            .and_then(Driver::turn_time)
            .map_or(360, |t| ((t / dt).round() as usize).max(1))
    }

    /// Reads a mechanism file (either form) and builds its plan.
    ///
    /// # Errors
    /// When the text is not a mechanism file, or it does not make a mechanism (see [`Mechanism::from_file`]).
    pub fn from_json(text: &str) -> Result<Mechanism, Error> {
        Mechanism::from_file(&MechanismFile::from_json(text)?)
    }

    /// Reads a mechanism file from raw bytes (checked to be UTF-8).
    ///
    /// # Errors
    /// When the bytes are not UTF-8 text, or as [`Mechanism::from_json`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Mechanism, Error> {
        Mechanism::from_file(&MechanismFile::from_bytes(bytes)?)
    }

    /// Builds a mechanism from a parsed file.
    ///
    /// # Errors
    /// When the file does not compile into a loop system, or its loops cannot be solved in sequence.
    pub fn from_file(file: &MechanismFile) -> Result<Mechanism, Error> {
        match file {
            MechanismFile::Sketch(s) => Mechanism::from_sketch(s),
            MechanismFile::Loops(l) => Mechanism::from_loop_file(l),
        }
    }

    /// Builds a mechanism from a sketch.
    ///
    /// # Errors
    /// When the sketch does not compile (ids, values, links) or its loops cannot be solved in sequence.
    pub fn from_sketch(sketch: &Sketch) -> Result<Mechanism, Error> {
        let (sketch, system) = sketch.defaulted()?;
        let plan = SolvePlan::new(&system)?;
        Ok(Mechanism {
            system,
            plan,
            dynamics: sketch.dynamics.clone(),
            sketch: Some(sketch),
        })
    }

    /// The mechanism of `sketch`, an edit of the sketch this one was built from: when only numbers
    /// changed (joints moved, lengths, driver laws; [`LoopSystem::same_structure`]), this plan is
    /// refitted to the new geometry ([`SolvePlan::refit`]) instead of planned again. Returns the
    /// mechanism and whether the plan was kept. The result is the one [`Mechanism::from_sketch`]
    /// gives (tested on every example moved at random).
    ///
    /// # Errors
    /// As [`Mechanism::from_sketch`].
    pub fn rebuilt(&self, sketch: &Sketch) -> Result<(Mechanism, bool), Error> {
        let (sketch, system) = sketch.defaulted()?;
        if self.system.same_structure(&system)
            && let Some(plan) = self.plan.refit(&system)?
        {
            let m = Mechanism {
                system,
                plan,
                dynamics: sketch.dynamics.clone(),
                sketch: Some(sketch),
            };
            return Ok((m, true));
        }
        let plan = SolvePlan::new(&system)?;
        let m = Mechanism {
            system,
            plan,
            dynamics: sketch.dynamics.clone(),
            sketch: Some(sketch),
        };
        Ok((m, false))
    }

    /// Builds a mechanism from a loop-form file.
    ///
    /// # Errors
    /// When the file does not compile, or its loops cannot be solved in sequence (see [`SolvePlan::new`]).
    pub fn from_loop_file(file: &LoopFile) -> Result<Mechanism, Error> {
        let system = file.compile()?;
        let plan = SolvePlan::new(&system)?;
        Ok(Mechanism {
            system,
            plan,
            sketch: None,
            dynamics: file.dynamics.clone(),
        })
    }

    /// The default mechanism, the crank-rocker four-bar.
    pub fn default_four_bar() -> Mechanism {
        // The built-in sketch is valid; a failure here is a bug caught by the tests.
        Mechanism::from_sketch(&Sketch::default_four_bar())
            .unwrap_or_else(|e| unreachable!("default four-bar: {e}"))
    }

    /// The plan of its force equations, from the file's `dynamics` (none: every link massless,
    /// nothing loaded), kinetostatic when `inertial` (else static), its sparse elimination's order
    /// taken at the sketched pose (see [`crate::forces::ForcePlan::prepare`]), so that every plan of
    /// the mechanism solves a state to the same digits.
    ///
    /// # Errors
    /// See [`crate::forces::ForcePlan::new`].
    pub fn force_plan(&self, inertial: bool) -> Result<crate::forces::ForcePlan, crate::forces::ForceError> {
        let none = crate::forces::Dynamics::default();
        let plan =
            crate::forces::ForcePlan::new(&self.system, self.dynamics.as_ref().unwrap_or(&none), inertial)?;
        if let Ok(state) = self.initial_state() {
            // Singular at the sketched pose (a dead centre): the first step solved finds the order.
            plan.prepare(&self.system, &state).ok();
        }
        Ok(plan)
    }

    /// The drivers' values at t = 0.
    pub fn initial_input(&self) -> Vec<DriverValue> {
        self.input_at(0.0)
    }

    /// The drivers' values at time t.
    pub fn input_at(&self, t: f64) -> Vec<DriverValue> {
        self.system.drivers.iter().map(|d| d.at(t)).collect()
    }

    /// Solves at the initial input, taking at each two-root loop the root nearest the sketch.
    ///
    /// # Errors
    /// When the mechanism does not assemble at its initial input.
    pub fn initial_state(&self) -> Result<State, SolveError> {
        let mut state = self.plan.seed_state(&self.system);
        self.plan
            .solve(&self.initial_input(), Branching::Nearest, &mut state)?;
        Ok(state)
    }

    /// Solves at `input` in the given configuration.
    ///
    /// # Errors
    /// When the configuration does not assemble at this input, or names roots the plan does not have.
    pub fn solve_configuration(
        &self,
        input: &[DriverValue],
        configuration: &Configuration,
    ) -> Result<State, SolveError> {
        let mut state = self.plan.seed_state(&self.system);
        state.configuration = configuration.clone();
        self.plan.solve(input, Branching::Keep, &mut state)?;
        Ok(state)
    }

    /// The configurations that assemble at `input`.
    ///
    /// # Errors
    /// When the plan cannot list its configurations (too many two-root steps to enumerate).
    pub fn configurations(&self, input: &[DriverValue]) -> Result<Vec<Configuration>, PlanError> {
        self.plan.configurations(&self.system, input)
    }

    /// Every assembly of the mechanism at `input`, fully solved (positions, velocities and
    /// accelerations), the distinct poses only (joints apart by more than 1e-9 of the size): first
    /// each configuration of the two-root loops as solved from the sketch, then, for a mechanism with
    /// blocks (whose other solutions no configuration names), the further poses Newton–Raphson
    /// reaches from `tries` seeds spread over the blocks' unknowns ([`SolvePlan::assemblies`]). A
    /// run starts in any of them through [`SimulationOptions::start`](crate::SimulationOptions).
    ///
    /// # Errors
    /// When the plan cannot list its configurations (too many two-root steps to enumerate).
    pub fn assemblies_at(&self, input: &[DriverValue], tries: usize) -> Result<Vec<State>, PlanError> {
        let tol = 1e-9 * self.system.size();
        let same = |a: &State, b: &State| {
            a.joints
                .iter()
                .zip(&b.joints)
                .all(|(p, q)| (p.p - q.p).length() <= tol)
        };
        let mut found: Vec<State> = Vec::new();
        let mut add = |s: State| {
            if !found.iter().any(|f| same(f, &s)) {
                found.push(s);
            }
        };
        for c in self.configurations(input)? {
            if let Ok(s) = self.solve_configuration(input, &c) {
                add(s);
            }
        }
        if self.plan.blocks() > 0 {
            for mut s in self.plan.assemblies(&self.system, input, tries) {
                if self.plan.solve(input, Branching::Keep, &mut s).is_ok() {
                    add(s);
                }
            }
        }
        Ok(found)
    }

    /// The first `limit` configurations at `input`, and the number of two-root loops (see
    /// [`SolvePlan::first_configurations`]).
    pub fn first_configurations(&self, input: &[DriverValue], limit: usize) -> (Vec<Configuration>, usize) {
        self.plan.first_configurations(&self.system, input, limit)
    }

    /// The mechanism in loop form.
    pub fn to_loop_file(&self) -> LoopFile {
        let mut file = self.system.to_loop_file();
        file.dynamics = self.dynamics.clone();
        if let Some(s) = &self.sketch {
            file.description = s.description.clone();
        }
        file
    }

    /// The mechanism as a sketch: the original one, or, for a loop-form file, one rebuilt from the
    /// vectors' joints and roles with the joints where the initial solve puts them.
    ///
    /// # Errors
    /// When the mechanism was not built from a sketch and its loops do not map to joints and links.
    pub fn to_sketch(&self) -> Result<Sketch, Error> {
        if let Some(s) = &self.sketch {
            return Ok(s.clone());
        }
        let sys = &self.system;
        if let Some(v) = sys.vectors.iter().find(|v| v.from.is_none() || v.to.is_none()) {
            return Err(ModelError::NotSketchable(format!(
                "vector `{}` names no `from` and `to` joints",
                v.name
            ))
            .into());
        }
        let state = self.initial_state()?;
        let joints = sys
            .joints
            .iter()
            .zip(&state.joints)
            .map(|(j, s)| SketchJoint {
                id: j.name.clone(),
                x: s.p.x,
                y: s.p.y,
                ground: j.ground,
            })
            .collect();
        let (links, sliders, ends) = sketch_parts(sys, &state);
        let drivers = sys.drivers.iter().map(|d| driver_spec(sys, &state, d)).collect();
        Ok(Sketch {
            form: Some("sketch".into()),
            name: sys.name.clone(),
            description: None,
            joints,
            links,
            sliders,
            points: Vec::new(),
            ends,
            dynamics: self.dynamics.clone(),
            tolerances: self.sketch.as_ref().and_then(|s| s.tolerances.clone()),
            shapes: self.sketch.as_ref().and_then(|s| s.shapes.clone()),
            drivers,
        })
    }
}

/// A loop system's links (each with its joints in the order its vectors reach them, in the order of
/// their first vectors), sliders and free ends, as a sketch lists them, at `state`.
fn sketch_parts(
    sys: &LoopSystem,
    state: &State,
) -> (Vec<SketchLink>, Vec<SketchSlider>, Vec<crate::format::SketchEnd>) {
    let name = |j: Option<JointId>| j.map(|j| sys.joints[j].name.clone()).unwrap_or_default();
    let mut links: BTreeMap<String, (usize, Vec<String>, bool)> = BTreeMap::new();
    let mut sliders = Vec::new();
    let mut ends = Vec::new();
    for (k, v) in sys.vectors.iter().enumerate() {
        match &v.role {
            Role::Ground => {}
            Role::Link { link } | Role::Extensible { link } => {
                let entry = links.entry(link.clone()).or_insert((
                    k,
                    Vec::new(),
                    matches!(v.role, Role::Extensible { .. }),
                ));
                for j in [name(v.from), name(v.to)] {
                    if !entry.1.contains(&j) {
                        entry.1.push(j);
                    }
                }
            }
            Role::Virtual { end } => ends.push(crate::format::SketchEnd {
                joint: end.clone(),
                from: v.from.map(|b| crate::format::LinePoint::Joint(name(Some(b)))),
            }),
            Role::Slider { slider, on } => sliders.push(SketchSlider {
                id: slider.clone(),
                joint: name(v.to),
                on: on.clone().unwrap_or_else(|| GROUND.into()),
                through: crate::format::LinePoint::Joint(name(v.from)),
                toward: None,
                angle_deg: Some(state.vectors[k].theta.to_degrees()),
                block: sys.block_of_slider(k),
            }),
        }
    }
    let mut links: Vec<(usize, SketchLink)> = links
        .into_iter()
        .map(|(id, (first, joints, extensible))| {
            (
                first,
                SketchLink {
                    id,
                    joints,
                    ground: false,
                    extensible,
                },
            )
        })
        .collect();
    links.sort_by_key(|(first, _)| *first);
    (links.into_iter().map(|(_, l)| l).collect(), sliders, ends)
}

/// The sketch's driver spec of a system's driver: its law, and the link (about and toward its
/// vector's joints), slider or end it drives; a path's points measured from the base at `state`.
fn driver_spec(sys: &LoopSystem, state: &State, d: &Driver) -> DriverSpec {
    let name = |j: Option<JointId>| j.map(|j| sys.joints[j].name.clone()).unwrap_or_default();
    let var = match d.target {
        DriverTarget::Angle(a) => &sys.angles[a],
        DriverTarget::Length(l) | DriverTarget::Path { length: l, .. } => &sys.lengths[l],
    };
    let root = &sys.vectors[var.root];
    let base = root.from.map_or(glam::DVec2::ZERO, |b| state.joints[b].p);
    let of = match &root.role {
        Role::Slider { slider, .. } => Target::Slider(slider.clone()),
        Role::Link { link } | Role::Extensible { link } => Target::Link(link.clone()),
        Role::Virtual { end } => Target::End(end.clone()),
        Role::Ground => Target::Link(String::new()),
    };
    let mut spec = DriverSpec::of_driver(d, base, false, of);
    if let DriverSpec::Angle {
        of: AngleOf::Link { about, toward, .. },
        ..
    } = &mut spec
    {
        (*about, *toward) = (Some(name(root.from)), Some(name(root.to)));
    }
    spec
}

impl Mechanism {
    /// Its sketch redrawn at `state`: every joint and point where the state has it, the drivers'
    /// initial values taken from that pose, and the first driver turning (or sliding) in
    /// `direction` (±1) at its rate. The same mechanism drawn at another pose, so that a run of
    /// it starts there: how a synthesised design is written at its first target. `None` for a
    /// mechanism given in loop form.
    pub fn sketch_at(&self, state: &State, direction: f64) -> Option<Sketch> {
        let mut sketch = self.sketch.clone()?;
        let at = |id: &str| self.system.joint_index(id).map(|j| state.joints[j].p);
        for j in &mut sketch.joints {
            if let Some(p) = at(&j.id) {
                (j.x, j.y) = (p.x, p.y);
            }
        }
        for p in &mut sketch.points {
            if let Some(q) = at(&p.id) {
                (p.x, p.y) = (q.x, q.y);
            }
        }
        for (k, d) in sketch.drivers.iter_mut().enumerate() {
            let law = d.law_mut();
            law.initial = None;
            if k == 0 {
                let rate = self.system.drivers.first().map_or(1.0, |d| d.rate.abs());
                let rate = if rate > 0.0 { rate } else { 1.0 };
                law.rate = Some(direction.signum() * rate);
            }
        }
        Some(sketch)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// One turn of the first driver: a 360th of 2π/|ω| a step and 360 steps; a length driver or one
    /// at rest steps [`DEFAULT_DT`] 360 times; a subnormal ω gives an infinite step, which the
    /// callers refuse.
    #[test]
    fn one_turn_of_the_first_driver() {
        let mut m = Mechanism::default_four_bar();
        assert!(m.first_driver_is_angle());
        for omega in [1.0, -2.0, 1e-3, 250.0] {
            m.system.drivers[0].rate = omega;
            let dt = m.turn_dt();
            assert!(
                (dt - std::f64::consts::TAU / 360.0 / omega.abs()).abs() <= 1e-15 * dt,
                "{omega}"
            );
            assert_eq!(m.turn_steps(dt), 360, "{omega}");
            assert_eq!(m.turn_steps(dt / 2.0), 720, "{omega}");
            assert_eq!(m.turn_steps(1e9), 1, "{omega}");
        }
        m.system.drivers[0].rate = 0.0;
        assert_eq!((m.turn_dt(), m.turn_steps(0.5)), (DEFAULT_DT, 360));
        m.system.drivers[0].rate = 5e-324;
        assert!(m.turn_dt().is_infinite());
        m.system.drivers[0].rate = 1.0;
        m.system.drivers[0].target = DriverTarget::Length(crate::system::LengthVar(0));
        assert!(!m.first_driver_is_angle());
        assert_eq!(m.system.drivers[0].turn_time(), None);
        assert_eq!((m.turn_dt(), m.turn_steps(0.5)), (DEFAULT_DT, 360));
        m.system.drivers.clear();
        assert!(!m.first_driver_is_angle());
        assert_eq!(m.turn_dt(), DEFAULT_DT);
    }
}
