//! `[output]`: traced particles and the intervals of samples,
//! checkpoints and snapshots.

use super::check::{Checked, Checker};
use crate::case::raw::RawOutput;
use crate::case::{OutputSpec, ParticleSpec};
use std::collections::HashMap;

impl Checker<'_> {
    pub(super) fn output(
        &self,
        raw: &RawOutput,
        end_time: f64,
        particles: &[ParticleSpec],
    ) -> Checked<OutputSpec> {
        if !raw.trace.is_empty() {
            let ids: HashMap<u64, ()> = particles.iter().map(|p| (p.id, ())).collect();
            let mut traced: HashMap<u64, usize> = HashMap::with_capacity(raw.trace.len());
            for (k, &id) in raw.trace.iter().enumerate() {
                let field = format!("output.trace[{k}]");
                if !ids.contains_key(&id) {
                    return Err(self.error(
                        &field,
                        Some(id.to_string()),
                        "no particle has this id; trace lists ids of [[particles]] entries",
                    ));
                }
                if let Some(first) = traced.insert(id, k) {
                    return Err(self.error(
                        &field,
                        Some(id.to_string()),
                        format!("already listed as output.trace[{first}]; list each id once"),
                    ));
                }
            }
        }
        if raw.trace_interval < 1 {
            return Err(self.error(
                "output.trace_interval",
                Some(raw.trace_interval.to_string()),
                "must be >= 1 (steps between trace rows)",
            ));
        }
        let checkpoint_interval = match raw.checkpoint_interval {
            Some(v) => self.positive("output.checkpoint_interval", v, "seconds")?,
            None => end_time / 10.0,
        };
        Ok(OutputSpec {
            trace: raw.trace.clone(),
            trace_interval: raw.trace_interval,
            sample_interval: self.positive(
                "output.sample_interval",
                raw.sample_interval,
                "seconds",
            )?,
            checkpoint_interval,
            snapshot_interval: self.non_negative(
                "output.snapshot_interval",
                raw.snapshot_interval,
                "seconds; 0 = no snapshots",
            )?,
            vtk: raw.vtk,
        })
    }
}
