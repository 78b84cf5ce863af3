//! `diefill import` and `diefill run DECK`: the reference decks of the
//! original program (tests/decks, copied from the reference study's
//! example decks) against the geometry of docs/spec/scenarios.md §C, shortened runs
//! of the imported case, and the errors of malformed decks.

use diefill::case::{Case, GasSpec, WallShape, parse_case};
use diefill::dem::timestep::rayleigh_step;
use diefill::import::{Sources, import};
use diefill::presets;
use diefill::scenario::parse_any;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn decks() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/decks")
}

fn diefill() -> Command {
    Command::new(env!("CARGO_BIN_EXE_diefill"))
}

fn imported() -> Case {
    let src = Sources {
        particles: decks().join("particles.deck"),
        filling: Some(decks().join("filling.deck")),
        gas: None,
    };
    let text = import(&src).unwrap();
    parse_case(&text, Path::new("case.toml")).unwrap()
}

/// docs/spec/scenarios.md §C, "Reference deck geometry": the eleven walls in deck
/// order (die left, right, floor; platforms; covers; lid; shoe left, right,
/// top), as segments (x1, y1) – (x2, y2).
const DECK_WALLS: [([f64; 2], [f64; 2]); 11] = [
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

fn segment(case: &Case, k: usize) -> ([f64; 2], [f64; 2]) {
    let WallShape::Segment { start, end } = case.walls[k].shape else {
        panic!("wall {k} is not a segment")
    };
    assert_eq!((start.z, end.z), (0.0, 0.0), "2-D walls lie at z = 0");
    ([start.x, start.y], [end.x, end.y])
}

fn close(a: ([f64; 2], [f64; 2]), b: ([f64; 2], [f64; 2])) -> bool {
    let d = [
        a.0[0] - b.0[0],
        a.0[1] - b.0[1],
        a.1[0] - b.1[0],
        a.1[1] - b.1[1],
    ];
    d.iter().all(|x| x.abs() < 1e-12)
}

/// Whether the gas cell (i, j) (0-based) is blocked.
fn blocked(g: &GasSpec, i: usize, j: usize) -> bool {
    let x = g.origin.x + (i as f64 + 0.5) * g.cell_size;
    let y = g.origin.y + (j as f64 + 0.5) * g.cell_size;
    g.blocked
        .iter()
        .any(|b| x >= b.min.x && x < b.max.x && y >= b.min.y && y < b.max.y && b.min.z <= 0.0)
}

/// The reference decks import to the geometry of docs/spec/scenarios.md §C: the
/// eleven walls as the particles deck defines them (the settling form;
/// walls 3, 9–11, which filling.deck alters, as their settling copies
/// removed at t = 0), 3000 + 3000 particles of 130 µm of types 1 (400
/// kg/m³) and 2 (7800 kg/m³) inside the generation box x 0.029–0.043, y
/// 0.009–0.021, the 82 × 38 gas grid of 0.5 mm cells from (0.002, 0.002)
/// with walls left, right and bottom and outflow on top, and die cells X
/// 37–50, Z 1–14 (flowdata) open below the platform. The scenario builder's
/// preset of the same study (random-mixture-2d-air, checked against §C in
/// tests/scenarios.rs) must block exactly the same gas cells and have the
/// same die box. The filling forms follow filling.deck (shoe at −0.07 m/s,
/// wall 3 a punch at y = 0.0089999 moving at −0.15 m/s) and flowdata
/// (suction with wall 3 as the punch). Cycles are converted with Δt = frac ×
/// Rayleigh step of the lightest (smallest-step) particle, docs/spec/physics.md §1.5.
#[test]
fn reference_decks_import_to_the_geometry_of_scenarios_c() {
    let case = imported();
    let settle = case
        .settle
        .as_ref()
        .expect("cyc before save: a settling stage");
    assert_eq!(settle.absent_walls, vec![2, 8, 9, 10]);
    assert_eq!(case.walls.len(), 15);
    // Settling form of deck wall k: its settling copy when altered.
    for (k, deck) in DECK_WALLS.iter().enumerate() {
        let idx = match settle.absent_walls.iter().position(|&a| a == k) {
            Some(n) => {
                let copy = 11 + n;
                assert_eq!(case.walls[copy].remove_at, 0.0, "copy of wall {}", k + 1);
                copy
            }
            None => {
                assert_eq!(case.walls[k].velocity.length(), 0.0);
                k
            }
        };
        assert!(
            close(segment(&case, idx), *deck),
            "wall {}: {:?} vs {deck:?}",
            k + 1,
            segment(&case, idx)
        );
    }
    // Filling forms (filling.deck lines 6–9).
    for k in [8, 9, 10] {
        assert_eq!(case.walls[k].velocity.to_array(), [-0.07, 0.0, 0.0]);
        assert_eq!(case.walls[k].start_time, 0.0);
    }
    assert!(close(
        segment(&case, 10),
        ([0.028999, 0.018], [0.043001, 0.018])
    ));
    assert!(close(
        segment(&case, 2),
        ([0.02, 0.0089999], [0.027, 0.0089999])
    ));
    assert_eq!(case.walls[2].velocity.to_array(), [0.0, -0.15, 0.0]);
    // The punch stops where the die cells end (y = 0.002).
    let stop = case.walls[2].stop_time;
    assert!((0.0089999 - 0.15 * stop - 0.002).abs() < 1e-12, "{stop}");

    // Particles: counts, types, size, generation box.
    let count = |rho: f64| {
        case.particles
            .iter()
            .filter(|p| case.materials[p.material].density == rho)
            .count()
    };
    assert_eq!((count(400.0), count(7800.0)), (3000, 3000));
    assert_eq!(case.particles.len(), 6000);
    for p in &case.particles {
        assert!((p.radius - 65e-6).abs() < 1e-18);
        assert_eq!(p.position.z, 0.0);
        assert!(p.position.x - p.radius >= 0.029 && p.position.x + p.radius <= 0.043);
        assert!(p.position.y - p.radius >= 0.009 && p.position.y + p.radius <= 0.021);
    }
    let wall = &case.materials[case.walls[0].material];
    assert_eq!(
        (wall.youngs_modulus, wall.poisson_ratio, wall.density),
        (210e9, 0.29, 7900.0)
    );
    assert_eq!(
        (case.damping.particle_particle, case.damping.particle_wall),
        (0.05, 0.10)
    );
    assert_eq!(case.gravity.to_array(), [0.0, -9.81, 0.0]);

    // Time: 100000 cycles each for settling and filling.
    let dt = 0.5 * rayleigh_step(65e-6, 400.0, 8.7e9, 0.3);
    assert!((case.end_time / dt - 100_000.0).abs() < 1e-6);
    assert!((settle.max_time / dt - 100_000.0).abs() < 1e-6);

    // Gas grid and die cells.
    let g = case.gas.as_ref().unwrap();
    assert!(g.enabled && g.start_time == 0.0);
    assert_eq!(g.cells, [82, 38, 1]);
    assert!((g.origin.x - 0.002).abs() < 1e-15 && (g.origin.y - 0.002).abs() < 1e-15);
    assert!((g.cell_size - 5e-4).abs() < 1e-18);
    use diefill::case::GasBoundary::{Outflow, Wall};
    assert_eq!(&g.faces[..4], &[Wall, Wall, Wall, Outflow]);
    assert_eq!(g.punch_wall, Some(2));
    for j in 0..38 {
        for i in 0..82 {
            // 1-based X cells 37–50 and Z cells 1–14 are the die.
            let solid = j < 14 && !(36..50).contains(&i);
            assert_eq!(blocked(g, i, j), solid, "cell ({}, {})", i + 1, j + 1);
        }
    }
    let die = case.die.unwrap();
    assert!((die.min.x - 0.020).abs() < 1e-12 && (die.max.x - 0.027).abs() < 1e-12);
    assert!((die.min.y - 0.002).abs() < 1e-12 && (die.max.y - 0.009).abs() < 1e-12);

    // The scenario builder's version of the same study agrees (with its
    // shoe resting on the platform as in the deck: shoe.clearance = 0).
    let p = presets::find("random-mixture-2d-air").unwrap();
    let text = p.text.replace("[shoe]\n", "[shoe]\nclearance = 0.0\n");
    let preset = parse_any(&text, Path::new("preset")).unwrap().case;
    let pg = preset.gas.as_ref().unwrap();
    assert_eq!(pg.cells, g.cells);
    for j in 0..38 {
        for i in 0..82 {
            assert_eq!(blocked(pg, i, j), blocked(g, i, j), "cell ({i}, {j})");
        }
    }
    let pd = preset.die.unwrap();
    assert!((pd.min.x - die.min.x).abs() < 1e-12 && (pd.max.y - die.max.y).abs() < 1e-12);
    for (k, deck) in DECK_WALLS.iter().enumerate() {
        assert!(close(segment(&preset, k), *deck));
    }
}

/// Copies of the reference decks in `dir` with every `cyc 50000` made
/// `cyc {cycles}`; `air = false` leaves out the filling deck's `gas`.
fn short_decks(dir: &Path, cycles: u64, air: bool) {
    for name in ["particles.deck", "filling.deck", "flowdata"] {
        let text = fs::read_to_string(decks().join(name)).unwrap();
        let mut text = text.replace("cyc 50000", &format!("cyc {cycles}"));
        if !air {
            text = text.replace("\ngas\n", "\n");
        }
        fs::write(dir.join(name), text).unwrap();
    }
}

fn run_deck(dir: &Path, out: &Path) -> Output {
    diefill()
        .args([
            "run",
            dir.join("particles.deck").to_str().unwrap(),
            "--filling",
            dir.join("filling.deck").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-bed-cache",
        ])
        .output()
        .unwrap()
}

/// `diefill run particles.deck --filling filling.deck` imports in memory
/// and runs; with 2 × 60 cycles per stage (the decks' 2 × 50000 shortened)
/// the run settles for exactly 120 steps (the bed is not at rest so soon:
/// the cycles are the cap) and fills for 120 steps, in vacuum (no `gas`
/// command: no gas cells) and in air (`gas`: the 82 × 38 grid of
/// flowdata, found beside the deck). The run directory's resolved case
/// keeps the walls absent while settling; that they really are absent shows
/// in the settling speed: the loose bed (no contacts) falls freely, mean
/// speed g t, whereas the filling form of the shoe lid (y = 0.018, inside
/// the bed) would kick the particles it cuts to m/s speeds.
#[test]
fn shortened_imported_run_completes_in_vacuum_and_in_air() {
    let tmp = tempfile::tempdir().unwrap();
    for air in [false, true] {
        let dir = tmp.path().join(if air { "air" } else { "vacuum" });
        fs::create_dir_all(&dir).unwrap();
        short_decks(&dir, 60, air);
        let out = dir.join("run");
        let o = run_deck(&dir, &out);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["steps"], 120, "{s}");
        assert_eq!(s["settle_steps"], 120, "{s}");
        assert_eq!(s["settle_capped"], true);
        let free_fall = 9.81 * s["settle_time_s"].as_f64().unwrap();
        let v = s["settle_mean_speed_m_s"].as_f64().unwrap();
        assert!(
            v > 0.5 * free_fall && v < 2.0 * free_fall,
            "{v} vs g t = {free_fall}"
        );
        assert_eq!(s["particles"], 6000);
        assert_eq!(s["gas_cells"], if air { 82 * 38 } else { 0 }, "{s}");
        let resolved = fs::read_to_string(out.join("case.toml")).unwrap();
        assert!(
            resolved.contains("absent_walls = [2, 8, 9, 10]"),
            "{resolved}"
        );
    }
}

