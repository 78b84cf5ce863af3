//! Field paths of a case (`shoe.velocity`, `air.enabled`,
//! `powder[0].diameter`) and setting a value at one in the case's TOML.
//!
//! A path is a dot-separated list of keys, each optionally followed by
//! array indices in brackets. Setting creates missing tables (so
//! `air.cell_size` works when the case has no `[air]` table yet), but never
//! array elements: `powder[3]` in a case with two powders is an error. That
//! a key exists in the schema is checked afterwards, when the modified case
//! is parsed (the schema rejects unknown keys).

use std::fmt;

/// One step of a path: a table key or an array index.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    Key(String),
    Index(usize),
}

/// A parsed field path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldPath {
    pub text: String,
    pub steps: Vec<Step>,
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.text)
    }
}

/// Why a path cannot be parsed or set.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PathError {
    #[error(
        "'{0}' is not a field path: use keys separated by dots with optional [index], e.g. shoe.velocity or powder[0].diameter"
    )]
    Syntax(String),
    #[error("'{path}': {what}")]
    Set { path: String, what: String },
}

fn is_key_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '-'
}

impl FieldPath {
    /// Parse `a.b[0].c`.
    pub fn parse(text: &str) -> Result<FieldPath, PathError> {
        let bad = || PathError::Syntax(text.to_string());
        let mut steps = vec![];
        for part in text.split('.') {
            let (key, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if key.is_empty() || !key.chars().all(is_key_char) {
                return Err(bad());
            }
            steps.push(Step::Key(key.to_string()));
            while !rest.is_empty() {
                let close = rest.find(']').ok_or_else(bad)?;
                if !rest.starts_with('[') {
                    return Err(bad());
                }
                let index: usize = rest[1..close].parse().map_err(|_| bad())?;
                steps.push(Step::Index(index));
                rest = &rest[close + 1..];
            }
        }
        Ok(FieldPath {
            text: text.to_string(),
            steps,
        })
    }

    /// Whether this path is `prefix` or lies below it (`powder[0]` is below
    /// `powder`).
    pub fn starts_with_key(&self, key: &str) -> bool {
        matches!(self.steps.first(), Some(Step::Key(k)) if k == key)
    }

    /// Set `value` at this path in `doc`, creating missing tables.
    pub fn set(&self, doc: &mut toml::Value, value: toml::Value) -> Result<(), PathError> {
        let err = |what: String| PathError::Set {
            path: self.text.clone(),
            what,
        };
        let mut here = doc;
        let mut walked = String::new();
        for (i, step) in self.steps.iter().enumerate() {
            let last = i + 1 == self.steps.len();
            match step {
                Step::Key(k) => {
                    let table = here.as_table_mut().ok_or_else(|| {
                        err(format!("'{walked}' is not a table, it has no field '{k}'"))
                    })?;
                    if last {
                        table.insert(k.clone(), value);
                        return Ok(());
                    }
                    here = table
                        .entry(k.clone())
                        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
                    if !walked.is_empty() {
                        walked.push('.');
                    }
                    walked.push_str(k);
                }
                Step::Index(n) => {
                    let array = here.as_array_mut().ok_or_else(|| {
                        err(format!("'{walked}' is not a list, so [{n}] does not apply"))
                    })?;
                    let len = array.len();
                    let slot = array.get_mut(*n).ok_or_else(|| {
                        err(format!(
                            "'{walked}' has {len} entries, so [{n}] does not exist (indices start at 0)"
                        ))
                    })?;
                    if last {
                        *slot = value;
                        return Ok(());
                    }
                    here = slot;
                    walked.push_str(&format!("[{n}]"));
                }
            }
        }
        Ok(())
    }
}

/// A value as it appears in a run name: numbers in their shortest form,
/// strings bare, anything else as TOML.
pub fn value_label(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => format!("{i}"),
        toml::Value::Boolean(b) => format!("{b}"),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_keys_and_indices() {
        let p = FieldPath::parse("powder[1].distribution.mean").unwrap();
        assert_eq!(
            p.steps,
            vec![
                Step::Key("powder".into()),
                Step::Index(1),
                Step::Key("distribution".into()),
                Step::Key("mean".into())
            ]
        );
        assert!(p.starts_with_key("powder"));
        assert_eq!(
            FieldPath::parse("gas.x_max").unwrap().steps.len(),
            2,
            "underscores belong to keys"
        );
    }

    #[test]
    fn rejects_malformed_paths() {
        for bad in [
            "", ".a", "a.", "a..b", "a[", "a[x]", "a[-1]", "a]0[", "a[0]b", "sh oe",
        ] {
            assert!(
                matches!(FieldPath::parse(bad), Err(PathError::Syntax(_))),
                "{bad:?} must be rejected"
            );
        }
    }

    fn doc() -> toml::Value {
        toml::from_str::<toml::Table>(
            "[shoe]\nvelocity = 0.1\n[[powder]]\nname = \"a\"\n[[powder]]\nname = \"b\"\n",
        )
        .map(toml::Value::Table)
        .unwrap()
    }

    #[test]
    fn sets_existing_and_missing_fields() {
        let mut d = doc();
        FieldPath::parse("shoe.velocity")
            .unwrap()
            .set(&mut d, toml::Value::Float(0.2))
            .unwrap();
        FieldPath::parse("air.enabled")
            .unwrap()
            .set(&mut d, toml::Value::Boolean(true))
            .unwrap();
        FieldPath::parse("powder[1].diameter")
            .unwrap()
            .set(&mut d, toml::Value::Float(1e-4))
            .unwrap();
        assert_eq!(d["shoe"]["velocity"].as_float(), Some(0.2));
        assert_eq!(d["air"]["enabled"].as_bool(), Some(true));
        assert_eq!(d["powder"][1]["diameter"].as_float(), Some(1e-4));
        assert!(d["powder"][0].get("diameter").is_none());
    }

    #[test]
    fn refuses_missing_entries_and_wrong_kinds() {
        let mut d = doc();
        let e = FieldPath::parse("powder[2].diameter")
            .unwrap()
            .set(&mut d, toml::Value::Float(1e-4))
            .unwrap_err();
        assert!(e.to_string().contains("has 2 entries"), "{e}");
        let e = FieldPath::parse("shoe[0]")
            .unwrap()
            .set(&mut d, toml::Value::Float(1.0))
            .unwrap_err();
        assert!(e.to_string().contains("not a list"), "{e}");
        let e = FieldPath::parse("shoe.velocity.x")
            .unwrap()
            .set(&mut d, toml::Value::Float(1.0))
            .unwrap_err();
        assert!(e.to_string().contains("not a table"), "{e}");
    }
}

/// A `PATH=VALUE` override from the command line: the value is read as a
/// TOML value (`0.1`, `true`, `"gravity"`, `[0.0, -9.81, 0.0]`), and as a
/// bare string when it is not one (`mode=suction`).
pub fn parse_assignment(text: &str) -> Result<(FieldPath, toml::Value), PathError> {
    let (p, v) = text.split_once('=').ok_or_else(|| PathError::Set {
        path: text.to_string(),
        what: "must be PATH=VALUE, e.g. shoe.velocity=0.2".into(),
    })?;
    let path = FieldPath::parse(p.trim())?;
    let v = v.trim();
    let value = toml::from_str::<toml::Table>(&format!("v = {v}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(v.to_string()));
    Ok((path, value))
}

/// A loaded case written out with every default, at its own level
/// (scenario or explicit), as a TOML document whose fields can be set.
pub fn resolved_document(loaded: &crate::scenario::Loaded) -> toml::Value {
    let resolved = match &loaded.scenario {
        Some(s) => crate::scenario::scenario_to_toml(s),
        None => loaded.case.to_toml(),
    };
    toml::Value::Table(
        toml::from_str::<toml::Table>(&resolved).expect("a resolved case is valid TOML"),
    )
}

/// The case text with `sets` applied: the case is first written out with
/// every default (scenario or explicit level), so any field can be set.
/// The result still has to be parsed (which checks the fields exist and
/// their values).
pub fn override_case(
    loaded: &crate::scenario::Loaded,
    sets: &[(FieldPath, toml::Value)],
) -> Result<String, PathError> {
    let mut doc = resolved_document(loaded);
    for (p, v) in sets {
        p.set(&mut doc, v.clone())?;
    }
    Ok(toml::to_string(&doc).expect("a TOML value serialises"))
}

#[cfg(test)]
mod assignment_tests {
    use super::*;

    #[test]
    fn values_are_toml_or_bare_strings() {
        let (p, v) = parse_assignment("shoe.velocity=0.2").unwrap();
        assert_eq!(p.text, "shoe.velocity");
        assert_eq!(v, toml::Value::Float(0.2));
        assert_eq!(
            parse_assignment("air.enabled = true").unwrap().1,
            toml::Value::Boolean(true)
        );
        assert_eq!(
            parse_assignment("filling.mode=suction").unwrap().1,
            toml::Value::String("suction".into())
        );
        assert_eq!(
            parse_assignment("seed=3").unwrap().1,
            toml::Value::Integer(3)
        );
        assert!(parse_assignment("shoe.velocity").is_err());
        assert!(parse_assignment("a..b=1").is_err());
    }
}
