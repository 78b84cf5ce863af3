//! The stepper, which advances a [`World`]: it owns only scratch memory
//! and per-stage timers, and its stages are written out in order
//! (rapier's `PhysicsPipeline`), one file each:
//!
//! 1. neighbour update, if the Verlet skin is exceeded
//!    (`neighbour_update.rs`),
//! 2. particle–wall contact forces, one slot per candidate, in parallel
//!    (`wall.rs`),
//! 3. particle–particle contact forces, one slot per candidate pair, in
//!    parallel (`pair.rs`), and
//! 4. gather: each particle sums its slots in a fixed (key) order
//!    (`gather.rs`); 3 and 4 alternate band by band over the pair list as
//!    one pipeline (see `Bands` in [`crate::dem::par`]),
//! 5. gas coupling every n steps ([`crate::cfd`]): void fraction, gas
//!    step, fluid–particle forces,
//! 6. (observers look at the world here: positions and forces at time t)
//! 7. leapfrog integration (docs/spec/physics.md §1, Eq. 2.3–2.4; `integrate.rs`),
//!    in vacuum fused into the gather.
//!
//! Each stage is timed ([`StageTimings`]). Because every contact is
//! computed once into its own slot and each particle sums its slots in an
//! order that depends only on the global ids, the result is bitwise
//! identical for any number of threads.

mod batch;
mod gather;
mod integrate;
mod neighbour_update;
mod pair;
mod timings;
mod wall;

#[cfg(test)]
mod tests;

pub use timings::StageTimings;

use crate::cfd::solver::StepReport;
use crate::dem::buffers::reserve_total;
use crate::dem::dim::Dim;
use crate::dem::neighbour::NeighbourList;
use crate::dem::par::{BandProgress, Bands, Listing, PARALLEL_MIN, Pipeline, SharedSlice, Team};
use crate::dem::particles::Particles;
use crate::dem::world::{StepError, World};
use gather::{GATHER_RUN, Gather};
use integrate::{FusedMove, Leapfrog, Moves, leapfrog, moved};
use neighbour_update::update_lists;
use pair::{BAND_PAIRS, Makeup, Motion, PairSlot, PairStage, PairTasks, TASK_PAIRS};
use std::sync::atomic::{AtomicBool, AtomicU64};
use std::time::Instant;
use wall::{WallSlot, WallStage};

/// The stepper's team, started with the current rayon pool's thread
/// count at its first use.
fn team_of(team: &mut Option<Team>) -> &Team {
    team.get_or_insert_with(|| Team::new(rayon::current_num_threads()))
}

/// What the band plan reads of the lists `nl`.
fn listing<D: Dim>(nl: &NeighbourList<D>) -> Listing<'_, impl Fn(usize) -> usize + '_> {
    Listing {
        generation: nl.generation(),
        pairs: nl.pairs.len(),
        lower: |k: usize| nl.pairs[k].first.min(nl.pairs[k].second) as usize,
        adjacency: &nl.adjacency,
        adj_offsets: &nl.adj_offsets,
    }
}

/// The particle arrays the pair stage and the gather write during a step,
/// moved out of the world (no copy) and back: the sums go into `force`
/// and `torque` while the pair stage of the next band reads the
/// particles, and the pipeline may move each band's particles while
/// later bands' pair tasks read theirs.
struct Written<D: Dim> {
    force: Vec<D::V>,
    torque: Vec<D::A>,
    pos: Vec<D::V>,
    vel: Vec<D::V>,
    omega: Vec<D::A>,
}

impl<D: Dim> Written<D> {
    fn take(p: &mut Particles<D>) -> Self {
        Written {
            force: std::mem::take(&mut p.force),
            torque: std::mem::take(&mut p.torque),
            pos: std::mem::take(&mut p.pos),
            vel: std::mem::take(&mut p.vel),
            omega: std::mem::take(&mut p.omega),
        }
    }

    fn put_back(self, p: &mut Particles<D>) {
        (p.force, p.torque) = (self.force, self.torque);
        (p.pos, p.vel, p.omega) = (self.pos, self.vel, self.omega);
    }
}

