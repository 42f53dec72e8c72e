//! Every edit and action of the sketcher as a value: the canvas, the panels, the menus, the keyboard
//! and the page's hooks push [`Command`]s; [`NbarApp::execute`](super::NbarApp::execute) applies them
//! in one place, at the end of the frame. An [`Edit`] changes the sketch and is one undoable step of
//! the [`Document`](super::document::Document) (which keeps the sketch before it: its inverse).

use glam::DVec2;
use nbar_solver::{DriverSpec, Sketch};

use super::document::{self, Driven, EditError, Item};
use super::run::RunSettings;
use super::series::Plots;
use super::settings::{Settings, Tool};
use super::view::View;
use super::{blocks, dynamics, ends, points};

/// One end of a link being drawn: a joint, or a new joint placed at a point.
#[derive(Debug, Clone, PartialEq)]
pub enum LinkEnd {
    /// An existing joint, by id.
    Joint(String),
    /// A new joint here.
    New(DVec2),
}

/// What a driver acts on, by id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum DrivenId {
    /// A link's angle.
    Link(String),
    /// A slider's travel.
    Slider(String),
    /// An open chain's free end (its virtual vector).
    End(String),
}

impl DrivenId {
    /// Sets its driver in `s` (see [`document::set_driver`] and [`ends::set_end_driver`]).
    fn set(&self, s: &mut Sketch, driver: Option<DriverSpec>) -> Result<(), EditError> {
        match self {
            DrivenId::Link(id) => document::set_driver(s, Driven::Link(id), driver),
            DrivenId::Slider(id) => document::set_driver(s, Driven::Slider(id), driver),
            DrivenId::End(id) => ends::set_end_driver(s, id, driver),
        }
    }
}

/// A change to the sketch: one undoable step.
#[derive(Debug, Clone, PartialEq)]
pub enum Edit {
    /// Place a joint.
    AddJoint {
        /// Where.
        at: DVec2,
    },
    /// Move a joint.
    MoveJoint {
        /// The joint.
        id: String,
        /// Where to.
        to: DVec2,
    },
    /// Draw a binary link (placing the new joints its ends ask for).
    AddLink {
        /// Its first end.
        from: LinkEnd,
        /// Its second end.
        to: LinkEnd,
    },
    /// Make a joint a ground pivot, or free it.
    SetGround {
        /// The joint.
        id: String,
        /// Ground or free.
        ground: bool,
    },
    /// Turn a binary link into a slider.
    MakeSlider {
        /// The link.
        link: String,
    },
    /// Merge three joints into a rigid plate.
    MakePlate {
        /// The joints.
        joints: [String; 3],
    },
    /// Delete a joint, link or slider (with what depends on it).
    Delete(Item),
    /// Set a binary link's length (its free end moves).
    SetLinkLength {
        /// The link.
        id: String,
        /// The length.
        length: f64,
    },
    /// Set a binary link's angle, degrees (its free end turns).
    SetLinkAngle {
        /// The link.
        id: String,
        /// The angle.
        degrees: f64,
    },
    /// Make a binary link's length unknown (an actuator), or rigid.
    SetExtensible {
        /// The link.
        id: String,
        /// Extensible or rigid.
        extensible: bool,
    },
    /// Set a rigid link's mass (0: massless).
    SetMass {
        /// The link.
        link: String,
        /// Its mass.
        mass: f64,
    },
    /// Set the force at a joint (zero: none).
    SetLoad {
        /// The joint.
        joint: String,
        /// The force, `[fx, fy]`.
        force: [f64; 2],
    },
    /// Set a massive link's centre of mass and inertia (`None`: the default).
    SetMassProperties {
        /// The link.
        link: String,
        /// Its centre of mass where it is in the sketch.
        com: Option<[f64; 2]>,
        /// Its moment of inertia about the centre of mass.
        inertia: Option<f64>,
    },
    /// Set the torque on a link (zero: none).
    SetTorque {
        /// The link.
        link: String,
        /// The torque, counter-clockwise positive.
        torque: f64,
    },
    /// Add a spring between two joints, relaxed where they are.
    AddSpring {
        /// One end.
        from: String,
        /// The other end.
        to: String,
    },
    /// Set a spring's stiffness and free length, or remove it (`None`).
    SetSpring {
        /// The spring.
        id: String,
        /// Its stiffness and free length.
        values: Option<(f64, f64)>,
    },
    /// Turn gravity on (straight down, 9.81) or off.
    SetGravity {
        /// On or off.
        on: bool,
    },
    /// Put links on layers (the sketch's `shapes`, for the interference check).
    SetLayers {
        /// (link id, layer from 1).
        layers: Vec<(String, u32)>,
    },
    /// Add a point to a rigid link (a coupler point): nothing is pinned to it, it is traced and
    /// reported like a joint.
    AddPoint {
        /// The link.
        link: String,
    },
    /// Make a link at a slider's joint its block (a prismatic pair between two bodies: the link
    /// translates along the carrier, keeping its angle), or its joint a free pin again.
    SetSliderBlock {
        /// The slider.
        slider: String,
        /// The block (`None`: none).
        block: Option<String>,
    },
    /// Drive a link or slider, or stop driving it.
    SetDriver {
        /// What is driven.
        driven: DrivenId,
        /// The driver (`None`: not driven).
        driver: Option<Box<DriverSpec>>,
    },
}

