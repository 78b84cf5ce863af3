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
//! `series,<x>,<y>`: one row per point, reference lines as two points).

use crate::analysis::critical_velocity::CriticalVelocityFit;
use crate::output::atomic::write_atomic;
use crate::output::font::{HAlign, VAlign};
use crate::output::render::{
    Canvas, RenderError, Rgb, categorical, io_at, nice_ticks, short_number, superscript,
    tick_labels,
};
use crate::output::summary::{Summary, defined, first_defined};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    Line,
    Markers,
    LineMarkers,
    Dashed,
}

/// One labelled series of points.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
    /// None: the next categorical colour.
    pub colour: Option<Rgb>,
}

impl Series {
    pub fn new(label: &str, points: Vec<(f64, f64)>, style: Style) -> Series {
        Series {
            label: label.into(),
            points,
            style,
            colour: None,
        }
    }
}

/// A horizontal reference line (a mean, a limit).
#[derive(Debug, Clone, PartialEq)]
pub struct RefLine {
    pub value: f64,
    pub label: String,
}

/// Axis scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    Log,
}

/// A chart: labelled series on two axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Chart {
    pub title: String,
    /// Axis labels with units, e.g. "time (s)".
    pub x_label: String,
    pub y_label: String,
    /// CSV column names, e.g. "time_s".
    pub x_key: String,
    pub y_key: String,
    pub series: Vec<Series>,
    pub ref_lines: Vec<RefLine>,
    pub x_scale: Scale,
    pub y_scale: Scale,
    /// Fixed ranges (None: from the data).
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    /// Integer ticks only on x (cell indices).
    pub x_integer: bool,
    pub width: u32,
    pub height: u32,
}

