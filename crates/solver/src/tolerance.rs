//! Tolerance bands: how far each joint may stray from its drawn path when the mechanism is built
//! within tolerances — holes drilled off (joint coordinates ±t) and links cut long or short (edge
//! lengths ±t) — to first order, from the exact sensitivities, with the dimension that matters
//! most.
//!
//! With gₖ = ∂p/∂xₖ the sensitivity of a joint to dimension k and δₖ its error, |δₖ| ≤ tₖ, the
//! joint moves by d = Σₖ gₖ δₖ + O(δ²). The worst case of |d| is at most Σₖ tₖ |gₖ| (equal when
//! the gₖ are parallel): the worst-case band. Treating the errors as independent with tₖ = 3σₖ,
//! E|d|² = Σₖ σₖ² |gₖ|², and the root-sum-square band is 3·√(Σ σₖ² |gₖ|²) = √(Σₖ tₖ² |gₖ|²). The
//! leading dimension of a joint is the k of the largest tₖ |gₖ|. A Monte Carlo run of mechanisms
//! built within the tolerances checks both (tests).

use glam::DVec2;
use nalgebra::DMatrix;

use crate::Mechanism;
use crate::complex::{i_times, unit};
use crate::plan::State;
use crate::sensitivity::{Dimension, SensitivityError, add, place_changes, solve_fast, unknown_columns};
use crate::system::{Angle, Length, Role};

/// A dimension and its tolerance: its error lies in [−`plus_minus`, +`plus_minus`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// The dimension.
    pub dimension: Dimension,
    /// The half-width of its tolerance (a length).
    pub plus_minus: f64,
}

/// The bands of every joint at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct Bands {
    /// Per joint, the worst-case band's radius Σ tₖ |gₖ|.
    pub worst: Vec<f64>,
    /// Per joint, the root-sum-square band's radius √(Σ tₖ² |gₖ|²).
    pub rss: Vec<f64>,
    /// Per joint, the index (into the tolerances) of the dimension it is most sensitive to;
    /// `None` where none moves it (a ground joint, say).
    pub leading: Vec<Option<usize>>,
}

/// A joint's widest band over a run: where its worst-case band is widest, and the root-sum-square
/// band and the leading dimension there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Widest {
    /// The worst-case band's radius there.
    pub worst: f64,
    /// The root-sum-square band's radius there.
    pub rss: f64,
    /// The step (index into the run's states).
    pub step: usize,
    /// The dimension it is most sensitive to there (index into the tolerances).
    pub leading: Option<usize>,
}

/// Why tolerances cannot be applied, naming the item.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ToleranceError {
    /// Occurs when a tolerance is negative, not finite, or as large as its dimension.
    #[error("tolerance of {dimension}: {value} {message}")]
    Bad {
        /// The dimension's name.
        dimension: String,
        /// The tolerance given.
        value: f64,
        /// What is wrong.
        message: &'static str,
    },
    /// Occurs when a file's tolerances name a joint or edge it does not have.
    #[error("{0}")]
    Unknown(String),
    /// Occurs when the sensitivities cannot be found (see [`SensitivityError`]).
    #[error(transparent)]
    Sensitivity(#[from] SensitivityError),
}

impl Mechanism {
    /// The same tolerance on every dimension a sketch is built from: both coordinates of every
    /// joint and point (`holes`, ±) and the length of every fixed edge of a moving link
    /// (`lengths`, ±); a zero leaves that kind out.
    ///
    /// # Errors
    /// A negative or non-finite tolerance, or one as large as a link it applies to, named; a
    /// mechanism in loop form has no coordinates for `holes`.
    pub fn uniform_tolerances(&self, holes: f64, lengths: f64) -> Result<Vec<Tolerance>, ToleranceError> {
        self.collect_tolerances(&|_| holes, &|_| lengths)
    }

