//! `summary.json`: the results of one run as one typed document
//! (README §"summary.json" lists the keys and when each is present).
//!
//! The run loop fills a [`Summary`] (the run's counters in
//! `simulation/finish.rs`, the analysis of the fill in
//! `analysis::report::summarise`) and writes it with [`Summary::to_json`];
//! the CLI, sweeps, reproduce, plots and the run report read it back with
//! `serde_json::from_str::<Summary>`. Where a summary is looked up by a
//! key the user names (a sweep's `[[plots]]`), or shown key by key (the
//! run report), it is converted to a JSON object with
//! [`Summary::to_value`].
//!
//! The file's form is fixed by this struct:
//! - keys in sorted order: the fields are declared in sorted order, so
//!   that the file reads as a sorted map of its keys would (a test checks
//!   that the struct writes the same bytes as such a map);
//! - a key that does not apply to the run is left out (`Option` fields);
//! - counts are integers (`900`), measures floating point (`0.0`);
//! - a number that is undefined for the run (NaN, ±∞; e.g. D_c of an
//!   empty partition, the fines fraction of an empty cell) is written as
//!   `null`, as JSON has no NaN, and read back as NaN ([`defined`] gives
//!   the finite ones).
//!
//! Per-species quantities are maps keyed by species name ([`PerSpecies`]),
//! in name order.

use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;

/// A quantity per species, keyed by the species' name.
pub type PerSpecies<T> = BTreeMap<String, T>;

