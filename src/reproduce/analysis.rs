//! What a chapter measures across its sweeps: the finished runs as rows
//! (the run's scenario and summary), matched air/vacuum pairs, the regime
//! boundary found from them, critical-velocity fits per group, and series
//! of any summary quantity against a varied one.

use super::PlannedChapter;
use crate::analysis::critical_velocity::{CriticalVelocityFit, fit};
use crate::output::summary::{Summary, defined};
use crate::scenario::Scenario;
use crate::sweep::SweepError;
use crate::sweep::aggregate::collect;
use crate::sweep::state::run_dir;
use std::collections::BTreeMap;
use std::path::PathBuf;

/// A finished run of a chapter.
#[derive(Debug, Clone)]
pub struct Row {
    pub sweep: String,
    pub run: String,
    pub dir: PathBuf,
    pub scenario: Scenario,
    pub summary: Summary,
}

impl Row {
    pub fn air(&self) -> bool {
        self.scenario.air.enabled
    }

    pub fn medium(&self) -> &'static str {
        if self.air() { "air" } else { "vacuum" }
    }

    pub fn shoe_speed(&self) -> f64 {
        self.scenario.shoe.velocity
    }

    /// ρ_l/ρ_h of a two-species powder (≤ 1).
    pub fn density_ratio(&self) -> Option<f64> {
        let p = &self.scenario.powder;
        (p.len() == 2).then(|| {
            let (a, b) = (p[0].density, p[1].density);
            a.min(b) / a.max(b)
        })
    }
}

/// The finished runs of every sweep of a chapter, in plan order.
pub fn rows(c: &PlannedChapter) -> Result<Vec<Row>, SweepError> {
    let mut v = vec![];
    for (sweep, dir) in &c.sweeps {
        for r in collect(sweep, dir)? {
            let (Some(summary), Some(text)) = (r.summary, r.run.scenario_text.as_deref()) else {
                continue;
            };
            let scenario: Scenario = toml::from_str(text)
                .map_err(|e| SweepError::Failed(format!("{}: {e}", r.run.name)))?;
            v.push(Row {
                sweep: sweep.name.clone(),
                run: r.run.name.clone(),
                dir: run_dir(dir, &r.run.name),
                scenario,
                summary,
            });
        }
    }
    Ok(v)
}

/// The same run in vacuum and in air (equal scenarios but for the gas).
#[derive(Debug, Clone)]
pub struct Pair<'a> {
    pub vacuum: &'a Row,
    pub air: &'a Row,
}

impl Pair<'_> {
    /// M̄ in air over M̄ in vacuum.
    pub fn flow_ratio(&self) -> Option<f64> {
        Some(
            defined(self.air.summary.mean_mass_flow_kg_s)?
                / defined(self.vacuum.summary.mean_mass_flow_kg_s)?,
        )
    }
}

/// The scenario with the gas switched off: equal for a vacuum run and its
/// air twin.
fn without_gas(s: &Scenario) -> String {
    let mut s = s.clone();
    s.air = Default::default();
    crate::scenario::scenario_to_toml(&s)
}

/// Every vacuum run that has an air twin, in row order.
pub fn pairs(rows: &[Row]) -> Vec<Pair<'_>> {
    let air: BTreeMap<String, &Row> = rows
        .iter()
        .filter(|r| r.air())
        .map(|r| (without_gas(&r.scenario), r))
        .collect();
    rows.iter()
        .filter(|r| !r.air())
        .filter_map(|v| {
            Some(Pair {
                vacuum: v,
                air: air.get(&without_gas(&v.scenario))?,
            })
        })
        .collect()
}

/// The regime boundary found from the data: a power law r = (x/x_c)^b
/// fitted by least squares in log–log to the air/vacuum flow ratios r < 1
/// that are clearly below 1 (r ≤ `AIR_SENSITIVE_RATIO`), where x is the
/// air-sensitivity measure (ξ = Ar·Φ_p, or the Beverloo group). x_c is
/// where air filling would reach the vacuum rate: the boundary between
/// the air-sensitive and the air-inert regime (the study's ξ_c = 9.56e6
/// was found the same way).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Boundary {
    pub x_c: f64,
    pub exponent: f64,
    pub r_squared: f64,
    pub points: usize,
}

/// Flow ratios above this count as "as in vacuum" and stay out of the fit
/// (their distance from 1 is mostly scatter).
pub const AIR_SENSITIVE_RATIO: f64 = 0.9;

