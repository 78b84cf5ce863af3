//! End-to-end tests of `diefill sweep` on a tiny stationary-shoe fill
//! (about 15 discs of 1 mm), and of the aggregate's critical-velocity fit.

use diefill::output::summary::Summary;
use diefill::sweep::{self, aggregate, state};
use serde_json::Value;
use std::fs;
use std::path::Path;
use std::process::Command;

fn diefill() -> Command {
    Command::new(env!("CARGO_BIN_EXE_diefill"))
}

/// A stationary shoe over a 3 × 2 mm die: the discs fall in within the
/// 30 ms of filling.
const TINY: &str = r#"
scenario = "tiny"
dimension = "2d"
end_time = 0.03
seed = 7
[die]
width = 3.0e-3
depth = 2.0e-3
[shoe]
width = 5.0e-3
bed_height = 3.0e-3
[[powder]]
name = "mcc"
diameter = 1.0e-3
density = 1500.0
[settle]
max_time = 0.03
"#;

const SWEEP: &str = r#"
name = "tiny-sweep"
base = "tiny.toml"
[[axes]]
path = "powder[0].density"
values = [1500.0, 3000.0]
[[axes]]
path = "air.enabled"
values = [false, true]
"#;

fn setup(dir: &Path) -> std::path::PathBuf {
    fs::write(dir.join("tiny.toml"), TINY).unwrap();
    let f = dir.join("sweep.toml");
    fs::write(&f, SWEEP).unwrap();
    f
}