impl Edit {
    /// Its name in the Edit menu ("Undo move J3").
    pub fn label(&self) -> String {
        match self {
            Edit::AddJoint { .. } => "add joint".into(),
            Edit::MoveJoint { id, .. } => format!("move {id}"),
            Edit::AddLink { .. } => "add link".into(),
            Edit::SetGround { ground: true, .. } => "ground joint".into(),
            Edit::SetGround { ground: false, .. } => "free joint".into(),
            Edit::MakeSlider { .. } => "make slider".into(),
            Edit::MakePlate { .. } => "make plate".into(),
            Edit::Delete(_) => "delete".into(),
            Edit::SetLinkLength { id, .. } => format!("length of {id}"),
            Edit::SetLinkAngle { id, .. } => format!("angle of {id}"),
            Edit::SetExtensible { .. } => "extensible".into(),
            Edit::SetSliderBlock { slider, .. } => format!("block of {slider}"),
            Edit::AddPoint { link } => format!("point of {link}"),
            Edit::SetMass { link, .. } => format!("mass of {link}"),
            Edit::SetLoad { joint, .. } => format!("load at {joint}"),
            Edit::SetMassProperties { link, .. } => format!("centre of mass of {link}"),
            Edit::SetTorque { link, .. } => format!("torque on {link}"),
            Edit::AddSpring { .. } => "add spring".into(),
            Edit::SetSpring { id, values: None } => format!("remove {id}"),
            Edit::SetSpring { id, .. } => format!("spring {id}"),
            Edit::SetGravity { on: true } => "gravity on".into(),
            Edit::SetGravity { on: false } => "gravity off".into(),
            Edit::SetLayers { .. } => "layers".into(),
            Edit::SetDriver {
                driven: DrivenId::Link(id) | DrivenId::Slider(id) | DrivenId::End(id),
                ..
            } => format!("driver of {id}"),
        }
    }

