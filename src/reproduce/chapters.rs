//! The study's chapters as built-in sweeps, at two fidelities.
//!
//! `full` runs the study's own sets (docs/spec/scenarios.md A–F: every size, density,
//! speed and mixture, the study's geometry and materials, three replicate
//! beds of the baseline). `quick` keeps the same physics and the same
//! measurements but makes all six chapters fit in about an hour on a 2-core
//! machine; what it changes is listed per chapter in [`Chapter::reductions`]
//! and printed in the chapter's report. One reduction is common to all:
//! the particles' Young's modulus is 1/100 of MCC's (87 MPa instead of
//! 8.7 GPa), which lengthens the Rayleigh time step tenfold. Contacts stay
//! stiff enough for these gravity-driven flows: on the default case (2-D,
//! 260 µm, die 5 mm) it changed M* from 0.620 to 0.596 in vacuum and from
//! 0.429 to 0.416 in air, and the air/vacuum flow ratio from 0.69 to 0.70.

/// How faithful a reproduction is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Fidelity {
    Quick,
    Full,
}

impl Fidelity {
    pub fn name(self) -> &'static str {
        match self {
            Fidelity::Quick => "quick",
            Fidelity::Full => "full",
        }
    }

    pub fn parse(s: &str) -> Option<Fidelity> {
        match s {
            "quick" => Some(Fidelity::Quick),
            "full" => Some(Fidelity::Full),
            _ => None,
        }
    }
}

/// One sweep of a chapter: its name (the sweep directory) and its file at
/// each fidelity (None: not run at that fidelity).
#[derive(Debug)]
pub struct ChapterSweep {
    pub name: &'static str,
    pub quick: Option<&'static str>,
    pub full: Option<&'static str>,
}

/// What a chapter reproduces and how.
#[derive(Debug)]
pub struct Chapter {
    /// `ch3` … `ch8`.
    pub id: &'static str,
    /// The docs/spec/scenarios.md section.
    pub family: &'static str,
    pub title: &'static str,
    /// The curves the chapter regenerates.
    pub curves: &'static [&'static str],
    pub sweeps: &'static [ChapterSweep],
    /// What `quick` changes against `full`.
    pub reductions: &'static [&'static str],
    /// The physical expectations of docs/spec/scenarios.md this chapter checks.
    pub expectations: &'static [&'static str],
}

impl Chapter {
    /// (name, sweep file text) of the sweeps run at `fidelity`.
    pub fn sweeps(&self, fidelity: Fidelity) -> impl Iterator<Item = (&'static str, &'static str)> {
        self.sweeps.iter().filter_map(move |s| {
            let text = match fidelity {
                Fidelity::Quick => s.quick,
                Fidelity::Full => s.full,
            }?;
            Some((s.name, text))
        })
    }
}

macro_rules! sweep {
    ($name:literal, quick, full) => {
        ChapterSweep {
            name: $name,
            quick: Some(include_str!(concat!("sweeps/quick/", $name, ".toml"))),
            full: Some(include_str!(concat!("sweeps/full/", $name, ".toml"))),
        }
    };
    ($name:literal, quick) => {
        ChapterSweep {
            name: $name,
            quick: Some(include_str!(concat!("sweeps/quick/", $name, ".toml"))),
            full: None,
        }
    };
    ($name:literal, full) => {
        ChapterSweep {
            name: $name,
            quick: None,
            full: Some(include_str!(concat!("sweeps/full/", $name, ".toml"))),
        }
    };
}

/// The common reduction of every quick chapter.
pub const SOFTER_PARTICLES: &str = "particle Young's modulus 87 MPa instead of 8.7 GPa (time step 10× longer; \
     on the default case M* moved from 0.620 to 0.596 in vacuum and from 0.429 to 0.416 in air)";

