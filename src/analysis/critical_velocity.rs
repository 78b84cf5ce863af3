//! Critical shoe velocity (docs/spec/physics.md §3, Eq. 3.26–3.27; docs/spec/scenarios.md §B).
//!
//! Above the critical velocity v_c the fill ratio falls as a power of the
//! shoe velocity, δ = (v_c/v_s)^α. Taking logarithms,
//! ln δ = a + b ln v_s with b = −α and a = α ln v_c, a straight line that
//! is fitted by ordinary least squares in log–log to the runs that did not
//! fill the die (0 < δ < [`COMPLETE_FILL`], v_s > 0; complete fills carry
//! no information about the power law, and δ = 0 has no logarithm).
//!
//! "Did not fill" is δ < 0.95 rather than the literal δ < 1: δ is measured
//! against the bulk density of the settled bed, and a die filled completely
//! from a moving shoe packs a few per cent looser than the bed settled at
//! rest (δ = 0.92–0.99 at the lowest speeds of `diefill reproduce ch4`).
//! Counting such fills as incomplete pulls the fitted line towards δ = 1
//! at low speed and lowers v_c, by half in one case there.
//!
//! Standard errors: with n points and residual variance
//! s² = SSR/(n − 2), SE(α) = s/√Sxx (Sxx = Σ(x − x̄)², x = ln v_s), and
//! ln v_c = −a/b is the line's crossing of ln δ = 0, whose delta-method
//! variance (intercept and slope with their covariance) is
//! Var(ln v_c) = s²/b² (1/n + (ln v_c − x̄)²/Sxx); SE(v_c) = v_c SE(ln v_c).
//! With exactly two points the line is exact and the errors cannot be
//! estimated (None). R² is that of the log–log fit.

use crate::output::summary::{Summary, defined};
use serde_json::{Map, Value, json};

/// Why no fit was made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    #[error(
        "cannot fit δ = (v_c/v_s)^α: {used} of {runs} runs are incomplete fills \
         (0 < δ < 0.95 at v_s > 0); at least two are needed"
    )]
    TooFewIncompleteFills { used: usize, runs: usize },
    #[error(
        "cannot fit δ = (v_c/v_s)^α: all incomplete fills have the same shoe velocity \
         ({v_s} m/s); at least two velocities are needed"
    )]
    SameVelocity { v_s: f64 },
    #[error("cannot fit δ = (v_c/v_s)^α: run with v_s = {v_s} m/s, δ = {delta} is not finite")]
    NotFinite { v_s: f64, delta: f64 },
    #[error(
        "cannot fit δ = (v_c/v_s)^α: the fill ratio does not fall with the shoe velocity \
         (fitted α ≤ 0, so v_c is undefined)"
    )]
    NoTrend,
}

/// Result of the fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalVelocityFit {
    /// v_c (m/s).
    pub v_c: f64,
    pub alpha: f64,
    /// None with only two points.
    pub v_c_stderr: Option<f64>,
    pub alpha_stderr: Option<f64>,
    /// R² of the log–log fit.
    pub r_squared: f64,
    /// Runs that entered the fit.
    pub points: usize,
    /// Runs given.
    pub runs: usize,
}

impl CriticalVelocityFit {
    /// Summary keys (SI units).
    pub fn to_json(&self) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert("critical_velocity_m_s".into(), json!(self.v_c));
        m.insert(
            "critical_velocity_stderr_m_s".into(),
            json!(self.v_c_stderr),
        );
        m.insert("alpha".into(), json!(self.alpha));
        m.insert("alpha_stderr".into(), json!(self.alpha_stderr));
        m.insert("r_squared".into(), json!(self.r_squared));
        m.insert("runs_fitted".into(), json!(self.points));
        m.insert("runs_total".into(), json!(self.runs));
        m
    }
}

/// Fit δ = (v_c/v_s)^α to `runs` = (v_s in m/s, δ), using the runs with
/// 0 < δ < 0.95 and v_s > 0.
pub fn fit(runs: &[(f64, f64)]) -> Result<CriticalVelocityFit, FitError> {
    fit_below(runs, COMPLETE_FILL)
}

/// Fill ratios at or above this count as complete fills (see the module
/// documentation).
pub const COMPLETE_FILL: f64 = 0.95;

