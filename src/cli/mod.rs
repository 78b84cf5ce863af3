//! Command line (docs/spec/interface.md §"Binary and commands"). Thin: parse
//! arguments, call the library, map errors to exit codes (0 success, 2
//! invalid input with nothing written, 1 failure during a run).

mod check;
mod reproduce;
mod sweep;

use crate::case::{Case, CaseError};
use crate::presets;
use crate::scenario;
use crate::simulation::{self, RunError, RunOptions, RunOutcome};
use crate::sweep::local::LocalOptions;
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};

#[derive(Parser, Debug)]
#[command(
    name = "diefill",
    version,
    about = "Coupled DEM/CFD simulation of powder die filling"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a case (a TOML file, a preset name or a particles deck of the original program); without CASE, the built-in default case.
    Run(RunArgs),
    /// Validate a case and print derived quantities; writes nothing.
    Check { case: String },
    /// Convert the original program's decks into a case file (TOML on stdout).
    Import {
        /// The particles deck (set-up, generation, settling, `save`).
        particles: PathBuf,
        /// The gas table (default: `flowdata` beside the filling deck, or beside the particles deck).
        #[arg(long, value_name = "FLOWDATA")]
        gas: Option<PathBuf>,
        /// The filling deck (`restart`, `awall`, `gas`, cycles).
        #[arg(long, value_name = "FILLING_DECK")]
        filling: Option<PathBuf>,
    },
    /// List the built-in cases.
    Presets,
    /// Print a built-in case as a complete TOML file.
    Preset {
        name: String,
        /// Print the expanded explicit-level case (walls, particles) instead of the scenario.
        #[arg(long)]
        explicit: bool,
    },
    /// Continue an interrupted run (or sweep directory) from its last checkpoint(s).
    Resume {
        dir: PathBuf,
        #[arg(long)]
        threads: Option<usize>,
        /// Runs at once, when DIR is a sweep directory.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        #[arg(long, hide = true)]
        stop_after_steps: Option<u64>,
    },
    /// Run a parameter sweep (a base case and fields to vary): one run directory per run,
    /// results.csv/json, fits, plots and report.html at the sweep root. Rerun to continue.
    Sweep {
        file: PathBuf,
        /// Sweep directory (default: sweeps/<sweep name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at once on this machine.
        #[arg(long, default_value_t = 1)]
        jobs: usize,
        /// Threads per run (default: cores / jobs).
        #[arg(long)]
        threads: Option<usize>,
        /// Farm the runs to MPI ranks (under mpirun; needs a build with `--features mpi`).
        #[arg(long)]
        mpi: bool,
        /// Set a field of the base case: PATH=VALUE (repeatable; the axes are applied after).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Run only part K of N of the runs (1-based; for one task of a cluster job array).
        #[arg(long, value_name = "K/N")]
        part: Option<String>,
        /// Run nothing; write the aggregate (results, fits, plots, report) from the runs there.
        #[arg(long)]
        aggregate_only: bool,
        /// Check the sweep and list its runs (name, seed, particles, steps, bed); write nothing.
        #[arg(long)]
        list: bool,
        /// Stop every run with a checkpoint after this many steps (for testing resume).
        #[arg(long, hide = true)]
        stop_after_steps: Option<u64>,
    },
    /// Regenerate the reference study's chapters 3–8 (docs/spec/scenarios.md A–F) as built-in sweeps,
    /// with one report per chapter. Rerun the same command to continue.
    Reproduce {
        /// Chapters: ch3 ch4 ch5 ch6 ch7 ch8, or all (default).
        chapters: Vec<String>,
        /// quick (about an hour for all on 2 cores; every reduction stated) or full (the study's own sets).
        #[arg(long, default_value = "quick")]
        fidelity: String,
        /// Output directory (default: reproduce/<fidelity>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at once (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Threads per run (default: cores / jobs).
        #[arg(long)]
        threads: Option<usize>,
        /// List the chapters' sweeps and runs; write nothing.
        #[arg(long)]
        list: bool,
        /// Print the built-in sweep files of the chosen chapters (TOML); write nothing.
        #[arg(long)]
        print: bool,
        /// Run nothing; write the chapter reports from the runs there.
        #[arg(long)]
        report_only: bool,
        #[arg(long, hide = true)]
        stop_after_steps: Option<u64>,
    },
    /// Print the case-file reference (every key, unit, default, allowed values) as Markdown.
    Reference,
    /// Run the physics verification suite; prints a table, exit 1 on any failure.
    Validate {
        /// The short version of every check (what `cargo test` runs).
        #[arg(long)]
        quick: bool,
    },
    /// Run the sc_settle throughput benchmark (shared/bench/sc_settle.md); prints one JSON object.
    Bench {
        /// Spatial dimension: 3 (cubic lattice of spheres) or 2 (square lattice of discs).
        #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u8).range(2..=3))]
        dim: u8,
        /// About this many particles; the lattice has n = round(N^(1/dim)) per side.
        #[arg(long, default_value_t = 10_648)]
        particles: usize,
        #[arg(long, default_value_t = 1000)]
        steps: u64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Flowing variant: the block in a box twice as wide, spreading, with frequent neighbour rebuilds.
        #[arg(long)]
        flow: bool,
        /// Initial velocity scale v0 in m/s (default 0.01, or 1.0 with --flow).
        #[arg(long)]
        v0: Option<f64>,
        /// Also rebuild the neighbour lists every K steps (LIGGGHTS `neigh_modify every K check no`).
        #[arg(long, value_name = "K")]
        rebuild_every: Option<u64>,
    },
}

