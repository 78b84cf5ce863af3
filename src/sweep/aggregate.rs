//! The aggregate of a sweep, written at its root from the runs' summary.json
//! files:
//!
//! - `results.csv`, `results.json`: one row per run — its parameters,
//!   replicate, seed, status and summary keys (objects flattened as
//!   `key.sub`; lists in the JSON only);
//! - `groups.csv` (and `groups` in results.json): per point, the number of
//!   finished replicates and the mean and sample standard deviation of every
//!   numeric key;
//! - `critical_velocity.csv` (and `critical_velocity` in results.json): when
//!   `shoe.velocity` is varied, the fit δ = (v_c/v_s)^α (docs/spec/physics.md
//!   Eq. 3.26–3.27) per group of runs that differ only in the shoe speed and
//!   the replicate;
//! - `timings.csv`: wall time, throughput and bed reuse — the only
//!   machine-dependent figures, kept out of the files above so that those
//!   are bitwise the same however the sweep was run;
//! - `plots/`: the sweep plots (M* vs (η*)^(−2/5)(d_p*)^(3/5), M̄ and δ vs
//!   v_s with the fitted curves) and the die mass of every run on one chart;
//! - `report.html`.

use super::plan::{PlannedRun, Sweep};
use super::state::{parameters_json, run_dir, toml_to_json};
use super::{SweepError, io};
use crate::analysis::critical_velocity::{CriticalVelocityFit, fit_summaries};
use crate::output::atomic::write_atomic;
use crate::output::plot::{SweepRun, write_comparison_plots, write_sweep_plots};
use crate::output::summary::Summary;
use serde_json::{Map, Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The shoe-speed parameter that triggers the critical-velocity fit.
pub const SHOE_SPEED: &str = "shoe.velocity";

/// Most runs drawn together on the die-mass chart.
pub const DIE_MASS_CHART_RUNS: usize = 16;

/// A run with what it produced.
#[derive(Debug, Clone)]
pub struct RunResult<'a> {
    pub run: &'a PlannedRun,
    /// summary.json (None: not finished). Its machine keys
    /// ([`crate::output::summary::MACHINE_KEYS`]) go to timings.csv only.
    pub summary: Option<Summary>,
}

/// A critical-velocity fit of one group.
#[derive(Debug, Clone)]
pub struct GroupFit {
    pub label: String,
    pub parameters: Map<String, Value>,
    pub fit: Result<CriticalVelocityFit, String>,
}

/// What was aggregated.
#[derive(Debug)]
pub struct Aggregate<'a> {
    pub results: Vec<RunResult<'a>>,
    pub fits: Vec<GroupFit>,
    pub files: Vec<PathBuf>,
}

/// Read every planned run's summary.json.
pub fn collect<'a>(sweep: &'a Sweep, out: &Path) -> Result<Vec<RunResult<'a>>, SweepError> {
    let mut v = vec![];
    for r in &sweep.runs {
        let p = run_dir(out, &r.name).join("summary.json");
        let summary = if p.exists() {
            let text = io(&p, std::fs::read_to_string(&p))?;
            let s: Summary = serde_json::from_str(&text)
                .map_err(|e| SweepError::Failed(format!("{}: not a summary: {e}", p.display())))?;
            Some(s)
        } else {
            None
        };
        v.push(RunResult { run: r, summary });
    }
    Ok(v)
}

/// `key` → value for every scalar in a summary, objects flattened with dots.
fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        Value::Array(_) => {}
        other => out.push((prefix.to_string(), other.clone())),
    }
}

/// The flattened keys of a summary, without the machine keys.
fn flat(summary: &Summary) -> Vec<(String, Value)> {
    let mut v = vec![];
    flatten("", &Value::Object(summary.physics_value()), &mut v);
    v
}

/// A CSV field: numbers in full precision (round trip), text quoted when
/// it has to be.
fn csv_field(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::Number(n) => match n.as_f64() {
            Some(f) if n.is_f64() => format!("{f:e}"),
            _ => n.to_string(),
        },
        Value::String(s) => csv_text(s),
        Value::Bool(b) => b.to_string(),
        other => csv_text(&other.to_string()),
    }
}

fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Keys present in any of the flattened summaries, sorted.
fn all_keys<'a>(rows: impl Iterator<Item = &'a Vec<(String, Value)>>) -> Vec<String> {
    let mut keys: Vec<String> = rows
        .flat_map(|r| r.iter().map(|(k, _)| k.clone()))
        .collect();
    keys.sort();
    keys.dedup();
    keys
}

