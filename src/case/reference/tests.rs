use super::*;
use crate::scenario::schema::*;
use std::collections::BTreeSet;
use std::path::Path;

/// Keys of a TOML value, list entries as `[]`.
fn keys(prefix: &str, v: &toml::Value, out: &mut BTreeSet<String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                keys(&p, x, out);
            }
        }
        toml::Value::Array(a) if a.iter().all(|x| x.is_table()) && !a.is_empty() => {
            for x in a {
                keys(&format!("{prefix}[]"), x, out);
            }
        }
        _ => {
            out.insert(prefix.to_string());
        }
    }
}

fn documented(fields: &[Field]) -> BTreeSet<String> {
    fields.iter().map(|x| x.path.to_string()).collect()
}

/// Every key of a fully populated scenario is in the table, and every
/// key in the table is one of the scenario's.
#[test]
fn scenario_table_matches_the_schema() {
    let mut p = crate::scenario::presets::find("stationary-2d-polydisperse-130um-air").unwrap();
    p.thickness = Some(1e-3);
    p.shoe.height = Some(1e-2);
    p.shoe.clearance = Some(1e-4);
    p.filling.punch_velocity = Some(0.1);
    p.air.cell_size = Some(1e-3);
    p.air.coupling_interval = Some(10);
    p.output.checkpoint_interval = Some(0.1);
    let mut w = p.powder[0].clone();
    w.diameter = Some(1e-4);
    w.count = Some(10);
    w.mass_fraction = Some(0.5);
    w.cohesion = Some(1.0);
    w.surface_energy = Some(0.1);
    if let Some(d) = &mut w.distribution {
        d.std_dev = Some(1e-5);
    }
    p.powder.push(w);
    let v = toml::Value::try_from(&p).unwrap();
    let mut found = BTreeSet::new();
    keys("", &v, &mut found);
    assert_eq!(found, documented(SCENARIO));
}

/// Whether a resolved value is the documented default (numbers
/// compared as numbers: `1e-4` is `0.0001`).
fn same(v: &toml::Value, doc: &str) -> bool {
    let d: toml::Value = toml::from_str::<toml::Table>(&format!("v = {doc}")).unwrap()["v"].clone();
    equal(v, &d)
}

fn equal(a: &toml::Value, b: &toml::Value) -> bool {
    let num = |x: &toml::Value| x.as_float().or(x.as_integer().map(|i| i as f64));
    match (a, b) {
        (toml::Value::Array(x), toml::Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| equal(p, q))
        }
        _ => match (num(a), num(b)) {
            (Some(p), Some(q)) => p == q,
            _ => a == b,
        },
    }
}

/// Walk `path` (with `[]` for the first entry of a list) in `v`.
fn lookup<'a>(v: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    let mut here = v;
    for part in path.split('.') {
        let (key, list) = match part.strip_suffix("[]") {
            Some(k) => (k, true),
            None => (part, false),
        };
        here = here.get(key)?;
        if list {
            here = here.get(0)?;
        }
    }
    Some(here)
}

fn check_defaults(fields: &[Field], resolved: &toml::Value) -> usize {
    let literal = |d: &str| toml::from_str::<toml::Table>(&format!("v = {d}")).is_ok();
    let mut checked = 0;
    for x in fields.iter().filter(|x| literal(x.default)) {
        let Some(here) = lookup(resolved, x.path) else {
            continue; // an optional key the minimal case leaves out
        };
        checked += 1;
        assert!(
            same(here, x.default),
            "{}: the table says {}, the code resolves {here}",
            x.path,
            x.default
        );
    }
    checked
}

/// The explicit defaults in the table are what a minimal explicit case
/// (every optional table present, its optional keys left out)
/// resolves to.
#[test]
fn explicit_defaults_are_the_code_defaults() {
    let minimal = "dimension = \"3d\"\ngravity = [0.0, -9.81, 0.0]\nend_time = 0.1\n\
        [[materials]]\nname = \"m\"\nyoungs_modulus = 1e9\npoisson_ratio = 0.3\ndensity = 1000.0\nfriction = 0.3\n\
        [[walls]]\nkind = \"plane\"\npoint = [0.0, 0.0, 0.0]\nnormal = [0.0, 1.0, 0.0]\nmaterial = \"m\"\n\
        [[particles]]\nid = 0\nposition = [0.0, 0.001, 0.0]\nradius = 5e-4\nmaterial = \"m\"\n\
        [gas]\norigin = [-0.002, 0.0, -0.002]\ncells = [4, 4, 4]\ncell_size = 0.001\n\
        [die]\nmin = [-0.001, 0.0, -0.001]\nmax = [0.001, 0.001, 0.001]\n\
        [settle]\n[stop]\n";
    let case = crate::case::parse_case(minimal, Path::new("minimal.toml")).unwrap();
    let v: toml::Value = toml::from_str(&case.to_toml()).unwrap();
    let n = check_defaults(EXPLICIT, &v);
    assert!(n >= 25, "only {n} defaults checked");
}

/// The scenario defaults in the table are what a minimal scenario
/// resolves to.
#[test]
fn scenario_defaults_are_the_code_defaults() {
    let minimal = "scenario = \"x\"\ndimension = \"2d\"\nend_time = 0.1\n\
                   [die]\nwidth = 1e-3\ndepth = 1e-3\n[shoe]\nwidth = 2e-3\nbed_height = 1e-3\n\
                   [[powder]]\nname = \"a\"\ndiameter = 1e-4\ndensity = 1000.0\n";
    let s: Scenario = toml::from_str(minimal).unwrap();
    let v = toml::Value::try_from(&s).unwrap();
    let n = check_defaults(SCENARIO, &v);
    assert!(n >= 20, "only {n} defaults checked");
}

/// Every key written by the explicit expansion of any built-in case is
/// in the explicit table.
#[test]
fn explicit_table_covers_every_written_key() {
    let doc = documented(EXPLICIT);
    let mut seen = BTreeSet::new();
    for e in crate::presets::entries() {
        let l = crate::scenario::parse_any(&e.text, Path::new(&e.name)).unwrap();
        let v: toml::Value = toml::from_str(&l.case.to_toml()).unwrap();
        keys("", &v, &mut seen);
    }
    let missing: Vec<&String> = seen.iter().filter(|k| !doc.contains(*k)).collect();
    assert!(missing.is_empty(), "undocumented keys: {missing:?}");
    // Keys written by some built-in case, so the check is not empty.
    for k in [
        "gas.punch_wall",
        "periodic.axis",
        "walls[].edge_a",
        "stop.window",
    ] {
        assert!(seen.contains(k), "{k} not exercised");
    }
}

/// The committed page is the generated one (regenerate it with
/// `diefill reference > docs/case-reference.md`).
#[test]
fn docs_page_is_up_to_date() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/case-reference.md");
    let page = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        page == markdown(),
        "{} is out of date: run `cargo run --release -- reference > docs/case-reference.md`",
        path.display()
    );
}
