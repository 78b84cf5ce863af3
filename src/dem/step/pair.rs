//! Stage 3: particle–particle contact forces, one slot per listed pair,
//! written by the pair tasks of the band pipeline (see
//! [`crate::dem::par::Bands`]); the touching, non-adhesive pairs through
//! the batched kernel, with their kinematics formed there.

use super::batch::with_batch;
use crate::dem::contact::batch::{Body, LANES, LaneBatch};
use crate::dem::contact::{ContactHistory, ContactKinematics, evaluate};
use crate::dem::dim::{Dim, Vector};
use crate::dem::material::{PairConstants, PairTable};
use crate::dem::neighbour::{NeighbourList, Pair};
use crate::dem::pair_history::{Cursor, REGION, stored};
use crate::dem::par::{Column, SharedSlice};
use crate::dem::particles::Particles;
use crate::geometry::periodic::{PeriodicAxis, separation};
use std::sync::atomic::{AtomicU64, Ordering};

/// One pair's contribution, written by the pair stage and summed by the
/// gather: the force on the first body (the second gets its negative) and
/// the moment n × F_t of the tangential force on the first body about the
/// contact normal. Body k's lever arm from its centre to the contact point
/// is r_k − δ_n/2 along ±n, so its torque is (r_k − δ_n/2) n × F_t for both
/// bodies; the gather forms it with its own radius.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct PairSlot<D: Dim> {
    pub(super) force: D::V,
    pub(super) moment: D::A,
    pub(super) half_overlap: f64,
}

/// Kinematics of the pair (i, j) with separation `d` = x_j − x_i: the unit
/// normal, overlap, and the normal and tangential surface increments over
/// the last step from the half-step velocities. [`LaneBatch`] forms the same
/// for the pairs it takes, operation for operation.
#[inline]
pub(super) fn pair_kinematics<D: Dim>(
    p: &Particles<D>,
    m: &Motion<'_, D>,
    i: usize,
    j: usize,
    d: D::V,
    dt: f64,
    inv_dt: f64,
) -> ContactKinematics<D::V> {
    let (ri, rj) = (p.radius[i], p.radius[j]);
    let reach = ri + rj;
    let dist = d.length_squared().sqrt();
    let overlap = reach - dist;
    let half_overlap = 0.5 * overlap;
    let n = d * (1.0 / dist);
    let (li, lj) = (ri - half_overlap, rj - half_overlap);
    let vci = m.vel[i] + D::cross_av(m.omega[i], n * li);
    let vcj = m.vel[j] + D::cross_av(m.omega[j], n * (-lj));
    let vrel = vci - vcj;
    let vt = vrel - n * vrel.dot(n);
    let (mi, mj) = (p.mass[i], p.mass[j]);
    // R* = ri rj/(ri + rj) and m* = mi mj/(mi + mj) with one division.
    let inv = 1.0 / (reach * (mi + mj));
    ContactKinematics {
        normal: n,
        overlap,
        d_overlap: vrel.dot(n) * dt,
        d_delta_t: vt * dt,
        r_star: ri * rj * (mi + mj) * inv,
        m_star: mi * mj * reach * inv,
        dt,
        inv_dt,
    }
}

/// The moving part of the particles' state, as the pair stage reads it:
/// in vacuum the step's pipeline moves each band's particles right after
/// their sums, while the pairs of later bands, which never read them, are
/// evaluated (see [`Stepper::forces_and_move`](super::Stepper::forces_and_move)).
pub(super) struct Motion<'a, D: Dim> {
    pub(super) pos: Column<'a, D::V>,
    pub(super) vel: Column<'a, D::V>,
    pub(super) omega: Column<'a, D::A>,
}

impl<D: Dim> Clone for Motion<'_, D> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<D: Dim> Copy for Motion<'_, D> {}

impl<'a, D: Dim> Motion<'a, D> {
    /// Of particles that nothing moves meanwhile.
    #[cfg(test)]
    pub(super) fn of(p: &'a Particles<D>) -> Self {
        Motion {
            pos: Column::of(&p.pos),
            vel: Column::of(&p.vel),
            omega: Column::of(&p.omega),
        }
    }

    /// The first `n` particles'.
    #[inline(always)]
    fn prefix(self, n: usize) -> Self {
        Motion {
            pos: self.pos.prefix(n),
            vel: self.vel.prefix(n),
            omega: self.omega.prefix(n),
        }
    }
}

/// The radius and mass of every particle, if all have bitwise the same
/// (a powder of one size and one density, whatever its materials).
pub(super) fn same_body<D: Dim>(p: &Particles<D>) -> Option<Body> {
    let (&radius, &mass) = (p.radius.first()?, p.mass.first()?);
    let all = |a: &[f64], v: f64| a.iter().all(|x| x.to_bits() == v.to_bits());
    (all(&p.radius, radius) && all(&p.mass, mass)).then_some(Body { radius, mass })
}

