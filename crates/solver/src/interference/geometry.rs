//! Distances between the shapes bodies are built as: a *core* (a point, a segment, or a polygon
//! through joints) swept by a radius — a pin's boss is a disc (a point and its radius), a bar a
//! capsule (its centre line and half its width), a plate its outline rounded by half its width.
//!
//! The clearance of two such shapes is the distance between their cores less both radii. Between
//! cores it is the least distance between any two of their edges (a point is an edge of no length),
//! or zero where one polygon holds a point of the other (their outlines then need not cross).

use glam::DVec2;

/// The closest points of segments `p1 q1` and `p2 q2` (either may be a point) and their distance.
///
/// The points are `p1 + s (q1 − p1)` and `p2 + t (q2 − p2)` with s, t in [0, 1] minimising the
/// distance: with d₁ = q₁ − p₁, d₂ = q₂ − p₂, r = p₁ − p₂, a = d₁·d₁, e = d₂·d₂, f = d₂·r, the
/// unconstrained s = (b f − c e)/(a e − b²) (b = d₁·d₂, c = d₁·r) clamped to [0, 1], then
/// t = (b s + f)/e clamped, then s recomputed for that t (Ericson, *Real-Time Collision Detection*,
/// 5.1.9): the clamped minimiser of a convex quadratic over the unit square.
pub fn segment_segment(p1: DVec2, q1: DVec2, p2: DVec2, q2: DVec2) -> (f64, DVec2, DVec2) {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.dot(d1), d2.dot(d2), d2.dot(r));
    let tiny = f64::EPSILON * (a + e).max(f64::MIN_POSITIVE);
    let (s, t) = if a <= tiny && e <= tiny {
        (0.0, 0.0)
    } else if a <= tiny {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(r);
        if e <= tiny {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let mut s = if denom > tiny * (a * e) {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    let (c1, c2) = (p1 + d1 * s, p2 + d2 * t);
    (c1.distance(c2), c1, c2)
}

/// Whether `p` lies inside the closed polygon `poly` (crossings of a ray to +x; a polygon of
/// fewer than three points holds nothing).
pub fn inside(p: DVec2, poly: &[DVec2]) -> bool {
    if poly.len() < 3 {
        return false;
    }
    let mut inside = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// The edges of a core: a point is one edge of no length, a segment one edge, a polygon its closed
/// outline.
fn edges(core: &[DVec2]) -> impl Iterator<Item = (DVec2, DVec2)> + '_ {
    let n = core.len();
    let count = if n > 2 { n } else { 1 };
    (0..count).map(move |k| (core[k], core[if n == 1 { 0 } else { (k + 1) % n }]))
}

/// The distance between two cores (each a point, a segment or a polygon, as its points) and the
/// closest points; zero, at the point held, where one polygon holds a point of the other.
pub fn core_distance(a: &[DVec2], b: &[DVec2]) -> (f64, DVec2, DVec2) {
    if let Some(&p) = b.iter().find(|&&p| inside(p, a)) {
        return (0.0, p, p);
    }
    if let Some(&p) = a.iter().find(|&&p| inside(p, b)) {
        return (0.0, p, p);
    }
    let mut best = (f64::INFINITY, DVec2::ZERO, DVec2::ZERO);
    for (p1, q1) in edges(a) {
        for (p2, q2) in edges(b) {
            let d = segment_segment(p1, q1, p2, q2);
            if d.0 < best.0 {
                best = d;
            }
        }
    }
    best
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// Closed forms: parallel segments, crossing ones, a point and a segment, end to end.
    #[test]
    fn segment_distances_match_closed_forms() {
        let v = DVec2::new;
        assert!((segment_segment(v(0., 0.), v(2., 0.), v(0., 1.), v(2., 1.)).0 - 1.0).abs() < 1e-15);
        assert_eq!(
            segment_segment(v(-1., 0.), v(1., 0.), v(0., -1.), v(0., 1.)).0,
            0.0
        );
        let (d, c1, _) = segment_segment(v(0., 3.), v(0., 3.), v(-1., 0.), v(1., 0.));
        assert!((d - 3.0).abs() < 1e-15 && c1 == v(0., 3.));
        assert!((segment_segment(v(0., 0.), v(1., 0.), v(4., 4.), v(5., 4.)).0 - 5.0).abs() < 1e-15);
        // A square holds a short bar: no edges cross, the distance is zero.
        let square = [v(0., 0.), v(4., 0.), v(4., 4.), v(0., 4.)];
        assert_eq!(core_distance(&square, &[v(1., 1.), v(2., 2.)]).0, 0.0);
        assert!((core_distance(&square, &[v(6., 1.), v(6., 3.)]).0 - 2.0).abs() < 1e-15);
        // A non-convex plate (an L): a point in its notch is outside, one unit from both inner
        // edges; one in its foot is inside; a bar in the notch keeps its end's distance.
        let l = [v(0., 0.), v(4., 0.), v(4., 1.), v(1., 1.), v(1., 4.), v(0., 4.)];
        assert!((core_distance(&l, &[v(2., 2.)]).0 - 1.0).abs() < 1e-15);
        assert_eq!(core_distance(&l, &[v(0.5, 0.5)]).0, 0.0);
        assert!((core_distance(&l, &[v(2., 2.), v(3., 3.)]).0 - 1.0).abs() < 1e-15);
    }
}