/// What `diefill import` prints is a case file `diefill check` accepts
/// (docs/spec/interface.md: import output is accepted by check and run).
#[test]
fn import_prints_a_case_that_check_accepts() {
    let tmp = tempfile::tempdir().unwrap();
    let o = diefill()
        .current_dir(decks())
        .args(["import", "particles.deck", "--filling", "filling.deck"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let case = tmp.path().join("case.toml");
    fs::write(&case, &o.stdout).unwrap();
    let c = diefill()
        .args(["check", case.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));
    let shown = String::from_utf8_lossy(&c.stdout);
    assert!(
        shown.contains("6000") && shown.contains("82 × 38 × 1"),
        "{shown}"
    );
}

/// Malformed decks are input errors (exit code 2, docs/spec/interface.md) with one
/// message naming file, line and the command as written, and nothing on
/// stdout; `run` on such a deck writes no run directory. The cases: a bad
/// `fp(...)` (five numbers), an unknown wall number in `awall`, a filling
/// deck without `restart`, a `restart` of a state the particles deck does
/// not save, and an unknown command.
#[test]
fn malformed_decks_exit_2_naming_file_line_and_command() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [(&str, &str, &str, &[&str]); 5] = [
        (
            "particles.deck",
            "dwall fp(0.0200 0.0020 0.000325 0.0200 0.0090 0.000325) vel(0.0 0.0 0.0) mat(3)",
            "dwall fp(0.0200 0.0020 0.000325 0.0200 0.0090) vel(0.0 0.0 0.0) mat(3)",
            &[
                "particles.deck:23: `dwall fp(0.0200 0.0020 0.000325 0.0200 0.0090)",
                "six numbers",
            ],
        ),
        (
            "filling.deck",
            "awall 9 ",
            "awall 19 ",
            &[
                "filling.deck:6: `awall 19 fp(",
                "unknown wall number 19",
                "walls 1–11",
            ],
        ),
        (
            "filling.deck",
            "restart GEN\n",
            "",
            &["filling.deck:1: `frac 0.5`", "missing `restart NAME`"],
        ),
        (
            "filling.deck",
            "restart GEN",
            "restart GEN2",
            &[
                "filling.deck:1: `restart GEN2`",
                "no state 'GEN2' is saved by particles.deck (it saves: GEN)",
            ],
        ),
        (
            "particles.deck",
            "frac 0.5",
            "frac 0.5\nwobble 3",
            &["particles.deck:39: `wobble 3`", "unknown command 'wobble'"],
        ),
    ];
    for (k, (file, from, to, needles)) in cases.iter().enumerate() {
        let dir = tmp.path().join(format!("case{k}"));
        fs::create_dir_all(&dir).unwrap();
        short_decks(&dir, 10, true);
        let path = dir.join(file);
        let text = fs::read_to_string(&path).unwrap();
        assert!(text.contains(from), "{from}");
        fs::write(&path, text.replacen(from, to, 1)).unwrap();
        let o = diefill()
            .current_dir(&dir)
            .args(["import", "particles.deck", "--filling", "filling.deck"])
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{file}: {to}");
        assert!(o.stdout.is_empty());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.lines().count(), 1, "{err}");
        for n in *needles {
            assert!(err.contains(n), "{err:?} lacks {n:?}");
        }
        let out = dir.join("run");
        let r = run_deck(&dir, &out);
        assert_eq!(r.status.code(), Some(2));
        assert!(!out.exists());
    }
}

