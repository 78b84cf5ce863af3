//! The case file exactly as written: plain serde structs mirroring the
//! "Explicit level: fixed schema" of `docs/spec/interface.md`.
//!
//! This is phase one of two. Every struct rejects unknown keys
//! (`deny_unknown_fields`) so that a misspelt key is an error, not a silently
//! ignored setting; optional keys carry their documented default here, so the
//! only thing left for [`super::validate`] is checking values and resolving
//! the few defaults that depend on other values (`checkpoint_interval`).
//! Keyword values (`"2d"`, `"plane"`, `"outflow"`, ...) are serde enums, so a
//! wrong keyword is reported by the parser together with the allowed ones.
//!
//! Nothing here is checked beyond its TOML type: the values may be NaN,
//! negative, or inconsistent. Do not use these types outside `case/`.

use serde::{Deserialize, Serialize};

/// A 3-component vector as written in the file. Vectors always have three
/// components, also in 2-D (the z component must then be zero).
pub type RawVec3 = [f64; 3];

/// Top level of a case file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCase {
    pub dimension: RawDimension,
    pub gravity: RawVec3,
    /// Δt = fraction × Rayleigh time step of the smallest particle.
    #[serde(default = "default_time_step_fraction")]
    pub time_step_fraction: f64,
    /// Simulated end time, s.
    pub end_time: f64,
    #[serde(default = "default_seed")]
    pub seed: u64,
    #[serde(default)]
    pub damping: RawDamping,
    /// Defaults to empty so that validation, not the parser, reports the
    /// missing list with a message saying what is needed.
    #[serde(default)]
    pub materials: Vec<RawMaterial>,
    #[serde(default)]
    pub walls: Vec<RawWall>,
    /// Defaults to empty for the same reason as `materials`.
    #[serde(default)]
    pub particles: Vec<RawParticle>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub periodic: Option<RawPeriodic>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gas: Option<RawGas>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub die: Option<RawBox>,
    #[serde(default)]
    pub output: RawOutput,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub settle: Option<RawSettle>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<RawStop>,
}

/// `[settle]`: deposition to rest before t = 0 (see `SettleSpec`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSettle {
    #[serde(default = "default_rest_speed")]
    pub rest_speed: f64,
    #[serde(default = "default_settle_max_time")]
    pub max_time: f64,
    #[serde(default = "default_sample_interval")]
    pub check_interval: f64,
    #[serde(default)]
    pub bands: u32,
    /// 0-based indices into `[[walls]]` of walls absent while settling.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub absent_walls: Vec<u64>,
}

/// `[stop]`: early end of the filling stage (see `StopSpec`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawStop {
    #[serde(default)]
    pub not_before: f64,
    #[serde(default = "default_stop_window")]
    pub window: f64,
    #[serde(default = "default_die_rest_speed")]
    pub die_rest_speed: f64,
}

pub fn default_rest_speed() -> f64 {
    1e-6
}

pub fn default_settle_max_time() -> f64 {
    1.0
}

pub fn default_stop_window() -> f64 {
    0.01
}

pub fn default_die_rest_speed() -> f64 {
    1e-3
}

/// `dimension = "2d" | "3d"`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RawDimension {
    #[serde(rename = "2d")]
    Two,
    #[serde(rename = "3d")]
    Three,
}

/// `[damping]`: dashpot coefficients β of docs/spec/physics.md §1.4.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDamping {
    #[serde(default = "default_damping_particle_particle")]
    pub particle_particle: f64,
    #[serde(default = "default_damping_particle_wall")]
    pub particle_wall: f64,
}

impl Default for RawDamping {
    fn default() -> Self {
        Self {
            particle_particle: default_damping_particle_particle(),
            particle_wall: default_damping_particle_wall(),
        }
    }
}