/// The contents of summary.json (fields in key order; see the module doc).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// ζ per species present in the initial bed (Eq. 4.3).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_map"
    )]
    pub air_sensitivity_index: Option<PerSpecies<f64>>,
    /// ξ = Ar·Φ_p per species.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_map"
    )]
    pub air_sensitivity_xi: Option<PerSpecies<f64>>,
    /// Archimedes number Ar per species.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_map"
    )]
    pub archimedes: Option<PerSpecies<f64>>,
    /// l of Eq. 3.8 (m): thickness of the settled bed.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub bed_thickness_m: Option<f64>,
    /// (η*)^(−2/5)(d_p*)^(3/5) per species.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_map"
    )]
    pub beverloo_group: Option<PerSpecies<f64>>,
    /// φ (kg/s), the Beverloo scale.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub beverloo_scale_kg_s: Option<f64>,
    /// ρ_b of the settled bed's central window (kg/m³).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub bulk_density_kg_m3: Option<f64>,
    /// x_coarse / x_fine mean diameters (size mixtures).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub coarse_to_fine_diameter_ratio: Option<f64>,
    /// Light concentration per die column, left to right.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_vec"
    )]
    pub concentration_columns: Option<Vec<f64>>,
    /// Light concentration per z slab of the die (full 3-D only).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_vec"
    )]
    pub concentration_depth: Option<Vec<f64>>,
    /// Light concentration per die layer, top to bottom.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_vec"
    )]
    pub concentration_layers: Option<Vec<f64>>,
    /// D_c over the die columns (Eq. 5.2); NaN where undefined.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub dc_horizontal: Option<f64>,
    /// D_c over the die layers; NaN where undefined.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub dc_vertical: Option<f64>,
    /// Φ_p = ρ_p/ρ_a per species.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_map"
    )]
    pub density_ratio_phi: Option<PerSpecies<f64>>,
    /// Top of the bed in the die (m), for its partition.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub die_bed_top_m: Option<f64>,
    /// Layers of the die partition.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub die_layers: Option<usize>,
    /// Die mass per species (kg), every species of the case.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_map"
    )]
    pub die_mass_by_species_kg: Option<PerSpecies<f64>>,
    /// Mass in the die at the end (kg).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub die_mass_kg: Option<f64>,
    /// Particles in the die at the end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub die_particles: Option<usize>,
    /// Particles in the die per species, every species of the case.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub die_particles_by_species: Option<PerSpecies<usize>>,
    /// d_p* = d_p/b_0 per species.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_map"
    )]
    pub dp_star: Option<PerSpecies<f64>>,
    /// DEM time step (s).
    #[serde(deserialize_with = "nan::num")]
    pub dt_s: f64,
    /// Simulated time at the end (s).
    #[serde(deserialize_with = "nan::num")]
    pub end_time_s: f64,
    /// η* of the settled bed.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub eta_star: Option<f64>,
    /// Samples after T̄ show no further inflow.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fill_complete: Option<bool>,
    /// δ (Eq. 3.26): die mass over m_full.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub fill_ratio: Option<f64>,
    /// T̄ (s): the first sample from which the die holds ≥ 99 % of its
    /// final mass.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub fill_time_s: Option<f64>,
    /// x_i/x_f per die column; NaN for an empty cell.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_vec"
    )]
    pub fines_fraction_columns: Option<Vec<f64>>,
    /// x_i/x_f per z slab of the die (full 3-D only).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_vec"
    )]
    pub fines_fraction_depth: Option<Vec<f64>>,
    /// Fines mass fraction of the die contents.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub fines_fraction_die: Option<f64>,
    /// x_i/x_f per die layer, top to bottom.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_vec"
    )]
    pub fines_fraction_layers: Option<Vec<f64>>,
    /// x_f: fines mass fraction of the initial bed.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub fines_mass_fraction_bed: Option<f64>,
    /// The fines species of a size mixture.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fines_species: Option<String>,
    /// Gas cell edge (m).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub gas_cell_size_m: Option<f64>,
    /// Gas cells, halo excluded (0 in vacuum).
    pub gas_cells: usize,
    /// DEM steps per gas step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas_coupling_interval: Option<u64>,
    /// Gas time step (s).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub gas_dt_s: Option<f64>,
    /// Most pressure-solver iterations of one gas step.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas_solver_iterations_max: Option<u32>,
    /// Mean pressure-solver iterations per gas step.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub gas_solver_iterations_mean: Option<f64>,
    /// Largest final residual of the pressure solver.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub gas_solver_max_residual: Option<f64>,
    /// Gas steps whose pressure solve did not converge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas_solver_unconverged: Option<u64>,
    /// Gas steps taken.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas_steps: Option<u64>,
    /// ρ_a of the dimensionless groups (kg/m³): the case's gas, or air in a
    /// vacuum run.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub indices_gas_density_kg_m3: Option<f64>,
    /// η of the dimensionless groups (Pa·s).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub indices_gas_viscosity_pa_s: Option<f64>,
    /// c_m: light concentration of the initial bed (Eq. 5.2).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub initial_light_concentration: Option<f64>,
    /// Kinetic energy at the end (J).
    #[serde(deserialize_with = "nan::num")]
    pub kinetic_energy_j: f64,
    /// The light species of a density mixture.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub light_species: Option<String>,
    /// x_f^L, the limiting fines fraction.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub limiting_fines_fraction: Option<f64>,
    /// Die volume × settled bulk density (kg).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub m_full_kg: Option<f64>,
    /// M* (Eq. 3.8, k = 1.5).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub m_star: Option<f64>,
    /// Mean particle diameter of the settled bed (m).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub mean_diameter_m: Option<f64>,
    /// M̄ = m_total/T̄ (kg/s, Eq. 3.1).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub mean_mass_flow_kg_s: Option<f64>,
    /// Mean particle speed at the end (m/s).
    #[serde(deserialize_with = "nan::num")]
    pub mean_speed_m_s: f64,
    /// Neighbour-list rebuilds of the filling stage.
    pub neighbour_rebuilds: u64,
    /// Number fraction of light particles in the die.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub nflp: Option<f64>,
    /// Particle-steps per second of wall time (machine-dependent).
    #[serde(deserialize_with = "nan::num")]
    pub particle_steps_per_s: f64,
    pub particles: usize,
    /// The Rayleigh time step (s).
    #[serde(deserialize_with = "nan::num")]
    pub rayleigh_dt_s: f64,
    /// `air-sensitive` or `air-inert`: that of the most air-sensitive
    /// species present.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regime: Option<String>,
    /// The settling step cap was hit before the bed came to rest.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle_capped: Option<bool>,
    /// Mean speed at the end of settling (m/s).
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub settle_mean_speed_m_s: Option<f64>,
    /// The settled bed came from the shared directory (machine-dependent:
    /// which run settles a shared bed depends on scheduling).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle_reused: Option<bool>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle_steps: Option<u64>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub settle_time_s: Option<f64>,
    /// Light concentration per column of the bed in the shoe at t = 0.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_vec"
    )]
    pub shoe_concentration_columns: Option<Vec<f64>>,
    /// Light concentration per layer of the bed in the shoe, top to bottom.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt_vec"
    )]
    pub shoe_concentration_layers: Option<Vec<f64>>,
    /// D_c over the shoe's columns at t = 0; NaN where undefined.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub shoe_dc_horizontal: Option<f64>,
    /// D_c over the shoe's layers at t = 0; NaN where undefined.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub shoe_dc_vertical: Option<f64>,
    /// |v_s| (m/s) of a moving shoe.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub shoe_speed_m_s: Option<f64>,
    /// SHA-256 of all positions, velocities and spins.
    pub state_digest: String,
    /// Steps of the filling stage.
    pub steps: u64,
    pub stop_reason: String,
    /// ε of the settled bed's central window.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        deserialize_with = "nan::opt"
    )]
    pub void_fraction_bed: Option<f64>,
    /// Wall time of all sessions of the run (s; machine-dependent).
    #[serde(deserialize_with = "nan::num")]
    pub wall_time_s: f64,
}

