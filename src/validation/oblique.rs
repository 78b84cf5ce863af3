//! Elastic oblique impact of a sphere on a plane (β = 0, no initial spin):
//! the rebound against the elastic solution of Maw, Barber & Fawcett (1976)
//! (also Thornton & Yin 1991; normalised by Wu, Thornton & Li 2003).
//!
//! With k = 4G*/(μE*) (= 2(1 − ν)/(μ(2 − ν)) for like materials) the
//! incidence is Ψ1 = k v_t/v_n and the rebound of the contact point
//! Ψ2 = k v_c'/v_n, where v_c' = v_t' + ω_z' R is the tangential velocity of
//! the contact point after the impact and v_n the normal approach speed.
//! Here the sphere moves along +x over the floor y = 0, so friction spins it
//! to ω_z < 0.
//!
//! - Gross sliding (Ψ1 > 4χ − 1, χ = (1 − ν)/(2 − ν)·(1 + mR²/I), above ≈ 60°
//!   here): the tangential impulse is μ·2mv_n exactly, so
//!   v_t' = v_t − 2μv_n and −ω_z'R = 5μv_n; checked within 0.5 %.
//! - Smaller angles (micro-slip, sticking, force reversal): no closed form,
//!   and no tabulated values of the published curves were found, so the
//!   reference is computed here, independently of the contact law under
//!   test, by the method of dimensionality reduction (MDR; Popov & Heß
//!   2015): within the Cattaneo–Mindlin approximations (uncoupled normal
//!   and tangential problems, as in Maw et al.) the contact of a sphere is
//!   a 1-D bed of independent springs of normal stiffness E* dx and
//!   tangential stiffness 4G* dx at |x| < a, each sticking until its
//!   Coulomb limit μE*(δ − x²/R)/(4G*), for any history of normal and
//!   tangential loading. With Hertz for the normal force it is integrated
//!   with a fine fixed step.
//! - Where the reference has Ψ2 < −0.1 (here 1 ≲ Ψ1 < 4χ − 1) the
//!   contact point's tangential velocity is reversed by the tangential
//!   compliance (Maw et al. 1976); the simulation must give Ψ2 < 0 there.
//!   For a solid sphere with ν ≈ 0.3 the reference has Ψ2 > 0 again for
//!   Ψ1 ≲ 0.9 (Ψ2/Ψ1 → +0.23 as Ψ1 → 0); it is negative from small Ψ1 on
//!   only for smaller χ, e.g. the thin diametral slice (χ = 1.256) of Maw
//!   et al.'s Fig. 1.
//!
//! Both rebound quantities follow from the one tangential impulse J, so the
//! checks compare the normalised spin Ĵ = −ω_z'R/(5μv_n) = J/(2μmv_n)
//! (1 in gross sliding) and Ψ2 = Ψ1 − 4χĴ, with absolute tolerances. Below
//! Ψ1 ≈ 2 the law of docs/spec/physics.md §1.2 (Thornton & Yin 1991) departs from
//! the reference: in its stick branch (θ = 1) it keeps the tangential
//! force carried by the annulus that leaves the contact while the contact
//! shrinks during restitution, which the exact solution releases (the
//! reason for the "rescaled" Mindlin variants of LAMMPS, after Thornton,
//! Cummins & Cleary 2013). At Ψ1 ≈ 0.5 this makes Ĵ lower by ≈ 0.02 and Ψ2
//! higher by ≈ 0.13. The tolerance there is 0.03 in Ĵ; from Ψ1 = 2 on,
//! where the law and the reference agree, it is 0.01.

use super::Check;
use super::common::{e_star, g_star, guarded, hertz_force, particle_material, sphere_mass, steel};
use super::hertz_impact::{Impact, RADIUS};
use crate::case::Dimension;
use crate::dem::dim::Dim3;
use crate::dem::world::StepError;
use glam::DVec3;

