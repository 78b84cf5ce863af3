use super::*;

// -- numbers must be finite ---------------------------------------------

#[test]
fn non_finite_numbers_are_rejected() {
    let t = TWO_SPHERES;
    rejects(t, |r| r.gravity[1] = f64::NAN, "gravity", "finite");
    rejects(t, |r| r.end_time = f64::INFINITY, "end_time", "finite");
    rejects(
        t,
        |r| r.time_step_fraction = f64::NAN,
        "time_step_fraction",
        "finite",
    );
    rejects(
        t,
        |r| r.materials[1].youngs_modulus = f64::INFINITY,
        "materials[1].youngs_modulus",
        "finite",
    );
    rejects(
        t,
        |r| r.particles[1].position[0] = f64::NEG_INFINITY,
        "particles[1].position",
        "finite",
    );
    rejects(
        t,
        |r| r.particles[0].angular_velocity[2] = f64::NAN,
        "particles[0].angular_velocity",
        "finite",
    );
    rejects(
        t,
        |r| r.walls[0].velocity[0] = f64::NAN,
        "walls[0].velocity",
        "finite",
    );
    rejects(
        t,
        |r| r.walls[1].stop_time = f64::NAN,
        "walls[1].stop_time",
        "finite",
    );
    // TOML itself can spell these.
    let text = TWO_SPHERES.replace("end_time = 1e-4", "end_time = nan");
    let err = parse_case(&text, file()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "case.toml: end_time = nan: must be a finite number"
    );
}

// -- top level and damping -----------------------------------------------

#[test]
fn time_step_fraction_must_be_in_0_1() {
    for bad in [0.0, -0.1, 1.5] {
        rejects(
            TWO_SPHERES,
            |r| r.time_step_fraction = bad,
            "time_step_fraction",
            "must be in (0, 1]",
        );
    }
    accepts(TWO_SPHERES, |r| r.time_step_fraction = 1.0);
}

#[test]
fn end_time_must_be_positive() {
    rejects(TWO_SPHERES, |r| r.end_time = 0.0, "end_time", "must be > 0");
}

#[test]
fn damping_must_be_in_0_1() {
    rejects(
        TWO_SPHERES,
        |r| r.damping.particle_particle = -0.01,
        "damping.particle_particle",
        "[0, 1]",
    );
    rejects(
        TWO_SPHERES,
        |r| r.damping.particle_wall = 1.01,
        "damping.particle_wall",
        "[0, 1]",
    );
    accepts(TWO_SPHERES, |r| {
        r.damping.particle_particle = 0.0;
        r.damping.particle_wall = 1.0;
    });
}

// -- materials -------------------------------------------------------------

#[test]
fn materials_are_checked() {
    let t = TWO_SPHERES;
    rejects(t, |r| r.materials.clear(), "materials", "at least one");
    rejects(
        t,
        |r| r.materials[0].name.clear(),
        "materials[0].name",
        "must not be empty",
    );
    rejects(
        t,
        |r| r.materials[1].name = "glass".into(),
        "materials[1].name",
        "duplicate: materials[0]",
    );
    rejects(
        t,
        |r| r.materials[0].youngs_modulus = 0.0,
        "materials[0].youngs_modulus",
        "must be > 0 (Pa)",
    );
    for bad in [0.5, -0.1, 0.7] {
        rejects(
            t,
            |r| r.materials[1].poisson_ratio = bad,
            "materials[1].poisson_ratio",
            "0 <= poisson_ratio < 0.5",
        );
    }
    accepts(t, |r| r.materials[1].poisson_ratio = 0.0);
    rejects(
        t,
        |r| r.materials[0].density = -1.0,
        "materials[0].density",
        "must be > 0",
    );
    rejects(
        t,
        |r| r.materials[0].friction = -0.1,
        "materials[0].friction",
        "must be >= 0",
    );
    rejects(
        t,
        |r| r.materials[0].surface_energy = -1e-3,
        "materials[0].surface_energy",
        "must be >= 0 (J/m²)",
    );
    accepts(t, |r| r.materials[0].friction = 0.0);
    // As documented (reference: "≥ 0"): a wall that started moving
    // before t = 0 would start the run displaced.
    rejects(
        t,
        |r| r.walls[1].start_time = -1e-5,
        "walls[1].start_time",
        "must be >= 0 (seconds)",
    );
    accepts(t, |r| r.walls[1].start_time = 0.0);
}

#[test]
fn unknown_material_lists_known_names() {
    rejects(
        TWO_SPHERES,
        |r| r.particles[1].material = "sand".into(),
        "particles[1].material",
        r#"unknown material; known materials: "glass", "steel""#,
    );
    rejects(
        TWO_SPHERES,
        |r| r.walls[1].material = "sand".into(),
        "walls[1].material",
        "known materials",
    );
}

