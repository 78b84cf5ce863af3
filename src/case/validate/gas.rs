//! `[gas]` (grid, faces, blocked boxes, coupling, the suction punch) and
//! the boxes it shares with `[die]`.

use super::check::{AXES, Checked, Checker, fmt_str, fmt_vec};
use crate::case::raw::{RawBox, RawGas, RawGasBoundary};
use crate::case::{Aabb, Dimension, GasBoundary, GasSpec, WallSpec};

impl Checker<'_> {
    pub(super) fn gas(&self, raw: &RawGas) -> Checked<GasSpec> {
        let start_time = self.non_negative("gas.start_time", raw.start_time, "seconds")?;
        let origin = self.vec3("gas.origin", raw.origin)?;
        let mut cells = [0usize; 3];
        for (axis, &n) in raw.cells.iter().enumerate() {
            if n < 1 {
                return Err(self.error(
                    "gas.cells",
                    Some(format!("{:?}", raw.cells)),
                    format!("every count must be >= 1 ({} is {n})", AXES[axis]),
                ));
            }
            cells[axis] = usize::try_from(n).map_err(|_| {
                self.error(
                    "gas.cells",
                    Some(format!("{:?}", raw.cells)),
                    "cell count too large",
                )
            })?;
        }
        if self.dimension == Dimension::Two && cells[2] != 1 {
            return Err(self.error(
                "gas.cells",
                Some(format!("{:?}", raw.cells)),
                "the z count must be 1 in a 2d case",
            ));
        }
        if cells
            .iter()
            .try_fold(1usize, |acc, &n| acc.checked_mul(n))
            .is_none()
        {
            return Err(self.error(
                "gas.cells",
                Some(format!("{:?}", raw.cells)),
                "the total number of cells is too large",
            ));
        }
        let cell_size = self.positive("gas.cell_size", raw.cell_size, "metres")?;
        let faces = [
            raw.x_min, raw.x_max, raw.y_min, raw.y_max, raw.z_min, raw.z_max,
        ];
        const FACE_NAMES: [&str; 6] = ["x_min", "x_max", "y_min", "y_max", "z_min", "z_max"];
        for pair in 0..3 {
            let (lo, hi) = (faces[2 * pair], faces[2 * pair + 1]);
            if (lo == RawGasBoundary::Periodic) != (hi == RawGasBoundary::Periodic) {
                let (bad, other) = if lo == RawGasBoundary::Periodic {
                    (2 * pair + 1, 2 * pair)
                } else {
                    (2 * pair, 2 * pair + 1)
                };
                return Err(self.error(
                    format!("gas.{}", FACE_NAMES[bad]),
                    Some(fmt_str(face_keyword(faces[bad]))),
                    format!(
                        "must be \"periodic\" because gas.{} is: periodic faces come in pairs",
                        FACE_NAMES[other]
                    ),
                ));
            }
        }
        let blocked = raw
            .blocked
            .iter()
            .enumerate()
            .map(|(k, b)| self.aabb(&format!("gas.blocked[{k}]"), b))
            .collect::<Checked<Vec<_>>>()?;
        let coupling_interval = match raw.coupling_interval {
            Some(0) => {
                return Err(self.error(
                    "gas.coupling_interval",
                    Some("0".into()),
                    "must be a whole number of DEM steps >= 1 (leave it out for the automatic choice)",
                ));
            }
            other => other,
        };
        let punch_wall = raw.punch_wall.map(|k| k as usize);
        Ok(GasSpec {
            enabled: raw.enabled,
            start_time,
            origin,
            cells,
            cell_size,
            faces: faces.map(|face| match face {
                RawGasBoundary::Wall => GasBoundary::Wall,
                RawGasBoundary::Outflow => GasBoundary::Outflow,
                RawGasBoundary::Periodic => GasBoundary::Periodic,
            }),
            viscosity: self.positive("gas.viscosity", raw.viscosity, "Pa s")?,
            temperature: self.positive("gas.temperature", raw.temperature, "K")?,
            pressure: self.positive("gas.pressure", raw.pressure, "Pa")?,
            molar_mass: self.positive("gas.molar_mass", raw.molar_mass, "kg/mol")?,
            blocked,
            coupling_interval,
            punch_wall,
        })
    }

    /// `gas.punch_wall` names a horizontal wall that moves only down.
    pub(super) fn punch_wall(&self, k: usize, walls: &[WallSpec]) -> Checked<()> {
        let value = Some(k.to_string());
        let Some(w) = walls.get(k) else {
            return Err(self.error(
                "gas.punch_wall",
                value,
                format!(
                    "must be the 0-based index of one of the {} [[walls]]",
                    walls.len()
                ),
            ));
        };
        if crate::cfd::horizontal_extent(&w.shape).is_none() {
            return Err(self.error(
                "gas.punch_wall",
                value,
                "the punch must be horizontal: a segment with equal end heights, a rectangle \
                 with horizontal edges, or a plane with a vertical normal",
            ));
        }
        if w.velocity.x != 0.0 || w.velocity.z != 0.0 || w.velocity.y >= 0.0 {
            return Err(self.error(
                "gas.punch_wall",
                value,
                format!(
                    "the punch wall must move straight down (velocity [0, -v, 0]); walls[{k}] moves with {:?}",
                    w.velocity.to_array()
                ),
            ));
        }
        Ok(())
    }

    pub(super) fn aabb(&self, field: &str, raw: &RawBox) -> Checked<Aabb> {
        let min = self.vec3(&format!("{field}.min"), raw.min)?;
        let max = self.vec3(&format!("{field}.max"), raw.max)?;
        for axis in 0..3 {
            if min[axis] >= max[axis] {
                return Err(self.error(
                    format!("{field}.max"),
                    Some(fmt_vec(raw.max)),
                    format!(
                        "every component must be > the same component of min (= {}); {} is not",
                        fmt_vec(raw.min),
                        AXES[axis]
                    ),
                ));
            }
        }
        Ok(Aabb { min, max })
    }
}

pub(super) fn face_keyword(face: RawGasBoundary) -> &'static str {
    match face {
        RawGasBoundary::Wall => "wall",
        RawGasBoundary::Outflow => "outflow",
        RawGasBoundary::Periodic => "periodic",
    }
}
