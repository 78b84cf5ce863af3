//! `diefill sweep`: expand and check the sweep, run it here (`--jobs`) or
//! on MPI ranks (`--mpi`), print where the results are.

use super::{CliError, install_interrupt_handler};
use crate::sweep::{self, SweepOutcome, local::LocalOptions};
use std::path::{Path, PathBuf};

pub fn command(
    file: &Path,
    out: Option<PathBuf>,
    opts: LocalOptions,
    mpi: bool,
    aggregate_only: bool,
) -> Result<i32, CliError> {
    if opts.jobs == 0 {
        return Err(CliError::Usage("--jobs: must be at least 1".into()));
    }
    if opts.threads == Some(0) {
        return Err(CliError::Usage("--threads: must be at least 1".into()));
    }
    let plan = sweep::load(file)?;
    let out = out.unwrap_or_else(|| PathBuf::from("sweeps").join(&plan.name));
    if aggregate_only {
        let outcome = sweep::aggregate_only(&plan, &out)?;
        return Ok(print(&outcome, &out));
    }
    install_interrupt_handler();
    if mpi {
        return mpi_command(&plan, &out, opts.threads);
    }
    let outcome = sweep::run_local(&plan, &out, opts)?;
    let code = print(&outcome, &out);
    if opts.part.is_some() {
        // One task of a job array: its own runs decide.
        let t = &outcome.tally;
        return Ok(if t.failed.is_empty() && !t.interrupted {
            0
        } else {
            1
        });
    }
    Ok(code)
}

#[cfg(feature = "mpi")]
fn mpi_command(plan: &sweep::Sweep, out: &Path, threads: Option<usize>) -> Result<i32, CliError> {
    match sweep::mpi::run(plan, out, threads)? {
        Some(outcome) => Ok(print(&outcome, out)),
        None => Ok(0),
    }
}

#[cfg(not(feature = "mpi"))]
fn mpi_command(_: &sweep::Sweep, _: &Path, _: Option<usize>) -> Result<i32, CliError> {
    Err(CliError::Usage(
        "--mpi: this diefill was built without MPI support; build it with \
         `cargo build --release --features mpi` (needs Open MPI and libclang), \
         or run the sweep here with --jobs N"
            .into(),
    ))
}

/// `--part K/N` → (K, N) with 1 ≤ K ≤ N.
pub fn parse_part(text: Option<&str>) -> Result<Option<(usize, usize)>, CliError> {
    let Some(t) = text else {
        return Ok(None);
    };
    let bad = || {
        CliError::Usage(format!(
            "--part: '{t}' must be K/N with 1 <= K <= N, e.g. --part 3/10 (with Slurm: --part $((SLURM_ARRAY_TASK_ID + 1))/$SLURM_ARRAY_TASK_COUNT)"
        ))
    };
    let (k, n) = t.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok(Some((k, n)))
}

/// Print the outcome; the exit code: 0 when every run has results.
fn print(o: &SweepOutcome, out: &Path) -> i32 {
    println!(
        "sweep: {} of {} runs have results ({} finished now, {} failed){}",
        o.finished,
        o.total,
        o.tally.finished,
        o.tally.failed.len(),
        if o.tally.interrupted {
            "; interrupted"
        } else {
            ""
        }
    );
    for (run, e) in &o.tally.failed {
        println!("  failed: {run}: {e}");
    }
    for (label, vc, alpha) in &o.fits {
        println!("  critical velocity [{label}]: v_c = {vc:.4e} m/s, α = {alpha:.3}");
    }
    println!("  results: {}", out.join("results.csv").display());
    println!("  report:  {}", out.join("report.html").display());
    if o.finished < o.total {
        println!(
            "  to continue: rerun the same command (finished runs are kept, interrupted ones resume)"
        );
        1
    } else {
        0
    }
}
