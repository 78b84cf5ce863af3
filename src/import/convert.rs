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
use super::emit;
use super::flowdata::FlowData;
use std::collections::BTreeMap;
use std::path::Path;

/// Where a value came from, for comments: `particles.deck:23`.
pub(super) fn at(deck: &Deck, c: &Command) -> String {
    format!("{}:{}", short(&deck.file), c.line)
}

pub(super) fn short(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| p.display().to_string())
}

/// A command's place: file, line and text, for errors at it.
#[derive(Debug, Clone)]
pub(super) struct Src {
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
    pub(super) fn error(&self, message: impl Into<String>) -> ImportError {
        line_error(&self.file, self.line, &self.text, message)
    }
}

/// A value with the place it was set (`at`: `file:line` for comments).
#[derive(Debug, Clone)]
pub(super) struct Set<T> {
    pub(super) value: T,
    pub(super) at: String,
    pub(super) src: Src,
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
pub(super) struct TypeProps {
    pub(super) props: BTreeMap<&'static str, Set<f64>>,
}

impl TypeProps {
    pub(super) fn get(&self, p: Property) -> Option<&Set<f64>> {
        self.props.get(p.keyword())
    }
}

/// A deck wall: its form while settling and while filling.
#[derive(Debug, Clone)]
pub(super) struct DeckWall {
    pub(super) fp: [[f64; 3]; 2],
    pub(super) vel: [f64; 3],
    pub(super) mat: u32,
    pub(super) defined: String,
    /// The command that last set the wall, and the last one before `restart`.
    pub(super) src: Src,
    pub(super) settle_src: Option<Src>,
    /// End points, velocity and material before the filling deck's first
    /// `awall` of this wall, and that awall.
    pub(super) before: Option<([[f64; 3]; 2], [f64; 3], u32)>,
    pub(super) altered: Option<String>,
    /// Defined by the filling deck: absent while settling.
    pub(super) filling_only: bool,
}

impl DeckWall {
    /// The settling form when the filling deck changed the end points or
    /// the material (the velocity alone does not matter: walls are held
    /// still while settling).
    pub(super) fn settling_copy(&self) -> Option<([[f64; 3]; 2], u32)> {
        self.before
            .filter(|(fp, _, mat)| *fp != self.fp || *mat != self.mat)
            .map(|(fp, _, mat)| (fp, mat))
    }

    /// Velocity while settling.
    pub(super) fn settling_velocity(&self) -> [f64; 3] {
        self.before.map(|b| b.1).unwrap_or(self.vel)
    }
}

/// One `rgenerate`.
pub(super) struct Generation {
    pub(super) count: usize,
    pub(super) kind: u32,
    pub(super) min: [f64; 3],
    pub(super) max: [f64; 3],
    pub(super) seed: u64,
    pub(super) at: String,
    pub(super) region: u32,
    pub(super) region_at: String,
    pub(super) line: usize,
    pub(super) text: String,
}

/// A box's low and high corners.
type Bounds = ([f64; 3], [f64; 3]);

/// The set-up of the particles deck and what the filling deck changes.
pub(super) struct State {
    pub(super) extents: Option<Set<[f64; 3]>>,
    pub(super) two_d: Option<String>,
    pub(super) types: BTreeMap<u32, TypeProps>,
    pub(super) damp_pp: Option<Set<f64>>,
    pub(super) damp_pw: Option<Set<f64>>,
    pub(super) grav: Option<Set<[f64; 3]>>,
    pub(super) frac: Option<Set<f64>>,
    pub(super) regions: BTreeMap<u32, Set<Bounds>>,
    pub(super) generations: Vec<Generation>,
    pub(super) walls: Vec<DeckWall>,
    /// `anim` in effect during the run: Some(cycles) or None (off).
    pub(super) anim: Option<Set<Option<u64>>>,
    /// Visual and print commands without a counterpart, for comments.
    pub(super) notes: Vec<String>,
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
pub(super) struct Timing {
    pub(super) cycles: u64,
    pub(super) cyc_at: Vec<String>,
    pub(super) saves: Vec<(String, u64, usize, String)>,
    pub(super) gas: Option<(u64, String, usize, String)>,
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
    let (case, notes) = emit::case(&emit::Decks {
        st: &st,
        particles,
        filling,
        gas,
        settle_cycles,
        p_timing: &p_timing,
        run: run_timing,
        run_deck,
        restart_at,
    })?;
    Ok(case.to_toml_with_notes(&notes))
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
                st.walls.push(defined_wall(deck, c, g, stage));
            }
            Cmd::Awall { number, groups } => {
                setup_only("`awall`")?;
                alter_wall(deck, c, *number, groups, stage, st)?;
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
                let generation = Generation {
                    count: *count,
                    kind: *kind,
                    seed: *seed,
                    ..generation_in(deck, c, *region, st)?
                };
                st.generations.push(generation);
            }
            Cmd::Frac(f) => {
                setup_only("`frac`")?;
                set_frac(deck, c, *f, stage, st)?;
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
            Cmd::Cyc(_) | Cmd::Save(_) | Cmd::Restart(_) | Cmd::Gas => {
                timing(deck, c, k, stage, &mut t)?;
            }
        }
    }
    Ok(t)
}