/// One `[[materials]]` entry. Stiffness, density and friction are required
/// (there is no sensible default for an unnamed powder); the surface energy
/// defaults to 0, i.e. no adhesion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMaterial {
    pub name: String,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub density: f64,
    pub friction: f64,
    #[serde(default)]
    pub surface_energy: f64,
}

/// `kind` of a `[[walls]]` entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RawWallKind {
    Plane,
    Rectangle,
    Segment,
}

impl RawWallKind {
    /// The keyword as written in the file.
    pub fn as_str(self) -> &'static str {
        match self {
            RawWallKind::Plane => "plane",
            RawWallKind::Rectangle => "rectangle",
            RawWallKind::Segment => "segment",
        }
    }
}

/// One `[[walls]]` entry. The geometry keys of all kinds are optional here
/// because one table serves every kind (that is what the file looks like);
/// validation requires the keys of `kind` and rejects the others.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawWall {
    pub kind: RawWallKind,
    /// plane: a point on it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub point: Option<RawVec3>,
    /// plane: points to the side the particles are on; any non-zero length.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<RawVec3>,
    /// rectangle: one corner.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub corner: Option<RawVec3>,
    /// rectangle: first edge from `corner`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge_a: Option<RawVec3>,
    /// rectangle: second edge from `corner`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub edge_b: Option<RawVec3>,
    /// segment: first end point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<RawVec3>,
    /// segment: second end point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<RawVec3>,
    pub material: String,
    #[serde(default)]
    pub velocity: RawVec3,
    #[serde(default)]
    pub start_time: f64,
    #[serde(default = "default_far_future")]
    pub stop_time: f64,
    #[serde(default = "default_far_future")]
    pub remove_at: f64,
}

/// One `[[particles]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawParticle {
    pub id: u64,
    pub position: RawVec3,
    #[serde(default)]
    pub velocity: RawVec3,
    #[serde(default)]
    pub angular_velocity: RawVec3,
    pub radius: f64,
    pub material: String,
    /// Powder species for analysis; defaults to the material name.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub species: Option<String>,
    /// Colour band (pictures); defaults to 0.
    #[serde(default)]
    pub band: u32,
}

/// A coordinate axis keyword.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RawAxis {
    X,
    Y,
    Z,
}

impl RawAxis {
    /// 0 = x, 1 = y, 2 = z.
    pub fn index(self) -> usize {
        match self {
            RawAxis::X => 0,
            RawAxis::Y => 1,
            RawAxis::Z => 2,
        }
    }

    /// The axis with index 0, 1 or 2.
    ///
    /// # Panics
    /// On any other index (a programming error, never user input).
    pub fn from_index(axis: usize) -> Self {
        match axis {
            0 => RawAxis::X,
            1 => RawAxis::Y,
            2 => RawAxis::Z,
            _ => panic!("axis index {axis} is not 0, 1 or 2"),
        }
    }
}

/// `[periodic]`: one periodic direction with period `[min, max)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPeriodic {
    pub axis: RawAxis,
    pub min: f64,
    pub max: f64,
}

/// Boundary keyword of one gas-grid face.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RawGasBoundary {
    #[default]
    Wall,
    Outflow,
    Periodic,
}

/// `[gas]`: the gas grid and gas properties (docs/spec/physics.md §2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGas {
    #[serde(default = "default_true")]
    pub enabled: bool,
    #[serde(default)]
    pub start_time: f64,
    pub origin: RawVec3,
    pub cells: [u64; 3],
    pub cell_size: f64,
    #[serde(default)]
    pub x_min: RawGasBoundary,
    #[serde(default)]
    pub x_max: RawGasBoundary,
    #[serde(default)]
    pub y_min: RawGasBoundary,
    #[serde(default)]
    pub y_max: RawGasBoundary,
    #[serde(default)]
    pub z_min: RawGasBoundary,
    #[serde(default)]
    pub z_max: RawGasBoundary,
    #[serde(default = "default_gas_viscosity")]
    pub viscosity: f64,
    #[serde(default = "default_gas_temperature")]
    pub temperature: f64,
    #[serde(default = "default_gas_pressure")]
    pub pressure: f64,
    #[serde(default = "default_gas_molar_mass")]
    pub molar_mass: f64,
    /// `[[gas.blocked]]`: boxes whose cells are static no-slip solid.
    #[serde(default)]
    pub blocked: Vec<RawBox>,
    /// DEM steps per gas step; absent = automatic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coupling_interval: Option<u64>,
    /// 0-based index into `[[walls]]` of a suction punch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub punch_wall: Option<u64>,
}