fn sweep_cmd(file: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut c = diefill();
    c.args([
        "sweep",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    c.args(extra);
    c.output().unwrap()
}

fn text(o: &std::process::Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// Runs of a 2 × 2 sweep with two jobs land in one directory each, the
/// aggregate has one finished row per run with its parameters, air and
/// vacuum of one density share one settled bed (two beds for four runs),
/// and the report links every run's own report. Rerunning does nothing
/// and leaves the aggregate bitwise the same.
#[test]
fn sweep_runs_aggregates_and_skips_finished_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let f = setup(tmp.path());
    let out = tmp.path().join("out");
    let o = sweep_cmd(&f, &out, &["--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    let names = [
        "powder0.density=1500_air.enabled=false",
        "powder0.density=1500_air.enabled=true",
        "powder0.density=3000_air.enabled=false",
        "powder0.density=3000_air.enabled=true",
    ];
    for n in names {
        let d = out.join("runs").join(n);
        assert!(d.join("summary.json").is_file(), "{n}");
    }
    let beds = fs::read_dir(out.join(".settled-beds")).unwrap().count();
    assert_eq!(beds, 2, "one settled bed per density");
    let timings = fs::read_to_string(out.join("timings.csv")).unwrap();
    assert_eq!(
        timings.matches(",true\n").count(),
        2,
        "two runs reused a bed:\n{timings}"
    );

    let csv = fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..7],
        [
            "run",
            "point",
            "replicate",
            "seed",
            "status",
            "powder[0].density",
            "air.enabled"
        ]
    );
    let col = |k: &str| header.iter().position(|h| *h == k).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    for (r, n) in rows.iter().zip(names) {
        assert_eq!(r[0], n);
        assert_eq!(r[col("status")], "finished");
        let s: Value = serde_json::from_str(
            &fs::read_to_string(out.join("runs").join(n).join("summary.json")).unwrap(),
        )
        .unwrap();
        let die = r[col("die_mass_kg")].parse::<f64>().unwrap();
        assert_eq!(die.to_bits(), s["die_mass_kg"].as_f64().unwrap().to_bits());
    }
    assert!(!header.contains(&"wall_time_s"), "timings stay out");
    let gas = |r: &Vec<&str>| r[col("gas_cells")].parse::<u64>().unwrap();
    assert_eq!(gas(&rows[0]), 0);
    assert!(gas(&rows[1]) > 0);

    let report = fs::read_to_string(out.join("report.html")).unwrap();
    for n in names {
        assert!(
            report.contains(&format!("href=\"runs/{n}/report.html\"")),
            "{n}"
        );
    }
    assert!(!report.contains("href=\"/"), "links are relative");

    let before: Vec<Vec<u8>> = ["results.csv", "results.json", "groups.csv"]
        .iter()
        .map(|f| fs::read(out.join(f)).unwrap())
        .collect();
    let o = sweep_cmd(&f, &out, &[]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("0 to do"), "{}", text(&o));
    for (k, f) in ["results.csv", "results.json", "groups.csv"]
        .iter()
        .enumerate()
    {
        assert_eq!(fs::read(out.join(f)).unwrap(), before[k], "{f}");
    }
}

/// A sweep whose runs are all stopped part-way (as if killed, with a
/// checkpoint) and then rerun resumes each from its checkpoint and ends
/// with the same aggregate, bit for bit, as a sweep run straight through;
/// the first invocation exits 1 and says how to continue.
#[test]
fn interrupted_sweep_resumes_to_the_same_results() {
    let tmp = tempfile::tempdir().unwrap();
    let f = setup(tmp.path());
    let straight = tmp.path().join("straight");
    let o = sweep_cmd(&f, &straight, &["--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));

    let cut = tmp.path().join("cut");
    let o = sweep_cmd(&f, &cut, &["--stop-after-steps", "20000"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    assert!(text(&o).contains("rerun the same command"), "{}", text(&o));
    let resumable = fs::read_dir(cut.join("runs"))
        .unwrap()
        .filter(|e| {
            let d = e.as_ref().unwrap().path();
            d.join("checkpoints/latest.ckpt").exists() && !d.join("summary.json").exists()
        })
        .count();
    assert_eq!(resumable, 4, "every run stopped with a checkpoint");
    let o = sweep_cmd(&f, &cut, &["--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("resuming"), "{}", text(&o));
    for name in ["results.csv", "results.json", "groups.csv"] {
        assert_eq!(
            fs::read(straight.join(name)).unwrap(),
            fs::read(cut.join(name)).unwrap(),
            "{name}"
        );
    }
}

/// Changing the base case after runs exist is refused before anything
/// runs (exit 2, naming the directory and the runs), and nothing in the
/// sweep directory changes; an unknown field path is refused with the
/// sweep file and the path named, and nothing is written.
#[test]
fn changed_base_case_and_unknown_paths_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let f = setup(tmp.path());
    let out = tmp.path().join("out");
    let o = sweep_cmd(&f, &out, &["--stop-after-steps", "10"]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o));
    let plan_before = fs::read(out.join("sweep.json")).unwrap();
    fs::write(
        tmp.path().join("tiny.toml"),
        TINY.replace("end_time = 0.03", "end_time = 0.04"),
    )
    .unwrap();
    let o = sweep_cmd(&f, &out, &[]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let msg = text(&o);
    assert!(
        msg.contains("different case") && msg.contains("runs/powder0.density=1500"),
        "{msg}"
    );
    assert_eq!(fs::read(out.join("sweep.json")).unwrap(), plan_before);

    // --list checks and lists the plan without writing anything.
    let listed = tmp.path().join("listed");
    let o = sweep_cmd(&f, &listed, &["--list"]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(
        text(&o).contains("4 runs") && text(&o).contains("2 settled beds"),
        "{}",
        text(&o)
    );
    assert!(!listed.exists());
    // With --part, the part's runs only (plan positions 1 and 3 of 4).
    let o = sweep_cmd(&f, &listed, &["--list", "--part", "2/2"]);
    assert!(o.status.success(), "{}", text(&o));
    let runs: Vec<String> = text(&o)
        .lines()
        .filter(|l| l.contains(" seed "))
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect();
    assert!(
        text(&o).contains("part 2/2: 2 of the 4 runs"),
        "{}",
        text(&o)
    );
    let all: Vec<String> = text(&sweep_cmd(&f, &listed, &["--list"]))
        .lines()
        .filter(|l| l.contains(" seed "))
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect();
    assert_eq!(runs, vec![all[1].clone(), all[3].clone()]);
    assert!(!listed.exists());

    let bad = tmp.path().join("bad.toml");
    fs::write(
        &bad,
        "base = \"tiny.toml\"\n[[axes]]\npath = \"shoe.velocty\"\nvalues = [0.1]\n",
    )
    .unwrap();
    let out2 = tmp.path().join("bad-out");
    let o = sweep_cmd(&bad, &out2, &[]);
    assert_eq!(o.status.code(), Some(2));
    let msg = text(&o);
    assert!(msg.contains("bad.toml") && msg.contains("velocty"), "{msg}");
    assert!(!out2.exists());
}

/// The critical-velocity fit is wired to the aggregate: runs whose
/// summaries follow δ = min(1, (v_c/v_s)^α) exactly (docs/spec/physics.md
/// Eq. 3.26–3.27; v_c = 0.05 m/s, α = 1.3 in vacuum, v_c = 0.03 m/s,
/// α = 0.9 in air) give one fit per air setting that recovers v_c and α to
/// 1e-9 (exact data), written to critical_velocity.csv, results.json and
/// the fill-ratio plot.
#[test]
fn critical_velocity_is_fitted_per_group() {
    let tmp = tempfile::tempdir().unwrap();
    fs::write(tmp.path().join("tiny.toml"), TINY).unwrap();
    let f = tmp.path().join("vs.toml");
    fs::write(
        &f,
        "base = \"tiny.toml\"\n[[axes]]\npath = \"air.enabled\"\nvalues = [false, true]\n\
         [[axes]]\npath = \"shoe.velocity\"\nvalues = [0.02, 0.06, 0.1, 0.2, 0.4]\n\
         [[plots]]\nx = \"shoe.velocity\"\ny = \"mean_mass_flow_kg_s\"\nlog_x = true\n\
         [[plots]]\nx = \"shoe_speed_m_s\"\ny = \"no_such_key\"\n",
    )
    .unwrap();
    let plan = sweep::load(&f).unwrap();
    let out = tmp.path().join("out");
    state::prepare(&plan, &out).unwrap();
    for r in &plan.runs {
        let air = r.name.contains("air.enabled=true");
        let (vc, alpha) = if air { (0.03, 0.9) } else { (0.05, 1.3) };
        let v = r
            .case
            .walls
            .iter()
            .map(|w| w.velocity.x.abs())
            .fold(0.0, f64::max);
        let delta = f64::min(1.0, (vc / v).powf(alpha));
        let d = state::run_dir(&out, &r.name);
        fs::create_dir_all(&d).unwrap();
        fs::write(d.join("case.toml"), r.case.to_toml()).unwrap();
        let s = Summary {
            shoe_speed_m_s: Some(v),
            fill_ratio: Some(delta),
            mean_mass_flow_kg_s: Some(1e-5 * delta),
            m_star: Some(0.5),
            wall_time_s: 1.0,
            ..Summary::default()
        };
        fs::write(d.join("summary.json"), s.to_json()).unwrap();
    }
    let agg = aggregate::write(&plan, &out).unwrap();
    assert_eq!(agg.fits.len(), 2);
    for fit in &agg.fits {
        let x = fit.fit.as_ref().unwrap();
        let (vc, alpha) = if fit.label.contains("true") {
            (0.03, 0.9)
        } else {
            (0.05, 1.3)
        };
        assert!((x.v_c - vc).abs() < 1e-9 * vc, "{}: {}", fit.label, x.v_c);
        assert!((x.alpha - alpha).abs() < 1e-9, "{}: {}", fit.label, x.alpha);
    }
    let csv = fs::read_to_string(out.join("critical_velocity.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    let row = csv
        .lines()
        .find(|l| l.starts_with("air.enabled = false,"))
        .unwrap();
    let vc: f64 = row.split(',').nth(1).unwrap().parse().unwrap();
    assert!((vc - 0.05).abs() < 1e-9, "{row}");
    let j: Value =
        serde_json::from_str(&fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(j["critical_velocity"].as_array().unwrap().len(), 2);
    assert!(j["runs"][0]["summary"].get("wall_time_s").is_none());
    assert!(out.join("plots/fill_ratio_vs_shoe_speed.png").is_file());
    assert!(out.join("plots/mean_flow_vs_shoe_speed.png").is_file());
    let plot = fs::read_to_string(out.join("plots/fill_ratio_vs_shoe_speed.csv")).unwrap();
    assert!(plot.contains("v_c = 0.05"), "{plot}");
    // The requested plot: M̄ against the shoe speed, one series per air
    // setting with its five points; a key no run has gives no plot.
    let req =
        fs::read_to_string(out.join("plots/mean_mass_flow_kg_s_vs_shoe.velocity.csv")).unwrap();
    for air in ["false", "true"] {
        let n = req
            .lines()
            .filter(|l| {
                l.starts_with(&format!("\"air.enabled = {air}\""))
                    || l.starts_with(&format!("air.enabled = {air},"))
            })
            .count();
        assert_eq!(n, 5, "{req}");
    }
    assert!(
        out.join("plots/mean_mass_flow_kg_s_vs_shoe.velocity.png")
            .is_file()
    );
    assert!(!out.join("plots/no_such_key_vs_shoe_speed_m_s.png").exists());
}

/// A cluster job array: `--part 1/2` and `--part 2/2` run disjoint halves
/// of the plan (every second run), each exiting 0 once its own runs are
/// done; `--aggregate-only` then writes the same aggregate, bit for bit,
/// as the sweep run in one go. `diefill resume DIR` continues a sweep
/// directory from the sweep stored in it (here: nothing left to do).
#[test]
fn job_array_parts_and_aggregate_only_match_one_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let f = setup(tmp.path());
    let whole = tmp.path().join("whole");
    let o = sweep_cmd(&f, &whole, &["--jobs", "2"]);
    assert!(o.status.success(), "{}", text(&o));

    let parts = tmp.path().join("parts");
    let o = sweep_cmd(&f, &parts, &["--part", "1/2"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let done = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(d.join("runs"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.join("summary.json").exists())
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    assert_eq!(
        done(&parts),
        [
            "powder0.density=1500_air.enabled=false",
            "powder0.density=3000_air.enabled=false"
        ],
        "part 1 of 2 takes plan positions 0 and 2"
    );
    let o = sweep_cmd(&f, &parts, &["--part", "2/2"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(done(&parts).len(), 4);
    let o = sweep_cmd(&f, &parts, &["--aggregate-only"]);
    assert!(o.status.success(), "{}", text(&o));
    for name in ["results.csv", "results.json", "groups.csv"] {
        assert_eq!(
            fs::read(whole.join(name)).unwrap(),
            fs::read(parts.join(name)).unwrap(),
            "{name}"
        );
    }
    for bad in ["0/2", "3/2", "1", "a/b"] {
        let o = sweep_cmd(&f, &parts, &["--part", bad]);
        assert_eq!(o.status.code(), Some(2), "--part {bad}");
    }

    // The sweep directory holds its sweep and base case, so it resumes alone.
    assert!(parts.join("base.toml").is_file());
    let o = diefill()
        .args(["resume", parts.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("0 to do"), "{}", text(&o));
}

/// Without the `mpi` feature, `--mpi` is refused (exit 2) with the way to
/// get it, before anything is written.
#[cfg(not(feature = "mpi"))]
#[test]
fn mpi_without_the_feature_says_how_to_build_it() {
    let tmp = tempfile::tempdir().unwrap();
    let f = setup(tmp.path());
    let out = tmp.path().join("out");
    let o = sweep_cmd(&f, &out, &["--mpi"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("--features mpi"), "{}", text(&o));
    assert!(!out.exists());
}
