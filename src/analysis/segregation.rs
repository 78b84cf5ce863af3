//! Segregation of binary density mixtures (docs/spec/scenarios.md §C).
//!
//! - NFLP: number fraction of light particles among the particles in the
//!   die (centre in the die box, the convention of `die::die_contents`).
//! - Volume concentration of light particles in cell i (Eq. 5.1),
//!   c_i = V_light,i / V_i, read as the light fraction of the *solid*
//!   volume in the cell (V_i = solid volume of all particles in cell i), so
//!   it does not depend on the cell's porosity; particles are shared between
//!   cells as in `partition.rs`.
//! - Concentration deviation (Eq. 5.2),
//!   D_c = sqrt( Σ_i (V_i / V_bed) ((c_i − c_m) / c_m)² ),
//!   with V_bed = Σ_i V_i (the partitioned bed) and c_m the mean light
//!   concentration of the *initial* (settled) bed, so the die's D_c measures
//!   how far the die departs from the powder that was put in the shoe.
//!
//! "Light" is the species of lower solid density in a two-species mixture
//! ([`light_species`]).

use super::partition::{ParticleView, Partition};
use crate::case::Aabb;
use serde::{Deserialize, Serialize};

/// The index of the light species: of exactly two species present (finite
/// entries of `densities`, NaN marking an absent species), the one of lower
/// solid density; None when there are not exactly two or their densities
/// are equal (to 1e-9 relative), i.e. not a density mixture.
pub fn light_species(densities: &[f64]) -> Option<u32> {
    lower_of_two(densities)
}

/// Of exactly two finite, distinct (1e-9 relative) values, the index of
/// the smaller.
pub(crate) fn lower_of_two(values: &[f64]) -> Option<u32> {
    let present: Vec<(usize, f64)> = values
        .iter()
        .copied()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .collect();
    let [(i, a), (j, b)] = present[..] else {
        return None;
    };
    if (a - b).abs() <= 1e-9 * a.abs().max(b.abs()) {
        return None;
    }
    Some(if a < b { i } else { j } as u32)
}

/// Solid volume and light solid volume per cell of a partition. The
/// buffers are reused by [`CellVolumes::measure`].
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CellVolumes {
    pub solid: Vec<f64>,
    pub light: Vec<f64>,
}

impl CellVolumes {
    /// Measure the cells of `p` over `views` (allocation-free once the
    /// buffers have the partition's size).
    pub fn measure(&mut self, p: &Partition, views: &[ParticleView], light: u32) {
        self.solid.clear();
        self.solid.resize(p.cells, 0.0);
        self.light.clear();
        self.light.resize(p.cells, 0.0);
        for v in views {
            let vol = v.volume();
            let is_light = v.species == light;
            p.for_each_share(v.pos, v.radius, |i, w| {
                self.solid[i] += w * vol;
                if is_light {
                    self.light[i] += w * vol;
                }
            });
        }
    }

    /// c_i of Eq. 5.1; NaN for an empty cell.
    pub fn concentration(&self, i: usize) -> f64 {
        if self.solid[i] > 0.0 {
            self.light[i] / self.solid[i]
        } else {
            f64::NAN
        }
    }

    pub fn concentrations(&self) -> Vec<f64> {
        (0..self.solid.len())
            .map(|i| self.concentration(i))
            .collect()
    }

    /// Light fraction of the solid volume of all cells together.
    pub fn overall(&self) -> f64 {
        let s: f64 = self.solid.iter().sum();
        if s > 0.0 {
            self.light.iter().sum::<f64>() / s
        } else {
            f64::NAN
        }
    }

    /// Solid volume of all cells (V_bed of Eq. 5.2).
    pub fn total(&self) -> f64 {
        self.solid.iter().sum()
    }
}

/// D_c of Eq. 5.2 over the cells, relative to the initial bed's mean light
/// concentration `c_m`. Empty cells carry no weight. None for an empty
/// partition or c_m ≤ 0.
pub fn concentration_deviation(cells: &CellVolumes, c_m: f64) -> Option<f64> {
    let v_bed = cells.total();
    if v_bed <= 0.0 || v_bed.is_nan() || c_m <= 0.0 || c_m.is_nan() {
        return None;
    }
    let s: f64 = (0..cells.solid.len())
        .filter(|&i| cells.solid[i] > 0.0)
        .map(|i| {
            let d = (cells.concentration(i) - c_m) / c_m;
            cells.solid[i] / v_bed * d * d
        })
        .sum();
    Some(s.sqrt())
}