/// A label of a run's parameters, leaving out those `skip` says.
pub fn label(sweep: &Sweep, run: &PlannedRun, skip: impl Fn(&str) -> bool) -> String {
    let parts: Vec<String> = run
        .assignments(sweep)
        .into_iter()
        .filter(|(p, _)| !skip(p))
        .map(|(p, v)| format!("{p} = {}", super::path::value_label(v)))
        .collect();
    if parts.is_empty() {
        sweep.name.clone()
    } else {
        parts.join(", ")
    }
}

fn status(r: &RunResult) -> &'static str {
    if r.summary.is_some() {
        "finished"
    } else {
        "not finished"
    }
}

/// Write the aggregate files, plots and report into `out`.
pub fn write<'a>(sweep: &'a Sweep, out: &Path) -> Result<Aggregate<'a>, SweepError> {
    let results = collect(sweep, out)?;
    let mut files = vec![];
    let put = |name: &str, text: &str, files: &mut Vec<PathBuf>| -> Result<(), SweepError> {
        let p = out.join(name);
        io(&p, write_atomic(&p, text.as_bytes()))?;
        files.push(p);
        Ok(())
    };
    let flats: Vec<Vec<(String, Value)>> = results
        .iter()
        .map(|r| r.summary.as_ref().map(flat).unwrap_or_default())
        .collect();
    let keys = all_keys(flats.iter());
    put(
        "results.csv",
        &results_csv(sweep, &results, &flats, &keys),
        &mut files,
    )?;
    let (gcsv, groups_json) = groups(sweep, &results, &flats, &keys);
    put("groups.csv", &gcsv, &mut files)?;
    // Critical velocity per group of runs that differ only in v_s.
    let fits = fit_groups(sweep, &results);
    if sweep.parameters.iter().any(|p| p == SHOE_SPEED) {
        put(
            "critical_velocity.csv",
            &critical_velocity_csv(&fits),
            &mut files,
        )?;
    }
    put(
        "results.json",
        &results_json(sweep, &results, &fits, groups_json),
        &mut files,
    )?;
    put("timings.csv", &timings_csv(&results), &mut files)?;
    files.extend(plots(sweep, out, &results, &fits)?);
    let agg = Aggregate {
        results,
        fits,
        files,
    };
    let page = super::report::html_page(sweep, out, &agg);
    let p = out.join("report.html");
    io(&p, write_atomic(&p, page.as_bytes()))?;
    Ok(agg)
}

/// results.csv: one row per run, its parameters and every summary key.
fn results_csv(
    sweep: &Sweep,
    results: &[RunResult],
    flats: &[Vec<(String, Value)>],
    keys: &[String],
) -> String {
    let mut csv = String::from("run,point,replicate,seed,status");
    for p in &sweep.parameters {
        let _ = write!(csv, ",{}", csv_text(p));
    }
    for k in keys {
        let _ = write!(csv, ",{}", csv_text(k));
    }
    csv.push('\n');
    for (r, f) in results.iter().zip(flats) {
        let _ = write!(
            csv,
            "{},{},{},{},{}",
            csv_text(&r.run.name),
            csv_text(&r.run.point),
            r.run.replicate,
            r.run.seed,
            status(r)
        );
        for v in &r.run.values {
            let _ = write!(
                csv,
                ",{}",
                v.as_ref()
                    .map(|v| csv_field(&toml_to_json(v)))
                    .unwrap_or_default()
            );
        }
        for k in keys {
            let v = f.iter().find(|(q, _)| q == k).map(|(_, v)| v);
            let _ = write!(csv, ",{}", v.map(csv_field).unwrap_or_default());
        }
        csv.push('\n');
    }
    csv
}

