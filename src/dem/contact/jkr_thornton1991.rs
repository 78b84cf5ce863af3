//! Adhesive elastic contact: JKR (Johnson, Kendall & Roberts 1971) normal
//! force with the tangential peeling and sliding criteria of Thornton (1991,
//! J. Phys. D 24) — docs/spec/physics.md §1.3, Eq. 2.14–2.25.
//!
//! Normal: the overlap δ_n fixes the contact radius on the stable JKR
//! branch, δ_n = a²/R* − 2√(π γ a/E*) (Eq. 2.18), solved by Newton's method
//! from a start point proven to lie right of the root (the function is
//! convex and increasing there, so the iteration converges monotonically).
//! Then F_n = 4E*a³/(3R*) − 4√(π γ E* a³) (Eq. 2.17). The contact forms when
//! the surfaces touch and breaks at the displacement-controlled separation
//! point, where dδ_n/da = 0: a_c³ = π γ R*²/(4E*), δ_c < 0.

use super::hertz::NormalState;

/// Pull-off force F_c = 3πγR* (Eq. 2.16).
#[inline]
pub fn pull_off_force(surface_energy: f64, r_star: f64) -> f64 {
    3.0 * std::f64::consts::PI * surface_energy * r_star
}

/// Overlap δ_n on the JKR branch for contact radius `a` (Eq. 2.18).
#[inline]
pub fn overlap_for_radius(e_star: f64, r_star: f64, gamma: f64, a: f64) -> f64 {
    a * a / r_star - 2.0 * (std::f64::consts::PI * gamma * a / e_star).sqrt()
}

/// Overlap (negative) at which the contact breaks under displacement control.
pub fn separation_overlap(e_star: f64, r_star: f64, gamma: f64) -> f64 {
    let a_c = (std::f64::consts::PI * gamma * r_star * r_star / (4.0 * e_star)).cbrt();
    overlap_for_radius(e_star, r_star, gamma, a_c)
}

/// JKR normal state for overlap `delta` ≥ the separation overlap.
/// Returns the state and the Hertz-equivalent load F_n^H = 4E*a³/(3R*).
pub fn jkr(e_star: f64, r_star: f64, gamma: f64, delta: f64) -> (NormalState, f64) {
    let pi = std::f64::consts::PI;
    // Radius at which the JKR surfaces just touch (δ = 0): a_j³ = 4πγR*²/E*.
    let a_j = (4.0 * pi * gamma * r_star * r_star / e_star).cbrt();
    let a_c = (pi * gamma * r_star * r_star / (4.0 * e_star)).cbrt();
    let mut a = (r_star * delta.max(0.0)).sqrt() + a_j;
    for _ in 0..60 {
        let g = overlap_for_radius(e_star, r_star, gamma, a) - delta;
        let dg = 2.0 * a / r_star - (pi * gamma / (e_star * a)).sqrt();
        if dg <= 0.0 {
            break;
        }
        let next = (a - g / dg).max(a_c);
        let done = (a - next).abs() <= 1e-15 * a;
        a = next;
        if done {
            break;
        }
    }
    let a3 = a * a * a;
    let f_h = 4.0 * e_star * a3 / (3.0 * r_star);
    let force = f_h - 4.0 * (pi * gamma * e_star * a3).sqrt();
    let f_c = pull_off_force(gamma, r_star);
    let (sh, sc) = (f_h.sqrt(), f_c.sqrt());
    let denom = 3.0 * sh - sc;
    // Eq. 2.19; it is negative between pull-off and separation, where the
    // dashpot gets no stiffness (see contact::evaluate).
    let stiffness = if denom > 0.0 {
        2.0 * e_star * a * (3.0 * sh - 3.0 * sc) / denom
    } else {
        f64::NEG_INFINITY
    };
    (
        NormalState {
            force,
            radius: a,
            stiffness,
        },
        f_h,
    )
}

/// Contact radius while peeling under tangential force `ft` (Eq. 2.20).
pub fn peeling_radius(e_star: f64, g_star: f64, r_star: f64, f_n: f64, f_c: f64, ft: f64) -> f64 {
    let disc = (4.0 * f_n * f_c + 4.0 * f_c * f_c - ft * ft * e_star / (4.0 * g_star)).max(0.0);
    (3.0 * r_star / (4.0 * e_star) * (f_n + 2.0 * f_c + disc.sqrt()))
        .max(0.0)
        .cbrt()
}

