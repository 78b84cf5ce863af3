//! The gas table (`flowdata`) as the case's `[gas]` grid, its die box and
//! its suction punch: the table's X is x, its Z (vertical) is y and its Y
//! (slab thickness) is z.

use super::ImportError;
use super::convert::{Timing, short};
use super::deck::{Deck, line_error};
use super::flowdata::{self, FlowData, Key};
use crate::case::validate::fmt_f64;
use crate::case::{Aabb, CaseNotes, GasBoundary, GasSpec};
use glam::DVec3;

/// The suction punch of the gas table.
pub(super) struct PunchWall {
    /// 0-based index of the deck wall.
    pub(super) index: usize,
}

/// The table's punch, when suction filling is on: a deck wall moving
/// straight down at the table's punch velocity.
pub(super) fn punch_wall(
    g: &FlowData,
    walls: &[super::convert::DeckWall],
) -> Result<Option<PunchWall>, ImportError> {
    let e = g.entry(Key::Suction)?;
    match e.value.to_ascii_uppercase().as_str() {
        "NO" => Ok(None),
        "YES" => {
            let n = g.whole(Key::PunchWall, 1)? as usize;
            if n > walls.len() {
                return Err(g.error(
                    Key::PunchWall,
                    format!(
                        "unknown wall number {n}: the decks define walls 1–{}",
                        walls.len()
                    ),
                ));
            }
            let v = g.real(Key::PunchVelocity)?;
            let w = &walls[n - 1];
            if (w.vel[1] - v).abs() > 1e-12 * v.abs().max(1.0) || w.vel[0] != 0.0 {
                return Err(g.error(
                    Key::PunchVelocity,
                    format!(
                        "the punch, wall {n}, moves with vel({} {} {}) in the decks ({}), not \
                         straight down at {v} m/s",
                        w.vel[0],
                        w.vel[1],
                        w.vel[2],
                        w.altered.as_deref().unwrap_or(&w.defined)
                    ),
                ));
            }
            Ok(Some(PunchWall { index: n - 1 }))
        }
        other => Err(g.error(Key::Suction, format!("'{other}': must be YES or NO"))),
    }
}

/// The gas grid of the table, in the case's axes.
pub(super) struct FlowGrid {
    origin: [f64; 2],
    cells: [u64; 2],
    h: f64,
    viscosity: f64,
    temperature: f64,
    pressure: f64,
    molar_mass: f64,
    die_x: (u64, u64),
    die_z: (u64, u64),
    die_min: [f64; 2],
    die_max: [f64; 2],
    /// Height of the bottom of the die cells.
    pub(super) die_floor: f64,
    blocked: Vec<([f64; 2], [f64; 2])>,
}

/// A face's cell flag as a gas boundary keyword, with what the flag means.
fn face(g: &FlowData, key: Key) -> Result<(&'static str, &'static str), ImportError> {
    match g.whole(key, 0)? {
        3 => Ok(("wall", "no-slip wall")),
        4 => Ok(("wall", "bottom flag 4, treated as a wall")),
        6 => Ok(("outflow", "continuous outflow")),
        f => Err(g.error(
            key,
            format!("cell flag {f}: unknown (3 no-slip wall, 4 bottom wall, 6 outflow)"),
        )),
    }
}

/// Read the table's grid, refusing what diefill's gas cannot do.
pub(super) fn grid(g: &FlowData) -> Result<FlowGrid, ImportError> {
    let model = &g.entry(Key::Model)?.value;
    if !model.eq_ignore_ascii_case("PGF") {
        return Err(g.error(
            Key::Model,
            format!("hydrodynamics model '{model}': only PGF (the reference model) is known"),
        ));
    }
    let nx = g.whole(Key::CellsX, 1)?;
    let ny = g.whole(Key::CellsY, 1)?;
    let nz = g.whole(Key::CellsZ, 1)?;
    if ny != 1 {
        return Err(g.error(
            Key::CellsY,
            "a 2-D gas grid is one cell thick (Y cells = 1)",
        ));
    }
    let h = g.real(Key::SizeX)? / nx as f64;
    for (size, n) in [(Key::SizeZ, nz), (Key::SizeY, ny)] {
        let hz = g.real(size)? / n as f64;
        if h.is_nan() || h <= 0.0 || (hz - h).abs() > 1e-9 * h {
            return Err(g.error(
                size,
                format!(
                    "cells {} m here against {} m along X: diefill's gas cells are cubes",
                    fmt_f64(hz),
                    fmt_f64(h)
                ),
            ));
        }
    }
    let pressure = supported_settings(g)?;
    let range = |from: Key, to: Key, n: u64| -> Result<(u64, u64), ImportError> {
        let a = g.whole(from, 1)?;
        let b = g.whole(to, 1)?;
        if a > b || b > n {
            return Err(g.error(
                to,
                format!("the die cells {a}–{b} must be a range within 1–{n}"),
            ));
        }
        Ok((a, b))
    };
    let die_x = range(Key::DieXFrom, Key::DieXTo, nx)?;
    range(Key::DieYFrom, Key::DieYTo, ny)?;
    let die_z = range(Key::DieZFrom, Key::DieZTo, nz)?;
    let x0 = g.real(Key::OriginX)?;
    let y0 = g.real(Key::OriginZ)?;
    g.real(Key::OriginY)?;
    let xf = |i: u64| x0 + i as f64 * h;
    let yf = |j: u64| y0 + j as f64 * h;
    let die_min = [xf(die_x.0 - 1), yf(die_z.0 - 1)];
    let die_max = [xf(die_x.1), yf(die_z.1)];
    let mut blocked = vec![];
    if die_x.0 > 1 {
        blocked.push(([x0, y0], [die_min[0], die_max[1]]));
    }
    if die_x.1 < nx {
        blocked.push(([die_max[0], y0], [xf(nx), die_max[1]]));
    }
    if die_z.0 > 1 {
        blocked.push(([die_min[0], y0], [die_max[0], die_min[1]]));
    }
    let positive = |key: Key| -> Result<f64, ImportError> {
        let v = g.real(key)?;
        if v > 0.0 {
            Ok(v)
        } else {
            Err(g.error(key, "must be > 0"))
        }
    };
    Ok(FlowGrid {
        origin: [x0, y0],
        cells: [nx, nz],
        h,
        viscosity: positive(Key::ShearViscosity)?,
        temperature: positive(Key::Temperature)?,
        pressure,
        molar_mass: positive(Key::MolarMass)?,
        die_x,
        die_z,
        die_min,
        die_max,
        die_floor: die_min[1],
        blocked,
    })
}

