//! Unit tests of case validation and of the resolved-case writer, by
//! part: [`values`] (numbers, materials, output, gas, die), [`geometry`]
//! (walls, 2-D rules, periodic range, start overlaps), [`text`] (syntax
//! errors, writing and reading back).

mod geometry;
mod text;
mod values;

use super::particles::{first_overlap, pair_overlap};
use super::walls::{closest_on_parallelogram, unit};
use super::*;
use crate::case::raw::{
    RawAxis, RawGas, RawGasBoundary, RawParticle, RawPeriodic, RawSettle, RawWallKind,
};
use crate::case::{GasBoundary, ParticleSpec, Periodic, WallShape};
use glam::DVec3;

/// Two glass spheres flying at each other between a floor plane and a
/// lid rectangle: the "two spheres colliding" case of docs/spec/interface.md.
const TWO_SPHERES: &str = r#"
dimension = "3d"
gravity = [0.0, 0.0, 0.0]
end_time = 1e-4

[[materials]]
name = "glass"
youngs_modulus = 6.3e10
poisson_ratio = 0.23
density = 2500.0
friction = 0.3
surface_energy = 0.0

[[materials]]
name = "steel"
youngs_modulus = 2.1e11
poisson_ratio = 0.29
density = 7800.0
friction = 0.2
surface_energy = 0.0

[[walls]]
kind = "plane"
point = [0.0, -1e-3, 0.0]
normal = [0.0, 2.0, 0.0]
material = "steel"

[[walls]]
kind = "rectangle"
corner = [-1e-3, -1e-3, 1e-3]
edge_a = [2e-3, 0.0, 0.0]
edge_b = [0.0, 2e-3, 0.0]
material = "steel"

[[particles]]
id = 0
position = [-2e-4, 0.0, 0.0]
velocity = [1.0, 0.0, 0.0]
radius = 1e-4
material = "glass"

[[particles]]
id = 1
position = [2e-4, 0.0, 0.0]
velocity = [-1.0, 0.0, 0.0]
radius = 1e-4
material = "glass"

[output]
trace = [0, 1]
"#;

/// A 2-D slice with segment walls, a shutter plane, periodic x, gas and
/// a die: exercises every optional table.
const SLICE_2D: &str = r#"
dimension = "2d"
gravity = [0, -9.81, 0]
time_step_fraction = 0.25
end_time = 1e-3
seed = 7

[damping]
particle_particle = 0.2
particle_wall = 0.3

[[materials]]
name = "mcc"
youngs_modulus = 8.7e9
poisson_ratio = 0.3
density = 1500.0
friction = 0.3
surface_energy = 0.05

[[walls]]
kind = "segment"
start = [0.0, 0.0, 0.0]
end = [1e-2, 0.0, 0.0]
material = "mcc"

[[walls]]
kind = "segment"
start = [0.0, 0.0, 0.0]
end = [0.0, 5e-3, 0.0]
material = "mcc"
velocity = [0.1, 0.0, 0.0]
start_time = 1e-4
stop_time = 5e-4

[[walls]]
kind = "plane"
point = [0.0, 1e-2, 0.0]
normal = [0.0, -1.0, 0.0]
material = "mcc"
remove_at = 5e-4

[[particles]]
id = 10
position = [1e-3, 1e-3, 0.0]
angular_velocity = [0.0, 0.0, 3.0]
radius = 1e-4
material = "mcc"

[[particles]]
id = 11
position = [1.2e-3, 1e-3, 0.0]
radius = 1e-4
material = "mcc"

[[particles]]
id = 12
position = [9.95e-3, 2e-3, 0.0]
velocity = [0.0, -0.5, 0.0]
radius = 1.5e-4
material = "mcc"

[periodic]
axis = "x"
min = 0.0
max = 1e-2

[gas]
origin = [0.0, 0.0, -2.5e-4]
cells = [20, 10, 1]
cell_size = 5e-4
x_min = "periodic"
x_max = "periodic"
y_max = "outflow"

[[gas.blocked]]
min = [0.0, 0.0, -1.0]
max = [1e-3, 1e-3, 1.0]

[die]
min = [2e-3, 0.0, -1.0]
max = [4e-3, 2e-3, 1.0]

[output]
trace = [10]
trace_interval = 5
sample_interval = 1e-5
checkpoint_interval = 1e-4
snapshot_interval = 1e-4
vtk = true
"#;

fn file() -> &'static Path {
    Path::new("case.toml")
}

fn raw(text: &str) -> RawCase {
    toml::from_str(text).expect("fixture parses")
}

/// Apply `edit` to the parsed fixture and expect validation to fail at
/// `field` with a message containing `needle`.
#[track_caller]
fn rejects(text: &str, edit: impl FnOnce(&mut RawCase), field: &str, needle: &str) {
    let mut r = raw(text);
    edit(&mut r);
    let err = validate(&r, file()).expect_err("should be rejected");
    let shown = err.to_string();
    assert_eq!(err.field(), Some(field), "{shown}");
    assert!(shown.starts_with(&format!("case.toml: {field}")), "{shown}");
    assert!(shown.contains(needle), "{shown:?} lacks {needle:?}");
}

