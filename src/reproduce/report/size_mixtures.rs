//! Chapter 8, binary size mixtures: the fines fractions of the sample and
//! the die during filling, and per die cell at the end.

use super::{Page, Res, opt, save, sn, table};
use crate::output::plot::{Chart, RefLine, Series, Style};
use crate::output::summary::defined;
use crate::reproduce::analysis::{self, Row};
use serde_json::json;
use std::path::Path;

pub(super) fn ch8(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    let mut charts = FinesCharts::new();
    let mut t = vec![];
    let mut x_f = None;
    let mut limit = None;
    for r in rows {
        let Some(fines) = r.summary.fines_species.as_deref() else {
            continue;
        };
        x_f = x_f.or(defined(r.summary.fines_mass_fraction_bed));
        limit = limit.or(defined(r.summary.limiting_fines_fraction));
        let label = format!("v_s = {} m/s, {}", sn(r.shoe_speed()), r.medium());
        let h = analysis::fines_history(r, fines)?;
        charts.add(r, &label, &h);
        let first = h.iter().find_map(|q| q.2);
        t.push(vec![
            label,
            opt(defined(r.summary.fines_fraction_die)),
            opt(first),
            opt(defined(r.summary.fill_ratio)),
            opt(defined(r.summary.mean_mass_flow_kg_s)),
        ]);
        if let (Some(first), Some(xf)) = (first, defined(r.summary.fines_mass_fraction_bed)) {
            p.measured.insert(
                format!("first_sample_fines_over_xf[{}]", r.run),
                json!(first / xf),
            );
        }
    }
    charts.save(plots, p, x_f, limit)?;
    p.tables.push((
        "Runs".into(),
        table(
            &[
                "run",
                "die fines fraction",
                "first sample x_i^s",
                "δ",
                "M̄ (kg/s)",
            ],
            &t,
        ),
    ));
    early_fines_finding(rows, p);
    Ok(())
}

/// The chapter's charts: the die's and the sample's fines fraction during
/// filling, per die column and layer at the end; one series per run.
struct FinesCharts {
    xd: Chart,
    xs: Chart,
    cols: Chart,
    lays: Chart,
}

impl FinesCharts {
    fn new() -> FinesCharts {
        let mut c = FinesCharts {
            xd: Chart::new(
                "Transient die fines fraction",
                "m / m_total",
                "mass_fraction",
                "x^d = m^f / m",
                "x_d",
            ),
            xs: Chart::new(
                "Sample fines fraction",
                "m / m_total",
                "mass_fraction",
                "x_i^s = Δm_i^f / Δm_i",
                "x_s",
            ),
            cols: Chart::new(
                "Fines fraction per die column",
                "column (1 = left)",
                "column",
                "x_i / x_f",
                "x_over_xf",
            ),
            lays: Chart::new(
                "Fines fraction per die layer",
                "layer (1 = top)",
                "layer",
                "x_i / x_f",
                "x_over_xf",
            ),
        };
        c.cols.x_integer = true;
        c.lays.x_integer = true;
        c
    }

    /// The series of run `r` (fines history `h`).
    fn add(&mut self, r: &Row, label: &str, h: &[(f64, f64, Option<f64>)]) {
        self.xd.series.push(Series::new(
            label,
            h.iter().map(|q| (q.0, q.1)).collect(),
            Style::Line,
        ));
        self.xs.series.push(Series::new(
            label,
            h.iter().filter_map(|q| Some((q.0, q.2?))).collect(),
            Style::LineMarkers,
        ));
        for (chart, cells) in [
            (&mut self.cols, &r.summary.fines_fraction_columns),
            (&mut self.lays, &r.summary.fines_fraction_layers),
        ] {
            let v: Vec<(f64, f64)> = cells
                .iter()
                .flatten()
                .enumerate()
                .filter(|(_, x)| x.is_finite())
                .map(|(i, &x)| (i as f64 + 1.0, x))
                .collect();
            chart.series.push(Series::new(label, v, Style::LineMarkers));
        }
    }

    /// Add the reference lines (x_f, x_f^L) and save the charts as the
    /// chapter's figures.
    fn save(mut self, plots: &Path, p: &mut Page, x_f: Option<f64>, limit: Option<f64>) -> Res<()> {
        for (c, v) in [(&mut self.xd, x_f), (&mut self.xs, x_f)] {
            if let Some(v) = v {
                c.ref_lines.push(RefLine {
                    value: v,
                    label: "x_f (bed)".into(),
                });
            }
        }
        if let Some(l) = limit {
            self.xs.ref_lines.push(RefLine {
                value: l,
                label: "x_f^L = 4/(4 + d_c/d_f)".into(),
            });
        }
        for (c, name, caption) in [
            (
                self.xd,
                "fines_transient",
                "Transient die fines fraction x^d(t) = m^f/m against the fraction of the final die mass.",
            ),
            (
                self.xs,
                "fines_sample",
                "Fines fraction of the mass entering the die in each sample interval, x_i^s, against m/m_total; lines: the bed's x_f and the limiting fraction x_f^L.",
            ),
            (
                self.cols,
                "fines_columns",
                "Fines fraction per die column after filling, normalised by x_f.",
            ),
            (
                self.lays,
                "fines_layers",
                "Fines fraction per die layer after filling, normalised by x_f.",
            ),
        ] {
            p.figure(save(c, plots, name)?, caption);
        }
        Ok(())
    }
}

/// With a moving shoe the fines arrive first: the mean x_i^s over the
/// first fifth of the die mass against x_f.
fn early_fines_finding(rows: &[Row], p: &mut Page) {
    let moving: Vec<&Row> = rows.iter().filter(|r| r.shoe_speed() > 0.0).collect();
    let early: Vec<(f64, f64)> = moving
        .iter()
        .filter_map(|r| {
            let h = analysis::fines_history(r, r.summary.fines_species.as_deref()?).ok()?;
            let xf = defined(r.summary.fines_mass_fraction_bed)?;
            // Mean x_i^s over the first fifth of the die mass.
            let v: Vec<f64> = h
                .iter()
                .filter(|q| q.0 <= 0.2)
                .filter_map(|q| q.2)
                .collect();
            Some((analysis::mean_std(&v)?.0, xf))
        })
        .collect();
    if !early.is_empty() {
        p.finding(
            "moving shoe: mean x_i^s over the first 20 % of the die mass, against x_f",
            early
                .iter()
                .map(|(a, b)| format!("{} vs {}", sn(*a), sn(*b)))
                .collect::<Vec<_>>()
                .join("; "),
            "above x_f: fines percolate through the moving coarse bed and arrive first",
            Some(early.iter().all(|(a, b)| a > b)),
        );
    }
}
