//! Scenario → explicit case, in named steps: [`frame`] (dimension, slab,
//! shoe height and clearance, the die-and-shoe layout, the punch),
//! [`particle_counts`], [`materials`], [`generate_bed`] (random, bi-column,
//! bi-layer or ordered mixtures), [`frame_walls`], [`gas_grid`] and
//! [`early_stop`]; [`build`] puts the case together from them.
//!
//! Every rule about the scenario's values is checked first, with the
//! case's other rules ([`validate_scenario`]); the steps then only compute.
//! Their own errors are what only building finds out: a bed of no
//! particles, or one that does not fit its shoe.

use super::generate::{Packer, Region, lattice};
use super::generate::{Placed, RegionFull};
use super::generated::{self, GenerationKey};
use super::layout::{Layout, MARGIN};
use super::schema::{FillingMode, MixtureLayout, Scenario, ScenarioDimension};
use crate::case::validate::validate_scenario;
use crate::case::{
    Aabb, Case, CaseError, Damping, Dimension, GasBoundary, GasSpec, Material, OutputSpec,
    ParticleSpec, Periodic, SettleSpec, StopSpec, WallShape, WallSpec,
};
use glam::DVec3;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::path::Path;

/// Solid area fraction of a settled 2-D bed of discs and solid volume
/// fraction of a settled 3-D bed (random packings, used only to turn a
/// target bed height into particle counts).
pub const SETTLED_FRACTION_2D: f64 = 0.80;
pub const SETTLED_FRACTION_3D: f64 = 0.58;
/// Gas cells are this many mean diameters wide unless given (docs/spec/physics.md §2.3).
pub const CELL_DIAMETERS: f64 = 4.0;
/// Gravity of the built cases (m/s², along −y).
const GRAVITY: f64 = 9.81;

/// Diameters of one species: a single size, or the classes of a normal
/// distribution with counts by largest remainder so that they sum exactly
/// to `n`.
pub fn species_diameters(p: &super::schema::Powder, n: usize) -> Vec<f64> {
    match (&p.diameter, &p.distribution) {
        (Some(d), _) => vec![*d; n],
        (None, Some(dist)) => {
            let k = dist.fractions.max(1) as usize;
            let sd = dist.std_dev.unwrap_or((dist.max - dist.min) / 6.0);
            let classes: Vec<f64> = (0..k)
                .map(|i| {
                    if k == 1 {
                        dist.mean
                    } else {
                        dist.min + i as f64 * (dist.max - dist.min) / (k - 1) as f64
                    }
                })
                .collect();
            let w: Vec<f64> = classes
                .iter()
                .map(|d| (-(d - dist.mean).powi(2) / (2.0 * sd * sd)).exp())
                .collect();
            let total: f64 = w.iter().sum();
            let exact: Vec<f64> = w.iter().map(|x| x / total * n as f64).collect();
            let mut counts: Vec<usize> = exact.iter().map(|x| x.floor() as usize).collect();
            let mut rest: Vec<(usize, f64)> = exact
                .iter()
                .enumerate()
                .map(|(i, x)| (i, x - x.floor()))
                .collect();
            rest.sort_by(|a, b| b.1.partial_cmp(&a.1).unwrap().then(a.0.cmp(&b.0)));
            let short = n - counts.iter().sum::<usize>();
            for (i, _) in rest.iter().take(short) {
                counts[*i] += 1;
            }
            let mut out = Vec::with_capacity(n);
            for (d, c) in classes.iter().zip(counts) {
                out.extend(std::iter::repeat_n(*d, c));
            }
            out
        }
        (None, None) => vec![],
    }
}

/// Mean of d^e over a species' size classes, by number.
fn mean_pow(p: &super::schema::Powder, e: i32) -> f64 {
    let ds = species_diameters(p, 10_000);
    ds.iter().map(|d| d.powi(e)).sum::<f64>() / ds.len() as f64
}

