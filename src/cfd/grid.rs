//! The uniform Cartesian gas grid with a one-cell halo, and its cell kinds
//! (docs/spec/physics.md §2.3).
//!
//! Cells are cubes of edge `h`. Every active axis (x, y; and z in 3-D)
//! carries one ghost layer on each side, so every interior cell has all its
//! neighbours in the arrays and the same indexing serves a sub-grid with
//! halo cells later (a domain-decomposed run fills the halo from a
//! neighbour rank instead of from the boundary rules). A 2-D grid has one
//! layer in z and no z halo.
//!
//! Ghost cells carry the kind of the face they lie beyond (static wall,
//! outflow, periodic), or `Corner` where two boundaries meet. A periodic
//! ghost has an *image*: the interior cell it duplicates; every field is
//! copied from its image before it is used ([`Grid::sync`]), so stencils
//! never special-case periodic boundaries.
//!
//! Velocities live on the faces (a staggered, marker-and-cell arrangement,
//! which cannot support a pressure checkerboard): the value of axis-`a`
//! velocity stored at cell index `c` belongs to the face on the low side of
//! cell `c` along `a`.

use crate::case::{GasBoundary, GasSpec};
use serde::{Deserialize, Serialize};

/// Kind of a gas cell. The numbers of [`CellKind::flag`] are the reference
/// code's flags.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CellKind {
    /// Interior fluid cell (flag 1).
    Fluid,
    /// Impermeable moving no-slip wall: the layer just below a suction
    /// punch's face (flag 2).
    MovingWall,
    /// Impermeable static no-slip wall (flag 3).
    Wall,
    /// Continuous outflow / open boundary at atmospheric pressure, free
    /// slip (flag 6).
    Outflow,
    /// Ghost cell where two boundaries meet (flag 7); treated as wall.
    Corner,
    /// Ghost cell of a periodic boundary (flag 8): duplicates its image.
    Periodic,
    /// Below a suction punch: not part of the gas (flag 0).
    Inactive,
}

impl CellKind {
    /// The reference code's flag number.
    pub fn flag(self) -> u8 {
        match self {
            CellKind::Fluid => 1,
            CellKind::MovingWall => 2,
            CellKind::Wall => 3,
            CellKind::Outflow => 6,
            CellKind::Corner => 7,
            CellKind::Periodic => 8,
            CellKind::Inactive => 0,
        }
    }

    /// Gas can flow through a face between two cells of these kinds.
    pub fn flowing(self) -> bool {
        matches!(self, CellKind::Fluid | CellKind::Outflow)
    }
}

/// Grid geometry, kinds and periodic images.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Grid {
    /// Interior cells along x, y, z (z = 1 in 2-D).
    pub n: [usize; 3],
    /// 2 or 3 active axes.
    pub ndim: usize,
    /// Cell edge, m.
    pub h: f64,
    /// Low corner of interior cell (0, 0, 0).
    pub origin: [f64; 3],
    /// Array extent per axis including the halo.
    pub dims: [usize; 3],
    pub stride: [usize; 3],
    pub periodic: [bool; 3],
    /// Thickness of a 2-D cell (the monolayer thickness = mean particle
    /// diameter, docs/spec/physics.md §1.6); `h` in 3-D.
    pub depth: f64,
    pub kind: Vec<CellKind>,
    /// Periodic image of each cell (the cell itself unless it is a
    /// periodic ghost).
    pub image: Vec<u32>,
}

