//! Running a case into a run directory, and resuming one.
//!
//! A run walks through up to two stages ([`driver`]). **Settling** (when
//! the case has `[settle]`, [`settling`]): every wall is held at its
//! t = 0 position and none is removed, until the bed is at rest; the
//! settled bed is colour-banded, saved, and shared with later runs whose
//! bed set-up is identical. **Filling**: the clock restarts at t = 0 with
//! the case's wall motions (shutter removed, shoe or punch moving), the
//! observers ([`observe`]) record the trace, the die contents, the
//! segregation, frames and the gas, and the run ends at `end_time` or when
//! the `[stop]` rule sees the die complete; [`finish`] writes the summary.
//!
//! Each step is: checkpoint (at its interval) → contact forces at t →
//! observers see positions and forces at t → integrate to t + Δt. A
//! checkpoint is taken before the forces of a step, when the state is
//! exactly (x(t), v(t − Δt/2), histories), so a resumed run repeats the same
//! arithmetic and continues bit for bit; the CSV files are truncated back
//! to their lengths at that checkpoint.

mod driver;
mod finish;
mod observe;
mod settling;

pub use settling::{RUN_RECORD, RunRecord, SettleReport, Stage};

use crate::case::{Case, CaseError, Dimension, load_case};
use crate::dem::dim::{Dim, Dim2, Dim3};
use crate::dem::step::Stepper;
use crate::dem::world::{StepError, World};
use crate::output::atomic::write_atomic;
use crate::output::checkpoint::{self, AnyWorld, Checkpoint, FORMAT_VERSION};
use crate::output::manifest::{Manifest, Session, now_rfc3339};
use driver::Driver;
use settling::{frozen, install_filling_walls};
use sha2::{Digest, Sha256};
use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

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
    Finished(Box<crate::output::summary::Summary>),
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

pub(crate) fn io<T>(path: &Path, r: std::io::Result<T>) -> Result<T, RunError> {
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

/// Run `case` (valid, as every `Case` is) into `opts.out`.
pub fn run(case: &Case, opts: &RunOptions) -> Result<RunOutcome, RunError> {
    match case.dimension {
        Dimension::Two => start(World::<Dim2>::from_case(case), case, opts),
        Dimension::Three => start(World::<Dim3>::from_case(case), case, opts),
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
    let observers = Driver::observers_from(dir, case, &world, None)?;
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
    let mut run = RunRecord::default();
    if let Some(settle) = &case.settle {
        let key = bed_key(case);
        let cached = opts
            .bed_cache_dir()
            .map(|d| d.join(format!("{key}.ckpt")))
            .filter(|p| p.exists())
            .and_then(|p| checkpoint::load(&p).ok().map(|c| (p, c)))
            .and_then(|(p, c)| {
                let rec = RunRecord::of(&c).ok()?;
                D::unwrap(c.world).map(|w| (p, w, rec))
            });
        match cached {
            Some((p, w, rec)) => {
                world = w;
                install_filling_walls(&mut world, case);
                run.settle = rec.settle.map(|r| SettleReport { reused: true, ..r });
                run.stage = Stage::Filling;
                log.line(&format!(
                    "reusing the settled bed {} (bed key {key})",
                    p.display()
                ))?;
                let ck = dir.join("checkpoints").join("settled.ckpt");
                io(&ck, fs::copy(&p, &ck).map(|_| ()))?;
            }
            None => {
                world.walls = frozen(&world.walls, &settle.absent_walls);
                run.stage = Stage::Settling;
                log.line(&format!("settling the bed (bed key {key})"))?;
            }
        }
    }
    let driver = Driver {
        world,
        stepper: Stepper::new(),
        case: case.clone(),
        dir: dir.clone(),
        log,
        run,
        observers,
        resumed: None,
        wall_before: 0.0,
        case_hash: hash_text(&resolved),
        manifest,
        bed_cache: opts.bed_cache_dir(),
        fused_steps: (0, 0),
    };
    on_pool(|| driver.drive(opts))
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
    match ck.world.clone() {
        AnyWorld::Two(w) => continue_from(w, ck, case, dir, opts),
        AnyWorld::Three(w) => continue_from(w, ck, case, dir, opts),
    }
}

fn continue_from<D: Dim + AnyDim>(
    world: World<D>,
    ck: Checkpoint,
    case: Case,
    dir: &Path,
    opts: &RunOptions,
) -> Result<RunOutcome, RunError> {
    let run = RunRecord::of(&ck).map_err(|e| RunError::Resume(dir.into(), e))?;
    let observers = Driver::observers_from(dir, &case, &world, Some(&ck))?;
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
        run.stage.name(),
        world.time,
        rayon::current_num_threads()
    ))?;
    let driver = Driver {
        world,
        stepper: Stepper::new(),
        case,
        dir: dir.into(),
        log,
        run,
        observers,
        wall_before: ck.wall_time_s,
        case_hash: ck.case_hash.clone(),
        resumed: Some(ck),
        manifest,
        bed_cache: opts.bed_cache_dir(),
        fused_steps: (0, 0),
    };
    on_pool(|| driver.drive(opts))
}

fn write_manifest(dir: &Path, m: &Manifest) -> Result<(), RunError> {
    let p = dir.join("manifest.json");
    let text = serde_json::to_string_pretty(m).expect("manifest serialises");
    io(&p, write_atomic(&p, text.as_bytes()))
}

/// Wraps and unwraps a world of either dimension for checkpoints.
pub(crate) trait AnyDim: Dim {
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
pub(crate) struct Log {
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
    pub fn line(&mut self, s: &str) -> Result<(), RunError> {
        let r = writeln!(self.file, "{s}");
        io(&self.path, r)
    }
}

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
