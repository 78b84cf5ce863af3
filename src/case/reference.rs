//! The case-file reference (`docs/case-reference.md`, printed by
//! `diefill reference`): every key of both levels with its unit, default,
//! allowed values and meaning.
//!
//! The tables are kept honest by tests beside them: every key that the
//! schema writes out (a fully populated scenario; the explicit cases of
//! every built-in case) must be in the table, every scenario default in the
//! table must be what a minimal scenario resolves to, and the committed
//! `docs/case-reference.md` must equal [`markdown`] — so the reference
//! cannot drift from the code unnoticed.

/// One key of a case file. `path` uses `[]` for the entries of a list
/// (`powder[].diameter`).
#[derive(Debug, Clone, Copy)]
pub struct Field {
    pub path: &'static str,
    pub unit: &'static str,
    /// "required", a value as the resolved case writes it, or how it is derived.
    pub default: &'static str,
    pub allowed: &'static str,
    pub meaning: &'static str,
}

const fn f(
    path: &'static str,
    unit: &'static str,
    default: &'static str,
    allowed: &'static str,
    meaning: &'static str,
) -> Field {
    Field {
        path,
        unit,
        default,
        allowed,
        meaning,
    }
}

/// The scenario level (a file with a top-level `scenario` key).
pub const SCENARIO: &[Field] = &[
    f(
        "scenario",
        "–",
        "required",
        "text",
        "a label: the study or family the case belongs to; marks the file as scenario level",
    ),
    f(
        "dimension",
        "–",
        "required",
        "\"2d\", \"thin-slice\", \"3d\"",
        "2-D discs in the x–y plane; a 3-D slab periodic in z; a 3-D slab with walls front and back",
    ),
    f(
        "thickness",
        "m",
        "required in thin-slice and 3d",
        "> 0, at least 2 largest diameters",
        "slab thickness t (z)",
    ),
    f(
        "seed",
        "–",
        "1",
        "integer ≥ 0",
        "seed of the particle generation (ChaCha8)",
    ),
    f(
        "end_time",
        "s",
        "required",
        "> 0",
        "time limit of the filling stage, from the shutter opening (t = 0)",
    ),
    f(
        "time_step_fraction",
        "–",
        "0.5",
        "(0, 1]",
        "Δt as a fraction of the Rayleigh step of the smallest particle",
    ),
    f("die.width", "m", "required", "> 0", "die opening b0"),
    f("die.depth", "m", "required", "> 0", "die depth"),
    f(
        "shoe.width",
        "m",
        "required",
        "≥ die.width",
        "inner width of the shoe",
    ),
    f(
        "shoe.height",
        "m",
        "2 × bed_height (2.5 × in 3-D), or 2 × width",
        "> 0, must hold the powder",
        "inner height of the shoe = the generation region",
    ),
    f(
        "shoe.bed_height",
        "m",
        "–",
        "> 0",
        "target settled bed height; particle counts follow from it unless every powder gives count",
    ),
    f(
        "shoe.clearance",
        "m",
        "0 (stationary), min(r_max, 0.9 d_min) (moving)",
        "[0, die.depth)",
        "gap between the shoe's side walls and the platform; a moving wall end with no gap crushes the particle caught at the die's far corner",
    ),
    f(
        "shoe.velocity",
        "m/s",
        "0.0",
        "≥ 0",
        "shoe speed v_s, travelling right to left; 0 = stationary shoe over the die with a shutter removed at t = 0",
    ),
    f(
        "filling.mode",
        "–",
        "\"gravity\"",
        "\"gravity\", \"suction\"",
        "gravity filling, or suction: the die floor is a punch that starts level with the opening",
    ),
    f(
        "filling.punch_velocity",
        "m/s",
        "–",
        "> 0, suction only",
        "punch speed v_p downwards; it starts once the shoe covers the die and stops at the die depth",
    ),
    f(
        "air.enabled",
        "–",
        "false",
        "true, false",
        "gas phase on (in air) or off (in vacuum)",
    ),
    f(
        "air.cell_size",
        "m",
        "4 mean diameters",
        "> 0",
        "gas cell size; rounded so that the die width is a whole number of cells",
    ),
    f(
        "air.coupling_interval",
        "DEM steps",
        "automatic",
        "integer ≥ 1",
        "DEM steps per gas step (automatic: from the drag relaxation, advective and viscous limits)",
    ),
    f(
        "powder[].name",
        "–",
        "required",
        "text, unique",
        "species name (also the material name)",
    ),
    f(
        "powder[].diameter",
        "m",
        "–",
        "> 0; this or distribution",
        "monodisperse diameter",
    ),
    f(
        "powder[].distribution.mean",
        "m",
        "required with distribution",
        "in [min, max]",
        "mean of the normal size distribution",
    ),
    f(
        "powder[].distribution.std_dev",
        "m",
        "(max − min)/6",
        "> 0",
        "standard deviation",
    ),
    f(
        "powder[].distribution.min",
        "m",
        "required with distribution",
        "> 0",
        "smallest class diameter",
    ),
    f(
        "powder[].distribution.max",
        "m",
        "required with distribution",
        "≥ min",
        "largest class diameter",
    ),
    f(
        "powder[].distribution.fractions",
        "–",
        "9",
        "integer ≥ 1",
        "number of classes, evenly spaced from min to max, number fractions ∝ the normal density",
    ),
    f(
        "powder[].density",
        "kg/m³",
        "required",
        "> 0",
        "solid density ρ_s",
    ),
    f(
        "powder[].count",
        "–",
        "–",
        "integer ≥ 0",
        "exact number of particles of this species (instead of bed_height)",
    ),
    f(
        "powder[].mass_fraction",
        "–",
        "–",
        "(0, 1]",
        "mass fraction of the species in the bed (with bed_height)",
    ),
    f(
        "powder[].cohesion",
        "–",
        "–",
        "≥ 0",
        "pull-off force as k particle weights: γ = k m g / (3π R*), R* = R/2",
    ),
    f(
        "powder[].surface_energy",
        "J/m²",
        "–",
        "≥ 0",
        "surface energy γ (instead of cohesion)",
    ),
    f(
        "powder[].youngs_modulus",
        "Pa",
        "8700000000.0",
        "> 0",
        "Young's modulus E",
    ),
    f(
        "powder[].poisson_ratio",
        "–",
        "0.3",
        "[0, 0.5)",
        "Poisson's ratio ν",
    ),
    f(
        "powder[].friction",
        "–",
        "0.3",
        "≥ 0",
        "friction coefficient μ (pair value: the smaller)",
    ),
    f(
        "mixture.layout",
        "–",
        "\"random\"",
        "\"random\", \"ordered\", \"bi-column\", \"bi-layer-hl\", \"bi-layer-lh\"",
        "arrangement of two species in the shoe",
    ),
    f(
        "mixture.bands",
        "–",
        "8",
        "integer ≥ 0",
        "horizontal colour bands given to the settled bed",
    ),
    f(
        "walls.youngs_modulus",
        "Pa",
        "210000000000.0",
        "> 0",
        "Young's modulus of every wall",
    ),
    f(
        "walls.poisson_ratio",
        "–",
        "0.29",
        "[0, 0.5)",
        "Poisson's ratio of the walls",
    ),
    f(
        "walls.density",
        "kg/m³",
        "7800.0",
        "> 0",
        "density of the walls",
    ),
    f(
        "walls.friction",
        "–",
        "0.3",
        "≥ 0",
        "friction coefficient of the walls",
    ),
    f(
        "damping.particle_particle",
        "–",
        "0.05",
        "≥ 0",
        "dashpot coefficient β between particles",
    ),
    f(
        "damping.particle_wall",
        "–",
        "0.1",
        "≥ 0",
        "dashpot coefficient β against walls",
    ),
    f(
        "settle.rest_speed",
        "m/s",
        "0.000001",
        "> 0",
        "the bed is at rest when its mean speed is at most this",
    ),
    f(
        "settle.max_time",
        "s",
        "1.0",
        "> 0",
        "cap on the settling time (reported when reached)",
    ),
    f(
        "output.sample_interval",
        "s",
        "0.001",
        "> 0",
        "time between die_mass.csv rows and field samples",
    ),
    f(
        "output.checkpoint_interval",
        "s",
        "end_time / 10",
        "> 0",
        "simulated time between checkpoints",
    ),
    f(
        "output.snapshot_interval",
        "s",
        "0.0",
        "≥ 0 (0 = none)",
        "time between pictures (PNG, VTK, animation frames)",
    ),
    f(
        "output.vtk",
        "–",
        "false",
        "true, false",
        "also write ParaView files",
    ),
];

