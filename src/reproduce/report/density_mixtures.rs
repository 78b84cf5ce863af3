//! Chapter 5, binary density mixtures: NFLP and the concentration
//! deviation D_c in the die against the shoe speed and the density ratio.

use super::{Page, Res, opt, save, sn, table};
use crate::output::plot::{Chart, RefLine, Series, Style};
use crate::output::summary::defined;
use crate::reproduce::analysis::{Row, series};
use serde_json::json;
use std::path::Path;

pub(super) fn ch5(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    let of = |s: &'static str| move |r: &&Row| r.sweep == s;
    let col: Vec<Row> = rows.iter().filter(of("ch5-bi-column")).cloned().collect();
    bi_column_plot(&col, plots, p)?;
    let lay: Vec<Row> = rows.iter().filter(of("ch5-bi-layer")).cloned().collect();
    bi_layer_plot(&lay, plots, p)?;
    let mix: Vec<Row> = rows
        .iter()
        .filter(|r| r.sweep == "ch5-random" || r.sweep == "ch5-ordered")
        .cloned()
        .collect();
    deviation_plots(&mix, plots, p)?;
    runs_table(rows, p);
    bi_column_findings(&col, p);
    random_mixture_finding(&mix, p);
    Ok(())
}

/// The kind of mixture of a random or ordered run.
fn kind(r: &Row) -> String {
    r.sweep.trim_start_matches("ch5-").to_string()
}

/// ρ_h/ρ_l (≥ 1).
fn ratio_of(r: &Row) -> Option<f64> {
    r.density_ratio().map(|x| 1.0 / x)
}

/// Bi-column mixtures: NFLP against ρ_l/ρ_h.
fn bi_column_plot(col: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    let mut c = Chart::new(
        "Bi-column: NFLP vs density ratio",
        "ρ_l / ρ_h",
        "density_ratio",
        "NFLP",
        "nflp",
    );
    for (l, s) in series(
        col,
        |r| Some(r.medium().into()),
        Row::density_ratio,
        |r| defined(r.summary.nflp),
    ) {
        c.series.push(Series::new(&l, s, Style::LineMarkers));
    }
    c.ref_lines.push(RefLine {
        value: 0.5,
        label: "bed (equal numbers)".into(),
    });
    p.figure(
        save(c, plots, "nflp_vs_density_ratio")?,
        "Bi-column mixtures: number fraction of light particles in the die against ρ_l/ρ_h.",
    );

    Ok(())
}

/// Bi-layer mixtures: NFLP against the shoe speed.
fn bi_layer_plot(lay: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    let layout = |r: &Row| {
        Some(
            format!("{:?} {}", r.scenario.mixture.layout, r.medium())
                .replace("BiLayerHl", "HL")
                .replace("BiLayerLh", "LH"),
        )
    };
    let mut c = Chart::new(
        "Bi-layer: NFLP vs shoe speed",
        "shoe speed v_s (m/s)",
        "shoe_speed_m_s",
        "NFLP",
        "nflp",
    );
    for (l, s) in series(
        lay,
        layout,
        |r| Some(r.shoe_speed()),
        |r| defined(r.summary.nflp),
    ) {
        c.series.push(Series::new(&l, s, Style::LineMarkers));
    }
    p.figure(
        save(c, plots, "nflp_vs_shoe_speed")?,
        "Bi-layer mixtures (HL: heavy on top; LH: light on top): NFLP against the shoe speed.",
    );

    Ok(())
}

/// Random and ordered mixtures: the horizontal and vertical D_c against
/// the shoe speed and against the density ratio.
fn deviation_plots(mix: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    type Of = fn(&Row) -> Option<f64>;
    let horizontal: Of = |r| defined(r.summary.dc_horizontal);
    let vertical: Of = |r| defined(r.summary.dc_vertical);
    for (key, what, dc_of) in [
        ("dc_horizontal", "horizontal", horizontal),
        ("dc_vertical", "vertical", vertical),
    ] {
        let mut c = Chart::new(
            &format!("{what} D_c vs shoe speed"),
            "shoe speed v_s (m/s)",
            "shoe_speed_m_s",
            &format!("D_c ({what})"),
            key,
        );
        for (l, s) in series(
            mix,
            |r| Some(format!("{}, ρ_h/ρ_l = {}", kind(r), sn(ratio_of(r)?))),
            |r| Some(r.shoe_speed()),
            dc_of,
        ) {
            c.series.push(Series::new(&l, s, Style::LineMarkers));
        }
        p.figure(save(c, plots, &format!("{key}_vs_shoe_speed"))?, &format!("Random and ordered mixtures: {what} concentration deviation D_c in the die against the shoe speed."));
        let mut c = Chart::new(
            &format!("{what} D_c vs density ratio"),
            "ρ_h / ρ_l",
            "density_ratio",
            &format!("D_c ({what})"),
            key,
        );
        for (l, s) in series(
            mix,
            |r| Some(format!("{}, v_s = {} m/s", kind(r), sn(r.shoe_speed()))),
            ratio_of,
            dc_of,
        ) {
            c.series.push(Series::new(&l, s, Style::LineMarkers));
        }
        p.figure(
            save(c, plots, &format!("{key}_vs_density_ratio"))?,
            &format!("Random and ordered mixtures: {what} D_c against the density ratio."),
        );
    }
    Ok(())
}