/// Tangential force at which peeling completes (Eq. 2.22).
pub fn peeling_force(e_star: f64, g_star: f64, f_n: f64, f_c: f64) -> f64 {
    4.0 * (g_star / e_star * (f_n * f_c + f_c * f_c)).max(0.0).sqrt()
}

/// Contact radius after peeling (Eq. 2.23).
pub fn peeled_radius(e_star: f64, r_star: f64, f_n: f64, f_c: f64) -> f64 {
    (3.0 * r_star / (4.0 * e_star) * (f_n + 2.0 * f_c))
        .max(0.0)
        .cbrt()
}

/// Sliding force of an adhesive contact (Eq. 2.24–2.25); `f_h` is F_n^H.
pub fn sliding_force(friction: f64, f_n: f64, f_c: f64, f_h: f64) -> f64 {
    if f_n < -0.3 * f_c {
        if f_h <= 0.0 {
            return 0.0;
        }
        friction * f_h * (1.0 - (f_h - f_n) / (3.0 * f_h)).max(0.0).powf(1.5)
    } else {
        friction * (f_n + 2.0 * f_c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const E: f64 = 4.78e9;
    const R: f64 = 2.5e-5;
    const G: f64 = 0.05;

    /// The minimum of F_n(δ) on the JKR branch is −F_c = −3πγR* (Johnson,
    /// Kendall & Roberts 1971), to 1e-6 relative.
    #[test]
    fn minimum_force_is_pull_off() {
        let dc = separation_overlap(E, R, G);
        let mut fmin = f64::INFINITY;
        let n = 200_000;
        for k in 0..=n {
            let d = dc + (-dc) * 2.0 * k as f64 / n as f64;
            fmin = fmin.min(jkr(E, R, G, d).0.force);
        }
        let fc = pull_off_force(G, R);
        assert!((fmin + fc).abs() < 1e-6 * fc, "{fmin} vs {fc}");
    }

    /// At δ = 0 the JKR force is −8/9 F_c, and at separation −5/9 F_c
    /// (closed forms of the JKR curve).
    #[test]
    fn touching_and_separation_forces() {
        let fc = pull_off_force(G, R);
        let f0 = jkr(E, R, G, 0.0).0.force;
        assert!((f0 + 8.0 / 9.0 * fc).abs() < 1e-9 * fc);
        let fs = jkr(E, R, G, separation_overlap(E, R, G)).0.force;
        assert!((fs + 5.0 / 9.0 * fc).abs() < 1e-6 * fc, "{fs}");
    }

    /// Newton solution reproduces the overlap it was given.
    #[test]
    fn radius_inverts_overlap() {
        for d in [-1e-9, 0.0, 1e-9, 1e-7, 1e-6] {
            let (s, _) = jkr(E, R, G, d);
            let back = overlap_for_radius(E, R, G, s.radius);
            assert!(
                (back - d).abs() < 1e-12 * (1e-6 + d.abs()) + 1e-20,
                "{d} {back}"
            );
        }
    }

    /// K_n of Eq. 2.19 is dF_n/dδ_n on the JKR branch.
    #[test]
    fn stiffness_matches_derivative() {
        let d = 2e-8;
        let h = 1e-13;
        let kfd = (jkr(E, R, G, d + h).0.force - jkr(E, R, G, d - h).0.force) / (2.0 * h);
        let k = jkr(E, R, G, d).0.stiffness;
        assert!((kfd - k).abs() / k.abs() < 1e-5, "{kfd} {k}");
    }

    /// Peeling radius equals the JKR radius at F_t = 0 and the peeled
    /// radius at F_t = F_peel (Thornton 1991).
    #[test]
    fn peeling_limits() {
        let (gs, fc, fnn) = (1.0e9, pull_off_force(G, R), 1e-6);
        let a0 = peeling_radius(E, gs, R, fnn, fc, 0.0);
        let a_h = (3.0 * R / (4.0 * E)
            * (fnn + 2.0 * fc + (4.0 * fnn * fc + 4.0 * fc * fc).sqrt()))
        .cbrt();
        assert!((a0 - a_h).abs() < 1e-12 * a_h);
        let fp = peeling_force(E, gs, fnn, fc);
        let ap = peeling_radius(E, gs, R, fnn, fc, fp);
        assert!((ap - peeled_radius(E, R, fnn, fc)).abs() < 1e-9 * ap);
    }
}
