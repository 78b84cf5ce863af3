//! The "sc_settle" throughput benchmark (shared/bench/sc_settle.md), built
//! exactly as its LIGGGHTS input `in.sc_settle` builds it, so that
//! particle-steps per second can be compared side by side with LIGGGHTS.
//!
//! A simple-cubic block of n³ spheres (d = 1 mm, spacing a = 0.99999 d, so
//! every lattice neighbour overlaps by 10 nm) settles under gravity in a box
//! of six planes. Nothing is random: the initial velocities come from the
//! hash h(c1, c2, c3) of the benchmark definition, so the step-0 check values
//! of sc_settle.md (kinetic energy, contact counts) are exact for any code.
//!
//! The case is built as a [`Case`] in Rust rather than through a TOML file
//! (200k particles would be ~40 MB of TOML to write and parse), and the time
//! step and Verlet skin are then set to the benchmark's exact values on the
//! world (`World::from_case` derives them from the case, which would give
//! numbers that differ in the last digits from LIGGGHTS').
//!
//! Variants:
//! - `dim = 2`: the same on a square lattice of n² discs (walls x = 0,
//!   x = n a, y = 0, y = 1.5 n a; gravity −y);
//! - `flow` (LIGGGHTS: bench/in.sc_flow): the block in a box twice as wide
//!   (walls at 2 n a) with a larger initial velocity scale, so that it
//!   spreads and the neighbour lists are rebuilt every ~200 steps. The
//!   block of sc_settle never rebuilds, which leaves the neighbour search
//!   out of the comparison, and released with v0 = 0.01 m/s it would take
//!   ~0.05 s (~2e5 steps) to collapse under gravity, far longer than a
//!   benchmark run;
//! - `rebuild_every`: extra unconditional rebuilds, to price one rebuild on
//!   the dense block.
//!
//! Timing follows LIGGGHTS' "Loop time": the first neighbour build is part
//! of the set-up, and only the step loop is timed.

use crate::case::{
    Case, Damping, Dimension, Material, OutputSpec, ParticleSpec, WallShape, WallSpec,
};
use crate::dem::dim::{Dim, Dim2, Dim3, Vector};
use crate::dem::step::Stepper;
use crate::dem::world::{StepError, World};
use crate::geometry::periodic::separation;
use glam::DVec3;
use serde_json::{Value, json};
use std::time::Instant;

/// Particle diameter d (m).
pub const DIAMETER: f64 = 1.0e-3;
/// Lattice spacing a = 0.99999 d: lattice neighbours overlap by 10 nm.
pub const SPACING: f64 = 0.99999e-3;
/// Time step, 0.2 × the Rayleigh step 1.136324e-6 s, as written in `in.sc_settle`.
pub const TIME_STEP: f64 = 2.272647e-7;
/// Verlet skin (m), 0.1 d, as LIGGGHTS' `neighbor 1.0e-4 bin`.
pub const SKIN: f64 = 1.0e-4;
/// Coefficient of restitution LIGGGHTS is given (particle–particle and wall).
pub const RESTITUTION: f64 = 0.9;
/// Initial velocity scale v0 (m/s) of sc_settle.
pub const V0_SETTLE: f64 = 0.01;
/// Initial velocity scale of the flowing variant: large enough that the
/// fastest particles cross half the skin (50 µm) every ~200 steps, so the
/// block spreads and the neighbour lists are rebuilt often within a short
/// run (measured at n = 22: 22 rebuilds in 4000 steps; LIGGGHTS 21).
pub const V0_FLOW: f64 = 1.0;
/// Gravitational acceleration (m/s²).
pub const GRAVITY: f64 = 9.81;

/// The coefficient β of our dashpot F = 2β√(m* K_n) δ' that gives the
/// restitution `e` of LIGGGHTS' Hertz viscoelastic model.
///
/// LIGGGHTS' normal dashpot is 2√(5/6) β_L √(m* S_n) δ' with
/// β_L = |ln e| / √(ln² e + π²) and S_n = 2 E* √(R* δ), which is our
/// K_n (Eq. 2.9), so the two forces agree when β = √(5/6) β_L ≈ 0.0306 for
/// e = 0.9. (The restitution of Hertz + this dashpot is not exactly e; what
/// matters for the comparison is that both codes damp identically.)
pub fn liggghts_beta(e: f64) -> f64 {
    let ln_e = e.ln();
    (5.0f64 / 6.0).sqrt() * ln_e.abs() / (ln_e * ln_e + std::f64::consts::PI.powi(2)).sqrt()
}