/// Fit [`Boundary`] to (x, r) points; None with fewer than two usable
/// points or a slope that does not rise towards 1.
pub fn regime_boundary(points: &[(f64, f64)]) -> Option<Boundary> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|&&(x, r)| x > 0.0 && r > 0.0 && r <= AIR_SENSITIVE_RATIO)
        .map(|&(x, r)| (x.ln(), r.ln()))
        .collect();
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n as f64,
        pts.iter().map(|p| p.1).sum::<f64>() / n as f64,
    );
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - my).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = sxy / sxx;
    if b <= 0.0 {
        return None;
    }
    let a = my - b * mx;
    let r_squared = if syy > 0.0 {
        sxy * sxy / (sxx * syy)
    } else {
        1.0
    };
    Some(Boundary {
        x_c: (-a / b).exp(),
        exponent: b,
        r_squared,
        points: n,
    })
}

/// Series of (x, y) over `rows`, one per label, each sorted by x; rows
/// without x or y are left out. Labels in first-seen order.
pub fn series(
    rows: &[Row],
    label: impl Fn(&Row) -> Option<String>,
    x: impl Fn(&Row) -> Option<f64>,
    y: impl Fn(&Row) -> Option<f64>,
) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut out: Vec<(String, Vec<(f64, f64)>)> = vec![];
    for r in rows {
        let (Some(l), Some(x), Some(y)) = (label(r), x(r), y(r)) else {
            continue;
        };
        if !(x.is_finite() && y.is_finite()) {
            continue;
        }
        match out.iter_mut().find(|(k, _)| *k == l) {
            Some((_, v)) => v.push((x, y)),
            None => out.push((l, vec![(x, y)])),
        }
    }
    for (_, v) in &mut out {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// The critical-velocity fit of each series of (v_s, δ) (moving-shoe
/// runs only).
pub fn critical_velocities(
    groups: &[(String, Vec<(f64, f64)>)],
) -> Vec<(String, Result<CriticalVelocityFit, String>)> {
    groups
        .iter()
        .map(|(l, pts)| {
            let moving: Vec<(f64, f64)> = pts.iter().copied().filter(|p| p.0 > 0.0).collect();
            (l.clone(), fit(&moving).map_err(|e| e.to_string()))
        })
        .collect()
}

/// Die contents of a mixture run over time from its die_mass.csv: (m/m_total,
/// x^d = m^f/m, x_i^s = Δm^f/Δm of the interval ending there) for every
/// sample interval in which mass entered the die. `fines`: the species.
pub fn fines_history(
    row: &Row,
    fines: &str,
) -> Result<Vec<(f64, f64, Option<f64>)>, crate::output::render::RenderError> {
    let Some(t) = crate::output::plot::read_table(&row.dir.join("die_mass.csv"))? else {
        return Ok(vec![]);
    };
    let (Some(m), Some(f)) = (t.column("mass_kg"), t.column(&format!("mass_kg_{fines}"))) else {
        return Ok(vec![]);
    };
    // A short row (a hand-edited file) is skipped rather than indexed past its end.
    let rows: Vec<(f64, f64)> = t
        .rows
        .iter()
        .filter_map(|r| Some((*r.get(m)?, *r.get(f)?)))
        .collect();
    let total = rows.iter().map(|r| r.0).fold(0.0, f64::max);
    let mut out = vec![];
    let mut prev = (0.0, 0.0);
    for &(mass, fine) in &rows {
        if mass > 0.0 && total > 0.0 {
            let dm = mass - prev.0;
            let sample = (dm > 0.0).then(|| ((fine - prev.1) / dm).clamp(0.0, 1.0));
            if dm > 0.0 || out.is_empty() {
                out.push((mass / total, fine / mass, sample));
            }
        }
        prev = (mass, fine);
    }
    Ok(out)
}

/// Mean and sample standard deviation.
pub fn mean_std(xs: &[f64]) -> Option<(f64, f64)> {
    let (m, s) = crate::sweep::aggregate::mean_std(xs);
    Some((m?, s.unwrap_or(0.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Exact power-law ratios r = (ξ/ξ_c)^b give back ξ_c and b; ratios
    /// above 0.9 (air-inert scatter) are left out of the fit.
    #[test]
    fn regime_boundary_recovers_an_exact_power_law() {
        let (xc, b) = (9.56e6_f64, 0.11);
        let mut pts: Vec<(f64, f64)> = [1e3, 1e4, 1e5, 1e6]
            .iter()
            .map(|&x: &f64| (x, (x / xc).powf(b)))
            .collect();
        pts.push((3e7, 1.02));
        pts.push((5e6, 0.97));
        let f = regime_boundary(&pts).unwrap();
        assert!((f.x_c / xc - 1.0).abs() < 1e-9, "{f:?}");
        assert!((f.exponent - b).abs() < 1e-12);
        assert_eq!(f.points, 4);
        assert!((f.r_squared - 1.0).abs() < 1e-12);
    }

    #[test]
    fn regime_boundary_needs_two_rising_points() {
        assert!(regime_boundary(&[(1e4, 0.5)]).is_none());
        assert!(regime_boundary(&[(1e4, 0.5), (1e5, 0.4)]).is_none());
        assert!(regime_boundary(&[(1e4, 0.95), (1e5, 0.99)]).is_none());
    }
}
