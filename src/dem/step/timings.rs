//! The wall-clock time of each stage of the step, summed over a run (the
//! per-stage table printed at the end of every run).

use serde::{Deserialize, Serialize};
use std::time::Duration;

/// Wall-clock time spent in each stage. The pair stage and the gather
/// run as one pipeline (see [`Stepper::compute_forces`](super::Stepper::compute_forces)); its time is
/// shared between them as their items' own times were. In vacuum, stepped
/// by [`Stepper::step`](super::Stepper::step) or [`Stepper::forces_and_move`](super::Stepper::forces_and_move), the gather moves
/// each particle as soon as it is summed: `gather` then holds the
/// integration too, and `integrate` only the integration's own passes.
#[derive(Debug, Clone, Copy, Default, Serialize, Deserialize)]
pub struct StageTimings {
    pub neighbour: Duration,
    pub pair_forces: Duration,
    pub wall_forces: Duration,
    pub gather: Duration,
    pub gas: Duration,
    pub integrate: Duration,
}

impl StageTimings {
    pub fn rows(&self) -> [(&'static str, Duration); 6] {
        [
            ("neighbour search", self.neighbour),
            ("pair contact forces", self.pair_forces),
            ("wall contact forces", self.wall_forces),
            ("force gather", self.gather),
            ("gas coupling", self.gas),
            ("integration", self.integrate),
        ]
    }
}