/// Normal approach speed (m/s); low, so that δ/R ≈ 5e-4 and the lever
/// arm R − δ the core uses is R to well inside the tolerances.
const V_N: f64 = 0.1;

/// The elastic sphere–plane pair, for the reference.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sphere {
    pub mass: f64,
    pub radius: f64,
    pub inertia: f64,
    pub e_star: f64,
    pub g_star: f64,
    pub mu: f64,
}

impl Sphere {
    /// The particle material sphere of radius [`RADIUS`] on steel.
    pub fn on_steel() -> Self {
        let (m, s) = (particle_material(), steel());
        let mass = sphere_mass(&m, RADIUS);
        Sphere {
            mass,
            radius: RADIUS,
            inertia: 0.4 * mass * RADIUS * RADIUS,
            e_star: e_star(&m, &s),
            g_star: g_star(&m, &s),
            mu: m.friction.min(s.friction),
        }
    }

    /// k = 4G*/(μE*), the factor of Ψ = k v/v_n.
    pub fn psi_factor(&self) -> f64 {
        4.0 * self.g_star / (self.mu * self.e_star)
    }

    /// Rebound (v_t', ω_z') of an impact at (v_t, −v_n) without spin, by
    /// the method of dimensionality reduction with `springs` springs on
    /// the half-line and about `steps` steps per contact.
    pub fn rebound_mdr(&self, v_t: f64, v_n: f64, springs: usize, steps: usize) -> (f64, f64) {
        let (r, m) = (self.radius, self.mass);
        let hertz = super::common::hertz_impact(self.e_star, r, m, v_n);
        let mut bed = SpringBed::new(self, (r * hertz.max_overlap).sqrt(), springs);
        let dt = hertz.duration / steps as f64;
        let (mut delta, mut w_n, mut vt, mut wz) = (0.0, v_n, v_t, 0.0);
        loop {
            // Drift: normal first, then the tangential increment with the
            // new contact radius (Thornton & Yin's ordering).
            delta += w_n * dt;
            if delta <= 0.0 {
                return (vt, wz);
            }
            let ft = -bed.advance(delta, (vt + wz * r) * dt);
            // Kick.
            w_n -= hertz_force(self.e_star, r, delta) / m * dt;
            vt += ft / m * dt;
            wz += r * ft / self.inertia * dt;
        }
    }
}

/// The MDR spring bed of a sphere on a plane: springs at x_k = (k + ½)h on
/// the half-line, mirrored on the other side, each of tangential stiffness
/// 4G*h and displacement u_k, in contact while x_k < a = √(Rδ).
pub(crate) struct SpringBed {
    x: Vec<f64>,
    u: Vec<f64>,
    h: f64,
    radius: f64,
    g_star: f64,
    /// μE*/(4G*): the Coulomb limit of a spring is this × its normal
    /// displacement δ − x²/R.
    limit: f64,
}

impl SpringBed {
    /// A bed reaching 2 % beyond the largest contact radius `a_max`.
    pub fn new(s: &Sphere, a_max: f64, springs: usize) -> Self {
        let h = 1.02 * a_max / springs as f64;
        SpringBed {
            x: (0..springs).map(|k| (k as f64 + 0.5) * h).collect(),
            u: vec![0.0; springs],
            h,
            radius: s.radius,
            g_star: s.g_star,
            limit: s.mu * s.e_star / (4.0 * s.g_star),
        }
    }

    /// Move the body's contact point by `du` at normal approach `delta`;
    /// returns the tangential force the springs exert along +du on the
    /// plane (the body receives its negative). Springs out of contact
    /// relax; springs in contact stick until their Coulomb limit.
    pub fn advance(&mut self, delta: f64, du: f64) -> f64 {
        let a = (self.radius * delta.max(0.0)).sqrt();
        let mut sum = 0.0;
        for (uk, &xk) in self.u.iter_mut().zip(&self.x) {
            if xk < a {
                let lim = self.limit * (delta - xk * xk / self.radius);
                *uk = (*uk + du).clamp(-lim, lim);
                sum += *uk;
            } else {
                *uk = 0.0;
            }
        }
        // Both sides of the axis: 2 · 4G*h per spring.
        8.0 * self.g_star * self.h * sum
    }
}

