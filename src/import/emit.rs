//! The decks' set-up and timing as a typed [`Case`] with [`CaseNotes`]: a
//! comment at every value that says which deck line it came from and how
//! it was converted. The case is written by the one resolved-case writer
//! (`Case::to_toml_with_notes`).
//!
//! The steps, in the order their errors are found: the model (2-D, with
//! particles), [`materials`], [`time_step`], [`particles`], [`walls`]
//! (with the settling copies), the top of the file ([`top`]), the gas
//! table ([`super::gas`]), [`output`] and [`settle`].

use super::ImportError;
use super::convert::{DeckWall, Generation, Set, Src, State, Timing, check_cycles, material_name};
use super::deck::{Deck, Property, line_error};
use super::flowdata::{FlowData, Key};
use super::gas::{self, PunchWall};
use crate::case::raw::{
    default_damping_particle_particle, default_damping_particle_wall, default_rest_speed,
    default_sample_interval, default_time_step_fraction, default_trace_interval,
};
use crate::case::validate::fmt_f64;
use crate::case::{
    Case, CaseNotes, Damping, Dimension, Material, OutputSpec, ParticleSpec, SettleSpec, WallShape,
    WallSpec,
};
use crate::dem::timestep::rayleigh_step;
use crate::scenario::generate::{Packer, Region};
use glam::DVec3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// What the conversion works from: the decks, the gas table, the state
/// the decks set up and when they run.
pub(super) struct Decks<'a> {
    pub(super) st: &'a State,
    pub(super) particles: &'a Deck,
    pub(super) filling: Option<&'a Deck>,
    pub(super) gas: Option<&'a FlowData>,
    /// Cycles of the settling stage (0: no settling stage).
    pub(super) settle_cycles: u64,
    pub(super) p_timing: &'a Timing,
    /// The timing of the deck that is the run, and that deck.
    pub(super) run: &'a Timing,
    pub(super) run_deck: &'a Deck,
    /// Where the filling deck restarts, if there is one.
    pub(super) restart_at: Option<String>,
}

/// The time step the run will use.
struct TimeStep {
    frac: f64,
    frac_note: String,
    rayleigh: f64,
    dt: f64,
    /// Radius of each generated type.
    radii: BTreeMap<u32, f64>,
}

impl TimeStep {
    fn secs(&self, cycles: u64) -> f64 {
        cycles as f64 * self.dt
    }
}

/// The case of the decks, with a note at every value.
pub(super) fn case(d: &Decks) -> Result<(Case, CaseNotes), ImportError> {
    let st = d.st;
    let first = &d.particles.commands[0];
    let extents = st.extents.as_ref().expect("checked: start first");
    if st.two_d.is_none() {
        return Err(d.particles.error(
            first,
            "3-D decks (without `2-D`) are not imported: only the 2-D model's walls (segments \
             in the slab mid-plane) have a known meaning",
        ));
    }
    let z_mid = 0.5 * extents.value[2];
    if st.generations.is_empty() {
        return Err(d
            .particles
            .error(first, "the deck generates no particles (`rgenerate`)"));
    }
    let mut notes = CaseNotes::default();
    let (materials, kinds) = materials(d, &mut notes)?;
    let ts = time_step(d)?;
    let (particles, species) = particles(d, &ts, z_mid, &kinds, &mut notes)?;
    // The table's suction settings act on the gas: in vacuum they are unused.
    let punch = match d.gas {
        Some(g) if d.run.gas.is_some() => gas::punch_wall(g, &st.walls)?,
        _ => None,
    };
    let die_floor = match d.gas {
        Some(g) => Some(gas::grid(g)?.die_floor),
        None => None,
    };
    let (walls, absent) = walls(d, z_mid, &kinds, punch.as_ref(), die_floor, &mut notes)?;
    let (gravity, damping) = top(d, &ts, z_mid, &mut notes)?;
    let secs = |cycles: u64| ts.secs(cycles);
    let (gas, die) = gas::gas_and_die(d.gas, d.run, d.run_deck, punch.as_ref(), &secs, &mut notes)?;
    let end_time = ts.secs(d.run.cycles);
    let output = output(d, &ts, end_time, &mut notes);
    let settle = (d.settle_cycles > 0).then(|| settle(d, &ts, absent, &mut notes));
    let case = Case {
        dimension: Dimension::Two,
        gravity,
        time_step_fraction: ts.frac,
        end_time,
        seed: 1,
        damping,
        materials,
        walls,
        particles,
        periodic: None,
        gas,
        die,
        output,
        species,
        settle,
        stop: None,
    };
    Ok((case, notes))
}

