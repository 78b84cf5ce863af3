//! `diefill reproduce`: the reference study's chapters 3–8 (docs/spec/scenarios.md
//! A–F) as built-in sweeps, run on the sweep machinery and summed up in one
//! report per chapter.
//!
//! - [`chapters`]: which sweeps make up each chapter, at two fidelities —
//!   `full` (the study's own sets) and `quick` (about an hour for all six
//!   chapters on a 2-core machine; every reduction is listed with the
//!   chapter and shown in its report). The sweep files themselves are in
//!   `sweeps/full/` and `sweeps/quick/` beside this file, so that anyone can
//!   read, copy and run them with `diefill sweep`.
//! - [`analysis`]: what a chapter measures across its sweeps — the regime
//!   boundary from the data, critical-velocity fits, segregation and fines
//!   measures against the varied parameter.
//! - [`report`]: the chapter pages and the index.
//!
//! Layout of the output directory (default `reproduce/<fidelity>`):
//!
//! ```text
//! reproduce.json                 fidelity and chapters, checked on every rerun
//! report.html                    index: one section per chapter
//! ch3/report.html, ch3/plots/    the chapter's curves and tables
//! ch3/ch3-baseline/ ...          one ordinary sweep directory per sweep
//! ```
//!
//! All the runs of the chosen chapters are scheduled together, longest
//! first, so that a short chapter does not leave a core idle. A rerun of
//! the same command continues: finished runs are kept, interrupted ones
//! resume from their checkpoints (each sweep directory can also be resumed
//! alone with `diefill resume`).

pub mod analysis;
pub mod chapters;
pub mod report;

use crate::output::atomic::write_atomic;
use crate::sweep::local::{Batch, LocalOptions, Tally, run_pending_many};
use crate::sweep::{self, Sweep, SweepError, io, state};
use serde_json::json;
use std::path::{Path, PathBuf};

pub use chapters::{Chapter, Fidelity, chapters as all_chapters};

/// A chapter with its sweeps planned, each with its directory.
#[derive(Debug)]
pub struct PlannedChapter {
    pub chapter: &'static Chapter,
    pub sweeps: Vec<(Sweep, PathBuf)>,
}

/// The chapters named on the command line (`ch3` … `ch8`, or `all`), in
/// chapter order, without repeats.
pub fn select(names: &[String]) -> Result<Vec<&'static Chapter>, SweepError> {
    let all = all_chapters();
    if names.is_empty() || names.iter().any(|n| n == "all") {
        return Ok(all.iter().collect());
    }
    let mut picked: Vec<&'static Chapter> = vec![];
    for n in names {
        let c = all
            .iter()
            .find(|c| c.id == n)
            .ok_or_else(|| SweepError::Invalid {
                file: PathBuf::from("command line"),
                field: "CHAPTER".into(),
                what: format!(
                    "'{n}' is not a chapter; allowed: all, {}",
                    all.iter().map(|c| c.id).collect::<Vec<_>>().join(", ")
                ),
            })?;
        if !picked.iter().any(|p| p.id == c.id) {
            picked.push(c);
        }
    }
    picked.sort_by_key(|c| c.id);
    Ok(picked)
}

/// Plan every sweep of `chapters` at `fidelity` into `out`. Every run's case
/// is built and checked here, before anything runs.
pub fn plan(
    chapters: &[&'static Chapter],
    fidelity: Fidelity,
    out: &Path,
) -> Result<Vec<PlannedChapter>, SweepError> {
    chapters
        .iter()
        .map(|&c| {
            let sweeps = c
                .sweeps(fidelity)
                .map(|(name, text)| {
                    let file = PathBuf::from(format!("reproduce:{}/{name}.toml", fidelity.name()));
                    let plan = sweep::plan::parse_with(text, &file, &[])?;
                    Ok((plan, out.join(c.id).join(name)))
                })
                .collect::<Result<Vec<_>, SweepError>>()?;
            Ok(PlannedChapter { chapter: c, sweeps })
        })
        .collect()
}

/// What `reproduce` did.
#[derive(Debug, Default)]
pub struct Outcome {
    pub finished: usize,
    pub total: usize,
    pub failed: Vec<(String, String)>,
    pub interrupted: bool,
    /// Each chapter's report.
    pub reports: Vec<PathBuf>,
}

/// The marker file of a reproduce directory.
const MARKER: &str = "reproduce.json";

/// Refuse a directory made at another fidelity (its runs are other cases;
/// the sweeps would refuse them one by one anyway, less clearly).
fn check_marker(out: &Path, fidelity: Fidelity) -> Result<(), SweepError> {
    let p = out.join(MARKER);
    if !p.exists() {
        return Ok(());
    }
    let text = io(&p, std::fs::read_to_string(&p))?;
    let v: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| SweepError::Failed(format!("{}: not readable: {e}", p.display())))?;
    match v["fidelity"].as_str() {
        Some(f) if f == fidelity.name() => Ok(()),
        other => Err(SweepError::Directory {
            dir: out.to_path_buf(),
            what: format!(
                "holds a reproduction at fidelity '{}', not '{}'; choose another --out",
                other.unwrap_or("?"),
                fidelity.name()
            ),
        }),
    }
}

/// Run what is pending of `planned` here, then write every chapter's report
/// and the index. `report_only`: write the reports from what is there.
pub fn run(
    planned: &[PlannedChapter],
    fidelity: Fidelity,
    out: &Path,
    opts: LocalOptions,
    report_only: bool,
) -> Result<Outcome, SweepError> {
    check_marker(out, fidelity)?;
    // Check every sweep directory before anything runs.
    let mut states = vec![];
    for c in planned {
        for (s, dir) in &c.sweeps {
            states.push(state::prepare(s, dir)?);
        }
    }
    io(out, std::fs::create_dir_all(out))?;
    let marker = json!({
        "fidelity": fidelity.name(),
        "chapters": planned.iter().map(|c| c.chapter.id).collect::<Vec<_>>(),
        "version": env!("CARGO_PKG_VERSION"),
    });
    let mp = out.join(MARKER);
    io(
        &mp,
        write_atomic(
            &mp,
            serde_json::to_string_pretty(&marker).unwrap().as_bytes(),
        ),
    )?;
    let all: Vec<(&Sweep, &PathBuf)> = planned
        .iter()
        .flat_map(|c| c.sweeps.iter().map(|(s, d)| (s, d)))
        .collect();
    let tallies = if report_only {
        all.iter().map(|_| Tally::default()).collect()
    } else {
        let batches: Vec<Batch> = all
            .iter()
            .zip(&states)
            .map(|((s, d), st)| Batch {
                sweep: s,
                states: st,
                out: d,
            })
            .collect();
        run_pending_many(&batches, opts)?
    };
    let mut o = Outcome::default();
    for ((s, d), t) in all.iter().zip(&tallies) {
        let so = sweep::outcome(s, d, Tally::default())?;
        o.finished += so.finished;
        o.total += so.total;
        o.interrupted |= t.interrupted;
        o.failed.extend(
            t.failed
                .iter()
                .map(|(r, e)| (format!("{}/{r}", s.name), e.clone())),
        );
    }
    for c in planned {
        o.reports.push(report::write_chapter(c, fidelity, out)?);
    }
    report::write_index(planned, fidelity, out)?;
    Ok(o)
}
