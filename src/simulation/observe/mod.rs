//! Observers: what looks at the world during filling.
//!
//! Each observer (trace writer, die sampler, segregation sampler, frame
//! writer, gas log) says at which steps it looks, looks at the world
//! between a step's forces and its move (positions and forces at t,
//! velocities half a step behind: see [`World::synchronised_velocity`]),
//! and keeps its own state for checkpoints, in the manner of LAMMPS'
//! fixes with their `nevery` and restart records. The run loop asks the
//! observers once per step; a step that none of them looks at, with no
//! gas to couple and not the last, runs as one pass (forces and move
//! fused, the same bits: `Stepper::forces_and_move`).

mod die;
mod frames;
mod gas_log;
mod segregation;
mod trace;

pub(super) use die::DieSampler;
pub(super) use frames::Frames;
pub(super) use gas_log::GasLog;
pub(super) use segregation::Segregation;
pub(super) use trace::Trace;

use super::{Log, RunError};
use crate::case::Case;
use crate::dem::dim::Dim;
use crate::dem::world::World;
use crate::output::checkpoint::Checkpoint;
use std::path::Path;

/// What an observer sees of one step.
pub(super) struct Look<'a, D: Dim> {
    pub world: &'a World<D>,
    pub case: &'a Case,
    pub log: &'a mut Log,
    /// The fill's last step: the end time, or a step at which an earlier
    /// observer found the die complete (for the observers after it).
    pub last: bool,
    /// Set by the die sampler when the stop rule holds.
    pub complete: bool,
}

/// One thing that looks at the filling.
pub(super) trait Observer<D: Dim> {
    /// Whether it looks at fill step `step` (`last`: the fill's last step).
    fn due(&self, step: u64, last: bool) -> bool;
    /// Look at the world at this step.
    fn observe(&mut self, look: &mut Look<'_, D>) -> Result<(), RunError>;
    /// Put its state into a checkpoint, its files synced first.
    fn save(&mut self, ck: &mut Checkpoint) -> Result<(), RunError>;
}

/// Every observer of a run, in the order in which they look at a step.
/// The trace writer and the die sampler exist from the start of the run
/// (their files do); the others from the start of filling.
pub(super) struct Observers {
    pub gas_log: Option<GasLog>,
    pub trace: Trace,
    pub die: Option<DieSampler>,
    pub segregation: Option<Segregation>,
    pub frames: Option<Frames>,
}

impl Observers {
    /// The observers in their order.
    fn each<D: Dim>(&mut self) -> [Option<&mut dyn Observer<D>>; 5] {
        [
            self.gas_log.as_mut().map(|o| o as &mut dyn Observer<D>),
            Some(&mut self.trace as &mut dyn Observer<D>),
            self.die.as_mut().map(|o| o as &mut dyn Observer<D>),
            self.segregation.as_mut().map(|o| o as &mut dyn Observer<D>),
            self.frames.as_mut().map(|o| o as &mut dyn Observer<D>),
        ]
    }

    /// Whether any observer looks at fill step `step`.
    pub fn watching<D: Dim>(&mut self, step: u64, last: bool) -> bool {
        self.each::<D>()
            .into_iter()
            .flatten()
            .any(|o| o.due(step, last))
    }

    /// Let each observer that is due look at the step, in order.
    pub fn observe<D: Dim>(&mut self, step: u64, look: &mut Look<'_, D>) -> Result<(), RunError> {
        for o in self.each::<D>().into_iter().flatten() {
            if o.due(step, look.last) {
                o.observe(look)?;
            }
        }
        Ok(())
    }

    /// Put every observer's state into a checkpoint.
    pub fn save<D: Dim>(&mut self, ck: &mut Checkpoint) -> Result<(), RunError> {
        for o in self.each::<D>().into_iter().flatten() {
            o.save(ck)?;
        }
        Ok(())
    }
}

/// Steps between two looks for an interval in seconds (at least one).
pub(super) fn steps_for(interval: f64, dt: f64) -> u64 {
    ((interval / dt).round() as u64).max(1)
}

/// A checkpoint record of an observer, or a clear error when it does not
/// decode.
pub(super) fn restored<T: serde::de::DeserializeOwned>(
    ck: Option<&Checkpoint>,
    name: &str,
    dir: &Path,
) -> Result<Option<T>, RunError> {
    match ck {
        None => Ok(None),
        Some(ck) => ck.get(name).map_err(|e| RunError::Resume(dir.into(), e)),
    }
}
