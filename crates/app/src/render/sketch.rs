//! The scene of a sketch that does not (yet) make a mechanism: drawn as sketched, without solving,
//! so that a sketch being drawn is seen as it is.

use glam::DVec2;
use nbar_solver::Sketch;

use super::geometry::{away_from_bodies, hull, link_label};
use super::scene::{Bar, Pin, Plate, Scene, SliderBlock, Theme};

/// The scene of a sketch as drawn, for a sketch that does not (yet) make a mechanism: its links as
/// bars and plates and its joints as pins, at their sketched positions, without solving. `unit` sets
/// the line widths (the mechanism's size; the sketch's span when 0).
pub fn sketch_scene(sketch: &Sketch, theme: Theme, unit: f64) -> Scene {
    let at = |id: &str| {
        sketch
            .joints
            .iter()
            .find(|j| j.id == id)
            .map(|j| DVec2::new(j.x, j.y))
    };
    let span = sketch
        .joints
        .iter()
        .map(|j| DVec2::new(j.x, j.y))
        .fold(None, |acc: Option<(DVec2, DVec2)>, p| {
            Some(acc.map_or((p, p), |(lo, hi)| (lo.min(p), hi.max(p))))
        })
        .map_or(1.0, |(lo, hi)| (hi - lo).max_element());
    let unit = if unit > 0.0 {
        unit
    } else if span > 0.0 {
        span
    } else {
        1.0
    };
    let radius = 0.022 * unit;
    let mut scene = Scene {
        theme,
        unit,
        ..Default::default()
    };
    for l in &sketch.links {
        let pts: Vec<DVec2> = l.joints.iter().filter_map(|j| at(j)).collect();
        if !pts.is_empty() {
            scene.links.push(link_label(&l.id, &pts));
        }
        if pts.len() == 2 {
            scene.bars.push(Bar {
                a: pts[0],
                b: pts[1],
                radius,
                from: theme.link(),
                to: theme.link(),
                outline: theme.ink(),
                ramp: None,
            });
        } else if pts.len() > 2 {
            scene.plates.push(Plate {
                corners: hull(pts),
                radius,
                fill: theme.link(),
                outline: theme.ink(),
            });
        }
    }
    for x in &sketch.sliders {
        let base = match &x.through {
            nbar_solver::format::LinePoint::Joint(j) => at(j),
            nbar_solver::format::LinePoint::At([px, py]) => Some(DVec2::new(*px, *py)),
        };
        if let (Some(base), Some(p)) = (base, at(&x.joint)) {
            let dir = match (&x.toward, x.angle_deg) {
                (Some(t), _) => at(t).map_or(DVec2::X, |t| (t - base).normalize_or(DVec2::X)),
                (None, Some(deg)) => DVec2::from_angle(deg.to_radians()),
                (None, None) => DVec2::X,
            };
            let r = (p - base).dot(dir);
            scene.sliders.push(SliderBlock {
                at: p,
                dir,
                half: DVec2::new(0.06 * unit, 0.035 * unit),
                rail: [base - dir * 0.1 * unit, base + dir * (r + 0.15 * unit)],
            });
        }
    }
    let positions: Vec<DVec2> = sketch.joints.iter().map(|j| DVec2::new(j.x, j.y)).collect();
    let index = |id: &str| sketch.joints.iter().position(|j| j.id == id);
    let groups: Vec<Vec<usize>> = sketch
        .links
        .iter()
        .map(|l| l.joints.iter().filter_map(|j| index(j)).collect())
        .collect();
    for (k, j) in sketch.joints.iter().enumerate() {
        scene.pins.push(Pin {
            at: DVec2::new(j.x, j.y),
            radius: radius * 0.55,
            ground: j.ground,
            label: j.id.clone(),
            away: away_from_bodies(k, &positions, &groups),
            point: j.ground && !groups.iter().any(|g| g.contains(&k)),
        });
    }
    scene
}
