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
use crate::output::summary::Summary;

/// Speed of a moving shoe: the x speed of the case's fastest wall moving
/// along −x (the shoe walls), if any.
fn shoe_velocity(case: &Case) -> Option<f64> {
    case.walls
        .iter()
        .map(|w| -w.velocity.x)
        .filter(|v| *v > 0.0)
        .fold(None, |a: Option<f64>, v| Some(a.map_or(v, |a| a.max(v))))
}

/// Files written beside summary.json: (name, text).
type Files = Vec<(String, String)>;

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
        let wall = self.wall_before + session_wall;
        let mut s = self.run_summary(reason, wall);
        let mut files = self.gas_summary(&mut s);
        files.extend(self.fill_summary(&mut s));
        self.log_timings(session_wall, start_step)?;
        let w = &self.world;
        self.log.line(&format!(
            "finished {}: {reason} at t = {:.6e} s after {} filling steps; {} neighbour rebuilds; {:.3e} particle-steps/s",
            now_rfc3339(),
            w.time,
            w.step,
            w.neighbours.rebuilds,
            s.particle_steps_per_s
        ))?;

        let final_ck = self.snapshot(wall)?;
        let p = self.dir.join("checkpoints").join("final.ckpt");
        io(&p, checkpoint::save(&p, &final_ck))?;
        for (name, text) in &files {
            let p = self.dir.join(name);
            io(&p, write_atomic(&p, text.as_bytes()))?;
        }
        let sp = self.dir.join("summary.json");
        io(&sp, write_atomic(&sp, s.to_json().as_bytes()))?;
        self.manifest.end_time = Some(now_rfc3339());
        write_manifest(&self.dir, &self.manifest)?;
        crate::output::plot::write_plots(&self.dir)?;
        io(&self.dir, crate::output::report::write_report(&self.dir))?;
        Ok(RunOutcome::Finished(Box::new(s)))
    }

    /// The keys every run has, and how settling went.
    fn run_summary(&self, reason: &str, wall: f64) -> Summary {
        let w = &self.world;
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
        let mut s = Summary {
            particles: n,
            steps,
            dt_s: w.dt,
            rayleigh_dt_s: w.rayleigh_dt,
            end_time_s: w.time,
            stop_reason: reason.to_string(),
            wall_time_s: wall,
            particle_steps_per_s: if wall > 0.0 {
                n as f64 * (steps + settle_steps) as f64 / wall
            } else {
                0.0
            },
            neighbour_rebuilds: w.neighbours.rebuilds,
            kinetic_energy_j: w.kinetic_energy(),
            mean_speed_m_s: w.mean_speed(),
            state_digest: w.state_digest(),
            ..Summary::default()
        };
        if let Some(st) = &self.run.settle {
            s.settle_time_s = Some(st.time_s);
            s.settle_steps = Some(st.steps);
            s.settle_mean_speed_m_s = Some(st.mean_speed_m_s);
            s.settle_capped = Some(st.capped);
            s.settle_reused = Some(st.reused);
        }
        s
    }

    /// The gas's grid and solver counters, and its profiles file.
    fn gas_summary(&self, s: &mut Summary) -> Files {
        let mut files = vec![];
        let w = &self.world;
        if let Some(gas) = &w.gas {
            let g = &gas.grid;
            s.gas_cells = g.n[0] * g.n[1] * g.n[2];
            s.gas_cell_size_m = Some(g.h);
            s.gas_coupling_interval = Some(gas.interval);
            s.gas_dt_s = Some(gas.interval as f64 * w.dt);
            s.gas_steps = Some(gas.stats.steps);
            s.gas_solver_iterations_mean =
                Some(gas.stats.iterations as f64 / gas.stats.steps.max(1) as f64);
            s.gas_solver_iterations_max = Some(gas.stats.max_iterations);
            s.gas_solver_max_residual = Some(gas.stats.max_residual);
            s.gas_solver_unconverged = Some(gas.stats.unconverged);
            if let Some(t) = self
                .observers
                .gas_log
                .as_ref()
                .and_then(|g| g.profiles_csv())
            {
                files.push(("gas_profiles.csv".into(), t));
            }
        }
        files
    }

    /// The fill's measures (with a die): contents, flow, M*, segregation.
    fn fill_summary(&self, s: &mut Summary) -> Files {
        let (Some(die_box), Some(seg)) = (&self.case.die, &self.observers.segregation) else {
            return vec![];
        };
        let w = &self.world;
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
        summarise(&rec, s)
    }

    /// The session's stage timings and fused steps, in log.txt.
    fn log_timings(&mut self, session_wall: f64, start_step: u64) -> Result<(), RunError> {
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
        self.log.line(&table)
    }
}
