//! Adhesive contact: JKR (Johnson, Kendall & Roberts 1971) with the
//! contact formation and breakage of Thornton (1991), docs/spec/physics.md §1.3.
//!
//! - Quasi-static separation under displacement control: one body is driven
//!   at a constant small speed (its inverse mass and inertia are set to zero,
//!   so its velocity stays exactly the prescribed one), first into contact,
//!   then out of it, with β = 0. The largest tensile force must be the
//!   pull-off force F_c = 3πγR* and the contact must break at the JKR
//!   separation point δ_c = −3 (πγ/(4E*))^{2/3} R*^{1/3} (where dδ/da = 0,
//!   a_c³ = πγR*²/(4E*); F = −5/9 F_c there), both within 1 %. The last
//!   overlap with a non-zero force lies within one step's travel, |δ_c|/n,
//!   of δ_c.
//! - A sphere hanging under a ceiling (plane with normal −y, gravity −y,
//!   starting just touching, wall damping β = 0.1): with F_c = 4mg it stays
//!   attached and settles at the JKR equilibrium overlap for the tensile load
//!   mg, F_n^H = −mg + 2F_c + √(4(−mg)F_c + 4F_c²) (Eq. 2.15, stable branch),
//!   a³ = 3R F_n^H/(4E*), δ = a²/R − 2√(πγa/E*) (Eq. 2.14, 2.18), within
//!   1 %; with F_c = 0.5mg it falls: after 0.5 ms its drop is the free-fall
//!   drop ½gt² within 5 % (detachment takes a few microseconds).

use super::Check;
use super::common::{
    GRAVITY, Sim, add_sphere, e_star, empty_case, guarded, particle_material, plane, sphere_mass,
    steel,
};
use crate::case::{Case, Dimension, Material};
use crate::dem::dim::Dim3;
use crate::dem::world::StepError;
use glam::DVec3;
use std::f64::consts::PI;

const RADIUS: f64 = 1e-4;

/// Materials with surface energy `gamma` (the pair value is the geometric
/// mean, so both carry the same γ).
fn adhesive(gamma: f64) -> Vec<Material> {
    let mut m = particle_material();
    let mut s = steel();
    m.surface_energy = gamma;
    s.surface_energy = gamma;
    vec![m, s]
}

/// Surface energy that gives a pull-off force of `k` particle weights for
/// the reduced radius `r_star` (Eq. 3.24–3.25).
fn gamma_for(k: f64, r_star: f64) -> f64 {
    k * sphere_mass(&particle_material(), RADIUS) * GRAVITY / (3.0 * PI * r_star)
}

/// JKR separation overlap, written out independently of the core.
fn separation_overlap(e_star: f64, r_star: f64, gamma: f64) -> f64 {
    -3.0 * (PI * gamma / (4.0 * e_star)).powf(2.0 / 3.0) * r_star.cbrt()
}

/// Drive the bodies of `case` (all made kinematic) with `velocity(step)`
/// and record (overlap, normal force on particle 0 along +`axis`) each step
/// until the contact has formed and broken again.
fn drive(
    case: &Case,
    overlap: impl Fn(&Sim<Dim3>) -> f64,
    velocities: impl Fn(f64) -> Vec<DVec3>,
    max_steps: usize,
) -> Result<Vec<(f64, f64)>, StepError> {
    let mut sim = Sim::<Dim3>::new(case);
    let p = &mut sim.world.particles;
    for i in 0..p.len() {
        p.inv_mass[i] = 0.0;
        p.inv_inertia[i] = 0.0;
    }
    let mut rec = vec![];
    let mut touched = false;
    for _ in 0..max_steps {
        let d = overlap(&sim);
        for (v, u) in sim.world.particles.vel.iter_mut().zip(velocities(d)) {
            *v = u;
        }
        let mut f = 0.0;
        sim.step_with(|w| f = w.particles.force[0].y)?;
        rec.push((d, f));
        touched |= f != 0.0;
        if touched && f == 0.0 {
            return Ok(rec);
        }
    }
    panic!("JKR contact did not break within {max_steps} steps");
}