/// One DEM oblique impact at incidence `angle` (degrees from the normal)
/// with normal speed [`V_N`]: returns (v_t', ω_z').
fn rebound_dem(angle: f64, steps: usize) -> Result<(f64, f64), StepError> {
    let v_t = V_N * angle.to_radians().tan();
    let imp = Impact::sphere_wall(Dimension::Three, DVec3::new(v_t, -V_N, 0.0), steps);
    let r = imp.run::<Dim3>()?;
    Ok((r.vel_after[0].x, r.spin_after[0].z))
}

/// Absolute tolerances on the normalised impulse Ĵ = −ω_z'R/(5μv_n) for
/// Ψ1 ≥ 2 and Ψ1 < 2 (module docs).
const TOL_IMPULSE_SLIP: f64 = 0.01;
const TOL_IMPULSE_STICK: f64 = 0.03;

fn run(quick: bool) -> Result<Vec<Check>, StepError> {
    let (steps, springs, ref_steps, partial, sliding): (usize, usize, usize, &[f64], &[f64]) =
        if quick {
            (400, 200, 2000, &[10.0, 25.0, 40.0, 50.0], &[70.0, 85.0])
        } else {
            (
                4000,
                800,
                8000,
                &[
                    2.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0, 40.0, 45.0, 50.0, 55.0, 58.0,
                ],
                &[62.0, 65.0, 70.0, 75.0, 80.0, 85.0],
            )
        };
    let s = Sphere::on_steel();
    let k = s.psi_factor();
    let chi4 = 7.0 * s.mu * k;
    let mut out = vec![];
    for &angle in partial {
        let v_t = V_N * angle.to_radians().tan();
        let psi1 = k * v_t / V_N;
        let (vt, wz) = rebound_dem(angle, steps)?;
        let (vt_ref, wz_ref) = s.rebound_mdr(v_t, V_N, springs, ref_steps);
        let psi2 = k * (vt + wz * s.radius) / V_N;
        let psi2_ref = k * (vt_ref + wz_ref * s.radius) / V_N;
        let impulse = |wz: f64| -wz * s.radius / (5.0 * s.mu * V_N);
        let tol = if psi1 >= 2.0 {
            TOL_IMPULSE_SLIP
        } else {
            TOL_IMPULSE_STICK
        };
        out.push(Check::absolute(
            format!("oblique {angle}° (Ψ1 = {psi1:.3}): spin −ω_z'R/(5μv_n)"),
            "Maw, Barber & Fawcett (1976) elastic oblique impact, computed by MDR \
             (Popov & Heß 2015) in validation/oblique.rs",
            impulse(wz),
            impulse(wz_ref),
            tol,
            "-",
        ));
        out.push(Check::absolute(
            format!("oblique {angle}° (Ψ1 = {psi1:.3}): Ψ2"),
            "Maw, Barber & Fawcett (1976), computed by MDR in validation/oblique.rs; \
             tolerance 4χ × that of the spin",
            psi2,
            psi2_ref,
            chi4 * tol,
            "-",
        ));
        if psi2_ref < -0.1 {
            out.push(Check::at_most(
                format!("oblique {angle}° (Ψ1 = {psi1:.3}): Ψ2 < 0"),
                "Maw, Barber & Fawcett (1976): tangential compliance reverses the \
                 contact point's tangential velocity (reference Ψ2 < −0.1 here)",
                psi2,
                0.0,
                "-",
            ));
        }
    }
    for &angle in sliding {
        let v_t = V_N * angle.to_radians().tan();
        let (vt, wz) = rebound_dem(angle, steps)?;
        out.push(Check::relative(
            format!("oblique {angle}° gross sliding: v_t'"),
            "sliding throughout (Ψ1 > 4χ − 1), impulse μ·2mv_n: v_t' = v_t − 2μv_n",
            vt,
            v_t - 2.0 * s.mu * V_N,
            0.005,
            "m/s",
        ));
        out.push(Check::relative(
            format!("oblique {angle}° gross sliding: −ω_z'R"),
            "sliding throughout, impulse μ·2mv_n: ωR = 5μv_n (I = 2/5 mR²)",
            -wz * s.radius,
            5.0 * s.mu * V_N,
            0.005,
            "m/s",
        ));
    }
    Ok(out)
}

