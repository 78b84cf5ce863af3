//! The original program's gas table `flowdata`: one setting a line, a
//! label and a value (the last word of the line). Labels are matched
//! whole, without regard to case or repeated blanks; an unknown label, a
//! label given twice or a missing one is an error naming file and line.
//!
//! The table's axes: X horizontal, Y the slab thickness, Z vertical (the
//! case's y). Cell numbers are 1-based.

use super::ImportError;
use super::deck::{line_error, number};
use std::path::{Path, PathBuf};

/// Every label of the table, in the order of the reference file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Key {
    Model,
    CellsX,
    CellsY,
    CellsZ,
    OriginX,
    OriginY,
    OriginZ,
    SizeX,
    SizeY,
    SizeZ,
    NewtonIterations,
    IcgIterations,
    NewtonTolerance,
    IcgTolerance,
    FlagLeft,
    FlagRight,
    FlagBack,
    FlagFront,
    FlagBottom,
    FlagTop,
    Temperature,
    ShearViscosity,
    BulkViscosity,
    MolarMass,
    InitialVelocityX,
    InitialVelocityY,
    InitialVelocityZ,
    InitialPressure,
    VelocityLeft,
    VelocityRight,
    VelocityBack,
    VelocityFront,
    VelocityBottom,
    VelocityTop,
    PressureLeft,
    PressureRight,
    PressureBack,
    PressureFront,
    PressureBottom,
    PressureTop,
    Obstacles,
    DieXFrom,
    DieXTo,
    DieYFrom,
    DieYTo,
    DieZFrom,
    DieZTo,
    Suction,
    PunchVelocity,
    PunchWall,
}

/// Labels as the reference file writes them.
pub const LABELS: [(&str, Key); 50] = [
    ("Hydrodynamics model", Key::Model),
    ("X fluid cells in bed", Key::CellsX),
    ("Y fluid cells in bed", Key::CellsY),
    ("Z fluid cells in bed", Key::CellsZ),
    ("Bed x-origin, xb0", Key::OriginX),
    ("Bed y-origin, yb0", Key::OriginY),
    ("Bed z-origin, zb0", Key::OriginZ),
    ("Bed x-dimension, xbed (m)", Key::SizeX),
    ("Bed y-dimension, ybed (m)", Key::SizeY),
    ("Bed z-dimension, zbed (m)", Key::SizeZ),
    (
        "Maximum Newton method iterates, itm_new",
        Key::NewtonIterations,
    ),
    ("Maximum ICG Method Iterates,itm_icg", Key::IcgIterations),
    (
        "Relative error Newton iterates, eps_new",
        Key::NewtonTolerance,
    ),
    ("Relative error ICG iterates, eps_icg", Key::IcgTolerance),
    ("Left boundary cell-flag, hxl", Key::FlagLeft),
    ("Right boundary cell-flag, hxh", Key::FlagRight),
    ("Back boundary cell-flag, hyl", Key::FlagBack),
    ("Front boundary cell-flag, hyh", Key::FlagFront),
    ("Bottom boundary cell-flag, hzl", Key::FlagBottom),
    ("Top boundary cell-flag, hzh", Key::FlagTop),
    ("Fluid temperature, TK (K)", Key::Temperature),
    (
        "Fluid shear viscosity, Mhu_gas (kg/ms)",
        Key::ShearViscosity,
    ),
    (
        "Fluid bulk viscosity, Labda_gas (kg/ms)",
        Key::BulkViscosity,
    ),
    ("Average gas molar mass, M_gas (kg/mol)", Key::MolarMass),
    ("Initial x-fluid velocity (m/s)", Key::InitialVelocityX),
    ("Initial y-fluid velocity (m/s)", Key::InitialVelocityY),
    ("Initial z-fluid velocity (m/s)", Key::InitialVelocityZ),
    ("Initial fluid pressure (pa)", Key::InitialPressure),
    ("Left boundary fluid velocity (m/s)", Key::VelocityLeft),
    ("Right boundary fluid velocity (m/s)", Key::VelocityRight),
    ("Back boundary fluid velocity (m/s)", Key::VelocityBack),
    ("Front boundary fluid velocity (m/s)", Key::VelocityFront),
    ("Bottom boundary fluid velocity (m/s)", Key::VelocityBottom),
    ("Top boundary fluid velocity (m/s)", Key::VelocityTop),
    ("Left boundary fluid pressure (Pa)", Key::PressureLeft),
    ("Right boundary fluid pressure (Pa)", Key::PressureRight),
    ("Back boundary fluid pressure (Pa)", Key::PressureBack),
    ("Front boundary fluid pressure (Pa)", Key::PressureFront),
    ("Bottom boundary fluid pressure (Pa)", Key::PressureBottom),
    ("Top boundary fluid pressure (Pa)", Key::PressureTop),
    ("Number of obstacles, nobs", Key::Obstacles),
    ("X fluid cells in die start from", Key::DieXFrom),
    ("X fluid cells in die end to", Key::DieXTo),
    ("Y fluid cells in die start from", Key::DieYFrom),
    ("Y fluid cells in die end to", Key::DieYTo),
    ("Z fluid cells in die start from", Key::DieZFrom),
    ("Z fluid cells in die end to", Key::DieZTo),
    ("Suction filling? (YES/NO)", Key::Suction),
    ("Punch velocity (m/s)", Key::PunchVelocity),
    ("Wall number of punch", Key::PunchWall),
];

