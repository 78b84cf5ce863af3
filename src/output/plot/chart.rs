//! A [`Chart`]: labelled series on linear or logarithmic axes, drawn on a
//! canvas (ticks, labels, title, reference lines, legend) and written as
//! PNG with its data as CSV.

use crate::output::atomic::write_atomic;
use crate::output::font::{HAlign, VAlign};
use crate::output::render::{
    Canvas, RenderError, Rgb, categorical, io_at, nice_ticks, short_number, superscript,
    tick_labels,
};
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

    pub(super) fn data_range(&self, x_axis: bool) -> Option<(f64, f64)> {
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
        let frame = [left, top, pw, ph];
        self.draw_frame(&mut cv, &map, &xa, &ya, frame);
        let clip = [left, top, left + pw, top + ph];
        let ref_colour = Rgb(90, 90, 90);
        self.draw_data(&mut cv, &map, &xa, clip, ref_colour);
        self.legend(&mut cv, &map, clip, ref_colour);
        Ok(cv)
    }

    /// Grid, ticks and tick labels, the frame, the axis labels and the
    /// title; `frame` is the plot area (left, top, width, height).
    fn draw_frame(
        &self,
        cv: &mut Canvas,
        map: &dyn Fn(f64, f64) -> (f32, f32),
        xa: &Axis,
        ya: &Axis,
        frame: [f32; 4],
    ) {
        let [left, top, pw, ph] = frame;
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
    }

    /// The reference lines, then the series (lines clipped to the plot
    /// area `clip`, and markers).
    fn draw_data(
        &self,
        cv: &mut Canvas,
        map: &dyn Fn(f64, f64) -> (f32, f32),
        xa: &Axis,
        clip: [f32; 4],
        ref_colour: Rgb,
    ) {
        let [left, _, right, _] = clip;
        for r in &self.ref_lines {
            if !(r.value.is_finite() && (self.y_scale == Scale::Linear || r.value > 0.0)) {
                continue;
            }
            let (_, y) = map(xa.lo, r.value);
            cv.polyline(
                &[(left, y), (right, y)],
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
                        flush(cv, &mut pts, c, dash);
                        prev = None;
                        continue;
                    }
                    let p = map(x, y);
                    if let Some(q) = prev {
                        match clip_segment(q, p, clip) {
                            Some((a, b)) => {
                                if pts.last() != Some(&a) {
                                    flush(cv, &mut pts, c, dash);
                                    pts.push(a);
                                }
                                pts.push(b);
                                if b != p {
                                    flush(cv, &mut pts, c, dash);
                                }
                            }
                            None => flush(cv, &mut pts, c, dash),
                        }
                    }
                    prev = Some(p);
                }
                flush(cv, &mut pts, c, dash);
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
pub(super) fn clip_segment(
    a: (f32, f32),
    b: (f32, f32),
    r: [f32; 4],
) -> Option<((f32, f32), (f32, f32))> {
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
