use super::*;

// -- walls -------------------------------------------------------------

#[test]
fn plane_normal_must_be_non_zero_and_is_normalised() {
    rejects(
        TWO_SPHERES,
        |r| r.walls[0].normal = Some([0.0; 3]),
        "walls[0].normal",
        "must be non-zero",
    );
    let case = accepts(TWO_SPHERES, |r| r.walls[0].normal = Some([0.0, 3.0, 4.0]));
    let WallShape::Plane { normal, .. } = case.walls[0].shape else {
        panic!()
    };
    assert!((normal - DVec3::new(0.0, 0.6, 0.8)).length() < 1e-15);
}

#[test]
fn normalising_is_idempotent() {
    // So that a written case reads back bit for bit.
    let mut state = 0x1234_5678_u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for _ in 0..10_000 {
        let v = DVec3::new(next(), next(), next()) * 1e3 * next();
        let Some(once) = unit(v) else { continue };
        assert_eq!(unit(once), Some(once), "{v}");
    }
    assert_eq!(unit(DVec3::new(1e-300, 0.0, 0.0)), Some(DVec3::X));
    assert_eq!(unit(DVec3::new(0.0, -1e300, 0.0)), Some(DVec3::NEG_Y));
    assert_eq!(unit(DVec3::ZERO), None);
}

#[test]
fn wall_keys_must_match_the_kind() {
    rejects(
        TWO_SPHERES,
        |r| r.walls[0].corner = Some([0.0; 3]),
        "walls[0].corner",
        "not a key of a plane wall; a plane wall takes point, normal",
    );
    rejects(
        TWO_SPHERES,
        |r| r.walls[1].normal = Some([0.0, 0.0, 1.0]),
        "walls[1].normal",
        "a rectangle wall takes corner, edge_a, edge_b",
    );
    rejects(
        SLICE_2D,
        |r| r.walls[0].point = Some([0.0; 3]),
        "walls[0].point",
        "a segment wall takes start, end",
    );
    rejects(
        TWO_SPHERES,
        |r| r.walls[0].normal = None,
        "walls[0].normal",
        "required for a plane wall",
    );
    rejects(
        TWO_SPHERES,
        |r| r.walls[1].edge_b = None,
        "walls[1].edge_b",
        "required for a rectangle wall",
    );
    rejects(
        SLICE_2D,
        |r| r.walls[1].end = None,
        "walls[1].end",
        "required for a segment wall",
    );
}

#[test]
fn segments_only_in_2d_and_rectangles_only_in_3d() {
    rejects(
        TWO_SPHERES,
        |r| {
            r.walls[1].kind = RawWallKind::Segment;
            r.walls[1].corner = None;
            r.walls[1].edge_a = None;
            r.walls[1].edge_b = None;
            r.walls[1].start = Some([0.0, 1.0, 0.0]);
            r.walls[1].end = Some([1.0, 1.0, 0.0]);
        },
        "walls[1].kind",
        "segment walls exist only in 2d",
    );
    rejects(
        SLICE_2D,
        |r| {
            r.walls[0].kind = RawWallKind::Rectangle;
            r.walls[0].start = None;
            r.walls[0].end = None;
            r.walls[0].corner = Some([0.0; 3]);
            r.walls[0].edge_a = Some([1.0, 0.0, 0.0]);
            r.walls[0].edge_b = Some([0.0, 1.0, 0.0]);
        },
        "walls[0].kind",
        "rectangle walls exist only in 3d",
    );
}

#[test]
fn segment_length_must_be_positive() {
    rejects(
        SLICE_2D,
        |r| r.walls[0].end = r.walls[0].start,
        "walls[0].end",
        "segment length must be > 0",
    );
}

#[test]
fn rectangle_edges_non_zero_and_perpendicular() {
    rejects(
        TWO_SPHERES,
        |r| r.walls[1].edge_a = Some([0.0; 3]),
        "walls[1].edge_a",
        "must be non-zero",
    );
    rejects(
        TWO_SPHERES,
        |r| r.walls[1].edge_b = Some([0.0; 3]),
        "walls[1].edge_b",
        "must be non-zero",
    );
    rejects(
        TWO_SPHERES,
        |r| r.walls[1].edge_b = Some([-1e-3, 0.0, 0.0]),
        "walls[1].edge_b",
        "must not be parallel to edge_a",
    );
    let mut r = raw(TWO_SPHERES);
    r.walls[1].edge_b = Some([1e-3, 2e-3, 0.0]);
    assert_eq!(
        validate(&r, file()).unwrap_err().to_string(),
        "case.toml: walls[1].edge_b: rectangle edges must be perpendicular (edge_a · edge_b = 0)"
    );
}

