//! Cell fields on the gas grid: the extension point for gas pressure and
//! gas velocity pictures and ParaView files.
//!
//! In air the run loop hands the output a [`GasFrame`] — the interior
//! cells of the gas grid (`cfd::GasPhase`; [`CellGrid::from_spec`] gives
//! the same grid from a case) and named [`CellField`]s of its cell values
//! ("p - p0" with 1 component, "gas velocity" with 3, "void fraction") —
//! through `FrameWriter::frame_with` (`frames.rs`):
//! - pictures: [`draw_scalar_field`] paints a scalar field (or one
//!   component, or the magnitude of a vector field) behind the particles
//!   with any [`ColourScale`], and the snapshot's panel gets its labelled
//!   colour bar (`render::draw_colour_bar`, the same code that labels
//!   particle colour scales); [`draw_vector_field`] draws arrows of a
//!   vector field; [`render_field_image`] makes a stand-alone map;
//! - ParaView: `vtk::write_vti` writes the fields as cell data of VTK
//!   ImageData, one file per frame, collected in `gas.pvd`.
//!
//! Layout of the values: cell (i, j, k) has its centre at
//! origin + ((i + ½) h, (j + ½) h, (k + ½) h); a field with `components`
//! values per cell stores them together, cells in x-fastest order:
//! `values[components · (i + nx (j + ny k)) + c]`. A 2-D grid has nz = 1.

use crate::case::GasSpec;
use crate::output::font::{HAlign, VAlign};
use crate::output::render::{
    Bounds, Camera, Canvas, ColourMap, ColourScale, RenderError, Rgb, draw_colour_bar,
};

/// A regular grid of cubic cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellGrid {
    pub origin: [f64; 3],
    pub cell_size: f64,
    pub cells: [usize; 3],
}

impl CellGrid {
    /// The grid of a case's `[gas]` section.
    pub fn from_spec(g: &GasSpec) -> CellGrid {
        CellGrid {
            origin: g.origin.to_array(),
            cell_size: g.cell_size,
            cells: g.cells,
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.cells[0] * self.cells[1] * self.cells[2]
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Flat index of cell (i, j, k).
    #[inline]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        i + self.cells[0] * (j + self.cells[1] * k)
    }

    /// The layer k that holds height `z` (clamped to the grid).
    pub fn layer_at(&self, z: f64) -> usize {
        let k = ((z - self.origin[2]) / self.cell_size).floor();
        (k.max(0.0) as usize).min(self.cells[2].saturating_sub(1))
    }

    /// The grid's extent in x and y.
    pub fn bounds_xy(&self) -> Bounds {
        Bounds {
            min: [self.origin[0], self.origin[1]],
            max: [
                self.origin[0] + self.cells[0] as f64 * self.cell_size,
                self.origin[1] + self.cells[1] as f64 * self.cell_size,
            ],
        }
    }
}

/// Values of one named quantity on every cell of a grid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellField<'a> {
    /// Name (VTK array name, picture label), e.g. "pressure".
    pub name: &'a str,
    /// Unit for labels, e.g. "Pa".
    pub unit: &'a str,
    /// Values per cell (1 scalar, 3 vector).
    pub components: usize,
    pub values: &'a [f64],
}

impl CellField<'_> {
    /// The field fits `grid`.
    pub fn check(&self, grid: &CellGrid) -> Result<(), RenderError> {
        if self.components == 0 || self.values.len() != self.components * grid.len() {
            return Err(RenderError::Empty(format!(
                "cell field {:?} has {} values; a {}×{}×{} grid with {} component(s) needs {}",
                self.name,
                self.values.len(),
                grid.cells[0],
                grid.cells[1],
                grid.cells[2],
                self.components,
                self.components * grid.len()
            )));
        }
        Ok(())
    }

    /// Scalar value of cell `c`: the value of a 1-component field, the
    /// magnitude of a vector.
    #[inline]
    pub fn scalar(&self, c: usize) -> f64 {
        let v = &self.values[c * self.components..(c + 1) * self.components];
        if self.components == 1 {
            v[0]
        } else {
            v.iter().map(|x| x * x).sum::<f64>().sqrt()
        }
    }

    /// Label with unit: "pressure (Pa)"; "|velocity| (m/s)" for vectors.
    pub fn label(&self) -> String {
        let name = if self.components == 1 {
            self.name.to_string()
        } else {
            format!("|{}|", self.name)
        };
        if self.unit.is_empty() {
            name
        } else {
            format!("{name} ({})", self.unit)
        }
    }
}