/// Every run: its mixture, medium, densities, speed, NFLP, D_c and δ.
fn runs_table(rows: &[Row], p: &mut Page) {
    let mut t = vec![];
    for r in rows {
        t.push(vec![
            r.sweep.trim_start_matches("ch5-").to_string(),
            r.medium().into(),
            format!(
                "{} / {}",
                sn(r.scenario.powder[0].density),
                sn(r.scenario.powder[1].density)
            ),
            sn(r.shoe_speed()),
            opt(defined(r.summary.nflp)),
            opt(defined(r.summary.dc_horizontal)),
            opt(defined(r.summary.dc_vertical)),
            opt(defined(r.summary.fill_ratio)),
        ]);
    }
    p.tables.push((
        "Runs (δ is the die mass over the die volume times the bed's mean bulk density, \
         so a die enriched in the heavy species shows δ > 1)"
            .into(),
        table(
            &[
                "mixture",
                "medium",
                "ρ (kg/m³, light / heavy)",
                "v_s (m/s)",
                "NFLP",
                "D_c horizontal",
                "D_c vertical",
                "δ",
            ],
            &t,
        ),
    ));
}

/// Air against vacuum at the strongest contrast (bi-column control), and
/// NFLP in air at equal densities against the strongest contrast.
fn bi_column_findings(col: &[Row], p: &mut Page) {
    let nflp = |air: bool, ratio: f64| {
        col.iter()
            .find(|r| r.air() == air && r.density_ratio().is_some_and(|x| (x - ratio).abs() < 1e-3))
            .and_then(|r| defined(r.summary.nflp))
    };
    let lightest = col
        .iter()
        .filter_map(Row::density_ratio)
        .fold(f64::INFINITY, f64::min);
    if let (Some(v), Some(a)) = (nflp(false, lightest), nflp(true, lightest)) {
        p.measured.insert("nflp_bi_column_vacuum".into(), json!(v));
        p.measured.insert("nflp_bi_column_air".into(), json!(a));
        p.finding(
            &format!(
                "bi-column at ρ_l/ρ_h = {}: NFLP in vacuum, in air",
                sn(lightest)
            ),
            format!("{}, {}", sn(v), sn(a)),
            "fewer light particles reach the die in air than in vacuum",
            Some(a < v),
        );
    }
    let equal = col
        .iter()
        .find(|r| r.air() && r.density_ratio().is_some_and(|x| x > 0.999))
        .and_then(|r| defined(r.summary.nflp));
    if let (Some(e), Some(a)) = (equal, nflp(true, lightest)) {
        p.finding(
            "bi-column in air: NFLP at ρ_l/ρ_h = 1 and at the strongest contrast",
            format!("{} and {}", sn(e), sn(a)),
            "NFLP falls as the density ratio departs from 1 (the light species is held back by the air)",
            Some(a < e),
        );
    }
}

/// The random mixture's horizontal D_c at small and large density ratios.
fn random_mixture_finding(mix: &[Row], p: &mut Page) {
    let dc: Vec<(f64, f64)> = mix
        .iter()
        .filter(|r| r.sweep == "ch5-random")
        .filter_map(|r| Some((ratio_of(r)?, defined(r.summary.dc_horizontal)?)))
        .collect();
    if dc.len() >= 2 {
        let lo = dc
            .iter()
            .filter(|p| p.0 < 3.0)
            .map(|p| p.1)
            .fold(0.0, f64::max);
        let hi = dc
            .iter()
            .filter(|p| p.0 > 10.0)
            .map(|p| p.1)
            .fold(0.0, f64::max);
        p.finding(
            "random mixture in air: largest horizontal D_c at ρ_h/ρ_l ≤ 2.5 and at 19.5",
            format!("{} and {}", sn(lo), sn(hi)),
            "segregation grows with the density ratio",
            Some(hi > lo),
        );
    }
}