/// Advances a [`World`]; owns only scratch memory and timers.
#[derive(Debug)]
pub struct Stepper<D: Dim> {
    /// The slot ring (see [`Bands`]).
    pair_slots: Vec<PairSlot<D>>,
    /// Few listed pairs touch (under 1 in 8 at the last step, as in a
    /// flowing or falling powder): the pair stage writes no slot for a
    /// pair that is apart, and the gather passes over the pairs whose bit
    /// in [`PairHistories::live`] is clear (a pair has a record exactly
    /// when the stage wrote its slot), a branch that is then well predicted. Otherwise every
    /// slot is written and read (in a dense bed that branch would often be
    /// mispredicted). Both give the same bits: a sum that starts at +0.0
    /// is never −0.0 (round to nearest gives −0.0 only for −0.0 + −0.0),
    /// and x + ±0.0 = x for every other x.
    sparse: bool,
    /// A mode held at every step whatever the share (set by tests, which
    /// check that the two modes give the same bits).
    forced_mode: Option<bool>,
    /// In the sparse mode, one bit per particle: set when any of its pairs
    /// has a slot this step. The gather reads no adjacency row of a
    /// particle whose bit is clear.
    touched: Vec<AtomicU64>,
    /// The bands of the pair stage and the gather, and the slot ring.
    bands: Bands,
    /// Each band's items done in the current step.
    progress: Vec<BandProgress>,
    makeup: Makeup,
    /// What the last move found. Between steps the positions are the
    /// stepper's: code that moves particles itself between two steps of
    /// one stepper calls [`Stepper::forget_moves`].
    moves: Option<Moves>,
    wall_slots: Vec<WallSlot<D>>,
    /// The threads of the step's parallel loops (see [`Team`]), started
    /// at the first step with the current rayon pool's thread count.
    team: Option<Team>,
    pub timings: StageTimings,
}

impl<D: Dim> Default for Stepper<D> {
    fn default() -> Self {
        Self::new()
    }
}

impl<D: Dim> Stepper<D> {
    pub fn new() -> Self {
        Stepper {
            pair_slots: vec![],
            sparse: false,
            forced_mode: None,
            touched: vec![],
            bands: Bands::new(BAND_PAIRS, TASK_PAIRS, GATHER_RUN),
            progress: vec![],
            makeup: Makeup::default(),
            moves: None,
            wall_slots: vec![],
            team: None,
            timings: StageTimings::default(),
        }
    }

    /// Use the sparse (`true`) or the dense pair mode at every step from
    /// the next one on, whatever the share of touching pairs.
    #[cfg(test)]
    pub(crate) fn force_mode(&mut self, sparse: bool) {
        self.forced_mode = Some(sparse);
        self.sparse = sparse;
    }

    /// Run the pair stage in bands of `pairs` pairs (a power of two and a
    /// multiple of [`TASK_PAIRS`]) from the next step on.
    #[cfg(test)]
    pub(crate) fn set_band_pairs(&mut self, pairs: usize) {
        self.bands = Bands::new(pairs, TASK_PAIRS, GATHER_RUN);
    }

    /// Stages 1–4: contact forces at the current time into
    /// `particles.force` / `particles.torque`.
    ///
    /// The pair stage and the gather run band by band (see `Bands` in
    /// [`crate::dem::par`]): the
    /// pairs of one band, then the sums of the particles that band
    /// completes, which read slots written moments before; on more than
    /// one thread as a pipeline, a band's sums after the next band's
    /// pairs, with no barrier between bands. Each slot and each sum is the
    /// same as in one pass over all pairs and then all particles, so the
    /// bits do not depend on the bands, their order or the threads.
    pub fn compute_forces(&mut self, w: &mut World<D>) {
        self.forces(w, None);
    }

    /// Stages 1–4 and 6 with nothing between them (no gas coupling, no
    /// observer): the same bits as [`compute_forces`](Self::compute_forces)
    /// then [`integrate`](Self::integrate). In vacuum as one pipeline:
    /// the gather moves each particle as soon as it has summed its force,
    /// which is then still in registers (no pair of a later band reads a
    /// particle of an earlier one, see `Bands`), instead of in a pass of
    /// its own over every particle, which at 195,000 particles streams
    /// 40 MB a step from memory. With gas, the two stages one after the
    /// other.
    pub fn forces_and_move(&mut self, w: &mut World<D>) -> Result<(), StepError> {
        if w.gas.is_some() {
            self.compute_forces(w);
            return self.integrate(w);
        }
        let bad = self.forces(w, Some(Leapfrog::of(w)));
        moved(w, bad)
    }