/// Build the explicit case of a scenario.
pub fn build(s: &Scenario, file: &Path) -> Result<Case, CaseError> {
    validate_scenario(s, file)?;
    let f = frame(s);
    let counts = particle_counts(s, &f, file)?;
    let materials = materials(s);
    let wall_material = materials.len() - 1;
    let diameters: Vec<Vec<f64>> = s
        .powder
        .iter()
        .zip(&counts)
        .map(|(p, n)| species_diameters(p, *n))
        .collect();
    let particles = generate_bed(s, &f, &diameters, &counts, file)?;
    let (walls, punch_wall) = frame_walls(s, &f, wall_material);
    let mean_d = {
        let all: Vec<f64> = diameters.iter().flatten().cloned().collect();
        all.iter().sum::<f64>() / all.len() as f64
    };
    let gas = s.air.enabled.then(|| gas_grid(s, &f, mean_d, punch_wall));
    let sample = s.output.sample_interval;
    let layout = &f.layout;
    Ok(Case {
        dimension: if f.three_d {
            Dimension::Three
        } else {
            Dimension::Two
        },
        gravity: DVec3::new(0.0, -GRAVITY, 0.0),
        time_step_fraction: s.time_step_fraction,
        end_time: s.end_time,
        seed: s.seed,
        damping: Damping {
            particle_particle: s.damping.particle_particle,
            particle_wall: s.damping.particle_wall,
        },
        materials,
        walls,
        particles,
        periodic: f.period_z.map(|t| Periodic {
            axis: 2,
            min: 0.0,
            max: t,
        }),
        gas,
        die: Some(Aabb {
            min: DVec3::new(layout.die_left, layout.die_floor, -1.0),
            max: DVec3::new(layout.die_right, layout.die_top, 1.0 + f.thickness),
        }),
        output: OutputSpec {
            trace: vec![],
            trace_interval: 1,
            sample_interval: sample,
            checkpoint_interval: s.output.checkpoint_interval.unwrap_or(s.end_time / 10.0),
            snapshot_interval: s.output.snapshot_interval,
            vtk: s.output.vtk,
        },
        species: s.powder.iter().map(|p| p.name.clone()).collect(),
        settle: Some(SettleSpec {
            rest_speed: s.settle.rest_speed,
            max_time: s.settle.max_time,
            check_interval: sample,
            bands: s.mixture.bands,
            absent_walls: vec![],
        }),
        stop: Some(early_stop(s, &f)),
    })
}

/// The geometry every step works in.
struct Frame {
    three_d: bool,
    /// Slab thickness (0 in 2-D).
    thickness: f64,
    /// A thin slice's period along z.
    period_z: Option<f64>,
    /// The shoe moves across the die.
    moving: bool,
    suction: bool,
    /// Suction: the punch's speed down and when it starts.
    punch: Option<(f64, f64)>,
    shoe_height: f64,
    layout: Layout,
}

/// Dimension, slab, shoe height and clearance, the die-and-shoe layout and
/// the punch.
fn frame(s: &Scenario) -> Frame {
    let three_d = s.dimension != ScenarioDimension::Two;
    let thickness = match s.dimension {
        ScenarioDimension::Two => 0.0,
        _ => s
            .thickness
            .expect("validated: thin-slice and 3d have a thickness"),
    };
    let suction = s.filling.mode == FillingMode::Suction;
    let shoe_height = match s.shoe.height {
        Some(h) => h,
        // Random insertion jams near 55 % (2-D) and 38 % (3-D) solid
        // fraction against settled beds of about 80 % and 58 %: the loose
        // bed needs about 2 and 2.5 times the settled height.
        None => (if three_d { 2.5 } else { 2.0 }) * s.shoe.bed_height.unwrap_or(s.shoe.width),
    };
    let moving = s.shoe.velocity > 0.0;
    let mut layout = Layout::new(s.die.width, s.die.depth, s.shoe.width, shoe_height, moving);
    layout.shoe_clearance = match s.shoe.clearance {
        Some(g) => g,
        None if moving => {
            let ds: Vec<f64> = s
                .powder
                .iter()
                .flat_map(|p| species_diameters(p, 1000))
                .collect();
            let d_max = ds.iter().copied().fold(0.0, f64::max);
            let d_min = ds.iter().copied().fold(f64::INFINITY, f64::min);
            (0.5 * d_max).min(0.9 * d_min)
        }
        None => 0.0,
    };
    let punch_velocity = s.filling.punch_velocity.filter(|_| suction);
    let punch = punch_velocity.map(|v| {
        (
            v,
            if moving {
                layout.shoe_cover_time(s.shoe.velocity)
            } else {
                0.0
            },
        )
    });
    Frame {
        three_d,
        thickness,
        period_z: (s.dimension == ScenarioDimension::ThinSlice).then_some(thickness),
        moving,
        suction,
        punch,
        shoe_height,
        layout,
    }
}

