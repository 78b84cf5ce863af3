//! Built-in cases, written out as TOML so that a user can print one
//! (`diefill preset NAME`), edit it and run it: two explicit-level
//! demonstrations (a settling heap, a two-sphere impact), the scenario
//! families A–F, and the default case — a two-run sweep (vacuum and air
//! from one settled bed) of the stationary-shoe fill
//! `stationary-2d-260um-die5mm`.

use std::fmt::Write;

/// A built-in explicit-level case.
pub struct Preset {
    pub name: &'static str,
    pub summary: &'static str,
    pub build: fn() -> String,
}

/// The default case (`diefill run` without a case) is this two-run sweep:
/// one stationary-shoe fill of an air-sensitive powder, in vacuum and in
/// air, from one settled bed.
pub const DEFAULT_SWEEP: &str = r#"# diefill's default case: a 2-D stationary-shoe die fill of an
# air-sensitive powder (260 µm, 1500 kg/m³, ζ > 0), in vacuum and in air,
# both from one settled bed.
name = "default"
base = "stationary-2d-260um-die5mm-vacuum"

[[axes]]
path = "air.enabled"
values = [false, true]
"#;

/// One line on the default case, for the terminal.
pub const DEFAULT_SUMMARY: &str =
    "about 900 discs of 260 µm settle in a 10 mm shoe and fill a 5 × 5 mm die through a shutter";

/// A built-in case of either level, as text.
pub struct Entry {
    pub name: String,
    pub summary: String,
    pub text: String,
}

/// Every built-in case: the explicit-level demonstrations, then the
/// scenario families A–F.
pub fn entries() -> Vec<Entry> {
    let mut out: Vec<Entry> = explicit()
        .iter()
        .map(|p| Entry {
            name: p.name.into(),
            summary: p.summary.into(),
            text: (p.build)(),
        })
        .collect();
    for p in crate::scenario::presets::all() {
        let text = format!(
            "# diefill scenario preset {}: {}\n{}",
            p.name,
            p.summary,
            crate::scenario::scenario_to_toml(&p.scenario)
        );
        out.push(Entry {
            name: p.name,
            summary: p.summary,
            text,
        });
    }
    out
}

/// The built-in case called `name`.
pub fn find(name: &str) -> Option<Entry> {
    entries().into_iter().find(|e| e.name == name)
}

/// The explicit-level built-in cases.
pub fn explicit() -> &'static [Preset] {
    &[
        Preset {
            name: "settling-heap-2d",
            summary: "2-D column of 504 polydisperse discs (0.18-0.22 mm) collapsing into a heap in a 12 mm box, vacuum",
            build: settling_heap_2d,
        },
        Preset {
            name: "two-sphere-impact-3d",
            summary: "3-D head-on elastic impact of two 1 mm spheres at 0.2 m/s (Hertz check; traced)",
            build: two_sphere_impact_3d,
        },
    ]
}

const MATERIALS: &str = r#"[[materials]]
name = "mcc"
youngs_modulus = 8.7e9
poisson_ratio = 0.3
density = 1500.0
friction = 0.3
surface_energy = 0.0

[[materials]]
name = "steel"
youngs_modulus = 2.1e11
poisson_ratio = 0.29
density = 7800.0
friction = 0.3
surface_energy = 0.0
"#;

/// A deterministic hash in [0, 1) (no RNG state needed for fixed presets).
fn unit(k: u64) -> f64 {
    let mut x = k.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    x ^= x >> 31;
    x = x.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x ^= x >> 29;
    (x >> 11) as f64 / (1u64 << 53) as f64
}

fn settling_heap_2d() -> String {
    let mut s = String::new();
    s.push_str(
        "# Built-in case: a 2-D settling heap (explicit level).\n\
         dimension = \"2d\"\ngravity = [0.0, -9.81, 0.0]\ntime_step_fraction = 0.5\n\
         end_time = 0.12\nseed = 1\n\n[damping]\nparticle_particle = 0.05\nparticle_wall = 0.10\n\n",
    );
    s.push_str(MATERIALS);
    let (w, h) = (0.012, 0.012);
    for (a, b) in [
        ((0.0, 0.0), (w, 0.0)),
        ((0.0, 0.0), (0.0, h)),
        ((w, 0.0), (w, h)),
    ] {
        let _ = write!(
            s,
            "\n[[walls]]\nkind = \"segment\"\nstart = [{:?}, {:?}, 0.0]\nend = [{:?}, {:?}, 0.0]\nmaterial = \"steel\"\n",
            a.0, a.1, b.0, b.1
        );
    }
    let (cols, rows) = (14, 36);
    let pitch = 0.24e-3;
    let x0 = 0.5 * w - 0.5 * (cols - 1) as f64 * pitch;
    let mut id = 0u64;
    for r in 0..rows {
        for c in 0..cols {
            let radius = 0.09e-3 + 0.02e-3 * unit(3 * id);
            let x = x0 + c as f64 * pitch + 0.01e-3 * (unit(3 * id + 1) - 0.5);
            let y = 0.15e-3 + r as f64 * pitch;
            let vx = 0.01 * (unit(3 * id + 2) - 0.5);
            let _ = write!(
                s,
                "\n[[particles]]\nid = {id}\nposition = [{x:?}, {y:?}, 0.0]\nvelocity = [{vx:?}, 0.0, 0.0]\nradius = {radius:?}\nmaterial = \"mcc\"\n"
            );
            id += 1;
        }
    }
    s.push_str("\n[output]\ntrace = [0, 250, 503]\ntrace_interval = 1000\nsample_interval = 1.0e-3\ncheckpoint_interval = 0.01\n");
    s
}

fn two_sphere_impact_3d() -> String {
    let mut s = String::new();
    s.push_str(
        "# Head-on impact of two equal elastic spheres (beta = 0).\n\
         dimension = \"3d\"\ngravity = [0.0, 0.0, 0.0]\ntime_step_fraction = 0.1\n\
         end_time = 2.0e-5\nseed = 1\n\n[damping]\nparticle_particle = 0.0\nparticle_wall = 0.0\n\n",
    );
    s.push_str(MATERIALS);
    s.push_str(
        "\n[[particles]]\nid = 0\nposition = [-0.000501, 0.0, 0.0]\nvelocity = [0.1, 0.0, 0.0]\nradius = 5.0e-4\nmaterial = \"mcc\"\n\
         \n[[particles]]\nid = 1\nposition = [0.000501, 0.0, 0.0]\nvelocity = [-0.1, 0.0, 0.0]\nradius = 5.0e-4\nmaterial = \"mcc\"\n\
         \n[output]\ntrace = [0, 1]\ntrace_interval = 10\nsample_interval = 1.0e-6\ncheckpoint_interval = 1.0e-5\n",
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::parse_case;
    use std::path::Path;

    /// Every explicit preset is a valid case.
    #[test]
    fn presets_validate() {
        for p in explicit() {
            let text = (p.build)();
            parse_case(&text, Path::new(p.name)).unwrap_or_else(|e| panic!("{}: {e}", p.name));
        }
        let sweep = crate::sweep::plan::parse(DEFAULT_SWEEP, Path::new("preset:default")).unwrap();
        assert_eq!(sweep.runs.len(), 2);
        assert_eq!(
            sweep.runs[0].bed_key, sweep.runs[1].bed_key,
            "one settled bed"
        );
    }
}