/// Summary keys that depend on the machine or on scheduling, not on the
/// physics: a sweep writes them to timings.csv only.
pub const MACHINE_KEYS: [&str; 3] = ["wall_time_s", "particle_steps_per_s", "settle_reused"];

impl Summary {
    /// The text of summary.json (pretty-printed, keys in sorted order).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary serialises")
    }

    /// The summary as a JSON object, for lookups by a key the user names
    /// (`air_sensitivity_index.mcc`) and for showing every key.
    pub fn to_value(&self) -> serde_json::Map<String, Value> {
        match serde_json::to_value(self).expect("a summary serialises") {
            Value::Object(o) => o,
            _ => unreachable!("a struct serialises as an object"),
        }
    }

    /// [`Summary::to_value`] without the [`MACHINE_KEYS`]: what is bitwise
    /// the same however the run was scheduled.
    pub fn physics_value(&self) -> serde_json::Map<String, Value> {
        let mut o = self.to_value();
        for k in MACHINE_KEYS {
            o.remove(k);
        }
        o
    }
}

/// `x` when it is a finite number: what a key that summary.json writes as
/// a number holds (NaN and ±∞ are written as `null`).
pub fn defined(x: Option<f64>) -> Option<f64> {
    x.filter(|v| v.is_finite())
}

/// The first species' finite value of a per-species quantity (species in
/// name order).
pub fn first_defined(m: Option<&PerSpecies<f64>>) -> Option<f64> {
    m?.values().copied().find(|v| v.is_finite())
}

/// Reading numbers written as `null` (undefined) back as NaN.
mod nan {
    use super::PerSpecies;
    use serde::{Deserialize, Deserializer};

    fn or_nan(x: Option<f64>) -> f64 {
        x.unwrap_or(f64::NAN)
    }

