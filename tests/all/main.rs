//! The command line's and the workspace's integration tests, one binary (linking one binary instead
//! of one per file is most of the suite's time on two cores): the `nbar` binary end to end (check,
//! simulate, render, report, synthesize, convert, outputs and their safety), the 40-digit references, and the shape of
//! the workspace's code. The CLI fuzz test (`tests/cli_fuzz.rs`) is a binary of its own: it points
//! the process's standard output at /dev/null for its million runs.

mod common;

mod architecture;
mod cli;
mod exports;
mod live;
mod recording;
mod reference;
mod render;
mod report;
mod safety;
mod simulate;
mod synthesize;
