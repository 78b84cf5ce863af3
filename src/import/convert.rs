//! Decks → explicit-level case text.
//!
//! The particles deck sets up types, walls, regions and generation and
//! then runs `cyc` cycles up to `save NAME`; the filling deck begins with
//! `restart NAME`, alters walls (`awall`), may switch the gas on (`gas`)
//! and runs its own cycles. In the case this becomes:
//!
//! - with a filling deck, the particles deck's cycles up to the restarted
//!   `save` are the `[settle]` stage (their time is its cap; diefill ends
//!   settling earlier once the bed is at rest), and the filling deck's
//!   cycles are `end_time`; without one, the particles deck's cycles are
//!   the run itself;
//! - deck wall N is `[[walls]]` entry N − 1 in its filling form; a wall
//!   whose end points `awall` changes at the restart is followed (after all
//!   deck walls) by a copy of its settling form removed at t = 0, and its
//!   filling form is listed in `[settle] absent_walls`;
//! - cycles become seconds with the time step the run will use,
//!
//! ```text
//! Δt = frac × min over the generated types of Δt_R(r, ρ, E, ν)
//! ```
//!
//!   (`dem::timestep`), so that a run takes exactly the deck's cycles.
//!
//! Only 2-D decks are converted (the wall segments lie in the slab
//! mid-plane z = Z/2 of `start`, and every z becomes 0).

use super::ImportError;
use super::deck::{Cmd, Command, Deck, Property, WallGroups, line_error};
use super::flowdata::{FlowData, Key};
use crate::case::validate::fmt_f64;
use crate::dem::timestep::rayleigh_step;
use crate::scenario::generate::{Packer, Region};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

/// Where a value came from, for comments: `particles.deck:23`.
fn at(deck: &Deck, c: &Command) -> String {
    format!("{}:{}", short(&deck.file), c.line)
}

fn short(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// A command's place: file, line and text, for errors at it.
#[derive(Debug, Clone)]
struct Src {
    file: std::path::PathBuf,
    line: usize,
    text: String,
}

impl Src {
    fn of(deck: &Deck, c: &Command) -> Self {
        Src {
            file: deck.file.clone(),
            line: c.line,
            text: c.text.clone(),
        }
    }
    fn error(&self, message: impl Into<String>) -> ImportError {
        line_error(&self.file, self.line, &self.text, message)
    }
}

/// A value with the place it was set (`at`: `file:line` for comments).
#[derive(Debug, Clone)]
struct Set<T> {
    value: T,
    at: String,
    src: Src,
}

impl<T> Set<T> {
    fn new(value: T, deck: &Deck, c: &Command) -> Self {
        Set {
            value,
            at: at(deck, c),
            src: Src::of(deck, c),
        }
    }
}

/// The properties of one type.
#[derive(Debug, Default, Clone)]
struct TypeProps {
    props: BTreeMap<&'static str, Set<f64>>,
}

impl TypeProps {
    fn get(&self, p: Property) -> Option<&Set<f64>> {
        self.props.get(p.keyword())
    }
}

/// A deck wall: its form while settling and while filling.
#[derive(Debug, Clone)]
struct DeckWall {
    fp: [[f64; 3]; 2],
    vel: [f64; 3],
    mat: u32,
    defined: String,
    /// The command that last set the wall, and the last one before `restart`.
    src: Src,
    settle_src: Option<Src>,
    /// End points, velocity and material before the filling deck's first
    /// `awall` of this wall, and that awall.
    before: Option<([[f64; 3]; 2], [f64; 3], u32)>,
    altered: Option<String>,
    /// Defined by the filling deck: absent while settling.
    filling_only: bool,
}

impl DeckWall {
    /// The settling form when the filling deck changed the end points or
    /// the material (the velocity alone does not matter: walls are held
    /// still while settling).
    fn settling_copy(&self) -> Option<([[f64; 3]; 2], u32)> {
        self.before
            .filter(|(fp, _, mat)| *fp != self.fp || *mat != self.mat)
            .map(|(fp, _, mat)| (fp, mat))
    }

    /// Velocity while settling.
    fn settling_velocity(&self) -> [f64; 3] {
        self.before.map(|b| b.1).unwrap_or(self.vel)
    }
}

/// One `rgenerate`.
struct Generation {
    count: usize,
    kind: u32,
    min: [f64; 3],
    max: [f64; 3],
    seed: u64,
    at: String,
    region: u32,
    region_at: String,
    line: usize,
    text: String,
}

/// A box's low and high corners.
type Bounds = ([f64; 3], [f64; 3]);

/// The set-up of the particles deck and what the filling deck changes.
struct State {
    extents: Option<Set<[f64; 3]>>,
    two_d: Option<String>,
    types: BTreeMap<u32, TypeProps>,
    damp_pp: Option<Set<f64>>,
    damp_pw: Option<Set<f64>>,
    grav: Option<Set<[f64; 3]>>,
    frac: Option<Set<f64>>,
    regions: BTreeMap<u32, Set<Bounds>>,
    generations: Vec<Generation>,
    walls: Vec<DeckWall>,
    /// `anim` in effect during the run: Some(cycles) or None (off).
    anim: Option<Set<Option<u64>>>,
    /// Visual and print commands without a counterpart, for comments.
    notes: Vec<String>,
}

/// The stage a deck's commands describe.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// The particles deck followed by a filling deck.
    Settling,
    /// The particles deck alone: its cycles are the run.
    Run,
    /// The filling deck.
    Filling,
}

/// Timing of a deck: cycles run, where, `save`s and `gas`.
#[derive(Default)]
struct Timing {
    cycles: u64,
    cyc_at: Vec<String>,
    saves: Vec<(String, u64, usize, String)>,
    gas: Option<(u64, String, usize, String)>,
}

fn visual_note(deck: &Deck, c: &Command) -> Option<String> {
    match &c.cmd {
        Cmd::Layers(_) => Some(format!(
            "`{}` ({}): colour layers of the old pictures; no counterpart (colour bands are \
             [settle] bands)",
            c.text,
            at(deck, c)
        )),
        Cmd::Plot(_) => Some(format!(
            "`{}` ({}): what the old pictures drew; diefill's snapshots always draw walls and \
             particles (and the gas in air)",
            c.text,
            at(deck, c)
        )),
        Cmd::Pri(_) => Some(format!(
            "`{}` ({}): printed results; die_mass.csv and summary.json record the die contents",
            c.text,
            at(deck, c)
        )),
        _ => None,
    }
}

