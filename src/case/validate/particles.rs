//! `[[particles]]` and `[periodic]`, and the search for particles that
//! start overlapping each other (a hash grid, never all pairs).

use super::START_OVERLAP_TOLERANCE;
use super::check::{AXES, Checked, Checker, KeyPath, fmt_f64, fmt_str, fmt_vec};
use super::materials::MaterialNames;
use crate::case::raw::{RawAxis, RawParticle, RawPeriodic};
use crate::case::{Dimension, ParticleSpec, Periodic};
use crate::dem::world::SKIN_FRACTION;
use std::collections::HashMap;

impl Checker<'_> {
    pub(super) fn particles(
        &self,
        raw: &[RawParticle],
        names: &MaterialNames,
    ) -> Checked<Vec<ParticleSpec>> {
        if raw.is_empty() {
            return Err(self.error(
                "particles",
                None,
                "at least one [[particles]] entry is required",
            ));
        }
        let mut ids: HashMap<u64, usize> = HashMap::with_capacity(raw.len());
        let mut out = Vec::with_capacity(raw.len());
        for (i, p) in raw.iter().enumerate() {
            let f = |key| KeyPath::new("particles", i, key);
            if let Some(first) = ids.insert(p.id, i) {
                return Err(self.error(
                    f("id"),
                    Some(p.id.to_string()),
                    format!("duplicate: particles[{first}] has the same id; ids must be unique"),
                ));
            }
            let position = self.planar(f("position"), p.position)?;
            let velocity = self.planar(f("velocity"), p.velocity)?;
            let angular_velocity = self.vec3(f("angular_velocity"), p.angular_velocity)?;
            if self.dimension == Dimension::Two
                && (angular_velocity.x != 0.0 || angular_velocity.y != 0.0)
            {
                return Err(self.error(
                    f("angular_velocity"),
                    Some(fmt_vec(p.angular_velocity)),
                    "in a 2d case only the z component (spin in the x–y plane) may be non-zero",
                ));
            }
            out.push(ParticleSpec {
                id: p.id,
                position,
                velocity,
                angular_velocity,
                radius: self.positive(f("radius"), p.radius, "metres")?,
                material: self.material(f("material"), &p.material, names)?,
                species: 0,
                band: p.band,
            });
        }
        Ok(out)
    }

    pub(super) fn periodic(
        &self,
        raw: &RawPeriodic,
        particles: &[ParticleSpec],
    ) -> Checked<Periodic> {
        let axis = raw.axis.index();
        if self.dimension == Dimension::Two && raw.axis == RawAxis::Z {
            return Err(self.error(
                "periodic.axis",
                Some(fmt_str("z")),
                "a 2d case has no z extent; the periodic axis must be \"x\" or \"y\"",
            ));
        }
        let min = self.finite("periodic.min", raw.min)?;
        let max = self.finite("periodic.max", raw.max)?;
        if min >= max {
            return Err(self.bad(
                "periodic.max",
                max,
                format!("must be > periodic.min (= {})", fmt_f64(min)),
            ));
        }
        let largest = particles.iter().map(|p| p.radius).fold(0.0, f64::max);
        if max - min <= 4.0 * largest {
            return Err(self.bad(
                "periodic.max",
                max,
                format!(
                    "the period max - min = {} must exceed 4 × the largest radius (= {}) so \
                     that no particle meets its own periodic image",
                    fmt_f64(max - min),
                    fmt_f64(4.0 * largest)
                ),
            ));
        }
        for (i, p) in particles.iter().enumerate() {
            let x = p.position[axis];
            if !(min..max).contains(&x) {
                return Err(self.error(
                    KeyPath::new("particles", i, "position"),
                    Some(fmt_vec(p.position.to_array())),
                    format!(
                        "{} = {} lies outside the periodic range [periodic.min, periodic.max) = \
                         [{}, {})",
                        AXES[axis],
                        fmt_f64(x),
                        fmt_f64(min),
                        fmt_f64(max)
                    ),
                ));
            }
        }
        // Periodic images are found by the neighbour search, whose cut-off
        // (the largest diameter plus the skin) half the period must exceed.
        let cutoff = 2.0 * largest + SKIN_FRACTION * 2.0 * largest;
        if max - min <= 2.0 * cutoff {
            return Err(self.error(
                "periodic.max",
                None,
                format!(
                    "the period ({:.4e} m) must exceed twice the neighbour cut-off, i.e. > {:.4e} m",
                    max - min,
                    2.0 * cutoff
                ),
            ));
        }
        Ok(Periodic { axis, min, max })
    }

    /// Reject any pair of particles that starts overlapping by more than
    /// [`START_OVERLAP_TOLERANCE`] × the smaller radius, naming both ids.
    pub(super) fn check_overlaps(
        &self,
        particles: &[ParticleSpec],
        periodic: Option<&Periodic>,
    ) -> Checked<()> {
        let Some((i, j, overlap)) = first_overlap(particles, periodic, self.dimension) else {
            return Ok(());
        };
        let (a, b) = (&particles[i], &particles[j]);
        Err(self.error(
            KeyPath::new("particles", j, "position"),
            Some(fmt_vec(b.position.to_array())),
            format!(
                "particle id {} overlaps particle id {} (particles[{i}]) by {} m, more than \
                 {START_OVERLAP_TOLERANCE} × the smaller radius; particles must not overlap at the \
                 start",
                b.id,
                a.id,
                fmt_f64(overlap)
            ),
        ))
    }
}

