//! The simulated world: pure state (time, particles, walls, pair tables,
//! neighbour lists with contact histories). It serialises whole into a
//! checkpoint and a resumed world continues bit for bit. What advances it
//! is the [`Stepper`](crate::dem::step::Stepper), which owns only scratch
//! memory and timers.

use crate::case::{Case, Dimension};
use crate::cfd::GasPhase;
use crate::dem::dim::{Angular, Dim, Vector};
use crate::dem::material::PairTable;
use crate::dem::neighbour::NeighbourList;
use crate::dem::particles::Particles;
use crate::dem::timestep::case_rayleigh_step;
use crate::geometry::periodic::PeriodicAxis;
use crate::geometry::wall::Wall;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// A run-time failure (exit code 1).
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    #[error(
        "particle {id} has a non-finite position or velocity at t = {time:.6e} s \
         (step {step}); the time step may be too large for the contact stiffness"
    )]
    NonFinite { id: u64, time: f64, step: u64 },
}

/// Simulation state.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct World<D: Dim> {
    pub time: f64,
    pub step: u64,
    pub dt: f64,
    pub rayleigh_dt: f64,
    pub gravity: D::V,
    pub particles: Particles<D>,
    pub walls: Vec<Wall<D::V>>,
    pub table: PairTable,
    pub periodic: Option<PeriodicAxis>,
    pub neighbours: NeighbourList<D>,
    /// The gas phase (docs/spec/physics.md §2); None in vacuum. Created when the
    /// filling stage starts (settling runs without gas).
    pub gas: Option<GasPhase>,
}

/// Neighbour skin as a fraction of the largest particle diameter.
pub const SKIN_FRACTION: f64 = 0.1;

impl<D: Dim> World<D> {
    /// Build the world of a validated case (case validation holds every
    /// rule, the rectangles' perpendicular edges and the period against the
    /// neighbour cut-off included). Particles are stored in id order until
    /// the first neighbour build puts them in cell order.
    pub fn from_case(case: &Case) -> Self {
        let expected = match case.dimension {
            Dimension::Two => "2d",
            Dimension::Three => "3d",
        };
        assert_eq!(expected, D::NAME, "world dimension must match the case");
        let mut order: Vec<usize> = (0..case.particles.len()).collect();
        order.sort_by_key(|&k| case.particles[k].id);
        let mut particles = Particles::<D>::default();
        for &k in &order {
            let s = &case.particles[k];
            particles.push(
                s.id,
                D::from3(s.position),
                D::from3(s.velocity),
                D::ang_from3(s.angular_velocity),
                s.radius,
                case.materials[s.material].density,
                s.material as u32,
            );
            *particles.species.last_mut().expect("just pushed") = s.species as u32;
            *particles.band.last_mut().expect("just pushed") = s.band;
        }
        let rmax = particles.radius.iter().cloned().fold(0.0, f64::max);
        let skin = SKIN_FRACTION * 2.0 * rmax;
        let periodic = case.periodic.map(|p| PeriodicAxis {
            axis: p.axis,
            min: p.min,
            max: p.max,
        });
        let rayleigh_dt = case_rayleigh_step(case);
        let mut world = World {
            time: 0.0,
            step: 0,
            dt: case.time_step_fraction * rayleigh_dt,
            rayleigh_dt,
            gravity: D::from3(case.gravity),
            particles,
            walls: case.walls.iter().map(Wall::from_spec::<D>).collect(),
            table: PairTable::new(&case.materials, case.damping),
            periodic,
            neighbours: NeighbourList::new(skin),
            gas: None,
        };
        if let Some(p) = &world.periodic {
            for x in &mut world.particles.pos {
                p.wrap(x);
            }
        }
        world
    }

    /// Kinetic energy (translational + rotational) from the stored
    /// half-step velocities.
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .map(|i| {
                let w3 = D::ang_to3(p.omega[i]);
                0.5 * p.mass[i] * p.vel[i].length_squared()
                    + 0.5 / p.inv_inertia[i] * w3.length_squared()
            })
            .sum()
    }

    /// Mean particle speed (half-step velocities).
    pub fn mean_speed(&self) -> f64 {
        let p = &self.particles;
        if p.is_empty() {
            return 0.0;
        }
        p.vel.iter().map(|v| v.length()).sum::<f64>() / p.len() as f64
    }

    /// SHA-256 of the bit patterns of all positions, velocities and angular
    /// velocities, in id order: equal digests mean bitwise-equal states.
    pub fn state_digest(&self) -> String {
        let p = &self.particles;
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.sort_by_key(|&i| p.id[i]);
        let mut bits = Vec::with_capacity(9);
        let mut h = Sha256::new();
        for i in order {
            bits.clear();
            bits.push(p.id[i]);
            p.pos[i].bits(&mut bits);
            p.vel[i].bits(&mut bits);
            p.omega[i].bits(&mut bits);
            for b in &bits {
                h.update(b.to_le_bytes());
            }
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Velocity of particle `i` synchronised with its position (the
    /// leapfrog velocity is at t − Δt/2; forces at t are in `force`).
    pub fn synchronised_velocity(&self, i: usize) -> D::V {
        let p = &self.particles;
        let a = (p.force[i] + p.fluid_force[i]) * p.inv_mass[i] + self.gravity;
        p.vel[i] + a * (0.5 * self.dt)
    }

    /// Angular velocity synchronised with the position.
    pub fn synchronised_spin(&self, i: usize) -> D::A {
        let p = &self.particles;
        p.omega[i] + p.torque[i] * (p.inv_inertia[i] * 0.5 * self.dt)
    }
}
