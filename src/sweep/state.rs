//! The sweep directory: where each run lives, what state it is in, and the
//! record of the plan (`sweep.json`).
//!
//! ```text
//! OUT/sweep.toml        the sweep file (with --set values; a base file as base.toml)
//! OUT/base.toml         the base case, when it is a file
//! OUT/sweep.json        the expanded plan: runs, parameters, seeds, case hashes
//! OUT/runs/<name>/      one run directory per run (docs/spec/interface.md)
//! OUT/.settled-beds/    settled beds shared by runs with the same bed set-up
//! OUT/results.csv …     the aggregate (see aggregate.rs)
//! ```
//!
//! A rerun of the same sweep skips finished runs and resumes interrupted
//! ones. A run directory whose `case.toml` is not the case the sweep now
//! asks for (the base case, a value or the program's defaults changed) is
//! never reused or mixed into the results: the sweep stops before running
//! anything and says which runs differ.

use super::plan::Sweep;
use super::{SweepError, io};
use crate::output::atomic::write_atomic;
use crate::simulation::hash_text;
use serde_json::{Map, Value, json};
use std::fs;
use std::path::{Path, PathBuf};

/// What a planned run needs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunState {
    /// summary.json exists: nothing to do.
    Finished,
    /// Interrupted with a checkpoint: `diefill resume` continues it.
    Resumable,
    /// Not started (or started without a checkpoint): run from the start.
    Fresh,
}

/// Directory of run `name` in sweep directory `out`.
pub fn run_dir(out: &Path, name: &str) -> PathBuf {
    out.join("runs").join(name)
}

/// Directory of the shared settled beds.
pub fn beds_dir(out: &Path) -> PathBuf {
    out.join(".settled-beds")
}

/// Check the sweep directory against the plan and classify every run;
/// write `sweep.toml` (with `base.toml`) and `sweep.json`. Refuses a directory that is not a
/// sweep directory, and runs made from another case.
pub fn prepare(sweep: &Sweep, out: &Path) -> Result<Vec<RunState>, SweepError> {
    let dir_err = |what: String| SweepError::Directory {
        dir: out.to_path_buf(),
        what,
    };
    if out.exists() {
        if !out.is_dir() {
            return Err(dir_err("exists and is not a directory".into()));
        }
        let empty = io(out, fs::read_dir(out))?.next().is_none();
        if !empty && !out.join("sweep.json").exists() {
            return Err(dir_err(
                "exists and is not a sweep directory (no sweep.json); choose another --out".into(),
            ));
        }
    }
    let mut states = Vec::with_capacity(sweep.runs.len());
    let mut changed = vec![];
    for r in &sweep.runs {
        let d = run_dir(out, &r.name);
        let case = d.join("case.toml");
        let state = if case.exists() {
            let text = io(&case, fs::read_to_string(&case))?;
            if hash_text(&text) != r.case_hash {
                changed.push(r.name.clone());
                RunState::Fresh
            } else if d.join("summary.json").exists() {
                RunState::Finished
            } else if d.join("checkpoints").join("latest.ckpt").exists() {
                RunState::Resumable
            } else {
                RunState::Fresh
            }
        } else {
            RunState::Fresh
        };
        states.push(state);
    }
    if !changed.is_empty() {
        let list: Vec<String> = changed
            .iter()
            .take(5)
            .map(|n| format!("runs/{n}"))
            .collect();
        return Err(dir_err(format!(
            "{} run director{} here {} made from a different case than the sweep now gives (the base case, a value or the defaults changed): {}{}; \
             results of different cases are never mixed: use another --out, or delete those run directories to redo them",
            changed.len(),
            if changed.len() == 1 { "y" } else { "ies" },
            if changed.len() == 1 { "was" } else { "were" },
            list.join(", "),
            if changed.len() > 5 { ", …" } else { "" }
        )));
    }
    io(out, fs::create_dir_all(out.join("runs")))?;
    io(
        out,
        write_atomic(&out.join("sweep.toml"), sweep.stored_text.as_bytes()),
    )?;
    if let Some(t) = &sweep.base_file_text {
        io(out, write_atomic(&out.join("base.toml"), t.as_bytes()))?;
    }
    let plan = plan_json(sweep);
    let text = serde_json::to_string_pretty(&plan).expect("JSON serialises") + "\n";
    io(out, write_atomic(&out.join("sweep.json"), text.as_bytes()))?;
    Ok(states)
}

/// A TOML value as JSON.
pub fn toml_to_json(v: &toml::Value) -> Value {
    match v {
        toml::Value::String(s) => json!(s),
        toml::Value::Integer(i) => json!(i),
        toml::Value::Float(f) => json!(f),
        toml::Value::Boolean(b) => json!(b),
        toml::Value::Datetime(d) => json!(d.to_string()),
        toml::Value::Array(a) => Value::Array(a.iter().map(toml_to_json).collect()),
        toml::Value::Table(t) => Value::Object(
            t.iter()
                .map(|(k, v)| (k.clone(), toml_to_json(v)))
                .collect(),
        ),
    }
}

/// The run's parameters as a JSON object (path → value).
pub fn parameters_json(sweep: &Sweep, run: &super::PlannedRun) -> Map<String, Value> {
    run.assignments(sweep)
        .into_iter()
        .map(|(p, v)| (p.to_string(), toml_to_json(v)))
        .collect()
}

fn plan_json(sweep: &Sweep) -> Value {
    let runs: Vec<Value> = sweep
        .runs
        .iter()
        .map(|r| {
            json!({
                "run": r.name,
                "point": r.point,
                "replicate": r.replicate,
                "seed": r.seed,
                "parameters": parameters_json(sweep, r),
                "case_hash": r.case_hash,
                "bed_key": r.bed_key,
                "expected_particle_steps": r.cost,
            })
        })
        .collect();
    json!({
        "sweep": sweep.name,
        "base": sweep.base,
        "base_hash": sweep.base_hash,
        "parameters": sweep.parameters,
        "replicates": sweep.replicates,
        "diefill_version": env!("CARGO_PKG_VERSION"),
        "runs": runs,
    })
}
