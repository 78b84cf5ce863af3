//! The analysis of one run, for the run loop: [`summarise`] turns the
//! record of a fill into the analysis keys of a [`Summary`] (summary.json)
//! and CSV files.
//!
//! Independent of the `Dim` generic: the run loop converts its particles
//! into [`ParticleView`]s ([`views_from`], reusing one buffer). It calls
//!
//! 1. [`InitialBed::measure`] once at t = 0 (the settled bed, before the
//!    filling walls move), and keeps the result (serialisable, small) with
//!    its checkpointed state;
//! 2. [`ConcentrationSampler::sample`] at every die-mass sample, when the
//!    powder is a density mixture ([`ConcentrationSampler::new`] is None
//!    otherwise); also checkpointed;
//! 3. [`summarise`] at the end.
//!
//! What is reported, and where it is defined:
//! - die contents, T̄, M̄, M*, m_full, δ: `fill.rs` (Eq. 3.1, 3.8, 3.26);
//! - ρ_b, ε of the settled bed: `bed.rs` (central window, 2-D monolayer);
//! - η*, d_p*, Ar, Φ_p, ξ, (η*)^(−2/5)(d_p*)^(3/5), m/φ:
//!   `dimensionless.rs`; ζ and the regime: `air_sensitivity.rs` (Eq. 4.3).
//!   Per-species quantities are objects keyed by species name, for the
//!   species present in the initial bed; `regime` is that of the most
//!   air-sensitive species present (largest ζ), since a bed that holds an
//!   air-sensitive species responds to air;
//! - density mixtures (two species of different solid density): NFLP, c_i,
//!   D_c (Eq. 5.1–5.2): `segregation.rs`, partitions: `partition.rs`;
//! - size mixtures (two species of different mean diameter): x^s, x^d,
//!   x_i/x_f, x_f^L: `fines.rs`.

use super::air_sensitivity::{air_density, index, regime};
use super::bed::BedMeasures;
use super::dimensionless::{
    AIR_VISCOSITY, archimedes, beverloo_group, density_ratio, dp_star, eta_star, m_over_phi,
};
use super::fill::{self, FillMeasures};
use super::fines::{
    cell_fines_fractions, default_stride, fines_fraction, fines_series, fines_species,
    limiting_fines_fraction,
};
pub use super::partition::ParticleView;
use super::partition::{DieBed, DiePartitionRule, Partition, extent_box};
use super::segregation::{
    CellVolumes, concentration_deviation, light_species, mean_concentration, nflp,
};
use crate::case::Aabb;
use crate::dem::dim::{Dim, Vector};
use crate::dem::particles::Particles;
use crate::output::csv::num;
use crate::output::summary::{PerSpecies, Summary};
use serde::{Deserialize, Serialize};
use std::fmt::Write;

/// Fill `out` with views of the owned particles of `p` (z = 0 in 2-D).
pub fn views_from<D: Dim>(p: &Particles<D>, out: &mut Vec<ParticleView>) {
    out.clear();
    for i in 0..p.owned {
        let mut pos = [0.0; 3];
        for (k, x) in pos.iter_mut().enumerate().take(D::V::DIM) {
            *x = p.pos[i].get(k);
        }
        out.push(ParticleView {
            pos,
            radius: p.radius[i],
            mass: p.mass[i],
            species: p.species[i],
        });
    }
}

/// Partitions and sample intervals; the defaults are the reference
/// study's (docs/spec/scenarios.md §C, §F).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnalysisConfig {
    /// Columns of the bed in the shoe (8).
    pub shoe_columns: usize,
    /// Layers of the bed in the shoe (4).
    pub shoe_layers: usize,
    /// Die partitions: 4 columns, 4 layers (3 part-filled), 4 z slabs.
    pub die: DiePartitionRule,
    /// Sample intervals of x^s over the deposition period (up to T̄); each
    /// is a whole number of die-mass samples (20).
    pub fines_intervals: usize,
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        AnalysisConfig {
            shoe_columns: 8,
            shoe_layers: 4,
            die: DiePartitionRule::default(),
            fines_intervals: 20,
        }
    }
}

/// Totals of one species in the initial bed.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SpeciesStats {
    pub count: usize,
    pub mass: f64,
    pub volume: f64,
    pub diameter_sum: f64,
}

impl SpeciesStats {
    /// Solid density (mass over sphere volume); NaN when absent.
    pub fn density(&self) -> f64 {
        if self.count > 0 {
            self.mass / self.volume
        } else {
            f64::NAN
        }
    }

    /// Number-mean diameter; NaN when absent.
    pub fn mean_diameter(&self) -> f64 {
        if self.count > 0 {
            self.diameter_sum / self.count as f64
        } else {
            f64::NAN
        }
    }
}