/// Convert parsed decks (and the gas table, when there is one) into case
/// text.
pub fn convert(
    particles: &Deck,
    filling: Option<&Deck>,
    gas: Option<&FlowData>,
) -> Result<String, ImportError> {
    let mut st = State {
        extents: None,
        two_d: None,
        types: BTreeMap::new(),
        damp_pp: None,
        damp_pw: None,
        grav: None,
        frac: None,
        regions: BTreeMap::new(),
        generations: vec![],
        walls: vec![],
        anim: None,
        notes: vec![],
    };
    let first_stage = if filling.is_some() {
        Stage::Settling
    } else {
        Stage::Run
    };
    let Some(first) = particles.commands.first() else {
        return Err(ImportError::File {
            file: particles.file.clone(),
            message: "the particles deck is empty (it must begin with `start`)".into(),
        });
    };
    if matches!(first.cmd, Cmd::Restart(_)) {
        return Err(particles.error(
            first,
            "this is a filling deck: give the particles deck that saves the state, with this \
             one as --filling",
        ));
    }
    if !matches!(first.cmd, Cmd::Start { .. }) {
        return Err(particles.error(
            first,
            "the particles deck must begin with `start X Y Z n1 n2 n3 [log]`",
        ));
    }
    let p_timing = walk(particles, first_stage, &mut st)?;

    // The settling stage ends at the save the filling deck restarts.
    let (settle_cycles, restart_at, f_timing) = match filling {
        Some(f) => {
            let Some(c0) = f.commands.first() else {
                return Err(ImportError::File {
                    file: f.file.clone(),
                    message: "missing `restart NAME`: the filling deck is empty".into(),
                });
            };
            let Cmd::Restart(name) = &c0.cmd else {
                return Err(f.error(
                    c0,
                    "missing `restart NAME`: the filling deck must begin by restoring the \
                     state the particles deck saved",
                ));
            };
            let Some(save) = p_timing.saves.iter().find(|s| &s.0 == name) else {
                let saved: Vec<&str> = p_timing.saves.iter().map(|s| s.0.as_str()).collect();
                return Err(f.error(
                    c0,
                    format!(
                        "no state '{name}' is saved by {} (it saves: {})",
                        short(&particles.file),
                        if saved.is_empty() {
                            "nothing".to_string()
                        } else {
                            saved.join(", ")
                        }
                    ),
                ));
            };
            if p_timing.cycles > save.1 {
                let c = particles
                    .commands
                    .iter()
                    .find(|c| c.line > save.2 && matches!(c.cmd, Cmd::Cyc(_)))
                    .expect("a cyc after the save");
                return Err(particles.error(
                    c,
                    format!(
                        "cycles after `save {name}` are not part of the state the filling deck \
                         restarts from; remove them"
                    ),
                ));
            }
            if let Some((_, _, line, text)) = &p_timing.gas {
                return Err(line_error(
                    &particles.file,
                    *line,
                    text,
                    "the gas is switched on while settling; diefill settles in vacuum \
                     (scenarios.md step 2): move `gas` to the filling deck",
                ));
            }
            let t = walk(f, Stage::Filling, &mut st)?;
            (save.1, Some(at(f, c0)), Some(t))
        }
        None => (0, None, None),
    };
    let (run_timing, run_deck) = match (&f_timing, filling) {
        (Some(t), Some(f)) => (t, f),
        _ => (&p_timing, particles),
    };
    if run_timing.cycles == 0 {
        return Err(ImportError::File {
            file: run_deck.file.clone(),
            message: "the deck runs no cycles (`cyc N`): there is nothing to simulate".into(),
        });
    }
    emit(
        &st,
        particles,
        filling,
        gas,
        settle_cycles,
        &p_timing,
        run_timing,
        run_deck,
        restart_at,
    )
}

