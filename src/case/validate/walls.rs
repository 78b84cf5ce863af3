//! `[[walls]]`: each wall's shape and motion, and the particles' start
//! positions against the walls present at t = 0.

use super::START_OVERLAP_TOLERANCE;
use super::check::{Checked, Checker, KeyPath, fmt_f64, fmt_str, fmt_vec};
use super::materials::MaterialNames;
use crate::case::raw::{RawVec3, RawWall, RawWallKind};
use crate::case::{Dimension, ParticleSpec, WallShape, WallSpec};
use glam::DVec3;

/// Two rectangle edges whose directions differ by less than this many radians
/// (sine of the angle) count as parallel: the rectangle would have no area
/// and no usable normal.
const PARALLEL_SINE_TOLERANCE: f64 = 1e-6;

/// Two rectangle edges whose directions' cosine exceeds this are not
/// perpendicular.
const PERPENDICULAR_COSINE_TOLERANCE: f64 = 1e-9;

impl Checker<'_> {
    pub(super) fn wall(&self, i: usize, w: &RawWall, names: &MaterialNames) -> Checked<WallSpec> {
        let f = |key| KeyPath::new("walls", i, key);
        let shape = self.wall_shape(i, w)?;
        let velocity = self.planar(f("velocity"), w.velocity)?;
        // A run starts at t = 0 with every wall where its case puts it: a
        // start before 0 would have it moved already, a jump at t = 0.
        let start_time = self.non_negative(f("start_time"), w.start_time, "seconds")?;
        let stop_time = self.finite(f("stop_time"), w.stop_time)?;
        if start_time > stop_time {
            return Err(self.bad(
                f("stop_time"),
                stop_time,
                format!(
                    "must be >= start_time (= {}): the wall moves between them",
                    fmt_f64(start_time)
                ),
            ));
        }
        let remove_at = self.non_negative(f("remove_at"), w.remove_at, "seconds")?;
        Ok(WallSpec {
            shape,
            material: self.material(f("material"), &w.material, names)?,
            velocity,
            start_time,
            stop_time,
            remove_at,
        })
    }

    pub(super) fn wall_shape(&self, i: usize, w: &RawWall) -> Checked<WallShape> {
        let f = |key| KeyPath::new("walls", i, key);
        let kind = w.kind.as_str();
        match (w.kind, self.dimension) {
            (RawWallKind::Rectangle, Dimension::Two) => {
                return Err(self.error(
                    f("kind"),
                    Some(fmt_str(kind)),
                    "rectangle walls exist only in 3d; use \"segment\" or \"plane\" in a 2d case",
                ));
            }
            (RawWallKind::Segment, Dimension::Three) => {
                return Err(self.error(
                    f("kind"),
                    Some(fmt_str(kind)),
                    "segment walls exist only in 2d; use \"rectangle\" or \"plane\" in a 3d case",
                ));
            }
            _ => {}
        }
        let geometry = [
            ("point", w.point),
            ("normal", w.normal),
            ("corner", w.corner),
            ("edge_a", w.edge_a),
            ("edge_b", w.edge_b),
            ("start", w.start),
            ("end", w.end),
        ];
        let allowed: &[&str] = match w.kind {
            RawWallKind::Plane => &["point", "normal"],
            RawWallKind::Rectangle => &["corner", "edge_a", "edge_b"],
            RawWallKind::Segment => &["start", "end"],
        };
        for (key, value) in geometry {
            if value.is_some() && !allowed.contains(&key) {
                return Err(self.error(
                    f(key),
                    None,
                    format!(
                        "not a key of a {kind} wall; a {kind} wall takes {}",
                        allowed.join(", ")
                    ),
                ));
            }
        }
        let required = |key: &'static str, value: Option<RawVec3>| {
            let value = value
                .ok_or_else(|| self.error(f(key), None, format!("required for a {kind} wall")))?;
            self.planar(f(key), value)
        };
        match w.kind {
            RawWallKind::Plane => {
                let point = required("point", w.point)?;
                let normal = required("normal", w.normal)?;
                let normal = unit(normal).ok_or_else(|| {
                    self.error(
                        f("normal"),
                        Some(fmt_vec(normal.to_array())),
                        "must be non-zero: it points to the side the particles are on",
                    )
                })?;
                Ok(WallShape::Plane { point, normal })
            }
            RawWallKind::Rectangle => {
                let corner = required("corner", w.corner)?;
                let edge_a = required("edge_a", w.edge_a)?;
                let edge_b = required("edge_b", w.edge_b)?;
                let non_zero = |key: &'static str, v: DVec3| {
                    unit(v).ok_or_else(|| {
                        self.error(
                            f(key),
                            Some(fmt_vec(v.to_array())),
                            "must be non-zero (an edge of the rectangle, from corner)",
                        )
                    })
                };
                let ua = non_zero("edge_a", edge_a)?;
                let ub = non_zero("edge_b", edge_b)?;
                if ua.cross(ub).length() <= PARALLEL_SINE_TOLERANCE {
                    return Err(self.error(
                        f("edge_b"),
                        Some(fmt_vec(edge_b.to_array())),
                        "must not be parallel to edge_a: the two edges must span the rectangle",
                    ));
                }
                // The wall contact takes the edges as the axes of the
                // rectangle's own frame.
                if edge_a.normalize().dot(edge_b.normalize()).abs() > PERPENDICULAR_COSINE_TOLERANCE
                {
                    return Err(self.error(
                        f("edge_b"),
                        None,
                        "rectangle edges must be perpendicular (edge_a · edge_b = 0)",
                    ));
                }
                Ok(WallShape::Rectangle {
                    corner,
                    edge_a,
                    edge_b,
                })
            }
            RawWallKind::Segment => {
                let start = required("start", w.start)?;
                let end = required("end", w.end)?;
                if unit(end - start).is_none() {
                    return Err(self.error(
                        f("end"),
                        Some(fmt_vec(end.to_array())),
                        "must differ from start: segment length must be > 0",
                    ));
                }
                Ok(WallShape::Segment { start, end })
            }
        }
    }

    /// Reject particles that start behind a plane wall or overlap any wall
    /// present at t = 0 by more than [`START_OVERLAP_TOLERANCE`] × their
    /// radius (a wall `absent` while settling is not there yet).
    ///
    /// This is O(particles × walls); walls are few (tens) in every case we
    /// know of, so a spatial structure would not pay off here.
    pub(super) fn check_walls(
        &self,
        particles: &[ParticleSpec],
        walls: &[WallSpec],
        absent: &[usize],
    ) -> Checked<()> {
        let present: Vec<(usize, &WallSpec)> = walls
            .iter()
            .enumerate()
            .filter(|(k, w)| w.remove_at > 0.0 && !absent.contains(k))
            .collect();
        for (i, p) in particles.iter().enumerate() {
            for &(k, w) in &present {
                let Some(problem) = wall_problem(p, w) else {
                    continue;
                };
                let message = match problem {
                    WallProblem::Behind(d) => format!(
                        "particle id {} lies behind plane walls[{k}] (signed distance {} m); \
                         particles must start on the side the normal points to",
                        p.id,
                        fmt_f64(d)
                    ),
                    WallProblem::Overlap(overlap) => format!(
                        "particle id {} overlaps walls[{k}] (a {}) by {} m, more than \
                         {START_OVERLAP_TOLERANCE} × its radius; move the particle or the wall \
                         (or remove the wall at t <= 0)",
                        p.id,
                        shape_name(&w.shape),
                        fmt_f64(overlap)
                    ),
                };
                return Err(self.error(
                    KeyPath::new("particles", i, "position"),
                    Some(fmt_vec(p.position.to_array())),
                    message,
                ));
            }
        }
        Ok(())
    }
}

