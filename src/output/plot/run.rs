//! The plots of one run directory (from its CSV files and summary.json)
//! and of runs side by side.

use super::{Chart, RefLine, Series, Style};
use crate::output::render::{RenderError, Rgb, short_number};
use crate::output::summary::{Summary, defined};
use std::path::{Path, PathBuf};

/// A CSV file of numbers with a header.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// (x, y) pairs of two columns.
    pub fn pairs(&self, x: usize, y: usize) -> Vec<(f64, f64)> {
        self.rows
            .iter()
            .filter_map(|r| Some((*r.get(x)?, *r.get(y)?)))
            .collect()
    }
}

/// Read a numeric CSV file; None when the file does not exist.
pub fn read_table(path: &Path) -> Result<Option<Table>, RenderError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => {
            return Err(RenderError::Io {
                path: path.into(),
                source: e,
            });
        }
    };
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    let mut rows = vec![];
    for (k, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let row: Result<Vec<f64>, _> = line.split(',').map(|s| s.trim().parse::<f64>()).collect();
        let row = row.map_err(|e| RenderError::Data {
            path: path.into(),
            detail: format!("line {}: {e} (expected numbers)", k + 2),
        })?;
        rows.push(row);
    }
    Ok(Some(Table { header, rows }))
}

/// Die mass vs time, one labelled series per run or species.
pub fn die_mass_chart(series: &[(String, Vec<(f64, f64)>)]) -> Chart {
    let mut c = Chart::new(
        "Mass in the die",
        "time (s)",
        "time_s",
        "die mass (kg)",
        "mass_kg",
    );
    for (label, pts) in series {
        c.series.push(Series::new(label, pts.clone(), Style::Line));
    }
    c
}

/// Normalised die mass m/φ vs time, one series per run; with one run's
/// (M*, T̄) the mean slope is drawn from the origin to T̄.
pub fn m_over_phi_chart(series: &[(String, Vec<(f64, f64)>)], slope: Option<(f64, f64)>) -> Chart {
    let mut c = Chart::new(
        "Normalised die mass m/φ",
        "time (s)",
        "time_s",
        "m/φ (s)",
        "m_over_phi_s",
    );
    for (label, pts) in series {
        c.series.push(Series::new(label, pts.clone(), Style::Line));
    }
    if let Some((m_star, t_fill)) = slope.filter(|s| s.0.is_finite() && s.1.is_finite()) {
        c.series.push(Series {
            colour: Some(Rgb(90, 90, 90)),
            ..Series::new(
                &format!("mean slope M* = {}", short_number(m_star)),
                vec![(0.0, 0.0), (t_fill, m_star * t_fill)],
                Style::Dashed,
            )
        });
    }
    c
}

/// A profile over cells 1..n with a mean line.
fn profile_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    y_key: &str,
    profiles: &[(&str, Vec<f64>)],
    mean: Option<(f64, &str)>,
) -> Chart {
    let mut c = Chart::new(title, x_label, "cell", y_label, y_key);
    c.x_integer = true;
    for (label, v) in profiles {
        let pts = v
            .iter()
            .enumerate()
            .map(|(k, y)| ((k + 1) as f64, *y))
            .collect();
        c.series.push(Series::new(label, pts, Style::LineMarkers));
    }
    if let Some((m, label)) = mean {
        c.ref_lines.push(RefLine {
            value: m,
            label: label.into(),
        });
    }
    c
}