/// Apply a deck's commands to the state; returns its timing.
fn walk(deck: &Deck, stage: Stage, st: &mut State) -> Result<Timing, ImportError> {
    let mut t = Timing::default();
    for (k, c) in deck.commands.iter().enumerate() {
        let after_cyc = t.cycles > 0;
        let err = |m: String| deck.error(c, m);
        let setup_only = |what: &str| -> Result<(), ImportError> {
            if after_cyc {
                Err(deck.error(
                    c,
                    format!(
                        "{what} after the first `cyc` is not imported: diefill takes the set-up \
                         from the commands before the first cyc; move it before"
                    ),
                ))
            } else {
                Ok(())
            }
        };
        let not_after_restart = || -> Result<(), ImportError> {
            if stage == Stage::Filling {
                Err(deck.error(
                    c,
                    "not imported after `restart`: the restored state fixes particles, \
                     materials, regions, gravity and damping",
                ))
            } else {
                Ok(())
            }
        };
        match &c.cmd {
            Cmd::Start { extents, log: _ } => {
                if stage == Stage::Filling || k != 0 {
                    return Err(err(
                        "`start` must be the first command of the particles deck".into(),
                    ));
                }
                st.extents = Some(Set::new(*extents, deck, c));
            }
            Cmd::TwoD => {
                not_after_restart()?;
                setup_only("`2-D`")?;
                st.two_d = Some(at(deck, c));
            }
            Cmd::Property {
                property,
                value,
                kind,
            } => {
                not_after_restart()?;
                setup_only("a property command")?;
                st.types
                    .entry(*kind)
                    .or_default()
                    .props
                    .insert(property.keyword(), Set::new(*value, deck, c));
            }
            Cmd::Damp {
                beta,
                particle_particle,
            } => {
                not_after_restart()?;
                setup_only("`damp`")?;
                let s = Some(Set::new(*beta, deck, c));
                if *particle_particle {
                    st.damp_pp = s;
                } else {
                    st.damp_pw = s;
                }
            }
            Cmd::Grav(g) => {
                not_after_restart()?;
                setup_only("`grav`")?;
                st.grav = Some(Set::new(*g, deck, c));
            }
            Cmd::Dwall(g) => {
                setup_only("`dwall`")?;
                st.walls.push(DeckWall {
                    fp: g.fp.expect("parser requires fp"),
                    vel: g.vel.unwrap_or([0.0; 3]),
                    mat: g.mat.expect("parser requires mat"),
                    defined: format!("{} `{}`", at(deck, c), c.text),
                    src: Src::of(deck, c),
                    settle_src: None,
                    before: None,
                    altered: None,
                    filling_only: stage == Stage::Filling,
                });
            }
            Cmd::Awall { number, groups } => {
                setup_only("`awall`")?;
                let n = st.walls.len();
                if *number == 0 || *number > n {
                    return Err(err(format!(
                        "unknown wall number {number}: the decks define walls 1–{n} (numbered \
                         in the order of their dwall commands)"
                    )));
                }
                let w = &mut st.walls[number - 1];
                let WallGroups { fp, vel, mat } = *groups;
                if stage == Stage::Filling {
                    if !w.filling_only && w.before.is_none() {
                        w.before = Some((w.fp, w.vel, w.mat));
                        w.settle_src = Some(w.src.clone());
                    }
                    w.altered = Some(format!("{} `{}`", at(deck, c), c.text));
                } else {
                    w.defined = format!("{}; altered by {} `{}`", w.defined, at(deck, c), c.text);
                }
                w.src = Src::of(deck, c);
                if let Some(fp) = fp {
                    w.fp = fp;
                }
                if let Some(v) = vel {
                    w.vel = v;
                }
                if let Some(m) = mat {
                    w.mat = m;
                }
            }
            Cmd::Agglom { region, min, max } => {
                not_after_restart()?;
                setup_only("`agglom`")?;
                st.regions.insert(*region, Set::new((*min, *max), deck, c));
            }
            Cmd::Rgenerate {
                count,
                kind,
                region,
                seed,
            } => {
                not_after_restart()?;
                setup_only("`rgenerate`")?;
                let Some(r) = st.regions.get(region) else {
                    return Err(err(format!(
                        "region {region} is not defined (define it first with `agglom cub \
                         {region} x0 x1 y0 y1 z0 z1`)"
                    )));
                };
                st.generations.push(Generation {
                    count: *count,
                    kind: *kind,
                    min: r.value.0,
                    max: r.value.1,
                    seed: *seed,
                    at: at(deck, c),
                    region: *region,
                    region_at: r.at.clone(),
                    line: c.line,
                    text: c.text.clone(),
                });
            }
            Cmd::Frac(f) => {
                setup_only("`frac`")?;
                match &st.frac {
                    Some(old) if stage == Stage::Filling && old.value != *f => {
                        return Err(err(format!(
                            "a time-step fraction different from `frac {}` ({}) is not \
                             supported: a diefill case has one time step",
                            old.value, old.at
                        )));
                    }
                    Some(_) if stage == Stage::Filling => {}
                    _ => st.frac = Some(Set::new(*f, deck, c)),
                }
            }
            Cmd::Anim(a) => {
                st.anim = Some(Set {
                    at: format!("{} `{}`", at(deck, c), c.text),
                    ..Set::new(*a, deck, c)
                });
            }
            Cmd::Layers(_) | Cmd::Plot(_) | Cmd::Pri(_) => {
                if let Some(n) = visual_note(deck, c) {
                    st.notes.push(n);
                }
            }
            Cmd::Cyc(n) => {
                t.cycles += n;
                t.cyc_at.push(at(deck, c));
            }
            Cmd::Save(name) => {
                t.saves.push((name.clone(), t.cycles, c.line, at(deck, c)));
            }
            Cmd::Restart(_) => {
                if stage != Stage::Filling || k != 0 {
                    return Err(err(
                        "`restart` belongs at the top of the filling deck (give it with \
                         --filling)"
                            .into(),
                    ));
                }
            }
            Cmd::Gas => {
                if t.gas.is_some() {
                    return Err(err("the gas is already switched on".into()));
                }
                t.gas = Some((t.cycles, at(deck, c), c.line, c.text.clone()));
            }
        }
    }
    Ok(t)
}

/// Line-oriented TOML writer with comments.
#[derive(Default)]
struct Out {
    s: String,
}

impl Out {
    fn comment(&mut self, text: &str) {
        for l in text.lines() {
            let _ = writeln!(self.s, "# {l}");
        }
    }
    fn blank(&mut self) {
        self.s.push('\n');
    }
    fn raw(&mut self, key: &str, value: &str, note: &str) {
        if note.is_empty() {
            let _ = writeln!(self.s, "{key} = {value}");
        } else {
            let _ = writeln!(self.s, "{key} = {value}  # {note}");
        }
    }
    fn f(&mut self, key: &str, v: f64, note: &str) {
        self.raw(key, &fmt_f64(v), note);
    }
    fn v(&mut self, key: &str, v: [f64; 3], note: &str) {
        self.raw(
            key,
            &format!("[{}, {}, {}]", fmt_f64(v[0]), fmt_f64(v[1]), fmt_f64(v[2])),
            note,
        );
    }
    fn q(&mut self, key: &str, v: &str, note: &str) {
        self.raw(key, &format!("\"{v}\""), note);
    }
}

fn material_name(kind: u32) -> String {
    format!("type{kind}")
}

/// The largest divisor of `n` that is at most `n / 10` (at least 1): the
/// settling rest check then falls exactly on the last cycle.
fn check_cycles(n: u64) -> u64 {
    let limit = (n / 10).max(1);
    (1..=limit)
        .rev()
        .find(|d| n.is_multiple_of(*d))
        .unwrap_or(1)
}

