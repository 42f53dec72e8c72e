//! The inspector: the selected item's live values at the step on show, the selected joint's
//! position and ground flag, the selected link's length, angle,
//! extensibility and driver, the selected slider's driver. Typed values are edits merged per field
//! (dragging a value is one undo step).

use eframe::egui;
use glam::DVec2;
use nbar_solver::DriverSpec;
use nbar_solver::format::{AngleOf, DriverKind, Law, LengthOf, PathOf};

use super::super::command::{Command, DrivenId, Edit};
use super::super::document::{self, Item};
use super::super::state::NbarApp;
use super::super::{blocks, points};
use super::widgets::number;

/// The inspector of the selection.
pub fn show(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>) {
    ui.heading("Inspector");
    let Some(item) = &app.selection else {
        ui.label("Select a joint or link to edit its values.");
        return;
    };
    match item {
        Item::Joint(id) => joint(app, ui, out, id),
        Item::Link(id) => link(app, ui, out, id),
        Item::Slider(id) => slider(app, ui, out, id),
    }
}

/// The selected item's values at the step on show (they follow playback), when the sketch solves.
fn live(app: &NbarApp, ui: &mut egui::Ui, now: Option<String>) {
    if let Some(now) = now {
        ui.label(format!("now (step {}): {now}", app.step()));
    }
}

fn joint(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>, id: &str) {
    let Some(j) = app.doc.sketch.joints.iter().find(|j| j.id == id) else {
        point(app, ui, out, id);
        return;
    };
    ui.label(format!("Joint {id}"));
    live(app, ui, app.joint_now(id));
    let mv = |to: DVec2, field: &str| {
        Command::merged(Edit::MoveJoint { id: id.into(), to }, format!("{field} {id}"))
    };
    number(ui, "x", j.x, out, |x| mv(DVec2::new(x, j.y), "x"));
    number(ui, "y", j.y, out, |y| mv(DVec2::new(j.x, y), "y"));
    let mut ground = j.ground;
    if ui.checkbox(&mut ground, "Ground pivot").changed() {
        out.push(Command::edit(Edit::SetGround {
            id: id.into(),
            ground,
        }));
    }
    // The sketch's dynamics at the joint: its load and springs, and the pin's forces now.
    super::forces::joint(app, ui, out, id);
    if let Some(sl) = app.doc.sketch.sliders.iter().find(|s| s.joint == id) {
        ui.separator();
        slider(app, ui, out, &sl.id);
    }
    end(app, ui, out, id);
}

/// A point that is not a joint (a point of a link, a slider line's point, an end's base): its
/// place, typed like a joint's.
fn point(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>, id: &str) {
    let Some((p, what)) = points::describe(&app.doc.sketch, id) else {
        ui.label(format!("Joint {id} is gone."));
        return;
    };
    ui.label(format!("{id}: {what}"));
    live(app, ui, app.joint_now(id));
    let mv = |to: DVec2, field: &str| {
        Command::merged(Edit::MoveJoint { id: id.into(), to }, format!("{field} {id}"))
    };
    number(ui, "x", p.x, out, |x| mv(DVec2::new(x, p.y), "x"));
    number(ui, "y", p.y, out, |y| mv(DVec2::new(p.x, y), "y"));
}

/// How the free end's driver reads in the menu.
const END_DRIVES: [(&str, Option<DriverKind>); 6] = [
    ("Not driven (its joints are)", None),
    ("Along a line", Some(DriverKind::Line)),
    ("Around a circle", Some(DriverKind::Circle)),
    ("Through points", Some(DriverKind::Points)),
    ("Its angle θ", Some(DriverKind::Angle)),
    ("Its reach r", Some(DriverKind::Length)),
];