    /// The pipeline of stages 1–4, with `step` also stage 6's move (in
    /// vacuum: the fluid force is not added); returns whether a moved
    /// particle's state is then not finite.
    fn forces(&mut self, w: &mut World<D>, step: Option<Leapfrog<D>>) -> bool {
        let clock = Instant::now();
        let team = team_of(&mut self.team);
        update_lists(team, w, self.moves.take());
        let lag = team.threads() > 1;
        self.fit_scratch(&w.neighbours, w.particles.len(), lag);
        let c1 = Instant::now();
        self.timings.neighbour += c1 - clock;
        self.wall_forces(w);
        let c2 = Instant::now();
        self.timings.wall_forces += c2 - c1;
        self.pairs_and_gather(w, step)
    }

    /// The bands planned for the lists `nl` of `n` particles (if not
    /// already), and the ring, the wall slots and the touched bits sized
    /// for them.
    fn fit_scratch(&mut self, nl: &NeighbourList<D>, n: usize, lag: bool) {
        if !self.bands.fits(nl.generation(), nl.pairs.len(), n, lag) {
            self.bands.plan(listing(nl), n, lag);
        }
        let ring = self.bands.slots;
        reserve_total(&mut self.pair_slots, ring);
        reserve_total(&mut self.wall_slots, nl.walls.len());
        self.pair_slots.resize(ring, PairSlot::default());
        self.wall_slots.resize(nl.walls.len(), WallSlot::default());
        let words = n.div_ceil(64);
        reserve_total(&mut self.touched, words);
        self.touched.resize_with(words, AtomicU64::default);
    }

    /// Stage 2 into the wall slots.
    fn wall_forces(&mut self, w: &mut World<D>) {
        let team = team_of(&mut self.team);
        let (t, dt) = (w.time, w.dt);
        let nl = &mut w.neighbours;
        let walls = WallStage {
            p: &w.particles,
            table: &w.table,
            walls: &w.walls,
            t,
            t_mid: t - 0.5 * dt,
            dt,
            inv_dt: 1.0 / dt,
        };
        walls.run(team, &nl.walls, &mut nl.wall_hist, &mut self.wall_slots);
    }

