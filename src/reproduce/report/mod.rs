//! The chapter reports of `diefill reproduce`: each chapter's curves drawn
//! across all its sweeps, its tables, the measured values set against the
//! physical expectations of docs/spec/scenarios.md, the fidelity and every reduction;
//! and the index page. Each chapter also writes `summary.json` with the same
//! findings for scripts.
//!
//! One file per chapter (`stationary.rs` ch3, `shoe_speed.rs` ch4 and ch6,
//! `density_mixtures.rs` ch5, `models.rs` ch7, `size_mixtures.rs` ch8),
//! `pages.rs` for the HTML pages and summary.json; the helpers they share
//! are here.

mod density_mixtures;
mod models;
mod pages;
mod shoe_speed;
mod size_mixtures;
mod stationary;
#[cfg(test)]
mod tests;

pub use pages::{write_chapter, write_index};

use super::analysis::Row;
use crate::output::plot::{Chart, read_table};
use crate::output::render::short_number;
use crate::output::report::html;
use crate::output::summary::defined;
use crate::sweep::SweepError;
use serde_json::{Map, Value};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A measured value set against what docs/spec/scenarios.md expects.
#[derive(Debug, Clone)]
pub struct Finding {
    pub what: String,
    pub measured: String,
    pub expected: String,
    /// None: not enough runs to judge.
    pub agrees: Option<bool>,
}

/// What a chapter's analysis produced.
#[derive(Debug, Default)]
struct Page {
    /// Plot files (relative to the chapter directory) with captions.
    figures: Vec<(String, String)>,
    /// HTML tables with their headings.
    tables: Vec<(String, String)>,
    findings: Vec<Finding>,
    measured: Map<String, Value>,
}

impl Page {
    fn figure(&mut self, png: Option<PathBuf>, caption: &str) {
        if let Some(p) = png
            && let Some(name) = p.file_name()
        {
            self.figures
                .push((format!("plots/{}", name.to_string_lossy()), caption.into()));
        }
    }

    fn finding(&mut self, what: &str, measured: String, expected: &str, agrees: Option<bool>) {
        self.findings.push(Finding {
            what: what.into(),
            measured,
            expected: expected.into(),
            agrees,
        });
    }
}

type Res<T> = Result<T, SweepError>;

fn save(c: Chart, plots: &Path, name: &str) -> Res<Option<PathBuf>> {
    if c.series.iter().all(|s| s.points.is_empty()) {
        return Ok(None);
    }
    Ok(Some(c.save(plots, name)?))
}

fn sn(x: f64) -> String {
    short_number(x)
}

fn opt(x: Option<f64>) -> String {
    x.map(sn).unwrap_or_else(|| "–".into())
}

/// A table from a header and rows of cells (already text).
fn table(head: &[&str], rows: &[Vec<String>]) -> String {
    let mut t = String::from("<table><tr>");
    for h in head {
        let _ = write!(t, "<th>{}</th>", html(h));
    }
    t.push_str("</tr>\n");
    for r in rows {
        t.push_str("<tr>");
        for c in r {
            let _ = write!(t, "<td>{}</td>", html(c));
        }
        t.push_str("</tr>\n");
    }
    t.push_str("</table>\n");
    t
}

/// The die mass (or another column) of a run over time.
fn curve(row: &Row, file: &str, column: &str) -> Res<Vec<(f64, f64)>> {
    Ok(match read_table(&row.dir.join(file))? {
        Some(t) => match (t.column("time_s"), t.column(column)) {
            (Some(a), Some(b)) => t.pairs(a, b),
            _ => vec![],
        },
        None => vec![],
    })
}

/// The powder of a one-species run, in words.
fn powder(r: &Row) -> String {
    let p = &r.scenario.powder[0];
    let d = defined(r.summary.mean_diameter_m)
        .or(p.diameter)
        .unwrap_or(0.0);
    format!(
        "{} µm, {} kg/m³, die {} mm",
        sn(d * 1e6),
        sn(p.density),
        sn(r.scenario.die.width * 1e3)
    )
}
