//! Everything written to a run directory (docs/spec/interface.md §"Run directory"):
//! atomic files, the manifest, the summary, CSV observers and checkpoints;
//! and the pictures: `frames` (the run loop's observer: PNG snapshots via
//! `snapshot`, ParaView files via `vtk`, the GIF via `animation`), `plot`
//! (charts with their CSV data), `report` (report.html), drawn with
//! `render` and the bundled `font`; `field` is the extension point for
//! gas-phase maps and grids.

pub mod animation;
pub mod atomic;
pub mod checkpoint;
pub mod csv;
pub mod field;
pub mod font;
pub mod frames;
pub mod manifest;
pub mod plot;
pub mod render;
pub mod report;
pub mod snapshot;
pub mod summary;
#[cfg(test)]
pub(crate) mod testkit;
pub mod vtk;