/// Particles of each species: as given, or enough to make a settled bed of
/// `shoe.bed_height` across the shoe.
fn particle_counts(s: &Scenario, f: &Frame, file: &Path) -> Result<Vec<usize>, CaseError> {
    let counts: Vec<usize> = if s.powder.iter().all(|p| p.count.is_some()) {
        s.powder.iter().map(|p| p.count.unwrap() as usize).collect()
    } else {
        let h = s
            .shoe
            .bed_height
            .expect("validated: a bed height where counts are missing");
        let fractions: Vec<f64> = if s.powder.iter().all(|p| p.mass_fraction.is_some()) {
            let vol: Vec<f64> = s
                .powder
                .iter()
                .map(|p| p.mass_fraction.unwrap() / p.density)
                .collect();
            let t: f64 = vol.iter().sum();
            vol.iter().map(|v| v / t).collect()
        } else {
            // Equal numbers: solid share proportional to mean particle size.
            let e = if f.three_d { 3 } else { 2 };
            let m: Vec<f64> = s.powder.iter().map(|p| mean_pow(p, e)).collect();
            let t: f64 = m.iter().sum();
            m.iter().map(|v| v / t).collect()
        };
        let solid = if f.three_d {
            SETTLED_FRACTION_3D * s.shoe.width * h * f.thickness
        } else {
            SETTLED_FRACTION_2D * s.shoe.width * h
        };
        s.powder
            .iter()
            .zip(&fractions)
            .map(|(p, fr)| {
                let per = if f.three_d {
                    PI / 6.0 * mean_pow(p, 3)
                } else {
                    PI / 4.0 * mean_pow(p, 2)
                };
                (solid * fr / per).round() as usize
            })
            .collect()
    };
    if counts.iter().sum::<usize>() == 0 {
        return Err(CaseError::invalid(
            file,
            "powder.count",
            None,
            "the bed would hold no particles",
        ));
    }
    Ok(counts)
}

/// One material per species (cohesion turned into a surface energy), then
/// the walls' material, last.
fn materials(s: &Scenario) -> Vec<Material> {
    let mut materials: Vec<Material> = vec![];
    for p in &s.powder {
        let d_small = species_diameters(p, 10_000)
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        let gamma = match (p.cohesion, p.surface_energy) {
            (Some(k), _) => {
                let r = 0.5 * d_small;
                let m = p.density * 4.0 / 3.0 * PI * r.powi(3);
                k * m * GRAVITY / (3.0 * PI * 0.5 * r)
            }
            (_, Some(gm)) => gm,
            _ => 0.0,
        };
        materials.push(Material {
            name: p.name.clone(),
            youngs_modulus: p.youngs_modulus,
            poisson_ratio: p.poisson_ratio,
            density: p.density,
            friction: p.friction,
            surface_energy: gamma,
        });
    }
    materials.push(Material {
        name: "wall".into(),
        youngs_modulus: s.walls.youngs_modulus,
        poisson_ratio: s.walls.poisson_ratio,
        density: s.walls.density,
        friction: s.walls.friction,
        surface_energy: 0.0,
    });
    materials
}

