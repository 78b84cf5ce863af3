//! A sweep farmed to MPI ranks (`mpirun -np K diefill sweep SWEEP.toml --mpi`).
//!
//! Every rank expands the same sweep file (the expansion is deterministic).
//! Rank 0 checks the sweep directory, then hands out runs dynamically,
//! longest expected first, with the same [`Scheduler`] as a local sweep
//! (runs sharing a settled bed wait for the one that settles it); it also
//! runs cases itself on a second thread, so no rank is only a dispatcher.
//! Each run writes its own run directory; when every rank has stopped,
//! rank 0 writes the aggregate.
//!
//! The ranks must see the sweep directory at the same path (a shared
//! filesystem). Only rank 0's main thread calls MPI (threading level
//! "funneled").
//!
//! Messages are `u64` arrays with one tag: a worker sends
//! `[run, outcome]` when it is ready for work (`run` = `u64::MAX` on its
//! first request); rank 0 answers `[run, state]`, or `[u64::MAX, 0]` to
//! stop.

use super::local::{self, Ended, Scheduler, Tally, execute_logged, log_line};
use super::plan::Sweep;
use super::state::{self, RunState};
use super::{SweepError, SweepOutcome};
use mpi::traits::*;
use std::path::Path;
use std::sync::atomic::Ordering;
use std::sync::mpsc;
use std::time::Duration;

const TAG: i32 = 7;
const NONE: u64 = u64::MAX;

fn state_code(s: RunState) -> u64 {
    match s {
        RunState::Finished => 0,
        RunState::Resumable => 1,
        RunState::Fresh => 2,
    }
}

fn code_state(c: u64) -> RunState {
    match c {
        0 => RunState::Finished,
        1 => RunState::Resumable,
        _ => RunState::Fresh,
    }
}

fn ended_code(e: &Ended) -> u64 {
    match e {
        Ended::Finished(_) => 0,
        Ended::Interrupted => 1,
        Ended::Failed(_) => 2,
    }
}

/// Threads per rank: given, or this node's cores over the ranks on it
/// (Open MPI's `OMPI_COMM_WORLD_LOCAL_SIZE`, MPICH's `MPI_LOCALNRANKS`).
fn rank_threads(threads: Option<usize>) -> usize {
    let local = ["OMPI_COMM_WORLD_LOCAL_SIZE", "MPI_LOCALNRANKS"]
        .iter()
        .find_map(|k| std::env::var(k).ok()?.parse::<usize>().ok())
        .unwrap_or(1);
    local::threads_per_job(local, threads)
}

/// Run the sweep on all ranks; rank 0 returns the outcome, the others None.
pub fn run(
    sweep: &Sweep,
    out: &Path,
    threads: Option<usize>,
) -> Result<Option<SweepOutcome>, SweepError> {
    let (universe, _level) = mpi::initialize_with_threading(mpi::Threading::Funneled)
        .ok_or_else(|| SweepError::Failed("MPI could not be initialised".into()))?;
    let world = universe.world();
    let threads = rank_threads(threads);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| SweepError::Failed(format!("cannot start {threads} threads: {e}")))?;
    if world.rank() != 0 {
        serve_worker(&world, &pool, sweep, out);
        return Ok(None);
    }

    // Rank 0: check the directory; on an error, stop every worker first.
    let size = world.size() as usize;
    let states = match state::prepare(sweep, out) {
        Ok(s) => s,
        Err(e) => {
            stop_all(&world, size);
            return Err(e);
        }
    };
    let todo: Vec<usize> = (0..sweep.runs.len())
        .filter(|&i| states[i] != RunState::Finished)
        .collect();
    log_line(
        out,
        &format!(
            "sweep {}: {} runs, {} to do, on {size} MPI rank{} with {threads} thread{} each",
            sweep.name,
            sweep.runs.len(),
            todo.len(),
            if size == 1 { "" } else { "s" },
            if threads == 1 { "" } else { "s" }
        ),
    );
    let tally = schedule(&world, &pool, sweep, out, &states, todo);
    log_line(
        out,
        &format!(
            "sweep {}: {} finished, {} failed{}",
            sweep.name,
            tally.finished,
            tally.failed.len(),
            if tally.interrupted {
                ", interrupted"
            } else {
                ""
            }
        ),
    );
    super::outcome(sweep, out, tally).map(Some)
}

/// A worker rank: ask rank 0 for a run, run it, report how it ended and
/// ask again, until told to stop.
fn serve_worker(
    world: &mpi::topology::SimpleCommunicator,
    pool: &rayon::ThreadPool,
    sweep: &Sweep,
    out: &Path,
) {
    let root = world.process_at_rank(0);
    let mut report = [NONE, 0];
    loop {
        root.send_with_tag(&report[..], TAG);
        let (msg, _) = root.receive_vec_with_tag::<u64>(TAG);
        if msg[0] == NONE {
            return;
        }
        let i = msg[0] as usize;
        let label = format!("rank {}:", world.rank());
        let st = code_state(msg[1]);
        let ended = pool.install(|| execute_logged(sweep, i, st, out, None, &label, false));
        report = [i as u64, ended_code(&ended)];
    }
}

