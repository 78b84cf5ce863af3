//! The gas phase: unresolved, local-average compressible air on a uniform
//! grid, coupled two ways to the particles (docs/spec/physics.md §2).
//!
//! - [`grid`]: cells with a halo, cell kinds (interior, static and moving
//!   wall, outflow, corner, periodic, inactive), periodic images;
//! - [`void_fraction`]: each particle's solid volume shared among the cells
//!   its equal-volume cube overlaps;
//! - [`di_felice`]: the drag law (Di Felice 1994);
//! - [`coupling`]: per-particle forces (pressure gradient, viscous stress,
//!   drag) and their per-cell back-reaction;
//! - [`solver`]: one gas step of Eq. 2.36–2.39, semi-implicit in pressure;
//! - [`pcg`]: the IC(0)-preconditioned conjugate-gradient pressure solve;
//! - [`punch`]: the layer logic of a suction punch (docs/spec/scenarios.md §D).
//!
//! [`GasPhase`] is pure state and lives in the world, so a checkpoint holds
//! it and a resumed run continues bit for bit. One gas step spans `interval`
//! DEM steps: at every multiple of `interval` the coupling deposits the
//! particles, advances the gas by `interval · Δt`, and sets each particle's
//! `fluid_force`, which then stays fixed until the next gas step.

pub mod coupling;
pub mod di_felice;
pub(crate) mod fixtures;
pub mod grid;
pub mod pcg;
pub mod punch;
pub mod solver;
pub mod void_fraction;

use crate::case::{Case, Dimension, GasSpec, WallShape};
use grid::{CellKind, Grid};
use punch::Punch;
use serde::{Deserialize, Serialize};

/// Universal gas constant used by the reference model, J/(mol K).
pub const GAS_CONSTANT: f64 = 8.314472;

/// Lower bound of the cell void fraction (docs/spec/physics.md §2.3: ε ∈ (ε_min, 1]).
/// A 2-D hexagonal monolayer has ε = 0.395; random dense packings in 3-D
/// about 0.36; the bound only catches local over-counting next to walls.
pub const EPS_MIN: f64 = 0.2;

/// Void fraction assumed by the automatic coupling interval: a dense
/// random packing, where the particles respond fastest to the gas.
pub const EPS_DENSE: f64 = 0.36;

/// Gas properties.
#[derive(Debug, Clone, Copy, Serialize, Deserialize, PartialEq)]
pub struct GasProps {
    /// Dynamic (shear) viscosity μ_s, Pa s; the bulk viscosity is zero.
    pub mu: f64,
    /// Atmospheric pressure p0, Pa (open boundaries, initial state).
    pub p0: f64,
    /// RT/M, m²/s²: p = ρ_f · c2 (isothermal ideal gas).
    pub c2: f64,
    /// Gravity, m/s².
    pub gravity: [f64; 3],
}

impl GasProps {
    /// Properties of a case's `[gas]` section under `gravity`.
    pub fn from_spec(spec: &GasSpec, gravity: [f64; 3]) -> Self {
        GasProps {
            mu: spec.viscosity,
            p0: spec.pressure,
            c2: GAS_CONSTANT * spec.temperature / spec.molar_mass,
            gravity,
        }
    }

    /// Gas density at pressure `p`.
    #[inline]
    pub fn density(&self, p: f64) -> f64 {
        p / self.c2
    }
}

/// Counters for log.txt and summary.json.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize, PartialEq)]
pub struct GasStats {
    pub steps: u64,
    pub iterations: u64,
    pub max_iterations: u32,
    /// Largest final pressure-solve residual seen (max-norm, ε·Pa).
    pub max_residual: f64,
    pub unconverged: u64,
    /// Gas mass that left through open boundaries, kg (negative: entered).
    pub outflow_mass: f64,
}

/// Gas state: grid, fields, punch, counters.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct GasPhase {
    pub grid: Grid,
    pub props: GasProps,
    /// Pressure per cell, Pa (the outflow ghosts hold p0).
    pub p: Vec<f64>,
    /// Void fraction per cell at the last gas step.
    pub eps: Vec<f64>,
    /// Face velocities per axis (see [`grid`]), m/s.
    pub u: [Vec<f64>; 3],
    /// Gas capacity per cell volume at the last gas step: ε, plus for the
    /// cell above a punch face the opened part of the punch layer (see
    /// [`punch`]). The cell's gas mass is cap · p · ΔV / (RT/M).
    pub cap: Vec<f64>,
    pub punch: Option<Punch>,
    /// DEM steps per gas step.
    pub interval: u64,
    /// Time at which the gas is switched on.
    pub start_time: f64,
    pub started: bool,
    pub stats: GasStats,
    #[serde(skip)]
    pub scratch: solver::Scratch,
}

