//! The sweep file and its expansion into runs.
//!
//! A sweep file names a base case and the fields to vary:
//!
//! ```toml
//! name = "shoe-velocity"          # optional; default: the file's stem
//! base = "moving-2d-case2-340um-vacuum"   # preset name, or a case file (relative to this file)
//! replicates = 2                  # runs per point, with seeds seed, seed + 1, ...
//!
//! [[axes]]                        # combined as a Cartesian product, first axis outermost
//! path = "shoe.velocity"
//! values = [0.05, 0.1, 0.2]
//!
//! [[axes]]
//! path = "air.enabled"
//! values = [false, true]
//!
//! [[points]]                      # optional listed points (each × the product of the axes)
//! "powder[0].diameter" = 1.3e-4
//! "powder[0].density" = 1500.0
//! ```
//!
//! Every run's case is built and validated here, before anything runs, so
//! an unknown path, a value of the wrong type or out of range, or an index
//! past the end of a list is rejected with the sweep file and the run named.

use super::SweepError;
use super::path::{FieldPath, value_label};
use crate::case::Case;
use crate::dem::timestep::case_rayleigh_step;
use crate::presets;
use crate::scenario;
use crate::simulation::{bed_key, hash_text};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    name: Option<String>,
    base: String,
    #[serde(default = "one")]
    replicates: u32,
    #[serde(default)]
    axes: Vec<RawAxis>,
    #[serde(default)]
    points: Vec<toml::Table>,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    plots: Vec<PlotSpec>,
}

/// A plot requested by the sweep file (`[[plots]]`): summary key `y`
/// against `x` — a varied parameter, or a summary key — one series per
/// combination of the other parameters.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    pub x: String,
    /// A summary key; objects are flattened (`air_sensitivity_index.mcc`),
    /// and a per-species object named alone gives its first value.
    pub y: String,
    #[serde(default)]
    pub log_x: bool,
    #[serde(default)]
    pub log_y: bool,
    pub title: Option<String>,
    /// File name in `plots/` (default `<y>_vs_<x>`).
    pub name: Option<String>,
}

impl PlotSpec {
    /// The file name (without extension).
    pub fn file_name(&self) -> String {
        self.name
            .clone()
            .unwrap_or_else(|| name_part(&format!("{}_vs_{}", self.y, self.x)).replace('=', "_"))
    }
}

fn one() -> u32 {
    1
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    path: String,
    values: Vec<toml::Value>,
}

/// Largest number of replicates of one point.
pub const MAX_REPLICATES: u32 = 1000;
/// Largest number of runs in one sweep.
pub const MAX_RUNS: usize = 100_000;

/// A sweep, expanded: one [`PlannedRun`] per point and replicate.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub file: PathBuf,
    pub name: String,
    /// The sweep file's text as given.
    pub text: String,
    /// The sweep as stored in its directory (`sweep.toml`): `--set`
    /// values merged into `[set]`, and a base case file referred to as
    /// `base.toml` beside it, so that the directory alone can be resumed.
    pub stored_text: String,
    /// The base case file's text, when the base is a file (stored as
    /// `base.toml`).
    pub base_file_text: Option<String>,
    /// Where the base case came from (`preset:NAME` or its path).
    pub base: String,
    /// Hash of the base case with every default written out.
    pub base_hash: String,
    /// The varied fields, in order: the listed points' keys, then the axes.
    pub parameters: Vec<String>,
    pub replicates: u32,
    pub runs: Vec<PlannedRun>,
    /// Plots the sweep file asks for, beside the standard ones.
    pub plots: Vec<PlotSpec>,
}

/// One run of a sweep.
#[derive(Debug, Clone)]
pub struct PlannedRun {
    /// Directory name, from the parameters (and the replicate).
    pub name: String,
    /// The point's name (the run name without the replicate).
    pub point: String,
    /// Value of each of [`Sweep::parameters`] (None: the base value).
    pub values: Vec<Option<toml::Value>>,
    pub replicate: u32,
    pub seed: u64,
    pub case: Case,
    pub scenario_text: Option<String>,
    /// Hash of the resolved case (what `case.toml` of the run holds).
    pub case_hash: String,
    /// Key of the settled bed (runs with equal keys share one), if the
    /// case settles.
    pub bed_key: Option<String>,
    /// Expected cost: particles × time steps (the longest run first).
    pub cost: f64,
}