/// c_m: light fraction of the solid volume of the whole bed (each particle
/// counted whole). None for no particles.
pub fn mean_concentration(views: &[ParticleView], light: u32) -> Option<f64> {
    let (mut all, mut l) = (0.0, 0.0);
    for v in views {
        all += v.volume();
        if v.species == light {
            l += v.volume();
        }
    }
    (all > 0.0).then(|| l / all)
}

/// NFLP: number of light particles in the die over the number of particles
/// in the die. None for an empty die.
pub fn nflp(views: &[ParticleView], die: &Aabb, two_d: bool, light: u32) -> Option<f64> {
    let (mut n, mut nl) = (0usize, 0usize);
    for v in views.iter().filter(|v| v.in_box(die, two_d)) {
        n += 1;
        if v.species == light {
            nl += 1;
        }
    }
    (n > 0).then(|| nl as f64 / n as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::partition::tests::view;
    use glam::DVec3;

    /// A 16 × 8 square lattice of touching particles (r = 0.5, so the
    /// bed is 16 × 8 and each of 8 columns holds exactly two lattice
    /// columns, each of 4 layers two lattice rows — nobody straddles a
    /// cell boundary). `light(i, j)` picks the light ones.
    fn lattice(light: impl Fn(usize, usize) -> bool) -> Vec<ParticleView> {
        let mut v = vec![];
        for j in 0..8 {
            for i in 0..16 {
                let s = if light(i, j) { 0 } else { 1 };
                v.push(view(0.5 + i as f64, 0.5 + j as f64, 0.5, s));
            }
        }
        v
    }

    fn partitions() -> (Partition, Partition) {
        (
            Partition::columns([0.0; 3], [16.0, 8.0, 0.0], 8),
            Partition::layers([0.0; 3], [16.0, 8.0, 0.0], 4),
        )
    }

    /// Bi-column bed (light on the left half): columns c = 1,1,1,1,0,0,0,0,
    /// every layer c = ½; c_m = ½, so every column has |c − c_m|/c_m = 1
    /// and D_c,h = 1, while D_c,v = 0.
    #[test]
    fn bi_column_bed() {
        let bed = lattice(|i, _| i < 8);
        let c_m = mean_concentration(&bed, 0).unwrap();
        assert!((c_m - 0.5).abs() < 1e-12);
        let (cols, lays) = partitions();
        let mut c = CellVolumes::default();
        c.measure(&cols, &bed, 0);
        let cc = c.concentrations();
        for (k, x) in cc.iter().enumerate() {
            let want = if k < 4 { 1.0 } else { 0.0 };
            assert!((x - want).abs() < 1e-12, "{cc:?}");
        }
        assert!((concentration_deviation(&c, c_m).unwrap() - 1.0).abs() < 1e-12);
        c.measure(&lays, &bed, 0);
        for x in c.concentrations() {
            assert!((x - 0.5).abs() < 1e-12);
        }
        assert!(concentration_deviation(&c, c_m).unwrap() < 1e-12);
    }

    /// Bi-layer LH (light on top): layers I, II are light (c = 1), III, IV
    /// heavy (c = 0): D_c,v = 1, D_c,h = 0.
    #[test]
    fn bi_layer_bed() {
        let bed = lattice(|_, j| j >= 4);
        let (cols, lays) = partitions();
        let mut c = CellVolumes::default();
        c.measure(&lays, &bed, 0);
        let cc = c.concentrations();
        assert!(
            (cc[0] - 1.0).abs() < 1e-12 && (cc[1] - 1.0).abs() < 1e-12,
            "{cc:?}"
        );
        assert!(cc[2].abs() < 1e-12 && cc[3].abs() < 1e-12, "{cc:?}");
        assert!((concentration_deviation(&c, 0.5).unwrap() - 1.0).abs() < 1e-12);
        c.measure(&cols, &bed, 0);
        assert!(concentration_deviation(&c, 0.5).unwrap() < 1e-12);
    }

    /// Two columns of equal volume with c = ¾ and ¼ around c_m = ½:
    /// D_c = sqrt(½ (½)² + ½ (½)²) = ½.
    #[test]
    fn deviation_of_three_quarters_and_one_quarter() {
        // Lattice 4 × 2: column 0 = i < 2, row j; light: 3 left, 1 right.
        let mut bed = vec![];
        for (i, j, s) in [
            (0, 0, 0),
            (1, 0, 0),
            (0, 1, 0),
            (1, 1, 1),
            (2, 0, 0),
            (3, 0, 1),
            (2, 1, 1),
            (3, 1, 1),
        ] {
            bed.push(view(0.5 + i as f64, 0.5 + j as f64, 0.5, s));
        }
        let p = Partition::columns([0.0; 3], [4.0, 2.0, 0.0], 2);
        let mut c = CellVolumes::default();
        c.measure(&p, &bed, 0);
        assert_eq!(c.concentrations(), vec![0.75, 0.25]);
        assert!((concentration_deviation(&c, 0.5).unwrap() - 0.5).abs() < 1e-12);
    }

    /// Unequal cells: cell 0 holds 2 light particles (V share ¼, c = 1),
    /// cell 1 six heavy ones (share ¾, c = 0); with c_m = ¼:
    /// D_c² = ¼ ((1 − ¼)/¼)² + ¾ (1)² = 2.25 + 0.75 = 3, D_c = √3.
    /// An empty third cell carries no weight.
    #[test]
    fn deviation_weights_by_cell_volume() {
        let mut bed = vec![view(0.5, 0.5, 0.5, 0), view(0.5, 1.5, 0.5, 0)];
        for j in 0..6 {
            bed.push(view(1.5, 0.5 + j as f64, 0.5, 1));
        }
        let p = Partition::columns([0.0; 3], [3.0, 6.0, 0.0], 3);
        let mut c = CellVolumes::default();
        c.measure(&p, &bed, 0);
        assert!(c.concentration(2).is_nan());
        let d = concentration_deviation(&c, 0.25).unwrap();
        assert!((d - 3f64.sqrt()).abs() < 1e-12, "{d}");
        assert_eq!(concentration_deviation(&c, 0.0), None);
    }

    /// c_m is by solid volume: one light particle of radius 1 and one heavy
    /// of radius 2 give c_m = 1/(1 + 8) = 1/9.
    #[test]
    fn mean_concentration_by_volume() {
        let bed = [view(0.0, 0.0, 1.0, 0), view(5.0, 0.0, 2.0, 1)];
        assert!((mean_concentration(&bed, 0).unwrap() - 1.0 / 9.0).abs() < 1e-15);
        assert_eq!(mean_concentration(&[], 0), None);
    }

    /// Die x 0–1, y 0–1: 3 light and 1 heavy inside, 2 light above the
    /// opening and one heavy at x = 1 (max is exclusive): NFLP = ¾.
    #[test]
    fn nflp_counts_centres_in_the_die() {
        let die = Aabb {
            min: DVec3::new(0.0, 0.0, -1.0),
            max: DVec3::new(1.0, 1.0, 1.0),
        };
        let bed = [
            view(0.2, 0.2, 0.1, 0),
            view(0.5, 0.2, 0.1, 0),
            view(0.8, 0.2, 0.1, 0),
            view(0.5, 0.5, 0.1, 1),
            view(0.5, 1.5, 0.1, 0),
            view(0.5, 1.1, 0.1, 0),
            view(1.0, 0.5, 0.1, 1),
        ];
        assert_eq!(nflp(&bed, &die, true, 0), Some(0.75));
        assert_eq!(nflp(&bed[4..6], &die, true, 0), None);
    }

    /// Light = lower density of exactly two present species.
    #[test]
    fn light_species_rule() {
        assert_eq!(light_species(&[7800.0, 400.0]), Some(1));
        assert_eq!(light_species(&[400.0, f64::NAN, 7800.0]), Some(0));
        assert_eq!(light_species(&[1500.0, 1500.0]), None);
        assert_eq!(light_species(&[1500.0]), None);
        assert_eq!(light_species(&[1.0, 2.0, 3.0]), None);
    }
}