#[allow(clippy::too_many_arguments)]
fn emit(
    st: &State,
    particles: &Deck,
    filling: Option<&Deck>,
    gas: Option<&FlowData>,
    settle_cycles: u64,
    p_timing: &Timing,
    run: &Timing,
    run_deck: &Deck,
    restart_at: Option<String>,
) -> Result<String, ImportError> {
    let first = &particles.commands[0];
    let extents = st.extents.as_ref().expect("checked: start first");
    if st.two_d.is_none() {
        return Err(particles.error(
            first,
            "3-D decks (without `2-D`) are not imported: only the 2-D model's walls (segments \
             in the slab mid-plane) have a known meaning",
        ));
    }
    let z_mid = 0.5 * extents.value[2];
    let settling = settle_cycles > 0;

    // Particle generation and the types it uses.
    if st.generations.is_empty() {
        return Err(particles.error(first, "the deck generates no particles (`rgenerate`)"));
    }
    let gen_err = |g: &Generation, m: String| line_error(&particles.file, g.line, &g.text, m);
    let prop = |kind: u32, p: Property, user: &dyn Fn(String) -> ImportError| {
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
    };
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

    // Materials, checked where they are used.
    let mut materials = String::new();
    let mut mo = Out::default();
    for (kind, used_at) in &used {
        let user = |m: String| {
            let g = st.generations.iter().find(|g| g.kind == *kind);
            match g {
                Some(g) => gen_err(g, m),
                None => ImportError::File {
                    file: particles.file.clone(),
                    message: format!("{m}; used at {used_at}"),
                },
            }
        };
        let e = prop(*kind, Property::Youngs, &user)?;
        let nu = prop(*kind, Property::Poisson, &user)?;
        let rho = prop(*kind, Property::Density, &user)?;
        let mu = prop(*kind, Property::Friction, &user)?;
        if let Some(y) = st.types.get(kind).and_then(|t| t.get(Property::Yield))
            && y.value < e.value
        {
            return Err(y.src.error(format!(
                "yield stress {} Pa below Young's modulus {} Pa: plastic contacts are not \
                     modelled; a purely elastic deck gives a huge value (as 1.9306e30)",
                fmt_f64(y.value),
                fmt_f64(e.value)
            )));
        }
        mo.blank();
        mo.comment(&format!(
            "type {kind}{}",
            match st.types.get(kind).and_then(|t| t.get(Property::Yield)) {
                Some(y) => format!(
                    "; `yie {} {kind}` ({}): elastic (no contact pressure reaches it)",
                    fmt_f64(y.value),
                    y.at
                ),
                None => String::new(),
            }
        ));
        mo.s.push_str("[[materials]]\n");
        mo.q("name", &material_name(*kind), "");
        mo.f("youngs_modulus", e.value, &format!("ymd ({})", e.at));
        mo.f("poisson_ratio", nu.value, &format!("prat ({})", nu.at));
        mo.f("density", rho.value, &format!("dens ({})", rho.at));
        mo.f(
            "friction",
            mu.value,
            &format!("fric ({}); a pair takes the smaller value", mu.at),
        );
        mo.f("surface_energy", 0.0, "the decks have no adhesion");
    }
    materials.push_str(&mo.s);

    // Time step.
    let mut rayleigh = f64::INFINITY;
    let mut radii: BTreeMap<u32, f64> = BTreeMap::new();
    for g in &st.generations {
        let user = |m: String| gen_err(g, m);
        let d = prop(g.kind, Property::Diameter, &user)?;
        if d.value.is_nan() || d.value <= 0.0 {
            return Err(gen_err(
                g,
                format!("type {} has diameter {} (must be > 0)", g.kind, d.value),
            ));
        }
        let r = 0.5 * d.value;
        radii.insert(g.kind, r);
        let e = prop(g.kind, Property::Youngs, &user)?.value;
        let nu = prop(g.kind, Property::Poisson, &user)?.value;
        let rho = prop(g.kind, Property::Density, &user)?.value;
        rayleigh = rayleigh.min(rayleigh_step(r, rho, e, nu));
    }
    let (frac, frac_note) = match &st.frac {
        Some(f) => (f.value, format!("frac ({})", f.at)),
        None => (
            crate::case::raw::default_time_step_fraction(),
            "not in the deck (`frac`): diefill's default".to_string(),
        ),
    };
    if !(frac > 0.0 && frac <= 1.0 && rayleigh.is_finite() && rayleigh > 0.0) {
        return Err(ImportError::File {
            file: particles.file.clone(),
            message: format!(
                "time step fraction {frac} must be in (0, 1] and the particle properties must \
                 give a positive Rayleigh step"
            ),
        });
    }
    let dt = frac * rayleigh;
    let secs = |cycles: u64| cycles as f64 * dt;

    // Particles.
    let rmax = radii.values().cloned().fold(0.0, f64::max);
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
    let mut particle_notes = vec![];
    for g in &st.generations {
        let r = radii[&g.kind];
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
            .map_err(|e| gen_err(g, e.to_string()))?;
        particle_notes.push(format!(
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
        ));
    }

    // Walls.
    let mut walls = Out::default();
    let wall_check = |src: &Src, fp: [[f64; 3]; 2], vel: [f64; 3]| -> Result<(), ImportError> {
        let bad = |m: String| src.error(m);
        for p in fp {
            if (p[2] - z_mid).abs() > 1e-9 * extents.value[2].max(1e-3) {
                return Err(bad(format!(
                    "in 2-D a wall lies in the slab mid-plane z = Z/2 = {} m (`start`, {}); \
                     this one has z = {}",
                    fmt_f64(z_mid),
                    extents.at,
                    fmt_f64(p[2])
                )));
            }
        }
        if vel[2] != 0.0 {
            return Err(bad("in 2-D a wall cannot move in z".into()));
        }
        Ok(())
    };
    // The table's suction settings act on the gas: in vacuum they are unused.
    let punch = match gas {
        Some(g) if run.gas.is_some() => punch_wall(g, &st.walls)?,
        _ => None,
    };
    let die_floor = match gas {
        Some(g) => Some(grid(g)?.die_floor),
        None => None,
    };
    let mut absent = vec![];
    for (k, w) in st.walls.iter().enumerate() {
        wall_check(&w.src, w.fp, w.vel)?;
        if settling && !w.filling_only && w.settling_velocity() != [0.0; 3] {
            return Err(w.settle_src.as_ref().unwrap_or(&w.src).error(format!(
                "wall {} would move while settling, and diefill holds the walls still then; \
                 give it vel(0 0 0) and start it with `awall` after `restart`",
                k + 1
            )));
        }
        walls.blank();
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
        walls.comment(&note);
        walls.s.push_str("[[walls]]\n");
        walls.q("kind", "segment", "");
        walls.v(
            "start",
            [w.fp[0][0], w.fp[0][1], 0.0],
            "fp x1 y1 (z = 0 in 2-D)",
        );
        walls.v("end", [w.fp[1][0], w.fp[1][1], 0.0], "fp x2 y2");
        walls.q("material", &material_name(w.mat), "mat");
        walls.v("velocity", w.vel, "vel");
        walls.f("start_time", 0.0, "");
        let mut stop = 1e30;
        let mut stop_note = String::new();
        if punch.as_ref().is_some_and(|p| p.index == k)
            && let Some(floor) = die_floor
        {
            let y = w.fp[0][1];
            let v = -w.vel[1];
            if !(y > floor && v > 0.0) {
                return Err(gas.unwrap().error(
                    Key::PunchWall,
                    format!(
                        "wall {} must start above the bottom of the die cells (y = {}) and \
                         move down to be the punch",
                        k + 1,
                        fmt_f64(floor)
                    ),
                ));
            }
            stop = (y - floor) / v;
            stop_note = format!(
                "the punch stops at the bottom of the die cells, y = {} m (Z cell {} of the \
                 gas table): (y - {}) / {}",
                fmt_f64(floor),
                gas.unwrap().whole(Key::DieZFrom, 1)?,
                fmt_f64(floor),
                fmt_f64(v)
            );
        }
        walls.f("stop_time", stop, &stop_note);
        walls.f("remove_at", 1e30, "");
    }
    for (k, w) in st.walls.iter().enumerate() {
        let Some((fp, mat)) = w.settling_copy() else {
            continue;
        };
        if !settling {
            continue;
        }
        wall_check(w.settle_src.as_ref().unwrap_or(&w.src), fp, [0.0; 3])?;
        walls.blank();
        walls.comment(&format!(
            "wall {} as it stood while settling ({}); it gives way to its filling form \
             ([[walls]] entry {} above, counted from 0) at t = 0",
            k + 1,
            w.defined,
            k
        ));
        walls.s.push_str("[[walls]]\n");
        walls.q("kind", "segment", "");
        walls.v("start", [fp[0][0], fp[0][1], 0.0], "");
        walls.v("end", [fp[1][0], fp[1][1], 0.0], "");
        walls.q("material", &material_name(mat), "");
        walls.v("velocity", [0.0; 3], "");
        walls.f("start_time", 0.0, "");
        walls.f("stop_time", 1e30, "");
        walls.f("remove_at", 0.0, "removed when filling starts");
    }

    // Top of the file.
    let mut o = Out::default();
    o.comment("diefill case imported by `diefill import` from the original program's decks:");
    o.comment(&format!("  particles deck: {}", particles.file.display()));
    if let Some(f) = filling {
        o.comment(&format!("  filling deck:   {}", f.file.display()));
    }
    if let Some(g) = gas {
        o.comment(&format!("  gas table:      {}", g.file.display()));
    }
    o.comment(&format!(
        "Deck cycles become seconds with the run's time step\n  Δt = frac × Rayleigh step of \
         the smallest particle = {} × {} s = {} s.\nLengths are metres in both; the decks put \
         the 2-D model in the slab mid-plane\nz = Z/2 = {} m (`start`, {}), the case at z = 0. \
         `start` X Y and the array\nlimits n1–n3 have no counterpart (diefill's arrays grow).",
        fmt_f64(frac),
        fmt_f64(rayleigh),
        fmt_f64(dt),
        fmt_f64(z_mid),
        extents.at
    ));
    if let Some(r) = &restart_at {
        o.comment(&format!(
            "Stages: settling = the particles deck's cycles up to its `save`; filling = the\nfilling \
             deck's cycles after `restart` ({r}), from t = 0."
        ));
    }
    o.q(
        "dimension",
        "2d",
        &format!("2-D ({})", st.two_d.as_ref().unwrap()),
    );
    let grav = match &st.grav {
        Some(g) => g,
        None => {
            return Err(particles.error(first, "the deck sets no gravity (`grav gx gy gz`)"));
        }
    };
    if grav.value[2] != 0.0 {
        return Err(grav.src.error("gz must be 0 in 2-D"));
    }
    o.v("gravity", grav.value, &format!("grav ({})", grav.at));
    o.f("time_step_fraction", frac, &frac_note);
    o.f(
        "end_time",
        secs(run.cycles),
        &format!(
            "{} cycles × Δt (`cyc`: {})",
            run.cycles,
            run.cyc_at.join(", ")
        ),
    );
    o.raw(
        "seed",
        "1",
        "unused: the particles are listed; each rgenerate's last option seeded its generation",
    );
    o.blank();
    o.s.push_str("[damping]\n");
    for (key, d, flag) in [
        ("particle_particle", &st.damp_pp, 1),
        ("particle_wall", &st.damp_pw, 0),
    ] {
        match d {
            Some(d) => o.f(key, d.value, &format!("damp with flag {flag} ({})", d.at)),
            None => o.f(
                key,
                if flag == 1 {
                    crate::case::raw::default_damping_particle_particle()
                } else {
                    crate::case::raw::default_damping_particle_wall()
                },
                &format!("not in the deck (`damp β 0.5 1 0 {flag}`): diefill's default"),
            ),
        }
    }
    o.s.push_str(&materials);
    o.s.push_str(&walls.s);
    o.blank();
    for n in &particle_notes {
        o.comment(n);
    }
    for (id, q) in packer.placed.iter().enumerate() {
        let _ = write!(
            o.s,
            "[[particles]]\nid = {id}\nposition = [{}, {}, 0.0]\nradius = {}\nmaterial = \"{}\"\n",
            fmt_f64(q.pos[0]),
            fmt_f64(q.pos[1]),
            fmt_f64(q.radius),
            material_name(type_index[q.species])
        );
    }

    // Gas grid and die.
    if let Some(g) = gas {
        let gr = grid(g)?;
        let (enabled, start, note) = match &run.gas {
            Some((cycles, where_, _, _)) => (
                true,
                secs(*cycles),
                format!("`gas` ({where_}) after {cycles} cycles of the run"),
            ),
            None => (
                false,
                0.0,
                "no `gas` command: vacuum (the table still gives the die)".to_string(),
            ),
        };
        o.blank();
        o.comment(&format!(
            "Gas table {}: its X is x, its Z (vertical) is y and its Y (slab thickness) is z.",
            short(&g.file)
        ));
        o.s.push_str("[gas]\n");
        o.raw("enabled", if enabled { "true" } else { "false" }, &note);
        o.f("start_time", start, "cycles before `gas` × Δt");
        o.v(
            "origin",
            [gr.origin[0], gr.origin[1], 0.0],
            &format!(
                "xb0, zb0 (lines {}, {}); the slab's yb0 has no counterpart in 2-D",
                g.line(Key::OriginX),
                g.line(Key::OriginZ)
            ),
        );
        o.raw(
            "cells",
            &format!("[{}, {}, 1]", gr.cells[0], gr.cells[1]),
            "X and Z fluid cells in bed (Y cells = 1 in 2-D)",
        );
        o.f(
            "cell_size",
            gr.h,
            "xbed / X cells (equal to zbed / Z cells and ybed / Y cells)",
        );
        for (key, flag) in [
            ("x_min", Key::FlagLeft),
            ("x_max", Key::FlagRight),
            ("y_min", Key::FlagBottom),
            ("y_max", Key::FlagTop),
            ("z_min", Key::FlagBack),
            ("z_max", Key::FlagFront),
        ] {
            let (kw, meaning) = face(g, flag)?;
            o.q(
                key,
                kw,
                &format!(
                    "{} = {} ({meaning}, line {})",
                    super::flowdata::label(flag)
                        .rsplit(", ")
                        .next()
                        .unwrap_or(""),
                    g.whole(flag, 0)?,
                    g.line(flag)
                ),
            );
        }
        o.f(
            "viscosity",
            gr.viscosity,
            &format!("Mhu_gas (line {})", g.line(Key::ShearViscosity)),
        );
        o.f(
            "temperature",
            gr.temperature,
            &format!("TK (line {})", g.line(Key::Temperature)),
        );
        o.f(
            "pressure",
            gr.pressure,
            &format!(
                "initial and boundary pressures (line {})",
                g.line(Key::InitialPressure)
            ),
        );
        o.f(
            "molar_mass",
            gr.molar_mass,
            &format!("M_gas (line {})", g.line(Key::MolarMass)),
        );
        o.comment(&format!(
            "Hydrodynamics model PGF, Newton/ICG iteration limits and tolerances (lines {}–{}): \
             diefill's\ngas solver has its own scheme and tolerances (physics.md §2.2).",
            g.line(Key::NewtonIterations),
            g.line(Key::IcgTolerance)
        ));
        if punch.is_none() && !enabled {
            o.comment(&format!(
                "the suction settings (lines {}–{}) act on the gas only: unused in vacuum",
                g.line(Key::Suction),
                g.line(Key::PunchWall)
            ));
        }
        if let Some(p) = &punch {
            o.raw(
                "punch_wall",
                &p.index.to_string(),
                &format!(
                    "`Suction filling? YES`, `Wall number of punch {}` (line {}; 0-based here)",
                    p.index + 1,
                    g.line(Key::PunchWall)
                ),
            );
        }
        for (lo, hi) in &gr.blocked {
            o.blank();
            o.comment(&format!(
                "grid cells outside the die (X cells {}–{}) below the platform (Z cells up to {}) \
                 are solid",
                gr.die_x.0, gr.die_x.1, gr.die_z.1
            ));
            o.s.push_str("[[gas.blocked]]\n");
            o.v("min", [lo[0], lo[1], -1.0], "");
            o.v("max", [hi[0], hi[1], 1.0], "");
        }
        o.blank();
        o.comment(&format!(
            "the die: X cells {}–{}, Z cells {}–{} of the gas table (lines {}–{})",
            gr.die_x.0,
            gr.die_x.1,
            gr.die_z.0,
            gr.die_z.1,
            g.line(Key::DieXFrom),
            g.line(Key::DieZTo)
        ));
        o.s.push_str("[die]\n");
        o.v("min", [gr.die_min[0], gr.die_min[1], -1.0], "");
        o.v("max", [gr.die_max[0], gr.die_max[1], 1.0], "");
    } else if let Some((_, where_, line, text)) = &run.gas {
        return Err(line_error(
            &run_deck.file,
            *line,
            text,
            format!(
                "`gas` ({where_}) needs the gas table: give --gas FLOWDATA or put a file named \
                 flowdata beside the deck"
            ),
        ));
    }

    // Output.
    o.blank();
    o.s.push_str("[output]\n");
    match &st.anim {
        Some(Set {
            value: Some(n),
            at: a,
            ..
        }) => o.f(
            "snapshot_interval",
            secs(*n),
            &format!("{n} cycles × Δt ({a})"),
        ),
        Some(Set {
            value: None, at: a, ..
        }) => o.f("snapshot_interval", 0.0, &format!("({a})")),
        None => o.f("snapshot_interval", 0.0, "no `anim`: no snapshots"),
    }
    let mut gaps: Vec<u64> = vec![];
    let mut last = 0;
    for s in &run.saves {
        if s.1 > last {
            gaps.push(s.1 - last);
            last = s.1;
        }
    }
    if let Some(&g) = gaps.iter().min() {
        let places: Vec<&str> = run.saves.iter().map(|s| s.3.as_str()).collect();
        o.f(
            "checkpoint_interval",
            secs(g),
            &format!("`save` every {g} cycles ({})", places.join(", ")),
        );
    }
    for n in &st.notes {
        o.comment(n);
    }

    if settling {
        let check = check_cycles(settle_cycles);
        let save = p_timing
            .saves
            .iter()
            .find(|s| s.1 == settle_cycles)
            .map(|s| s.3.clone())
            .unwrap_or_default();
        o.blank();
        o.comment(&format!(
            "Settling: the particles deck's {settle_cycles} cycles before `save` ({save}; `cyc`: \
             {}),\nin vacuum with the walls held still; their time is the cap, and diefill ends \
             settling\nearlier once the bed is at rest (scenarios.md step 2).",
            p_timing.cyc_at.join(", ")
        ));
        o.s.push_str("[settle]\n");
        o.f("rest_speed", crate::case::raw::default_rest_speed(), "m/s");
        o.f(
            "max_time",
            secs(settle_cycles),
            &format!("{settle_cycles} cycles × Δt"),
        );
        o.f(
            "check_interval",
            secs(check),
            &format!("a rest check every {check} cycles"),
        );
        o.raw("bands", "0", "");
        if !absent.is_empty() {
            let list: Vec<String> = absent.iter().map(usize::to_string).collect();
            o.raw(
                "absent_walls",
                &format!("[{}]", list.join(", ")),
                "the filling forms of the walls altered (or defined) after `restart`",
            );
        }
    }
    Ok(o.s)
}