/// The gas state handed to a frame: a grid and its fields.
#[derive(Debug, Clone, Copy)]
pub struct GasFrame<'a> {
    pub grid: CellGrid,
    pub fields: &'a [CellField<'a>],
}

impl<'a> GasFrame<'a> {
    pub fn field(&self, name: &str) -> Option<&CellField<'a>> {
        self.fields.iter().find(|f| f.name == name)
    }

    /// Every field fits the grid.
    pub fn check(&self) -> Result<(), RenderError> {
        self.fields.iter().try_for_each(|f| f.check(&self.grid))
    }
}

/// Paint layer `k` of `field` (scalar or magnitude) as filled cells.
/// Non-finite values (blocked or inactive cells) are left unpainted.
pub fn draw_scalar_field(
    cv: &mut Canvas,
    cam: &Camera,
    grid: &CellGrid,
    field: &CellField,
    k: usize,
    scale: &ColourScale,
) -> Result<(), RenderError> {
    field.check(grid)?;
    let h = grid.cell_size;
    for j in 0..grid.cells[1] {
        for i in 0..grid.cells[0] {
            let v = field.scalar(grid.index(i, j, k.min(grid.cells[2] - 1)));
            if !v.is_finite() {
                continue;
            }
            let x = grid.origin[0] + i as f64 * h;
            let y = grid.origin[1] + (j + 1) as f64 * h;
            let (px, py) = cam.px(x, y);
            // Snap both edges to whole pixels, the far edge from the next
            // cell's near edge, so neighbouring cells share their pixel
            // boundary and leave no seams.
            let (qx, qy) = cam.px(x + h, y - h);
            let (x0, y0) = (px.floor(), py.floor());
            let (x1, y1) = (qx.floor(), qy.floor());
            cv.fill_rect(
                x0,
                y0,
                (x1 - x0).max(1.0),
                (y1 - y0).max(1.0),
                scale.colour(v).color(),
            );
        }
    }
    Ok(())
}

/// Arrows of the x–y components of a vector field (layer `k`), every
/// `stride` cells, `px_per_unit` pixels per unit of the field (m/s).
#[allow(clippy::too_many_arguments)]
pub fn draw_vector_field(
    cv: &mut Canvas,
    cam: &Camera,
    grid: &CellGrid,
    field: &CellField,
    k: usize,
    stride: usize,
    px_per_unit: f64,
    colour: Rgb,
) -> Result<(), RenderError> {
    field.check(grid)?;
    if field.components < 2 {
        return Err(RenderError::Empty(format!(
            "cell field {:?} has {} component; arrows need a vector field",
            field.name, field.components
        )));
    }
    let h = grid.cell_size;
    let s = stride.max(1);
    let c = colour.color();
    for j in (0..grid.cells[1]).step_by(s) {
        for i in (0..grid.cells[0]).step_by(s) {
            let n = grid.index(i, j, k.min(grid.cells[2] - 1)) * field.components;
            let (u, v) = (field.values[n], field.values[n + 1]);
            if !(u.is_finite() && v.is_finite()) || (u == 0.0 && v == 0.0) {
                continue;
            }
            let x = grid.origin[0] + (i as f64 + 0.5) * h;
            let y = grid.origin[1] + (j as f64 + 0.5) * h;
            let (px, py) = cam.px(x, y);
            let (dx, dy) = ((u * px_per_unit) as f32, (-v * px_per_unit) as f32);
            cv.arrow(px, py, px + dx, py + dy, c, 1.0, 5.0);
        }
    }
    Ok(())
}