impl Chart {
    pub fn new(title: &str, x_label: &str, x_key: &str, y_label: &str, y_key: &str) -> Chart {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_key: x_key.into(),
            y_key: y_key.into(),
            series: vec![],
            ref_lines: vec![],
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            x_range: None,
            y_range: None,
            x_integer: false,
            width: 800,
            height: 500,
        }
    }

    pub fn with(mut self, s: Series) -> Chart {
        self.series.push(s);
        self
    }

    /// Finite points (positive on log axes).
    fn usable(&self, x: f64, y: f64) -> bool {
        x.is_finite()
            && y.is_finite()
            && (self.x_scale == Scale::Linear || x > 0.0)
            && (self.y_scale == Scale::Linear || y > 0.0)
    }

    /// The data behind the chart.
    pub fn csv(&self) -> String {
        let q = |s: &str| {
            if s.contains([',', '"', '\n']) {
                format!("\"{}\"", s.replace('"', "\"\""))
            } else {
                s.to_string()
            }
        };
        let mut out = format!("series,{},{}\n", q(&self.x_key), q(&self.y_key));
        for s in &self.series {
            for (x, y) in &s.points {
                let _ = writeln!(out, "{},{x:e},{y:e}", q(&s.label));
            }
        }
        if let Some((lo, hi)) = self.data_range(true) {
            for r in &self.ref_lines {
                for x in [lo, hi] {
                    let _ = writeln!(out, "{},{x:e},{:e}", q(&r.label), r.value);
                }
            }
        }
        out
    }

    fn data_range(&self, x_axis: bool) -> Option<(f64, f64)> {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for &(x, y) in &s.points {
                if self.usable(x, y) {
                    let v = if x_axis { x } else { y };
                    lo = lo.min(v);
                    hi = hi.max(v);
                }
            }
        }
        if !x_axis {
            for r in &self.ref_lines {
                if r.value.is_finite() && (self.y_scale == Scale::Linear || r.value > 0.0) {
                    lo = lo.min(r.value);
                    hi = hi.max(r.value);
                }
            }
        }
        lo.is_finite().then_some((lo, hi))
    }

    /// Draw the chart. A chart without any usable point is an error.
    pub fn render(&self) -> Result<Canvas, RenderError> {
        let (Some(xr), Some(yr)) = (
            self.x_range.or_else(|| self.data_range(true)),
            self.y_range.or_else(|| self.data_range(false)),
        ) else {
            return Err(RenderError::Empty(format!(
                "plot {:?} has no finite data points",
                self.title
            )));
        };
        let mut cv = Canvas::new(self.width, self.height, Rgb::WHITE)?;
        let (left, right, top, bottom) = (86.0f32, 24.0f32, 44.0f32, 62.0f32);
        let pw = self.width as f32 - left - right;
        let ph = self.height as f32 - top - bottom;
        if pw < 50.0 || ph < 50.0 {
            return Err(RenderError::Size {
                width: self.width,
                height: self.height,
            });
        }
        let xa = Axis::new(xr, self.x_scale, self.x_range.is_some(), self.x_integer);
        let ya = Axis::new(yr, self.y_scale, self.y_range.is_some(), false);
        let map = |x: f64, y: f64| -> (f32, f32) {
            (
                left + pw * xa.frac(x) as f32,
                top + ph * (1.0 - ya.frac(y)) as f32,
            )
        };
        let black = Rgb::BLACK.color();
        let grid = Rgb(232, 232, 232).color();
        // Grid, ticks and tick labels.
        for (t, l) in xa.ticks.iter().zip(&xa.labels) {
            let (x, _) = map(*t, ya.lo);
            cv.line(x, top, x, top + ph, grid, 1.0);
            cv.line(x, top + ph, x, top + ph + 5.0, black, 1.0);
            cv.text(
                l,
                x,
                top + ph + 8.0,
                12.0,
                black,
                HAlign::Centre,
                VAlign::Top,
            );
        }
        for (t, l) in ya.ticks.iter().zip(&ya.labels) {
            let (_, y) = map(xa.lo, *t);
            cv.line(left, y, left + pw, y, grid, 1.0);
            cv.line(left - 5.0, y, left, y, black, 1.0);
            cv.text(l, left - 8.0, y, 12.0, black, HAlign::Right, VAlign::Middle);
        }
        cv.stroke_rect(left, top, pw, ph, black, 1.0);
        // Axis labels and title.
        let xl = xa.axis_label(&self.x_label);
        cv.text(
            &xl,
            left + 0.5 * pw,
            self.height as f32 - 12.0,
            14.0,
            black,
            HAlign::Centre,
            VAlign::Bottom,
        );
        let yl = ya.axis_label(&self.y_label);
        let ys = cv.fit_size(&yl, 14.0, ph);
        cv.text_rotated(
            &yl,
            18.0,
            top + 0.5 * ph,
            ys,
            black,
            HAlign::Centre,
            VAlign::Top,
            90.0,
        );
        let ts = cv.fit_size(&self.title, 16.0, self.width as f32 - 20.0);
        cv.text(
            &self.title,
            0.5 * self.width as f32,
            12.0,
            ts,
            black,
            HAlign::Centre,
            VAlign::Top,
        );

        // Reference lines, then series.
        let clip = [left, top, left + pw, top + ph];
        let ref_colour = Rgb(90, 90, 90);
        for r in &self.ref_lines {
            if !(r.value.is_finite() && (self.y_scale == Scale::Linear || r.value > 0.0)) {
                continue;
            }
            let (_, y) = map(xa.lo, r.value);
            cv.polyline(
                &[(left, y), (left + pw, y)],
                ref_colour.color(),
                1.5,
                false,
                Some((6.0, 4.0)),
            );
        }
        let mut pts: Vec<(f32, f32)> = vec![];
        for (k, s) in self.series.iter().enumerate() {
            let c = s.colour.unwrap_or_else(|| categorical(k)).color();
            let (line, markers, dash) = match s.style {
                Style::Line => (true, false, None),
                Style::Markers => (false, true, None),
                Style::LineMarkers => (true, true, None),
                Style::Dashed => (true, false, Some((7.0, 4.0))),
            };
            if line {
                // Runs of usable points as polylines, clipped to the plot area.
                pts.clear();
                let mut prev: Option<(f32, f32)> = None;
                for &(x, y) in &s.points {
                    if !self.usable(x, y) {
                        flush(&mut cv, &mut pts, c, dash);
                        prev = None;
                        continue;
                    }
                    let p = map(x, y);
                    if let Some(q) = prev {
                        match clip_segment(q, p, clip) {
                            Some((a, b)) => {
                                if pts.last() != Some(&a) {
                                    flush(&mut cv, &mut pts, c, dash);
                                    pts.push(a);
                                }
                                pts.push(b);
                                if b != p {
                                    flush(&mut cv, &mut pts, c, dash);
                                }
                            }
                            None => flush(&mut cv, &mut pts, c, dash),
                        }
                    }
                    prev = Some(p);
                }
                flush(&mut cv, &mut pts, c, dash);
            }
            if markers {
                for &(x, y) in &s.points {
                    if self.usable(x, y) {
                        let (px, py) = map(x, y);
                        if px >= clip[0] - 0.5
                            && px <= clip[2] + 0.5
                            && py >= clip[1] - 0.5
                            && py <= clip[3] + 0.5
                        {
                            cv.disc(px, py, 4.0, c);
                            cv.circle(px, py, 4.0, Rgb::WHITE.color(), 1.0);
                        }
                    }
                }
            }
        }
        self.legend(&mut cv, &map, clip, ref_colour);
        Ok(cv)
    }

    /// Legend in the corner of the plot with the fewest points.
    fn legend(
        &self,
        cv: &mut Canvas,
        map: &dyn Fn(f64, f64) -> (f32, f32),
        clip: [f32; 4],
        ref_colour: Rgb,
    ) {
        let n = self.series.len() + self.ref_lines.len();
        if n < 2 && self.ref_lines.is_empty() {
            return;
        }
        let size = 12.0;
        let labels: Vec<&str> = self
            .series
            .iter()
            .map(|s| s.label.as_str())
            .chain(self.ref_lines.iter().map(|r| r.label.as_str()))
            .collect();
        let tw = labels
            .iter()
            .map(|l| cv.text_width(l, size))
            .fold(0.0, f32::max);
        let (w, h) = (tw + 44.0, 18.0 * n as f32 + 8.0);
        let corners = [
            (clip[2] - w - 6.0, clip[1] + 6.0),
            (clip[0] + 6.0, clip[1] + 6.0),
            (clip[2] - w - 6.0, clip[3] - h - 6.0),
            (clip[0] + 6.0, clip[3] - h - 6.0),
        ];
        // Points (and points along lines) under each candidate box.
        let count = |(x0, y0): (f32, f32)| {
            let inside = |(px, py): (f32, f32)| {
                px >= x0 - 10.0 && px <= x0 + w + 10.0 && py >= y0 - 10.0 && py <= y0 + h + 10.0
            };
            let mut n = 0;
            for s in &self.series {
                let mut prev: Option<(f32, f32)> = None;
                for &(x, y) in s.points.iter().filter(|&&(x, y)| self.usable(x, y)) {
                    let p = map(x, y);
                    if inside(p) {
                        n += 4;
                    }
                    if let Some(q) = prev.filter(|_| s.style != Style::Markers) {
                        n += (1..8)
                            .filter(|k| {
                                let t = *k as f32 / 8.0;
                                inside((q.0 + t * (p.0 - q.0), q.1 + t * (p.1 - q.1)))
                            })
                            .count();
                    }
                    prev = Some(p);
                }
            }
            n
        };
        let (x0, y0) = corners
            .iter()
            .copied()
            .min_by_key(|c| count(*c))
            .expect("four corners");
        cv.fill_rect(x0, y0, w, h, Rgb::WHITE.with_alpha(0.9));
        cv.stroke_rect(x0, y0, w, h, Rgb(160, 160, 160).color(), 1.0);
        let black = Rgb::BLACK.color();
        for (k, label) in labels.iter().enumerate() {
            let y = y0 + 13.0 + 18.0 * k as f32;
            if let Some(s) = self.series.get(k) {
                let c = s.colour.unwrap_or_else(|| categorical(k)).color();
                match s.style {
                    Style::Markers => cv.disc(x0 + 18.0, y, 4.0, c),
                    Style::Line => cv.line(x0 + 6.0, y, x0 + 30.0, y, c, 2.0),
                    Style::LineMarkers => {
                        cv.line(x0 + 6.0, y, x0 + 30.0, y, c, 2.0);
                        cv.disc(x0 + 18.0, y, 4.0, c);
                    }
                    Style::Dashed => cv.polyline(
                        &[(x0 + 6.0, y), (x0 + 30.0, y)],
                        c,
                        2.0,
                        false,
                        Some((7.0, 4.0)),
                    ),
                }
            } else {
                cv.polyline(
                    &[(x0 + 6.0, y), (x0 + 30.0, y)],
                    ref_colour.color(),
                    1.5,
                    false,
                    Some((6.0, 4.0)),
                );
            }
            cv.text(
                label,
                x0 + 36.0,
                y,
                size,
                black,
                HAlign::Left,
                VAlign::Middle,
            );
        }
    }

    /// Write `dir/NAME.png` and `dir/NAME.csv`.
    pub fn save(&self, dir: &Path, name: &str) -> Result<PathBuf, RenderError> {
        io_at(dir, std::fs::create_dir_all(dir))?;
        let png = dir.join(format!("{name}.png"));
        self.render()?.save_png(&png)?;
        let csv = dir.join(format!("{name}.csv"));
        io_at(&csv, write_atomic(&csv, self.csv().as_bytes()))?;
        Ok(png)
    }
}

