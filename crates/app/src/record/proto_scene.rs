//! The 3-D scene of a step as Foxglove's own protobuf `foxglove.SceneUpdate` (the types and the
//! schema from Foxglove's SDK crate): the same drawing as the JSON scene update — the links as one
//! line list over the joints, the joints as spheres, the pins' forces as arrows — kept as one
//! message whose positions are rewritten each step, so that encoding a step allocates nothing.

use foxglove::Encode as _;
use foxglove::messages::{
    ArrowPrimitive, Color, Duration, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SceneUpdate,
    SpherePrimitive, Timestamp, Vector3, line_primitive,
};
use glam::DVec2;
use nbar_solver::{Body, LoopSystem, State};

use super::number::COORDINATE_TOLERANCE;

/// The schema of the scene messages: Foxglove's `FileDescriptorSet` of `foxglove.SceneUpdate`.
pub fn scene_descriptor() -> (String, Vec<u8>) {
    match SceneUpdate::get_schema() {
        Some(s) => (s.name, s.data.into_owned()),
        None => ("foxglove.SceneUpdate".into(), Vec::new()),
    }
}

fn color(r: f64, g: f64, b: f64) -> Option<Color> {
    Some(Color { r, g, b, a: 1.0 })
}

/// A pose at `p` turned by `half` (half the angle) about z.
fn pose(p: Vector3, half: f64) -> Option<Pose> {
    Some(Pose {
        position: Some(p),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: half.sin(),
            w: half.cos(),
        }),
    })
}

/// A drawn coordinate: the nearest single-precision number where that is within `tolerance` (as the
/// JSON scene writes it; it also compresses better), else every digit.
fn coordinate(x: f64, tolerance: f64) -> f64 {
    let single = f64::from(x as f32);
    if single.is_finite() && (single - x).abs() <= tolerance {
        single
    } else {
        x
    }
}

/// A mechanism's scene message, rewritten for each step.
#[derive(Debug, Clone)]
pub struct SceneProto {
    update: SceneUpdate,
    tolerance: f64,
    size: f64,
    /// Whether the entity has a line list (some link moves).
    lines: bool,
}

impl SceneProto {
    /// The scene of `system` drawn as `bodies`: a sphere a joint (ground joints grey), a segment a
    /// link and a plate's outline closed.
    pub fn new(system: &LoopSystem, bodies: &[Body]) -> SceneProto {
        let size = system.size();
        let d = 0.03 * size;
        let spheres = (system.joints.iter())
            .map(|j| SpherePrimitive {
                pose: pose(Vector3::default(), 0.0),
                size: Some(Vector3 { x: d, y: d, z: d }),
                color: if j.ground {
                    color(0.45, 0.45, 0.45)
                } else {
                    color(0.9, 0.5, 0.1)
                },
            })
            .collect();
        let mut indices = Vec::new();
        for b in bodies.iter().filter(|b| b.angle.is_some() && b.joints.len() >= 2) {
            let n = b.joints.len();
            for k in 0..if n > 2 { n } else { 1 } {
                indices.extend([b.joints[k] as u32, b.joints[(k + 1) % n] as u32]);
            }
        }
        let lines: Vec<LinePrimitive> = (!indices.is_empty())
            .then(|| LinePrimitive {
                r#type: line_primitive::Type::LineList as i32,
                pose: pose(Vector3::default(), 0.0),
                thickness: 0.01 * size,
                scale_invariant: false,
                points: vec![Point3::default(); system.joints.len()],
                color: color(0.2, 0.4, 0.8),
                colors: Vec::new(),
                indices,
            })
            .into_iter()
            .collect();
        let entity = SceneEntity {
            timestamp: Some(Timestamp::new(0, 0)),
            frame_id: "world".into(),
            id: "mechanism".into(),
            lifetime: Some(Duration::new(0, 0)),
            lines: lines.clone(),
            spheres,
            ..Default::default()
        };
        SceneProto {
            update: SceneUpdate {
                deletions: Vec::new(),
                entities: vec![entity],
            },
            tolerance: COORDINATE_TOLERANCE * size,
            size,
            lines: !lines.is_empty(),
        }
    }

