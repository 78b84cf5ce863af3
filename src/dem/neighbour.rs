//! Neighbour search: linked cells with a Verlet skin.
//!
//! Candidate pairs are those whose surfaces are closer than the skin; the
//! list is rebuilt when the largest particle displacement since the last
//! build, or the largest wall displacement, exceeds half the skin (then no
//! pair can have come into contact unseen). Cells are at least one
//! cut-off (largest diameter + skin) wide, so the 3^D surrounding cells hold
//! every candidate. Wall candidates are culled at the same rebuilds.
//!
//! Pairs are sorted by their global-id key after every rebuild, the
//! per-contact history is carried over by a linear merge of the old and new
//! sorted lists, and each particle's contacts are gathered in that fixed
//! order — the basis of bitwise-identical results for any thread count.
//! Buffers are reused between rebuilds, so a rebuild allocates only when a
//! list outgrows its previous capacity.

use crate::dem::contact::ContactHistory;
use crate::dem::dim::{Dim, Vector};
use crate::dem::particles::Particles;
use crate::geometry::periodic::{PeriodicAxis, separation};
use crate::geometry::wall::Wall;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// A candidate particle pair: storage indices, `first` having the lower id.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Pair {
    pub first: u32,
    pub second: u32,
    /// (lower id, higher id).
    pub key: (u64, u64),
}

/// A candidate particle–wall pair.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct WallPair {
    pub particle: u32,
    pub wall: u32,
    /// (particle id, wall index).
    pub key: (u64, u32),
}

/// Entry of a particle's adjacency: pair index and whether the particle is
/// the pair's second body.
pub type AdjEntry = u32;

#[derive(Debug, Clone, Default)]
struct Scratch<V: Vector> {
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    cursor: Vec<u32>,
    sorted: Vec<u32>,
    pairs: Vec<Pair>,
    pair_hist: Vec<ContactHistory<V>>,
    walls: Vec<WallPair>,
    wall_hist: Vec<ContactHistory<V>>,
}

/// Verlet lists with their contact histories.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct NeighbourList<D: Dim> {
    pub skin: f64,
    pub pairs: Vec<Pair>,
    pub pair_hist: Vec<ContactHistory<D::V>>,
    pub walls: Vec<WallPair>,
    pub wall_hist: Vec<ContactHistory<D::V>>,
    /// CSR offsets into `adjacency`, one row per particle.
    pub adj_offsets: Vec<u32>,
    /// `pair_index << 1 | is_second`.
    pub adjacency: Vec<AdjEntry>,
    /// CSR offsets into `walls` (sorted by particle), one row per particle.
    pub wall_offsets: Vec<u32>,
    ref_pos: Vec<D::V>,
    ref_wall_disp: Vec<D::V>,
    pub built: bool,
    pub rebuilds: u64,
    #[serde(skip)]
    scratch: Scratch<D::V>,
}

impl<D: Dim> NeighbourList<D> {
    pub fn new(skin: f64) -> Self {
        NeighbourList {
            skin,
            pairs: vec![],
            pair_hist: vec![],
            walls: vec![],
            wall_hist: vec![],
            adj_offsets: vec![],
            adjacency: vec![],
            wall_offsets: vec![],
            ref_pos: vec![],
            ref_wall_disp: vec![],
            built: false,
            rebuilds: 0,
            scratch: Scratch::default(),
        }
    }

    /// Whether anything moved far enough to need a rebuild.
    pub fn needs_rebuild(
        &self,
        p: &Particles<D>,
        walls: &[Wall<D::V>],
        t: f64,
        periodic: &Option<PeriodicAxis>,
    ) -> bool {
        if !self.built || self.ref_pos.len() != p.len() {
            return true;
        }
        let half2 = 0.25 * self.skin * self.skin;
        let wall_moved = walls
            .iter()
            .zip(&self.ref_wall_disp)
            .any(|(w, r)| (w.displacement(t) - *r).length_squared() > half2);
        if wall_moved {
            return true;
        }
        p.pos
            .par_iter()
            .zip(self.ref_pos.par_iter())
            .with_min_len(crate::dem::world::PARALLEL_MIN)
            .any(|(x, r)| separation(periodic, *r, *x).length_squared() > half2)
    }