/// The arguments of `diefill run`.
#[derive(clap::Args, Debug)]
struct RunArgs {
    case: Option<String>,
    /// With a particles deck: the gas table (default: `flowdata` beside the filling deck, or beside the particles deck).
    #[arg(long, value_name = "FLOWDATA")]
    gas: Option<PathBuf>,
    /// With a particles deck: the filling deck that restarts from its saved state.
    #[arg(long, value_name = "FILLING_DECK")]
    filling: Option<PathBuf>,
    /// Run directory (default: runs/<case name>-<UTC time>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Replace an existing run directory.
    #[arg(long)]
    force: bool,
    /// Directory of shared settled beds (default: .settled-beds beside the run directory).
    #[arg(long)]
    beds: Option<PathBuf>,
    /// Always settle the bed afresh and do not share it.
    #[arg(long)]
    no_bed_cache: bool,
    /// Set a field of the case: PATH=VALUE, e.g. --set shoe.velocity=0.2 (repeatable).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    sets: Vec<String>,
    /// Stop with a checkpoint after this many steps (for testing resume).
    #[arg(long, hide = true)]
    stop_after_steps: Option<u64>,
}

/// Entry point; returns the process exit code.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    match dispatch(cli.command) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    }
}

/// Errors of the command line, with their exit codes.
#[derive(Debug, thiserror::Error)]
enum CliError {
    #[error(transparent)]
    Run(#[from] RunError),
    #[error(transparent)]
    Case(#[from] CaseError),
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    #[error("{0}")]
    Usage(String),
    #[error("{0}")]
    Failure(String),
    #[error(transparent)]
    Import(#[from] crate::import::ImportError),
}

impl CliError {
    fn exit_code(&self) -> i32 {
        match self {
            CliError::Run(e) => e.exit_code(),
            CliError::Sweep(e) => e.exit_code(),
            CliError::Case(_) | CliError::Usage(_) => 2,
            CliError::Failure(_) => 1,
            CliError::Import(_) => 2,
        }
    }
}

/// A loaded case: the explicit case, the scenario text it came from (if
/// scenario level), the path used in messages and a short name for default
/// run directories.
struct LoadedCase {
    case: Case,
    text: String,
    scenario_text: Option<String>,
    file: PathBuf,
    name: String,
}

/// Load a case file of either level, or a built-in case by name.
fn load(spec: &str) -> Result<LoadedCase, CliError> {
    load_with(spec, None, None)
}

/// [`load`], where a particles deck (see `import::is_deck`) is imported in
/// memory with its gas table and filling deck.
fn load_with(
    spec: &str,
    gas: Option<PathBuf>,
    filling: Option<PathBuf>,
) -> Result<LoadedCase, CliError> {
    let path = Path::new(spec);
    if path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        if crate::import::is_deck(path, &text) {
            let src = crate::import::Sources {
                particles: path.to_path_buf(),
                filling,
                gas,
            };
            let text = crate::import::import(&src)?;
            return Ok(LoadedCase {
                case: crate::case::parse_case(&text, path)?,
                text,
                scenario_text: None,
                file: path.to_path_buf(),
                name: path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "deck".into()),
            });
        }
    }
    if gas.is_some() || filling.is_some() {
        return Err(CliError::Usage(format!(
            "--gas and --filling go with a particles deck of the original program; {spec} is not one"
        )));
    }
    let path = Path::new(spec);
    let preset = if path.exists() {
        None
    } else {
        presets::find(spec)
    };
    let (text, file, name) = if let Some(p) = preset {
        (p.text, PathBuf::from(format!("preset:{}", p.name)), p.name)
    } else {
        let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "case".into());
        (text, path.to_path_buf(), name)
    };
    let loaded = scenario::parse_any(&text, &file)?;
    Ok(LoadedCase {
        text,
        case: loaded.case,
        scenario_text: loaded.scenario.as_ref().map(scenario::scenario_to_toml),
        file,
        name,
    })
}

