//! Chapter 7, the 3-D models: thin slice and full 3-D against 2-D.

use super::{Page, Res, curve, opt, save, sn, table};
use crate::output::plot::m_over_phi_chart;
use crate::output::summary::defined;
use crate::reproduce::analysis::Row;
use serde_json::json;
use std::path::Path;

pub(super) fn ch7(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    let model = |r: &Row| match r.scenario.dimension {
        crate::scenario::schema::ScenarioDimension::Two => "2-D",
        crate::scenario::schema::ScenarioDimension::ThinSlice => "thin slice",
        crate::scenario::schema::ScenarioDimension::Three => "full 3-D",
    };
    let mono: Vec<&Row> = rows
        .iter()
        .filter(|r| r.scenario.powder.len() == 1)
        .collect();
    let mut curves = vec![];
    let mut t = vec![];
    for r in &mono {
        let label = format!("{}, {}", model(r), r.medium());
        curves.push((label.clone(), curve(r, "m_over_phi.csv", "m_over_phi")?));
        t.push(vec![
            label,
            r.summary.particles.to_string(),
            opt(defined(r.summary.m_star)),
            opt(defined(r.summary.fill_time_s)),
            opt(defined(r.summary.mean_mass_flow_kg_s)),
        ]);
    }
    let mut c = m_over_phi_chart(&curves, None);
    c.title = "m/φ vs time: 2-D, thin slice, full 3-D".into();
    p.figure(save(c, plots, "m_over_phi_models")?, "Normalised cumulative die mass m/φ against time for the three models (its mean slope is M*).");
    p.tables.push((
        "Models".into(),
        table(&["model", "particles", "M*", "T̄ (s)", "M̄ (kg/s)"], &t),
    ));
    for medium in ["vacuum", "air"] {
        let ms: Vec<(String, f64)> = mono
            .iter()
            .filter(|r| r.medium() == medium)
            .filter_map(|r| Some((model(r).to_string(), defined(r.summary.m_star)?)))
            .collect();
        if ms.len() >= 2 {
            let v: Vec<f64> = ms.iter().map(|m| m.1).collect();
            let (lo, hi) = (
                v.iter().copied().fold(f64::INFINITY, f64::min),
                v.iter().copied().fold(0.0, f64::max),
            );
            p.finding(
                &format!("M* of the models in {medium}"),
                ms.iter()
                    .map(|(m, x)| format!("{m} {}", sn(*x)))
                    .collect::<Vec<_>>()
                    .join(", "),
                "about equal: m/φ takes out the thickness",
                Some(hi / lo < 1.25),
            );
            p.measured
                .insert(format!("m_star_spread[{medium}]"), json!(hi / lo));
        }
    }
    Ok(())
}
