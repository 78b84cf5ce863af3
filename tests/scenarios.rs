//! Die-filling scenarios end to end: the builder against the reference
//! deck, generation statistics, settling, filling, the moving shoe, the
//! suction punch and the thin slice.

use diefill::case::{Case, WallShape};
use diefill::output::summary::Summary;
use diefill::presets;
use diefill::scenario::{Scenario, parse_any, parse_scenario};
use diefill::simulation::{RunOptions, RunOutcome, run};
use std::fs;
use std::path::Path;

fn preset_case(name: &str) -> Case {
    let p = presets::find(name).unwrap();
    parse_any(&p.text, Path::new(name)).unwrap().case
}

/// The preset with its shoe resting on the platform, as in the deck.
fn without_clearance(name: &str) -> Case {
    let p = presets::find(name).unwrap();
    let text = p.text.replace("[shoe]\n", "[shoe]\nclearance = 0.0\n");
    parse_any(&text, Path::new(name)).unwrap().case
}

/// A moving shoe's side walls stop one particle radius above the
/// platform by default (so that the wall end never meets the die's far
/// corner with zero clearance); a stationary shoe rests on it.
#[test]
fn moving_shoe_walls_clear_the_platform_by_a_radius() {
    let wall_bottom = |c: &Case, k: usize| match c.walls[k].shape {
        WallShape::Segment { start, .. } => start.y,
        _ => panic!("wall {k} is not a segment"),
    };
    let moving = preset_case("random-mixture-2d-air");
    for k in [8, 9] {
        assert!((wall_bottom(&moving, k) - (0.009 + 65e-6)).abs() < 1e-12);
    }
    let still = preset_case("stationary-2d-340um-vacuum");
    let top = still.die.unwrap().max.y;
    for k in [8, 9] {
        assert_eq!(wall_bottom(&still, k), top);
    }
}

/// docs/spec/scenarios.md §C: walls, generation region, counts and types, gas grid
/// (the shoe resting on the platform, `shoe.clearance = 0`, as in the deck).
#[test]
fn reference_deck_geometry_is_reproduced_exactly() {
    let case = without_clearance("random-mixture-2d-air");
    let deck: [([f64; 2], [f64; 2]); 11] = [
        ([0.0200, 0.0020], [0.0200, 0.0090]),
        ([0.0270, 0.0020], [0.0270, 0.0090]),
        ([0.0200, 0.0020], [0.0270, 0.0020]),
        ([0.0010, 0.0090], [0.0200, 0.0090]),
        ([0.0270, 0.0090], [0.0440, 0.0090]),
        ([0.0010, 0.0090], [0.0010, 0.0220]),
        ([0.0440, 0.0090], [0.0440, 0.0220]),
        ([0.0010, 0.0220], [0.0440, 0.0220]),
        ([0.0290, 0.0090], [0.0290, 0.0210]),
        ([0.0430, 0.0090], [0.0430, 0.0210]),
        ([0.0290, 0.0210], [0.0430, 0.0210]),
    ];
    assert_eq!(case.walls.len(), 11, "moving shoe: no shutter");
    for (k, (a, b)) in deck.iter().enumerate() {
        let WallShape::Segment { start, end } = case.walls[k].shape else {
            panic!("wall {k} is not a segment")
        };
        for (p, q) in [(start, a), (end, b)] {
            assert!(
                (p.x - q[0]).abs() < 1e-12 && (p.y - q[1]).abs() < 1e-12,
                "wall {}: {p} vs {q:?}",
                k + 1
            );
        }
    }
    let light = case
        .particles
        .iter()
        .filter(|p| case.materials[p.material].density == 400.0)
        .count();
    let heavy = case
        .particles
        .iter()
        .filter(|p| case.materials[p.material].density == 7800.0)
        .count();
    assert_eq!((light, heavy), (3000, 3000));
    for p in &case.particles {
        assert!((p.radius - 65e-6).abs() < 1e-18);
        assert!(p.position.x - p.radius >= 0.029 && p.position.x + p.radius <= 0.043);
        assert!(p.position.y - p.radius >= 0.009 && p.position.y + p.radius <= 0.021);
    }
    let gas = case.gas.as_ref().unwrap();
    assert_eq!(gas.cells, [82, 38, 1]);
    assert!((gas.origin.x - 0.002).abs() < 1e-15 && (gas.origin.y - 0.002).abs() < 1e-15);
    assert!((gas.cell_size - 5e-4).abs() < 1e-18);
    // Die cells: x cells 37–50 (1-based) are open below the platform.
    let x_of = |i: usize| gas.origin.x + (i as f64 - 0.5) * gas.cell_size;
    let blocked = |x: f64, y: f64| {
        gas.blocked
            .iter()
            .any(|b| x >= b.min.x && x < b.max.x && y >= b.min.y && y < b.max.y)
    };
    let y_die = gas.origin.y + 0.5 * gas.cell_size;
    assert!(
        blocked(x_of(36), y_die)
            && !blocked(x_of(37), y_die)
            && !blocked(x_of(50), y_die)
            && blocked(x_of(51), y_die)
    );
    assert!(!blocked(x_of(36), gas.origin.y + 14.5 * gas.cell_size));
}

