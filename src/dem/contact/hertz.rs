//! Hertz normal contact of elastic spheres (Hertz 1882; docs/spec/physics.md §1.1,
//! Eq. 2.5–2.9): F_n = 4/3 E* √R* δ^{3/2}, a = √(R* δ), K_n = 2 E* a.

/// Elastic normal state of a contact for overlap `delta` > 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalState {
    /// Elastic normal force, positive when repulsive.
    pub force: f64,
    /// Contact radius.
    pub radius: f64,
    /// Normal stiffness dF_n/dδ_n used by the dashpot.
    pub stiffness: f64,
}

#[inline(always)]
pub fn hertz(e_star: f64, r_star: f64, delta: f64) -> NormalState {
    let a = (r_star * delta).sqrt();
    NormalState {
        force: 4.0 / 3.0 * e_star * a * delta,
        radius: a,
        stiffness: 2.0 * e_star * a,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// K_n is the derivative of F_n (Eq. 2.9), checked by central differences.
    #[test]
    fn stiffness_is_force_derivative() {
        let (e, r, d) = (4.78e9, 6.5e-5, 1e-8);
        let h = 1e-13;
        let k_fd = (hertz(e, r, d + h).force - hertz(e, r, d - h).force) / (2.0 * h);
        assert!((k_fd - hertz(e, r, d).stiffness).abs() / k_fd < 1e-6);
    }
}
