//! `diefill sweep`: expand and check the sweep, run it here (`--jobs`) or
//! on MPI ranks (`--mpi`), print where the results are. Also the default
//! case (`diefill run` without a case), which is a built-in two-run sweep,
//! and `diefill resume` of a sweep directory.

use super::{CliError, install_interrupt_handler};
use crate::output::summary::defined;
use crate::presets;
use crate::sweep::path::FieldPath;
use crate::sweep::{self, SweepOutcome, local::LocalOptions};
use std::path::{Path, PathBuf};

/// Field overrides from `--set`.
pub type Sets = [(FieldPath, toml::Value)];

pub fn command(
    file: &Path,
    sets: &Sets,
    out: Option<PathBuf>,
    opts: LocalOptions,
    mpi: bool,
    aggregate_only: bool,
    list: bool,
) -> Result<i32, CliError> {
    check_counts(&opts)?;
    let plan = sweep::plan::load_with(file, sets)?;
    let out = out.unwrap_or_else(|| PathBuf::from("sweeps").join(&plan.name));
    if list {
        print_plan(&plan, &out, opts.part);
        return Ok(0);
    }
    if aggregate_only {
        let outcome = sweep::aggregate_only(&plan, &out)?;
        return Ok(print(&outcome, &out, None));
    }
    install_interrupt_handler();
    if mpi {
        return mpi_command(&plan, &out, opts.threads);
    }
    let outcome = sweep::run_local(&plan, &out, opts)?;
    let code = print(&outcome, &out, None);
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

fn check_counts(opts: &LocalOptions) -> Result<(), CliError> {
    if opts.jobs == 0 {
        return Err(CliError::Usage("--jobs: must be at least 1".into()));
    }
    if opts.threads == Some(0) {
        return Err(CliError::Usage("--threads: must be at least 1".into()));
    }
    Ok(())
}

/// Jobs for a sweep whose runs can all go at once: one per core, at most
/// `runs`.
fn all_at_once(runs: usize) -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
        .min(runs)
        .max(1)
}

/// The default case: the built-in pair of runs (vacuum and air from one
/// settled bed), into `out` (default `runs/default-<UTC time>`).
pub fn default_case(
    sets: &Sets,
    out: Option<PathBuf>,
    threads: Option<usize>,
    force: bool,
    stop_after_steps: Option<u64>,
) -> Result<i32, CliError> {
    let file = PathBuf::from("preset:default");
    let plan = sweep::plan::parse_with(presets::DEFAULT_SWEEP, &file, sets)?;
    let out = out.unwrap_or_else(|| super::stamped_dir("runs", "default"));
    if force && out.join("sweep.json").exists() {
        std::fs::remove_dir_all(&out)
            .map_err(|e| CliError::Failure(format!("{}: cannot replace it: {e}", out.display())))?;
    }
    let opts = LocalOptions {
        jobs: all_at_once(plan.runs.len()),
        threads,
        stop_after_steps,
        part: None,
    };
    check_counts(&opts)?;
    eprintln!(
        "default case ({}): {} in vacuum and in air from one settled bed, into {}",
        plan.base,
        presets::DEFAULT_SUMMARY,
        out.display()
    );
    install_interrupt_handler();
    let outcome = sweep::run_local(&plan, &out, opts)?;
    Ok(print(&outcome, &out, Some(opts.jobs)))
}

/// `diefill resume DIR` of a sweep directory: the stored sweep, run again.
pub fn resume(dir: &Path, jobs: usize, threads: Option<usize>) -> Result<i32, CliError> {
    let opts = LocalOptions {
        jobs,
        threads,
        stop_after_steps: None,
        part: None,
    };
    check_counts(&opts)?;
    let plan = sweep::load(&dir.join("sweep.toml"))?;
    install_interrupt_handler();
    let outcome = sweep::run_local(&plan, dir, opts)?;
    Ok(print(&outcome, dir, Some(jobs)))
}