/// `PARENT/NAME-<UTC time>`, the default output directory.
fn stamped_dir(parent: &str, name: &str) -> PathBuf {
    let stamp = humantime::format_rfc3339_seconds(std::time::SystemTime::now())
        .to_string()
        .replace([':', '-'], "");
    PathBuf::from(parent).join(format!("{name}-{}", stamp.trim_end_matches('Z')))
}

/// `--set PATH=VALUE` arguments.
fn parse_sets(
    sets: &[String],
) -> Result<Vec<(crate::sweep::path::FieldPath, toml::Value)>, CliError> {
    sets.iter()
        .map(|s| {
            crate::sweep::path::parse_assignment(s)
                .map_err(|e| CliError::Usage(format!("--set: {e}")))
        })
        .collect()
}

fn set_threads(threads: Option<usize>) -> Result<(), CliError> {
    if let Some(n) = threads {
        if n == 0 {
            return Err(CliError::Usage("--threads: must be at least 1".into()));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| CliError::Failure(format!("cannot start {n} threads: {e}")))?;
    }
    Ok(())
}

pub(crate) fn install_interrupt_handler() {
    let _ = ctrlc::set_handler(|| {
        simulation::INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed);
    });
}

fn dispatch(cmd: Command) -> Result<i32, CliError> {
    match cmd {
        Command::Run(args) => run_case(args),
        Command::Resume {
            dir,
            threads,
            jobs,
            stop_after_steps,
        } => {
            if dir.join("sweep.json").exists() {
                return sweep::resume(&dir, jobs, threads);
            }
            set_threads(threads)?;
            install_interrupt_handler();
            let opts = RunOptions {
                out: dir.clone(),
                progress: true,
                stop_after_steps,
                ..Default::default()
            };
            report(simulation::resume(&dir, &opts)?, &dir)
        }
        Command::Check { case } => {
            let l = load(&case)?;
            check::print(&l.case, &l.file);
            Ok(0)
        }
        Command::Import {
            particles,
            gas,
            filling,
        } => {
            let src = crate::import::Sources {
                particles,
                filling,
                gas,
            };
            print!("{}", crate::import::import(&src)?);
            Ok(0)
        }
        Command::Presets => {
            for p in presets::entries() {
                println!("{:<40} {}", p.name, p.summary);
            }
            Ok(0)
        }
        Command::Preset { name, explicit } => match presets::find(&name) {
            Some(p) if explicit => {
                let file = PathBuf::from(format!("preset:{}", p.name));
                let l = scenario::parse_any(&p.text, &file)?;
                print!("{}", l.case.to_toml());
                Ok(0)
            }
            Some(p) => {
                print!("{}", p.text);
                Ok(0)
            }
            None => Err(CliError::Usage(format!(
                "unknown preset '{name}'; `diefill presets` lists the built-in cases"
            ))),
        },
        Command::Sweep {
            file,
            out,
            jobs,
            threads,
            mpi,
            part,
            aggregate_only,
            list,
            stop_after_steps,
            sets,
        } => sweep::command(
            &file,
            &parse_sets(&sets)?,
            out,
            LocalOptions {
                jobs,
                threads,
                stop_after_steps,
                part: sweep::parse_part(part.as_deref())?,
            },
            mpi,
            aggregate_only,
            list,
        ),
        Command::Reproduce {
            chapters,
            fidelity,
            out,
            jobs,
            threads,
            list,
            print,
            report_only,
            stop_after_steps,
        } => reproduce::command(
            &chapters,
            &fidelity,
            out,
            jobs,
            threads,
            reproduce::Mode {
                list,
                print,
                report_only,
            },
            stop_after_steps,
        ),
        Command::Reference => {
            print!("{}", crate::case::reference::markdown());
            Ok(0)
        }
        Command::Validate { quick } => {
            let checks = crate::validation::run_suite(quick);
            print!("{}", validate_table(&checks));
            let failed = checks.iter().filter(|c| !c.pass).count();
            println!("{} passed, {} failed", checks.len() - failed, failed);
            Ok(if failed == 0 { 0 } else { 1 })
        }
        Command::Bench {
            dim,
            particles,
            steps,
            threads,
            flow,
            v0,
            rebuild_every,
        } => {
            let run = crate::bench::RunConfig {
                steps,
                threads,
                rebuild_every,
            };
            bench(dim, particles, flow, v0, &run)
        }
    }
}

