//! Die-filling measures (docs/spec/physics.md §3, docs/spec/scenarios.md measurement lists).
//! `report::summarise` is the entry point of the run loop.

pub mod air_sensitivity;
pub mod bed;
pub mod critical_velocity;
pub mod die;
pub mod dimensionless;
pub mod fill;
pub mod fines;
pub mod partition;
pub mod report;
pub mod segregation;