/// SHA-256 of a text, hex.
fn sha256(text: &str) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The resolved case (`Case::to_toml`, what a run stores as case.toml) of
/// each import of the reference decks is pinned: how the importer writes
/// its text (layout, comments) may change, the case that text describes
/// must not. The imports: both decks with flowdata beside them (air), the
/// particles deck alone (with and without a gas table beside it), the gas
/// table given explicitly, and the tests' shortened decks in vacuum and in
/// air.
#[test]
fn imported_decks_resolve_to_the_pinned_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let alone = tmp.path().join("alone");
    fs::create_dir_all(&alone).unwrap();
    fs::copy(decks().join("particles.deck"), alone.join("particles.deck")).unwrap();
    let short: Vec<PathBuf> = [false, true]
        .into_iter()
        .map(|air| {
            let dir = tmp.path().join(if air { "air" } else { "vacuum" });
            fs::create_dir_all(&dir).unwrap();
            short_decks(&dir, 60, air);
            dir
        })
        .collect();
    let both = |dir: &Path, gas: Option<PathBuf>| Sources {
        particles: dir.join("particles.deck"),
        filling: Some(dir.join("filling.deck")),
        gas,
    };
    let imports = [
        (
            "both decks, flowdata beside",
            both(&decks(), None),
            "e6bba0ecc66bf79ff5e63a49a9a506e677f9124ee80c394888fab80124fe18ed",
        ),
        (
            "particles deck alone, flowdata beside",
            Sources {
                particles: decks().join("particles.deck"),
                filling: None,
                gas: None,
            },
            "789fbc857667fe59a82e4582498726fb4008176128490ed70ad67ba2677560d1",
        ),
        (
            "particles deck alone, no gas table",
            Sources {
                particles: alone.join("particles.deck"),
                filling: None,
                gas: None,
            },
            "313405b65f2cf0e82f890352568b24d6adb86cf9e4fa77022a03057131b1d630",
        ),
        (
            "both decks, --gas flowdata",
            both(&decks(), Some(decks().join("flowdata"))),
            "e6bba0ecc66bf79ff5e63a49a9a506e677f9124ee80c394888fab80124fe18ed",
        ),
        (
            "shortened decks, vacuum",
            both(&short[0], None),
            "84fafbd5c03b24783f0f65a4d5f4150e5f658392951d6fa6690cff310065bec5",
        ),
        (
            "shortened decks, air",
            both(&short[1], None),
            "d66b545d116d1d357af82965290884edb04d8403f2c930618b0b0953acb827d0",
        ),
    ];
    let mut wrong = vec![];
    for (name, src, pinned) in imports {
        let text = import(&src).unwrap_or_else(|e| panic!("{name}: {e}"));
        let case = parse_case(&text, Path::new("case.toml")).unwrap();
        let digest = sha256(&case.to_toml());
        if digest != pinned {
            wrong.push(format!("{name}: {digest}"));
        }
    }
    assert!(wrong.is_empty(), "{wrong:#?}");
}