/// A stand-alone map of one field (layer `k`): the cells, the grid's
/// outline, a time label and the labelled colour bar; `scale` defaults
/// to the field's range (Viridis, or CoolWarm symmetric about 0 when
/// `diverging`).
pub fn render_field_image(
    grid: &CellGrid,
    field: &CellField,
    k: usize,
    scale: Option<ColourScale>,
    diverging: bool,
    width: u32,
    time: f64,
) -> Result<Canvas, RenderError> {
    field.check(grid)?;
    let scale = scale.unwrap_or_else(|| {
        let map = if diverging {
            ColourMap::CoolWarm
        } else {
            ColourMap::Viridis
        };
        let kk = k.min(grid.cells[2] - 1);
        let n = grid.cells[0] * grid.cells[1];
        let start = grid.index(0, 0, kk);
        ColourScale::fit(
            map,
            (start..start + n).map(|c| field.scalar(c)),
            &field.label(),
        )
    });
    let b = grid.bounds_xy();
    let (header, margin, panel) = (36.0f32, 10.0f32, 140.0f32);
    let view_w = width as f32 - panel - 2.0 * margin;
    if view_w < 20.0 {
        return Err(RenderError::Size { width, height: 0 });
    }
    let view_h = (view_w as f64 * b.height() / b.width()).min(2.0 * width as f64) as f32;
    let height = (header + view_h + margin).max(260.0).ceil() as u32;
    let mut cv = Canvas::new(width, height, Rgb::WHITE)?;
    let cam = Camera::fit(b, margin, header, view_w, view_h);
    draw_scalar_field(&mut cv, &cam, grid, field, k, &scale)?;
    let (w, h) = cam.size();
    cv.stroke_rect(cam.left, cam.top, w, h, Rgb::BLACK.color(), 1.0);
    let label = format!("t = {}", crate::output::snapshot::time_label(time));
    cv.text(
        &label,
        margin,
        header * 0.5,
        14.0,
        Rgb::BLACK.color(),
        HAlign::Left,
        VAlign::Middle,
    );
    crate::output::render::draw_scale_bar(
        &mut cv,
        &cam,
        margin + view_w,
        header - 8.0,
        0.2 * view_w,
    );
    draw_colour_bar(
        &mut cv,
        &scale,
        margin + view_w + 14.0,
        header,
        panel - 20.0,
        (height as f32 - header - margin).min(300.0),
    )?;
    Ok(cv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::render::ink;

    /// A synthetic pressure field p − p0 = 100 Pa × (x − x_mid)/(half
    /// width) on a 40 × 20 grid: the map is blue at the left, red at the
    /// right, grey in the middle, and the colour bar has labels.
    #[test]
    fn synthetic_field_map_has_colours_and_labelled_scale() {
        let grid = CellGrid {
            origin: [0.0, 0.0, 0.0],
            cell_size: 5e-4,
            cells: [40, 20, 1],
        };
        let mut v = vec![0.0; grid.len()];
        for j in 0..20 {
            for i in 0..40 {
                v[grid.index(i, j, 0)] = 100.0 * (i as f64 + 0.5 - 20.0) / 20.0;
            }
        }
        let f = CellField {
            name: "p - p0",
            unit: "Pa",
            components: 1,
            values: &v,
        };
        let cv = render_field_image(&grid, &f, 0, None, true, 600, 0.0125).unwrap();
        let p = &cv.pixmap;
        assert_eq!(p.width(), 600);
        // Camera: 450 px for 20 mm, top at 36 px.
        let px = |x: f64, y: f64| {
            let c = p
                .pixel(
                    (10.0 + x / 0.02 * 450.0) as u32,
                    (36.0 + (0.01 - y) / 0.02 * 450.0) as u32,
                )
                .unwrap();
            (c.red(), c.green(), c.blue())
        };
        let left = px(0.0005, 0.005);
        let right = px(0.0195, 0.005);
        let mid = px(0.0100, 0.005);
        assert!(left.2 > 150 && left.0 < 100, "{left:?}");
        assert!(right.0 > 150 && right.2 < 80, "{right:?}");
        assert!((mid.0 as i32 - mid.2 as i32).abs() < 30, "{mid:?}");
        // Tick labels right of the bar (x ≥ 600 − 140 + 14 + 16 + 6).
        let labels = ink(p, Rgb::WHITE, 490, 60, 600, 250);
        assert!(labels > 150, "{labels}");
    }

    #[test]
    fn mismatched_field_is_an_error() {
        let grid = CellGrid {
            origin: [0.0; 3],
            cell_size: 1.0,
            cells: [2, 2, 1],
        };
        let f = CellField {
            name: "velocity",
            unit: "m/s",
            components: 3,
            values: &[0.0; 6],
        };
        assert!(f.check(&grid).is_err());
        let ok = CellField {
            values: &[0.0; 12],
            ..f
        };
        assert!(ok.check(&grid).is_ok());
        assert_eq!(ok.label(), "|velocity| (m/s)");
    }
}