    /// The tolerances the sketch's file gives (its `tolerances`: defaults, values by joint and by
    /// link edge, ± or σ with ± = 3σ); `None` when it gives none.
    ///
    /// # Errors
    /// A joint or edge named that the sketch does not have, or a bad value, named.
    pub fn file_tolerances(&self) -> Result<Option<Vec<Tolerance>>, ToleranceError> {
        let Some(spec) = self.sketch.as_ref().and_then(|s| s.tolerances.as_ref()) else {
            return Ok(None);
        };
        let scale = if spec.sigma { 3.0 } else { 1.0 };
        let sketch = self
            .sketch
            .as_ref()
            .ok_or(SensitivityError::NoSketch("tolerances".into()))?;
        for id in spec.joints.keys() {
            if !(sketch.joints.iter().any(|j| &j.id == id) || sketch.points.iter().any(|p| &p.id == id)) {
                return Err(ToleranceError::Unknown(format!(
                    "tolerances.joints: no joint or point `{id}`"
                )));
            }
        }
        for name in spec.links.keys() {
            if self.dimension(&format!("{name}.length")).is_err() {
                return Err(ToleranceError::Unknown(format!(
                    "tolerances.links: no fixed edge `{name}` of a moving link (a binary link by its id, a plate's edge as LINK:JOINT)"
                )));
            }
        }
        let hole = |id: &str| scale * spec.joints.get(id).copied().or(spec.holes).unwrap_or(0.0);
        let length = |edge: &str| scale * spec.links.get(edge).copied().or(spec.lengths).unwrap_or(0.0);
        self.collect_tolerances(&hole, &length).map(Some)
    }

    /// Every hole's and edge's tolerance by the functions given, those of zero left out.
    fn collect_tolerances(
        &self,
        hole: &dyn Fn(&str) -> f64,
        length: &dyn Fn(&str) -> f64,
    ) -> Result<Vec<Tolerance>, ToleranceError> {
        let mut out = Vec::new();
        if let Some(sketch) = &self.sketch {
            let ids = (sketch.joints.iter().map(|j| j.id.as_str()))
                .chain(sketch.points.iter().map(|p| p.id.as_str()));
            for id in ids {
                let t = hole(id);
                if t != 0.0 {
                    for axis in ["x", "y"] {
                        out.push(self.checked(self.dimension(&format!("{id}.{axis}"))?, t)?);
                    }
                }
            }
        } else if hole("") != 0.0 {
            return Err(SensitivityError::NoSketch("holes".into()).into());
        }
        for (k, v) in self.system.vectors.iter().enumerate() {
            if matches!(v.r, Length::Fixed(_))
                && matches!(v.theta, Angle::Var { .. })
                && matches!(v.role, Role::Link { .. })
            {
                let t = length(&v.name);
                if t != 0.0 {
                    out.push(self.checked(Dimension::Length(k), t)?);
                }
            }
        }
        Ok(out)
    }

    /// A tolerance checked: finite, not negative, and for a length smaller than the length.
    fn checked(&self, dimension: Dimension, plus_minus: f64) -> Result<Tolerance, ToleranceError> {
        let bad = |message| ToleranceError::Bad {
            dimension: self.dimension_name(dimension),
            value: plus_minus,
            message,
        };
        if !(plus_minus >= 0.0 && plus_minus.is_finite()) {
            return Err(bad("is not a finite non-negative length"));
        }
        if let Dimension::Length(k) = dimension
            && let Length::Fixed(r) = self.system.vectors[k].r
            && plus_minus >= r
        {
            return Err(bad("is as large as the length itself"));
        }
        Ok(Tolerance {
            dimension,
            plus_minus,
        })
    }

    /// The first-order bands of every joint at `state` (see the module's documentation); for
    /// many states, [`Mechanism::band_plan`] once and [`BandPlan::bands`] at each.
    ///
    /// # Errors
    /// When the sensitivities cannot be found at this state (a singular pose).
    pub fn bands(&self, state: &State, tolerances: &[Tolerance]) -> Result<Bands, ToleranceError> {
        self.band_plan(tolerances)?.bands(state)
    }

