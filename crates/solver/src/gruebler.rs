//! The Grübler–Kutzbach count of a sketched mechanism's mobility, M = 3(n − 1) − 2j₁ − j₂ + x, a
//! check beside the loop count (variables − 2 × loops) that every plan is built against.

use crate::mechanism::Mechanism;

/// The terms of the Grübler–Kutzbach criterion over a sketch: n bodies (the ground and every
/// link), j₁ pin joints (a joint shared by k bodies counts k − 1), j₂ sliders (a pin in a slot
/// removes one freedom), and one freedom back per extensible link.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GrueblerKutzbach {
    /// n: the bodies, the ground included.
    pub bodies: i64,
    /// j₁: the pin joints, a joint of k bodies counted k − 1 times.
    pub pins: i64,
    /// j₂: the sliders.
    pub slides: i64,
    /// x: the extensible links, each a freedom of its own.
    pub extensible: i64,
}

impl GrueblerKutzbach {
    /// M = 3(n − 1) − 2j₁ − j₂ + x.
    pub fn mobility(&self) -> i64 {
        3 * (self.bodies - 1) - 2 * self.pins - self.slides + self.extensible
    }
}

impl Mechanism {
    /// The Grübler–Kutzbach count of the sketch this mechanism was built from; `None` for a
    /// loop-form file, whose vectors name no bodies to count.
    pub fn gruebler_kutzbach(&self) -> Option<GrueblerKutzbach> {
        let sketch = self.sketch.as_ref()?;
        let sys = &self.system;
        let bodies = sys.bodies();
        let mut bodies_at = vec![0i64; sys.joints.len()];
        for b in &bodies {
            for &j in &b.joints {
                bodies_at[j] += 1;
            }
        }
        Some(GrueblerKutzbach {
            bodies: bodies.len() as i64,
            pins: bodies_at.iter().map(|&k| (k - 1).max(0)).sum(),
            slides: sketch.sliders.len() as i64,
            extensible: sketch.links.iter().filter(|l| l.extensible).count() as i64,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// The textbook counts, derived by hand: a four-bar has n = 4 bodies and 4 pins (M = 9 − 8 = 1);
    /// a slider-crank has 4 bodies, 3 pins and 1 slide, its block a body of its own (M = 1).
    #[test]
    fn the_textbook_four_bar_and_slider_crank() {
        let four_bar = Mechanism::default_four_bar().gruebler_kutzbach().unwrap();
        assert_eq!(
            (
                four_bar.bodies,
                four_bar.pins,
                four_bar.slides,
                four_bar.extensible
            ),
            (4, 4, 0, 0)
        );
        assert_eq!(four_bar.mobility(), 1);
        let text = include_str!("../../../assets/examples/slider-crank.json");
        let slider_crank = Mechanism::from_json(text).unwrap().gruebler_kutzbach().unwrap();
        assert_eq!(slider_crank.mobility(), 1);
        assert_eq!(slider_crank.slides, 1);
        // A loop-form file has no bodies to count.
        let loops =
            Mechanism::from_json(include_str!("../../../assets/examples/fourbar-loops.json")).unwrap();
        assert!(loops.gruebler_kutzbach().is_none());
    }
}