/// The benchmark's pseudo-random hash h(c1, c2, c3) at lattice site
/// (i, j, k): frac(43758.5453 · sin(c1 i + c2 j + c3 k)), summed left to
/// right as LIGGGHTS evaluates its atom-style variable.
pub fn lattice_hash(c: [f64; 3], i: usize, j: usize, k: usize) -> f64 {
    let x = 43758.5453 * (c[0] * i as f64 + c[1] * j as f64 + c[2] * k as f64).sin();
    x - x.floor()
}

/// Initial velocity of lattice site (i, j, k) for velocity scale `v0`
/// (sc_settle.md, "Definition").
pub fn initial_velocity(v0: f64, i: usize, j: usize, k: usize) -> DVec3 {
    let c = |cx: [f64; 3]| v0 * (2.0 * lattice_hash(cx, i, j, k) - 1.0);
    DVec3::new(
        c([12.9898, 78.233, 37.719]),
        c([39.3468, 11.1351, 83.1556]),
        c([73.1563, 52.2350, 9.1514]),
    )
}

/// What to build.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchConfig {
    pub dimension: Dimension,
    /// Lattice sites per side n (N = n³ in 3-D, n² in 2-D).
    pub side: usize,
    /// The flowing variant (box twice as wide, larger velocities).
    pub flow: bool,
    /// Initial velocity scale v0 (m/s).
    pub v0: f64,
}

impl BenchConfig {
    /// The benchmark for about `particles` particles: n = round(N^(1/D)).
    pub fn for_particles(dimension: Dimension, particles: usize, flow: bool) -> Self {
        let d = match dimension {
            Dimension::Two => 2.0,
            Dimension::Three => 3.0,
        };
        let side = ((particles as f64).powf(1.0 / d).round() as usize).max(1);
        BenchConfig {
            dimension,
            side,
            flow,
            v0: if flow { V0_FLOW } else { V0_SETTLE },
        }
    }

    /// Number of particles n^D.
    pub fn particles(&self) -> usize {
        match self.dimension {
            Dimension::Two => self.side * self.side,
            Dimension::Three => self.side.pow(3),
        }
    }

    /// Block edge n a, and the box width (n a, or 2 n a when flowing).
    fn lengths(&self) -> (f64, f64) {
        let l = self.side as f64 * SPACING;
        (l, if self.flow { 2.0 * l } else { l })
    }

    /// The benchmark as a validated-form case (walls, particles, material).
    pub fn case(&self) -> Case {
        let material = Material {
            name: "sc_settle".into(),
            youngs_modulus: 8.7e9,
            poisson_ratio: 0.3,
            density: 1500.0,
            friction: 0.3,
            surface_energy: 0.0,
        };
        let beta = liggghts_beta(RESTITUTION);
        let (l, width) = self.lengths();
        let height = 1.5 * l;
        let three = self.dimension == Dimension::Three;
        // Box faces as (point, inward normal); the last axis is "up".
        let up = if three { DVec3::Z } else { DVec3::Y };
        let mut planes = vec![
            (DVec3::ZERO, DVec3::X),
            (DVec3::new(width, 0.0, 0.0), -DVec3::X),
        ];
        if three {
            planes.push((DVec3::ZERO, DVec3::Y));
            planes.push((DVec3::new(0.0, width, 0.0), -DVec3::Y));
        }
        planes.push((DVec3::ZERO, up));
        planes.push((up * height, -up));
        let walls = planes
            .into_iter()
            .map(|(point, normal)| WallSpec {
                shape: WallShape::Plane { point, normal },
                material: 0,
                velocity: DVec3::ZERO,
                start_time: 0.0,
                stop_time: f64::INFINITY,
                remove_at: f64::INFINITY,
            })
            .collect();
        let n = self.side;
        let layers = if three { n } else { 1 };
        let mut particles = Vec::with_capacity(self.particles());
        // Ids run x fastest, then y, then z: storage order is then the
        // lattice order, the layout LIGGGHTS' create_atoms also produces.
        for k in 0..layers {
            for j in 0..n {
                for i in 0..n {
                    let site = |m: usize| (m as f64 + 0.5) * SPACING;
                    let (position, velocity) = if three {
                        (
                            DVec3::new(site(i), site(j), site(k)),
                            initial_velocity(self.v0, i, j, k),
                        )
                    } else {
                        let v = initial_velocity(self.v0, i, j, 0);
                        (DVec3::new(site(i), site(j), 0.0), DVec3::new(v.x, v.y, 0.0))
                    };
                    particles.push(ParticleSpec {
                        id: particles.len() as u64,
                        position,
                        velocity,
                        angular_velocity: DVec3::ZERO,
                        radius: 0.5 * DIAMETER,
                        material: 0,
                        species: 0,
                        band: 0,
                    });
                }
            }
        }
        Case {
            dimension: self.dimension,
            gravity: -up * GRAVITY,
            time_step_fraction: 0.2,
            end_time: 1.0,
            seed: 0,
            damping: Damping {
                particle_particle: beta,
                particle_wall: beta,
            },
            materials: vec![material],
            walls,
            particles,
            periodic: None,
            gas: None,
            die: None,
            species: vec!["sphere".into()],
            settle: None,
            stop: None,
            output: OutputSpec {
                trace: vec![],
                trace_interval: 1,
                sample_interval: 1.0,
                checkpoint_interval: 1.0,
                snapshot_interval: 0.0,
                vtk: false,
            },
        }
    }

