//! Built-in scenario presets, one or more per family A–F of docs/spec/scenarios.md,
//! each in a vacuum and an air variant. Sizes follow the reference study;
//! bed heights are chosen so that the shoe holds about twice what the die
//! can take.

use super::schema::*;

/// A scenario preset.
pub struct ScenarioPreset {
    pub name: String,
    pub summary: String,
    pub scenario: Scenario,
}

fn mono(name: &str, d: f64, rho: f64) -> Powder {
    Powder {
        name: name.into(),
        diameter: Some(d),
        distribution: None,
        density: rho,
        count: None,
        mass_fraction: None,
        cohesion: None,
        surface_energy: None,
        youngs_modulus: 8.7e9,
        poisson_ratio: 0.3,
        friction: 0.3,
    }
}

fn base(
    study: &str,
    dim: ScenarioDimension,
    die: f64,
    depth: f64,
    shoe: f64,
    bed: f64,
    powder: Vec<Powder>,
) -> Scenario {
    Scenario {
        scenario: study.into(),
        dimension: dim,
        thickness: None,
        seed: 1,
        end_time: 0.5,
        time_step_fraction: 0.5,
        die: DieGeometry { width: die, depth },
        shoe: Shoe {
            width: shoe,
            height: None,
            bed_height: Some(bed),
            velocity: 0.0,
            clearance: None,
        },
        filling: Filling::default(),
        air: Air::default(),
        powder,
        mixture: Mixture::default(),
        walls: WallMaterial::default(),
        damping: Damping::default(),
        settle: Settle::default(),
        output: Output {
            snapshot_interval: 2e-3,
            ..Output::default()
        },
    }
}

fn with_air(mut s: Scenario, air: bool) -> Scenario {
    s.air.enabled = air;
    s
}

fn um(d: f64) -> String {
    format!("{}um", (d * 1e6).round())
}

/// The built-in scenario called `name`.
pub fn find(name: &str) -> Option<Scenario> {
    all()
        .into_iter()
        .find(|p| p.name == name)
        .map(|p| p.scenario)
}

/// Every built-in scenario.
pub fn all() -> Vec<ScenarioPreset> {
    let mut presets = Presets(vec![]);
    stationary(&mut presets);
    moving(&mut presets);
    density_mixtures(&mut presets);
    suction(&mut presets);
    three_d(&mut presets);
    size_mixture(&mut presets);
    presets.0
}

/// The presets collected so far.
struct Presets(Vec<ScenarioPreset>);

impl Presets {
    /// `s` twice: in vacuum and in air.
    fn push(&mut self, name: String, summary: String, s: Scenario) {
        for air in [false, true] {
            let medium = if air { "air" } else { "vacuum" };
            self.0.push(ScenarioPreset {
                name: format!("{name}-{medium}"),
                summary: format!("{summary}, in {medium}"),
                scenario: with_air(s.clone(), air),
            });
        }
    }
}

