//! Helpers shared by the checks: the reference materials, case
//! construction, a driver that shows the world at one synchronised instant,
//! the Hertz closed forms, and small numerical tools (quadrature, RK4, least
//! squares, zero crossings).
//!
//! Material mixing (E*, G*) and Hertz are written out here rather than taken
//! from the core, so that a reference value never depends on the code it
//! checks.

use super::Check;
use crate::case::{
    Case, Damping, Dimension, Material, OutputSpec, ParticleSpec, WallShape, WallSpec,
};
use crate::dem::dim::{Dim, Vector};
use crate::dem::step::Stepper;
use crate::dem::world::{StepError, World};
use glam::DVec3;

/// Standard gravity used by the checks (m/s²).
pub(crate) const GRAVITY: f64 = 9.81;

/// The particle material of the reference studies: E = 8.7 GPa, ν = 0.3,
/// ρ = 1500 kg/m³, μ = 0.3.
pub(crate) fn particle_material() -> Material {
    Material {
        name: "particle".into(),
        youngs_modulus: 8.7e9,
        poisson_ratio: 0.3,
        density: 1500.0,
        friction: 0.3,
        surface_energy: 0.0,
    }
}

/// Steel walls: E = 210 GPa, ν = 0.29, μ = 0.3.
pub(crate) fn steel() -> Material {
    Material {
        name: "steel".into(),
        youngs_modulus: 210e9,
        poisson_ratio: 0.29,
        density: 7800.0,
        friction: 0.3,
        surface_energy: 0.0,
    }
}

/// 1/E* = (1 − ν1²)/E1 + (1 − ν2²)/E2 (docs/spec/physics.md Eq. 2.6).
pub(crate) fn e_star(a: &Material, b: &Material) -> f64 {
    1.0 / ((1.0 - a.poisson_ratio.powi(2)) / a.youngs_modulus
        + (1.0 - b.poisson_ratio.powi(2)) / b.youngs_modulus)
}

/// 1/G* = (2 − ν1)/G1 + (2 − ν2)/G2, G = E/(2(1 + ν)) (docs/spec/physics.md §1.2).
pub(crate) fn g_star(a: &Material, b: &Material) -> f64 {
    let g = |m: &Material| m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio));
    1.0 / ((2.0 - a.poisson_ratio) / g(a) + (2.0 - b.poisson_ratio) / g(b))
}

pub(crate) fn sphere_mass(m: &Material, radius: f64) -> f64 {
    m.density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)
}

/// Hertz force F = 4/3 E* √R* δ^{3/2} (Eq. 2.5), zero without overlap.
pub(crate) fn hertz_force(e_star: f64, r_star: f64, delta: f64) -> f64 {
    let d = delta.max(0.0);
    4.0 / 3.0 * e_star * r_star.sqrt() * d * d.sqrt()
}

/// Overlap that carries the force `force` under Hertz: the inverse of
/// [`hertz_force`].
pub(crate) fn hertz_overlap(e_star: f64, r_star: f64, force: f64) -> f64 {
    (3.0 * force / (4.0 * e_star * r_star.sqrt())).powf(2.0 / 3.0)
}

/// ∫₀¹ dx / √(1 − x^{5/2}), the Hertz contact-time integral (≈ 1.4716).
/// The substitution x = 1 − s² removes the endpoint singularity; the
/// smooth integrand 2s / √(1 − (1 − s²)^{5/2}) (limit 2/√2.5 at s = 0) is
/// then integrated by Simpson's rule.
pub(crate) fn hertz_time_integral() -> f64 {
    let f = |s: f64| {
        if s == 0.0 {
            2.0 / 2.5f64.sqrt()
        } else {
            // 1 − (1 − s²)^{5/2} without cancellation for small s.
            let q = -(2.5 * (-s * s).ln_1p()).exp_m1();
            2.0 * s / q.sqrt()
        }
    };
    simpson(f, 0.0, 1.0, 4000)
}