/// The loose bed in the shoe, at rest, with ids in generation order.
///
/// Planning a sweep builds every run's case, and the runs of a shoe-speed
/// or medium sweep share one bed: each distinct bed is generated once per
/// process (the generator is deterministic in these inputs).
fn generate_bed(
    s: &Scenario,
    f: &Frame,
    diameters: &[Vec<f64>],
    counts: &[usize],
    file: &Path,
) -> Result<Vec<ParticleSpec>, CaseError> {
    let full = Region {
        min: [f.layout.shoe_left, f.layout.die_top, 0.0],
        max: [f.layout.shoe_right, f.layout.shoe_top, f.thickness],
    };
    let bed_inputs = GenerationKey::new(
        diameters,
        s.seed,
        &full,
        f.three_d,
        f.period_z,
        s.mixture.layout,
        &s.powder.iter().map(|p| p.density).collect::<Vec<_>>(),
        counts,
        f.shoe_height,
    );
    let placed = match generated::lookup(&bed_inputs) {
        Some(placed) => placed,
        None => {
            let placed = pack(s, f, diameters, counts, &full)
                .map_err(|e| e.into_error(file, f.shoe_height))?;
            generated::store(bed_inputs, &placed);
            placed
        }
    };
    Ok(placed
        .iter()
        .enumerate()
        .map(|(id, q)| ParticleSpec {
            id: id as u64,
            position: DVec3::from_array(q.pos),
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
            radius: q.radius,
            material: q.species,
            species: q.species,
            band: 0,
        })
        .collect())
}

/// Why a bed does not fit its shoe.
enum PackError {
    /// Random insertion found no room for a particle.
    Full(RegionFull),
    /// The ordered lattice has too few sites: (placed, wanted).
    Lattice(usize, usize),
}

impl PackError {
    /// The error at `shoe.height`, which makes the room.
    fn into_error(self, file: &Path, shoe_height: f64) -> CaseError {
        let message = match self {
            PackError::Full(e) => e.to_string(),
            PackError::Lattice(placed, n) => format!(
                "the ordered lattice holds only {placed} of {n} particles; make the shoe taller"
            ),
        };
        CaseError::invalid(file, "shoe.height", Some(shoe_height), message)
    }
}

/// Place the species in the shoe as the mixture layout says: mixed at
/// random, side by side (bi-column), one above the other (bi-layer) or
/// alternating on a lattice (ordered).
fn pack(
    s: &Scenario,
    f: &Frame,
    diameters: &[Vec<f64>],
    counts: &[usize],
    full: &Region,
) -> Result<Vec<Placed>, PackError> {
    let rmax = diameters
        .iter()
        .flatten()
        .fold(0.0f64, |a, d| a.max(0.5 * d));
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let mut packer = Packer::new(rmax, f.three_d, f.period_z, full);
    let fill = |packer: &mut Packer, r: &Region, radii: &[f64], k: usize, rng: &mut ChaCha8Rng| {
        packer
            .random_fill(r, radii, k, &s.powder[k].name, rng)
            .map_err(PackError::Full)
    };
    match s.mixture.layout {
        MixtureLayout::Random => {
            for (k, ds) in diameters.iter().enumerate() {
                let mut radii: Vec<f64> = ds.iter().map(|d| 0.5 * d).collect();
                radii.shuffle(&mut rng);
                radii.sort_by(|a, b| b.partial_cmp(a).unwrap());
                fill(&mut packer, full, &radii, k, &mut rng)?;
            }
        }
        MixtureLayout::BiColumn => {
            let mid_x = 0.5 * (f.layout.shoe_left + f.layout.shoe_right);
            for (k, ds) in diameters.iter().enumerate() {
                let mut r = *full;
                if k == 0 {
                    r.max[0] = mid_x;
                } else {
                    r.min[0] = mid_x;
                }
                let radii: Vec<f64> = ds.iter().map(|d| 0.5 * d).collect();
                fill(&mut packer, &r, &radii, k, &mut rng)?;
            }
        }
        MixtureLayout::BiLayerHl | MixtureLayout::BiLayerLh => {
            let heavy = if s.powder[0].density >= s.powder[1].density {
                0
            } else {
                1
            };
            let top = if s.mixture.layout == MixtureLayout::BiLayerHl {
                heavy
            } else {
                1 - heavy
            };
            let bottom = 1 - top;
            let vol = |k: usize| {
                diameters[k]
                    .iter()
                    .map(|d| d.powi(if f.three_d { 3 } else { 2 }))
                    .sum::<f64>()
            };
            let split = f.layout.die_top + f.shoe_height * vol(bottom) / (vol(0) + vol(1));
            for k in [bottom, top] {
                let mut r = *full;
                if k == bottom {
                    r.max[1] = split;
                } else {
                    r.min[1] = split;
                }
                let radii: Vec<f64> = diameters[k].iter().map(|d| 0.5 * d).collect();
                fill(&mut packer, &r, &radii, k, &mut rng)?;
            }
        }
        MixtureLayout::Ordered => ordered_lattice(&mut packer, f, diameters, counts, rmax, full)?,
    }
    Ok(packer.placed)
}