/// The solver settings, initial and boundary values and obstacles of the
/// table, of which diefill supports the reference study's only; returns
/// the pressure (initial = every boundary's).
fn supported_settings(g: &FlowData) -> Result<f64, ImportError> {
    g.whole(Key::NewtonIterations, 0)?;
    g.whole(Key::IcgIterations, 0)?;
    g.real(Key::NewtonTolerance)?;
    g.real(Key::IcgTolerance)?;
    if g.real(Key::BulkViscosity)? != 0.0 {
        return Err(g.error(
            Key::BulkViscosity,
            "diefill's gas has no bulk viscosity (physics.md §2.2: μ_b = 0)",
        ));
    }
    for key in [
        Key::InitialVelocityX,
        Key::InitialVelocityY,
        Key::InitialVelocityZ,
        Key::VelocityLeft,
        Key::VelocityRight,
        Key::VelocityBack,
        Key::VelocityFront,
        Key::VelocityBottom,
        Key::VelocityTop,
    ] {
        if g.real(key)? != 0.0 {
            return Err(g.error(
                key,
                "only 0 is supported: the gas starts at rest and its boundaries do not move",
            ));
        }
    }
    let pressure = g.real(Key::InitialPressure)?;
    for key in [
        Key::PressureLeft,
        Key::PressureRight,
        Key::PressureBack,
        Key::PressureFront,
        Key::PressureBottom,
        Key::PressureTop,
    ] {
        if g.real(key)? != pressure {
            return Err(g.error(
                key,
                format!(
                    "boundary pressures other than the initial pressure {pressure} Pa are not \
                     supported"
                ),
            ));
        }
    }
    if g.whole(Key::Obstacles, 0)? != 0 {
        return Err(g.error(
            Key::Obstacles,
            "obstacles: their definition in the table is not known; only 0 is supported",
        ));
    }
    Ok(pressure)
}

