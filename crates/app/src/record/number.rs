//! Numbers as text, for every recorder: the shortest form that reads back to the same double.

/// Appends x in the shortest form that reads back to the same double (Schubfach, through `zmij`,
/// several times faster than `std`'s formatting, which long recordings spend most of their time
/// in): plain for ordinary magnitudes, with an exponent for very small or very large ones (both
/// valid JSON and CSV numbers). Every recorded number is finite (the solver's state check); a
/// non-finite one would be written as `NaN` or `inf`, which no reader takes for a number.
pub fn push_number(buf: &mut String, x: f64) {
    buf.push_str(zmij::Buffer::new().format(x));
}
