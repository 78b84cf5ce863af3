//! Comments in a resolved case file: [`Case::to_toml_with_notes`] writes
//! the case with the one resolved-case writer ([`Case::to_toml`]) and then
//! attaches comments to its tables and values (`toml_edit` decor), so a
//! commented case parses to exactly the case an uncommented one does.
//! `diefill import` uses it to say which deck line gave each value.

use super::Case;
use std::collections::BTreeMap;
use toml_edit::{DocumentMut, Item, Table};

/// Comments for a case file, by the path of what they are about.
///
/// Paths name tables and keys as error messages do: `damping`,
/// `materials[0]`, `gas.blocked[1]`, and for values `end_time` or
/// `walls[3].stop_time` (list positions from 0, in file order).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CaseNotes {
    /// Comment lines at the top of the file.
    pub header: Vec<String>,
    /// Comment lines above a table's header.
    pub tables: BTreeMap<String, Vec<String>>,
    /// A comment after a value, on its line.
    pub values: BTreeMap<String, String>,
}

impl CaseNotes {
    /// Add lines (the text split at newlines) above the table at `path`.
    pub fn table(&mut self, path: impl Into<String>, text: &str) {
        self.tables
            .entry(path.into())
            .or_default()
            .extend(text.lines().map(str::to_string));
    }

    /// Set the comment after the value at `path`; an empty text sets none.
    pub fn value(&mut self, path: impl Into<String>, text: impl Into<String>) {
        let text = text.into();
        if !text.is_empty() {
            self.values.insert(path.into(), text);
        }
    }
}

impl Case {
    /// [`Case::to_toml`] with `notes` as comments.
    ///
    /// # Panics
    ///
    /// If a note's path names a table or key the resolved case does not
    /// have: the paths are the caller's, never a user's.
    pub fn to_toml_with_notes(&self, notes: &CaseNotes) -> String {
        let text = self.to_toml();
        let mut doc: DocumentMut = text.parse().expect("the resolved case is TOML");
        if !notes.header.is_empty() {
            let root = doc.as_table_mut();
            let first = root
                .iter()
                .next()
                .map(|(k, _)| k.to_string())
                .expect("a case has keys");
            let mut key = root.key_mut(&first).expect("the first key");
            let old = key
                .leaf_decor()
                .prefix()
                .and_then(|p| p.as_str())
                .unwrap_or("")
                .to_string();
            key.leaf_decor_mut()
                .set_prefix(format!("{}{old}", comment_lines(&notes.header)));
        }
        for (path, lines) in &notes.tables {
            let table = table_at(doc.as_table_mut(), path)
                .unwrap_or_else(|| panic!("a note for {path}, a table the case does not have"));
            let old = table
                .decor()
                .prefix()
                .and_then(|p| p.as_str())
                .unwrap_or("")
                .to_string();
            table
                .decor_mut()
                .set_prefix(format!("{old}{}", comment_lines(lines)));
        }
        for (path, text) in &notes.values {
            let (parent, key) = match path.rsplit_once('.') {
                Some((parent, key)) => (
                    table_at(doc.as_table_mut(), parent).unwrap_or_else(|| {
                        panic!("a note for {path}, in a table the case does not have")
                    }),
                    key,
                ),
                None => (doc.as_table_mut(), path.as_str()),
            };
            let value = parent
                .get_mut(key)
                .and_then(Item::as_value_mut)
                .unwrap_or_else(|| panic!("a note for {path}, a value the case does not have"));
            value
                .decor_mut()
                .set_suffix(format!("  # {}", text.replace('\n', " ")));
        }
        doc.to_string()
    }
}

/// `# line` for each line, each ending in a newline.
fn comment_lines(lines: &[String]) -> String {
    lines.iter().map(|l| format!("# {l}\n")).collect()
}

/// The table at `path` (`gas`, `walls[3]`, `gas.blocked[0]`), if the
/// document has one.
fn table_at<'a>(root: &'a mut Table, path: &str) -> Option<&'a mut Table> {
    let mut table = root;
    for part in path.split('.') {
        table = match part.split_once('[') {
            Some((name, index)) => {
                let index: usize = index.strip_suffix(']')?.parse().ok()?;
                table
                    .get_mut(name)?
                    .as_array_of_tables_mut()?
                    .get_mut(index)?
            }
            None => table.get_mut(part)?.as_table_mut()?,
        };
    }
    Some(table)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::parse_case;
    use std::path::Path;

    const CASE: &str = r#"
dimension = "2d"
gravity = [0.0, -9.81, 0.0]
end_time = 1e-3

[[materials]]
name = "mcc"
youngs_modulus = 8.7e9
poisson_ratio = 0.3
density = 1500.0
friction = 0.3
surface_energy = 0.0

[[walls]]
kind = "segment"
start = [0.0, 0.0, 0.0]
end = [1e-2, 0.0, 0.0]
material = "mcc"

[[particles]]
id = 0
position = [1e-3, 1e-3, 0.0]
radius = 1e-4
material = "mcc"

[gas]
origin = [0.0, 0.0, -2.5e-4]
cells = [20, 10, 1]
cell_size = 5e-4

[[gas.blocked]]
min = [0.0, 0.0, -1.0]
max = [1e-3, 1e-3, 1.0]
"#;

    /// Comments land where their paths say, and the commented text parses
    /// to the same case as the plain one.
    #[test]
    fn notes_are_comments_only() {
        let case = parse_case(CASE, Path::new("case.toml")).unwrap();
        let mut notes = CaseNotes {
            header: vec!["made by hand".into()],
            ..Default::default()
        };
        notes.table("walls[0]", "the floor\nfrom x = 0 to 1 cm");
        notes.table("gas.blocked[0]", "solid corner");
        notes.table("damping", "the defaults");
        notes.value("end_time", "1 ms");
        notes.value("walls[0].end", "x = 1 cm");
        notes.value("gas.cells", "20 × 10");
        notes.value("particles[0].radius", "");
        let text = case.to_toml_with_notes(&notes);
        for line in [
            "# made by hand\n# diefill case: fully resolved",
            "end_time = 0.001  # 1 ms\n",
            "\n# the floor\n# from x = 0 to 1 cm\n[[walls]]\n",
            "end = [0.01, 0.0, 0.0]  # x = 1 cm\n",
            "cells = [20, 10, 1]  # 20 × 10\n",
            "\n# solid corner\n[[gas.blocked]]\n",
            "\n# the defaults\n[damping]\n",
            "radius = 0.0001\n",
        ] {
            assert!(text.contains(line), "{line:?} not in\n{text}");
        }
        assert_eq!(parse_case(&text, Path::new("case.toml")).unwrap(), case);
        assert_eq!(
            case.to_toml_with_notes(&CaseNotes::default()),
            case.to_toml()
        );
    }

    #[test]
    #[should_panic(expected = "a note for walls[1]")]
    fn a_note_for_a_missing_table_is_a_bug() {
        let case = parse_case(CASE, Path::new("case.toml")).unwrap();
        let mut notes = CaseNotes::default();
        notes.table("walls[1]", "no such wall");
        case.to_toml_with_notes(&notes);
    }
}