/// A type's property, or an error (made by `user`) naming what is missing.
fn prop(
    st: &State,
    kind: u32,
    p: Property,
    user: &dyn Fn(String) -> ImportError,
) -> Result<Set<f64>, ImportError> {
    st.types
        .get(&kind)
        .and_then(|t| t.get(p))
        .cloned()
        .ok_or_else(|| {
            user(format!(
                "type {kind} has no {} (`{} VALUE {kind}`)",
                match p {
                    Property::Diameter => "diameter",
                    Property::Youngs => "Young's modulus",
                    Property::Poisson => "Poisson's ratio",
                    Property::Density => "density",
                    Property::Friction => "friction",
                    Property::Yield => "yield stress",
                },
                p.keyword()
            ))
        })
}

/// An error at a generation's `rgenerate` line.
fn gen_err(d: &Decks, g: &Generation, m: String) -> ImportError {
    line_error(&d.particles.file, g.line, &g.text, m)
}

/// One material per type the decks use (generated or in a wall), in type
/// order, checked where they are used; returns them with their types.
fn materials(d: &Decks, notes: &mut CaseNotes) -> Result<(Vec<Material>, Vec<u32>), ImportError> {
    let st = d.st;
    let mut used: Vec<(u32, String)> = vec![];
    for g in &st.generations {
        if !used.iter().any(|(k, _)| *k == g.kind) {
            used.push((g.kind, g.at.clone()));
        }
    }
    for w in &st.walls {
        for m in std::iter::once(w.mat).chain(w.settling_copy().map(|s| s.1)) {
            if !used.iter().any(|(k, _)| *k == m) {
                used.push((m, w.defined.clone()));
            }
        }
    }
    used.sort_by_key(|(k, _)| *k);
    let mut materials = vec![];
    for (i, (kind, used_at)) in used.iter().enumerate() {
        let user = |m: String| {
            let g = st.generations.iter().find(|g| g.kind == *kind);
            match g {
                Some(g) => gen_err(d, g, m),
                None => ImportError::File {
                    file: d.particles.file.clone(),
                    message: format!("{m}; used at {used_at}"),
                },
            }
        };
        let e = prop(st, *kind, Property::Youngs, &user)?;
        let nu = prop(st, *kind, Property::Poisson, &user)?;
        let rho = prop(st, *kind, Property::Density, &user)?;
        let mu = prop(st, *kind, Property::Friction, &user)?;
        let yield_stress = st.types.get(kind).and_then(|t| t.get(Property::Yield));
        if let Some(y) = yield_stress
            && y.value < e.value
        {
            return Err(y.src.error(format!(
                "yield stress {} Pa below Young's modulus {} Pa: plastic contacts are not \
                     modelled; a purely elastic deck gives a huge value (as 1.9306e30)",
                fmt_f64(y.value),
                fmt_f64(e.value)
            )));
        }
        let path = |key: &str| format!("materials[{i}].{key}");
        notes.table(
            format!("materials[{i}]"),
            &format!(
                "type {kind}{}",
                match yield_stress {
                    Some(y) => format!(
                        "; `yie {} {kind}` ({}): elastic (no contact pressure reaches it)",
                        fmt_f64(y.value),
                        y.at
                    ),
                    None => String::new(),
                }
            ),
        );
        notes.value(path("youngs_modulus"), format!("ymd ({})", e.at));
        notes.value(path("poisson_ratio"), format!("prat ({})", nu.at));
        notes.value(path("density"), format!("dens ({})", rho.at));
        notes.value(
            path("friction"),
            format!("fric ({}); a pair takes the smaller value", mu.at),
        );
        notes.value(path("surface_energy"), "the decks have no adhesion");
        materials.push(Material {
            name: material_name(*kind),
            youngs_modulus: e.value,
            poisson_ratio: nu.value,
            density: rho.value,
            friction: mu.value,
            surface_energy: 0.0,
        });
    }
    Ok((materials, used.into_iter().map(|(k, _)| k).collect()))
}

