//! The solver's integration tests, one binary (linking one binary instead of one per file is most
//! of the suite's time on two cores): each module tests one part of the solver against an
//! independent oracle — closed forms derived in the test, finite differences, a natural-coordinate
//! solver and a Lagrange solver (`common`), the bad-input corpus, published and 40-digit references.
//! The allocation counter (`tests/alloc.rs`) is a binary of its own: it replaces the allocator.

mod common;

mod bad_corpus;
mod bad_input;
mod blocks;
mod cases;
mod centres;
mod differential;
mod files;
mod forces;
mod fuzz_replay;
mod interference;
mod multiloop;
mod open;
mod pairs;
mod points;
mod props;
mod robustness;
mod sensitivity;
mod simulate;
mod sweep;
mod synthesis;
mod template;
mod tolerance;