/// The suction punch of the gas table.
struct PunchWall {
    index: usize,
}

fn punch_wall(g: &FlowData, walls: &[DeckWall]) -> Result<Option<PunchWall>, ImportError> {
    let e = g.entry(Key::Suction)?;
    match e.value.to_ascii_uppercase().as_str() {
        "NO" => Ok(None),
        "YES" => {
            let n = g.whole(Key::PunchWall, 1)? as usize;
            if n > walls.len() {
                return Err(g.error(
                    Key::PunchWall,
                    format!(
                        "unknown wall number {n}: the decks define walls 1–{}",
                        walls.len()
                    ),
                ));
            }
            let v = g.real(Key::PunchVelocity)?;
            let w = &walls[n - 1];
            if (w.vel[1] - v).abs() > 1e-12 * v.abs().max(1.0) || w.vel[0] != 0.0 {
                return Err(g.error(
                    Key::PunchVelocity,
                    format!(
                        "the punch, wall {n}, moves with vel({} {} {}) in the decks ({}), not \
                         straight down at {v} m/s",
                        w.vel[0],
                        w.vel[1],
                        w.vel[2],
                        w.altered.as_deref().unwrap_or(&w.defined)
                    ),
                ));
            }
            Ok(Some(PunchWall { index: n - 1 }))
        }
        other => Err(g.error(Key::Suction, format!("'{other}': must be YES or NO"))),
    }
}

