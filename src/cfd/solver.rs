//! One gas step of the local-average equations (docs/spec/physics.md §2.2,
//! Eq. 2.36–2.39), semi-implicit in pressure.
//!
//! Unknowns: pressure p at cell centres, velocity components on the faces
//! (staggered). With the particles' forces split as in §2.1, the gas
//! momentum equation per unit volume reads (Anderson & Jackson's model A)
//!
//! ```text
//! ε ρ (∂u/∂t + u·∇u) = −ε ∇p + ε ∇·τ + ε ρ g − β (u − v̄)
//! ```
//!
//! where β = Σ ε_j K_i / ΔV and β v̄ = Σ ε_j K_i v_i / ΔV are the cell sums
//! of the particles' drag coefficients (F_d,i = K_i (u − v_i),
//! [`di_felice`](super::di_felice)) and the −V∇p, V∇·τ parts of the
//! particle force have been folded into the ε factors. Each step:
//!
//! 1. face momentum predictor: advection (first-order upwind), viscous
//!    stress μ(∇²u + ⅓∇(∇·u)) and gravity explicit, drag implicit (so a
//!    dense bed's stiff drag sets no step limit), pressure left as the
//!    unknown: u_f = û_f − d_f (p_R − p_L)/h;
//! 2. continuity ∂(ε p)/∂t + ∇·(ε p̄ u) = 0 (ρ = p/(RT/M), the constant
//!    cancels) with those face velocities: a symmetric, diagonally dominant
//!    system for the new pressure, solved by IC(0)-CG ([`pcg`](super::pcg))
//!    — implicit, so sound waves set no step limit. The flux density ε p̄
//!    is taken at the old pressure, which makes the system linear; the
//!    fluxes are those of the new velocities, so gas mass is conserved to
//!    the solver tolerance;
//! 3. face velocities from the new pressure.
//!
//! Boundaries: walls hold zero normal velocity and no slip (mirror ghost
//! values; a moving-wall layer's tangential ghost moves with the punch); a
//! punch's opened volume enters as the growing gas capacity of the cell
//! above it ([`punch`](super::punch)); outflow ghosts hold p0 with free
//! slip; periodic ghosts copy their images.

use super::GasPhase;
use super::grid::CellKind;
use super::pcg::{Pcg, SolveReport, StencilMatrix, WIDTH};
use super::punch::KindChanges;

/// What one face is for the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Face {
    /// Not part of the gas (between two non-fluid cells, a periodic copy,
    /// outside the owned range).
    #[default]
    None,
    /// Both sides gas (fluid or outflow, at least one fluid): velocity
    /// solved.
    Open,
    /// Fluid on one side, a wall (static, moving, inactive) on the other:
    /// velocity prescribed.
    Closed,
}

/// Relative and absolute tolerances of the pressure solve (max-norm of the
/// continuity residual, in ε·Pa): absolute 1e-9 Pa is 1e-14 of
/// atmospheric pressure per step.
pub const RTOL: f64 = 1e-10;
pub const ATOL: f64 = 1e-9;
pub const MAX_ITER: u32 = 5000;

/// Scratch memory of the gas phase (not part of the state).
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    pub face: [Vec<Face>; 3],
    pub eps_new: Vec<f64>,
    /// Gas capacity per cell volume now (see `GasPhase::cap`).
    pub cap_new: Vec<f64>,
    /// Cells above a punch face and the opened fraction of its layer.
    pub open: Vec<(usize, f64)>,
    pub solid: Vec<f64>,
    pub beta: Vec<f64>,
    pub bv: [Vec<f64>; 3],
    /// μ(∇²u + ⅓∇(∇·u)) per open face, from the step's old velocities.
    pub visc: [Vec<f64>; 3],
    uhat: [Vec<f64>; 3],
    dcoef: [Vec<f64>; 3],
    /// ε_f p̄_f per open face.
    ep: [Vec<f64>; 3],
    div: Vec<f64>,
    slot: Vec<u32>,
    rows: Vec<u32>,
    mat: StencilMatrix,
    rhs: Vec<f64>,
    x: Vec<f64>,
    pcg: Pcg,
    /// Each particle's own cell (void_fraction::NO_CELL if none).
    pub part_cell: Vec<u32>,
    /// Each particle's drag coefficient K_i.
    pub part_k: Vec<f64>,
    pub changes: KindChanges,
}

/// Result of one gas step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    pub solve: SolveReport,
    /// Gas mass that left through open boundaries in this step, kg.
    pub outflow_mass: f64,
}

fn resize(v: &mut Vec<f64>, n: usize) {
    v.clear();
    v.resize(n, 0.0);
}