/// The run's summary.json; None when there is none (yet).
fn read_summary(dir: &Path) -> Result<Option<Summary>, RenderError> {
    let p = dir.join("summary.json");
    match std::fs::read_to_string(&p) {
        Ok(t) => serde_json::from_str(&t)
            .map(Some)
            .map_err(|e| RenderError::Data {
                path: p.clone(),
                detail: format!("not a summary: {e}"),
            }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(RenderError::Io { path: p, source: e }),
    }
}

/// Species names of die_mass.csv's `mass_kg_<species>` columns (not the
/// size-class columns `mass_kg_d<µm>um`).
fn species_columns(t: &Table) -> Vec<(String, usize)> {
    t.header
        .iter()
        .enumerate()
        .filter_map(|(k, h)| {
            let s = h.strip_prefix("mass_kg_")?;
            let size_class = s.starts_with('d')
                && s.ends_with("um")
                && s[1..s.len() - 2].chars().all(|c| c.is_ascii_digit());
            (!size_class).then(|| (s.to_string(), k))
        })
        .collect()
}

/// The plots written into one directory.
struct Written {
    out: PathBuf,
    files: Vec<PathBuf>,
}

impl Written {
    /// Save `c` as `NAME.png` and `NAME.csv`, unless it has no finite
    /// point yet (e.g. nothing has entered the die in a short run): the
    /// plot is then left out like any other missing data.
    fn save(&mut self, c: Chart, name: &str) -> Result<(), RenderError> {
        if c.data_range(true).is_none() || c.data_range(false).is_none() {
            return Ok(());
        }
        self.files.push(c.save(&self.out, name)?);
        Ok(())
    }
}

/// The plots of the run directory `dir` into `dir/plots/` (each with its
/// CSV); returns the PNG files written. Plots whose data the run does not
/// have are left out.
pub fn write_plots(dir: &Path) -> Result<Vec<PathBuf>, RenderError> {
    let summary = read_summary(dir)?.unwrap_or_default();
    let mut w = Written {
        out: dir.join("plots"),
        files: vec![],
    };
    if let Some(t) = read_table(&dir.join("die_mass.csv"))?
        && let (Some(ti), Some(mi)) = (t.column("time_s"), t.column("mass_kg"))
        && !t.rows.is_empty()
    {
        let mut series = vec![("total".to_string(), t.pairs(ti, mi))];
        let sp = species_columns(&t);
        if sp.len() > 1 {
            series.extend(sp.iter().map(|(name, k)| (name.clone(), t.pairs(ti, *k))));
        }
        w.save(die_mass_chart(&series), "die_mass")?;
    }

    if let Some(t) = read_table(&dir.join("m_over_phi.csv"))?
        && let (Some(ti), Some(mi)) = (t.column("time_s"), t.column("m_over_phi"))
        && !t.rows.is_empty()
    {
        let slope = defined(summary.m_star).zip(defined(summary.fill_time_s));
        w.save(
            m_over_phi_chart(&[("m/φ".into(), t.pairs(ti, mi))], slope),
            "m_over_phi",
        )?;
    }

    profile_plots(&summary, &mut w)?;
    concentration_die_plots(dir, defined(summary.initial_light_concentration), &mut w)?;
    fines_fraction_plot(dir, &summary, &mut w)?;
    Ok(w.files)
}

/// Profiles over the die's columns and layers at the end: the light
/// concentration of a density mixture (with the shoe's at t = 0 and c_m),
/// the fines fraction x_i/x_f of a size mixture.
fn profile_plots(summary: &Summary, w: &mut Written) -> Result<(), RenderError> {
    // Density mixtures: light concentration per die cell.
    let c_m = defined(summary.initial_light_concentration);
    let light = summary.light_species.as_deref().unwrap_or("light");
    for (die, shoe, name, x_label) in [
        (
            &summary.concentration_columns,
            &summary.shoe_concentration_columns,
            "concentration_columns",
            "die column (1 = left)",
        ),
        (
            &summary.concentration_layers,
            &summary.shoe_concentration_layers,
            "concentration_layers",
            "die layer (1 = top)",
        ),
    ] {
        if let Some(v) = die.clone() {
            let mut profiles = vec![("die, end of fill", v)];
            if let Some(s) = shoe.clone() {
                profiles.push(("shoe, t = 0", s));
            }
            let c = profile_chart(
                &format!("Concentration of {light} particles"),
                x_label,
                "light volume concentration c",
                "c",
                &profiles,
                c_m.map(|m| (m, "mean of the initial bed c_m")),
            );
            w.save(c, name)?;
        }
    }
    // Size mixtures: fines fraction per die cell, normalised by x_f.
    for (cells, name, x_label) in [
        (
            &summary.fines_fraction_columns,
            "fines_columns",
            "die column (1 = left)",
        ),
        (
            &summary.fines_fraction_layers,
            "fines_layers",
            "die layer (1 = top)",
        ),
    ] {
        if let Some(v) = cells.clone() {
            let c = profile_chart(
                "Fines mass fraction per die cell",
                x_label,
                "x_i / x_f",
                "x_i_over_x_f",
                &[("die, end of fill", v)],
                Some((1.0, "bed mean (x_i = x_f)")),
            );
            w.save(c, name)?;
        }
    }

    Ok(())
}

/// The light concentration per die column and layer against the solid
/// volume discharged (concentration_die.csv), with c_m.
fn concentration_die_plots(
    dir: &Path,
    c_m: Option<f64>,
    w: &mut Written,
) -> Result<(), RenderError> {
    if let Some(t) = read_table(&dir.join("concentration_die.csv"))?
        && let Some(vi) = t.column("v_over_v_total")
        && !t.rows.is_empty()
    {
        for (prefix, name, what) in [
            ("c_column_", "concentration_die_columns", "column"),
            ("c_layer_", "concentration_die_layers", "layer"),
        ] {
            let mut c = Chart::new(
                &format!("Light concentration per die {what} during filling"),
                "solid volume discharged V/V_total",
                "v_over_v_total",
                "light volume concentration c",
                "c",
            );
            for (k, h) in t.header.iter().enumerate() {
                if let Some(n) = h.strip_prefix(prefix) {
                    c.series.push(Series::new(
                        &format!("{what} {n}"),
                        t.pairs(vi, k),
                        Style::Line,
                    ));
                }
            }
            if let Some(m) = c_m {
                c.ref_lines.push(RefLine {
                    value: m,
                    label: "c_m".into(),
                });
            }
            if !c.series.is_empty() {
                w.save(c, name)?;
            }
        }
    }

    Ok(())
}

/// The fines fractions of the sample and the die against m/m_total
/// (fines.csv), with x_f and x_f^L.
fn fines_fraction_plot(dir: &Path, summary: &Summary, w: &mut Written) -> Result<(), RenderError> {
    if let Some(t) = read_table(&dir.join("fines.csv"))?
        && let (Some(mi), Some(si), Some(di)) = (
            t.column("m_over_m_total"),
            t.column("x_sample"),
            t.column("x_die"),
        )
        && !t.rows.is_empty()
    {
        let mut c = Chart::new(
            "Fines fraction during filling",
            "m/m_total",
            "m_over_m_total",
            "fines mass fraction",
            "x",
        )
        .with(Series::new(
            "sample x_i^s",
            t.pairs(mi, si),
            Style::LineMarkers,
        ))
        .with(Series::new("die x^d", t.pairs(mi, di), Style::Line));
        if let Some(x) = defined(summary.fines_mass_fraction_bed) {
            c.ref_lines.push(RefLine {
                value: x,
                label: "bed x_f".into(),
            });
        }
        if let Some(x) = defined(summary.limiting_fines_fraction) {
            c.ref_lines.push(RefLine {
                value: x,
                label: "limiting x_f^L".into(),
            });
        }
        w.save(c, "fines_fraction")?;
    }
    Ok(())
}

/// Runs side by side (e.g. air and vacuum): `runs` = (label, run
/// directory); die mass and m/φ vs time, one series per run, into `out`.
pub fn write_comparison_plots(
    out: &Path,
    runs: &[(String, PathBuf)],
) -> Result<Vec<PathBuf>, RenderError> {
    let mut mass = vec![];
    let mut mphi = vec![];
    for (label, dir) in runs {
        if let Some(t) = read_table(&dir.join("die_mass.csv"))?
            && let (Some(ti), Some(mi)) = (t.column("time_s"), t.column("mass_kg"))
        {
            mass.push((label.clone(), t.pairs(ti, mi)));
        }
        if let Some(t) = read_table(&dir.join("m_over_phi.csv"))?
            && let (Some(ti), Some(mi)) = (t.column("time_s"), t.column("m_over_phi"))
        {
            mphi.push((label.clone(), t.pairs(ti, mi)));
        }
    }
    let mut written = vec![];
    if !mass.is_empty() {
        written.push(die_mass_chart(&mass).save(out, "die_mass")?);
    }
    if !mphi.is_empty() {
        written.push(m_over_phi_chart(&mphi, None).save(out, "m_over_phi")?);
    }
    Ok(written)
}
