//! Running a case into a run directory, and resuming one.
//!
//! A run has up to two stages. **Settling** (when the case has `[settle]`):
//! every wall is held at its t = 0 position and none is removed, until the
//! bed is at rest; the settled bed is colour-banded, saved, and shared
//! with later runs whose bed set-up is identical. **Filling**: the clock
//! restarts at t = 0 with the case's wall motions (shutter removed, shoe or
//! punch moving), observers record trace and die contents, and the run
//! ends at `end_time` or when the `[stop]` rule sees the die complete.
//!
//! Each step is: checkpoint (at its interval) → contact forces at t →
//! observers see positions and forces at t → integrate to t + Δt. A
//! checkpoint is taken before the forces of a step, when the state is
//! exactly (x(t), v(t − Δt/2), histories), so a resumed run repeats the same
//! arithmetic and continues bit for bit; the CSV files are truncated back
//! to their lengths at that checkpoint.

use crate::analysis::die::{DieContents, die_contents, size_classes};
use crate::analysis::partition::ParticleView;
use crate::analysis::report::{
    AnalysisConfig, ConcentrationSampler, FillRecord, InitialBed, summarise, views_from,
};
use crate::case::{Case, CaseError, Dimension, load_case};
use crate::dem::dim::{Dim, Dim2, Dim3, Vector};
use crate::dem::world::{StepError, Stepper, World};
use crate::geometry::wall::Wall;
use crate::output::atomic::write_atomic;
use crate::output::checkpoint::{self, AnyWorld, Checkpoint, FORMAT_VERSION, ObserverState, Stage};
use crate::output::csv::{CsvFile, num};
use crate::output::manifest::{Manifest, Session, now_rfc3339};
use serde_json::{Map, Value, json};
use sha2::{Digest, Sha256};
use std::fmt::Write as _;
use std::fs::{self, File, OpenOptions};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Set by the interrupt handler; the loop checkpoints and stops.
pub static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// How to run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    pub out: PathBuf,
    pub force: bool,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
    /// Stop (as if interrupted) once this many steps of the current stage
    /// are done — for testing resume.
    pub stop_after_steps: Option<u64>,
    /// Directory of shared settled beds (default: `.settled-beds` beside
    /// the run directory); `None` in `bed_cache_off` disables sharing.
    pub bed_cache: Option<PathBuf>,
    pub bed_cache_off: bool,
    /// The scenario-level text the case was built from, written to
    /// `scenario.toml` in the run directory.
    pub scenario_text: Option<String>,
}

impl RunOptions {
    /// Where settled beds are shared.
    pub fn bed_cache_dir(&self) -> Option<PathBuf> {
        if self.bed_cache_off {
            return None;
        }
        Some(self.bed_cache.clone().unwrap_or_else(|| {
            let parent = self
                .out
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            parent.join(".settled-beds")
        }))
    }
}

/// How a run ended.
#[derive(Debug)]
pub enum RunOutcome {
    Finished(Value),
    Interrupted { step: u64 },
}

