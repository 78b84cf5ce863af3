//! Running a sweep's pending runs on this machine, `jobs` at a time.
//!
//! Each job has its own rayon thread pool, so that `jobs × threads` stays
//! within the cores (by default threads = cores / jobs, at least one). Runs
//! start longest expected first (particles × time steps), so the sweep does
//! not end waiting for one long run started last. Runs that share a
//! settled bed (equal bed keys) deposit it once: the first to start settles
//! and writes the bed to the shared directory; the others of its key wait
//! until the bed is there (other runs go ahead meanwhile).
//!
//! The same [`Scheduler`] and [`execute`] serve the MPI farm.

use super::SweepError;
use super::plan::{PlannedRun, Sweep};
use super::state::{RunState, beds_dir, run_dir};
use crate::output::summary::{Summary, defined};
use crate::simulation::{self, INTERRUPTED, RunOptions, RunOutcome};
use std::collections::HashSet;
use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// How to run a sweep locally.
#[derive(Debug, Clone, Copy)]
pub struct LocalOptions {
    /// Runs at once.
    pub jobs: usize,
    /// Threads of each run (default: cores / jobs, at least 1).
    pub threads: Option<usize>,
    /// Stop every run (with a checkpoint, as if interrupted) after this
    /// many steps of its current stage — for testing resume.
    pub stop_after_steps: Option<u64>,
    /// Only part `k` of `n` (1-based): the runs at plan positions
    /// i ≡ k − 1 (mod n), for one task of a cluster job array.
    pub part: Option<(usize, usize)>,
}

/// Threads per job: the given count, or the cores split among the jobs.
pub fn threads_per_job(jobs: usize, threads: Option<usize>) -> usize {
    threads.unwrap_or_else(|| {
        let cores = std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1);
        (cores / jobs.max(1)).max(1)
    })
}

/// How one run ended.
#[derive(Debug)]
pub enum Ended {
    Finished(Box<Summary>),
    Interrupted,
    Failed(String),
}

/// Which pending run goes next, over one or more sweeps (a batch each:
/// `diefill reproduce` schedules all the sweeps of its chapters together,
/// so that no core idles at the end of each sweep). Pending runs are kept
/// longest expected first; a fresh run whose settled bed is neither in its
/// sweep's shared directory nor being settled by a running job becomes
/// that bed's settler.
#[derive(Debug)]
pub struct Scheduler {
    /// (batch, run index in that batch's sweep).
    pending: Vec<(usize, usize)>,
    /// Bed files being settled.
    settling: HashSet<PathBuf>,
    /// Each batch's shared bed directory.
    beds: Vec<PathBuf>,
}

/// The bed file a run settles, handed back to [`Scheduler::done`].
pub type Settles = Option<PathBuf>;

impl Scheduler {
    /// `todo`: indices into `sweep.runs` of the runs to do.
    pub fn new(sweep: &Sweep, todo: Vec<usize>, out: &Path) -> Scheduler {
        Scheduler::many(&[(sweep, todo, out)])
    }