/// Pull-off checks for one driven contact.
fn pull_off(label: &str, wall: bool, n: usize) -> Result<Vec<Check>, StepError> {
    let r_star = if wall { RADIUS } else { RADIUS / 2.0 };
    let gamma = gamma_for(10.0, r_star);
    let mats = adhesive(gamma);
    let es = if wall {
        e_star(&mats[0], &mats[1])
    } else {
        e_star(&mats[0], &mats[0])
    };
    let dc = separation_overlap(es, r_star, gamma);
    let mut case = empty_case(Dimension::Three, mats);
    let start = 0.5 * dc; // a gap of |δ_c|/2
    if wall {
        case.walls.push(plane(DVec3::ZERO, DVec3::Y, 1));
        add_sphere(
            &mut case,
            DVec3::new(0.0, RADIUS - start, 0.0),
            DVec3::ZERO,
            RADIUS,
            0,
        );
    } else {
        let y = RADIUS - 0.5 * start;
        add_sphere(&mut case, DVec3::new(0.0, -y, 0.0), DVec3::ZERO, RADIUS, 0);
        add_sphere(&mut case, DVec3::new(0.0, y, 0.0), DVec3::ZERO, RADIUS, 0);
    }
    let dt = Sim::<Dim3>::new(&case).world.dt;
    // |δ_c|/n per step; approach to δ = +|δ_c|, then pull apart.
    let speed = -dc / n as f64 / dt;
    let approach = std::cell::Cell::new(true);
    let overlap = |s: &Sim<Dim3>| {
        let p = &s.world.particles;
        if wall {
            RADIUS - p.pos[0].y
        } else {
            2.0 * RADIUS - (p.pos[1] - p.pos[0]).length()
        }
    };
    let velocities = |d: f64| {
        if d >= -dc {
            approach.set(false);
        }
        let v = if approach.get() { -speed } else { speed };
        if wall {
            vec![DVec3::new(0.0, v, 0.0)]
        } else {
            vec![
                DVec3::new(0.0, -0.5 * v, 0.0),
                DVec3::new(0.0, 0.5 * v, 0.0),
            ]
        }
    };
    let rec = drive(&case, overlap, velocities, 8 * n)?;
    // Force on particle 0 along +y: for the wall (below) positive is
    // repulsive; for the pair particle 0 is below particle 1, so repulsion
    // pushes it to −y.
    let sign = if wall { 1.0 } else { -1.0 };
    let max_tension = rec
        .iter()
        .map(|&(_, f)| -sign * f)
        .fold(f64::NEG_INFINITY, f64::max);
    let last = rec
        .iter()
        .rev()
        .find(|&&(_, f)| f != 0.0)
        .map(|&(d, _)| d)
        .unwrap_or(f64::NAN);
    Ok(vec![
        Check::relative(
            format!("JKR {label}: max tensile force"),
            "Johnson, Kendall & Roberts (1971): pull-off force F_c = 3πγR*",
            max_tension,
            3.0 * PI * gamma * r_star,
            0.01,
            "N",
        ),
        Check::relative(
            format!("JKR {label}: overlap at the last step with force"),
            "JKR separation under displacement control (dδ/da = 0): \
             δ_c = −3 (πγ/(4E*))^(2/3) R*^(1/3)",
            last,
            dc,
            0.01,
            "m",
        ),
    ])
}

/// A sphere released at rest just touching a ceiling, with F_c = `k` m g:
/// the height of its centre (it starts at 0) after `duration`, and the
/// simulation.
fn hanging(k: f64, duration: f64) -> Result<(f64, Sim<Dim3>), StepError> {
    let gamma = gamma_for(k, RADIUS);
    let mut case = empty_case(Dimension::Three, adhesive(gamma));
    case.gravity = DVec3::new(0.0, -GRAVITY, 0.0);
    case.damping.particle_wall = 0.1;
    case.walls
        .push(plane(DVec3::new(0.0, RADIUS, 0.0), -DVec3::Y, 1));
    add_sphere(&mut case, DVec3::ZERO, DVec3::ZERO, RADIUS, 0);
    let mut sim = Sim::<Dim3>::new(&case);
    let steps = (duration / sim.world.dt).ceil() as usize;
    for _ in 0..steps {
        sim.step()?;
    }
    Ok((sim.world.particles.pos[0].y, sim))
}