impl GasPhase {
    /// The gas of a validated case for particles of mean diameter
    /// `mean_d` (the 2-D monolayer thickness) and DEM step `dt`.
    pub fn new(case: &Case, spec: &GasSpec, mean_d: f64, dt: f64) -> Self {
        let grid = Grid::new(spec, ndim(case), mean_d);
        let props = GasProps::from_spec(spec, case.gravity.to_array());
        let interval = coupling_interval(case, spec, dt);
        let punch = spec
            .punch_wall
            .map(|k| Punch::from_wall(&case.walls[k], &grid));
        let len = grid.len();
        let mut g = GasPhase {
            props,
            p: vec![props.p0; len],
            eps: vec![1.0; len],
            u: [vec![0.0; len], vec![0.0; len], vec![0.0; len]],
            cap: vec![1.0; len],
            punch,
            interval: interval.max(1),
            start_time: spec.start_time,
            started: false,
            stats: GasStats::default(),
            scratch: solver::Scratch::default(),
            grid,
        };
        g.at_rest();
        g
    }

    /// Gas at rest: hydrostatic pressure with p0 at the top of the grid
    /// (one cell above the top interior layer, where an open boundary
    /// holds p0) and zero velocity. The discrete profile p_top/p_bottom =
    /// (1 + γ)/(1 − γ), γ = g h / (2 RT/M), is exactly the balance the
    /// solver's face momentum equation holds, so the state stays at rest.
    /// The hydrostatic variation is ρ g ≈ 12 Pa/m (0.1 Pa across a shoe).
    pub fn at_rest(&mut self) {
        let g = &self.grid;
        // One cell along +a multiplies p by r_a; p0 sits one cell beyond
        // the last interior layer on the side gravity points away from.
        let mut r = [1.0; 3];
        let mut reference = [0i32; 3];
        for a in 0..g.ndim {
            let gamma = self.props.gravity[a] * g.h / (2.0 * self.props.c2);
            r[a] = (1.0 + gamma) / (1.0 - gamma);
            reference[a] = if self.props.gravity[a] < 0.0 {
                (g.n[a] + 1) as i32
            } else {
                0
            };
        }
        for c in 0..g.len() {
            let x = g.coords(c);
            let mut p = self.props.p0;
            for a in 0..g.ndim {
                p *= r[a].powi(x[a] as i32 - reference[a]);
            }
            self.p[c] = p;
        }
        for u in &mut self.u {
            u.fill(0.0);
        }
        self.eps.fill(1.0);
        self.cap.fill(1.0);
        if let Some(pu) = self.punch.clone() {
            pu.apply_initial(&mut self.grid);
        }
        self.reset_ghosts();
    }

    /// Outflow ghosts hold p0 and ε = 1.
    pub fn reset_ghosts(&mut self) {
        for c in 0..self.grid.len() {
            if self.grid.kind[c] == CellKind::Outflow {
                self.p[c] = self.props.p0;
                self.eps[c] = 1.0;
            }
        }
    }

    /// Total gas mass in the grid, kg: Σ cap p ΔV / (RT/M) over fluid
    /// cells.
    pub fn mass(&self) -> f64 {
        let g = &self.grid;
        let mut s = 0.0;
        for c in g.interior_cells() {
            if g.kind[c] == CellKind::Fluid {
                s += self.cap[c] * self.p[c];
            }
        }
        s * g.cell_volume() / self.props.c2
    }

    /// Gas velocity at the centre of cell `c`: the mean of its two faces
    /// per axis.
    pub fn cell_velocity(&self, c: usize) -> [f64; 3] {
        let g = &self.grid;
        let mut v = [0.0; 3];
        for (a, va) in v.iter_mut().enumerate().take(g.ndim) {
            *va = 0.5 * (self.u[a][c] + self.u[a][c + g.stride[a]]);
        }
        v
    }