/// Stroke the polyline `pts` (if it has a segment) and empty it.
fn flush(
    cv: &mut Canvas,
    pts: &mut Vec<(f32, f32)>,
    c: tiny_skia::Color,
    dash: Option<(f32, f32)>,
) {
    if pts.len() >= 2 {
        cv.polyline(pts, c, 2.0, false, dash);
    }
    pts.clear();
}

/// An axis: range, ticks and their labels.
struct Axis {
    lo: f64,
    hi: f64,
    scale: Scale,
    ticks: Vec<f64>,
    labels: Vec<String>,
    exponent: Option<i32>,
}

impl Axis {
    fn new((mut lo, mut hi): (f64, f64), scale: Scale, fixed: bool, integer: bool) -> Axis {
        match scale {
            Scale::Linear => {
                if !fixed {
                    if hi <= lo {
                        let d = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
                        (lo, hi) = (lo - d, hi + d);
                    }
                    if integer {
                        (lo, hi) = (lo.round() - 0.5, hi.round() + 0.5);
                    } else {
                        let pad = 0.03 * (hi - lo);
                        let from_zero = lo >= 0.0 && lo < 0.3 * hi;
                        lo = if from_zero { 0.0 } else { lo - pad };
                        hi += pad;
                        let (_, step) = nice_ticks(lo, hi, 6);
                        lo = (lo / step + 1e-9).floor() * step;
                        hi = (hi / step - 1e-9).ceil() * step;
                    }
                }
                let (mut ticks, mut step) = nice_ticks(lo, hi, 6);
                if integer {
                    step = step.max(1.0).round();
                    ticks = (lo.ceil() as i64..=hi.floor() as i64)
                        .filter(|k| k.rem_euclid(step as i64) == 0 || step <= 1.0)
                        .map(|k| k as f64)
                        .collect();
                }
                let (labels, exponent) = tick_labels(&ticks, step);
                Axis {
                    lo,
                    hi,
                    scale,
                    ticks,
                    labels,
                    exponent,
                }
            }
            Scale::Log => {
                if !fixed {
                    // Snap outwards to 1, 2, 5 × 10^k with a little room.
                    let down = |v: f64| {
                        let e = 10f64.powf(v.log10().floor());
                        [5.0, 2.0, 1.0]
                            .iter()
                            .map(|m| m * e)
                            .find(|x| *x <= v)
                            .unwrap_or(e)
                    };
                    let up = |v: f64| {
                        let e = 10f64.powf(v.log10().floor());
                        [1.0, 2.0, 5.0, 10.0]
                            .iter()
                            .map(|m| m * e)
                            .find(|x| *x >= v * 0.9999)
                            .unwrap_or(10.0 * e)
                    };
                    lo = down(lo / 1.08);
                    hi = up(hi * 1.08);
                    if hi <= lo {
                        hi = lo * 10.0;
                    }
                }
                let decades = (hi / lo).log10();
                let mults: &[f64] = if decades <= 2.5 {
                    &[1.0, 2.0, 5.0]
                } else {
                    &[1.0]
                };
                let mut ticks = vec![];
                let mut e = lo.log10().floor() as i32;
                while 10f64.powi(e) <= hi * 1.0001 {
                    for m in mults {
                        let t = m * 10f64.powi(e);
                        if t >= lo * 0.9999 && t <= hi * 1.0001 {
                            ticks.push(t);
                        }
                    }
                    e += 1;
                }
                let labels = ticks.iter().map(|t| short_number(*t)).collect();
                Axis {
                    lo,
                    hi,
                    scale,
                    ticks,
                    labels,
                    exponent: None,
                }
            }
        }
    }