/// Hertz theory of an elastic normal impact at approach speed `v`
/// (Johnson 1985, §11.1; docs/spec/physics.md §1.1).
#[derive(Debug, Clone, Copy)]
pub(crate) struct HertzImpact {
    /// δ_max = (15 m* v² / (16 E* √R*))^{2/5}.
    pub max_overlap: f64,
    /// F_max = 4/3 E* √R* δ_max^{3/2}.
    pub max_force: f64,
    /// t_c = 2 (δ_max / v) ∫₀¹ dx / √(1 − x^{5/2}).
    pub duration: f64,
}

pub(crate) fn hertz_impact(e_star: f64, r_star: f64, m_star: f64, v: f64) -> HertzImpact {
    let max_overlap = (15.0 * m_star * v * v / (16.0 * e_star * r_star.sqrt())).powf(0.4);
    HertzImpact {
        max_overlap,
        max_force: hertz_force(e_star, r_star, max_overlap),
        duration: 2.0 * max_overlap / v * hertz_time_integral(),
    }
}

/// A case with no walls, particles, gravity or damping. Particles are of
/// material 0 and its one species.
pub(crate) fn empty_case(dimension: Dimension, materials: Vec<Material>) -> Case {
    Case {
        species: vec![materials[0].name.clone()],
        settle: None,
        stop: None,
        dimension,
        gravity: DVec3::ZERO,
        time_step_fraction: 0.5,
        end_time: 1.0,
        seed: 0,
        damping: Damping {
            particle_particle: 0.0,
            particle_wall: 0.0,
        },
        materials,
        walls: vec![],
        particles: vec![],
        periodic: None,
        gas: None,
        die: None,
        output: OutputSpec {
            trace: vec![],
            trace_interval: 1,
            sample_interval: 1e-3,
            checkpoint_interval: 1.0,
            snapshot_interval: 0.0,
            vtk: false,
        },
    }
}

fn fixed_wall(shape: WallShape, material: usize) -> WallSpec {
    WallSpec {
        shape,
        material,
        velocity: DVec3::ZERO,
        start_time: 0.0,
        stop_time: f64::INFINITY,
        remove_at: f64::INFINITY,
    }
}

/// A fixed infinite plane; `normal` points to the particle side.
pub(crate) fn plane(point: DVec3, normal: DVec3, material: usize) -> WallSpec {
    fixed_wall(WallShape::Plane { point, normal }, material)
}

/// A fixed 2-D segment.
pub(crate) fn segment(start: DVec3, end: DVec3, material: usize) -> WallSpec {
    fixed_wall(WallShape::Segment { start, end }, material)
}

/// Append a sphere (id = its index) and return its index.
pub(crate) fn add_sphere(
    case: &mut Case,
    position: DVec3,
    velocity: DVec3,
    radius: f64,
    material: usize,
) -> usize {
    let id = case.particles.len();
    case.particles.push(ParticleSpec {
        id: id as u64,
        position,
        velocity,
        angular_velocity: DVec3::ZERO,
        radius,
        material,
        species: 0,
        band: 0,
    });
    id
}

/// A world and its stepper. The world's storage is in id order, so particle
/// `k` of the case is index `k` of `world.particles`.
pub(crate) struct Sim<D: Dim> {
    pub world: World<D>,
    stepper: Stepper<D>,
}

impl<D: Dim> Sim<D> {
    /// The validation cases are built in code and valid by construction
    /// (the world checks nothing).
    pub fn new(case: &Case) -> Self {
        Sim {
            world: World::from_case(case),
            stepper: Stepper::new(),
        }
    }

    /// One step. `observe` sees the world at time t after the contact
    /// forces at t are computed and before integration: positions, contact
    /// histories and (through `synchronised_velocity`) velocities all refer
    /// to the same instant.
    pub fn step_with(&mut self, mut observe: impl FnMut(&World<D>)) -> Result<(), StepError> {
        self.stepper.compute_forces(&mut self.world);
        observe(&self.world);
        self.stepper.integrate(&mut self.world)
    }

    pub fn step(&mut self) -> Result<(), StepError> {
        self.stepper.step(&mut self.world)
    }
}

