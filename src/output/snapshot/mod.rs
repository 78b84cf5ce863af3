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
//!
//! `scene.rs` holds the scene and its extraction, `draw.rs` the frame
//! layout and the drawing.

mod draw;
mod scene;
#[cfg(test)]
mod tests;

pub use draw::{FrameLayout, HEADER_PX, PANEL_PX, bond_max_width, bond_width, render, render_into};
pub use scene::{
    Bond, Disc, Scene, SizeClasses, WallGeom, default_bounds, reference_force, time_label,
};

use crate::output::render::{Bounds, ColourMap};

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
