//! Numbers as text, for every recorder: the shortest form that reads back to the same double.

/// Appends x in the shortest form that reads back to the same double (Schubfach, through `zmij`,
/// several times faster than `std`'s formatting, which long recordings spend most of their time
/// in): plain for ordinary magnitudes, with an exponent for very small or very large ones (both
/// valid JSON and CSV numbers). Every recorded number is finite (the solver's state check); a
/// non-finite one would be written as `NaN` or `inf`, which no reader takes for a number.
pub fn push_number(buf: &mut String, x: f64) {
    buf.push_str(zmij::Buffer::new().format(x));
}

/// How far (× the mechanism's size) a drawn coordinate may move when it is written in single
/// precision: far below a pixel of any view that shows the whole mechanism.
pub const COORDINATE_TOLERANCE: f64 = 1e-6;

/// Appends a coordinate of a drawing (a scene update's points): the shortest form of the nearest
/// single-precision number — what a 3-D view draws with, in about half the digits — where that
/// reads back within `tolerance` of x, else every digit as [`push_number`] writes it (a point far from the
/// mechanism's scale, or out of single precision's range).
pub fn push_coordinate(buf: &mut String, x: f64, tolerance: f64) {
    // Rounding to single precision and the shortest decimal of that each miss by at most half a
    // unit in its last place, ε/2·|x| and ε/2·(1 + ε/2)·|x|: together by less than 1.01·ε·|x|
    // (plus the smallest subnormal's step).
    let single = x as f32;
    let miss = x.abs() * 1.01 * f64::from(f32::EPSILON) + f64::from(f32::from_bits(1));
    if single.is_finite() && miss <= tolerance {
        buf.push_str(zmij::Buffer::new().format(single));
    } else {
        push_number(buf, x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A coordinate reads back within the tolerance, in single precision where that suffices and
    /// with every digit where it does not (far from the scale, past single precision's range).
    #[test]
    fn coordinates_read_back_within_the_tolerance() {
        let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
        for k in 0..20_000 {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            let size = 10f64.powi((k % 25) - 12);
            let unit = (rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            let x = unit * size * 10f64.powi((k % 7) - 3);
            let tolerance = COORDINATE_TOLERANCE * size;
            let mut buf = String::new();
            push_coordinate(&mut buf, x, tolerance);
            let back: f64 = buf.parse().unwrap_or(f64::NAN);
            assert!((back - x).abs() <= tolerance, "{x} as {buf} at size {size}");
        }
        for x in [1e300, -2e39, 123_456_789.123_456_78] {
            let mut buf = String::new();
            push_coordinate(&mut buf, x, 1e-6);
            assert_eq!(buf.parse::<f64>().ok(), Some(x), "{x}");
        }
    }
}