    pub fn num<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Option::<f64>::deserialize(d).map(or_nan)
    }

    /// A present key: `null` is Some(NaN), not None (a key that is absent
    /// is None through `#[serde(default)]`).
    pub fn opt<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        num(d).map(Some)
    }

    pub fn opt_vec<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<f64>>, D::Error> {
        Vec::<Option<f64>>::deserialize(d).map(|v| Some(v.into_iter().map(or_nan).collect()))
    }

    pub fn opt_map<'de, D: Deserializer<'de>>(d: D) -> Result<Option<PerSpecies<f64>>, D::Error> {
        PerSpecies::<Option<f64>>::deserialize(d)
            .map(|m| Some(m.into_iter().map(|(k, v)| (k, or_nan(v))).collect()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A summary with every key present (as no single run has: a density
    /// and a size mixture in air, in full 3-D).
    fn every_key() -> Summary {
        let sp =
            |a: f64| PerSpecies::from([("heavy".to_string(), a), ("light".to_string(), 2.0 * a)]);
        let v = Some(vec![0.25, 0.5, 1.0]);
        Summary {
            air_sensitivity_index: Some(sp(-0.007)),
            air_sensitivity_xi: Some(sp(1.07e7)),
            archimedes: Some(sp(4274.8)),
            bed_thickness_m: Some(0.0034),
            beverloo_group: Some(sp(20.4)),
            beverloo_scale_kg_s: Some(3.8e-4),
            bulk_density_kg_m3: Some(1726.5),
            coarse_to_fine_diameter_ratio: Some(2.0),
            concentration_columns: v.clone(),
            concentration_depth: v.clone(),
            concentration_layers: v.clone(),
            dc_horizontal: Some(0.04),
            dc_vertical: Some(0.13),
            density_ratio_phi: Some(sp(2504.0)),
            die_bed_top_m: Some(0.006),
            die_layers: Some(3),
            die_mass_by_species_kg: Some(sp(4e-6)),
            die_mass_kg: Some(8.6e-6),
            die_particles: Some(139),
            die_particles_by_species: Some(PerSpecies::from([
                ("heavy".to_string(), 70),
                ("light".to_string(), 69),
            ])),
            dp_star: Some(sp(0.085)),
            dt_s: 2.7e-7,
            end_time_s: 0.17,
            eta_star: Some(1.3e-5),
            fill_complete: Some(true),
            fill_ratio: Some(0.91),
            fill_time_s: Some(0.097),
            fines_fraction_columns: v.clone(),
            fines_fraction_depth: v.clone(),
            fines_fraction_die: Some(0.1),
            fines_fraction_layers: v.clone(),
            fines_mass_fraction_bed: Some(0.1),
            fines_species: Some("light".into()),
            gas_cell_size_m: Some(0.001),
            gas_cells: 720,
            gas_coupling_interval: Some(923),
            gas_dt_s: Some(9.2e-5),
            gas_solver_iterations_max: Some(46),
            gas_solver_iterations_mean: Some(43.6),
            gas_solver_max_residual: Some(8.6e-8),
            gas_solver_unconverged: Some(0),
            gas_steps: Some(1304),
            indices_gas_density_kg_m3: Some(1.198),
            indices_gas_viscosity_pa_s: Some(1.8e-5),
            initial_light_concentration: Some(0.5),
            kinetic_energy_j: 7.5e-8,
            light_species: Some("light".into()),
            limiting_fines_fraction: Some(0.67),
            m_full_kg: Some(9.4e-6),
            m_star: Some(0.233),
            mean_diameter_m: Some(3.4e-4),
            mean_mass_flow_kg_s: Some(8.8e-5),
            mean_speed_m_s: 0.064,
            neighbour_rebuilds: 2457,
            nflp: Some(0.49),
            particle_steps_per_s: 1.16e7,
            particles: 352,
            rayleigh_dt_s: 5.5e-7,
            regime: Some("air-inert".into()),
            settle_capped: Some(false),
            settle_mean_speed_m_s: Some(8.6e-7),
            settle_reused: Some(false),
            settle_steps: Some(318420),
            settle_time_s: Some(0.087),
            shoe_concentration_columns: v.clone(),
            shoe_concentration_layers: v,
            shoe_dc_horizontal: Some(0.14),
            shoe_dc_vertical: Some(0.15),
            shoe_speed_m_s: Some(0.1),
            state_digest: "b9b0".into(),
            steps: 625860,
            stop_reason: "die filling complete (stop rule)".into(),
            void_fraction_bed: Some(0.42),
            wall_time_s: 28.6,
        }
    }

    /// The fields are declared in key order: the struct writes the same
    /// bytes as the sorted map summary.json was written from before.
    #[test]
    fn writes_keys_in_sorted_order() {
        let s = every_key();
        let via_map = serde_json::to_string_pretty(&Value::Object(s.to_value())).unwrap();
        assert_eq!(s.to_json(), via_map);
        let o = s.to_value();
        let keys: Vec<&String> = o.keys().collect();
        assert_eq!(keys.len(), 74);
        for k in MACHINE_KEYS {
            assert!(o.contains_key(k), "{k}");
            assert!(!s.physics_value().contains_key(k), "{k}");
        }
    }

    #[test]
    fn round_trips_counts_as_integers_and_undefined_as_null() {
        let mut s = every_key();
        assert_eq!(serde_json::from_str::<Summary>(&s.to_json()).unwrap(), s);
        s.dc_horizontal = Some(f64::NAN);
        s.fines_fraction_columns = Some(vec![1.0, f64::NAN]);
        s.kinetic_energy_j = f64::INFINITY;
        s.beverloo_group = Some(PerSpecies::from([("a".to_string(), f64::NAN)]));
        s.fill_ratio = None;
        let text = s.to_json();
        for needle in [
            "\"particles\": 352,",
            "\"die_layers\": 3,",
            "\"gas_cell_size_m\": 0.001,",
            "\"dc_horizontal\": null,",
            "\"kinetic_energy_j\": null,",
            "\"a\": null",
        ] {
            assert!(text.contains(needle), "{needle} not in {text}");
        }
        assert!(!text.contains("fill_ratio"));
        let back: Summary = serde_json::from_str(&text).unwrap();
        assert!(back.dc_horizontal.unwrap().is_nan());
        assert!(back.kinetic_energy_j.is_nan());
        assert_eq!(back.fill_ratio, None);
        assert_eq!(defined(back.dc_horizontal), None);
        assert_eq!(first_defined(back.beverloo_group.as_ref()), None);
        assert_eq!(first_defined(s.air_sensitivity_xi.as_ref()), Some(1.07e7));
        assert_eq!(back.to_json(), text);
    }

    /// A document that lacks a key every run writes is not a summary.
    #[test]
    fn a_partial_document_is_refused() {
        let e = serde_json::from_str::<Summary>("{\"m_star\": 0.5}").unwrap_err();
        assert!(e.to_string().contains("missing field"), "{e}");
    }
}