/// The one material of every particle, if they share one.
fn same_material<D: Dim>(p: &Particles<D>) -> Option<u32> {
    match p.material.split_first() {
        Some((&m, rest)) if rest.iter().all(|&o| o == m) => Some(m),
        _ => None,
    }
}

/// What the particles are made of, as the pair stage's shortcuts need it
/// ([`same_material`], [`same_body`]), looked at once per generation of
/// the lists rather than at every step (at 195,000 particles the two
/// scans read 4 MB a step on one thread, while the other waited). Sizes,
/// masses and materials change only with particles added or removed,
/// which rebuild the lists.
#[derive(Debug, Default)]
pub(super) struct Makeup {
    generation: u64,
    particles: usize,
    pub(super) material: Option<u32>,
    pub(super) body: Option<Body>,
}

impl Makeup {
    /// Renewed if the lists or the particle count changed.
    pub(super) fn of<D: Dim>(&mut self, nl: &NeighbourList<D>, p: &Particles<D>) -> &Self {
        if self.generation != nl.generation() || self.particles != p.len() {
            *self = Makeup {
                generation: nl.generation(),
                particles: p.len(),
                material: same_material(p),
                body: same_body(p),
            };
        }
        debug_assert!(self.material == same_material(p) && self.body == same_body(p));
        self
    }
}

/// Pairs per parallel task of the pair stage: one region of the
/// histories (see [`crate::dem::pair_history`]). A task fills its batch
/// across its chunks of [`LANES`] pairs, so that in a loose powder, with a
/// few touching pairs per chunk, the kernel still runs on full batches
/// (one per chunk left it mostly padding).
pub(super) const TASK_PAIRS: usize = REGION;

/// Pairs per band of the pair stage (a power of two and a multiple of
/// [`TASK_PAIRS`]).
pub(super) const BAND_PAIRS: usize = 16 * TASK_PAIRS;

/// A lane's task-local pair, whether its contact was active, and the
/// place of its new record, in one `u32` of [`LaneBatch::index`] (pair and
/// place are below [`TASK_PAIRS`]).
#[inline(always)]
fn lane_index(k: usize, active: bool, place: usize) -> u32 {
    debug_assert!(k < 1 << 15 && place < 1 << 16);
    (place << 16 | usize::from(active) << 15 | k) as u32
}

/// The pair, was-active flag and place that [`lane_index`] packed.
#[inline(always)]
fn lane_parts(index: u32) -> (usize, bool, usize) {
    let k = (index & 0x7fff) as usize;
    (k, index & 1 << 15 != 0, (index >> 16) as usize)
}

/// Evaluate the batch of touching pairs and write each lane's record
/// (through `cursor`) and slot (`records` and `slots` as the lanes'
/// [`lane_index`]); empties it.
#[inline]
fn finish_pairs<D: Dim>(
    batch: &mut LaneBatch,
    dt: f64,
    inv_dt: f64,
    cursor: &mut Cursor<D::V>,
    records: &mut [ContactHistory<D::V>],
    slots: &mut [PairSlot<D>],
) {
    batch.run_pairs::<D::V>(dt, inv_dt);
    for l in 0..batch.len {
        let (k, was_active, place) = lane_parts(batch.index[l]);
        let half_overlap = batch.aux[l];
        if batch.overlap(l) > 0.0 {
            // Touching (a contact that forms now started from a fresh
            // history, as in `evaluate`): every field is this step's.
            let h = cursor.write(records, place);
            h.active = true;
            h.peeled = false;
            batch.history(l, h);
            slots[k] = PairSlot {
                force: batch.forces::<D::V>(l).0,
                moment: D::ang_from3(batch.moment(l)),
                half_overlap,
            };
        } else {
            // Apart: the contact breaks or never formed. An active
            // history is reset and an inactive one left as it is, the
            // default, whatever else it held, so it is not carried here.
            let kin = batch.kinematics::<D::V>(l);
            let mut h = ContactHistory {
                active: was_active,
                ..Default::default()
            };
            let cf = evaluate(&kin, &batch.constants(l), &mut h);
            *cursor.write(records, place) = h;
            slots[k] = PairSlot {
                force: cf.on_first,
                moment: D::cross_vv(kin.normal, cf.tangential_on_first),
                half_overlap,
            };
        }
    }
    batch.len = 0;
}

