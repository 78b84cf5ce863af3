//! Phase two of reading a case: check every value of a [`RawCase`] and build
//! the typed [`Case`], or say exactly what is wrong.
//!
//! Every error names the file, the field (as a path such as
//! `particles[3].radius`, with list positions counted from 0 in file order)
//! and what is allowed, so that a script generating case files can be fixed
//! without reading this code. Validation stops at the first error: the CLI
//! prints one message, and later checks may depend on earlier ones (the
//! overlap test needs valid radii).
//!
//! Checks that relate many particles to each other (overlapping start
//! positions) use a hash grid and never compare all pairs, because cases
//! hold hundreds of thousands of particles.
//!
//! The reverse direction, [`Case::to_toml`], writes the fully resolved case
//! (every default spelt out) that `diefill run` stores as `DIR/case.toml`.
//!
//! One file per part of the case: [`check`] holds the value checks every
//! part uses (finite, > 0, >= 0, vectors, the 2-D plane) and the number
//! formatting of messages and files; [`materials`], [`walls`],
//! [`particles`] (with the periodic range and the start-overlap search),
//! [`gas`] (grid, faces, blocked boxes, punch, die box), [`output`] and
//! [`stages`] (settling and early stop) check their tables; [`scenario`]
//! checks a scenario-level file before it is built; [`syntax`]
//! locates TOML-level errors; [`write`] is the resolved-case writer.

mod check;
mod gas;
mod materials;
mod output;
mod particles;
mod scenario;
mod stages;
mod syntax;
mod walls;
mod write;

use super::raw::{RawCase, RawDimension};
use super::{Case, Dimension};
use check::{Checked, Checker};
use materials::MaterialNames;
use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};

pub(crate) use check::fmt_f64;
pub use scenario::validate_scenario;
pub(crate) use syntax::syntax_error;

/// Overlap tolerated at the start, as a fraction of the smaller radius
/// (particle pairs) or of the particle's radius (walls). Generators place
/// touching spheres with rounding error; anything deeper would start the run
/// with a spurious elastic explosion.
pub const START_OVERLAP_TOLERANCE: f64 = 1e-3;

/// What is wrong with a case file.
///
/// Every variant names the file; [`CaseError::Invalid`] also names the field
/// and, where there is one, the offending value. `Display` gives the one-line
/// message the CLI prints, e.g.
/// `case.toml: particles[3].radius = -1e-5: must be > 0 (metres)`.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file could not be read.
    #[error("{}: cannot read the case file: {source}", file.display())]
    Io {
        file: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The text is not valid TOML, or does not fit the schema: unknown key,
    /// missing key, wrong type, unknown keyword, wrong vector length.
    #[error("{}", describe_syntax(file, *line, *column, field.as_deref(), message))]
    Syntax {
        file: PathBuf,
        /// 1-based line and column of the offending text, where known.
        line: Option<usize>,
        column: Option<usize>,
        /// Path of the key the error is at (`particles[1].colour`), where
        /// it could be located.
        field: Option<String>,
        /// The parser's description, which names the key or the allowed
        /// values.
        message: String,
    },
    /// A value is out of range or inconsistent with another one.
    #[error("{}: {field}{}: {message}", file.display(), DisplayValue(value))]
    Invalid {
        file: PathBuf,
        /// Path of the field, e.g. `walls[0].normal`.
        field: String,
        /// The offending value as written back in TOML syntax, where one
        /// value is to blame.
        value: Option<String>,
        /// What is allowed, or how to fix it.
        message: String,
    },
}

impl CaseError {
    /// The case file the error is about.
    pub fn file(&self) -> &Path {
        match self {
            CaseError::Io { file, .. }
            | CaseError::Syntax { file, .. }
            | CaseError::Invalid { file, .. } => file,
        }
    }

    /// An `Invalid` error at `field` of `file`, with the float to blame
    /// where there is one: for what only building a case finds out (a
    /// generated bed that does not fit its shoe).
    pub fn invalid(
        file: &Path,
        field: &str,
        value: Option<f64>,
        message: impl Into<String>,
    ) -> Self {
        CaseError::Invalid {
            file: file.to_path_buf(),
            field: field.to_string(),
            value: value.map(fmt_f64),
            message: message.into(),
        }
    }

    /// The field path, where known.
    pub fn field(&self) -> Option<&str> {
        match self {
            CaseError::Io { .. } => None,
            CaseError::Syntax { field, .. } => field.as_deref(),
            CaseError::Invalid { field, .. } => Some(field),
        }
    }
}

/// Formats `= value` after the field of an `Invalid` error, if there is one.
struct DisplayValue<'a>(&'a Option<String>);

impl fmt::Display for DisplayValue<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.0 {
            Some(value) => write!(f, " = {value}"),
            None => Ok(()),
        }
    }
}