#[test]
fn wall_times_are_ordered() {
    rejects(
        SLICE_2D,
        |r| r.walls[1].stop_time = 0.5e-4,
        "walls[1].stop_time",
        "must be >= start_time (= 0.0001)",
    );
    accepts(SLICE_2D, |r| r.walls[1].stop_time = 1e-4);
    rejects(
        SLICE_2D,
        |r| r.walls[2].remove_at = -1.0,
        "walls[2].remove_at",
        ">= 0",
    );
}

// -- 2-D rules ---------------------------------------------------------------

#[test]
fn z_components_must_be_zero_in_2d() {
    let t = SLICE_2D;
    let msg = "the z component must be 0 in a 2d case";
    rejects(t, |r| r.gravity[2] = -1.0, "gravity", msg);
    rejects(
        t,
        |r| r.particles[2].position[2] = 1e-4,
        "particles[2].position",
        msg,
    );
    rejects(
        t,
        |r| r.particles[0].velocity[2] = 0.1,
        "particles[0].velocity",
        msg,
    );
    rejects(
        t,
        |r| r.walls[0].start = Some([0.0, 0.0, 1e-3]),
        "walls[0].start",
        msg,
    );
    rejects(
        t,
        |r| r.walls[0].end = Some([1e-2, 0.0, 1e-3]),
        "walls[0].end",
        msg,
    );
    rejects(
        t,
        |r| r.walls[2].point = Some([0.0, 1e-2, 1.0]),
        "walls[2].point",
        msg,
    );
    rejects(
        t,
        |r| r.walls[2].normal = Some([0.0, -1.0, 0.1]),
        "walls[2].normal",
        msg,
    );
    rejects(
        t,
        |r| r.walls[1].velocity[2] = 1.0,
        "walls[1].velocity",
        msg,
    );
    // 3-D has no such restriction.
    accepts(TWO_SPHERES, |r| r.particles[0].velocity[2] = 0.5);
}

#[test]
fn angular_velocity_has_only_z_in_2d() {
    for axis in 0..2 {
        rejects(
            SLICE_2D,
            |r| r.particles[1].angular_velocity[axis] = 1.0,
            "particles[1].angular_velocity",
            "only the z component",
        );
    }
    accepts(SLICE_2D, |r| r.particles[1].angular_velocity[2] = -5.0);
    accepts(TWO_SPHERES, |r| {
        r.particles[1].angular_velocity = [1.0, 2.0, 3.0]
    });
}

#[test]
fn periodic_axis_may_not_be_z_in_2d() {
    rejects(
        SLICE_2D,
        |r| r.periodic.as_mut().unwrap().axis = RawAxis::Z,
        "periodic.axis",
        "must be \"x\" or \"y\"",
    );
}

// -- periodic ----------------------------------------------------------------

#[test]
fn periodic_range_is_checked() {
    rejects(
        SLICE_2D,
        |r| r.periodic.as_mut().unwrap().max = 0.0,
        "periodic.max",
        "must be > periodic.min",
    );
    rejects(
        SLICE_2D,
        |r| r.particles[2].position[0] = 1e-2,
        "particles[2].position",
        "x = 0.01 lies outside the periodic range",
    );
    rejects(
        SLICE_2D,
        |r| r.particles[0].position[0] = -1e-9,
        "particles[0].position",
        "outside the periodic range",
    );
    rejects(
        TWO_SPHERES,
        |r| {
            r.periodic = Some(RawPeriodic {
                axis: RawAxis::Z,
                min: -2e-4,
                max: 2e-4,
            })
        },
        "periodic.max",
        "must exceed 4 × the largest radius",
    );
    // Over 4 radii, but not over twice the neighbour cut-off (2 × (the
    // largest diameter + the skin of 0.1 of it) = 4.4 radii).
    let period = |half: f64| {
        move |r: &mut RawCase| {
            r.periodic = Some(RawPeriodic {
                axis: RawAxis::Z,
                min: -half,
                max: half,
            })
        }
    };
    let mut r = raw(TWO_SPHERES);
    period(2.1e-4)(&mut r);
    assert_eq!(
        validate(&r, file()).unwrap_err().to_string(),
        "case.toml: periodic.max: the period (4.2000e-4 m) must exceed twice the neighbour \
         cut-off, i.e. > 4.4000e-4 m"
    );
    accepts(TWO_SPHERES, period(2.3e-4));
}