/// The `[gas]` table and `[die]` of the gas table, with their notes; `secs`
/// turns cycles into seconds. Without a table there is neither, and a
/// `gas` command in the run is an error.
pub(super) fn gas_and_die(
    gas: Option<&FlowData>,
    run: &Timing,
    run_deck: &Deck,
    punch: Option<&PunchWall>,
    secs: &dyn Fn(u64) -> f64,
    notes: &mut CaseNotes,
) -> Result<(Option<GasSpec>, Option<Aabb>), ImportError> {
    let Some(g) = gas else {
        if let Some((_, where_, line, text)) = &run.gas {
            return Err(line_error(
                &run_deck.file,
                *line,
                text,
                format!(
                    "`gas` ({where_}) needs the gas table: give --gas FLOWDATA or put a file named \
                     flowdata beside the deck"
                ),
            ));
        }
        return Ok((None, None));
    };
    let gr = grid(g)?;
    let (enabled, start, note) = match &run.gas {
        Some((cycles, where_, _, _)) => (
            true,
            secs(*cycles),
            format!("`gas` ({where_}) after {cycles} cycles of the run"),
        ),
        None => (
            false,
            0.0,
            "no `gas` command: vacuum (the table still gives the die)".to_string(),
        ),
    };
    notes.table(
        "gas",
        &format!(
            "Gas table {}: its X is x, its Z (vertical) is y and its Y (slab thickness) is z.",
            short(&g.file)
        ),
    );
    notes.value("gas.enabled", note);
    notes.value("gas.start_time", "cycles before `gas` × Δt");
    notes.value(
        "gas.origin",
        format!(
            "xb0, zb0 (lines {}, {}); the slab's yb0 has no counterpart in 2-D",
            g.line(Key::OriginX),
            g.line(Key::OriginZ)
        ),
    );
    notes.value(
        "gas.cells",
        "X and Z fluid cells in bed (Y cells = 1 in 2-D)",
    );
    notes.value(
        "gas.cell_size",
        "xbed / X cells (equal to zbed / Z cells and ybed / Y cells)",
    );
    let faces = gas_faces(g, notes)?;
    gas_notes(g, punch, enabled, notes);
    let spec = GasSpec {
        enabled,
        start_time: start,
        origin: DVec3::new(gr.origin[0], gr.origin[1], 0.0),
        cells: [gr.cells[0] as usize, gr.cells[1] as usize, 1],
        cell_size: gr.h,
        faces,
        viscosity: gr.viscosity,
        temperature: gr.temperature,
        pressure: gr.pressure,
        molar_mass: gr.molar_mass,
        blocked: gr
            .blocked
            .iter()
            .map(|(lo, hi)| Aabb {
                min: DVec3::new(lo[0], lo[1], -1.0),
                max: DVec3::new(hi[0], hi[1], 1.0),
            })
            .collect(),
        coupling_interval: None,
        punch_wall: punch.map(|p| p.index),
    };
    for k in 0..gr.blocked.len() {
        notes.table(
            format!("gas.blocked[{k}]"),
            &format!(
                "grid cells outside the die (X cells {}–{}) below the platform (Z cells up to {}) \
                 are solid",
                gr.die_x.0, gr.die_x.1, gr.die_z.1
            ),
        );
    }
    notes.table(
        "die",
        &format!(
            "the die: X cells {}–{}, Z cells {}–{} of the gas table (lines {}–{})",
            gr.die_x.0,
            gr.die_x.1,
            gr.die_z.0,
            gr.die_z.1,
            g.line(Key::DieXFrom),
            g.line(Key::DieZTo)
        ),
    );
    let die = Aabb {
        min: DVec3::new(gr.die_min[0], gr.die_min[1], -1.0),
        max: DVec3::new(gr.die_max[0], gr.die_max[1], 1.0),
    };
    Ok((Some(spec), Some(die)))
}

/// The six faces' boundaries from the table's cell flags, each with a note.
fn gas_faces(g: &FlowData, notes: &mut CaseNotes) -> Result<[GasBoundary; 6], ImportError> {
    let mut faces = [GasBoundary::Wall; 6];
    for (k, (key, flag)) in [
        ("x_min", Key::FlagLeft),
        ("x_max", Key::FlagRight),
        ("y_min", Key::FlagBottom),
        ("y_max", Key::FlagTop),
        ("z_min", Key::FlagBack),
        ("z_max", Key::FlagFront),
    ]
    .into_iter()
    .enumerate()
    {
        let (kw, meaning) = face(g, flag)?;
        faces[k] = if kw == "outflow" {
            GasBoundary::Outflow
        } else {
            GasBoundary::Wall
        };
        notes.value(
            format!("gas.{key}"),
            format!(
                "{} = {} ({meaning}, line {})",
                flowdata::label(flag).rsplit(", ").next().unwrap_or(""),
                g.whole(flag, 0)?,
                g.line(flag)
            ),
        );
    }
    Ok(faces)
}

/// Where the gas properties come from, what of the table has no
/// counterpart, and the punch.
fn gas_notes(g: &FlowData, punch: Option<&PunchWall>, enabled: bool, notes: &mut CaseNotes) {
    notes.value(
        "gas.viscosity",
        format!("Mhu_gas (line {})", g.line(Key::ShearViscosity)),
    );
    notes.value(
        "gas.temperature",
        format!("TK (line {})", g.line(Key::Temperature)),
    );
    notes.value(
        "gas.pressure",
        format!(
            "initial and boundary pressures (line {})",
            g.line(Key::InitialPressure)
        ),
    );
    notes.value(
        "gas.molar_mass",
        format!("M_gas (line {})", g.line(Key::MolarMass)),
    );
    notes.table(
        "gas",
        &format!(
            "Hydrodynamics model PGF, Newton/ICG iteration limits and tolerances (lines {}–{}): \
             diefill's\ngas solver has its own scheme and tolerances (physics.md §2.2).",
            g.line(Key::NewtonIterations),
            g.line(Key::IcgTolerance)
        ),
    );
    if punch.is_none() && !enabled {
        notes.table(
            "gas",
            &format!(
                "the suction settings (lines {}–{}) act on the gas only: unused in vacuum",
                g.line(Key::Suction),
                g.line(Key::PunchWall)
            ),
        );
    }
    if let Some(p) = punch {
        notes.value(
            "gas.punch_wall",
            format!(
                "`Suction filling? YES`, `Wall number of punch {}` (line {}; 0-based here)",
                p.index + 1,
                g.line(Key::PunchWall)
            ),
        );
    }
}