/// Light concentration of the bed in the shoe at t = 0 (the whole initial
/// bed, over its bounding box of particle extents).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShoeSegregation {
    pub columns: Vec<f64>,
    /// Top to bottom.
    pub layers: Vec<f64>,
    pub dc_horizontal: Option<f64>,
    pub dc_vertical: Option<f64>,
}

/// What the analysis needs of the initial (settled) bed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InitialBed {
    pub species: Vec<SpeciesStats>,
    /// Light species of a density mixture.
    pub light: Option<u32>,
    /// Fines species of a size mixture.
    pub fines: Option<u32>,
    /// c_m of Eq. 5.2.
    pub light_concentration: Option<f64>,
    /// x_f: fines mass fraction of the bed.
    pub fines_fraction: Option<f64>,
    pub shoe: Option<ShoeSegregation>,
}

impl InitialBed {
    /// Measure the bed at t = 0; `n_species` is the case's species count.
    pub fn measure(views: &[ParticleView], n_species: usize, cfg: &AnalysisConfig) -> Self {
        let mut species = vec![SpeciesStats::default(); n_species];
        for v in views {
            let s = v.species as usize;
            if s >= species.len() {
                species.resize(s + 1, SpeciesStats::default());
            }
            let st = &mut species[s];
            st.count += 1;
            st.mass += v.mass;
            st.volume += v.volume();
            st.diameter_sum += 2.0 * v.radius;
        }
        let densities: Vec<f64> = species.iter().map(SpeciesStats::density).collect();
        let diameters: Vec<f64> = species.iter().map(SpeciesStats::mean_diameter).collect();
        let light = light_species(&densities);
        let fines = fines_species(&diameters);
        let light_concentration = light.and_then(|l| mean_concentration(views, l));
        let shoe = match (light, light_concentration, extent_box(views)) {
            (Some(l), Some(c_m), Some((lo, hi))) => {
                let mut c = CellVolumes::default();
                c.measure(&Partition::columns(lo, hi, cfg.shoe_columns), views, l);
                let columns = c.concentrations();
                let dc_horizontal = concentration_deviation(&c, c_m);
                c.measure(&Partition::layers(lo, hi, cfg.shoe_layers), views, l);
                Some(ShoeSegregation {
                    columns,
                    layers: c.concentrations(),
                    dc_horizontal,
                    dc_vertical: concentration_deviation(&c, c_m),
                })
            }
            _ => None,
        };
        InitialBed {
            species,
            light,
            fines,
            light_concentration,
            fines_fraction: fines.and_then(|f| fines_fraction(views, f)),
            shoe,
        }
    }
}

/// c_i per die cell against the fraction of solid volume discharged into
/// the die, V/V_total, during filling (docs/spec/scenarios.md §C). The cells are
/// those of the full die (4 columns over the die depth; 4 layers of a
/// quarter of the die depth each, top to bottom), fixed while the bed
/// grows, so early rows have empty (NaN) top layers. V is the solid volume
/// in the die box (shares as in `partition.rs`); V_total its value at the
/// last sample, so V/V_total runs up to 1. Allocation-free per call apart
/// from the amortised growth of the row buffer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConcentrationSampler {
    light: u32,
    columns: Partition,
    layers: Partition,
    scratch: CellVolumes,
    /// Flat rows: time, V, c_die, c per column, c per layer.
    rows: Vec<f64>,
}

impl ConcentrationSampler {
    /// None unless the initial bed is a density mixture.
    pub fn new(die: &Aabb, initial: &InitialBed, cfg: &AnalysisConfig) -> Option<Self> {
        let light = initial.light?;
        let lo = die.min.to_array();
        let hi = die.max.to_array();
        Some(ConcentrationSampler {
            light,
            columns: Partition::columns(lo, hi, cfg.die.columns),
            layers: Partition::layers(lo, hi, cfg.die.layers),
            scratch: CellVolumes::default(),
            rows: vec![],
        })
    }

    fn width(&self) -> usize {
        3 + self.columns.cells + self.layers.cells
    }

    /// Record the die at `time`.
    pub fn sample(&mut self, time: f64, views: &[ParticleView]) {
        self.scratch.measure(&self.columns, views, self.light);
        self.rows.push(time);
        self.rows.push(self.scratch.total());
        self.rows.push(self.scratch.overall());
        for i in 0..self.columns.cells {
            self.rows.push(self.scratch.concentration(i));
        }
        self.scratch.measure(&self.layers, views, self.light);
        for i in 0..self.layers.cells {
            self.rows.push(self.scratch.concentration(i));
        }
    }