    /// Cell fields for pictures and ParaView: p − p0, gas velocity (3
    /// components) and ε on the interior cells in x-fastest order; cells
    /// that are not fluid hold NaN (left unpainted).
    pub fn output_fields(&self) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let g = &self.grid;
        let n = g.n[0] * g.n[1] * g.n[2];
        let mut dp = Vec::with_capacity(n);
        let mut vel = Vec::with_capacity(3 * n);
        let mut eps = Vec::with_capacity(n);
        for c in g.interior_cells() {
            if g.kind[c] == CellKind::Fluid {
                dp.push(self.p[c] - self.props.p0);
                vel.extend_from_slice(&self.cell_velocity(c));
                eps.push(self.eps[c]);
            } else {
                dp.push(f64::NAN);
                vel.extend_from_slice(&[f64::NAN; 3]);
                eps.push(f64::NAN);
            }
        }
        (dp, vel, eps)
    }
}

/// DEM steps per gas step: the case's `coupling_interval` if it gives
/// one, else the gas step from stability and accuracy limits:
/// - particles: the explicit drag must resolve the fastest particle
///   response, 0.01 τ_min, τ_min = m / (ε K) at ε = [`EPS_DENSE`];
/// - advection: |u| Δt / h ≤ 0.1 for gas speeds up to 1 m/s;
/// - viscosity (explicit): ν Δt / h² ≤ 0.25 / ndim.
///
/// The pressure is implicit, so the sound speed sets no limit. For 50 µm
/// particles in 0.2 mm cells this gives 7.5 µs (about 260 DEM steps); a
/// gas step costs far less than that many DEM steps.
pub fn coupling_interval(case: &Case, spec: &GasSpec, dt: f64) -> u64 {
    if let Some(n) = spec.coupling_interval {
        return n;
    }
    let props = GasProps::from_spec(spec, case.gravity.to_array());
    let nu = props.mu / props.density(props.p0);
    let h = spec.cell_size;
    let limit = (0.01 * min_relaxation_time(case, spec))
        .min(0.1 * h / 1.0)
        .min(0.25 / ndim(case) as f64 * h * h / nu);
    ((limit / dt).floor() as u64).max(1)
}

/// Active axes of the grid.
fn ndim(case: &Case) -> usize {
    match case.dimension {
        Dimension::Two => 2,
        Dimension::Three => 3,
    }
}

/// Smallest particle relaxation time m / K (ε = [`EPS_DENSE`], slip
/// 0.5 m/s) over particle diameters and densities.
pub fn min_relaxation_time(case: &Case, spec: &GasSpec) -> f64 {
    let rho = spec.pressure * spec.molar_mass / (GAS_CONSTANT * spec.temperature);
    case.particles
        .iter()
        .map(|p| {
            let d = 2.0 * p.radius;
            let m = case.materials[p.material].density * std::f64::consts::PI / 6.0 * d * d * d;
            let k = EPS_DENSE * di_felice::drag_coefficient(rho, spec.viscosity, d, EPS_DENSE, 0.5);
            m / k
        })
        .fold(f64::INFINITY, f64::min)
}

/// The wall shape's extent along x and z, and its height (a horizontal
/// punch face).
pub fn horizontal_extent(shape: &WallShape) -> Option<([f64; 2], [f64; 2], f64)> {
    match *shape {
        WallShape::Segment { start, end } if (start.y - end.y).abs() <= 1e-12 => Some((
            [start.x.min(end.x), start.x.max(end.x)],
            [f64::NEG_INFINITY, f64::INFINITY],
            start.y,
        )),
        WallShape::Rectangle {
            corner,
            edge_a,
            edge_b,
        } if edge_a.y.abs() <= 1e-12 && edge_b.y.abs() <= 1e-12 => {
            let o = corner;
            let pts = [o, o + edge_a, o + edge_b, o + edge_a + edge_b];
            let xs = pts.iter().map(|p| p.x);
            let zs = pts.iter().map(|p| p.z);
            Some((
                [
                    xs.clone().fold(f64::INFINITY, f64::min),
                    xs.fold(f64::NEG_INFINITY, f64::max),
                ],
                [
                    zs.clone().fold(f64::INFINITY, f64::min),
                    zs.fold(f64::NEG_INFINITY, f64::max),
                ],
                o.y,
            ))
        }
        WallShape::Plane { point, normal } if normal.x == 0.0 && normal.z == 0.0 => Some((
            [f64::NEG_INFINITY, f64::INFINITY],
            [f64::NEG_INFINITY, f64::INFINITY],
            point.y,
        )),
        _ => None,
    }
}
