//! Chapters 4 and 6, against the shoe speed: the fill ratio with the
//! critical-velocity fits per case and medium (moving shoe), and suction
//! filling set against gravity filling.

use super::{Page, Res, opt, sn, table};
use crate::analysis::critical_velocity::CriticalVelocityFit;
use crate::output::plot::{SweepRun, write_sweep_plots};
use crate::output::summary::defined;
use crate::reproduce::analysis::{self, Row, series};
use serde_json::json;
use std::path::Path;

/// Speed plots with fits, one series per `label`; the fits' table and
/// findings are the caller's.
fn speed_plots(
    rows: &[Row],
    plots: &Path,
    p: &mut Page,
    label: impl Fn(&Row) -> Option<String>,
) -> Res<Vec<(String, Result<CriticalVelocityFit, String>)>> {
    let groups = series(
        rows,
        &label,
        |r| Some(r.shoe_speed()),
        |r| defined(r.summary.fill_ratio),
    );
    let fits = analysis::critical_velocities(&groups);
    let runs: Vec<SweepRun> = rows
        .iter()
        .filter_map(|r| {
            Some(SweepRun {
                series: label(r)?,
                group_series: None,
                summary: r.summary.clone(),
            })
        })
        .collect();
    let ok: Vec<(String, CriticalVelocityFit)> = fits
        .iter()
        .filter_map(|(l, f)| Some((l.clone(), *f.as_ref().ok()?)))
        .collect();
    for f in write_sweep_plots(plots, &runs, &ok)? {
        let name = f
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        let caption = match name.as_str() {
            "mean_flow_vs_shoe_speed" => "Mean mass flow rate M̄ against the shoe speed.",
            "fill_ratio_vs_shoe_speed" => {
                "Fill ratio δ against the shoe speed (log–log); dashed: the fitted δ = min(1, (v_c/v_s)^α)."
            }
            _ => continue,
        };
        p.figure(Some(f), caption);
    }
    let mut t = vec![];
    for (l, f) in &fits {
        t.push(match f {
            Ok(f) => vec![
                l.clone(),
                format!("{} ± {}", sn(f.v_c), opt(f.v_c_stderr)),
                format!("{} ± {}", sn(f.alpha), opt(f.alpha_stderr)),
                sn(f.r_squared),
                format!("{} of {}", f.points, f.runs),
            ],
            Err(e) => vec![
                l.clone(),
                format!("no fit: {e}"),
                "–".into(),
                "–".into(),
                "–".into(),
            ],
        });
        if let Ok(f) = f {
            p.measured.insert(format!("v_c[{l}]"), json!(f.v_c));
            p.measured.insert(format!("alpha[{l}]"), json!(f.alpha));
        }
    }
    p.tables.push((
        "Critical shoe velocity".into(),
        table(&["series", "v_c (m/s)", "α", "R²", "runs fitted"], &t),
    ));
    let mut t = vec![];
    for r in rows {
        if let Some(l) = label(r) {
            t.push(vec![
                l,
                sn(r.shoe_speed()),
                opt(defined(r.summary.mean_mass_flow_kg_s)),
                opt(defined(r.summary.fill_ratio)),
                opt(defined(r.summary.fill_time_s)),
            ]);
        }
    }
    p.tables.push((
        "Runs".into(),
        table(&["series", "v_s (m/s)", "M̄ (kg/s)", "δ", "T̄ (s)"], &t),
    ));
    Ok(fits)
}

fn fitted<'a>(
    fits: &'a [(String, Result<CriticalVelocityFit, String>)],
    label: &str,
) -> Option<&'a CriticalVelocityFit> {
    fits.iter().find(|(l, _)| l == label)?.1.as_ref().ok()
}

