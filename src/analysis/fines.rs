//! Binary size mixtures (docs/spec/scenarios.md §F, the Appendix A definitions).
//!
//! - Sample fines fraction x_i^s = Δm_i^f / Δm_i, where Δm_i is the mass
//!   that entered the die during sample interval i and Δm_i^f the fines
//!   part of it (from the die-mass record per species; an interval with no
//!   net inflow, Δm_i ≤ 0, has no x_i^s — NaN).
//! - Transient die fines fraction x^d(t) = m^f(t) / m(t).
//! - Both against m/m_total, m_total being the die mass at the end of the
//!   record.
//! - Fines mass fraction x_i per die cell (x, y and, in full 3-D, z
//!   partitions; shares as in `partition.rs`), normalised by the fines mass
//!   fraction x_f of the initial bed.
//! - Limiting fines fraction x_f^L = 4 / (4 + d_c/d_f).
//!
//! "Fines" is the species of smaller (mean) diameter in a two-species
//! mixture ([`fines_species`]).

use super::partition::{ParticleView, Partition};
use super::segregation::lower_of_two;

/// The fines species: of exactly two species present (finite entries of
/// `diameters`, NaN marking an absent species), the one of smaller mean
/// diameter; None unless it is a size mixture.
pub fn fines_species(diameters: &[f64]) -> Option<u32> {
    lower_of_two(diameters)
}

/// x_f^L = 4/(4 + d_c/d_f) (docs/spec/scenarios.md §F).
pub fn limiting_fines_fraction(d_coarse: f64, d_fine: f64) -> f64 {
    4.0 / (4.0 + d_coarse / d_fine)
}

/// Fines mass fraction of a set of particles (each counted whole); None for
/// no mass.
pub fn fines_fraction(views: &[ParticleView], fines: u32) -> Option<f64> {
    let (mut all, mut f) = (0.0, 0.0);
    for v in views {
        all += v.mass;
        if v.species == fines {
            f += v.mass;
        }
    }
    (all > 0.0).then(|| f / all)
}

/// x_i / x_f per cell of `p`: the fines fraction of the (shared) mass in
/// each cell over the initial bed's fines fraction `x_f`; NaN for an empty
/// cell.
pub fn cell_fines_fractions(
    p: &Partition,
    views: &[ParticleView],
    fines: u32,
    x_f: f64,
) -> Vec<f64> {
    let mut all = vec![0.0; p.cells];
    let mut f = vec![0.0; p.cells];
    for v in views {
        let is_fine = v.species == fines;
        p.for_each_share(v.pos, v.radius, |i, w| {
            all[i] += w * v.mass;
            if is_fine {
                f[i] += w * v.mass;
            }
        });
    }
    all.iter()
        .zip(&f)
        .map(|(&a, &b)| if a > 0.0 { b / a / x_f } else { f64::NAN })
        .collect()
}

/// One row of fines.csv: at the end of a sample interval.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinesRow {
    pub time: f64,
    pub m_over_m_total: f64,
    /// x_i^s of the interval that ends here.
    pub x_sample: f64,
    /// x^d at the end of the interval.
    pub x_die: f64,
}

/// Sample intervals of `stride` die-mass samples each (the last one may
/// be shorter), over the whole record of `samples` = (time, die mass per
/// species). Empty when the die is empty at the end.
pub fn fines_series(samples: &[(f64, Vec<f64>)], fines: u32, stride: usize) -> Vec<FinesRow> {
    let total = |m: &[f64]| m.iter().sum::<f64>();
    let fine = |m: &[f64]| m.get(fines as usize).copied().unwrap_or(0.0);
    let Some((_, last)) = samples.last() else {
        return vec![];
    };
    let m_total = total(last);
    if m_total <= 0.0 || m_total.is_nan() {
        return vec![];
    }
    let stride = stride.max(1);
    let mut rows = vec![];
    let mut start = 0;
    while start + 1 < samples.len() {
        let end = (start + stride).min(samples.len() - 1);
        let (m0, f0) = (total(&samples[start].1), fine(&samples[start].1));
        let (t1, s1) = (&samples[end].0, &samples[end].1);
        let (m1, f1) = (total(s1), fine(s1));
        let dm = m1 - m0;
        rows.push(FinesRow {
            time: *t1,
            m_over_m_total: m1 / m_total,
            x_sample: if dm > 0.0 { (f1 - f0) / dm } else { f64::NAN },
            x_die: if m1 > 0.0 { f1 / m1 } else { f64::NAN },
        });
        start = end;
    }
    rows
}