/// groups.csv and its JSON: per point, the mean and standard deviation
/// over the finished replicates.
fn groups(
    sweep: &Sweep,
    results: &[RunResult],
    flats: &[Vec<(String, Value)>],
    keys: &[String],
) -> (String, Vec<Value>) {
    let mut points: Vec<(String, Vec<usize>)> = vec![];
    for (i, r) in results.iter().enumerate() {
        match points.iter_mut().find(|(p, _)| *p == r.run.point) {
            Some((_, v)) => v.push(i),
            None => points.push((r.run.point.clone(), vec![i])),
        }
    }
    let numeric: Vec<&String> = keys
        .iter()
        .filter(|k| {
            flats
                .iter()
                .flatten()
                .any(|(q, v)| q == *k && v.is_number())
        })
        .collect();
    let mut groups_json = vec![];
    let mut gcsv = String::from("point,finished");
    for p in &sweep.parameters {
        let _ = write!(gcsv, ",{}", csv_text(p));
    }
    for k in &numeric {
        let _ = write!(gcsv, ",{k}_mean,{k}_std");
    }
    gcsv.push('\n');
    for (point, members) in &points {
        let first = results[members[0]].run;
        let done: Vec<usize> = members
            .iter()
            .copied()
            .filter(|&i| results[i].summary.is_some())
            .collect();
        let _ = write!(gcsv, "{},{}", csv_text(point), done.len());
        for v in &first.values {
            let _ = write!(
                gcsv,
                ",{}",
                v.as_ref()
                    .map(|v| csv_field(&toml_to_json(v)))
                    .unwrap_or_default()
            );
        }
        let mut mean = Map::new();
        let mut std = Map::new();
        for k in &numeric {
            let xs: Vec<f64> = done
                .iter()
                .filter_map(|&i| {
                    flats[i]
                        .iter()
                        .find(|(q, _)| q == *k)
                        .and_then(|(_, v)| v.as_f64())
                })
                .collect();
            let (m, s) = mean_std(&xs);
            let _ = write!(
                gcsv,
                ",{},{}",
                m.map(|x| format!("{x:e}")).unwrap_or_default(),
                s.map(|x| format!("{x:e}")).unwrap_or_default()
            );
            if let Some(m) = m {
                mean.insert((*k).clone(), json!(m));
            }
            if let Some(s) = s {
                std.insert((*k).clone(), json!(s));
            }
        }
        gcsv.push('\n');
        groups_json.push(json!({
            "point": point,
            "parameters": parameters_json(sweep, first),
            "runs": members.len(),
            "finished": done.len(),
            "mean": mean,
            "std": std,
        }));
    }
    (gcsv, groups_json)
}

/// critical_velocity.csv: each group's fit, or why there is none.
fn critical_velocity_csv(fits: &[GroupFit]) -> String {
    let mut c = String::from(
        "group,v_c_m_s,v_c_stderr_m_s,alpha,alpha_stderr,r_squared,points,runs,error\n",
    );
    for f in fits {
        match &f.fit {
            Ok(x) => {
                let o = |v: Option<f64>| v.map(|x| format!("{x:e}")).unwrap_or_default();
                let _ = writeln!(
                    c,
                    "{},{:e},{},{:e},{},{:e},{},{},",
                    csv_text(&f.label),
                    x.v_c,
                    o(x.v_c_stderr),
                    x.alpha,
                    o(x.alpha_stderr),
                    x.r_squared,
                    x.points,
                    x.runs
                );
            }
            Err(e) => {
                let _ = writeln!(c, "{},,,,,,,,{}", csv_text(&f.label), csv_text(e));
            }
        }
    }
    c
}

/// results.json: the sweep, every run with its summary, the groups and
/// the fits.
fn results_json(
    sweep: &Sweep,
    results: &[RunResult],
    fits: &[GroupFit],
    groups_json: Vec<Value>,
) -> String {
    let runs_json: Vec<Value> = results
        .iter()
        .map(|r| {
            json!({
                "run": r.run.name,
                "point": r.run.point,
                "replicate": r.run.replicate,
                "seed": r.run.seed,
                "status": status(r),
                "parameters": parameters_json(sweep, r.run),
                "case_hash": r.run.case_hash,
                "summary": r.summary.as_ref().map(|s| Value::Object(s.physics_value())).unwrap_or(Value::Null),
            })
        })
        .collect();
    let fits_json: Vec<Value> = fits
        .iter()
        .map(|f| {
            let mut o = Map::new();
            o.insert("group".into(), json!(f.label));
            o.insert("parameters".into(), Value::Object(f.parameters.clone()));
            match &f.fit {
                Ok(x) => {
                    o.insert("fit".into(), Value::Object(x.to_json()));
                }
                Err(e) => {
                    o.insert("error".into(), json!(e));
                }
            }
            Value::Object(o)
        })
        .collect();
    let doc = json!({
        "sweep": sweep.name,
        "base": sweep.base,
        "base_hash": sweep.base_hash,
        "parameters": sweep.parameters,
        "replicates": sweep.replicates,
        "runs": runs_json,
        "groups": groups_json,
        "critical_velocity": fits_json,
    });
    serde_json::to_string_pretty(&doc).expect("JSON serialises") + "\n"
}

