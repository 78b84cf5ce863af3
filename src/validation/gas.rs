//! The gas phase against analytical and published results (docs/spec/physics.md §2).
//!
//! Each check drives [`GasPhase`] itself — its coupling step
//! ([`GasPhase::couple`]: deposit, gas step, fluid force) on small grids
//! built by `cfd::fixtures` — or, in vacuum, the DEM [`World`] and
//! [`Stepper`]:
//!
//! - a single sphere reaches the Di Felice (1994) terminal velocity;
//! - in vacuum a sphere falls freely (v = −g t);
//! - a fixed bed's pressure gradient follows the Di Felice drag in the
//!   momentum balance (Eq. 2.30, 2.37);
//! - a closed box conserves gas mass and relaxes to hydrostatic rest;
//! - hydrostatic gas stays at rest (no spurious currents);
//! - a suction punch draws gas into an empty die, which then recovers;
//! - a shear wave decays at the viscous rate exp(−ν k² t);
//! - a transverse wave is advected as the scheme's von Neumann factor says.
//!
//! The quick and the full suite run the same configurations, except that
//! the hydrostatic-rest check runs 1e5 gas steps in the full suite (1e4 in
//! the quick one). The independent configurations run in parallel (rayon);
//! each is sequential, so the results do not depend on the thread count.

use super::Check;
use crate::case::{Aabb, Dimension, GasBoundary, WallShape, WallSpec};
use crate::cfd::GasPhase;
use crate::cfd::fixtures::{gas_case, particles2, particles3};
use crate::cfd::grid::CellKind;
use crate::dem::dim::{Dim, Dim3};
use crate::dem::particles::Particles;
use crate::dem::step::Stepper;
use crate::dem::world::World;
use glam::DVec3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Air viscosity, Pa s: the `[gas]` default, which the fixtures keep.
const MU: f64 = 1.8e-5;
const G: f64 = 9.81;

fn rho_air(gas: &GasPhase) -> f64 {
    gas.props.density(gas.props.p0)
}

/// Largest |u| over the faces of the first `ndim` axes.
fn max_speed(gas: &GasPhase, ndim: usize) -> f64 {
    (0..ndim)
        .flat_map(|a| gas.u[a].iter())
        .fold(0.0f64, |m, u| m.max(u.abs()))
}

/// Advance particles with the fluid force and gravity (symplectic Euler)
/// and the gas with them, `steps` times, interval 1.
fn fall<D: Dim>(gas: &mut GasPhase, p: &mut Particles<D>, dt: f64, steps: u64, g: D::V) {
    gas.interval = 1;
    for k in 0..steps {
        gas.couple(p, k, k as f64 * dt, dt);
        for i in 0..p.len() {
            let a = p.fluid_force[i] * p.inv_mass[i] + g;
            p.vel[i] += a * dt;
            let v = p.vel[i];
            p.pos[i] += v * dt;
        }
    }
}

