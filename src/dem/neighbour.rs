//! Neighbour search: linked cells with a Verlet skin.
//!
//! Candidate pairs are those whose surfaces are closer than the skin; the
//! list is rebuilt when the largest particle displacement since the last
//! build, or the largest wall displacement, exceeds half the skin (then no
//! pair can have come into contact unseen). Cells are at least one
//! cut-off (largest diameter + skin) wide, so the 3^D surrounding cells hold
//! every candidate. Wall candidates are culled at the same rebuilds.
//!
//! Every rebuild first puts the particle storage in cell order, so that
//! particles near in space are near in memory, and sorts the pairs by
//! storage index. The contact histories are carried over by key: both
//! lists are keyed by storage indices after the reordering (the old list's
//! indices mapped through it), so a key names the same two particles in
//! both and a history follows its pair (for the pairs, each old record's
//! key is looked up in the new list, see [`PairHistories::carry_into`];
//! for the walls, the two lists are merged). Each
//! particle's contacts are gathered in the order of the partners' ids — so
//! the forces depend on neither the storage order nor the thread count.
//! The rebuild's passes run in parallel, each writing outputs whose places
//! are known before it starts (see `build_pairs`), so the lists are the
//! same for any thread count. Buffers are reused between rebuilds, so a
//! rebuild allocates only when a list outgrows its previous capacity.

use crate::dem::buffers::reserve_total;
use crate::dem::contact::ContactHistory;
use crate::dem::dim::{Dim, Vector};
use crate::dem::pair_history::PairHistories;
use crate::dem::particles::Particles;
use crate::geometry::periodic::{PeriodicAxis, separation};
use crate::geometry::wall::Wall;
use linked_cells::{LinkedCells, candidate_runs};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

mod linked_cells;
#[cfg(test)]
mod tests;

/// A candidate particle pair: storage indices, `first` having the lower id.
/// Its key (lower id, higher id) is read from the ids when needed: the pair
/// loop streams this list every step, so it holds only what the loop reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Pair {
    pub first: u32,
    pub second: u32,
}

impl Pair {
    /// (lower id, higher id).
    pub fn key<D: Dim>(&self, p: &Particles<D>) -> (u64, u64) {
        (p.id[self.first as usize], p.id[self.second as usize])
    }
}

/// A candidate particle–wall pair; its key is (particle id, wall index).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct WallPair {
    pub particle: u32,
    pub wall: u32,
}

impl WallPair {
    /// (particle id, wall index).
    pub fn key<D: Dim>(&self, p: &Particles<D>) -> (u64, u32) {
        (p.id[self.particle as usize], self.wall)
    }
}

/// Entry of a particle's adjacency: pair index and whether the particle is
/// the pair's second body.
pub type AdjEntry = u32;

/// Which version of the lists a [`NeighbourList`] holds: a number no other
/// list in the process has had, renewed at every rebuild, and fresh for a
/// clone or a list read from a checkpoint. The stepper plans its pair
/// stage for the lists at hand (see `Bands` in [`crate::dem::par`]);
/// this stamp says whether they are still the lists it planned for.
#[derive(Debug)]
pub struct Generation(u64);

impl Generation {
    fn fresh() -> Self {
        use std::sync::atomic::{AtomicU64, Ordering};
        static NEXT: AtomicU64 = AtomicU64::new(1);
        Generation(NEXT.fetch_add(1, Ordering::Relaxed))
    }

    /// The stamp's value, to compare with a later one.
    pub fn value(&self) -> u64 {
        self.0
    }
}

impl Default for Generation {
    fn default() -> Self {
        Generation::fresh()
    }
}

impl Clone for Generation {
    /// A clone is a list of its own: notes taken on the original do not
    /// carry over to it.
    fn clone(&self) -> Self {
        Generation::fresh()
    }
}

/// Half the skin, squared, and the periodic axis: whether a particle moved
/// more than half the skin from where it was at the last rebuild.
#[derive(Debug, Clone, Copy)]
pub struct Reach {
    half2: f64,
    periodic: Option<PeriodicAxis>,
}

impl Reach {
    /// From `r` (its place at the rebuild) to `x` (a NaN never passes, as
    /// the step reports it anyway).
    #[inline(always)]
    pub fn passed<V: Vector>(&self, r: V, x: V) -> bool {
        separation(&self.periodic, r, x).length_squared() > self.half2
    }
}

