//! `diefill import`: the original program's input decks as a diefill case.
//!
//! Research groups hold years of decks in the reference code's command
//! language (shared/reference/README.md). This module reads them unchanged
//! and writes the explicit-level case of docs/spec/interface.md, with a comment at
//! every value that says which deck line it came from and how it was
//! converted:
//!
//! - [`deck`]: the command decks (lexer and parser, with line numbers);
//! - [`flowdata`]: the two-column gas table;
//! - [`convert`]: what the decks' commands set up and when they run
//!   (`save`, `restart`, `gas`, cycles);
//! - `emit`: that set-up as a typed case with a note at every value
//!   (materials by type, walls in definition order, random generation, the
//!   settling stage before `save`, the filling stage after `restart`),
//!   written by the resolved-case writer with the notes as comments;
//! - `gas`: the gas table as the case's gas grid, die and punch.
//!
//! Every command and option is mapped explicitly; one whose meaning is not
//! known is an [`ImportError`] naming file, line and command (exit code 2,
//! nothing written). The purely visual commands (`anim`, `layers`, `plot`)
//! are accepted, and `anim` sets the snapshot interval.
//!
//! Which files take part: the particles deck; the filling deck when given
//! (`--filling`); the gas table given with `--gas`, or else a file named
//! `flowdata` beside the filling deck (beside the particles deck when
//! there is no filling deck), as the original program read `flowdata`
//! from where it ran. A file is read as a deck rather than a case file
//! when its name ends in `.deck`, or when its first word is `start` or
//! `restart` followed by a blank (see [`is_deck`]).

pub mod convert;
pub mod deck;
mod emit;
pub mod flowdata;
mod gas;

use crate::case::CaseError;
use std::path::{Path, PathBuf};

/// What went wrong reading decks; all are input errors (exit code 2).
#[derive(Debug, thiserror::Error)]
pub enum ImportError {
    /// A command, option or setting at a line of a deck or table.
    #[error("{}:{line}: `{command}`: {message}", file.display())]
    Line {
        file: PathBuf,
        line: usize,
        command: String,
        message: String,
    },
    /// A problem of a whole file (a missing setting or command).
    #[error("{}: {message}", file.display())]
    File { file: PathBuf, message: String },
    #[error("{}: cannot read: {source}", file.display())]
    Io {
        file: PathBuf,
        source: std::io::Error,
    },
    /// The decks convert, but the case they describe is not valid.
    #[error(transparent)]
    Case(#[from] CaseError),
}

/// The files of one import.
#[derive(Debug, Clone, Default)]
pub struct Sources {
    pub particles: PathBuf,
    pub filling: Option<PathBuf>,
    pub gas: Option<PathBuf>,
}

fn read(path: &Path) -> Result<String, ImportError> {
    std::fs::read_to_string(path).map_err(|source| ImportError::Io {
        file: path.to_path_buf(),
        source,
    })
}

/// Whether `text` read from `path` is a deck of the original program: the
/// name ends in `.deck` (any case), or the first word of the first
/// non-blank line is `start` or `restart` followed by a blank (a TOML file
/// cannot begin that way: a key is followed by `=`).
pub fn is_deck(path: &Path, text: &str) -> bool {
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("deck"))
    {
        return true;
    }
    let Some(first) = text.lines().map(str::trim).find(|l| !l.is_empty()) else {
        return false;
    };
    let mut words = first.split_whitespace();
    let keyword = words.next().unwrap_or("").to_ascii_lowercase();
    let next = words.next().unwrap_or("");
    (keyword == "start" || keyword == "restart") && !next.is_empty() && !next.starts_with('=')
}

/// Read the decks of `src` and return the case as TOML text (what
/// `diefill import` prints); the text is checked by the case validator
/// before it is returned.
pub fn import(src: &Sources) -> Result<String, ImportError> {
    let particles = deck::parse(&read(&src.particles)?, &src.particles)?;
    let filling = match &src.filling {
        Some(p) => Some(deck::parse(&read(p)?, p)?),
        None => None,
    };
    let gas_path = match &src.gas {
        Some(p) => Some(p.clone()),
        None => {
            let beside = src.filling.as_ref().unwrap_or(&src.particles);
            let dir = beside.parent().unwrap_or(Path::new(""));
            let candidate = dir.join("flowdata");
            candidate.is_file().then_some(candidate)
        }
    };
    let gas = match &gas_path {
        Some(p) => Some(flowdata::parse(&read(p)?, p)?),
        None => None,
    };
    let text = convert::convert(&particles, filling.as_ref(), gas.as_ref())?;
    crate::case::parse_case(&text, &src.particles)?;
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decks_are_told_from_case_files() {
        let p = Path::new;
        assert!(is_deck(p("a.deck"), "anything"));
        assert!(is_deck(p("a.DECK"), ""));
        assert!(is_deck(
            p("input"),
            "\n  start 0.0455 0.0234 0.00065 1 1 1 log\n"
        ));
        assert!(is_deck(p("fill"), "restart GEN\n"));
        assert!(!is_deck(p("case.toml"), "start = 1\n"));
        assert!(!is_deck(p("case"), "start =1\n"));
        assert!(!is_deck(p("case.toml"), "dimension = \"2d\"\n"));
        assert!(!is_deck(p("empty"), ""));
    }
}