    /// Position of `v` along the axis, 0 at `lo`, 1 at `hi`.
    fn frac(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => (v - self.lo) / (self.hi - self.lo),
            Scale::Log => (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln()),
        }
    }

    fn axis_label(&self, label: &str) -> String {
        match self.exponent {
            Some(e) => format!("{label}  ×10{}", superscript(e)),
            None => label.to_string(),
        }
    }
}

/// The part of segment a–b inside the box [x0, y0, x1, y1]
/// (Liang–Barsky), if any.
fn clip_segment(a: (f32, f32), b: (f32, f32), r: [f32; 4]) -> Option<((f32, f32), (f32, f32))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for (p, q) in [
        (-dx, a.0 - r[0]),
        (dx, r[2] - a.0),
        (-dy, a.1 - r[1]),
        (dy, r[3] - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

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

/// The plots of the run directory `dir` into `dir/plots/` (each with its
/// CSV); returns the PNG files written. Plots whose data the run does not
/// have are left out.
pub fn write_plots(dir: &Path) -> Result<Vec<PathBuf>, RenderError> {
    let out = dir.join("plots");
    let summary = read_summary(dir)?.unwrap_or_default();
    let mut written = vec![];
    let mut save = |c: Chart, name: &str| -> Result<(), RenderError> {
        // No finite point yet (e.g. nothing has entered the die in a short
        // run): the plot is left out like any other missing data.
        if c.data_range(true).is_none() || c.data_range(false).is_none() {
            return Ok(());
        }
        written.push(c.save(&out, name)?);
        Ok(())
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
        save(die_mass_chart(&series), "die_mass")?;
    }

    if let Some(t) = read_table(&dir.join("m_over_phi.csv"))?
        && let (Some(ti), Some(mi)) = (t.column("time_s"), t.column("m_over_phi"))
        && !t.rows.is_empty()
    {
        let slope = defined(summary.m_star).zip(defined(summary.fill_time_s));
        save(
            m_over_phi_chart(&[("m/φ".into(), t.pairs(ti, mi))], slope),
            "m_over_phi",
        )?;
    }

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
            save(c, name)?;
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
            save(c, name)?;
        }
    }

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
                save(c, name)?;
            }
        }
    }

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
        save(c, "fines_fraction")?;
    }
    Ok(written)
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