impl Grid {
    /// The grid of a case's `[gas]` section: interior cells are fluid
    /// unless their centre lies in a `[[gas.blocked]]` box (static wall);
    /// ghost cells take their face's boundary kind.
    pub fn new(spec: &GasSpec, ndim: usize, depth: f64) -> Grid {
        let n = spec.cells;
        let mut periodic = [false; 3];
        let mut dims = [1usize; 3];
        for a in 0..ndim {
            dims[a] = n[a] + 2;
            periodic[a] = spec.faces[2 * a] == GasBoundary::Periodic;
        }
        let stride = [1, dims[0], dims[0] * dims[1]];
        let total = dims[0] * dims[1] * dims[2];
        let mut g = Grid {
            n,
            ndim,
            h: spec.cell_size,
            origin: spec.origin.to_array(),
            dims,
            stride,
            periodic,
            depth: if ndim == 2 { depth } else { spec.cell_size },
            kind: vec![CellKind::Fluid; total],
            image: (0..total as u32).collect(),
        };
        for c in 0..total {
            let q = g.coords(c);
            // Wrap periodic axes first: the image of a periodic ghost.
            let mut w = q;
            for a in 0..ndim {
                if periodic[a] {
                    if q[a] == 0 {
                        w[a] = n[a];
                    } else if q[a] == n[a] + 1 {
                        w[a] = 1;
                    }
                }
            }
            let outside: Vec<usize> = (0..ndim)
                .filter(|&a| w[a] == 0 || w[a] == n[a] + 1)
                .collect();
            let own = match outside.len() {
                0 => {
                    let centre = g.centre(g.index(w));
                    let x = glam::DVec3::from_array(centre);
                    if spec.blocked.iter().any(|b| b.contains(x)) {
                        CellKind::Wall
                    } else {
                        CellKind::Fluid
                    }
                }
                1 => {
                    let a = outside[0];
                    let side = if w[a] == 0 { 2 * a } else { 2 * a + 1 };
                    match spec.faces[side] {
                        GasBoundary::Outflow => CellKind::Outflow,
                        _ => CellKind::Wall,
                    }
                }
                _ => CellKind::Corner,
            };
            g.kind[c] = own;
            // A periodic ghost of an interior cell duplicates it; a wrapped
            // ghost of a ghost keeps the ghost's own kind.
            if w != q && outside.is_empty() {
                g.image[c] = g.index(w) as u32;
                g.kind[c] = CellKind::Periodic;
            }
        }
        g
    }

    /// Number of cells including the halo.
    pub fn len(&self) -> usize {
        self.kind.len()
    }

    pub fn is_empty(&self) -> bool {
        self.kind.is_empty()
    }

    /// Halo coordinates of cell `c` (interior cells run 1..=n on active
    /// axes, 0 on an inactive z).
    #[inline]
    pub fn coords(&self, c: usize) -> [usize; 3] {
        [
            c % self.dims[0],
            (c / self.dims[0]) % self.dims[1],
            c / (self.dims[0] * self.dims[1]),
        ]
    }

    #[inline]
    pub fn index(&self, q: [usize; 3]) -> usize {
        q[0] + self.stride[1] * q[1] + self.stride[2] * q[2]
    }

    /// Offset of the interior along each axis in halo coordinates.
    #[inline]
    fn off(&self, a: usize) -> usize {
        usize::from(a < self.ndim)
    }

    /// Index of interior cell (i, j, k), 0-based.
    #[inline]
    pub fn interior(&self, i: usize, j: usize, k: usize) -> usize {
        self.index([i + self.off(0), j + self.off(1), k + self.off(2)])
    }

    /// Kind that governs cell `c`: its image's kind for a periodic ghost.
    #[inline]
    pub fn eff(&self, c: usize) -> CellKind {
        self.kind[self.image[c] as usize]
    }

    /// Centre of cell `c`.
    pub fn centre(&self, c: usize) -> [f64; 3] {
        let q = self.coords(c);
        let mut x = [0.0; 3];
        for a in 0..3 {
            let i = q[a] as f64 - self.off(a) as f64;
            x[a] = if a < self.ndim {
                self.origin[a] + (i + 0.5) * self.h
            } else {
                self.origin[a] + 0.5 * self.depth
            };
        }
        x
    }

    /// Cell volume ΔV_c: h³ in 3-D, h² × monolayer thickness in 2-D.
    pub fn cell_volume(&self) -> f64 {
        if self.ndim == 2 {
            self.h * self.h * self.depth
        } else {
            self.h * self.h * self.h
        }
    }

