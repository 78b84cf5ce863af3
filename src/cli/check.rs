//! `diefill check`: derived quantities of a validated case.

use crate::analysis::air_sensitivity;
use crate::case::{Case, Dimension};
use crate::dem::dim::{Dim2, Dim3};
use crate::dem::world::World;

pub fn print(case: &Case, file: &std::path::Path) {
    let (dt_c, dt) = match case.dimension {
        Dimension::Two => {
            let w = World::<Dim2>::from_case(case);
            (w.rayleigh_dt, w.dt)
        }
        Dimension::Three => {
            let w = World::<Dim3>::from_case(case);
            (w.rayleigh_dt, w.dt)
        }
    };
    let n = case.particles.len();
    let steps = (case.end_time / dt - 1e-9).ceil().max(1.0) as u64;
    println!("{}: valid", file.display());
    let dimension = match (case.dimension, &case.periodic) {
        (Dimension::Two, _) => "2d".to_string(),
        (Dimension::Three, None) => "3d".to_string(),
        (Dimension::Three, Some(p)) => format!(
            "3d, periodic along {} over {:.4e} m (thin slice)",
            ["x", "y", "z"][p.axis.min(2)],
            p.max - p.min
        ),
    };
    println!("  dimension            {dimension}");
    println!("  particles            {n}");
    println!("  walls                {}", case.walls.len());
    println!("  Rayleigh time step   {dt_c:.6e} s");
    println!(
        "  time step            {dt:.6e} s ({} × Rayleigh)",
        case.time_step_fraction
    );
    println!("  end time             {:.6e} s", case.end_time);
    println!("  steps                {steps}");
    match &case.gas {
        Some(g) if g.enabled => {
            println!(
                "  gas grid             {} × {} × {} cells of {:.3e} m",
                g.cells[0], g.cells[1], g.cells[2], g.cell_size
            );
            let n = crate::cfd::coupling_interval(case, g, dt);
            println!(
                "  gas step             {:.4e} s = {n} DEM steps ({})",
                n as f64 * dt,
                if g.coupling_interval.is_some() {
                    "case"
                } else {
                    "automatic"
                }
            );
        }
        _ => println!("  gas                  off (vacuum)"),
    }
    let (rho_a, eta) = match &case.gas {
        Some(g) => (
            air_sensitivity::gas_density(g.pressure, g.molar_mass, g.temperature),
            g.viscosity,
        ),
        None => (air_sensitivity::air_density(), 1.8e-5),
    };
    let gmag = case.gravity.length();
    for (k, m) in case.materials.iter().enumerate() {
        let ds: Vec<f64> = case
            .particles
            .iter()
            .filter(|p| p.material == k)
            .map(|p| 2.0 * p.radius)
            .collect();
        if ds.is_empty() || gmag == 0.0 {
            continue;
        }
        let d = ds.iter().sum::<f64>() / ds.len() as f64;
        let z = air_sensitivity::index(d, m.density, rho_a, eta, gmag);
        println!(
            "  air sensitivity ζ    {}: {z:.3} (mean d = {:.1} µm, ρ = {} kg/m³) → {}",
            m.name,
            d * 1e6,
            m.density,
            air_sensitivity::regime(z)
        );
    }
    // Rough footprint: particle arrays, ~8 candidate pairs per particle
    // with their histories and force slots, cells.
    let bytes = n as f64 * (220.0 + 8.0 * 150.0);
    println!(
        "  memory estimate      {:.1} MiB",
        bytes / (1024.0 * 1024.0)
    );
}
