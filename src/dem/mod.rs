//! Soft-sphere DEM: particles, contact laws, neighbour search, time step
//! and the stepper (physics.md §1).

mod buffers;
pub mod contact;
pub mod dim;
pub mod material;
pub mod neighbour;
pub mod pair_history;
pub mod par;
pub mod particles;
pub mod step;
pub mod timestep;
pub mod world;