    /// Number of samples recorded.
    pub fn len(&self) -> usize {
        self.rows.len() / self.width()
    }

    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// concentration_die.csv: time_s, volume_m3 (V), v_over_v_total,
    /// c_die (light fraction of the solid in the die), c_column_1.. (left
    /// to right), c_layer_1.. (layer 1 = top = I).
    pub fn csv(&self) -> String {
        let mut s = String::from("time_s,volume_m3,v_over_v_total,c_die");
        for i in 1..=self.columns.cells {
            let _ = write!(s, ",c_column_{i}");
        }
        for i in 1..=self.layers.cells {
            let _ = write!(s, ",c_layer_{i}");
        }
        s.push('\n');
        let w = self.width();
        let v_total = self.rows.chunks(w).last().map_or(0.0, |r| r[1]);
        for r in self.rows.chunks(w) {
            let frac = if v_total > 0.0 {
                r[1] / v_total
            } else {
                f64::NAN
            };
            let _ = write!(s, "{},{},{}", num(r[0]), num(r[1]), num(frac));
            for x in &r[2..] {
                let _ = write!(s, ",{}", num(*x));
            }
            s.push('\n');
        }
        s
    }
}

/// Everything [`summarise`] needs of one run.
pub struct FillRecord<'a> {
    /// Species names (the case's), indexed by `ParticleView::species`.
    pub species: &'a [String],
    /// The die box (x, y; z ignored in 2-D).
    pub die: Aabb,
    pub dimension_2d: bool,
    /// True for a thin slice (periodic in z): no z partition, which is for
    /// full 3-D only.
    pub periodic_z: bool,
    /// |g| (m/s²).
    pub gravity: f64,
    /// (ρ_a, η) of the case's gas; None in vacuum, where the groups are
    /// given for air at 101325 Pa and 293 K.
    pub gas: Option<(f64, f64)>,
    /// The settled bed's measures (`bed::measure`): ρ_b, ε, l, d_p.
    pub bed: Option<&'a BedMeasures>,
    pub initial: &'a InitialBed,
    pub final_state: &'a [ParticleView],
    /// (time, die mass per species) at each sample.
    pub samples: &'a [(f64, Vec<f64>)],
    /// Shoe velocity (x component, m/s) of a moving-shoe run.
    pub shoe_velocity: Option<f64>,
    pub concentration: Option<&'a ConcentrationSampler>,
    pub config: &'a AnalysisConfig,
}

/// Fill the analysis keys of `s` and return the CSV files (name, text)
/// of one run.
pub fn summarise(r: &FillRecord, s: &mut Summary) -> Vec<(String, String)> {
    let mut files = vec![];
    let present = r.present();
    let mass_by = die_contents(r, s);
    let die_mass: f64 = mass_by.iter().sum();
    let f = fill_measures(r, s, die_mass, &mut files);
    dimensionless_groups(r, s, &present);
    let die_bed = partitioned_die_bed(r, s, f.fill_ratio);
    if let (Some(l), Some(c_m)) = (r.initial.light, r.initial.light_concentration) {
        density_mixture(r, s, l, c_m, die_bed.as_ref(), &mut files);
    }
    if let (Some(fi), Some(x_f)) = (r.initial.fines, r.initial.fines_fraction) {
        let die = DieTotals {
            mass_by: &mass_by,
            mass: die_mass,
            fill_time: f.fill_time,
        };
        size_mixture(
            r,
            s,
            (fi, x_f),
            &present,
            &die,
            die_bed.as_ref(),
            &mut files,
        );
    }
    files
}

impl FillRecord<'_> {
    /// The name of species `i` (the case's).
    fn name(&self, i: usize) -> String {
        self.species
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("species_{i}"))
    }

    /// The species present in the initial bed.
    fn present(&self) -> Vec<usize> {
        (0..self.initial.species.len())
            .filter(|&i| self.initial.species[i].count > 0)
            .collect()
    }

    /// `f` of every species present in the initial bed, by name.
    fn per_species(
        &self,
        present: &[usize],
        f: &dyn Fn(&SpeciesStats) -> f64,
    ) -> Option<PerSpecies<f64>> {
        Some(
            present
                .iter()
                .map(|&i| (self.name(i), f(&self.initial.species[i])))
                .collect(),
        )
    }
}

/// The die contents at the end: mass and count, in all and per species;
/// returns the mass per species.
fn die_contents(r: &FillRecord, s: &mut Summary) -> Vec<f64> {
    let n_sp = r.species.len().max(r.initial.species.len());
    let mut mass_by = vec![0.0; n_sp];
    let mut count_by = vec![0usize; n_sp];
    for v in r
        .final_state
        .iter()
        .filter(|v| v.in_box(&r.die, r.dimension_2d))
    {
        let k = v.species as usize;
        if k >= mass_by.len() {
            mass_by.resize(k + 1, 0.0);
            count_by.resize(k + 1, 0);
        }
        mass_by[k] += v.mass;
        count_by[k] += 1;
    }
    s.die_mass_kg = Some(mass_by.iter().sum());
    s.die_particles = Some(count_by.iter().sum::<usize>());
    s.die_mass_by_species_kg = Some(
        (0..mass_by.len())
            .map(|i| (r.name(i), mass_by[i]))
            .collect(),
    );
    s.die_particles_by_species = Some(
        (0..count_by.len())
            .map(|i| (r.name(i), count_by[i]))
            .collect(),
    );
    mass_by
}

