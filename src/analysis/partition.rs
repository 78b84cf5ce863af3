//! Rectangular partitions of a bed into equal slabs (docs/spec/scenarios.md §C, §F).
//!
//! The segregation measures divide a bed into equal columns (along x) and
//! equal layers (along y): the bed in the shoe into 8 columns and 4 layers,
//! the bed in the die into 4 columns (cells 1–4, left to right) and 4
//! layers (I–IV, top to bottom; 3 for a part-filled die), and, for the size
//! mixtures of §F in full 3-D, also into slabs along z. Each partition is a
//! one-dimensional division of a box; the column partition and the layer
//! partition are separate (the horizontal and vertical D_c of Eq. 5.2 come
//! from one each).
//!
//! A particle straddling a cell boundary is shared between the cells by the
//! fraction of its extent [c − r, c + r] inside each, along every axis that
//! is weighted — the same rule as the central window of `bed.rs` (exact for
//! cubes, unbiased for spheres; counting whole particles by their centres
//! would carry an error of order d/L per cell, large for 4 cells of a
//! 7 mm die and 130 µm particles). Weighted axes: x and y always, z only for
//! a partition along z. A column or layer partition therefore takes the
//! whole depth of a thin slice or slab (as `bed.rs` does for the periodic
//! axis), so particles wrapped across a periodic boundary are not cut.

use crate::case::Aabb;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// What the analysis needs of one particle, independent of the `Dim`
/// generic (in 2-D, z = 0). `species` indexes the case's species list.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParticleView {
    pub pos: [f64; 3],
    pub radius: f64,
    pub mass: f64,
    pub species: u32,
}

impl ParticleView {
    /// Solid volume of the sphere (also in 2-D: the monolayer of spheres of
    /// docs/spec/physics.md §1.6).
    pub fn volume(&self) -> f64 {
        4.0 / 3.0 * PI * self.radius.powi(3)
    }

    /// Centre in the die box: the convention of `die::die_contents`
    /// (min inclusive, max exclusive; z ignored in 2-D).
    pub fn in_box(&self, b: &Aabb, two_d: bool) -> bool {
        let n = if two_d { 2 } else { 3 };
        (0..n).all(|k| self.pos[k] >= b.min[k] && self.pos[k] < b.max[k])
    }
}

/// Fraction of the extent [c − r, c + r] that lies in [a, b].
pub fn extent_fraction(c: f64, r: f64, a: f64, b: f64) -> f64 {
    (((c + r).min(b) - (c - r).max(a)) / (2.0 * r)).clamp(0.0, 1.0)
}

/// Bounding box of the particles' extents (None for no particles).
pub fn extent_box<'a>(
    views: impl IntoIterator<Item = &'a ParticleView>,
) -> Option<([f64; 3], [f64; 3])> {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut any = false;
    for v in views {
        any = true;
        for k in 0..3 {
            lo[k] = lo[k].min(v.pos[k] - v.radius);
            hi[k] = hi[k].max(v.pos[k] + v.radius);
        }
    }
    any.then_some((lo, hi))
}

/// A box `[lo, hi]` divided into `cells` equal slabs along `axis`
/// (0 = x, 1 = y, 2 = z). Cell 0 is the slab at the low end of the axis,
/// except with `top_down`, where cell 0 is the top one (layer I of the
/// reference study's numbering).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Partition {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub axis: usize,
    pub cells: usize,
    pub top_down: bool,
}

impl Partition {
    /// `n` columns, numbered left to right.
    pub fn columns(lo: [f64; 3], hi: [f64; 3], n: usize) -> Self {
        Partition {
            lo,
            hi,
            axis: 0,
            cells: n,
            top_down: false,
        }
    }

    /// `n` layers, numbered top to bottom (I, II, ...).
    pub fn layers(lo: [f64; 3], hi: [f64; 3], n: usize) -> Self {
        Partition {
            lo,
            hi,
            axis: 1,
            cells: n,
            top_down: true,
        }
    }

    /// `n` slabs along z, numbered front (low z) to back.
    pub fn depth(lo: [f64; 3], hi: [f64; 3], n: usize) -> Self {
        Partition {
            lo,
            hi,
            axis: 2,
            cells: n,
            top_down: false,
        }
    }

