//! The run loop: one loop that walks through the run's stages (settling,
//! then filling), taking a checkpoint at its interval, stopping cleanly
//! when interrupted, and asking the observers once per filling step.

use super::observe::{DieSampler, Frames, GasLog, Look, Observers, Segregation, Trace, steps_for};
use super::settling::{RUN_RECORD, RunRecord, Settling, Stage};
use super::{AnyDim, INTERRUPTED, Log, RunError, RunOptions, RunOutcome, describe_gas, new_gas};
use crate::case::Case;
use crate::dem::dim::Dim;
use crate::dem::step::Stepper;
use crate::dem::world::{StepError, World};
use crate::output::checkpoint::{self, Checkpoint};
use crate::output::manifest::Manifest;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::time::Instant;

/// Why the filling stage ended.
const REASON_END_TIME: &str = "end time reached";
const REASON_COMPLETE: &str = "die filling complete (stop rule)";

pub(super) struct Driver<D: Dim> {
    pub world: World<D>,
    pub stepper: Stepper<D>,
    pub case: Case,
    pub dir: PathBuf,
    pub log: Log,
    pub run: RunRecord,
    pub observers: Observers,
    /// The checkpoint this session resumed from: the observers that begin
    /// with filling take their state from it.
    pub resumed: Option<Checkpoint>,
    pub wall_before: f64,
    pub case_hash: String,
    pub manifest: Manifest,
    pub bed_cache: Option<PathBuf>,
    /// Filling steps of this session run as one pass, and in all.
    pub fused_steps: (u64, u64),
}

/// The filling stage of one session.
pub(super) struct Filling {
    /// The step at which the end time is reached.
    total_steps: u64,
    bar: indicatif::ProgressBar,
}

/// The stage the loop is in.
enum Walk {
    Settling(Settling),
    Filling(Filling),
}

impl Walk {
    fn bar(&self) -> &indicatif::ProgressBar {
        match self {
            Walk::Settling(s) => &s.bar,
            Walk::Filling(f) => &f.bar,
        }
    }
}

/// Where a session starts: its stage and step, and its clock.
struct SessionStart {
    stage: Stage,
    step: u64,
    clock: Instant,
}

impl<D: Dim + AnyDim> Driver<D> {
    /// The trace writer and the die sampler of a new run (`ck: None`) or
    /// of the checkpoint resumed from.
    pub fn observers_from(
        dir: &std::path::Path,
        case: &Case,
        world: &World<D>,
        ck: Option<&Checkpoint>,
    ) -> Result<Observers, RunError> {
        Ok(Observers {
            gas_log: None,
            trace: Trace::open(dir, case, ck)?,
            die: DieSampler::open(dir, case, world, ck)?,
            segregation: None,
            frames: None,
        })
    }

    fn steps_for(&self, interval: f64) -> u64 {
        steps_for(interval, self.world.dt)
    }

    fn progress_bar(&self, opts: &RunOptions, len: u64, what: &str) -> indicatif::ProgressBar {
        if !(opts.progress && std::io::stderr().is_terminal()) {
            return indicatif::ProgressBar::hidden();
        }
        let b = indicatif::ProgressBar::new(len);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg:>9} {elapsed_precise} [{bar:40}] {pos}/{len} steps, eta {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        b.set_message(what.to_string());
        b.set_position(self.world.step);
        b
    }

    pub fn drive(mut self, opts: &RunOptions) -> Result<RunOutcome, RunError> {
        let start = SessionStart {
            stage: self.run.stage,
            step: self.world.step,
            clock: Instant::now(),
        };
        let ckpt_steps = self.steps_for(self.case.output.checkpoint_interval);
        let mut first = true;
        let mut walk = match self.run.stage {
            Stage::Settling => Walk::Settling(self.begin_settling(opts)),
            Stage::Filling => Walk::Filling(self.begin_filling(opts)?),
        };
        let reason = loop {
            let step = self.world.step;
            if first || step.is_multiple_of(ckpt_steps) {
                self.checkpoint(start.clock.elapsed().as_secs_f64())?;
            }
            if let Some(out) = self.interrupted(opts, first, &start, walk.bar())? {
                return Ok(out);
            }
            first = false;
            match &mut walk {
                Walk::Settling(s) => {
                    if let Some((speed, capped)) = s.ends(&self.world, step) {
                        s.bar.finish_and_clear();
                        self.finish_settling(speed, capped)?;
                        walk = Walk::Filling(self.begin_filling(opts)?);
                        continue;
                    }
                    self.forces_and_move(&s.bar)?;
                    if step.is_multiple_of(256) {
                        s.bar.set_position(step);
                    }
                }
                Walk::Filling(f) => {
                    if let Some(reason) = self.fill_step(f, step)? {
                        f.bar.finish_and_clear();
                        break reason;
                    }
                }
            }
        };
        if let Some(frames) = self.observers.frames.take() {
            frames.finish()?;
        }
        let session_wall = start.clock.elapsed().as_secs_f64();
        self.finish(session_wall, start.step, reason)
    }

    fn begin_settling(&self, opts: &RunOptions) -> Settling {
        let spec = self.case.settle.clone().expect("settling needs [settle]");
        let max_steps = self.steps_for(spec.max_time);
        Settling {
            check: self.steps_for(spec.check_interval),
            bar: self.progress_bar(opts, max_steps, "settling"),
            max_steps,
            spec,
        }
    }