// -- overlaps ----------------------------------------------------------------

#[test]
fn overlapping_particles_name_both_ids() {
    rejects(
        TWO_SPHERES,
        |r| r.particles[1].position = [-1.5e-4, 0.0, 0.0],
        "particles[1].position",
        "particle id 1 overlaps particle id 0 (particles[0])",
    );
    // Touching, or overlapping within 1e-3 × the smaller radius, is fine.
    accepts(TWO_SPHERES, |r| r.particles[1].position = [0.0, 0.0, 0.0]);
    accepts(TWO_SPHERES, |r| {
        r.particles[1].position = [-0.5e-7, 0.0, 0.0]
    });
    rejects(
        TWO_SPHERES,
        |r| r.particles[1].position = [-1.5e-7, 0.0, 0.0],
        "particles[1].position",
        "overlaps",
    );
}

#[test]
fn overlap_across_the_periodic_boundary_is_found() {
    // id 12 at x = 9.95e-3 (r = 1.5e-4) and a new particle at x = 5e-5
    // are 1e-4 apart through the boundary, not 9.9e-3.
    rejects(
        SLICE_2D,
        |r| {
            let mut p = r.particles[0].clone();
            p.id = 13;
            p.position = [5e-5, 2e-3, 0.0];
            r.particles.push(p);
        },
        "particles[3].position",
        "particle id 13 overlaps particle id 12",
    );
}

fn brute_force_overlap(
    particles: &[ParticleSpec],
    periodic: Option<&Periodic>,
) -> Option<(usize, usize, f64)> {
    for i in 0..particles.len() {
        for j in i + 1..particles.len() {
            if let Some(o) = pair_overlap(&particles[i], &particles[j], periodic) {
                return Some((i, j, o));
            }
        }
    }
    None
}

fn random_particles(n: usize, seed: u64, polydisperse: bool, dim: Dimension) -> Vec<ParticleSpec> {
    let mut rnd = lcg(seed);
    (0..n)
        .map(|i| {
            let radius = if polydisperse && i % 50 == 0 {
                2e-3 * (1.0 + rnd())
            } else {
                1e-4 * (1.0 + rnd())
            };
            let z = if dim == Dimension::Three {
                rnd() * 1e-2
            } else {
                0.0
            };
            ParticleSpec {
                id: i as u64,
                position: DVec3::new(rnd() * 1e-2, rnd() * 1e-2, z),
                velocity: DVec3::ZERO,
                angular_velocity: DVec3::ZERO,
                radius,
                material: 0,
                species: 0,
                band: 0,
            }
        })
        .collect()
}

#[test]
fn grid_overlap_search_agrees_with_brute_force() {
    let periodic = Periodic {
        axis: 1,
        min: 0.0,
        max: 1e-2,
    };
    let mut found = 0;
    for seed in 0..40 {
        for dim in [Dimension::Two, Dimension::Three] {
            for polydisperse in [false, true] {
                for per in [None, Some(&periodic)] {
                    let n = if dim == Dimension::Two { 60 } else { 300 };
                    let ps = random_particles(n, seed, polydisperse, dim);
                    let expected = brute_force_overlap(&ps, per);
                    assert_eq!(first_overlap(&ps, per, dim), expected, "seed {seed}");
                    found += usize::from(expected.is_some());
                }
            }
        }
    }
    assert!(found > 10, "the test should see overlapping samples");
    // And cases without any overlap: well separated.
    let mut ps = random_particles(2, 1, false, Dimension::Three);
    ps[1].position = ps[0].position + DVec3::X * 1.0;
    assert_eq!(first_overlap(&ps, None, Dimension::Three), None);
}

#[test]
fn one_huge_particle_among_many_small_ones() {
    // The cell size follows the median, the big one spans many cells.
    let mut ps = random_particles(2000, 3, false, Dimension::Three);
    for p in &mut ps {
        p.radius = 1e-6;
    }
    ps[1000].radius = 5e-3;
    ps[1000].position = DVec3::splat(5e-3);
    let found = first_overlap(&ps, None, Dimension::Three);
    assert_eq!(found, brute_force_overlap(&ps, None));
    assert!(found.is_some());
}

