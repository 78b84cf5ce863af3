//! The linked-cell grid of a rebuild: each particle's cell, and its
//! candidate partners read off the 3^D cells around its own.

use crate::dem::dim::{Dim, Vector};
use crate::dem::particles::Particles;
use crate::geometry::periodic::PeriodicAxis;

/// The linked-cell grid over the particles' bounding box (the periodic axis
/// spans its period).
pub(super) struct LinkedCells {
    dim: usize,
    lo: [f64; 3],
    cs: [f64; 3],
    nc: [usize; 3],
}

impl LinkedCells {
    pub(super) fn new<D: Dim>(
        p: &Particles<D>,
        periodic: &Option<PeriodicAxis>,
        skin: f64,
    ) -> LinkedCells {
        let n = p.len();
        let dim = D::V::DIM;
        let rmax = p.radius.iter().cloned().fold(0.0, f64::max);
        let mut h = 2.0 * rmax + skin;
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
        LinkedCells { dim, lo, cs, nc }
    }

    pub(super) fn total(&self) -> usize {
        self.nc[0] * self.nc[1] * self.nc[2]
    }

    /// The cell coordinate along axis k. The conversion truncates, which
    /// for the non-negative values it is given is the floor (and a call to
    /// `floor` is a library call on the baseline target).
    fn coord<V: Vector>(&self, x: V, k: usize) -> usize {
        (((x.get(k) - self.lo[k]) / self.cs[k]).max(0.0) as usize).min(self.nc[k] - 1)
    }

    pub(super) fn coords<V: Vector>(&self, x: V) -> [usize; 3] {
        let mut c = [0usize; 3];
        for (k, ck) in c.iter_mut().enumerate().take(self.dim) {
            *ck = self.coord(x, k);
        }
        c
    }

    pub(super) fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.nc[1] + c[1]) * self.nc[0] + c[0]
    }
}

/// Visit `f(lo, hi)` the runs of storage indices lo..hi that hold
/// particle i's candidate partners j > i: the particles of the 3^D cells
/// around i's cell (at `x`), in cell order. Along a non-periodic x the
/// three cells of one row are consecutive cells, hence one run; along a
/// periodic x each cell is its own.
#[inline(always)]
pub(super) fn candidate_runs<V: Vector>(
    grid: &LinkedCells,
    periodic: &Option<PeriodicAxis>,
    cell_start: &[u32],
    i: usize,
    x: V,
    mut f: impl FnMut(usize, usize),
) {
    let nc = grid.nc;
    let periodic_k = periodic.map(|q| q.axis);
    // The neighbouring cells along axis k (the periodic axis wraps).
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
            let (a, b) = (c.saturating_sub(1), (c + 1).min(m - 1));
            ([a, a + 1, a + 2], b - a + 1)
        }
    };
    let c = grid.coords(x);
    let (rx, lx) = range(c[0], 0);
    let (ry, ly) = range(c[1], 1);
    let (rz, lz) = if grid.dim == 3 {
        range(c[2], 2)
    } else {
        ([0, 0, 0], 1)
    };
    let mut visit = |first: usize, last: usize| {
        // Storage index = cell slot: only j > i can pair, so the cells
        // before i's are passed over whole.
        let lo = (cell_start[first] as usize).max(i + 1);
        let hi = cell_start[last + 1] as usize;
        if lo < hi {
            f(lo, hi);
        }
    };
    for &cz in &rz[..lz] {
        for &cy in &ry[..ly] {
            if periodic_k != Some(0) {
                visit(
                    grid.index([rx[0], cy, cz]),
                    grid.index([rx[lx - 1], cy, cz]),
                );
            } else {
                for &cx in &rx[..lx] {
                    let ci = grid.index([cx, cy, cz]);
                    visit(ci, ci);
                }
            }
        }
    }
}
