//! Die contents and the fill time.
//!
//! A particle is in the die when its centre lies in the die box
//! (docs/spec/scenarios.md: below the die opening level and between the die walls);
//! in 2-D the z extent of the box is ignored.

use crate::case::Aabb;
use crate::dem::dim::{Dim, Vector};
use crate::dem::particles::Particles;

/// What is in the die at one instant.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DieContents {
    pub mass: f64,
    pub count: usize,
    /// Mass per species index.
    pub by_species: Vec<f64>,
    /// Number of particles per species index.
    pub count_by_species: Vec<usize>,
    /// Mass per size class (see [`size_classes`]).
    pub by_class: Vec<f64>,
    /// Mean speed of the particles in the die (half-step velocities).
    pub mean_speed: f64,
}

/// Size classes of a bed: its distinct radii, when there are between 2 and
/// 16 of them (monodisperse beds and continuous distributions get none).
pub fn size_classes(radii: &[f64]) -> Vec<f64> {
    let mut r: Vec<f64> = radii.to_vec();
    r.sort_by(|a, b| a.partial_cmp(b).expect("finite radii"));
    r.dedup();
    if (2..=16).contains(&r.len()) {
        r
    } else {
        vec![]
    }
}

/// Fill `out` with the die contents (reusing its buffers).
pub fn die_contents<D: Dim>(p: &Particles<D>, die: &Aabb, classes: &[f64], out: &mut DieContents) {
    out.mass = 0.0;
    out.count = 0;
    out.by_species.iter_mut().for_each(|m| *m = 0.0);
    out.count_by_species.iter_mut().for_each(|m| *m = 0);
    out.by_class.clear();
    out.by_class.resize(classes.len(), 0.0);
    let mut speed = 0.0;
    for i in 0..p.owned {
        let x = p.pos[i];
        let inside = (0..D::V::DIM).all(|k| x.get(k) >= die.min[k] && x.get(k) < die.max[k]);
        if !inside {
            continue;
        }
        out.mass += p.mass[i];
        out.count += 1;
        speed += p.vel[i].length();
        let s = p.species[i] as usize;
        if s >= out.by_species.len() {
            out.by_species.resize(s + 1, 0.0);
        }
        if s >= out.count_by_species.len() {
            out.count_by_species.resize(s + 1, 0);
        }
        out.by_species[s] += p.mass[i];
        out.count_by_species[s] += 1;
        if let Ok(k) = classes.binary_search_by(|c| c.partial_cmp(&p.radius[i]).expect("finite")) {
            out.by_class[k] += p.mass[i];
        }
    }
    out.mean_speed = if out.count > 0 {
        speed / out.count as f64
    } else {
        0.0
    };
}

/// Fill time T̄ from die-mass samples (time, mass): the first sample time
/// from which the die mass stays at or above 99 % of its final value. With
/// an empty die there is no fill time.
pub fn fill_time(samples: &[(f64, f64)]) -> Option<f64> {
    let &(_, last) = samples.last()?;
    if last <= 0.0 {
        return None;
    }
    let threshold = 0.99 * last;
    let mut t = None;
    for &(time, m) in samples {
        if m >= threshold {
            t.get_or_insert(time);
        } else {
            t = None;
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear fill reaching 1 kg at t = 1 s, then flat: T̄ is where 99 %
    /// is reached (0.99 s on a 0.01 s sample grid).
    #[test]
    fn fill_time_of_a_linear_curve() {
        let s: Vec<(f64, f64)> = (0..=200)
            .map(|k| {
                let t = k as f64 * 0.01;
                (t, t.min(1.0))
            })
            .collect();
        let t = fill_time(&s).unwrap();
        assert!((t - 0.99).abs() < 1e-9, "{t}");
        assert_eq!(fill_time(&[(0.0, 0.0), (1.0, 0.0)]), None);
    }

    #[test]
    fn dip_below_threshold_restarts_the_clock() {
        let s = [(0.0, 0.0), (1.0, 1.0), (2.0, 0.5), (3.0, 1.0)];
        assert_eq!(fill_time(&s), Some(3.0));
    }

    #[test]
    fn classes_only_for_a_few_sizes() {
        assert!(size_classes(&[1.0, 1.0]).is_empty());
        assert_eq!(size_classes(&[2.0, 1.0, 2.0]), vec![1.0, 2.0]);
    }
}
