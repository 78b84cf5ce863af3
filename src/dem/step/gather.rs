//! Stage 4, the gather: each particle sums its pair slots, in the order
//! of its adjacency row (its partners' ids), and then its wall slots, so
//! that its force does not depend on the storage order or the threads;
//! run band by band in the pipeline with the pair stage (see
//! [`crate::dem::par::Bands`]), and in vacuum moving each particle as
//! soon as it is summed.

use super::integrate::FusedMove;
use super::pair::PairSlot;
use super::wall::WallSlot;
use crate::dem::contact::batch::LANES;
use crate::dem::dim::{Angular, Dim, Vector};
use crate::dem::neighbour::Reach;
use crate::dem::par::SharedSlice;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Particles per item of the gather.
pub(super) const GATHER_RUN: usize = 256;

/// Whether particle `i`'s bit is set.
#[inline]
fn marked(bits: &[AtomicU64], i: usize) -> bool {
    bits[i / 64].load(Ordering::Relaxed) & (1 << (i % 64)) != 0
}

/// Force and torque on a body of radius `r` from its adjacency `entries`
/// (pair index × 2, + 1 when the body is the pair's second), summed in
/// their order. Pair k's slot is `slots[k & mask]` (the ring of
/// [`Bands`](crate::dem::par::Bands); `mask` all ones for one slot per pair). With `SKIP`, the
/// pairs whose bit in `live` is clear are
/// passed over (see [`Stepper`](super::Stepper)'s `sparse`). The two variants are separate
/// loops, so that the dense one carries no test.
///
/// # Safety
/// The entries' pairs' slots and live words are written and not being
/// written.
#[inline(always)]
unsafe fn gather_pairs<D: Dim, const SKIP: bool>(
    entries: &[u32],
    slots: &SharedSlice<'_, PairSlot<D>>,
    mask: usize,
    live: &SharedSlice<'_, u32>,
    r: f64,
) -> (D::V, D::A) {
    let mut fs = D::V::ZERO;
    let mut ts = D::A::ZERO;
    for &e in entries {
        let pair = (e >> 1) as usize;
        // SAFETY: (par 4d) the caller's contract (and pair < the list's
        // length).
        if SKIP && unsafe { live.get(pair / LANES) } & (1 << (pair % LANES)) == 0 {
            continue;
        }
        // SAFETY: (par 4d) as above; the ring index is below its length.
        let s = unsafe { slots.get(pair & mask) };
        // +force for the first body, −force for the second: the sign bit
        // flipped by the entry's low bit is exactly the negation, so this
        // is bitwise the branchy sum, without a hard-to-predict branch.
        fs += s.force.flip_sign(u64::from(e & 1) << 63);
        ts += s.moment * (r - s.half_overlap);
    }
    (fs, ts)
}

/// What every sum item of the gather reads and writes: the sums (moved
/// out of the particles for the step), the pair slots in their ring and
/// the live words, the adjacency, the wall slots, and the move that
/// follows each sum when the step is fused.
pub(super) struct Gather<'a, D: Dim> {
    pub(super) forces: SharedSlice<'a, D::V>,
    pub(super) torques: SharedSlice<'a, D::A>,
    pub(super) slots: &'a SharedSlice<'a, PairSlot<D>>,
    pub(super) mask: usize,
    pub(super) live: &'a SharedSlice<'a, u32>,
    /// In the sparse mode (see [`Stepper`](super::Stepper)'s `sparse`),
    /// the particles with a slot this step.
    pub(super) sparse: bool,
    pub(super) touched: &'a [AtomicU64],
    pub(super) radius: &'a [f64],
    pub(super) adjacency: &'a [u32],
    pub(super) adj_offsets: &'a [u32],
    pub(super) wall_offsets: &'a [u32],
    pub(super) wall_slots: &'a [WallSlot<D>],
    pub(super) fused: FusedMove<'a, D>,
    pub(super) reach: Reach,
    /// A moved particle's state is not finite; one passed half the skin.
    pub(super) any_bad: AtomicBool,
    pub(super) any_far: AtomicBool,
}

impl<D: Dim> Gather<'_, D> {
    /// Sum item `k` of the band whose particles start at `particle_start`
    /// and end before `end`: its particles' sums (and, fused, their move).
    ///
    /// # Safety
    /// Run as the band pipeline's sum item k of that band (par 4b, 4d):
    /// every pair of its particles evaluated, no other item touching
    /// their sums or moving state, their slots not being overwritten.
    #[inline(always)]
    pub(super) unsafe fn run(&self, particle_start: usize, end: usize, k: usize) {
        let (slots, live, mask, sparse) = (self.slots, self.live, self.mask, self.sparse);
        let (adjacency, wall_slots, reach) = (self.adjacency, self.wall_slots, self.reach);
        let base = particle_start + k * GATHER_RUN;
        let len = GATHER_RUN.min(end - base);
        // SAFETY: (par 4b) sum item `k` of band `b` is the only item that
        // writes these particles' sums.
        let (forces, torques) = unsafe {
            (
                self.forces.range_mut(base..base + len),
                self.torques.range_mut(base..base + len),
            )
        };
        let radius = &self.radius[base..base + len];
        let adj_offsets = &self.adj_offsets[base..=base + len];
        let wall_offsets = &self.wall_offsets[base..=base + len];
        // With `step`, each particle is moved as soon as it is summed.
        // SAFETY: (par 4b, 4c) every pair of these particles is done
        // (the caller's contract) and no later item reads them (see
        // `motion` in `Stepper::forces`): this item alone touches them now.
        let mut moving = unsafe { self.fused.moving(base, len) };
        let (mut bad, mut far) = (false, false);
        for (k, (f, tq)) in forces.iter_mut().zip(torques.iter_mut()).enumerate() {
            let entries = &adjacency[adj_offsets[k] as usize..adj_offsets[k + 1] as usize];
            // SAFETY: (par 4d) the pairs of these particles are all in
            // bands up to `b`, all done (the caller's contract), and their
            // slots are not overwritten before this item is done (the
            // bands' guards).
            let (mut fs, mut ts) = unsafe {
                if sparse {
                    if marked(self.touched, base + k) {
                        gather_pairs::<D, true>(entries, slots, mask, live, radius[k])
                    } else {
                        // No pair of this particle has a slot: the sum
                        // of nothing, as the loop would leave it.
                        (D::V::ZERO, D::A::ZERO)
                    }
                } else {
                    gather_pairs::<D, false>(entries, slots, mask, live, radius[k])
                }
            };
            let (a, b) = (wall_offsets[k] as usize, wall_offsets[k + 1] as usize);
            for s in &wall_slots[a..b] {
                fs += s.force;
                ts += s.torque;
            }
            *f = fs;
            *tq = ts;
            if let Some(m) = &mut moving
                && k < m.vel.len()
            {
                bad |= m.step.update(
                    (&mut m.vel[k], &mut m.pos[k], &mut m.omega[k]),
                    (fs, ts),
                    (m.inv_mass[k], m.inv_inertia[k]),
                );
                far |= reach.passed(m.ref_pos[k], m.pos[k]);
            }
        }
        if bad {
            self.any_bad.store(true, Ordering::Relaxed);
        }
        if far {
            self.any_far.store(true, Ordering::Relaxed);
        }
    }

    /// Whether a moved particle's state was not finite, and whether one
    /// passed half the skin.
    pub(super) fn found(self) -> (bool, bool) {
        (self.any_bad.into_inner(), self.any_far.into_inner())
    }
}
