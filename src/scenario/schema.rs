//! Scenario-level case files (docs/spec/interface.md, level 1): a short die-filling
//! description that the builder expands into the explicit level. Unknown
//! keys are rejected; every length is in metres, every time in seconds.

use serde::{Deserialize, Serialize};

/// Model dimension of a scenario.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ScenarioDimension {
    /// Sphere centres in one plane (docs/spec/physics.md §1.6).
    #[serde(rename = "2d")]
    Two,
    /// 3-D particles between periodic boundaries in z.
    #[serde(rename = "thin-slice")]
    ThinSlice,
    /// 3-D with walls front and back.
    #[serde(rename = "3d")]
    Three,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Marks the file as scenario level and names the study it belongs to.
    pub scenario: String,
    pub dimension: ScenarioDimension,
    /// Slab thickness t (thin-slice and 3d).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    #[serde(default = "one")]
    pub seed: u64,
    /// Time limit of the filling stage (s after the shutter opens).
    pub end_time: f64,
    #[serde(default = "half")]
    pub time_step_fraction: f64,
    pub die: DieGeometry,
    pub shoe: Shoe,
    #[serde(default)]
    pub filling: Filling,
    #[serde(default)]
    pub air: Air,
    pub powder: Vec<Powder>,
    #[serde(default)]
    pub mixture: Mixture,
    #[serde(default)]
    pub walls: WallMaterial,
    #[serde(default)]
    pub damping: Damping,
    #[serde(default)]
    pub settle: Settle,
    #[serde(default)]
    pub output: Output,
}

