use super::chart::clip_segment;
use super::*;
use crate::analysis::critical_velocity::CriticalVelocityFit;
use crate::output::render::ink;
use crate::output::render::{RenderError, Rgb, categorical};
use crate::output::summary::Summary;
use crate::output::testkit::{distinct_colours, keep, rgb};
use std::fmt::Write as _;
use std::path::PathBuf;

/// A chart has its size, axes with tick labels (ink left of and below
/// the frame), and its series in its colour inside the frame.
#[test]
fn chart_has_axes_labels_and_data() {
    let pts: Vec<(f64, f64)> = (0..50)
        .map(|k| (k as f64 * 1e-3, 2e-7 * k as f64))
        .collect();
    let c = die_mass_chart(&[
        ("vacuum".into(), pts.clone()),
        ("air".into(), pts.iter().map(|p| (p.0, 0.5 * p.1)).collect()),
    ]);
    let cv = c.render().unwrap();
    keep(&cv, "chart-die-mass");
    let p = &cv.pixmap;
    assert_eq!((p.width(), p.height()), (800, 500));
    assert!(distinct_colours(p) > 10);
    // y tick labels (left of x = 86), x tick labels (below y = 438).
    assert!(ink(p, Rgb::WHITE, 25, 44, 80, 438) > 200);
    assert!(ink(p, Rgb::WHITE, 86, 444, 776, 470) > 200);
    // Rotated y label at the far left, x label at the bottom.
    assert!(ink(p, Rgb::WHITE, 0, 100, 22, 400) > 100);
    assert!(ink(p, Rgb::WHITE, 200, 475, 600, 500) > 100);
    // The first series' colour at the end of its line (top right).
    let c0 = categorical(0);
    let found = (0..40)
        .any(|d| rgb(p, 776.0 - d as f32, 48.0 + d as f32 * 0.5) == (c0.0, c0.1, c0.2))
        || p.pixels()
            .iter()
            .filter(|q| (q.red(), q.green(), q.blue()) == (c0.0, c0.1, c0.2))
            .count()
            > 300;
    assert!(found);
    let csv = c.csv();
    assert!(csv.starts_with("series,time_s,mass_kg\n"));
    assert_eq!(csv.lines().count(), 101);
}

#[test]
fn empty_chart_is_an_error_and_clipping_works() {
    let c = Chart::new("t", "x", "x", "y", "y").with(Series::new(
        "s",
        vec![(f64::NAN, 1.0)],
        Style::Line,
    ));
    assert!(matches!(c.render(), Err(RenderError::Empty(_))));
    let r = [0.0, 0.0, 10.0, 10.0];
    assert_eq!(
        clip_segment((-5.0, 5.0), (5.0, 5.0), r),
        Some(((0.0, 5.0), (5.0, 5.0)))
    );
    assert_eq!(clip_segment((-5.0, -5.0), (-1.0, 20.0), r), None);
}

