//! diefill: coupled DEM/CFD simulation of powder die filling.
//!
//! Data flows one way: case file → validated [`case::Case`] → [`dem::world::World`]
//! → stepper → observers (output, analysis). See ARCHITECTURE.md.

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
