//! The step's parallel loops: a fixed team of threads ([`Team`], see
//! [`team`] for why not rayon) and the slices that the items of the
//! band pipeline share ([`SharedSlice`], [`Column`]).

pub mod slices;
pub mod team;

pub use slices::{Column, SharedSlice};
pub use team::{Chunks, ChunksMut, Team};

/// Loops shorter than this run on the calling thread: handing a few hundred
/// contacts to other threads costs more than it saves. (The run loop itself
/// executes on a pool worker, so an unsplit parallel loop never wakes the
/// pool.)
pub const PARALLEL_MIN: usize = 2048;

/// The same for the wall loop, whose candidates cost several times a pair's
/// (the wall's proximity and velocity per candidate): the few thousand
/// wall candidates of a die or a benchmark box are worth splitting.
pub const PARALLEL_MIN_WALLS: usize = 256;