/// Formats a `Syntax` error as `file:line:column: field: message`, leaving
/// out whatever is unknown.
fn describe_syntax(
    file: &Path,
    line: Option<usize>,
    column: Option<usize>,
    field: Option<&str>,
    message: &str,
) -> String {
    let mut out = file.display().to_string();
    if let Some(line) = line {
        let _ = write!(out, ":{line}");
        if let Some(column) = column {
            let _ = write!(out, ":{column}");
        }
    }
    if let Some(field) = field {
        let _ = write!(out, ": {field}");
    }
    let _ = write!(out, ": {message}");
    out
}

/// Read and validate the case file at `path`.
pub fn load_case(path: &Path) -> Result<Case, CaseError> {
    let text = std::fs::read_to_string(path).map_err(|source| CaseError::Io {
        file: path.to_path_buf(),
        source,
    })?;
    parse_case(&text, path)
}

/// Parse and validate case text; `file` is only used to name the file in
/// errors.
pub fn parse_case(text: &str, file: &Path) -> Result<Case, CaseError> {
    let raw: RawCase = toml::from_str(text).map_err(|err| syntax_error(file, text, &err))?;
    validate(&raw, file)
}

/// Validate an already deserialised case; `file` is only used in errors.
///
/// Public so that code which builds a [`RawCase`] itself (presets, sweeps)
/// gets exactly the checks a case file gets.
pub fn validate(raw: &RawCase, file: &Path) -> Result<Case, CaseError> {
    let dimension = match raw.dimension {
        RawDimension::Two => Dimension::Two,
        RawDimension::Three => Dimension::Three,
    };
    Checker { file, dimension }.case(raw)
}

impl Checker<'_> {
    /// Check every table in file order, then the geometric checks.
    fn case(&self, raw: &RawCase) -> Checked<Case> {
        let gravity = self.planar("gravity", raw.gravity)?;
        let time_step_fraction = self.finite("time_step_fraction", raw.time_step_fraction)?;
        if !(time_step_fraction > 0.0 && time_step_fraction <= 1.0) {
            return Err(self.bad(
                "time_step_fraction",
                time_step_fraction,
                "must be in (0, 1] (fraction of the Rayleigh time step)",
            ));
        }
        let end_time = self.positive("end_time", raw.end_time, "seconds")?;
        let damping = self.damping(&raw.damping)?;
        let materials = self.materials(&raw.materials)?;
        let names = MaterialNames::new(&materials);
        let walls = raw
            .walls
            .iter()
            .enumerate()
            .map(|(i, w)| self.wall(i, w, &names))
            .collect::<Checked<Vec<_>>>()?;
        let particles = self.particles(&raw.particles, &names)?;
        let periodic = match &raw.periodic {
            Some(p) => Some(self.periodic(p, &particles)?),
            None => None,
        };
        let gas = raw.gas.as_ref().map(|g| self.gas(g)).transpose()?;
        if let Some(k) = gas.as_ref().and_then(|g| g.punch_wall) {
            self.punch_wall(k, &walls)?;
        }
        let die = raw.die.as_ref().map(|b| self.aabb("die", b)).transpose()?;
        let output = self.output(&raw.output, end_time, &particles)?;
        let species = species_names(raw);
        let mut particles = particles;
        for (p, r) in particles.iter_mut().zip(&raw.particles) {
            let name = r.species.as_deref().unwrap_or(&r.material);
            p.species = species.iter().position(|s| s == name).unwrap_or(0);
        }
        let settle = raw
            .settle
            .as_ref()
            .map(|r| self.settle(r, walls.len()))
            .transpose()?;
        let stop = raw
            .stop
            .as_ref()
            .map(|r| self.stop(r, die.is_some()))
            .transpose()?;

        // The geometric checks last: they are the expensive ones and rely on
        // every individual value being valid.
        self.check_overlaps(&particles, periodic.as_ref())?;
        let absent = settle.as_ref().map_or(&[][..], |s| &s.absent_walls[..]);
        self.check_walls(&particles, &walls, absent)?;

        Ok(Case {
            dimension: self.dimension,
            gravity,
            time_step_fraction,
            end_time,
            seed: raw.seed,
            damping,
            materials,
            walls,
            particles,
            periodic,
            gas,
            die,
            output,
            species,
            settle,
            stop,
        })
    }
}

/// Species names in order of first appearance; a particle without a
/// `species` belongs to the species named after its material.
fn species_names(raw: &RawCase) -> Vec<String> {
    let mut out: Vec<String> = vec![];
    for p in &raw.particles {
        let name = p.species.as_deref().unwrap_or(&p.material);
        if !out.iter().any(|s| s == name) {
            out.push(name.to_string());
        }
    }
    out
}

#[cfg(test)]
mod tests;
