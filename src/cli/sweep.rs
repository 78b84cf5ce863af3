//! `diefill sweep`: expand and check the sweep, run it here (`--jobs`) or
//! on MPI ranks (`--mpi`), print where the results are.

use super::{CliError, install_interrupt_handler};
use crate::sweep::{self, SweepOutcome, local::LocalOptions};
use std::path::{Path, PathBuf};

pub fn command(
    file: &Path,
    out: Option<PathBuf>,
    jobs: usize,
    threads: Option<usize>,
    mpi: bool,
) -> Result<i32, CliError> {
    if jobs == 0 {
        return Err(CliError::Usage("--jobs: must be at least 1".into()));
    }
    if threads == Some(0) {
        return Err(CliError::Usage("--threads: must be at least 1".into()));
    }
    let plan = sweep::load(file)?;
    let out = out.unwrap_or_else(|| PathBuf::from("sweeps").join(&plan.name));
    install_interrupt_handler();
    if mpi {
        return mpi_command(&plan, &out, threads);
    }
    let outcome = sweep::run_local(&plan, &out, LocalOptions { jobs, threads })?;
    Ok(print(&outcome, &out))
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
