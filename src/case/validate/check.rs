//! The checks every table uses: finite numbers, > 0, >= 0, vectors and
//! the 2-D plane, each naming file, field and what is allowed; and how
//! numbers, vectors and strings are written in messages and in files.

use super::CaseError;
use crate::case::Dimension;
use crate::case::raw::RawVec3;
use glam::DVec3;
use std::fmt;
use std::path::Path;

/// Formats a float so that TOML reads it back bit for bit: Rust's shortest
/// round-trip digits, in plain form (`0.3`, `1500.0`, `1e-5`) unless the
/// exponent form is much shorter (`8.7e9` rather than `8700000000.0`).
/// Non-finite values use TOML's spelling; they only occur in messages.
pub(crate) fn fmt_f64(v: f64) -> String {
    if v.is_nan() {
        return "nan".to_string();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.to_string();
    }
    let plain = format!("{v:?}");
    let exponent = format!("{v:e}");
    if exponent.len() + 2 < plain.len() {
        exponent
    } else {
        plain
    }
}

pub(super) fn fmt_vec(v: RawVec3) -> String {
    format!("[{}, {}, {}]", fmt_f64(v[0]), fmt_f64(v[1]), fmt_f64(v[2]))
}

/// A TOML basic string, quoted and escaped.
pub(super) fn fmt_str(s: &str) -> String {
    toml::Value::String(s.to_string()).to_string()
}

pub(super) const AXES: [&str; 3] = ["x", "y", "z"];

/// The path of a field in a list entry, e.g. `particles[3].radius`, kept
/// unformatted until an error needs it: a large case has millions of
/// fields and almost never an error.
#[derive(Clone, Copy)]
pub(super) struct KeyPath {
    list: &'static str,
    index: usize,
    key: &'static str,
}

impl KeyPath {
    pub(super) fn new(list: &'static str, index: usize, key: &'static str) -> Self {
        Self { list, index, key }
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}[{}].{}", self.list, self.index, self.key)
    }
}

/// Checking context: which file (for the errors) and which dimension (for
/// the 2-D rules).
pub(super) struct Checker<'a> {
    pub(super) file: &'a Path,
    pub(super) dimension: Dimension,
}

/// Result of one check.
pub(super) type Checked<T> = Result<T, CaseError>;

impl Checker<'_> {
    pub(super) fn error(
        &self,
        field: impl fmt::Display,
        value: Option<String>,
        message: impl Into<String>,
    ) -> CaseError {
        CaseError::Invalid {
            file: self.file.to_path_buf(),
            field: field.to_string(),
            value,
            message: message.into(),
        }
    }

    pub(super) fn bad(
        &self,
        field: impl fmt::Display + Copy,
        value: f64,
        message: impl Into<String>,
    ) -> CaseError {
        self.error(field, Some(fmt_f64(value)), message)
    }

    pub(super) fn finite(&self, field: impl fmt::Display + Copy, v: f64) -> Checked<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.bad(field, v, "must be a finite number"))
        }
    }

    /// Finite and > 0; `unit` says what the number measures.
    pub(super) fn positive(
        &self,
        field: impl fmt::Display + Copy,
        v: f64,
        unit: &str,
    ) -> Checked<f64> {
        if self.finite(field, v)? > 0.0 {
            Ok(v)
        } else {
            Err(self.bad(field, v, format!("must be > 0 ({unit})")))
        }
    }

    /// Finite and >= 0; `unit` says what the number measures.
    pub(super) fn non_negative(
        &self,
        field: impl fmt::Display + Copy,
        v: f64,
        unit: &str,
    ) -> Checked<f64> {
        if self.finite(field, v)? >= 0.0 {
            Ok(v)
        } else {
            Err(self.bad(field, v, format!("must be >= 0 ({unit})")))
        }
    }

    /// Finite and > 0, in the words of the scenario level.
    pub(super) fn finite_positive(&self, field: &str, v: f64) -> Checked<f64> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.bad(field, v, "must be a finite number > 0"))
        }
    }

    /// Finite and >= 0, in the words of the scenario level; `unit` says
    /// what the number measures.
    pub(super) fn finite_non_negative(&self, field: &str, v: f64, unit: &str) -> Checked<f64> {
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(self.bad(field, v, format!("must be a finite number >= 0 ({unit})")))
        }
    }

    pub(super) fn vec3(&self, field: impl fmt::Display + Copy, v: RawVec3) -> Checked<DVec3> {
        if v.iter().all(|c| c.is_finite()) {
            Ok(DVec3::from_array(v))
        } else {
            Err(self.error(
                field,
                Some(fmt_vec(v)),
                "every component must be a finite number",
            ))
        }
    }

    /// A position, velocity or direction: in 2-D everything lies in the x–y
    /// plane, so z must be 0.
    pub(super) fn planar(&self, field: impl fmt::Display + Copy, v: RawVec3) -> Checked<DVec3> {
        let out = self.vec3(field, v)?;
        if self.dimension == Dimension::Two && out.z != 0.0 {
            return Err(self.error(
                field,
                Some(fmt_vec(v)),
                "the z component must be 0 in a 2d case",
            ));
        }
        Ok(out)
    }
}