    /// The message of `state` at `log_time_ns`, with each of `arrows` (a tail and the arrow's
    /// vector, already scaled) as a red arrow, appended to `buf`.
    pub fn push(&mut self, buf: &mut Vec<u8>, state: &State, arrows: &[(DVec2, DVec2)], log_time_ns: u64) {
        let (tol, size) = (self.tolerance, self.size);
        let point = |p: DVec2| (coordinate(p.x, tol), coordinate(p.y, tol));
        let Some(e) = self.update.entities.first_mut() else {
            return;
        };
        e.timestamp = Some(Timestamp::new(
            (log_time_ns / 1_000_000_000) as u32,
            (log_time_ns % 1_000_000_000) as u32,
        ));
        for (sphere, s) in e.spheres.iter_mut().zip(&state.joints) {
            if let Some(Pose {
                position: Some(p), ..
            }) = &mut sphere.pose
            {
                (p.x, p.y) = point(s.p);
            }
        }
        if self.lines
            && let Some(l) = e.lines.first_mut()
        {
            for (q, s) in l.points.iter_mut().zip(&state.joints) {
                (q.x, q.y) = point(s.p);
            }
        }
        e.arrows.clear();
        e.arrows.extend(arrows.iter().map(|(from, v)| {
            // The arrow points along +x of its pose: turned about z by the force's angle.
            let (len, half) = (v.length(), 0.5 * v.to_angle());
            let (x, y) = point(*from);
            ArrowPrimitive {
                pose: pose(Vector3 { x, y, z: 0.0 }, half),
                shaft_length: 0.8 * len,
                shaft_diameter: 0.008 * size,
                head_length: 0.2 * len,
                head_diameter: 0.024 * size,
                color: color(0.8, 0.12, 0.12),
            }
        }));
        // A Vec grows as it needs: encoding into it cannot run out of room.
        self.update.encode(buf).unwrap_or_default();
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use foxglove::Decode as _;

    /// A step's message decodes (with the SDK's own decoder) to the joints where the state has
    /// them, within the drawing tolerance, and the links as index pairs of the bodies.
    #[test]
    fn a_scene_decodes_to_the_state_drawn() {
        let m = nbar_solver::Mechanism::from_json(include_str!("../../../../assets/examples/jansen.json"))
            .unwrap();
        let state = m.initial_state().unwrap();
        let bodies = m.system().bodies();
        let mut scene = SceneProto::new(m.system(), &bodies);
        let mut buf = Vec::new();
        let arrow = (DVec2::new(1.0, 2.0), DVec2::new(0.0, 3.0));
        scene.push(&mut buf, &state, &[arrow], 1_500_000_000);
        let back = SceneUpdate::decode(buf.as_slice()).unwrap();
        let e = &back.entities[0];
        assert_eq!(e.timestamp, Some(Timestamp::new(1, 500_000_000)));
        let tol = COORDINATE_TOLERANCE * m.system().size();
        for (s, j) in e.spheres.iter().zip(&state.joints) {
            let p = s.pose.unwrap().position.unwrap();
            assert!((p.x - j.p.x).abs() <= tol && (p.y - j.p.y).abs() <= tol);
        }
        assert_eq!(e.spheres.len(), state.joints.len());
        let links = bodies
            .iter()
            .filter(|b| b.angle.is_some() && b.joints.len() >= 2)
            .count();
        assert!(e.lines[0].indices.len() >= 2 * links);
        let a = e.arrows[0];
        let q = a.pose.unwrap().orientation.unwrap();
        // Turned a quarter turn: +x onto +y.
        assert!(
            (q.z - std::f64::consts::FRAC_PI_4.sin()).abs() < 1e-15 && (a.shaft_length - 2.4).abs() < 1e-15
        );
    }
}