pub(super) fn shape_name(shape: &WallShape) -> &'static str {
    match shape {
        WallShape::Plane { .. } => "plane",
        WallShape::Rectangle { .. } => "rectangle",
        WallShape::Segment { .. } => "segment",
    }
}

/// Unit vector along `v`, or `None` if `v` is zero.
///
/// A vector already of unit length (to within rounding) is returned
/// unchanged, so normalising is idempotent: a resolved case written by
/// [`Case::to_toml`] reads back bit for bit. Scaling by the largest component
/// first keeps tiny and huge vectors from underflowing or overflowing.
pub(super) fn unit(v: DVec3) -> Option<DVec3> {
    let largest = v.abs().max_element();
    if largest == 0.0 || !largest.is_finite() {
        return None;
    }
    if (v.length() - 1.0).abs() <= 4.0 * f64::EPSILON {
        return Some(v);
    }
    let scaled = v / largest;
    Some(scaled / scaled.length())
}

/// Why a particle may not start where it is, relative to one wall.
enum WallProblem {
    /// Centre behind a plane, at this signed distance (< 0).
    Behind(f64),
    /// Overlapping the wall by this much, beyond the tolerance.
    Overlap(f64),
}

fn wall_problem(p: &ParticleSpec, wall: &WallSpec) -> Option<WallProblem> {
    let c = p.position;
    let distance = match wall.shape {
        WallShape::Plane { point, normal } => {
            let d = (c - point).dot(normal);
            if d < 0.0 {
                return Some(WallProblem::Behind(d));
            }
            d
        }
        WallShape::Segment { start, end } => c.distance(closest_on_segment(c, start, end)),
        WallShape::Rectangle {
            corner,
            edge_a,
            edge_b,
        } => c.distance(closest_on_parallelogram(c, corner, edge_a, edge_b)),
    };
    let overlap = p.radius - distance;
    (overlap > START_OVERLAP_TOLERANCE * p.radius).then_some(WallProblem::Overlap(overlap))
}

/// Closest point to `p` on the segment from `a` to `b`.
fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> DVec3 {
    let d = b - a;
    let len2 = d.length_squared();
    if len2 == 0.0 {
        return a;
    }
    let t = ((p - a).dot(d) / len2).clamp(0.0, 1.0);
    a + t * d
}

/// Closest point to `p` on the parallelogram `corner + s edge_a + t edge_b`,
/// s, t ∈ [0, 1] (a rectangle when the edges are perpendicular).
pub(super) fn closest_on_parallelogram(
    p: DVec3,
    corner: DVec3,
    edge_a: DVec3,
    edge_b: DVec3,
) -> DVec3 {
    // Solve the 2×2 normal equations for the in-plane coordinates (s, t).
    let r = p - corner;
    let (aa, ab, bb) = (
        edge_a.length_squared(),
        edge_a.dot(edge_b),
        edge_b.length_squared(),
    );
    let (ra, rb) = (r.dot(edge_a), r.dot(edge_b));
    let det = aa * bb - ab * ab;
    if det > 0.0 {
        let s = (ra * bb - rb * ab) / det;
        let t = (rb * aa - ra * ab) / det;
        if (0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t) {
            return corner + s * edge_a + t * edge_b;
        }
    }
    // Outside the face: the closest point of a convex polygon is then on
    // its boundary.
    let corners = [
        corner,
        corner + edge_a,
        corner + edge_a + edge_b,
        corner + edge_b,
    ];
    (0..4)
        .map(|k| closest_on_segment(p, corners[k], corners[(k + 1) % 4]))
        .min_by(|x, y| p.distance_squared(*x).total_cmp(&p.distance_squared(*y)))
        .expect("four edges")
}