#[track_caller]
fn accepts(text: &str, edit: impl FnOnce(&mut RawCase)) -> Case {
    let mut r = raw(text);
    edit(&mut r);
    validate(&r, file()).unwrap_or_else(|e| panic!("should be accepted: {e}"))
}

#[track_caller]
fn syntax(text: &str) -> (CaseError, String) {
    let err = parse_case(text, file()).expect_err("should be rejected");
    assert!(matches!(err, CaseError::Syntax { .. }), "{err:?}");
    let shown = err.to_string();
    (err, shown)
}

#[test]
fn two_spheres_parse() {
    let case = parse_case(TWO_SPHERES, file()).unwrap();
    assert_eq!(case.dimension, Dimension::Three);
    assert_eq!(case.particles.len(), 2);
    assert_eq!(case.particles[1].velocity, DVec3::new(-1.0, 0.0, 0.0));
    assert_eq!(case.particles[0].material, 0);
    assert_eq!(case.walls[0].material, 1);
    // Normal given as [0, 2, 0] is stored as a unit vector.
    assert_eq!(
        case.walls[0].shape,
        WallShape::Plane {
            point: DVec3::new(0.0, -1e-3, 0.0),
            normal: DVec3::Y
        }
    );
    assert_eq!(case.time_step_fraction, 0.5);
    assert_eq!(case.seed, 1);
    assert_eq!(case.damping.particle_particle, 0.05);
    assert_eq!(case.damping.particle_wall, 0.10);
    assert_eq!(case.walls[1].remove_at, 1e30);
    assert_eq!(case.output.trace, vec![0, 1]);
    // checkpoint_interval defaults to end_time / 10.
    assert_eq!(case.output.checkpoint_interval, 1e-5);
    assert_eq!(case.output.snapshot_interval, 0.0);
    assert!(!case.output.vtk);
    assert!(case.gas.is_none() && case.periodic.is_none() && case.die.is_none());
}

#[test]
fn slice_2d_parses() {
    let case = parse_case(SLICE_2D, file()).unwrap();
    assert_eq!(case.dimension, Dimension::Two);
    assert_eq!(case.seed, 7);
    assert_eq!(case.walls.len(), 3);
    assert!(matches!(case.walls[0].shape, WallShape::Segment { .. }));
    assert_eq!(
        case.periodic,
        Some(Periodic {
            axis: 0,
            min: 0.0,
            max: 1e-2
        })
    );
    let gas = case.gas.as_ref().unwrap();
    assert!(gas.enabled);
    assert_eq!(gas.cells, [20, 10, 1]);
    assert_eq!(
        gas.faces,
        [
            GasBoundary::Periodic,
            GasBoundary::Periodic,
            GasBoundary::Wall,
            GasBoundary::Outflow,
            GasBoundary::Wall,
            GasBoundary::Wall
        ]
    );
    assert_eq!(gas.viscosity, 1.8e-5);
    assert_eq!(gas.blocked.len(), 1);
    assert!(case.die.is_some());
    assert_eq!(case.output.checkpoint_interval, 1e-4);
    assert!(case.output.vtk);
}

/// `[settle] absent_walls` takes 0-based wall indices, each once, and
/// survives the round trip through the writer.
#[test]
fn settle_absent_walls_are_indices_of_walls() {
    let settle = |walls: Vec<u64>| RawSettle {
        rest_speed: 1e-6,
        max_time: 1.0,
        check_interval: 1e-3,
        bands: 0,
        absent_walls: walls,
    };
    let case = accepts(TWO_SPHERES, |r| r.settle = Some(settle(vec![1])));
    assert_eq!(case.settle.as_ref().unwrap().absent_walls, vec![1]);
    let back = parse_case(&case.to_toml(), file()).unwrap();
    assert_eq!(back.settle, case.settle);
    rejects(
        TWO_SPHERES,
        |r| r.settle = Some(settle(vec![2])),
        "settle.absent_walls[0]",
        "one of the 2 [[walls]]",
    );
    rejects(
        TWO_SPHERES,
        |r| r.settle = Some(settle(vec![0, 0])),
        "settle.absent_walls[1]",
        "each listed once",
    );
}

/// Deterministic pseudo-random numbers in [0, 1) for the tests.
fn lcg(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A simple cubic lattice of touching spheres, periodic along z.
fn lattice(nx: usize, ny: usize, nz: usize, r: f64) -> RawCase {
    let mut case = raw(TWO_SPHERES);
    case.walls.clear();
    case.output.trace.clear();
    case.particles = (0..nx * ny * nz)
        .map(|n| {
            let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
            RawParticle {
                id: n as u64,
                position: [
                    (2 * i + 1) as f64 * r,
                    (2 * j + 1) as f64 * r,
                    (2 * k + 1) as f64 * r,
                ],
                velocity: [0.0; 3],
                angular_velocity: [0.0; 3],
                radius: r,
                material: "glass".into(),
                species: None,
                band: 0,
            }
        })
        .collect();
    case.periodic = Some(RawPeriodic {
        axis: RawAxis::Z,
        min: 0.0,
        max: (2 * nz) as f64 * r,
    });
    case
}