/// T̄, M̄, φ, M*, m_full, δ and the settled bed's measures; m/φ over time
/// into `files`.
fn fill_measures(
    r: &FillRecord,
    s: &mut Summary,
    die_mass: f64,
    files: &mut Vec<(String, String)>,
) -> FillMeasures {
    let totals: Vec<(f64, f64)> = r
        .samples
        .iter()
        .map(|(t, m)| (*t, m.iter().sum()))
        .collect();
    let f = fill::measure(&totals, die_mass, &r.die, r.bed, r.gravity);
    s.fill_time_s = f.fill_time;
    s.mean_mass_flow_kg_s = f.mean_flow;
    s.m_full_kg = f.m_full;
    s.fill_ratio = f.fill_ratio;
    s.beverloo_scale_kg_s = f.phi;
    s.m_star = f.m_star;
    s.shoe_speed_m_s = r.shoe_velocity.map(f64::abs);
    if f.fill_time.is_some() {
        s.fill_complete = Some(f.complete);
    }
    if let Some(b) = r.bed {
        s.bulk_density_kg_m3 = Some(b.bulk_density);
        s.void_fraction_bed = Some(b.void_fraction);
        s.bed_thickness_m = Some(b.thickness);
        s.mean_diameter_m = Some(b.mean_diameter);
    }
    if let Some(phi) = f.phi {
        let mut c = String::from("time_s,m_over_phi\n");
        for (t, x) in m_over_phi(&totals, phi) {
            let _ = writeln!(c, "{},{}", num(t), num(x));
        }
        files.push(("m_over_phi.csv".to_string(), c));
    }
    f
}

/// The dimensionless groups per species (for air in a vacuum run), ζ and
/// the regime.
fn dimensionless_groups(r: &FillRecord, s: &mut Summary, present: &[usize]) {
    let per_species = |f: &dyn Fn(&SpeciesStats) -> f64| r.per_species(present, f);
    let (rho_a, eta) = r.gas.unwrap_or((air_density(), AIR_VISCOSITY));
    let g = r.gravity;
    let b0 = r.die.max.x - r.die.min.x;
    s.indices_gas_density_kg_m3 = Some(rho_a);
    s.indices_gas_viscosity_pa_s = Some(eta);
    s.dp_star = per_species(&|st| dp_star(st.mean_diameter(), b0));
    s.archimedes = per_species(&|st| archimedes(rho_a, st.density(), g, st.mean_diameter(), eta));
    s.density_ratio_phi = per_species(&|st| density_ratio(st.density(), rho_a));
    s.air_sensitivity_xi = per_species(&|st| {
        archimedes(rho_a, st.density(), g, st.mean_diameter(), eta)
            * density_ratio(st.density(), rho_a)
    });
    let zeta = |st: &SpeciesStats| index(st.mean_diameter(), st.density(), rho_a, eta, g);
    s.air_sensitivity_index = per_species(&|st| zeta(st));
    if let Some(z) = present
        .iter()
        .map(|&i| zeta(&r.initial.species[i]))
        .filter(|z| z.is_finite())
        .reduce(f64::max)
    {
        s.regime = Some(regime(z).to_string());
    }
    if let Some(b) = r.bed {
        let e = eta_star(eta, b.bulk_density, g, b0);
        s.eta_star = Some(e);
        s.beverloo_group = per_species(&|st| beverloo_group(e, dp_star(st.mean_diameter(), b0)));
    }
}

/// The bed in the die, partitioned (mixtures only).
fn partitioned_die_bed(r: &FillRecord, s: &mut Summary, fill_ratio: Option<f64>) -> Option<DieBed> {
    let mixture = r.initial.light.is_some() || r.initial.fines.is_some();
    let full_3d = !r.dimension_2d && !r.periodic_z;
    let die_bed = if mixture {
        r.config
            .die
            .die_bed(&r.die, r.final_state, r.dimension_2d, full_3d, fill_ratio)
    } else {
        None
    };
    if let Some(d) = &die_bed {
        s.die_layers = Some(d.layers);
        s.die_bed_top_m = Some(d.top);
    }
    die_bed
}

/// The die's totals that the size-mixture keys need.
struct DieTotals<'a> {
    mass_by: &'a [f64],
    mass: f64,
    fill_time: Option<f64>,
}