fn ceiling(quick: bool) -> Result<Vec<Check>, StepError> {
    let mats = adhesive(0.0);
    let es = e_star(&mats[0], &mats[1]);
    let weight = sphere_mass(&mats[0], RADIUS) * GRAVITY;

    // Attached: F_c = 4mg. Equilibrium under the tensile load mg.
    let k = 4.0;
    let gamma = gamma_for(k, RADIUS);
    let fc = k * weight;
    let fn_ = -weight;
    let fh = fn_ + 2.0 * fc + (4.0 * fn_ * fc + 4.0 * fc * fc).sqrt();
    let a = (3.0 * RADIUS * fh / (4.0 * es)).cbrt();
    let delta_eq = a * a / RADIUS - 2.0 * (PI * gamma * a / es).sqrt();
    // Contact stiffness there (Eq. 2.19) sets the time scale: settle for
    // ~40 (quick) or ~100 periods.
    let kn = 2.0 * es * a * (3.0 * fh.sqrt() - 3.0 * fc.sqrt()) / (3.0 * fh.sqrt() - fc.sqrt());
    let period = 2.0 * PI * (weight / GRAVITY / kn).sqrt();
    let periods = if quick { 40.0 } else { 100.0 };
    let (y, sim) = hanging(k, periods * period)?;
    let attached = sim.world.neighbours.wall_hist.iter().any(|h| h.active);
    let mut out = vec![Check::relative(
        "JKR sphere under a ceiling, F_c = 4mg: overlap at rest",
        "JKR equilibrium under tensile load mg: F_n^H = −mg + 2F_c + √(−4mgF_c + 4F_c²), \
         a³ = 3RF_n^H/(4E*), δ = a²/R − 2√(πγa/E*) (physics.md Eq. 2.14–2.18)",
        if attached { y } else { f64::NAN },
        delta_eq,
        0.01,
        "m",
    )];

    // Falls: F_c = 0.5mg.
    let t = 5e-4;
    let (y, _) = hanging(0.5, t)?;
    out.push(Check::relative(
        "JKR sphere under a ceiling, F_c = 0.5mg: drop after 0.5 ms / ½gt²",
        "F_c < mg: the contact cannot hold the weight; free fall after detachment",
        -y / (0.5 * GRAVITY * t * t),
        1.0,
        0.05,
        "-",
    ));
    Ok(out)
}

fn run(quick: bool) -> Result<Vec<Check>, StepError> {
    let n = if quick { 1000 } else { 10_000 };
    let mut out = pull_off("sphere–plane", true, n)?;
    out.extend(pull_off("sphere–sphere", false, n)?);
    out.extend(ceiling(quick)?);
    Ok(out)
}

/// All checks of this family.
pub fn checks(quick: bool) -> Vec<Check> {
    guarded("JKR", || run(quick))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::common::assert_all_pass;

    /// Displacement-controlled separation gives the pull-off force
    /// F_c = 3πγR* and breaks at δ_c = −3(πγ/(4E*))^{2/3}R*^{1/3} (JKR 1971),
    /// within 1 %; a sphere under a ceiling stays attached at the JKR
    /// equilibrium overlap when F_c = 4mg and falls freely when F_c = 0.5mg.
    #[test]
    fn jkr_pull_off_separation_and_hanging_sphere() {
        assert_all_pass(&checks(true));
    }

    /// The closed-form separation point is the core's (Newton) one.
    #[test]
    fn separation_point_closed_form() {
        let (e, r, g) = (4.78e9, 5e-5, 0.05);
        let core = crate::dem::contact::jkr_thornton1991::separation_overlap(e, r, g);
        assert!((separation_overlap(e, r, g) - core).abs() < 1e-12 * core.abs());
    }
}