/// The run's time step: `frac` × the smallest Rayleigh step of the
/// generated types.
fn time_step(d: &Decks) -> Result<TimeStep, ImportError> {
    let st = d.st;
    let mut rayleigh = f64::INFINITY;
    let mut radii: BTreeMap<u32, f64> = BTreeMap::new();
    for g in &st.generations {
        let user = |m: String| gen_err(d, g, m);
        let dia = prop(st, g.kind, Property::Diameter, &user)?;
        if dia.value.is_nan() || dia.value <= 0.0 {
            return Err(gen_err(
                d,
                g,
                format!("type {} has diameter {} (must be > 0)", g.kind, dia.value),
            ));
        }
        let r = 0.5 * dia.value;
        radii.insert(g.kind, r);
        let e = prop(st, g.kind, Property::Youngs, &user)?.value;
        let nu = prop(st, g.kind, Property::Poisson, &user)?.value;
        let rho = prop(st, g.kind, Property::Density, &user)?.value;
        rayleigh = rayleigh.min(rayleigh_step(r, rho, e, nu));
    }
    let (frac, frac_note) = match &st.frac {
        Some(f) => (f.value, format!("frac ({})", f.at)),
        None => (
            default_time_step_fraction(),
            "not in the deck (`frac`): diefill's default".to_string(),
        ),
    };
    if !(frac > 0.0 && frac <= 1.0 && rayleigh.is_finite() && rayleigh > 0.0) {
        return Err(ImportError::File {
            file: d.particles.file.clone(),
            message: format!(
                "time step fraction {frac} must be in (0, 1] and the particle properties must \
                 give a positive Rayleigh step"
            ),
        });
    }
    Ok(TimeStep {
        frac,
        frac_note,
        rayleigh,
        dt: frac * rayleigh,
        radii,
    })
}

