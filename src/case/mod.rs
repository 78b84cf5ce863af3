//! Case files: the explicit level of `docs/spec/interface.md`.
//!
//! Parsing happens in two phases, in the manner of ripgrep's low-level and
//! high-level arguments: [`raw`] deserialises the TOML text into plain serde
//! structs that reject unknown keys, and [`validate`] checks every value and
//! turns the raw form into the typed [`Case`] below, naming file, field and
//! allowed range in each error. Nothing downstream ever sees an unchecked
//! value.

pub mod notes;
pub mod raw;
pub mod reference;
pub mod validate;

use glam::DVec3;

pub use notes::CaseNotes;
pub use validate::{CaseError, load_case, parse_case};

/// Spatial dimension of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dimension {
    /// Sphere centres in the x–y plane, one rotational degree of freedom.
    Two,
    /// Full 3-D.
    Three,
}

/// Dashpot coefficients β of docs/spec/physics.md §1.4.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Damping {
    pub particle_particle: f64,
    pub particle_wall: f64,
}

/// A material; pair values are mixed later (friction: min, γ: geometric mean).
#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub name: String,
    pub youngs_modulus: f64,
    pub poisson_ratio: f64,
    pub density: f64,
    pub friction: f64,
    pub surface_energy: f64,
}

/// Wall geometry, as given in the case.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WallShape {
    /// Infinite plane; `normal` is unit length and points to the particle side.
    Plane { point: DVec3, normal: DVec3 },
    /// 3-D rectangle spanned by two edges from a corner (two-sided contact).
    Rectangle {
        corner: DVec3,
        edge_a: DVec3,
        edge_b: DVec3,
    },
    /// 2-D segment (two-sided contact, rounded ends).
    Segment { start: DVec3, end: DVec3 },
}

/// A wall with its motion: constant translation `velocity` between
/// `start_time` and `stop_time`; it no longer exists from `remove_at` on.
#[derive(Debug, Clone, PartialEq)]
pub struct WallSpec {
    pub shape: WallShape,
    /// Index into [`Case::materials`].
    pub material: usize,
    pub velocity: DVec3,
    pub start_time: f64,
    pub stop_time: f64,
    pub remove_at: f64,
}

/// One particle's initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleSpec {
    pub id: u64,
    pub position: DVec3,
    pub velocity: DVec3,
    pub angular_velocity: DVec3,
    pub radius: f64,
    /// Index into [`Case::materials`].
    pub material: usize,
    /// Index into [`Case::species`]: what analysis groups the particle
    /// with (powder species of a mixture).
    pub species: usize,
    /// Colour band (flow-pattern pictures); 0 when not banded.
    pub band: u32,
}

/// Settling stage run before t = 0 (docs/spec/scenarios.md "Common procedure",
/// step 2): every wall held at its t = 0 position, none removed, gas off,
/// until the mean particle speed is at most `rest_speed` or `max_time` of
/// settling has passed (reported). Then the clock restarts at t = 0.
#[derive(Debug, Clone, PartialEq)]
pub struct SettleSpec {
    pub rest_speed: f64,
    pub max_time: f64,
    /// Simulated seconds between rest checks.
    pub check_interval: f64,
    /// Horizontal colour bands given to the settled bed (0 = none).
    pub bands: u32,
    /// Indices into [`Case::walls`] of walls that take no part in
    /// settling: they appear when filling starts (a wall that changes its
    /// shape at t = 0 is written as its settling copy, removed at t = 0,
    /// plus its filling form listed here).
    pub absent_walls: Vec<usize>,
}

/// Early stop of the filling stage (docs/spec/scenarios.md step 5): once t ≥
/// `not_before`, stop when the die mass has grown by less than one
/// particle's mass over the last `window` seconds and the mean speed of the
/// particles in the die is at most `die_rest_speed`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopSpec {
    pub not_before: f64,
    pub window: f64,
    pub die_rest_speed: f64,
}

/// Periodic direction with its period `[min, max)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periodic {
    /// 0 = x, 1 = y, 2 = z.
    pub axis: usize,
    pub min: f64,
    pub max: f64,
}

/// Gas boundary type of one face of the gas grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GasBoundary {
    Wall,
    Outflow,
    Periodic,
}

/// Axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    pub min: DVec3,
    pub max: DVec3,
}

impl Aabb {
    pub fn contains(&self, p: DVec3) -> bool {
        p.cmpge(self.min).all() && p.cmplt(self.max).all()
    }
}

/// Gas grid and gas properties (docs/spec/physics.md §2), used by `cfd::GasPhase`.
#[derive(Debug, Clone, PartialEq)]
pub struct GasSpec {
    pub enabled: bool,
    pub start_time: f64,
    pub origin: DVec3,
    pub cells: [usize; 3],
    pub cell_size: f64,
    /// Faces in the order x_min, x_max, y_min, y_max, z_min, z_max.
    pub faces: [GasBoundary; 6],
    pub viscosity: f64,
    pub temperature: f64,
    pub pressure: f64,
    pub molar_mass: f64,
    pub blocked: Vec<Aabb>,
    /// DEM steps per gas step; None = chosen from stability limits.
    pub coupling_interval: Option<u64>,
    /// Index into [`Case::walls`] of a suction punch (a horizontal wall
    /// moving down): its columns get the moving-wall layer logic.
    pub punch_wall: Option<usize>,
}

/// Output settings.
#[derive(Debug, Clone, PartialEq)]
pub struct OutputSpec {
    /// Particle ids written to trace.csv.
    pub trace: Vec<u64>,
    /// Steps between trace rows.
    pub trace_interval: u64,
    /// Seconds between die_mass.csv / field samples.
    pub sample_interval: f64,
    /// Seconds of simulated time between periodic checkpoints.
    pub checkpoint_interval: f64,
    /// Seconds between snapshots (0 = none).
    pub snapshot_interval: f64,
    /// Write ParaView files.
    pub vtk: bool,
}

/// A validated explicit-level case.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub dimension: Dimension,
    pub gravity: DVec3,
    pub time_step_fraction: f64,
    pub end_time: f64,
    pub seed: u64,
    pub damping: Damping,
    pub materials: Vec<Material>,
    pub walls: Vec<WallSpec>,
    pub particles: Vec<ParticleSpec>,
    pub periodic: Option<Periodic>,
    pub gas: Option<GasSpec>,
    pub die: Option<Aabb>,
    pub output: OutputSpec,
    /// Species names (powder species; by default one per material used,
    /// named after it).
    pub species: Vec<String>,
    pub settle: Option<SettleSpec>,
    /// Early-stop rule; needs `die`.
    pub stop: Option<StopSpec>,
}