#[cfg(feature = "mpi")]
fn mpi_command(plan: &sweep::Sweep, out: &Path, threads: Option<usize>) -> Result<i32, CliError> {
    match sweep::mpi::run(plan, out, threads)? {
        Some(outcome) => Ok(print(&outcome, out, None)),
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

/// `--list`: the checked plan, one line per run in plan order; with
/// `--part K/N` only that part's runs (the header still counts the sweep).
fn print_plan(plan: &sweep::Sweep, out: &Path, part: Option<(usize, usize)>) {
    let beds: std::collections::BTreeSet<&str> = plan
        .runs
        .iter()
        .filter_map(|r| r.bed_key.as_deref())
        .collect();
    println!(
        "sweep {} (base {}): {} runs, {} replicate{} per point, {} settled bed{}; into {}",
        plan.name,
        plan.base,
        plan.runs.len(),
        plan.replicates,
        if plan.replicates == 1 { "" } else { "s" },
        beds.len(),
        if beds.len() == 1 { "" } else { "s" },
        out.display()
    );
    let runs: Vec<_> = plan
        .runs
        .iter()
        .enumerate()
        .filter(|(i, _)| sweep::local::in_part(*i, part))
        .map(|(_, r)| r)
        .collect();
    if let Some((k, n)) = part {
        println!(
            "  part {k}/{n}: {} of the {} runs",
            runs.len(),
            plan.runs.len()
        );
    }
    let total: f64 = runs.iter().map(|r| r.cost).sum();
    for r in runs {
        let bed = r
            .bed_key
            .as_deref()
            .map(|k| k[..12].to_string())
            .unwrap_or_else(|| "none".into());
        println!(
            "  {:<60} seed {:<6} {:>8} particles  {:>10.3e} particle-steps  bed {bed}",
            r.name,
            r.seed,
            r.case.particles.len(),
            r.cost
        );
    }
    println!(
        "  filling work at most {total:.3e} particle-steps (runs end earlier when the die is complete; settling not counted)"
    );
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

/// Largest sweep whose runs are listed one per line.
const LISTED_RUNS: usize = 12;

/// Print the outcome; the exit code: 0 when every run has results.
/// `resume_jobs`: how to continue, for sweeps resumed by directory.
fn print(o: &SweepOutcome, out: &Path, resume_jobs: Option<usize>) -> i32 {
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
    if o.runs.len() <= LISTED_RUNS {
        for (name, s) in &o.runs {
            match s {
                Some(s) => {
                    let g = |x: Option<f64>| {
                        defined(x)
                            .map(|x| format!("{x:.4e}"))
                            .unwrap_or_else(|| "–".into())
                    };
                    println!(
                        "  {name}: M̄ = {} kg/s, T̄ = {} s, M* = {}, δ = {}, regime {}",
                        g(s.mean_mass_flow_kg_s),
                        g(s.fill_time_s),
                        g(s.m_star).trim_end_matches("e0"),
                        g(s.fill_ratio),
                        s.regime.as_deref().unwrap_or("–")
                    );
                }
                None => println!("  {name}: no results yet"),
            }
        }
        let flow = |on: &str| {
            o.runs
                .iter()
                .find(|(n, _)| n.contains(on))
                .and_then(|(_, s)| defined(s.as_ref()?.mean_mass_flow_kg_s))
        };
        if o.runs.len() == 2
            && let (Some(v), Some(a)) = (flow("air.enabled=false"), flow("air.enabled=true"))
        {
            println!(
                "  in air the mean mass flow rate is {:.2} × that in vacuum",
                a / v
            );
        }
    }
    for (run, e) in &o.tally.failed {
        println!("  failed: {run}: {e}");
    }
    for (label, vc, alpha) in &o.fits {
        println!("  critical velocity [{label}]: v_c = {vc:.4e} m/s, α = {alpha:.3}");
    }
    println!("  results: {}", out.join("results.csv").display());
    println!("  report:  {}", out.join("report.html").display());
    if o.finished < o.total {
        match resume_jobs {
            Some(j) => println!(
                "  to continue: diefill resume {} --jobs {j} (finished runs are kept, interrupted ones resume)",
                out.display()
            ),
            None => println!(
                "  to continue: rerun the same command (finished runs are kept, interrupted ones resume)"
            ),
        }
        1
    } else {
        0
    }
}