/// Every `rgenerate` in deck order, at random without overlap in its
/// region of the slab mid-plane; returns the particles and the species
/// (one per generated type, in order of first generation).
fn particles(
    d: &Decks,
    ts: &TimeStep,
    z_mid: f64,
    kinds: &[u32],
    notes: &mut CaseNotes,
) -> Result<(Vec<ParticleSpec>, Vec<String>), ImportError> {
    let st = d.st;
    let rmax = ts.radii.values().cloned().fold(0.0, f64::max);
    let bounds = st.generations.iter().fold(
        Region {
            min: [f64::INFINITY, f64::INFINITY, 0.0],
            max: [f64::NEG_INFINITY, f64::NEG_INFINITY, 0.0],
        },
        |b, g| Region {
            min: [b.min[0].min(g.min[0]), b.min[1].min(g.min[1]), 0.0],
            max: [b.max[0].max(g.max[0]), b.max[1].max(g.max[1]), 0.0],
        },
    );
    let mut packer = Packer::new(rmax, false, None, &bounds);
    let mut type_index: Vec<u32> = vec![];
    for g in &st.generations {
        let r = ts.radii[&g.kind];
        let idx = match type_index.iter().position(|k| *k == g.kind) {
            Some(i) => i,
            None => {
                type_index.push(g.kind);
                type_index.len() - 1
            }
        };
        let region = Region {
            min: [g.min[0], g.min[1], 0.0],
            max: [g.max[0], g.max[1], 0.0],
        };
        if !(g.min[2] <= z_mid && z_mid <= g.max[2]) {
            return Err(gen_err(
                d,
                g,
                format!(
                    "region {} ({}) does not contain the slab mid-plane z = {} of the 2-D model",
                    g.region,
                    g.region_at,
                    fmt_f64(z_mid)
                ),
            ));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(g.seed);
        let radius_list = vec![r; g.count];
        packer
            .random_fill(&region, &radius_list, idx, &material_name(g.kind), &mut rng)
            .map_err(|e| gen_err(d, g, e.to_string()))?;
        notes.table(
            "particles[0]",
            &format!(
                "{} particles of type {} (radius = dia / 2 = {} m) at random without overlap in \
                 region {} ({}), seed {} (`{}`, {})",
                g.count,
                g.kind,
                fmt_f64(r),
                g.region,
                g.region_at,
                g.seed,
                g.text,
                g.at
            ),
        );
    }
    // Species in order of first appearance among the particles, each
    // named after its type's material (as a case file without `species`).
    let mut species: Vec<u32> = vec![];
    let particles = packer
        .placed
        .iter()
        .enumerate()
        .map(|(id, q)| {
            let kind = type_index[q.species];
            let s = match species.iter().position(|k| *k == kind) {
                Some(s) => s,
                None => {
                    species.push(kind);
                    species.len() - 1
                }
            };
            ParticleSpec {
                id: id as u64,
                position: DVec3::new(q.pos[0], q.pos[1], 0.0),
                velocity: DVec3::ZERO,
                angular_velocity: DVec3::ZERO,
                radius: q.radius,
                material: kinds.iter().position(|k| *k == kind).expect("a used type"),
                species: s,
                band: 0,
            }
        })
        .collect();
    Ok((particles, species.into_iter().map(material_name).collect()))
}

/// A wall of the 2-D model lies in the slab mid-plane and moves in it.
fn wall_check(
    d: &Decks,
    z_mid: f64,
    src: &Src,
    fp: [[f64; 3]; 2],
    vel: [f64; 3],
) -> Result<(), ImportError> {
    let extents = d.st.extents.as_ref().expect("checked: start first");
    for p in fp {
        if (p[2] - z_mid).abs() > 1e-9 * extents.value[2].max(1e-3) {
            return Err(src.error(format!(
                "in 2-D a wall lies in the slab mid-plane z = Z/2 = {} m (`start`, {}); \
                 this one has z = {}",
                fmt_f64(z_mid),
                extents.at,
                fmt_f64(p[2])
            )));
        }
    }
    if vel[2] != 0.0 {
        return Err(src.error("in 2-D a wall cannot move in z"));
    }
    Ok(())
}

/// Deck wall N as `[[walls]]` entry N − 1 in its filling form, then the
/// settling copies of the walls the filling deck reshapes; returns them
/// and the walls absent while settling.
fn walls(
    d: &Decks,
    z_mid: f64,
    kinds: &[u32],
    punch: Option<&PunchWall>,
    die_floor: Option<f64>,
    notes: &mut CaseNotes,
) -> Result<(Vec<WallSpec>, Vec<usize>), ImportError> {
    let settling = d.settle_cycles > 0;
    let material = |kind: u32| kinds.iter().position(|k| *k == kind).expect("a used type");
    let segment = |fp: [[f64; 3]; 2]| WallShape::Segment {
        start: DVec3::new(fp[0][0], fp[0][1], 0.0),
        end: DVec3::new(fp[1][0], fp[1][1], 0.0),
    };
    let mut out = vec![];
    let mut absent = vec![];
    for (k, w) in d.st.walls.iter().enumerate() {
        wall_check(d, z_mid, &w.src, w.fp, w.vel)?;
        if settling && !w.filling_only && w.settling_velocity() != [0.0; 3] {
            return Err(w.settle_src.as_ref().unwrap_or(&w.src).error(format!(
                "wall {} would move while settling, and diefill holds the walls still then; \
                 give it vel(0 0 0) and start it with `awall` after `restart`",
                k + 1
            )));
        }
        let mut note = format!("wall {}: {}", k + 1, w.defined);
        if let Some(a) = &w.altered {
            let _ = write!(note, "\naltered by {a} when filling starts (t = 0)");
        }
        if w.filling_only && settling {
            note.push_str("\ndefined after `restart`: absent while settling");
        }
        if settling && (w.settling_copy().is_some() || w.filling_only) {
            absent.push(k);
        }
        notes.table(format!("walls[{k}]"), &note);
        let path = |key: &str| format!("walls[{k}].{key}");
        notes.value(path("start"), "fp x1 y1 (z = 0 in 2-D)");
        notes.value(path("end"), "fp x2 y2");
        notes.value(path("material"), "mat");
        notes.value(path("velocity"), "vel");
        let stop = match (punch, die_floor) {
            (Some(p), Some(floor)) if p.index == k => punch_stop(d, k, w, floor, notes)?,
            _ => 1e30,
        };
        out.push(WallSpec {
            shape: segment(w.fp),
            material: material(w.mat),
            velocity: DVec3::from_array(w.vel),
            start_time: 0.0,
            stop_time: stop,
            remove_at: 1e30,
        });
    }
    for (k, w) in d.st.walls.iter().enumerate() {
        let Some((fp, mat)) = w.settling_copy() else {
            continue;
        };
        if !settling {
            continue;
        }
        wall_check(
            d,
            z_mid,
            w.settle_src.as_ref().unwrap_or(&w.src),
            fp,
            [0.0; 3],
        )?;
        let n = out.len();
        notes.table(
            format!("walls[{n}]"),
            &format!(
                "wall {} as it stood while settling ({}); it gives way to its filling form \
                 ([[walls]] entry {} above, counted from 0) at t = 0",
                k + 1,
                w.defined,
                k
            ),
        );
        notes.value(
            format!("walls[{n}].remove_at"),
            "removed when filling starts",
        );
        out.push(WallSpec {
            shape: segment(fp),
            material: material(mat),
            velocity: DVec3::ZERO,
            start_time: 0.0,
            stop_time: 1e30,
            remove_at: 0.0,
        });
    }
    Ok((out, absent))
}

/// When the punch, deck wall `k + 1`, stops: at the bottom of the die
/// cells of the gas table.
fn punch_stop(
    d: &Decks,
    k: usize,
    w: &DeckWall,
    floor: f64,
    notes: &mut CaseNotes,
) -> Result<f64, ImportError> {
    let g = d.gas.expect("a die floor comes from the gas table");
    let y = w.fp[0][1];
    let v = -w.vel[1];
    if !(y > floor && v > 0.0) {
        return Err(g.error(
            Key::PunchWall,
            format!(
                "wall {} must start above the bottom of the die cells (y = {}) and \
                 move down to be the punch",
                k + 1,
                fmt_f64(floor)
            ),
        ));
    }
    notes.value(
        format!("walls[{k}].stop_time"),
        format!(
            "the punch stops at the bottom of the die cells, y = {} m (Z cell {} of the \
             gas table): (y - {}) / {}",
            fmt_f64(floor),
            g.whole(Key::DieZFrom, 1)?,
            fmt_f64(floor),
            fmt_f64(v)
        ),
    );
    Ok((y - floor) / v)
}

/// The file's header and top-level values: where the decks are, the time
/// step, gravity, damping.
fn top(
    d: &Decks,
    ts: &TimeStep,
    z_mid: f64,
    notes: &mut CaseNotes,
) -> Result<(DVec3, Damping), ImportError> {
    let st = d.st;
    let extents = st.extents.as_ref().expect("checked: start first");
    let mut header = vec![
        "diefill case imported by `diefill import` from the original program's decks:".into(),
        format!("  particles deck: {}", d.particles.file.display()),
    ];
    if let Some(f) = d.filling {
        header.push(format!("  filling deck:   {}", f.file.display()));
    }
    if let Some(g) = d.gas {
        header.push(format!("  gas table:      {}", g.file.display()));
    }
    let explain = format!(
        "Deck cycles become seconds with the run's time step\n  Δt = frac × Rayleigh step of \
         the smallest particle = {} × {} s = {} s.\nLengths are metres in both; the decks put \
         the 2-D model in the slab mid-plane\nz = Z/2 = {} m (`start`, {}), the case at z = 0. \
         `start` X Y and the array\nlimits n1–n3 have no counterpart (diefill's arrays grow).",
        fmt_f64(ts.frac),
        fmt_f64(ts.rayleigh),
        fmt_f64(ts.dt),
        fmt_f64(z_mid),
        extents.at
    );
    header.extend(explain.lines().map(str::to_string));
    if let Some(r) = &d.restart_at {
        let stages = format!(
            "Stages: settling = the particles deck's cycles up to its `save`; filling = the\nfilling \
             deck's cycles after `restart` ({r}), from t = 0."
        );
        header.extend(stages.lines().map(str::to_string));
    }
    notes.header = header;
    notes.value(
        "dimension",
        format!("2-D ({})", st.two_d.as_ref().expect("checked: 2-D")),
    );
    let Some(grav) = &st.grav else {
        let first = &d.particles.commands[0];
        return Err(d
            .particles
            .error(first, "the deck sets no gravity (`grav gx gy gz`)"));
    };
    if grav.value[2] != 0.0 {
        return Err(grav.src.error("gz must be 0 in 2-D"));
    }
    notes.value("gravity", format!("grav ({})", grav.at));
    notes.value("time_step_fraction", ts.frac_note.clone());
    notes.value(
        "end_time",
        format!(
            "{} cycles × Δt (`cyc`: {})",
            d.run.cycles,
            d.run.cyc_at.join(", ")
        ),
    );
    notes.value(
        "seed",
        "unused: the particles are listed; each rgenerate's last option seeded its generation",
    );
    let mut beta = |key: &str, set: &Option<Set<f64>>, flag: u8, default: f64| match set {
        Some(s) => {
            notes.value(
                format!("damping.{key}"),
                format!("damp with flag {flag} ({})", s.at),
            );
            s.value
        }
        None => {
            notes.value(
                format!("damping.{key}"),
                format!("not in the deck (`damp β 0.5 1 0 {flag}`): diefill's default"),
            );
            default
        }
    };
    let damping = Damping {
        particle_particle: beta(
            "particle_particle",
            &st.damp_pp,
            1,
            default_damping_particle_particle(),
        ),
        particle_wall: beta(
            "particle_wall",
            &st.damp_pw,
            0,
            default_damping_particle_wall(),
        ),
    };
    Ok((DVec3::from_array(grav.value), damping))
}

/// Snapshots as `anim` asks, checkpoints as often as the run `save`s.
fn output(d: &Decks, ts: &TimeStep, end_time: f64, notes: &mut CaseNotes) -> OutputSpec {
    let snapshot_interval = match &d.st.anim {
        Some(Set {
            value: Some(n),
            at: a,
            ..
        }) => {
            notes.value("output.snapshot_interval", format!("{n} cycles × Δt ({a})"));
            ts.secs(*n)
        }
        Some(Set {
            value: None, at: a, ..
        }) => {
            notes.value("output.snapshot_interval", format!("({a})"));
            0.0
        }
        None => {
            notes.value("output.snapshot_interval", "no `anim`: no snapshots");
            0.0
        }
    };
    let mut gaps: Vec<u64> = vec![];
    let mut last = 0;
    for s in &d.run.saves {
        if s.1 > last {
            gaps.push(s.1 - last);
            last = s.1;
        }
    }
    let checkpoint_interval = match gaps.iter().min() {
        Some(&g) => {
            let places: Vec<&str> = d.run.saves.iter().map(|s| s.3.as_str()).collect();
            notes.value(
                "output.checkpoint_interval",
                format!("`save` every {g} cycles ({})", places.join(", ")),
            );
            ts.secs(g)
        }
        None => end_time / 10.0,
    };
    for n in &d.st.notes {
        notes.table("output", n);
    }
    OutputSpec {
        trace: vec![],
        trace_interval: default_trace_interval(),
        sample_interval: default_sample_interval(),
        checkpoint_interval,
        snapshot_interval,
        vtk: false,
    }
}

/// The settling stage: the particles deck's cycles before the restarted
/// `save` are its cap, with a rest check that falls on the last cycle.
fn settle(d: &Decks, ts: &TimeStep, absent: Vec<usize>, notes: &mut CaseNotes) -> SettleSpec {
    let cycles = d.settle_cycles;
    let check = check_cycles(cycles);
    let save = d
        .p_timing
        .saves
        .iter()
        .find(|s| s.1 == cycles)
        .map(|s| s.3.clone())
        .unwrap_or_default();
    notes.table(
        "settle",
        &format!(
            "Settling: the particles deck's {cycles} cycles before `save` ({save}; `cyc`: \
             {}),\nin vacuum with the walls held still; their time is the cap, and diefill ends \
             settling\nearlier once the bed is at rest (scenarios.md step 2).",
            d.p_timing.cyc_at.join(", ")
        ),
    );
    notes.value("settle.rest_speed", "m/s");
    notes.value("settle.max_time", format!("{cycles} cycles × Δt"));
    notes.value(
        "settle.check_interval",
        format!("a rest check every {check} cycles"),
    );
    if !absent.is_empty() {
        notes.value(
            "settle.absent_walls",
            "the filling forms of the walls altered (or defined) after `restart`",
        );
    }
    SettleSpec {
        rest_speed: default_rest_speed(),
        max_time: ts.secs(cycles),
        check_interval: ts.secs(check),
        bands: 0,
        absent_walls: absent,
    }
}
