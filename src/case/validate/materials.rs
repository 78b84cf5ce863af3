//! `[damping]` and `[[materials]]`, and the look-up of material names.

use super::check::{Checked, Checker, KeyPath, fmt_str};
use crate::case::raw::{RawDamping, RawMaterial};
use crate::case::{Damping, Material};
use std::collections::HashMap;
use std::fmt;

impl Checker<'_> {
    pub(super) fn damping(&self, raw: &RawDamping) -> Checked<Damping> {
        let beta = |field: &str, v: f64| {
            let v = self.finite(field, v)?;
            if (0.0..=1.0).contains(&v) {
                Ok(v)
            } else {
                Err(self.bad(field, v, "must be in [0, 1] (damping coefficient β)"))
            }
        };
        Ok(Damping {
            particle_particle: beta("damping.particle_particle", raw.particle_particle)?,
            particle_wall: beta("damping.particle_wall", raw.particle_wall)?,
        })
    }

    pub(super) fn materials(&self, raw: &[RawMaterial]) -> Checked<Vec<Material>> {
        if raw.is_empty() {
            return Err(self.error(
                "materials",
                None,
                "at least one [[materials]] entry is required",
            ));
        }
        let mut seen: HashMap<&str, usize> = HashMap::new();
        let mut out = Vec::with_capacity(raw.len());
        for (i, m) in raw.iter().enumerate() {
            let f = |key| KeyPath::new("materials", i, key);
            if m.name.is_empty() {
                return Err(self.error(f("name"), Some(fmt_str(&m.name)), "must not be empty"));
            }
            if let Some(first) = seen.insert(&m.name, i) {
                return Err(self.error(
                    f("name"),
                    Some(fmt_str(&m.name)),
                    format!(
                        "duplicate: materials[{first}] has the same name; names must be unique"
                    ),
                ));
            }
            let poisson_ratio = self.finite(f("poisson_ratio"), m.poisson_ratio)?;
            if !(0.0..0.5).contains(&poisson_ratio) {
                return Err(self.bad(
                    f("poisson_ratio"),
                    poisson_ratio,
                    "must satisfy 0 <= poisson_ratio < 0.5",
                ));
            }
            out.push(Material {
                name: m.name.clone(),
                youngs_modulus: self.positive(f("youngs_modulus"), m.youngs_modulus, "Pa")?,
                poisson_ratio,
                density: self.positive(f("density"), m.density, "kg/m³")?,
                friction: self.non_negative(
                    f("friction"),
                    m.friction,
                    "Coulomb friction coefficient",
                )?,
                surface_energy: self.non_negative(f("surface_energy"), m.surface_energy, "J/m²")?,
            });
        }
        Ok(out)
    }

    pub(super) fn material(
        &self,
        field: impl fmt::Display + Copy,
        name: &str,
        names: &MaterialNames,
    ) -> Checked<usize> {
        names.index.get(name).copied().ok_or_else(|| {
            self.error(
                field,
                Some(fmt_str(name)),
                format!("unknown material; known materials: {}", names.listing),
            )
        })
    }
}

/// Material name → index, plus the list of names for "unknown material"
/// messages.
pub(super) struct MaterialNames<'a> {
    index: HashMap<&'a str, usize>,
    listing: String,
}

impl<'a> MaterialNames<'a> {
    pub(super) fn new(materials: &'a [Material]) -> Self {
        Self {
            index: materials
                .iter()
                .enumerate()
                .map(|(i, m)| (m.name.as_str(), i))
                .collect(),
            listing: materials
                .iter()
                .map(|m| fmt_str(&m.name))
                .collect::<Vec<_>>()
                .join(", "),
        }
    }
}