/// Answer each of the `size - 1` workers' first request with stop.
fn stop_all(world: &mpi::topology::SimpleCommunicator, size: usize) {
    let mut stopped = 1;
    while stopped < size {
        let (_msg, st) = world.any_process().receive_vec_with_tag::<u64>(TAG);
        world
            .process_at_rank(st.source_rank())
            .send_with_tag(&[NONE, 0][..], TAG);
        stopped += 1;
    }
}

/// Rank 0's scheduler: hand the runs `todo` out to the worker ranks and to
/// a worker thread of its own until every one has stopped; the tally of
/// how the runs ended.
fn schedule(
    world: &mpi::topology::SimpleCommunicator,
    pool: &rayon::ThreadPool,
    sweep: &Sweep,
    out: &Path,
    states: &[RunState],
    todo: Vec<usize>,
) -> Tally {
    let mut d = Dispatch {
        sweep,
        states,
        size: world.size() as usize,
        sched: Scheduler::new(sweep, todo, out),
        tally: Tally::default(),
        keys: vec![None; sweep.runs.len()],
        idle_remote: vec![],
        local_idle: true,
        local_stopped: false,
        remote_stopped: 0,
    };

    // Rank 0's own worker thread.
    let (to_local, local_rx) = mpsc::channel::<Option<(usize, RunState)>>();
    let (local_tx, from_local) = mpsc::channel::<(usize, Ended)>();
    std::thread::scope(|scope| {
        scope.spawn(move || {
            while let Ok(Some((i, st))) = local_rx.recv() {
                let ended =
                    pool.install(|| execute_logged(sweep, i, st, out, None, "rank 0:", false));
                if local_tx.send((i, ended)).is_err() {
                    break;
                }
            }
        });
        loop {
            d.receive_reports(world);
            while let Ok((i, ended)) = from_local.try_recv() {
                d.finish(i, &ended);
                d.local_idle = true;
            }
            let stopping = crate::simulation::INTERRUPTED.load(Ordering::Relaxed);
            // Hand out work, or stop idle workers once nothing is left.
            d.serve_remote(world, stopping);
            d.serve_local(&to_local, stopping);
            if d.local_stopped && d.remote_stopped + 1 == d.size {
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    });
    d.tally
}

/// Rank 0's bookkeeping of who is working on what.
struct Dispatch<'a> {
    sweep: &'a Sweep,
    states: &'a [RunState],
    /// Ranks in the world.
    size: usize,
    sched: Scheduler,
    tally: Tally,
    /// The settled bed each running run settles, if any.
    keys: Vec<local::Settles>,
    /// Worker ranks waiting for an answer.
    idle_remote: Vec<i32>,
    local_idle: bool,
    local_stopped: bool,
    remote_stopped: usize,
}

impl Dispatch<'_> {
    /// Record that run `i` ended and free the bed it settled.
    fn finish(&mut self, i: usize, ended: &Ended) {
        self.tally.record(&self.sweep.runs[i], ended);
        self.sched.done(self.keys[i].take());
    }

    /// Take every waiting worker message: record the run it reports, and
    /// note the worker as idle.
    fn receive_reports(&mut self, world: &mpi::topology::SimpleCommunicator) {
        while let Some(status) = world.any_process().immediate_probe_with_tag(TAG) {
            let (msg, _) = world
                .process_at_rank(status.source_rank())
                .receive_vec_with_tag::<u64>(TAG);
            if msg[0] != NONE {
                let ended = match msg[1] {
                    0 => Ended::Finished(Box::default()),
                    1 => Ended::Interrupted,
                    _ => Ended::Failed("see sweep.log and the run's log.txt".into()),
                };
                self.finish(msg[0] as usize, &ended);
            }
            self.idle_remote.push(status.source_rank());
        }
    }

    /// Give each idle worker rank a run, or stop it when none is left (or
    /// on an interrupt); the rest stay idle.
    fn serve_remote(&mut self, world: &mpi::topology::SimpleCommunicator, stopping: bool) {
        let mut still_idle = vec![];
        for r in std::mem::take(&mut self.idle_remote) {
            let next = if stopping {
                None
            } else {
                self.sched.next(self.sweep)
            };
            match next {
                Some((i, key)) => {
                    self.keys[i] = key;
                    world
                        .process_at_rank(r)
                        .send_with_tag(&[i as u64, state_code(self.states[i])][..], TAG);
                }
                None if stopping || self.sched.is_empty() => {
                    world.process_at_rank(r).send_with_tag(&[NONE, 0][..], TAG);
                    self.remote_stopped += 1;
                }
                None => still_idle.push(r),
            }
        }
        self.idle_remote = still_idle;
    }

    /// Likewise for rank 0's own worker thread.
    fn serve_local(&mut self, to_local: &mpsc::Sender<Option<(usize, RunState)>>, stopping: bool) {
        if !self.local_idle || self.local_stopped {
            return;
        }
        let next = if stopping {
            None
        } else {
            self.sched.next(self.sweep)
        };
        match next {
            Some((i, key)) => {
                self.keys[i] = key;
                self.local_idle = false;
                let _ = to_local.send(Some((i, self.states[i])));
            }
            None if stopping || self.sched.is_empty() => {
                let _ = to_local.send(None);
                self.local_stopped = true;
            }
            None => {}
        }
    }
}