    /// The benchmark world, with the exact time step and skin of sc_settle.
    pub fn world<D: Dim>(&self) -> World<D> {
        let mut w = World::<D>::from_case(&self.case());
        w.dt = TIME_STEP;
        w.neighbours.skin = SKIN;
        w
    }
}

/// Contact counts as sc_settle.md defines them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ContactStats {
    pub particles: usize,
    /// Particle pairs with centre distance < r_i + r_j (each counted once).
    pub pairs: usize,
    /// Particle–wall pairs with the centre closer than r to the wall.
    pub wall_contacts: usize,
}

impl ContactStats {
    /// Particle–particle contacts per particle (both bodies counted).
    pub fn pp_per_particle(&self) -> f64 {
        2.0 * self.pairs as f64 / self.particles.max(1) as f64
    }

    pub fn wall_per_particle(&self) -> f64 {
        self.wall_contacts as f64 / self.particles.max(1) as f64
    }
}

/// Count geometric contacts of the current positions with the world's own
/// candidate lists, which hold every contact as long as nothing has moved
/// half a skin since they were built; if something has, they are rebuilt
/// first (histories are carried over, so the physics is unaffected). Using
/// the world's lists rather than a separate search keeps the statistics
/// from adding to the peak memory being measured.
pub fn contact_stats<D: Dim>(w: &mut World<D>) -> ContactStats {
    let (p, walls, t) = (&mut w.particles, &w.walls, w.time);
    if w.neighbours.needs_rebuild(p, walls, t, &w.periodic) {
        w.neighbours.rebuild(p, walls, t, &w.periodic);
    }
    let pairs = w
        .neighbours
        .pairs
        .iter()
        .filter(|q| {
            let (i, j) = (q.first as usize, q.second as usize);
            let reach = p.radius[i] + p.radius[j];
            separation(&w.periodic, p.pos[i], p.pos[j]).length_squared() < reach * reach
        })
        .count();
    let wall_contacts = w
        .neighbours
        .walls
        .iter()
        .filter(|q| {
            let i = q.particle as usize;
            let wall = &walls[q.wall as usize];
            wall.present(t) && wall.proximity(p.pos[i], t).distance < p.radius[i]
        })
        .count();
    ContactStats {
        particles: p.len(),
        pairs,
        wall_contacts,
    }
}

/// Peak resident set size of this process in MiB (VmHWM), on Linux.
pub fn peak_rss_mib() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Errors of a benchmark run.
#[derive(Debug, thiserror::Error)]
pub enum BenchError {
    #[error("--threads and --rebuild-every must be at least 1")]
    Zero,
    #[error("cannot start {0} threads: {1}")]
    Pool(usize, rayon::ThreadPoolBuildError),
    #[error(transparent)]
    Step(#[from] StepError),
}

/// How to run the benchmark.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunConfig {
    pub steps: u64,
    /// Worker threads (`None`: rayon's default, all cores).
    pub threads: Option<usize>,
    /// Also rebuild the neighbour lists unconditionally every this many
    /// steps, as LIGGGHTS' `neigh_modify every K check no` (the sensitivity
    /// option of `in.sc_settle`): measures the cost of a rebuild on the
    /// dense block, which otherwise never rebuilds.
    pub rebuild_every: Option<u64>,
}