    /// Interior cell holding point `x` (None outside the interior).
    pub fn locate(&self, x: [f64; 3]) -> Option<usize> {
        let mut q = [0usize; 3];
        for a in 0..self.ndim {
            let s = ((x[a] - self.origin[a]) / self.h).floor();
            if !(s >= 0.0 && s < self.n[a] as f64) {
                return None;
            }
            q[a] = s as usize + 1;
        }
        Some(self.index(q))
    }

    /// Copy every periodic ghost from its image.
    pub fn sync(&self, field: &mut [f64]) {
        for (c, &im) in self.image.iter().enumerate() {
            if im as usize != c {
                field[c] = field[im as usize];
            }
        }
    }

    /// Every interior cell index, x fastest.
    pub fn interior_cells(&self) -> impl Iterator<Item = usize> + '_ {
        let n = self.n;
        (0..n[2]).flat_map(move |k| {
            (0..n[1]).flat_map(move |j| (0..n[0]).map(move |i| self.interior(i, j, k)))
        })
    }

    /// Halo coordinate along `a` of a cell.
    #[inline]
    pub fn coord(&self, c: usize, a: usize) -> usize {
        self.coords(c)[a]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Aabb;
    use glam::DVec3;

    fn spec(faces: [GasBoundary; 6], cells: [usize; 3]) -> GasSpec {
        GasSpec {
            enabled: true,
            start_time: 0.0,
            origin: DVec3::ZERO,
            cells,
            cell_size: 1e-3,
            faces,
            viscosity: 1.8e-5,
            temperature: 293.0,
            pressure: 101325.0,
            molar_mass: 0.0288,
            blocked: vec![Aabb {
                min: DVec3::new(0.0, 0.0, -1.0),
                max: DVec3::new(1e-3, 1e-3, 1.0),
            }],
            coupling_interval: None,
            punch_wall: None,
        }
    }

    /// Ghosts take their face's kind, corners are corners, blocked cells
    /// are walls, periodic ghosts point at the opposite interior cell.
    #[test]
    fn kinds_and_images() {
        use GasBoundary::*;
        let g = Grid::new(
            &spec([Wall, Wall, Wall, Outflow, Periodic, Periodic], [3, 2, 4]),
            3,
            0.0,
        );
        assert_eq!(g.dims, [5, 4, 6]);
        assert_eq!(g.kind[g.index([0, 1, 1])], CellKind::Wall);
        assert_eq!(g.kind[g.index([1, 3, 1])], CellKind::Outflow);
        assert_eq!(g.kind[g.index([0, 0, 1])], CellKind::Corner);
        assert_eq!(g.kind[g.interior(0, 0, 0)], CellKind::Wall);
        assert_eq!(g.kind[g.interior(1, 0, 0)], CellKind::Fluid);
        let ghost = g.index([2, 1, 0]);
        assert_eq!(g.kind[ghost], CellKind::Periodic);
        assert_eq!(g.image[ghost] as usize, g.interior(1, 0, 3));
        let ghost_hi = g.index([2, 1, 5]);
        assert_eq!(g.image[ghost_hi] as usize, g.interior(1, 0, 0));
        // A z-periodic ghost of the top outflow row is outflow itself.
        assert_eq!(g.kind[g.index([2, 3, 0])], CellKind::Outflow);
        assert_eq!(
            g.locate([1.5e-3, 0.5e-3, 3.5e-3]),
            Some(g.interior(1, 0, 3))
        );
        assert_eq!(g.locate([3.5e-3, 0.5e-3, 0.5e-3]), None);
        assert_eq!(g.interior_cells().count(), 24);
    }

    /// 2-D: no z halo; the cell volume is h² times the monolayer depth.
    #[test]
    fn two_d_layout() {
        use GasBoundary::*;
        let g = Grid::new(
            &spec([Wall, Wall, Wall, Outflow, Wall, Wall], [4, 3, 1]),
            2,
            5e-5,
        );
        assert_eq!(g.dims, [6, 5, 1]);
        assert!((g.cell_volume() - 1e-6 * 5e-5).abs() < 1e-20);
        assert_eq!(g.centre(g.interior(0, 0, 0))[2], 2.5e-5);
    }
}
