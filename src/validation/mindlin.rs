//! Tangential contact law under prescribed displacements: Mindlin &
//! Deresiewicz (1953) in the incremental form of Thornton & Yin (1991),
//! docs/spec/physics.md §1.2, Eq. 2.10–2.13.
//!
//! The law is driven through [`evaluate`], the function the stepper calls,
//! with hand-built [`ContactKinematics`] (two spheres of R = 0.1 mm, the
//! particle material, β = 0): a fixed overlap gives a constant F_n and each
//! call applies one tangential displacement increment along x. Expected
//! curves at constant F_n, with δ_slip = 3μF_n/(16G*a):
//!
//! - loading: F_t = μF_n [1 − (1 − δ_t/δ_slip)^{3/2}];
//! - unloading from (δ*, F_t*): F_t = F_t* − 2μF_n [1 − (1 − (δ* − δ_t)/(2δ_slip))^{3/2}];
//! - reloading from (δ**, F_t**): F_t = F_t** + 2μF_n [1 − (1 − (δ_t − δ**)/(2δ_slip))^{3/2}],
//!   which rejoins the virgin curve at (δ*, F_t*) and saturates at μF_n.
//!
//! Varying F_n: (i) Mindlin & Deresiewicz's no-slip result — F_n and δ_t
//! growing together with dF_t/dF_n < μ give a purely elastic response of
//! stiffness 8G*a, so δ_t = κδ_n yields F_t/F_n = 4κG*/E* exactly; (ii)
//! raising F_n at zero tangential increment leaves F_t unchanged and moves
//! F_t* by +μΔF_n and F_t** by −μΔF_n (Eq. 2.13), after which unloading
//! follows the unloading curve of the new F_n through the shifted F_t*;
//! (iii) lowering F_n never leaves |F_t| above μF_n.
//!
//! Curve errors are reported as the largest |F_t − F_exp| / max(|F_exp|,
//! 0.05 μF_n) along the branch: relative, except within 5 % of μF_n of a
//! zero crossing.

use super::Check;
use super::common::{e_star, g_star, guarded, hertz_force, particle_material};
use crate::dem::contact::{ContactHistory, ContactKinematics, evaluate};
use crate::dem::material::PairConstants;
use crate::dem::world::StepError;
use glam::DVec3;

const MD: &str = "Mindlin & Deresiewicz (1953), constant F_n";
const TY: &str = "Thornton & Yin (1991) Eq. 2.12–2.13 (physics.md §1.2)";

/// Reduced radius of the test contact (two spheres of 0.1 mm).
const R_STAR: f64 = 5e-5;
/// Normal overlap of the test contact (F_n ≈ 1.4 mN).
const OVERLAP: f64 = 1e-7;

/// One contact driven by prescribed overlaps and tangential increments.
struct Bench {
    pc: PairConstants,
    h: ContactHistory<DVec3>,
}

impl Bench {
    /// No contact yet.
    fn fresh() -> Self {
        let m = particle_material();
        Bench {
            pc: PairConstants::mix(&m, &m, 0.0),
            h: ContactHistory::default(),
        }
    }

    /// A contact formed at `overlap` with no tangential displacement.
    fn new(overlap: f64) -> Self {
        let mut b = Self::fresh();
        b.step(overlap, 0.0);
        b
    }

    /// Apply one increment; returns the elastic tangential force (x).
    fn step(&mut self, overlap: f64, d_delta_t: f64) -> f64 {
        let k = ContactKinematics {
            normal: DVec3::Y,
            overlap,
            // β = 0 here: the dashpot plays no part.
            d_overlap: 0.0,
            d_delta_t: DVec3::X * d_delta_t,
            r_star: R_STAR,
            m_star: 1.0,
            dt: 1.0,
            inv_dt: 1.0,
        };
        evaluate(&k, &self.pc, &mut self.h);
        self.h.tangential.ft.x
    }