/// Kinetic energy (translation + rotation) from synchronised velocities;
/// valid inside [`Sim::step_with`]'s observer.
pub(crate) fn kinetic_energy<D: Dim>(w: &World<D>) -> f64 {
    let p = &w.particles;
    (0..p.len())
        .map(|i| {
            let v = w.synchronised_velocity(i);
            let om = D::ang_to3(w.synchronised_spin(i));
            let rot = if p.inv_inertia[i] > 0.0 {
                0.5 / p.inv_inertia[i] * om.length_squared()
            } else {
                0.0
            };
            0.5 * p.mass[i] * v.length_squared() + rot
        })
        .sum()
}

/// Composite Simpson rule with `n` (made even) intervals.
pub(crate) fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let n = n + n % 2;
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for k in 1..n {
        let w = if k % 2 == 1 { 4.0 } else { 2.0 };
        s += w * f(a + k as f64 * h);
    }
    s * h / 3.0
}

/// One classical fourth-order Runge–Kutta step of the autonomous system
/// y' = f(y).
pub(crate) fn rk4<const N: usize>(
    f: impl Fn([f64; N]) -> [f64; N],
    y: [f64; N],
    h: f64,
) -> [f64; N] {
    let add = |a: [f64; N], b: [f64; N], s: f64| {
        let mut r = a;
        for k in 0..N {
            r[k] += s * b[k];
        }
        r
    };
    let k1 = f(y);
    let k2 = f(add(y, k1, 0.5 * h));
    let k3 = f(add(y, k2, 0.5 * h));
    let k4 = f(add(y, k3, h));
    let mut r = y;
    for k in 0..N {
        r[k] += h / 6.0 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]);
    }
    r
}

/// Least-squares slope of y(t).
pub(crate) fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mt, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), &(t, y)| (a + t / n, b + y / n));
    let (sty, stt) = points.iter().fold((0.0, 0.0), |(a, b), &(t, y)| {
        (a + (t - mt) * (y - my), b + (t - mt) * (t - mt))
    });
    sty / stt
}

/// Where the straight line through (t0, y0) and (t1, y1) crosses zero.
pub(crate) fn zero_crossing(t0: f64, y0: f64, t1: f64, y1: f64) -> f64 {
    t0 + (t1 - t0) * y0 / (y0 - y1)
}

/// Run a family's checks, turning a failed simulation into a failing check.
pub(crate) fn guarded(
    family: &str,
    run: impl FnOnce() -> Result<Vec<Check>, StepError>,
) -> Vec<Check> {
    run().unwrap_or_else(|e| vec![Check::failed(family, e)])
}

/// Assert that every check passed, printing the whole table otherwise.
#[cfg(test)]
pub(crate) fn assert_all_pass(checks: &[Check]) {
    assert!(!checks.is_empty());
    let mut table = String::new();
    for c in checks {
        table.push_str(&format!(
            "{} {:<60} measured {:>14.7e} expected {:>14.7e} tol {:>9.2e} {}\n",
            if c.pass { "ok  " } else { "FAIL" },
            c.name,
            c.measured,
            c.expected,
            c.tolerance,
            c.unit
        ));
    }
    println!("{table}");
    assert!(checks.iter().all(|c| c.pass), "failing checks:\n{table}");
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫₀¹ (1 − x^{5/2})^{−1/2} dx = (2/5) B(2/5, 1/2) = 1.47158... (Beta
    /// function value, from Γ(2/5) = 2.21815954, Γ(1/2) = √π,
    /// Γ(9/10) = 1.06862870), so that t_c ≈ 2.9432 δ_max/v.
    #[test]
    fn hertz_time_integral_matches_beta_function() {
        let exact =
            0.4 * 2.218_159_543_757_688 * std::f64::consts::PI.sqrt() / 1.068_628_702_119_319;
        assert!(
            (hertz_time_integral() - exact).abs() < 1e-9 * exact,
            "{}",
            hertz_time_integral()
        );
    }

    /// RK4 integrates the harmonic oscillator over one period to 1e-9.
    #[test]
    fn rk4_harmonic_oscillator() {
        let mut y = [1.0, 0.0];
        let n = 1000;
        let h = 2.0 * std::f64::consts::PI / n as f64;
        for _ in 0..n {
            y = rk4(|y| [y[1], -y[0]], y, h);
        }
        assert!((y[0] - 1.0).abs() < 1e-9 && y[1].abs() < 1e-9);
    }
}
