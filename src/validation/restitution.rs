//! Damped normal impact: coefficient of restitution against an independent
//! reference (docs/spec/physics.md §1.4, Eq. 2.26).
//!
//! With the dashpot F_d = 2β √(m* K_n) δ', K_n = 2E*√(R*δ), the relative
//! normal motion obeys
//!
//!   m* δ'' = −(4/3 E* √R* δ^{3/2} + 2β √(m* K_n) δ'),  δ(0) = 0, δ'(0) = v0,
//!
//! and e = |δ'(t_end)|/v0 at the first return to δ = 0. Because √K_n ∝
//! δ^{1/4}, e depends on β only, not on v0 (Tsuji, Tanaka & Ishida 1992).
//! The reference integrates this ODE by classical RK4 with t_c/20000 steps
//! (t_c the Hertz contact time) and interpolates δ' at the zero crossing;
//! the simulation is the real sphere–plane or sphere–sphere impact. The
//! restitution must decrease monotonically with β and match within 1 %.

use super::Check;
use super::common::{e_star, guarded, hertz_impact, particle_material, rk4, sphere_mass, steel};
use super::hertz_impact::{Impact, RADIUS};
use crate::case::Dimension;
use crate::dem::dim::Dim3;
use crate::dem::world::StepError;
use glam::DVec3;

const SOURCE: &str = "RK4 of m*δ'' = −(4/3 E*√R* δ^1.5 + 2β√(m* 2E*√(R*δ)) δ') from δ = 0, \
                      δ' = v0 to δ = 0 (physics.md Eq. 2.26; written in validation/restitution.rs)";

/// Coefficient of restitution of the damped Hertz oscillator by RK4.
pub(crate) fn restitution_reference(
    e_star: f64,
    r_star: f64,
    m_star: f64,
    beta: f64,
    v0: f64,
) -> f64 {
    let h = hertz_impact(e_star, r_star, m_star, v0).duration / 20_000.0;
    let rhs = |y: [f64; 2]| {
        let d = y[0].max(0.0);
        let kn = 2.0 * e_star * (r_star * d).sqrt();
        let elastic = 4.0 / 3.0 * e_star * r_star.sqrt() * d * d.sqrt();
        let dashpot = 2.0 * beta * (m_star * kn).sqrt() * y[1];
        [y[1], -(elastic + dashpot) / m_star]
    };
    let mut y = [0.0, v0];
    for _ in 0..1_000_000 {
        let next = rk4(rhs, y, h);
        if next[0] <= 0.0 && y[0] > 0.0 {
            // δ' is nearly constant near δ = 0 (the force vanishes there).
            let f = y[0] / (y[0] - next[0]);
            return -(y[1] + f * (next[1] - y[1])) / v0;
        }
        y = next;
    }
    panic!("damped Hertz oscillator did not separate (β = {beta})");
}

fn run(quick: bool) -> Result<Vec<Check>, StepError> {
    let (steps, wall_betas, pair_betas): (usize, &[f64], &[f64]) = if quick {
        (400, &[0.05, 0.1, 0.3], &[0.05])
    } else {
        (4000, &[0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 0.8], &[0.05, 0.3])
    };
    let v0 = 1.0;
    let (m, s) = (particle_material(), steel());
    let mass = sphere_mass(&m, RADIUS);
    let mut out = vec![];
    let mut wall_e = vec![1.0];
    for &beta in wall_betas {
        let mut imp = Impact::sphere_wall(Dimension::Three, DVec3::new(0.0, -v0, 0.0), steps);
        imp.case.damping.particle_wall = beta;
        let r = imp.run::<Dim3>()?;
        let e = r.vel_after[0].y / v0;
        wall_e.push(e);
        out.push(Check::relative(
            format!("restitution sphere–plane β = {beta}"),
            SOURCE,
            e,
            restitution_reference(e_star(&m, &s), RADIUS, mass, beta, v0),
            0.01,
            "-",
        ));
    }
    for &beta in pair_betas {
        let mut imp = Impact::sphere_sphere(Dimension::Three, v0, steps);
        imp.case.damping.particle_particle = beta;
        let r = imp.run::<Dim3>()?;
        let e = (r.vel_after[1] - r.vel_after[0]).x / v0;
        out.push(Check::relative(
            format!("restitution sphere–sphere β = {beta}"),
            SOURCE,
            e,
            restitution_reference(e_star(&m, &m), RADIUS / 2.0, mass / 2.0, beta, v0),
            0.01,
            "-",
        ));
    }
    let rise = wall_e
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::NEG_INFINITY, f64::max);
    out.push(Check::at_most(
        format!("restitution sphere–plane: largest e(β_k+1) − e(β_k) over β = 0, {wall_betas:?}"),
        "dashpot dissipation grows with β: e decreases strictly",
        rise,
        0.0,
        "-",
    ));
    Ok(out)
}

/// All checks of this family.
pub fn checks(quick: bool) -> Vec<Check> {
    guarded("restitution", || run(quick))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::common::assert_all_pass;

    /// Damped sphere–plane and sphere–sphere impacts (v0 = 1 m/s): the
    /// coefficient of restitution equals, within 1 %, the RK4 solution of
    /// m*δ'' = −(4/3 E*√R* δ^{3/2} + 2β√(m*K_n) δ') (docs/spec/physics.md Eq. 2.26),
    /// and decreases strictly with β.
    #[test]
    fn restitution_matches_damped_hertz_oscillator() {
        assert_all_pass(&checks(true));
    }

    /// The reference is velocity-independent (Tsuji et al. 1992) and
    /// elastic at β = 0.
    #[test]
    fn reference_is_velocity_independent() {
        let m = particle_material();
        let (e, r, ms) = (e_star(&m, &m), RADIUS, sphere_mass(&m, RADIUS));
        assert!((restitution_reference(e, r, ms, 0.0, 1.0) - 1.0).abs() < 1e-9);
        let a = restitution_reference(e, r, ms, 0.2, 0.1);
        let b = restitution_reference(e, r, ms, 0.2, 3.0);
        assert!((a - b).abs() < 1e-7, "{a} {b}");
    }
}