    /// Move the tangential displacement from `from` to `to` in `n` equal
    /// increments at constant `overlap`, returning the largest error
    /// against `expected(δ_t)` with the floor 0.05 `scale` (module docs).
    fn sweep(
        &mut self,
        overlap: f64,
        (from, to): (f64, f64),
        n: usize,
        scale: f64,
        expected: impl Fn(f64) -> f64,
    ) -> f64 {
        let d = (to - from) / n as f64;
        let mut worst: f64 = 0.0;
        for k in 1..=n {
            let f = self.step(overlap, d);
            let e = expected(from + k as f64 * d);
            worst = worst.max((f - e).abs() / e.abs().max(0.05 * scale));
        }
        worst
    }
}

/// Independent constants of the test contact.
struct Law {
    mu: f64,
    e_star: f64,
    g_star: f64,
}

impl Law {
    fn new() -> Self {
        let m = particle_material();
        Law {
            mu: m.friction,
            e_star: e_star(&m, &m),
            g_star: g_star(&m, &m),
        }
    }
    fn normal_force(&self, overlap: f64) -> f64 {
        hertz_force(self.e_star, R_STAR, overlap)
    }
    fn slip(&self, overlap: f64) -> f64 {
        let a = (R_STAR * overlap).sqrt();
        3.0 * self.mu * self.normal_force(overlap) / (16.0 * self.g_star * a)
    }
    /// Virgin loading curve.
    fn loading(&self, fn_: f64, slip: f64, d: f64) -> f64 {
        self.mu * fn_ * (1.0 - (1.0 - d / slip).max(0.0).powf(1.5))
    }
    /// Unloading from (d_star, f_star).
    fn unloading(&self, fn_: f64, slip: f64, d_star: f64, f_star: f64, d: f64) -> f64 {
        f_star
            - 2.0 * self.mu * fn_ * (1.0 - (1.0 - (d_star - d) / (2.0 * slip)).max(0.0).powf(1.5))
    }
    /// Reloading from (d_2star, f_2star).
    fn reloading(&self, fn_: f64, slip: f64, d_2star: f64, f_2star: f64, d: f64) -> f64 {
        f_2star
            + 2.0 * self.mu * fn_ * (1.0 - (1.0 - (d - d_2star) / (2.0 * slip)).max(0.0).powf(1.5))
    }
}

/// Load to 0.6 δ_slip, unload to −0.3 δ_slip, reload to 1.2 δ_slip.
fn cycle(n: usize) -> Vec<Check> {
    let law = Law::new();
    let fn_ = law.normal_force(OVERLAP);
    let s = law.slip(OVERLAP);
    let mu_fn = law.mu * fn_;
    let mut b = Bench::new(OVERLAP);
    let steps = |dist: f64| ((dist / s).abs() * n as f64).round() as usize;

    let d1 = 0.6 * s;
    let e_load = b.sweep(OVERLAP, (0.0, d1), steps(d1), mu_fn, |d| {
        law.loading(fn_, s, d)
    });
    let f1 = law.loading(fn_, s, d1);
    let d2 = -0.3 * s;
    let e_unload = b.sweep(OVERLAP, (d1, d2), steps(d1 - d2), mu_fn, |d| {
        law.unloading(fn_, s, d1, f1, d)
    });
    let f2 = law.unloading(fn_, s, d1, f1, d2);
    let e_reload = b.sweep(OVERLAP, (d2, d1), steps(d1 - d2), mu_fn, |d| {
        law.reloading(fn_, s, d2, f2, d)
    });
    let e_rejoin = b.sweep(OVERLAP, (d1, s), steps(s - d1), mu_fn, |d| {
        law.loading(fn_, s, d)
    });
    b.sweep(OVERLAP, (s, 1.2 * s), steps(0.2 * s), mu_fn, |_| mu_fn);
    let f_end = b.h.tangential.ft.x;
    vec![
        Check::absolute(
            "Mindlin loading 0 → 0.6 δ_slip: max rel. error",
            format!("{MD}: F_t = μF_n[1 − (1 − δ/δ_slip)^1.5], δ_slip = 3μF_n/(16G*a)"),
            e_load,
            0.0,
            0.01,
            "-",
        ),
        Check::absolute(
            "Mindlin unloading 0.6 → −0.3 δ_slip: max rel. error",
            format!("{MD}: F_t = F_t* − 2μF_n[1 − (1 − (δ* − δ)/(2δ_slip))^1.5]"),
            e_unload,
            0.0,
            0.01,
            "-",
        ),
        Check::absolute(
            "Mindlin reloading −0.3 → 0.6 δ_slip: max rel. error",
            format!("{MD}: F_t = F_t** + 2μF_n[1 − (1 − (δ − δ**)/(2δ_slip))^1.5]"),
            e_reload,
            0.0,
            0.01,
            "-",
        ),
        Check::absolute(
            "Mindlin back on virgin curve 0.6 → 1 δ_slip: max rel. error",
            format!("{MD}: reloading rejoins the loading curve at (δ*, F_t*)"),
            e_rejoin,
            0.0,
            0.01,
            "-",
        ),
        Check::relative(
            "Mindlin saturation at 1.2 δ_slip: F_t",
            format!("{MD}: gross sliding at F_t = μF_n"),
            f_end,
            mu_fn,
            1e-9,
            "N",
        ),
    ]
}