/// Run failures. `exit_code` maps them to the interface's exit codes.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error(transparent)]
    Case(#[from] CaseError),
    #[error("{0}: the output directory exists; pass --force to replace it")]
    Exists(PathBuf),
    #[error("{0}: not a diefill run directory (no manifest.json); refusing to replace it")]
    NotARunDir(PathBuf),
    #[error("{0}: {1}")]
    Resume(PathBuf, String),
    #[error(transparent)]
    Checkpoint(#[from] checkpoint::CheckpointError),
    #[error("{0}")]
    Step(#[from] StepError),
    #[error(transparent)]
    Render(#[from] crate::output::render::RenderError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
}

impl RunError {
    pub fn exit_code(&self) -> i32 {
        match self {
            RunError::Case(_)
            | RunError::Exists(_)
            | RunError::NotARunDir(_)
            | RunError::Resume(..) => 2,
            _ => 1,
        }
    }
}

fn io<T>(path: &Path, r: std::io::Result<T>) -> Result<T, RunError> {
    r.map_err(|source| RunError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// SHA-256 of a text, hex.
pub fn hash_text(s: &str) -> String {
    Sha256::digest(s.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Key of the bed part of a case: everything that determines the settled
/// bed (particles, materials, walls at their t = 0 positions, damping,
/// gravity, time step, settling rule) and nothing that only matters while
/// filling (wall motions and removals, gas, die, stop rule, end time,
/// output). Runs with equal keys share one settled bed.
pub fn bed_key(case: &Case) -> String {
    let mut c = case.clone();
    for w in &mut c.walls {
        w.velocity = glam::DVec3::ZERO;
        w.start_time = 0.0;
        w.stop_time = 1e30;
        w.remove_at = 1e30;
    }
    c.gas = None;
    c.die = None;
    c.stop = None;
    c.end_time = 1.0;
    c.output = crate::case::OutputSpec {
        trace: vec![],
        trace_interval: 1,
        sample_interval: 1.0,
        checkpoint_interval: 1.0,
        snapshot_interval: 0.0,
        vtk: false,
    };
    hash_text(&format!("diefill-bed-v{FORMAT_VERSION}\n{}", c.to_toml()))
}

/// Walls held at their t = 0 positions, none removed (settling); the
/// walls listed in `absent` (`[settle] absent_walls`) are not there at all.
fn frozen<V: Vector>(walls: &[Wall<V>], absent: &[usize]) -> Vec<Wall<V>> {
    walls
        .iter()
        .enumerate()
        .map(|(k, w)| Wall {
            velocity: V::ZERO,
            start_time: 0.0,
            stop_time: 1e30,
            remove_at: if absent.contains(&k) {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            },
            ..*w
        })
        .collect()
}

/// Run `case` into `opts.out`.
pub fn run(case: &Case, opts: &RunOptions) -> Result<RunOutcome, RunError> {
    match case.dimension {
        Dimension::Two => {
            let w = World::<Dim2>::from_case(case);
            start(w, case, opts)
        }
        Dimension::Three => {
            let w = World::<Dim3>::from_case(case);
            start(w, case, opts)
        }
    }
}

fn prepare_dir(dir: &Path, force: bool) -> Result<(), RunError> {
    if dir.exists() {
        let empty = io(dir, fs::read_dir(dir))?.next().is_none();
        if !empty {
            if !force {
                return Err(RunError::Exists(dir.into()));
            }
            if !dir.join("manifest.json").exists() {
                return Err(RunError::NotARunDir(dir.into()));
            }
            io(dir, fs::remove_dir_all(dir))?;
        }
    }
    io(dir, fs::create_dir_all(dir.join("checkpoints")))
}

/// die_mass.csv header for a case.
fn die_header(case: &Case, classes: &[f64]) -> String {
    let mut h = String::from("time_s,mass_kg,count");
    for s in &case.species {
        h.push_str(&format!(",mass_kg_{s}"));
    }
    for r in classes {
        h.push_str(&format!(",mass_kg_d{:.0}um", 2e6 * r));
    }
    for s in &case.species {
        h.push_str(&format!(",count_{s}"));
    }
    h
}

fn start<D: Dim + AnyDim>(
    mut world: World<D>,
    case: &Case,
    opts: &RunOptions,
) -> Result<RunOutcome, RunError> {
    let dir = &opts.out;
    prepare_dir(dir, opts.force)?;
    let resolved = case.to_toml();
    io(
        dir,
        write_atomic(&dir.join("case.toml"), resolved.as_bytes()),
    )?;
    if let Some(t) = &opts.scenario_text {
        io(dir, write_atomic(&dir.join("scenario.toml"), t.as_bytes()))?;
    }
    let manifest = Manifest::new(case.seed, D::NAME);
    write_manifest(dir, &manifest)?;
    let trace_path = dir.join("trace.csv");
    let trace = io(
        &trace_path,
        CsvFile::create(
            &trace_path,
            "time_s,id,x,y,z,vx,vy,vz,wx,wy,wz,fx,fy,fz,gfx,gfy,gfz",
        ),
    )?;
    let classes = size_classes(&world.particles.radius);
    let die = match &case.die {
        Some(_) => {
            let p = dir.join("die_mass.csv");
            Some(io(&p, CsvFile::create(&p, &die_header(case, &classes)))?)
        }
        None => None,
    };
    let mut log = Log::open(dir)?;
    log.line(&format!(
        "diefill {} ({}) started {}: {} {} particles, {} walls, dt = {:.6e} s ({} × Rayleigh {:.6e} s), end time {:.6e} s",
        env!("CARGO_PKG_VERSION"),
        env!("DIEFILL_GIT_COMMIT"),
        manifest.start_time,
        D::NAME,
        world.particles.len(),
        world.walls.len(),
        world.dt,
        case.time_step_fraction,
        world.rayleigh_dt,
        case.end_time
    ))?;
    let mut obs = ObserverState::default();
    if let Some(settle) = &case.settle {
        let key = bed_key(case);
        let cached = opts
            .bed_cache_dir()
            .map(|d| d.join(format!("{key}.ckpt")))
            .filter(|p| p.exists())
            .and_then(|p| checkpoint::load(&p).ok().map(|c| (p, c)))
            .and_then(|(p, c)| D::unwrap(c.world).map(|w| (p, w, c.observer_state)));
        match cached {
            Some((p, w, o)) => {
                world = w;
                install_filling_walls(&mut world, case);
                obs.settle = o
                    .settle
                    .map(|r| checkpoint::SettleReport { reused: true, ..r });
                obs.stage = Stage::Filling;
                log.line(&format!(
                    "reusing the settled bed {} (bed key {key})",
                    p.display()
                ))?;
                let ck = dir.join("checkpoints").join("settled.ckpt");
                io(&ck, fs::copy(&p, &ck).map(|_| ()))?;
            }
            None => {
                world.walls = frozen(&world.walls, &settle.absent_walls);
                obs.stage = Stage::Settling;
                log.line(&format!("settling the bed (bed key {key})"))?;
            }
        }
    }
    let driver = Driver {
        world,
        stepper: Stepper::new(),
        case: case.clone(),
        dir: dir.clone(),
        trace,
        die,
        classes,
        log,
        obs,
        wall_before: 0.0,
        case_hash: hash_text(&resolved),
        manifest,
        bed_cache: opts.bed_cache_dir(),
        views: vec![],
    };
    on_pool(|| driver.drive(opts))
}

/// The case's own walls (with their motions) and a neighbour rebuild, at
/// the start of filling.
fn install_filling_walls<D: Dim>(world: &mut World<D>, case: &Case) {
    world.walls = case.walls.iter().map(Wall::from_spec::<D>).collect();
    world.time = 0.0;
    world.step = 0;
    world.neighbours.built = false;
}

/// Run `f` on a worker of the global thread pool, so that the parallel
/// loops of each step start from inside the pool (no cross-thread hand-off
/// per loop) and loops too short to split run inline.
fn on_pool<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    rayon::scope(|_| f())
}

/// Continue an interrupted run from its last checkpoint.
pub fn resume(dir: &Path, opts: &RunOptions) -> Result<RunOutcome, RunError> {
    let case_path = dir.join("case.toml");
    if !case_path.exists() {
        return Err(RunError::Resume(
            dir.into(),
            "no case.toml: not a diefill run directory".into(),
        ));
    }
    if dir.join("summary.json").exists() {
        return Err(RunError::Resume(
            dir.into(),
            "the run is already complete (summary.json exists)".into(),
        ));
    }
    let text = io(&case_path, fs::read_to_string(&case_path))?;
    let case = load_case(&case_path)?;
    let ckpt_path = dir.join("checkpoints").join("latest.ckpt");
    if !ckpt_path.exists() {
        return Err(RunError::Resume(
            dir.into(),
            "no checkpoint to resume from (checkpoints/latest.ckpt)".into(),
        ));
    }
    let ck = checkpoint::load(&ckpt_path)?;
    if ck.case_hash != hash_text(&text) {
        return Err(RunError::Resume(
            dir.into(),
            "case.toml changed since the checkpoint was written; start a new run instead".into(),
        ));
    }
    match ck.world {
        AnyWorld::Two(ref w) => continue_from(w.clone(), &ck, case, dir, opts),
        AnyWorld::Three(ref w) => continue_from(w.clone(), &ck, case, dir, opts),
    }
}

fn continue_from<D: Dim + AnyDim>(
    world: World<D>,
    ck: &Checkpoint,
    case: Case,
    dir: &Path,
    opts: &RunOptions,
) -> Result<RunOutcome, RunError> {
    let trace_path = dir.join("trace.csv");
    let trace = io(&trace_path, CsvFile::reopen(&trace_path, ck.trace_len))?;
    let die = match &case.die {
        Some(_) => {
            let p = dir.join("die_mass.csv");
            Some(io(&p, CsvFile::reopen(&p, ck.die_mass_len))?)
        }
        None => None,
    };
    let mpath = dir.join("manifest.json");
    let mtext = io(&mpath, fs::read_to_string(&mpath))?;
    let mut manifest: Manifest = serde_json::from_str(&mtext)
        .map_err(|e| RunError::Resume(dir.into(), format!("manifest.json: {e}")))?;
    manifest.sessions.push(Session {
        command_line: std::env::args().collect(),
        threads: rayon::current_num_threads(),
        start_time: now_rfc3339(),
        start_step: world.step,
    });
    write_manifest(dir, &manifest)?;
    let mut log = Log::open(dir)?;
    log.line(&format!(
        "resumed {} at step {} of {} (t = {:.6e} s) with {} threads",
        now_rfc3339(),
        world.step,
        ck.observer_state.stage.name(),
        world.time,
        rayon::current_num_threads()
    ))?;
    let classes = size_classes(&world.particles.radius);
    let driver = Driver {
        world,
        stepper: Stepper::new(),
        case,
        dir: dir.into(),
        trace,
        die,
        classes,
        log,
        obs: ck.observer_state.clone(),
        wall_before: ck.wall_time_s,
        case_hash: ck.case_hash.clone(),
        manifest,
        bed_cache: opts.bed_cache_dir(),
        views: vec![],
    };
    on_pool(|| driver.drive(opts))
}

fn write_manifest(dir: &Path, m: &Manifest) -> Result<(), RunError> {
    let p = dir.join("manifest.json");
    let text = serde_json::to_string_pretty(m).expect("manifest serialises");
    io(&p, write_atomic(&p, text.as_bytes()))
}

/// Wraps and unwraps a world of either dimension for checkpoints.
pub trait AnyDim: Dim {
    fn wrap(w: World<Self>) -> AnyWorld;
    fn unwrap(w: AnyWorld) -> Option<World<Self>>;
}
impl AnyDim for Dim2 {
    fn wrap(w: World<Self>) -> AnyWorld {
        AnyWorld::Two(w)
    }
    fn unwrap(w: AnyWorld) -> Option<World<Self>> {
        match w {
            AnyWorld::Two(w) => Some(w),
            AnyWorld::Three(_) => None,
        }
    }
}
impl AnyDim for Dim3 {
    fn wrap(w: World<Self>) -> AnyWorld {
        AnyWorld::Three(w)
    }
    fn unwrap(w: AnyWorld) -> Option<World<Self>> {
        match w {
            AnyWorld::Three(w) => Some(w),
            AnyWorld::Two(_) => None,
        }
    }
}

/// log.txt, appended line by line.
struct Log {
    file: File,
    path: PathBuf,
}

impl Log {
    fn open(dir: &Path) -> Result<Self, RunError> {
        let path = dir.join("log.txt");
        let file = io(
            &path,
            OpenOptions::new().create(true).append(true).open(&path),
        )?;
        Ok(Log { file, path })
    }
    fn line(&mut self, s: &str) -> Result<(), RunError> {
        let r = writeln!(self.file, "{s}");
        io(&self.path, r)
    }
}

struct Driver<D: Dim> {
    world: World<D>,
    stepper: Stepper<D>,
    case: Case,
    dir: PathBuf,
    trace: CsvFile,
    die: Option<CsvFile>,
    /// Size classes (radii) for die_mass.csv.
    classes: Vec<f64>,
    log: Log,
    obs: ObserverState,
    wall_before: f64,
    case_hash: String,
    manifest: Manifest,
    bed_cache: Option<PathBuf>,
    /// Reused buffer of particle views for the analysis samplers.
    views: Vec<ParticleView>,
}

/// Speed of a moving shoe: the x speed of the case's fastest wall moving
/// along −x (the shoe walls), if any.
fn shoe_velocity(case: &Case) -> Option<f64> {
    case.walls
        .iter()
        .map(|w| -w.velocity.x)
        .filter(|v| *v > 0.0)
        .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))))
}

/// Why the filling stage ended.
const REASON_END_TIME: &str = "end time reached";
const REASON_COMPLETE: &str = "die filling complete (stop rule)";

impl<D: Dim + AnyDim> Driver<D> {
    fn steps_for(&self, interval: f64) -> u64 {
        ((interval / self.world.dt).round() as u64).max(1)
    }

    fn progress_bar(&self, opts: &RunOptions, len: u64, what: &str) -> indicatif::ProgressBar {
        if !(opts.progress && std::io::stderr().is_terminal()) {
            return indicatif::ProgressBar::hidden();
        }
        let b = indicatif::ProgressBar::new(len);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg:>9} {elapsed_precise} [{bar:40}] {pos}/{len} steps, eta {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b.set_message(what.to_string());
        b.set_position(self.world.step);
        b
    }

    fn drive(mut self, opts: &RunOptions) -> Result<RunOutcome, RunError> {
        let clock = Instant::now();
        let start_step = self.world.step;
        let start_stage = self.obs.stage;
        let ckpt_steps = self.steps_for(self.case.output.checkpoint_interval);
        let mut first = true;
        if self.obs.stage == Stage::Settling {
            let settle = self.case.settle.clone().expect("settling needs [settle]");
            let max_steps = self.steps_for(settle.max_time);
            let check = self.steps_for(settle.check_interval);
            let bar = self.progress_bar(opts, max_steps, "settling");
            loop {
                let step = self.world.step;
                if first || step.is_multiple_of(ckpt_steps) {
                    self.checkpoint(clock.elapsed().as_secs_f64())?;
                }
                if let Some(out) =
                    self.interrupted(opts, first, start_stage, start_step, clock, &bar)?
                {
                    return Ok(out);
                }
                first = false;
                if step > 0 && step.is_multiple_of(check) {
                    let speed = self.world.mean_speed();
                    if speed <= settle.rest_speed || step >= max_steps {
                        bar.finish_and_clear();
                        self.finish_settling(
                            speed,
                            step >= max_steps && speed > settle.rest_speed,
                        )?;
                        break;
                    }
                }
                self.forces_and_move(&bar)?;
                if step.is_multiple_of(256) {
                    bar.set_position(step);
                }
            }
        }

        if self.obs.initial.is_none() {
            // The bed at t = 0 is the reference of the segregation measures.
            views_from(&self.world.particles, &mut self.views);
            let cfg = AnalysisConfig::default();
            let ib = InitialBed::measure(&self.views, self.case.species.len(), &cfg);
            self.obs.concentration = self
                .case
                .die
                .as_ref()
                .and_then(|d| ConcentrationSampler::new(d, &ib, &cfg));
            self.obs.initial = Some(ib);
        }
        if self.world.gas.is_none()
            && let Some(spec) = self.case.gas.as_ref().filter(|g| g.enabled)
        {
            let gas = new_gas(&self.case, spec, &self.world);
            self.log.line(&describe_gas(&gas, self.world.dt))?;
            self.world.gas = Some(gas);
        }
        let gas_log_steps = self.steps_for(self.case.end_time / 50.0);
        let total_steps = (self.case.end_time / self.world.dt - 1e-9).ceil().max(1.0) as u64;
        let sample_steps = self.steps_for(self.case.output.sample_interval);
        let trace_steps = self.case.output.trace_interval.max(1);
        // Storage indices of the traced particles, looked up again after
        // every neighbour rebuild (which reorders the storage).
        let mut trace_idx: Vec<usize> = Vec::with_capacity(self.case.output.trace.len());
        let mut trace_built = None;
        let min_mass = self
            .world
            .particles
            .mass
            .iter()
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let mut frame_opts = crate::output::frames::FrameOptions::from_output(&self.case.output);
        if self.world.gas.is_some() {
            frame_opts.snapshot.gas_map = Some(GAS_MAP.into());
            frame_opts.snapshot.gas_vectors = Some(GAS_VECTORS.into());
        }
        let frame_steps =
            crate::output::frames::frame_interval(&self.case.output, self.case.end_time)
                .map(|iv| self.steps_for(iv));
        let mut frames = if frame_opts.any() {
            Some(io(
                &self.dir,
                crate::output::frames::FrameWriter::new(&self.dir, frame_opts),
            )?)
        } else {
            None
        };
        let bar = self.progress_bar(opts, total_steps, "filling");
        let mut contents = DieContents {
            by_species: vec![0.0; self.case.species.len()],
            count_by_species: vec![0; self.case.species.len()],
            ..Default::default()
        };
        let mut row = String::with_capacity(512);
        let reason = loop {
            let step = self.world.step;
            if first || step.is_multiple_of(ckpt_steps) {
                self.checkpoint(clock.elapsed().as_secs_f64())?;
            }
            if let Some(out) =
                self.interrupted(opts, first, start_stage, start_step, clock, &bar)?
            {
                return Ok(out);
            }
            first = false;
            // What looks at this step, between its forces and its move (a
            // frame also at the end of the fill, which only a sample finds).
            // The last step is always looked at: it ends the loop, die or
            // no die.
            let mut last = step >= total_steps;
            let trace_due = step.is_multiple_of(trace_steps) || last;
            let sample_due = step.is_multiple_of(sample_steps) || last;
            let frame_due = frame_steps.is_some_and(|k| step.is_multiple_of(k));
            let looked_at = last
                || (trace_due && !self.case.output.trace.is_empty())
                || (sample_due && self.case.die.is_some() && self.die.is_some())
                || (frame_due && frames.is_some());
            // A step in vacuum that nothing looks at is one pipeline (the
            // same bits, see `Stepper::forces_and_move`).
            if self.world.gas.is_none() && !looked_at {
                if step.is_multiple_of(256) {
                    bar.set_position(step);
                }
                self.forces_and_move(&bar)?;
                continue;
            }
            self.stepper.compute_forces(&mut self.world);
            if let Some(rep) = self.stepper.couple_gas(&mut self.world) {
                let gw = &mut self.obs.gas_window;
                gw.0 += 1;
                gw.1 += u64::from(rep.solve.iterations);
                gw.2 = gw.2.max(rep.solve.iterations);
                gw.3 = gw.3.max(rep.solve.residual);
                if !rep.solve.converged {
                    self.log.line(&format!(
                        "warning: gas pressure solve not converged at t = {:.6e} s: residual {:.3e} after {} iterations",
                        self.world.time, rep.solve.residual, rep.solve.iterations
                    ))?;
                }
            }
            if self.world.gas.is_some() && (step.is_multiple_of(gas_log_steps) || last) {
                self.gas_observe()?;
            }
            let w = &self.world;
            if trace_due {
                if trace_built != Some(w.neighbours.rebuilds) {
                    let p = &w.particles;
                    trace_idx.clear();
                    trace_idx.extend(
                        self.case
                            .output
                            .trace
                            .iter()
                            .filter_map(|id| p.id.iter().position(|x| x == id)),
                    );
                    trace_built = Some(w.neighbours.rebuilds);
                }
                for &i in &trace_idx {
                    row.clear();
                    trace_row(w, i, &mut row);
                    io(&self.dir, self.trace.line(&row))?;
                }
            }
            let mut complete = false;
            if let (Some(die_box), Some(out)) = (&self.case.die, &mut self.die)
                && sample_due
            {
                die_contents(&w.particles, die_box, &self.classes, &mut contents);
                self.obs.samples.push((w.time, contents.mass));
                self.obs
                    .species_samples
                    .push((w.time, contents.by_species.clone()));
                if let Some(cs) = &mut self.obs.concentration {
                    views_from(&w.particles, &mut self.views);
                    cs.sample(w.time, &self.views);
                }
                row.clear();
                row.push_str(&num(w.time));
                row.push(',');
                row.push_str(&num(contents.mass));
                let _ = write!(row, ",{}", contents.count);
                for x in contents.by_species.iter().chain(&contents.by_class) {
                    row.push(',');
                    row.push_str(&num(*x));
                }
                for c in &contents.count_by_species {
                    let _ = write!(row, ",{c}");
                }
                io(&self.dir, out.line(&row))?;
                if let Some(stop) = &self.case.stop {
                    complete = filling_complete(
                        &self.obs.samples,
                        stop,
                        sample_steps as f64 * w.dt,
                        min_mass,
                        &contents,
                    );
                }
            }

            if complete {
                last = true;
            }
            if let (Some(fw), Some(_)) = (&mut frames, frame_steps)
                && (frame_due || last)
            {
                match &self.world.gas {
                    Some(gas) => {
                        let (dp, vel, eps) = gas.output_fields();
                        let fields = [
                            crate::output::field::CellField {
                                name: GAS_MAP,
                                unit: "Pa",
                                components: 1,
                                values: &dp,
                            },
                            crate::output::field::CellField {
                                name: GAS_VECTORS,
                                unit: "m/s",
                                components: 3,
                                values: &vel,
                            },
                            crate::output::field::CellField {
                                name: "void fraction",
                                unit: "",
                                components: 1,
                                values: &eps,
                            },
                        ];
                        let extras = crate::output::frames::FrameExtras {
                            scalar: None,
                            gas: Some(crate::output::field::GasFrame {
                                grid: gas_cell_grid(gas),
                                fields: &fields,
                            }),
                        };
                        fw.frame_with(&self.world, &self.case.species, &extras)?;
                    }
                    None => fw.frame(&self.world, &self.case.species)?,
                }
            }
            if step.is_multiple_of(256) {
                bar.set_position(step);
            }
            if last {
                break if complete {
                    REASON_COMPLETE
                } else {
                    REASON_END_TIME
                };
            }
            self.integrate(&bar)?;
        };
        bar.finish_and_clear();
        if let Some(fw) = frames {
            fw.finish()?;
        }
        let session_wall = clock.elapsed().as_secs_f64();
        self.finish(session_wall, start_step, reason)
    }

    /// Gas log line (solver iterations and residuals since the last one,
    /// gas mass, pressure range) and a die centre-line profile.
    fn gas_observe(&mut self) -> Result<(), RunError> {
        let Some(gas) = &self.world.gas else {
            return Ok(());
        };
        if !gas.started {
            return Ok(());
        }
        let (n, its, max_its, res) = std::mem::take(&mut self.obs.gas_window);
        let g = &gas.grid;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for c in g.interior_cells() {
            if g.kind[c] == crate::cfd::grid::CellKind::Fluid {
                lo = lo.min(gas.p[c]);
                hi = hi.max(gas.p[c]);
            }
        }
        let p0 = gas.props.p0;
        self.log.line(&format!(
            "gas t = {:.6e} s: {n} gas steps, CG iterations mean {:.1} max {max_its}, max residual {res:.3e}; \
             p - p0 in [{:.3}, {:.3}] Pa; gas mass {:.9e} kg, outflow so far {:.3e} kg",
            self.world.time,
            if n > 0 { its as f64 / n as f64 } else { 0.0 },
            lo - p0,
            hi - p0,
            gas.mass(),
            gas.stats.outflow_mass,
        ))?;
        if let Some(die) = &self.case.die {
            let t = self.world.time;
            let x = [
                0.5 * (die.min.x + die.max.x),
                0.0,
                if g.ndim == 3 {
                    0.5 * (die.min.z.max(g.origin[2])
                        + die.max.z.min(g.origin[2] + g.n[2] as f64 * g.h))
                } else {
                    g.origin[2]
                },
            ];
            for j in 0..g.n[1] {
                let y = g.origin[1] + (j as f64 + 0.5) * g.h;
                if let Some(c) = g.locate([x[0], y, x[2]])
                    && g.kind[c] == crate::cfd::grid::CellKind::Fluid
                {
                    let u = gas.cell_velocity(c);
                    self.obs
                        .gas_profiles
                        .push([t, y, gas.p[c] - p0, u[1], gas.eps[c]]);
                }
            }
        }
        Ok(())
    }

    fn integrate(&mut self, bar: &indicatif::ProgressBar) -> Result<(), RunError> {
        let r = self.stepper.integrate(&mut self.world);
        self.stepped(r, bar)
    }

    /// The forces and the move of one step with nothing between them.
    fn forces_and_move(&mut self, bar: &indicatif::ProgressBar) -> Result<(), RunError> {
        let r = self.stepper.forces_and_move(&mut self.world);
        self.stepped(r, bar)
    }

    /// A step's end: its error, if any, logged and returned.
    fn stepped(
        &mut self,
        r: Result<(), StepError>,
        bar: &indicatif::ProgressBar,
    ) -> Result<(), RunError> {
        if let Err(e) = r {
            self.log.line(&format!("error: {e}"))?;
            bar.abandon();
            return Err(e.into());
        }
        Ok(())
    }

    /// Handle Ctrl-C or the test stop: checkpoint and report.
    fn interrupted(
        &mut self,
        opts: &RunOptions,
        first: bool,
        start_stage: Stage,
        start_step: u64,
        clock: Instant,
        bar: &indicatif::ProgressBar,
    ) -> Result<Option<RunOutcome>, RunError> {
        let step = self.world.step;
        let test_stop = opts.stop_after_steps.is_some_and(|s| {
            !first && step >= s && !(self.obs.stage == start_stage && step <= start_step)
        });
        if !(INTERRUPTED.load(Ordering::Relaxed) || test_stop) {
            return Ok(None);
        }
        self.checkpoint(clock.elapsed().as_secs_f64())?;
        self.log.line(&format!(
            "interrupted while {} at step {step} (t = {:.6e} s); continue with `diefill resume {}`",
            self.obs.stage.name(),
            self.world.time,
            self.dir.display()
        ))?;
        bar.abandon();
        Ok(Some(RunOutcome::Interrupted { step }))
    }

    /// End of settling: colour bands, clock back to zero, the filling
    /// walls, and the settled bed saved for this run and for sharing.
    fn finish_settling(&mut self, speed: f64, capped: bool) -> Result<(), RunError> {
        let settle = self.case.settle.clone().expect("settling needs [settle]");
        let steps = self.world.step;
        let time = self.world.time;
        if capped {
            self.log.line(&format!(
                "warning: settling stopped at the cap of {time:.4e} s ({steps} steps) with mean speed {speed:.3e} m/s > {:.1e} m/s",
                settle.rest_speed
            ))?;
        } else {
            self.log.line(&format!(
                "settled after {time:.4e} s ({steps} steps): mean speed {speed:.3e} m/s"
            ))?;
        }
        let p = &mut self.world.particles;
        let nb = settle.bands;
        if nb > 0 && !p.is_empty() {
            let (lo, hi) = p
                .pos
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(x.get(1)), b.max(x.get(1)))
                });
            let h = (hi - lo).max(f64::MIN_POSITIVE);
            for (b, x) in p.band.iter_mut().zip(&p.pos) {
                *b = (((x.get(1) - lo) / h * nb as f64) as u32).min(nb - 1);
            }
        }
        let slab = self
            .case
            .periodic
            .filter(|q| q.axis == 2)
            .map(|q| q.max - q.min);
        let bed = crate::analysis::bed::measure(&self.world.particles, slab);
        if let Some(b) = &bed {
            self.log.line(&format!(
                "settled bed: void fraction {:.4}, bulk density {:.2} kg/m³ ({} particles in the central window)",
                b.void_fraction, b.bulk_density, b.particles_in_window
            ))?;
        }
        self.obs.settle = Some(checkpoint::SettleReport {
            time_s: time,
            steps,
            mean_speed_m_s: speed,
            capped,
            reused: false,
            bed,
        });
        install_filling_walls(&mut self.world, &self.case);
        self.obs.stage = Stage::Filling;
        let ck = Checkpoint {
            format_version: FORMAT_VERSION,
            case_hash: self.case_hash.clone(),
            world: D::wrap(self.world.clone()),
            trace_len: 0,
            die_mass_len: 0,
            wall_time_s: 0.0,
            observer_state: self.obs.clone(),
        };
        let p = self.dir.join("checkpoints").join("settled.ckpt");
        io(&p, checkpoint::save(&p, &ck))?;
        if let Some(dir) = &self.bed_cache {
            let shared = dir.join(format!("{}.ckpt", bed_key(&self.case)));
            let r = fs::create_dir_all(dir).and_then(|_| checkpoint::save(&shared, &ck));
            match r {
                Ok(()) => self
                    .log
                    .line(&format!("settled bed shared as {}", shared.display()))?,
                Err(e) => self.log.line(&format!(
                    "warning: could not share the settled bed in {}: {e}",
                    dir.display()
                ))?,
            }
        }
        Ok(())
    }

    fn checkpoint(&mut self, session_wall: f64) -> Result<(), RunError> {
        let trace_len = io(&self.dir, self.trace.sync())?;
        let die_mass_len = match &mut self.die {
            Some(d) => io(&self.dir, d.sync())?,
            None => 0,
        };
        let ck = Checkpoint {
            format_version: FORMAT_VERSION,
            case_hash: self.case_hash.clone(),
            world: D::wrap(self.world.clone()),
            trace_len,
            die_mass_len,
            wall_time_s: self.wall_before + session_wall,
            observer_state: self.obs.clone(),
        };
        let p = self.dir.join("checkpoints").join("latest.ckpt");
        io(&p, checkpoint::save(&p, &ck))
    }

    fn finish(
        mut self,
        session_wall: f64,
        start_step: u64,
        reason: &str,
    ) -> Result<RunOutcome, RunError> {
        io(&self.dir, self.trace.sync())?;
        if let Some(d) = &mut self.die {
            io(&self.dir, d.sync())?;
        }
        let w = &self.world;
        let wall = self.wall_before + session_wall;
        let n = w.particles.len();
        let steps = w.step;
        // Settling steps count towards this run's throughput only when
        // this run did the settling.
        let settle_steps = self
            .obs
            .settle
            .filter(|s| !s.reused)
            .map(|s| s.steps)
            .unwrap_or(0);
        let mut s = Map::new();
        s.insert("particles".into(), json!(n));
        s.insert("steps".into(), json!(steps));
        s.insert("dt_s".into(), json!(w.dt));
        s.insert("rayleigh_dt_s".into(), json!(w.rayleigh_dt));
        s.insert("end_time_s".into(), json!(w.time));
        s.insert("stop_reason".into(), json!(reason));
        s.insert("wall_time_s".into(), json!(wall));
        s.insert(
            "particle_steps_per_s".into(),
            json!(if wall > 0.0 {
                n as f64 * (steps + settle_steps) as f64 / wall
            } else {
                0.0
            }),
        );
        s.insert("neighbour_rebuilds".into(), json!(w.neighbours.rebuilds));
        s.insert("kinetic_energy_j".into(), json!(w.kinetic_energy()));
        s.insert("mean_speed_m_s".into(), json!(w.mean_speed()));
        s.insert("state_digest".into(), json!(w.state_digest()));
        if let Some(st) = &self.obs.settle {
            s.insert("settle_time_s".into(), json!(st.time_s));
            s.insert("settle_steps".into(), json!(st.steps));
            s.insert("settle_mean_speed_m_s".into(), json!(st.mean_speed_m_s));
            s.insert("settle_capped".into(), json!(st.capped));
            s.insert("settle_reused".into(), json!(st.reused));
        }
        let mut files: Vec<(String, String)> = vec![];
        if let Some(gas) = &w.gas {
            let g = &gas.grid;
            s.insert("gas_cells".into(), json!(g.n[0] * g.n[1] * g.n[2]));
            s.insert("gas_cell_size_m".into(), json!(g.h));
            s.insert("gas_coupling_interval".into(), json!(gas.interval));
            s.insert("gas_dt_s".into(), json!(gas.interval as f64 * w.dt));
            s.insert("gas_steps".into(), json!(gas.stats.steps));
            s.insert(
                "gas_solver_iterations_mean".into(),
                json!(gas.stats.iterations as f64 / gas.stats.steps.max(1) as f64),
            );
            s.insert(
                "gas_solver_iterations_max".into(),
                json!(gas.stats.max_iterations),
            );
            s.insert(
                "gas_solver_max_residual".into(),
                json!(gas.stats.max_residual),
            );
            s.insert(
                "gas_solver_unconverged".into(),
                json!(gas.stats.unconverged),
            );
            if !self.obs.gas_profiles.is_empty() {
                let mut t = String::from("time_s,y_m,p_minus_p0_pa,uy_m_s,void_fraction\n");
                for r in &self.obs.gas_profiles {
                    let _ = writeln!(
                        t,
                        "{},{},{},{},{}",
                        num(r[0]),
                        num(r[1]),
                        num(r[2]),
                        num(r[3]),
                        num(r[4])
                    );
                }
                files.push(("gas_profiles.csv".into(), t));
            }
        } else {
            s.insert("gas_cells".into(), json!(0));
        }
        if let (Some(die_box), Some(initial)) = (&self.case.die, &self.obs.initial) {
            let mut views = vec![];
            views_from(&w.particles, &mut views);
            let cfg = AnalysisConfig::default();
            let rec = FillRecord {
                species: &self.case.species,
                die: *die_box,
                dimension_2d: self.case.dimension == Dimension::Two,
                periodic_z: self.case.periodic.is_some_and(|q| q.axis == 2),
                gravity: w.gravity.length(),
                gas: self.case.gas.as_ref().filter(|g| g.enabled).map(|g| {
                    (
                        crate::analysis::air_sensitivity::gas_density(
                            g.pressure,
                            g.molar_mass,
                            g.temperature,
                        ),
                        g.viscosity,
                    )
                }),
                bed: self.obs.settle.as_ref().and_then(|st| st.bed.as_ref()),
                initial,
                final_state: &views,
                samples: &self.obs.species_samples,
                shoe_velocity: shoe_velocity(&self.case),
                concentration: self.obs.concentration.as_ref(),
                config: &cfg,
            };
            let (m, f) = summarise(&rec);
            s.extend(m);
            files.extend(f);
        }
        let summary = Value::Object(s);

        let mut table = String::from("stage timings (this session):\n");
        let t = self.stepper.timings;
        let total: f64 = t.rows().iter().map(|r| r.1.as_secs_f64()).sum();
        for (name, d) in t.rows() {
            table.push_str(&format!(
                "  {name:<22} {:>10.3} s {:>6.1} %\n",
                d.as_secs_f64(),
                100.0 * d.as_secs_f64() / total.max(1e-12)
            ));
        }
        table.push_str(&format!(
            "  {:<22} {:>10.3} s (from step {start_step})",
            "session wall time", session_wall
        ));
        self.log.line(&table)?;
        self.log.line(&format!(
            "finished {}: {reason} at t = {:.6e} s after {steps} filling steps; {} neighbour rebuilds; {:.3e} particle-steps/s",
            now_rfc3339(),
            w.time,
            w.neighbours.rebuilds,
            summary["particle_steps_per_s"].as_f64().unwrap_or(0.0)
        ))?;

        let final_ck = Checkpoint {
            format_version: FORMAT_VERSION,
            case_hash: self.case_hash.clone(),
            world: D::wrap(self.world.clone()),
            trace_len: 0,
            die_mass_len: 0,
            wall_time_s: wall,
            observer_state: self.obs.clone(),
        };
        let p = self.dir.join("checkpoints").join("final.ckpt");
        io(&p, checkpoint::save(&p, &final_ck))?;
        for (name, text) in &files {
            let p = self.dir.join(name);
            io(&p, write_atomic(&p, text.as_bytes()))?;
        }
        let sp = self.dir.join("summary.json");
        io(
            &sp,
            write_atomic(
                &sp,
                serde_json::to_string_pretty(&summary)
                    .expect("summary serialises")
                    .as_bytes(),
            ),
        )?;
        self.manifest.end_time = Some(now_rfc3339());
        write_manifest(&self.dir, &self.manifest)?;
        crate::output::plot::write_plots(&self.dir)?;
        io(&self.dir, crate::output::report::write_report(&self.dir))?;
        Ok(RunOutcome::Finished(summary))
    }
}

