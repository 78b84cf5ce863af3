//! `diefill reproduce`: pick the chapters and the fidelity, check every
//! sweep, run them together, print where each chapter's report is.

use super::{CliError, install_interrupt_handler};
use crate::reproduce::{self, Fidelity};
use crate::sweep::local::LocalOptions;
use std::path::PathBuf;

/// What to do besides running.
#[derive(Debug, Clone, Copy)]
pub struct Mode {
    pub list: bool,
    pub print: bool,
    pub report_only: bool,
}

pub fn command(
    chapters: &[String],
    fidelity: &str,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    threads: Option<usize>,
    mode: Mode,
    stop_after_steps: Option<u64>,
) -> Result<i32, CliError> {
    let fidelity = Fidelity::parse(fidelity).ok_or_else(|| {
        CliError::Usage(format!(
            "--fidelity: '{fidelity}' is not allowed; allowed: quick, full"
        ))
    })?;
    let selected = reproduce::select(chapters)?;
    let out = out.unwrap_or_else(|| PathBuf::from("reproduce").join(fidelity.name()));
    if mode.print {
        for c in &selected {
            for (name, text) in c.sweeps(fidelity) {
                println!("# ---- {} / {name}.toml ({})", c.id, fidelity.name());
                println!("{text}");
            }
        }
        return Ok(0);
    }
    let planned = reproduce::plan(&selected, fidelity, &out)?;
    if mode.list {
        let mut all = 0.0;
        for c in &planned {
            println!(
                "{} ({}): {}",
                c.chapter.id, c.chapter.family, c.chapter.title
            );
            for (s, dir) in &c.sweeps {
                let cost: f64 = s.runs.iter().map(|r| r.cost).sum();
                all += cost;
                println!(
                    "  {:<22} {:>3} runs, at most {cost:.2e} particle-steps, into {}",
                    s.name,
                    s.runs.len(),
                    dir.display()
                );
            }
            if fidelity == Fidelity::Quick {
                for r in c.chapter.reductions {
                    println!("    reduced: {r}");
                }
            }
        }
        println!(
            "filling work at most {all:.2e} particle-steps (runs end earlier when the die is complete; settling not counted)"
        );
        return Ok(0);
    }
    let jobs = jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    if jobs == 0 || threads == Some(0) {
        return Err(CliError::Usage(
            "--jobs and --threads: must be at least 1".into(),
        ));
    }
    let runs: usize = planned
        .iter()
        .flat_map(|c| &c.sweeps)
        .map(|(s, _)| s.runs.len())
        .sum();
    eprintln!(
        "reproduce {} at {} fidelity: {} sweeps, {runs} runs, into {}",
        planned
            .iter()
            .map(|c| c.chapter.id)
            .collect::<Vec<_>>()
            .join(" "),
        fidelity.name(),
        planned.iter().map(|c| c.sweeps.len()).sum::<usize>(),
        out.display()
    );
    install_interrupt_handler();
    let o = reproduce::run(
        &planned,
        fidelity,
        &out,
        LocalOptions {
            jobs,
            threads,
            stop_after_steps,
            part: None,
        },
        mode.report_only,
    )?;
    println!(
        "reproduce: {} of {} runs have results{}",
        o.finished,
        o.total,
        if o.interrupted { "; interrupted" } else { "" }
    );
    for (run, e) in &o.failed {
        println!("  failed: {run}: {e}");
    }
    for r in &o.reports {
        println!("  {}", r.display());
    }
    println!("  index: {}", out.join("report.html").display());
    if o.finished < o.total {
        println!(
            "  to continue: rerun the same command (finished runs are kept, interrupted ones resume)"
        );
        return Ok(1);
    }
    Ok(0)
}
