//! TOML-level errors (bad syntax, unknown key, wrong type): where in the
//! text they are, as line, column and key path.

use super::CaseError;
use std::path::Path;

/// Turn a parser error into a [`CaseError::Syntax`] with line, column and,
/// where the document is syntactically valid, the key path of the error.
pub(crate) fn syntax_error(file: &Path, text: &str, err: &toml::de::Error) -> CaseError {
    let span = err.span();
    let (line, column) = match &span {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            (Some(line), Some(column))
        }
        None => (None, None),
    };
    // Schema errors (unknown key, wrong type) come from syntactically valid
    // documents, so re-parsing into the span-carrying tree succeeds and the
    // span can be mapped back to a key path.
    let field = span.as_ref().and_then(|span| {
        let doc = toml::de::DeTable::parse(text).ok()?;
        key_path(doc.get_ref(), span.start)
    });
    CaseError::Syntax {
        file: file.to_path_buf(),
        line,
        column,
        field,
        message: err.message().trim().to_string(),
    }
}

/// 1-based line and column (in characters) of byte offset `at`.
fn line_column(text: &str, at: usize) -> (usize, usize) {
    let at = at.min(text.len());
    let before = text.as_bytes()[..at].iter().rposition(|&b| b == b'\n');
    let line_start = before.map_or(0, |nl| nl + 1);
    let line = text.as_bytes()[..line_start]
        .iter()
        .filter(|&&b| b == b'\n')
        .count();
    let column = text
        .get(line_start..at)
        .map_or(at - line_start, |s| s.chars().count());
    (line + 1, column + 1)
}

/// The key path (`particles[1].colour`) of the key or value whose span
/// contains byte offset `at`, if any.
///
/// The whole tree is searched: the span of a table only covers its header,
/// not its body, so containment cannot guide the descent.
fn key_path(table: &toml::de::DeTable<'_>, at: usize) -> Option<String> {
    table.iter().find_map(|(key, value)| {
        if key.span().contains(&at) {
            return Some(key.get_ref().to_string());
        }
        value_path(value, at).map(|rest| format!("{}{rest}", key.get_ref()))
    })
}

/// The rest of the path (`.key` or `[i]...`, or "" for `value` itself) to
/// offset `at` within `value`.
fn value_path(value: &toml::Spanned<toml::de::DeValue<'_>>, at: usize) -> Option<String> {
    let inner = match value.get_ref() {
        toml::de::DeValue::Table(table) => key_path(table, at).map(|path| format!(".{path}")),
        toml::de::DeValue::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(index, item)| value_path(item, at).map(|rest| format!("[{index}]{rest}"))),
        _ => None,
    };
    inner.or_else(|| value.span().contains(&at).then(String::new))
}