/// The stop rule of scenarios.md step 5: after `not_before`, the die mass
/// grew by less than one (smallest) particle's mass over the last `window`
/// and the particles in the die are at rest. An empty die counts as
/// complete only after five windows (nothing is flowing at all).
fn filling_complete(
    samples: &[(f64, f64)],
    stop: &crate::case::StopSpec,
    sample_dt: f64,
    min_mass: f64,
    now: &DieContents,
) -> bool {
    let Some(&(t, m)) = samples.last() else {
        return false;
    };
    if t < stop.not_before + stop.window {
        return false;
    }
    let back = ((stop.window / sample_dt).round() as usize).max(1);
    if samples.len() <= back {
        return false;
    }
    let (_, m_then) = samples[samples.len() - 1 - back];
    if m - m_then >= min_mass || now.mean_speed > stop.die_rest_speed {
        return false;
    }
    m > 0.0 || t >= stop.not_before + 5.0 * stop.window
}

/// One trace.csv row for particle `i` at the current time (velocities
/// synchronised with positions).
fn trace_row<D: Dim>(w: &World<D>, i: usize, row: &mut String) {
    use std::fmt::Write as _;
    let p = &w.particles;
    let x = D::to3(p.pos[i]);
    let v = D::to3(w.synchronised_velocity(i));
    let om = D::ang_to3(w.synchronised_spin(i));
    let f = D::to3(p.force[i]);
    let g = D::to3(p.fluid_force[i]);
    let _ = write!(row, "{:e},{}", w.time, p.id[i]);
    for a in [x, v, om, f, g] {
        let _ = write!(row, ",{:e},{:e},{:e}", a.x, a.y, a.z);
    }
}