/// Size distribution: class counts follow the normal weights to within
/// one particle (largest-remainder rounding); a size mixture hits its
/// fines mass fraction to within 1 % absolute; a random mixture is
/// spatially uniform: the light fraction of each shoe half is 0.5 within
/// 4 standard deviations of a binomial draw (σ = √(0.25/n)).
#[test]
fn generation_hits_counts_fractions_and_distributions() {
    let case = preset_case("stationary-2d-polydisperse-130um-vacuum");
    let n = case.particles.len() as f64;
    let (mean, lo, hi) = (130e-6, 50e-6, 210e-6);
    let sd = (hi - lo) / 6.0;
    let classes: Vec<f64> = (0..9).map(|k| lo + k as f64 * (hi - lo) / 8.0).collect();
    let w: Vec<f64> = classes
        .iter()
        .map(|d| (-(d - mean) * (d - mean) / (2.0 * sd * sd)).exp())
        .collect();
    let wt: f64 = w.iter().sum();
    for (d, wk) in classes.iter().zip(&w) {
        let count = case
            .particles
            .iter()
            .filter(|p| (2.0 * p.radius - d).abs() < 1e-12)
            .count() as f64;
        assert!(
            (count - n * wk / wt).abs() <= 1.0,
            "class {d}: {count} vs {}",
            n * wk / wt
        );
    }

    let case = preset_case("size-mixture-thin-slice-vacuum");
    let mass = |name: &str| -> f64 {
        case.particles
            .iter()
            .filter(|p| case.species[p.species] == name)
            .map(|p| case.materials[p.material].density * p.radius.powi(3))
            .sum()
    };
    let x_f = mass("fine") / (mass("fine") + mass("coarse"));
    assert!((x_f - 0.10).abs() < 0.01, "fines fraction {x_f}");

    let case = preset_case("random-mixture-2d-vacuum");
    let mid = 0.036;
    for left in [true, false] {
        let side: Vec<_> = case
            .particles
            .iter()
            .filter(|p| (p.position.x < mid) == left)
            .collect();
        let k = side.len() as f64;
        let light = side
            .iter()
            .filter(|p| case.species[p.species] == "light")
            .count() as f64;
        let sigma = (0.25 / k).sqrt();
        assert!(
            (light / k - 0.5).abs() < 4.0 * sigma,
            "light fraction {} of {k}",
            light / k
        );
    }
}

/// A region that cannot hold the request is an input error naming it.
#[test]
fn overfull_shoe_is_refused() {
    let text = SMALL.replace(
        "bed_height = 4.0e-3",
        "bed_height = 4.0e-3\nheight = 3.0e-3",
    );
    let e = parse_any(&text, Path::new("full.toml"))
        .err()
        .expect("must fail");
    let msg = e.to_string();
    assert!(
        msg.contains("full.toml") && msg.contains("shoe.height") && msg.contains("cannot hold"),
        "{msg}"
    );
}

/// A small stationary-shoe case: die 4 × 4 mm, 1 mm discs.
const SMALL: &str = r#"
scenario = "test"
dimension = "2d"
end_time = 0.4
[die]
width = 4.0e-3
depth = 4.0e-3
[shoe]
width = 8.0e-3
bed_height = 4.0e-3
[[powder]]
name = "mcc"
diameter = 1.0e-3
density = 1500.0
[settle]
max_time = 1.0
"#;