#[derive(Debug, Clone)]
struct Scratch<D: Dim> {
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    cursor: Vec<u32>,
    sorted: Vec<u32>,
    pairs: Vec<Pair>,
    pair_hist: PairHistories<D::V>,
    walls: Vec<WallPair>,
    wall_hist: Vec<ContactHistory<D::V>>,
    /// Each particle's storage index after this rebuild's reordering, by
    /// its index before it (the inverse of `sorted`'s permutation).
    new_index: Vec<u32>,
    /// The old wall list's keys (see [`wall_key`]) in the new storage
    /// order, each with its entry's index in the old list, sorted by key.
    old_wall_keys: Vec<(u64, u32)>,
    /// Scratch of [`PairHistories::carry_into`].
    targets: Vec<u32>,
    sources: Vec<u32>,
    /// Per particle i, two words: bit c of the first set when its
    /// candidate c (see [`NeighbourList::build_pairs`]) is near, of the
    /// second when that candidate's id is below i's.
    near_bits: Vec<(u64, u64)>,
    /// CSR offsets of the particles' pairs in the new list.
    pair_offsets: Vec<u32>,
    /// Per particle, bit w set when wall w is a candidate (at most 64
    /// walls; more are searched serially).
    near_walls: Vec<u64>,
    /// Entries already moved while permuting the particles (one bit each,
    /// for each of the two groups of arrays permuted in parallel).
    seen: Vec<u64>,
}

impl<D: Dim> Default for Scratch<D> {
    fn default() -> Self {
        Scratch {
            cell_of: vec![],
            cell_start: vec![],
            cursor: vec![],
            sorted: vec![],
            pairs: vec![],
            pair_hist: PairHistories::default(),
            walls: vec![],
            wall_hist: vec![],
            new_index: vec![],
            old_wall_keys: vec![],
            targets: vec![],
            sources: vec![],
            near_bits: vec![],
            pair_offsets: vec![],
            near_walls: vec![],
            seen: vec![],
        }
    }
}

impl LinkedCells {
    /// Bucket the particles by cell: `cell_of`, the CSR `cell_start` and
    /// `sorted` (storage indices by cell, in storage order within a cell).
    fn bucket<D: Dim>(&self, p: &Particles<D>, s: &mut Scratch<D>) {
        let n = p.len();
        let total = self.total();
        s.cell_of.clear();
        s.cell_start.clear();
        s.cell_start.resize(total + 1, 0);
        for x in &p.pos {
            let ci = self.index(self.coords(*x));
            s.cell_of.push(ci as u32);
            s.cell_start[ci + 1] += 1;
        }
        running_sum(&mut s.cell_start);
        s.sorted.clear();
        s.sorted.resize(n, 0);
        s.cursor.clear();
        s.cursor.extend_from_slice(&s.cell_start);
        for i in 0..n {
            let ci = s.cell_of[i] as usize;
            s.sorted[s.cursor[ci] as usize] = i as u32;
            s.cursor[ci] += 1;
        }
    }
}

/// `v[k] = old v[perm[k]]`, in place by following the permutation's
/// cycles (`seen` marks the entries done). No spare copy of the array: at
/// 200,000 particles the fourteen arrays' copies would be 13 MiB of peak
/// memory, and after the first rebuild the order barely changes, so the
/// cycles are short.
fn permute<T: Copy>(v: &mut [T], perm: &[u32], seen: &mut [u64]) {
    let n = perm.len();
    seen.fill(0);
    for start in 0..n {
        if seen[start / 64] >> (start % 64) & 1 == 1 {
            continue;
        }
        let first = v[start];
        let mut k = start;
        loop {
            seen[k / 64] |= 1 << (k % 64);
            let src = perm[k] as usize;
            if src == start {
                v[k] = first;
                break;
            }
            v[k] = v[src];
            k = src;
        }
    }
}

