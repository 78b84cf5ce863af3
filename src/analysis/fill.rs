//! Die-filling measures of one run (docs/spec/physics.md §3, Eq. 3.1, 3.8, 3.26).
//!
//! - Fill time T̄, "the time at which deposition into the die completes":
//!   `die::fill_time`, the first sample time from which the die mass stays
//!   at or above 99 % of its final value. The 1 % margin makes it robust to
//!   the slow creep of centres across the opening level while the bed in
//!   the die compacts, and to single particles rattling across it. The
//!   price is known: for a constant-rate fill T̄ is 1 % early, so M̄ is 1 %
//!   high.
//! - No net inflow afterwards ([`deposition_complete`]): after T̄ the mass
//!   stays within 1 % of its final value, so the net inflow over
//!   [T̄, t_end] is at most 1 % of m_total. Deposition counts as complete
//!   when that tail lasts at least 5 % of T̄ (and two samples), i.e. the
//!   tail's mean inflow rate is at most a fifth of M̄. A run stopped while
//!   powder still flows at a steady rate has a tail of only about 1 % of
//!   t_end and is flagged incomplete (its T̄ is then a lower bound).
//! - Mean mass flow rate M̄ = m_total / T̄ (Eq. 3.1).
//! - M* = M̄ / φ, φ = ρ_b g^½ l b0^(3/2) (1 − k d_p/b0)^(3/2), k = 1.5
//!   (Eq. 3.8; `bed::beverloo_scale`; l = d_p in 2-D, the slab thickness
//!   in 3-D).
//! - Fill ratio δ = m_total / m_full (Eq. 3.26), with the reference
//!   m_full = b0 × die depth × l × ρ_b: the die filled to its opening at the
//!   bulk density of the settled bed in the shoe, in the same thickness
//!   convention as M* (2-D monolayer of thickness d_p). A die that ends
//!   denser than the shoe's bed can have δ slightly above 1.

use super::bed::{BedMeasures, beverloo_scale};
use super::die::fill_time;
use crate::case::Aabb;

/// Tail after T̄, as a fraction of T̄, over which no net inflow (beyond the
/// 1 % margin) must be seen for deposition to count as complete.
pub const COMPLETE_TAIL_FRACTION: f64 = 0.05;

/// Measures of one fill.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FillMeasures {
    /// m_total (kg).
    pub die_mass: f64,
    /// T̄ (s).
    pub fill_time: Option<f64>,
    /// Deposition complete by [`deposition_complete`].
    pub complete: bool,
    /// M̄ (kg/s).
    pub mean_flow: Option<f64>,
    /// Reference full-die mass (kg).
    pub m_full: Option<f64>,
    /// δ.
    pub fill_ratio: Option<f64>,
    /// φ of Eq. 3.8 (kg/s).
    pub phi: Option<f64>,
    /// M*.
    pub m_star: Option<f64>,
}

/// m_full = b0 × die depth × l × ρ_b.
pub fn full_die_mass(die: &Aabb, bed: &BedMeasures) -> f64 {
    (die.max.x - die.min.x) * (die.max.y - die.min.y) * bed.thickness * bed.bulk_density
}

/// Whether the record of (time, die mass) shows no net inflow for a tail
/// of at least [`COMPLETE_TAIL_FRACTION`] × T̄ and two samples after the
/// fill time `t_fill` (see the module notes).
pub fn deposition_complete(samples: &[(f64, f64)], t_fill: f64) -> bool {
    let Some(&(t_end, _)) = samples.last() else {
        return false;
    };
    let after = samples.iter().filter(|s| s.0 > t_fill).count();
    after >= 2 && t_end - t_fill >= COMPLETE_TAIL_FRACTION * t_fill
}

