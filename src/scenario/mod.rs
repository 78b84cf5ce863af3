//! Die-filling scenarios (docs/spec/scenarios.md): the scenario-level case file, its
//! expansion into the explicit level, particle generation and the built-in
//! scenario presets.
//!
//! A case file is scenario level when it has a top-level `scenario` key
//! (with a `[[powder]]` list); otherwise it is explicit level.

pub mod build;
pub mod generate;
pub mod generated;
pub mod layout;
pub mod presets;
pub mod schema;

use crate::case::validate::syntax_error;
use crate::case::{Case, CaseError};
pub use schema::Scenario;
use std::path::Path;

/// A case file after loading: the explicit case, and the scenario it came
/// from when it was scenario level.
pub struct Loaded {
    pub case: Case,
    pub scenario: Option<Scenario>,
}

/// Whether TOML text is a scenario-level file.
pub fn is_scenario(text: &str) -> bool {
    toml::from_str::<toml::Table>(text)
        .map(|t| t.contains_key("scenario"))
        .unwrap_or(false)
}

/// Parse a scenario-level file.
pub fn parse_scenario(text: &str, file: &Path) -> Result<Scenario, CaseError> {
    toml::from_str(text).map_err(|e| syntax_error(file, text, &e))
}

/// The scenario as TOML (every default written out).
pub fn scenario_to_toml(s: &Scenario) -> String {
    toml::to_string(s).expect("a scenario serialises")
}

/// Parse either level.
pub fn parse_any(text: &str, file: &Path) -> Result<Loaded, CaseError> {
    if is_scenario(text) {
        let s = parse_scenario(text, file)?;
        let case = build::build(&s, file)?;
        // The expanded case must pass the explicit-level checks too.
        let case = crate::case::validate::validate(&case.to_raw(), file)?;
        Ok(Loaded {
            case,
            scenario: Some(s),
        })
    } else {
        Ok(Loaded {
            case: crate::case::parse_case(text, file)?,
            scenario: None,
        })
    }
}

/// Read and parse a case file of either level.
pub fn load_any(path: &Path) -> Result<Loaded, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_any(&text, path)
}