/// The two species alternating on a lattice of the larger diameter.
fn ordered_lattice(
    packer: &mut Packer,
    f: &Frame,
    diameters: &[Vec<f64>],
    counts: &[usize],
    rmax: f64,
    full: &Region,
) -> Result<(), PackError> {
    let r = rmax;
    let pitch = 2.0 * r * 1.02;
    let n = counts[0] + counts[1];
    let sites = lattice(full, pitch, r, f.three_d, f.period_z.is_some(), n);
    let mut left = [counts[0], counts[1]];
    for (pos, parity) in sites {
        if packer.placed.len() == n {
            break;
        }
        let k = if left[parity] > 0 { parity } else { 1 - parity };
        if left[k] == 0 {
            break;
        }
        let kk = left[k] - 1;
        left[k] = kk;
        packer.add(pos, 0.5 * diameters[k][kk], k);
    }
    if packer.placed.len() < n {
        return Err(PackError::Lattice(packer.placed.len(), n));
    }
    Ok(())
}

/// The die-and-shoe frame as walls (segments in 2-D, rectangles across the
/// slab in 3-D, plus the slab's two faces in full 3-D), and the index of the
/// punch moving down, if there is one.
fn frame_walls(s: &Scenario, f: &Frame, wall_material: usize) -> (Vec<WallSpec>, Option<usize>) {
    let shutter = !f.moving && !f.suction;
    let frame = f.layout.walls(
        s.shoe.velocity,
        f.punch,
        shutter,
        s.mixture.layout == MixtureLayout::BiColumn,
    );
    let mut walls: Vec<WallSpec> = frame
        .iter()
        .map(|w| {
            let a = DVec3::new(w.a[0], w.a[1], 0.0);
            let b = DVec3::new(w.b[0], w.b[1], 0.0);
            let shape = if f.three_d {
                WallShape::Rectangle {
                    corner: a,
                    edge_a: b - a,
                    edge_b: DVec3::new(0.0, 0.0, f.thickness),
                }
            } else {
                WallShape::Segment { start: a, end: b }
            };
            WallSpec {
                shape,
                material: wall_material,
                velocity: DVec3::new(w.velocity[0], w.velocity[1], 0.0),
                start_time: w.start_time,
                stop_time: w.stop_time,
                remove_at: w.remove_at,
            }
        })
        .collect();
    if s.dimension == ScenarioDimension::Three {
        for (z, nz) in [(0.0, 1.0), (f.thickness, -1.0)] {
            walls.push(WallSpec {
                shape: WallShape::Plane {
                    point: DVec3::new(0.0, 0.0, z),
                    normal: DVec3::new(0.0, 0.0, nz),
                },
                material: wall_material,
                velocity: DVec3::ZERO,
                start_time: 0.0,
                stop_time: 1e30,
                remove_at: 1e30,
            });
        }
    }
    // The punch wall (moving down) for the gas's suction layer logic.
    let punch_wall = frame
        .iter()
        .position(|w| w.name == "punch" && w.velocity[1] < 0.0);
    (walls, punch_wall)
}

