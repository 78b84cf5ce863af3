//! Two-way coupling of gas and particles (docs/spec/physics.md §2.1, Eq. 2.28–2.35,
//! and the back-reaction Eq. 2.38).
//!
//! Every particle feels, from the gas of its own cell j,
//!
//! ```text
//! F_fp,i = −V_i ∇p_j + V_i (∇·τ)_j + ε_j K_i (u_j − v_i)
//! ```
//!
//! with K_i the Di Felice drag coefficient at the cell's void fraction and
//! the particle's slip, ∇p and ∇·τ the cell-centred means of the adjacent
//! face values, and u_j the mean of the cell's face velocities. The gas
//! gets the opposite per unit volume: the ∇p and ∇·τ parts appear as the ε
//! factors of its momentum equation, the drag as β = Σ ε_j K_i / ΔV and
//! β v̄ = Σ ε_j K_i v_i / ΔV, applied implicitly on the faces as the mean of
//! the two adjacent cells. Because u_j is the mean of the same faces, the
//! drag the particles feel and the drag the gas feels sum exactly to zero
//! over the grid.
//!
//! K_i is evaluated with the gas velocity before the gas step and the
//! particle force with the velocity after it, with the same K_i (so the
//! exchange balances), and is held over the `interval` DEM steps until the
//! next gas step. Particle velocities are the leapfrog half-step values.

use super::GasPhase;
use super::di_felice::drag_coefficient;
use super::grid::CellKind;
use super::solver::{Face, StepReport};
use super::void_fraction::NO_CELL;
use crate::dem::dim::{Dim, Vector};
use crate::dem::particles::Particles;

impl GasPhase {
    /// The coupling at DEM step `step` (time `t`, DEM step `dt`): on every
    /// `interval`-th step the gas advances by `interval · dt` and the
    /// particles' `fluid_force` is renewed. Returns the gas step's report
    /// when one was taken.
    pub fn couple<D: Dim>(
        &mut self,
        particles: &mut Particles<D>,
        step: u64,
        t: f64,
        dt: f64,
    ) -> Option<StepReport> {
        if !self.started {
            if t + 0.5 * dt < self.start_time {
                return None;
            }
            self.started = true;
            self.at_rest();
            if let Some(pu) = self.punch.clone() {
                pu.open_fractions(t, &self.grid, &mut self.scratch.open);
            }
            self.deposit(particles);
            // The gas fills the voids at p0 when it is switched on.
            self.eps.clone_from(&self.scratch.eps_new);
            self.cap.clone_from(&self.scratch.cap_new);
        } else if !step.is_multiple_of(self.interval) {
            return None;
        }
        let gdt = self.interval as f64 * dt;
        let punch_v = match self.punch.clone() {
            Some(pu) => {
                let mut changes = std::mem::take(&mut self.scratch.changes);
                pu.update(t, &mut self.grid, &mut changes);
                pu.open_fractions(t, &self.grid, &mut self.scratch.open);
                self.deposit(particles);
                self.apply_kind_changes(&changes);
                self.scratch.changes = changes;
                pu.velocity(t)
            }
            None => {
                self.deposit(particles);
                0.0
            }
        };
        self.drag_sums(particles);
        let rep = self.advance(gdt, punch_v);
        self.particle_forces(particles);
        Some(rep)
    }

    /// A layer the punch face has left becomes an interior cell at the
    /// pressure of the cell above, taking its share of that cell's gas
    /// (which held the layer's opened part): mass is conserved and the
    /// pressure continuous. Layers are handled top down, so a layer passed
    /// within one gas step (rare) takes the gas of the one above it.
    fn apply_kind_changes(&mut self, ch: &super::punch::KindChanges) {
        let g = &self.grid;
        let sy = g.stride[1];
        // `activated` lists each column bottom layer first: walk it backwards.
        for &c in ch.activated.iter().rev() {
            let up = c + sy;
            let share = self.scratch.cap_new[c];
            self.p[c] = self.p[up];
            self.eps[c] = self.scratch.eps_new[c];
            self.cap[c] = share;
            if g.kind[up] == CellKind::Fluid {
                self.cap[up] = (self.cap[up] - share).max(0.0);
            }
        }
    }

    /// Per-particle drag coefficients K_i and the per-cell sums β, β v̄,
    /// with the current gas velocity.
    fn drag_sums<D: Dim>(&mut self, particles: &Particles<D>) {
        let len = self.grid.len();
        let dv = self.grid.cell_volume();
        let mu = self.props.mu;
        let mut beta = std::mem::take(&mut self.scratch.beta);
        let mut bv = std::mem::take(&mut self.scratch.bv);
        let mut kk = std::mem::take(&mut self.scratch.part_k);
        beta.clear();
        beta.resize(len, 0.0);
        for b in bv.iter_mut() {
            b.clear();
            b.resize(len, 0.0);
        }
        kk.clear();
        for i in 0..particles.owned {
            let c = self.scratch.part_cell[i];
            if c == NO_CELL {
                kk.push(0.0);
                continue;
            }
            let c = c as usize;
            let u = self.cell_velocity(c);
            let v = particles.vel[i];
            let mut w2 = 0.0;
            for (a, ua) in u.iter().enumerate().take(D::V::DIM) {
                let w = ua - v.get(a);
                w2 += w * w;
            }
            let e = self.scratch.eps_new[c];
            let rho = self.props.density(self.p[c]);
            let k = drag_coefficient(rho, mu, 2.0 * particles.radius[i], e, w2.sqrt());
            kk.push(k);
            let ek = e * k / dv;
            beta[c] += ek;
            for (a, b) in bv.iter_mut().enumerate().take(D::V::DIM) {
                b[c] += ek * v.get(a);
            }
        }
        self.scratch.beta = beta;
        self.scratch.bv = bv;
        self.scratch.part_k = kk;
    }

    /// Cell-centred pressure gradient and viscous-stress divergence: means
    /// of the values on the cell's open faces along each axis.
    pub fn cell_gradients(&self, c: usize) -> ([f64; 3], [f64; 3]) {
        let g = &self.grid;
        let mut gp = [0.0; 3];
        let mut tv = [0.0; 3];
        for a in 0..g.ndim {
            let sa = g.stride[a];
            let (mut n, mut sp, mut st) = (0.0, 0.0, 0.0);
            for (f, l, r) in [(c, c - sa, c), (c + sa, c, c + sa)] {
                if self.face_kind(a, f) == Face::Open {
                    n += 1.0;
                    sp += (self.p[r] - self.p[l]) / g.h;
                    st += self.scratch.visc[a][g.image[f] as usize];
                }
            }
            if n > 0.0 {
                gp[a] = sp / n;
                tv[a] = st / n;
            }
        }
        (gp, tv)
    }

    /// F_fp,i for every particle with a cell, after the gas step.
    fn particle_forces<D: Dim>(&self, particles: &mut Particles<D>) {
        for i in 0..particles.owned {
            let c = self.scratch.part_cell[i];
            let mut f = D::V::ZERO;
            if c != NO_CELL {
                let c = c as usize;
                let (gp, tv) = self.cell_gradients(c);
                let u = self.cell_velocity(c);
                let r = particles.radius[i];
                let vol = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
                let ek = self.eps[c] * self.scratch.part_k[i];
                let v = particles.vel[i];
                for a in 0..D::V::DIM {
                    f.set(a, -vol * gp[a] + vol * tv[a] + ek * (u[a] - v.get(a)));
                }
            }
            particles.fluid_force[i] = f;
        }
    }
}