fn one() -> u64 {
    1
}
fn half() -> f64 {
    0.5
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DieGeometry {
    /// Die opening b0.
    pub width: f64,
    pub depth: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shoe {
    pub width: f64,
    /// Inner height of the shoe (generation region). Default: twice the
    /// bed height, or 2 × width when counts are given.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub height: Option<f64>,
    /// Target settled bed height; particle counts are derived from it when
    /// the powders do not give counts.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bed_height: Option<f64>,
    /// Shoe speed v_s (m/s, travelling right to left); 0 = stationary shoe
    /// over the die with a shutter removed at t = 0.
    #[serde(default)]
    pub velocity: f64,
    /// Gap between the lower ends of the shoe's side walls and the
    /// platform. Default: 0 for a stationary shoe; for a moving shoe the
    /// largest particle radius, but less than the smallest diameter
    /// (min(r_max, 0.9 d_min)). A moving wall end sliding on the platform
    /// with no gap meets the die's far corner with zero clearance and
    /// crushes the particle caught there, which then erupts from the die.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FillingMode {
    /// Die floor fixed; powder falls in under gravity.
    #[default]
    Gravity,
    /// The die floor is a punch starting level with the die opening and
    /// moving down at `punch_velocity` once the powder covers the opening.
    Suction,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Filling {
    #[serde(default)]
    pub mode: FillingMode,
    /// Punch speed v_p (m/s, downwards) in suction filling.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub punch_velocity: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Air {
    /// false: in vacuum (gas phase off).
    #[serde(default)]
    pub enabled: bool,
    /// Gas cell size; default 4 mean particle diameters (docs/spec/physics.md §2.3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_size: Option<f64>,
    /// DEM steps per gas step; default chosen from stability limits.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling_interval: Option<u64>,
}

/// A normal size distribution cut into `fractions` classes evenly spaced
/// from `min` to `max` (class diameters d_k = min + k (max − min)/(N − 1)),
/// number fractions proportional to the normal density at d_k.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SizeDistribution {
    pub mean: f64,
    /// Default (max − min)/6.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std_dev: Option<f64>,
    pub min: f64,
    pub max: f64,
    #[serde(default = "nine")]
    pub fractions: u32,
}

fn nine() -> u32 {
    9
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Powder {
    pub name: String,
    /// Monodisperse diameter (or give `distribution`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub distribution: Option<SizeDistribution>,
    pub density: f64,
    /// Exact number of particles of this species.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u64>,
    /// Mass fraction of this species in the bed (with `shoe.bed_height`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_fraction: Option<f64>,
    /// Pull-off force as a multiple k of the weight of one particle of this
    /// species (Eq. 3.24–3.25): γ = k m g / (3π R*), R* = R/2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cohesion: Option<f64>,
    /// Surface energy γ (J/m²), instead of `cohesion`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface_energy: Option<f64>,
    #[serde(default = "mcc_e")]
    pub youngs_modulus: f64,
    #[serde(default = "mcc_nu")]
    pub poisson_ratio: f64,
    #[serde(default = "mu")]
    pub friction: f64,
}

fn mcc_e() -> f64 {
    8.7e9
}
fn mcc_nu() -> f64 {
    0.3
}
fn mu() -> f64 {
    0.3
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MixtureLayout {
    /// Species generated in turn in the same region (the later fill the
    /// voids of the earlier).
    #[default]
    Random,
    /// Two species alternating in x and y on a square lattice.
    Ordered,
    /// First species in the left half of the shoe, second in the right,
    /// separated by a temporary wall removed at t = 0.
    BiColumn,
    /// Heavy (denser) species on top of the light one.
    BiLayerHl,
    /// Light species on top of the heavy one.
    BiLayerLh,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mixture {
    #[serde(default)]
    pub layout: MixtureLayout,
    /// Horizontal colour bands given to the settled bed.
    #[serde(default = "bands")]
    pub bands: u32,
}

fn bands() -> u32 {
    8
}

impl Default for Mixture {
    fn default() -> Self {
        Mixture {
            layout: MixtureLayout::Random,
            bands: bands(),
        }
    }
}

/// Material of every wall (shoe, die, punch, shutter, platforms).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallMaterial {
    #[serde(default = "steel_e")]
    pub youngs_modulus: f64,
    #[serde(default = "steel_nu")]
    pub poisson_ratio: f64,
    #[serde(default = "steel_rho")]
    pub density: f64,
    #[serde(default = "mu")]
    pub friction: f64,
}

fn steel_e() -> f64 {
    2.1e11
}
fn steel_nu() -> f64 {
    0.29
}
fn steel_rho() -> f64 {
    7800.0
}

impl Default for WallMaterial {
    fn default() -> Self {
        WallMaterial {
            youngs_modulus: steel_e(),
            poisson_ratio: steel_nu(),
            density: steel_rho(),
            friction: mu(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Damping {
    #[serde(default = "beta_pp")]
    pub particle_particle: f64,
    #[serde(default = "beta_pw")]
    pub particle_wall: f64,
}

fn beta_pp() -> f64 {
    0.05
}
fn beta_pw() -> f64 {
    0.10
}

impl Default for Damping {
    fn default() -> Self {
        Damping {
            particle_particle: beta_pp(),
            particle_wall: beta_pw(),
        }
    }
}

/// Deposition before filling (docs/spec/scenarios.md step 2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settle {
    #[serde(default = "rest")]
    pub rest_speed: f64,
    #[serde(default = "settle_time")]
    pub max_time: f64,
}

fn rest() -> f64 {
    1e-6
}
fn settle_time() -> f64 {
    1.0
}

impl Default for Settle {
    fn default() -> Self {
        Settle {
            rest_speed: rest(),
            max_time: settle_time(),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    #[serde(default = "sample")]
    pub sample_interval: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_interval: Option<f64>,
    #[serde(default)]
    pub snapshot_interval: f64,
    #[serde(default)]
    pub vtk: bool,
}

fn sample() -> f64 {
    1e-3
}

impl Default for Output {
    fn default() -> Self {
        Output {
            sample_interval: sample(),
            checkpoint_interval: None,
            snapshot_interval: 0.0,
            vtk: false,
        }
    }
}