/// `diefill run`: a case file, preset or deck (with `--set` overrides)
/// into its run directory, or the default case.
fn run_case(args: RunArgs) -> Result<i32, CliError> {
    let RunArgs {
        case,
        gas,
        filling,
        out,
        threads,
        force,
        beds,
        no_bed_cache,
        sets,
        stop_after_steps,
    } = args;
    let sets = parse_sets(&sets)?;
    let Some(spec) = case else {
        if gas.is_some() || filling.is_some() {
            return Err(CliError::Usage(
                "--gas and --filling go with a particles deck of the original program".into(),
            ));
        }
        if beds.is_some() || no_bed_cache {
            return Err(CliError::Usage(
                "--beds and --no-bed-cache apply to a case: the default case shares its settled bed in its own directory".into(),
            ));
        }
        return sweep::default_case(&sets, out, threads, force, stop_after_steps);
    };
    let mut l = load_with(&spec, gas, filling)?;
    if !sets.is_empty() {
        let loaded = scenario::parse_any(&l.text, &l.file)?;
        let text = crate::sweep::path::override_case(&loaded, &sets)
            .map_err(|e| CliError::Usage(format!("--set {e}")))?;
        let loaded = scenario::parse_any(&text, &l.file)?;
        l.case = loaded.case;
        l.scenario_text = loaded.scenario.as_ref().map(scenario::scenario_to_toml);
    }
    set_threads(threads)?;
    let out = out.unwrap_or_else(|| stamped_dir("runs", &l.name));
    install_interrupt_handler();
    let opts = RunOptions {
        out: out.clone(),
        force,
        progress: true,
        stop_after_steps,
        bed_cache: beds,
        bed_cache_off: no_bed_cache,
        scenario_text: l.scenario_text,
    };
    eprintln!("running {} into {}", l.file.display(), out.display());
    report(simulation::run(&l.case, &opts)?, &out)
}

