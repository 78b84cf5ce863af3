//! Parameter sweeps (`diefill sweep`): one base case, fields varied over
//! axes or listed points, replicates with their own seeds; every run in its
//! own run directory under the sweep directory, results aggregated there.
//!
//! - [`plan`]: the sweep file, expanded and validated into runs before
//!   anything runs;
//! - [`path`]: field paths (`powder[0].diameter`) set in a case's TOML;
//! - [`state`]: the sweep directory — which runs are finished, which can be
//!   resumed from a checkpoint, and refusing to mix in runs made from a
//!   different case (compared by the hash of the resolved case);
//! - [`local`]: running the pending runs, `jobs` at a time, each on its own
//!   thread pool, longest expected first, runs that share a settled bed
//!   waiting for the one that settles it;
//! - [`aggregate`]: results.csv / results.json, means and standard
//!   deviations over replicates, critical-velocity fits, plots and
//!   report.html;
//! - `mpi` (cargo feature `mpi`): the same runs farmed to MPI ranks.
//!
//! Results are deterministic: a run's results do not depend on which job or
//! rank ran it, on the thread count or on whether its settled bed was
//! shared, so the aggregate is bitwise the same however the sweep was run.
//! What does depend on the machine (wall time, throughput, whether a bed
//! was reused) goes to `timings.csv` only.

pub mod aggregate;
pub mod local;
#[cfg(feature = "mpi")]
pub mod mpi;
pub mod path;
pub mod plan;
pub mod report;
pub mod state;

use crate::case::CaseError;
use std::path::PathBuf;

pub use plan::{PlannedRun, Sweep, load};

/// Sweep failures; `exit_code` maps them to the interface's exit codes.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    #[error("{file}: {message}", file = .file.display())]
    Syntax { file: PathBuf, message: String },
    #[error("{file}: field '{field}': {what}", file = .file.display())]
    Invalid {
        file: PathBuf,
        field: String,
        what: String,
    },
    #[error(transparent)]
    Case(CaseError),
    #[error("{dir}: {what}", dir = .dir.display())]
    Directory { dir: PathBuf, what: String },
    #[error("{path}: {source}", path = .path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{0}")]
    Render(#[from] crate::output::render::RenderError),
    #[error("{0}")]
    Failed(String),
}

impl SweepError {
    pub fn exit_code(&self) -> i32 {
        match self {
            SweepError::Syntax { .. }
            | SweepError::Invalid { .. }
            | SweepError::Case(_)
            | SweepError::Directory { .. } => 2,
            _ => 1,
        }
    }
}

pub(crate) fn io<T>(path: &std::path::Path, r: std::io::Result<T>) -> Result<T, SweepError> {
    r.map_err(|source| SweepError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// What a sweep invocation did, for the command line.
#[derive(Debug)]
pub struct SweepOutcome {
    /// This invocation's runs.
    pub tally: local::Tally,
    /// Runs with results (this time or before) of all planned runs.
    pub finished: usize,
    pub total: usize,
    /// Critical-velocity fits (label, v_c, α) that succeeded.
    pub fits: Vec<(String, f64, f64)>,
    /// Every run's name and summary (None: no results yet).
    pub runs: Vec<(String, Option<crate::output::summary::Summary>)>,
}

/// Check the directory, run what is pending on this machine and write the
/// aggregate.
pub fn run_local(
    sweep: &Sweep,
    out: &std::path::Path,
    opts: local::LocalOptions,
) -> Result<SweepOutcome, SweepError> {
    let states = state::prepare(sweep, out)?;
    let tally = local::run_pending(sweep, &states, out, opts)?;
    outcome(sweep, out, tally)
}

/// Only (re)write the aggregate from the runs that are there (after a
/// cluster job array, or run directories gathered from several machines).
pub fn aggregate_only(sweep: &Sweep, out: &std::path::Path) -> Result<SweepOutcome, SweepError> {
    state::prepare(sweep, out)?;
    outcome(sweep, out, local::Tally::default())
}

/// Write the aggregate and say how the sweep stands.
pub fn outcome(
    sweep: &Sweep,
    out: &std::path::Path,
    tally: local::Tally,
) -> Result<SweepOutcome, SweepError> {
    let agg = aggregate::write(sweep, out)?;
    Ok(SweepOutcome {
        tally,
        finished: agg.results.iter().filter(|r| r.summary.is_some()).count(),
        total: sweep.runs.len(),
        fits: agg
            .fits
            .iter()
            .filter_map(|f| {
                f.fit
                    .as_ref()
                    .ok()
                    .map(|x| (f.label.clone(), x.v_c, x.alpha))
            })
            .collect(),
        runs: agg
            .results
            .iter()
            .map(|r| (r.run.name.clone(), r.summary.clone()))
            .collect(),
    })
}