/// Store the particles in the order of `perm` (new index → old index):
/// the arrays in two groups of about equal size, in parallel, each with
/// its half of `seen`.
fn permute_particles<D: Dim>(p: &mut Particles<D>, perm: &[u32], seen: &mut Vec<u64>) {
    let words = perm.len().div_ceil(64);
    seen.clear();
    seen.resize(2 * words, 0);
    let (a, b) = seen.split_at_mut(words);
    rayon::join(
        || {
            permute(&mut p.pos, perm, a);
            permute(&mut p.vel, perm, a);
            permute(&mut p.force, perm, a);
            permute(&mut p.radius, perm, a);
            permute(&mut p.material, perm, a);
            permute(&mut p.species, perm, a);
            permute(&mut p.band, perm, a);
        },
        || {
            permute(&mut p.fluid_force, perm, b);
            permute(&mut p.omega, perm, b);
            permute(&mut p.torque, perm, b);
            permute(&mut p.id, perm, b);
            permute(&mut p.mass, perm, b);
            permute(&mut p.inv_mass, perm, b);
            permute(&mut p.inv_inertia, perm, b);
        },
    );
}

/// Verlet lists with their contact histories.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct NeighbourList<D: Dim> {
    pub skin: f64,
    pub pairs: Vec<Pair>,
    /// The pairs' histories (packed, see [`PairHistories`]).
    pub pair_hist: PairHistories<D::V>,
    pub walls: Vec<WallPair>,
    pub wall_hist: Vec<ContactHistory<D::V>>,
    /// CSR offsets into `adjacency`, one row per particle.
    pub adj_offsets: Vec<u32>,
    /// `pair_index << 1 | is_second`, each row by the partner's id.
    pub adjacency: Vec<AdjEntry>,
    /// CSR offsets into `walls` (sorted by particle), one row per particle.
    pub wall_offsets: Vec<u32>,
    /// Where each particle was at the last rebuild (read by the stepper's
    /// move, which tests each particle as it moves it, see [`Reach`]).
    pub(crate) ref_pos: Vec<D::V>,
    ref_wall_disp: Vec<D::V>,
    pub built: bool,
    pub rebuilds: u64,
    /// Renewed whenever the lists change (a rebuild; a clone or a list
    /// read back gets its own): what is planned for one list, such as the
    /// pair stage's bands, is kept only while its generation lasts.
    #[serde(skip)]
    generation: Generation,
    #[serde(skip)]
    scratch: Scratch<D>,
}

impl<D: Dim> NeighbourList<D> {
    pub fn new(skin: f64) -> Self {
        NeighbourList {
            skin,
            pairs: vec![],
            pair_hist: PairHistories::default(),
            walls: vec![],
            wall_hist: vec![],
            adj_offsets: vec![],
            adjacency: vec![],
            wall_offsets: vec![],
            ref_pos: vec![],
            ref_wall_disp: vec![],
            built: false,
            rebuilds: 0,
            generation: Generation::fresh(),
            scratch: Scratch::default(),
        }
    }

    /// The lists' current [`Generation`].
    pub fn generation(&self) -> u64 {
        self.generation.value()
    }

    /// Whether each list has one history per entry, as every list this
    /// program builds has (a list read back from a damaged file may not:
    /// the error says which list and how many of each).
    pub fn check_histories(&self) -> Result<(), String> {
        let (pairs, walls) = (self.pairs.len(), self.walls.len());
        if self.pair_hist.len() != pairs {
            return Err(format!(
                "{} pair histories for {pairs} pairs",
                self.pair_hist.len()
            ));
        }
        if self.wall_hist.len() != walls {
            return Err(format!(
                "{} wall histories for {walls} wall candidates",
                self.wall_hist.len()
            ));
        }
        Ok(())
    }

    /// Mark the lists as changed (see [`Generation`]).
    pub fn renew_generation(&mut self) {
        self.generation = Generation::fresh();
    }

    /// Whether anything moved far enough to need a rebuild.
    pub fn needs_rebuild(
        &self,
        p: &Particles<D>,
        walls: &[Wall<D::V>],
        t: f64,
        periodic: &Option<PeriodicAxis>,
    ) -> bool {
        self.stale(p, walls, t)
            || (0..p.len())
                .into_par_iter()
                .step_by(crate::dem::par::PARALLEL_MIN)
                .any(|a| {
                    let b = (a + crate::dem::par::PARALLEL_MIN).min(p.len());
                    self.moved_past_half_skin(p, a..b, periodic)
                })
    }

