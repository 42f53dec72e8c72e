//! A mechanism file made its loop system: the sketch (links, ground, sliders and blocks, drivers,
//! points, open chains closed by virtual vectors, the loops found in the joint graph) or the loop
//! form (vectors, ties, loops); and a system written back to a file. Reads `format`, builds
//! `system`; never plans or solves.

mod back;
pub(crate) use back::Target;
mod graph;
mod loops;
mod open;
mod points;
mod sketch;