/// One task's batch, pairs, records, slots and live words.
type TaskArgs<'a, D> = (
    &'a mut LaneBatch,
    &'a [Pair],
    &'a mut [ContactHistory<<D as Dim>::V>],
    &'a mut [PairSlot<D>],
    &'a mut [u32],
);

/// What every task of the pair stage reads.
pub(super) struct PairStage<'a, D: Dim> {
    pub(super) p: &'a Particles<D>,
    pub(super) table: &'a PairTable,
    pub(super) periodic: &'a Option<PeriodicAxis>,
    /// The one set of pair constants (one particle material).
    pub(super) uniform: Option<&'a PairConstants>,
    /// The one size and density (a monodisperse powder).
    pub(super) body: Option<Body>,
    pub(super) touched: &'a [AtomicU64],
    pub(super) dt: f64,
    pub(super) inv_dt: f64,
}

impl<D: Dim> PairStage<'_, D> {
    /// One task: the pairs of one region, their records (updated in place
    /// through a [`Cursor`]), slots and live words, in the sparse mode or
    /// not (`SPARSE`, a constant so that it is not tested per pair), with
    /// the particles' moving state read through `motion`.
    #[inline(always)]
    fn task<const SPARSE: bool>(&self, motion: Motion<'_, D>, args: TaskArgs<'_, D>) {
        let (batch, pairs, records, slots, live) = args;
        let sparse = SPARSE;
        let (p, periodic, body) = (self.p, self.periodic, self.body);
        let (dt, inv_dt) = (self.dt, self.inv_dt);
        // The task's and the particles' arrays as local slices of one
        // length each: then the checks of `pairs[k]`, `pos[i]` and `pos[j]`
        // cover every other array's (as captures, their lengths were
        // reloaded and checked again after each store).
        let m = pairs.len();
        let (records, slots) = (&mut records[..m], &mut slots[..m]);
        let n = p.radius.len();
        let (radius, mass) = (&p.radius[..n], &p.mass[..n]);
        let motion = motion.prefix(n);
        let Motion { pos, vel, omega } = motion;
        let fresh = ContactHistory::<D::V>::default();
        let old = stored(live);
        let mut cursor = Cursor::new(m, old);
        for (c, word) in live.iter_mut().enumerate() {
            // A pair whose bit is clear has no record: it was apart and
            // inactive at the last step, and it is inactive now, without
            // reading anything (in a loose powder that read was the
            // loop's largest cost).
            let before = *word;
            let chunk = c * LANES..((c + 1) * LANES).min(m);
            let lanes = lanes_of(chunk.len());
            // Few pairs touch (sparse): which of the chunk's do, in one
            // pass without a branch (one test with its branches per pair
            // was most of the loop's work), then only those and the ones
            // with records. Most touch: each is tested as it comes.
            let near = if !sparse {
                lanes
            } else {
                match (periodic, body) {
                    (None, Some(b)) => near_mask(&pairs[chunk.clone()], |q| {
                        let d = pos[q.second as usize] - pos[q.first as usize];
                        (d, b.radius + b.radius)
                    }),
                    _ => near_mask(&pairs[chunk.clone()], |q| {
                        let (i, j) = (q.first as usize, q.second as usize);
                        (separation(periodic, pos[i], pos[j]), radius[i] + radius[j])
                    }),
                }
            };
            let mut todo = near | (before & lanes);
            let mut written = 0u32;
            while todo != 0 {
                let l = todo.trailing_zeros() as usize;
                todo &= todo - 1;
                let bit = 1u32 << l;
                let k = chunk.start + l;
                let q = pairs[k];
                let (i, j) = (q.first as usize, q.second as usize);
                let d = separation(periodic, pos[i], pos[j]);
                let (ri, rj) = (radius[i], radius[j]);
                let far = if sparse {
                    near & bit == 0
                } else {
                    let reach = ri + rj;
                    d.length_squared() > reach * reach
                };
                let h = if before & bit != 0 {
                    &records[cursor.next_read()]
                } else {
                    &fresh
                };
                if far && !h.active {
                    if !sparse {
                        slots[k] = PairSlot::default();
                    }
                    continue;
                }
                written |= bit;
                if sparse {
                    mark(self.touched, i);
                    mark(self.touched, j);
                }
                let place = cursor.next_place();
                let pc = match self.uniform {
                    Some(pc) => pc,
                    None => self
                        .table
                        .particle_particle(p.material[i] as usize, p.material[j] as usize),
                };
                if pc.adhesive() {
                    let kin = pair_kinematics::<D>(p, &motion, i, j, d, dt, inv_dt);
                    let mut h = *h;
                    let cf = evaluate(&kin, pc, &mut h);
                    // Ahead of the batch's pending records (only with
                    // several materials, some adhesive, are there any
                    // here), which the cursor allows.
                    *cursor.write(records, place) = h;
                    slots[k] = PairSlot {
                        force: cf.on_first,
                        moment: D::cross_vv(kin.normal, cf.tangential_on_first),
                        half_overlap: 0.5 * kin.overlap,
                    };
                    continue;
                }
                batch.push_pair(
                    lane_index(k, h.active, place),
                    d,
                    [vel[i], vel[j]],
                    [D::ang_to3(omega[i]), D::ang_to3(omega[j])],
                    [ri, rj],
                    [mass[i], mass[j]],
                    pc,
                    h,
                );
                if batch.is_full() {
                    finish_pairs::<D>(batch, dt, inv_dt, &mut cursor, records, slots);
                }
            }
            *word = written;
        }
        finish_pairs::<D>(batch, dt, inv_dt, &mut cursor, records, slots);
        cursor.finish(records);
    }
}

