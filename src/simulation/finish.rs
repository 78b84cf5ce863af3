//! The end of a run: summary.json, the analysis files, the final
//! checkpoint, the plots and the report.

use super::driver::Driver;
use super::{AnyDim, RunError, RunOutcome, io, write_manifest};
use crate::analysis::report::{AnalysisConfig, FillRecord, summarise, views_from};
use crate::case::{Case, Dimension};
use crate::dem::dim::{Dim, Vector};
use crate::output::atomic::write_atomic;
use crate::output::checkpoint;
use crate::output::manifest::now_rfc3339;
use serde_json::{Map, Value, json};

/// Speed of a moving shoe: the x speed of the case's fastest wall moving
/// along −x (the shoe walls), if any.
fn shoe_velocity(case: &Case) -> Option<f64> {
    case.walls
        .iter()
        .map(|w| -w.velocity.x)
        .filter(|v| *v > 0.0)
        .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))))
}

impl<D: Dim + AnyDim> Driver<D> {
    pub(super) fn finish(
        mut self,
        session_wall: f64,
        start_step: u64,
        reason: &str,
    ) -> Result<RunOutcome, RunError> {
        self.observers.trace.close()?;
        if let Some(d) = &mut self.observers.die {
            d.close()?;
        }
        let w = &self.world;
        let wall = self.wall_before + session_wall;
        let n = w.particles.len();
        let steps = w.step;
        // Settling steps count towards this run's throughput only when
        // this run did the settling.
        let settle_steps = self
            .run
            .settle
            .filter(|s| !s.reused)
            .map(|s| s.steps)
            .unwrap_or(0);
        let mut s = Map::new();
        s.insert("particles".into(), json!(n));
        s.insert("steps".into(), json!(steps));
        s.insert("dt_s".into(), json!(w.dt));
        s.insert("rayleigh_dt_s".into(), json!(w.rayleigh_dt));
        s.insert("end_time_s".into(), json!(w.time));
        s.insert("stop_reason".into(), json!(reason));
        s.insert("wall_time_s".into(), json!(wall));
        s.insert(
            "particle_steps_per_s".into(),
            json!(if wall > 0.0 {
                n as f64 * (steps + settle_steps) as f64 / wall
            } else {
                0.0
            }),
        );
        s.insert("neighbour_rebuilds".into(), json!(w.neighbours.rebuilds));
        s.insert("kinetic_energy_j".into(), json!(w.kinetic_energy()));
        s.insert("mean_speed_m_s".into(), json!(w.mean_speed()));
        s.insert("state_digest".into(), json!(w.state_digest()));
        if let Some(st) = &self.run.settle {
            s.insert("settle_time_s".into(), json!(st.time_s));
            s.insert("settle_steps".into(), json!(st.steps));
            s.insert("settle_mean_speed_m_s".into(), json!(st.mean_speed_m_s));
            s.insert("settle_capped".into(), json!(st.capped));
            s.insert("settle_reused".into(), json!(st.reused));
        }
        let mut files: Vec<(String, String)> = vec![];
        if let Some(gas) = &w.gas {
            let g = &gas.grid;
            s.insert("gas_cells".into(), json!(g.n[0] * g.n[1] * g.n[2]));
            s.insert("gas_cell_size_m".into(), json!(g.h));
            s.insert("gas_coupling_interval".into(), json!(gas.interval));
            s.insert("gas_dt_s".into(), json!(gas.interval as f64 * w.dt));
            s.insert("gas_steps".into(), json!(gas.stats.steps));
            s.insert(
                "gas_solver_iterations_mean".into(),
                json!(gas.stats.iterations as f64 / gas.stats.steps.max(1) as f64),
            );
            s.insert(
                "gas_solver_iterations_max".into(),
                json!(gas.stats.max_iterations),
            );
            s.insert(
                "gas_solver_max_residual".into(),
                json!(gas.stats.max_residual),
            );
            s.insert(
                "gas_solver_unconverged".into(),
                json!(gas.stats.unconverged),
            );
            if let Some(t) = self
                .observers
                .gas_log
                .as_ref()
                .and_then(|g| g.profiles_csv())
            {
                files.push(("gas_profiles.csv".into(), t));
            }
        } else {
            s.insert("gas_cells".into(), json!(0));
        }
        if let (Some(die_box), Some(seg)) = (&self.case.die, &self.observers.segregation) {
            let mut views = vec![];
            views_from(&w.particles, &mut views);
            let cfg = AnalysisConfig::default();
            let rec = FillRecord {
                species: &self.case.species,
                die: *die_box,
                dimension_2d: self.case.dimension == Dimension::Two,
                periodic_z: self.case.periodic.is_some_and(|q| q.axis == 2),
                gravity: w.gravity.length(),
                gas: self.case.gas.as_ref().filter(|g| g.enabled).map(|g| {
                    (
                        crate::analysis::air_sensitivity::gas_density(
                            g.pressure,
                            g.molar_mass,
                            g.temperature,
                        ),
                        g.viscosity,
                    )
                }),
                bed: self.run.settle.as_ref().and_then(|st| st.bed.as_ref()),
                initial: seg.initial(),
                final_state: &views,
                samples: self
                    .observers
                    .die
                    .as_ref()
                    .map_or(&[][..], |d| d.species_samples()),
                shoe_velocity: shoe_velocity(&self.case),
                concentration: seg.concentration(),
                config: &cfg,
            };
            let (m, f) = summarise(&rec);
            s.extend(m);
            files.extend(f);
        }
        let summary = Value::Object(s);

        let mut table = String::from("stage timings (this session):\n");
        let t = self.stepper.timings;
        let total: f64 = t.rows().iter().map(|r| r.1.as_secs_f64()).sum();
        for (name, d) in t.rows() {
            table.push_str(&format!(
                "  {name:<22} {:>10.3} s {:>6.1} %\n",
                d.as_secs_f64(),
                100.0 * d.as_secs_f64() / total.max(1e-12)
            ));
        }
        table.push_str(&format!(
            "  {:<22} {:>10.3} s (from step {start_step})",
            "session wall time", session_wall
        ));
        table.push_str(&format!(
            "\n  {:<22} {:>10} of {} (forces and move in one pass)",
            "filling steps fused", self.fused_steps.0, self.fused_steps.1
        ));
        self.log.line(&table)?;
        self.log.line(&format!(
            "finished {}: {reason} at t = {:.6e} s after {steps} filling steps; {} neighbour rebuilds; {:.3e} particle-steps/s",
            now_rfc3339(),
            w.time,
            w.neighbours.rebuilds,
            summary["particle_steps_per_s"].as_f64().unwrap_or(0.0)
        ))?;

        let final_ck = self.snapshot(wall)?;
        let p = self.dir.join("checkpoints").join("final.ckpt");
        io(&p, checkpoint::save(&p, &final_ck))?;
        for (name, text) in &files {
            let p = self.dir.join(name);
            io(&p, write_atomic(&p, text.as_bytes()))?;
        }
        let sp = self.dir.join("summary.json");
        io(
            &sp,
            write_atomic(
                &sp,
                serde_json::to_string_pretty(&summary)
                    .expect("summary serialises")
                    .as_bytes(),
            ),
        )?;
        self.manifest.end_time = Some(now_rfc3339());
        write_manifest(&self.dir, &self.manifest)?;
        crate::output::plot::write_plots(&self.dir)?;
        io(&self.dir, crate::output::report::write_report(&self.dir))?;
        Ok(RunOutcome::Finished(summary))
    }
}