/// Default stride: the deposition period (the first `fill_samples` sample
/// intervals, up to T̄) divided into `intervals` sample intervals, at least
/// one die-mass sample each.
pub fn default_stride(fill_samples: usize, intervals: usize) -> usize {
    fill_samples.div_ceil(intervals.max(1)).max(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::partition::tests::view;

    fn rec() -> Vec<(f64, Vec<f64>)> {
        vec![
            (0.0, vec![0.0, 0.0]),
            (1.0, vec![9.0, 1.0]),
            (2.0, vec![9.0, 1.0]),
            (3.0, vec![15.0, 5.0]),
        ]
    }

    /// Species 1 = fines. Intervals: 0→1 brings 10 kg of which 1 fine
    /// (x^s = 0.1; x^d = 1/10), 1→2 nothing (x^s undefined, x^d = 0.1),
    /// 2→3 brings 10 of which 4 fine (x^s = 0.4; x^d = 5/20 = 0.25);
    /// m_total = 20, so m/m_total = ½, ½, 1.
    #[test]
    fn sample_and_die_fines_fractions() {
        let r = fines_series(&rec(), 1, 1);
        assert_eq!(r.len(), 3);
        assert_eq!(
            (r[0].m_over_m_total, r[0].x_sample, r[0].x_die),
            (0.5, 0.1, 0.1)
        );
        assert!(r[1].x_sample.is_nan() && r[1].x_die == 0.1);
        assert_eq!(
            (r[2].m_over_m_total, r[2].x_sample, r[2].x_die, r[2].time),
            (1.0, 0.4, 0.25, 3.0)
        );
    }

    /// With a stride of 2 samples the intervals are 0→2 (10 kg, 1 fine:
    /// x^s = 0.1) and 2→3 (the short last one: x^s = 0.4).
    #[test]
    fn stride_groups_samples() {
        let r = fines_series(&rec(), 1, 2);
        assert_eq!(r.len(), 2);
        assert_eq!((r[0].time, r[0].x_sample), (2.0, 0.1));
        assert_eq!((r[1].time, r[1].x_sample), (3.0, 0.4));
        assert!(fines_series(&rec()[..1], 1, 1).is_empty());
        assert_eq!(default_stride(100, 20), 5);
        assert_eq!(default_stride(101, 20), 6);
        assert_eq!(default_stride(3, 20), 1);
    }

    /// Two columns: the left holds 1 kg fines + 3 kg coarse (x = ¼), the
    /// right 4 kg coarse (x = 0); the bed's x_f = 1/8, so x_i/x_f = 2, 0.
    /// x_f of the set itself is 1/8.
    #[test]
    fn cell_fractions_normalised_by_x_f() {
        let mut a = view(0.5, 0.5, 0.25, 1);
        a.mass = 1.0;
        let mut b = view(0.5, 1.5, 0.25, 0);
        b.mass = 3.0;
        let mut c = view(1.5, 0.5, 0.25, 0);
        c.mass = 4.0;
        let bed = [a, b, c];
        let p = Partition::columns([0.0; 3], [2.0, 2.0, 0.0], 2);
        let x_f = fines_fraction(&bed, 1).unwrap();
        assert_eq!(x_f, 0.125);
        assert_eq!(cell_fines_fractions(&p, &bed, 1, x_f), vec![2.0, 0.0]);
    }

    /// x_f^L = 4/(4 + 4) = ½ for d_c/d_f = 4 (360/90 µm, §F), 4/5 for
    /// equal sizes; fines = smaller of two diameters.
    #[test]
    fn limiting_fraction_and_fines_rule() {
        assert!((limiting_fines_fraction(360e-6, 90e-6) - 0.5).abs() < 1e-15);
        assert_eq!(limiting_fines_fraction(1.0, 1.0), 0.8);
        assert_eq!(fines_species(&[360e-6, 90e-6]), Some(1));
        assert_eq!(fines_species(&[1e-4, 1e-4]), None);
    }
}
