use super::density_mixtures::ch5;
use super::shoe_speed::ch4;
use super::stationary::ch3;
use super::*;
use crate::scenario::presets;

fn preset(name: &str) -> Scenario {
    presets::find(name).unwrap()
}

fn row(sweep: &str, s: Scenario, summary: Summary) -> Row {
    Row {
        sweep: sweep.into(),
        run: format!("{sweep}-{}", s.air.enabled),
        dir: PathBuf::from("/nonexistent"),
        scenario: s,
        summary,
    }
}

use crate::output::summary::Summary;
use crate::scenario::Scenario;

/// Powders whose air/vacuum flow ratio follows (ξ/ξ_c)^0.2 exactly
/// (vacuum M* 0.6 throughout): chapter 3 finds ξ_c, a constant vacuum
/// M*, and draws the M* and ratio plots.
#[test]
fn chapter_3_finds_the_regime_boundary_of_exact_ratios() {
    let xc = 9.56e6_f64;
    let mut rows = vec![];
    for (k, xi) in [1e4_f64, 1e5, 1e6, 4e7].into_iter().enumerate() {
        let mut s = preset("stationary-2d-130um-rho1500-vacuum");
        s.powder[0].density = 1000.0 + k as f64;
        let ratio = (xi / xc).powf(0.2).min(1.0);
        for air in [false, true] {
            let mut s = s.clone();
            s.air.enabled = air;
            let f = if air { ratio } else { 1.0 };
            rows.push(row(
                "ch3-regimes",
                s,
                Summary {
                    m_star: Some(0.6 * f),
                    mean_mass_flow_kg_s: Some(1e-4 * f),
                    air_sensitivity_xi: Some([("mcc".to_string(), xi)].into()),
                    beverloo_group: Some([("mcc".to_string(), xi.ln())].into()),
                    regime: Some("air-sensitive".into()),
                    ..Summary::default()
                },
            ));
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let mut p = Page::default();
    ch3(&rows, dir.path(), &mut p).unwrap();
    let xi_c = p.measured["xi_c"].as_f64().unwrap();
    assert!((xi_c / xc - 1.0).abs() < 1e-9, "{xi_c}");
    assert!((p.measured["m_star_vacuum_mean"].as_f64().unwrap() - 0.6).abs() < 1e-12);
    assert!(
        p.findings.iter().all(|f| f.agrees == Some(true)),
        "{:?}",
        p.findings
    );
    for f in [
        "m_star_vs_xi.png",
        "flow_ratio_vs_xi.png",
        "m_star_vs_group.png",
    ] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
    assert_eq!(p.tables[0].1.matches("<tr>").count(), 1 + 4);
}

/// Fill ratios from exact power laws per case and medium: chapter 4
/// fits v_c and α of each series and compares air with vacuum.
#[test]
fn chapter_4_fits_each_case_and_medium() {
    let mut rows = vec![];
    for (case, vc_air, vc_vac) in [("1", 0.03, 0.06), ("2", 0.06, 0.06)] {
        for air in [false, true] {
            for v in [0.02, 0.1, 0.2, 0.4] {
                let mut s = preset("moving-2d-case2-340um-vacuum");
                s.air.enabled = air;
                s.shoe.velocity = v;
                let vc = if air { vc_air } else { vc_vac };
                let delta = (vc / v).powf(1.2_f64).min(1.0);
                rows.push(row(
                    &format!("ch4-case{case}"),
                    s,
                    Summary {
                        fill_ratio: Some(delta),
                        mean_mass_flow_kg_s: Some(1e-5 * delta),
                        shoe_speed_m_s: Some(v),
                        ..Summary::default()
                    },
                ));
            }
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let mut p = Page::default();
    ch4(&rows, dir.path(), &mut p).unwrap();
    for (k, want) in [
        ("v_c[case 1, air]", 0.03),
        ("v_c[case 1, vacuum]", 0.06),
        ("v_c[case 2, air]", 0.06),
    ] {
        let got = p.measured[k].as_f64().unwrap();
        assert!((got / want - 1.0).abs() < 1e-9, "{k}: {got}");
    }
    let r = p.measured["v_c_air_over_vacuum[case 1]"].as_f64().unwrap();
    assert!((r - 0.5).abs() < 1e-9);
    assert!(
        p.findings.iter().all(|f| f.agrees == Some(true)),
        "{:?}",
        p.findings
    );
    assert!(dir.path().join("fill_ratio_vs_shoe_speed.png").exists());
}

/// A bi-column mixture that lets fewer light particles into the die in
/// air than in vacuum is reported as agreeing; the opposite as differing.
#[test]
fn chapter_5_compares_light_fractions_in_air_and_vacuum() {
    for (air_nflp, agrees) in [(0.3, true), (0.6, false)] {
        let mut rows = vec![];
        for (air, nflp) in [(false, 0.5), (true, air_nflp)] {
            let mut s = preset("bi-column-2d-air");
            s.air.enabled = air;
            let summary = Summary {
                nflp: Some(nflp),
                ..Summary::default()
            };
            rows.push(row("ch5-bi-column", s, summary));
        }
        let dir = tempfile::tempdir().unwrap();
        let mut p = Page::default();
        ch5(&rows, dir.path(), &mut p).unwrap();
        let f = p
            .findings
            .iter()
            .find(|f| f.what.contains("NFLP in vacuum"))
            .unwrap();
        assert_eq!(f.agrees, Some(agrees));
        assert!(dir.path().join("nflp_vs_density_ratio.png").exists());
    }
}