impl GasPhase {
    /// Classify every face from the current cell kinds.
    pub fn classify_faces(&mut self) {
        let g = &self.grid;
        let s = &mut self.scratch;
        for a in 0..3 {
            s.face[a].clear();
            s.face[a].resize(g.len(), Face::None);
        }
        for c in 0..g.len() {
            let q = g.coords(c);
            for a in 0..g.ndim {
                // Owned faces: the low face of cells 1..=n (+ the high
                // boundary face n+1 unless periodic) along a, interior in
                // the other axes.
                let hi = if g.periodic[a] { g.n[a] } else { g.n[a] + 1 };
                if q[a] < 1 || q[a] > hi {
                    continue;
                }
                if (0..g.ndim).any(|b| b != a && (q[b] < 1 || q[b] > g.n[b])) {
                    continue;
                }
                let kl = g.eff(c - g.stride[a]);
                let kr = g.eff(c);
                let fl = kl == CellKind::Fluid;
                let fr = kr == CellKind::Fluid;
                s.face[a][c] = if (fl && kr.flowing()) || (fr && kl.flowing()) {
                    Face::Open
                } else if fl || fr {
                    Face::Closed
                } else {
                    Face::None
                };
            }
        }
    }

    /// Kind of the face stored at index `f` along `a`, through periodic
    /// images.
    #[inline]
    pub fn face_kind(&self, a: usize, f: usize) -> Face {
        self.scratch.face[a][self.grid.image[f] as usize]
    }

    /// Velocity of component `a` at the neighbour of face `f` one cell
    /// along `b` in direction `dir` (±1), with the boundary rules: solved
    /// or synced values where gas, mirror (no slip) at walls, equal (free
    /// slip / zero gradient) at open boundaries.
    fn neighbour(&self, a: usize, f: usize, b: usize, dir: i64, uf: f64, punch_v: f64) -> f64 {
        let g = &self.grid;
        let qb = g.coord(f, b) as i64 + dir;
        if qb < 0 || qb >= g.dims[b] as i64 {
            return uf;
        }
        let nf = (f as i64 + dir * g.stride[b] as i64) as usize;
        if b == a {
            return match self.face_kind(a, nf) {
                Face::None => uf,
                _ => self.u[a][nf],
            };
        }
        if self.face_kind(a, nf) == Face::Open {
            return self.u[a][nf];
        }
        if g.coord(nf, a) == 0 {
            return uf;
        }
        let k1 = g.eff(nf - g.stride[a]);
        let k2 = g.eff(nf);
        let wall = |k: CellKind| {
            matches!(
                k,
                CellKind::Wall | CellKind::Corner | CellKind::Inactive | CellKind::MovingWall
            )
        };
        if k1 == CellKind::Fluid && k2 == CellKind::Fluid {
            self.u[a][nf]
        } else if wall(k1) || wall(k2) {
            let moving = k1 == CellKind::MovingWall || k2 == CellKind::MovingWall;
            let w = if moving && a == 1 { punch_v } else { 0.0 };
            2.0 * w - uf
        } else {
            uf
        }
    }

    /// Advance the gas by `dt` with the void fraction `scratch.eps_new`
    /// and drag sums `scratch.beta`, `scratch.bv` already in place;
    /// `punch_v` is the punch face's y velocity.
    pub fn advance(&mut self, dt: f64, punch_v: f64) -> StepReport {
        self.classify_faces();
        self.prepare_fields();
        self.close_faces();
        self.old_divergence();
        self.predict_faces(dt, punch_v);
        self.assemble_pressure(dt);
        let solve = self.solve_pressure();
        let outflow = self.correct_faces(dt);
        let s = &mut self.scratch;
        std::mem::swap(&mut self.eps, &mut s.eps_new);
        std::mem::swap(&mut self.cap, &mut s.cap_new);
        let outflow_mass = outflow * self.grid.cell_volume() / self.props.c2;
        self.record_step(&solve, outflow_mass);
        StepReport {
            solve,
            outflow_mass,
        }
    }

    /// Size the step's scratch fields and bring every ghost and periodic
    /// copy of the inputs up to date, so the stencils below read no stale
    /// value.
    fn prepare_fields(&mut self) {
        let len = self.grid.len();
        {
            let s = &mut self.scratch;
            for a in 0..3 {
                resize(&mut s.uhat[a], len);
                resize(&mut s.dcoef[a], len);
                resize(&mut s.ep[a], len);
                resize(&mut s.visc[a], len);
            }
            resize(&mut s.div, len);
        }
        self.reset_ghosts();
        let g = &self.grid;
        for v in [&mut self.p, &mut self.eps] {
            g.sync(v);
        }
        for a in 0..3 {
            g.sync(&mut self.u[a]);
        }
        let s = &mut self.scratch;
        g.sync(&mut s.eps_new);
        g.sync(&mut s.beta);
        for a in 0..3 {
            g.sync(&mut s.bv[a]);
        }
    }

