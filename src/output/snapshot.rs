//! Snapshot pictures of the world (PNG): particles to scale as discs,
//! walls where they are at the frame's time, optional velocity arrows and
//! contact-force network, a time label, a scale bar in mm and a panel
//! with the colour legend or the labelled colour bar.
//!
//! Two steps, so that the drawing can be tested without a simulation:
//! [`Scene::extract`] copies what is to be drawn out of a `World` (into
//! buffers reused from frame to frame), and [`render`] draws a [`Scene`].
//!
//! Views: 2-D worlds are drawn as they are. 3-D worlds are drawn either as
//! a front view — the x–y projection seen from +z, particles painted
//! back to front (increasing z) so nearer ones cover farther ones, the
//! front and back walls (normal along z) left out so they do not hide the
//! bed — or as a slice z = z0: the particles the plane cuts, each drawn
//! as its cross-section circle, and the walls that reach the plane.
//!
//! Force network: a line between the centres of each pair in contact,
//! its width proportional to the pair's elastic normal force (read from
//! the contact history, `ContactHistory::normal_force`, updated by the
//! force computation of the current step) divided by the frame's largest
//! — with more than 100 contacts, the frame's 99th percentile, so that a
//! few impacts do not make the whole network vanish (the few above it are
//! drawn at the full width); compressive in black, tensile (adhesive
//! necks) in red. Drawn over lightened particles.

use crate::dem::dim::Dim;
use crate::dem::world::World;
use crate::geometry::periodic::separation;
use crate::geometry::wall::Shape;
use crate::output::field::{GasFrame, draw_scalar_field, draw_vector_field};
use crate::output::font::{HAlign, VAlign};
use crate::output::render::{
    Bounds, Camera, Canvas, ColourMap, ColourScale, RenderError, Rgb, categorical, draw_colour_bar,
    draw_legend, draw_scale_bar, short_number,
};
use glam::DVec3;

/// What is looked at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum View {
    /// 2-D: the plane; 3-D: x–y projection seen from +z.
    Front,
    /// 3-D: the plane z = `z` (m); in 2-D the same as `Front`.
    Slice { z: f64 },
}

/// How particles are coloured.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourBy {
    /// Horizontal colour bands of the settled bed (flow patterns).
    Band,
    /// Powder species.
    Species,
    /// Size class (distinct diameters, or 8 diameter bins).
    SizeClass,
    /// Speed |v| (synchronised velocity), Viridis.
    Speed,
    /// A per-particle scalar supplied with the frame (`ParticleScalar`).
    Scalar,
}

/// A per-particle scalar for [`ColourBy::Scalar`]: one value per stored
/// particle (storage order), with its label and unit.
#[derive(Debug, Clone, Copy)]
pub struct ParticleScalar<'a> {
    pub label: &'a str,
    pub values: &'a [f64],
}

/// Picture settings.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotOptions {
    /// Image width in pixels (the height follows from the view).
    pub width: u32,
    pub view: View,
    pub colour_by: ColourBy,
    /// Fixed range of a continuous colouring (None: each frame's range;
    /// a fixed range keeps an animation's colours comparable).
    pub colour_range: Option<(f64, f64)>,
    pub velocity_vectors: bool,
    /// Speed drawn as a full-length arrow (None: the frame's largest).
    pub vector_reference: Option<f64>,
    pub force_network: bool,
    /// Region shown (None: walls and particles of the first frame).
    pub bounds: Option<Bounds>,
    /// Name of a gas cell field painted behind the particles.
    pub gas_map: Option<String>,
    pub gas_map_colours: ColourMap,
    /// Fixed range of the gas map.
    pub gas_map_range: Option<(f64, f64)>,
    /// Name of a gas vector field drawn as arrows.
    pub gas_vectors: Option<String>,
}

impl Default for SnapshotOptions {
    fn default() -> Self {
        SnapshotOptions {
            width: 800,
            view: View::Front,
            colour_by: ColourBy::Band,
            colour_range: None,
            velocity_vectors: false,
            vector_reference: None,
            force_network: false,
            bounds: None,
            gas_map: None,
            gas_map_colours: ColourMap::CoolWarm,
            gas_map_range: None,
            gas_vectors: None,
        }
    }
}

/// A particle as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    pub x: f64,
    pub y: f64,
    /// z (drawing order of a front view).
    pub depth: f64,
    /// Drawn radius (the cross-section's in a slice).
    pub r: f64,
    /// Category index or scalar value.
    pub value: f64,
    pub vx: f64,
    pub vy: f64,
}

/// A contact of the force network.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bond {
    pub a: [f64; 2],
    pub b: [f64; 2],
    /// Elastic normal force (N), positive in compression.
    pub force: f64,
}

/// A wall as drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WallGeom {
    /// A line through `point` along `dir` across the view.
    Plane {
        point: [f64; 2],
        dir: [f64; 2],
    },
    Line([f64; 2], [f64; 2]),
    /// A projected rectangle (a line when seen edge-on).
    Quad([[f64; 2]; 4]),
}

/// Size classes: the distinct diameters of a bed (≤ 16), or 8 equal
/// diameter bins of a continuous distribution.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SizeClasses {
    /// Distinct radii (ascending), or bin edges when `binned`.
    values: Vec<f64>,
    binned: bool,
}

impl SizeClasses {
    pub fn new(radii: &[f64]) -> SizeClasses {
        let mut r: Vec<f64> = radii.iter().copied().filter(|r| r.is_finite()).collect();
        r.sort_by(f64::total_cmp);
        r.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
        if r.len() <= 16 {
            return SizeClasses {
                values: r,
                binned: false,
            };
        }
        let (lo, hi) = (r[0], r[r.len() - 1]);
        let values = (0..=8).map(|k| lo + (hi - lo) * k as f64 / 8.0).collect();
        SizeClasses {
            values,
            binned: true,
        }
    }