/// An axis-aligned box (`[die]`, `[[gas.blocked]]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBox {
    pub min: RawVec3,
    pub max: RawVec3,
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawOutput {
    #[serde(default)]
    pub trace: Vec<u64>,
    #[serde(default = "default_trace_interval")]
    pub trace_interval: u64,
    #[serde(default = "default_sample_interval")]
    pub sample_interval: f64,
    /// Defaults to `end_time / 10`, which depends on another key, so it is
    /// resolved in validation rather than here.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint_interval: Option<f64>,
    #[serde(default)]
    pub snapshot_interval: f64,
    #[serde(default)]
    pub vtk: bool,
}

impl Default for RawOutput {
    fn default() -> Self {
        Self {
            trace: Vec::new(),
            trace_interval: default_trace_interval(),
            sample_interval: default_sample_interval(),
            checkpoint_interval: None,
            snapshot_interval: 0.0,
            vtk: false,
        }
    }
}

// The documented defaults, as functions because serde's `default = ".."`
// needs a path. They are public so that the writer in `validate` and any
// preset builder agree with the parser on what "default" means.

/// `time_step_fraction` default.
pub fn default_time_step_fraction() -> f64 {
    0.5
}
/// `seed` default.
pub fn default_seed() -> u64 {
    1
}
/// `damping.particle_particle` default.
pub fn default_damping_particle_particle() -> f64 {
    0.05
}
/// `damping.particle_wall` default.
pub fn default_damping_particle_wall() -> f64 {
    0.10
}
/// Default `stop_time` and `remove_at` of walls: never.
pub fn default_far_future() -> f64 {
    1.0e30
}
/// `gas.viscosity` default (air at room temperature), Pa s.
pub fn default_gas_viscosity() -> f64 {
    1.8e-5
}
/// `gas.temperature` default, K.
pub fn default_gas_temperature() -> f64 {
    293.0
}
/// `gas.pressure` default, Pa.
pub fn default_gas_pressure() -> f64 {
    101325.0
}
/// `gas.molar_mass` default (air), kg/mol.
pub fn default_gas_molar_mass() -> f64 {
    0.0288
}
/// `output.trace_interval` default, steps.
pub fn default_trace_interval() -> u64 {
    1
}
/// `output.sample_interval` default, s.
pub fn default_sample_interval() -> f64 {
    1.0e-4
}
fn default_true() -> bool {
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
        dimension = "3d"
        gravity = [0, -9.81, 0]
        end_time = 1e-3
        [[materials]]
        name = "m"
        youngs_modulus = 1e9
        poisson_ratio = 0.3
        density = 1000.0
        friction = 0.3
        surface_energy = 0.0
        [[walls]]
        kind = "plane"
        point = [0.0, 0.0, 0.0]
        normal = [0.0, 1.0, 0.0]
        material = "m"
        [[particles]]
        id = 0
        position = [0.0, 1e-3, 0.0]
        radius = 1e-4
        material = "m"
        [gas]
        origin = [0.0, 0.0, 0.0]
        cells = [2, 2, 2]
        cell_size = 1e-3
    "#;

    #[test]
    fn documented_defaults_are_filled_in() {
        let raw: RawCase = toml::from_str(MINIMAL).unwrap();
        assert_eq!(raw.time_step_fraction, 0.5);
        assert_eq!(raw.seed, 1);
        assert_eq!(raw.damping.particle_particle, 0.05);
        assert_eq!(raw.damping.particle_wall, 0.10);
        let w = &raw.walls[0];
        assert_eq!(w.velocity, [0.0; 3]);
        assert_eq!(w.start_time, 0.0);
        assert_eq!(w.stop_time, 1e30);
        assert_eq!(w.remove_at, 1e30);
        let p = &raw.particles[0];
        assert_eq!(p.velocity, [0.0; 3]);
        assert_eq!(p.angular_velocity, [0.0; 3]);
        let g = raw.gas.as_ref().unwrap();
        assert!(g.enabled);
        assert_eq!(g.start_time, 0.0);
        assert_eq!(g.viscosity, 1.8e-5);
        assert_eq!(g.temperature, 293.0);
        assert_eq!(g.pressure, 101325.0);
        assert_eq!(g.molar_mass, 0.0288);
        assert_eq!(g.x_min, RawGasBoundary::Wall);
        assert_eq!(g.z_max, RawGasBoundary::Wall);
        assert!(g.blocked.is_empty());
        assert_eq!(raw.output, RawOutput::default());
        assert_eq!(raw.output.trace_interval, 1);
        assert_eq!(raw.output.sample_interval, 1e-4);
        assert_eq!(raw.output.checkpoint_interval, None);
        assert_eq!(raw.output.snapshot_interval, 0.0);
        assert!(!raw.output.vtk);
        assert!(raw.periodic.is_none() && raw.die.is_none());
    }

    #[test]
    fn integers_are_accepted_where_floats_are_expected() {
        // Hand-written files say `gravity = [0, -9.81, 0]`; that must work.
        let raw: RawCase = toml::from_str(MINIMAL).unwrap();
        assert_eq!(raw.gravity, [0.0, -9.81, 0.0]);
    }

    #[test]
    fn unknown_keys_are_rejected_at_every_level() {
        for (table, extra) in [
            ("", "colour = 1\n"),
            ("[[materials]]", "colour = 1\n"),
            ("[[particles]]", "colour = 1\n"),
            ("[gas]", "colour = 1\n"),
            ("[[walls]]", "colour = 1\n"),
            ("[output]", "colour = 1\n"),
            ("[damping]", "colour = 1\n"),
        ] {
            let text = if table.is_empty() {
                format!("{extra}{MINIMAL}")
            } else if MINIMAL.contains(table) {
                MINIMAL.replacen(table, &format!("{table}\n{extra}"), 1)
            } else {
                format!("{MINIMAL}\n{table}\n{extra}")
            };
            let err = toml::from_str::<RawCase>(&text).unwrap_err();
            assert!(err.message().contains("colour"), "{table}: {err}");
        }
    }

    #[test]
    fn vectors_need_exactly_three_components() {
        let text = MINIMAL.replace("gravity = [0, -9.81, 0]", "gravity = [0, -9.81]");
        assert!(toml::from_str::<RawCase>(&text).is_err());
    }

    #[test]
    fn keywords_are_checked_by_the_parser() {
        let text = MINIMAL.replace("\"3d\"", "\"4d\"");
        let err = toml::from_str::<RawCase>(&text).unwrap_err();
        assert!(err.message().contains("2d"), "{err}");
        let text = MINIMAL.replace("\"plane\"", "\"sphere\"");
        let err = toml::from_str::<RawCase>(&text).unwrap_err();
        assert!(err.message().contains("segment"), "{err}");
    }

    #[test]
    fn serialize_round_trips_through_toml() {
        let raw: RawCase = toml::from_str(MINIMAL).unwrap();
        let text = toml::to_string(&raw).unwrap();
        let back: RawCase = toml::from_str(&text).unwrap();
        assert_eq!(raw, back);
    }

    #[test]
    fn axis_index_round_trips() {
        for axis in 0..3 {
            assert_eq!(RawAxis::from_index(axis).index(), axis);
        }
    }
}