    /// Whether the lists need a rebuild whatever the particles' moves:
    /// never built, particles added or removed, or a wall moved more than
    /// half the skin.
    pub fn stale(&self, p: &Particles<D>, walls: &[Wall<D::V>], t: f64) -> bool {
        if !self.built || self.ref_pos.len() != p.len() {
            return true;
        }
        let half2 = 0.25 * self.skin * self.skin;
        walls
            .iter()
            .zip(&self.ref_wall_disp)
            .any(|(w, r)| (w.displacement(t) - *r).length_squared() > half2)
    }

    /// Whether a particle of `range` moved more than half the skin since
    /// the last rebuild (the lists not [`stale`](Self::stale)).
    pub fn moved_past_half_skin(
        &self,
        p: &Particles<D>,
        range: std::ops::Range<usize>,
        periodic: &Option<PeriodicAxis>,
    ) -> bool {
        let reach = self.reach(periodic);
        p.pos[range.clone()]
            .iter()
            .zip(&self.ref_pos[range])
            .any(|(x, r)| reach.passed(*r, *x))
    }

    /// The test of [`moved_past_half_skin`](Self::moved_past_half_skin)
    /// for one particle at a time.
    pub fn reach(&self, periodic: &Option<PeriodicAxis>) -> Reach {
        Reach {
            half2: 0.25 * self.skin * self.skin,
            periodic: *periodic,
        }
    }

    /// Rebuild the candidate lists, carrying contact histories over.
    ///
    /// First the particle storage is put in cell order (linked-cell index,
    /// storage order within a cell), so that particles near in space are
    /// near in memory; the pair list is then sorted by storage indices and
    /// the wall list is in storage order, which makes the pair loop and
    /// the gather walk memory almost sequentially. The order depends only
    /// on the state, never on the thread count.
    pub fn rebuild(
        &mut self,
        p: &mut Particles<D>,
        walls: &[Wall<D::V>],
        t: f64,
        periodic: &Option<PeriodicAxis>,
    ) {
        let n = p.len();
        let mut s = std::mem::take(&mut self.scratch);
        // The bit set and the index map get their sizes at every rebuild,
        // so that a first reordering late in a run does not allocate.
        reserve_total(&mut s.seen, 2 * n.div_ceil(64));
        reserve_total(&mut s.new_index, n);
        s.new_index.clear();
        s.new_index.extend(0..n as u32);
        // The grid of this rebuild; after the reordering, its buckets are
        // runs of consecutive storage indices (`sorted` is the identity).
        let grid = (n > 0).then(|| {
            let grid = LinkedCells::new(p, periodic, self.skin);
            grid.bucket(p, &mut s);
            if s.sorted.iter().enumerate().any(|(k, &i)| k as u32 != i) {
                permute_particles(p, &s.sorted, &mut s.seen);
                for (k, &old) in s.sorted.iter().enumerate() {
                    s.new_index[old as usize] = k as u32;
                }
            }
            grid
        });
        let new_index = &s.new_index[..];
        old_keys(
            &self.walls,
            |q| wall_key(new_index[q.particle as usize], q.wall),
            &mut s.old_wall_keys,
        );
        let p = &*p;
        s.pairs.clear();
        if let Some(grid) = &grid {
            self.build_pairs(p, periodic, grid, &mut s);
        }
        let (old, pairs, new_index) = (&self.pairs, &s.pairs, &s.new_index[..]);
        self.pair_hist.carry_into(
            |k| {
                storage_key(
                    new_index[old[k].first as usize],
                    new_index[old[k].second as usize],
                )
            },
            pairs.len(),
            |m| storage_key(pairs[m].first, pairs[m].second),
            &mut s.pair_hist,
            &mut s.targets,
            &mut s.sources,
        );
        std::mem::swap(&mut self.pairs, &mut s.pairs);
        std::mem::swap(&mut self.pair_hist, &mut s.pair_hist);

        self.build_walls(p, walls, t, &mut s);
        let wall_pairs = &s.walls;
        merge_history(
            &s.old_wall_keys,
            &self.wall_hist,
            wall_pairs.len(),
            |m| wall_key(wall_pairs[m].particle, wall_pairs[m].wall),
            &mut s.wall_hist,
        );
        std::mem::swap(&mut self.walls, &mut s.walls);
        std::mem::swap(&mut self.wall_hist, &mut s.wall_hist);

        // Adjacency (CSR) in pair order.
        self.adj_offsets.clear();
        self.adj_offsets.resize(n + 1, 0);
        for q in &self.pairs {
            self.adj_offsets[q.first as usize + 1] += 1;
            self.adj_offsets[q.second as usize + 1] += 1;
        }
        running_sum(&mut self.adj_offsets);
        self.adjacency.clear();
        reserve_total(&mut self.adjacency, self.adj_offsets[n] as usize);
        self.adjacency.resize(self.adj_offsets[n] as usize, 0);
        s.cursor.clear();
        s.cursor.extend_from_slice(&self.adj_offsets[..n]);
        for (k, q) in self.pairs.iter().enumerate() {
            let a = &mut s.cursor[q.first as usize];
            self.adjacency[*a as usize] = (k as u32) << 1;
            *a += 1;
            let b = &mut s.cursor[q.second as usize];
            self.adjacency[*b as usize] = ((k as u32) << 1) | 1;
            *b += 1;
        }
        // Each row in the order of the partners' ids (the order in which
        // the gather sums), so that the forces do not depend on the
        // storage order; rows are short, so this is cheap.
        let pairs = &self.pairs;
        let partner_id = |e: u32| {
            let q = &pairs[(e >> 1) as usize];
            p.id[if e & 1 == 1 { q.first } else { q.second } as usize]
        };
        // The keys in a row are unique, so each row has one sorted order.
        par_rows(&mut self.adjacency, &self.adj_offsets, 0, 0, &|_, row| {
            row.sort_unstable_by_key(|&e| partner_id(e))
        });
        self.wall_offsets.clear();
        self.wall_offsets.resize(n + 1, 0);
        for q in &self.walls {
            self.wall_offsets[q.particle as usize + 1] += 1;
        }
        running_sum(&mut self.wall_offsets);

        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(&p.pos);
        self.ref_wall_disp.clear();
        self.ref_wall_disp
            .extend(walls.iter().map(|w| w.displacement(t)));
        self.built = true;
        self.rebuilds += 1;
        self.renew_generation();
        self.scratch = s;
    }