    pub fn len(&self) -> usize {
        if self.binned {
            self.values.len() - 1
        } else {
            self.values.len()
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Class of a particle of radius `r`.
    pub fn class_of(&self, r: f64) -> usize {
        if self.values.is_empty() {
            return 0;
        }
        if self.binned {
            let k = self.values.partition_point(|e| *e <= r);
            k.saturating_sub(1).min(self.len() - 1)
        } else {
            let k = self.values.partition_point(|v| *v < r);
            if k == 0 {
                0
            } else if k >= self.values.len() {
                self.values.len() - 1
            } else if (self.values[k] - r).abs() < (r - self.values[k - 1]).abs() {
                k
            } else {
                k - 1
            }
        }
    }

    /// Legend label of class `k` (diameters in µm).
    pub fn label(&self, k: usize) -> String {
        let um = |r: f64| short_number(2e6 * r);
        if self.binned {
            format!("d {}–{} µm", um(self.values[k]), um(self.values[k + 1]))
        } else {
            format!("d = {} µm", um(self.values[k]))
        }
    }
}

/// Everything a picture shows, in world coordinates (metres).
#[derive(Debug, Clone, Default)]
pub struct Scene {
    pub time: f64,
    pub discs: Vec<Disc>,
    pub bonds: Vec<Bond>,
    pub walls: Vec<WallGeom>,
    /// Legend labels of a categorical colouring (index = category).
    pub categories: Vec<String>,
    /// Title of the legend or colour bar.
    pub colour_title: String,
    /// The colouring is categorical (else `value` is a scalar).
    pub categorical: bool,
    /// Text after the time label (the view).
    pub caption: String,
    /// A continuous colouring's automatic range starts at 0 (speeds).
    pub zero_based: bool,
    /// Force drawn at the full line width (0: the largest bond force).
    pub force_ref: f64,
    scratch: Vec<f64>,
}

/// Human time label: "12.345 ms".
pub fn time_label(t: f64) -> String {
    format!("{:.3} ms", t * 1e3)
}

/// Front and back walls of a 3-D model (normal along z).
fn faces_z(n: DVec3) -> bool {
    let l = n.length();
    l > 0.0 && (n.z / l).abs() > 0.9
}

impl Scene {
    /// Copy what `opts` asks to draw out of `w`, reusing this scene's
    /// buffers. `species` names the species (legend); `classes` are the
    /// size classes of the bed; `scalar` is required for
    /// [`ColourBy::Scalar`].
    pub fn extract<D: Dim>(
        &mut self,
        w: &World<D>,
        species: &[String],
        classes: &SizeClasses,
        opts: &SnapshotOptions,
        scalar: Option<&ParticleScalar>,
    ) -> Result<(), RenderError> {
        let p = &w.particles;
        let n = p.len();
        let three_d = D::NAME == "3d";
        let slice = match opts.view {
            View::Slice { z } if three_d => Some(z),
            _ => None,
        };
        let z_gap = |z: f64, z0: f64| -> f64 {
            let mut d = DVec3::new(0.0, 0.0, z - z0);
            if let Some(per) = w.periodic.as_ref().filter(|q| q.axis == 2) {
                per.minimum_image(&mut d);
            }
            d.z
        };
        if opts.colour_by == ColourBy::Scalar {
            match scalar {
                Some(s) if s.values.len() == n => {}
                Some(s) => {
                    return Err(RenderError::Empty(format!(
                        "particle scalar {:?} has {} values for {n} particles",
                        s.label,
                        s.values.len()
                    )));
                }
                None => {
                    return Err(RenderError::Empty(
                        "colouring by a particle scalar needs the scalar's values".into(),
                    ));
                }
            }
        }
        self.time = w.time;
        self.discs.clear();
        self.bonds.clear();
        self.walls.clear();
        self.categories.clear();
        self.categorical = !matches!(opts.colour_by, ColourBy::Speed | ColourBy::Scalar);
        self.zero_based = opts.colour_by == ColourBy::Speed;
        self.caption = match slice {
            Some(z) => format!("slice z = {} mm", short_number(z * 1e3)),
            None if three_d => "front view".into(),
            None => String::new(),
        };
        let mut max_band = 0u32;
        for i in 0..n {
            let x = D::to3(p.pos[i]);
            let mut r = p.radius[i];
            if let Some(z0) = slice {
                let dz = z_gap(x.z, z0);
                if dz.abs() >= r {
                    continue;
                }
                r = (r * r - dz * dz).sqrt();
            }
            let v = D::to3(w.synchronised_velocity(i));
            let value = match opts.colour_by {
                ColourBy::Band => {
                    max_band = max_band.max(p.band[i]);
                    p.band[i] as f64
                }
                ColourBy::Species => p.species[i] as f64,
                ColourBy::SizeClass => classes.class_of(p.radius[i]) as f64,
                ColourBy::Speed => v.length(),
                ColourBy::Scalar => scalar.map_or(f64::NAN, |s| s.values[i]),
            };
            self.discs.push(Disc {
                x: x.x,
                y: x.y,
                depth: x.z,
                r,
                value,
                vx: v.x,
                vy: v.y,
            });
        }
        if three_d && slice.is_none() {
            self.discs
                .sort_unstable_by(|a, b| a.depth.total_cmp(&b.depth));
        }
        match opts.colour_by {
            ColourBy::Band => {
                self.colour_title = "band".into();
                for b in 0..=max_band {
                    self.categories.push(if b == 0 && max_band > 0 {
                        "band 1 (bottom)".to_string()
                    } else {
                        format!("band {}", b + 1)
                    });
                }
            }
            ColourBy::Species => {
                self.colour_title = "species".into();
                self.categories.extend(species.iter().cloned());
                let used = p
                    .species
                    .iter()
                    .copied()
                    .max()
                    .map_or(0, |m| m as usize + 1);
                for k in self.categories.len()..used {
                    self.categories.push(format!("species {k}"));
                }
            }
            ColourBy::SizeClass => {
                self.colour_title = "size class".into();
                self.categories
                    .extend((0..classes.len()).map(|k| classes.label(k)));
            }
            ColourBy::Speed => self.colour_title = "speed (m/s)".into(),
            ColourBy::Scalar => {
                self.colour_title = scalar.map_or(String::new(), |s| s.label.to_string())
            }
        }

        if opts.force_network {
            let nl = &w.neighbours;
            for (k, h) in nl.pair_hist.iter() {
                let q = &nl.pairs[k];
                if !h.active || h.normal_force == 0.0 {
                    continue;
                }
                let (i, j) = (q.first as usize, q.second as usize);
                if i >= n || j >= n {
                    continue;
                }
                let a = D::to3(p.pos[i]);
                let b = a + D::to3(separation(&w.periodic, p.pos[i], p.pos[j]));
                if let Some(z0) = slice
                    && (z_gap(a.z, z0).abs() >= p.radius[i] || z_gap(b.z, z0).abs() >= p.radius[j])
                {
                    continue;
                }
                self.bonds.push(Bond {
                    a: [a.x, a.y],
                    b: [b.x, b.y],
                    force: h.normal_force,
                });
            }
        }
        self.force_ref = reference_force(&self.bonds, &mut self.scratch);

        let t = w.time;
        for wall in w.walls.iter().filter(|wl| wl.present(t)) {
            let s = D::to3(wall.displacement(t));
            let xy = |v: DVec3| [v.x + s.x, v.y + s.y];
            match wall.shape {
                Shape::Plane { point, normal } => {
                    let (pt, nn) = (D::to3(point), D::to3(normal));
                    if three_d && faces_z(nn) {
                        continue;
                    }
                    let l = (nn.x * nn.x + nn.y * nn.y).sqrt();
                    if l == 0.0 {
                        continue;
                    }
                    self.walls.push(WallGeom::Plane {
                        point: xy(pt),
                        dir: [-nn.y / l, nn.x / l],
                    });
                }
                Shape::Segment { start, end } => {
                    self.walls
                        .push(WallGeom::Line(xy(D::to3(start)), xy(D::to3(end))));
                }
                Shape::Rectangle {
                    corner,
                    edge_a,
                    edge_b,
                } => {
                    let (c, ea, eb) = (D::to3(corner), D::to3(edge_a), D::to3(edge_b));
                    if faces_z(ea.cross(eb)) {
                        continue;
                    }
                    if let Some(z0) = slice {
                        let zs = [c.z, c.z + ea.z, c.z + eb.z, c.z + ea.z + eb.z];
                        let lo = zs.iter().cloned().fold(f64::INFINITY, f64::min);
                        let hi = zs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                        if z0 < lo - 1e-12 || z0 > hi + 1e-12 {
                            continue;
                        }
                    }
                    self.walls.push(WallGeom::Quad([
                        xy(c),
                        xy(c + ea),
                        xy(c + ea + eb),
                        xy(c + eb),
                    ]));
                }
            }
        }
        Ok(())
    }

    /// Extent of the finite walls and the particles.
    pub fn extent(&self) -> Bounds {
        let mut b = Bounds::EMPTY;
        for w in &self.walls {
            match w {
                WallGeom::Plane { .. } => {}
                WallGeom::Line(a, c) => {
                    b.include(a[0], a[1]);
                    b.include(c[0], c[1]);
                }
                WallGeom::Quad(q) => q.iter().for_each(|p| b.include(p[0], p[1])),
            }
        }
        for d in &self.discs {
            b.include(d.x - d.r, d.y - d.r);
            b.include(d.x + d.r, d.y + d.r);
        }
        b
    }
}

/// The force drawn at the full width: the largest |F| of up to 100
/// bonds, else the 99th percentile of |F|.
pub fn reference_force(bonds: &[Bond], scratch: &mut Vec<f64>) -> f64 {
    if bonds.len() <= 100 {
        return bonds.iter().fold(0.0, |m, b| m.max(b.force.abs()));
    }
    scratch.clear();
    scratch.extend(bonds.iter().map(|b| b.force.abs()));
    let k = (0.99 * (scratch.len() - 1) as f64).round() as usize;
    *scratch.select_nth_unstable_by(k, f64::total_cmp).1
}

/// The region a run's pictures show: the finite walls at t = 0 (all
/// rectangles included, so a 3-D domain is shown whole) and the
/// particles, padded by 3 %.
pub fn default_bounds<D: Dim>(w: &World<D>) -> Bounds {
    let mut b = Bounds::EMPTY;
    for wall in &w.walls {
        match wall.shape {
            Shape::Plane { .. } => {}
            Shape::Segment { start, end } => {
                for v in [D::to3(start), D::to3(end)] {
                    b.include(v.x, v.y);
                }
            }
            Shape::Rectangle {
                corner,
                edge_a,
                edge_b,
            } => {
                let (c, a, e) = (D::to3(corner), D::to3(edge_a), D::to3(edge_b));
                for v in [c, c + a, c + e, c + a + e] {
                    b.include(v.x, v.y);
                }
            }
        }
    }
    let p = &w.particles;
    for i in 0..p.len() {
        let x = D::to3(p.pos[i]);
        let r = p.radius[i];
        b.include(x.x - r, x.y - r);
        b.include(x.x + r, x.y + r);
    }
    b.padded(0.03)
}

/// Where things go on a snapshot frame: the image size, the camera of the
/// view, the header strip and the legend panel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameLayout {
    pub width: u32,
    pub height: u32,
    pub camera: Camera,
    pub header: f32,
    pub margin: f32,
    /// x, y, w, h of the legend panel.
    pub panel: [f32; 4],
}

/// Height of the header strip (time label, scale bar).
pub const HEADER_PX: f32 = 40.0;
/// Width of the legend panel.
pub const PANEL_PX: f32 = 150.0;

impl FrameLayout {
    pub fn new(bounds: Bounds, width: u32) -> Result<FrameLayout, RenderError> {
        if !bounds.is_valid() {
            return Err(RenderError::Empty(
                "the view has no extent (no walls and no particles)".into(),
            ));
        }
        let margin = 10.0f32;
        let view_w = width as f32 - PANEL_PX - 2.0 * margin;
        if view_w < 40.0 {
            return Err(RenderError::Size { width, height: 0 });
        }
        let max_h = (2.0 * width as f32).max(400.0);
        let view_h = ((view_w as f64 * bounds.height() / bounds.width()) as f32).min(max_h);
        let camera = Camera::fit(bounds, margin, HEADER_PX, view_w, view_h);
        let height = (HEADER_PX + view_h + margin).max(280.0).ceil() as u32;
        Ok(FrameLayout {
            width,
            height,
            camera,
            header: HEADER_PX,
            margin,
            panel: [
                margin + view_w + 14.0,
                HEADER_PX,
                PANEL_PX - 22.0,
                height as f32 - HEADER_PX - margin,
            ],
        })
    }
}

/// Largest line width of the force network (px): ~0.8 of the median
/// drawn particle diameter, between 1 and 10 px.
pub fn bond_max_width(scene: &Scene, cam: &Camera) -> f32 {
    if scene.discs.is_empty() {
        return 2.0;
    }
    // The middle of the radii without sorting a copy: the mean is close
    // enough for a line width.
    let mean = scene.discs.iter().map(|d| d.r).sum::<f64>() / scene.discs.len() as f64;
    (0.8 * cam.len(2.0 * mean)).clamp(1.0, 10.0)
}

/// Width of a bond: `max_w` × |F| / F_max.
#[inline]
pub fn bond_width(force: f64, f_max: f64, max_w: f32) -> f32 {
    if f_max > 0.0 {
        (max_w as f64 * force.abs() / f_max) as f32
    } else {
        0.0
    }
}

/// Draw `scene` into `cv` (which must have the layout's size); `gas`
/// supplies the fields named by `opts.gas_map` / `opts.gas_vectors`.
pub fn render_into(
    cv: &mut Canvas,
    scene: &Scene,
    layout: &FrameLayout,
    opts: &SnapshotOptions,
    gas: Option<&GasFrame>,
) -> Result<(), RenderError> {
    if (cv.width(), cv.height()) != (layout.width, layout.height) {
        return Err(RenderError::Size {
            width: cv.width(),
            height: cv.height(),
        });
    }
    if scene.discs.is_empty() && scene.walls.is_empty() && gas.is_none() {
        return Err(RenderError::Empty(format!(
            "no particles and no walls in the view at t = {}",
            time_label(scene.time)
        )));
    }
    cv.clear(Rgb::WHITE);
    let cam = layout.camera;
    let black = Rgb::BLACK.color();

    // Gas map behind everything.
    let mut gas_scale: Option<ColourScale> = None;
    if let (Some(g), Some(name)) = (gas, opts.gas_map.as_deref()) {
        g.check()?;
        let f = g.field(name).ok_or_else(|| {
            RenderError::Empty(format!("the gas frame has no field {name:?} to map"))
        })?;
        let k = layer(g, opts.view);
        let scale = match opts.gas_map_range {
            Some((lo, hi)) => ColourScale {
                map: opts.gas_map_colours,
                min: lo,
                max: hi,
                label: f.label(),
            },
            None => {
                let start = g.grid.index(0, 0, k);
                let m = g.grid.cells[0] * g.grid.cells[1];
                ColourScale::fit(
                    opts.gas_map_colours,
                    (start..start + m).map(|c| f.scalar(c)),
                    &f.label(),
                )
            }
        };
        draw_scalar_field(cv, &cam, &g.grid, f, k, &scale)?;
        gas_scale = Some(scale);
    }

    // Particles.
    let scale = if scene.categorical {
        None
    } else {
        Some(match opts.colour_range {
            Some((lo, hi)) => ColourScale {
                map: ColourMap::Viridis,
                min: lo,
                max: hi,
                label: scene.colour_title.clone(),
            },
            None => {
                let zero = scene.zero_based.then_some(0.0);
                ColourScale::fit(
                    ColourMap::Viridis,
                    scene.discs.iter().map(|d| d.value).chain(zero),
                    &scene.colour_title,
                )
            }
        })
    };
    let colour_of = |d: &Disc| -> Rgb {
        match &scale {
            Some(s) => s.colour(d.value),
            None if d.value.is_finite() && d.value >= 0.0 => categorical(d.value as usize),
            None => Rgb::GREY,
        }
    };
    let fade = if opts.force_network { 0.6 } else { 0.0 };
    for d in &scene.discs {
        let (x, y) = cam.px(d.x, d.y);
        let r = cam.len(d.r).max(0.5);
        let c = colour_of(d).lerp(Rgb::WHITE, fade);
        cv.disc(x, y, r, c.color());
        if r >= 4.0 {
            cv.circle(x, y, r - 0.4, c.lerp(Rgb::BLACK, 0.35).color(), 0.8);
        }
    }

    // Force network.
    if opts.force_network {
        let f_max = if scene.force_ref > 0.0 {
            scene.force_ref
        } else {
            scene.bonds.iter().fold(0.0f64, |m, b| m.max(b.force.abs()))
        };
        let max_w = bond_max_width(scene, &cam);
        let tension = Rgb(200, 30, 30).color();
        for b in &scene.bonds {
            let wpx = bond_width(b.force, f_max, max_w).min(max_w);
            if wpx < 0.05 {
                continue;
            }
            let (x0, y0) = cam.px(b.a[0], b.a[1]);
            let (x1, y1) = cam.px(b.b[0], b.b[1]);
            cv.line(
                x0,
                y0,
                x1,
                y1,
                if b.force > 0.0 { black } else { tension },
                wpx,
            );
        }
    }

    // Gas velocity arrows.
    if let (Some(g), Some(name)) = (gas, opts.gas_vectors.as_deref()) {
        let f = g.field(name).ok_or_else(|| {
            RenderError::Empty(format!("the gas frame has no field {name:?} for arrows"))
        })?;
        let k = layer(g, opts.view);
        let vmax = (0..g.grid.len())
            .map(|c| f.scalar(c))
            .filter(|v| v.is_finite())
            .fold(0.0, f64::max);
        let cell_px = cam.len(g.grid.cell_size) as f64;
        let stride = (12.0 / cell_px).ceil().max(1.0) as usize;
        if vmax > 0.0 {
            let ppu = 1.5 * cell_px * stride as f64 / vmax;
            draw_vector_field(cv, &cam, &g.grid, f, k, stride, ppu, Rgb(20, 20, 20))?;
        }
    }

    // Particle velocity arrows.
    let mut v_ref = 0.0;
    const ARROW_PX: f64 = 25.0;
    if opts.velocity_vectors {
        v_ref = opts.vector_reference.unwrap_or_else(|| {
            scene
                .discs
                .iter()
                .map(|d| d.vx.hypot(d.vy))
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max)
        });
        if v_ref > 0.0 {
            let stride = scene.discs.len().div_ceil(3000).max(1);
            let c = Rgb(20, 20, 20).color();
            for d in scene.discs.iter().step_by(stride) {
                let k = (ARROW_PX / v_ref) as f32;
                let (x, y) = cam.px(d.x, d.y);
                let (dx, dy) = ((d.vx as f32) * k, -(d.vy as f32) * k);
                if dx * dx + dy * dy >= 1.0 {
                    cv.arrow(x, y, x + dx, y + dy, c, 1.0, 4.0);
                }
            }
        }
    }

