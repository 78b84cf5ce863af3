//! Void fraction of each gas cell from the particles (docs/spec/physics.md §1.6,
//! §2.1–2.3).
//!
//! ε_c = 1 − Σ V_solid / ΔV_c, bounded to [ε_min, 1]. ΔV_c is h³ in 3-D and
//! h² · d_mean in 2-D (the bed as a monolayer of spheres one mean diameter
//! thick).
//!
//! Spheres that straddle cells: each sphere's volume V is shared among the
//! cells overlapped by a cube of the same volume (edge V^⅓) centred on it —
//! in 2-D a square of the same area as the sphere's equatorial disc
//! (edge √π r) — in proportion to the overlapped part of the cube. This is
//! exact for the cube, conserves the solid volume exactly, and varies
//! continuously as a sphere crosses a cell face (a centre-only count jumps
//! by a whole sphere). Shares that would fall on a cell that is not fluid
//! (wall, moving wall, inactive, outside the grid) go to the sphere's own
//! cell instead, so the solid volume next to walls is not lost.
//!
//! A sphere's own cell is the fluid cell holding its centre; a centre in a
//! moving-wall layer (just above a suction punch's face, where the gas
//! layer is still being opened) belongs to the fluid cell above it. A
//! sphere with no own cell (outside the grid, inside a wall) feels no gas.

use crate::cfd::GasPhase;
use crate::cfd::grid::{CellKind, Grid};
use crate::dem::dim::{Dim, Vector};
use crate::dem::particles::Particles;

/// No own cell.
pub const NO_CELL: u32 = u32::MAX;

/// Largest number of cells a sphere's cube may span per axis before its
/// whole volume is given to its own cell (cells smaller than a third of a
/// particle are outside the model's range anyway).
const MAX_SPAN: usize = 4;

/// The fluid cell a particle at `x` belongs to ([`NO_CELL`] if none).
pub fn own_cell(g: &Grid, x: [f64; 3]) -> u32 {
    let Some(c) = g.locate(x) else {
        return NO_CELL;
    };
    match g.kind[c] {
        CellKind::Fluid => c as u32,
        CellKind::MovingWall if g.kind[c + g.stride[1]] == CellKind::Fluid => {
            (c + g.stride[1]) as u32
        }
        _ => NO_CELL,
    }
}

impl GasPhase {
    /// Fill `scratch.part_cell` (each particle's own cell),
    /// `scratch.cap_new` (gas capacity, see `GasPhase::cap`; needs
    /// `scratch.open` for the current time) and
    /// `scratch.eps_new` (void fraction of every cell; ghosts: outflow 1,
    /// periodic copies of their images, walls 1).
    pub fn deposit<D: Dim>(&mut self, particles: &Particles<D>) {
        let g = &self.grid;
        let s = &mut self.scratch;
        let n = particles.owned;
        s.part_cell.clear();
        s.solid.clear();
        s.solid.resize(g.len(), 0.0);
        let ndim = g.ndim;
        for i in 0..n {
            let mut x = [0.0; 3];
            for (a, xa) in x.iter_mut().enumerate().take(D::V::DIM) {
                *xa = particles.pos[i].get(a);
            }
            let own = own_cell(g, x);
            s.part_cell.push(own);
            if own == NO_CELL {
                continue;
            }
            let r = particles.radius[i];
            let vol = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
            let edge = if ndim == 2 {
                std::f64::consts::PI.sqrt() * r
            } else {
                vol.cbrt()
            };
            // Per axis: (halo coordinate or usize::MAX if not fluid-able,
            // fraction of the cube).
            let mut spans = [[(0usize, 0.0f64); MAX_SPAN]; 3];
            let mut counts = [1usize; 3];
            let mut ok = true;
            for a in 0..ndim {
                let lo = x[a] - 0.5 * edge;
                let hi = x[a] + 0.5 * edge;
                let o = g.origin[a];
                let j0 = ((lo - o) / g.h).floor() as i64;
                let j1 = ((hi - o) / g.h).floor() as i64;
                let m = (j1 - j0 + 1) as usize;
                if m > MAX_SPAN {
                    ok = false;
                    break;
                }
                counts[a] = m;
                for (k, j) in (j0..=j1).enumerate() {
                    let cell_lo = o + j as f64 * g.h;
                    let len = (hi.min(cell_lo + g.h) - lo.max(cell_lo)).max(0.0);
                    let jj = if g.periodic[a] {
                        j.rem_euclid(g.n[a] as i64)
                    } else {
                        j
                    };
                    let coord = if jj >= 0 && (jj as usize) < g.n[a] {
                        jj as usize + 1
                    } else {
                        usize::MAX
                    };
                    spans[a][k] = (coord, len / edge);
                }
            }
            let own = own as usize;
            if !ok {
                s.solid[own] += vol;
                continue;
            }
            let oq = g.coords(own);
            for k0 in 0..counts[0] {
                for k1 in 0..counts[1] {
                    for k2 in 0..counts[2] {
                        let mut q = oq;
                        let mut w = 1.0;
                        let mut inside = true;
                        for (a, k) in [k0, k1, k2].into_iter().enumerate().take(ndim) {
                            let (coord, f) = spans[a][k];
                            w *= f;
                            if coord == usize::MAX {
                                inside = false;
                            } else {
                                q[a] = coord;
                            }
                        }
                        let target = if inside {
                            let c = g.index(q);
                            if g.kind[c] == CellKind::Fluid { c } else { own }
                        } else {
                            own
                        };
                        s.solid[target] += vol * w;
                    }
                }
            }
        }
        let dv = g.cell_volume();
        s.eps_new.clear();
        s.eps_new.resize(g.len(), 1.0);
        for c in g.interior_cells() {
            if g.kind[c] == CellKind::Fluid {
                s.eps_new[c] = (1.0 - s.solid[c] / dv).clamp(super::EPS_MIN, 1.0);
            }
        }
        s.cap_new.clone_from(&s.eps_new);
        // A cell above a punch face also holds the opened part f of the
        // punch layer (and the particles in it): its void fraction is
        // over (1 + f) ΔV, its capacity (1 + f) ε.
        for &(c, f) in &s.open {
            let e = (1.0 - s.solid[c] / ((1.0 + f) * dv)).clamp(super::EPS_MIN, 1.0);
            s.eps_new[c] = e;
            s.cap_new[c] = (1.0 + f) * e;
        }
        g.sync(&mut s.cap_new);
        g.sync(&mut s.eps_new);
    }
}

