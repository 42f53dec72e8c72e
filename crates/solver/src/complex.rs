//! Complex arithmetic on `DVec2` (x = real part, y = imaginary part), the representation of a link
//! vector r·e^{iθ} = (r cos θ, r sin θ).

use glam::DVec2;

/// z·w = (a + ib)(c + id) = (ac − bd) + i(ad + bc).
#[inline]
pub(crate) fn mul(z: DVec2, w: DVec2) -> DVec2 {
    DVec2::new(z.x * w.x - z.y * w.y, z.x * w.y + z.y * w.x)
}

/// z·w̄: rotates z by −arg w (and scales by |w|).
#[inline]
pub(crate) fn mul_conj(z: DVec2, w: DVec2) -> DVec2 {
    DVec2::new(z.x * w.x + z.y * w.y, z.y * w.x - z.x * w.y)
}

/// i·z: z turned a quarter turn counter-clockwise.
#[inline]
pub(crate) fn i_times(z: DVec2) -> DVec2 {
    DVec2::new(-z.y, z.x)
}

/// Im(z̄·w) = z × w, the 2-D cross product.
#[inline]
pub(crate) fn cross(z: DVec2, w: DVec2) -> f64 {
    z.x * w.y - z.y * w.x
}

/// e^{iθ} = (cos θ, sin θ).
#[inline]
pub(crate) fn unit(theta: f64) -> DVec2 {
    let (s, c) = theta.sin_cos();
    DVec2::new(c, s)
}
