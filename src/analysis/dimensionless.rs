//! Dimensionless groups of the analysis (docs/spec/physics.md §3, Eq. 3.10–3.11,
//! 3.21, 4.1, 7.1).
//!
//! - η* = η / (ρ_b g^½ b0^(3/2)), d_p* = d_p / b0 (Eq. 3.10–3.11): the
//!   gas viscosity and the particle size against the die opening b0 and
//!   the bed's bulk density ρ_b.
//! - (η*)^(−2/5) (d_p*)^(3/5): the combined group on which the reference
//!   study separates air-sensitive from air-inert powders.
//! - Ar = ρ_a (ρ_s − ρ_a) g d_p³ / η², Φ_p = ρ_s / ρ_a (Eq. 3.21) and the
//!   air sensitivity ξ = Ar Φ_p (Eq. 4.1), whose index ζ is
//!   `air_sensitivity::index` (Eq. 4.3).
//! - m/φ, the die mass normalised by the Beverloo scale φ of Eq. 3.8
//!   (`bed::beverloo_scale`), against time (Eq. 7.1): its mean slope is M*.
//!
//! A run in vacuum still gets these groups, for air (`air_sensitivity::
//! air_density`, 101325 Pa and 293 K, and [`AIR_VISCOSITY`]): they
//! classify the powder, not the run.

/// Viscosity of air at 293 K (Pa s), the reference study's value.
pub const AIR_VISCOSITY: f64 = 1.8e-5;

/// η* (Eq. 3.10).
pub fn eta_star(eta: f64, bulk_density: f64, g: f64, b0: f64) -> f64 {
    eta / (bulk_density * g.sqrt() * b0.powf(1.5))
}

/// d_p* (Eq. 3.11).
pub fn dp_star(d: f64, b0: f64) -> f64 {
    d / b0
}

/// (η*)^(−2/5) (d_p*)^(3/5).
pub fn beverloo_group(eta_star: f64, dp_star: f64) -> f64 {
    eta_star.powf(-0.4) * dp_star.powf(0.6)
}

/// Archimedes number Ar (Eq. 3.21).
pub fn archimedes(rho_a: f64, rho_s: f64, g: f64, d: f64, eta: f64) -> f64 {
    rho_a * (rho_s - rho_a) * g * d.powi(3) / (eta * eta)
}

/// Density ratio Φ_p = ρ_s / ρ_a (Eq. 3.21).
pub fn density_ratio(rho_s: f64, rho_a: f64) -> f64 {
    rho_s / rho_a
}

/// (time, m/φ) for die-mass samples (time, m) (Eq. 7.1).
pub fn m_over_phi(samples: &[(f64, f64)], phi: f64) -> Vec<(f64, f64)> {
    samples.iter().map(|&(t, m)| (t, m / phi)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::air_sensitivity::{XI_CRITICAL, air_density, index};

    /// Numbers chosen to come out round: η = 16, ρ_b = 1000, g = 4
    /// (√g = 2), b0 = 0.04 (b0^1.5 = 0.008) → η* = 16/16 = 1; d = 0.004 →
    /// d* = 0.1 and the group = 1 · 0.1^0.6 = 10^−0.6.
    #[test]
    fn eta_star_dp_star_and_group() {
        let e = eta_star(16.0, 1000.0, 4.0, 0.04);
        assert!((e - 1.0).abs() < 1e-12, "{e}");
        let d = dp_star(0.004, 0.04);
        assert!((d - 0.1).abs() < 1e-15);
        assert!((beverloo_group(e, d) - 10f64.powf(-0.6)).abs() < 1e-12);
        // The group falls as η* grows: η* = 32 gives 2^−0.4 of it.
        let r = beverloo_group(32.0, 0.1) / beverloo_group(1.0, 0.1);
        assert!((r - 32f64.powf(-0.4)).abs() < 1e-12);
    }

    /// Ar = 1 · (3 − 1) · 4 · 0.5³ / 1² = 1 and Φ_p = 3 for ρ_a = 1,
    /// ρ_s = 3, g = 4, d = 0.5, η = 1.
    #[test]
    fn archimedes_and_density_ratio() {
        assert_eq!(archimedes(1.0, 3.0, 4.0, 0.5, 1.0), 1.0);
        assert_eq!(density_ratio(3.0, 1.0), 3.0);
    }

    /// ξ = Ar Φ_p built from these functions gives the same ζ as
    /// `air_sensitivity::index` (Eq. 4.3), for the 130 µm, ρ_s = 400 powder
    /// of docs/spec/physics.md §3 (the reference values themselves are tested there).
    #[test]
    fn xi_consistent_with_the_index() {
        let rho_a = air_density();
        let xi =
            archimedes(rho_a, 400.0, 9.81, 130e-6, AIR_VISCOSITY) * density_ratio(400.0, rho_a);
        let zeta = (XI_CRITICAL.ln() - xi.ln()) / XI_CRITICAL.ln();
        let z = index(130e-6, 400.0, rho_a, AIR_VISCOSITY, 9.81);
        assert!((zeta - z).abs() < 1e-12, "{zeta} {z}");
    }

    /// m/φ of a linear die-mass curve m = 3t with φ = 2 is 1.5 t.
    #[test]
    fn normalised_mass() {
        let s = [(0.0, 0.0), (1.0, 3.0), (2.0, 6.0)];
        assert_eq!(
            m_over_phi(&s, 2.0),
            vec![(0.0, 0.0), (1.0, 1.5), (2.0, 3.0)]
        );
    }
}