/// Entries per particle (on average) the overlap grid may use before its
/// cells are made coarser. Bounds memory for very polydisperse cases.
const GRID_ENTRY_BUDGET_PER_PARTICLE: u64 = 32;

/// The first pair `(i, j)`, `i < j`, in lexicographic order of storage
/// index, whose start overlap exceeds [`START_OVERLAP_TOLERANCE`] × the
/// smaller radius, with that overlap; minimum-image distance across the
/// periodic axis.
///
/// Each particle is entered in every cell of a uniform grid that its
/// bounding box touches; two spheres can only overlap if their boxes share a
/// cell, so only pairs within a cell are tested. The cell size starts at the
/// median diameter — a big particle then spans many cells rather than
/// making every cell hold many small ones — and doubles while the entry
/// count would exceed [`GRID_ENTRY_BUDGET_PER_PARTICLE`] per particle.
/// Cells are keyed by a hash of their integer coordinates and grouped by
/// sorting; a hash collision only adds harmless extra pair tests. A pair
/// sharing several cells is tested several times, which is cheaper than
/// de-duplicating.
pub(super) fn first_overlap(
    particles: &[ParticleSpec],
    periodic: Option<&Periodic>,
    dimension: Dimension,
) -> Option<(usize, usize, f64)> {
    if particles.len() < 2 {
        return None;
    }
    let mut radii: Vec<f64> = particles.iter().map(|p| p.radius).collect();
    let mid = radii.len() / 2;
    let median = *radii.select_nth_unstable_by(mid, f64::total_cmp).1;

    let mut grid = OverlapGrid::new(particles, periodic, dimension, 2.0 * median);
    let budget = GRID_ENTRY_BUDGET_PER_PARTICLE * particles.len() as u64;
    while grid.entry_count(particles) > budget {
        grid = OverlapGrid::new(particles, periodic, dimension, 2.0 * grid.cell);
    }

    let mut entries: Vec<(u64, usize)> = Vec::with_capacity(grid.entry_count(particles) as usize);
    for (i, p) in particles.iter().enumerate() {
        grid.for_each_cell(p, |key| entries.push((key, i)));
    }
    entries.sort_unstable();

    let mut first: Option<(usize, usize, f64)> = None;
    for group in entries.chunk_by(|x, y| x.0 == y.0) {
        for (n, &(_, a)) in group.iter().enumerate() {
            for &(_, b) in &group[n + 1..] {
                let (i, j) = (a.min(b), a.max(b));
                if first.is_some_and(|(fi, fj, _)| (fi, fj) <= (i, j)) {
                    continue;
                }
                if let Some(overlap) = pair_overlap(&particles[i], &particles[j], periodic) {
                    first = Some((i, j, overlap));
                }
            }
        }
    }
    first
}

