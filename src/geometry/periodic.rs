//! One periodic direction (thin-slice models): positions wrap into
//! [min, max) and pair separations use the minimum image.
//!
//! Periodic images are treated by the minimum-image convention rather than
//! ghost copies; this requires the period to exceed twice the neighbour
//! cut-off, which the world checks at set-up.

use crate::dem::dim::Vector;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PeriodicAxis {
    pub axis: usize,
    pub min: f64,
    pub max: f64,
}

impl PeriodicAxis {
    #[inline]
    pub fn length(&self) -> f64 {
        self.max - self.min
    }

    /// Wrap a position into [min, max).
    ///
    /// Both this and [`minimum_image`](Self::minimum_image) visit every
    /// component and change the one on the axis: with the axis as a run-time
    /// index into the vector, the vector had to live in memory, and the hot
    /// pair loop stored every separation to the stack even without a
    /// periodic axis.
    #[inline]
    pub fn wrap<V: Vector>(&self, x: &mut V) {
        let l = self.length();
        let mut a = x.to_array3();
        for (k, c) in a.iter_mut().enumerate() {
            if k == self.axis && (*c < self.min || *c >= self.max) {
                *c -= l * ((*c - self.min) / l).floor();
                if *c >= self.max {
                    *c -= l;
                }
            }
        }
        *x = V::from_array3(a);
    }

    /// Minimum image of a separation vector.
    #[inline]
    pub fn minimum_image<V: Vector>(&self, d: &mut V) {
        let l = self.length();
        let mut a = d.to_array3();
        for (k, c) in a.iter_mut().enumerate() {
            if k == self.axis && c.abs() > 0.5 * l {
                *c -= l * (*c / l).round();
            }
        }
        *d = V::from_array3(a);
    }
}

/// Apply an optional periodic axis to a separation.
#[inline]
pub fn separation<V: Vector>(p: &Option<PeriodicAxis>, from: V, to: V) -> V {
    let mut d = to - from;
    if let Some(p) = p {
        p.minimum_image(&mut d);
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    #[test]
    fn wrap_and_image() {
        let p = PeriodicAxis {
            axis: 2,
            min: 0.0,
            max: 1.5e-3,
        };
        let mut x = DVec3::new(0.0, 0.0, 1.6e-3);
        p.wrap(&mut x);
        assert!((x.z - 1.0e-4).abs() < 1e-18);
        let mut x = DVec3::new(0.0, 0.0, -1.0e-4);
        p.wrap(&mut x);
        assert!(x.z >= 0.0 && x.z < 1.5e-3);
        let d = separation(
            &Some(p),
            DVec3::new(0.0, 0.0, 1.0e-4),
            DVec3::new(0.0, 0.0, 1.45e-3),
        );
        assert!((d.z + 1.5e-4).abs() < 1e-15);
    }

    /// The component-visiting wrap and minimum image give bitwise what the
    /// plain axis-indexed forms give (the textbook formulas, kept here as
    /// the reference), on every axis, in 2-D and 3-D, for positions inside,
    /// below and above the period, and for separations on both sides of
    /// half a period.
    #[test]
    fn component_forms_match_the_indexed_formulas_bitwise() {
        use crate::dem::dim::Vector;
        use glam::DVec2;
        use rand::{Rng, SeedableRng};
        fn check<V: Vector>(p: &PeriodicAxis, v: V) {
            let l = p.length();
            let (mut want, mut got) = (v, v);
            let c = want.get(p.axis);
            if c < p.min || c >= p.max {
                let mut c = c - l * ((c - p.min) / l).floor();
                if c >= p.max {
                    c -= l;
                }
                want.set(p.axis, c);
            }
            p.wrap(&mut got);
            assert_eq!(
                want.to_array3().map(f64::to_bits),
                got.to_array3().map(f64::to_bits)
            );
            let (mut want, mut got) = (v, v);
            let c = want.get(p.axis);
            if c.abs() > 0.5 * l {
                want.set(p.axis, c - l * (c / l).round());
            }
            p.minimum_image(&mut got);
            assert_eq!(
                want.to_array3().map(f64::to_bits),
                got.to_array3().map(f64::to_bits)
            );
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for axis in 0..3 {
            let p = PeriodicAxis {
                axis,
                min: -0.4e-3,
                max: 1.1e-3,
            };
            for _ in 0..2000 {
                let a: [f64; 3] = std::array::from_fn(|_| rng.random_range(-4.0e-3..4.0e-3));
                check(&p, DVec3::from_array(a));
                if axis < 2 {
                    check(&p, DVec2::new(a[0], a[1]));
                }
            }
        }
    }
}
