//! Air-sensitivity index (docs/spec/physics.md §3, Eq. 3.21, 4.1–4.3):
//! ξ = Ar·Φ_p with Ar = ρ_a(ρ_s − ρ_a) g d³/η² and Φ_p = ρ_s/ρ_a;
//! ζ = (ln ξ_c − ln ξ)/ln ξ_c with ξ_c = 9.56e6. ζ ≤ 0: air-inert;
//! 0 < ζ < 1: air-sensitive.

/// Critical air sensitivity ξ_c.
pub const XI_CRITICAL: f64 = 9.56e6;
/// Universal gas constant used by the reference study (J/(mol K)).
pub const GAS_CONSTANT: f64 = 8.314472;

/// Ideal-gas density p M/(R T).
pub fn gas_density(pressure: f64, molar_mass: f64, temperature: f64) -> f64 {
    pressure * molar_mass / (GAS_CONSTANT * temperature)
}

/// Air at 101325 Pa and 293 K (≈ 1.2 kg/m³).
pub fn air_density() -> f64 {
    gas_density(101325.0, 0.0288, 293.0)
}

/// ζ for a particle of diameter `d` and solid density `rho_s` in a gas of
/// density `rho_a` and viscosity `eta`, under gravity `g`.
pub fn index(d: f64, rho_s: f64, rho_a: f64, eta: f64, g: f64) -> f64 {
    let ar = rho_a * (rho_s - rho_a) * g * d.powi(3) / (eta * eta);
    let xi = ar * rho_s / rho_a;
    (XI_CRITICAL.ln() - xi.ln()) / XI_CRITICAL.ln()
}

/// Regime label of an index.
pub fn regime(zeta: f64) -> &'static str {
    if zeta > 0.0 {
        "air-sensitive"
    } else {
        "air-inert"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// docs/spec/physics.md §3: d = 130 µm, ρ_s = 400 → ζ ≈ 0.42; ρ_s = 7800 → ζ ≈ 0.05
    /// (air at 101325 Pa, 293 K, η = 1.8e-5 Pa s). Tolerance ±0.005, the
    /// precision of the quoted values.
    #[test]
    fn reference_values() {
        let rho_a = air_density();
        assert!((rho_a - 1.198).abs() < 1e-3);
        let z1 = index(130e-6, 400.0, rho_a, 1.8e-5, 9.81);
        let z2 = index(130e-6, 7800.0, rho_a, 1.8e-5, 9.81);
        assert!((z1 - 0.42).abs() < 0.005, "{z1}");
        assert!((z2 - 0.05).abs() < 0.005, "{z2}");
        assert_eq!(regime(z1), "air-sensitive");
        assert_eq!(regime(-0.1), "air-inert");
    }
}