/// A. Stationary shoe, gravity filling, 2-D: monodisperse sizes and
/// densities, the default case's fill, polydisperse and cohesive powders.
fn stationary(presets: &mut Presets) {
    for (die, ds) in [
        (2e-3, &[25e-6, 40e-6, 50e-6, 60e-6][..]),
        (7e-3, &[90e-6, 130e-6, 180e-6, 260e-6, 340e-6, 430e-6][..]),
    ] {
        for &d in ds {
            let s = base(
                "A stationary shoe",
                ScenarioDimension::Two,
                die,
                die,
                2.0 * die,
                die,
                vec![mono("mcc", d, 1500.0)],
            );
            presets.push(
                format!("stationary-2d-{}", um(d)),
                format!(
                    "A stationary shoe with shutter, 2-D, {} µm, 1500 kg/m³, die {} mm",
                    d * 1e6,
                    die * 1e3
                ),
                s,
            );
        }
    }
    // The default case's fill (src/presets.rs): family A scaled to a
    // 5 mm die, so that vacuum and air both finish in a few minutes.
    presets.push(
        "stationary-2d-260um-die5mm".into(),
        "A stationary shoe with shutter, 2-D, 260 µm, 1500 kg/m³, die 5 mm, shoe 10 mm (the default case)".into(),
        base(
            "A stationary shoe",
            ScenarioDimension::Two,
            5e-3,
            5e-3,
            10e-3,
            6e-3,
            vec![mono("mcc", 260e-6, 1500.0)],
        ),
    );
    for rho in [400.0, 700.0, 1500.0, 2500.0, 3500.0, 5500.0, 7800.0] {
        let s = base(
            "A stationary shoe",
            ScenarioDimension::Two,
            7e-3,
            7e-3,
            14e-3,
            7e-3,
            vec![mono("mcc", 130e-6, rho)],
        );
        presets.push(
            format!("stationary-2d-130um-rho{rho}"),
            format!("A stationary shoe, 2-D, 130 µm, density {rho} kg/m³, die 7 mm"),
            s,
        );
    }
    for (mean, lo, hi) in [(130e-6, 50e-6, 210e-6), (180e-6, 100e-6, 260e-6)] {
        let mut p = mono("mcc", mean, 1500.0);
        p.diameter = None;
        p.distribution = Some(SizeDistribution {
            mean,
            std_dev: None,
            min: lo,
            max: hi,
            fractions: 9,
        });
        let s = base(
            "A stationary shoe",
            ScenarioDimension::Two,
            7e-3,
            7e-3,
            14e-3,
            7e-3,
            vec![p],
        );
        presets.push(
            format!("stationary-2d-polydisperse-{}", um(mean)),
            format!(
                "A stationary shoe, polydisperse normal distribution, 9 fractions, mean {} µm",
                mean * 1e6
            ),
            s,
        );
    }
    {
        let mut p = mono("mcc", 50e-6, 1500.0);
        p.cohesion = Some(4.0);
        let s = base(
            "A stationary shoe",
            ScenarioDimension::Two,
            2e-3,
            2e-3,
            4e-3,
            2e-3,
            vec![p],
        );
        presets.push(
            "stationary-2d-cohesive-50um".into(),
            "A stationary shoe, cohesive 50 µm powder (pull-off force 4 particle weights)".into(),
            s,
        );
    }
}

/// B. Moving shoe.
fn moving(presets: &mut Presets) {
    for (case, d, rho, depth, bed) in [
        (1, 90e-6, 1500.0, 8e-3, 6e-3),
        (2, 340e-6, 3000.0, 8e-3, 6e-3),
        (3, 340e-6, 3000.0, 16e-3, 10e-3),
    ] {
        let mut s = base(
            "B moving shoe",
            ScenarioDimension::Two,
            4e-3,
            depth,
            10e-3,
            bed,
            vec![mono("mcc", d, rho)],
        );
        s.shoe.velocity = 0.1;
        presets.push(
            format!("moving-2d-case{case}-{}", um(d)),
            format!(
                "B moving shoe at 100 mm/s (sweep shoe.velocity), case {case}: {} µm, {rho} kg/m³, die 4 × {} mm",
                d * 1e6,
                depth * 1e3
            ),
            s,
        );
    }
}

/// C. Binary density mixtures, reference deck geometry.
fn density_mixtures(presets: &mut Presets) {
    let deck = |layout: MixtureLayout, heavy: f64, light: f64, velocity: f64| {
        let mut l = mono("light", 130e-6, light);
        let mut h = mono("heavy", 130e-6, heavy);
        l.count = Some(3000);
        h.count = Some(3000);
        let mut s = base(
            "C binary density mixture",
            ScenarioDimension::Two,
            7e-3,
            7e-3,
            14e-3,
            7e-3,
            vec![l, h],
        );
        s.shoe.height = Some(12e-3);
        s.shoe.bed_height = None;
        s.shoe.velocity = velocity;
        s.mixture.layout = layout;
        s.air.cell_size = Some(5e-4);
        s
    };
    presets.push("bi-column-2d".into(), "C bi-column binary density mixture (light left, heavy right, temporary wall), 400/7800 kg/m³, stationary shoe".into(), deck(MixtureLayout::BiColumn, 7800.0, 400.0, 0.0));
    presets.push(
        "bi-layer-hl-2d".into(),
        "C bi-layer mixture, heavy on top (HL), 400/7800 kg/m³, stationary shoe".into(),
        deck(MixtureLayout::BiLayerHl, 7800.0, 400.0, 0.0),
    );
    presets.push(
        "bi-layer-lh-2d".into(),
        "C bi-layer mixture, light on top (LH), 400/7800 kg/m³, stationary shoe".into(),
        deck(MixtureLayout::BiLayerLh, 7800.0, 400.0, 0.0),
    );
    presets.push(
        "random-mixture-2d".into(),
        "C random binary density mixture 400/7800 kg/m³, moving shoe 70 mm/s (reference deck)"
            .into(),
        deck(MixtureLayout::Random, 7800.0, 400.0, 0.07),
    );
    presets.push("ordered-mixture-2d".into(), "C ordered (alternating lattice) binary density mixture 400/7800 kg/m³, moving shoe 70 mm/s".into(), deck(MixtureLayout::Ordered, 7800.0, 400.0, 0.07));
}