    /// Stages 3 and 4 as one pipeline (see [`Bands`]) into
    /// `particles.force` / `particles.torque`, with `step` also stage 6's
    /// move; returns whether a moved particle's state is then not finite.
    fn pairs_and_gather(&mut self, w: &mut World<D>, step: Option<Leapfrog<D>>) -> bool {
        let team = team_of(&mut self.team);
        let (dt, inv_dt) = (w.dt, 1.0 / w.dt);
        let reach = w.neighbours.reach(&w.periodic);
        let sparse = self.sparse;
        let mut written = Written::take(&mut w.particles);
        let (p, nl) = (&w.particles, &mut w.neighbours);
        let owned = p.owned;
        // One particle material (the common case): one set of pair
        // constants, looked up once rather than per pair.
        let makeup = self.makeup.of(nl, p);
        let uniform = makeup
            .material
            .map(|m| w.table.particle_particle(m as usize, m as usize));
        // One size and density (a monodisperse powder; independent of the
        // materials): R* and m* are the same for every pair, formed once
        // per task rather than once per contact.
        let body = makeup.body;
        if sparse {
            for word in &mut self.touched {
                *word.get_mut() = 0;
            }
        }
        let stage = PairStage {
            p,
            table: &w.table,
            periodic: &w.periodic,
            uniform,
            body,
            touched: &self.touched[..],
            dt,
            inv_dt,
        };
        let mask = self.bands.mask;
        let (live_all, records_all) = nl.pair_hist.parts_mut();
        let live = SharedSlice::new(live_all);
        let slots = SharedSlice::new(&mut self.pair_slots[..]);
        let fused = FusedMove {
            step,
            pos: SharedSlice::new(&mut written.pos[..]),
            vel: SharedSlice::new(&mut written.vel[..]),
            omega: SharedSlice::new(&mut written.omega[..]),
            inv_mass: &p.inv_mass,
            inv_inertia: &p.inv_inertia,
            // After this step's rebuild, if any: the lists are built, for
            // every particle.
            ref_pos: &nl.ref_pos,
            owned,
        };
        debug_assert_eq!(fused.ref_pos.len(), p.len());
        // SAFETY: (par 4c) a pair task reads the particles of its band's
        // pairs, which all lie at or after the band's first particle
        // (`Bands`), while the sums that run meanwhile, of earlier bands,
        // move only particles before it; the sums of its own band and
        // later ones wait for it. Without `step`, nothing writes them.
        let motion = unsafe {
            Motion {
                pos: fused.pos.column(),
                vel: fused.vel.column(),
                omega: fused.omega.column(),
            }
        };
        let tasks = PairTasks {
            stage,
            pairs: &nl.pairs,
            records: SharedSlice::new(records_all),
            slots: &slots,
            mask,
            live: &live,
            batch_constants: uniform.filter(|pc| !pc.adhesive()),
            sparse,
            motion,
        };
        let sums = Gather {
            forces: SharedSlice::new(&mut written.force[..]),
            torques: SharedSlice::new(&mut written.torque[..]),
            slots: &slots,
            mask,
            live: &live,
            sparse,
            touched: &self.touched[..],
            radius: &p.radius,
            adjacency: &nl.adjacency,
            adj_offsets: &nl.adj_offsets,
            wall_offsets: &nl.wall_offsets,
            wall_slots: &self.wall_slots,
            fused,
            reach,
            any_bad: AtomicBool::new(false),
            any_far: AtomicBool::new(false),
        };
        let items = self.bands.items;
        let pipeline = Pipeline::new(&self.bands, &mut self.progress);
        let item = |i: usize| {
            pipeline.item(
                i,
                // SAFETY: (par 5) the pipeline runs it as that band's pair
                // task `k`, after the sums it waits for.
                |start, end, k| unsafe { tasks.run(start, end, k) },
                // SAFETY: (par 5) the pipeline runs it as that band's sum
                // item `k`, after every pair task up to its band.
                |start, end, k| unsafe { sums.run(start, end, k) },
            )
        };
        let clock = Instant::now();
        if nl.pairs.len() < 2 * PARALLEL_MIN {
            (0..items).for_each(item);
        } else {
            team.for_each(items, item);
        }
        let (pair_time, gather_time) = pipeline.shares(clock.elapsed());
        let (bad, far) = sums.found();
        written.put_back(&mut w.particles);
        if step.is_some() {
            self.moves = Moves::after(w, owned == w.particles.len(), far);
        }
        let clock = Instant::now();
        // The next step's mode, from this step's share of touching pairs.
        let nl = &w.neighbours;
        let live = nl.pair_hist.count();
        self.sparse = self.forced_mode.unwrap_or(live * 8 < nl.pairs.len());
        self.timings.pair_forces += pair_time;
        self.timings.gather += gather_time + clock.elapsed();
        bad
    }

    /// Stage 6: leapfrog update v(t+Δt/2) = v(t−Δt/2) + a(t)Δt,
    /// x(t+Δt) = x(t) + v(t+Δt/2)Δt, the same for spin; time advances.
    pub fn integrate(&mut self, w: &mut World<D>) -> Result<(), StepError> {
        let clock = Instant::now();
        let team = team_of(&mut self.team);
        let (bad, moves) = leapfrog(team, w);
        self.moves = moves;
        self.timings.integrate += clock.elapsed();
        moved(w, bad)
    }

    /// Stage 5: gas coupling (docs/spec/physics.md §2) every `interval` steps —
    /// deposit the particles, advance the gas, renew `fluid_force`.
    /// Returns the gas step's report when one was taken.
    pub fn couple_gas(&mut self, w: &mut World<D>) -> Option<StepReport> {
        let gas = w.gas.as_mut()?;
        let clock = Instant::now();
        let rep = gas.couple(&mut w.particles, w.step, w.time, w.dt);
        self.timings.gas += clock.elapsed();
        rep
    }

    /// Forget what the last move found (see `Moves`): the next step
    /// reads every position to decide on a rebuild. For code that moves
    /// particles itself between steps.
    pub fn forget_moves(&mut self) {
        self.moves = None;
    }

    /// One full step: in vacuum as one pipeline
    /// ([`forces_and_move`](Self::forces_and_move)).
    pub fn step(&mut self, w: &mut World<D>) -> Result<(), StepError> {
        if w.gas.is_none() {
            return self.forces_and_move(w);
        }
        self.compute_forces(w);
        self.couple_gas(w);
        self.integrate(w)
    }
}
