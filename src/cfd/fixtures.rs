//! Small gas cases and particle sets built in code, for the gas
//! verification family ([`crate::validation::gas`]) and the gas-phase unit
//! tests. Crate-internal: a case here is a fixed input, so a case that does
//! not parse is a bug in this file (it panics), never bad user input.

use crate::case::{Case, Dimension, GasBoundary, GasSpec, parse_case};
use crate::dem::dim::{Dim2, Dim3};
use crate::dem::particles::Particles;
use glam::{DVec2, DVec3};
use std::path::Path;

fn face(b: GasBoundary) -> &'static str {
    match b {
        GasBoundary::Wall => "wall",
        GasBoundary::Outflow => "outflow",
        GasBoundary::Periodic => "periodic",
    }
}

/// A case with one material, no particles, and a gas grid of `cells` cells
/// of edge `h` from the origin with the given faces.
pub fn gas_case(
    dim: Dimension,
    cells: [usize; 3],
    h: f64,
    faces: [GasBoundary; 6],
) -> (Case, GasSpec) {
    let names = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];
    let mut f = String::new();
    for (k, b) in faces.iter().enumerate() {
        f.push_str(&format!("{} = \"{}\"\n", names[k], face(*b)));
    }
    let text = format!(
        r#"
dimension = "{}"
gravity = [0, -9.81, 0]
time_step_fraction = 0.5
end_time = 1e-3
seed = 1
[damping]
particle_particle = 0.05
particle_wall = 0.1
[[materials]]
name = "mcc"
youngs_modulus = 8.7e9
poisson_ratio = 0.3
density = 1500.0
friction = 0.3
[[particles]]
id = 0
position = [-1.0, -1.0, 0.0]
radius = 1e-5
material = "mcc"
[gas]
origin = [0.0, 0.0, 0.0]
cells = [{}, {}, {}]
cell_size = {h:e}
{f}
"#,
        if dim == Dimension::Two { "2d" } else { "3d" },
        cells[0],
        cells[1],
        cells[2],
    );
    let case = parse_case(&text, Path::new("test.toml")).expect("test case parses");
    let spec = case.gas.clone().expect("gas");
    (case, spec)
}

/// 3-D particles of density 1500 at rest.
pub fn particles3(list: &[([f64; 3], f64)]) -> Particles<Dim3> {
    let mut p = Particles::<Dim3>::default();
    for (k, (x, r)) in list.iter().enumerate() {
        p.push(
            k as u64,
            DVec3::from_array(*x),
            DVec3::ZERO,
            DVec3::ZERO,
            *r,
            1500.0,
            0,
        );
    }
    p
}

/// 2-D particles of density 1500 at rest.
pub fn particles2(list: &[([f64; 2], f64)]) -> Particles<Dim2> {
    let mut p = Particles::<Dim2>::default();
    for (k, (x, r)) in list.iter().enumerate() {
        p.push(
            k as u64,
            DVec2::from_array(*x),
            DVec2::ZERO,
            0.0,
            *r,
            1500.0,
            0,
        );
    }
    p
}
