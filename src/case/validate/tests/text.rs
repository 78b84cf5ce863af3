use super::*;

// -- TOML-level errors -----------------------------------------------------------

#[test]
fn unknown_key_is_named_with_its_line() {
    let text = TWO_SPHERES.replace("end_time = 1e-4", "end_time = 1e-4\nend_tiem = 2.0");
    let (err, shown) = syntax(&text);
    assert!(
        shown.starts_with("case.toml:5:1: end_tiem: unknown field `end_tiem`"),
        "{shown}"
    );
    assert_eq!(err.field(), Some("end_tiem"));
    // Inside an array of tables the path gives the entry.
    let text = TWO_SPHERES.replace("id = 1\n", "id = 1\ncolour = \"red\"\n");
    let (err, shown) = syntax(&text);
    assert_eq!(err.field(), Some("particles[1].colour"), "{shown}");
    assert!(shown.contains("unknown field `colour`"), "{shown}");
    // Nested tables.
    let text = SLICE_2D.replace("y_max = \"outflow\"", "y_max = \"outflow\"\nfoo = 1");
    let (err, _) = syntax(&text);
    assert_eq!(err.field(), Some("gas.foo"));
}

#[test]
fn wrong_type_and_keyword_errors_name_the_field() {
    let text = TWO_SPHERES.replace(
        "radius = 1e-4\nmaterial = \"glass\"\n\n[output]",
        "radius = \"big\"\nmaterial = \"glass\"\n\n[output]",
    );
    let (err, shown) = syntax(&text);
    assert_eq!(err.field(), Some("particles[1].radius"), "{shown}");
    assert!(shown.contains("invalid type"), "{shown}");
    let text = TWO_SPHERES.replace("kind = \"plane\"", "kind = \"disc\"");
    let (err, shown) = syntax(&text);
    assert_eq!(err.field(), Some("walls[0].kind"), "{shown}");
    assert!(shown.contains("`plane`, `rectangle`"), "{shown}");
    let text = TWO_SPHERES.replace("gravity = [0.0, 0.0, 0.0]", "gravity = [0.0, 0.0]");
    let (err, shown) = syntax(&text);
    assert_eq!(err.field(), Some("gravity"), "{shown}");
    let text = TWO_SPHERES.replace("end_time = 1e-4\n", "");
    let (_, shown) = syntax(&text);
    assert!(shown.contains("missing field `end_time`"), "{shown}");
}

#[test]
fn toml_syntax_errors_name_file_and_line() {
    let text = TWO_SPHERES
        .replace("seed", "")
        .replace("end_time = 1e-4", "end_time = = 1");
    let (err, shown) = syntax(&text);
    assert!(shown.starts_with("case.toml:4:"), "{shown}");
    assert!(matches!(err, CaseError::Syntax { line: Some(4), .. }));
}

#[test]
fn io_errors_name_the_file() {
    let missing = Path::new("/nonexistent/dir/case.toml");
    let err = load_case(missing).unwrap_err();
    assert!(matches!(err, CaseError::Io { .. }));
    assert_eq!(err.file(), missing);
    assert!(
        err.to_string()
            .starts_with("/nonexistent/dir/case.toml: cannot read")
    );
}

#[test]
fn load_case_reads_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("case.toml");
    std::fs::write(&path, SLICE_2D).unwrap();
    assert_eq!(
        load_case(&path).unwrap(),
        parse_case(SLICE_2D, file()).unwrap()
    );
}

// -- writing -------------------------------------------------------------------

#[track_caller]
fn assert_round_trip(case: &Case) {
    let text = case.to_toml();
    let back = parse_case(&text, file()).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(&back, case, "{text}");
    // Writing is a fixed point: the file of the re-read case is the same.
    assert_eq!(back.to_toml(), text);
}

#[test]
fn to_toml_round_trips() {
    assert_round_trip(&parse_case(TWO_SPHERES, file()).unwrap());
    assert_round_trip(&parse_case(SLICE_2D, file()).unwrap());
}

#[test]
fn to_toml_writes_every_default() {
    let text = parse_case(TWO_SPHERES, file()).unwrap().to_toml();
    for key in [
        "time_step_fraction = 0.5",
        "seed = 1",
        "particle_particle = 0.05",
        "particle_wall = 0.1",
        "stop_time = 1e30",
        "remove_at = 1e30",
        "angular_velocity = [0.0, 0.0, 0.0]",
        "trace_interval = 1",
        "sample_interval = 0.0001",
        "checkpoint_interval = 1e-5",
        "snapshot_interval = 0.0",
        "vtk = false",
    ] {
        assert!(text.contains(key), "{key} missing from\n{text}");
    }
    let text = parse_case(SLICE_2D, file()).unwrap().to_toml();
    for key in ["enabled = true", "z_min = \"wall\"", "molar_mass = 0.0288"] {
        assert!(text.contains(key), "{key} missing from\n{text}");
    }
}

#[test]
fn floats_round_trip_bit_for_bit() {
    let mut case = parse_case(TWO_SPHERES, file()).unwrap();
    let awkward = [
        0.1 + 0.2,
        std::f64::consts::PI,
        1e-300,
        5e-324,
        f64::MAX,
        f64::MIN_POSITIVE,
        -0.0,
        123_456_789.123_456_79,
        1.0 / 3.0,
        2.0f64.powi(60),
        f64::from_bits(0x4340_0000_0000_0001),
    ];
    let mut rnd = lcg(99);
    for (k, &v) in awkward.iter().enumerate() {
        case.gravity = DVec3::new(v, -v, rnd() * v);
        case.particles[0].velocity = DVec3::new(rnd(), -rnd() * 1e-7, rnd() * 1e12);
        case.materials[k % 2].density = v.abs().max(1e-300);
        assert_round_trip(&case);
    }
    let text = case.to_toml();
    let back = parse_case(&text, file()).unwrap();
    assert_eq!(back.gravity.x.to_bits(), case.gravity.x.to_bits());
}

#[test]
fn material_names_are_escaped() {
    let mut case = parse_case(TWO_SPHERES, file()).unwrap();
    case.materials[0].name = "glass \"A\" \\ ünïcode\ttab".into();
    assert_round_trip(&case);
}

#[test]
fn large_case_round_trips() {
    let case = validate(&lattice(10, 10, 10, 1e-4), file()).unwrap();
    assert_round_trip(&case);
}