/// timings.csv: the machine-dependent keys, apart from the results.
fn timings_csv(results: &[RunResult]) -> String {
    let mut t = String::from("run,wall_time_s,particle_steps_per_s,settle_reused\n");
    for r in results {
        let (wall, rate, reused) = match &r.summary {
            Some(s) => (
                csv_field(&json!(s.wall_time_s)),
                csv_field(&json!(s.particle_steps_per_s)),
                s.settle_reused.map(|b| b.to_string()).unwrap_or_default(),
            ),
            None => Default::default(),
        };
        let _ = writeln!(t, "{},{wall},{rate},{reused}", csv_text(&r.run.name));
    }
    t
}

/// The sweep's plots: the standard ones, those the sweep file asks for,
/// and the die-mass comparison of a small sweep.
fn plots(
    sweep: &Sweep,
    out: &Path,
    results: &[RunResult],
    fits: &[GroupFit],
) -> Result<Vec<PathBuf>, SweepError> {
    let mut files = vec![];
    let plots = out.join("plots");
    io(&plots, std::fs::create_dir_all(&plots))?;
    let sweep_runs: Vec<SweepRun> = results
        .iter()
        .filter_map(|r| {
            let s = r.summary.as_ref()?;
            Some(SweepRun {
                series: label(sweep, r.run, |p| p == SHOE_SPEED),
                group_series: Some(label(sweep, r.run, |p| {
                    p == SHOE_SPEED || p.starts_with("powder")
                })),
                summary: s.clone(),
            })
        })
        .collect();
    let ok_fits: Vec<(String, CriticalVelocityFit)> = fits
        .iter()
        .filter_map(|f| f.fit.as_ref().ok().map(|x| (f.label.clone(), *x)))
        .collect();
    files.extend(write_sweep_plots(&plots, &sweep_runs, &ok_fits)?);
    for spec in &sweep.plots {
        if let Some(c) = requested_chart(sweep, results, spec) {
            files.push(c.save(&plots, &spec.file_name())?);
        }
    }
    let finished: Vec<(String, PathBuf)> = results
        .iter()
        .filter(|r| r.summary.is_some())
        .map(|r| (r.run.name.clone(), run_dir(out, &r.run.name)))
        .collect();
    if !finished.is_empty() && finished.len() <= DIE_MASS_CHART_RUNS {
        files.extend(write_comparison_plots(&plots, &finished)?);
    }

    Ok(files)
}

/// The x or y value of a run for a plot: a varied parameter's value
/// (numbers, and booleans as 0/1), or a summary key (flattened, or the
/// first value of a per-species object).
fn plot_value(sweep: &Sweep, r: &RunResult, key: &str) -> Option<f64> {
    if let Some(k) = sweep.parameters.iter().position(|p| p == key) {
        return match r.run.values[k].as_ref()? {
            toml::Value::Float(f) => Some(*f),
            toml::Value::Integer(i) => Some(*i as f64),
            toml::Value::Boolean(b) => Some(if *b { 1.0 } else { 0.0 }),
            _ => None,
        };
    }
    let s = r.summary.as_ref()?.physics_value();
    let mut here = s.get(key.split('.').next()?)?;
    for part in key.split('.').skip(1) {
        here = here.get(part)?;
    }
    scalar_or_first(here)
}

/// A number, or the first number of a per-species object.
fn scalar_or_first(v: &Value) -> Option<f64> {
    v.as_f64().or_else(|| {
        v.as_object()
            .and_then(|o| o.values().find_map(Value::as_f64))
    })
}

