//! End-to-end tests of the `diefill` binary on tiny cases.

mod common;

use std::fs;
use std::process::Command;

fn diefill() -> Command {
    Command::new(env!("CARGO_BIN_EXE_diefill"))
}

#[test]
fn invalid_case_exits_2_naming_file_and_field_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("bad.toml");
    let text = common::falling_box_case(2, 1e-3).replace("radius = 1.5e-4", "radius = -1.5e-4");
    fs::write(&case, text).unwrap();
    let out_dir = tmp.path().join("out");
    let o = diefill()
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("bad.toml"), "{err}");
    assert!(err.contains("radius"), "{err}");
    assert!(!out_dir.exists());
    let o = diefill()
        .args(["check", case.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn run_writes_the_run_directory_and_refuses_to_overwrite() {
    let tmp = tempfile::tempdir().unwrap();
    let out_dir = tmp.path().join("impact");
    let o = diefill()
        .args([
            "run",
            "two-sphere-impact-3d",
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "case.toml",
        "manifest.json",
        "summary.json",
        "log.txt",
        "trace.csv",
        "checkpoints/final.ckpt",
    ] {
        assert!(out_dir.join(f).exists(), "{f} missing");
    }
    let s: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
    for k in [
        "steps",
        "dt_s",
        "wall_time_s",
        "particle_steps_per_s",
        "particles",
    ] {
        assert!(s.get(k).is_some(), "summary lacks {k}");
    }
    assert_eq!(s["particles"], 2);
    // The resolved case parses back.
    let o2 = diefill()
        .args(["check", out_dir.join("case.toml").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o2.status.success());
    // A second run into the same directory is refused without --force.
    let o = diefill()
        .args([
            "run",
            "two-sphere-impact-3d",
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--force"));
    let o = diefill()
        .args([
            "run",
            "two-sphere-impact-3d",
            "--out",
            out_dir.to_str().unwrap(),
            "--force",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
}

#[test]
fn resume_through_the_cli() {
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("box.toml");
    fs::write(&case, common::falling_box_case(2, 1e-3)).unwrap();
    let d = tmp.path().join("run");
    let o = diefill()
        .args([
            "run",
            case.to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
            "--stop-after-steps",
            "500",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stdout).contains("diefill resume"));
    let o = diefill()
        .args(["resume", d.to_str().unwrap(), "--threads", "1"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(d.join("summary.json").exists());
}

#[test]
fn presets_list_and_print() {
    let o = diefill().arg("presets").output().unwrap();
    assert!(o.status.success());
    let list = String::from_utf8_lossy(&o.stdout);
    assert!(list.contains("settling-heap-2d"));
    let o = diefill()
        .args(["preset", "settling-heap-2d"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let tmp = tempfile::tempdir().unwrap();
    let p = tmp.path().join("heap.toml");
    fs::write(&p, &o.stdout).unwrap();
    let o = diefill()
        .args(["check", p.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("Rayleigh time step"), "{text}");
    let o = diefill().args(["preset", "no-such"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// A run with the gas phase on: the gas steps are logged with their
/// solver iterations and residuals, summary.json reports the grid and the
/// step, the gas fields go to ParaView files and the die centre-line
/// profiles to gas_profiles.csv, and the particles feel the gas (trace gf).
#[test]
fn a_case_in_air_runs_and_reports_its_gas() {
    let mut text = common::falling_box_case(3, 2e-3);
    text = text.replace(
        "\n[output]\n",
        "\n[gas]\norigin = [0.0, 0.0, 0.0]\ncells = [4, 6, 4]\ncell_size = 1.0e-3\ny_max = \"outflow\"\n\n[output]\nvtk = true\nsnapshot_interval = 1.0e-3\n",
    );
    let tmp = tempfile::tempdir().unwrap();
    let case = tmp.path().join("air.toml");
    std::fs::write(&case, &text).unwrap();
    let d = tmp.path().join("run");
    let o = diefill()
        .args(["run", case.to_str().unwrap(), "--out", d.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = std::fs::read_to_string(d.join("log.txt")).unwrap();
    assert!(log.contains("gas: 4×6×4 cells"), "{log}");
    assert!(log.contains("CG iterations mean"), "{log}");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["gas_cells"], 96);
    assert!(s["gas_steps"].as_u64().unwrap() > 0);
    assert_eq!(s["gas_solver_unconverged"], 0);
    assert!(d.join("vtk/gas.pvd").is_file());
    let prof = std::fs::read_to_string(d.join("gas_profiles.csv")).unwrap();
    assert!(prof.starts_with("time_s,y_m,p_minus_p0_pa,uy_m_s,void_fraction"));
    let trace = std::fs::read_to_string(d.join("trace.csv")).unwrap();
    let last = trace.lines().last().unwrap();
    let gfy: f64 = last.split(',').nth(15).unwrap().parse().unwrap();
    assert!(gfy != 0.0, "{last}");
}

/// The README's first command, `diefill run` without a case — here with
/// the settling and the filling cut short through `--set`, so that it takes
/// seconds: the vacuum and the air run of the default case share one
/// settled bed, the printed summary gives both runs and where the report
/// is, and the sweep report shows the die mass of both on one chart and
/// links both runs' own reports. A bad `--set` path is refused (exit 2)
/// before anything is written.
#[test]
fn the_default_case_runs_vacuum_and_air_from_one_bed() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("default");
    let o = diefill()
        .args([
            "run",
            "--out",
            out.to_str().unwrap(),
            "--set",
            "end_time=0.01",
            "--set",
            "settle.max_time=0.01",
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    for run in ["air.enabled=false", "air.enabled=true"] {
        assert!(stdout.contains(&format!("  {run}: M̄ = ")), "{stdout}");
        assert!(out.join("runs").join(run).join("summary.json").is_file());
    }
    assert!(stdout.contains("report.html"), "{stdout}");
    assert_eq!(fs::read_dir(out.join(".settled-beds")).unwrap().count(), 1);
    let report = fs::read_to_string(out.join("report.html")).unwrap();
    assert!(report.contains("plots/die_mass.png"), "die mass chart");
    assert!(report.contains("runs/air.enabled=true/report.html"));
    let csv = fs::read_to_string(out.join("plots/die_mass.csv")).unwrap();
    assert!(csv.contains("air.enabled=false") && csv.contains("air.enabled=true"));
    // The directory keeps the sweep with its --set values, so `resume`
    // finds both runs finished (a changed case would be refused).
    let o = diefill()
        .args(["resume", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stderr).contains("0 to do"));

    let bad = tmp.path().join("bad");
    let o = diefill()
        .args([
            "run",
            "--out",
            bad.to_str().unwrap(),
            "--set",
            "shoe.velocty=1",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("velocty"));
    assert!(!bad.exists());
}

/// `check` names the model: 2-D, full 3-D, or a thin slice with its period.
#[test]
fn check_names_thin_slices() {
    let dimension = |case: &str| {
        let o = diefill().args(["check", case]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .find(|l| l.trim_start().starts_with("dimension"))
            .unwrap()
            .to_string()
    };
    let thin = dimension("thin-slice-130um-vacuum");
    assert!(
        thin.contains("3d, periodic along z") && thin.contains("thin slice"),
        "{thin}"
    );
    assert!(dimension("stationary-2d-260um-vacuum").ends_with("2d"));
    assert!(dimension("two-sphere-impact-3d").ends_with("3d"));
}
