//! Fluid drag on a particle in a suspension: Di Felice (1994),
//! "The voidage function for fluid–particle interaction systems",
//! Int. J. Multiphase Flow 20, 153–159 — docs/spec/physics.md §2.1, Eq. 2.31–2.35:
//!
//! ```text
//! F_d = ½ C_D ρ_f (π d²/4) ε² |u − v| (u − v) ε^-(χ+1)
//! C_D = (0.63 + 4.8 / √Re)²,   Re = ρ_f d ε |u − v| / μ
//! χ   = 3.7 − 0.65 exp(−(1.5 − log10 Re)² / 2)
//! ```
//!
//! The force is linear in the slip w = u − v with the coefficient K of
//! [`drag_coefficient`]: F_d = K w. K stays finite as Re → 0 because
//! C_D |w| = (0.63 √|w| + 4.8 √(μ / (ρ_f d ε)))² has the finite limit
//! 23.04 μ / (ρ_f d ε): the drag becomes linear (Stokes-like) in the slip.

/// Particle Reynolds number Re_p = ρ d ε |w| / μ.
#[inline]
pub fn reynolds(rho: f64, mu: f64, d: f64, eps: f64, slip: f64) -> f64 {
    rho * d * eps * slip / mu
}

/// Drag coefficient C_D = (0.63 + 4.8 / √Re)² (Dallavalle's form).
#[inline]
pub fn drag_cd(re: f64) -> f64 {
    let s = 0.63 + 4.8 / re.sqrt();
    s * s
}

/// Voidage exponent χ = 3.7 − 0.65 exp(−(1.5 − log10 Re)²/2); 3.7 in the
/// limit Re → 0.
#[inline]
pub fn chi(re: f64) -> f64 {
    if re <= 0.0 {
        return 3.7;
    }
    let l = 1.5 - re.log10();
    3.7 - 0.65 * (-0.5 * l * l).exp()
}

/// K with F_d = K (u − v) for a particle of diameter `d` in a cell of void
/// fraction `eps`, at slip speed `slip` = |u − v|:
/// K = ½ C_D |w| ρ (π d²/4) ε^(1 − χ).
#[inline]
pub fn drag_coefficient(rho: f64, mu: f64, d: f64, eps: f64, slip: f64) -> f64 {
    let re = reynolds(rho, mu, d, eps, slip);
    // C_D |w| without the 1/√Re singularity.
    let s = 0.63 * slip.sqrt() + 4.8 * (mu / (rho * d * eps)).sqrt();
    let cd_w = s * s;
    0.5 * cd_w * rho * std::f64::consts::FRAC_PI_4 * d * d * eps.powf(1.0 - chi(re))
}

#[cfg(test)]
mod tests {
    use super::*;

    const RHO: f64 = 1.2;
    const MU: f64 = 1.8e-5;

    /// K w equals the formula of docs/spec/physics.md written out directly, at
    /// Re = 0.1, 1, 31.6 and 1000 (relative 1e-12).
    #[test]
    fn matches_the_written_law() {
        let d = 1e-4;
        for (eps, slip) in [(1.0, 0.015), (0.6, 0.15), (0.45, 4.74), (0.9, 150.0)] {
            let re = RHO * d * eps * slip / MU;
            let cd = (0.63 + 4.8 / re.sqrt()).powi(2);
            let chi = 3.7 - 0.65 * (-(1.5 - re.log10()).powi(2) / 2.0).exp();
            let f = 0.5
                * cd
                * RHO
                * (std::f64::consts::PI * d * d / 4.0)
                * eps
                * eps
                * slip
                * slip
                * eps.powf(-(chi + 1.0));
            let k = drag_coefficient(RHO, MU, d, eps, slip);
            assert!(
                ((k * slip - f) / f).abs() < 1e-12,
                "Re {re}: {} vs {f}",
                k * slip
            );
        }
    }

    /// χ peaks-down to 3.05 at log10 Re = 1.5 and tends to 3.7 at both
    /// ends (Di Felice 1994, Fig. 3).
    #[test]
    fn voidage_exponent_shape() {
        assert!((chi(10f64.powf(1.5)) - 3.05).abs() < 1e-12);
        assert!((chi(1e-6) - 3.7).abs() < 1e-9);
        assert!((chi(1e9) - 3.7).abs() < 1e-9);
        assert_eq!(chi(0.0), 3.7);
    }

    /// Re → 0: K tends to ½ · 23.04 μ/(ρ d ε) · ρ π d²/4 · ε^(1−3.7)
    /// = 2.88 π μ d ε^-3.7 (finite and Stokes-like: 0.96 × 3πμd at ε = 1),
    /// and is continuous there.
    #[test]
    fn finite_at_zero_slip() {
        let d = 5e-5;
        let k0 = drag_coefficient(RHO, MU, d, 1.0, 0.0);
        let stokes = 3.0 * std::f64::consts::PI * MU * d;
        assert!((k0 / stokes - 0.96).abs() < 1e-12, "{}", k0 / stokes);
        let k_small = drag_coefficient(RHO, MU, d, 1.0, 1e-9);
        assert!(((k_small - k0) / k0).abs() < 1e-4);
        let k_dense = drag_coefficient(RHO, MU, d, 0.4, 0.0);
        assert!((k_dense / k0 / 0.4f64.powf(-3.7) - 1.0).abs() < 1e-12);
        assert!((drag_cd(1.0) - 5.43f64.powi(2)).abs() < 1e-12);
    }
}
