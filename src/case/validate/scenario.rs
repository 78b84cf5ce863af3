//! The rules of a scenario-level file (`scenario::Scenario`), checked
//! before the builder expands it: die and shoe, time step, powders and
//! their size distributions, mixture, suction punch, bed size, output and
//! air. What the builder then makes is checked again as an explicit case
//! (materials, walls, particles, gas grid) by [`super::validate`].
//!
//! The checks run in the order the builder used to make them, so a file
//! with one mistake gets the message it always got.

use super::CaseError;
use super::check::{Checked, Checker};
use crate::case::Dimension;
use crate::scenario::schema::{FillingMode, MixtureLayout, Powder, Scenario, ScenarioDimension};
use std::path::Path;

/// Check every value of a scenario that the builder relies on.
pub fn validate_scenario(s: &Scenario, file: &Path) -> Result<(), CaseError> {
    let dimension = match s.dimension {
        ScenarioDimension::Two => Dimension::Two,
        ScenarioDimension::ThinSlice | ScenarioDimension::Three => Dimension::Three,
    };
    let c = Checker { file, dimension };
    c.frame(s)?;
    c.powders(s)?;
    c.filling(s)?;
    c.bed(s)?;
    c.sampling_and_air(s)
}

impl Checker<'_> {
    /// Die, shoe, end time and time step.
    fn frame(&self, s: &Scenario) -> Checked<()> {
        self.finite_positive("die.width", s.die.width)?;
        self.finite_positive("die.depth", s.die.depth)?;
        self.finite_positive("shoe.width", s.shoe.width)?;
        self.finite_positive("end_time", s.end_time)?;
        if !(s.time_step_fraction > 0.0 && s.time_step_fraction <= 1.0) {
            return Err(self.bad(
                "time_step_fraction",
                s.time_step_fraction,
                "must be in (0, 1]",
            ));
        }
        if s.shoe.width < s.die.width {
            return Err(self.bad(
                "shoe.width",
                s.shoe.width,
                "must be at least die.width (the shoe must cover the die)",
            ));
        }
        if !(s.shoe.velocity >= 0.0 && s.shoe.velocity.is_finite()) {
            return Err(self.bad(
                "shoe.velocity",
                s.shoe.velocity,
                "must be >= 0 m/s (0 = stationary shoe)",
            ));
        }
        Ok(())
    }

    /// The `[[powder]]` species, the slab thickness and the mixture.
    fn powders(&self, s: &Scenario) -> Checked<()> {
        if s.powder.is_empty() {
            return Err(self.error(
                "powder",
                None,
                "at least one [[powder]] species is required",
            ));
        }
        match (s.dimension, s.thickness) {
            (ScenarioDimension::Two, _) => {}
            (_, Some(t)) => {
                self.finite_positive("thickness", t)?;
            }
            (_, None) => {
                return Err(self.error(
                    "thickness",
                    None,
                    "required for thin-slice and 3d (slab thickness in m)",
                ));
            }
        }
        for (k, p) in s.powder.iter().enumerate() {
            self.powder(k, p)?;
        }
        let two_species = matches!(
            s.mixture.layout,
            MixtureLayout::Ordered
                | MixtureLayout::BiColumn
                | MixtureLayout::BiLayerHl
                | MixtureLayout::BiLayerLh
        );
        if two_species && s.powder.len() != 2 {
            return Err(self.error(
                "mixture.layout",
                None,
                "ordered, bi-column and bi-layer layouts need exactly two [[powder]] species",
            ));
        }
        Ok(())
    }

    /// One species: material values, sizes, cohesion, mass fraction.
    fn powder(&self, k: usize, p: &Powder) -> Checked<()> {
        let f = |name: &str| format!("powder[{k}].{name}");
        self.finite_positive(&f("density"), p.density)?;
        self.finite_positive(&f("youngs_modulus"), p.youngs_modulus)?;
        if !(0.0..0.5).contains(&p.poisson_ratio) {
            return Err(self.bad(
                &f("poisson_ratio"),
                p.poisson_ratio,
                "must satisfy 0 <= poisson_ratio < 0.5",
            ));
        }
        self.finite_non_negative(&f("friction"), p.friction, "coefficient")?;
        match (&p.diameter, &p.distribution) {
            (Some(d), None) => {
                self.finite_positive(&f("diameter"), *d)?;
            }
            (None, Some(dist)) => {
                self.finite_positive(&f("distribution.min"), dist.min)?;
                if dist.max <= dist.min || dist.max.is_nan() {
                    return Err(self.bad(
                        &f("distribution.max"),
                        dist.max,
                        "must exceed distribution.min",
                    ));
                }
                if !(dist.mean >= dist.min && dist.mean <= dist.max) {
                    return Err(self.bad(
                        &f("distribution.mean"),
                        dist.mean,
                        "must lie between min and max",
                    ));
                }
                if let Some(sd) = dist.std_dev {
                    self.finite_positive(&f("distribution.std_dev"), sd)?;
                }
                if dist.fractions == 0 {
                    return Err(self.bad(&f("distribution.fractions"), 0.0, "must be >= 1"));
                }
            }
            _ => {
                return Err(self.error(
                    f("diameter"),
                    None,
                    "give exactly one of diameter or [distribution]",
                ));
            }
        }
        if p.cohesion.is_some() && p.surface_energy.is_some() {
            return Err(self.error(
                f("cohesion"),
                None,
                "give cohesion (k particle weights) or surface_energy, not both",
            ));
        }
        if let Some(k) = p.cohesion {
            self.finite_non_negative(&f("cohesion"), k, "multiples of the particle weight")?;
        }
        if let Some(g) = p.surface_energy {
            self.finite_non_negative(&f("surface_energy"), g, "J/m²")?;
        }
        if let Some(x) = p.mass_fraction
            && !(x > 0.0 && x <= 1.0)
        {
            return Err(self.bad(&f("mass_fraction"), x, "must be in (0, 1]"));
        }
        Ok(())
    }

    /// The punch velocity belongs to suction filling, and only to it.
    fn filling(&self, s: &Scenario) -> Checked<()> {
        let suction = s.filling.mode == FillingMode::Suction;
        match (suction, s.filling.punch_velocity) {
            (true, Some(v)) => {
                self.finite_positive("filling.punch_velocity", v)?;
            }
            (true, None) => {
                return Err(self.error(
                    "filling.punch_velocity",
                    None,
                    "required in suction filling (m/s, downwards)",
                ));
            }
            (false, Some(_)) => {
                return Err(self.error(
                    "filling.punch_velocity",
                    None,
                    "only used with filling.mode = \"suction\"",
                ));
            }
            (false, None) => {}
        }
        Ok(())
    }

    /// What sizes the bed: counts or a bed height (with mass fractions for
    /// all species or none), the shoe's height and clearance, and the
    /// species names.
    fn bed(&self, s: &Scenario) -> Checked<()> {
        if !s.powder.iter().all(|p| p.count.is_some()) {
            let Some(h) = s.shoe.bed_height else {
                return Err(self.error(
                    "shoe.bed_height",
                    None,
                    "give shoe.bed_height, or a count for every [[powder]] species",
                ));
            };
            self.finite_positive("shoe.bed_height", h)?;
            let given = s
                .powder
                .iter()
                .filter(|p| p.mass_fraction.is_some())
                .count();
            if given != 0 && given != s.powder.len() {
                return Err(self.error(
                    "powder.mass_fraction",
                    None,
                    "give mass_fraction for every species or for none",
                ));
            }
        }
        if let Some(h) = s.shoe.height {
            self.finite_positive("shoe.height", h)?;
        }
        if let Some(g) = s.shoe.clearance
            && !(g.is_finite() && g >= 0.0 && g < s.die.depth)
        {
            return Err(self.bad(
                "shoe.clearance",
                g,
                "must be >= 0 m and less than die.depth",
            ));
        }
        if s.powder.iter().any(|p| p.name == "wall") {
            return Err(self.error(
                "powder.name",
                None,
                "'wall' is reserved for the wall material",
            ));
        }
        Ok(())
    }

    /// The sample interval and the air's grid settings.
    fn sampling_and_air(&self, s: &Scenario) -> Checked<()> {
        self.finite_positive("output.sample_interval", s.output.sample_interval)?;
        if let Some(cell) = s.air.cell_size {
            self.finite_positive("air.cell_size", cell)?;
        }
        if s.air.coupling_interval == Some(0) {
            return Err(self.bad(
                "air.coupling_interval",
                0.0,
                "must be a whole number of DEM steps >= 1 (leave it out for the automatic choice)",
            ));
        }
        Ok(())
    }
}