/// Advance `world` by `cfg.steps` on `pool`. The loop runs inside
/// `rayon::scope` on a pool worker (as the run loop's `on_pool` does) so
/// that each step's parallel loops start from inside the pool, and loops
/// too short to split run inline instead of waking other threads. Forced
/// rebuilds are timed into the stepper's neighbour stage.
pub fn advance<D: Dim>(
    pool: &rayon::ThreadPool,
    world: &mut World<D>,
    stepper: &mut Stepper<D>,
    cfg: &RunConfig,
) -> Result<(), StepError> {
    pool.install(|| {
        rayon::scope(|_| {
            for s in 0..cfg.steps {
                if cfg.rebuild_every.is_some_and(|k| s > 0 && s % k == 0) {
                    let clock = Instant::now();
                    let w = &mut *world;
                    w.neighbours
                        .rebuild(&mut w.particles, &w.walls, w.time, &w.periodic);
                    stepper.timings.neighbour += clock.elapsed();
                }
                stepper.step(world)?;
            }
            Ok(())
        })
    })
}

/// Build and run the benchmark and return the result object printed by
/// `diefill bench`.
pub fn run(bench: &BenchConfig, cfg: &RunConfig) -> Result<Value, BenchError> {
    match bench.dimension {
        Dimension::Two => run_dim::<Dim2>(bench, cfg),
        Dimension::Three => run_dim::<Dim3>(bench, cfg),
    }
}

