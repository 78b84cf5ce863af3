//! Chapter 3, the stationary shoe: the baseline fill, M* and the air/vacuum
//! flow ratio against the air-sensitivity measures, the regime boundary.

use super::{Page, Res, curve, opt, powder, save, sn, table};
use crate::output::plot::{Chart, RefLine, Scale, Series, Style, die_mass_chart};
use crate::output::summary::{defined, first_defined};
use crate::reproduce::analysis::{self, Boundary, Pair, Row, pairs, regime_boundary, series};
use serde_json::json;
use std::path::Path;

pub(super) fn ch3(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    baseline(rows, plots, p)?;
    let pr = pairs(rows);
    let ratio = |x: &dyn Fn(&Row) -> Option<f64>| -> Vec<(f64, f64)> {
        pr.iter()
            .filter_map(|q: &Pair| Some((x(q.vacuum)?, q.flow_ratio()?)))
            .collect()
    };
    let xi_ratio = ratio(&xi);
    let group_ratio = ratio(&group);
    let b_xi = regime_boundary(&xi_ratio);
    let b_group = regime_boundary(&group_ratio);
    let vac: Vec<f64> = rows
        .iter()
        .filter(|r| !r.air())
        .filter_map(m_star)
        .collect();
    let vac_mean = analysis::mean_std(&vac);
    let group_measure = Measure {
        x: group,
        key: "beverloo_group",
        label: "(η*)^(-2/5) (d_p*)^(3/5)",
        name: "group",
    };
    let xi_measure = Measure {
        x: xi,
        key: "air_sensitivity_xi",
        label: "Ar·Φ_p",
        name: "xi",
    };
    for (m, b, pts) in [
        (&group_measure, b_group, &group_ratio),
        (&xi_measure, b_xi, &xi_ratio),
    ] {
        measure_plots(rows, plots, p, m, b, pts, vac_mean)?;
    }
    powders_table(&pr, p);
    vacuum_findings(p, &vac, vac_mean, &xi_ratio);
    boundary_findings(p, b_xi, b_group);
    Ok(())
}

fn m_star(r: &Row) -> Option<f64> {
    defined(r.summary.m_star)
}

fn xi(r: &Row) -> Option<f64> {
    first_defined(r.summary.air_sensitivity_xi.as_ref())
}

fn group(r: &Row) -> Option<f64> {
    first_defined(r.summary.beverloo_group.as_ref())
}

/// The baseline's die mass against time, in air and in vacuum.
fn baseline(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    let mut mass = vec![];
    for r in rows.iter().filter(|r| r.sweep == "ch3-baseline") {
        let label = format!("{} (seed {})", r.medium(), r.scenario.seed);
        mass.push((label, curve(r, "die_mass.csv", "mass_kg")?));
    }
    let mut c = die_mass_chart(&mass);
    c.title = "Baseline (50 µm, 1500 kg/m³, die 2 mm): die mass vs time".into();
    p.figure(
        save(c, plots, "baseline_die_mass")?,
        "Baseline fill in air and in vacuum: mass in the die against time.",
    );

    Ok(())
}

/// An air-sensitivity measure a chapter plots against.
struct Measure {
    x: fn(&Row) -> Option<f64>,
    /// CSV column and axis label.
    key: &'static str,
    label: &'static str,
    /// File name part.
    name: &'static str,
}

/// M* and the air/vacuum flow ratio (`pts`) against the measure `m`,
/// with the boundary `b` fitted to the ratios; `vac_mean` is the vacuum
/// M* (mean, std).
fn measure_plots(
    rows: &[Row],
    plots: &Path,
    p: &mut Page,
    m: &Measure,
    b: Option<Boundary>,
    pts: &[(f64, f64)],
    vac_mean: Option<(f64, f64)>,
) -> Res<()> {
    let (x, key, label, name) = (m.x, m.key, m.label, m.name);
    let medium = |r: &Row| Some(r.medium().to_string());
    let mut c = Chart::new(&format!("M* vs {label}"), label, key, "M*", "m_star");
    c.x_scale = Scale::Log;
    for (l, s) in series(rows, medium, x, m_star) {
        c.series.push(Series::new(&l, s, Style::Markers));
    }
    if let (Some(b), Some((m, _))) = (b, vac_mean) {
        c.series.push(boundary_curve(&b, m, pts, "air fit"));
    }
    p.figure(
        save(c, plots, &format!("m_star_vs_{name}"))?,
        &format!("M* against {label}, every powder in air and in vacuum; dashed: the power law fitted to the air runs, meeting the vacuum mean at the regime boundary."),
    );
    let mut c = Chart::new(
        &format!("Air/vacuum flow ratio vs {label}"),
        label,
        key,
        "M̄(air) / M̄(vacuum)",
        "flow_ratio",
    );
    c.x_scale = Scale::Log;
    c.series
        .push(Series::new("powders", pts.to_vec(), Style::Markers));
    if let Some(b) = b {
        c.series.push(boundary_curve(&b, 1.0, pts, "fit"));
    }
    c.ref_lines.push(RefLine {
        value: 1.0,
        label: "as in vacuum".into(),
    });
    p.figure(
        save(c, plots, &format!("flow_ratio_vs_{name}"))?,
        &format!("Air/vacuum ratio of M̄ against {label}; the boundary is where the fitted power law reaches 1 (ratios above {} are left out of the fit).", analysis::AIR_SENSITIVE_RATIO),
    );
    Ok(())
}

