//! The step's parallel loops: a fixed team of threads ([`Team`], see
//! [`team`] for why not rayon) and the band pipeline ([`bands`]) that runs
//! the pair stage and the gather on it as one loop, with the slices its
//! items share ([`SharedSlice`], [`Column`]).
//!
//! Nothing here knows about particles or contacts: the stepper
//! ([`crate::dem::step`]) says what an item computes, this module when it
//! may run and what it may touch.
//!
//! # Soundness
//!
//! This module holds the crate's shared-memory `unsafe`: raw slices that
//! several threads of one loop write and read at once. The argument is
//! made here, once; every such `unsafe` block names the rule it rests on
//! (`SAFETY: (par N)`).
//!
//! **(par 1) An item runs once, on one thread.** A team loop of n items
//! is claimed through one atomic word (generation, claim count, next
//! claim): a successful compare-exchange hands out claim `next` exactly
//! once, and a word loaded for one loop can never claim in the next,
//! since every loop changes the generation. The loop's body (the `Job`
//! pointer) is written while no claim of any loop is open, before the
//! claim word is published with a SeqCst store, and read only under a
//! claim, after an acquiring compare-exchange; so it is never read once
//! its loop has returned, and the lifetime erased for the members is
//! never outlived.
//!
//! **(par 2) A loop's writes are seen by what follows it.** Each claim,
//! when done, adds to `done` with Release ordering; the caller returns
//! only after loading `done == claims` with Acquire. So everything the
//! items wrote happens-before the caller's next statement, and no item
//! runs after it: borrows handed to a loop's body end with the call.
//!
//! **(par 3) Chunks are disjoint.** [`ChunksMut`] cuts one `&mut [T]`
//! into chunks, and [`Team::for_chunks`] takes chunk c only in item c,
//! which runs once (par 1): no two live `&mut` overlap, which is what
//! `&mut [T]: Send` permits.
//!
//! **(par 4) The band schedule keeps writers and readers apart.** The
//! pipeline's items reach any part of a slice through [`SharedSlice`]
//! and [`Column`]. Each access is sound because the schedule of
//! `Bands` ([`bands`]) gives every element at most one writer at a time and no
//! reader while it is written:
//!
//! - a. pair task k of band b is the only item that writes its pairs'
//!   records and live words (a region of the histories each) and their
//!   ring slots (a region's run of the ring, which never wraps: the ring
//!   is a power of two and a multiple of a region);
//! - b. sum item k of band b is the only item that writes its particles'
//!   force and torque and, when the step moves them, their position,
//!   velocity and spin;
//! - c. the bands rest on the pairs' order by lower storage index (a list
//!   in any other order is one band): a pair of band b joins particles at
//!   or after band b's first particle, which no sum of an earlier band
//!   moves, and the sums of band b and later bands wait for every pair
//!   task up to band b (par 5) before they move any;
//! - d. a sum of band b reads the slots and live words of pairs of bands
//!   up to b only, every pair of its particles lying there, after waiting
//!   for them (par 5); a pair task overwrites pair k's ring slot
//!   (k & mask) only after every band whose sums read a pair a ring's
//!   length earlier is summed (its `guard`), and those sums waited for
//!   that pair's task: no slot is overwritten before it is read, nor
//!   written by two tasks at once.
//!
//! **(par 5) Waiting orders the handover.** An item says it is done with
//! a SeqCst `fetch_add` on its band's counter after its last write; a
//! waiting item reads the counters and the `ready` counts with SeqCst
//! loads, and a thread that advances `ready` does so with a SeqCst
//! compare-exchange after such a load. Release–acquire is transitive
//! along this chain (the item's writes, its `fetch_add`, the advancing
//! thread's load and compare-exchange, the waiter's load), so every write
//! of the items waited for happens-before the waiter's accesses. The
//! `failed` flag is Relaxed: it only ends a wait (the step is abandoned
//! and the panic raised by the team), it never hands data over.
//!
//! A [`Column`] never forms a reference to the whole slice, only to each
//! element it reads, so a write elsewhere in the slice by another item
//! aliases no live reference.

pub mod bands;
pub mod slices;
pub mod team;

pub(crate) use bands::{BandProgress, Bands, Listing, Pipeline};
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
