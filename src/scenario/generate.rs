//! Particle generation (docs/spec/scenarios.md "Common procedure", step 1): random
//! non-overlapping insertion in a box region, species in turn (the later
//! fill the voids of the earlier), and an ordered alternating lattice.
//!
//! Insertion is random sequential addition accelerated by a cell grid:
//! each particle gets up to `MAX_ATTEMPTS` uniformly drawn positions; if
//! none fits, the region cannot hold the request and we say so instead of
//! looping (random sequential addition jams near 55 % area fraction in 2-D
//! and 38 % volume fraction in 3-D).

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Tries per particle before the region is declared full.
pub const MAX_ATTEMPTS: u32 = 20_000;

/// An axis-aligned region for particle centres' spheres (the whole sphere
/// lies inside, except along a periodic z).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Placed {
    pub pos: [f64; 3],
    pub radius: f64,
    pub species: usize,
}

#[derive(Debug, thiserror::Error, PartialEq)]
#[error(
    "the generation region cannot hold the requested particles: placed {placed} of {requested} \
     (species '{species}'); make the shoe taller or wider, or ask for fewer particles"
)]
pub struct RegionFull {
    pub placed: usize,
    pub requested: usize,
    pub species: String,
}

/// Accumulates non-overlapping spheres.
///
/// The insertion grid is a dense linked-cell grid over the bounds given at
/// construction (cells one largest diameter wide; a position outside the
/// bounds goes to the nearest boundary cell, which keeps the 3^D search
/// exact). Near the jamming limit most attempts fail, so the cost of a
/// bed is the cost of a probe: indexing a dense array is several times
/// cheaper than hashing 9 or 27 cell keys.
pub struct Packer {
    three_d: bool,
    /// Period in z for thin slices.
    period_z: Option<f64>,
    lo: [f64; 3],
    /// Cell size in x, y (and z without a period).
    cell: f64,
    /// Cells per axis; along a periodic z each cell is period/n_z deep (at
    /// least one diameter) and the index wraps.
    n: [i64; 3],
    /// First sphere of each cell, then the next in the same cell
    /// (`NONE` ends a list).
    head: Vec<u32>,
    next: Vec<u32>,
    pub placed: Vec<Placed>,
}

const NONE: u32 = u32::MAX;

/// At most this many grid cells (bigger cells beyond: still exact).
const MAX_CELLS: i64 = 1 << 24;

impl Packer {
    /// A packer for spheres of radius at most `max_radius` placed within
    /// `bounds` (z ignored in 2-D; a periodic z runs over one period from
    /// `bounds.min[2]`).
    pub fn new(max_radius: f64, three_d: bool, period_z: Option<f64>, bounds: &Region) -> Self {
        let mut cell = 2.0 * max_radius;
        let count = |ext: f64, h: f64| ((ext.max(0.0) / h).floor() as i64 + 1).max(1);
        let n = loop {
            let nz = match (three_d, period_z) {
                (false, _) => 1,
                (true, Some(t)) => ((t / cell).floor() as i64).max(1),
                (true, None) => count(bounds.max[2] - bounds.min[2], cell),
            };
            let n = [
                count(bounds.max[0] - bounds.min[0], cell),
                count(bounds.max[1] - bounds.min[1], cell),
                nz,
            ];
            if n[0].saturating_mul(n[1]).saturating_mul(n[2]) <= MAX_CELLS {
                break n;
            }
            cell *= 1.5;
        };
        Packer {
            three_d,
            period_z,
            lo: bounds.min,
            cell,
            n,
            head: vec![NONE; (n[0] * n[1] * n[2]) as usize],
            next: vec![],
            placed: vec![],
        }
    }

    /// Cell coordinates of a position (clamped to the grid; z wraps along
    /// a period).
    fn coords(&self, p: [f64; 3]) -> [i64; 3] {
        let k = |a: usize| {
            (((p[a] - self.lo[a]) / self.cell).floor().max(0.0) as i64).min(self.n[a] - 1)
        };
        let z = match (self.three_d, self.period_z) {
            (false, _) => 0,
            (true, None) => k(2),
            (true, Some(t)) => {
                let nz = self.n[2];
                ((((p[2] - self.lo[2]) / t).rem_euclid(1.0) * nz as f64).floor() as i64)
                    .clamp(0, nz - 1)
            }
        };
        [k(0), k(1), z]
    }