/// What every pair task of the pipeline reads and writes: the stage, the
/// pair list, the records, the ring of slots and the live words (the last
/// two shared with the gather), and the particles' moving state as the
/// pairs read it.
pub(super) struct PairTasks<'a, D: Dim> {
    pub(super) stage: PairStage<'a, D>,
    pub(super) pairs: &'a [Pair],
    pub(super) records: SharedSlice<'a, ContactHistory<D::V>>,
    pub(super) slots: &'a SharedSlice<'a, PairSlot<D>>,
    pub(super) mask: usize,
    pub(super) live: &'a SharedSlice<'a, u32>,
    /// The one set of constants the batch holds for every pair (one
    /// material, not adhesive; see [`LaneBatch::use_constants`]).
    pub(super) batch_constants: Option<&'a PairConstants>,
    pub(super) sparse: bool,
    pub(super) motion: Motion<'a, D>,
}

impl<D: Dim> PairTasks<'_, D> {
    /// Pair task `k` of the band whose pairs start at `pair_start` and end
    /// before `end`: one region of the histories.
    ///
    /// # Safety
    /// Run as the band pipeline's pair task k of that band (par 4a, 4d):
    /// no other item touching its records, live words or slots, no sum
    /// still to read those slots.
    #[inline(always)]
    pub(super) unsafe fn run(&self, pair_start: usize, end: usize, k: usize) {
        let (stage, motion, sparse, mask) = (&self.stage, self.motion, self.sparse, self.mask);
        let from = pair_start + k * TASK_PAIRS;
        let to = (from + TASK_PAIRS).min(end);
        // A band starts at a region's start, so each task is one
        // region of the histories.
        debug_assert!(pair_start.is_multiple_of(TASK_PAIRS));
        // SAFETY: (par 4a, 4d) task `k` of band `b` is the only item that
        // touches these pairs' records and live words, and these slots are
        // read only by sums of bands up to `b`, which run after this
        // item is done, or by sums that read pairs a ring's length
        // earlier, which the pipeline waited for.
        let (records, slots, live) = unsafe {
            (
                self.records.range_mut(from..to),
                self.slots
                    .range_mut(from & mask..(from & mask) + (to - from)),
                self.live.range_mut(from / LANES..to.div_ceil(LANES)),
            )
        };
        with_batch(self.batch_constants, stage.body, |batch| {
            let args = (batch, &self.pairs[from..to], records, slots, live);
            if sparse {
                stage.task::<true>(motion, args);
            } else {
                stage.task::<false>(motion, args);
            }
        });
    }
}

/// The low `n` bits (`n` ≤ [`LANES`], at most 32).
#[inline]
fn lanes_of(n: usize) -> u32 {
    debug_assert!(n <= LANES && LANES <= 32);
    ((1u64 << n) - 1) as u32
}

/// Bit l set when pair l of `pairs` may touch: `sep` gives its separation
/// x_j − x_i and the sum of its radii, and the pair is near unless
/// |d|² > reach² (so a NaN separation counts as near, to be evaluated and
/// caught). The same test as one branch per pair, bit for bit.
#[inline(always)]
fn near_mask<V: Vector>(pairs: &[Pair], sep: impl Fn(Pair) -> (V, f64)) -> u32 {
    let mut far = 0;
    for (l, &q) in pairs.iter().enumerate() {
        let (d, reach) = sep(q);
        far |= u32::from(d.length_squared() > reach * reach) << l;
    }
    !far & lanes_of(pairs.len())
}

/// Set particle `i`'s bit. Bits are only ever set within a stage, so the
/// result does not depend on the order in which threads set them.
#[inline]
fn mark(bits: &[AtomicU64], i: usize) {
    bits[i / 64].fetch_or(1 << (i % 64), Ordering::Relaxed);
}