pub(super) fn ch4(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    let case = |r: &Row| r.sweep.strip_prefix("ch4-case").map(str::to_string);
    let fits = speed_plots(rows, plots, p, |r| {
        Some(format!("case {}, {}", case(r)?, r.medium()))
    })?;
    // δ = 1 at the lowest speeds.
    let slow: Vec<f64> = rows
        .iter()
        .filter(|r| r.shoe_speed() > 0.0)
        .filter(|r| {
            let min = rows
                .iter()
                .filter(|q| q.sweep == r.sweep && q.air() == r.air())
                .map(Row::shoe_speed)
                .fold(f64::INFINITY, f64::min);
            r.shoe_speed() == min
        })
        .filter_map(|r| defined(r.summary.fill_ratio))
        .collect();
    if let Some((m, _)) = analysis::mean_std(&slow) {
        let lo = slow.iter().copied().fold(f64::INFINITY, f64::min);
        p.finding(
            "δ at each series' lowest shoe speed",
            format!("mean {}, lowest {} ({} series)", sn(m), sn(lo), slow.len()),
            "δ = 1 at low v_s (a complete fill; δ is measured against the settled bed's density, so a looser fill shows as a few per cent less)",
            Some(lo > 0.85),
        );
    }
    for c in ["1", "2", "3"] {
        let (v, a) = (
            fitted(&fits, &format!("case {c}, vacuum")),
            fitted(&fits, &format!("case {c}, air")),
        );
        if let (Some(v), Some(a)) = (v, a) {
            let ratio = a.v_c / v.v_c;
            p.measured
                .insert(format!("v_c_air_over_vacuum[case {c}]"), json!(ratio));
            let (expected, agrees) = if c == "1" {
                ("lower in air (90 µm is air-sensitive)", ratio < 1.0)
            } else {
                (
                    "about the same in air (340 µm, 3000 kg/m³ is air-inert)",
                    (0.7..=1.4).contains(&ratio),
                )
            };
            p.finding(
                &format!("case {c}: v_c in air / v_c in vacuum"),
                format!("{} / {} = {}", sn(a.v_c), sn(v.v_c), sn(ratio)),
                expected,
                Some(agrees),
            );
        }
    }
    Ok(())
}

pub(super) fn ch6(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    let mode = |r: &Row| {
        if r.scenario.powder.len() != 1 {
            return None;
        }
        Some(match r.scenario.filling.punch_velocity {
            Some(v) => format!("suction, punch {} mm/s", sn(v * 1e3)),
            None => format!("gravity, {}", r.medium()),
        })
    };
    let fits = speed_plots(rows, plots, p, mode)?;
    let flow = |label: &str, moving: bool| -> Option<f64> {
        rows.iter()
            .filter(|r| mode(r).as_deref() == Some(label) && (r.shoe_speed() > 0.0) == moving)
            .filter_map(|r| defined(r.summary.mean_mass_flow_kg_s))
            .next()
    };
    if let (Some(s), Some(g), Some(v)) = (
        flow("suction, punch 100 mm/s", false),
        flow("gravity, air", false),
        flow("gravity, vacuum", false),
    ) {
        p.measured
            .insert("flow_suction100_over_gravity_air".into(), json!(s / g));
        p.finding(
            "stationary shoe: M̄ with suction (punch 100 mm/s) / M̄ by gravity in air",
            format!("{} / {} = {} (vacuum: {})", sn(s), sn(g), sn(s / g), sn(v)),
            "suction raises the flow rate above gravity filling in air",
            Some(s > g),
        );
    }
    if let (Some(s), Some(g)) = (
        fitted(&fits, "suction, punch 100 mm/s"),
        fitted(&fits, "gravity, air"),
    ) {
        p.finding(
            "v_c with suction (punch 100 mm/s) / v_c by gravity in air",
            format!("{} / {} = {}", sn(s.v_c), sn(g.v_c), sn(s.v_c / g.v_c)),
            "higher with suction (the punch draws powder and air into the die)",
            Some(s.v_c > g.v_c),
        );
    }
    Ok(())
}
