//! Drawing a [`Scene`] on a frame: the frame's layout, then the layers
//! from the back (gas map, particles, force network, arrows, walls) and
//! the header and legend panel on top.

use super::{Disc, Scene, SnapshotOptions, View, WallGeom, time_label};
use crate::output::field::{GasFrame, draw_scalar_field, draw_vector_field};
use crate::output::font::{HAlign, VAlign};
use crate::output::render::{
    Bounds, Camera, Canvas, ColourMap, ColourScale, RenderError, Rgb, categorical, draw_colour_bar,
    draw_legend, draw_scale_bar, short_number,
};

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

/// Length of the arrow of the reference speed (px).
const ARROW_PX: f64 = 25.0;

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
    // Gas map behind everything.
    let gas_scale = match (gas, opts.gas_map.as_deref()) {
        (Some(g), Some(name)) => Some(draw_gas_map(cv, &cam, g, name, opts)?),
        _ => None,
    };
    let scale = particle_scale(scene, opts);
    let fade = if opts.force_network { 0.6 } else { 0.0 };
    draw_particles(cv, &cam, scene, scale.as_ref(), fade);
    if opts.force_network {
        draw_force_network(cv, &cam, scene);
    }
    if let (Some(g), Some(name)) = (gas, opts.gas_vectors.as_deref()) {
        draw_gas_vectors(cv, &cam, g, name, opts.view)?;
    }
    let v_ref = if opts.velocity_vectors {
        draw_particle_velocities(cv, &cam, scene, opts.vector_reference)
    } else {
        0.0
    };
    // Walls on top, then the header and the panel.
    draw_walls(cv, &cam, scene);
    draw_header(cv, layout, scene, opts.velocity_vectors.then_some(v_ref));
    draw_panel(
        cv,
        layout,
        scene,
        scale.as_ref(),
        gas_scale.as_ref(),
        fade,
        opts.force_network,
    )
}

/// Paint the gas field `name` of the view's layer; returns its colour
/// scale.
fn draw_gas_map(
    cv: &mut Canvas,
    cam: &Camera,
    g: &GasFrame,
    name: &str,
    opts: &SnapshotOptions,
) -> Result<ColourScale, RenderError> {
    g.check()?;
    let f = g
        .field(name)
        .ok_or_else(|| RenderError::Empty(format!("the gas frame has no field {name:?} to map")))?;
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
    draw_scalar_field(cv, cam, &g.grid, f, k, &scale)?;
    Ok(scale)
}

/// The colour scale of a continuous particle colouring (None:
/// categorical).
fn particle_scale(scene: &Scene, opts: &SnapshotOptions) -> Option<ColourScale> {
    if scene.categorical {
        return None;
    }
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
}

/// The discs, lightened by `fade` (under a force network), outlined when
/// large enough.
fn draw_particles(
    cv: &mut Canvas,
    cam: &Camera,
    scene: &Scene,
    scale: Option<&ColourScale>,
    fade: f64,
) {
    let colour_of = |d: &Disc| -> Rgb {
        match scale {
            Some(s) => s.colour(d.value),
            None if d.value.is_finite() && d.value >= 0.0 => categorical(d.value as usize),
            None => Rgb::GREY,
        }
    };
    for d in &scene.discs {
        let (x, y) = cam.px(d.x, d.y);
        let r = cam.len(d.r).max(0.5);
        let c = colour_of(d).lerp(Rgb::WHITE, fade);
        cv.disc(x, y, r, c.color());
        if r >= 4.0 {
            cv.circle(x, y, r - 0.4, c.lerp(Rgb::BLACK, 0.35).color(), 0.8);
        }
    }
}

/// The bonds, compressive in black and tensile in red, their width
/// proportional to the force.
fn draw_force_network(cv: &mut Canvas, cam: &Camera, scene: &Scene) {
    let f_max = if scene.force_ref > 0.0 {
        scene.force_ref
    } else {
        scene.bonds.iter().fold(0.0f64, |m, b| m.max(b.force.abs()))
    };
    let max_w = bond_max_width(scene, cam);
    let black = Rgb::BLACK.color();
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

/// Arrows of the gas vector field `name` on the view's layer.
fn draw_gas_vectors(
    cv: &mut Canvas,
    cam: &Camera,
    g: &GasFrame,
    name: &str,
    view: View,
) -> Result<(), RenderError> {
    let f = g.field(name).ok_or_else(|| {
        RenderError::Empty(format!("the gas frame has no field {name:?} for arrows"))
    })?;
    let k = layer(g, view);
    let vmax = (0..g.grid.len())
        .map(|c| f.scalar(c))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let cell_px = cam.len(g.grid.cell_size) as f64;
    let stride = (12.0 / cell_px).ceil().max(1.0) as usize;
    if vmax > 0.0 {
        let ppu = 1.5 * cell_px * stride as f64 / vmax;
        draw_vector_field(cv, cam, &g.grid, f, k, stride, ppu, Rgb(20, 20, 20))?;
    }
    Ok(())
}

/// Velocity arrows of (at most about 3000 of) the particles, the speed
/// `reference` (None: the largest) drawn `ARROW_PX` long; returns the
/// reference speed.
fn draw_particle_velocities(
    cv: &mut Canvas,
    cam: &Camera,
    scene: &Scene,
    reference: Option<f64>,
) -> f64 {
    let v_ref = reference.unwrap_or_else(|| {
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
    v_ref
}

/// The walls (planes across the view).
fn draw_walls(cv: &mut Canvas, cam: &Camera, scene: &Scene) {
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
}

/// The header: a white strip over anything that spilled, the time and
/// caption, the scale bar and, with velocity arrows, the reference
/// speed's arrow (`v_ref`, shown when positive).
fn draw_header(cv: &mut Canvas, layout: &FrameLayout, scene: &Scene, v_ref: Option<f64>) {
    let black = Rgb::BLACK.color();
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
    draw_scale_bar(
        cv,
        &layout.camera,
        view_right,
        layout.header - 9.0,
        0.2 * view_w,
    );
    if let Some(v_ref) = v_ref.filter(|v| *v > 0.0) {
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
}

/// The panel: white, then the particle legend (categories lightened by
/// `fade`) or colour bar, the gas colour bar, and the force network's key.
fn draw_panel(
    cv: &mut Canvas,
    layout: &FrameLayout,
    scene: &Scene,
    scale: Option<&ColourScale>,
    gas_scale: Option<&ColourScale>,
    fade: f64,
    force_network: bool,
) -> Result<(), RenderError> {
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
    match scale {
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
    if let Some(s) = gas_scale {
        draw_colour_bar(cv, s, px, py + part_h + 10.0, pw, ph - part_h - 10.0)?;
    }
    if force_network {
        let black = Rgb::BLACK.color();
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