    fn index(&self, c: [i64; 3]) -> usize {
        ((c[2] * self.n[1] + c[1]) * self.n[0] + c[0]) as usize
    }

    /// The cells to probe along axis `a` around `c` (z wraps along a
    /// period; a short axis is probed once per cell).
    fn probe(&self, a: usize, c: i64) -> ([i64; 3], usize) {
        let n = self.n[a];
        if a == 2 && self.period_z.is_some() && n >= 3 {
            return ([(c + n - 1) % n, c, (c + 1) % n], 3);
        }
        let (lo, hi) = ((c - 1).max(0), (c + 1).min(n - 1));
        let mut out = [0; 3];
        for (k, v) in (lo..=hi).enumerate() {
            out[k] = v;
        }
        (out, (hi - lo + 1) as usize)
    }

    /// The sphere at `p` with radius `r` overlaps none placed so far.
    pub fn fits(&self, p: [f64; 3], r: f64) -> bool {
        let c = self.coords(p);
        let (xs, nx) = self.probe(0, c[0]);
        let (ys, ny) = self.probe(1, c[1]);
        let (zs, nz) = self.probe(2, c[2]);
        for &z in &zs[..nz] {
            for &y in &ys[..ny] {
                for &x in &xs[..nx] {
                    let mut j = self.head[self.index([x, y, z])];
                    while j != NONE {
                        let q = &self.placed[j as usize];
                        let mut d = [q.pos[0] - p[0], q.pos[1] - p[1], q.pos[2] - p[2]];
                        if let Some(t) = self.period_z {
                            d[2] -= t * (d[2] / t).round();
                        }
                        let s = q.radius + r;
                        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < s * s {
                            return false;
                        }
                        j = self.next[j as usize];
                    }
                }
            }
        }
        true
    }

    pub fn add(&mut self, p: [f64; 3], r: f64, species: usize) {
        let cell = self.index(self.coords(p));
        self.next.push(self.head[cell]);
        self.head[cell] = self.placed.len() as u32;
        self.placed.push(Placed {
            pos: p,
            radius: r,
            species,
        });
    }

    /// Insert spheres of the given radii at random in `region`.
    pub fn random_fill(
        &mut self,
        region: &Region,
        radii: &[f64],
        species: usize,
        species_name: &str,
        rng: &mut ChaCha8Rng,
    ) -> Result<(), RegionFull> {
        for (k, &r) in radii.iter().enumerate() {
            let mut done = false;
            for _ in 0..MAX_ATTEMPTS {
                let mut p = [0.0; 3];
                for (a, pa) in p
                    .iter_mut()
                    .enumerate()
                    .take(if self.three_d { 3 } else { 2 })
                {
                    let periodic = a == 2 && self.period_z.is_some();
                    let (lo, hi) = if periodic {
                        (region.min[a], region.max[a])
                    } else {
                        (region.min[a] + r, region.max[a] - r)
                    };
                    if hi <= lo {
                        return Err(RegionFull {
                            placed: k,
                            requested: radii.len(),
                            species: species_name.into(),
                        });
                    }
                    *pa = rng.random_range(lo..hi);
                }
                if self.fits(p, r) {
                    self.add(p, r, species);
                    done = true;
                    break;
                }
            }
            if !done {
                return Err(RegionFull {
                    placed: k,
                    requested: radii.len(),
                    species: species_name.into(),
                });
            }
        }
        Ok(())
    }
}

