//! Scenario → explicit case: materials, frame walls, generated particles,
//! die box, settling and stop rules, gas grid.

use super::generate::{Packer, Region, lattice};
use super::generated::{self, GenerationKey};
use super::layout::{Layout, MARGIN};
use super::schema::{FillingMode, MixtureLayout, Scenario, ScenarioDimension};
use crate::case::validate::fmt_f64;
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
/// Gas cells are this many mean diameters wide unless given (physics.md §2.3).
pub const CELL_DIAMETERS: f64 = 4.0;

struct Ctx<'a> {
    file: &'a Path,
}

impl Ctx<'_> {
    fn err(&self, field: &str, value: Option<f64>, message: impl Into<String>) -> CaseError {
        CaseError::Invalid {
            file: self.file.to_path_buf(),
            field: field.into(),
            value: value.map(fmt_f64),
            message: message.into(),
        }
    }
    fn non_negative(&self, field: &str, v: f64, unit: &str) -> Result<(), CaseError> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(self.err(
                field,
                Some(v),
                format!("must be a finite number >= 0 ({unit})"),
            ))
        }
    }
    fn positive(&self, field: &str, v: f64) -> Result<(), CaseError> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(self.err(field, Some(v), "must be a finite number > 0"))
        }
    }
}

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
    let c = Ctx { file };
    c.positive("die.width", s.die.width)?;
    c.positive("die.depth", s.die.depth)?;
    c.positive("shoe.width", s.shoe.width)?;
    c.positive("end_time", s.end_time)?;
    if !(s.time_step_fraction > 0.0 && s.time_step_fraction <= 1.0) {
        return Err(c.err(
            "time_step_fraction",
            Some(s.time_step_fraction),
            "must be in (0, 1]",
        ));
    }
    if s.shoe.width < s.die.width {
        return Err(c.err(
            "shoe.width",
            Some(s.shoe.width),
            "must be at least die.width (the shoe must cover the die)",
        ));
    }
    if !(s.shoe.velocity >= 0.0 && s.shoe.velocity.is_finite()) {
        return Err(c.err(
            "shoe.velocity",
            Some(s.shoe.velocity),
            "must be >= 0 m/s (0 = stationary shoe)",
        ));
    }
    if s.powder.is_empty() {
        return Err(c.err(
            "powder",
            None,
            "at least one [[powder]] species is required",
        ));
    }
    let three_d = s.dimension != ScenarioDimension::Two;
    let thickness = match (s.dimension, s.thickness) {
        (ScenarioDimension::Two, _) => 0.0,
        (_, Some(t)) => {
            c.positive("thickness", t)?;
            t
        }
        (_, None) => {
            return Err(c.err(
                "thickness",
                None,
                "required for thin-slice and 3d (slab thickness in m)",
            ));
        }
    };
    for (k, p) in s.powder.iter().enumerate() {
        let f = |name: &str| format!("powder[{k}].{name}");
        c.positive(&f("density"), p.density)?;
        c.positive(&f("youngs_modulus"), p.youngs_modulus)?;
        if !(0.0..0.5).contains(&p.poisson_ratio) {
            return Err(c.err(
                &f("poisson_ratio"),
                Some(p.poisson_ratio),
                "must satisfy 0 <= poisson_ratio < 0.5",
            ));
        }
        c.non_negative(&f("friction"), p.friction, "coefficient")?;
        match (&p.diameter, &p.distribution) {
            (Some(d), None) => c.positive(&f("diameter"), *d)?,
            (None, Some(dist)) => {
                c.positive(&f("distribution.min"), dist.min)?;
                if dist.max <= dist.min || dist.max.is_nan() {
                    return Err(c.err(
                        &f("distribution.max"),
                        Some(dist.max),
                        "must exceed distribution.min",
                    ));
                }
                if !(dist.mean >= dist.min && dist.mean <= dist.max) {
                    return Err(c.err(
                        &f("distribution.mean"),
                        Some(dist.mean),
                        "must lie between min and max",
                    ));
                }
                if let Some(sd) = dist.std_dev {
                    c.positive(&f("distribution.std_dev"), sd)?;
                }
                if dist.fractions == 0 {
                    return Err(c.err(&f("distribution.fractions"), Some(0.0), "must be >= 1"));
                }
            }
            _ => {
                return Err(c.err(
                    &f("diameter"),
                    None,
                    "give exactly one of diameter or [distribution]",
                ));
            }
        }
        if p.cohesion.is_some() && p.surface_energy.is_some() {
            return Err(c.err(
                &f("cohesion"),
                None,
                "give cohesion (k particle weights) or surface_energy, not both",
            ));
        }
        if let Some(k) = p.cohesion {
            c.non_negative(&f("cohesion"), k, "multiples of the particle weight")?;
        }
        if let Some(g) = p.surface_energy {
            c.non_negative(&f("surface_energy"), g, "J/m²")?;
        }
        if let Some(x) = p.mass_fraction
            && !(x > 0.0 && x <= 1.0)
        {
            return Err(c.err(&f("mass_fraction"), Some(x), "must be in (0, 1]"));
        }
    }
    let two_species = matches!(
        s.mixture.layout,
        MixtureLayout::Ordered
            | MixtureLayout::BiColumn
            | MixtureLayout::BiLayerHl
            | MixtureLayout::BiLayerLh
    );
    if two_species && s.powder.len() != 2 {
        return Err(c.err(
            "mixture.layout",
            None,
            "ordered, bi-column and bi-layer layouts need exactly two [[powder]] species",
        ));
    }
    let suction = s.filling.mode == FillingMode::Suction;
    let punch_v = match (suction, s.filling.punch_velocity) {
        (true, Some(v)) => {
            c.positive("filling.punch_velocity", v)?;
            Some(v)
        }
        (true, None) => {
            return Err(c.err(
                "filling.punch_velocity",
                None,
                "required in suction filling (m/s, downwards)",
            ));
        }
        (false, Some(_)) => {
            return Err(c.err(
                "filling.punch_velocity",
                None,
                "only used with filling.mode = \"suction\"",
            ));
        }
        (false, None) => None,
    };

    // Particle counts.
    let counts: Vec<usize> = if s.powder.iter().all(|p| p.count.is_some()) {
        s.powder.iter().map(|p| p.count.unwrap() as usize).collect()
    } else if let Some(h) = s.shoe.bed_height {
        c.positive("shoe.bed_height", h)?;
        let fractions: Vec<f64> = if s.powder.iter().all(|p| p.mass_fraction.is_some()) {
            let vol: Vec<f64> = s
                .powder
                .iter()
                .map(|p| p.mass_fraction.unwrap() / p.density)
                .collect();
            let t: f64 = vol.iter().sum();
            vol.iter().map(|v| v / t).collect()
        } else if s.powder.iter().any(|p| p.mass_fraction.is_some()) {
            return Err(c.err(
                "powder.mass_fraction",
                None,
                "give mass_fraction for every species or for none",
            ));
        } else {
            // Equal numbers: solid share proportional to mean particle size.
            let e = if three_d { 3 } else { 2 };
            let m: Vec<f64> = s.powder.iter().map(|p| mean_pow(p, e)).collect();
            let t: f64 = m.iter().sum();
            m.iter().map(|v| v / t).collect()
        };
        let solid = if three_d {
            SETTLED_FRACTION_3D * s.shoe.width * h * thickness
        } else {
            SETTLED_FRACTION_2D * s.shoe.width * h
        };
        s.powder
            .iter()
            .zip(&fractions)
            .map(|(p, f)| {
                let per = if three_d {
                    PI / 6.0 * mean_pow(p, 3)
                } else {
                    PI / 4.0 * mean_pow(p, 2)
                };
                (solid * f / per).round() as usize
            })
            .collect()
    } else {
        return Err(c.err(
            "shoe.bed_height",
            None,
            "give shoe.bed_height, or a count for every [[powder]] species",
        ));
    };
    if counts.iter().sum::<usize>() == 0 {
        return Err(c.err("powder.count", None, "the bed would hold no particles"));
    }
    let shoe_height = match s.shoe.height {
        Some(h) => {
            c.positive("shoe.height", h)?;
            h
        }
        // Random insertion jams near 55 % (2-D) and 38 % (3-D) solid
        // fraction against settled beds of about 80 % and 58 %: the loose
        // bed needs about 2 and 2.5 times the settled height.
        None => (if three_d { 2.5 } else { 2.0 }) * s.shoe.bed_height.unwrap_or(s.shoe.width),
    };
    let moving = s.shoe.velocity > 0.0;
    let mut layout = Layout::new(s.die.width, s.die.depth, s.shoe.width, shoe_height, moving);
    layout.shoe_clearance = match s.shoe.clearance {
        Some(g) => {
            if !(g.is_finite() && g >= 0.0 && g < s.die.depth) {
                return Err(c.err(
                    "shoe.clearance",
                    Some(g),
                    "must be >= 0 m and less than die.depth",
                ));
            }
            g
        }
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

    // Materials: one per species, then the walls.
    let g = 9.81;
    let mut materials: Vec<Material> = vec![];
    for p in &s.powder {
        let d_small = species_diameters(p, 10_000)
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        let gamma = match (p.cohesion, p.surface_energy) {
            (Some(k), _) => {
                let r = 0.5 * d_small;
                let m = p.density * 4.0 / 3.0 * PI * r.powi(3);
                k * m * g / (3.0 * PI * 0.5 * r)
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
    let wall_mat = materials.len();
    materials.push(Material {
        name: "wall".into(),
        youngs_modulus: s.walls.youngs_modulus,
        poisson_ratio: s.walls.poisson_ratio,
        density: s.walls.density,
        friction: s.walls.friction,
        surface_energy: 0.0,
    });
    if s.powder.iter().any(|p| p.name == "wall") {
        return Err(c.err(
            "powder.name",
            None,
            "'wall' is reserved for the wall material",
        ));
    }

    // Generation.
    let diameters: Vec<Vec<f64>> = s
        .powder
        .iter()
        .zip(&counts)
        .map(|(p, n)| species_diameters(p, *n))
        .collect();
    let rmax = diameters
        .iter()
        .flatten()
        .fold(0.0f64, |a, d| a.max(0.5 * d));
    let period_z = (s.dimension == ScenarioDimension::ThinSlice).then_some(thickness);
    let full = Region {
        min: [layout.shoe_left, layout.die_top, 0.0],
        max: [layout.shoe_right, layout.shoe_top, thickness],
    };
    let mid_x = 0.5 * (layout.shoe_left + layout.shoe_right);
    let fill_err =
        |e: super::generate::RegionFull| c.err("shoe.height", Some(shoe_height), e.to_string());
    // Planning a sweep builds every run's case, and the runs of a shoe-speed
    // or medium sweep share one bed: generate each distinct bed once per
    // process (the generator is deterministic in these inputs).
    let bed_inputs = GenerationKey::new(
        &diameters,
        s.seed,
        &full,
        three_d,
        period_z,
        s.mixture.layout,
        &s.powder.iter().map(|p| p.density).collect::<Vec<_>>(),
        &counts,
        shoe_height,
    );
    let generate = || -> Result<Vec<super::generate::Placed>, CaseError> {
        let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
        let mut packer = Packer::new(rmax, three_d, period_z, &full);
        match s.mixture.layout {
            MixtureLayout::Random => {
                for (k, ds) in diameters.iter().enumerate() {
                    let mut radii: Vec<f64> = ds.iter().map(|d| 0.5 * d).collect();
                    radii.shuffle(&mut rng);
                    radii.sort_by(|a, b| b.partial_cmp(a).unwrap());
                    packer
                        .random_fill(&full, &radii, k, &s.powder[k].name, &mut rng)
                        .map_err(fill_err)?;
                }
            }
            MixtureLayout::BiColumn => {
                for (k, ds) in diameters.iter().enumerate() {
                    let mut r = full;
                    if k == 0 {
                        r.max[0] = mid_x;
                    } else {
                        r.min[0] = mid_x;
                    }
                    let radii: Vec<f64> = ds.iter().map(|d| 0.5 * d).collect();
                    packer
                        .random_fill(&r, &radii, k, &s.powder[k].name, &mut rng)
                        .map_err(fill_err)?;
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
                        .map(|d| d.powi(if three_d { 3 } else { 2 }))
                        .sum::<f64>()
                };
                let split = layout.die_top + shoe_height * vol(bottom) / (vol(0) + vol(1));
                for k in [bottom, top] {
                    let mut r = full;
                    if k == bottom {
                        r.max[1] = split;
                    } else {
                        r.min[1] = split;
                    }
                    let radii: Vec<f64> = diameters[k].iter().map(|d| 0.5 * d).collect();
                    packer
                        .random_fill(&r, &radii, k, &s.powder[k].name, &mut rng)
                        .map_err(fill_err)?;
                }
            }
            MixtureLayout::Ordered => {
                let r = rmax;
                let pitch = 2.0 * r * 1.02;
                let n = counts[0] + counts[1];
                let sites = lattice(&full, pitch, r, three_d, period_z.is_some(), n);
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
                    return Err(c.err(
                        "shoe.height",
                        Some(shoe_height),
                        format!(
                            "the ordered lattice holds only {} of {n} particles; make the shoe taller",
                            packer.placed.len()
                        ),
                    ));
                }
            }
        }
        Ok(packer.placed)
    };
    let placed = match generated::lookup(&bed_inputs) {
        Some(placed) => placed,
        None => {
            let placed = generate()?;
            generated::store(bed_inputs, &placed);
            placed
        }
    };

    let particles: Vec<ParticleSpec> = placed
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
        .collect();

    // Walls.
    let shutter = !moving && !suction;
    let punch = punch_v.map(|v| {
        (
            v,
            if moving {
                layout.shoe_cover_time(s.shoe.velocity)
            } else {
                0.0
            },
        )
    });
    let frame = layout.walls(
        s.shoe.velocity,
        punch,
        shutter,
        s.mixture.layout == MixtureLayout::BiColumn,
    );
    let mut walls: Vec<WallSpec> = frame
        .iter()
        .map(|w| {
            let a = DVec3::new(w.a[0], w.a[1], 0.0);
            let b = DVec3::new(w.b[0], w.b[1], 0.0);
            let shape = if three_d {
                WallShape::Rectangle {
                    corner: a,
                    edge_a: b - a,
                    edge_b: DVec3::new(0.0, 0.0, thickness),
                }
            } else {
                WallShape::Segment { start: a, end: b }
            };
            WallSpec {
                shape,
                material: wall_mat,
                velocity: DVec3::new(w.velocity[0], w.velocity[1], 0.0),
                start_time: w.start_time,
                stop_time: w.stop_time,
                remove_at: w.remove_at,
            }
        })
        .collect();
    if s.dimension == ScenarioDimension::Three {
        for (z, nz) in [(0.0, 1.0), (thickness, -1.0)] {
            walls.push(WallSpec {
                shape: WallShape::Plane {
                    point: DVec3::new(0.0, 0.0, z),
                    normal: DVec3::new(0.0, 0.0, nz),
                },
                material: wall_mat,
                velocity: DVec3::ZERO,
                start_time: 0.0,
                stop_time: 1e30,
                remove_at: 1e30,
            });
        }
    }

    // When filling can be over: shoe past the die, punch stopped.
    let mut not_before: f64 = 0.0;
    if moving {
        not_before = not_before.max(layout.shoe_pass_time(s.shoe.velocity));
    }
    if let Some((v, start)) = punch {
        not_before = not_before.max(start + s.die.depth / v);
    }
    let sample = s.output.sample_interval;
    c.positive("output.sample_interval", sample)?;
    let mean_d = {
        let all: Vec<f64> = diameters.iter().flatten().cloned().collect();
        all.iter().sum::<f64>() / all.len() as f64
    };
    // The punch wall (moving down) for the gas's suction layer logic.
    let punch_wall = frame
        .iter()
        .position(|w| w.name == "punch" && w.velocity[1] < 0.0);
    let gas = s.air.enabled.then(|| {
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
        let (xl, xr) = if moving {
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
    });
    if let Some(cell) = s.air.cell_size {
        c.positive("air.cell_size", cell)?;
    }
    if s.air.coupling_interval == Some(0) {
        return Err(c.err(
            "air.coupling_interval",
            Some(0.0),
            "must be a whole number of DEM steps >= 1 (leave it out for the automatic choice)",
        ));
    }

    Ok(Case {
        dimension: if three_d {
            Dimension::Three
        } else {
            Dimension::Two
        },
        gravity: DVec3::new(0.0, -g, 0.0),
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
        periodic: period_z.map(|t| Periodic {
            axis: 2,
            min: 0.0,
            max: t,
        }),
        gas,
        die: Some(Aabb {
            min: DVec3::new(layout.die_left, layout.die_floor, -1.0),
            max: DVec3::new(layout.die_right, layout.die_top, 1.0 + thickness),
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
        stop: Some(StopSpec {
            not_before,
            window: 10.0 * sample,
            die_rest_speed: 1e-3,
        }),
    })
}