/// An open chain's free end: its virtual vector's values, and what drives it (inverse kinematics:
/// a line, a circle, the vector's angle or length — each in place of the chain's joint drivers
/// nearest the end).
fn end(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>, id: &str) {
    let sketch = &app.doc.sketch;
    let drivers = document::effective_drivers(sketch);
    let driver = drivers.iter().find(|d| d.end() == Some(id));
    let has_virtual = app.end_now(id).is_some();
    if !has_virtual && driver.is_none() {
        return;
    }
    ui.separator();
    ui.label(format!(
        "Free end: {} closes its chain",
        nbar_solver::format::virtual_name(id)
    ));
    live(app, ui, app.end_now(id));
    let kind = driver.map(DriverSpec::kind);
    ui.label("The end is driven:");
    for (words, k) in END_DRIVES {
        if ui.radio(kind == k, words).clicked() && kind != k {
            let spec = k.map(|k| Box::new(new_end_driver(sketch, id, k)));
            out.push(Command::edit(Edit::SetDriver {
                driven: DrivenId::End(id.into()),
                driver: spec,
            }));
        }
    }
    if let Some(d) = driver {
        path_fields(ui, out, id, d);
        driver_fields(app, ui, out, DrivenId::End(id.into()), d);
    }
}

/// A new driver of end `id`: a line through it along +x at 1/s; a circle about a point a quarter of
/// its link's length to its left at 1 rad/s; a closed table of four points from it (a diamond a
/// quarter of its link's length across) at 1/s; its angle at 1 rad/s; its length at 0.1/s.
fn new_end_driver(sketch: &nbar_solver::Sketch, id: &str, kind: DriverKind) -> DriverSpec {
    let at = |j: &str| {
        sketch
            .joints
            .iter()
            .find(|x| x.id == j)
            .map(|x| DVec2::new(x.x, x.y))
    };
    let e = at(id).unwrap_or_default();
    let neighbour = (sketch.links.iter())
        .find(|l| l.joints.iter().any(|j| j == id))
        .and_then(|l| l.joints.iter().find(|j| *j != id))
        .and_then(|j| at(j))
        .unwrap_or(e - DVec2::X);
    let q = 0.25 * (e - neighbour).length();
    let (id, of) = (None, PathOf::End(id.into()));
    let law = |rate: f64| Law {
        initial: None,
        rate: Some(rate),
        accel: Some(0.0),
    };
    match kind {
        DriverKind::Points => DriverSpec::Points {
            id,
            of,
            points: [
                DVec2::ZERO,
                DVec2::new(q, q),
                DVec2::new(2.0 * q, 0.0),
                DVec2::new(q, -q),
            ]
            .map(|d| [e.x + d.x, e.y + d.y])
            .to_vec(),
            closed: true,
            law: law(1.0),
        },
        DriverKind::Line => DriverSpec::Line {
            id,
            of,
            start: None,
            angle_deg: 0.0,
            law: law(1.0),
        },
        DriverKind::Circle => {
            let c = e - q * DVec2::X;
            DriverSpec::Circle {
                id,
                of,
                centre: [c.x, c.y],
                radius: None,
                law: law(1.0),
            }
        }
        DriverKind::Angle => DriverSpec::Angle {
            id,
            of: AngleOf::End(end_id(&of)),
            law: law(1.0),
        },
        DriverKind::Length => DriverSpec::Length {
            id,
            of: LengthOf::End(end_id(&of)),
            law: law(0.1),
        },
    }
}

/// The joint id of a sketch's free end.
fn end_id(of: &PathOf) -> String {
    match of {
        PathOf::End(e) | PathOf::Vector(e) => e.clone(),
    }
}