/// A 200,000-particle touching lattice (periodic in z) validates — the
/// overlap search is a hash grid, not O(N²); its speed is measured by
/// hand (0.2–0.4 s in release here), never asserted.
#[test]
fn large_lattice_validates() {
    let r = 6.5e-5;
    let mut case = lattice(60, 60, 56, r);
    assert!(case.particles.len() >= 200_000);
    let validated = validate(&case, file()).unwrap();
    assert_eq!(validated.particles.len(), case.particles.len());
    // One displaced particle is still found among them.
    case.particles[123_456].position[0] -= 0.01 * r;
    let err = validate(&case, file()).unwrap_err().to_string();
    assert!(err.contains("overlaps"), "{err}");
    assert!(err.contains("123456"), "{err}");
}

// -- particles against walls ---------------------------------------------------

#[test]
fn particle_behind_a_plane_is_rejected() {
    rejects(
        TWO_SPHERES,
        |r| r.particles[0].position = [-2e-4, -2e-3, 0.0],
        "particles[0].position",
        "particle id 0 lies behind plane walls[0]",
    );
}

#[test]
fn particle_overlapping_a_wall_is_rejected() {
    rejects(
        TWO_SPHERES,
        |r| r.particles[0].position = [-2e-4, -0.95e-3, 0.0],
        "particles[0].position",
        "particle id 0 overlaps walls[0] (a plane)",
    );
    // Touching the plane is fine.
    accepts(TWO_SPHERES, |r| {
        r.particles[0].position = [-2e-4, -0.9e-3, 0.0]
    });
    // Rectangle face (lid at z = 1e-3), from either side.
    rejects(
        TWO_SPHERES,
        |r| r.particles[1].position = [2e-4, 0.0, 0.95e-3],
        "particles[1].position",
        "overlaps walls[1] (a rectangle)",
    );
    rejects(
        TWO_SPHERES,
        |r| r.particles[1].position = [2e-4, 0.0, 1.05e-3],
        "particles[1].position",
        "overlaps walls[1] (a rectangle)",
    );
    // Near the rectangle's edge but beyond it: closest point on the edge.
    rejects(
        TWO_SPHERES,
        |r| r.particles[1].position = [1.05e-3, 0.0, 1.05e-3],
        "particles[1].position",
        "overlaps walls[1]",
    );
    accepts(TWO_SPHERES, |r| {
        r.particles[1].position = [1.08e-3, 0.0, 1.08e-3]
    });
    // Segment interior and rounded end.
    rejects(
        SLICE_2D,
        |r| r.particles[0].position = [1e-3, 0.5e-4, 0.0],
        "particles[0].position",
        "particle id 10 overlaps walls[0] (a segment)",
    );
    rejects(
        SLICE_2D,
        |r| r.particles[2].position = [9.95e-3, -1e-4, 0.0],
        "particles[2].position",
        "overlaps walls[0]",
    );
    accepts(SLICE_2D, |r| {
        r.particles[2].position = [9.95e-3, -1.5e-4, 0.0]
    });
}

#[test]
fn walls_removed_at_the_start_are_ignored() {
    // The shutter plane (walls[2]) at y = 1e-2 with normal -y.
    rejects(
        SLICE_2D,
        |r| r.particles[2].position = [5e-3, 1.1e-2, 0.0],
        "particles[2].position",
        "behind plane walls[2]",
    );
    accepts(SLICE_2D, |r| {
        r.particles[2].position = [5e-3, 1.1e-2, 0.0];
        r.walls[2].remove_at = 0.0;
    });
}

#[test]
fn closest_point_on_parallelogram() {
    let (c, a, b) = (DVec3::ZERO, DVec3::X, DVec3::new(0.5, 1.0, 0.0));
    let p = DVec3::new(0.7, 0.5, 2.0);
    assert!((closest_on_parallelogram(p, c, a, b) - DVec3::new(0.7, 0.5, 0.0)).length() < 1e-15);
    let p = DVec3::new(-1.0, -1.0, 0.0);
    assert_eq!(closest_on_parallelogram(p, c, a, b), DVec3::ZERO);
    let p = DVec3::new(0.5, -1.0, 1.0);
    assert!((closest_on_parallelogram(p, c, a, b) - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-15);
}
