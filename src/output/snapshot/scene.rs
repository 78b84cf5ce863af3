//! What a snapshot shows, copied out of a `World`: discs, bonds of the
//! force network, walls, the legend's categories ([`Scene::extract`]).

use super::{ColourBy, ParticleScalar, SnapshotOptions, View};
use crate::dem::dim::Dim;
use crate::dem::world::World;
use crate::geometry::periodic::separation;
use crate::geometry::wall::Shape;
use crate::output::render::{Bounds, RenderError, short_number};
use glam::DVec3;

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
    pub(super) scratch: Vec<f64>,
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

/// z − z0 (the minimum image across a periodic z).
fn z_gap<D: Dim>(w: &World<D>, z: f64, z0: f64) -> f64 {
    let mut d = DVec3::new(0.0, 0.0, z - z0);
    if let Some(per) = w.periodic.as_ref().filter(|q| q.axis == 2) {
        per.minimum_image(&mut d);
    }
    d.z
}

/// A per-particle scalar colouring needs one value per particle.
fn check_scalar(scalar: Option<&ParticleScalar>, n: usize) -> Result<(), RenderError> {
    match scalar {
        Some(s) if s.values.len() == n => Ok(()),
        Some(s) => Err(RenderError::Empty(format!(
            "particle scalar {:?} has {} values for {n} particles",
            s.label,
            s.values.len()
        ))),
        None => Err(RenderError::Empty(
            "colouring by a particle scalar needs the scalar's values".into(),
        )),
    }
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
        let n = w.particles.len();
        let three_d = D::NAME == "3d";
        let slice = match opts.view {
            View::Slice { z } if three_d => Some(z),
            _ => None,
        };
        if opts.colour_by == ColourBy::Scalar {
            check_scalar(scalar, n)?;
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
        let max_band = self.extract_discs(w, classes, opts.colour_by, scalar, slice);
        if three_d && slice.is_none() {
            self.discs
                .sort_unstable_by(|a, b| a.depth.total_cmp(&b.depth));
        }
        self.legend(
            opts.colour_by,
            max_band,
            species,
            &w.particles.species,
            classes,
            scalar,
        );
        if opts.force_network {
            self.extract_bonds(w, slice);
        }
        self.force_ref = reference_force(&self.bonds, &mut self.scratch);
        self.extract_walls(w, three_d, slice);
        Ok(())
    }

    /// The discs of the particles in view, coloured by `colour_by`;
    /// returns the largest band.
    fn extract_discs<D: Dim>(
        &mut self,
        w: &World<D>,
        classes: &SizeClasses,
        colour_by: ColourBy,
        scalar: Option<&ParticleScalar>,
        slice: Option<f64>,
    ) -> u32 {
        let p = &w.particles;
        let mut max_band = 0u32;
        for i in 0..p.len() {
            let x = D::to3(p.pos[i]);
            let mut r = p.radius[i];
            if let Some(z0) = slice {
                let dz = z_gap(w, x.z, z0);
                if dz.abs() >= r {
                    continue;
                }
                r = (r * r - dz * dz).sqrt();
            }
            let v = D::to3(w.synchronised_velocity(i));
            let value = match colour_by {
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
        max_band
    }

    /// The legend's title and categories. `particle_species` are the
    /// particles' species indices.
    fn legend(
        &mut self,
        colour_by: ColourBy,
        max_band: u32,
        species: &[String],
        particle_species: &[u32],
        classes: &SizeClasses,
        scalar: Option<&ParticleScalar>,
    ) {
        match colour_by {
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
                let used = particle_species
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
    }

    /// The force network: the active contacts with a normal force, both
    /// ends in the slice of a slice view.
    fn extract_bonds<D: Dim>(&mut self, w: &World<D>, slice: Option<f64>) {
        let p = &w.particles;
        let n = p.len();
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
                && (z_gap(w, a.z, z0).abs() >= p.radius[i]
                    || z_gap(w, b.z, z0).abs() >= p.radius[j])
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

    /// The walls present at the frame's time, where they are then; in 3-D
    /// without the front and back walls, in a slice only those that reach
    /// the plane.
    fn extract_walls<D: Dim>(&mut self, w: &World<D>, three_d: bool, slice: Option<f64>) {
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