/// Terminal velocity of a sphere from the Di Felice force balance at ε = 1:
/// (ρ_s − ρ_f) V g = ½ C_D(Re) ρ_f (π d²/4) v² with C_D = (0.63 + 4.8/√Re)²,
/// Re = ρ_f d v / μ (χ drops out at ε = 1). Solved by bisection.
fn terminal_velocity(d: f64, rho_s: f64, rho_f: f64) -> f64 {
    let weight = (rho_s - rho_f) * PI / 6.0 * d * d * d * G;
    let drag = |v: f64| {
        let re = rho_f * d * v / MU;
        0.5 * (0.63 + 4.8 / re.sqrt()).powi(2) * rho_f * PI / 4.0 * d * d * v * v
    };
    let (mut lo, mut hi) = (1e-6, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if drag(mid) < weight {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A 100 µm, 1500 kg/m³ sphere released from rest in still air in a
/// tall closed box reaches the Di Felice terminal velocity at ε = 1
/// (Re ≈ 2.6). The particle's drag pushes its own cell's gas down, so the
/// measured slip is below the fall speed by about that cell's velocity;
/// with cells 200 diameters wide (20 mm) that disturbance is < 1 % and the
/// fall speed is within 2 % of the analytical value. The error falls as
/// the cells grow (5, 10 and 20 mm cells), which is the unresolved model's
/// known dependence on the cell-to-particle size ratio.
fn terminal_velocity_checks() -> Vec<Check> {
    let d = 1e-4;
    let cells = [5e-3, 10e-3, 20e-3];
    // (fall speed, Di Felice terminal velocity) per cell size.
    let runs: Vec<(f64, f64)> = cells
        .par_iter()
        .map(|&h| {
            let (case, spec) = gas_case(
                Dimension::Three,
                [5, (0.3 / h) as usize, 5],
                h,
                [GasBoundary::Wall; 6],
            );
            let mut gas = GasPhase::new(&case, &spec, d, 1e-4);
            let vt = terminal_velocity(d, 1500.0, rho_air(&gas));
            let top = 0.3 - 0.5 * h;
            let mut p = particles3(&[([2.5 * h, top, 2.5 * h], 0.5 * d)]);
            fall(&mut gas, &mut p, 2e-4, 1500, DVec3::new(0.0, -G, 0.0));
            (-p.vel[0].y, vt)
        })
        .collect();
    let error = |k: usize| ((runs[k].0 - runs[k].1) / runs[k].1).abs();
    let trend = "unresolved drag: the error falls as the cell-to-particle size ratio grows";
    vec![
        Check::relative(
            "gas: 100 µm sphere in still air, 20 mm cells: terminal velocity",
            "Di Felice (1994) drag at ε = 1: (ρ_s − ρ_f) V g = ½ C_D ρ_f (π d²/4) v², \
             C_D = (0.63 + 4.8/√Re)²",
            runs[2].0,
            runs[2].1,
            0.02,
            "m/s",
        ),
        Check::at_most(
            "gas: terminal velocity |error|, 10 mm vs 5 mm cells",
            trend,
            error(1),
            error(0),
            "-",
        ),
        Check::at_most(
            "gas: terminal velocity |error|, 20 mm vs 10 mm cells",
            trend,
            error(2),
            error(1),
            "-",
        ),
    ]
}

/// In vacuum (no gas phase) a sphere falls freely: v = −g t exactly for
/// the leapfrog integrator with a constant force (to round-off), and its
/// fluid force stays zero.
fn vacuum_free_fall() -> Vec<Check> {
    let name = "gas: vacuum free fall";
    let (mut case, _) = gas_case(Dimension::Three, [1, 1, 1], 1e-3, [GasBoundary::Wall; 6]);
    case.gas = None;
    let mut w = World::<Dim3>::from_case(&case);
    let mut st = Stepper::new();
    for _ in 0..1000 {
        if let Err(e) = st.step(&mut w) {
            return vec![Check::failed(name, e)];
        }
    }
    vec![
        Check::absolute(
            format!("{name}, 1000 steps: v_y"),
            "free fall under constant gravity: v = −g t (leapfrog exact to round-off)",
            w.particles.vel[0].y,
            -G * w.time,
            1e-12 * G * w.time.max(1.0),
            "m/s",
        ),
        Check::at_most(
            format!("{name}: max |fluid force component|"),
            "no gas phase in vacuum: the fluid force is exactly zero",
            w.particles.fluid_force[0].abs().max_element(),
            0.0,
            "N",
        ),
    ]
}

/// Flow through a fixed bed: particles on a lattice (ε ≈ 0.62) move up at
/// V through gas held in a closed column, so in the steady state the gas
/// is at rest and the superficial slip is U = ε V. The momentum balance of
/// Eq. 2.37 with the fluid force Eq. 2.30 then gives the pressure gradient
///     dp/dy + ρ_f g = n F_d,   F_d = ½ C_D(Re) ρ_f (π d²/4) U² ε^-(χ+1),
/// n the particles per volume, Re = ρ_f d U / μ, C_D and χ of Di Felice
/// (1994) — whose correlation is the drag part ε F_d. Checked to 5 % at
/// Re ≈ 0.5 and 15. (Ergun's equation, 150 μ (1 − ε)² U / (ε³ d²) +
/// 1.75 ρ (1 − ε) U² / (ε³ d), is a different correlation and not checked.)
/// The bed moving up drags the gas up against the closed top, so the
/// pressure rises upward.
fn packed_bed_pressure_drop() -> Vec<Check> {
    let h = 1e-3;
    let d = 3e-4;
    let ny = 8;
    [0.025, 0.8]
        .par_iter()
        .map(|&v_up| {
            let (case, spec) = gas_case(
                Dimension::Three,
                [2, ny, 2],
                h,
                [
                    GasBoundary::Periodic,
                    GasBoundary::Periodic,
                    GasBoundary::Wall,
                    GasBoundary::Wall,
                    GasBoundary::Periodic,
                    GasBoundary::Periodic,
                ],
            );
            let mut gas = GasPhase::new(&case, &spec, d, 1e-5);
            let mut list = vec![];
            for ci in 0..2 {
                for cj in 0..ny {
                    for ck in 0..2 {
                        for a in 0..3 {
                            for b in 0..3 {
                                for c in 0..3 {
                                    let q = |cell: usize, s: usize| {
                                        (cell as f64 + (s as f64 + 0.5) / 3.0) * h
                                    };
                                    list.push(([q(ci, a), q(cj, b), q(ck, c)], 0.5 * d));
                                }
                            }
                        }
                    }
                }
            }
            let mut p = particles3(&list);
            for v in &mut p.vel {
                *v = DVec3::new(0.0, v_up, 0.0);
            }
            gas.interval = 1;
            for k in 0..3000 {
                gas.couple(&mut p, k, k as f64 * 1e-5, 1e-5);
            }
            let g = &gas.grid;
            let eps = gas.eps[g.interior(0, 3, 0)];
            let (lo, hi) = (g.interior(0, 2, 0), g.interior(0, 5, 0));
            let dpdy = (gas.p[hi] - gas.p[lo]) / (3.0 * h);
            let rho = gas.props.density(gas.p[lo]);
            let measured = dpdy + rho * G;
            let n = 27.0 / (h * h * h);
            let u_sup = eps * v_up;
            let re = rho * d * u_sup / MU;
            let cd = (0.63 + 4.8 / re.sqrt()).powi(2);
            let chi = 3.7 - 0.65 * (-(1.5 - re.log10()).powi(2) / 2.0).exp();
            let expected =
                n * 0.5 * cd * rho * PI / 4.0 * d * d * u_sup * u_sup * eps.powf(-(chi + 1.0));
            Check::relative(
                format!("gas: fixed bed (ε {eps:.3}) at Re {re:.2}: dp/dy + ρ_f g"),
                "Di Felice (1994) drag (C_D, χ) in the momentum balance, physics.md \
                 Eq. 2.30 and 2.37: dp/dy + ρ_f g = n ½ C_D ρ_f (π d²/4) U² ε^-(χ+1)",
                measured,
                expected,
                0.05,
                "Pa/m",
            )
        })
        .collect()
}

/// Gas mass in a closed box with moving particles is conserved to the
/// solver tolerance over 10⁴ gas steps (relative drift < 1e-10; the
/// per-step residual bound is 1e-9 Pa of 1e5 Pa); once the particles stop,
/// the pressure returns to uniform (hydrostatic) atmospheric to 1e-6 Pa —
/// at the level the conserved mass fixes — and the gas comes to rest.
fn closed_box_conserves_and_relaxes() -> Vec<Check> {
    let h = 1e-3;
    let (case, spec) = gas_case(Dimension::Three, [4, 4, 4], h, [GasBoundary::Wall; 6]);
    let mut gas = GasPhase::new(&case, &spec, 3e-4, 1e-5);
    let mut list = vec![];
    for k in 0..40 {
        let f = |s: u64| ((k as u64 * 2654435761 + s * 97) % 1000) as f64 / 1000.0;
        list.push((
            [
                0.4e-3 + 3.2e-3 * f(1),
                0.4e-3 + 3.2e-3 * f(2),
                0.4e-3 + 3.2e-3 * f(3),
            ],
            1.5e-4,
        ));
    }
    let mut p = particles3(&list);
    for (k, v) in p.vel.iter_mut().enumerate() {
        let s = (k as f64 * 0.7).sin();
        let c = (k as f64 * 1.3).cos();
        *v = DVec3::new(0.05 * s, 0.05 * c, 0.03 * s * c);
    }
    gas.interval = 1;
    let dt = 1e-5;
    gas.couple(&mut p, 0, 0.0, dt);
    let m0 = gas.mass();
    let ep0: f64 = gas
        .grid
        .interior_cells()
        .map(|c| gas.eps[c] * gas.p[c])
        .sum();
    for k in 1..10_000u64 {
        for i in 0..p.len() {
            let mut x = p.pos[i] + p.vel[i] * dt;
            for a in 0..3 {
                if x[a] < 0.3e-3 || x[a] > 3.7e-3 {
                    p.vel[i][a] = -p.vel[i][a];
                    x[a] = p.pos[i][a];
                }
            }
            p.pos[i] = x;
        }
        gas.couple(&mut p, k, k as f64 * dt, dt);
    }
    let m1 = gas.mass();
    // Particles stop: the gas relaxes to hydrostatic equilibrium.
    for v in &mut p.vel {
        *v = DVec3::ZERO;
    }
    let mean = |gas: &GasPhase| {
        let g = &gas.grid;
        let (mut s, mut w) = (0.0, 0.0);
        for c in g.interior_cells() {
            s += gas.eps[c] * gas.p[c];
            w += gas.eps[c];
        }
        s / w
    };
    let mut rest = gas.clone();
    rest.at_rest();
    // Gas motion in a 4 mm box decays viscously in about 10 ms; 0.2 s.
    for k in 10_000..30_000u64 {
        gas.couple(&mut p, k, k as f64 * dt, dt);
    }
    // Hydrostatic reference with the same mean.
    let g = &gas.grid;
    let shift = mean(&gas) - {
        let (mut s, mut w) = (0.0, 0.0);
        for c in g.interior_cells() {
            s += gas.eps[c] * rest.p[c];
            w += gas.eps[c];
        }
        s / w
    };
    // Mass conservation fixes the level: Σ ε (p_h + shift) = Σ ε₀ p₀ (the
    // particles moved within the hydrostatic gradient, so the level moves
    // by ~1e-5 Pa).
    let (eph, e1): (f64, f64) = g
        .interior_cells()
        .map(|c| (gas.eps[c] * rest.p[c], gas.eps[c]))
        .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    let expected_shift = (ep0 - eph) / e1;
    let dev = g
        .interior_cells()
        .map(|c| (gas.p[c] - rest.p[c] - shift).abs())
        .fold(0.0, f64::max);
    let label = "gas: closed 4 mm box, 40 moving particles";
    let relaxed = "after the particles stop, 2e4 more steps: the gas returns to \
                   hydrostatic rest (physics.md §2.2)";
    vec![
        Check::absolute(
            format!("{label}, 1e4 steps: relative gas mass drift"),
            "gas mass conserved to the pressure-solve tolerance (physics.md §2.2)",
            (m1 - m0) / m0,
            0.0,
            1e-10,
            "-",
        ),
        Check::absolute(
            format!("{label}, stopped: pressure level shift"),
            "mass balance Σ ε (p_hydrostatic + shift) = Σ ε₀ p₀",
            shift,
            expected_shift,
            1e-6,
            "Pa",
        ),
        Check::at_most(
            format!("{label}, stopped: max non-hydrostatic pressure"),
            relaxed,
            dev,
            1e-6,
            "Pa",
        ),
        Check::at_most(
            format!("{label}, stopped: max gas speed"),
            relaxed,
            max_speed(&gas, 3),
            1e-6,
            "m/s",
        ),
    ]
}

/// Hydrostatic gas at rest stays at rest: no spurious currents above
/// 1e-6 m/s after 10⁴ steps (10⁵ in the full suite), in a closed box and
/// under an open top, with particles at rest in it (2-D and 3-D); every
/// interior cell stays fluid.
fn hydrostatic_rest(quick: bool) -> Vec<Check> {
    let steps: u64 = if quick { 10_000 } else { 100_000 };
    let configs = [
        (Dimension::Three, GasBoundary::Wall),
        (Dimension::Three, GasBoundary::Outflow),
        (Dimension::Two, GasBoundary::Outflow),
    ];
    let runs: Vec<Vec<Check>> = configs
        .par_iter()
        .map(|&(dim, top)| {
            let cells = if dim == Dimension::Two {
                [6, 8, 1]
            } else {
                [4, 6, 4]
            };
            let mut faces = [GasBoundary::Wall; 6];
            faces[3] = top;
            let (case, spec) = gas_case(dim, cells, 1e-3, faces);
            let mut gas = GasPhase::new(&case, &spec, 2e-4, 1e-5);
            gas.interval = 1;
            let umax = if dim == Dimension::Two {
                let mut p = particles2(&[([1.5e-3, 0.2e-3], 1e-4), ([3.3e-3, 2.5e-3], 1e-4)]);
                for k in 0..steps {
                    gas.couple(&mut p, k, k as f64 * 1e-5, 1e-5);
                }
                max_speed(&gas, 2)
            } else {
                let mut p = particles3(&[([1.5e-3, 0.2e-3, 1.5e-3], 1e-4)]);
                for k in 0..steps {
                    gas.couple(&mut p, k, k as f64 * 1e-5, 1e-5);
                }
                max_speed(&gas, 3)
            };
            let g = &gas.grid;
            let not_fluid = g
                .interior_cells()
                .filter(|&c| g.kind[c] != CellKind::Fluid)
                .count();
            let label = format!(
                "gas: hydrostatic {} box, {} top, {steps} steps",
                if dim == Dimension::Two { "2-D" } else { "3-D" },
                if top == GasBoundary::Wall {
                    "closed"
                } else {
                    "open"
                },
            );
            let source = "gas at hydrostatic rest stays at rest (discrete hydrostatic \
                          profile of GasPhase::at_rest)";
            vec![
                Check::at_most(format!("{label}: max gas speed"), source, umax, 1e-6, "m/s"),
                Check::at_most(
                    format!("{label}: interior cells not fluid"),
                    "no blocked region or punch in the box: every interior cell is gas",
                    not_fluid as f64,
                    0.0,
                    "cells",
                ),
            ]
        })
        .collect();
    runs.into_iter().flatten().collect()
}

/// Suction with an empty die under a powder layer (docs/spec/scenarios.md §D): a
/// punch at the die opening moves down at 0.1 m/s for 10 ms (2-D, 1 mm die,
/// 0.1 mm cells), a fixed 0.25 mm layer of 50 µm particles lies across the
/// opening, the top is open. While the punch moves, gas flows into the die
/// behind it (die centre-line u_y close to −v_p: the die is empty) and the
/// pressure below the powder falls (the gas has to be drawn through the
/// layer: Darcy-like pressure drop); after the punch stops the flow dies
/// away and the pressure recovers to hydrostatic. Gas mass is conserved
/// through the moving-wall layer changes: the grid's gas equals the
/// initial gas plus what entered through the open top. The punch layer
/// cells have the kinds its face position implies, at 8 ms and after the
/// stop.
fn suction() -> Vec<Check> {
    let h = 1e-4;
    let (mut case, mut spec) = gas_case(
        Dimension::Two,
        [30, 30, 1],
        h,
        [
            GasBoundary::Wall,
            GasBoundary::Wall,
            GasBoundary::Wall,
            GasBoundary::Outflow,
            GasBoundary::Wall,
            GasBoundary::Wall,
        ],
    );
    let (die_l, die_r, die_top) = (1e-3, 2e-3, 1.5e-3);
    for (a, b) in [(0.0, die_l), (die_r, 3e-3)] {
        spec.blocked.push(Aabb {
            min: DVec3::new(a, 0.0, -1.0),
            max: DVec3::new(b, die_top, 1.0),
        });
    }
    case.walls.push(WallSpec {
        shape: WallShape::Segment {
            start: DVec3::new(die_l, die_top, 0.0),
            end: DVec3::new(die_r, die_top, 0.0),
        },
        material: 0,
        velocity: DVec3::new(0.0, -0.1, 0.0),
        start_time: 0.0,
        stop_time: 0.01,
        remove_at: 1e30,
    });
    spec.punch_wall = Some(case.walls.len() - 1);
    let d = 5e-5;
    let mut list = vec![];
    for row in 0..5 {
        let y = die_top + 0.5 * d + row as f64 * 0.866 * d;
        let shift = if row % 2 == 0 { 0.0 } else { 0.5 * d };
        let mut x = 0.5 * d + shift;
        while x < 3e-3 - 0.5 * d {
            list.push(([x, y], 0.5 * d));
            x += d;
        }
    }
    let mut p = particles2(&list);
    let mut gas = GasPhase::new(&case, &spec, d, 1e-5);
    gas.interval = 1;
    let dt = 1e-5;
    let g = gas.grid.clone();
    let centre = |j: usize| g.interior(15, j, 0);
    let mut m0 = 0.0;
    let mut during = (0.0, 0.0);
    let mut wrong_kinds = 0;
    for k in 0..2500u64 {
        let t = k as f64 * dt;
        gas.couple(&mut p, k, t, dt);
        if k == 0 {
            // Gas before the first step: after it plus what it let out.
            m0 = gas.mass() + gas.stats.outflow_mass;
        }
        if k == 800 {
            // Punch face at 1.5 − 0.8 = 0.7 mm: the die cell at 1.0–1.1 mm
            // is gas, the layer at 0.6–0.7 mm the moving wall, the one at
            // 0.3–0.4 mm below the punch inactive.
            let kinds = [
                (10, CellKind::Fluid),
                (6, CellKind::MovingWall),
                (3, CellKind::Inactive),
            ];
            wrong_kinds += kinds
                .iter()
                .filter(|&&(j, kind)| gas.grid.kind[centre(j)] != kind)
                .count();
            let c = centre(10);
            during = (gas.p[c] - gas.props.p0, gas.cell_velocity(c)[1]);
        }
    }
    // The punch stopped with its face at 0.5 mm, on a layer boundary: the
    // layer above is gas, the one below static wall.
    wrong_kinds += [(5, CellKind::Fluid), (4, CellKind::Wall)]
        .iter()
        .filter(|&&(j, kind)| gas.grid.kind[centre(j)] != kind)
        .count();
    let c = centre(10);
    let rest = {
        let mut r = gas.clone();
        r.at_rest();
        r.p[c]
    };
    let after = (gas.p[c] - rest, gas.cell_velocity(c)[1]);
    let balance = (gas.mass() + gas.stats.outflow_mass - m0) / m0;
    let label = "gas: suction into an empty 1 mm die (2-D)";
    let recovery = "after the punch stops the gas returns to hydrostatic rest";
    vec![
        Check::absolute(
            format!("{label}, 8 ms: die centre-line u_y"),
            "the gas follows the punch into the empty die: u_y ≈ −v_p (scenarios.md §D)",
            during.1,
            -0.1,
            0.02,
            "m/s",
        ),
        Check::at_most(
            format!("{label}, 8 ms: die p − p0"),
            "gas drawn through the powder layer: Darcy-like pressure drop below it",
            during.0,
            -1.0,
            "Pa",
        ),
        Check::absolute(
            format!("{label}, 15 ms after the stop: die p − p_rest"),
            recovery,
            after.0,
            0.0,
            1e-3,
            "Pa",
        ),
        Check::absolute(
            format!("{label}, 15 ms after the stop: die u_y"),
            recovery,
            after.1,
            0.0,
            1e-4,
            "m/s",
        ),
        Check::absolute(
            format!("{label}: relative gas mass balance"),
            "gas mass conserved through the moving punch layers: grid gas = initial \
             + inflow through the open top",
            balance,
            0.0,
            1e-9,
            "-",
        ),
        Check::at_most(
            format!("{label}: punch layer cells of the wrong kind (of 5)"),
            "cell kinds from the punch face position v_p t (fluid above, moving wall \
             at the face, inactive or wall below)",
            wrong_kinds as f64,
            0.0,
            "cells",
        ),
    ]
}

/// The viscous stress of Eq. 2.37 (μ_b = 0): a shear wave u_x = A sin(k y)
/// in a fully periodic box without gravity is divergence-free and not
/// advected, so it decays as A exp(−ν k² t), ν = μ/ρ_f (Stokes' first
/// problem in Fourier form). With 32 cells per wavelength the second-order
/// stencil's rate is low by (kh)²/12 = 0.3 %; checked to 1 % after one
/// second (amplitude ratio ≈ 0.56), with the pressure staying uniform.
fn shear_wave_decay() -> Vec<Check> {
    let h = 1e-3;
    let n = 32;
    let (mut case, spec) = gas_case(Dimension::Three, [2, n, 2], h, [GasBoundary::Periodic; 6]);
    case.gravity = DVec3::ZERO;
    let mut gas = GasPhase::new(&case, &spec, 1e-4, 1e-3);
    gas.interval = 1;
    let mut p = particles3(&[]);
    gas.couple(&mut p, 0, 0.0, 1e-3);
    let k = 2.0 * PI / (n as f64 * h);
    let g = gas.grid.clone();
    let faces: Vec<(usize, f64)> = g
        .interior_cells()
        .map(|c| (c, (k * g.centre(c)[1]).sin()))
        .collect();
    for &(c, s) in &faces {
        gas.u[0][c] = 0.01 * s;
    }
    let amplitude = |gas: &GasPhase| {
        let (num, den) = faces.iter().fold((0.0, 0.0), |(a, b), &(c, s)| {
            (a + gas.u[0][c] * s, b + s * s)
        });
        num / den
    };
    let a0 = amplitude(&gas);
    let steps = 1000u64;
    for step in 1..=steps {
        gas.couple(&mut p, step, step as f64 * 1e-3, 1e-3);
    }
    let nu = MU / rho_air(&gas);
    let expected = (-nu * k * k * steps as f64 * 1e-3).exp();
    let ratio = amplitude(&gas) / a0;
    let spread = g
        .interior_cells()
        .map(|c| gas.p[c])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    let label = "gas: shear wave, 32 cells per wavelength, 1 s";
    vec![
        Check::relative(
            format!("{label}: amplitude ratio"),
            "viscous decay exp(−ν k² t) of a periodic shear wave (Stokes; physics.md \
             Eq. 2.37, μ_b = 0)",
            ratio,
            expected,
            0.01,
            "-",
        ),
        Check::at_most(
            format!("{label}: pressure spread"),
            "a divergence-free shear wave leaves the pressure uniform",
            spread.1 - spread.0,
            1e-6,
            "Pa",
        ),
    ]
}

/// The advection term u·∇u of Eq. 2.37: in a fully periodic box without
/// gravity, a transverse wave u_y = A sin(k x) carried by a uniform
/// u_x = U stays divergence-free at uniform pressure and obeys
/// ∂u_y/∂t + U ∂u_y/∂x = ν ∂²u_y/∂x² exactly. The predictor's scheme for
/// it (explicit first-order upwind advection, explicit central viscous
/// term) multiplies the wave's complex amplitude by
/// G = 1 − C (1 − e^(−ikh)) + D (e^(ikh) − 2 + e^(−ikh)) per step, with
/// C = UΔt/h and D = νΔt/h² (von Neumann analysis, e.g. LeVeque 2002,
/// §8.6); after N steps the measured amplitude and phase must be those of
/// G^N (to 1e-6), and the phase must be the exact k U t of the continuous
/// equation to the scheme's dispersion error, 1 % at 32 cells per
/// wavelength.
fn transverse_wave_advection() -> Vec<Check> {
    let h = 1e-3;
    let n = 32;
    let (mut case, spec) = gas_case(Dimension::Three, [n, 2, 2], h, [GasBoundary::Periodic; 6]);
    case.gravity = DVec3::ZERO;
    let dt = 1e-4;
    let mut gas = GasPhase::new(&case, &spec, 1e-4, dt);
    gas.interval = 1;
    let mut p = particles3(&[]);
    gas.couple(&mut p, 0, 0.0, dt);
    let (u, a) = (1.0, 1e-3);
    let k = 2.0 * PI / (n as f64 * h);
    let g = gas.grid.clone();
    let cells: Vec<(usize, f64)> = g
        .interior_cells()
        .map(|c| (c, k * g.centre(c)[0]))
        .collect();
    for c in 0..g.len() {
        gas.u[0][c] = u;
    }
    for &(c, kx) in &cells {
        gas.u[1][c] = a * kx.sin();
    }
    // u_y = |Â| sin(kx + φ) with Â = |Â| e^(iφ): the projections on
    // sin kx and cos kx give |Â| cos φ and |Â| sin φ (a wave moved by s has
    // φ = −k s).
    let amplitude = |gas: &GasPhase| {
        let (s, c) = cells.iter().fold((0.0, 0.0), |(s, c), &(cell, kx)| {
            (s + gas.u[1][cell] * kx.sin(), c + gas.u[1][cell] * kx.cos())
        });
        let norm = cells.len() as f64 / 2.0;
        ((s / norm).hypot(c / norm), c.atan2(s))
    };
    let (a0, phase0) = amplitude(&gas);
    let steps = 51u64;
    for step in 1..=steps {
        gas.couple(&mut p, step, step as f64 * dt, dt);
    }
    let (a1, phase1) = amplitude(&gas);
    let nu = MU / rho_air(&gas);
    let (cr, d) = (u * dt / h, nu * dt / (h * h));
    // G = 1 − C(1 − cos kh) − 2D(1 − cos kh) − i C sin kh.
    let kh = k * h;
    let (re, im) = (1.0 - (cr + 2.0 * d) * (1.0 - kh.cos()), -cr * kh.sin());
    let modulus = re.hypot(im).powi(steps as i32);
    let phase = im.atan2(re) * steps as f64;
    let exact_phase = -k * u * steps as f64 * dt;
    let label = "gas: transverse wave on U = 1 m/s, 32 cells per wavelength, 51 steps";
    let scheme = "von Neumann factor G^N of upwind advection + central diffusion \
                  (LeVeque 2002, §8.6)";
    vec![
        Check::relative(
            format!("{label}: amplitude ratio"),
            scheme,
            a1 / a0,
            modulus,
            1e-6,
            "-",
        ),
        Check::absolute(
            format!("{label}: phase"),
            scheme,
            phase1 - phase0,
            phase,
            1e-6,
            "rad",
        ),
        Check::relative(
            format!("{label}: phase vs the exact −k U t"),
            "advection–diffusion equation ∂u_y/∂t + U ∂u_y/∂x = ν ∂²u_y/∂x² \
             (scheme dispersion ≤ 1 %)",
            phase1 - phase0,
            exact_phase,
            0.01,
            "rad",
        ),
    ]
}

/// All checks of this family. The configurations are independent and run
/// in parallel; the order of the checks is fixed.
pub fn checks(quick: bool) -> Vec<Check> {
    let families: [&(dyn Fn() -> Vec<Check> + Sync); 8] = [
        &terminal_velocity_checks,
        &vacuum_free_fall,
        &packed_bed_pressure_drop,
        &closed_box_conserves_and_relaxes,
        &|| hydrostatic_rest(quick),
        &suction,
        &shear_wave_decay,
        &transverse_wave_advection,
    ];
    let runs: Vec<Vec<Check>> = families.par_iter().map(|f| f()).collect();
    runs.into_iter().flatten().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::validation::common::assert_all_pass;

    /// Every gas check of the quick suite passes: Di Felice terminal
    /// velocity (2 %), vacuum free fall (round-off), fixed-bed pressure
    /// drop (5 %), closed-box mass conservation (1e-10) and relaxation
    /// (1e-6 Pa, 1e-6 m/s), hydrostatic rest (1e-6 m/s), suction into the
    /// die, shear-wave decay (1 %), transverse-wave advection (1e-6 of the
    /// scheme, 1 % of the exact phase).
    #[test]
    fn gas_checks_pass() {
        assert_all_pass(&checks(true));
    }
}