    /// The start of filling in this session: the gas (at the fill's
    /// start), and the observers that begin with filling.
    fn begin_filling(&mut self, opts: &RunOptions) -> Result<Filling, RunError> {
        let ck = self.resumed.take();
        let ck = ck.as_ref();
        if self.world.gas.is_none()
            && let Some(spec) = self.case.gas.as_ref().filter(|g| g.enabled)
        {
            let gas = new_gas(&self.case, spec, &self.world);
            self.log.line(&describe_gas(&gas, self.world.dt))?;
            self.world.gas = Some(gas);
        }
        let every = self.steps_for(self.case.output.sample_interval);
        let (w, case, dir) = (&self.world, &self.case, &self.dir);
        let obs = &mut self.observers;
        obs.segregation = Segregation::begin(w, case, every, ck, dir)?;
        obs.gas_log = GasLog::begin(w, case, ck, dir)?;
        obs.frames = Frames::begin(dir, case, w)?;
        let total_steps = (self.case.end_time / self.world.dt - 1e-9).ceil().max(1.0) as u64;
        Ok(Filling {
            total_steps,
            bar: self.progress_bar(opts, total_steps, "filling"),
        })
    }

    /// One filling step; `Some(why)` when it was the last.
    ///
    /// A step in vacuum that no observer looks at, and not the last, is
    /// one pass (`Stepper::forces_and_move`: the same bits). Otherwise the
    /// forces, the gas coupling, the observers (positions and forces at
    /// t) and, unless it is the last, the move.
    fn fill_step(&mut self, f: &Filling, step: u64) -> Result<Option<&'static str>, RunError> {
        let last = step >= f.total_steps;
        self.fused_steps.1 += 1;
        if self.world.gas.is_none() && !last && !self.observers.watching::<D>(step, last) {
            if step.is_multiple_of(256) {
                f.bar.set_position(step);
            }
            self.fused_steps.0 += 1;
            self.forces_and_move(&f.bar)?;
            return Ok(None);
        }
        self.stepper.compute_forces(&mut self.world);
        if let Some(rep) = self.stepper.couple_gas(&mut self.world)
            && let Some(g) = &mut self.observers.gas_log
        {
            g.record(&rep, self.world.time, &mut self.log)?;
        }
        let mut look = Look {
            world: &self.world,
            case: &self.case,
            log: &mut self.log,
            last,
            complete: false,
        };
        self.observers.observe(step, &mut look)?;
        let (last, complete) = (look.last, look.complete);
        if step.is_multiple_of(256) {
            f.bar.set_position(step);
        }
        if last {
            return Ok(Some(if complete {
                REASON_COMPLETE
            } else {
                REASON_END_TIME
            }));
        }
        let r = self.stepper.integrate(&mut self.world);
        self.stepped(r, &f.bar)?;
        Ok(None)
    }

    /// The forces and the move of one step with nothing between them.
    fn forces_and_move(&mut self, bar: &indicatif::ProgressBar) -> Result<(), RunError> {
        let r = self.stepper.forces_and_move(&mut self.world);
        self.stepped(r, bar)
    }

    /// A step's end: its error, if any, logged and returned.
    fn stepped(
        &mut self,
        r: Result<(), StepError>,
        bar: &indicatif::ProgressBar,
    ) -> Result<(), RunError> {
        if let Err(e) = r {
            self.log.line(&format!("error: {e}"))?;
            bar.abandon();
            return Err(e.into());
        }
        Ok(())
    }

    /// Handle Ctrl-C or the test stop: checkpoint and report.
    fn interrupted(
        &mut self,
        opts: &RunOptions,
        first: bool,
        start: &SessionStart,
        bar: &indicatif::ProgressBar,
    ) -> Result<Option<RunOutcome>, RunError> {
        let step = self.world.step;
        let test_stop = opts.stop_after_steps.is_some_and(|s| {
            !first && step >= s && !(self.run.stage == start.stage && step <= start.step)
        });
        if !(INTERRUPTED.load(Ordering::Relaxed) || test_stop) {
            return Ok(None);
        }
        self.checkpoint(start.clock.elapsed().as_secs_f64())?;
        self.log.line(&format!(
            "interrupted while {} at step {step} (t = {:.6e} s); continue with `diefill resume {}`",
            self.run.stage.name(),
            self.world.time,
            self.dir.display()
        ))?;
        bar.abandon();
        Ok(Some(RunOutcome::Interrupted { step }))
    }

    /// The state now, with the run record and every observer's state.
    pub(super) fn snapshot(&mut self, wall_time_s: f64) -> Result<Checkpoint, RunError> {
        let mut ck = Checkpoint::new(&self.case_hash, D::wrap(self.world.clone()), wall_time_s);
        ck.put(RUN_RECORD, &self.run);
        self.observers.save::<D>(&mut ck)?;
        Ok(ck)
    }

    fn checkpoint(&mut self, session_wall: f64) -> Result<(), RunError> {
        let ck = self.snapshot(self.wall_before + session_wall)?;
        let p = self.dir.join("checkpoints").join("latest.ckpt");
        super::io(&p, checkpoint::save(&p, &ck))
    }
}
