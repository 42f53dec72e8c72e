//! The ground floor: a mechanism file in either form as serde reads and writes it — the sketch
//! (joints, links, sliders, points, ends, drivers), the loop form (vectors and loops), their
//! `dynamics` — with the limits and checks of its numbers and ids. Nothing here plans or solves:
//! `compile` turns a file into a loop system.

mod check;
mod driver;
mod driver_fields;
mod dynamics;
mod file;
mod loops;
mod shapes;
mod sketch;

pub(crate) use check::{MAX_MAGNITUDE, MIN_RELATIVE_LENGTH, MIN_SIZE};
pub(crate) use check::{check_count, check_ids, check_number};
pub(crate) use driver::driver_numbers;
pub use driver::{AngleOf, DriverKind, DriverSpec, Law, LengthOf, PathOf};
pub use driver_fields::{DriverFields, DriverFieldsError};
pub use dynamics::{Attachment, DamperSpec, Dynamics, LoadFrame, LoadSpec, MassSpec, SpringSpec, Table};
pub use file::{MAX_FILE_BYTES, MechanismFile};
pub use loops::{LoopFile, LoopSpec, LoopVector, Origin};
pub(crate) use shapes::check_shapes;
pub use sketch::{
    GROUND, LinePoint, LinkShape, Shapes, Sketch, SketchEnd, SketchJoint, SketchLink, SketchPoint,
    SketchSlider, Tolerances, end_base_name, line_point_name, virtual_name,
};