fn run_text(text: &str, dir: &Path) -> Summary {
    let loaded = parse_any(text, Path::new("small.toml")).unwrap();
    let opts = RunOptions {
        out: dir.to_path_buf(),
        bed_cache_off: true,
        ..Default::default()
    };
    match run(&loaded.case, &opts).unwrap() {
        RunOutcome::Finished(s) => *s,
        RunOutcome::Interrupted { .. } => panic!("interrupted"),
    }
}

fn die_rows(dir: &Path) -> Vec<Vec<f64>> {
    fs::read_to_string(dir.join("die_mass.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect()
}

/// Deposition reaches rest (mean speed ≤ 1e-6 m/s without hitting the
/// cap); the fill completes by the stop rule; the die mass never falls by
/// more than two particles' mass; the die ends full (at least 85 % of the
/// settled 2-D packing of its area).
#[test]
fn stationary_fill_settles_completes_and_never_loses_mass() {
    let tmp = tempfile::tempdir().unwrap();
    let s = run_text(SMALL, &tmp.path().join("a"));
    assert_eq!(s.settle_capped, Some(false));
    assert!(s.settle_mean_speed_m_s.unwrap() <= 1e-6);
    assert_eq!(s.stop_reason, "die filling complete (stop rule)");
    let m1 = 1500.0 * std::f64::consts::PI / 6.0 * 1e-9;
    let rows = die_rows(&tmp.path().join("a"));
    let mut peak: f64 = 0.0;
    for r in &rows {
        peak = peak.max(r[1]);
        assert!(
            r[1] >= peak - 2.0 * m1 - 1e-15,
            "die mass fell at t = {}",
            r[0]
        );
    }
    let capacity = 0.80 * 16e-6 / (std::f64::consts::PI * 0.25e-6);
    let count = s.die_particles.unwrap() as f64;
    assert!(
        count >= 0.85 * capacity,
        "{count} particles in the die, capacity ≈ {capacity}"
    );
    assert!(s.fill_time_s.unwrap() > 0.0 && s.mean_mass_flow_kg_s.unwrap() > 0.0);
    // One settled bed, many filling runs: a second run reuses it.
    let beds = tmp.path().join("beds");
    let loaded = parse_any(SMALL, Path::new("small.toml")).unwrap();
    for d in ["b", "c"] {
        let opts = RunOptions {
            out: tmp.path().join(d),
            bed_cache: Some(beds.clone()),
            ..Default::default()
        };
        run(&loaded.case, &opts).unwrap();
    }
    let log = fs::read_to_string(tmp.path().join("c").join("log.txt")).unwrap();
    assert!(log.contains("reusing the settled bed"), "{log}");
    let read = |d: &str| -> Summary {
        serde_json::from_str(&fs::read_to_string(tmp.path().join(d).join("summary.json")).unwrap())
            .unwrap()
    };
    let (sb, sc) = (read("b"), read("c"));
    assert_eq!(sb.state_digest, sc.state_digest);
    assert_eq!(s.state_digest, sc.state_digest);
}

/// The moving shoe carries the bed: while the shoe moves at v_s, the bed's
/// centre of mass moves left by about v_s t (within 25 %: the powder lags
/// and spills into the die), and the shoe walls stop after passing the die.
#[test]
fn moving_shoe_carries_the_bed() {
    let text = SMALL
        .replace("bed_height = 4.0e-3", "bed_height = 4.0e-3\nvelocity = 0.1")
        .replace("end_time = 0.4", "end_time = 0.05");
    let scenario: Scenario = parse_scenario(&text, Path::new("m.toml")).unwrap();
    let case = parse_any(&text, Path::new("m.toml")).unwrap().case;
    assert!(case.walls[8].velocity.x < 0.0 && case.walls[8].stop_time < 1.0);
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("m");
    let mut text_traced = text.clone();
    text_traced.push_str("[output]\nsample_interval = 1.0e-3\n");
    run_text(&text_traced, &dir);
    let settled = diefill::output::checkpoint::load(&dir.join("checkpoints/settled.ckpt")).unwrap();
    let fin = diefill::output::checkpoint::load(&dir.join("checkpoints/final.ckpt")).unwrap();
    let cx = |c: &diefill::output::checkpoint::Checkpoint| match &c.world {
        diefill::output::checkpoint::AnyWorld::Two(w) => {
            w.particles.pos.iter().map(|p| p.x).sum::<f64>() / w.particles.len() as f64
        }
        _ => unreachable!(),
    };
    let moved = cx(&settled) - cx(&fin);
    let expected = scenario.shoe.velocity * 0.05;
    assert!(
        (moved - expected).abs() < 0.25 * expected,
        "bed moved {moved} m, shoe {expected} m"
    );
}

/// A moving shoe passing over a full die leaves its contents there: once
/// the die holds its most particles, it never loses more than one. With the
/// shoe walls resting on the platform (`shoe.clearance = 0`, as in the
/// reference deck) this same case loses 7 of its 15 particles when the
/// trailing wall's lower end reaches the die's far corner and crushes the
/// particle caught there (measured: 15 → 8); the default gap of one
/// particle radius keeps all 16.
#[test]
fn moving_shoe_leaves_a_full_die_full() {
    let text = SMALL
        .replace("bed_height = 4.0e-3", "bed_height = 4.0e-3\nvelocity = 0.1")
        .replace("end_time = 0.4", "end_time = 0.25");
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("m");
    let mut text = text.clone();
    text.push_str("[output]\nsample_interval = 1.0e-3\n");
    run_text(&text, &dir);
    let rows = die_rows(&dir);
    let counts: Vec<f64> = rows.iter().map(|r| r[2]).collect();
    let most = counts.iter().copied().fold(0.0, f64::max);
    let after = counts.iter().position(|&c| c == most).unwrap();
    let least_after = counts[after..]
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert!(most >= 12.0, "the die filled ({most} particles)");
    assert!(
        least_after >= most - 1.0,
        "the die fell from {most} to {least_after} particles after filling"
    );
}

/// Suction: the punch starts at the die opening, moves down at v_p and
/// stops at the die floor depth; the powder follows it into the die.
#[test]
fn suction_punch_moves_and_stops_at_the_die_floor() {
    let text = SMALL
        .replace(
            "[settle]",
            "[filling]\nmode = \"suction\"\npunch_velocity = 0.1\n[settle]",
        )
        .replace("end_time = 0.4", "end_time = 0.1");
    let case = parse_any(&text, Path::new("s.toml")).unwrap().case;
    let punch = &case.walls[2];
    let WallShape::Segment { start, .. } = punch.shape else {
        panic!()
    };
    let top = 0.002 + 0.004;
    assert!(
        (start.y - top).abs() < 1e-15,
        "punch starts at the die opening"
    );
    let travel = punch.velocity.y * (punch.stop_time - punch.start_time);
    assert!(
        (top + travel - 0.002).abs() < 1e-12,
        "punch stops at the floor"
    );
    let tmp = tempfile::tempdir().unwrap();
    let s = run_text(&text, &tmp.path().join("s"));
    assert!(s.die_particles.unwrap() > 5, "{s:?}");
}

/// Thin slice: positions wrap into the slab and two spheres approaching
/// each other across the periodic boundary collide there (elastic head-on
/// impact of equal spheres: the velocities are exchanged, to 1e-3).
#[test]
fn thin_slice_wraps_and_contacts_cross_the_boundary() {
    use diefill::dem::dim::Dim3;
    use diefill::dem::step::Stepper;
    use diefill::dem::world::World;
    let text = r#"
dimension = "3d"
gravity = [0.0, 0.0, 0.0]
end_time = 1.0e-3
time_step_fraction = 0.1
[damping]
particle_particle = 0.0
particle_wall = 0.0
[[materials]]
name = "m"
youngs_modulus = 8.7e9
poisson_ratio = 0.3
density = 1500.0
friction = 0.3
[[particles]]
id = 0
position = [0.0, 0.0, 3.0e-4]
velocity = [0.0, 0.0, -0.1]
radius = 2.5e-4
material = "m"
[[particles]]
id = 1
position = [0.0, 0.0, 2.0e-3]
velocity = [0.0, 0.0, 0.1]
radius = 2.5e-4
material = "m"
[periodic]
axis = "z"
min = 0.0
max = 2.4e-3
"#;
    let case = diefill::case::parse_case(text, Path::new("slice.toml")).unwrap();
    let mut w = World::<Dim3>::from_case(&case);
    let mut st = Stepper::new();
    let steps = (2.0e-3 / w.dt) as usize;
    for _ in 0..steps {
        st.step(&mut w).unwrap();
        for p in &w.particles.pos {
            assert!(p.z >= 0.0 && p.z < 2.4e-3);
        }
    }
    let (va, vb) = (w.particles.vel[0].z, w.particles.vel[1].z);
    assert!(
        (va - 0.1).abs() < 1e-4 && (vb + 0.1).abs() < 1e-4,
        "{va} {vb}"
    );

    // A thin-slice scenario: periodic in z, walls are rectangles through the slab.
    let case = preset_case("thin-slice-130um-vacuum");
    let per = case.periodic.unwrap();
    assert_eq!((per.axis, per.min, per.max), (2, 0.0, 1.5e-3));
    assert!(
        case.particles
            .iter()
            .all(|p| p.position.z >= 0.0 && p.position.z < 1.5e-3)
    );
    assert!(
        case.walls
            .iter()
            .all(|w| matches!(w.shape, WallShape::Rectangle { edge_b, .. } if edge_b.z == 1.5e-3))
    );
}

/// Every built-in case expands and passes the explicit-level checks (what
/// `diefill check` does), in vacuum and in air.
#[test]
fn every_preset_builds_and_validates() {
    let all = presets::entries();
    assert!(all.len() > 60);
    for p in &all {
        let l =
            parse_any(&p.text, Path::new(&p.name)).unwrap_or_else(|e| panic!("{}: {e}", p.name));
        assert!(!l.case.particles.is_empty(), "{}", p.name);
        if p.name.ends_with("-air") {
            assert!(l.case.gas.as_ref().is_some_and(|g| g.enabled), "{}", p.name);
        }
        if p.name.ends_with("-vacuum") {
            assert!(l.case.gas.is_none(), "{}", p.name);
        }
    }
}

/// docs/spec/physics.md §1.5: results must not depend on the gas step within a
/// stated tolerance. A short die fill in air (2-D, 100 µm, die 2 × 1.5 mm,
/// about 1000 particles) run with the automatic coupling interval n and
/// with n/2 (one settled bed): the die mass at the end time (about 110
/// particles in the die, so one particle is 0.9 %) differs by less than
/// 2 % (measured: 0.9 %, one particle).
#[test]
fn die_mass_in_air_does_not_depend_on_the_coupling_interval() {
    let text = |interval: Option<u64>| {
        format!(
            r#"
scenario = "coupling interval"
dimension = "2d"
end_time = 0.025
[die]
width = 2.0e-3
depth = 1.5e-3
[shoe]
width = 4.0e-3
bed_height = 2.5e-3
[[powder]]
name = "mcc"
diameter = 1.0e-4
density = 1500.0
[air]
enabled = true
{}
[settle]
max_time = 0.2
[output]
sample_interval = 1.0e-3
"#,
            interval
                .map(|n| format!("coupling_interval = {n}"))
                .unwrap_or_default()
        )
    };
    let tmp = tempfile::tempdir().unwrap();
    let beds = tmp.path().join("beds");
    let go = |t: &str, d: &str| {
        let loaded = parse_any(t, Path::new("interval.toml")).unwrap();
        let opts = RunOptions {
            out: tmp.path().join(d),
            bed_cache: Some(beds.clone()),
            ..Default::default()
        };
        match run(&loaded.case, &opts).unwrap() {
            RunOutcome::Finished(s) => s,
            RunOutcome::Interrupted { .. } => panic!("interrupted"),
        }
    };
    let a = go(&text(None), "auto");
    let n = a.gas_coupling_interval.unwrap();
    assert!(n >= 2, "automatic interval {n}");
    let b = go(&text(Some(n / 2)), "half");
    let ma = die_rows(&tmp.path().join("auto")).last().unwrap()[1];
    let mb = die_rows(&tmp.path().join("half")).last().unwrap()[1];
    let full = a.die_particles.unwrap() as f64;
    println!(
        "coupling interval {n}: die mass {ma:.4e} kg ({full} particles); {}: {mb:.4e} kg; difference {:.2} %",
        n / 2,
        (mb / ma - 1.0) * 100.0
    );
    assert!(full >= 100.0, "too little in the die to compare: {full}");
    assert!((mb / ma - 1.0).abs() < 0.02, "{ma} vs {mb}");
    assert_eq!(b.gas_coupling_interval, Some(n / 2));
}