/// The keys of a density mixture with light species `l` and initial light
/// concentration `c_m`. An undefined D_c is written as null (NaN).
fn density_mixture(
    r: &FillRecord,
    s: &mut Summary,
    l: u32,
    c_m: f64,
    die_bed: Option<&DieBed>,
    files: &mut Vec<(String, String)>,
) {
    let two_d = r.dimension_2d;
    let undefined = |x: Option<f64>| Some(x.unwrap_or(f64::NAN));
    s.light_species = Some(r.name(l as usize));
    s.initial_light_concentration = Some(c_m);
    if let Some(sh) = &r.initial.shoe {
        s.shoe_concentration_columns = Some(sh.columns.clone());
        s.shoe_concentration_layers = Some(sh.layers.clone());
        s.shoe_dc_horizontal = undefined(sh.dc_horizontal);
        s.shoe_dc_vertical = undefined(sh.dc_vertical);
    }
    s.nflp = nflp(r.final_state, &r.die, two_d, l);
    if let Some(d) = die_bed {
        let mut c = CellVolumes::default();
        c.measure(&d.columns, r.final_state, l);
        s.concentration_columns = Some(c.concentrations());
        s.dc_horizontal = undefined(concentration_deviation(&c, c_m));
        c.measure(&d.layers_partition, r.final_state, l);
        s.concentration_layers = Some(c.concentrations());
        s.dc_vertical = undefined(concentration_deviation(&c, c_m));
        if let Some(p) = &d.depth {
            c.measure(p, r.final_state, l);
            s.concentration_depth = Some(c.concentrations());
        }
    }
    if let Some(cs) = r.concentration.filter(|c| !c.is_empty()) {
        files.push(("concentration_die.csv".to_string(), cs.csv()));
    }
}

