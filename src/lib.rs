//! diefill: coupled DEM/CFD simulation of powder die filling.
//!
//! The layers, from the user's side down to the physics (ARCHITECTURE.md
//! has the map; docs/spec/ the model, the scenarios and the interface):
//!
//! | layer | modules |
//! |---|---|
//! | command line | [`cli`] (arguments, exit codes), `main.rs` |
//! | studies | [`reproduce`] (the reference study's chapters), [`sweep`] (parameter sweeps), [`bench`] |
//! | one run | [`simulation`] (the run loop, its stages and observers), [`output`] (run directory, pictures, checkpoints), [`analysis`] (die contents, segregation, M*, the critical velocity) |
//! | physics | [`dem`] (particles, contact laws, neighbour lists, the stepper), [`cfd`] (the gas phase and its coupling), [`geometry`] (walls, the periodic axis) |
//! | the case | [`scenario`] (scenario files and presets → explicit case), [`import`] (the original program's decks), [`case`] (every rule about a case; the typed, valid `Case`), [`presets`] |
//! | checks | [`validation`] (the physics verification suite of `diefill validate` and the tests) |
//!
//! Data flows one way: case file → valid [`case::Case`] →
//! [`dem::world::World`] → stepper, observed by the run loop → run
//! directory.

pub mod analysis;
pub mod bench;
pub mod case;
pub mod cfd;
pub mod cli;
pub mod dem;
pub mod geometry;
pub mod huge_pages;
pub mod import;
pub mod output;
pub mod presets;
pub mod reproduce;
pub mod scenario;
pub mod simulation;
pub mod sweep;
pub mod validation;
