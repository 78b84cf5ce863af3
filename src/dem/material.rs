//! Material pair constants, mixed once at set-up (DESIGN.md example 3).
//!
//! Per docs/spec/physics.md §1.1–1.4: 1/E* = (1−ν1²)/E1 + (1−ν2²)/E2,
//! 1/G* = (2−ν1)/G1 + (2−ν2)/G2 with G = E/(2(1+ν)); the pair friction is the
//! smaller of the two materials' values and the pair surface energy the
//! geometric mean (docs/spec/interface.md). R* and m* depend on the particles and are
//! formed per contact.

use crate::case::{Damping, Material};
use serde::{Deserialize, Serialize};

/// Constants of one material pair (or material–wall-material pair).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairConstants {
    pub e_star: f64,
    pub g_star: f64,
    pub friction: f64,
    pub surface_energy: f64,
    pub beta: f64,
}

impl PairConstants {
    pub fn mix(a: &Material, b: &Material, beta: f64) -> Self {
        let g = |m: &Material| m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
        let e_star = 1.0
            / ((1.0 - a.poisson_ratio.powi(2)) / a.youngs_modulus
                + (1.0 - b.poisson_ratio.powi(2)) / b.youngs_modulus);
        let g_star = 1.0 / ((2.0 - a.poisson_ratio) / g(a) + (2.0 - b.poisson_ratio) / g(b));
        PairConstants {
            e_star,
            g_star,
            friction: a.friction.min(b.friction),
            surface_energy: (a.surface_energy * b.surface_energy).sqrt(),
            beta,
        }
    }

    /// JKR adhesion applies to this pair.
    pub fn adhesive(&self) -> bool {
        self.surface_energy > 0.0
    }
}

/// Square tables of pair constants indexed by material index.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PairTable {
    n: usize,
    particle_particle: Vec<PairConstants>,
    particle_wall: Vec<PairConstants>,
}

impl PairTable {
    pub fn new(materials: &[Material], damping: Damping) -> Self {
        let n = materials.len();
        let mut pp = Vec::with_capacity(n * n);
        let mut pw = Vec::with_capacity(n * n);
        for a in materials {
            for b in materials {
                pp.push(PairConstants::mix(a, b, damping.particle_particle));
                pw.push(PairConstants::mix(a, b, damping.particle_wall));
            }
        }
        PairTable {
            n,
            particle_particle: pp,
            particle_wall: pw,
        }
    }

    #[inline(always)]
    pub fn particle_particle(&self, a: usize, b: usize) -> &PairConstants {
        &self.particle_particle[a * self.n + b]
    }

    /// `particle` is the particle's material, `wall` the wall's.
    #[inline(always)]
    pub fn particle_wall(&self, particle: usize, wall: usize) -> &PairConstants {
        &self.particle_wall[particle * self.n + wall]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mat(e: f64, nu: f64) -> Material {
        Material {
            name: "m".into(),
            youngs_modulus: e,
            poisson_ratio: nu,
            density: 1000.0,
            friction: 0.3,
            surface_energy: 0.0,
        }
    }

    /// Identical materials: E* = E/(2(1−ν²)), G* = G/(2(2−ν)) (docs/spec/physics.md Eq. 2.6, 2.11).
    #[test]
    fn identical_materials_mix_to_textbook_values() {
        let m = mat(8.7e9, 0.3);
        let p = PairConstants::mix(&m, &m, 0.05);
        let g = 8.7e9 / 2.6;
        assert!((p.e_star - 8.7e9 / (2.0 * 0.91)).abs() / p.e_star < 1e-14);
        assert!((p.g_star - g / (2.0 * 1.7)).abs() / p.g_star < 1e-14);
    }
}
