//! Settled-bed measures and the dimensionless flow rate (docs/spec/physics.md §3).
//!
//! Bulk density ρ_b = (1 − ε) ρ_s is measured in a central window of the
//! bed (the middle half of its width and height, and of its depth in full
//! 3-D), away from walls and the free surface. A particle straddling the
//! window edge counts with the fraction of its extent inside along each
//! axis (exact for cubes, unbiased for spheres; counting whole particles by
//! their centres would carry an error of order d/L). In 2-D the
//! bed is a monolayer of spheres of thickness = mean diameter (docs/spec/physics.md
//! §1.6): ε = 1 − Σ V_sphere / (A_window d_mean).

use crate::dem::dim::{Dim, Vector};
use crate::dem::particles::Particles;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Bed measures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BedMeasures {
    pub void_fraction: f64,
    pub bulk_density: f64,
    pub mean_diameter: f64,
    /// Bed thickness l of Eq. 3.8: d_p in 2-D, the slab thickness in 3-D.
    pub thickness: f64,
    pub particles_in_window: usize,
}

/// Measure the bed formed by all particles. `slab` is the slab thickness
/// of a 3-D model (None: taken from the particles' z extent).
pub fn measure<D: Dim>(p: &Particles<D>, slab: Option<f64>) -> Option<BedMeasures> {
    let n = p.owned;
    if n == 0 {
        return None;
    }
    let dim = D::V::DIM;
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for i in 0..n {
        for k in 0..dim {
            lo[k] = lo[k].min(p.pos[i].get(k) - p.radius[i]);
            hi[k] = hi[k].max(p.pos[i].get(k) + p.radius[i]);
        }
    }
    let mean_d = 2.0 * p.radius[..n].iter().sum::<f64>() / n as f64;
    let periodic_z = dim == 3 && slab.is_some();
    let mut wlo = [0.0; 3];
    let mut whi = [0.0; 3];
    for k in 0..dim {
        if k == 2 && periodic_z {
            wlo[k] = f64::NEG_INFINITY;
            whi[k] = f64::INFINITY;
        } else {
            let q = 0.25 * (hi[k] - lo[k]);
            wlo[k] = lo[k] + q;
            whi[k] = hi[k] - q;
        }
    }
    let mut solid = 0.0;
    let mut mass = 0.0;
    let mut count = 0;
    for i in 0..n {
        let x = p.pos[i];
        let r = p.radius[i];
        let mut w = 1.0;
        for k in 0..dim {
            let a = (x.get(k) - r).max(wlo[k]);
            let b = (x.get(k) + r).min(whi[k]);
            w *= ((b - a) / (2.0 * r)).clamp(0.0, 1.0);
        }
        if w > 0.0 {
            solid += w * 4.0 / 3.0 * PI * r.powi(3);
            mass += w * p.mass[i];
            count += 1;
        }
    }
    if count == 0 {
        return None;
    }
    let area = (whi[0] - wlo[0]) * (whi[1] - wlo[1]);
    let (volume, thickness) = if dim == 2 {
        (area * mean_d, mean_d)
    } else {
        let t = slab.unwrap_or(hi[2] - lo[2]);
        let depth = if periodic_z { t } else { whi[2] - wlo[2] };
        (area * depth, t)
    };
    let solid_fraction = solid / volume;
    let rho_s = mass / solid;
    Some(BedMeasures {
        void_fraction: 1.0 - solid_fraction,
        bulk_density: solid_fraction * rho_s,
        mean_diameter: mean_d,
        thickness,
        particles_in_window: count,
    })
}

/// φ = ρ_b g^½ l b0^{3/2} (1 − k d_p/b0)^{3/2} with k = 1.5 (Eq. 3.8, 7.1):
/// M* = M̄ / φ.
pub fn beverloo_scale(bed: &BedMeasures, g: f64, die_width: f64) -> f64 {
    let k = 1.5;
    bed.bulk_density
        * g.sqrt()
        * bed.thickness
        * die_width.powf(1.5)
        * (1.0 - k * bed.mean_diameter / die_width).max(0.0).powf(1.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::dim::{Dim2, Dim3};
    use glam::{DVec2, DVec3};

    /// A hexagonal monolayer of touching equal discs has area fraction
    /// π/(2√3) = 0.9069, so ε = 1 − (2/3)(0.9069) = 0.3954 in the 2-D
    /// monolayer convention (tolerance 1 %: window edge effects).
    #[test]
    fn hexagonal_monolayer() {
        let r = 1e-4;
        let mut p = Particles::<Dim2>::default();
        let mut id = 0;
        for j in 0..60 {
            for i in 0..60 {
                let x = (2 * i + j % 2) as f64 * r;
                let y = j as f64 * 3f64.sqrt() * r;
                p.push(id, DVec2::new(x, y), DVec2::ZERO, 0.0, r, 1500.0, 0);
                id += 1;
            }
        }
        let m = measure(&p, None).unwrap();
        let expected = 1.0 - 2.0 / 3.0 * PI / (2.0 * 3f64.sqrt());
        assert!(
            (m.void_fraction - expected).abs() < 0.01 * expected,
            "{}",
            m.void_fraction
        );
        assert!((m.bulk_density - (1.0 - m.void_fraction) * 1500.0).abs() < 1e-9);
        assert!((m.thickness - 2e-4).abs() < 1e-15);
    }

    /// A simple-cubic packing has solid fraction π/6 (tolerance 1 %).
    #[test]
    fn simple_cubic() {
        let r = 1e-4;
        let mut p = Particles::<Dim3>::default();
        let mut id = 0;
        for k in 0..24 {
            for j in 0..24 {
                for i in 0..24 {
                    let x = DVec3::new(i as f64, j as f64, k as f64) * (2.0 * r);
                    p.push(id, x, DVec3::ZERO, DVec3::ZERO, r, 1000.0, 0);
                    id += 1;
                }
            }
        }
        let m = measure(&p, None).unwrap();
        assert!(
            (1.0 - m.void_fraction - PI / 6.0).abs() < 0.01 * PI / 6.0,
            "{}",
            m.void_fraction
        );
    }

    /// φ for a known bed: ρ_b = 900, g = 9.81, l = 1e-4, b0 = 2e-3, d = 5e-5.
    #[test]
    fn beverloo_scale_by_hand() {
        let bed = BedMeasures {
            void_fraction: 0.4,
            bulk_density: 900.0,
            mean_diameter: 5e-5,
            thickness: 1e-4,
            particles_in_window: 1,
        };
        let phi = beverloo_scale(&bed, 9.81, 2e-3);
        let by_hand = 900.0
            * 9.81f64.sqrt()
            * 1e-4
            * (2e-3f64).powf(1.5)
            * (1.0 - 1.5 * 5e-5 / 2e-3f64).powf(1.5);
        assert!((phi - by_hand).abs() < 1e-15 * by_hand);
    }
}