    /// The candidate wall pairs into `s.walls`, in storage order (then by
    /// wall). The tests run in parallel, a bit per wall and particle; the
    /// list is then read off the bits in order.
    fn build_walls(&self, p: &Particles<D>, walls: &[Wall<D::V>], t: f64, s: &mut Scratch<D>) {
        let n = p.len();
        let near = |i: usize, wall: &Wall<D::V>| {
            wall.present(t) && wall.proximity(p.pos[i], t).distance < p.radius[i] + self.skin
        };
        s.walls.clear();
        if walls.len() > 64 {
            for i in 0..n {
                for (w, wall) in walls.iter().enumerate() {
                    if near(i, wall) {
                        s.walls.push(WallPair {
                            particle: i as u32,
                            wall: w as u32,
                        });
                    }
                }
            }
            return;
        }
        s.near_walls.clear();
        reserve_total(&mut s.near_walls, n);
        s.near_walls.resize(n, 0);
        s.near_walls
            .par_iter_mut()
            .enumerate()
            .with_min_len(BLOCK)
            .for_each(|(i, bits)| {
                for (w, wall) in walls.iter().enumerate() {
                    *bits |= u64::from(near(i, wall)) << w;
                }
            });
        let count: usize = s.near_walls.iter().map(|b| b.count_ones() as usize).sum();
        reserve_total(&mut s.walls, count);
        for (i, &bits) in s.near_walls.iter().enumerate() {
            let mut bits = bits;
            while bits != 0 {
                s.walls.push(WallPair {
                    particle: i as u32,
                    wall: bits.trailing_zeros(),
                });
                bits &= bits - 1;
            }
        }
    }