static CHAPTERS: [Chapter; 6] = [
    Chapter {
        id: "ch3",
        family: "A",
        title: "Stationary shoe, gravity filling (2-D)",
        curves: &[
            "die mass vs time of the baseline in air and in vacuum",
            "M* vs (η*)^(-2/5)(d_p*)^(3/5) and vs Ar·Φ_p, air and vacuum",
            "the regime boundary ξ_c found from the air/vacuum flow ratios",
        ],
        sweeps: &[
            sweep!("ch3-baseline", quick, full),
            sweep!("ch3-regimes", quick),
            sweep!("ch3-group1-die2mm", full),
            sweep!("ch3-group1-die7mm", full),
            sweep!("ch3-group2", full),
            sweep!("ch3-group3", full),
            sweep!("ch3-group4", full),
            sweep!("ch3-polydisperse", full),
            sweep!("ch3-cohesive", full),
        ],
        reductions: &[
            SOFTER_PARTICLES,
            "the baseline on one bed instead of three (no replicate scatter)",
            "groups 1–4 replaced by seven powders spanning ξ = Ar·Φ_p from 1e4 to 6e7: \
             130 µm at 400, 1500 and 7800 kg/m³ in a 3.5 mm die (shoe 7 mm, bed 3.5 mm), \
             260 and 430 µm at 1500 kg/m³ and 340 µm at 3000 and 7000 kg/m³ in the 7 mm die",
            "no polydisperse or cohesive variants",
        ],
        expectations: &[
            "vacuum discharge follows Beverloo-type scaling: M* roughly constant over size and density",
            "in air, small and light powders fill much more slowly than in vacuum; large and heavy ones (air-inert) almost as in vacuum",
            "the boundary between the regimes lies near ξ_c = 9.56e6 (ζ = 0)",
        ],
    },
    Chapter {
        id: "ch4",
        family: "B",
        title: "Moving shoe, gravity filling (2-D)",
        curves: &[
            "M̄ vs v_s, cases 1–3, air and vacuum",
            "δ vs v_s with the fitted δ = (v_c/v_s)^α, cases 1–3, air and vacuum",
        ],
        sweeps: &[
            sweep!("ch4-case1", quick, full),
            sweep!("ch4-case2", quick, full),
            sweep!("ch4-case3", quick, full),
        ],
        reductions: &[
            SOFTER_PARTICLES,
            "case 1 (90 µm) at half the study's size: die 2 × 4 mm, shoe 5 mm, bed 3 mm",
            "shoe speeds 50–400 mm/s (case 1) and 25–400 mm/s (cases 2, 3), four or five instead of eight",
        ],
        expectations: &[
            "δ = 1 at low v_s and falls as a power of v_s above a critical velocity",
            "v_c is lower in air for the air-sensitive powder (case 1); air hardly changes the air-inert cases 2 and 3",
        ],
    },
    Chapter {
        id: "ch5",
        family: "C",
        title: "Binary density mixtures (2-D)",
        curves: &[
            "NFLP vs density ratio (bi-column) and vs v_s (bi-layer HL and LH)",
            "D_c (horizontal and vertical) vs v_s and vs density ratio, random and ordered mixtures",
        ],
        sweeps: &[
            sweep!("ch5-bi-column", quick, full),
            sweep!("ch5-bi-layer", quick, full),
            sweep!("ch5-random", quick, full),
            sweep!("ch5-ordered", quick, full),
        ],
        reductions: &[
            SOFTER_PARTICLES,
            "the reference deck at half scale: 750 + 750 particles of 130 µm, die 3.5 mm, shoe 7 mm (gas cells 0.35 mm)",
            "in air only, but for one bi-column vacuum control",
            "bi-column: ρ_h = 7800 with ρ_l/ρ_h = 0.05, 0.25, 1 (no ρ_h = 1500, 3500)",
            "bi-layer, random and ordered: moving shoe at 70 and 140 mm/s only; random and ordered at ρ_h/ρ_l = 2.5 and 19.5",
        ],
        expectations: &[
            "in vacuum the species fall alike (NFLP near its bed value, small D_c); in air the light species is held back",
        ],
    },
    Chapter {
        id: "ch6",
        family: "D",
        title: "Suction filling (2-D)",
        curves: &[
            "M̄ vs v_s: suction (punch 100 and 276 mm/s) against gravity filling in air and in vacuum",
            "δ vs v_s with the fitted v_c per filling mode",
        ],
        sweeps: &[
            sweep!("ch6-suction", quick, full),
            sweep!("ch6-fast-punch", quick),
            sweep!("ch6-suction-mixture", full),
        ],
        reductions: &[
            SOFTER_PARTICLES,
            "die, shoe and bed at half the study's size: die 1 × 2 mm, shoe 2.5 mm, bed 1.5 mm",
            "shoe speeds 0, 100, 200 mm/s instead of eight; the 276 mm/s punch with the stationary shoe only",
            "no binary-mixture suction runs",
        ],
        expectations: &[
            "suction raises the flow rate above gravity filling in air (and the critical velocity with it)",
        ],
    },
    Chapter {
        id: "ch7",
        family: "E",
        title: "3-D models: thin slice and full 3-D against 2-D",
        curves: &["m/φ vs time of the 2-D, thin-slice and full 3-D models, in air and in vacuum"],
        sweeps: &[
            sweep!("ch7-models", quick, full),
            sweep!("ch7-models-2d", full),
            sweep!("ch7-mixture", full),
        ],
        reductions: &[
            SOFTER_PARTICLES,
            "scaled down: 260 µm particles instead of 130 µm, die 5 mm, shoe 10 mm, bed 5 mm, \
             slab thicknesses 4 and 8 diameters (1.04 and 2.08 mm instead of 1.5 and 3 mm): \
             about 750 / 3,300 / 6,600 particles instead of 6,000 / 70,000 / 140,000",
            "no binary density mixture 7800/2100",
        ],
        expectations: &[
            "m/φ grows at the same mean slope (M*) in the three models: the normalisation takes out the thickness",
        ],
    },
    Chapter {
        id: "ch8",
        family: "F",
        title: "Binary size mixtures (thin slice)",
        curves: &[
            "transient die fines fraction x^d and sample fines fraction x_i^s vs m/m_total",
            "fines fraction per die column and layer, normalised by x_f",
        ],
        sweeps: &[
            sweep!("ch8-size-mixture", quick),
            sweep!("ch8-velocity", full),
            sweep!("ch8-size-ratio", full),
            sweep!("ch8-fines-fraction", full),
            sweep!("ch8-cohesion", full),
            sweep!("ch8-bed-height", full),
            sweep!("ch8-full-3d", full),
        ],
        reductions: &[
            SOFTER_PARTICLES,
            "fines of 120 µm instead of 90 µm (d_c/d_f = 3 instead of 4: linked cells sized for the coarse \
             spheres hold many fines each, which makes the study's ratio slow), thickness 1.08 mm \
             (3 coarse diameters) instead of 1.4 mm",
            "die 3.5 mm, shoe 7 mm, bed 3.4 mm (half the study's): about 2,200 particles instead of 24,000",
            "settling to a mean speed of 1e-5 m/s instead of 1e-6 m/s, capped at 150 ms of simulated time (the summary's settle_capped says whether the cap was hit)",
            "v_s = 140 mm/s only; x_f = 10 % only; no cohesion, bed-height or full 3-D runs",
        ],
        expectations: &[
            "fines percolate through the moving coarse bed and arrive early: x_i^s above x_f at first, towards the limiting fraction x_f^L = 4/(4 + d_c/d_f)",
        ],
    },
];

