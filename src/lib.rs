//! `nbar`: the command-line tool of the nbar planar-linkage solver, and the launcher of its
//! sketcher. The commands live in [`cli`]; the binary only calls [`cli::main`].

pub mod cli;
mod safety;