    /// Zero the velocity on closed faces: they carry no flux. (A punch face
    /// moves, but the volume it opens is counted in the capacity of the
    /// cell above it, so the gas is drawn down by that cell's growing
    /// capacity, not by a flux.)
    fn close_faces(&mut self) {
        let len = self.grid.len();
        for a in 0..self.grid.ndim {
            for f in 0..len {
                if self.scratch.face[a][f] == Face::Closed {
                    self.u[a][f] = 0.0;
                }
            }
            let g = &self.grid;
            g.sync(&mut self.u[a]);
        }
    }

    /// Divergence of the old velocity at fluid cells, for the viscous
    /// stress's ⅓∇(∇·u) term.
    fn old_divergence(&mut self) {
        let g = &self.grid;
        let h = g.h;
        let div = &mut self.scratch.div;
        for c in g.interior_cells() {
            if g.kind[c] == CellKind::Fluid {
                let mut d = 0.0;
                for a in 0..g.ndim {
                    d += self.u[a][c + g.stride[a]] - self.u[a][c];
                }
                div[c] = d / h;
            }
        }
        g.sync(div);
    }

    /// Step 1, the momentum predictor on every open face: û_f, d_f, ε_f p̄_f
    /// and the viscous term, so that u_f = û_f − d_f (p_R − p_L)/h.
    fn predict_faces(&mut self, dt: f64, punch_v: f64) {
        let len = self.grid.len();
        for a in 0..self.grid.ndim {
            for f in 0..len {
                if self.scratch.face[a][f] != Face::Open {
                    continue;
                }
                let face = self.predict_face(a, f, dt, punch_v);
                let s = &mut self.scratch;
                s.uhat[a][f] = face.uhat;
                s.dcoef[a][f] = face.dcoef;
                s.ep[a][f] = face.ep;
                s.visc[a][f] = face.visc;
            }
            let s = &mut self.scratch;
            let g = &self.grid;
            g.sync(&mut s.uhat[a]);
            g.sync(&mut s.dcoef[a]);
            g.sync(&mut s.ep[a]);
            g.sync(&mut s.visc[a]);
        }
    }

    /// The predictor of open face `f` along `a`: advection (upwind),
    /// viscous stress and gravity explicit, drag implicit.
    #[inline]
    fn predict_face(&self, a: usize, f: usize, dt: f64, punch_v: f64) -> Predicted {
        let g = &self.grid;
        let (ndim, h) = (g.ndim, g.h);
        let (c2, mu) = (self.props.c2, self.props.mu);
        let ga = self.props.gravity[a];
        let l = f - g.stride[a];
        let s = &self.scratch;
        let eps_f = 0.5 * (s.eps_new[l] + s.eps_new[f]);
        let pbar = 0.5 * (self.p[l] + self.p[f]);
        let rho_f = pbar / c2;
        let beta_f = 0.5 * (s.beta[l] + s.beta[f]);
        let bv_f = 0.5 * (s.bv[a][l] + s.bv[a][f]);
        let uf = self.u[a][f];
        let mut conv = 0.0;
        let mut lap = 0.0;
        for b in 0..ndim {
            let up = self.neighbour(a, f, b, 1, uf, punch_v);
            let dn = self.neighbour(a, f, b, -1, uf, punch_v);
            lap += (up - 2.0 * uf + dn) / (h * h);
            let sb = g.stride[b];
            let vb = if b == a {
                uf
            } else {
                0.25 * (self.u[b][f] + self.u[b][l] + self.u[b][f + sb] + self.u[b][l + sb])
            };
            conv += if vb > 0.0 {
                vb * (uf - dn) / h
            } else {
                vb * (up - uf) / h
            };
        }
        let graddiv = (s.div[f] - s.div[l]) / h;
        let visc = mu * (lap + graddiv / 3.0);
        let e = -eps_f * rho_f * conv + eps_f * visc + eps_f * rho_f * ga + bv_f;
        let dd = eps_f * rho_f + dt * beta_f;
        Predicted {
            uhat: (eps_f * rho_f * uf + dt * e) / dd,
            dcoef: dt * eps_f / dd,
            ep: eps_f * pbar,
            visc,
        }
    }