#[cfg(test)]
mod tests {
    use crate::case::{Dimension, GasBoundary};
    use crate::cfd::GasPhase;
    use crate::cfd::fixtures::{gas_case, particles3};

    /// The solid volume is conserved exactly as a sphere crosses a cell
    /// face, and it is shared in proportion to the overlap of its cube
    /// (3-D): a sphere centred on a face puts half its volume each side.
    #[test]
    fn shares_conserve_volume() {
        let (case, spec) = gas_case(Dimension::Three, [4, 4, 4], 1e-3, [GasBoundary::Wall; 6]);
        let mut gas = GasPhase::new(&case, &spec, 2e-4, 1e-7);
        let r = 1e-4;
        let vol = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        for x in [1.0e-3, 1.02e-3, 1.5e-3, 1.95e-3] {
            let p = particles3(&[([x, 1.5e-3, 1.5e-3], r)]);
            gas.deposit(&p);
            let total: f64 = gas.scratch.solid.iter().sum();
            assert!((total - vol).abs() < 1e-15 * vol.max(1.0) + 1e-25);
        }
        let p = particles3(&[([2.0e-3, 1.5e-3, 1.5e-3], r)]);
        gas.deposit(&p);
        let g = &gas.grid;
        let left = gas.scratch.solid[g.interior(1, 1, 1)];
        let right = gas.scratch.solid[g.interior(2, 1, 1)];
        assert!((left - 0.5 * vol).abs() < 1e-12 * vol);
        assert!((right - 0.5 * vol).abs() < 1e-12 * vol);
        let dv = g.cell_volume();
        let eps = gas.scratch.eps_new[g.interior(2, 1, 1)];
        assert!((eps - (1.0 - 0.5 * vol / dv)).abs() < 1e-14);
    }

    /// 2-D monolayer: ε = 1 − V_sphere / (h² d_mean); a share that would
    /// land in a wall cell stays in the sphere's own cell.
    #[test]
    fn two_d_monolayer_and_walls() {
        let (case, mut spec) = gas_case(Dimension::Two, [4, 4, 1], 1e-3, [GasBoundary::Wall; 6]);
        spec.blocked.push(crate::case::Aabb {
            min: glam::DVec3::new(0.0, 0.0, -1.0),
            max: glam::DVec3::new(1e-3, 4e-3, 1.0),
        });
        let d = 4e-4;
        let mut gas = GasPhase::new(&case, &spec, d, 1e-7);
        let r = 0.5 * d;
        let vol = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        let p = crate::cfd::fixtures::particles2(&[([1.05e-3, 1.5e-3], r)]);
        gas.deposit(&p);
        let g = &gas.grid;
        let own = g.interior(1, 1, 0);
        assert!((gas.scratch.solid[own] - vol).abs() < 1e-12 * vol);
        let eps = gas.scratch.eps_new[own];
        assert!((eps - (1.0 - vol / (1e-6 * d))).abs() < 1e-12);
    }
}