/// The gas grid of the table, in the case's axes.
struct Grid {
    origin: [f64; 2],
    cells: [u64; 2],
    h: f64,
    viscosity: f64,
    temperature: f64,
    pressure: f64,
    molar_mass: f64,
    die_x: (u64, u64),
    die_z: (u64, u64),
    die_min: [f64; 2],
    die_max: [f64; 2],
    die_floor: f64,
    blocked: Vec<([f64; 2], [f64; 2])>,
}

fn face(g: &FlowData, key: Key) -> Result<(&'static str, &'static str), ImportError> {
    match g.whole(key, 0)? {
        3 => Ok(("wall", "no-slip wall")),
        4 => Ok(("wall", "bottom flag 4, treated as a wall")),
        6 => Ok(("outflow", "continuous outflow")),
        f => Err(g.error(
            key,
            format!("cell flag {f}: unknown (3 no-slip wall, 4 bottom wall, 6 outflow)"),
        )),
    }
}

fn grid(g: &FlowData) -> Result<Grid, ImportError> {
    let model = &g.entry(Key::Model)?.value;
    if !model.eq_ignore_ascii_case("PGF") {
        return Err(g.error(
            Key::Model,
            format!("hydrodynamics model '{model}': only PGF (the reference model) is known"),
        ));
    }
    let nx = g.whole(Key::CellsX, 1)?;
    let ny = g.whole(Key::CellsY, 1)?;
    let nz = g.whole(Key::CellsZ, 1)?;
    if ny != 1 {
        return Err(g.error(
            Key::CellsY,
            "a 2-D gas grid is one cell thick (Y cells = 1)",
        ));
    }
    let h = g.real(Key::SizeX)? / nx as f64;
    for (size, n) in [(Key::SizeZ, nz), (Key::SizeY, ny)] {
        let hz = g.real(size)? / n as f64;
        if h.is_nan() || h <= 0.0 || (hz - h).abs() > 1e-9 * h {
            return Err(g.error(
                size,
                format!(
                    "cells {} m here against {} m along X: diefill's gas cells are cubes",
                    fmt_f64(hz),
                    fmt_f64(h)
                ),
            ));
        }
    }
    g.whole(Key::NewtonIterations, 0)?;
    g.whole(Key::IcgIterations, 0)?;
    g.real(Key::NewtonTolerance)?;
    g.real(Key::IcgTolerance)?;
    if g.real(Key::BulkViscosity)? != 0.0 {
        return Err(g.error(
            Key::BulkViscosity,
            "diefill's gas has no bulk viscosity (physics.md §2.2: μ_b = 0)",
        ));
    }
    for key in [
        Key::InitialVelocityX,
        Key::InitialVelocityY,
        Key::InitialVelocityZ,
        Key::VelocityLeft,
        Key::VelocityRight,
        Key::VelocityBack,
        Key::VelocityFront,
        Key::VelocityBottom,
        Key::VelocityTop,
    ] {
        if g.real(key)? != 0.0 {
            return Err(g.error(
                key,
                "only 0 is supported: the gas starts at rest and its boundaries do not move",
            ));
        }
    }
    let pressure = g.real(Key::InitialPressure)?;
    for key in [
        Key::PressureLeft,
        Key::PressureRight,
        Key::PressureBack,
        Key::PressureFront,
        Key::PressureBottom,
        Key::PressureTop,
    ] {
        if g.real(key)? != pressure {
            return Err(g.error(
                key,
                format!(
                    "boundary pressures other than the initial pressure {pressure} Pa are not \
                     supported"
                ),
            ));
        }
    }
    if g.whole(Key::Obstacles, 0)? != 0 {
        return Err(g.error(
            Key::Obstacles,
            "obstacles: their definition in the table is not known; only 0 is supported",
        ));
    }
    let range = |from: Key, to: Key, n: u64| -> Result<(u64, u64), ImportError> {
        let a = g.whole(from, 1)?;
        let b = g.whole(to, 1)?;
        if a > b || b > n {
            return Err(g.error(
                to,
                format!("the die cells {a}–{b} must be a range within 1–{n}"),
            ));
        }
        Ok((a, b))
    };
    let die_x = range(Key::DieXFrom, Key::DieXTo, nx)?;
    range(Key::DieYFrom, Key::DieYTo, ny)?;
    let die_z = range(Key::DieZFrom, Key::DieZTo, nz)?;
    let x0 = g.real(Key::OriginX)?;
    let y0 = g.real(Key::OriginZ)?;
    g.real(Key::OriginY)?;
    let xf = |i: u64| x0 + i as f64 * h;
    let yf = |j: u64| y0 + j as f64 * h;
    let die_min = [xf(die_x.0 - 1), yf(die_z.0 - 1)];
    let die_max = [xf(die_x.1), yf(die_z.1)];
    let mut blocked = vec![];
    if die_x.0 > 1 {
        blocked.push(([x0, y0], [die_min[0], die_max[1]]));
    }
    if die_x.1 < nx {
        blocked.push(([die_max[0], y0], [xf(nx), die_max[1]]));
    }
    if die_z.0 > 1 {
        blocked.push(([die_min[0], y0], [die_max[0], die_min[1]]));
    }
    let positive = |key: Key| -> Result<f64, ImportError> {
        let v = g.real(key)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(g.error(key, "must be > 0"))
        }
    };
    Ok(Grid {
        origin: [x0, y0],
        cells: [nx, nz],
        h,
        viscosity: positive(Key::ShearViscosity)?,
        temperature: positive(Key::Temperature)?,
        pressure,
        molar_mass: positive(Key::MolarMass)?,
        die_x,
        die_z,
        die_min,
        die_max,
        die_floor: die_min[1],
        blocked,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::import::{deck, flowdata};

    /// A small particles deck: a box of four walls, 20 particles of type 1.
    const SMALL: &str = "start 0.01 0.01 0.001 10 10 10\n2-D\ndia 0.0005 1\nymd 1e9 1\n\
        prat 0.3 1\ndens 1000 1\nfric 0.3 1\nymd 2e11 3\nprat 0.3 3\ndens 7800 3\n\
        fric 0.3 3\ngrav 0 -9.81 0\n\
        dwall fp(0 0 0.0005 0.01 0 0.0005) mat(3)\n\
        dwall fp(0 0 0.0005 0 0.01 0.0005) mat(3)\n\
        dwall fp(0.01 0 0.0005 0.01 0.01 0.0005) mat(3)\n\
        dwall fp(0 0.01 0.0005 0.01 0.01 0.0005) mat(3)\n\
        agglom cub 1 0 0.01 0 0.01 0 0.001\nrgenerate 20 1 1 7\nfrac 0.4\nanim on 100\n\
        cyc 1000\nsave S\n";

    fn convert_text(p: &str, f: Option<&str>) -> Result<String, ImportError> {
        let pd = deck::parse(p, Path::new("p.deck"))?;
        let fd = f.map(|t| deck::parse(t, Path::new("f.deck"))).transpose()?;
        let text = convert(&pd, fd.as_ref(), None)?;
        crate::case::parse_case(&text, Path::new("p.deck"))?;
        Ok(text)
    }

    fn case_of(p: &str, f: Option<&str>) -> crate::case::Case {
        let text = convert_text(p, f).unwrap();
        crate::case::parse_case(&text, Path::new("p.deck")).unwrap()
    }

    /// Without a filling deck the particles deck's cycles are the run:
    /// end_time = 1000 Δt with Δt = 0.4 × Rayleigh step (physics.md §1.5),
    /// no settling stage; `anim on 100` gives snapshots every 100 Δt.
    #[test]
    fn particles_deck_alone_is_the_run() {
        let c = case_of(SMALL, None);
        let dt = 0.4 * rayleigh_step(0.00025, 1000.0, 1e9, 0.3);
        assert!((c.end_time / dt - 1000.0).abs() < 1e-9);
        assert!((c.output.snapshot_interval / dt - 100.0).abs() < 1e-9);
        assert!(c.settle.is_none() && c.gas.is_none() && c.die.is_none());
        assert_eq!(c.particles.len(), 20);
        assert_eq!(c.walls.len(), 4);
    }

    /// With a filling deck: settling = the 1000 cycles before `save S`,
    /// filling = the filling deck's 500; a wall defined after `restart` is
    /// absent while settling; velocity-only `awall` needs no settling copy.
    #[test]
    fn filling_deck_gives_the_filling_stage() {
        let f = "restart S\nawall 1 vel(0.1 0 0)\n\
                 dwall fp(0 0.005 0.0005 0.001 0.005 0.0005) mat(3)\ncyc 500\n";
        let c = case_of(SMALL, Some(f));
        let dt = 0.4 * rayleigh_step(0.00025, 1000.0, 1e9, 0.3);
        assert!((c.end_time / dt - 500.0).abs() < 1e-9);
        let s = c.settle.as_ref().unwrap();
        assert!((s.max_time / dt - 1000.0).abs() < 1e-9);
        assert_eq!(s.absent_walls, vec![4]);
        assert_eq!(c.walls.len(), 5);
        assert_eq!(c.walls[0].velocity.x, 0.1);
    }

    /// Conversions the importer refuses, each naming the line.
    #[test]
    fn unsupported_decks_are_refused_with_their_line() {
        let cases: [(String, Option<&str>, &str); 7] = [
            (
                "restart S\ncyc 5\n".to_string(),
                None,
                "p.deck:1: `restart S`: this is a filling deck",
            ),
            (SMALL.replace("2-D\n", ""), None, "p.deck:1: `start"),
            (
                SMALL.replace("yie", "").replace("grav", "yie 1e6 1\ngrav"),
                None,
                "p.deck:12: `yie 1e6 1`: yield stress 1e6 Pa below",
            ),
            (
                SMALL.to_string(),
                Some("restart S\ngas\ncyc 5\n"),
                "needs the gas table",
            ),
            (
                SMALL.to_string(),
                Some("restart S\ncyc 5\nawall 1 vel(1 0 0)\n"),
                "f.deck:3: `awall 1 vel(1 0 0)`: `awall` after the first `cyc`",
            ),
            (
                SMALL.replace(
                    "dwall fp(0 0 0.0005 0.01 0 0.0005) mat(3)",
                    "dwall fp(0 0 0.0005 0.01 0 0.0005) vel(0 1 0) mat(3)",
                ),
                Some("restart S\ncyc 5\n"),
                "p.deck:13: `dwall fp(0 0 0.0005 0.01 0 0.0005) vel(0 1 0) mat(3)`: wall 1 would move while settling",
            ),
            (
                SMALL.to_string(),
                Some("restart S\nfrac 0.5\ncyc 5\n"),
                "f.deck:2: `frac 0.5`: a time-step fraction different",
            ),
        ];
        for (p, f, needle) in cases {
            let e = convert_text(&p, f).unwrap_err().to_string();
            assert!(e.contains(needle), "{e:?} lacks {needle:?}");
        }
    }

    /// The punch velocity of flowdata must be the punch wall's.
    #[test]
    fn punch_velocity_must_match_the_wall() {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/decks/flowdata"),
        )
        .unwrap()
        .replace("Punch velocity (m/s)\t-0.15", "Punch velocity (m/s)\t-0.25");
        let fd = flowdata::parse(&text, Path::new("flowdata")).unwrap();
        let p = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/decks/particles.deck"),
        )
        .unwrap();
        let f = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/decks/filling.deck"),
        )
        .unwrap();
        let pd = deck::parse(&p, Path::new("particles.deck")).unwrap();
        let fdk = deck::parse(&f, Path::new("filling.deck")).unwrap();
        let e = convert(&pd, Some(&fdk), Some(&fd)).unwrap_err().to_string();
        assert!(
            e.starts_with("flowdata:49: `Punch velocity (m/s)\t-0.25`")
                && e.contains("not straight down at -0.25"),
            "{e}"
        );
    }

    #[test]
    fn settling_checks_fall_on_the_last_cycle() {
        assert_eq!(check_cycles(100_000), 10_000);
        assert_eq!(check_cycles(7), 1);
        assert_eq!(check_cycles(250), 25);
        assert_eq!(check_cycles(1), 1);
    }
}