/// Overlap `r_i + r_j − distance` if it exceeds the start tolerance.
pub(super) fn pair_overlap(
    a: &ParticleSpec,
    b: &ParticleSpec,
    periodic: Option<&Periodic>,
) -> Option<f64> {
    let mut d = b.position - a.position;
    if let Some(p) = periodic {
        let period = p.max - p.min;
        d[p.axis] -= period * (d[p.axis] / period).round();
    }
    let reach = a.radius + b.radius - START_OVERLAP_TOLERANCE * a.radius.min(b.radius);
    // Compare squares first: nearly every tested pair is far apart.
    if d.length_squared() >= reach * reach {
        return None;
    }
    let overlap = a.radius + b.radius - d.length();
    (overlap > START_OVERLAP_TOLERANCE * a.radius.min(b.radius)).then_some(overlap)
}

/// Geometry of the overlap grid: cell size per axis, origin, and for the
/// periodic axis the number of cells that tile the period exactly.
struct OverlapGrid {
    /// Requested cell size (the periodic axis may use a slightly larger one).
    cell: f64,
    size: [f64; 3],
    origin: [f64; 3],
    /// Number of cells along the periodic axis, where there is one.
    wrap: [Option<i64>; 3],
    /// Axes the grid extends along (z is flat in 2-D).
    active: [bool; 3],
}

impl OverlapGrid {
    pub(super) fn new(
        particles: &[ParticleSpec],
        periodic: Option<&Periodic>,
        dimension: Dimension,
        cell: f64,
    ) -> Self {
        let mut size = [cell; 3];
        let mut origin = [f64::INFINITY; 3];
        for p in particles {
            for (axis, o) in origin.iter_mut().enumerate() {
                *o = o.min(p.position[axis] - p.radius);
            }
        }
        let mut wrap = [None; 3];
        if let Some(p) = periodic {
            let period = p.max - p.min;
            let n = ((period / cell).floor() as i64).max(1);
            size[p.axis] = period / n as f64;
            origin[p.axis] = p.min;
            wrap[p.axis] = Some(n);
        }
        let active = [true, true, dimension == Dimension::Three];
        Self {
            cell,
            size,
            origin,
            wrap,
            active,
        }
    }

    /// Inclusive range of cell coordinates the particle's box covers along
    /// `axis`, before wrapping.
    pub(super) fn span(&self, p: &ParticleSpec, axis: usize) -> (i64, i64) {
        if !self.active[axis] {
            return (0, 0);
        }
        let index = |x: f64| ((x - self.origin[axis]) / self.size[axis]).floor() as i64;
        let (lo, hi) = (
            index(p.position[axis] - p.radius),
            index(p.position[axis] + p.radius),
        );
        match self.wrap[axis] {
            // Covers the whole period: every cell once.
            Some(n) if hi - lo + 1 >= n => (0, n - 1),
            _ => (lo, hi),
        }
    }

    pub(super) fn entry_count(&self, particles: &[ParticleSpec]) -> u64 {
        particles
            .iter()
            .map(|p| {
                (0..3)
                    .map(|axis| {
                        let (lo, hi) = self.span(p, axis);
                        (hi - lo + 1) as u64
                    })
                    .product::<u64>()
            })
            .fold(0u64, u64::saturating_add)
    }

    pub(super) fn for_each_cell(&self, p: &ParticleSpec, mut visit: impl FnMut(u64)) {
        let spans: [(i64, i64); 3] = std::array::from_fn(|axis| self.span(p, axis));
        let wrapped = |axis: usize, k: i64| match self.wrap[axis] {
            Some(n) => k.rem_euclid(n),
            None => k,
        };
        for x in spans[0].0..=spans[0].1 {
            for y in spans[1].0..=spans[1].1 {
                for z in spans[2].0..=spans[2].1 {
                    visit(cell_key([wrapped(0, x), wrapped(1, y), wrapped(2, z)]));
                }
            }
        }
    }
}

/// Hash of integer cell coordinates (splitmix64 finaliser, chained).
fn cell_key(c: [i64; 3]) -> u64 {
    pub(super) fn mix(mut z: u64) -> u64 {
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    let h = mix(c[0] as u64 ^ 0x9e37_79b9_7f4a_7c15);
    let h = mix(h ^ c[1] as u64);
    mix(h ^ c[2] as u64)
}
