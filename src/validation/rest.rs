//! A packed bed at rest stays at rest.
//!
//! The bed is a square (2-D) or simple-cubic (3-D) lattice of equal spheres
//! (R = 0.5 mm) in columns on a steel floor between side walls placed at the
//! lattice's edges. Each column is a chain whose contacts carry the weight
//! above them, so the lattice is built at its exact gravitational
//! equilibrium: the floor contact carries N mg and the contact below row k
//! (from the top, k = 1 … N−1) carries k mg, with the Hertz overlaps
//! δ = (3F/(4E*√R*))^{2/3} (R* = R on the floor, R/2 between spheres).
//! Lateral contacts touch with zero overlap and carry nothing. With the
//! reference damping (β = 0.05 particle–particle, 0.10 particle–wall) and
//! the reference step (0.5 × Rayleigh) the mean speed must stay below
//! 1e-6 m/s for 1e5 steps (1e4 in the quick suite).
//!
//! The contacts of a freshly built world have no history; the dashpot
//! takes its normal increment from the relative velocity (not from the
//! stored overlap), so a bed built overlapping at equilibrium starts
//! quietly with the reference damping from the first step.

use super::Check;
use super::common::{
    GRAVITY, Sim, add_sphere, e_star, empty_case, guarded, hertz_overlap, particle_material, plane,
    sphere_mass, steel,
};
use crate::case::{Case, Damping, Dimension};
use crate::dem::dim::{Dim, Dim2, Dim3, Vector};
use crate::dem::world::StepError;
use glam::DVec3;

const RADIUS: f64 = 5e-4;

/// The reference damping of the studies (docs/spec/physics.md §1.4).
const REFERENCE_DAMPING: Damping = Damping {
    particle_particle: 0.05,
    particle_wall: 0.10,
};

/// A lattice of `cols` columns per horizontal axis and `rows` rows at its
/// gravitational equilibrium, with floor and side walls.
fn lattice(dimension: Dimension, cols: usize, rows: usize) -> Case {
    let (m, s) = (particle_material(), steel());
    let weight = sphere_mass(&m, RADIUS) * GRAVITY;
    let (e_pp, e_pw) = (e_star(&m, &m), e_star(&m, &s));
    let mut heights = vec![RADIUS - hertz_overlap(e_pw, RADIUS, rows as f64 * weight)];
    for k in 1..rows {
        let above = (rows - k) as f64 * weight;
        let y = heights[k - 1] + 2.0 * RADIUS - hertz_overlap(e_pp, RADIUS / 2.0, above);
        heights.push(y);
    }
    let mut case = empty_case(dimension, vec![m, s]);
    case.gravity = DVec3::new(0.0, -GRAVITY, 0.0);
    let width = 2.0 * RADIUS * cols as f64;
    case.walls.push(plane(DVec3::ZERO, DVec3::Y, 1));
    case.walls.push(plane(DVec3::ZERO, DVec3::X, 1));
    case.walls
        .push(plane(DVec3::new(width, 0.0, 0.0), -DVec3::X, 1));
    let depth = match dimension {
        Dimension::Two => 1,
        Dimension::Three => {
            case.walls.push(plane(DVec3::ZERO, DVec3::Z, 1));
            case.walls
                .push(plane(DVec3::new(0.0, 0.0, width), -DVec3::Z, 1));
            cols
        }
    };
    let centre = |i: usize| (2 * i + 1) as f64 * RADIUS;
    for k in 0..depth {
        for i in 0..cols {
            for &y in &heights {
                let z = if depth == 1 { 0.0 } else { centre(k) };
                add_sphere(
                    &mut case,
                    DVec3::new(centre(i), y, z),
                    DVec3::ZERO,
                    RADIUS,
                    0,
                );
            }
        }
    }
    case
}

/// Largest mean speed (synchronised velocities) over `steps` steps.
fn max_mean_speed<D: Dim>(case: &Case, steps: usize) -> Result<f64, StepError> {
    let mut case = case.clone();
    case.damping = REFERENCE_DAMPING;
    let mut sim = Sim::<D>::new(&case);
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        sim.step_with(|w| {
            let n = w.particles.len();
            let mean = (0..n)
                .map(|i| w.synchronised_velocity(i).length())
                .sum::<f64>()
                / n as f64;
            worst = worst.max(mean);
        })?;
    }
    Ok(worst)
}

fn run(quick: bool) -> Result<Vec<Check>, StepError> {
    let steps = if quick { 10_000 } else { 100_000 };
    let source = "static equilibrium of a lattice built at its Hertz overlaps under gravity \
                  (reference damping and step)";
    let mut out = vec![Check::at_most(
        format!("bed at rest 2-D, 10 × 20 discs, {steps} steps: max mean speed"),
        source,
        max_mean_speed::<Dim2>(&lattice(Dimension::Two, 10, 20), steps)?,
        1e-6,
        "m/s",
    )];
    if !quick {
        out.push(Check::at_most(
            format!("bed at rest 3-D, 5 × 5 × 8 spheres, {steps} steps: max mean speed"),
            source,
            max_mean_speed::<Dim3>(&lattice(Dimension::Three, 5, 8), steps)?,
            1e-6,
            "m/s",
        ));
    }
    Ok(out)
}

/// All checks of this family.
pub fn checks(quick: bool) -> Vec<Check> {
    guarded("bed at rest", || run(quick))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::common::assert_all_pass;

    /// A 2-D bed of 200 discs built at its gravitational equilibrium stays at
    /// rest: mean speed below 1e-6 m/s for 1e4 steps with the reference
    /// damping and time step.
    #[test]
    fn packed_bed_stays_at_rest() {
        assert_all_pass(&checks(true));
    }
}