    /// Rebuild the candidate lists, carrying contact histories over.
    pub fn rebuild(
        &mut self,
        p: &Particles<D>,
        walls: &[Wall<D::V>],
        t: f64,
        periodic: &Option<PeriodicAxis>,
    ) {
        let n = p.len();
        let mut s = std::mem::take(&mut self.scratch);
        self.build_pairs(p, periodic, &mut s);
        merge_history(
            &self.pairs,
            &self.pair_hist,
            &s.pairs,
            &mut s.pair_hist,
            |q| q.key,
        );
        std::mem::swap(&mut self.pairs, &mut s.pairs);
        std::mem::swap(&mut self.pair_hist, &mut s.pair_hist);

        s.walls.clear();
        for i in 0..n {
            for (w, wall) in walls.iter().enumerate() {
                if wall.present(t) && wall.proximity(p.pos[i], t).distance < p.radius[i] + self.skin
                {
                    s.walls.push(WallPair {
                        particle: i as u32,
                        wall: w as u32,
                        key: (p.id[i], w as u32),
                    });
                }
            }
        }
        merge_history(
            &self.walls,
            &self.wall_hist,
            &s.walls,
            &mut s.wall_hist,
            |q| q.key,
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
        for i in 0..n {
            self.adj_offsets[i + 1] += self.adj_offsets[i];
        }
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
        self.wall_offsets.clear();
        self.wall_offsets.resize(n + 1, 0);
        for q in &self.walls {
            self.wall_offsets[q.particle as usize + 1] += 1;
        }
        for i in 0..n {
            self.wall_offsets[i + 1] += self.wall_offsets[i];
        }

        self.ref_pos.clear();
        self.ref_pos.extend_from_slice(&p.pos);
        self.ref_wall_disp.clear();
        self.ref_wall_disp
            .extend(walls.iter().map(|w| w.displacement(t)));
        self.built = true;
        self.rebuilds += 1;
        self.scratch = s;
    }

    fn build_pairs(
        &self,
        p: &Particles<D>,
        periodic: &Option<PeriodicAxis>,
        s: &mut Scratch<D::V>,
    ) {
        let n = p.len();
        s.pairs.clear();
        if n == 0 {
            return;
        }
        let dim = D::V::DIM;
        let rmax = p.radius.iter().cloned().fold(0.0, f64::max);
        let mut h = 2.0 * rmax + self.skin;
        let mut lo = [0.0f64; 3];
        let mut ext = [0.0f64; 3];
        for k in 0..dim {
            let (mut a, mut b) = (f64::INFINITY, f64::NEG_INFINITY);
            for x in &p.pos {
                a = a.min(x.get(k));
                b = b.max(x.get(k));
            }
            lo[k] = a;
            ext[k] = b - a;
            if let Some(per) = periodic
                && per.axis == k
            {
                lo[k] = per.min;
                ext[k] = per.length();
            }
        }
        // Cell counts, enlarging cells if a sparse domain would need too many.
        let mut nc = [1usize; 3];
        let mut cs = [1.0f64; 3];
        loop {
            for k in 0..dim {
                let per = periodic.map(|q| q.axis == k).unwrap_or(false);
                if per {
                    nc[k] = ((ext[k] / h).floor() as usize).max(1);
                    cs[k] = ext[k] / nc[k] as f64;
                } else {
                    nc[k] = (ext[k] / h).floor() as usize + 1;
                    cs[k] = h;
                }
            }
            let total = nc[0] as u128 * nc[1] as u128 * nc[2] as u128;
            if total <= (4 * n + 64) as u128 {
                break;
            }
            h *= 1.5;
        }
        let coord = |x: D::V, k: usize| -> usize {
            (((x.get(k) - lo[k]) / cs[k]).floor().max(0.0) as usize).min(nc[k] - 1)
        };
        let cell_index = |c: [usize; 3]| (c[2] * nc[1] + c[1]) * nc[0] + c[0];
        let total = nc[0] * nc[1] * nc[2];
        s.cell_of.clear();
        s.cell_start.clear();
        s.cell_start.resize(total + 1, 0);
        for x in &p.pos {
            let mut c = [0usize; 3];
            for (k, ck) in c.iter_mut().enumerate().take(dim) {
                *ck = coord(*x, k);
            }
            let ci = cell_index(c);
            s.cell_of.push(ci as u32);
            s.cell_start[ci + 1] += 1;
        }
        for c in 0..total {
            s.cell_start[c + 1] += s.cell_start[c];
        }
        s.sorted.clear();
        s.sorted.resize(n, 0);
        s.cursor.clear();
        s.cursor.extend_from_slice(&s.cell_start);
        for i in 0..n {
            let ci = s.cell_of[i] as usize;
            s.sorted[s.cursor[ci] as usize] = i as u32;
            s.cursor[ci] += 1;
        }
        let periodic_k = periodic.map(|q| q.axis);
        let range = |c: usize, k: usize| -> ([usize; 3], usize) {
            let m = nc[k];
            if periodic_k == Some(k) {
                if m >= 3 {
                    ([(c + m - 1) % m, c, (c + 1) % m], 3)
                } else if m == 2 {
                    ([0, 1, 0], 2)
                } else {
                    ([0, 0, 0], 1)
                }
            } else {
                let mut out = [0usize; 3];
                let mut len = 0;
                let a = c.saturating_sub(1);
                let b = (c + 1).min(m - 1);
                for v in a..=b {
                    out[len] = v;
                    len += 1;
                }
                (out, len)
            }
        };
        for i in 0..n {
            let xi = p.pos[i];
            let ri = p.radius[i];
            let mut c = [0usize; 3];
            for (k, ck) in c.iter_mut().enumerate().take(dim) {
                *ck = coord(xi, k);
            }
            let (rx, lx) = range(c[0], 0);
            let (ry, ly) = range(c[1], 1);
            let (rz, lz) = if dim == 3 {
                range(c[2], 2)
            } else {
                ([0, 0, 0], 1)
            };
            for &cz in &rz[..lz] {
                for &cy in &ry[..ly] {
                    for &cx in &rx[..lx] {
                        let ci = cell_index([cx, cy, cz]);
                        for idx in s.cell_start[ci]..s.cell_start[ci + 1] {
                            let j = s.sorted[idx as usize] as usize;
                            if j <= i {
                                continue;
                            }
                            let cut = ri + p.radius[j] + self.skin;
                            let d = separation(periodic, xi, p.pos[j]);
                            if d.length_squared() < cut * cut {
                                let (a, b) = if p.id[i] < p.id[j] { (i, j) } else { (j, i) };
                                s.pairs.push(Pair {
                                    first: a as u32,
                                    second: b as u32,
                                    key: (p.id[a], p.id[b]),
                                });
                            }
                        }
                    }
                }
            }
        }
        s.pairs.sort_unstable_by_key(|q| q.key);
    }
}

/// Make room for `n` entries in all; a buffer that must grow gets half as
/// much again to spare, so that a list whose length fluctuates around its
/// working size stops reallocating.
pub(crate) fn reserve_total<T>(v: &mut Vec<T>, n: usize) {
    if v.capacity() < n {
        v.reserve(n + n / 2 - v.len());
    }
}

/// Give each entry of `new` the history of the same key in `old` (both
/// sorted by key), or a fresh history.
fn merge_history<T, K: Ord + Copy, V: Vector>(
    old: &[T],
    old_hist: &[ContactHistory<V>],
    new: &[T],
    new_hist: &mut Vec<ContactHistory<V>>,
    key: impl Fn(&T) -> K,
) {
    new_hist.clear();
    reserve_total(new_hist, new.len());
    let mut o = 0;
    for q in new {
        let k = key(q);
        while o < old.len() && key(&old[o]) < k {
            o += 1;
        }
        if o < old.len() && key(&old[o]) == k {
            new_hist.push(old_hist[o]);
        } else {
            new_hist.push(ContactHistory::default());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::dim::Dim3;
    use glam::DVec3;

    /// The linked-cell search finds exactly the pairs an O(N²) search finds,
    /// with and without a periodic axis.
    #[test]
    fn linked_cells_match_brute_force() {
        for periodic in [
            None,
            Some(PeriodicAxis {
                axis: 2,
                min: 0.0,
                max: 0.01,
            }),
        ] {
            let mut p = Particles::<Dim3>::default();
            let mut state = 12345u64;
            let mut rnd = || {
                state = state
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            for id in 0..600 {
                let x = DVec3::new(rnd() * 0.02, rnd() * 0.02, rnd() * 0.01);
                let r = 2e-4 + 3e-4 * rnd();
                p.push(id, x, DVec3::ZERO, DVec3::ZERO, r, 1000.0, 0);
            }
            let mut nl = NeighbourList::<Dim3>::new(1e-4);
            nl.rebuild(&p, &[], 0.0, &periodic);
            let mut brute = vec![];
            for i in 0..p.len() {
                for j in i + 1..p.len() {
                    let cut = p.radius[i] + p.radius[j] + 1e-4;
                    if separation(&periodic, p.pos[i], p.pos[j]).length_squared() < cut * cut {
                        brute.push((p.id[i], p.id[j]));
                    }
                }
            }
            let found: Vec<_> = nl.pairs.iter().map(|q| q.key).collect();
            assert_eq!(found, brute);
            assert!(!found.is_empty());
        }
    }
}