    /// One batch per sweep: the sweep, the runs to do, its directory.
    pub fn many(batches: &[(&Sweep, Vec<usize>, &Path)]) -> Scheduler {
        let mut pending: Vec<(usize, usize)> = batches
            .iter()
            .enumerate()
            .flat_map(|(b, (_, todo, _))| todo.iter().map(move |&i| (b, i)))
            .collect();
        let cost = |&(b, i): &(usize, usize)| batches[b].0.runs[i].cost;
        // Longest first; ties in batch and plan order (the sort is stable).
        pending.sort_by(|x, y| cost(y).total_cmp(&cost(x)));
        Scheduler {
            pending,
            settling: HashSet::new(),
            beds: batches.iter().map(|(_, _, out)| beds_dir(out)).collect(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.pending.is_empty()
    }

    pub fn remaining(&self) -> usize {
        self.pending.len()
    }

    /// The next run of a single-sweep scheduler that can start now.
    pub fn next(&mut self, sweep: &Sweep) -> Option<(usize, Settles)> {
        self.next_of(&[sweep]).map(|(_, i, s)| (i, s))
    }

    /// The next (batch, run) that can start now, with the bed it settles.
    pub fn next_of(&mut self, sweeps: &[&Sweep]) -> Option<(usize, usize, Settles)> {
        let bed = |b: usize, i: usize| {
            sweeps[b].runs[i]
                .bed_key
                .as_ref()
                .map(|k| self.beds[b].join(format!("{k}.ckpt")))
        };
        let pos = self.pending.iter().position(|&(b, i)| match bed(b, i) {
            None => true,
            Some(f) => !self.settling.contains(&f) || f.exists(),
        })?;
        let (b, i) = self.pending[pos];
        let settles = bed(b, i).filter(|f| !self.settling.contains(f) && !f.exists());
        self.pending.remove(pos);
        if let Some(f) = &settles {
            self.settling.insert(f.clone());
        }
        Some((b, i, settles))
    }

    /// A run has ended; `settled` is what [`Scheduler::next`] returned with it.
    pub fn done(&mut self, settled: Settles) {
        if let Some(f) = settled {
            self.settling.remove(&f);
        }
    }
}

/// Run (or resume) one planned run into its directory on the current
/// rayon pool. Failures are returned as text for the sweep log.
pub fn execute(
    run: &PlannedRun,
    state: RunState,
    out: &Path,
    stop_after_steps: Option<u64>,
) -> Ended {
    let dir = run_dir(out, &run.name);
    let opts = RunOptions {
        out: dir.clone(),
        force: true,
        progress: false,
        stop_after_steps,
        bed_cache: Some(beds_dir(out)),
        bed_cache_off: false,
        scenario_text: run.scenario_text.clone(),
    };
    let result = match state {
        RunState::Resumable => simulation::resume(&dir, &opts),
        _ => {
            // A directory left without a manifest (killed while being
            // created) cannot be replaced by `run --force`: clear it.
            if dir.exists() && !dir.join("manifest.json").exists() {
                let _ = std::fs::remove_dir_all(&dir);
            }
            simulation::run(&run.case, &opts)
        }
    };
    match result {
        Ok(RunOutcome::Finished(s)) => Ended::Finished(s),
        Ok(RunOutcome::Interrupted { .. }) => Ended::Interrupted,
        Err(e) => Ended::Failed(e.to_string()),
    }
}

/// [`execute`] run `i` of `sweep` on the current pool, with a line in
/// `sweep.log` before (`label`, and whether it settles the shared bed) and
/// after (how it ended and how long it took).
pub fn execute_logged(
    sweep: &Sweep,
    i: usize,
    state: RunState,
    out: &Path,
    stop_after_steps: Option<u64>,
    label: &str,
    settles: bool,
) -> Ended {
    let run = &sweep.runs[i];
    log_line(
        out,
        &format!(
            "{label} {} {}{}",
            if state == RunState::Resumable {
                "resuming"
            } else {
                "starting"
            },
            run.name,
            if settles {
                " (settles the shared bed)"
            } else {
                ""
            }
        ),
    );
    let t0 = Instant::now();
    let ended = execute(run, state, out, stop_after_steps);
    log_line(
        out,
        &format!(
            "{label} {}",
            ended_line(run, &ended, t0.elapsed().as_secs_f64())
        ),
    );
    ended
}

/// One line for the terminal and `sweep.log`.
pub fn ended_line(run: &PlannedRun, ended: &Ended, seconds: f64) -> String {
    match ended {
        Ended::Finished(s) => {
            let g = |x: Option<f64>| {
                defined(x)
                    .map(|x| format!("{x:.4e}"))
                    .unwrap_or_else(|| "–".into())
            };
            format!(
                "finished {} in {seconds:.1} s: M̄ = {} kg/s, M* = {}, δ = {}",
                run.name,
                g(s.mean_mass_flow_kg_s),
                g(s.m_star),
                g(s.fill_ratio)
            )
        }
        Ended::Interrupted => format!(
            "interrupted {} after {seconds:.1} s (checkpointed)",
            run.name
        ),
        Ended::Failed(e) => format!("FAILED {} after {seconds:.1} s: {e}", run.name),
    }
}

/// Append a line to `OUT/sweep.log` and print it on stderr.
pub fn log_line(out: &Path, line: &str) {
    eprintln!("{line}");
    let stamp = crate::output::manifest::now_rfc3339();
    if let Ok(mut f) = OpenOptions::new()
        .create(true)
        .append(true)
        .open(out.join("sweep.log"))
    {
        let _ = writeln!(f, "{stamp} {line}");
    }
}

/// What a sweep execution did.
#[derive(Debug, Default)]
pub struct Tally {
    pub finished: usize,
    pub failed: Vec<(String, String)>,
    pub interrupted: bool,
}

impl Tally {
    pub fn record(&mut self, run: &PlannedRun, ended: &Ended) {
        match ended {
            Ended::Finished(_) => self.finished += 1,
            Ended::Interrupted => self.interrupted = true,
            Ended::Failed(e) => self.failed.push((run.name.clone(), e.clone())),
        }
    }
}

/// Run every run whose state is not `Finished`, `opts.jobs` at a time.
pub fn run_pending(
    sweep: &Sweep,
    states: &[RunState],
    out: &Path,
    opts: LocalOptions,
) -> Result<Tally, SweepError> {
    let mut tallies = run_pending_many(&[Batch { sweep, states, out }], opts)?;
    Ok(tallies.pop().unwrap_or_default())
}

/// One sweep of a [`run_pending_many`]: its plan, its runs' states, its
/// directory.
#[derive(Debug, Clone, Copy)]
pub struct Batch<'a> {
    pub sweep: &'a Sweep,
    pub states: &'a [RunState],
    pub out: &'a Path,
}

/// Whether the run at plan position `i` belongs to `--part K/N` (every
/// N-th run from the K-th; all runs without a part).
pub fn in_part(i: usize, part: Option<(usize, usize)>) -> bool {
    part.is_none_or(|(k, n)| i % n == k - 1)
}

/// Run the pending runs of several sweeps together, `opts.jobs` at a time,
/// longest first over all of them; one tally per sweep.
pub fn run_pending_many(batches: &[Batch], opts: LocalOptions) -> Result<Vec<Tally>, SweepError> {
    let todos: Vec<Vec<usize>> = batches
        .iter()
        .map(|b| {
            (0..b.sweep.runs.len())
                .filter(|&i| b.states[i] != RunState::Finished)
                .filter(|&i| in_part(i, opts.part))
                .collect()
        })
        .collect();
    let total: usize = todos.iter().map(Vec::len).sum();
    let jobs = opts.jobs.clamp(1, total.max(1));
    let threads = threads_per_job(jobs, opts.threads);
    for (b, todo) in batches.iter().zip(&todos) {
        let n = b.sweep.runs.len();
        log_line(
            b.out,
            &if todo.is_empty() {
                format!(
                    "sweep {}: {n} runs, 0 to do (all finished); the aggregate is written anew",
                    b.sweep.name
                )
            } else {
                format!(
                    "sweep {}: {n} runs, {} to do ({} finished), {jobs} at a time with {threads} thread{} each",
                    b.sweep.name,
                    todo.len(),
                    n - todo.len(),
                    if threads == 1 { "" } else { "s" }
                )
            },
        );
    }
    let tallies: Vec<Mutex<Tally>> = batches.iter().map(|_| Mutex::default()).collect();
    if total == 0 {
        return Ok(tallies
            .into_iter()
            .map(|t| t.into_inner().unwrap())
            .collect());
    }
    let sweeps: Vec<&Sweep> = batches.iter().map(|b| b.sweep).collect();
    let sched = Mutex::new(Scheduler::many(
        &batches
            .iter()
            .zip(todos)
            .map(|(b, todo)| (b.sweep, todo, b.out))
            .collect::<Vec<_>>(),
    ));
    let wake = Condvar::new();
    let started = Mutex::new(0usize);
    let pools: Vec<rayon::ThreadPool> = (0..jobs)
        .map(|_| rayon::ThreadPoolBuilder::new().num_threads(threads).build())
        .collect::<Result<_, _>>()
        .map_err(|e| SweepError::Failed(format!("cannot start {threads} threads: {e}")))?;
    std::thread::scope(|scope| {
        for pool in &pools {
            scope.spawn(|| {
                loop {
                    let (b, i, settles) = {
                        let mut s = sched.lock().unwrap();
                        loop {
                            if INTERRUPTED.load(Ordering::Relaxed) || s.is_empty() {
                                return;
                            }
                            if let Some(next) = s.next_of(&sweeps) {
                                break next;
                            }
                            s = wake.wait_timeout(s, Duration::from_millis(200)).unwrap().0;
                        }
                    };
                    let batch = &batches[b];
                    let k = {
                        let mut n = started.lock().unwrap();
                        *n += 1;
                        *n
                    };
                    let ended = pool.install(|| {
                        execute_logged(
                            batch.sweep,
                            i,
                            batch.states[i],
                            batch.out,
                            opts.stop_after_steps,
                            &format!("[{k}/{total}]"),
                            settles.is_some(),
                        )
                    });
                    tallies[b]
                        .lock()
                        .unwrap()
                        .record(&batch.sweep.runs[i], &ended);
                    sched.lock().unwrap().done(settles);
                    wake.notify_all();
                }
            });
        }
    });
    Ok(tallies
        .into_iter()
        .map(|t| t.into_inner().unwrap())
        .collect())
}
