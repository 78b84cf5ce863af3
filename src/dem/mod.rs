//! Soft-sphere DEM: particles, contact laws, neighbour search, time step
//! and the stepper (docs/spec/physics.md §1).
//!
//! The modules form layers; each uses only those of the layers above it
//! (no import circle):
//!
//! 1. `buffers`, `dim`, `material`, `timestep` — leaves;
//! 2. `particles` (dim), `contact` (dim, material), `par` (buffers);
//! 3. `pair_history` (buffers, contact, dim);
//! 4. `neighbour` (buffers, contact, dim, pair_history, par, particles);
//! 5. `world` — the state (dim, material, neighbour, particles, timestep);
//! 6. `step` — the stepper, which advances the world (all of the above).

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