/// Name of the gas pressure field in pictures and ParaView files.
const GAS_MAP: &str = "p - p0";
/// Name of the gas velocity field.
const GAS_VECTORS: &str = "gas velocity";

/// The gas phase of the filling stage (monolayer depth = mean diameter).
fn new_gas<D: Dim>(case: &Case, spec: &crate::case::GasSpec, w: &World<D>) -> crate::cfd::GasPhase {
    let r = &w.particles.radius;
    let mean_d = if r.is_empty() {
        spec.cell_size
    } else {
        2.0 * r.iter().sum::<f64>() / r.len() as f64
    };
    crate::cfd::GasPhase::new(case, spec, mean_d, w.dt)
}

/// log.txt line describing the gas grid and step.
fn describe_gas(gas: &crate::cfd::GasPhase, dt: f64) -> String {
    let g = &gas.grid;
    let mut counts = std::collections::BTreeMap::new();
    for c in g.interior_cells() {
        *counts.entry(format!("{:?}", g.kind[c])).or_insert(0usize) += 1;
    }
    let kinds: Vec<String> = counts.iter().map(|(k, n)| format!("{n} {k}")).collect();
    format!(
        "gas: {}×{}×{} cells of {:.4e} m ({}), gas step {:.4e} s = {} DEM steps{}, start at t = {:.4e} s",
        g.n[0],
        g.n[1],
        g.n[2],
        g.h,
        kinds.join(", "),
        gas.interval as f64 * dt,
        gas.interval,
        if gas.punch.is_some() {
            ", suction punch layers"
        } else {
            ""
        },
        gas.start_time
    )
}

/// The output grid of the gas's interior cells.
fn gas_cell_grid(gas: &crate::cfd::GasPhase) -> crate::output::field::CellGrid {
    let g = &gas.grid;
    crate::output::field::CellGrid {
        origin: g.origin,
        cell_size: g.h,
        cells: g.n,
    }
}