    /// The candidate pairs into `s.pairs` (given empty), sorted by
    /// [`storage_key`]; the storage must be in the cell order of `grid`,
    /// with `s.cell_start` its buckets.
    ///
    /// In two parallel passes over the particles, so that the list is
    /// written in place, in one piece and without a buffer per task:
    /// the first tests particle i against its candidates j > i (the
    /// particles of the neighbouring cells that follow it in storage) and
    /// keeps the count and, for up to 64 candidates, a bit for each that
    /// is near; the second writes i's pairs at the offset the counts give,
    /// from the bits (or, past 64 candidates, testing again). The list is
    /// the same whatever the threads.
    fn build_pairs(
        &self,
        p: &Particles<D>,
        periodic: &Option<PeriodicAxis>,
        grid: &LinkedCells,
        s: &mut Scratch<D>,
    ) {
        let n = p.len();
        let cell_start = &s.cell_start[..];
        let (pos, radius) = (&p.pos[..n], &p.radius[..n]);
        let near = |i: usize, j: usize| {
            let cut = radius[i] + radius[j] + self.skin;
            separation(periodic, pos[i], pos[j]).length_squared() < cut * cut
        };
        reserve_total(&mut s.near_bits, n);
        reserve_total(&mut s.pair_offsets, n + 1);
        s.near_bits.clear();
        s.near_bits.resize(n, (0, 0));
        s.pair_offsets.clear();
        s.pair_offsets.resize(n + 1, 0);
        let id = &p.id[..n];
        s.near_bits
            .par_iter_mut()
            .zip(s.pair_offsets[1..].par_iter_mut())
            .enumerate()
            .with_min_len(BLOCK / 8)
            .for_each(|(i, ((bits, swapped), count))| {
                let mut c = 0;
                candidate_runs(grid, periodic, cell_start, i, pos[i], |lo, hi| {
                    for j in lo..hi {
                        if near(i, j) {
                            *count += 1;
                            if c < 64 {
                                *bits |= 1 << c;
                                *swapped |= u64::from(id[j] < id[i]) << c;
                            }
                        }
                        c += 1;
                    }
                });
            });
        running_sum(&mut s.pair_offsets);
        let total = s.pair_offsets[n] as usize;
        reserve_total(&mut s.pairs, total);
        let bits = &s.near_bits[..];
        par_rows(
            &mut s.pairs.spare_capacity_mut()[..total],
            &s.pair_offsets,
            0,
            0,
            &|i, row| {
                let pairs_of_i = row.len();
                let mut out = row.iter_mut();
                let mut put = |a: usize, b: usize| {
                    out.next().expect("pass 1 counted this pair").write(Pair {
                        first: a as u32,
                        second: b as u32,
                    });
                };
                // Every near candidate below 64 has its bit, so when the
                // bits are as many as the pairs they are all of them, and
                // they say which candidates pair and in which order (the
                // lower id first): no particle is read again.
                let (mut near_i, mut swapped) = bits[i];
                if near_i.count_ones() as usize == pairs_of_i {
                    candidate_runs(grid, periodic, cell_start, i, pos[i], |lo, hi| {
                        // Bit c is candidate c of this run.
                        while near_i != 0 && (near_i.trailing_zeros() as usize) < hi - lo {
                            let c = near_i.trailing_zeros();
                            let j = lo + c as usize;
                            if swapped >> c & 1 == 1 {
                                put(j, i);
                            } else {
                                put(i, j);
                            }
                            near_i &= near_i - 1;
                        }
                        let len = (hi - lo) as u32;
                        near_i = near_i.checked_shr(len).unwrap_or(0);
                        swapped = swapped.checked_shr(len).unwrap_or(0);
                    });
                } else {
                    candidate_runs(grid, periodic, cell_start, i, pos[i], |lo, hi| {
                        for j in lo..hi {
                            if near(i, j) {
                                if id[j] < id[i] {
                                    put(j, i);
                                } else {
                                    put(i, j);
                                }
                            }
                        }
                    });
                }
                assert!(
                    out.next().is_none(),
                    "pass 2 wrote fewer pairs than pass 1 counted"
                );
            },
        );
        // SAFETY: the rows cover entries 0..total of the spare capacity,
        // and each row's every entry was written (checked above).
        unsafe { s.pairs.set_len(total) };
        // Within a particle the runs, hence the partners, come in storage
        // order, so the list is sorted already unless a periodic axis
        // wrapped a run around.
        let key = |q: &Pair| storage_key(q.first, q.second);
        if !s.pairs.par_windows(2).all(|w| key(&w[0]) < key(&w[1])) {
            s.pairs.par_sort_unstable_by_key(key);
        }
    }
}