impl PlannedRun {
    /// `path = value` pairs of the parameters this run sets.
    pub fn assignments<'a>(&'a self, sweep: &'a Sweep) -> Vec<(&'a str, &'a toml::Value)> {
        sweep
            .parameters
            .iter()
            .zip(&self.values)
            .filter_map(|(p, v)| v.as_ref().map(|v| (p.as_str(), v)))
            .collect()
    }
}

/// A path in a run name: brackets dropped (`powder[0].d` → `powder0.d`).
fn name_part(s: &str) -> String {
    s.chars()
        .filter_map(|c| match c {
            '[' | ']' => None,
            c if c.is_ascii_alphanumeric() || "._+-".contains(c) => Some(c),
            _ => Some('_'),
        })
        .collect()
}

/// Read and expand a sweep file.
pub fn load(file: &Path) -> Result<Sweep, SweepError> {
    load_with(file, &[])
}

/// Read and expand a sweep file, with `--set` values (see [`parse_with`]).
pub fn load_with(file: &Path, sets: &[(FieldPath, toml::Value)]) -> Result<Sweep, SweepError> {
    let text = std::fs::read_to_string(file).map_err(|source| SweepError::Io {
        path: file.to_path_buf(),
        source,
    })?;
    parse_with(&text, file, sets)
}

/// Expand sweep text; `file` names it in messages and anchors a relative
/// `base` path.
pub fn parse(text: &str, file: &Path) -> Result<Sweep, SweepError> {
    parse_with(text, file, &[])
}

/// As [`parse`], with `sets` (`--set PATH=VALUE`) applied to the base case
/// before the axes.
pub fn parse_with(
    text: &str,
    file: &Path,
    sets: &[(FieldPath, toml::Value)],
) -> Result<Sweep, SweepError> {
    let raw = read_raw(text, file)?;
    let base = load_base(&raw, file, sets)?;
    let name = sweep_name(&raw, file);
    let stored_text = stored_text(text, &raw, &name, base.is_file, sets);
    let varied = Varied::collect(&raw, file)?;
    let combos = varied.combinations();
    let total = combos.len() * raw.replicates as usize;
    if total > MAX_RUNS {
        return Err(invalid(
            file,
            "axes",
            format!("{total} runs: at most {MAX_RUNS} in one sweep"),
        ));
    }
    let mut runs: Vec<PlannedRun> = vec![];
    for combo in &combos {
        let point = build_point(combo, &varied, &base.doc, file)?;
        for r in 0..raw.replicates {
            runs.push(plan_run(&point, r, raw.replicates, file)?);
        }
    }
    check_unique_names(&runs, file)?;
    check_plots(&raw.plots, file)?;
    Ok(Sweep {
        file: file.to_path_buf(),
        name,
        text: text.to_string(),
        stored_text,
        base_file_text: base.is_file.then_some(base.text),
        base: base.label,
        base_hash: hash_text(&toml::to_string(&base.doc).expect("a TOML value serialises")),
        parameters: varied.parameters,
        replicates: raw.replicates,
        runs,
        plots: raw.plots,
    })
}

/// The error for a bad `field` of the sweep `file`.
fn invalid(file: &Path, field: &str, what: String) -> SweepError {
    SweepError::Invalid {
        file: file.to_path_buf(),
        field: field.to_string(),
        what,
    }
}

