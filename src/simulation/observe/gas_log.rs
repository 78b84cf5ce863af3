//! The gas log: a log.txt line fifty times over the fill (pressure solver
//! iterations and residuals since the last line, gas mass, pressure
//! range) and a die centre-line profile of p − p0, u_y and ε
//! (gas_profiles.csv).

use super::{Look, Observer, restored, steps_for};
use crate::case::Case;
use crate::cfd::grid::CellKind;
use crate::cfd::solver::StepReport;
use crate::dem::dim::Dim;
use crate::dem::world::World;
use crate::output::checkpoint::Checkpoint;
use crate::output::csv::num;
use crate::simulation::{Log, RunError};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

const NAME: &str = "gas log";

/// What a checkpoint keeps of the gas log.
#[derive(Serialize, Deserialize, Default)]
struct State {
    /// Die centre-line gas profiles: (time, y, p − p0, u_y, ε) rows.
    profiles: Vec<[f64; 5]>,
    /// Gas solver counters since the last log line: (gas steps, CG
    /// iterations, max iterations, max residual).
    window: (u64, u64, u32, f64),
}

pub(in crate::simulation) struct GasLog {
    state: State,
    every: u64,
}

impl GasLog {
    /// At the start of filling; `None` in vacuum.
    pub fn begin<D: Dim>(
        world: &World<D>,
        case: &Case,
        ck: Option<&Checkpoint>,
        dir: &Path,
    ) -> Result<Option<Self>, RunError> {
        if world.gas.is_none() {
            return Ok(None);
        }
        Ok(Some(GasLog {
            state: restored(ck, NAME, dir)?.unwrap_or_default(),
            every: steps_for(case.end_time / 50.0, world.dt),
        }))
    }

    /// Count a gas step's pressure solve; warn of one not converged.
    pub fn record(&mut self, rep: &StepReport, time: f64, log: &mut Log) -> Result<(), RunError> {
        let gw = &mut self.state.window;
        gw.0 += 1;
        gw.1 += u64::from(rep.solve.iterations);
        gw.2 = gw.2.max(rep.solve.iterations);
        gw.3 = gw.3.max(rep.solve.residual);
        if !rep.solve.converged {
            log.line(&format!(
                "warning: gas pressure solve not converged at t = {time:.6e} s: residual {:.3e} after {} iterations",
                rep.solve.residual, rep.solve.iterations
            ))?;
        }
        Ok(())
    }

    /// gas_profiles.csv, if any profile was taken.
    pub fn profiles_csv(&self) -> Option<String> {
        if self.state.profiles.is_empty() {
            return None;
        }
        let mut t = String::from("time_s,y_m,p_minus_p0_pa,uy_m_s,void_fraction\n");
        for r in &self.state.profiles {
            let _ = writeln!(
                t,
                "{},{},{},{},{}",
                num(r[0]),
                num(r[1]),
                num(r[2]),
                num(r[3]),
                num(r[4])
            );
        }
        Some(t)
    }
}

impl<D: Dim> Observer<D> for GasLog {
    fn due(&self, step: u64, last: bool) -> bool {
        step.is_multiple_of(self.every) || last
    }

    fn observe(&mut self, look: &mut Look<'_, D>) -> Result<(), RunError> {
        let Some(gas) = &look.world.gas else {
            return Ok(());
        };
        if !gas.started {
            return Ok(());
        }
        let (n, its, max_its, res) = std::mem::take(&mut self.state.window);
        let g = &gas.grid;
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for c in g.interior_cells() {
            if g.kind[c] == CellKind::Fluid {
                lo = lo.min(gas.p[c]);
                hi = hi.max(gas.p[c]);
            }
        }
        let p0 = gas.props.p0;
        look.log.line(&format!(
            "gas t = {:.6e} s: {n} gas steps, CG iterations mean {:.1} max {max_its}, max residual {res:.3e}; \
             p - p0 in [{:.3}, {:.3}] Pa; gas mass {:.9e} kg, outflow so far {:.3e} kg",
            look.world.time,
            if n > 0 { its as f64 / n as f64 } else { 0.0 },
            lo - p0,
            hi - p0,
            gas.mass(),
            gas.stats.outflow_mass,
        ))?;
        if let Some(die) = &look.case.die {
            let t = look.world.time;
            let x = [
                0.5 * (die.min.x + die.max.x),
                0.0,
                if g.ndim == 3 {
                    0.5 * (die.min.z.max(g.origin[2])
                        + die.max.z.min(g.origin[2] + g.n[2] as f64 * g.h))
                } else {
                    g.origin[2]
                },
            ];
            for j in 0..g.n[1] {
                let y = g.origin[1] + (j as f64 + 0.5) * g.h;
                if let Some(c) = g.locate([x[0], y, x[2]])
                    && g.kind[c] == CellKind::Fluid
                {
                    let u = gas.cell_velocity(c);
                    self.state
                        .profiles
                        .push([t, y, gas.p[c] - p0, u[1], gas.eps[c]]);
                }
            }
        }
        Ok(())
    }

    fn save(&mut self, ck: &mut Checkpoint) -> Result<(), RunError> {
        ck.put(NAME, &self.state);
        Ok(())
    }
}