    /// Step 2, continuity: number the fluid cells and assemble A δp = b
    /// over them.
    fn assemble_pressure(&mut self, dt: f64) {
        let g = &self.grid;
        let len = g.len();
        let s = &mut self.scratch;
        s.slot.clear();
        s.slot.resize(len, u32::MAX);
        s.rows.clear();
        for c in g.interior_cells() {
            if g.kind[c] == CellKind::Fluid {
                s.slot[c] = s.rows.len() as u32;
                s.rows.push(c as u32);
            }
        }
        s.mat.clear();
        s.rhs.clear();
        let k_dt = dt / g.h;
        for r in 0..self.scratch.rows.len() {
            let c = self.scratch.rows[r] as usize;
            let row = self.pressure_row(c, k_dt);
            let s = &mut self.scratch;
            s.mat.diag.push(row.diag);
            s.mat.col.push(row.col);
            s.mat.coef.push(row.coef);
            s.rhs.push(row.rhs);
        }
    }

    /// The continuity row of fluid cell `c`: the growth of its gas
    /// capacity and the flux through each open face, with `k_dt` = dt/h.
    #[inline]
    fn pressure_row(&self, c: usize, k_dt: f64) -> Row {
        let g = &self.grid;
        let h = g.h;
        let s = &self.scratch;
        let cn = s.cap_new[c];
        let pc = self.p[c];
        let mut diag = cn;
        let mut b = (self.cap[c] - cn) * pc;
        let mut col = [u32::MAX; WIDTH];
        let mut coef = [0.0; WIDTH];
        let mut k = 0;
        for a in 0..g.ndim {
            let sa = g.stride[a];
            for (f, nb, sigma) in [(c, c - sa, -1.0), (c + sa, c + sa, 1.0)] {
                let fi = g.image[f] as usize;
                match s.face[a][fi] {
                    Face::Open => {
                        let ep = s.ep[a][fi];
                        let d = s.dcoef[a][fi];
                        let pn = self.p[nb];
                        b -= k_dt * ep * (sigma * s.uhat[a][fi] + d * (pc - pn) / h);
                        let af = k_dt * ep * d / h;
                        diag += af;
                        let nbi = g.image[nb] as usize;
                        if g.kind[nbi] == CellKind::Fluid {
                            col[k] = s.slot[nbi];
                            coef[k] = af;
                            k += 1;
                        }
                    }
                    Face::Closed | Face::None => {}
                }
            }
        }
        Row {
            diag,
            col,
            coef,
            rhs: b,
        }
    }

    /// Solve the pressure system and add the correction to p.
    fn solve_pressure(&mut self) -> SolveReport {
        let s = &mut self.scratch;
        let n = s.rows.len();
        resize(&mut s.x, n);
        let solve = s.pcg.solve(&s.mat, &s.rhs, &mut s.x, RTOL, ATOL, MAX_ITER);
        for (r, &c) in s.rows.iter().enumerate() {
            self.p[c as usize] += s.x[r];
        }
        self.grid.sync(&mut self.p);
        solve
    }

    /// Step 3, the new face velocities from the new pressure; returns the
    /// gas that left through open boundaries, as Σ dt/h ε_f p̄_f u_f.
    fn correct_faces(&mut self, dt: f64) -> f64 {
        let g = &self.grid;
        let (len, h) = (g.len(), g.h);
        let k_dt = dt / h;
        let s = &self.scratch;
        let mut outflow = 0.0;
        for a in 0..g.ndim {
            let sa = g.stride[a];
            for f in 0..len {
                match s.face[a][f] {
                    Face::Open => {
                        let l = f - sa;
                        let u = s.uhat[a][f] - s.dcoef[a][f] * (self.p[f] - self.p[l]) / h;
                        self.u[a][f] = u;
                        let (kl, kr) = (g.eff(l), g.eff(f));
                        if kr == CellKind::Outflow {
                            outflow += k_dt * s.ep[a][f] * u;
                        } else if kl == CellKind::Outflow {
                            outflow -= k_dt * s.ep[a][f] * u;
                        }
                    }
                    Face::Closed | Face::None => {}
                }
            }
            g.sync(&mut self.u[a]);
        }
        outflow
    }

    /// Add the step's solve and outflow to the running statistics.
    fn record_step(&mut self, solve: &SolveReport, outflow_mass: f64) {
        let st = &mut self.stats;
        st.steps += 1;
        st.iterations += u64::from(solve.iterations);
        st.max_iterations = st.max_iterations.max(solve.iterations);
        st.max_residual = st.max_residual.max(solve.residual);
        st.unconverged += u64::from(!solve.converged);
        st.outflow_mass += outflow_mass;
    }
}

/// What the predictor gives one open face.
struct Predicted {
    uhat: f64,
    dcoef: f64,
    ep: f64,
    visc: f64,
}

/// One row of the pressure system before it is pushed.
struct Row {
    diag: f64,
    col: [u32; WIDTH],
    coef: [f64; WIDTH],
    rhs: f64,
}