    // Walls on top.
    let diag = (cam.bounds.width().hypot(cam.bounds.height())) * 2.0;
    let wall_c = Rgb::WALL.color();
    for w in &scene.walls {
        match *w {
            WallGeom::Plane { point, dir } => {
                let (x0, y0) = cam.px(point[0] - dir[0] * diag, point[1] - dir[1] * diag);
                let (x1, y1) = cam.px(point[0] + dir[0] * diag, point[1] + dir[1] * diag);
                cv.line(x0, y0, x1, y1, wall_c, 2.0);
            }
            WallGeom::Line(a, b) => {
                let (x0, y0) = cam.px(a[0], a[1]);
                let (x1, y1) = cam.px(b[0], b[1]);
                cv.line(x0, y0, x1, y1, wall_c, 2.0);
            }
            WallGeom::Quad(q) => {
                let pts = q.map(|p| cam.px(p[0], p[1]));
                cv.polyline(&pts, wall_c, 2.0, true, None);
            }
        }
    }

    // Header: white strip over anything that spilled, time, scale bar.
    cv.fill_rect(
        0.0,
        0.0,
        layout.width as f32,
        layout.header,
        Rgb::WHITE.color(),
    );
    let m = layout.margin;
    let mut label = format!("t = {}", time_label(scene.time));
    if !scene.caption.is_empty() {
        label.push_str("   ");
        label.push_str(&scene.caption);
    }
    cv.text(
        &label,
        m,
        0.5 * layout.header,
        15.0,
        black,
        HAlign::Left,
        VAlign::Middle,
    );
    let view_right = layout.panel[0] - 14.0;
    let view_w = view_right - m;
    draw_scale_bar(cv, &cam, view_right, layout.header - 9.0, 0.2 * view_w);
    if opts.velocity_vectors && v_ref > 0.0 {
        let x0 = m + 0.45 * view_w;
        let y = layout.header - 12.0;
        cv.arrow(x0, y, x0 + ARROW_PX as f32, y, black, 1.2, 5.0);
        let t = format!("{} m/s", short_number(v_ref));
        cv.text(
            &t,
            x0 + ARROW_PX as f32 + 6.0,
            y,
            13.0,
            black,
            HAlign::Left,
            VAlign::Middle,
        );
    }
    // Panel: white, then the particle legend or colour bar, then the gas bar.
    let [px, py, pw, ph] = layout.panel;
    cv.fill_rect(
        px - 4.0,
        0.0,
        layout.width as f32 - px + 4.0,
        layout.height as f32,
        Rgb::WHITE.color(),
    );
    let part_h = if gas_scale.is_some() {
        0.5 * ph
    } else {
        ph.min(320.0)
    };
    match &scale {
        None => {
            let entries: Vec<(Rgb, String)> = scene
                .categories
                .iter()
                .enumerate()
                .map(|(k, l)| (categorical(k).lerp(Rgb::WHITE, fade), l.clone()))
                .collect();
            draw_legend(cv, &scene.colour_title, &entries, px, py, pw, part_h);
        }
        Some(s) => draw_colour_bar(cv, s, px, py, pw, part_h)?,
    }
    if let Some(s) = &gas_scale {
        draw_colour_bar(cv, s, px, py + part_h + 10.0, pw, ph - part_h - 10.0)?;
    }
    if opts.force_network {
        let y = py + ph - 8.0;
        cv.line(px, y, px + 18.0, y, black, 3.0);
        cv.text(
            "contact force",
            px + 24.0,
            y,
            12.0,
            black,
            HAlign::Left,
            VAlign::Middle,
        );
    }
    Ok(())
}

