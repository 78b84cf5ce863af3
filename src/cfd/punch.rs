//! Suction punch layer logic (docs/spec/scenarios.md §D, docs/spec/physics.md §2.3).
//!
//! In the punch's columns (cells whose centres lie within the punch face's
//! x (and z) extent) the layer holding the punch face is a moving no-slip
//! wall (normal velocity = punch velocity), the layers below it are
//! inactive, the layers above it are interior. When the face passes into
//! the next layer down, the layer it left becomes interior and the new one
//! becomes the moving wall; once the punch has stopped, the layer holding
//! its face becomes a static wall.
//!
//! Gas mass is conserved through these changes, and the pressure stays
//! continuous: the part of the moving-wall layer the face has already
//! opened (fraction f of the layer) belongs to the gas of the interior cell
//! just above it, whose gas capacity is (1 + f) ΔV less the solid volume of
//! both (`GasPhase::cap`). The moving face itself then carries no flux —
//! the growing capacity is what draws the gas down. When the face leaves
//! the layer (f = 1) the layer becomes an interior cell at the pressure of
//! the cell above and takes its share of that cell's gas; when the punch
//! stops inside a layer, the opened part stays with the cell above.

use crate::case::WallSpec;
use crate::cfd::grid::{CellKind, Grid};
use serde::{Deserialize, Serialize};

/// A horizontal punch face moving down.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Punch {
    /// Face height at t ≤ start, m.
    pub y0: f64,
    /// Downward speed while moving, m/s (> 0 moving down).
    pub speed: f64,
    pub start_time: f64,
    pub stop_time: f64,
    /// Interior cells of the punch's columns, bottom layer first within
    /// each column, and each cell's layer bounds (y_lo, y_hi].
    pub cells: Vec<(u32, f64, f64)>,
}

/// Kind changes of one update.
#[derive(Debug, Default, Clone)]
pub struct KindChanges {
    /// Cells that became interior (the punch face left them).
    pub activated: Vec<usize>,
}

impl Punch {
    /// From the case's punch wall (validated horizontal, moving along y).
    pub fn from_wall(w: &WallSpec, grid: &Grid) -> Punch {
        let (xr, zr, y0) = super::horizontal_extent(&w.shape).expect("validated punch wall");
        let mut cells = vec![];
        for c in grid.interior_cells() {
            let x = grid.centre(c);
            let inside_z = grid.ndim == 2 || (x[2] >= zr[0] && x[2] <= zr[1]);
            if x[0] >= xr[0] && x[0] <= xr[1] && inside_z && grid.kind[c] == CellKind::Fluid {
                let y_lo = x[1] - 0.5 * grid.h;
                let y_hi = x[1] + 0.5 * grid.h;
                // Only layers at or below the starting face are governed.
                if y_hi <= y0 + 1e-9 * grid.h {
                    cells.push((c as u32, y_lo, y_hi));
                }
            }
        }
        Punch {
            y0,
            speed: -w.velocity.y,
            start_time: w.start_time,
            stop_time: w.stop_time,
            cells,
        }
    }

    /// Face height at time t.
    pub fn face(&self, t: f64) -> f64 {
        let moved = (t.min(self.stop_time) - self.start_time).max(0.0);
        self.y0 - self.speed * moved
    }

    /// Normal (y) velocity of the moving-wall face at time t.
    pub fn velocity(&self, t: f64) -> f64 {
        if t >= self.start_time && t < self.stop_time {
            -self.speed
        } else {
            0.0
        }
    }

    /// Kind of a governed cell with layer (y_lo, y_hi] at time t.
    fn kind_at(&self, t: f64, y_lo: f64, y_hi: f64, h: f64) -> CellKind {
        let y = self.face(t);
        let tol = 1e-9 * h;
        if y_lo >= y - tol {
            CellKind::Fluid
        } else if y_hi >= y - tol {
            if t >= self.stop_time {
                CellKind::Wall
            } else {
                CellKind::MovingWall
            }
        } else {
            CellKind::Inactive
        }
    }

    /// The cells whose gas capacity includes an opened part of a punch
    /// layer at time t, with that fraction f ∈ [0, 1]: the interior cell
    /// just above the layer holding the face.
    pub fn open_fractions(&self, t: f64, grid: &Grid, out: &mut Vec<(usize, f64)>) {
        out.clear();
        let y = self.face(t);
        let tol = 1e-9 * grid.h;
        for &(c, lo, hi) in &self.cells {
            if lo < y - tol && hi >= y - tol {
                let up = c as usize + grid.stride[1];
                if grid.kind[up] == CellKind::Fluid {
                    out.push((up, ((hi - y) / grid.h).clamp(0.0, 1.0)));
                }
            }
        }
    }

    /// Kinds at t = 0 (no history).
    pub fn apply_initial(&self, grid: &mut Grid) {
        for &(c, lo, hi) in &self.cells {
            grid.kind[c as usize] = self.kind_at(0.0, lo, hi, grid.h);
        }
    }

    /// Kinds at time t; reports what changed.
    pub fn update(&self, t: f64, grid: &mut Grid, out: &mut KindChanges) {
        out.activated.clear();
        for &(c, lo, hi) in &self.cells {
            let c = c as usize;
            let old = grid.kind[c];
            let new = self.kind_at(t, lo, hi, grid.h);
            if new != old {
                if new == CellKind::Fluid {
                    out.activated.push(c);
                }
                grid.kind[c] = new;
            }
        }
    }
}