fn bench(
    dim: u8,
    particles: usize,
    flow: bool,
    v0: Option<f64>,
    run: &crate::bench::RunConfig,
) -> Result<i32, CliError> {
    use crate::bench::{BenchConfig, BenchError};
    let dimension = if dim == 2 {
        crate::case::Dimension::Two
    } else {
        crate::case::Dimension::Three
    };
    if particles == 0 {
        return Err(CliError::Usage("--particles: must be at least 1".into()));
    }
    let mut cfg = BenchConfig::for_particles(dimension, particles, flow);
    if let Some(v) = v0 {
        if !(v.is_finite() && v >= 0.0) {
            return Err(CliError::Usage("--v0: must be a finite speed >= 0".into()));
        }
        cfg.v0 = v;
    }
    eprintln!(
        "{}: n = {} per side, N = {} particles, {} steps",
        if flow { "sc_flow" } else { "sc_settle" },
        cfg.side,
        cfg.particles(),
        run.steps
    );
    match crate::bench::run(&cfg, run) {
        Ok(v) => {
            println!("{v}");
            Ok(0)
        }
        Err(e @ BenchError::Zero) => Err(CliError::Usage(e.to_string())),
        Err(e) => Err(CliError::Failure(e.to_string())),
    }
}

fn report(outcome: RunOutcome, dir: &Path) -> Result<i32, CliError> {
    match outcome {
        RunOutcome::Finished(s) => {
            let g = |x: Option<f64>| x.unwrap_or(f64::NAN);
            println!("finished: {}", dir.display());
            println!(
                "  {} particles, {} steps of {:.4e} s, wall time {:.2} s, {:.3e} particle-steps/s",
                s.particles, s.steps, s.dt_s, s.wall_time_s, s.particle_steps_per_s
            );
            println!(
                "  stopped: {} at t = {:.4e} s; mean speed at the end {:.3e} m/s",
                s.stop_reason, s.end_time_s, s.mean_speed_m_s
            );
            if let Some(t) = s.settle_time_s {
                println!(
                    "  settled bed: {t:.4e} s of settling, void fraction {:.3}, bulk density {:.1} kg/m³",
                    g(s.void_fraction_bed),
                    g(s.bulk_density_kg_m3)
                );
            }
            if let (Some(m), Some(n)) = (s.die_mass_kg, s.die_particles) {
                println!(
                    "  die: {m:.4e} kg in {n} particles, fill ratio {:.3}",
                    g(s.fill_ratio)
                );
                println!(
                    "  fill time T̄ = {:.4e} s, mean mass flow M̄ = {:.4e} kg/s, M* = {:.3}, regime {}",
                    g(s.fill_time_s),
                    g(s.mean_mass_flow_kg_s),
                    g(s.m_star),
                    s.regime.as_deref().unwrap_or("?")
                );
            }
            println!("  summary: {}", dir.join("summary.json").display());
            if dir.join("report.html").exists() {
                println!("  report:  {}", dir.join("report.html").display());
            }
            Ok(0)
        }
        RunOutcome::Interrupted { step } => {
            println!(
                "interrupted at step {step}; continue with: diefill resume {}",
                dir.display()
            );
            Ok(1)
        }
    }
}

/// The verification table: check, measured, expected, tolerance, verdict, source.
fn validate_table(checks: &[crate::validation::Check]) -> String {
    let mut s = format!(
        "{:<52} {:>14} {:>14} {:>10} {:>5}  {}\n",
        "check", "measured", "expected", "tolerance", "pass", "source"
    );
    for c in checks {
        s.push_str(&format!(
            "{:<52} {:>14.6e} {:>14.6e} {:>10.2e} {:>5}  {}\n",
            format!("{} [{}]", c.name, c.unit),
            c.measured,
            c.expected,
            c.tolerance,
            if c.pass { "yes" } else { "NO" },
            c.source
        ));
    }
    s
}