// -- particles -------------------------------------------------------------

#[test]
fn radius_error_message_has_the_documented_shape() {
    let mut r = raw(TWO_SPHERES);
    r.particles[1].radius = -1e-5;
    let err = validate(&r, file()).unwrap_err();
    assert_eq!(
        err.to_string(),
        "case.toml: particles[1].radius = -1e-5: must be > 0 (metres)"
    );
    rejects(
        TWO_SPHERES,
        |r| r.particles[0].radius = 0.0,
        "particles[0].radius",
        "> 0",
    );
}

#[test]
fn at_least_one_particle() {
    rejects(
        TWO_SPHERES,
        |r| r.particles.clear(),
        "particles",
        "at least one",
    );
}

#[test]
fn particle_ids_are_unique() {
    rejects(
        TWO_SPHERES,
        |r| r.particles[1].id = 0,
        "particles[1].id",
        "duplicate: particles[0]",
    );
}

// -- output --------------------------------------------------------------------

#[test]
fn output_settings_are_checked() {
    let t = TWO_SPHERES;
    rejects(
        t,
        |r| r.output.trace = vec![0, 5],
        "output.trace[1]",
        "no particle has this id",
    );
    rejects(
        t,
        |r| r.output.trace = vec![1, 1],
        "output.trace[1]",
        "already listed",
    );
    rejects(
        t,
        |r| r.output.trace_interval = 0,
        "output.trace_interval",
        ">= 1",
    );
    rejects(
        t,
        |r| r.output.sample_interval = 0.0,
        "output.sample_interval",
        "> 0",
    );
    rejects(
        t,
        |r| r.output.checkpoint_interval = Some(0.0),
        "output.checkpoint_interval",
        "> 0",
    );
    rejects(
        t,
        |r| r.output.snapshot_interval = -1e-3,
        "output.snapshot_interval",
        ">= 0",
    );
    let case = accepts(t, |r| {
        r.output.checkpoint_interval = Some(2e-5);
        r.output.snapshot_interval = 1e-5;
    });
    assert_eq!(case.output.checkpoint_interval, 2e-5);
    assert_eq!(case.output.snapshot_interval, 1e-5);
}

// -- gas and die ------------------------------------------------------------------

#[test]
fn gas_grid_is_checked() {
    let t = SLICE_2D;
    fn gas(r: &mut RawCase) -> &mut RawGas {
        r.gas.as_mut().unwrap()
    }
    rejects(
        t,
        |r| gas(r).cells = [20, 0, 1],
        "gas.cells",
        "must be >= 1 (y is 0)",
    );
    rejects(
        t,
        |r| gas(r).cells = [20, 10, 2],
        "gas.cells",
        "z count must be 1 in a 2d case",
    );
    rejects(t, |r| gas(r).cell_size = 0.0, "gas.cell_size", "> 0");
    rejects(t, |r| gas(r).origin[0] = f64::NAN, "gas.origin", "finite");
    rejects(
        t,
        |r| gas(r).start_time = f64::NAN,
        "gas.start_time",
        "finite",
    );
    rejects(
        t,
        |r| gas(r).start_time = -1e-4,
        "gas.start_time",
        "must be >= 0 (seconds)",
    );
    rejects(
        t,
        |r| gas(r).x_max = RawGasBoundary::Wall,
        "gas.x_max",
        "must be \"periodic\" because gas.x_min is",
    );
    rejects(
        t,
        |r| gas(r).z_min = RawGasBoundary::Periodic,
        "gas.z_max",
        "periodic faces come in pairs",
    );
    rejects(t, |r| gas(r).viscosity = 0.0, "gas.viscosity", "> 0");
    rejects(t, |r| gas(r).temperature = -1.0, "gas.temperature", "> 0");
    rejects(t, |r| gas(r).pressure = 0.0, "gas.pressure", "> 0");
    rejects(t, |r| gas(r).molar_mass = 0.0, "gas.molar_mass", "> 0");
    rejects(
        t,
        |r| gas(r).blocked[0].max[1] = 0.0,
        "gas.blocked[0].max",
        "y is not",
    );
    accepts(TWO_SPHERES, |r| {
        let mut g = raw(SLICE_2D).gas.unwrap();
        g.cells = [4, 4, 4];
        g.z_min = RawGasBoundary::Outflow;
        r.gas = Some(g);
    });
}

#[test]
fn die_box_is_checked() {
    rejects(
        SLICE_2D,
        |r| r.die.as_mut().unwrap().min[2] = 1.0,
        "die.max",
        "z is not",
    );
    rejects(
        SLICE_2D,
        |r| r.die.as_mut().unwrap().min[0] = f64::NAN,
        "die.min",
        "finite",
    );
}
