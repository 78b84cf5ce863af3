//! Rayleigh critical time step (docs/spec/physics.md §1.5, Eq. 2.40–2.41):
//! Δt_c = π d / (2λ) √(ρ_s/G), λ = 0.1631 ν + 0.8766, minimised over the
//! particles (the smallest particle normally decides).

use crate::case::Case;

/// Rayleigh step of one sphere of radius `r`.
pub fn rayleigh_step(radius: f64, density: f64, youngs: f64, poisson: f64) -> f64 {
    let g = youngs / (2.0 * (1.0 + poisson));
    let lambda = 0.1631 * poisson + 0.8766;
    std::f64::consts::PI * radius / lambda * (density / g).sqrt()
}

/// Smallest Rayleigh step over the case's particles.
pub fn case_rayleigh_step(case: &Case) -> f64 {
    case.particles
        .iter()
        .map(|p| {
            let m = &case.materials[p.material];
            rayleigh_step(p.radius, m.density, m.youngs_modulus, m.poisson_ratio)
        })
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// sc_settle.md states the Rayleigh step of its 1 mm spheres
    /// (ρ = 1500, E = 8.7 GPa, ν = 0.3) as 1.136324e-6 s.
    #[test]
    fn matches_benchmark_definition() {
        let dt = rayleigh_step(0.5e-3, 1500.0, 8.7e9, 0.3);
        assert!((dt - 1.136324e-6).abs() < 1e-12, "{dt}");
    }
}