/// F_n and δ_t grow together, δ_t = κ δ_n, with dF_t/dF_n = μ/2.
fn proportional(n: usize) -> Check {
    let law = Law::new();
    let ratio = 0.5 * law.mu;
    let kappa = ratio * law.e_star / (4.0 * law.g_star);
    let target = 2.0 * OVERLAP;
    let mut b = Bench::fresh();
    let dn = target / n as f64;
    for k in 1..=n {
        b.step(k as f64 * dn, kappa * dn);
    }
    Check::relative(
        "Mindlin proportional loading δ_t = κδ_n: F_t/F_n",
        "Mindlin & Deresiewicz (1953): dF_t/dF_n < μ gives no slip, stiffness 8G*a, \
         so F_t/F_n = 4κG*/E*",
        b.h.tangential.ft.x / b.h.normal_force,
        ratio,
        0.01,
        "-",
    )
}

/// Load to 0.6 δ_slip, unload to 0.4 δ_slip, raise the overlap 1.5× at
/// zero tangential increment, then unload by 0.8 δ_slip(new F_n).
fn normal_increase(n: usize) -> Vec<Check> {
    let law = Law::new();
    let (fn1, s1) = (law.normal_force(OVERLAP), law.slip(OVERLAP));
    let mu = law.mu;
    let mut b = Bench::new(OVERLAP);
    let steps = |dist: f64| ((dist / s1).abs() * n as f64).round() as usize;
    b.sweep(OVERLAP, (0.0, 0.6 * s1), steps(0.6 * s1), mu * fn1, |d| {
        law.loading(fn1, s1, d)
    });
    b.sweep(
        OVERLAP,
        (0.6 * s1, 0.4 * s1),
        steps(0.2 * s1),
        mu * fn1,
        |_| 0.0,
    );
    let t = b.h.tangential;
    let (ft0, star0, star2_0) = (t.ft.x, t.ft_star, t.ft_2star);

    let overlap2 = 1.5 * OVERLAP;
    let m = n / 10;
    for k in 1..=m {
        b.step(OVERLAP + (overlap2 - OVERLAP) * k as f64 / m as f64, 0.0);
    }
    let fn2 = law.normal_force(overlap2);
    let dfn = fn2 - fn1;
    let t = b.h.tangential;

    // Expected: the unloading curve of F_n2 from the shifted reversal
    // point F_t*' = F_t*(0.6 δ_slip) + μΔF_n, placed along δ_t (origin at
    // the current displacement) so that it passes through the unchanged
    // F_t of the unloading curve of F_n1 at 0.4 δ_slip.
    let star_exp = law.loading(fn1, s1, 0.6 * s1) + mu * dfn;
    let f_exp = law.unloading(fn1, s1, 0.6 * s1, law.loading(fn1, s1, 0.6 * s1), 0.4 * s1);
    let s2 = law.slip(overlap2);
    let d_star = 2.0 * s2 * (1.0 - (1.0 - (star_exp - f_exp) / (2.0 * mu * fn2)).powf(2.0 / 3.0));
    let nn = ((0.8 * n as f64) * s2 / s1).round() as usize;
    let f_now = t.ft.x;
    let e_unload = b.sweep(overlap2, (0.0, -0.8 * s2), nn, mu * fn2, |d| {
        law.unloading(fn2, s2, d_star, star_exp, d)
    });
    vec![
        Check::relative(
            "Thornton–Yin ΔF_n > 0 at Δδ_t = 0: F_t after/before",
            format!("{TY}: θ = 1, K_t = 8G*a, so ΔF_t = 0"),
            f_now / ft0,
            1.0,
            1e-12,
            "-",
        ),
        Check::relative(
            "Thornton–Yin ΔF_n > 0: shift of F_t*",
            format!("{TY}: F_t* += μΔF_n"),
            t.ft_star - star0,
            mu * dfn,
            1e-9,
            "N",
        ),
        Check::relative(
            "Thornton–Yin ΔF_n > 0: shift of F_t**",
            format!("{TY}: F_t** −= μΔF_n"),
            t.ft_2star - star2_0,
            -mu * dfn,
            1e-9,
            "N",
        ),
        Check::absolute(
            "Thornton–Yin unloading after ΔF_n: max rel. error",
            format!("{TY}: unloading curve of the new F_n through F_t* + μΔF_n"),
            e_unload,
            0.0,
            0.01,
            "-",
        ),
    ]
}

