//! The plots across the runs of a sweep: M* vs the Beverloo group, M̄ and
//! δ vs the shoe speed with the fitted critical velocity.

use super::{Chart, Scale, Series, Style};
use crate::analysis::critical_velocity::CriticalVelocityFit;
use crate::output::render::{RenderError, categorical, short_number};
use crate::output::summary::{Summary, defined, first_defined};
use std::path::{Path, PathBuf};

/// One run of a sweep: the series it belongs to in the plots against the
/// shoe speed (e.g. "air", "vacuum"), the series in the plot against the
/// powder's dimensionless group (default: the same), and its summary.json.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRun {
    pub series: String,
    pub group_series: Option<String>,
    pub summary: Summary,
}

/// Series of (x, y) from the runs, grouped by series name in first-seen order.
fn grouped(
    runs: &[SweepRun],
    x: impl Fn(&Summary) -> Option<f64>,
    y: impl Fn(&Summary) -> Option<f64>,
) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut out: Vec<(String, Vec<(f64, f64)>)> = vec![];
    for r in runs {
        let (Some(xv), Some(yv)) = (x(&r.summary), defined(y(&r.summary))) else {
            continue;
        };
        match out.iter_mut().find(|(s, _)| *s == r.series) {
            Some((_, v)) => v.push((xv, yv)),
            None => out.push((r.series.clone(), vec![(xv, yv)])),
        }
    }
    for (_, v) in &mut out {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// Plots across the runs of a sweep into `out`: M* vs
/// (η*)^(−2/5)(d_p*)^(3/5) (`beverloo_group`), M̄ vs v_s and δ vs v_s
/// (log–log) with the fitted δ = (v_c/v_s)^α of each series in `fits`
/// (series name, fit from `analysis::critical_velocity`), drawn as
/// min(1, (v_c/v_s)^α).
pub fn write_sweep_plots(
    out: &Path,
    runs: &[SweepRun],
    fits: &[(String, CriticalVelocityFit)],
) -> Result<Vec<PathBuf>, RenderError> {
    let mut written = vec![];
    let speed = |s: &Summary| Some(defined(s.shoe_speed_m_s).unwrap_or(0.0));

    let by_group: Vec<SweepRun> = runs
        .iter()
        .map(|r| SweepRun {
            series: r.group_series.clone().unwrap_or_else(|| r.series.clone()),
            ..r.clone()
        })
        .collect();
    let g = grouped(
        &by_group,
        |s| first_defined(s.beverloo_group.as_ref()),
        |s| s.m_star,
    );
    if !g.is_empty() {
        let mut c = Chart::new(
            "Dimensionless discharge rate",
            "(η*)^(-2/5) (d_p*)^(3/5)",
            "beverloo_group",
            "M*",
            "m_star",
        );
        c.x_scale = Scale::Log;
        for (label, pts) in g {
            c.series.push(Series::new(&label, pts, Style::Markers));
        }
        written.push(c.save(out, "m_star_vs_group")?);
    }

    // Against the shoe speed only when the runs have more than one.
    let mut speeds: Vec<f64> = runs.iter().filter_map(|r| speed(&r.summary)).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    if speeds.len() < 2 {
        return Ok(written);
    }
    let g = grouped(runs, speed, |s| s.mean_mass_flow_kg_s);
    if !g.is_empty() {
        let mut c = Chart::new(
            "Mean mass flow rate vs shoe speed",
            "shoe speed v_s (m/s)",
            "shoe_speed_m_s",
            "mean mass flow rate (kg/s)",
            "mean_mass_flow_kg_s",
        );
        for (label, pts) in g {
            c.series.push(Series::new(&label, pts, Style::LineMarkers));
        }
        written.push(c.save(out, "mean_flow_vs_shoe_speed")?);
    }

    let g = grouped(runs, speed, |s| s.fill_ratio);
    let g: Vec<_> = g
        .into_iter()
        .map(|(l, v)| {
            (
                l,
                v.into_iter()
                    .filter(|p| p.0 > 0.0 && p.1 > 0.0)
                    .collect::<Vec<_>>(),
            )
        })
        .filter(|(_, v)| !v.is_empty())
        .collect();
    if !g.is_empty() {
        let mut c = Chart::new(
            "Fill ratio vs shoe speed",
            "shoe speed v_s (m/s)",
            "shoe_speed_m_s",
            "fill ratio δ",
            "fill_ratio",
        );
        c.x_scale = Scale::Log;
        c.y_scale = Scale::Log;
        let (lo, hi) = g
            .iter()
            .flat_map(|(_, v)| v.iter().map(|p| p.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        let names: Vec<String> = g.iter().map(|(l, _)| l.clone()).collect();
        for (label, pts) in g {
            c.series.push(Series::new(&label, pts, Style::Markers));
        }
        for (label, f) in fits {
            let k = names
                .iter()
                .position(|n| n == label)
                .unwrap_or(names.len() + c.series.len());
            let (a, b) = (lo.min(f.v_c), hi.max(f.v_c));
            let pts = (0..=64)
                .map(|i| {
                    let v = a * (b / a).powf(i as f64 / 64.0);
                    (v, (f.v_c / v).powf(f.alpha).min(1.0))
                })
                .collect();
            c.series.push(Series {
                colour: Some(categorical(k)),
                ..Series::new(
                    &format!(
                        "{label}: v_c = {} m/s, α = {}",
                        short_number(f.v_c),
                        short_number(f.alpha)
                    ),
                    pts,
                    Style::Dashed,
                )
            });
        }
        written.push(c.save(out, "fill_ratio_vs_shoe_speed")?);
    }
    Ok(written)
}