/// The sweep file as written, with its replicate count checked.
fn read_raw(text: &str, file: &Path) -> Result<RawSweep, SweepError> {
    let raw: RawSweep = toml::from_str(text).map_err(|e| SweepError::Syntax {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    if raw.replicates == 0 || raw.replicates > MAX_REPLICATES {
        return Err(invalid(
            file,
            "replicates",
            format!("must be 1 to {MAX_REPLICATES}, not {}", raw.replicates),
        ));
    }
    Ok(raw)
}

/// The base case every run starts from.
struct Base {
    /// The case file's or preset's text.
    text: String,
    /// `preset:NAME` or the file's path.
    label: String,
    is_file: bool,
    /// The case with every default written out and the fixed values set.
    doc: toml::Value,
}

/// Find and parse the base case (a file beside the sweep file, else a
/// preset) and apply the fixed values: the file's `[set]`, then `sets`.
fn load_base(
    raw: &RawSweep,
    file: &Path,
    sets: &[(FieldPath, toml::Value)],
) -> Result<Base, SweepError> {
    let dir = file.parent().unwrap_or(Path::new("."));
    let base_path = dir.join(&raw.base);
    let (text, label, is_file) = if base_path.is_file() {
        let t = std::fs::read_to_string(&base_path).map_err(|source| SweepError::Io {
            path: base_path.clone(),
            source,
        })?;
        (t, base_path.display().to_string(), true)
    } else if let Some(p) = presets::find(&raw.base) {
        (p.text, format!("preset:{}", p.name), false)
    } else {
        return Err(invalid(
            file,
            "base",
            format!(
                "'{}' is neither a case file (looked for {}) nor a built-in case (`diefill presets` lists them)",
                raw.base,
                base_path.display()
            ),
        ));
    };
    let loaded = scenario::parse_any(&text, Path::new(&label))
        .map_err(|e| invalid(file, "base", e.to_string()))?;
    let mut doc = super::path::resolved_document(&loaded);
    let mut fixed: Vec<(FieldPath, toml::Value, String)> = vec![];
    for (k, v) in &raw.set {
        let field = format!("set.\"{k}\"");
        let p = FieldPath::parse(k).map_err(|e| invalid(file, &field, e.to_string()))?;
        fixed.push((p, v.clone(), field));
    }
    for (p, v) in sets {
        fixed.push((p.clone(), v.clone(), "--set".into()));
    }
    for (p, v, field) in &fixed {
        p.set(&mut doc, v.clone())
            .map_err(|e| invalid(file, field, e.to_string()))?;
    }
    Ok(Base {
        text,
        label,
        is_file,
        doc,
    })
}

/// The sweep's name: as given, else the file's stem.
fn sweep_name(raw: &RawSweep, file: &Path) -> String {
    raw.name.clone().unwrap_or_else(|| {
        file.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sweep".into())
    })
}

/// The text stored as `sweep.toml`, which must resume alone: the name
/// written out, a base file referred to as `base.toml`, `sets` merged
/// into `[set]`; the text as given when none of these apply.
fn stored_text(
    text: &str,
    raw: &RawSweep,
    name: &str,
    base_is_file: bool,
    sets: &[(FieldPath, toml::Value)],
) -> String {
    let mut t: toml::Table = toml::from_str(text).expect("parsed above");
    // Stored as sweep.toml, a sweep named after its file would be
    // renamed "sweep" when resumed: write its name out.
    let unnamed = raw.name.is_none();
    if unnamed {
        t.insert("name".into(), toml::Value::String(name.to_string()));
    }
    if base_is_file {
        t.insert("base".into(), toml::Value::String("base.toml".into()));
    }
    if !sets.is_empty() {
        let mut set = raw.set.clone();
        for (p, v) in sets {
            set.insert(p.text.clone(), v.clone());
        }
        t.insert("set".into(), toml::Value::Table(set));
    }
    if base_is_file || !sets.is_empty() || unnamed {
        toml::to_string(&t).expect("a TOML table serialises")
    } else {
        text.to_string()
    }
}

/// One combination of varied values: (parameter index, value) pairs.
type Combo = Vec<(usize, toml::Value)>;

/// The varied fields and their values: the listed points, then the axes.
struct Varied {
    /// Each varied field as written, in order of first appearance.
    parameters: Vec<String>,
    /// The same, parsed.
    paths: Vec<FieldPath>,
    /// The listed points (one empty point when there are none).
    listed: Vec<Combo>,
    /// Each axis: its parameter index and values.
    axes: Vec<(usize, Vec<toml::Value>)>,
}

impl Varied {
    /// Collect the parameters of the listed points and the axes, rejecting
    /// a field varied twice, an empty axis and a varied seed with
    /// replicates.
    fn collect(raw: &RawSweep, file: &Path) -> Result<Varied, SweepError> {
        let mut v = Varied {
            parameters: vec![],
            paths: vec![],
            listed: vec![],
            axes: vec![],
        };
        for (i, pt) in raw.points.iter().enumerate() {
            let mut row = vec![];
            for (k, value) in pt {
                let field = format!("points[{i}].\"{k}\"");
                row.push((v.add(k, &field, raw, file)?, value.clone()));
            }
            v.listed.push(row);
        }
        for (i, a) in raw.axes.iter().enumerate() {
            let field = format!("axes[{i}].path");
            if v.parameters.contains(&a.path) {
                return Err(invalid(
                    file,
                    &field,
                    format!(
                        "'{}' is varied twice (in another axis or in the listed points)",
                        a.path
                    ),
                ));
            }
            if a.values.is_empty() {
                return Err(invalid(
                    file,
                    &format!("axes[{i}].values"),
                    "needs at least one value".into(),
                ));
            }
            let k = v.add(&a.path, &field, raw, file)?;
            v.axes.push((k, a.values.clone()));
        }
        if v.listed.is_empty() {
            v.listed.push(vec![]);
        }
        Ok(v)
    }

    /// The index of parameter `p` (named `field` in messages), added if new.
    fn add(
        &mut self,
        p: &str,
        field: &str,
        raw: &RawSweep,
        file: &Path,
    ) -> Result<usize, SweepError> {
        if let Some(k) = self.parameters.iter().position(|q| q == p) {
            return Ok(k);
        }
        let fp = FieldPath::parse(p).map_err(|e| invalid(file, field, e.to_string()))?;
        if fp.text == "seed" && raw.replicates > 1 {
            return Err(invalid(
                file,
                field,
                "'seed' cannot be varied together with replicates > 1 (replicates set the seeds)"
                    .into(),
            ));
        }
        self.parameters.push(p.to_string());
        self.paths.push(fp);
        Ok(self.parameters.len() - 1)
    }

    /// Cartesian product: listed points × axes, first axis outermost.
    fn combinations(&self) -> Vec<Combo> {
        let mut combos: Vec<Combo> = self.listed.clone();
        for (k, values) in &self.axes {
            let mut next = Vec::with_capacity(combos.len() * values.len());
            for c in &combos {
                for v in values {
                    let mut c = c.clone();
                    c.push((*k, v.clone()));
                    next.push(c);
                }
            }
            combos = next;
        }
        combos
    }
}

/// A point's name: `path=value` of each parameter it sets, or `base`.
fn point_name(parameters: &[String], values: &[Option<toml::Value>]) -> String {
    let parts: Vec<String> = parameters
        .iter()
        .zip(values)
        .filter_map(|(p, v)| {
            v.as_ref()
                .map(|v| format!("{}={}", name_part(p), name_part(&value_label(v))))
        })
        .collect();
    if parts.is_empty() {
        "base".to_string()
    } else {
        parts.join("_")
    }
}

/// One point of the sweep: its values set on the base case.
struct Point {
    name: String,
    /// Value of each parameter (None: the base value).
    values: Vec<Option<toml::Value>>,
    doc: toml::Value,
    /// The seed of its first replicate.
    base_seed: u64,
}

/// Set one combination's values on the base case and read its seed.
fn build_point(
    combo: &Combo,
    varied: &Varied,
    base_doc: &toml::Value,
    file: &Path,
) -> Result<Point, SweepError> {
    let mut values: Vec<Option<toml::Value>> = vec![None; varied.parameters.len()];
    for (k, v) in combo {
        values[*k] = Some(v.clone());
    }
    let point_name = point_name(&varied.parameters, &values);
    let mut doc = base_doc.clone();
    for (k, v) in combo {
        let label = format!("{file}: run {point_name}", file = file.display());
        varied.paths[*k]
            .set(&mut doc, v.clone())
            .map_err(|e| SweepError::Invalid {
                file: PathBuf::from(label),
                field: varied.parameters[*k].clone(),
                what: e.to_string(),
            })?;
    }
    let base_seed = match doc.get("seed") {
        Some(toml::Value::Integer(s)) if *s >= 0 => *s as u64,
        Some(other) => {
            return Err(invalid(
                file,
                "seed",
                format!("run {point_name}: seed must be an integer >= 0, not {other}"),
            ));
        }
        None => 1,
    };
    Ok(Point {
        name: point_name,
        values,
        doc,
        base_seed,
    })
}

/// Replicate `r` of `replicates` of a point: its case built and validated,
/// its cost estimated.
fn plan_run(point: &Point, r: u32, replicates: u32, file: &Path) -> Result<PlannedRun, SweepError> {
    let name = if replicates > 1 {
        format!("{}_rep{r}", point.name)
    } else {
        point.name.clone()
    };
    let seed = point.base_seed + r as u64;
    let mut d = point.doc.clone();
    if let Some(t) = d.as_table_mut() {
        t.insert("seed".into(), toml::Value::Integer(seed as i64));
    }
    let case_text = toml::to_string(&d).expect("a TOML value serialises");
    let label = PathBuf::from(format!("{} [run {name}]", file.display()));
    let l = scenario::parse_any(&case_text, &label).map_err(SweepError::Case)?;
    let resolved = l.case.to_toml();
    let dt = l.case.time_step_fraction * case_rayleigh_step(&l.case);
    let steps = if dt > 0.0 && dt.is_finite() {
        l.case.end_time / dt
    } else {
        1.0
    };
    let gas = if l.case.gas.as_ref().is_some_and(|g| g.enabled) {
        1.2
    } else {
        1.0
    };
    Ok(PlannedRun {
        point: point.name.clone(),
        values: point.values.clone(),
        replicate: r,
        seed,
        scenario_text: l.scenario.as_ref().map(scenario::scenario_to_toml),
        case_hash: hash_text(&resolved),
        bed_key: l.case.settle.is_some().then(|| bed_key(&l.case)),
        cost: l.case.particles.len() as f64 * steps * gas,
        case: l.case,
        name,
    })
}

/// Reject two runs of one name (a point listed twice).
fn check_unique_names(runs: &[PlannedRun], file: &Path) -> Result<(), SweepError> {
    for (i, a) in runs.iter().enumerate() {
        if let Some(b) = runs[..i].iter().find(|b| b.name == a.name) {
            return Err(invalid(
                file,
                "points",
                format!(
                    "two runs have the same name '{}' ({:?} and {:?}): the points repeat",
                    a.name, b.values, a.values
                ),
            ));
        }
    }
    Ok(())
}

/// Reject a requested plot without axes or with a name unfit for a file.
fn check_plots(plots: &[PlotSpec], file: &Path) -> Result<(), SweepError> {
    for (i, p) in plots.iter().enumerate() {
        if p.x.trim().is_empty() || p.y.trim().is_empty() {
            return Err(invalid(
                file,
                &format!("plots[{i}]"),
                "x and y must name a parameter or a summary key".into(),
            ));
        }
        if let Some(n) = &p.name
            && (n.is_empty()
                || !n
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "._-".contains(c)))
        {
            return Err(invalid(
                file,
                &format!("plots[{i}].name"),
                format!("'{n}': use letters, digits, '.', '_' and '-' only"),
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tiny 2-D stationary fill (about 30 discs of 1 mm).
    pub(crate) const TINY: &str = r#"
scenario = "tiny"
dimension = "2d"
end_time = 0.01
seed = 7
[die]
width = 3.0e-3
depth = 2.0e-3
[shoe]
width = 5.0e-3
bed_height = 3.0e-3
velocity = 0.1
[[powder]]
name = "mcc"
diameter = 1.0e-3
density = 1500.0
[settle]
max_time = 0.05
"#;

    fn sweep(extra: &str) -> Result<Sweep, SweepError> {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("tiny.toml"), TINY).unwrap();
        let f = dir.path().join("s.toml");
        let text = format!("base = \"tiny.toml\"\n{extra}");
        std::fs::write(&f, &text).unwrap();
        parse(&text, &f)
    }

    /// A sweep named after its file keeps that name when resumed from
    /// the stored sweep.toml.
    #[test]
    fn the_stored_sweep_keeps_the_file_name_as_its_name() {
        let s = sweep("[[axes]]\npath = \"shoe.velocity\"\nvalues = [0.05, 0.2]\n").unwrap();
        assert_eq!(s.name, "s");
        let stored: toml::Table = toml::from_str(&s.stored_text).unwrap();
        assert_eq!(stored["name"].as_str(), Some("s"));
    }

    #[test]
    fn cartesian_product_first_axis_outermost() {
        let s = sweep(
            "[[axes]]\npath = \"shoe.velocity\"\nvalues = [0.05, 0.2]\n\
             [[axes]]\npath = \"air.enabled\"\nvalues = [false, true]\n",
        )
        .unwrap();
        let names: Vec<&str> = s.runs.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "shoe.velocity=0.05_air.enabled=false",
                "shoe.velocity=0.05_air.enabled=true",
                "shoe.velocity=0.2_air.enabled=false",
                "shoe.velocity=0.2_air.enabled=true",
            ]
        );
        assert_eq!(s.parameters, ["shoe.velocity", "air.enabled"]);
        // The values reach the case: the shoe walls move at v_s, the gas is on.
        let moving = |r: &PlannedRun| {
            r.case
                .walls
                .iter()
                .map(|w| w.velocity.x.abs())
                .fold(0.0, f64::max)
        };
        assert_eq!(moving(&s.runs[0]), 0.05);
        assert_eq!(moving(&s.runs[2]), 0.2);
        assert!(s.runs[0].case.gas.as_ref().is_none_or(|g| !g.enabled));
        assert!(s.runs[1].case.gas.as_ref().is_some_and(|g| g.enabled));
        // Air does not change the bed: both share one settled bed.
        assert_eq!(s.runs[0].bed_key, s.runs[1].bed_key);
        assert_ne!(s.runs[0].case_hash, s.runs[1].case_hash);
    }

    #[test]
    fn listed_points_times_axes() {
        let s = sweep(
            "[[points]]\n\"powder[0].diameter\" = 1.0e-3\n\"powder[0].density\" = 1500.0\n\
             [[points]]\n\"powder[0].diameter\" = 0.9e-3\n\"powder[0].density\" = 3000.0\n\
             [[axes]]\npath = \"air.enabled\"\nvalues = [false, true]\n",
        )
        .unwrap();
        assert_eq!(s.runs.len(), 4);
        assert_eq!(
            s.parameters,
            ["powder[0].density", "powder[0].diameter", "air.enabled"]
        );
        assert_eq!(
            s.runs[2].name,
            "powder0.density=3000_powder0.diameter=0.0009_air.enabled=false"
        );
        let r = &s.runs[3];
        assert!(r.case.particles.iter().all(|p| p.radius == 0.45e-3));
        assert_eq!(r.case.materials[0].density, 3000.0);
    }

    #[test]
    fn replicates_get_consecutive_seeds_and_other_beds() {
        let s = sweep("replicates = 3\n").unwrap();
        let seeds: Vec<u64> = s.runs.iter().map(|r| r.seed).collect();
        assert_eq!(seeds, [7, 8, 9]);
        assert_eq!(
            s.runs.iter().map(|r| r.case.seed).collect::<Vec<_>>(),
            [7, 8, 9]
        );
        assert_eq!(s.runs[1].name, "base_rep1");
        assert_ne!(s.runs[0].bed_key, s.runs[1].bed_key);
        assert_ne!(s.runs[0].case.particles, s.runs[1].case.particles);
    }

    fn err(extra: &str) -> String {
        sweep(extra).unwrap_err().to_string()
    }

    #[test]
    fn rejects_unknown_paths_and_bad_values_before_running() {
        let e = err("[[axes]]\npath = \"shoe.velocty\"\nvalues = [0.1]\n");
        assert!(
            e.contains("s.toml") && e.contains("velocty") && e.contains("unknown"),
            "{e}"
        );
        let e = err("[[axes]]\npath = \"powder[1].diameter\"\nvalues = [1e-3]\n");
        assert!(e.contains("has 1 entries"), "{e}");
        let e = err("[[axes]]\npath = \"shoe.velocity\"\nvalues = [\"fast\"]\n");
        assert!(e.contains("s.toml") && e.contains("velocity"), "{e}");
        let e = err("[[axes]]\npath = \"shoe.velocity\"\nvalues = [-1.0]\n");
        assert!(e.contains("s.toml") && e.contains("velocity"), "{e}");
        let e = err("[[axes]]\npath = \"shoe..velocity\"\nvalues = [0.1]\n");
        assert!(e.contains("axes[0].path"), "{e}");
        let e = err("[[axes]]\npath = \"shoe.velocity\"\nvalues = []\n");
        assert!(e.contains("axes[0].values"), "{e}");
        let e = err("[[axes]]\npath = \"shoe.velocity\"\nvalues = [0.1]\n\
             [[axes]]\npath = \"shoe.velocity\"\nvalues = [0.2]\n");
        assert!(e.contains("axes[1].path") && e.contains("twice"), "{e}");
        let e = err("replicates = 0\n");
        assert!(e.contains("replicates"), "{e}");
        let e = err("replicates = 2\n[[axes]]\npath = \"seed\"\nvalues = [1, 2]\n");
        assert!(e.contains("seed"), "{e}");
        let e = err("colour = 1\n");
        assert!(e.contains("s.toml") && e.contains("colour"), "{e}");
        let e = err("[[axes]]\npath = \"shoe.velocity\"\nvalues = [0.1, 0.1]\n");
        assert!(e.contains("same name"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("s.toml");
        let e = parse("base = \"no-such-case\"\n", &f)
            .unwrap_err()
            .to_string();
        assert!(e.contains("base") && e.contains("no-such-case"), "{e}");
    }

    #[test]
    fn a_preset_base_and_explicit_level_paths() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("s.toml");
        let s = parse(
            "base = \"two-sphere-impact-3d\"\n[[axes]]\npath = \"materials[0].friction\"\nvalues = [0.1, 0.5]\n",
            &f,
        )
        .unwrap();
        assert_eq!(s.base, "preset:two-sphere-impact-3d");
        assert_eq!(s.runs[1].case.materials[0].friction, 0.5);
    }
}