fn run_dim<D: Dim>(bench: &BenchConfig, cfg: &RunConfig) -> Result<Value, BenchError> {
    let threads = cfg.threads.unwrap_or_else(rayon::current_num_threads);
    if threads == 0 || cfg.rebuild_every == Some(0) {
        return Err(BenchError::Zero);
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| BenchError::Pool(threads, e))?;
    let setup = Instant::now();
    let mut world = bench.world::<D>();
    let ke0 = world.kinetic_energy();
    // The first build belongs to the set-up, as in LIGGGHTS (whose "Loop
    // time" excludes `setup()`, where its neighbour lists are first built).
    let w = &mut world;
    pool.install(|| {
        w.neighbours
            .rebuild(&mut w.particles, &w.walls, w.time, &w.periodic)
    });
    let setup_s = setup.elapsed().as_secs_f64();
    let built = world.neighbours.rebuilds;
    let candidates = world.neighbours.pairs.len();

    let mut stepper = Stepper::<D>::new();
    let clock = Instant::now();
    advance(&pool, &mut world, &mut stepper, cfg)?;
    let loop_s = clock.elapsed().as_secs_f64();
    let rebuilds = world.neighbours.rebuilds - built;
    let candidates_final = world.neighbours.pairs.len();

    let stats = pool.install(|| contact_stats(&mut world));
    let t = &stepper.timings;
    let n = world.particles.len();
    Ok(json!({
        "benchmark": if bench.flow { "sc_flow" } else { "sc_settle" },
        "dim": D::V::DIM,
        "lattice_side": bench.side,
        "particles": n,
        "steps": cfg.steps,
        "threads": threads,
        "flow": bench.flow,
        "v0_m_s": bench.v0,
        "rebuild_every": cfg.rebuild_every,
        "dt_s": world.dt,
        "skin_m": world.neighbours.skin,
        "beta": world.table.particle_particle(0, 0).beta,
        "setup_s": setup_s,
        "loop_s": loop_s,
        "particle_steps_per_s": n as f64 * cfg.steps as f64 / loop_s,
        "kinetic_energy_initial_j": ke0,
        "kinetic_energy_final_j": world.kinetic_energy(),
        "contacts_per_particle_pp": stats.pp_per_particle(),
        "contacts_per_particle_wall": stats.wall_per_particle(),
        "pairs": stats.pairs,
        "wall_contacts": stats.wall_contacts,
        "candidate_pairs_initial": candidates,
        "candidate_pairs_final": candidates_final,
        "neighbour_rebuilds": rebuilds,
        "stage_s": {
            "neighbour": t.neighbour.as_secs_f64(),
            "pair_forces": t.pair_forces.as_secs_f64(),
            "wall_forces": t.wall_forces.as_secs_f64(),
            "gather": t.gather.as_secs_f64(),
            "integrate": t.integrate.as_secs_f64(),
        },
        "peak_rss_mib": peak_rss_mib(),
        "state_digest": world.state_digest(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// n = round(N^(1/D)), and N = n^D is what is built.
    #[test]
    fn lattice_side_rounds_the_cube_root() {
        for (n, side) in [
            (10_000, 22),
            (50_000, 37),
            (200_000, 58),
            (10_648, 22),
            (1, 1),
        ] {
            assert_eq!(
                BenchConfig::for_particles(Dimension::Three, n, false).side,
                side
            );
        }
        let c = BenchConfig::for_particles(Dimension::Two, 10_000, false);
        assert_eq!((c.side, c.particles()), (100, 10_000));
        assert_eq!(c.case().particles.len(), 10_000);
    }

    /// β = √(5/6) |ln e| / √(ln² e + π²) ≈ 0.0306 for e = 0.9 (the brief's value).
    #[test]
    fn beta_matches_liggghts_damping() {
        let b = liggghts_beta(0.9);
        assert!((b - 0.030598).abs() < 1e-6, "{b}");
        assert_eq!(liggghts_beta(1.0), 0.0);
    }

    /// Step-0 check values of sc_settle.md for n = 22 (exact for any code):
    /// kinetic energy 4.1597594e-07 J, 5.7272727 particle–particle contacts
    /// per particle, 30,492 pairs (3 n²(n − 1)), 0.2273 wall contacts per
    /// particle (5 n² / n³: the lid is not touched).
    #[test]
    fn step_zero_matches_sc_settle_check_values() {
        let cfg = BenchConfig::for_particles(Dimension::Three, 10_000, false);
        let mut w = cfg.world::<Dim3>();
        assert_eq!(w.particles.len(), 10_648);
        assert_eq!(w.dt, 2.272647e-7);
        assert_eq!(w.neighbours.skin, 1.0e-4);
        let ke = w.kinetic_energy();
        assert!((ke - 4.1597594e-07).abs() < 5e-15, "{ke:.8e}");
        let s = contact_stats(&mut w);
        assert_eq!(s.pairs, 30_492);
        assert!((s.pp_per_particle() - 5.7272727).abs() < 5e-8);
        assert_eq!(s.wall_contacts, 5 * 22 * 22);
        assert!((s.wall_per_particle() - 0.2273).abs() < 5e-5);
    }

    /// The 2-D square lattice has 2 n (n − 1) pairs and discs touching the
    /// floor and the two side walls at step 0.
    #[test]
    fn square_lattice_contacts() {
        let cfg = BenchConfig {
            dimension: Dimension::Two,
            side: 12,
            flow: false,
            v0: V0_SETTLE,
        };
        let s = contact_stats(&mut cfg.world::<Dim2>());
        assert_eq!((s.pairs, s.wall_contacts), (2 * 12 * 11, 3 * 12));
        // The flowing variant's far walls touch nothing.
        let flow = BenchConfig { flow: true, ..cfg };
        let s = contact_stats(&mut flow.world::<Dim2>());
        assert_eq!((s.pairs, s.wall_contacts), (2 * 12 * 11, 2 * 12));
    }

    fn digest_after(cfg: &BenchConfig, run: RunConfig) -> String {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(run.threads.unwrap())
            .build()
            .unwrap();
        let mut w = cfg.world::<Dim3>();
        let mut stepper = Stepper::new();
        advance(&pool, &mut w, &mut stepper, &run).unwrap();
        w.state_digest()
    }

    /// Bitwise the same state with 1 and 2 threads (ARCHITECTURE.md,
    /// "Determinism"), and with extra neighbour rebuilds (candidate lists
    /// only ever add zero-force non-contacts, and histories are carried by
    /// key). n = 14 gives 2,744 particles and 7,644 touching pairs, both
    /// above `PARALLEL_MIN`, so the pair, gather and integration loops
    /// really are split between the threads.
    #[test]
    fn digest_is_independent_of_threads_and_rebuilds() {
        let cfg = BenchConfig {
            dimension: Dimension::Three,
            side: 14,
            flow: false,
            v0: V0_SETTLE,
        };
        assert!(cfg.particles() > crate::dem::par::PARALLEL_MIN);
        let run = |threads, rebuild_every| RunConfig {
            steps: 100,
            threads: Some(threads),
            rebuild_every,
        };
        let one = digest_after(&cfg, run(1, None));
        assert_eq!(one, digest_after(&cfg, run(2, None)));
        assert_eq!(one, digest_after(&cfg, run(2, Some(7))));
        // ... and the run did move the particles.
        assert_ne!(one, cfg.world::<Dim3>().state_digest());
    }
}