/// `frac`: the time-step fraction, which the filling deck may only repeat.
fn set_frac(
    deck: &Deck,
    c: &Command,
    f: f64,
    stage: Stage,
    st: &mut State,
) -> Result<(), ImportError> {
    match &st.frac {
        Some(old) if stage == Stage::Filling && old.value != f => {
            return Err(deck.error(
                c,
                format!(
                    "a time-step fraction different from `frac {}` ({}) is not \
                     supported: a diefill case has one time step",
                    old.value, old.at
                ),
            ));
        }
        Some(_) if stage == Stage::Filling => {}
        _ => st.frac = Some(Set::new(f, deck, c)),
    }
    Ok(())
}

/// The commands that time a deck: `cyc`, `save`, `restart` (the first
/// command of the filling deck) and `gas`; `k` is the command's position.
fn timing(
    deck: &Deck,
    c: &Command,
    k: usize,
    stage: Stage,
    t: &mut Timing,
) -> Result<(), ImportError> {
    match &c.cmd {
        Cmd::Cyc(n) => {
            t.cycles += n;
            t.cyc_at.push(at(deck, c));
        }
        Cmd::Save(name) => {
            t.saves.push((name.clone(), t.cycles, c.line, at(deck, c)));
        }
        Cmd::Restart(_) => {
            if stage != Stage::Filling || k != 0 {
                return Err(deck.error(
                    c,
                    "`restart` belongs at the top of the filling deck (give it with --filling)",
                ));
            }
        }
        Cmd::Gas => {
            if t.gas.is_some() {
                return Err(deck.error(c, "the gas is already switched on"));
            }
            t.gas = Some((t.cycles, at(deck, c), c.line, c.text.clone()));
        }
        _ => unreachable!("only timing commands are passed"),
    }
    Ok(())
}

/// A wall as `dwall` defines it.
fn defined_wall(deck: &Deck, c: &Command, g: &WallGroups, stage: Stage) -> DeckWall {
    DeckWall {
        fp: g.fp.expect("parser requires fp"),
        vel: g.vel.unwrap_or([0.0; 3]),
        mat: g.mat.expect("parser requires mat"),
        defined: format!("{} `{}`", at(deck, c), c.text),
        src: Src::of(deck, c),
        settle_src: None,
        before: None,
        altered: None,
        filling_only: stage == Stage::Filling,
    }
}

/// `awall NUMBER ...`: change wall `number` (1-based); in the filling
/// deck, remember its settling form.
fn alter_wall(
    deck: &Deck,
    c: &Command,
    number: usize,
    groups: &WallGroups,
    stage: Stage,
    st: &mut State,
) -> Result<(), ImportError> {
    let n = st.walls.len();
    if number == 0 || number > n {
        return Err(deck.error(
            c,
            format!(
                "unknown wall number {number}: the decks define walls 1–{n} (numbered \
                 in the order of their dwall commands)"
            ),
        ));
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
    Ok(())
}

/// A generation at `c` in `region` (count, type and seed still to set).
fn generation_in(
    deck: &Deck,
    c: &Command,
    region: u32,
    st: &State,
) -> Result<Generation, ImportError> {
    let Some(r) = st.regions.get(&region) else {
        return Err(deck.error(
            c,
            format!(
                "region {region} is not defined (define it first with `agglom cub \
                 {region} x0 x1 y0 y1 z0 z1`)"
            ),
        ));
    };
    Ok(Generation {
        count: 0,
        kind: 0,
        min: r.value.0,
        max: r.value.1,
        seed: 0,
        at: at(deck, c),
        region,
        region_at: r.at.clone(),
        line: c.line,
        text: c.text.clone(),
    })
}

pub(super) fn material_name(kind: u32) -> String {
    format!("type{kind}")
}

/// The largest divisor of `n` that is at most `n / 10` (at least 1): the
/// settling rest check then falls exactly on the last cycle.
pub(super) fn check_cycles(n: u64) -> u64 {
    let limit = (n / 10).max(1);
    (1..=limit)
        .rev()
        .find(|d| n.is_multiple_of(*d))
        .unwrap_or(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::timestep::rayleigh_step;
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
    /// end_time = 1000 Δt with Δt = 0.4 × Rayleigh step (docs/spec/physics.md §1.5),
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