/// Load to 0.95 δ_slip, then lower the overlap to 0.3× while pushing on.
fn normal_decrease(n: usize) -> Check {
    let law = Law::new();
    let (fn1, s1) = (law.normal_force(OVERLAP), law.slip(OVERLAP));
    let mut b = Bench::new(OVERLAP);
    b.sweep(OVERLAP, (0.0, 0.95 * s1), n, law.mu * fn1, |d| {
        law.loading(fn1, s1, d)
    });
    let mut worst: f64 = 0.0;
    for k in 1..=n {
        let overlap = OVERLAP * (1.0 - 0.7 * k as f64 / n as f64);
        let f = b.step(overlap, 0.1 * s1 / n as f64);
        worst = worst.max(f.abs() / (law.mu * b.h.normal_force));
    }
    Check::at_most(
        "Thornton–Yin ΔF_n < 0 while loading: max |F_t|/(μF_n)",
        format!("{TY}: |F_t| never exceeds μF_n"),
        worst,
        1.0 + 1e-12,
        "-",
    )
}

fn run(quick: bool) -> Result<Vec<Check>, StepError> {
    let n = if quick { 2000 } else { 20_000 };
    let mut out = cycle(n);
    out.push(proportional(n));
    out.extend(normal_increase(n));
    out.push(normal_decrease(n));
    Ok(out)
}

/// All checks of this family.
pub fn checks(quick: bool) -> Vec<Check> {
    guarded("Mindlin–Deresiewicz", || run(quick))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::common::assert_all_pass;

    /// Under constant F_n the tangential force follows the Mindlin &
    /// Deresiewicz (1953) loading, unloading and reloading curves within 1 %
    /// and saturates at μF_n; F_n and δ_t growing with dF_t/dF_n = μ/2
    /// give F_t/F_n = 4κG*/E* (no slip, stiffness 8G*a); raising F_n at
    /// Δδ_t = 0 keeps F_t and shifts F_t*, F_t** by ±μΔF_n (Thornton & Yin
    /// 1991 Eq. 2.13); lowering F_n keeps |F_t| ≤ μF_n.
    #[test]
    fn tangential_law_follows_mindlin_deresiewicz() {
        assert_all_pass(&checks(true));
    }
}