/// Run `f(r, row)` for each CSR row r of `rows` (row r is `rows[offsets[r]
/// − base .. offsets[r + 1] − base]`, its index `first + r`), halves of
/// the rows in parallel.
fn par_rows<T: Send>(
    rows: &mut [T],
    offsets: &[u32],
    first: usize,
    base: usize,
    f: &(impl Fn(usize, &mut [T]) + Sync),
) {
    let n = offsets.len() - 1;
    if n <= BLOCK {
        for r in 0..n {
            let (a, b) = (offsets[r] as usize - base, offsets[r + 1] as usize - base);
            f(first + r, &mut rows[a..b]);
        }
        return;
    }
    let mid = n / 2;
    let split = offsets[mid] as usize - base;
    let (low, high) = rows.split_at_mut(split);
    rayon::join(
        || par_rows(low, &offsets[..=mid], first, base, f),
        || par_rows(high, &offsets[mid..], first + mid, base + split, f),
    );
}

/// Counts in `v[1..]` into CSR offsets: each entry becomes the sum of
/// itself and all before it (`v[0]` is 0).
fn running_sum(v: &mut [u32]) {
    for k in 1..v.len() {
        v[k] += v[k - 1];
    }
}

/// A pair's key in storage order: (lower storage index, higher), the
/// order in which `build_pairs` sorts the list. A rebuild keys the old
/// list by the particles' storage indices after its reordering, so that
/// old and new keys name the same two particles.
fn storage_key(a: u32, b: u32) -> u64 {
    (u64::from(a.min(b)) << 32) | u64::from(a.max(b))
}

/// A wall pair's key: (storage index, wall), the order in which the wall
/// list is built.
fn wall_key(particle: u32, wall: u32) -> u64 {
    (u64::from(particle) << 32) | u64::from(wall)
}

/// The old list's keys with their entries' indices into `out`, sorted by
/// key. Keyed in the new storage order, a list built in the old one is
/// sorted already when the rebuild moved no particle, and nearly so after
/// the small reorderings of a running case.
fn old_keys<T: Sync>(list: &[T], key: impl Fn(&T) -> u64 + Sync, out: &mut Vec<(u64, u32)>) {
    out.clear();
    reserve_total(out, list.len());
    out.spare_capacity_mut()[..list.len()]
        .par_iter_mut()
        .zip(list.par_iter())
        .enumerate()
        .with_min_len(BLOCK)
        .for_each(|(k, (o, q))| {
            o.write((key(q), k as u32));
        });
    // SAFETY: every one of the first `list.len()` entries was written.
    unsafe { out.set_len(list.len()) };
    if !out.par_windows(2).all(|w| w[0].0 < w[1].0) {
        // Keys are unique, so the unstable sort's order is the only one.
        out.par_sort_unstable_by_key(|&(key, _)| key);
    }
}

/// Entries of a list per parallel task in the rebuild's passes over it.
const BLOCK: usize = 4096;

/// Give each entry of the new list (`new_len` entries, entry m's key
/// `new_key(m)`, increasing with m) the history of the same key in the
/// old list (`old_keys` from [`old_keys`]), or a fresh history. Keys are
/// unique, so each new entry has at most one match. In blocks of the new
/// list, each merged linearly from the first old key not below its own
/// first key: every entry is what one merge of the two lists gives it,
/// whatever the threads.
fn merge_history<V: Vector>(
    old_keys: &[(u64, u32)],
    old_hist: &[ContactHistory<V>],
    new_len: usize,
    new_key: impl Fn(usize) -> u64 + Sync,
    new_hist: &mut Vec<ContactHistory<V>>,
) {
    new_hist.clear();
    reserve_total(new_hist, new_len);
    // Each entry is written once, straight into the spare capacity (a
    // list filled with defaults first was written twice: 13 MiB more
    // traffic per rebuild at 50,000 particles).
    new_hist.spare_capacity_mut()[..new_len]
        .par_chunks_mut(BLOCK)
        .enumerate()
        .for_each(|(b, block)| {
            let first = b * BLOCK;
            let mut o = old_keys.partition_point(|&(key, _)| key < new_key(first));
            for (m, h) in block.iter_mut().enumerate() {
                let k = new_key(first + m);
                while o < old_keys.len() && old_keys[o].0 < k {
                    o += 1;
                }
                h.write(match old_keys.get(o) {
                    Some(&(key, i)) if key == k => old_hist[i as usize],
                    _ => ContactHistory::default(),
                });
            }
        });
    // SAFETY: the blocks cover entries 0..new_len of the spare capacity,
    // and every entry of every block was written above.
    unsafe { new_hist.set_len(new_len) };
}