/// The gas layer a view shows: the slice's, or the middle one.
fn layer(g: &GasFrame, view: View) -> usize {
    match view {
        View::Slice { z } => g.grid.layer_at(z),
        View::Front => g.grid.cells[2] / 2,
    }
}

/// Draw `scene` on a new canvas of the layout's size.
pub fn render(
    scene: &Scene,
    layout: &FrameLayout,
    opts: &SnapshotOptions,
    gas: Option<&GasFrame>,
) -> Result<Canvas, RenderError> {
    let mut cv = Canvas::new(layout.width, layout.height, Rgb::WHITE)?;
    render_into(&mut cv, scene, layout, opts, gas)?;
    Ok(cv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::world::Stepper;
    use crate::output::render::{CATEGORICAL, ink};
    use crate::output::testkit::*;

    const MM: f64 = 1e-3;

    fn bounds(x1: f64, y1: f64) -> Bounds {
        Bounds {
            min: [0.0, 0.0],
            max: [x1, y1],
        }
    }

    fn opts(colour_by: ColourBy) -> SnapshotOptions {
        SnapshotOptions {
            colour_by,
            ..Default::default()
        }
    }

    fn draw<D: Dim>(
        w: &World<D>,
        species: &[String],
        o: &SnapshotOptions,
        b: Bounds,
    ) -> (Canvas, FrameLayout, Scene) {
        let mut s = Scene::default();
        let classes = SizeClasses::new(&w.particles.radius);
        s.extract(w, species, &classes, o, None).unwrap();
        let l = FrameLayout::new(b, o.width).unwrap();
        let cv = render(&s, &l, o, None).unwrap();
        keep(&cv, &format!("{:?}-{}", o.colour_by, s.discs.len()));
        (cv, l, s)
    }

    /// The settling heap: an 800 px wide image of the 12 mm box with the
    /// panel; the view holds hundreds of particle pixels in band colours.
    #[test]
    fn heap_image_has_expected_size_and_is_not_blank() {
        let (w, sp) = heap();
        let o = opts(ColourBy::Species);
        let b = default_bounds(&w);
        let (cv, l, s) = draw(&w, &sp, &o, b);
        assert_eq!(s.discs.len(), 504);
        assert_eq!(s.walls.len(), 3);
        assert_eq!(cv.width(), 800);
        // Square box: view 620 px wide → 620 px high, + header + margin.
        assert_eq!(
            cv.height(),
            (HEADER_PX + (800.0 - PANEL_PX - 20.0) + 10.0).ceil() as u32
        );
        assert_eq!(l.height, cv.height());
        assert!(distinct_colours(&cv.pixmap) > 20);
        let coloured = cv
            .pixmap
            .pixels()
            .iter()
            .filter(|c| {
                (c.red(), c.green(), c.blue())
                    == (CATEGORICAL[0].0, CATEGORICAL[0].1, CATEGORICAL[0].2)
            })
            .count();
        assert!(coloured > 5000, "{coloured}");
        // Text in the header (time label, scale bar).
        assert!(ink(&cv.pixmap, Rgb::WHITE, 0, 0, 630, 38) > 200);
    }

    /// A particle of species 2 at (5 mm, 5 mm): its colour at its centre,
    /// white two radii away; species 1 at (2 mm, 8 mm) likewise.
    #[test]
    fn particle_has_its_colour_at_its_place() {
        let (w, sp) = world2(
            &[
                p2(5.0 * MM, 5.0 * MM, 0.4 * MM, "a"),
                p2(2.0 * MM, 8.0 * MM, 0.3 * MM, "b"),
            ],
            &[],
        );
        let o = opts(ColourBy::Species);
        let (cv, l, s) = draw(&w, &sp, &o, bounds(10.0 * MM, 10.0 * MM));
        assert_eq!(s.categories, vec!["a".to_string(), "b".to_string()]);
        let (x, y) = l.camera.px(5.0 * MM, 5.0 * MM);
        let c = CATEGORICAL[0];
        assert_eq!(rgb(&cv.pixmap, x, y), (c.0, c.1, c.2));
        let (x2, y2) = l.camera.px(5.0 * MM, 5.8 * MM + 0.1 * MM);
        assert_eq!(rgb(&cv.pixmap, x2, y2), (255, 255, 255));
        let (x, y) = l.camera.px(2.0 * MM, 8.0 * MM);
        let c = CATEGORICAL[1];
        assert_eq!(rgb(&cv.pixmap, x, y), (c.0, c.1, c.2));
        // Drawn to scale: 0.4 mm radius at 62 px/mm is ~25 px.
        let r_px = l.camera.len(0.4 * MM);
        let (xe, _) = l.camera.px(5.0 * MM, 5.0 * MM);
        let inside = rgb(
            &cv.pixmap,
            xe + r_px - 2.0,
            y - (y - l.camera.px(0.0, 5.0 * MM).1),
        );
        assert_eq!(
            inside,
            (CATEGORICAL[0].0, CATEGORICAL[0].1, CATEGORICAL[0].2)
        );
    }

    /// Force-network lines: bonds of 1 N and 2 N (and 0.5 N) drawn
    /// horizontally; the ink summed across each line (∝ its width)
    /// doubles with the force, and the largest has the maximum width.
    #[test]
    fn force_network_widths_scale_with_force() {
        let mut s = Scene {
            categorical: true,
            ..Default::default()
        };
        // Tiny particles far from the line midpoints set the max width.
        for k in 0..4 {
            s.discs.push(Disc {
                x: 0.5 * MM,
                y: (1.0 + 2.0 * k as f64) * MM,
                depth: 0.0,
                r: 0.25 * MM,
                value: 0.0,
                vx: 0.0,
                vy: 0.0,
            });
        }
        for (y, f) in [(2.0, 1.0), (5.0, 2.0), (8.0, 0.5)] {
            s.bonds.push(Bond {
                a: [1.0 * MM, y * MM],
                b: [9.0 * MM, y * MM],
                force: f,
            });
        }
        let mut o = opts(ColourBy::Species);
        o.force_network = true;
        let l = FrameLayout::new(bounds(10.0 * MM, 10.0 * MM), 800).unwrap();
        let cv = render(&s, &l, &o, None).unwrap();
        let (x, _) = l.camera.px(5.0 * MM, 0.0);
        let darkness = |yc: f64| -> f64 {
            let (_, yp) = l.camera.px(0.0, yc * MM);
            (yp as i32 - 20..yp as i32 + 20)
                .map(|y| 1.0 - rgb(&cv.pixmap, x, y as f32).0 as f64 / 255.0)
                .sum()
        };
        let (d1, d2, d05) = (darkness(2.0), darkness(5.0), darkness(8.0));
        let max_w = bond_max_width(&s, &l.camera) as f64;
        assert!((d2 - max_w).abs() < 0.1 * max_w, "{d2} vs {max_w}");
        assert!((d2 / d1 - 2.0).abs() < 0.1, "{d1} {d2}");
        assert!((d1 / d05 - 2.0).abs() < 0.15, "{d05} {d1}");
        assert_eq!(bond_width(-2.0, 2.0, 6.0), 6.0);
        // Many contacts: one impact does not set the scale.
        let mut many: Vec<Bond> = (0..200)
            .map(|k| Bond {
                a: [0.0; 2],
                b: [1.0; 2],
                force: 1.0 + k as f64 / 199.0,
            })
            .collect();
        many[7].force = 1e6;
        let r = reference_force(&many, &mut vec![]);
        assert!(r > 1.9 && r <= 2.0, "{r}");
    }

    /// Three discs in a row pressed together: after the contact forces
    /// the scene has one bond per active contact carrying the history's
    /// elastic normal force, between the centres.
    #[test]
    fn force_network_comes_from_contact_history() {
        let r = 0.5 * MM;
        let d = 2.0 * r - 1e-3 * r;
        let ps: Vec<P> = (0..3)
            .map(|k| p2(2.0 * MM + k as f64 * d, 2.0 * MM, r, "a"))
            .collect();
        let (mut w, sp) = world2(&ps, &[]);
        // Push them together a little more than the set-up allows.
        for (k, x) in w.particles.pos.iter_mut().enumerate() {
            x.x -= k as f64 * 0.01 * r;
        }
        Stepper::new().compute_forces(&mut w);
        let mut o = opts(ColourBy::Species);
        o.force_network = true;
        let mut s = Scene::default();
        s.extract(&w, &sp, &SizeClasses::new(&w.particles.radius), &o, None)
            .unwrap();
        assert_eq!(s.bonds.len(), 2);
        for (b, h) in s.bonds.iter().zip(
            w.neighbours
                .pair_hist
                .iter()
                .map(|(_, h)| h)
                .filter(|h| h.active),
        ) {
            assert_eq!(b.force, h.normal_force);
            assert!(b.force > 0.0);
            assert!((b.b[0] - b.a[0] - (d - 0.01 * r)).abs() < 1e-12);
        }
    }

    /// Colour by speed: a colour bar with its title and tick labels in
    /// the panel; the fastest particle is yellow, the slowest dark.
    #[test]
    fn colour_scale_is_labelled() {
        let mut a = p2(3.0 * MM, 5.0 * MM, 0.4 * MM, "a");
        a.v = [0.0, 0.0, 0.0];
        let mut b = p2(7.0 * MM, 5.0 * MM, 0.4 * MM, "a");
        b.v = [0.2, 0.0, 0.0];
        let (w, sp) = world2(&[a, b], &[]);
        let o = opts(ColourBy::Speed);
        let (cv, l, _) = draw(&w, &sp, &o, bounds(10.0 * MM, 10.0 * MM));
        let [px, py, pw, _] = l.panel;
        // Labels right of the 16 px bar, and the title above it.
        let labels = ink(
            &cv.pixmap,
            Rgb::WHITE,
            (px + 20.0) as u32,
            (py + 20.0) as u32,
            (px + pw) as u32,
            (py + 300.0) as u32,
        );
        assert!(labels > 150, "{labels}");
        let title = ink(
            &cv.pixmap,
            Rgb::WHITE,
            px as u32,
            py as u32,
            (px + pw) as u32,
            (py + 14.0) as u32,
        );
        assert!(title > 40, "{title}");
        let (x, y) = l.camera.px(7.0 * MM, 5.0 * MM);
        let fast = rgb(&cv.pixmap, x, y);
        assert!(fast.0 > 200 && fast.1 > 200 && fast.2 < 90, "{fast:?}");
        let (x, y) = l.camera.px(3.0 * MM, 5.0 * MM);
        let slow = rgb(&cv.pixmap, x, y);
        assert!(slow.0 < 100 && slow.1 < 40, "{slow:?}");
    }

    /// Walls are drawn where they are at the frame's time: a segment
    /// moving at 1 m/s from y = 2 mm is at 5 mm at t = 3 ms; a removed
    /// shutter is not drawn.
    #[test]
    fn walls_at_their_current_positions() {
        let walls = vec![
            segment(
                [1.0 * MM, 2.0 * MM],
                [9.0 * MM, 2.0 * MM],
                "velocity = [0.0, 1.0, 0.0]\n",
            ),
            segment(
                [1.0 * MM, 8.0 * MM],
                [9.0 * MM, 8.0 * MM],
                "remove_at = 1.0e-3\n",
            ),
        ];
        let (mut w, sp) = world2(&[p2(5.0 * MM, 0.5 * MM, 0.2 * MM, "a")], &walls);
        let o = opts(ColourBy::Species);
        let b = bounds(10.0 * MM, 10.0 * MM);
        let dark = |cv: &Canvas, l: &FrameLayout, y: f64| {
            let (x, yp) = l.camera.px(5.0 * MM, y * MM);
            rgb(&cv.pixmap, x, yp).0 < 100
        };
        let (cv, l, _) = draw(&w, &sp, &o, b);
        assert!(dark(&cv, &l, 2.0) && dark(&cv, &l, 8.0) && !dark(&cv, &l, 5.0));
        w.time = 3e-3;
        let (cv, l, s) = draw(&w, &sp, &o, b);
        assert_eq!(s.walls.len(), 1);
        assert!(dark(&cv, &l, 5.0) && !dark(&cv, &l, 2.0) && !dark(&cv, &l, 8.0));
    }

    /// 3-D front view: of two overlapping spheres the one at larger z is
    /// in front; front and back walls are left out. A slice through z
    /// of the far one shows only it, at its cross-section radius.
    #[test]
    fn three_d_front_view_and_slice() {
        let mut near = p2(5.0 * MM, 5.0 * MM, 0.5 * MM, "near");
        near.x[2] = 2.0 * MM;
        let mut far = p2(5.3 * MM, 5.0 * MM, 0.5 * MM, "far");
        far.x[2] = 0.5 * MM;
        let back = "kind = \"rectangle\"\ncorner = [0.0, 0.0, 0.0]\nedge_a = [0.01, 0.0, 0.0]\nedge_b = [0.0, 0.01, 0.0]\nmaterial = \"steel\"\n".to_string();
        let side = "kind = \"rectangle\"\ncorner = [0.001, 0.0, 0.0]\nedge_a = [0.0, 0.01, 0.0]\nedge_b = [0.0, 0.0, 0.003]\nmaterial = \"steel\"\n".to_string();
        let (w, sp) = world3(&[far, near], &[back, side]);
        let o = opts(ColourBy::Species);
        let b = bounds(10.0 * MM, 10.0 * MM);
        let (cv, l, s) = draw(&w, &sp, &o, b);
        assert_eq!(s.walls.len(), 1, "the back wall is left out");
        assert_eq!(s.caption, "front view");
        let (x, y) = l.camera.px(5.15 * MM, 5.0 * MM);
        let idx = sp.iter().position(|n| n == "near").unwrap();
        let c = CATEGORICAL[idx];
        assert_eq!(rgb(&cv.pixmap, x, y), (c.0, c.1, c.2));
        // Slice at z = 0.8 mm: cuts "far" (r' = 0.4 mm) only.
        let mut o = o;
        o.view = View::Slice { z: 0.8 * MM };
        let (cv, l, s) = draw(&w, &sp, &o, b);
        assert_eq!(s.discs.len(), 1);
        assert!((s.discs[0].r - 0.4 * MM).abs() < 1e-12);
        let fi = sp.iter().position(|n| n == "far").unwrap();
        let c = CATEGORICAL[fi];
        let (x, y) = l.camera.px(5.3 * MM, 5.0 * MM);
        assert_eq!(rgb(&cv.pixmap, x, y), (c.0, c.1, c.2));
        let (x, y) = l.camera.px(4.7 * MM, 5.0 * MM);
        assert_eq!(rgb(&cv.pixmap, x, y), (255, 255, 255));
    }

    /// A 3-D bed of three z layers (one species each, offset in x): the
    /// front view shows the front layer's colour where layers overlap
    /// and the back layers' where they peek out.
    #[test]
    fn three_d_layers_front_view() {
        let mut ps = vec![];
        for (k, sp) in ["back", "middle", "front"].into_iter().enumerate() {
            for i in 0..12 {
                for j in 0..8 {
                    let mut q = p2(
                        (1.0 + i as f64 * 0.8 + k as f64 * 0.25) * MM,
                        (1.0 + j as f64 * 0.8) * MM,
                        0.38 * MM,
                        sp,
                    );
                    q.x[2] = (0.5 + k as f64 * 0.8) * MM;
                    ps.push(q);
                }
            }
        }
        let box_walls: Vec<String> = [
            ("[0.0, 0.0, 0.0]", "[0.0115, 0.0, 0.0]", "[0.0, 0.0, 0.0025]"),
            ("[0.0, 0.0, 0.0]", "[0.0, 0.008, 0.0]", "[0.0, 0.0, 0.0025]"),
            ("[0.0115, 0.0, 0.0]", "[0.0, 0.008, 0.0]", "[0.0, 0.0, 0.0025]"),
            ("[0.0, 0.0, 0.0]", "[0.0115, 0.0, 0.0]", "[0.0, 0.008, 0.0]"),
        ]
        .iter()
        .map(|(c, a, b)| format!("kind = \"rectangle\"\ncorner = {c}\nedge_a = {a}\nedge_b = {b}\nmaterial = \"steel\"\n"))
        .collect();
        let (w, sp) = world3(&ps, &box_walls);
        let o = opts(ColourBy::Species);
        let (cv, l, s) = draw(&w, &sp, &o, default_bounds(&w));
        assert_eq!(s.discs.len(), 288);
        assert_eq!(
            s.walls.len(),
            3,
            "the back wall (normal along z) is left out"
        );
        assert!(s.discs.windows(2).all(|d| d[0].depth <= d[1].depth));
        let colour = |name: &str| {
            let c = CATEGORICAL[sp.iter().position(|n| n == name).unwrap()];
            (c.0, c.1, c.2)
        };
        // The centre of a front sphere.
        let (x, y) = l.camera.px((1.5 + 0.8 * 3.0) * MM, (1.0 + 0.8 * 3.0) * MM);
        assert_eq!(rgb(&cv.pixmap, x, y), colour("front"));
        // Left of the first front column only the back layer is there.
        let (x, y) = l.camera.px(0.7 * MM, 1.0 * MM);
        assert_eq!(rgb(&cv.pixmap, x, y), colour("back"));
    }

    #[test]
    fn size_classes_and_scalars() {
        let c = SizeClasses::new(&[1e-4, 2e-4, 1e-4, 2e-4 + 1e-18]);
        assert_eq!(c.len(), 2);
        assert_eq!(c.class_of(2e-4), 1);
        assert_eq!(c.label(0), "d = 200 µm");
        let many: Vec<f64> = (0..100).map(|k| 1e-4 + k as f64 * 1e-6).collect();
        let c = SizeClasses::new(&many);
        assert_eq!(c.len(), 8);
        assert_eq!(c.class_of(1e-4), 0);
        assert_eq!(c.class_of(1.99e-4), 7);
        // A scalar with the wrong length is an error, not a blank picture.
        let (w, sp) = world2(&[p2(5.0 * MM, 5.0 * MM, 0.4 * MM, "a")], &[]);
        let mut s = Scene::default();
        let o = opts(ColourBy::Scalar);
        let bad = ParticleScalar {
            label: "x",
            values: &[1.0, 2.0],
        };
        assert!(s.extract(&w, &sp, &c, &o, Some(&bad)).is_err());
        assert!(s.extract(&w, &sp, &c, &o, None).is_err());
        // An empty view is an error too.
        let empty = Scene::default();
        let l = FrameLayout::new(bounds(1.0, 1.0), 400).unwrap();
        assert!(matches!(
            render(&empty, &l, &o, None),
            Err(RenderError::Empty(_))
        ));
        assert!(FrameLayout::new(Bounds::EMPTY, 400).is_err());
    }
}
