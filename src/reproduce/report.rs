//! The chapter reports of `diefill reproduce`: each chapter's curves drawn
//! across all its sweeps, its tables, the measured values set against the
//! physical expectations of scenarios.md, the fidelity and every reduction;
//! and the index page. Each chapter also writes `summary.json` with the same
//! findings for scripts.

use super::analysis::{self, Boundary, Pair, Row, pairs, regime_boundary, series};
use super::{Fidelity, PlannedChapter};
use crate::analysis::critical_velocity::CriticalVelocityFit;
use crate::output::atomic::write_atomic;
use crate::output::plot::{
    Chart, RefLine, Scale, Series, Style, SweepRun, die_mass_chart, m_over_phi_chart, read_table,
    write_sweep_plots,
};
use crate::output::render::short_number;
use crate::output::report::{CSS, href, html};
use crate::output::summary::{defined, first_defined};
use crate::sweep::{SweepError, io};
use serde_json::{Map, Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A measured value set against what scenarios.md expects.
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

// ---------------------------------------------------------------- ch3

fn ch3(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    // Baseline die mass vs time.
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

    let medium = |r: &Row| Some(r.medium().to_string());
    let m_star = |r: &Row| defined(r.summary.m_star);
    let xi = |r: &Row| first_defined(r.summary.air_sensitivity_xi.as_ref());
    let group = |r: &Row| first_defined(r.summary.beverloo_group.as_ref());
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

    for (x, key, label, name, b, pts) in [
        (
            &group as &dyn Fn(&Row) -> Option<f64>,
            "beverloo_group",
            "(η*)^(-2/5) (d_p*)^(3/5)",
            "group",
            b_group,
            &group_ratio,
        ),
        (&xi, "air_sensitivity_xi", "Ar·Φ_p", "xi", b_xi, &xi_ratio),
    ] {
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
            .push(Series::new("powders", pts.clone(), Style::Markers));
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
    }

    let mut t = vec![];
    for q in &pr {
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
    let mut by_xi: Vec<(f64, f64)> = xi_ratio.clone();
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
    Ok(())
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

// ------------------------------------------------------- ch4 and ch6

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

fn ch4(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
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

fn ch6(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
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

// ---------------------------------------------------------------- ch5

fn ch5(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    let of = |s: &'static str| move |r: &&Row| r.sweep == s;
    let col: Vec<Row> = rows.iter().filter(of("ch5-bi-column")).cloned().collect();
    let mut c = Chart::new(
        "Bi-column: NFLP vs density ratio",
        "ρ_l / ρ_h",
        "density_ratio",
        "NFLP",
        "nflp",
    );
    for (l, s) in series(
        &col,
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

    let lay: Vec<Row> = rows.iter().filter(of("ch5-bi-layer")).cloned().collect();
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
        &lay,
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

    let mix: Vec<Row> = rows
        .iter()
        .filter(|r| r.sweep == "ch5-random" || r.sweep == "ch5-ordered")
        .cloned()
        .collect();
    let kind = |r: &Row| r.sweep.trim_start_matches("ch5-").to_string();
    let ratio_of = |r: &Row| r.density_ratio().map(|x| 1.0 / x);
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
            &mix,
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
            &mix,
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

    // Air against vacuum at the strongest contrast (bi-column control).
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
    Ok(())
}

// ---------------------------------------------------------------- ch7

fn ch7(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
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

// ---------------------------------------------------------------- ch8

fn ch8(rows: &[Row], plots: &Path, p: &mut Page) -> Res<()> {
    let mut xd = Chart::new(
        "Transient die fines fraction",
        "m / m_total",
        "mass_fraction",
        "x^d = m^f / m",
        "x_d",
    );
    let mut xs = Chart::new(
        "Sample fines fraction",
        "m / m_total",
        "mass_fraction",
        "x_i^s = Δm_i^f / Δm_i",
        "x_s",
    );
    let mut cols = Chart::new(
        "Fines fraction per die column",
        "column (1 = left)",
        "column",
        "x_i / x_f",
        "x_over_xf",
    );
    let mut lays = Chart::new(
        "Fines fraction per die layer",
        "layer (1 = top)",
        "layer",
        "x_i / x_f",
        "x_over_xf",
    );
    cols.x_integer = true;
    lays.x_integer = true;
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
        xd.series.push(Series::new(
            &label,
            h.iter().map(|q| (q.0, q.1)).collect(),
            Style::Line,
        ));
        xs.series.push(Series::new(
            &label,
            h.iter().filter_map(|q| Some((q.0, q.2?))).collect(),
            Style::LineMarkers,
        ));
        for (chart, cells) in [
            (&mut cols, &r.summary.fines_fraction_columns),
            (&mut lays, &r.summary.fines_fraction_layers),
        ] {
            let v: Vec<(f64, f64)> = cells
                .iter()
                .flatten()
                .enumerate()
                .filter(|(_, x)| x.is_finite())
                .map(|(i, &x)| (i as f64 + 1.0, x))
                .collect();
            chart
                .series
                .push(Series::new(&label, v, Style::LineMarkers));
        }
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
    for (c, v) in [(&mut xd, x_f), (&mut xs, x_f)] {
        if let Some(v) = v {
            c.ref_lines.push(RefLine {
                value: v,
                label: "x_f (bed)".into(),
            });
        }
    }
    if let Some(l) = limit {
        xs.ref_lines.push(RefLine {
            value: l,
            label: "x_f^L = 4/(4 + d_c/d_f)".into(),
        });
    }
    for (c, name, caption) in [
        (
            xd,
            "fines_transient",
            "Transient die fines fraction x^d(t) = m^f/m against the fraction of the final die mass.",
        ),
        (
            xs,
            "fines_sample",
            "Fines fraction of the mass entering the die in each sample interval, x_i^s, against m/m_total; lines: the bed's x_f and the limiting fraction x_f^L.",
        ),
        (
            cols,
            "fines_columns",
            "Fines fraction per die column after filling, normalised by x_f.",
        ),
        (
            lays,
            "fines_layers",
            "Fines fraction per die layer after filling, normalised by x_f.",
        ),
    ] {
        p.figure(save(c, plots, name)?, caption);
    }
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
    Ok(())
}

// ------------------------------------------------------------- pages

/// Analyse a chapter, write its plots, `summary.json` and `report.html`;
/// the report's path.
pub fn write_chapter(c: &PlannedChapter, fidelity: Fidelity, out: &Path) -> Res<PathBuf> {
    let ch = c.chapter;
    let dir = out.join(ch.id);
    let plots = dir.join("plots");
    io(&plots, std::fs::create_dir_all(&plots))?;
    let rows = analysis::rows(c)?;
    let mut p = Page::default();
    match ch.id {
        "ch3" => ch3(&rows, &plots, &mut p)?,
        "ch4" => ch4(&rows, &plots, &mut p)?,
        "ch5" => ch5(&rows, &plots, &mut p)?,
        "ch6" => ch6(&rows, &plots, &mut p)?,
        "ch7" => ch7(&rows, &plots, &mut p)?,
        "ch8" => ch8(&rows, &plots, &mut p)?,
        _ => {}
    }
    let total: usize = c.sweeps.iter().map(|(s, _)| s.runs.len()).sum();
    let summary = json!({
        "chapter": ch.id,
        "family": ch.family,
        "fidelity": fidelity.name(),
        "runs_finished": rows.len(),
        "runs_planned": total,
        "reductions": if fidelity == Fidelity::Quick { ch.reductions.to_vec() } else { vec![] },
        "measured": p.measured,
        "findings": p.findings.iter().map(|f| json!({
            "what": f.what, "measured": f.measured, "expected": f.expected, "agrees": f.agrees,
        })).collect::<Vec<_>>(),
    });
    let sp = dir.join("summary.json");
    io(
        &sp,
        write_atomic(
            &sp,
            serde_json::to_string_pretty(&summary).unwrap().as_bytes(),
        ),
    )?;
    let page = chapter_html(c, fidelity, &p, rows.len(), total);
    let rp = dir.join("report.html");
    io(&rp, write_atomic(&rp, page.as_bytes()))?;
    Ok(rp)
}

fn verdict(a: Option<bool>) -> &'static str {
    match a {
        Some(true) => "agrees",
        Some(false) => "differs",
        None => "too few runs",
    }
}

fn chapter_html(
    c: &PlannedChapter,
    fidelity: Fidelity,
    p: &Page,
    done: usize,
    total: usize,
) -> String {
    let ch = c.chapter;
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{id}: {t}</title><style>{CSS}</style></head><body>\n\
         <p><a href=\"../report.html\">all chapters</a></p>\n<h1>{id} ({fam}): {t}</h1>\n\
         <p>Fidelity <b>{f}</b>; {done} of {total} runs finished.</p>\n",
        id = ch.id,
        t = html(ch.title),
        fam = ch.family,
        f = fidelity.name(),
    );
    h.push_str("<h2>Regenerated curves</h2>\n<ul>");
    for x in ch.curves {
        let _ = write!(h, "<li>{}</li>", html(x));
    }
    h.push_str("</ul>\n");
    if fidelity == Fidelity::Quick {
        h.push_str("<h2>Reductions against the study (quick fidelity)</h2>\n<ul>");
        for x in ch.reductions {
            let _ = write!(h, "<li>{}</li>", html(x));
        }
        h.push_str("</ul>\n<p>Run <code>diefill reproduce ");
        h.push_str(ch.id);
        h.push_str(" --fidelity full</code> for the study's own sets.</p>\n");
    }
    h.push_str("<h2>Measured against the expected behaviour</h2>\n");
    let rows: Vec<Vec<String>> = p
        .findings
        .iter()
        .map(|f| {
            vec![
                f.what.clone(),
                f.measured.clone(),
                f.expected.clone(),
                verdict(f.agrees).into(),
            ]
        })
        .collect();
    if rows.is_empty() {
        h.push_str("<p>No runs have finished yet.</p>\n");
    } else {
        h.push_str(&table(
            &["quantity", "measured", "expected (scenarios.md)", ""],
            &rows,
        ));
    }
    for (file, caption) in &p.figures {
        let _ = writeln!(
            h,
            "<figure><img src=\"{}\" alt=\"{c}\"><figcaption>{c} (<a href=\"{}\">data</a>)</figcaption></figure>",
            href(file),
            href(&file.replace(".png", ".csv")),
            c = html(caption)
        );
    }
    for (title, t) in &p.tables {
        let _ = write!(h, "<h2>{}</h2>\n{t}", html(title));
    }
    h.push_str("<h2>Sweeps</h2>\n<ul>");
    for (s, _) in &c.sweeps {
        let _ = write!(
            h,
            "<li><a href=\"{}\">{}</a>: {} runs (<a href=\"{}\">sweep file</a>, <a href=\"{}\">results.csv</a>)</li>",
            href(&format!("{}/report.html", s.name)),
            html(&s.name),
            s.runs.len(),
            href(&format!("{}/sweep.toml", s.name)),
            href(&format!("{}/results.csv", s.name)),
        );
    }
    h.push_str("</ul>\n<p><a href=\"summary.json\">summary.json</a>: the same findings and values for scripts.</p>\n</body></html>\n");
    h
}

/// The index page: one section per chapter with its findings.
pub fn write_index(planned: &[PlannedChapter], fidelity: Fidelity, out: &Path) -> Res<PathBuf> {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>diefill reproduce ({f})</title><style>{CSS}</style></head><body>\n\
         <h1>The reference study, reproduced ({f} fidelity)</h1>\n",
        f = fidelity.name()
    );
    for c in planned {
        let s = c.chapter;
        let _ = write!(
            h,
            "<h2><a href=\"{}\">{} ({}): {}</a></h2>\n<ul>",
            href(&format!("{}/report.html", s.id)),
            s.id,
            s.family,
            html(s.title)
        );
        for x in s.curves {
            let _ = write!(h, "<li>{}</li>", html(x));
        }
        h.push_str("</ul>\n");
        let sp = out.join(s.id).join("summary.json");
        if let Ok(text) = std::fs::read_to_string(&sp)
            && let Ok(v) = serde_json::from_str::<Value>(&text)
        {
            let rows: Vec<Vec<String>> = v["findings"]
                .as_array()
                .map(|a| {
                    a.iter()
                        .map(|f| {
                            vec![
                                f["what"].as_str().unwrap_or("").to_string(),
                                f["measured"].as_str().unwrap_or("").to_string(),
                                verdict(f["agrees"].as_bool()).to_string(),
                            ]
                        })
                        .collect()
                })
                .unwrap_or_default();
            if !rows.is_empty() {
                h.push_str(&table(&["quantity", "measured", ""], &rows));
            }
        }
    }
    h.push_str("</body></html>\n");
    let p = out.join("report.html");
    io(&p, write_atomic(&p, h.as_bytes()))?;
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::presets;

    fn preset(name: &str) -> Scenario {
        presets::find(name).unwrap()
    }

    fn row(sweep: &str, s: Scenario, summary: Summary) -> Row {
        Row {
            sweep: sweep.into(),
            run: format!("{sweep}-{}", s.air.enabled),
            dir: PathBuf::from("/nonexistent"),
            scenario: s,
            summary,
        }
    }

    use crate::output::summary::Summary;
    use crate::scenario::Scenario;

    /// Powders whose air/vacuum flow ratio follows (ξ/ξ_c)^0.2 exactly
    /// (vacuum M* 0.6 throughout): chapter 3 finds ξ_c, a constant vacuum
    /// M*, and draws the M* and ratio plots.
    #[test]
    fn chapter_3_finds_the_regime_boundary_of_exact_ratios() {
        let xc = 9.56e6_f64;
        let mut rows = vec![];
        for (k, xi) in [1e4_f64, 1e5, 1e6, 4e7].into_iter().enumerate() {
            let mut s = preset("stationary-2d-130um-rho1500-vacuum");
            s.powder[0].density = 1000.0 + k as f64;
            let ratio = (xi / xc).powf(0.2).min(1.0);
            for air in [false, true] {
                let mut s = s.clone();
                s.air.enabled = air;
                let f = if air { ratio } else { 1.0 };
                rows.push(row(
                    "ch3-regimes",
                    s,
                    Summary {
                        m_star: Some(0.6 * f),
                        mean_mass_flow_kg_s: Some(1e-4 * f),
                        air_sensitivity_xi: Some([("mcc".to_string(), xi)].into()),
                        beverloo_group: Some([("mcc".to_string(), xi.ln())].into()),
                        regime: Some("air-sensitive".into()),
                        ..Summary::default()
                    },
                ));
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let mut p = Page::default();
        ch3(&rows, dir.path(), &mut p).unwrap();
        let xi_c = p.measured["xi_c"].as_f64().unwrap();
        assert!((xi_c / xc - 1.0).abs() < 1e-9, "{xi_c}");
        assert!((p.measured["m_star_vacuum_mean"].as_f64().unwrap() - 0.6).abs() < 1e-12);
        assert!(
            p.findings.iter().all(|f| f.agrees == Some(true)),
            "{:?}",
            p.findings
        );
        for f in [
            "m_star_vs_xi.png",
            "flow_ratio_vs_xi.png",
            "m_star_vs_group.png",
        ] {
            assert!(dir.path().join(f).exists(), "{f}");
        }
        assert_eq!(p.tables[0].1.matches("<tr>").count(), 1 + 4);
    }

    /// Fill ratios from exact power laws per case and medium: chapter 4
    /// fits v_c and α of each series and compares air with vacuum.
    #[test]
    fn chapter_4_fits_each_case_and_medium() {
        let mut rows = vec![];
        for (case, vc_air, vc_vac) in [("1", 0.03, 0.06), ("2", 0.06, 0.06)] {
            for air in [false, true] {
                for v in [0.02, 0.1, 0.2, 0.4] {
                    let mut s = preset("moving-2d-case2-340um-vacuum");
                    s.air.enabled = air;
                    s.shoe.velocity = v;
                    let vc = if air { vc_air } else { vc_vac };
                    let delta = (vc / v).powf(1.2_f64).min(1.0);
                    rows.push(row(
                        &format!("ch4-case{case}"),
                        s,
                        Summary {
                            fill_ratio: Some(delta),
                            mean_mass_flow_kg_s: Some(1e-5 * delta),
                            shoe_speed_m_s: Some(v),
                            ..Summary::default()
                        },
                    ));
                }
            }
        }
        let dir = tempfile::tempdir().unwrap();
        let mut p = Page::default();
        ch4(&rows, dir.path(), &mut p).unwrap();
        for (k, want) in [
            ("v_c[case 1, air]", 0.03),
            ("v_c[case 1, vacuum]", 0.06),
            ("v_c[case 2, air]", 0.06),
        ] {
            let got = p.measured[k].as_f64().unwrap();
            assert!((got / want - 1.0).abs() < 1e-9, "{k}: {got}");
        }
        let r = p.measured["v_c_air_over_vacuum[case 1]"].as_f64().unwrap();
        assert!((r - 0.5).abs() < 1e-9);
        assert!(
            p.findings.iter().all(|f| f.agrees == Some(true)),
            "{:?}",
            p.findings
        );
        assert!(dir.path().join("fill_ratio_vs_shoe_speed.png").exists());
    }

    /// A bi-column mixture that lets fewer light particles into the die in
    /// air than in vacuum is reported as agreeing; the opposite as differing.
    #[test]
    fn chapter_5_compares_light_fractions_in_air_and_vacuum() {
        for (air_nflp, agrees) in [(0.3, true), (0.6, false)] {
            let mut rows = vec![];
            for (air, nflp) in [(false, 0.5), (true, air_nflp)] {
                let mut s = preset("bi-column-2d-air");
                s.air.enabled = air;
                let summary = Summary {
                    nflp: Some(nflp),
                    ..Summary::default()
                };
                rows.push(row("ch5-bi-column", s, summary));
            }
            let dir = tempfile::tempdir().unwrap();
            let mut p = Page::default();
            ch5(&rows, dir.path(), &mut p).unwrap();
            let f = p
                .findings
                .iter()
                .find(|f| f.what.contains("NFLP in vacuum"))
                .unwrap();
            assert_eq!(f.agrees, Some(agrees));
            assert!(dir.path().join("nflp_vs_density_ratio.png").exists());
        }
    }
}