/// All checks of this family.
pub fn checks(quick: bool) -> Vec<Check> {
    guarded("oblique impact", || run(quick))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::common::assert_all_pass;

    /// Elastic oblique sphere–plane impacts (v_n = 0.1 m/s, μ = 0.3): in
    /// gross sliding v_t' = v_t − 2μv_n and ωR = 5μv_n within 0.5 %; at
    /// smaller angles Ψ2 and the rebound spin agree with the Maw, Barber &
    /// Fawcett (1976) solution (computed by MDR), and Ψ2 < 0 for Ψ1 < 1.
    #[test]
    fn oblique_impact_follows_maw_barber_fawcett() {
        assert_all_pass(&checks(true));
    }

    /// At constant normal force the spring bed reproduces the Cattaneo–
    /// Mindlin loading curve F = μF_n[1 − (1 − δ_t/δ_slip)^{3/2}] and the
    /// Mindlin–Deresiewicz unloading curve within 0.5 %.
    #[test]
    fn spring_bed_follows_cattaneo_mindlin() {
        let s = Sphere::on_steel();
        let delta = 1e-8;
        let a = (s.radius * delta).sqrt();
        let fn_ = hertz_force(s.e_star, s.radius, delta);
        let slip = 3.0 * s.mu * fn_ / (16.0 * s.g_star * a);
        let mut bed = SpringBed::new(&s, a, 2000);
        let n = 1000;
        let d1 = 0.7 * slip;
        let mut f1 = 0.0;
        for k in 1..=n {
            f1 = bed.advance(delta, d1 / n as f64);
            let d = d1 * k as f64 / n as f64;
            let exact = s.mu * fn_ * (1.0 - (1.0 - d / slip).powf(1.5));
            assert!((f1 - exact).abs() < 5e-3 * exact, "{k}: {f1} {exact}");
        }
        for k in 1..=n {
            let f = bed.advance(delta, -d1 / n as f64);
            let back = d1 * k as f64 / n as f64;
            let exact = f1 - 2.0 * s.mu * fn_ * (1.0 - (1.0 - back / (2.0 * slip)).powf(1.5));
            assert!((f - exact).abs() < 5e-3 * s.mu * fn_, "{k}: {f} {exact}");
        }
    }

    /// The reference reproduces the sliding limit at 80° and the
    /// no-friction limit (μ → 0: no tangential impulse).
    #[test]
    fn mdr_reference_limits() {
        let s = Sphere::on_steel();
        let v_t = V_N * 80f64.to_radians().tan();
        let (vt, wz) = s.rebound_mdr(v_t, V_N, 400, 4000);
        assert!((vt - (v_t - 2.0 * s.mu * V_N)).abs() < 1e-3 * v_t, "{vt}");
        assert!(
            (-wz * s.radius - 5.0 * s.mu * V_N).abs() < 2e-3 * 5.0 * s.mu * V_N,
            "{wz}"
        );
        let smooth = Sphere { mu: 1e-12, ..s };
        let (vt, wz) = smooth.rebound_mdr(v_t, V_N, 400, 4000);
        assert!((vt - v_t).abs() < 1e-9 && wz.abs() < 1e-6);
    }
}
