//! A smooth curve through a table of points, for a free end driven along it: the interpolating cubic
//! spline in x and y over the chord-length parameter s (s₀ = 0, sₖ₊₁ = sₖ + |Pₖ₊₁ − Pₖ|), so that s
//! is nearly the distance travelled along the curve and exactly so where the points lie on a line.
//! Open tables take the natural spline (no curvature at the ends), and s beyond [0, s_n] is past the
//! path's ends; closed tables the periodic spline through the points and back to the first, s taken
//! modulo the loop's length.
//!
//! On a segment [sₖ, sₖ₊₁] of length h, with t = s − sₖ and Mₖ the second derivatives at the knots
//! (solved once, when the spline is built, from the tridiagonal system
//! hₖ₋₁Mₖ₋₁ + 2(hₖ₋₁ + hₖ)Mₖ + hₖMₖ₊₁ = 6((Pₖ₊₁ − Pₖ)/hₖ − (Pₖ − Pₖ₋₁)/hₖ₋₁), cyclic when closed):
//! P(s) = Pₖ + t·((Pₖ₊₁ − Pₖ)/h − h(2Mₖ + Mₖ₊₁)/6) + t²Mₖ/2 + t³(Mₖ₊₁ − Mₖ)/6h, and its derivatives.

use glam::DVec2;

/// The most points a table may have.
pub const MAX_POINTS: usize = 100_000;

/// An interpolating cubic spline through points (see the module's notes).
#[derive(Debug, Clone, PartialEq)]
pub struct Spline {
    /// The points, as given (relative to the virtual vector's base once compiled).
    pub points: Vec<DVec2>,
    /// Whether the curve closes back to the first point.
    pub closed: bool,
    /// The knots: the chord-length parameter at each point (and, closed, back at the first).
    knots: Vec<f64>,
    /// The second derivatives at the knots.
    second: Vec<DVec2>,
}

/// Why a table of points makes no spline.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SplineError {
    /// Fewer points than the curve needs (two open, three closed).
    TooFew(usize),
    /// More than [`MAX_POINTS`].
    TooMany(usize),
    /// Two consecutive points coincide (the one at this index and the one before it).
    Repeated(usize),
}

impl std::fmt::Display for SplineError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SplineError::TooFew(n) => write!(f, "{n} points are too few for a path (two, or three closed)"),
            SplineError::TooMany(n) => write!(f, "{n} points are more than the {MAX_POINTS} a path may have"),
            SplineError::Repeated(k) => write!(f, "point {k} repeats the one before it"),
        }
    }
}

impl Spline {
    /// The spline through `points`, closed back to the first when `closed`.
    ///
    /// # Errors
    /// When there are too few or too many points, or two consecutive ones coincide.
    pub fn new(points: Vec<DVec2>, closed: bool) -> Result<Spline, SplineError> {
        let n = points.len();
        if n < if closed { 3 } else { 2 } {
            return Err(SplineError::TooFew(n));
        }
        if n > MAX_POINTS {
            return Err(SplineError::TooMany(n));
        }
        // The loop's points: the first again at the end when closed.
        let at = |k: usize| points[k % n];
        let segments = if closed { n } else { n - 1 };
        let mut knots = Vec::with_capacity(segments + 1);
        knots.push(0.0);
        for k in 0..segments {
            let h = (at(k + 1) - at(k)).length();
            if !(h > 0.0) || !h.is_finite() {
                return Err(SplineError::Repeated((k + 1) % n));
            }
            knots.push(knots[k] + h);
        }
        let h = |k: usize| knots[k + 1] - knots[k];
        let slope = |k: usize| (at(k + 1) - at(k)) / h(k);
        let second = if closed {
            // Cyclic: for every knot k (mod n), h₍ₖ₋₁₎M₍ₖ₋₁₎ + 2(h₍ₖ₋₁₎ + hₖ)Mₖ + hₖM₍ₖ₊₁₎ = 6(slopeₖ − slope₍ₖ₋₁₎).
            let prev = |k: usize| (k + n - 1) % n;
            let lower: Vec<f64> = (0..n).map(|k| h(prev(k))).collect();
            let diag: Vec<f64> = (0..n).map(|k| 2.0 * (h(prev(k)) + h(k))).collect();
            let upper: Vec<f64> = (0..n).map(h).collect();
            let rhs: Vec<DVec2> = (0..n).map(|k| 6.0 * (slope(k) - slope(prev(k)))).collect();
            let mut m = cyclic_tridiagonal(&lower, &diag, &upper, &rhs);
            m.push(m[0]);
            m
        } else {
            // Natural: M₀ = Mₙ₋₁ = 0, the interior knots by the tridiagonal system.
            let mut m = vec![DVec2::ZERO; n];
            if n > 2 {
                let inner = n - 2;
                let lower: Vec<f64> = (0..inner).map(&h).collect();
                let diag: Vec<f64> = (0..inner).map(|i| 2.0 * (h(i) + h(i + 1))).collect();
                let upper: Vec<f64> = (0..inner).map(|i| h(i + 1)).collect();
                let rhs: Vec<DVec2> = (0..inner).map(|i| 6.0 * (slope(i + 1) - slope(i))).collect();
                for (i, v) in tridiagonal(&lower, &diag, &upper, &rhs).into_iter().enumerate() {
                    m[i + 1] = v;
                }
            }
            m
        };
        Ok(Spline {
            points,
            closed,
            knots,
            second,
        })
    }