/// The gas grid: cells of about [`CELL_DIAMETERS`] mean diameters with
/// the die walls on cell faces, over the shoe (stationary) or the whole
/// run (moving), solid beside the die below its opening.
fn gas_grid(s: &Scenario, f: &Frame, mean_d: f64, punch_wall: Option<usize>) -> GasSpec {
    let layout = &f.layout;
    let (three_d, thickness) = (f.three_d, f.thickness);
    let want = s.air.cell_size.unwrap_or(CELL_DIAMETERS * mean_d);
    // The die walls lie on cell faces: a whole number of cells across
    // the die; in 3-D also (if possible) across the slice thickness,
    // so that a periodic grid has the particles' period.
    let b0 = layout.die_right - layout.die_left;
    let k0 = (b0 / want).round().max(1.0);
    let mut across = k0;
    if three_d {
        let misfit = |k: f64| {
            let c = b0 / k;
            let m = thickness / c;
            ((m - m.round()).abs(), (k - k0).abs())
        };
        for k in (k0 as i64 - 3).max(1)..=(k0 as i64 + 3) {
            let k = k as f64;
            if misfit(k).partial_cmp(&misfit(across)) == Some(std::cmp::Ordering::Less) {
                across = k;
            }
        }
    }
    let cell = b0 / across;
    // A stationary shoe's fixed walls bound the gas (the grid spans its
    // inside); a moving shoe's walls are not seen by the gas (the grid
    // spans the whole run).
    let (xl, xr) = if f.moving {
        (layout.cover_left + MARGIN, layout.cover_right - MARGIN)
    } else {
        (layout.shoe_left, layout.shoe_right)
    };
    let left = ((layout.die_left - xl) / cell).round().max(0.0);
    let right = ((xr - layout.die_right) / cell).round().max(0.0);
    let x0 = layout.die_left - left * cell;
    let x1 = layout.die_right + right * cell;
    let nx = (left + across + right) as usize;
    let ny = ((layout.shoe_top - layout.die_floor) / cell - 1e-9)
        .ceil()
        .max(1.0) as usize;
    let nz = if three_d {
        (thickness / cell).round().max(1.0) as usize
    } else {
        1
    };
    let zf = match s.dimension {
        ScenarioDimension::ThinSlice => GasBoundary::Periodic,
        _ => GasBoundary::Wall,
    };
    let zmax = if three_d { thickness } else { 1.0 };
    GasSpec {
        enabled: true,
        start_time: 0.0,
        origin: DVec3::new(x0, layout.die_floor, 0.0),
        cells: [nx, ny, nz],
        cell_size: cell,
        faces: [
            GasBoundary::Wall,
            GasBoundary::Wall,
            GasBoundary::Wall,
            GasBoundary::Outflow,
            zf,
            zf,
        ],
        viscosity: 1.8e-5,
        temperature: 293.0,
        pressure: 101325.0,
        molar_mass: 0.0288,
        // Solid beside the die, below its opening (when the grid
        // reaches beyond the die on that side).
        blocked: [(x0, layout.die_left), (layout.die_right, x1)]
            .into_iter()
            .filter(|(a, b)| b - a > 0.5 * cell)
            .map(|(a, b)| Aabb {
                min: DVec3::new(a, layout.die_floor, -zmax),
                max: DVec3::new(b, layout.die_top, 2.0 * zmax),
            })
            .collect(),
        coupling_interval: s.air.coupling_interval,
        punch_wall,
    }
}

/// When filling can be over: not before the shoe has passed the die and
/// the punch has stopped; then once the die mass has stopped growing.
fn early_stop(s: &Scenario, f: &Frame) -> StopSpec {
    let mut not_before: f64 = 0.0;
    if f.moving {
        not_before = not_before.max(f.layout.shoe_pass_time(s.shoe.velocity));
    }
    if let Some((v, start)) = f.punch {
        not_before = not_before.max(start + s.die.depth / v);
    }
    StopSpec {
        not_before,
        window: 10.0 * s.output.sample_interval,
        die_rest_speed: 1e-3,
    }
}