/// One entry as read.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    pub line: usize,
    pub text: String,
    pub value: String,
}

/// A read gas table.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowData {
    pub file: PathBuf,
    entries: Vec<(Key, Entry)>,
}

fn normalise(label: &str) -> String {
    label
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
        .to_ascii_lowercase()
}

/// The label of `key` as the reference file writes it.
pub fn label(key: Key) -> &'static str {
    LABELS
        .iter()
        .find(|(_, k)| *k == key)
        .map(|(l, _)| *l)
        .unwrap()
}

/// Read the table text (`file` is used in messages only).
pub fn parse(text: &str, file: &Path) -> Result<FlowData, ImportError> {
    let mut entries: Vec<(Key, Entry)> = vec![];
    for (k, raw) in text.lines().enumerate() {
        let line = k + 1;
        let trimmed = raw.trim();
        if trimmed.is_empty() {
            continue;
        }
        let err = |m: String| line_error(file, line, trimmed, m);
        let Some(split) = trimmed.rfind(char::is_whitespace) else {
            return Err(err("expected a label and a value".into()));
        };
        let (lab, value) = (trimmed[..split].trim(), trimmed[split..].trim());
        let n = normalise(lab);
        let Some(&(_, key)) = LABELS.iter().find(|(l, _)| normalise(l) == n) else {
            return Err(err(format!(
                "unknown setting '{lab}' (the settings of the reference flowdata are known)"
            )));
        };
        if let Some((_, first)) = entries.iter().find(|(k2, _)| *k2 == key) {
            return Err(err(format!("given twice (first on line {})", first.line)));
        }
        entries.push((
            key,
            Entry {
                line,
                text: trimmed.to_string(),
                value: value.to_string(),
            },
        ));
    }
    Ok(FlowData {
        file: file.to_path_buf(),
        entries,
    })
}

impl FlowData {
    /// The entry of `key`, or an error saying it is missing.
    pub fn entry(&self, key: Key) -> Result<&Entry, ImportError> {
        self.entries
            .iter()
            .find(|(k, _)| *k == key)
            .map(|(_, e)| e)
            .ok_or_else(|| ImportError::File {
                file: self.file.clone(),
                message: format!("missing setting '{}'", label(key)),
            })
    }

    /// An error at the line of `key`.
    pub fn error(&self, key: Key, message: impl Into<String>) -> ImportError {
        match self.entry(key) {
            Ok(e) => line_error(&self.file, e.line, &e.text, message),
            Err(e) => e,
        }
    }

    /// A real value.
    pub fn real(&self, key: Key) -> Result<f64, ImportError> {
        let e = self.entry(key)?;
        number(&e.value).ok_or_else(|| {
            line_error(
                &self.file,
                e.line,
                &e.text,
                format!("'{}' is not a number", e.value),
            )
        })
    }

    /// A whole number >= `min`.
    pub fn whole(&self, key: Key, min: u64) -> Result<u64, ImportError> {
        let e = self.entry(key)?;
        e.value
            .parse::<u64>()
            .ok()
            .filter(|&v| v >= min)
            .ok_or_else(|| {
                line_error(
                    &self.file,
                    e.line,
                    &e.text,
                    format!("'{}' is not a whole number >= {min}", e.value),
                )
            })
    }

    /// The line number of `key` (0 when missing).
    pub fn line(&self, key: Key) -> usize {
        self.entry(key).map(|e| e.line).unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_match_without_case_or_repeated_blanks() {
        let f = parse(
            "X  FLUID cells in bed\t82\nbed x-origin, xb0 0.002\n",
            Path::new("flowdata"),
        )
        .unwrap();
        assert_eq!(f.whole(Key::CellsX, 1).unwrap(), 82);
        assert_eq!(f.real(Key::OriginX).unwrap(), 0.002);
        let e = f.real(Key::OriginY).unwrap_err().to_string();
        assert!(e.contains("missing setting 'Bed y-origin, yb0'"), "{e}");
    }

    #[test]
    fn unknown_and_repeated_settings_name_their_line() {
        let e = parse(
            "X fluid cells in bed 82\nColour of gas blue\n",
            Path::new("fd"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.starts_with("fd:2: `Colour of gas blue`: unknown setting"),
            "{e}"
        );
        let e = parse(
            "X fluid cells in bed 82\nX fluid cells in bed 80\n",
            Path::new("fd"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("given twice (first on line 1)"), "{e}");
    }
}