/// Measure a fill from its record of (time, die mass) and the final die
/// mass `die_mass`; `bed` (the settled bed) gives ρ_b, l and d_p for φ and
/// m_full; `g` is the magnitude of gravity.
pub fn measure(
    samples: &[(f64, f64)],
    die_mass: f64,
    die: &Aabb,
    bed: Option<&BedMeasures>,
    g: f64,
) -> FillMeasures {
    let b0 = die.max.x - die.min.x;
    let t = fill_time(samples);
    let mean_flow = t.filter(|&t| t > 0.0).map(|t| die_mass / t);
    let phi = bed.map(|b| beverloo_scale(b, g, b0)).filter(|&p| p > 0.0);
    let m_full = bed.map(|b| full_die_mass(die, b)).filter(|&m| m > 0.0);
    FillMeasures {
        die_mass,
        fill_time: t,
        complete: t.is_some_and(|t| deposition_complete(samples, t)),
        mean_flow,
        m_full,
        fill_ratio: m_full.map(|m| die_mass / m),
        phi,
        m_star: mean_flow.zip(phi).map(|(f, p)| f / p),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn die() -> Aabb {
        Aabb {
            min: DVec3::new(0.0, 0.0, -1.0),
            max: DVec3::new(2e-3, 2e-3, 1.0),
        }
    }

    fn bed() -> BedMeasures {
        BedMeasures {
            void_fraction: 0.4,
            bulk_density: 900.0,
            mean_diameter: 5e-5,
            thickness: 1e-4,
            particles_in_window: 100,
        }
    }

    /// A synthetic linear die-mass curve m = M t up to T = 1 s, then flat
    /// to 2 s, sampled every 0.01 s, with M chosen to fill the die exactly
    /// (M T = m_full = 2e-3 · 2e-3 · 1e-4 · 900 = 3.6e-7 kg): δ = 1;
    /// T̄ = 0.99 s (99 % reached), complete (a 1 s tail); M̄ = M/0.99 and
    /// M* = M/(0.99 φ) with φ of Eq. 3.8 by hand; and the mean slope of
    /// m/φ over the rise is M/φ (Eq. 7.1).
    #[test]
    fn linear_curve_gives_known_m_star() {
        let m_full = 2e-3 * 2e-3 * 1e-4 * 900.0;
        let flow = m_full / 1.0;
        let s: Vec<(f64, f64)> = (0..=200)
            .map(|k| {
                let t = k as f64 * 0.01;
                (t, flow * t.min(1.0))
            })
            .collect();
        let f = measure(&s, m_full, &die(), Some(&bed()), 9.81);
        assert!((f.m_full.unwrap() - m_full).abs() < 1e-12 * m_full);
        assert!((f.fill_ratio.unwrap() - 1.0).abs() < 1e-12);
        assert!((f.fill_time.unwrap() - 0.99).abs() < 1e-9);
        assert!(f.complete);
        assert!((f.mean_flow.unwrap() - flow / 0.99).abs() < 1e-9 * flow);
        let phi = 900.0
            * 9.81f64.sqrt()
            * 1e-4
            * (2e-3f64).powf(1.5)
            * (1.0 - 1.5 * 5e-5 / 2e-3f64).powf(1.5);
        let m_star = f.m_star.unwrap();
        assert!(
            (m_star - flow / (0.99 * phi)).abs() < 1e-9 * m_star,
            "{m_star}"
        );
        let n = crate::analysis::dimensionless::m_over_phi(&s, f.phi.unwrap());
        let slope = (n[100].1 - n[0].1) / (n[100].0 - n[0].0);
        assert!((slope - flow / phi).abs() < 1e-9 * slope);
    }

    /// A run cut off while still filling at a constant rate (m = M t to
    /// the end at 1 s): T̄ = 0.99 s with a tail of 0.01 s < 5 % of T̄, so
    /// deposition is not complete; without a bed there is no φ, m_full, δ
    /// or M*, but M̄ is still there.
    #[test]
    fn truncated_fill_is_incomplete() {
        let s: Vec<(f64, f64)> = (0..=100).map(|k| (k as f64 * 0.01, k as f64)).collect();
        let f = measure(&s, 100.0, &die(), None, 9.81);
        assert!((f.fill_time.unwrap() - 0.99).abs() < 1e-9);
        assert!(!f.complete);
        assert!(f.mean_flow.is_some());
        assert_eq!(
            (f.phi, f.m_full, f.fill_ratio, f.m_star),
            (None, None, None, None)
        );
    }

    /// An empty die has no fill time, is not complete and has δ = 0.
    #[test]
    fn empty_die() {
        let s = [(0.0, 0.0), (1.0, 0.0)];
        let f = measure(&s, 0.0, &die(), Some(&bed()), 9.81);
        assert_eq!((f.fill_time, f.complete, f.mean_flow), (None, false, None));
        assert_eq!(f.fill_ratio, Some(0.0));
    }

    /// Tail rule at its edge: T̄ = 1 s needs samples up to ≥ 1.05 s.
    #[test]
    fn tail_rule() {
        let s = [(0.0, 0.0), (1.0, 1.0), (1.02, 1.0), (1.04, 1.0)];
        assert!(!deposition_complete(&s, 1.0));
        let s = [(0.0, 0.0), (1.0, 1.0), (1.03, 1.0), (1.06, 1.0)];
        assert!(deposition_complete(&s, 1.0));
    }
}