/// D. Suction filling.
fn suction(presets: &mut Presets) {
    for vp in [0.1, 0.276] {
        let mut s = base(
            "D suction filling",
            ScenarioDimension::Two,
            2e-3,
            4e-3,
            5e-3,
            3e-3,
            vec![mono("mcc", 50e-6, 1500.0)],
        );
        s.filling.mode = FillingMode::Suction;
        s.filling.punch_velocity = Some(vp);
        presets.push(
            format!("suction-2d-50um-vp{}", (vp * 1e3).round()),
            format!(
                "D suction filling, stationary shoe, punch {} mm/s, 50 µm, die 2 × 4 mm",
                vp * 1e3
            ),
            s,
        );
    }
}

/// E. 3-D models (thin slice and full 3-D).
fn three_d(presets: &mut Presets) {
    for (dim, t, label) in [
        (ScenarioDimension::ThinSlice, 1.5e-3, "thin-slice"),
        (ScenarioDimension::Three, 3e-3, "3d"),
    ] {
        let mut s = base(
            "E 3-D models",
            dim,
            7e-3,
            7e-3,
            14e-3,
            6.8e-3,
            vec![mono("mcc", 130e-6, 1500.0)],
        );
        s.thickness = Some(t);
        s.air.cell_size = Some(5e-4);
        presets.push(
            format!("{label}-130um"),
            format!(
                "E {label} model (t = {} mm), 130 µm, die 7 mm, stationary shoe",
                t * 1e3
            ),
            s,
        );
    }
}

/// F. Binary size mixture, thin slice.
fn size_mixture(presets: &mut Presets) {
    {
        let mut coarse = mono("coarse", 360e-6, 1500.0);
        let mut fine = mono("fine", 90e-6, 1500.0);
        coarse.mass_fraction = Some(0.9);
        fine.mass_fraction = Some(0.1);
        let mut s = base(
            "F binary size mixture",
            ScenarioDimension::ThinSlice,
            7e-3,
            7e-3,
            14e-3,
            6.8e-3,
            vec![coarse, fine],
        );
        s.thickness = Some(1.4e-3);
        s.air.cell_size = Some(7e-4);
        s.shoe.velocity = 0.07;
        presets.push(
            "size-mixture-thin-slice".into(),
            "F binary size mixture 360/90 µm, fines 10 % by mass, thin slice 1.4 mm, moving shoe 70 mm/s".into(),
            s,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_say_what_they_are() {
        let all = all();
        let mut names: Vec<&str> = all.iter().map(|p| p.name.as_str()).collect();
        names.sort();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n);
        let text: String = all
            .iter()
            .map(|p| format!("{} {}\n", p.name, p.summary))
            .collect();
        for word in [
            "stationary",
            "moving",
            "suction",
            "bi-column",
            "bi-layer",
            "random",
            "ordered",
            "size mixture",
            "polydisperse",
            "cohesive",
            "thin-slice",
            "3d",
            "vacuum",
            "air",
        ] {
            assert!(text.contains(word), "no preset mentions '{word}'");
        }
    }
}