/// [`fit`] with another complete-fill threshold.
pub fn fit_below(runs: &[(f64, f64)], complete: f64) -> Result<CriticalVelocityFit, FitError> {
    for &(v_s, delta) in runs {
        if !v_s.is_finite() || !delta.is_finite() {
            return Err(FitError::NotFinite { v_s, delta });
        }
    }
    let pts: Vec<(f64, f64)> = runs
        .iter()
        .filter(|&&(v, d)| v > 0.0 && d > 0.0 && d < complete)
        .map(|&(v, d)| (v.ln(), d.ln()))
        .collect();
    let n = pts.len();
    if n < 2 {
        return Err(FitError::TooFewIncompleteFills {
            used: n,
            runs: runs.len(),
        });
    }
    let nf = n as f64;
    let xm = pts.iter().map(|p| p.0).sum::<f64>() / nf;
    let ym = pts.iter().map(|p| p.1).sum::<f64>() / nf;
    let sxx: f64 = pts.iter().map(|p| (p.0 - xm).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - xm) * (p.1 - ym)).sum();
    let syy: f64 = pts.iter().map(|p| (p.1 - ym).powi(2)).sum();
    if sxx <= 1e-20 * nf * xm.abs().max(1.0).powi(2) {
        return Err(FitError::SameVelocity { v_s: xm.exp() });
    }
    let b = sxy / sxx;
    // δ must fall with v_s (b = −α < 0); a flat or rising δ has no v_c.
    if b >= 0.0 || syy == 0.0 {
        return Err(FitError::NoTrend);
    }
    let a = ym - b * xm;
    let ssr: f64 = pts.iter().map(|p| (p.1 - a - b * p.0).powi(2)).sum();
    let x0 = xm - ym / b;
    let v_c = x0.exp();
    let (v_c_stderr, alpha_stderr) = if n > 2 {
        let s2 = ssr / (nf - 2.0);
        let var_x0 = s2 / (b * b) * (1.0 / nf + (x0 - xm).powi(2) / sxx);
        (Some(v_c * var_x0.sqrt()), Some((s2 / sxx).sqrt()))
    } else {
        (None, None)
    };
    Ok(CriticalVelocityFit {
        v_c,
        alpha: -b,
        v_c_stderr,
        alpha_stderr,
        r_squared: 1.0 - ssr / syy,
        points: n,
        runs: runs.len(),
    })
}