/// Positions of an ordered square (2-D) or simple-cubic (3-D) lattice in
/// `region` with pitch `pitch`, filled from the bottom, and the parity
/// (i + j + k) mod 2 of each site — alternating species in x, y (and z).
pub fn lattice(
    region: &Region,
    pitch: f64,
    radius: f64,
    three_d: bool,
    periodic_z: bool,
    count: usize,
) -> Vec<([f64; 3], usize)> {
    let n_along = |a: usize| -> usize {
        let span = region.max[a] - region.min[a];
        if a == 2 && periodic_z {
            ((span / pitch).floor() as usize).max(1)
        } else {
            (((span - 2.0 * radius) / pitch).floor() as usize + 1).max(1)
        }
    };
    let (nx, nz) = (n_along(0), if three_d { n_along(2) } else { 1 });
    let mut out = Vec::with_capacity(count);
    let mut j = 0usize;
    while out.len() < count {
        let y = region.min[1] + radius + j as f64 * pitch;
        if y > region.max[1] - radius {
            break;
        }
        for k in 0..nz {
            for i in 0..nx {
                if out.len() == count {
                    break;
                }
                let x = region.min[0] + radius + i as f64 * pitch;
                let z = if !three_d {
                    0.0
                } else if periodic_z {
                    region.min[2] + (k as f64 + 0.5) * pitch
                } else {
                    region.min[2] + radius + k as f64 * pitch
                };
                out.push(([x, y, z], (i + j + k) % 2));
            }
        }
        j += 1;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Random insertion never overlaps and hits the requested count; a
    /// request beyond the jamming limit is refused instead of looping.
    #[test]
    fn random_fill_is_non_overlapping_and_refuses_impossible_requests() {
        let region = Region {
            min: [0.0, 0.0, 0.0],
            max: [0.004, 0.004, 0.0],
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut p = Packer::new(6e-5, false, None, &region);
        let radii: Vec<f64> = (0..600)
            .map(|k| if k % 2 == 0 { 5e-5 } else { 6e-5 })
            .collect();
        p.random_fill(&region, &radii, 0, "a", &mut rng).unwrap();
        assert_eq!(p.placed.len(), 600);
        for (i, a) in p.placed.iter().enumerate() {
            assert!(a.pos[0] - a.radius >= 0.0 && a.pos[0] + a.radius <= 0.004);
            for b in &p.placed[i + 1..] {
                let d = ((a.pos[0] - b.pos[0]).powi(2) + (a.pos[1] - b.pos[1]).powi(2)).sqrt();
                assert!(d >= a.radius + b.radius);
            }
        }
        // 4 × 4 mm holds at most ~1600 discs of 50 µm radius at 100 % —
        // 3000 is impossible.
        let mut q = Packer::new(5e-5, false, None, &region);
        let e = q
            .random_fill(&region, &vec![5e-5; 3000], 0, "fine", &mut rng)
            .unwrap_err();
        assert_eq!(e.requested, 3000);
        assert!(e.placed < 3000);
    }

    /// In a thin slice the z separation is the minimum image (the grid's z
    /// index wraps), and spheres outside the grid's bounds are still found.
    #[test]
    fn periodic_z_overlap_is_seen_across_the_boundary() {
        let bounds = Region {
            min: [-1e-3, -1e-3, 0.0],
            max: [1e-3, 1e-3, 1e-3],
        };
        let mut p = Packer::new(1e-4, true, Some(1e-3), &bounds);
        p.add([0.0, 0.0, 0.5e-4], 1e-4, 0);
        assert!(!p.fits([0.0, 0.0, 0.95e-3], 1e-4));
        assert!(p.fits([0.0, 0.0, 0.5e-3], 1e-4));
        // Beyond the bounds the boundary cells take the spheres: still seen.
        p.add([3e-3, 0.0, 0.5e-3], 1e-4, 0);
        assert!(!p.fits([3.1e-3, 0.05e-3, 0.5e-3], 1e-4));
        assert!(!p.fits([2.85e-3, 0.0, 0.5e-3], 1e-4));
        assert!(p.fits([2.5e-3, 0.0, 0.5e-3], 1e-4));
    }

    #[test]
    fn lattice_alternates() {
        let r = Region {
            min: [0.0, 0.0, 0.0],
            max: [0.001, 0.01, 0.0],
        };
        let l = lattice(&r, 2.1e-4, 1e-4, false, false, 20);
        assert_eq!(l.len(), 20);
        // neighbours along x and along y differ in species
        assert_ne!(l[0].1, l[1].1);
        let per_row = l.iter().filter(|s| s.0[1] == l[0].0[1]).count();
        assert_ne!(l[0].1, l[per_row].1);
    }
}