    /// The dimensions joint `joint` is sensitive to at `state`, ranked: each dimension (index into
    /// `tolerances`) with its share tₖ|∂p/∂xₖ| of the worst-case band, largest first, those that
    /// do not move it left out.
    ///
    /// # Errors
    /// When the sensitivities cannot be found at this state (a singular pose).
    pub fn ranked_dimensions(
        &self,
        state: &State,
        tolerances: &[Tolerance],
        joint: usize,
    ) -> Result<Vec<(usize, f64)>, ToleranceError> {
        let dims: Vec<Dimension> = tolerances.iter().map(|t| t.dimension).collect();
        let sens = self.sensitivities(state, &dims)?;
        let mut out: Vec<(usize, f64)> = (sens.iter().zip(tolerances).enumerate())
            .map(|(k, (g, t))| (k, t.plus_minus * g.joints[joint].length()))
            .filter(|&(_, c)| c > 0.0)
            .collect();
        out.sort_by(|a, b| b.1.total_cmp(&a.1));
        Ok(out)
    }

    /// Every joint's widest band over the run `states` (the first step of the widest, where two
    /// are equal): what `nbar check --tolerance` and the design report list.
    ///
    /// # Errors
    /// The step and why, when the sensitivities cannot be found at a step (a singular pose).
    pub fn widest_bands(
        &self,
        states: &[State],
        tolerances: &[Tolerance],
    ) -> Result<Vec<Widest>, (usize, ToleranceError)> {
        let none = Widest {
            worst: 0.0,
            rss: 0.0,
            step: 0,
            leading: None,
        };
        let mut widest = vec![none; self.system.joints.len()];
        let plan = self.band_plan(tolerances).map_err(|e| (0, e))?;
        for (step, state) in states.iter().enumerate() {
            let bands = plan.bands(state).map_err(|e| (step, e))?;
            for (j, w) in widest.iter_mut().enumerate() {
                if bands.worst[j] > w.worst {
                    *w = Widest {
                        worst: bands.worst[j],
                        rss: bands.rss[j],
                        step,
                        leading: bands.leading[j],
                    };
                }
            }
        }
        Ok(widest)
    }
}

/// The bands of many states for one set of tolerances, with what does not change from state to
/// state found once: each dimension's direct change of the vectors' constants (sparse: a hole moves
/// only the vectors at it), and the unknowns' columns. At a state the loops' Jacobian is factorised
/// once (LU, or a singular value decomposition where LU finds it ill-conditioned, which decides
/// the rank as [`Mechanism::sensitivities`] does) and solved for every dimension at once; each
/// dimension's joint sensitivities are then summed into the bands in place.
pub struct BandPlan<'m> {
    m: &'m Mechanism,
    tolerances: Vec<Tolerance>,
    /// Per dimension, the vectors it changes directly: (vector, dr, dθ).
    direct: Vec<Vec<(usize, f64, f64)>>,
    /// Per vector, the loops it is a term of and its sign there.
    terms_of: Vec<Vec<(usize, f64)>>,
    columns: usize,
    angle_col: Vec<Option<usize>>,
    length_col: Vec<Option<usize>>,
}

impl Mechanism {
    /// The plan of the bands for `tolerances` (see [`BandPlan`]).
    ///
    /// # Errors
    /// When a dimension cannot be differentiated (a driver along a path, a coordinate of a
    /// loop-form file).
    pub fn band_plan(&self, tolerances: &[Tolerance]) -> Result<BandPlan<'_>, ToleranceError> {
        let toward = self.slider_targets();
        let direct = (tolerances.iter())
            .map(|t| {
                let changes = self.direct_changes(t.dimension, &toward)?;
                Ok((changes.iter().enumerate())
                    .filter(|(_, c)| c[0] != 0.0 || c[1] != 0.0)
                    .map(|(k, c)| (k, c[0], c[1]))
                    .collect())
            })
            .collect::<Result<_, SensitivityError>>()?;
        let (columns, angle_col, length_col) = unknown_columns(&self.system);
        let mut terms_of = vec![Vec::new(); self.system.vectors.len()];
        for (li, lp) in self.system.loops.iter().enumerate() {
            for t in &lp.terms {
                terms_of[t.vector.0].push((li, t.sign));
            }
        }
        Ok(BandPlan {
            m: self,
            tolerances: tolerances.to_vec(),
            direct,
            terms_of,
            columns,
            angle_col,
            length_col,
        })
    }
}