/// Fit over run summaries (summary.json objects): each run's
/// `shoe_speed_m_s` and `fill_ratio`; runs lacking either are left out.
pub fn fit_summaries(summaries: &[Summary]) -> Result<CriticalVelocityFit, FitError> {
    let runs: Vec<(f64, f64)> = summaries
        .iter()
        .filter_map(|s| Some((defined(s.shoe_speed_m_s)?, defined(s.fill_ratio)?)))
        .collect();
    fit(&runs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    const V_C: f64 = 0.05;
    const ALPHA: f64 = 1.3;

    fn speeds() -> Vec<f64> {
        (0..12).map(|k| 0.06 * 5f64.powf(k as f64 / 11.0)).collect()
    }

    /// Exact power-law data δ = (0.05/v_s)^1.3 at 12 speeds 0.06–0.3 m/s,
    /// plus complete fills at 0.02 and 0.04 m/s (δ = 1, 1.02) that must be
    /// left out: v_c and α come back to 1e-10, R² = 1, errors ≈ 0.
    #[test]
    fn exact_data_recovers_parameters() {
        let mut runs: Vec<(f64, f64)> = speeds()
            .into_iter()
            .map(|v| (v, (V_C / v).powf(ALPHA)))
            .collect();
        runs.push((0.02, 1.0));
        runs.push((0.04, 1.02));
        let f = fit(&runs).unwrap();
        assert!((f.v_c - V_C).abs() < 1e-10, "{}", f.v_c);
        assert!((f.alpha - ALPHA).abs() < 1e-10, "{}", f.alpha);
        assert!((f.r_squared - 1.0).abs() < 1e-12);
        assert!(f.alpha_stderr.unwrap() < 1e-10);
        assert!(f.v_c_stderr.unwrap() < 1e-10);
        assert_eq!((f.points, f.runs), (12, 14));
        let j = f.to_json();
        assert!(j.contains_key("critical_velocity_m_s") && j.contains_key("alpha_stderr"));
    }

    /// Log-normal noise (σ = 0.05 on ln δ, seeded ChaCha8) on the same
    /// power law, five replicate sweeps: each estimate lies within 3
    /// standard errors of the truth (a 0.3 % event per estimate for a
    /// correct error), and R² stays high.
    #[test]
    fn noisy_data_within_three_standard_errors() {
        let noise = Normal::<f64>::new(0.0, 0.05).unwrap();
        for seed in 0..5 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let runs: Vec<(f64, f64)> = speeds()
                .into_iter()
                .map(|v| (v, (V_C / v).powf(ALPHA) * noise.sample(&mut rng).exp()))
                .collect();
            let f = fit(&runs).unwrap();
            let (se_v, se_a) = (f.v_c_stderr.unwrap(), f.alpha_stderr.unwrap());
            assert!(se_v > 0.0 && se_a > 0.0);
            assert!((f.v_c - V_C).abs() < 3.0 * se_v, "seed {seed}: {f:?}");
            assert!((f.alpha - ALPHA).abs() < 3.0 * se_a, "seed {seed}: {f:?}");
            assert!(f.r_squared > 0.95, "{f:?}");
        }
    }

    /// The standard errors are honest: over 400 noisy replicate sweeps
    /// (σ = 0.05, seeded), the scatter of the estimates of α and v_c
    /// matches the mean reported standard error within 15 % (the sampling
    /// error of a standard deviation from 400 draws is about 3.5 %; the
    /// delta method for v_c is first order).
    #[test]
    fn standard_errors_match_replicate_scatter() {
        let noise = Normal::<f64>::new(0.0, 0.05).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let (mut a, mut v, mut se_a, mut se_v) = (vec![], vec![], 0.0, 0.0);
        let n = 400;
        for _ in 0..n {
            let runs: Vec<(f64, f64)> = speeds()
                .into_iter()
                .map(|s| (s, (V_C / s).powf(ALPHA) * noise.sample(&mut rng).exp()))
                .collect();
            let f = fit(&runs).unwrap();
            a.push(f.alpha);
            v.push(f.v_c);
            se_a += f.alpha_stderr.unwrap() / n as f64;
            se_v += f.v_c_stderr.unwrap() / n as f64;
        }
        let sd = |x: &[f64]| {
            let m = x.iter().sum::<f64>() / x.len() as f64;
            (x.iter().map(|y| (y - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
        };
        let (ra, rv) = (sd(&a) / se_a, sd(&v) / se_v);
        assert!((ra - 1.0).abs() < 0.15, "α: scatter/SE = {ra}");
        assert!((rv - 1.0).abs() < 0.15, "v_c: scatter/SE = {rv}");
    }

    /// Two incomplete fills: an exact line, v_c and α recovered, no
    /// standard errors; fewer than two: refused with a message saying so.
    /// A complete fill that packed a little looser than the bed (δ = 0.97)
    /// stays out of the fit; with the literal δ < 1 it would enter it and
    /// lower v_c.
    #[test]
    fn loosely_packed_complete_fills_stay_out_of_the_fit() {
        let mut runs: Vec<(f64, f64)> = [0.1, 0.2, 0.4]
            .iter()
            .map(|&v: &f64| (v, (V_C / v).powf(ALPHA)))
            .collect();
        runs.push((0.03, 0.97));
        let f = fit(&runs).unwrap();
        assert_eq!(f.points, 3);
        assert!((f.v_c - V_C).abs() < 1e-10);
        let literal = fit_below(&runs, 1.0).unwrap();
        assert_eq!(literal.points, 4);
        assert!(literal.v_c < 0.9 * V_C, "{literal:?}");
    }

    #[test]
    fn two_points_fit_one_point_refused() {
        let f = fit(&[(0.1, 0.5), (0.2, 0.25), (0.01, 1.0)]).unwrap();
        // ln δ = −ln v − ln 20 ⇒ α = 1, v_c = 0.05.
        assert!((f.alpha - 1.0).abs() < 1e-12 && (f.v_c - 0.05).abs() < 1e-12);
        assert_eq!((f.v_c_stderr, f.alpha_stderr), (None, None));
        let e = fit(&[(0.1, 0.5), (0.02, 1.0), (0.3, 0.0)]).unwrap_err();
        assert_eq!(e, FitError::TooFewIncompleteFills { used: 1, runs: 3 });
        assert!(e.to_string().contains("at least two"), "{e}");
    }

    /// Degenerate inputs: one velocity twice, a flat δ, non-finite values.
    #[test]
    fn degenerate_inputs_refused() {
        assert!(matches!(
            fit(&[(0.1, 0.5), (0.1, 0.6)]),
            Err(FitError::SameVelocity { .. })
        ));
        assert_eq!(fit(&[(0.1, 0.5), (0.2, 0.5)]), Err(FitError::NoTrend));
        // A fill ratio that rises with the speed has no critical velocity.
        assert_eq!(fit(&[(0.1, 0.5), (0.2, 0.6)]), Err(FitError::NoTrend));
        assert!(matches!(
            fit(&[(0.1, f64::NAN), (0.2, 0.5)]),
            Err(FitError::NotFinite { .. })
        ));
    }

    /// Summaries: runs read from shoe_speed_m_s and fill_ratio; a run with
    /// no fill ratio is left out.
    #[test]
    fn fit_from_summaries() {
        let run = |v: f64, d: Option<f64>| Summary {
            shoe_speed_m_s: Some(v),
            fill_ratio: d,
            ..Summary::default()
        };
        let s = vec![run(0.1, Some(0.5)), run(0.2, Some(0.25)), run(0.3, None)];
        let f = fit_summaries(&s).unwrap();
        assert_eq!(f.runs, 2);
        assert!((f.v_c - 0.05).abs() < 1e-12);
    }
}