/// A path driver's geometry: a line's direction, a circle's centre.
fn path_fields(ui: &mut egui::Ui, out: &mut Vec<Command>, id: &str, d: &DriverSpec) {
    let set = |n: DriverSpec, field: &str| {
        let edit = Edit::SetDriver {
            driven: DrivenId::End(id.into()),
            driver: Some(Box::new(n)),
        };
        Command::merged(edit, format!("{field} {id}"))
    };
    let with = |change: &dyn Fn(&mut DriverSpec)| {
        let mut n = d.clone();
        change(&mut n);
        n
    };
    match d {
        DriverSpec::Points { points, closed, .. } => {
            ui.label(format!("through {} points (from the file)", points.len()));
            let mut now = *closed;
            if ui.checkbox(&mut now, "closed (round and round)").changed() {
                let n = with(&|n| {
                    if let DriverSpec::Points { closed, .. } = n {
                        *closed = now;
                    }
                });
                out.push(set(n, "closed"));
            }
        }
        DriverSpec::Line { angle_deg, .. } => number(ui, "line at (°)", *angle_deg, out, |x| {
            let n = with(&|n| {
                if let DriverSpec::Line { angle_deg, .. } = n {
                    *angle_deg = x;
                }
            });
            set(n, "line")
        }),
        DriverSpec::Circle { centre: [cx, cy], .. } => {
            let (cx, cy) = (*cx, *cy);
            let moved = |to: [f64; 2]| {
                with(&|n| {
                    if let DriverSpec::Circle { centre, .. } = n {
                        *centre = to;
                    }
                })
            };
            number(ui, "centre x", cx, out, |x| set(moved([x, cy]), "centre x"));
            number(ui, "centre y", cy, out, |y| set(moved([cx, y]), "centre y"));
        }
        DriverSpec::Angle { .. } | DriverSpec::Length { .. } => {}
    }
}

fn link(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>, id: &str) {
    let sketch = &app.doc.sketch;
    let Some(link) = sketch.links.iter().find(|l| l.id == id) else {
        ui.label(format!("Link {id} is gone."));
        return;
    };
    ui.label(format!("Link {id}: {}", link.joints.join("–")));
    live(app, ui, app.link_now(id));
    let pos = |j: &str| {
        sketch
            .joints
            .iter()
            .find(|x| x.id == j)
            .map(|x| DVec2::new(x.x, x.y))
            .unwrap_or_default()
    };
    if let [a, b] = link.joints.as_slice() {
        let len = (pos(b) - pos(a)).length();
        number(ui, "length", len, out, |length| {
            let edit = Edit::SetLinkLength {
                id: id.into(),
                length,
            };
            Command::merged(edit, format!("length {id}"))
        });
        if let Ok(deg) = document::link_angle(sketch, id) {
            number(ui, "angle (°)", deg, out, |degrees| {
                let edit = Edit::SetLinkAngle {
                    id: id.into(),
                    degrees,
                };
                Command::merged(edit, format!("angle {id}"))
            });
        }
        let mut extensible = link.extensible;
        if ui
            .checkbox(&mut extensible, "Length unknown (extensible)")
            .on_hover_text("An actuator or telescoping link: its length is solved (or driven)")
            .changed()
        {
            out.push(Command::edit(Edit::SetExtensible {
                id: id.into(),
                extensible,
            }));
        }
    }
    if !link.extensible {
        super::forces::link(app, ui, out, id);
    }
    if !link.extensible
        && ui
            .button("Add a point")
            .on_hover_text("A coupler point carried by the link: traced and reported like a joint")
            .clicked()
    {
        out.push(Command::edit(Edit::AddPoint { link: id.into() }));
    }
    let drivers = document::effective_drivers(sketch);
    let driver = drivers.iter().find(|d| d.link() == Some(id));
    let mut driven = driver.is_some();
    if ui
        .checkbox(&mut driven, "Driven (angle)")
        .on_hover_text("θ(t) = θ₀ + ωt + ½αt² about the link's ground pivot (else its first joint)")
        .changed()
    {
        let about = link
            .joints
            .iter()
            .find(|j| sketch.joints.iter().any(|x| x.id == **j && x.ground))
            .or(link.joints.first())
            .cloned()
            .unwrap_or_default();
        out.push(Command::edit(Edit::SetDriver {
            driven: DrivenId::Link(id.into()),
            driver: driven.then(|| Box::new(DriverSpec::angle(id, &about, 1.0))),
        }));
    }
    if let Some(d) = driver {
        driver_fields(app, ui, out, DrivenId::Link(id.into()), d);
    }
}

