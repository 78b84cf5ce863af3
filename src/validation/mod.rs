//! Physics verification suite (docs/spec/physics.md §1; the "Verification" list of the
//! DEM-core issue).
//!
//! Every check drives the real code path — a typed [`Case`](crate::case::Case)
//! built here, [`World::from_case`](crate::dem::world::World::from_case), the
//! [`Stepper`](crate::dem::step::Stepper), the gas phase's coupling step
//! [`GasPhase::couple`](crate::cfd::GasPhase::couple) — or, for
//! quasi-static laws, the contact law functions themselves, and compares
//! one measured number with a published or analytical reference.
//! References that have no closed form (the damped Hertz restitution, the
//! elastic oblique impact) are computed by independent integrators written
//! in this module, never by the code under test.
//!
//! | file | what it checks |
//! |---|---|
//! | [`hertz_impact`] | normal elastic impact: δ_max, F_max, t_c (Hertz 1882), energy |
//! | [`restitution`] | damped normal impact: e(β) against an RK4 reference |
//! | [`mindlin`] | Mindlin–Deresiewicz micro-slip, Thornton–Yin varying F_n |
//! | [`oblique`] | elastic oblique impact (Maw, Barber & Fawcett 1976) |
//! | [`jkr`] | JKR pull-off, separation point, hanging sphere |
//! | [`rolling`] | sphere on an incline: rolling and sliding |
//! | [`rest`] | a packed bed at rest stays at rest |
//! | [`gas`] | gas phase: Di Felice terminal velocity, vacuum free fall, fixed-bed Δp, closed-box mass and relaxation, hydrostatic rest, suction, shear-wave decay, wave advection |
//!
//! `run_suite(true)` is the quick suite (seconds in a release build), run by
//! `cargo test` through one unit test per check family; `run_suite(false)`
//! uses finer steps, more cases and longer runs (`diefill validate`).

mod common;
pub mod gas;
pub mod hertz_impact;
pub mod jkr;
pub mod mindlin;
pub mod oblique;
pub mod rest;
pub mod restitution;
pub mod rolling;

/// One verification result: a measured value against its reference.
///
/// `tolerance` is relative to `|expected|` unless the name ends in
/// `(abs)` (then it is absolute, in `unit`), or in `(upper bound)` or
/// `(lower bound)` (then `expected` is that bound on `measured` and
/// `tolerance` is 0).
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub name: String,
    /// The published or analytical result the expectation comes from.
    pub source: String,
    pub measured: f64,
    pub expected: f64,
    pub tolerance: f64,
    pub unit: String,
    pub pass: bool,
}

impl Check {
    /// |measured − expected| ≤ tolerance · |expected|.
    pub fn relative(
        name: impl Into<String>,
        source: impl Into<String>,
        measured: f64,
        expected: f64,
        tolerance: f64,
        unit: impl Into<String>,
    ) -> Self {
        Check {
            name: name.into(),
            source: source.into(),
            measured,
            expected,
            tolerance,
            unit: unit.into(),
            pass: (measured - expected).abs() <= tolerance * expected.abs(),
        }
    }

    /// |measured − expected| ≤ tolerance; the name gets the suffix `(abs)`.
    pub fn absolute(
        name: impl Into<String>,
        source: impl Into<String>,
        measured: f64,
        expected: f64,
        tolerance: f64,
        unit: impl Into<String>,
    ) -> Self {
        Check {
            name: format!("{} (abs)", name.into()),
            source: source.into(),
            measured,
            expected,
            tolerance,
            unit: unit.into(),
            pass: (measured - expected).abs() <= tolerance,
        }
    }

    /// measured ≤ bound.
    pub fn at_most(
        name: impl Into<String>,
        source: impl Into<String>,
        measured: f64,
        bound: f64,
        unit: impl Into<String>,
    ) -> Self {
        Check {
            name: format!("{} (upper bound)", name.into()),
            source: source.into(),
            measured,
            expected: bound,
            tolerance: 0.0,
            unit: unit.into(),
            pass: measured <= bound,
        }
    }

    /// measured ≥ bound.
    pub fn at_least(
        name: impl Into<String>,
        source: impl Into<String>,
        measured: f64,
        bound: f64,
        unit: impl Into<String>,
    ) -> Self {
        Check {
            name: format!("{} (lower bound)", name.into()),
            source: source.into(),
            measured,
            expected: bound,
            tolerance: 0.0,
            unit: unit.into(),
            pass: measured >= bound,
        }
    }

    /// A check family whose simulation failed before it could measure.
    pub fn failed(name: impl Into<String>, why: impl std::fmt::Display) -> Self {
        Check {
            name: name.into(),
            source: format!("simulation failed: {why}"),
            measured: f64::NAN,
            expected: f64::NAN,
            tolerance: 0.0,
            unit: String::new(),
            pass: false,
        }
    }
}

/// Run every check; `quick` selects the small configuration used by
/// `cargo test` (coarser steps, fewer angles, shorter runs).
pub fn run_suite(quick: bool) -> Vec<Check> {
    let mut out = vec![];
    out.extend(hertz_impact::checks(quick));
    out.extend(restitution::checks(quick));
    out.extend(mindlin::checks(quick));
    out.extend(oblique::checks(quick));
    out.extend(jkr::checks(quick));
    out.extend(rolling::checks(quick));
    out.extend(rest::checks(quick));
    out.extend(gas::checks(quick));
    out
}

#[cfg(test)]
mod tests {
    /// The full suite (finer steps, all angles, 1e5-step bed): every check
    /// passes. Slow in a debug build; run with
    /// `cargo test --release --lib validation -- --ignored --nocapture`.
    #[test]
    #[ignore = "full suite, run in release: cargo test --release --lib validation -- --ignored"]
    fn full_suite_passes() {
        super::common::assert_all_pass(&super::run_suite(false));
    }
}
