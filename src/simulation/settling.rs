//! The settling stage: the bed deposited to rest before t = 0, every wall
//! held at its t = 0 position; then colour bands, the settled bed saved
//! and shared, and the case's own walls for filling.

use super::driver::Driver;
use super::{AnyDim, RunError, bed_key, io};
use crate::case::{Case, SettleSpec};
use crate::dem::dim::{Dim, Vector};
use crate::dem::world::World;
use crate::geometry::wall::Wall;
use crate::output::checkpoint::{self, Checkpoint};
use serde::{Deserialize, Serialize};
use std::fs;

/// Which stage a run is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Stage {
    /// Deposition to rest before t = 0.
    Settling,
    #[default]
    Filling,
}

impl Stage {
    pub fn name(self) -> &'static str {
        match self {
            Stage::Settling => "settling",
            Stage::Filling => "filling",
        }
    }
}

/// How settling went.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SettleReport {
    pub time_s: f64,
    pub steps: u64,
    pub mean_speed_m_s: f64,
    /// The step cap was hit before the bed came to rest.
    pub capped: bool,
    /// The bed came from the shared directory (settled by an earlier run).
    pub reused: bool,
    /// Bulk density and void fraction of the settled bed.
    pub bed: Option<crate::analysis::bed::BedMeasures>,
}

/// The run loop's own checkpoint record: its stage and how settling went.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct RunRecord {
    pub stage: Stage,
    pub settle: Option<SettleReport>,
}

/// Name of [`RunRecord`] in checkpoints.
pub const RUN_RECORD: &str = "run";

impl RunRecord {
    /// The record of a checkpoint (a clear error if it has none).
    pub fn of(ck: &Checkpoint) -> Result<Self, String> {
        ck.get(RUN_RECORD)?
            .ok_or_else(|| format!("checkpoint without its {RUN_RECORD} record"))
    }
}

/// Walls held at their t = 0 positions, none removed (settling); the
/// walls listed in `absent` (`[settle] absent_walls`) are not there at all.
pub(super) fn frozen<V: Vector>(walls: &[Wall<V>], absent: &[usize]) -> Vec<Wall<V>> {
    walls
        .iter()
        .enumerate()
        .map(|(k, w)| Wall {
            velocity: V::ZERO,
            start_time: 0.0,
            stop_time: 1e30,
            remove_at: if absent.contains(&k) {
                f64::NEG_INFINITY
            } else {
                f64::INFINITY
            },
            ..*w
        })
        .collect()
}

/// The case's own walls (with their motions) and a neighbour rebuild, at
/// the start of filling.
pub(super) fn install_filling_walls<D: Dim>(world: &mut World<D>, case: &Case) {
    world.walls = case.walls.iter().map(Wall::from_spec::<D>).collect();
    world.time = 0.0;
    world.step = 0;
    world.neighbours.built = false;
}

/// The settling stage of one session.
pub(super) struct Settling {
    pub spec: SettleSpec,
    pub max_steps: u64,
    /// Steps between two looks at the mean speed.
    pub check: u64,
    pub bar: indicatif::ProgressBar,
}

impl Settling {
    /// At step `step`: `Some((mean speed, capped))` when settling ends
    /// here (the bed at rest, or the step cap reached).
    pub fn ends<D: Dim>(&self, world: &World<D>, step: u64) -> Option<(f64, bool)> {
        if step == 0 || !step.is_multiple_of(self.check) {
            return None;
        }
        let speed = world.mean_speed();
        let rest = speed <= self.spec.rest_speed;
        (rest || step >= self.max_steps).then_some((speed, !rest && step >= self.max_steps))
    }
}

impl<D: Dim + AnyDim> Driver<D> {
    /// End of settling: colour bands, clock back to zero, the filling
    /// walls, and the settled bed saved for this run and for sharing.
    pub(super) fn finish_settling(&mut self, speed: f64, capped: bool) -> Result<(), RunError> {
        let settle = self.case.settle.clone().expect("settling needs [settle]");
        let steps = self.world.step;
        let time = self.world.time;
        if capped {
            self.log.line(&format!(
                "warning: settling stopped at the cap of {time:.4e} s ({steps} steps) with mean speed {speed:.3e} m/s > {:.1e} m/s",
                settle.rest_speed
            ))?;
        } else {
            self.log.line(&format!(
                "settled after {time:.4e} s ({steps} steps): mean speed {speed:.3e} m/s"
            ))?;
        }
        colour_bands(&mut self.world, settle.bands);
        let slab = self
            .case
            .periodic
            .filter(|q| q.axis == 2)
            .map(|q| q.max - q.min);
        let bed = crate::analysis::bed::measure(&self.world.particles, slab);
        if let Some(b) = &bed {
            self.log.line(&format!(
                "settled bed: void fraction {:.4}, bulk density {:.2} kg/m³ ({} particles in the central window)",
                b.void_fraction, b.bulk_density, b.particles_in_window
            ))?;
        }
        self.run.settle = Some(SettleReport {
            time_s: time,
            steps,
            mean_speed_m_s: speed,
            capped,
            reused: false,
            bed,
        });
        install_filling_walls(&mut self.world, &self.case);
        self.run.stage = Stage::Filling;
        self.save_settled_bed()
    }

    /// settled.ckpt in the run directory and, if sharing, in the bed
    /// directory under the bed key.
    fn save_settled_bed(&mut self) -> Result<(), RunError> {
        let mut ck = Checkpoint::new(&self.case_hash, D::wrap(self.world.clone()), 0.0);
        ck.put(RUN_RECORD, &self.run);
        let p = self.dir.join("checkpoints").join("settled.ckpt");
        io(&p, checkpoint::save(&p, &ck))?;
        if let Some(dir) = &self.bed_cache {
            let shared = dir.join(format!("{}.ckpt", bed_key(&self.case)));
            let r = fs::create_dir_all(dir).and_then(|_| checkpoint::save(&shared, &ck));
            match r {
                Ok(()) => self
                    .log
                    .line(&format!("settled bed shared as {}", shared.display()))?,
                Err(e) => self.log.line(&format!(
                    "warning: could not share the settled bed in {}: {e}",
                    dir.display()
                ))?,
            }
        }
        Ok(())
    }
}

/// `bands` horizontal colour bands of equal height over the bed.
fn colour_bands<D: Dim>(world: &mut World<D>, bands: u32) {
    let p = &mut world.particles;
    if bands == 0 || p.is_empty() {
        return;
    }
    let (lo, hi) = p
        .pos
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x.get(1)), b.max(x.get(1)))
        });
    let h = (hi - lo).max(f64::MIN_POSITIVE);
    for (b, x) in p.band.iter_mut().zip(&p.pos) {
        *b = (((x.get(1) - lo) / h * bands as f64) as u32).min(bands - 1);
    }
}