    /// Call `f(cell, w)` for every cell holding a share w > 0 of the
    /// particle at `pos` with radius `r` (w = product of the fractions of
    /// its extent inside the cell along the weighted axes).
    pub fn for_each_share(&self, pos: [f64; 3], r: f64, mut f: impl FnMut(usize, f64)) {
        let a = self.axis;
        // `partial_cmp` keeps NaN bounds or radii out as well.
        let positive = |x: f64| x.partial_cmp(&0.0) == Some(std::cmp::Ordering::Greater);
        if self.cells == 0 || !positive(self.hi[a] - self.lo[a]) || !positive(r) {
            return;
        }
        let mut w_other = 1.0;
        for (k, &x) in pos.iter().enumerate().take(2) {
            if k != a {
                w_other *= extent_fraction(x, r, self.lo[k], self.hi[k]);
            }
        }
        if w_other <= 0.0 {
            return;
        }
        let n = self.cells;
        let h = (self.hi[a] - self.lo[a]) / n as f64;
        let first = ((pos[a] - r - self.lo[a]) / h).floor().max(0.0);
        let last = ((pos[a] + r - self.lo[a]) / h).floor().min((n - 1) as f64);
        if first > last || first.is_nan() || last.is_nan() {
            return;
        }
        for j in first as usize..=last as usize {
            let cl = self.lo[a] + j as f64 * h;
            let ch = if j + 1 == n {
                self.hi[a]
            } else {
                self.lo[a] + (j + 1) as f64 * h
            };
            let w = w_other * extent_fraction(pos[a], r, cl, ch);
            if w > 0.0 {
                f(if self.top_down { n - 1 - j } else { j }, w);
            }
        }
    }
}

/// How the bed in the die is partitioned (docs/spec/scenarios.md §C, §F). The
/// defaults are the reference study's: 4 columns, 4 layers, 3 layers for a
/// part-filled die.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DiePartitionRule {
    pub columns: usize,
    pub layers: usize,
    /// Layers of a part-filled die.
    pub part_filled_layers: usize,
    /// A die is part-filled when its fill fraction is below this.
    pub full_from: f64,
    /// Slabs along z (full 3-D only).
    pub depth_cells: usize,
}

impl Default for DiePartitionRule {
    fn default() -> Self {
        DiePartitionRule {
            columns: 4,
            layers: 4,
            part_filled_layers: 3,
            full_from: 0.75,
            depth_cells: 4,
        }
    }
}

/// The bed actually in the die and its partitions.
#[derive(Debug, Clone, PartialEq)]
pub struct DieBed {
    /// Top of the bed in the die: the highest particle top among the
    /// particles whose centres are in the die, capped at the die opening.
    pub top: f64,
    pub layers: usize,
    pub columns: Partition,
    pub layers_partition: Partition,
    /// Present in full 3-D only.
    pub depth: Option<Partition>,
}

impl DiePartitionRule {
    /// Number of layers for a die whose fill fraction (δ, or the bed height
    /// over the die depth when δ is not known) is `fill` and whose bed is
    /// `height` high, of particles of mean diameter `d`: `layers` when
    /// `fill` ≥ `full_from` (0.75), else `part_filled_layers` (3) — the
    /// reference study's "e.g. 3 layers" for a part-filled die — and never
    /// so many that a layer is thinner than one particle diameter (at least
    /// one layer).
    pub fn layer_count(&self, fill: f64, height: f64, d: f64) -> usize {
        let n = if fill >= self.full_from {
            self.layers
        } else {
            self.part_filled_layers
        };
        // The 1e-9 keeps a bed of exactly n diameters at n layers.
        let fit = if d > 0.0 {
            (height / d * (1.0 + 1e-9)).floor().max(1.0)
        } else {
            1.0
        };
        n.min(fit as usize).max(1)
    }