/// A run directory with die_mass.csv, m_over_phi.csv, fines.csv and a
/// summary with concentration profiles gets every plot and its CSV.
#[test]
fn run_directory_plots() {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path();
    let mut dm = String::from(
        "time_s,mass_kg,count,mass_kg_light,mass_kg_heavy,mass_kg_d130um,count_light,count_heavy\n",
    );
    let mut mp = String::from("time_s,m_over_phi\n");
    for k in 0..20 {
        let t = k as f64 * 1e-3;
        let m = 1e-6 * (k as f64).min(15.0);
        let _ = writeln!(dm, "{t:e},{m:e},{k},{:e},{:e},{m:e},1,1", 0.4 * m, 0.6 * m);
        let _ = writeln!(mp, "{t:e},{:e}", m / 1e-4);
    }
    std::fs::write(dir.join("die_mass.csv"), dm).unwrap();
    std::fs::write(dir.join("m_over_phi.csv"), mp).unwrap();
    std::fs::write(
        dir.join("fines.csv"),
        "m_over_m_total,x_sample,x_die,time_s\n0.5,0.1,0.1,1e-3\n1.0,0.05,0.075,2e-3\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("concentration_die.csv"),
        "time_s,volume_m3,v_over_v_total,c_die,c_column_1,c_column_2,c_layer_1,c_layer_2\n0,0,NaN,NaN,NaN,NaN,NaN,NaN\n1e-3,1e-9,0.5,0.5,0.4,0.6,NaN,0.5\n2e-3,2e-9,1,0.5,0.45,0.55,0.5,0.5\n",
    )
    .unwrap();
    let s = Summary {
        m_star: Some(1.2),
        fill_time_s: Some(0.015),
        initial_light_concentration: Some(0.5),
        light_species: Some("light".into()),
        concentration_columns: Some(vec![0.4, 0.5, 0.55, 0.6]),
        concentration_layers: Some(vec![0.5, 0.5, 0.45]),
        shoe_concentration_columns: Some(vec![0.5; 8]),
        fines_fraction_columns: Some(vec![0.9, 1.1, 1.0, f64::NAN]),
        fines_mass_fraction_bed: Some(0.1),
        limiting_fines_fraction: Some(0.5),
        ..Summary::default()
    };
    std::fs::write(dir.join("summary.json"), s.to_json()).unwrap();
    let written = write_plots(dir).unwrap();
    let names: Vec<String> = written
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for n in [
        "die_mass",
        "m_over_phi",
        "concentration_columns",
        "concentration_layers",
        "fines_columns",
        "concentration_die_columns",
        "concentration_die_layers",
        "fines_fraction",
    ] {
        assert!(names.iter().any(|x| x == n), "{n} missing from {names:?}");
        assert!(dir.join("plots").join(format!("{n}.csv")).exists());
    }
    let dm = std::fs::read_to_string(dir.join("plots/die_mass.csv")).unwrap();
    assert!(dm.contains("\nlight,") && dm.contains("\nheavy,") && !dm.contains("d130um"));
    if let Some(k) = std::env::var_os("DIEFILL_TEST_PICTURES") {
        for p in &written {
            std::fs::copy(p, PathBuf::from(&k).join(p.file_name().unwrap())).unwrap();
        }
    }
}

/// Sweep plots: M* vs the group, M̄ and δ vs v_s with the fitted curve
/// passing through δ = 1 at v_c.
#[test]
fn sweep_plots_with_fit() {
    let d = tempfile::tempdir().unwrap();
    let mut runs = vec![];
    for (series, vc) in [("vacuum", 0.08f64), ("air", 0.04)] {
        for v in [0.02, 0.05, 0.1, 0.2, 0.3] {
            let delta = f64::min(1.0, (vc / v).powf(1.2));
            runs.push(SweepRun {
                series: series.into(),
                group_series: None,
                summary: Summary {
                    shoe_speed_m_s: Some(v),
                    fill_ratio: Some(delta),
                    mean_mass_flow_kg_s: Some(1e-4 * delta),
                    m_star: Some(1.0 + v),
                    beverloo_group: Some([("mcc".to_string(), 0.5 + v)].into()),
                    ..Summary::default()
                },
            });
        }
    }
    let fit = CriticalVelocityFit {
        v_c: 0.08,
        alpha: 1.2,
        v_c_stderr: None,
        alpha_stderr: None,
        r_squared: 1.0,
        points: 3,
        runs: 5,
    };
    let w = write_sweep_plots(d.path(), &runs, &[("vacuum".into(), fit)]).unwrap();
    assert_eq!(w.len(), 3);
    let csv = std::fs::read_to_string(d.path().join("fill_ratio_vs_shoe_speed.csv")).unwrap();
    let fitted: Vec<(f64, f64)> = csv
        .lines()
        .filter(|l| l.starts_with("\"vacuum: v_c"))
        .map(|l| {
            let f: Vec<&str> = l.rsplitn(3, ',').collect();
            (f[1].parse().unwrap(), f[0].parse().unwrap())
        })
        .collect();
    assert_eq!(fitted.len(), 65);
    for (v, dl) in fitted {
        let want = f64::min(1.0, (0.08f64 / v).powf(1.2));
        assert!((dl - want).abs() < 1e-12);
    }
    if let Some(k) = std::env::var_os("DIEFILL_TEST_PICTURES") {
        for p in &w {
            std::fs::copy(p, PathBuf::from(&k).join(p.file_name().unwrap())).unwrap();
        }
    }
}