    /// The parameter's range: the chord length of the whole path (around the loop when closed).
    pub fn length(&self) -> f64 {
        self.knots.last().copied().unwrap_or(0.0)
    }

    /// The point at parameter `s` and its first two derivatives in s; `None` past the ends of an
    /// open path (s < 0 or s > its length), or for a non-finite s.
    pub fn eval(&self, s: f64) -> Option<[DVec2; 3]> {
        let length = self.length();
        if !s.is_finite() {
            return None;
        }
        let s = if self.closed {
            s.rem_euclid(length)
        } else if (0.0..=length).contains(&s) {
            s
        } else {
            return None;
        };
        // The segment: the last knot at or before s.
        let k = match self.knots.binary_search_by(|x| x.total_cmp(&s)) {
            Ok(k) => k,
            Err(k) => k.saturating_sub(1),
        }
        .min(self.knots.len() - 2);
        let n = self.points.len();
        let (p0, p1) = (self.points[k % n], self.points[(k + 1) % n]);
        let (m0, m1) = (self.second[k], self.second[k + 1]);
        let h = self.knots[k + 1] - self.knots[k];
        let t = s - self.knots[k];
        let b = (p1 - p0) / h - h * (2.0 * m0 + m1) / 6.0;
        let c = m0 / 2.0;
        let d = (m1 - m0) / (6.0 * h);
        Some([
            p0 + t * (b + t * (c + t * d)),
            b + t * (2.0 * c + 3.0 * t * d),
            2.0 * c + 6.0 * t * d,
        ])
    }
}

/// Solves a tridiagonal system (row i: lowerᵢ·x₍ᵢ₋₁₎ + diagᵢ·xᵢ + upperᵢ·x₍ᵢ₊₁₎ = rhsᵢ, the first
/// lower and last upper unused) by the Thomas algorithm; the spline's systems are strictly diagonally
/// dominant, so no pivoting is needed.
fn tridiagonal(lower: &[f64], diag: &[f64], upper: &[f64], rhs: &[DVec2]) -> Vec<DVec2> {
    let n = diag.len();
    let mut c = vec![0.0; n];
    let mut d = vec![DVec2::ZERO; n];
    for i in 0..n {
        let l = if i > 0 { lower[i] } else { 0.0 };
        let (cp, dp) = if i > 0 {
            (c[i - 1], d[i - 1])
        } else {
            (0.0, DVec2::ZERO)
        };
        let w = diag[i] - l * cp;
        c[i] = if i + 1 < n { upper[i] / w } else { 0.0 };
        d[i] = (rhs[i] - l * dp) / w;
    }
    let mut x = vec![DVec2::ZERO; n];
    for i in (0..n).rev() {
        x[i] = d[i] - if i + 1 < n { c[i] * x[i + 1] } else { DVec2::ZERO };
    }
    x
}

/// Solves a cyclic tridiagonal system (as [`tridiagonal`], with lower₀ coupling x₀ to xₙ₋₁ and
/// upperₙ₋₁ coupling xₙ₋₁ to x₀) by the Sherman–Morrison formula: A = T + u vᵀ with
/// u = (γ, 0, …, 0, upperₙ₋₁), v = (1, 0, …, 0, lower₀/γ), γ = −diag₀; x = y − (v·y)/(1 + v·z)·z
/// for T y = rhs, T z = u.
fn cyclic_tridiagonal(lower: &[f64], diag: &[f64], upper: &[f64], rhs: &[DVec2]) -> Vec<DVec2> {
    let n = diag.len();
    let (alpha, beta) = (upper[n - 1], lower[0]);
    let gamma = -diag[0];
    let mut t = diag.to_vec();
    t[0] -= gamma;
    t[n - 1] -= alpha * beta / gamma;
    let y = tridiagonal(lower, &t, upper, rhs);
    let mut u = vec![DVec2::ZERO; n];
    u[0] = DVec2::splat(gamma);
    u[n - 1] = DVec2::splat(alpha);
    let z = tridiagonal(lower, &t, upper, &u);
    let f = beta / gamma;
    // v·y and v·z per coordinate (z is the same in both).
    let vy = y[0] + f * y[n - 1];
    let vz = z[0].x + f * z[n - 1].x;
    (0..n).map(|i| y[i] - vy / (1.0 + vz) * z[i].x).collect()
}