/// One run of a sweep: the series it belongs to in the plots against the
/// shoe speed (e.g. "air", "vacuum"), the series in the plot against the
/// powder's dimensionless group (default: the same), and its summary.json.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRun {
    pub series: String,
    pub group_series: Option<String>,
    pub summary: Summary,
}

/// Series of (x, y) from the runs, grouped by series name in first-seen order.
fn grouped(
    runs: &[SweepRun],
    x: impl Fn(&Summary) -> Option<f64>,
    y: impl Fn(&Summary) -> Option<f64>,
) -> Vec<(String, Vec<(f64, f64)>)> {
    let mut out: Vec<(String, Vec<(f64, f64)>)> = vec![];
    for r in runs {
        let (Some(xv), Some(yv)) = (x(&r.summary), defined(y(&r.summary))) else {
            continue;
        };
        match out.iter_mut().find(|(s, _)| *s == r.series) {
            Some((_, v)) => v.push((xv, yv)),
            None => out.push((r.series.clone(), vec![(xv, yv)])),
        }
    }
    for (_, v) in &mut out {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    out
}

/// Plots across the runs of a sweep into `out`: M* vs
/// (η*)^(−2/5)(d_p*)^(3/5) (`beverloo_group`), M̄ vs v_s and δ vs v_s
/// (log–log) with the fitted δ = (v_c/v_s)^α of each series in `fits`
/// (series name, fit from `analysis::critical_velocity`), drawn as
/// min(1, (v_c/v_s)^α).
pub fn write_sweep_plots(
    out: &Path,
    runs: &[SweepRun],
    fits: &[(String, CriticalVelocityFit)],
) -> Result<Vec<PathBuf>, RenderError> {
    let mut written = vec![];
    let speed = |s: &Summary| Some(defined(s.shoe_speed_m_s).unwrap_or(0.0));

    let by_group: Vec<SweepRun> = runs
        .iter()
        .map(|r| SweepRun {
            series: r.group_series.clone().unwrap_or_else(|| r.series.clone()),
            ..r.clone()
        })
        .collect();
    let g = grouped(
        &by_group,
        |s| first_defined(s.beverloo_group.as_ref()),
        |s| s.m_star,
    );
    if !g.is_empty() {
        let mut c = Chart::new(
            "Dimensionless discharge rate",
            "(η*)^(-2/5) (d_p*)^(3/5)",
            "beverloo_group",
            "M*",
            "m_star",
        );
        c.x_scale = Scale::Log;
        for (label, pts) in g {
            c.series.push(Series::new(&label, pts, Style::Markers));
        }
        written.push(c.save(out, "m_star_vs_group")?);
    }

    // Against the shoe speed only when the runs have more than one.
    let mut speeds: Vec<f64> = runs.iter().filter_map(|r| speed(&r.summary)).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    if speeds.len() < 2 {
        return Ok(written);
    }
    let g = grouped(runs, speed, |s| s.mean_mass_flow_kg_s);
    if !g.is_empty() {
        let mut c = Chart::new(
            "Mean mass flow rate vs shoe speed",
            "shoe speed v_s (m/s)",
            "shoe_speed_m_s",
            "mean mass flow rate (kg/s)",
            "mean_mass_flow_kg_s",
        );
        for (label, pts) in g {
            c.series.push(Series::new(&label, pts, Style::LineMarkers));
        }
        written.push(c.save(out, "mean_flow_vs_shoe_speed")?);
    }

    let g = grouped(runs, speed, |s| s.fill_ratio);
    let g: Vec<_> = g
        .into_iter()
        .map(|(l, v)| {
            (
                l,
                v.into_iter()
                    .filter(|p| p.0 > 0.0 && p.1 > 0.0)
                    .collect::<Vec<_>>(),
            )
        })
        .filter(|(_, v)| !v.is_empty())
        .collect();
    if !g.is_empty() {
        let mut c = Chart::new(
            "Fill ratio vs shoe speed",
            "shoe speed v_s (m/s)",
            "shoe_speed_m_s",
            "fill ratio δ",
            "fill_ratio",
        );
        c.x_scale = Scale::Log;
        c.y_scale = Scale::Log;
        let (lo, hi) = g
            .iter()
            .flat_map(|(_, v)| v.iter().map(|p| p.0))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(x), b.max(x))
            });
        let names: Vec<String> = g.iter().map(|(l, _)| l.clone()).collect();
        for (label, pts) in g {
            c.series.push(Series::new(&label, pts, Style::Markers));
        }
        for (label, f) in fits {
            let k = names
                .iter()
                .position(|n| n == label)
                .unwrap_or(names.len() + c.series.len());
            let (a, b) = (lo.min(f.v_c), hi.max(f.v_c));
            let pts = (0..=64)
                .map(|i| {
                    let v = a * (b / a).powf(i as f64 / 64.0);
                    (v, (f.v_c / v).powf(f.alpha).min(1.0))
                })
                .collect();
            c.series.push(Series {
                colour: Some(categorical(k)),
                ..Series::new(
                    &format!(
                        "{label}: v_c = {} m/s, α = {}",
                        short_number(f.v_c),
                        short_number(f.alpha)
                    ),
                    pts,
                    Style::Dashed,
                )
            });
        }
        written.push(c.save(out, "fill_ratio_vs_shoe_speed")?);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::render::ink;
    use crate::output::testkit::{distinct_colours, keep, rgb};

    /// A chart has its size, axes with tick labels (ink left of and below
    /// the frame), and its series in its colour inside the frame.
    #[test]
    fn chart_has_axes_labels_and_data() {
        let pts: Vec<(f64, f64)> = (0..50)
            .map(|k| (k as f64 * 1e-3, 2e-7 * k as f64))
            .collect();
        let c = die_mass_chart(&[
            ("vacuum".into(), pts.clone()),
            ("air".into(), pts.iter().map(|p| (p.0, 0.5 * p.1)).collect()),
        ]);
        let cv = c.render().unwrap();
        keep(&cv, "chart-die-mass");
        let p = &cv.pixmap;
        assert_eq!((p.width(), p.height()), (800, 500));
        assert!(distinct_colours(p) > 10);
        // y tick labels (left of x = 86), x tick labels (below y = 438).
        assert!(ink(p, Rgb::WHITE, 25, 44, 80, 438) > 200);
        assert!(ink(p, Rgb::WHITE, 86, 444, 776, 470) > 200);
        // Rotated y label at the far left, x label at the bottom.
        assert!(ink(p, Rgb::WHITE, 0, 100, 22, 400) > 100);
        assert!(ink(p, Rgb::WHITE, 200, 475, 600, 500) > 100);
        // The first series' colour at the end of its line (top right).
        let c0 = categorical(0);
        let found = (0..40)
            .any(|d| rgb(p, 776.0 - d as f32, 48.0 + d as f32 * 0.5) == (c0.0, c0.1, c0.2))
            || p.pixels()
                .iter()
                .filter(|q| (q.red(), q.green(), q.blue()) == (c0.0, c0.1, c0.2))
                .count()
                > 300;
        assert!(found);
        let csv = c.csv();
        assert!(csv.starts_with("series,time_s,mass_kg\n"));
        assert_eq!(csv.lines().count(), 101);
    }

    #[test]
    fn empty_chart_is_an_error_and_clipping_works() {
        let c = Chart::new("t", "x", "x", "y", "y").with(Series::new(
            "s",
            vec![(f64::NAN, 1.0)],
            Style::Line,
        ));
        assert!(matches!(c.render(), Err(RenderError::Empty(_))));
        let r = [0.0, 0.0, 10.0, 10.0];
        assert_eq!(
            clip_segment((-5.0, 5.0), (5.0, 5.0), r),
            Some(((0.0, 5.0), (5.0, 5.0)))
        );
        assert_eq!(clip_segment((-5.0, -5.0), (-1.0, 20.0), r), None);
    }

    /// A run directory with die_mass.csv, m_over_phi.csv, fines.csv and a
    /// summary with concentration profiles gets every plot and its CSV.
    #[test]
    fn run_directory_plots() {
        let d = tempfile::tempdir().unwrap();
        let dir = d.path();
        let mut dm = String::from(
            "time_s,mass_kg,count,mass_kg_light,mass_kg_heavy,mass_kg_d130um,count_light,count_heavy\n",
        );
        let mut mp = String::from("time_s,m_over_phi\n");
        for k in 0..20 {
            let t = k as f64 * 1e-3;
            let m = 1e-6 * (k as f64).min(15.0);
            let _ = writeln!(dm, "{t:e},{m:e},{k},{:e},{:e},{m:e},1,1", 0.4 * m, 0.6 * m);
            let _ = writeln!(mp, "{t:e},{:e}", m / 1e-4);
        }
        std::fs::write(dir.join("die_mass.csv"), dm).unwrap();
        std::fs::write(dir.join("m_over_phi.csv"), mp).unwrap();
        std::fs::write(
            dir.join("fines.csv"),
            "m_over_m_total,x_sample,x_die,time_s\n0.5,0.1,0.1,1e-3\n1.0,0.05,0.075,2e-3\n",
        )
        .unwrap();
        std::fs::write(
            dir.join("concentration_die.csv"),
            "time_s,volume_m3,v_over_v_total,c_die,c_column_1,c_column_2,c_layer_1,c_layer_2\n0,0,NaN,NaN,NaN,NaN,NaN,NaN\n1e-3,1e-9,0.5,0.5,0.4,0.6,NaN,0.5\n2e-3,2e-9,1,0.5,0.45,0.55,0.5,0.5\n",
        )
        .unwrap();
        let s = Summary {
            m_star: Some(1.2),
            fill_time_s: Some(0.015),
            initial_light_concentration: Some(0.5),
            light_species: Some("light".into()),
            concentration_columns: Some(vec![0.4, 0.5, 0.55, 0.6]),
            concentration_layers: Some(vec![0.5, 0.5, 0.45]),
            shoe_concentration_columns: Some(vec![0.5; 8]),
            fines_fraction_columns: Some(vec![0.9, 1.1, 1.0, f64::NAN]),
            fines_mass_fraction_bed: Some(0.1),
            limiting_fines_fraction: Some(0.5),
            ..Summary::default()
        };
        std::fs::write(dir.join("summary.json"), s.to_json()).unwrap();
        let written = write_plots(dir).unwrap();
        let names: Vec<String> = written
            .iter()
            .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
            .collect();
        for n in [
            "die_mass",
            "m_over_phi",
            "concentration_columns",
            "concentration_layers",
            "fines_columns",
            "concentration_die_columns",
            "concentration_die_layers",
            "fines_fraction",
        ] {
            assert!(names.iter().any(|x| x == n), "{n} missing from {names:?}");
            assert!(dir.join("plots").join(format!("{n}.csv")).exists());
        }
        let dm = std::fs::read_to_string(dir.join("plots/die_mass.csv")).unwrap();
        assert!(dm.contains("\nlight,") && dm.contains("\nheavy,") && !dm.contains("d130um"));
        if let Some(k) = std::env::var_os("DIEFILL_TEST_PICTURES") {
            for p in &written {
                std::fs::copy(p, PathBuf::from(&k).join(p.file_name().unwrap())).unwrap();
            }
        }
    }

    /// Sweep plots: M* vs the group, M̄ and δ vs v_s with the fitted curve
    /// passing through δ = 1 at v_c.
    #[test]
    fn sweep_plots_with_fit() {
        let d = tempfile::tempdir().unwrap();
        let mut runs = vec![];
        for (series, vc) in [("vacuum", 0.08f64), ("air", 0.04)] {
            for v in [0.02, 0.05, 0.1, 0.2, 0.3] {
                let delta = f64::min(1.0, (vc / v).powf(1.2));
                runs.push(SweepRun {
                    series: series.into(),
                    group_series: None,
                    summary: Summary {
                        shoe_speed_m_s: Some(v),
                        fill_ratio: Some(delta),
                        mean_mass_flow_kg_s: Some(1e-4 * delta),
                        m_star: Some(1.0 + v),
                        beverloo_group: Some([("mcc".to_string(), 0.5 + v)].into()),
                        ..Summary::default()
                    },
                });
            }
        }
        let fit = CriticalVelocityFit {
            v_c: 0.08,
            alpha: 1.2,
            v_c_stderr: None,
            alpha_stderr: None,
            r_squared: 1.0,
            points: 3,
            runs: 5,
        };
        let w = write_sweep_plots(d.path(), &runs, &[("vacuum".into(), fit)]).unwrap();
        assert_eq!(w.len(), 3);
        let csv = std::fs::read_to_string(d.path().join("fill_ratio_vs_shoe_speed.csv")).unwrap();
        let fitted: Vec<(f64, f64)> = csv
            .lines()
            .filter(|l| l.starts_with("\"vacuum: v_c"))
            .map(|l| {
                let f: Vec<&str> = l.rsplitn(3, ',').collect();
                (f[1].parse().unwrap(), f[0].parse().unwrap())
            })
            .collect();
        assert_eq!(fitted.len(), 65);
        for (v, dl) in fitted {
            let want = f64::min(1.0, (0.08f64 / v).powf(1.2));
            assert!((dl - want).abs() < 1e-12);
        }
        if let Some(k) = std::env::var_os("DIEFILL_TEST_PICTURES") {
            for p in &w {
                std::fs::copy(p, PathBuf::from(&k).join(p.file_name().unwrap())).unwrap();
            }
        }
    }
}