/// Every chapter, in order.
pub fn chapters() -> &'static [Chapter] {
    &CHAPTERS
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// Plan every sweep of `ids` at `f`: each run's case is built and
    /// validated (unknown keys, ranges, bed keys).
    fn plans(ids: &[&str], f: Fidelity) {
        for c in chapters().iter().filter(|c| ids.contains(&c.id)) {
            let mut n = 0;
            for (name, text) in c.sweeps(f) {
                let plan = crate::sweep::plan::parse_with(text, Path::new("test.toml"), &[])
                    .unwrap_or_else(|e| panic!("{} {name} ({}): {e}", c.id, f.name()));
                assert_eq!(plan.name, name, "sweep name = directory name");
                assert!(!plan.runs.is_empty());
                n += 1;
            }
            assert!(n > 0, "{} has no {} sweep", c.id, f.name());
        }
    }

    const ALL: [&str; 6] = ["ch3", "ch4", "ch5", "ch6", "ch7", "ch8"];

    #[test]
    fn every_quick_sweep_plans() {
        plans(&ALL, Fidelity::Quick);
    }

    #[test]
    fn every_full_2d_sweep_plans() {
        plans(&ALL[..4], Fidelity::Full);
    }

    /// The full 3-D sweeps generate beds of up to 140,000 spheres while
    /// planning (about a minute): run by `.ci/run` with `--ignored`.
    #[test]
    #[ignore]
    fn every_full_3d_sweep_plans() {
        plans(&ALL[4..], Fidelity::Full);
    }

    /// Quick sweeps state the common reduction, and every quick run uses it.
    #[test]
    fn quick_runs_use_the_stated_softer_particles() {
        for c in chapters() {
            assert!(c.reductions.contains(&SOFTER_PARTICLES), "{}", c.id);
            for (name, text) in c.sweeps(Fidelity::Quick) {
                let plan = crate::sweep::plan::parse_with(text, Path::new("t.toml"), &[]).unwrap();
                for r in &plan.runs {
                    let s: crate::scenario::Scenario =
                        toml::from_str(r.scenario_text.as_deref().unwrap()).unwrap();
                    for p in &s.powder {
                        assert_eq!(p.youngs_modulus, 8.7e7, "{name} {}", r.name);
                    }
                }
            }
        }
    }
}