    /// Applies it to `s`; returns the item it made (a joint, link or slider), which the app then
    /// selects. On error `s` may be half-changed: [`Document::edit`](super::document::Document::edit)
    /// applies it to a copy.
    ///
    /// # Errors
    /// When it names an item the sketch does not have, or does not make sense for it.
    pub fn apply(&self, s: &mut Sketch) -> Result<Option<Item>, EditError> {
        match self {
            Edit::AddJoint { at } => Ok(Some(Item::Joint(document::add_joint(s, *at)))),
            Edit::MoveJoint { id, to } => document::move_joint(s, id, *to).map(|()| None),
            Edit::AddLink { from, to } => {
                let mut end = |e: &LinkEnd| match e {
                    LinkEnd::Joint(j) => j.clone(),
                    LinkEnd::New(p) => document::add_joint(s, *p),
                };
                let (a, b) = (end(from), end(to));
                document::add_link(s, &a, &b).map(|id| Some(Item::Link(id)))
            }
            Edit::SetGround { id, ground } => document::set_ground(s, id, *ground).map(|()| None),
            Edit::MakeSlider { link } => document::make_slider(s, link).map(|id| Some(Item::Slider(id))),
            Edit::MakePlate { joints: [a, b, c] } => {
                document::make_plate(s, [a.as_str(), b.as_str(), c.as_str()]).map(|id| Some(Item::Link(id)))
            }
            Edit::Delete(item) => document::delete(s, item).map(|()| {
                // Masses and loads of what is gone go with it.
                dynamics::prune(s);
                None
            }),
            Edit::SetLinkLength { id, length } => document::set_link_length(s, id, *length).map(|()| None),
            Edit::SetLinkAngle { id, degrees } => document::set_link_angle(s, id, *degrees).map(|()| None),
            Edit::SetExtensible { id, extensible } => {
                document::set_extensible(s, id, *extensible).map(|()| None)
            }
            Edit::SetMass { link, mass } => dynamics::set_mass(s, link, *mass).map(|()| None),
            Edit::SetLoad { joint, force } => dynamics::set_load(s, joint, *force).map(|()| None),
            Edit::SetMassProperties { link, com, inertia } => {
                dynamics::set_mass_properties(s, link, *com, *inertia).map(|()| None)
            }
            Edit::SetTorque { link, torque } => dynamics::set_torque(s, link, *torque).map(|()| None),
            Edit::AddSpring { from, to } => dynamics::add_spring(s, from, to).map(|_| None),
            Edit::SetSpring { id, values } => dynamics::set_spring(s, id, *values).map(|()| None),
            Edit::SetGravity { on } => {
                dynamics::set_gravity(s, on.then_some(dynamics::GRAVITY));
                Ok(None)
            }
            Edit::SetLayers { layers } => {
                let shapes = s.shapes.get_or_insert_with(Default::default);
                for (id, layer) in layers {
                    shapes.links.entry(id.clone()).or_default().layer = Some(f64::from(*layer));
                }
                Ok(None)
            }
            Edit::AddPoint { link } => points::add_point(s, link)
                .map(|id| Some(Item::Joint(id)))
                .ok_or_else(|| EditError::Missing {
                    kind: "rigid link",
                    id: link.clone(),
                }),
            Edit::SetSliderBlock { slider, block } => {
                blocks::set_block(s, slider, block.as_deref()).map(|()| None)
            }
            Edit::SetDriver { driven, driver } => driven.set(s, driver.as_deref().cloned()).map(|()| None),
        }
    }
}

/// What an export writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Export {
    /// The canvas as drawn, 1280×800.
    Png,
    /// The run as the canvas shows it, as a looping animated GIF.
    Gif,
    /// The mechanism as drawn, as DXF for fabrication.
    Dxf,
    /// The run, as `nbar simulate --csv` writes it.
    Csv,
    /// The run, as `nbar simulate --mcap` writes it.
    Mcap,
    /// The plotted series.
    PlotCsv,
    /// The design report, one self-contained HTML page (as `nbar report` writes it).
    Report,
}

impl Export {
    /// The export named `name` by the page ("png", "csv", "mcap").
    pub fn named(name: &str) -> Option<Export> {
        match name {
            "png" => Some(Export::Png),
            "gif" => Some(Export::Gif),
            "dxf" => Some(Export::Dxf),
            "csv" => Some(Export::Csv),
            "mcap" => Some(Export::Mcap),
            "plot-csv" => Some(Export::PlotCsv),
            "report" => Some(Export::Report),
            _ => None,
        }
    }
}