/// The table of powders: the measures, M* in both media, the flow ratio
/// and the predicted regime.
fn powders_table(pr: &[Pair], p: &mut Page) {
    let mut t = vec![];
    for q in pr {
        t.push(vec![
            powder(q.vacuum),
            opt(xi(q.vacuum)),
            opt(first_defined(
                q.vacuum.summary.air_sensitivity_index.as_ref(),
            )),
            opt(group(q.vacuum)),
            opt(m_star(q.vacuum)),
            opt(m_star(q.air)),
            opt(q.flow_ratio()),
            q.vacuum
                .summary
                .regime
                .as_deref()
                .unwrap_or("–")
                .to_string(),
        ]);
    }
    p.tables.push((
        "Powders in vacuum and in air".into(),
        table(
            &[
                "powder",
                "ξ = Ar·Φ_p",
                "ζ",
                "(η*)^(-2/5)(d_p*)^(3/5)",
                "M* vacuum",
                "M* air",
                "M̄ air / vacuum",
                "predicted regime",
            ],
            &t,
        ),
    ));
}

/// M* in vacuum over all powders, and the flow ratio from the most to the
/// least air-sensitive powder.
fn vacuum_findings(
    p: &mut Page,
    vac: &[f64],
    vac_mean: Option<(f64, f64)>,
    xi_ratio: &[(f64, f64)],
) {
    if let Some((m, s)) = vac_mean {
        let cv = if m > 0.0 { s / m } else { f64::NAN };
        p.measured.insert("m_star_vacuum_mean".into(), json!(m));
        p.measured.insert("m_star_vacuum_std".into(), json!(s));
        p.finding(
            "M* in vacuum over all powders",
            format!(
                "{} ± {} (coefficient of variation {:.0} %, {} runs)",
                sn(m),
                sn(s),
                cv * 100.0,
                vac.len()
            ),
            "roughly constant (Beverloo scaling)",
            (vac.len() >= 3).then_some(cv < 0.15),
        );
    }
    let mut by_xi: Vec<(f64, f64)> = xi_ratio.to_vec();
    by_xi.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Pairs lacking ξ or M̄ (a run whose die stayed empty) are not in xi_ratio.
    if by_xi.len() >= 2 {
        let (lo, hi) = (by_xi[0], by_xi[by_xi.len() - 1]);
        p.finding(
            "air/vacuum flow ratio, most to least air-sensitive powder",
            format!(
                "{} at ξ = {} to {} at ξ = {}",
                sn(lo.1),
                sn(lo.0),
                sn(hi.1),
                sn(hi.0)
            ),
            "well below 1 for small, light powders; near 1 for large, heavy (air-inert) ones",
            Some(lo.1 < hi.1 && hi.1 > 0.85),
        );
    }
}

/// The regime boundaries ξ_c and of the Beverloo group found from the data.
fn boundary_findings(p: &mut Page, b_xi: Option<Boundary>, b_group: Option<Boundary>) {
    match b_xi {
        Some(b) => {
            p.measured.insert("xi_c".into(), json!(b.x_c));
            p.measured.insert("xi_c_exponent".into(), json!(b.exponent));
            p.measured
                .insert("xi_c_r_squared".into(), json!(b.r_squared));
            let f = b.x_c / 9.56e6;
            p.finding(
                "regime boundary ξ_c from the data",
                format!(
                    "{} (M̄ ratio ∝ ξ^{} over {} powders, R² {})",
                    sn(b.x_c),
                    sn(b.exponent),
                    b.points,
                    sn(b.r_squared)
                ),
                "ξ_c = 9.56e6 (the study's, dies 2–18 mm)",
                Some((1.0 / 3.0..=3.0).contains(&f)),
            );
        }
        None => p.finding(
            "regime boundary ξ_c from the data",
            "not found (fewer than two air-sensitive powders with a rising ratio)".into(),
            "ξ_c = 9.56e6",
            None,
        ),
    }
    if let Some(b) = b_group {
        p.measured.insert("beverloo_group_c".into(), json!(b.x_c));
    }
}

/// The fitted power law y = level (x/x_c)^b up to x_c, then level, over
/// the range of `pts` and x_c.
fn boundary_curve(b: &Boundary, level: f64, pts: &[(f64, f64)], what: &str) -> Series {
    let lo = pts.iter().map(|p| p.0).fold(b.x_c, f64::min);
    let hi = pts.iter().map(|p| p.0).fold(b.x_c, f64::max);
    let v = (0..=64)
        .map(|i| {
            let x = lo * (hi / lo).powf(i as f64 / 64.0);
            (x, level * (x / b.x_c).powf(b.exponent).min(1.0))
        })
        .collect();
    Series::new(
        &format!("{what}: boundary at {}", sn(b.x_c)),
        v,
        Style::Dashed,
    )
}