/// The explicit level (docs/spec/interface.md, "Explicit level: fixed schema").
pub const EXPLICIT: &[Field] = &[
    f(
        "dimension",
        "–",
        "required",
        "\"2d\", \"3d\"",
        "model dimension; in 2d every z component is 0",
    ),
    f(
        "gravity",
        "m/s²",
        "required",
        "3 numbers",
        "gravitational acceleration",
    ),
    f(
        "time_step_fraction",
        "–",
        "0.5",
        "(0, 1]",
        "Δt / Rayleigh step of the smallest particle",
    ),
    f(
        "end_time",
        "s",
        "required",
        "> 0",
        "simulated time of the run (of the filling stage when settling)",
    ),
    f("seed", "–", "1", "integer ≥ 0", "seed of anything random"),
    f(
        "damping.particle_particle",
        "–",
        "0.05",
        "≥ 0",
        "dashpot β between particles",
    ),
    f(
        "damping.particle_wall",
        "–",
        "0.1",
        "≥ 0",
        "dashpot β against walls",
    ),
    f(
        "materials[].name",
        "–",
        "required",
        "text, unique",
        "material name",
    ),
    f("materials[].youngs_modulus", "Pa", "required", "> 0", "E"),
    f(
        "materials[].poisson_ratio",
        "–",
        "required",
        "[0, 0.5)",
        "ν",
    ),
    f("materials[].density", "kg/m³", "required", "> 0", "density"),
    f(
        "materials[].friction",
        "–",
        "required",
        "≥ 0",
        "μ (pair value: the smaller of the two)",
    ),
    f(
        "materials[].surface_energy",
        "J/m²",
        "0",
        "≥ 0",
        "γ (pair value: √(γ1 γ2)); > 0 switches JKR adhesion on",
    ),
    f(
        "walls[].kind",
        "–",
        "required",
        "\"plane\", \"rectangle\" (3d), \"segment\" (2d)",
        "wall shape",
    ),
    f(
        "walls[].point",
        "m",
        "plane: required",
        "3 numbers",
        "a point on the plane",
    ),
    f(
        "walls[].normal",
        "–",
        "plane: required",
        "non-zero",
        "normal towards the particles' side",
    ),
    f(
        "walls[].corner",
        "m",
        "rectangle: required",
        "3 numbers",
        "a corner of the rectangle",
    ),
    f(
        "walls[].edge_a",
        "m",
        "rectangle: required",
        "perpendicular to edge_b",
        "first edge from the corner",
    ),
    f(
        "walls[].edge_b",
        "m",
        "rectangle: required",
        "perpendicular to edge_a",
        "second edge from the corner",
    ),
    f(
        "walls[].start",
        "m",
        "segment: required",
        "3 numbers, z = 0",
        "first end of the segment",
    ),
    f(
        "walls[].end",
        "m",
        "segment: required",
        "3 numbers, z = 0",
        "second end of the segment",
    ),
    f(
        "walls[].material",
        "–",
        "required",
        "a material name",
        "wall material",
    ),
    f(
        "walls[].velocity",
        "m/s",
        "[0, 0, 0]",
        "3 numbers",
        "constant translation velocity",
    ),
    f(
        "walls[].start_time",
        "s",
        "0",
        "≥ 0",
        "the wall moves from this time",
    ),
    f(
        "walls[].stop_time",
        "s",
        "1e30",
        "≥ start_time",
        "the wall stops at this time",
    ),
    f(
        "walls[].remove_at",
        "s",
        "1e30",
        "≥ 0",
        "the wall disappears at this time (a shutter)",
    ),
    f(
        "particles[].id",
        "–",
        "required",
        "integer, unique",
        "global particle id",
    ),
    f(
        "particles[].position",
        "m",
        "required",
        "3 numbers",
        "centre",
    ),
    f(
        "particles[].velocity",
        "m/s",
        "[0, 0, 0]",
        "3 numbers",
        "initial velocity",
    ),
    f(
        "particles[].angular_velocity",
        "rad/s",
        "[0, 0, 0]",
        "3 numbers; 2d: z only",
        "initial spin",
    ),
    f("particles[].radius", "m", "required", "> 0", "radius"),
    f(
        "particles[].material",
        "–",
        "required",
        "a material name",
        "material",
    ),
    f(
        "particles[].species",
        "–",
        "the material name",
        "text",
        "species for the die contents and mixture analysis",
    ),
    f("particles[].band", "–", "0", "integer ≥ 0", "colour band"),
    f(
        "periodic.axis",
        "–",
        "required with [periodic]",
        "\"x\", \"y\", \"z\"",
        "periodic axis",
    ),
    f(
        "periodic.min",
        "m",
        "required with [periodic]",
        "< max",
        "lower end of the period",
    ),
    f(
        "periodic.max",
        "m",
        "required with [periodic]",
        "> min + 2 cut-offs",
        "upper end of the period",
    ),
    f("gas.enabled", "–", "true", "true, false", "gas phase on"),
    f(
        "gas.start_time",
        "s",
        "0",
        "≥ 0",
        "the gas is switched on (at rest) at this time",
    ),
    f(
        "gas.origin",
        "m",
        "required with [gas]",
        "3 numbers",
        "lower corner of the grid",
    ),
    f(
        "gas.cells",
        "–",
        "required with [gas]",
        "3 integers ≥ 1 (2d: z = 1)",
        "cells per axis",
    ),
    f(
        "gas.cell_size",
        "m",
        "required with [gas]",
        "> 0",
        "cubic cell edge",
    ),
    f(
        "gas.x_min",
        "–",
        "\"wall\"",
        "\"wall\", \"outflow\", \"periodic\"",
        "boundary of the grid's x_min face (likewise x_max, y_min, y_max, z_min, z_max)",
    ),
    f(
        "gas.x_max",
        "–",
        "\"wall\"",
        "as x_min",
        "boundary of the x_max face",
    ),
    f(
        "gas.y_min",
        "–",
        "\"wall\"",
        "as x_min",
        "boundary of the y_min face",
    ),
    f(
        "gas.y_max",
        "–",
        "\"wall\"",
        "as x_min",
        "boundary of the y_max face",
    ),
    f(
        "gas.z_min",
        "–",
        "\"wall\"",
        "as x_min",
        "boundary of the z_min face",
    ),
    f(
        "gas.z_max",
        "–",
        "\"wall\"",
        "as x_min",
        "boundary of the z_max face",
    ),
    f(
        "gas.viscosity",
        "Pa s",
        "1.8e-5",
        "> 0",
        "dynamic viscosity μ",
    ),
    f(
        "gas.temperature",
        "K",
        "293",
        "> 0",
        "temperature (ideal gas)",
    ),
    f(
        "gas.pressure",
        "Pa",
        "101325",
        "> 0",
        "pressure p0 at the open boundary",
    ),
    f("gas.molar_mass", "kg/mol", "0.0288", "> 0", "molar mass"),
    f(
        "gas.blocked[].min",
        "m",
        "required",
        "3 numbers",
        "cells whose centres lie in [min, max] are static wall",
    ),
    f(
        "gas.blocked[].max",
        "m",
        "required",
        "≥ min",
        "upper corner of a blocked box",
    ),
    f(
        "gas.coupling_interval",
        "DEM steps",
        "automatic",
        "integer ≥ 1",
        "DEM steps per gas step",
    ),
    f(
        "gas.punch_wall",
        "–",
        "–",
        "a wall index (0-based)",
        "the suction punch: a horizontal wall moving down whose columns get the moving-layer logic",
    ),
    f(
        "die.min",
        "m",
        "–",
        "3 numbers",
        "lower corner of the region that counts as in the die",
    ),
    f(
        "die.max",
        "m",
        "–",
        "≥ min",
        "upper corner of the die region",
    ),
    f(
        "output.trace",
        "–",
        "[]",
        "particle ids",
        "particles written to trace.csv",
    ),
    f(
        "output.trace_interval",
        "steps",
        "1",
        "integer ≥ 1",
        "steps between trace rows",
    ),
    f(
        "output.sample_interval",
        "s",
        "1e-4",
        "> 0",
        "time between die_mass.csv rows",
    ),
    f(
        "output.checkpoint_interval",
        "s",
        "end_time / 10",
        "> 0",
        "simulated time between checkpoints",
    ),
    f(
        "output.snapshot_interval",
        "s",
        "0",
        "≥ 0 (0 = none)",
        "time between pictures",
    ),
    f(
        "output.vtk",
        "–",
        "false",
        "true, false",
        "also write ParaView files",
    ),
    f(
        "settle.rest_speed",
        "m/s",
        "1e-6",
        "> 0",
        "settling ends when the mean speed is at most this",
    ),
    f(
        "settle.max_time",
        "s",
        "1",
        "> 0",
        "cap on the settling time",
    ),
    f(
        "settle.check_interval",
        "s",
        "1e-4",
        "> 0",
        "how often the rest rule is checked",
    ),
    f(
        "settle.bands",
        "–",
        "0",
        "integer ≥ 0",
        "horizontal colour bands given to the settled bed",
    ),
    f(
        "stop.not_before",
        "s",
        "0",
        "≥ 0",
        "the die-complete rule is not checked before this time",
    ),
    f(
        "stop.window",
        "s",
        "0.01",
        "> 0",
        "the die mass grew by less than one particle over this window",
    ),
    f(
        "stop.die_rest_speed",
        "m/s",
        "1e-3",
        "> 0",
        "and the die's particles move slower than this",
    ),
];

