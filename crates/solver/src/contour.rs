//! Contour values (paper §3.1.4): per link, a scalar of its motion — ω, α, speed |v| or acceleration
//! magnitude |a| — normalised over the mechanism to [0, 1], and colour maps that turn it into a colour.
//!
//! Velocity and acceleration vary linearly along a rigid link (v_P = v_A + ω J (P − A),
//! a_P = a_A + α J (P − A) − ω² (P − A)), so for |v| and |a| the value at each of the link's joints is
//! given too, for a gradient; the link's own value is the one at the centroid of its joints, the mean of
//! their velocities (accelerations).
//!
//! The force contour colours each link by the largest force a pin exerts on it (its joints' values
//! the force of each of its pins on it, for a gradient), from the forces of the state
//! ([`contour_of`]); a run's range of it solves the forces of every state ([`force_run_range`]).

use crate::forces::{ForcePlan, Forces};
use crate::links::Body;
use crate::plan::State;

/// The quantity shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Quantity {
    /// Angular velocity ω (rad/s), signed.
    Omega,
    /// Angular acceleration α (rad/s²), signed.
    Alpha,
    /// Speed |v| (length/s).
    Speed,
    /// Acceleration magnitude |a| (length/s²).
    Acceleration,
    /// The largest pin force on the link, |F| (force), from the forces of the state.
    Force,
}

impl Quantity {
    /// Its name for a colour bar.
    pub fn name(self) -> &'static str {
        match self {
            Quantity::Omega => "ω",
            Quantity::Alpha => "α",
            Quantity::Speed => "|v|",
            Quantity::Acceleration => "|a|",
            Quantity::Force => "|F|",
        }
    }

    /// Its unit.
    pub fn unit(self) -> &'static str {
        match self {
            Quantity::Omega => "rad/s",
            Quantity::Alpha => "rad/s²",
            Quantity::Speed => "length/s",
            Quantity::Acceleration => "length/s²",
            Quantity::Force => "force",
        }
    }
}

/// The range values are normalised over.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub enum Range {
    /// The values' own minimum and maximum.
    #[default]
    Auto,
    /// A fixed range, so that colours mean the same across frames; values outside are clamped.
    Fixed {
        /// Maps to 0.
        min: f64,
        /// Maps to 1.
        max: f64,
    },
}

/// A value and its normalised position in the range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Level {
    /// In the quantity's unit.
    pub value: f64,
    /// In [0, 1].
    pub t: f64,
}

/// The contour of one link.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkContour {
    /// The link's id.
    pub link: String,
    /// The link's value.
    pub level: Level,
    /// For |v| and |a|: the value at each of the link's joints, in [`Body::joints`] order.
    pub joints: Vec<Level>,
}

/// Contour values of a whole mechanism at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct Contour {
    /// What is shown.
    pub quantity: Quantity,
    /// Per body, in [`crate::LoopSystem::bodies`] order.
    pub links: Vec<LinkContour>,
    /// The range's minimum (maps to 0).
    pub min: f64,
    /// The range's maximum (maps to 1).
    pub max: f64,
}

/// Computes the contour of `quantity` over `bodies` at `state` (a force contour has no forces here:
/// see [`contour_of`]; its values are unknown, NaN, and take the middle colour).
pub fn contour(bodies: &[Body], state: &State, quantity: Quantity, range: Range) -> Contour {
    contour_of(bodies, state, quantity, range, None)
}

/// The force each pin of body `b` exerts on it (in [`Body::joints`] order) in the solved `forces`.
fn pin_loads(b: &Body, plan: &ForcePlan, forces: &Forces) -> Vec<f64> {
    b.joints
        .iter()
        .map(|&j| {
            (forces.reactions.iter())
                .filter(|r| r.joint == j && plan.body_name(r.body) == b.name)
                .map(|r| r.force.length())
                .fold(0.0, f64::max)
        })
        .collect()
}

/// [`contour`], with the forces of the state (its plan and solution) for a force contour.
pub fn contour_of(
    bodies: &[Body],
    state: &State,
    quantity: Quantity,
    range: Range,
    forces: Option<(&ForcePlan, &Forces)>,
) -> Contour {
    let rates = |b: &Body| -> (f64, f64) {
        b.reference
            .map(|r| (state.vectors[r].omega, state.vectors[r].alpha))
            .unwrap_or((0.0, 0.0))
    };
    let mut raw: Vec<(f64, Vec<f64>)> = Vec::with_capacity(bodies.len());
    for b in bodies {
        let n = b.joints.len().max(1) as f64;
        let (value, joints) = match quantity {
            Quantity::Omega => (rates(b).0, Vec::new()),
            Quantity::Alpha => (rates(b).1, Vec::new()),
            Quantity::Speed => {
                let mean = b.joints.iter().map(|&j| state.joints[j].v).sum::<glam::DVec2>() / n;
                (
                    mean.length(),
                    b.joints.iter().map(|&j| state.joints[j].v.length()).collect(),
                )
            }
            Quantity::Acceleration => {
                let mean = b.joints.iter().map(|&j| state.joints[j].a).sum::<glam::DVec2>() / n;
                (
                    mean.length(),
                    b.joints.iter().map(|&j| state.joints[j].a.length()).collect(),
                )
            }
            Quantity::Force => match forces {
                Some((plan, f)) => {
                    let joints = pin_loads(b, plan, f);
                    (joints.iter().copied().fold(0.0, f64::max), joints)
                }
                None => (f64::NAN, vec![f64::NAN; b.joints.len()]),
            },
        };
        raw.push((value, joints));
    }
    let (min, max) = match range {
        Range::Fixed { min, max } => (min, max),
        Range::Auto => raw
            .iter()
            .flat_map(|(v, js)| std::iter::once(*v).chain(js.iter().copied()))
            .filter(|x| x.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
                (lo.min(x), hi.max(x))
            }),
    };
    let (min, max) = if min.is_finite() && max.is_finite() {
        (min, max)
    } else {
        (0.0, 0.0)
    };
    let level = |value: f64| Level {
        value,
        t: normalise(value, min, max),
    };
    Contour {
        quantity,
        links: bodies
            .iter()
            .zip(raw)
            .map(|(b, (v, js))| LinkContour {
                link: b.name.clone(),
                level: level(v),
                joints: js.into_iter().map(level).collect(),
            })
            .collect(),
        min,
        max,
    }
}