    /// Partition the bed actually in the die: x between the die walls, y
    /// from the die floor up to the bed top (the highest particle top of
    /// the particles in the die, capped at the die opening), so a
    /// part-filled die is divided over its bed, not its empty volume; in
    /// full 3-D (`depth`), z over the extent of those particles within the
    /// die box. `fill` is the fill fraction for [`layer_count`]
    /// (None: the bed height over the die depth). None when the die holds
    /// no particle.
    ///
    /// [`layer_count`]: DiePartitionRule::layer_count
    pub fn die_bed(
        &self,
        die: &Aabb,
        views: &[ParticleView],
        two_d: bool,
        depth: bool,
        fill: Option<f64>,
    ) -> Option<DieBed> {
        let inside: Vec<&ParticleView> = views.iter().filter(|v| v.in_box(die, two_d)).collect();
        let (elo, ehi) = extent_box(inside.iter().copied())?;
        let mean_d = 2.0 * inside.iter().map(|v| v.radius).sum::<f64>() / inside.len() as f64;
        let top = ehi[1].min(die.max.y);
        let height = top - die.min.y;
        let fill = fill.unwrap_or(height / (die.max.y - die.min.y));
        let layers = self.layer_count(fill, height, mean_d);
        let lo = [die.min.x, die.min.y, elo[2].max(die.min.z)];
        let hi = [die.max.x, top, ehi[2].min(die.max.z)];
        Some(DieBed {
            top,
            layers,
            columns: Partition::columns(lo, hi, self.columns),
            layers_partition: Partition::layers(lo, hi, layers),
            depth: (depth && !two_d).then(|| Partition::depth(lo, hi, self.depth_cells)),
        })
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use glam::DVec3;

    pub fn view(x: f64, y: f64, r: f64, species: u32) -> ParticleView {
        ParticleView {
            pos: [x, y, 0.0],
            radius: r,
            mass: 1000.0 * 4.0 / 3.0 * PI * r.powi(3),
            species,
        }
    }

    fn shares(p: &Partition, v: &ParticleView) -> Vec<f64> {
        let mut out = vec![0.0; p.cells];
        p.for_each_share(v.pos, v.radius, |i, w| out[i] += w);
        out
    }

    /// A particle centred on the boundary between columns 1 and 2 of four
    /// unit columns has half its extent in each: shares [0, ½, ½, 0].
    #[test]
    fn straddling_particle_is_split_by_extent() {
        let p = Partition::columns([0.0, 0.0, 0.0], [4.0, 1.0, 0.0], 4);
        let s = shares(&p, &view(2.0, 0.5, 0.25, 0));
        assert_eq!(s, vec![0.0, 0.5, 0.5, 0.0]);
    }

    /// Layers count from the top: a particle at y = 0.9 of a unit-high box
    /// with 4 layers is in layer I (cell 0), one at y = 0.1 in layer IV.
    #[test]
    fn layers_are_numbered_top_down() {
        let p = Partition::layers([0.0, 0.0, 0.0], [1.0, 1.0, 0.0], 4);
        assert_eq!(
            shares(&p, &view(0.5, 0.9, 0.05, 0)),
            vec![1.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            shares(&p, &view(0.5, 0.1, 0.05, 0)),
            vec![0.0, 0.0, 0.0, 1.0]
        );
    }

    /// A particle sticking out of the box through its side by a quarter of
    /// its diameter keeps ¾ of its share (cross-axis weighting); one wholly
    /// outside has none; z is not weighted for a column partition.
    #[test]
    fn cross_axis_weighting() {
        let p = Partition::columns([0.0, 0.0, 0.0], [1.0, 1.0, 0.0], 2);
        let mut v = view(0.25, 0.95, 0.1, 0);
        v.pos[2] = 5.0;
        let s = shares(&p, &v);
        assert!((s[0] - 0.75).abs() < 1e-12 && s[1] == 0.0, "{s:?}");
        assert_eq!(shares(&p, &view(0.25, 1.2, 0.1, 0)), vec![0.0, 0.0]);
        let d = Partition::depth([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], 2);
        let mut v = view(0.5, 0.5, 0.1, 0);
        v.pos[2] = 0.5;
        let s = shares(&d, &v);
        assert!(
            (s[0] - 0.5).abs() < 1e-12 && (s[1] - 0.5).abs() < 1e-12,
            "{s:?}"
        );
    }

    /// Rule of the part-filled die: fill ≥ 0.75 → 4 layers, below → 3,
    /// and never layers thinner than one diameter.
    #[test]
    fn layer_count_rule() {
        let r = DiePartitionRule::default();
        assert_eq!(r.layer_count(0.9, 7e-3, 1.3e-4), 4);
        assert_eq!(r.layer_count(0.75, 7e-3, 1.3e-4), 4);
        assert_eq!(r.layer_count(0.6, 4e-3, 1.3e-4), 3);
        assert_eq!(r.layer_count(0.05, 2.7e-4, 1.3e-4), 2);
        assert_eq!(r.layer_count(0.01, 1e-4, 1.3e-4), 1);
    }

    /// Die 1 × 2 (x 0–1, y 0–2): particles of radius 0.1 with centres in
    /// the die up to y = 0.9 (top 1.0), one above the opening: the bed is
    /// x 0–1, y 0–1; fill = 0.5 by height → 3 layers of 1/3.
    #[test]
    fn die_bed_of_a_part_filled_die() {
        let die = Aabb {
            min: DVec3::new(0.0, 0.0, -1.0),
            max: DVec3::new(1.0, 2.0, 1.0),
        };
        let views = [
            view(0.1, 0.1, 0.1, 0),
            view(0.5, 0.9, 0.1, 0),
            view(0.5, 2.5, 0.1, 0),
        ];
        let b = DiePartitionRule::default()
            .die_bed(&die, &views, true, false, None)
            .unwrap();
        assert!((b.top - 1.0).abs() < 1e-15);
        assert_eq!(b.layers, 3);
        assert_eq!(b.layers_partition.hi[1], b.top);
        assert_eq!(b.columns.lo[0], 0.0);
        assert_eq!(b.columns.hi[0], 1.0);
        assert!(b.depth.is_none());
        // Given δ = 0.8, the same bed gets the full four layers.
        let b = DiePartitionRule::default()
            .die_bed(&die, &views, true, false, Some(0.8))
            .unwrap();
        assert_eq!(b.layers, 4);
        assert!(
            DiePartitionRule::default()
                .die_bed(&die, &views[2..], true, false, None)
                .is_none()
        );
    }
}
