//! Particle storage as struct-of-arrays (DESIGN.md example 4), f64
//! throughout. Every particle carries its global id; storage order is an
//! implementation detail (contact histories follow their particles through
//! every reordering). Storage holds owned particles first; a ghost range
//! after `owned` is reserved for domain decomposition and is empty today.

use crate::dem::dim::Dim;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct Particles<D: Dim> {
    pub id: Vec<u64>,
    pub pos: Vec<D::V>,
    /// Velocity at the half step t − Δt/2 (leapfrog).
    pub vel: Vec<D::V>,
    /// Angular velocity at the half step.
    pub omega: Vec<D::A>,
    pub radius: Vec<f64>,
    pub mass: Vec<f64>,
    pub inv_mass: Vec<f64>,
    /// 1/I with I = 2/5 m R² (solid sphere).
    pub inv_inertia: Vec<f64>,
    pub material: Vec<u32>,
    /// Powder species (index into the case's species list) — analysis only.
    pub species: Vec<u32>,
    /// Colour band — pictures only.
    pub band: Vec<u32>,
    /// Sum of contact forces (incl. damping) at the current time.
    pub force: Vec<D::V>,
    pub torque: Vec<D::A>,
    /// Fluid–particle force (docs/spec/physics.md §2.1); zero in vacuum.
    pub fluid_force: Vec<D::V>,
    /// Number of owned particles (the rest, if any, are ghosts).
    pub owned: usize,
}

impl<D: Dim> Default for Particles<D> {
    fn default() -> Self {
        Particles {
            id: vec![],
            pos: vec![],
            vel: vec![],
            omega: vec![],
            radius: vec![],
            mass: vec![],
            inv_mass: vec![],
            inv_inertia: vec![],
            material: vec![],
            species: vec![],
            band: vec![],
            force: vec![],
            torque: vec![],
            fluid_force: vec![],
            owned: 0,
        }
    }
}

impl<D: Dim> Particles<D> {
    pub fn len(&self) -> usize {
        self.id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Append a particle (species and band 0; set them afterwards).
    #[allow(clippy::too_many_arguments)]
    pub fn push(
        &mut self,
        id: u64,
        pos: D::V,
        vel: D::V,
        omega: D::A,
        radius: f64,
        density: f64,
        material: u32,
    ) {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        self.id.push(id);
        self.pos.push(pos);
        self.vel.push(vel);
        self.omega.push(omega);
        self.radius.push(radius);
        self.mass.push(mass);
        self.inv_mass.push(1.0 / mass);
        self.inv_inertia.push(1.0 / (0.4 * mass * radius * radius));
        self.material.push(material);
        self.species.push(0);
        self.band.push(0);
        self.force.push(D::V::default());
        self.torque.push(D::A::default());
        self.fluid_force.push(D::V::default());
        self.owned = self.id.len();
    }
}
