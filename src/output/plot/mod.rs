//! Plots (PNG) with the data behind each (CSV beside it), drawn with the
//! same canvas and bundled font as the snapshots: a [`Chart`] of labelled
//! series on linear or logarithmic axes with ticks, tick labels, axis
//! labels, a title, reference lines and a legend.
//!
//! - [`write_plots`]: the plots of one run directory, from its CSV files
//!   and summary.json, into `plots/`: die mass vs time (total, and per
//!   species for mixtures), m/φ vs time with the slope M*, concentration
//!   profiles over die columns and layers with the mean line (density
//!   mixtures: c_i with c_m; size mixtures: x_i/x_f with 1), die-cell
//!   concentrations vs V/V_total, and x^d, x_i^s vs m/m_total with x_f
//!   and x_f^L;
//! - [`write_comparison_plots`]: runs side by side (air and vacuum) —
//!   die mass and m/φ vs time, one series per run;
//! - [`write_sweep_plots`]: across runs — M* vs (η*)^(−2/5)(d_p*)^(3/5),
//!   M̄ vs v_s and δ vs v_s with the fitted δ = (v_c/v_s)^α.
//!
//! Each plot `NAME` is `NAME.png` and `NAME.csv` (columns
//! `series,<x>,<y>`: one row per point, reference lines as two points).//!
//! `chart.rs` is the chart itself (axes, drawing, CSV); `run.rs` the
//! plots of one run directory and runs side by side; `sweep.rs` the plots
//! across a sweep's runs.

mod chart;
mod run;
mod sweep;
#[cfg(test)]
mod tests;

pub use chart::{Chart, RefLine, Scale, Series, Style};
pub use run::{
    Table, die_mass_chart, m_over_phi_chart, read_table, write_comparison_plots, write_plots,
};
pub use sweep::{SweepRun, write_sweep_plots};