/// The keys of a size mixture with fines species `fi` and bed fines
/// fraction `x_f`, and fines.csv.
fn size_mixture(
    r: &FillRecord,
    s: &mut Summary,
    (fi, x_f): (u32, f64),
    present: &[usize],
    die: &DieTotals,
    die_bed: Option<&DieBed>,
    files: &mut Vec<(String, String)>,
) {
    let fine = &r.initial.species[fi as usize];
    let coarse = present
        .iter()
        .find(|&&i| i != fi as usize)
        .map(|&i| &r.initial.species[i]);
    s.fines_species = Some(r.name(fi as usize));
    s.fines_mass_fraction_bed = Some(x_f);
    if let Some(c) = coarse {
        s.coarse_to_fine_diameter_ratio = Some(c.mean_diameter() / fine.mean_diameter());
        s.limiting_fines_fraction = Some(limiting_fines_fraction(
            c.mean_diameter(),
            fine.mean_diameter(),
        ));
    }
    if die.mass > 0.0 {
        let fm = die.mass_by.get(fi as usize).copied().unwrap_or(0.0);
        s.fines_fraction_die = Some(fm / die.mass);
    }
    if let Some(d) = die_bed {
        let cells = |p: &Partition| Some(cell_fines_fractions(p, r.final_state, fi, x_f));
        s.fines_fraction_columns = cells(&d.columns);
        s.fines_fraction_layers = cells(&d.layers_partition);
        if let Some(p) = &d.depth {
            s.fines_fraction_depth = cells(p);
        }
    }
    let fill_samples = die
        .fill_time
        .and_then(|t| r.samples.iter().position(|x| x.0 == t))
        .unwrap_or(r.samples.len().saturating_sub(1));
    let stride = default_stride(fill_samples, r.config.fines_intervals);
    let rows = fines_series(r.samples, fi, stride);
    if !rows.is_empty() {
        let mut c = String::from("m_over_m_total,x_sample,x_die,time_s\n");
        for w in rows {
            let _ = writeln!(
                c,
                "{},{},{},{}",
                num(w.m_over_m_total),
                num(w.x_sample),
                num(w.x_die),
                num(w.time)
            );
        }
        files.push(("fines.csv".to_string(), c));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::air_sensitivity::air_density;
    use glam::DVec3;
    use std::f64::consts::PI;

    fn p(x: f64, y: f64, r: f64, rho: f64, species: u32) -> ParticleView {
        ParticleView {
            pos: [x, y, 0.0],
            radius: r,
            mass: rho * 4.0 / 3.0 * PI * r.powi(3),
            species,
        }
    }

    /// Die x 0–4 mm, y 0–4 mm (b0 = 4 mm); particles of d = 1 mm on a
    /// square lattice.
    fn die() -> Aabb {
        Aabb {
            min: DVec3::new(0.0, 0.0, -1.0),
            max: DVec3::new(4e-3, 4e-3, 1.0),
        }
    }

    const R: f64 = 0.5e-3;

    /// Lattice points (i, j) → particle at ((i + ½) mm, (j + ½) mm + y0).
    fn at(i: usize, j: usize, y0: f64, rho: f64, s: u32) -> ParticleView {
        p(
            (i as f64 + 0.5) * 1e-3,
            (j as f64 + 0.5) * 1e-3 + y0,
            R,
            rho,
            s,
        )
    }

    /// Bi-column density mixture (species 0 light, ρ = 400; species 1
    /// heavy, ρ = 7800). Initial bed: 8 × 4 lattice in the "shoe" above
    /// the die (y ≥ 5 mm), light in columns 0–3. Final state: the die
    /// filled 4 × 4 with light in columns 0–1, heavy in 2–3, and the rest
    /// above the opening. Known answers: c_m = ½; shoe c = 1,1,1,1,0,0,0,0
    /// (D_c,h = 1) and ½ per layer (D_c,v = 0); die c = 1,1,0,0 (D_c,h = 1),
    /// ½ per layer (D_c,v = 0), NFLP = ½; T̄ = 2 s (the die full from the
    /// sample at 2 s), complete; δ = 1 with ρ_b set to the die's mass over
    /// its volume (b0² × l, l = d).
    #[test]
    fn density_mixture_summary() {
        let names = vec!["light".to_string(), "heavy".to_string()];
        let (rl, rh) = (400.0, 7800.0);
        let mut initial = vec![];
        for j in 0..4 {
            for i in 0..8 {
                let (rho, s) = if i < 4 { (rl, 0) } else { (rh, 1) };
                initial.push(at(i, j, 5e-3, rho, s));
            }
        }
        let cfg = AnalysisConfig::default();
        let ib = InitialBed::measure(&initial, 2, &cfg);
        assert_eq!((ib.light, ib.fines), (Some(0), None));
        assert!((ib.light_concentration.unwrap() - 0.5).abs() < 1e-12);
        let mut fin = vec![];
        for j in 0..4 {
            for i in 0..4 {
                let (rho, s) = if i < 2 { (rl, 0) } else { (rh, 1) };
                fin.push(at(i, j, 0.0, rho, s));
            }
        }
        for i in 0..8 {
            let (rho, s) = if i % 2 == 0 { (rl, 0) } else { (rh, 1) };
            fin.push(at(i, 0, 6e-3, rho, s));
        }
        let die_mass_l: f64 = fin[..16]
            .iter()
            .filter(|v| v.species == 0)
            .map(|v| v.mass)
            .sum();
        let die_mass_h: f64 = fin[..16]
            .iter()
            .filter(|v| v.species == 1)
            .map(|v| v.mass)
            .sum();
        let m = die_mass_l + die_mass_h;
        let samples: Vec<(f64, Vec<f64>)> = vec![
            (0.0, vec![0.0, 0.0]),
            (1.0, vec![die_mass_l / 2.0, die_mass_h / 2.0]),
            (2.0, vec![die_mass_l, die_mass_h]),
            (3.0, vec![die_mass_l, die_mass_h]),
            (4.0, vec![die_mass_l, die_mass_h]),
        ];
        // Sampler fed the bottom half, then the full die.
        let mut cs = ConcentrationSampler::new(&die(), &ib, &cfg).unwrap();
        let half: Vec<ParticleView> = fin[..8].to_vec();
        cs.sample(1.0, &half);
        cs.sample(2.0, &fin);
        assert_eq!(cs.len(), 2);
        let bed = BedMeasures {
            void_fraction: 0.5,
            bulk_density: m / (4e-3 * 4e-3 * 1e-3),
            mean_diameter: 1e-3,
            thickness: 1e-3,
            particles_in_window: 10,
        };
        let rec = FillRecord {
            species: &names,
            die: die(),
            dimension_2d: true,
            periodic_z: false,
            gravity: 9.81,
            gas: None,
            bed: Some(&bed),
            initial: &ib,
            final_state: &fin,
            samples: &samples,
            shoe_velocity: Some(-0.07),
            concentration: Some(&cs),
            config: &cfg,
        };
        let mut s = Summary::default();
        let files = summarise(&rec, &mut s);
        let f = |k: &str, x: Option<f64>| x.unwrap_or_else(|| panic!("{k} missing"));
        let close = |a: &Option<Vec<f64>>, b: &[f64]| {
            let a = a.as_ref().unwrap();
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12)
        };
        assert!((f("die_mass_kg", s.die_mass_kg) - m).abs() < 1e-15 * m);
        assert_eq!(s.die_particles, Some(16));
        assert_eq!(s.die_particles_by_species.as_ref().unwrap()["light"], 8);
        assert_eq!(s.fill_time_s, Some(2.0));
        assert_eq!(s.fill_complete, Some(true));
        assert!((f("mean_mass_flow_kg_s", s.mean_mass_flow_kg_s) - m / 2.0).abs() < 1e-12 * m);
        assert!((f("fill_ratio", s.fill_ratio) - 1.0).abs() < 1e-12);
        assert!(s.m_star.is_some() && s.eta_star.is_some());
        assert_eq!(s.shoe_speed_m_s, Some(0.07));
        assert_eq!(s.nflp, Some(0.5));
        assert!(close(&s.concentration_columns, &[1.0, 1.0, 0.0, 0.0]));
        assert!(close(&s.concentration_layers, &[0.5; 4]));
        assert!((f("dc_horizontal", s.dc_horizontal) - 1.0).abs() < 1e-12);
        assert!(f("dc_vertical", s.dc_vertical).abs() < 1e-12);
        assert_eq!(s.die_layers, Some(4));
        assert!(close(
            &s.shoe_concentration_columns,
            &[1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0]
        ));
        assert!((f("shoe_dc_horizontal", s.shoe_dc_horizontal) - 1.0).abs() < 1e-12);
        assert!(f("shoe_dc_vertical", s.shoe_dc_vertical).abs() < 1e-12);
        // ζ for air in a vacuum run, by species, and the regime of the
        // more sensitive (light) one.
        let z = index(1e-3, 400.0, air_density(), AIR_VISCOSITY, 9.81);
        assert!((s.air_sensitivity_index.as_ref().unwrap()["light"] - z).abs() < 1e-9);
        assert_eq!(s.regime.as_deref(), Some(regime(z)));
        assert_eq!(s.indices_gas_viscosity_pa_s, Some(AIR_VISCOSITY));
        assert!(s.fines_species.is_none());
        let names: Vec<&str> = files.iter().map(|x| x.0.as_str()).collect();
        assert_eq!(names, vec!["m_over_phi.csv", "concentration_die.csv"]);
        // concentration_die.csv: V/V_total = ½ then 1; columns 1,1,0,0 in
        // both; the top two layers empty at half fill.
        let csv = &files[1].1;
        let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
        assert_eq!(
            rows[0][..4],
            ["time_s", "volume_m3", "v_over_v_total", "c_die"]
        );
        assert_eq!(rows[0].len(), 12);
        let v = |r: usize, c: usize| rows[r][c].parse::<f64>().unwrap();
        assert!((v(1, 2) - 0.5).abs() < 1e-12 && v(2, 2) == 1.0);
        assert!((v(1, 3) - 0.5).abs() < 1e-12);
        assert!((v(1, 4) - 1.0).abs() < 1e-12 && v(1, 6).abs() < 1e-12);
        assert!(v(1, 8).is_nan() && (v(1, 11) - 0.5).abs() < 1e-12);
        // m_over_phi.csv: one row per sample, last = m/φ.
        let mp: Vec<&str> = files[0].1.lines().collect();
        assert_eq!(mp.len(), 6);
        let last: f64 = mp[5].split(',').nth(1).unwrap().parse().unwrap();
        assert!((last - m / f("beverloo_scale_kg_s", s.beverloo_scale_kg_s)).abs() < 1e-12 * last);
    }

    /// Size mixture (species 0 coarse d = ½ mm, species 1 fines d = ¼ mm,
    /// both ρ = 1500), half-filled die: 8 × 4 coarse on a ½ mm lattice in
    /// the bottom 2 mm, and one fine particle at the centre of each of the
    /// four 1 mm die columns, low down (m_f = m_c/8, so x_f = 4/(256 + 4)
    /// = 1/65). Known answers: d_c/d_f = 2, x_f^L = 4/6; the die bed is
    /// y 0–2 mm (fill ½ < 0.75) → 3 layers; no density keys; every column
    /// holds the same mix (x_i/x_f = 1); x^d at the end = x_f; fines.csv
    /// with x^s = 4 m_f/(16 m_c + 4 m_f) for the first interval (the lower
    /// half with all fines), 0 for the second (coarse only).
    #[test]
    fn size_mixture_summary() {
        let names = vec!["coarse".to_string(), "fine".to_string()];
        let (rc, rf) = (0.25e-3, 0.125e-3);
        let mut fin = vec![];
        for j in 0..4 {
            for i in 0..8 {
                fin.push(p(
                    (i as f64 + 0.5) * 0.5e-3,
                    (j as f64 + 0.5) * 0.5e-3,
                    rc,
                    1500.0,
                    0,
                ));
            }
        }
        for i in 0..4 {
            fin.push(p((i as f64 + 0.5) * 1e-3, 0.25e-3, rf, 1500.0, 1));
        }
        let initial = fin.clone();
        let cfg = AnalysisConfig::default();
        let ib = InitialBed::measure(&initial, 2, &cfg);
        assert_eq!((ib.light, ib.fines), (None, Some(1)));
        let x_f = ib.fines_fraction.unwrap();
        assert!((x_f - 1.0 / 65.0).abs() < 1e-12, "{x_f}");
        let mc = fin[0].mass;
        let mf = fin[32].mass;
        let samples: Vec<(f64, Vec<f64>)> = vec![
            (0.0, vec![0.0, 0.0]),
            (1.0, vec![16.0 * mc, 4.0 * mf]),
            (2.0, vec![32.0 * mc, 4.0 * mf]),
            (3.0, vec![32.0 * mc, 4.0 * mf]),
        ];
        let rec = FillRecord {
            species: &names,
            die: die(),
            dimension_2d: true,
            periodic_z: false,
            gravity: 9.81,
            gas: Some((1.2, 1.8e-5)),
            bed: None,
            initial: &ib,
            final_state: &fin,
            samples: &samples,
            shoe_velocity: None,
            concentration: None,
            config: &cfg,
        };
        let mut s = Summary::default();
        let files = summarise(&rec, &mut s);
        let f = |k: &str, x: Option<f64>| x.unwrap_or_else(|| panic!("{k}"));
        assert!(
            (f(
                "coarse_to_fine_diameter_ratio",
                s.coarse_to_fine_diameter_ratio
            ) - 2.0)
                .abs()
                < 1e-12
        );
        assert!(
            (f("limiting_fines_fraction", s.limiting_fines_fraction) - 4.0 / 6.0).abs() < 1e-12
        );
        assert!((f("fines_fraction_die", s.fines_fraction_die) - x_f).abs() < 1e-12);
        assert_eq!(s.die_layers, Some(3));
        assert!((f("die_bed_top_m", s.die_bed_top_m) - 2e-3).abs() < 1e-15);
        let cols = s.fines_fraction_columns.as_ref().unwrap();
        assert_eq!(cols.len(), 4);
        for c in cols {
            assert!((c - 1.0).abs() < 1e-12, "{cols:?}");
        }
        assert_eq!(s.fines_fraction_layers.as_ref().unwrap().len(), 3);
        assert!(s.nflp.is_none() && s.concentration_columns.is_none());
        assert!(s.fill_ratio.is_none() && s.m_star.is_none());
        assert_eq!(s.indices_gas_density_kg_m3, Some(1.2));
        let names: Vec<&str> = files.iter().map(|x| x.0.as_str()).collect();
        assert_eq!(names, vec!["fines.csv"]);
        // T̄ = 2 s is sample 2: stride ceil(2/20) = 1, three intervals;
        // the first brings x^s = 4 mf/(4 mc + 4 mf).
        let lines: Vec<&str> = files[0].1.lines().collect();
        assert_eq!(lines[0], "m_over_m_total,x_sample,x_die,time_s");
        assert_eq!(lines.len(), 4);
        let xs: f64 = lines[1].split(',').nth(1).unwrap().parse().unwrap();
        assert!((xs - 4.0 * mf / (16.0 * mc + 4.0 * mf)).abs() < 1e-12);
        let xs2: f64 = lines[2].split(',').nth(1).unwrap().parse().unwrap();
        assert_eq!(xs2, 0.0);
    }

    /// A monodisperse single-species run gets no mixture keys and no
    /// partition; the die mass, ζ and regime are there.
    #[test]
    fn single_species_has_no_mixture_keys() {
        let names = vec!["mcc".to_string()];
        let fin: Vec<ParticleView> = (0..4).map(|i| at(i, 0, 0.0, 1500.0, 0)).collect();
        let cfg = AnalysisConfig::default();
        let ib = InitialBed::measure(&fin, 1, &cfg);
        assert!(ConcentrationSampler::new(&die(), &ib, &cfg).is_none());
        let samples = vec![(0.0, vec![0.0]), (1.0, vec![4.0 * fin[0].mass])];
        let rec = FillRecord {
            species: &names,
            die: die(),
            dimension_2d: true,
            periodic_z: false,
            gravity: 9.81,
            gas: None,
            bed: None,
            initial: &ib,
            final_state: &fin,
            samples: &samples,
            shoe_velocity: None,
            concentration: None,
            config: &cfg,
        };
        let mut s = Summary::default();
        let files = summarise(&rec, &mut s);
        assert!(files.is_empty());
        assert!(s.nflp.is_none() && s.dc_horizontal.is_none());
        assert!(s.fines_species.is_none() && s.light_species.is_none());
        assert!(s.die_layers.is_none());
        assert!(
            s.air_sensitivity_index
                .as_ref()
                .unwrap()
                .contains_key("mcc")
        );
        assert!(s.regime.is_some());
        assert_eq!(s.fill_complete, Some(false));
    }
}