/// The range of `quantity` over a whole run: the least and greatest value any body (or joint, for
/// |v| and |a|) takes in any of `states`, so that a colour means one value in every frame of it.
/// (0, 0) for no states.
pub fn run_range<'a>(
    bodies: &[Body],
    states: impl IntoIterator<Item = &'a State>,
    quantity: Quantity,
) -> (f64, f64) {
    let (lo, hi) = states
        .into_iter()
        .map(|s| contour(bodies, s, quantity, Range::Auto))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), c| {
            (lo.min(c.min), hi.max(c.max))
        });
    if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 0.0)
    }
}

/// The range of the force contour over a run: every state's forces solved at its time (`states`:
/// state and time), checked by the power balance; a state where they cannot be found (a dead
/// centre) adds nothing. (0, 0) when none has forces.
pub fn force_run_range<'a>(
    bodies: &[Body],
    system: &crate::LoopSystem,
    plan: &ForcePlan,
    states: impl IntoIterator<Item = (&'a State, f64)>,
) -> (f64, f64) {
    let mut f = Forces::default();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (s, t) in states {
        if plan.solve_checked(system, s, t, &mut f).is_ok() {
            let c = contour_of(bodies, s, Quantity::Force, Range::Auto, Some((plan, &f)));
            (lo, hi) = (lo.min(c.min), hi.max(c.max));
        }
    }
    if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 0.0)
    }
}

/// (x − min)/(max − min) clamped to [0, 1]; ½ when the range is empty or x is not finite.
pub fn normalise(x: f64, min: f64, max: f64) -> f64 {
    if !(max > min) || !x.is_finite() {
        return 0.5;
    }
    ((x - min) / (max - min)).clamp(0.0, 1.0)
}

/// A colour map from [0, 1] to sRGB.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum ColourMap {
    /// The paper's scale: blue (lowest) through green and orange to red (highest): hue (1 − t)·240°
    /// at full saturation and value.
    #[default]
    Paper,
    /// Turbo, a perceptual rainbow (dark blue low, dark red high), by its published polynomial fit.
    Turbo,
}

impl ColourMap {
    /// The colour at t ∈ [0, 1] (clamped), as sRGB components in [0, 1].
    pub fn rgb(self, t: f64) -> [f64; 3] {
        let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.5 };
        match self {
            ColourMap::Paper => {
                // HSV with S = V = 1 and hue h = (1 − t)·240°, in sextants of 60°.
                let h = (1.0 - t) * 4.0;
                let x = 1.0 - (h % 2.0 - 1.0).abs();
                match h as u32 {
                    0 => [1.0, x, 0.0],
                    1 => [x, 1.0, 0.0],
                    2 => [0.0, 1.0, x],
                    _ => [0.0, x, 1.0],
                }
            }
            ColourMap::Turbo => {
                let poly = |c: [f64; 6]| {
                    (c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))))).clamp(0.0, 1.0)
                };
                [
                    poly([
                        0.13572138,
                        4.61539260,
                        -42.66032258,
                        132.13108234,
                        -152.94239396,
                        59.28637943,
                    ]),
                    poly([
                        0.09140261,
                        2.19418839,
                        4.84296658,
                        -14.18503333,
                        4.27729857,
                        2.82956604,
                    ]),
                    poly([
                        0.10667330,
                        12.64194608,
                        -60.58204836,
                        110.36276771,
                        -89.90310912,
                        27.34824973,
                    ]),
                ]
            }
        }
    }

    /// The colour as 8-bit sRGB.
    pub fn rgb8(self, t: f64) -> [u8; 3] {
        self.rgb(t).map(|c| (c * 255.0).round() as u8)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_scale_runs_blue_green_orange_red() {
        assert_eq!(ColourMap::Paper.rgb8(0.0), [0, 0, 255]);
        assert_eq!(ColourMap::Paper.rgb8(0.5), [0, 255, 0]);
        assert_eq!(ColourMap::Paper.rgb8(1.0), [255, 0, 0]);
        // Orange: hue 30° at t = 7/8.
        assert_eq!(ColourMap::Paper.rgb8(0.875), [255, 128, 0]);
    }

    #[test]
    fn turbo_runs_from_blue_to_red() {
        // Its ends are near-black; just inside them it is clearly blue and clearly red.
        let lo = ColourMap::Turbo.rgb(0.15);
        let hi = ColourMap::Turbo.rgb(0.9);
        assert!(lo[2] > lo[0] && lo[2] > lo[1], "{lo:?}");
        assert!(hi[0] > hi[1] && hi[0] > hi[2], "{hi:?}");
    }

    #[test]
    fn normalise_clamps_and_handles_an_empty_range() {
        assert_eq!(normalise(5.0, 0.0, 10.0), 0.5);
        assert_eq!(normalise(-5.0, 0.0, 10.0), 0.0);
        assert_eq!(normalise(50.0, 0.0, 10.0), 1.0);
        assert_eq!(normalise(1.0, 1.0, 1.0), 0.5);
        assert_eq!(normalise(f64::NAN, 0.0, 1.0), 0.5);
    }
}