fn table(out: &mut String, fields: &[Field]) {
    out.push_str("| key | unit | default | allowed | meaning |\n|---|---|---|---|---|\n");
    for x in fields {
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            x.path,
            x.unit,
            x.default.replace('|', "\\|"),
            x.allowed.replace('|', "\\|"),
            x.meaning.replace('|', "\\|")
        ));
    }
}

/// The reference page.
pub fn markdown() -> String {
    let mut s = String::from(
        "# Case-file reference\n\n\
         Generated by `diefill reference` from the tables in `src/case/reference.rs`; \
         a test checks them against the schema, so this page cannot drift from the code.\n\n\
         Case files are TOML, SI units, and unknown keys are rejected. A case is either a \
         **scenario** (a die fill described in a few lines, recognised by its top-level \
         `scenario` key) or an **explicit** case (materials, walls and particles listed). \
         `diefill preset NAME` prints a scenario, `--explicit` its expansion. Any key can \
         also be set on the command line: `diefill run CASE --set PATH=VALUE`, and varied in \
         a sweep (`docs/sweeps.md`). `[]` marks the entries of a list: `powder[].diameter` is \
         `powder[0].diameter`, `powder[1].diameter`, ….\n\n\
         ## Scenario level\n\n",
    );
    table(&mut s, SCENARIO);
    s.push_str("\n## Explicit level\n\n");
    table(&mut s, EXPLICIT);
    s
}

#[cfg(test)]
mod tests;