/// A `[[plots]]` chart: y against x, one series per combination of the
/// parameters other than x (replicates share a series). None when no run
/// has both values.
pub fn requested_chart(
    sweep: &Sweep,
    results: &[RunResult],
    spec: &super::plan::PlotSpec,
) -> Option<crate::output::plot::Chart> {
    use crate::output::plot::{Chart, Scale, Series, Style};
    let mut series: Vec<(String, Vec<(f64, f64)>)> = vec![];
    for r in results {
        let (Some(x), Some(y)) = (plot_value(sweep, r, &spec.x), plot_value(sweep, r, &spec.y))
        else {
            continue;
        };
        let drawable = |v: f64, log: bool| v.is_finite() && (!log || v > 0.0);
        if !drawable(x, spec.log_x) || !drawable(y, spec.log_y) {
            continue;
        }
        let l = label(sweep, r.run, |p| p == spec.x);
        match series.iter_mut().find(|(s, _)| *s == l) {
            Some((_, v)) => v.push((x, y)),
            None => series.push((l, vec![(x, y)])),
        }
    }
    if series.is_empty() {
        return None;
    }
    let mut c = Chart::new(
        spec.title
            .as_deref()
            .unwrap_or(&format!("{} vs {}", spec.y, spec.x)),
        &spec.x,
        &spec.x,
        &spec.y,
        &spec.y,
    );
    if spec.log_x {
        c.x_scale = Scale::Log;
    }
    if spec.log_y {
        c.y_scale = Scale::Log;
    }
    let style = if sweep.replicates > 1 {
        Style::Markers
    } else {
        Style::LineMarkers
    };
    for (l, mut pts) in series {
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        c.series.push(Series::new(&l, pts, style));
    }
    Some(c)
}

/// Mean and sample standard deviation (n − 1); None where undefined.
pub fn mean_std(xs: &[f64]) -> (Option<f64>, Option<f64>) {
    if xs.is_empty() {
        return (None, None);
    }
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    if xs.len() < 2 {
        return (Some(m), None);
    }
    let v = xs.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0);
    (Some(m), Some(v.sqrt()))
}

/// The v_c fit of every group of runs that differ only in the shoe speed
/// and the replicate (empty when the shoe speed is not varied).
pub fn fit_groups(sweep: &Sweep, results: &[RunResult]) -> Vec<GroupFit> {
    let Some(k) = sweep.parameters.iter().position(|p| p == SHOE_SPEED) else {
        return vec![];
    };
    let mut groups: Vec<(Vec<Option<toml::Value>>, Vec<usize>)> = vec![];
    for (i, r) in results.iter().enumerate() {
        let mut key = r.run.values.clone();
        key[k] = None;
        match groups.iter_mut().find(|(g, _)| *g == key) {
            Some((_, v)) => v.push(i),
            None => groups.push((key, vec![i])),
        }
    }
    groups
        .into_iter()
        .map(|(_, members)| {
            let first = results[members[0]].run;
            let summaries: Vec<Summary> = members
                .iter()
                .filter_map(|&i| results[i].summary.clone())
                .collect();
            let mut parameters = parameters_json(sweep, first);
            parameters.remove(SHOE_SPEED);
            GroupFit {
                label: label(sweep, first, |p| p == SHOE_SPEED),
                parameters,
                fit: fit_summaries(&summaries).map_err(|e| e.to_string()),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_sample_standard_deviation() {
        let (m, s) = mean_std(&[1.0, 2.0, 3.0, 4.0]);
        assert_eq!(m, Some(2.5));
        // Σ(x − 2.5)² = 5, /(n − 1) = 5/3.
        assert!((s.unwrap() - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(mean_std(&[2.0]), (Some(2.0), None));
        assert_eq!(mean_std(&[]), (None, None));
    }

    #[test]
    fn csv_fields_round_trip_and_quote() {
        assert_eq!(csv_field(&json!(0.1)), "1e-1");
        assert_eq!(
            csv_field(&json!(0.1)).parse::<f64>().unwrap().to_bits(),
            0.1f64.to_bits()
        );
        assert_eq!(csv_field(&json!(12)), "12");
        assert_eq!(csv_field(&json!("a,b")), "\"a,b\"");
        assert_eq!(csv_field(&json!(true)), "true");
    }

    #[test]
    fn summaries_flatten_objects_and_drop_lists() {
        let s = Summary {
            m_star: Some(0.5),
            air_sensitivity_index: Some(
                [("mcc".to_string(), 0.1), ("steel".to_string(), 0.2)].into(),
            ),
            concentration_columns: Some(vec![1.0, 2.0]),
            ..Summary::default()
        };
        let f = flat(&s);
        let keys: Vec<&str> = f.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(
            keys,
            [
                "air_sensitivity_index.mcc",
                "air_sensitivity_index.steel",
                "dt_s",
                "end_time_s",
                "gas_cells",
                "kinetic_energy_j",
                "m_star",
                "mean_speed_m_s",
                "neighbour_rebuilds",
                "particles",
                "rayleigh_dt_s",
                "state_digest",
                "steps",
                "stop_reason",
            ]
        );
    }
}
