//! The points of a sketch that are not its joints but are drawn and picked like them: points of
//! links (`points`), the points slider lines pass through (`<slider>.line`) and the bases of
//! free ends given by coordinates (`<end>.base`). Moving one moves what the file holds.

use glam::DVec2;
use nbar_solver::{
    Sketch, format::LinePoint, format::SketchPoint, format::end_base_name, format::line_point_name,
};

/// Adds a point to link `link` (a coupler point): beside the link's first edge, a quarter of its
/// length to the left of its middle, so that it is off the line and a plate shows; returns its id
/// (`P1`, `P2`, … free among the joints and points), or `None` for no such rigid link.
pub fn add_point(s: &mut Sketch, link: &str) -> Option<String> {
    let l = s
        .links
        .iter()
        .find(|l| l.id == link && !l.extensible && !l.ground)?;
    let at = |j: &str| s.joints.iter().find(|x| x.id == j).map(|x| DVec2::new(x.x, x.y));
    let (a, b) = (at(l.joints.first()?)?, at(l.joints.get(1)?)?);
    let p = 0.5 * (a + b) + 0.25 * (b - a).perp();
    let taken = |id: &str| s.joints.iter().any(|j| j.id == id) || s.points.iter().any(|q| q.id == id);
    let id = (1..).map(|k| format!("P{k}")).find(|id| !taken(id))?;
    s.points.push(SketchPoint {
        id: id.clone(),
        on: link.into(),
        x: p.x,
        y: p.y,
    });
    Some(id)
}

/// Where point `id` is in the sketch and what it is ("point of L3", "line point of slider s",
/// "base of end E"), if it is one of these.
pub fn describe(s: &Sketch, id: &str) -> Option<(DVec2, String)> {
    if let Some(p) = s.points.iter().find(|p| p.id == id) {
        return Some((DVec2::new(p.x, p.y), format!("point of {}", p.on)));
    }
    for sl in &s.sliders {
        if let LinePoint::At([x, y]) = sl.through
            && line_point_name(&sl.id) == id
        {
            return Some((
                DVec2::new(x, y),
                format!("the point slider {}'s line passes through", sl.id),
            ));
        }
    }
    for e in &s.ends {
        if let Some(LinePoint::At([x, y])) = e.from
            && end_base_name(&e.joint) == id
        {
            return Some((DVec2::new(x, y), format!("the base of free end {}", e.joint)));
        }
    }
    None
}

/// Moves point `id` to `to` if it is one of these; `false` when it is none (a joint, or unknown).
pub fn move_point(s: &mut Sketch, id: &str, to: DVec2) -> bool {
    if let Some(p) = s.points.iter_mut().find(|p| p.id == id) {
        (p.x, p.y) = (to.x, to.y);
        return true;
    }
    if let Some(sl) =
        (s.sliders.iter_mut()).find(|x| line_point_name(&x.id) == id && matches!(x.through, LinePoint::At(_)))
    {
        sl.through = LinePoint::At([to.x, to.y]);
        return true;
    }
    if let Some(e) = (s.ends.iter_mut())
        .find(|e| end_base_name(&e.joint) == id && matches!(e.from, Some(LinePoint::At(_))))
    {
        e.from = Some(LinePoint::At([to.x, to.y]));
        return true;
    }
    false
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_point_added_to_a_link_rides_on_it() {
        let mut s = Sketch::default_four_bar();
        assert_eq!(add_point(&mut s, "L3").as_deref(), Some("P1"));
        assert_eq!(add_point(&mut s, "L3").as_deref(), Some("P2"));
        assert_eq!(add_point(&mut s, "nope"), None);
        let m = nbar_solver::Mechanism::from_sketch(&s).unwrap();
        assert!(m.system().joint_index("P2").is_some());
    }

    #[test]
    fn points_slot_points_and_bases_move_where_the_file_holds_them() {
        let mut s: Sketch =
            serde_json::from_str(include_str!("../../../../assets/examples/coupler-point.json")).unwrap();
        assert!(move_point(&mut s, "P", DVec2::new(3.0, 5.0)));
        assert_eq!((s.points[0].x, s.points[0].y), (3.0, 5.0));
        assert!(
            !move_point(&mut s, "A", DVec2::ZERO),
            "a joint is not one of these"
        );
        let mut s: Sketch = serde_json::from_str(include_str!(
            "../../../../assets/examples/offset-slider-crank.json"
        ))
        .unwrap();
        let id = s
            .sliders
            .iter()
            .find(|x| matches!(x.through, LinePoint::At(_)))
            .map(|x| x.id.clone());
        if let Some(id) = id {
            assert!(move_point(&mut s, &line_point_name(&id), DVec2::new(1.0, 2.0)));
            let sl = s.sliders.iter().find(|x| x.id == id).unwrap();
            assert_eq!(sl.through, LinePoint::At([1.0, 2.0]));
        }
    }
}