fn slider(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>, id: &str) {
    let Some(sl) = app.doc.sketch.sliders.iter().find(|s| s.id == id) else {
        ui.label(format!("Slider {id} is gone."));
        return;
    };
    ui.label(format!(
        "Slider {id}: {} on {} through {}",
        sl.joint, sl.on, sl.through
    ));
    let drivers = document::effective_drivers(&app.doc.sketch);
    let driver = drivers.iter().find(|d| d.slider() == Some(id));
    let mut driven = driver.is_some();
    if ui.checkbox(&mut driven, "Driven (travel)").changed() {
        out.push(Command::edit(Edit::SetDriver {
            driven: DrivenId::Slider(id.into()),
            driver: driven.then(|| Box::new(document::slider_driver(id, 1.0))),
        }));
    }
    if let Some(d) = driver {
        driver_fields(app, ui, out, DrivenId::Slider(id.into()), d);
    }
    // A prismatic pair between two bodies: a link at the joint translates with the slider.
    for link in blocks::candidates(&app.doc.sketch, id) {
        let mut on = sl.block.as_deref() == Some(link.as_str());
        if ui
            .checkbox(&mut on, format!("{link} is the block (keeps {}'s angle)", sl.on))
            .on_hover_text("A prismatic pair: the link translates along the line without turning")
            .changed()
        {
            out.push(Command::edit(Edit::SetSliderBlock {
                slider: id.into(),
                block: on.then_some(link),
            }));
        }
    }
    if ui.button("Delete slider").clicked() {
        out.push(Command::edit(Edit::Delete(Item::Slider(id.into()))));
    }
}

/// The rate, acceleration and start angle of a driver.
fn driver_fields(app: &NbarApp, ui: &mut egui::Ui, out: &mut Vec<Command>, driven: DrivenId, d: &DriverSpec) {
    let angle = d.kind().is_angular();
    let law = *d.law();
    let rate = law.rate.unwrap_or(if angle { 1.0 } else { 0.0 });
    let accel = law.accel.unwrap_or(0.0);
    let key = match &driven {
        DrivenId::Link(id) | DrivenId::Slider(id) | DrivenId::End(id) => format!("driver {id}"),
    };
    let set = |law: Law| {
        let mut n = d.clone();
        *n.law_mut() = law;
        let edit = Edit::SetDriver {
            driven: driven.clone(),
            driver: Some(Box::new(n)),
        };
        Command::merged(edit, key.clone())
    };
    let (rl, al) = if angle {
        ("ω (rad/s)", "α (rad/s²)")
    } else {
        ("v", "a")
    };
    number(ui, rl, rate, out, |x| set(Law { rate: Some(x), ..law }));
    number(ui, al, accel, out, |x| {
        set(Law {
            accel: Some(x),
            ..law
        })
    });
    if d.kind() == DriverKind::Angle {
        let mut as_sketched = law.initial.is_none();
        if ui.checkbox(&mut as_sketched, "θ₀ as sketched").changed() {
            let initial = (!as_sketched).then(|| sketched_angle(app, d));
            out.push(set(Law { initial, ..law }));
        }
        if let Some(shown) = law.initial {
            number(ui, "θ₀ (°)", shown, out, |x| {
                set(Law {
                    initial: Some(x),
                    ..law
                })
            });
        }
    }
}

/// The sketched angle of a driver's link, degrees.
fn sketched_angle(app: &NbarApp, d: &DriverSpec) -> f64 {
    let s = &app.doc.sketch;
    let pos = |j: &str| s.joints.iter().find(|x| x.id == j).map(|x| DVec2::new(x.x, x.y));
    let link = s.links.iter().find(|l| Some(l.id.as_str()) == d.link());
    let (about, toward) = d.about_toward();
    let about = about
        .map(String::from)
        .or(link.and_then(|l| l.joints.first().cloned()));
    let toward = toward
        .map(String::from)
        .or(link.and_then(|l| l.joints.iter().find(|j| Some(*j) != about.as_ref()).cloned()));
    match (about.and_then(|a| pos(&a)), toward.and_then(|t| pos(&t))) {
        (Some(a), Some(b)) => (b - a).y.atan2((b - a).x).to_degrees(),
        _ => 0.0,
    }
}
