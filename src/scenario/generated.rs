//! A per-process memo of generated beds.
//!
//! Planning a sweep builds the case of every run, and the runs of a
//! shoe-speed or medium sweep have the same powder, seed and shoe, hence
//! the same generated bed. Generation is deterministic in its inputs, so
//! the few most recent beds are kept, keyed by a SHA-256 digest of every
//! input the generator reads; a bed of 140,000 spheres then costs its
//! seconds once instead of once per run.

use super::generate::{Placed, Region};
use super::schema::MixtureLayout;
use sha2::{Digest, Sha256};
use std::sync::Mutex;

/// Beds kept (each is 40 bytes per sphere).
const KEPT: usize = 4;

/// Digest of the generator's inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GenerationKey([u8; 32]);

impl GenerationKey {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        diameters: &[Vec<f64>],
        seed: u64,
        region: &Region,
        three_d: bool,
        period_z: Option<f64>,
        layout: MixtureLayout,
        densities: &[f64],
        counts: &[usize],
        shoe_height: f64,
    ) -> Self {
        let mut h = Sha256::new();
        let mut f = |x: f64| h.update(x.to_bits().to_le_bytes());
        for ds in diameters {
            f(f64::from_bits(ds.len() as u64));
            ds.iter().for_each(|&d| f(d));
        }
        f(f64::from_bits(seed));
        region.min.iter().chain(&region.max).for_each(|&x| f(x));
        f(f64::from_bits(u64::from(three_d)));
        f(period_z.unwrap_or(-1.0));
        densities.iter().for_each(|&x| f(x));
        counts.iter().for_each(|&n| f(f64::from_bits(n as u64)));
        f(shoe_height);
        h.update(format!("{layout:?}").as_bytes());
        GenerationKey(h.finalize().into())
    }
}

type Entry = (GenerationKey, Vec<Placed>);

static BEDS: Mutex<Vec<Entry>> = Mutex::new(Vec::new());

/// The bed generated from `key`, if it is among the last few.
pub fn lookup(key: &GenerationKey) -> Option<Vec<Placed>> {
    let beds = BEDS.lock().unwrap_or_else(|e| e.into_inner());
    beds.iter().find(|(k, _)| k == key).map(|(_, p)| p.clone())
}

/// Remember a generated bed (the oldest is forgotten beyond [`KEPT`]).
pub fn store(key: GenerationKey, placed: &[Placed]) {
    let mut beds = BEDS.lock().unwrap_or_else(|e| e.into_inner());
    beds.retain(|(k, _)| *k != key);
    beds.insert(0, (key, placed.to_vec()));
    beds.truncate(KEPT);
}

/// Forget every bed (tests).
#[cfg(test)]
fn clear() {
    BEDS.lock().unwrap_or_else(|e| e.into_inner()).clear();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;
    use crate::scenario::build::build;
    use crate::scenario::presets;
    use crate::scenario::schema::Scenario;
    use std::path::Path;

    fn preset(name: &str) -> Scenario {
        presets::find(name).unwrap_or_else(|| panic!("no preset {name}"))
    }

    fn spheres(c: &Case) -> Vec<(u64, [u64; 3], u64, usize)> {
        c.particles
            .iter()
            .map(|p| {
                (
                    p.id,
                    p.position.to_array().map(f64::to_bits),
                    p.radius.to_bits(),
                    p.species,
                )
            })
            .collect()
    }

    /// With the memo warm from one scenario, every variant that changes an
    /// input of the generator gets the bed a cold build gives it, and a
    /// change the generator does not read (end time, air) reuses the bed.
    #[test]
    fn memo_never_returns_another_scenarios_bed() {
        let base = preset("stationary-2d-260um-vacuum");
        let file = Path::new("memo.toml");
        let mut variants: Vec<(&str, Scenario)> = vec![];
        let mut v = base.clone();
        v.seed += 1;
        variants.push(("seed", v));
        let mut v = base.clone();
        v.powder[0].diameter = Some(250e-6);
        variants.push(("diameter", v));
        let mut v = base.clone();
        v.shoe.width *= 1.2;
        variants.push(("shoe width", v));
        let mut v = base.clone();
        v.shoe.bed_height = v.shoe.bed_height.map(|h| 0.9 * h);
        variants.push(("bed height", v));
        let mut v = base.clone();
        v.shoe.velocity = 0.1;
        variants.push(("shoe speed (the shoe starts beside the die)", v));
        let mut v = base.clone();
        v.end_time *= 2.0;
        variants.push(("end time (same bed)", v));
        let mut v = base.clone();
        v.air.enabled = true;
        variants.push(("air (same bed)", v));
        let mut v = preset("thin-slice-130um-vacuum");
        variants.push(("thin slice", v.clone()));
        v.thickness = v.thickness.map(|t| 1.25 * t);
        variants.push(("thickness", v));

        let base_bed = spheres(&build(&base, file).unwrap());
        for (what, v) in &variants {
            clear();
            let cold = spheres(&build(v, file).unwrap());
            clear();
            build(&base, file).unwrap();
            let warm = spheres(&build(v, file).unwrap());
            assert_eq!(warm, cold, "{what}");
            assert_eq!(
                cold == base_bed,
                what.ends_with("(same bed)"),
                "{what}: whether the bed is the base's"
            );
        }
    }
}