/// Everything the user can do.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// Change the sketch (one undoable step; consecutive edits with the same `merge` key — a drag,
    /// a value dragged in a field — are one step).
    Edit {
        /// The change.
        edit: Edit,
        /// Its merge key.
        merge: Option<String>,
    },
    /// End a run of merged edits (the end of a drag).
    EndMerge,
    /// Undo the last step.
    Undo,
    /// Redo the last undone step.
    Redo,
    /// Replace the sketch (File → New, an example, a shared link): one undoable step.
    Open {
        /// The sketch.
        sketch: Box<Sketch>,
        /// Its file.
        path: Option<String>,
        /// The step's name ("open Jansen linkage").
        label: String,
    },
    /// Open a mechanism file's text (a bad one leaves the sketch and says why).
    OpenText {
        /// The file's name or path, as shown.
        name: String,
        /// Its text.
        text: String,
        /// Its path, when the document can be saved back to it.
        path: Option<String>,
    },
    /// Open the sketch a share link's fragment carries.
    OpenShareLink(String),
    /// Ask for a file to open.
    OpenDialog,
    /// Save the sketch to its file (or ask where; always with `ask`).
    Save {
        /// Ask where even when the document has a file.
        ask: bool,
    },
    /// Export the picture, the run or the plot.
    Export(Export),
    /// Copy a link that carries the sketch.
    CopyShareLink,
    /// Restart the run at the current step in the n-th assembly listed there (its configuration,
    /// or another solution of its blocks).
    SwitchConfiguration(usize),
    /// Restart the run at the current step in the next assembly listed there (key C): the
    /// elbow-up and elbow-down arm in turn, the open and crossed four-bar.
    NextConfiguration,
    /// See the mechanism from link `Some(id)` fixed (an inversion), or from the real ground.
    SeeFrom(Option<String>),
    /// Change the settings shown (theme, contours, arrows, ghosts, traces, grid, speed, view).
    Settings(Box<Settings>),
    /// Change the run's schedule: the run is computed again from its start.
    Run(RunSettings),
    /// Change the plotted series or the bottom panel's tab.
    Plots(Plots),
    /// Pick a tool.
    Tool(Tool),
    /// Select an item (or nothing).
    Select(Option<Item>),
    /// Add a joint to the plate tool's picks (the third makes the plate).
    PickForPlate(String),
    /// Delete the selection.
    DeleteSelection,
    /// Play or pause.
    Play(bool),
    /// Serve the run live over the Foxglove WebSocket protocol (desktop), or stop.
    Live(bool),
    /// Put the links on the layers under which the fewest pairs touch over the run.
    SuggestLayers,
    /// Play backwards or forwards.
    Backwards(bool),
    /// Show step k (stops playback).
    Seek(usize),
    /// Step by n (negative: back), stopping playback.
    StepBy(i64),
    /// Set the view.
    View(View),
    /// Fit the view to the whole run at the next frame.
    Fit,
    /// Clear the selection, the plate picks and the drag.
    Escape,
    /// The synthesis window's requests.
    Synthesis(super::synthesis::SynthesisCommand),
}

impl Command {
    /// File → New: an empty sketch, as one undoable step.
    pub fn new_sketch() -> Command {
        Command::Open {
            sketch: Box::new(super::document::Document::empty().sketch),
            path: None,
            label: "new sketch".into(),
        }
    }

    /// An edit that is its own undo step.
    pub fn edit(edit: Edit) -> Command {
        Command::Edit { edit, merge: None }
    }

    /// An edit merged with the previous edit of the same key.
    pub fn merged(edit: Edit, key: impl Into<String>) -> Command {
        Command::Edit {
            edit,
            merge: Some(key.into()),
        }
    }

    /// Whether it changes the sketch, and so is undone by [`Command::Undo`].
    pub fn is_undoable(&self) -> bool {
        matches!(self, Command::Edit { .. } | Command::Open { .. })
    }
}
