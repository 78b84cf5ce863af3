//! The stages around filling: `[settle]` (the settling stage before t = 0)
//! and `[stop]` (the early-stop rule).

use super::check::{Checked, Checker};
use crate::case::raw::{RawSettle, RawStop};
use crate::case::{SettleSpec, StopSpec};

impl Checker<'_> {
    pub(super) fn settle(&self, r: &RawSettle, walls: usize) -> Checked<SettleSpec> {
        let rest_speed = self.positive("settle.rest_speed", r.rest_speed, "m/s")?;
        let max_time = self.positive("settle.max_time", r.max_time, "seconds")?;
        let check_interval = self.positive("settle.check_interval", r.check_interval, "seconds")?;
        let mut absent_walls = Vec::with_capacity(r.absent_walls.len());
        for (k, &w) in r.absent_walls.iter().enumerate() {
            match usize::try_from(w) {
                Ok(i) if i < walls && !absent_walls.contains(&i) => absent_walls.push(i),
                _ => {
                    return Err(self.error(
                        format!("settle.absent_walls[{k}]"),
                        Some(w.to_string()),
                        format!(
                            "must be a 0-based index of one of the {walls} [[walls]], each listed once"
                        ),
                    ));
                }
            }
        }
        Ok(SettleSpec {
            rest_speed,
            max_time,
            check_interval,
            bands: r.bands,
            absent_walls,
        })
    }

    pub(super) fn stop(&self, r: &RawStop, has_die: bool) -> Checked<StopSpec> {
        if !has_die {
            return Err(self.error(
                "stop",
                None,
                "an early-stop rule watches the die: add a [die] box or remove [stop]",
            ));
        }
        let not_before = self.finite("stop.not_before", r.not_before)?;
        let window = self.positive("stop.window", r.window, "seconds")?;
        let die_rest_speed = self.positive("stop.die_rest_speed", r.die_rest_speed, "m/s")?;
        Ok(StopSpec {
            not_before,
            window,
            die_rest_speed,
        })
    }
}