impl BandPlan<'_> {
    /// The first-order bands of every joint at `state` (see the module's documentation).
    ///
    /// # Errors
    /// When the sensitivities cannot be found at this state (a singular pose), or the state is
    /// another mechanism's.
    pub fn bands(&self, state: &State) -> Result<Bands, ToleranceError> {
        let system = &self.m.system;
        if state.vectors.len() != system.vectors.len() {
            return Err(SensitivityError::WrongState {
                expected: system.vectors.len(),
                got: state.vectors.len(),
            }
            .into());
        }
        let dims = self.tolerances.len();
        let rows = 2 * system.loops.len();
        let mut a = DMatrix::<f64>::zeros(rows, self.columns);
        let mut b = DMatrix::<f64>::zeros(rows, dims);
        // Each vector's e^{iθ}, once a state.
        let units: Vec<DVec2> = state.vectors.iter().map(|v| unit(v.theta)).collect();
        for (li, lp) in system.loops.iter().enumerate() {
            for t in &lp.terms {
                let vs = state.vectors[t.vector];
                let su = t.sign * units[t.vector.0];
                let isu = vs.r * i_times(su);
                let v = &system.vectors[t.vector];
                if let Angle::Var { var, .. } = v.theta
                    && let Some(c) = self.angle_col[var]
                {
                    add(&mut a, li, c, isu);
                }
                if let Length::Var(l) = v.r
                    && let Some(c) = self.length_col[l]
                {
                    add(&mut a, li, c, su);
                }
            }
        }
        for (d, changes) in self.direct.iter().enumerate() {
            for &(k, dr, dth) in changes {
                let vs = state.vectors[k];
                for &(li, sign) in &self.terms_of[k] {
                    let su = sign * units[k];
                    add(&mut b, li, d, -(dr * su + dth * vs.r * i_times(su)));
                }
            }
        }
        let dq = solve_fast(a, b)?;
        Ok(self.sum(state, &units, &dq))
    }

    /// The bands from the unknowns' changes `dq` (a column per dimension): each dimension's
    /// vector changes (its direct ones added), its joints along their placements, summed.
    fn sum(&self, state: &State, units: &[DVec2], dq: &DMatrix<f64>) -> Bands {
        let system = &self.m.system;
        let n = system.joints.len();
        let mut bands = Bands {
            worst: vec![0.0; n],
            rss: vec![0.0; n],
            leading: vec![None; n],
        };
        let mut top = vec![0.0f64; n];
        let mut change = vec![[0.0f64; 2]; system.vectors.len()];
        let mut joints = vec![DVec2::ZERO; n];
        let of = |col: Option<usize>, d: usize| col.map_or(0.0, |c| dq[(c, d)]);
        for (d, t) in self.tolerances.iter().enumerate() {
            for (c, v) in change.iter_mut().zip(&system.vectors) {
                c[0] = if let Length::Var(l) = v.r {
                    of(self.length_col[l], d)
                } else {
                    0.0
                };
                c[1] = if let Angle::Var { var, .. } = v.theta {
                    of(self.angle_col[var], d)
                } else {
                    0.0
                };
            }
            for &(k, dr, dth) in &self.direct[d] {
                change[k][0] += dr;
                change[k][1] += dth;
            }
            place_changes(system, state, units, (t.dimension, &change), &mut joints);
            for (j, g) in joints.iter().enumerate() {
                let c = t.plus_minus * g.length();
                bands.worst[j] += c;
                bands.rss[j] += c * c;
                if c > top[j] {
                    top[j] = c;
                    bands.leading[j] = Some(d);
                }
            }
        }
        for r in &mut bands.rss {
            *r = r.sqrt();
        }
        bands
    }
}
