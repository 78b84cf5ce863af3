//! The simulated world and the stepper that advances it.
//!
//! [`World`] is pure state (time, particles, walls, pair tables, neighbour
//! lists with contact histories): it serialises whole into a checkpoint and
//! a resumed world continues bit for bit. [`Stepper`] owns only scratch
//! memory and per-stage timers; its stages are written out in order
//! (rapier's `PhysicsPipeline`):
//!
//! 1. neighbour update (if the Verlet skin is exceeded),
//! 2. particle–wall contact forces, one slot per candidate, in parallel,
//! 3. particle–particle contact forces, one slot per candidate pair, in
//!    parallel, and
//! 4. gather: each particle sums its slots in a fixed (key) order; 3 and 4
//!    alternate band by band over the pair list (see [`Bands`]),
//! 5. gas coupling every n steps ([`crate::cfd`]): void fraction, gas
//!    step, fluid–particle forces,
//! 6. (observers look at the world here: positions and forces at time t)
//! 7. leapfrog integration (physics.md §1, Eq. 2.3–2.4).
//!
//! Because every contact is computed once into its own slot and each
//! particle sums its slots in an order that depends only on the global ids,
//! the result is bitwise identical for any number of threads.

use crate::case::{Case, Dimension};
use crate::cfd::GasPhase;
use crate::cfd::solver::StepReport;
use crate::dem::contact::batch::{Batch, Body, LANES};
use crate::dem::contact::{ContactHistory, ContactKinematics, evaluate};
use crate::dem::dim::{Angular, Dim, Vector};
use crate::dem::material::{PairConstants, PairTable};
use crate::dem::neighbour::{NeighbourList, Pair, WallPair, reserve_total};
use crate::dem::pair_history::{Cursor, REGION, stored};
use crate::dem::particles::Particles;
use crate::dem::team::{ChunksMut, Column, SharedSlice, Team};
use crate::dem::timestep::case_rayleigh_step;
use crate::geometry::periodic::{PeriodicAxis, separation};
use crate::geometry::wall::Wall;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::cell::RefCell;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A run-time failure (exit code 1).
#[derive(Debug, thiserror::Error)]
pub enum StepError {
    #[error(
        "particle {id} has a non-finite position or velocity at t = {time:.6e} s \
         (step {step}); the time step may be too large for the contact stiffness"
    )]
    NonFinite { id: u64, time: f64, step: u64 },
}

/// Simulation state.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct World<D: Dim> {
    pub time: f64,
    pub step: u64,
    pub dt: f64,
    pub rayleigh_dt: f64,
    pub gravity: D::V,
    pub particles: Particles<D>,
    pub walls: Vec<Wall<D::V>>,
    pub table: PairTable,
    pub periodic: Option<PeriodicAxis>,
    pub neighbours: NeighbourList<D>,
    /// The gas phase (physics.md §2); None in vacuum. Created when the
    /// filling stage starts (settling runs without gas).
    pub gas: Option<GasPhase>,
}

/// Loops shorter than this run on the calling thread: handing a few hundred
/// contacts to other threads costs more than it saves. (The run loop itself
/// executes on a pool worker, so an unsplit parallel loop never wakes the
/// pool.)
pub const PARALLEL_MIN: usize = 2048;

/// The same for the wall loop, whose candidates cost several times a pair's
/// (the wall's proximity and velocity per candidate): the few thousand
/// wall candidates of a die or a benchmark box are worth splitting.
pub const PARALLEL_MIN_WALLS: usize = 256;

/// Neighbour skin as a fraction of the largest particle diameter.
pub const SKIN_FRACTION: f64 = 0.1;

impl<D: Dim> World<D> {
    /// Build the world of a validated case (case validation holds every
    /// rule, the rectangles' perpendicular edges and the period against the
    /// neighbour cut-off included). Particles are stored in id order until
    /// the first neighbour build puts them in cell order.
    pub fn from_case(case: &Case) -> Self {
        let expected = match case.dimension {
            Dimension::Two => "2d",
            Dimension::Three => "3d",
        };
        assert_eq!(expected, D::NAME, "world dimension must match the case");
        let mut order: Vec<usize> = (0..case.particles.len()).collect();
        order.sort_by_key(|&k| case.particles[k].id);
        let mut particles = Particles::<D>::default();
        for &k in &order {
            let s = &case.particles[k];
            particles.push(
                s.id,
                D::from3(s.position),
                D::from3(s.velocity),
                D::ang_from3(s.angular_velocity),
                s.radius,
                case.materials[s.material].density,
                s.material as u32,
            );
            *particles.species.last_mut().expect("just pushed") = s.species as u32;
            *particles.band.last_mut().expect("just pushed") = s.band;
        }
        let rmax = particles.radius.iter().cloned().fold(0.0, f64::max);
        let skin = SKIN_FRACTION * 2.0 * rmax;
        let periodic = case.periodic.map(|p| PeriodicAxis {
            axis: p.axis,
            min: p.min,
            max: p.max,
        });
        let rayleigh_dt = case_rayleigh_step(case);
        let mut world = World {
            time: 0.0,
            step: 0,
            dt: case.time_step_fraction * rayleigh_dt,
            rayleigh_dt,
            gravity: D::from3(case.gravity),
            particles,
            walls: case.walls.iter().map(Wall::from_spec::<D>).collect(),
            table: PairTable::new(&case.materials, case.damping),
            periodic,
            neighbours: NeighbourList::new(skin),
            gas: None,
        };
        if let Some(p) = &world.periodic {
            for x in &mut world.particles.pos {
                p.wrap(x);
            }
        }
        world
    }

    /// Kinetic energy (translational + rotational) from the stored
    /// half-step velocities.
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        (0..p.len())
            .map(|i| {
                let w3 = D::ang_to3(p.omega[i]);
                0.5 * p.mass[i] * p.vel[i].length_squared()
                    + 0.5 / p.inv_inertia[i] * w3.length_squared()
            })
            .sum()
    }

    /// Mean particle speed (half-step velocities).
    pub fn mean_speed(&self) -> f64 {
        let p = &self.particles;
        if p.is_empty() {
            return 0.0;
        }
        p.vel.iter().map(|v| v.length()).sum::<f64>() / p.len() as f64
    }

    /// SHA-256 of the bit patterns of all positions, velocities and angular
    /// velocities, in id order: equal digests mean bitwise-equal states.
    pub fn state_digest(&self) -> String {
        let p = &self.particles;
        let mut order: Vec<usize> = (0..p.len()).collect();
        order.sort_by_key(|&i| p.id[i]);
        let mut bits = Vec::with_capacity(9);
        let mut h = Sha256::new();
        for i in order {
            bits.clear();
            bits.push(p.id[i]);
            p.pos[i].bits(&mut bits);
            p.vel[i].bits(&mut bits);
            p.omega[i].bits(&mut bits);
            for b in &bits {
                h.update(b.to_le_bytes());
            }
        }
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Velocity of particle `i` synchronised with its position (the
    /// leapfrog velocity is at t − Δt/2; forces at t are in `force`).
    pub fn synchronised_velocity(&self, i: usize) -> D::V {
        let p = &self.particles;
        let a = (p.force[i] + p.fluid_force[i]) * p.inv_mass[i] + self.gravity;
        p.vel[i] + a * (0.5 * self.dt)
    }

    /// Angular velocity synchronised with the position.
    pub fn synchronised_spin(&self, i: usize) -> D::A {
        let p = &self.particles;
        p.omega[i] + p.torque[i] * (p.inv_inertia[i] * 0.5 * self.dt)
    }
}

/// Wall-clock time spent in each stage. The pair stage and the gather
/// run as one pipeline (see [`Stepper::compute_forces`]); its time is
/// shared between them as their items' own times were. In vacuum, stepped
/// by [`Stepper::step`] or [`Stepper::forces_and_move`], the gather moves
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

/// One pair's contribution, written by the pair stage and summed by the
/// gather: the force on the first body (the second gets its negative) and
/// the moment n × F_t of the tangential force on the first body about the
/// contact normal. Body k's lever arm from its centre to the contact point
/// is r_k − δ_n/2 along ±n, so its torque is (r_k − δ_n/2) n × F_t for both
/// bodies; the gather forms it with its own radius.
#[derive(Debug, Clone, Copy, Default)]
struct PairSlot<D: Dim> {
    force: D::V,
    moment: D::A,
    half_overlap: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct WallSlot<D: Dim> {
    force: D::V,
    torque: D::A,
}

/// Kinematics of the pair (i, j) with separation `d` = x_j − x_i: the unit
/// normal, overlap, and the normal and tangential surface increments over
/// the last step from the half-step velocities. [`Batch`] forms the same
/// for the pairs it takes, operation for operation.
#[inline]
fn pair_kinematics<D: Dim>(
    p: &Particles<D>,
    m: &Motion<'_, D>,
    i: usize,
    j: usize,
    d: D::V,
    dt: f64,
    inv_dt: f64,
) -> ContactKinematics<D::V> {
    let (ri, rj) = (p.radius[i], p.radius[j]);
    let reach = ri + rj;
    let dist = d.length_squared().sqrt();
    let overlap = reach - dist;
    let half_overlap = 0.5 * overlap;
    let n = d * (1.0 / dist);
    let (li, lj) = (ri - half_overlap, rj - half_overlap);
    let vci = m.vel[i] + D::cross_av(m.omega[i], n * li);
    let vcj = m.vel[j] + D::cross_av(m.omega[j], n * (-lj));
    let vrel = vci - vcj;
    let vt = vrel - n * vrel.dot(n);
    let (mi, mj) = (p.mass[i], p.mass[j]);
    // R* = ri rj/(ri + rj) and m* = mi mj/(mi + mj) with one division.
    let inv = 1.0 / (reach * (mi + mj));
    ContactKinematics {
        normal: n,
        overlap,
        d_overlap: vrel.dot(n) * dt,
        d_delta_t: vt * dt,
        r_star: ri * rj * (mi + mj) * inv,
        m_star: mi * mj * reach * inv,
        dt,
        inv_dt,
    }
}

/// The moving part of the particles' state, as the pair stage reads it:
/// in vacuum the step's pipeline moves each band's particles right after
/// their sums, while the pairs of later bands, which never read them, are
/// evaluated (see [`Stepper::forces_and_move`]).
struct Motion<'a, D: Dim> {
    pos: Column<'a, D::V>,
    vel: Column<'a, D::V>,
    omega: Column<'a, D::A>,
}

impl<D: Dim> Clone for Motion<'_, D> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<D: Dim> Copy for Motion<'_, D> {}

impl<'a, D: Dim> Motion<'a, D> {
    /// Of particles that nothing moves meanwhile.
    #[cfg(test)]
    fn of(p: &'a Particles<D>) -> Self {
        Motion {
            pos: Column::of(&p.pos),
            vel: Column::of(&p.vel),
            omega: Column::of(&p.omega),
        }
    }

    /// The first `n` particles'.
    #[inline(always)]
    fn prefix(self, n: usize) -> Self {
        Motion {
            pos: self.pos.prefix(n),
            vel: self.vel.prefix(n),
            omega: self.omega.prefix(n),
        }
    }
}

/// Stage 6's update of one particle, the leapfrog
/// v(t+Δt/2) = v(t−Δt/2) + a(t)Δt, x(t+Δt) = x(t) + v(t+Δt/2)Δt and the
/// same for spin: one code for the integration's own pass and for the
/// pipeline's, so that both give the same bits.
#[derive(Debug, Clone, Copy)]
struct Leapfrog<D: Dim> {
    dt: f64,
    gravity: D::V,
    periodic: Option<PeriodicAxis>,
}

impl<D: Dim> Leapfrog<D> {
    fn of(w: &World<D>) -> Self {
        Leapfrog {
            dt: w.dt,
            gravity: w.gravity,
            periodic: w.periodic,
        }
    }

    /// Move one particle by force `f` and torque `tq` (with its inverse
    /// mass and inertia); true if its position or velocity is then not
    /// finite.
    #[inline(always)]
    fn update(
        &self,
        (v, x, om): (&mut D::V, &mut D::V, &mut D::A),
        (f, tq): (D::V, D::A),
        (im, ii): (f64, f64),
    ) -> bool {
        let (dt, g) = (self.dt, self.gravity);
        *v += f * (im * dt) + g * dt;
        *x += *v * dt;
        *om += tq * (ii * dt);
        if let Some(per) = &self.periodic {
            per.wrap(x);
        }
        !(x.is_finite() && v.is_finite())
    }
}

/// A sum item's particles (its owned ones), moved as soon as each is
/// summed (see [`Stepper::forces_and_move`]): their moving state, their
/// constants and their places at the last rebuild.
struct Moving<'a, D: Dim> {
    step: &'a Leapfrog<D>,
    vel: &'a mut [D::V],
    pos: &'a mut [D::V],
    omega: &'a mut [D::A],
    inv_mass: &'a [f64],
    inv_inertia: &'a [f64],
    ref_pos: &'a [D::V],
}

thread_local! {
    /// One batch per thread, kept from task to task and step to step: a
    /// batch built per task cost two passes over its 17 KiB (building it
    /// and moving it into place) for every task of every step.
    static BATCH: RefCell<Batch> = RefCell::new(Batch::default());
}

/// Run `f` with this thread's batch, emptied and set to the constants
/// `pc` and the bodies `body` (see [`Batch::use_constants`] and
/// [`Batch::use_bodies`]). `f` must not start parallel work (a task
/// stolen meanwhile would find the batch taken).
fn with_batch<R>(
    pc: Option<&PairConstants>,
    body: Option<Body>,
    f: impl FnOnce(&mut Batch) -> R,
) -> R {
    BATCH.with_borrow_mut(|batch| {
        batch.use_constants(pc);
        batch.use_bodies(body);
        f(batch)
    })
}

/// The radius and mass of every particle, if all have bitwise the same
/// (a powder of one size and one density, whatever its materials).
fn same_body<D: Dim>(p: &Particles<D>) -> Option<Body> {
    let (&radius, &mass) = (p.radius.first()?, p.mass.first()?);
    let all = |a: &[f64], v: f64| a.iter().all(|x| x.to_bits() == v.to_bits());
    (all(&p.radius, radius) && all(&p.mass, mass)).then_some(Body { radius, mass })
}

/// The one material of every particle, if they share one.
fn same_material<D: Dim>(p: &Particles<D>) -> Option<u32> {
    match p.material.split_first() {
        Some((&m, rest)) if rest.iter().all(|&o| o == m) => Some(m),
        _ => None,
    }
}

/// What the particles are made of, as the pair stage's shortcuts need it
/// ([`same_material`], [`same_body`]), looked at once per generation of
/// the lists rather than at every step (at 195,000 particles the two
/// scans read 4 MB a step on one thread, while the other waited). Sizes,
/// masses and materials change only with particles added or removed,
/// which rebuild the lists.
#[derive(Debug, Default)]
struct Makeup {
    generation: u64,
    particles: usize,
    material: Option<u32>,
    body: Option<Body>,
}

impl Makeup {
    /// Renewed if the lists or the particle count changed.
    fn of<D: Dim>(&mut self, nl: &NeighbourList<D>, p: &Particles<D>) -> &Self {
        if self.generation != nl.generation() || self.particles != p.len() {
            *self = Makeup {
                generation: nl.generation(),
                particles: p.len(),
                material: same_material(p),
                body: same_body(p),
            };
        }
        debug_assert!(self.material == same_material(p) && self.body == same_body(p));
        self
    }
}

/// What the last move found: whether a particle then lay more than half
/// the skin from where it was at the last rebuild of lists `generation`,
/// every particle tested as it was moved (in registers), so that the next
/// step need not read every position again to decide on a rebuild (at
/// 195,000 particles a pass over 9 MB that a second thread hardly
/// shortens). It holds for the step count and particle count it names.
#[derive(Debug, Clone, Copy)]
struct Moves {
    generation: u64,
    step: u64,
    particles: usize,
    far: bool,
}

impl Moves {
    fn holds<D: Dim>(&self, w: &World<D>) -> bool {
        self.generation == w.neighbours.generation()
            && self.step == w.step
            && self.particles == w.particles.len()
    }
}

/// Pairs per parallel task of the pair stage: one region of the
/// histories (see [`crate::dem::pair_history`]). A task fills its batch
/// across its chunks of [`LANES`] pairs, so that in a loose powder, with a
/// few touching pairs per chunk, the kernel still runs on full batches
/// (one per chunk left it mostly padding).
const TASK_PAIRS: usize = REGION;

/// The stepper's team, started with the current rayon pool's thread
/// count at its first use.
fn team_of(team: &mut Option<Team>) -> &Team {
    team.get_or_insert_with(|| Team::new(rayon::current_num_threads()))
}

/// Wall candidates per item of the wall loop (a multiple of [`LANES`]).
const WALL_ITEM: usize = 8 * LANES;

/// Whether the neighbour lists need a rebuild, the particles' part checked
/// in parallel on `team`.
fn moved_on<D: Dim>(team: &Team, w: &World<D>) -> bool {
    let nl = &w.neighbours;
    if nl.stale(&w.particles, &w.walls, w.time) {
        return true;
    }
    let n = w.particles.len();
    let moved = AtomicBool::new(false);
    let chunks = n.div_ceil(PARALLEL_MIN);
    let check = |c: usize| {
        let range = c * PARALLEL_MIN..((c + 1) * PARALLEL_MIN).min(n);
        if !moved.load(Ordering::Relaxed)
            && nl.moved_past_half_skin(&w.particles, range, &w.periodic)
        {
            moved.store(true, Ordering::Relaxed);
        }
    };
    team.for_each(chunks, check);
    moved.into_inner()
}

/// Pairs per band of the pair stage (a power of two and a multiple of
/// [`TASK_PAIRS`]).
const BAND_PAIRS: usize = 16 * TASK_PAIRS;

/// One band: the pairs before `pairs` are evaluated once it is done, and
/// with them every pair of each particle before `particles`.
#[derive(Debug, Clone, Copy)]
struct Band {
    pairs: u32,
    particles: u32,
    /// The earliest pair that the sums of this band's particles read.
    earliest: u32,
    /// The bands whose sums must all be done before this band's pairs may
    /// write their slots (the ones that read slots this band's pairs
    /// overwrite in the ring).
    guard: u32,
    /// Its pair tasks and its sum items, counted once when it is planned
    /// (the pipeline's items compare their progress with these while
    /// they wait).
    tasks: u32,
    sums: u32,
}

/// A run of the step pipeline's items: band `band`'s pair tasks, or its
/// sums, from item `first` on (see [`Stepper::compute_forces`]).
#[derive(Debug, Clone, Copy)]
struct Segment {
    first: u32,
    band: u32,
    sums: bool,
}

/// A band's pair tasks and sums done in the current step.
#[derive(Debug, Default)]
struct BandProgress {
    pairs: AtomicU32,
    gathers: AtomicU32,
}

/// Advance `ready`, the number of leading bands whose items of one kind
/// are all done (`done(band)`), as far as it goes, and return it. Any
/// thread may advance it: the one that finishes a band's last item, or
/// one waiting for it.
fn advance(
    ready: &AtomicUsize,
    progress: &[BandProgress],
    done: impl Fn(&BandProgress, usize) -> bool,
) -> usize {
    loop {
        let r = ready.load(Ordering::SeqCst);
        if r >= progress.len() || !done(&progress[r], r) {
            return r;
        }
        let _ = ready.compare_exchange(r, r + 1, Ordering::SeqCst, Ordering::SeqCst);
    }
}

/// Spin until `ready()`; false if an item panicked meanwhile (the step
/// is then abandoned, its panic raised by the team).
fn wait_for(ready: impl Fn() -> bool, failed: &AtomicBool) -> bool {
    let mut spins = 0u32;
    while !ready() {
        if failed.load(Ordering::Relaxed) {
            return false;
        }
        spins = spins.wrapping_add(1);
        if spins.is_multiple_of(1024) {
            // The item waited for is on a thread that was descheduled.
            std::thread::yield_now();
        } else {
            std::hint::spin_loop();
        }
    }
    true
}

/// Sets the flag if dropped while unwinding, so that the items waiting
/// on a panicked one stop waiting.
struct AbortOnUnwind<'a>(&'a AtomicBool);

impl Drop for AbortOnUnwind<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.store(true, Ordering::Relaxed);
        }
    }
}

/// Particles per item of the gather.
const GATHER_RUN: usize = 256;

/// The pair stage's schedule in bands of [`BAND_PAIRS`] pairs, and the
/// ring of slots it needs.
///
/// The pairs are listed by their lower storage index, so a particle's
/// pairs all come at or before its own group: once the pairs before pair
/// `e` are evaluated, every particle below `e`'s lower index can be summed.
/// After each band the gather sums the particles it completed, reading
/// slots written moments before (in one pass over all pairs, then all
/// particles, the slots of a 50,000-particle bed, 8 MiB, went out to
/// memory between their writing and their reading).
///
/// The slots then live in a ring: pair k's slot is `k & mask`. A band's
/// sums read pairs no further back than the ring's length, so no slot is
/// overwritten before it is read; the ring is a few bands long, not one
/// slot per pair. A list too short to split (or whose partners lie too
/// far apart in storage, as across a periodic boundary) is one band, with
/// one slot per pair (`mask` all ones).
#[derive(Debug)]
struct Bands {
    /// Pairs per band: [`BAND_PAIRS`] (smaller in tests, a power of two
    /// and a multiple of [`TASK_PAIRS`]).
    size: usize,
    ends: Vec<Band>,
    mask: usize,
    /// The ring's length.
    slots: usize,
    /// The pipeline's items (every band's pair tasks and sums), and their
    /// order.
    items: usize,
    segments: Vec<Segment>,
    /// Whether the plan is for more than one thread (see [`Bands::plan`]).
    lag: bool,
    /// The lists and particle count the plan is for.
    generation: u64,
    pairs: usize,
    particles: usize,
}

impl Default for Bands {
    fn default() -> Self {
        Bands {
            size: BAND_PAIRS,
            ends: vec![],
            mask: usize::MAX,
            slots: 0,
            items: 0,
            segments: vec![],
            lag: false,
            generation: 0,
            pairs: 0,
            particles: 0,
        }
    }
}

impl Bands {
    fn fits<D: Dim>(&self, nl: &NeighbourList<D>, particles: usize, lag: bool) -> bool {
        self.lag == lag
            && self.generation == nl.generation()
            && self.pairs == nl.pairs.len()
            && self.particles == particles
    }

    /// The schedule for the lists `nl`; with `lag`, each band's sums come
    /// after the next band's pairs (for more than one thread).
    fn plan<D: Dim>(&mut self, nl: &NeighbourList<D>, particles: usize, lag: bool) {
        self.lag = lag;
        let n_pairs = nl.pairs.len();
        (self.generation, self.pairs, self.particles) = (nl.generation(), n_pairs, particles);
        let lower = |k: usize| nl.pairs[k].first.min(nl.pairs[k].second) as usize;
        let size = self.size;
        debug_assert!(size.is_power_of_two() && size.is_multiple_of(TASK_PAIRS));
        reserve_total(&mut self.ends, n_pairs / size + 1);
        self.ends.clear();
        let mut reach = 0;
        let mut from = 0;
        let mut end = 0;
        let band = |pairs: usize, particles: usize, earliest: usize| Band {
            pairs: pairs as u32,
            particles: particles as u32,
            earliest: earliest as u32,
            guard: 0,
            tasks: 0,
            sums: 0,
        };
        // The bands rest on the pairs' order by lower index (a rebuild's
        // order): a list in another order is one band, summed and moved
        // only once all its pairs are done.
        let in_order = (1..n_pairs).all(|k| lower(k - 1) <= lower(k));
        while in_order && end < n_pairs && n_pairs >= 2 * size {
            end = (end + size).min(n_pairs);
            let upto = if end == n_pairs {
                particles
            } else {
                lower(end)
            };
            // The earliest pair that the sums of this band's particles read.
            let rows = &nl.adjacency[nl.adj_offsets[from] as usize..nl.adj_offsets[upto] as usize];
            let earliest = rows.iter().map(|&e| (e >> 1) as usize).min().unwrap_or(end);
            reach = reach.max(end - earliest);
            self.ends.push(band(end, upto, earliest));
            from = upto;
        }
        // With the lag, room for two bands' pairs beyond the reach of the
        // sums, so that band b's pairs can be evaluated while band b − 2's
        // particles are still being summed (see the pipeline's order
        // below); without, the reach is enough.
        let ring = if lag {
            (reach + 2 * size).next_power_of_two()
        } else {
            reach.next_power_of_two().max(size)
        };
        if self.ends.is_empty() || ring >= n_pairs {
            self.ends.clear();
            self.ends.push(band(n_pairs, particles, 0));
            (self.mask, self.slots) = (usize::MAX, n_pairs);
        } else {
            (self.mask, self.slots) = (ring - 1, ring);
            // Band b's pairs overwrite the slots of pairs `ring` earlier:
            // every band whose sums read such a pair must be done first.
            for b in 0..self.ends.len() {
                let end = self.ends[b].pairs as usize;
                let guard = (0..b)
                    .filter(|&j| self.ends[j].earliest as usize + ring < end)
                    .max()
                    .map_or(0, |j| j + 1);
                // With the lag, the pipeline claims band b's pairs before
                // band b − 1's sums, so they must not wait for those (a
                // ring of at least the reach and a band's pairs); without,
                // before band b's own.
                debug_assert!(guard <= b && (!lag || b == 0 || guard < b));
                self.ends[b].guard = guard as u32;
            }
        }
        // The pipeline's order, with the lag: band 0's pairs, band 1's
        // pairs, band 0's sums, band 2's pairs, band 1's sums, …, the last
        // band's sums. Each band's sums come a band's pairs after their
        // own, so that the pairs they wait for are most often done by the
        // time another thread claims them. Without (one thread): each
        // band's pairs, then its sums, which then read slots written
        // moments before (still in L2).
        let mut start = (0, 0);
        for b in &mut self.ends {
            b.tasks = (b.pairs - start.0).div_ceil(TASK_PAIRS as u32);
            b.sums = (b.particles - start.1).div_ceil(GATHER_RUN as u32);
            start = (b.pairs, b.particles);
        }
        let n_bands = self.ends.len();
        let mut segments = std::mem::take(&mut self.segments);
        reserve_total(&mut segments, 2 * n_bands);
        segments.clear();
        let mut item = 0;
        let mut push = |segments: &mut Vec<Segment>, band: usize, sums: bool| {
            let b = &self.ends[band];
            let count = if sums { b.sums } else { b.tasks } as usize;
            if count > 0 {
                segments.push(Segment {
                    first: item as u32,
                    band: band as u32,
                    sums,
                });
                item += count;
            }
        };
        for b in 0..=n_bands {
            if b < n_bands {
                push(&mut segments, b, false);
            }
            if !lag && b < n_bands {
                push(&mut segments, b, true);
            } else if lag && b > 0 {
                push(&mut segments, b - 1, true);
            }
        }
        self.segments = segments;
        self.items = item;
    }

    /// Where band `b`'s pairs and particles start.
    fn starts(&self, b: usize) -> (usize, usize) {
        match b.checked_sub(1) {
            Some(a) => (self.ends[a].pairs as usize, self.ends[a].particles as usize),
            None => (0, 0),
        }
    }
}

/// A lane's task-local pair, whether its contact was active, and the
/// place of its new record, in one `u32` of [`Batch::index`] (pair and
/// place are below [`TASK_PAIRS`]).
#[inline(always)]
fn lane_index(k: usize, active: bool, place: usize) -> u32 {
    debug_assert!(k < 1 << 15 && place < 1 << 16);
    (place << 16 | usize::from(active) << 15 | k) as u32
}

/// The pair, was-active flag and place that [`lane_index`] packed.
#[inline(always)]
fn lane_parts(index: u32) -> (usize, bool, usize) {
    let k = (index & 0x7fff) as usize;
    (k, index & 1 << 15 != 0, (index >> 16) as usize)
}

/// Evaluate the batch of touching pairs and write each lane's record
/// (through `cursor`) and slot (`records` and `slots` as the lanes'
/// [`lane_index`]); empties it.
#[inline]
fn finish_pairs<D: Dim>(
    batch: &mut Batch,
    dt: f64,
    inv_dt: f64,
    cursor: &mut Cursor<D::V>,
    records: &mut [ContactHistory<D::V>],
    slots: &mut [PairSlot<D>],
) {
    batch.run_pairs::<D::V>(dt, inv_dt);
    for l in 0..batch.len {
        let (k, was_active, place) = lane_parts(batch.index[l]);
        let half_overlap = batch.aux[l];
        if batch.overlap(l) > 0.0 {
            // Touching (a contact that forms now started from a fresh
            // history, as in `evaluate`): every field is this step's.
            let h = cursor.write(records, place);
            h.active = true;
            h.peeled = false;
            batch.history(l, h);
            slots[k] = PairSlot {
                force: batch.forces::<D::V>(l).0,
                moment: D::ang_from3(batch.moment(l)),
                half_overlap,
            };
        } else {
            // Apart: the contact breaks or never formed. An active
            // history is reset and an inactive one left as it is, the
            // default, whatever else it held, so it is not carried here.
            let kin = batch.kinematics::<D::V>(l);
            let mut h = ContactHistory {
                active: was_active,
                ..Default::default()
            };
            let cf = evaluate(&kin, &batch.constants(l), &mut h);
            *cursor.write(records, place) = h;
            slots[k] = PairSlot {
                force: cf.on_first,
                moment: D::cross_vv(kin.normal, cf.tangential_on_first),
                half_overlap,
            };
        }
    }
    batch.len = 0;
}

/// One task's batch, pairs, records, slots and live words.
type TaskArgs<'a, D> = (
    &'a mut Batch,
    &'a [Pair],
    &'a mut [ContactHistory<<D as Dim>::V>],
    &'a mut [PairSlot<D>],
    &'a mut [u32],
);

/// What every item of the wall pass reads.
struct WallStage<'a, D: Dim> {
    p: &'a Particles<D>,
    table: &'a PairTable,
    walls: &'a [Wall<D::V>],
    t: f64,
    /// The walls move at their mid-step velocity (as the particles do).
    t_mid: f64,
    dt: f64,
    inv_dt: f64,
}

impl<D: Dim> WallStage<'_, D> {
    /// Up to [`LANES`] particle–wall candidates: the touching, non-adhesive
    /// ones through the batched kernel, the rest one by one; each
    /// candidate's history updated and its slot written (zero when apart).
    #[inline]
    fn lanes(
        &self,
        batch: &mut Batch,
        cands: &[WallPair],
        hist: &mut [ContactHistory<D::V>],
        slots: &mut [WallSlot<D>],
    ) {
        let (p, t, dt) = (self.p, self.t, self.dt);
        for (k, ((q, h), slot)) in cands
            .iter()
            .zip(hist.iter_mut())
            .zip(slots.iter_mut())
            .enumerate()
        {
            let i = q.particle as usize;
            let wall = &self.walls[q.wall as usize];
            let r = p.radius[i];
            let prox = wall.proximity(p.pos[i], t);
            if !wall.present(t) || (!h.active && prox.distance > r) {
                // An inactive history is the default already (a contact
                // that breaks is reset), so it is written only when a wall
                // that is gone leaves an active one.
                if h.active {
                    *h = Default::default();
                }
                *slot = WallSlot::default();
                continue;
            }
            let overlap = r - prox.distance;
            let n = prox.normal;
            let lever = prox.distance;
            let vc = p.vel[i] + D::cross_av(p.omega[i], n * lever) - wall.velocity_at(self.t_mid);
            let vt = vc - n * vc.dot(n);
            let kin = ContactKinematics {
                normal: n,
                overlap,
                d_overlap: vc.dot(n) * dt,
                d_delta_t: vt * dt,
                r_star: r,
                m_star: p.mass[i],
                dt,
                inv_dt: self.inv_dt,
            };
            let pc = self
                .table
                .particle_wall(p.material[i] as usize, wall.material);
            if overlap > 0.0 && !pc.adhesive() {
                // Touching, not adhesive: to the batch (a contact that
                // forms now starts from a fresh history, as in `evaluate`).
                if !h.active {
                    *h = ContactHistory {
                        active: true,
                        ..Default::default()
                    };
                }
                batch.push(k as u32, lever, &kin, pc, h);
                continue;
            }
            let cf = evaluate(&kin, pc, h);
            *slot = WallSlot {
                force: cf.on_first,
                torque: D::cross_vv(n * lever, cf.tangential_on_first),
            };
        }
        batch.run::<D::V>();
        for l in 0..batch.len {
            let k = batch.index[l] as usize;
            batch.history(l, &mut hist[k]);
            let (force, tangential) = batch.forces::<D::V>(l);
            slots[k] = WallSlot {
                force,
                torque: D::cross_vv(batch.normal::<D::V>(l) * batch.aux[l], tangential),
            };
        }
    }
}

/// What every task of the pair stage reads.
struct PairStage<'a, D: Dim> {
    p: &'a Particles<D>,
    table: &'a PairTable,
    periodic: &'a Option<PeriodicAxis>,
    /// The one set of pair constants (one particle material).
    uniform: Option<&'a PairConstants>,
    /// The one size and density (a monodisperse powder).
    body: Option<Body>,
    touched: &'a [AtomicU64],
    dt: f64,
    inv_dt: f64,
}

impl<D: Dim> PairStage<'_, D> {
    /// One task: the pairs of one region, their records (updated in place
    /// through a [`Cursor`]), slots and live words, in the sparse mode or
    /// not (`SPARSE`, a constant so that it is not tested per pair), with
    /// the particles' moving state read through `motion`.
    #[inline(always)]
    fn task<const SPARSE: bool>(&self, motion: Motion<'_, D>, args: TaskArgs<'_, D>) {
        let (batch, pairs, records, slots, live) = args;
        let sparse = SPARSE;
        let (p, periodic, body) = (self.p, self.periodic, self.body);
        let (dt, inv_dt) = (self.dt, self.inv_dt);
        // The task's and the particles' arrays as local slices of one
        // length each: then the checks of `pairs[k]`, `pos[i]` and `pos[j]`
        // cover every other array's (as captures, their lengths were
        // reloaded and checked again after each store).
        let m = pairs.len();
        let (records, slots) = (&mut records[..m], &mut slots[..m]);
        let n = p.radius.len();
        let (radius, mass) = (&p.radius[..n], &p.mass[..n]);
        let motion = motion.prefix(n);
        let Motion { pos, vel, omega } = motion;
        let fresh = ContactHistory::<D::V>::default();
        let old = stored(live);
        let mut cursor = Cursor::new(m, old);
        for (c, word) in live.iter_mut().enumerate() {
            // A pair whose bit is clear has no record: it was apart and
            // inactive at the last step, and it is inactive now, without
            // reading anything (in a loose powder that read was the
            // loop's largest cost).
            let before = *word;
            let chunk = c * LANES..((c + 1) * LANES).min(m);
            let lanes = lanes_of(chunk.len());
            // Few pairs touch (sparse): which of the chunk's do, in one
            // pass without a branch (one test with its branches per pair
            // was most of the loop's work), then only those and the ones
            // with records. Most touch: each is tested as it comes.
            let near = if !sparse {
                lanes
            } else {
                match (periodic, body) {
                    (None, Some(b)) => near_mask(&pairs[chunk.clone()], |q| {
                        let d = pos[q.second as usize] - pos[q.first as usize];
                        (d, b.radius + b.radius)
                    }),
                    _ => near_mask(&pairs[chunk.clone()], |q| {
                        let (i, j) = (q.first as usize, q.second as usize);
                        (separation(periodic, pos[i], pos[j]), radius[i] + radius[j])
                    }),
                }
            };
            let mut todo = near | (before & lanes);
            let mut written = 0u32;
            while todo != 0 {
                let l = todo.trailing_zeros() as usize;
                todo &= todo - 1;
                let bit = 1u32 << l;
                let k = chunk.start + l;
                let q = pairs[k];
                let (i, j) = (q.first as usize, q.second as usize);
                let d = separation(periodic, pos[i], pos[j]);
                let (ri, rj) = (radius[i], radius[j]);
                let far = if sparse {
                    near & bit == 0
                } else {
                    let reach = ri + rj;
                    d.length_squared() > reach * reach
                };
                let h = if before & bit != 0 {
                    &records[cursor.next_read()]
                } else {
                    &fresh
                };
                if far && !h.active {
                    if !sparse {
                        slots[k] = PairSlot::default();
                    }
                    continue;
                }
                written |= bit;
                if sparse {
                    mark(self.touched, i);
                    mark(self.touched, j);
                }
                let place = cursor.next_place();
                let pc = match self.uniform {
                    Some(pc) => pc,
                    None => self
                        .table
                        .particle_particle(p.material[i] as usize, p.material[j] as usize),
                };
                if pc.adhesive() {
                    let kin = pair_kinematics::<D>(p, &motion, i, j, d, dt, inv_dt);
                    let mut h = *h;
                    let cf = evaluate(&kin, pc, &mut h);
                    // Ahead of the batch's pending records (only with
                    // several materials, some adhesive, are there any
                    // here), which the cursor allows.
                    *cursor.write(records, place) = h;
                    slots[k] = PairSlot {
                        force: cf.on_first,
                        moment: D::cross_vv(kin.normal, cf.tangential_on_first),
                        half_overlap: 0.5 * kin.overlap,
                    };
                    continue;
                }
                batch.push_pair(
                    lane_index(k, h.active, place),
                    d,
                    [vel[i], vel[j]],
                    [D::ang_to3(omega[i]), D::ang_to3(omega[j])],
                    [ri, rj],
                    [mass[i], mass[j]],
                    pc,
                    h,
                );
                if batch.is_full() {
                    finish_pairs::<D>(batch, dt, inv_dt, &mut cursor, records, slots);
                }
            }
            *word = written;
        }
        finish_pairs::<D>(batch, dt, inv_dt, &mut cursor, records, slots);
        cursor.finish(records);
    }
}

/// The low `n` bits (`n` ≤ [`LANES`], at most 32).
#[inline]
fn lanes_of(n: usize) -> u32 {
    debug_assert!(n <= LANES && LANES <= 32);
    ((1u64 << n) - 1) as u32
}

/// Bit l set when pair l of `pairs` may touch: `sep` gives its separation
/// x_j − x_i and the sum of its radii, and the pair is near unless
/// |d|² > reach² (so a NaN separation counts as near, to be evaluated and
/// caught). The same test as one branch per pair, bit for bit.
#[inline(always)]
fn near_mask<V: Vector>(pairs: &[Pair], sep: impl Fn(Pair) -> (V, f64)) -> u32 {
    let mut far = 0;
    for (l, &q) in pairs.iter().enumerate() {
        let (d, reach) = sep(q);
        far |= u32::from(d.length_squared() > reach * reach) << l;
    }
    !far & lanes_of(pairs.len())
}

/// Set particle `i`'s bit. Bits are only ever set within a stage, so the
/// result does not depend on the order in which threads set them.
#[inline]
fn mark(bits: &[AtomicU64], i: usize) {
    bits[i / 64].fetch_or(1 << (i % 64), Ordering::Relaxed);
}

/// Whether particle `i`'s bit is set.
#[inline]
fn marked(bits: &[AtomicU64], i: usize) -> bool {
    bits[i / 64].load(Ordering::Relaxed) & (1 << (i % 64)) != 0
}

/// Force and torque on a body of radius `r` from its adjacency `entries`
/// (pair index × 2, + 1 when the body is the pair's second), summed in
/// their order. Pair k's slot is `slots[k & mask]` (the ring of
/// [`Bands`]; `mask` all ones for one slot per pair). With `SKIP`, the
/// pairs whose bit in `live` is clear are
/// passed over (see [`Stepper`]'s `sparse`). The two variants are separate
/// loops, so that the dense one carries no test.
///
/// # Safety
/// The entries' pairs' slots and live words are written and not being
/// written.
#[inline(always)]
unsafe fn gather_pairs<D: Dim, const SKIP: bool>(
    entries: &[u32],
    slots: &SharedSlice<'_, PairSlot<D>>,
    mask: usize,
    live: &SharedSlice<'_, u32>,
    r: f64,
) -> (D::V, D::A) {
    let mut fs = D::V::ZERO;
    let mut ts = D::A::ZERO;
    for &e in entries {
        let pair = (e >> 1) as usize;
        // SAFETY: the caller's contract (and pair < the list's length).
        if SKIP && unsafe { live.get(pair / LANES) } & (1 << (pair % LANES)) == 0 {
            continue;
        }
        // SAFETY: as above; the ring index is below its length.
        let s = unsafe { slots.get(pair & mask) };
        // +force for the first body, −force for the second: the sign bit
        // flipped by the entry's low bit is exactly the negation, so this
        // is bitwise the branchy sum, without a hard-to-predict branch.
        fs += s.force.flip_sign(u64::from(e & 1) << 63);
        ts += s.moment * (r - s.half_overlap);
    }
    (fs, ts)
}

/// Advances a [`World`]; owns only scratch memory and timers.
#[derive(Debug, Default)]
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

impl<D: Dim> Stepper<D> {
    pub fn new() -> Self {
        Stepper {
            pair_slots: vec![],
            sparse: false,
            forced_mode: None,
            touched: vec![],
            bands: Bands::default(),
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
        self.bands = Bands {
            size: pairs,
            ..Bands::default()
        };
    }

    /// Stages 1–4: contact forces at the current time into
    /// `particles.force` / `particles.torque`.
    ///
    /// The pair stage and the gather run band by band (see [`Bands`]): the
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
    /// particle of an earlier one, see [`Bands`]), instead of in a pass of
    /// its own over every particle, which at 195,000 particles streams
    /// 40 MB a step from memory. With gas, the two stages one after the
    /// other.
    pub fn forces_and_move(&mut self, w: &mut World<D>) -> Result<(), StepError> {
        if w.gas.is_some() {
            self.compute_forces(w);
            return self.integrate(w);
        }
        let bad = self.forces(w, Some(Leapfrog::of(w)));
        self.moved(w, bad)
    }

    /// The pipeline of stages 1–4, with `step` also stage 6's move (in
    /// vacuum: the fluid force is not added); returns whether a moved
    /// particle's state is then not finite.
    fn forces(&mut self, w: &mut World<D>, step: Option<Leapfrog<D>>) -> bool {
        let t = w.time;
        let dt = w.dt;
        let inv_dt = 1.0 / dt;
        let clock = Instant::now();
        let team = team_of(&mut self.team);
        let rebuild = match self.moves.take() {
            Some(m) if m.holds(w) => m.far || w.neighbours.stale(&w.particles, &w.walls, t),
            _ => moved_on(team, w),
        };
        if rebuild {
            w.neighbours
                .rebuild(&mut w.particles, &w.walls, t, &w.periodic);
        }
        let reach = w.neighbours.reach(&w.periodic);
        let nl = &mut w.neighbours;
        let lag = team.threads() > 1;
        if !self.bands.fits(nl, w.particles.len(), lag) {
            self.bands.plan(nl, w.particles.len(), lag);
        }
        let ring = self.bands.slots;
        reserve_total(&mut self.pair_slots, ring);
        reserve_total(&mut self.wall_slots, nl.walls.len());
        self.pair_slots.resize(ring, PairSlot::default());
        self.wall_slots.resize(nl.walls.len(), WallSlot::default());
        let words = w.particles.len().div_ceil(64);
        reserve_total(&mut self.touched, words);
        self.touched.resize_with(words, AtomicU64::default);
        let sparse = self.sparse;
        let c1 = Instant::now();
        self.timings.neighbour += c1 - clock;

        // The sums go into these (moved out and back, no copy), so that the
        // pair stage of the next band can read the particles meanwhile.
        let mut force_out = std::mem::take(&mut w.particles.force);
        let mut torque_out = std::mem::take(&mut w.particles.torque);
        let p = &w.particles;
        let table = &w.table;
        let periodic = &w.periodic;
        let wall_cands = &nl.walls[..];
        let stage = WallStage {
            p,
            table,
            walls: &w.walls,
            t,
            t_mid: t - 0.5 * dt,
            dt,
            inv_dt,
        };
        team.for_chunks(
            (
                ChunksMut::new(&mut nl.wall_hist, WALL_ITEM),
                ChunksMut::new(&mut self.wall_slots, WALL_ITEM),
            ),
            2 * PARALLEL_MIN_WALLS / WALL_ITEM,
            |c, (hist, slots)| {
                let cands = &wall_cands[c * WALL_ITEM..c * WALL_ITEM + hist.len()];
                let lanes = cands
                    .chunks(LANES)
                    .zip(hist.chunks_mut(LANES))
                    .zip(slots.chunks_mut(LANES));
                for ((cands, hist), slots) in lanes {
                    with_batch(None, None, |batch| stage.lanes(batch, cands, hist, slots));
                }
            },
        );

        let c2 = Instant::now();
        self.timings.wall_forces += c2 - c1;

        // The moving state too (no copy), so that the pipeline may move
        // each band's particles while later bands' pair tasks read theirs.
        let mut pos_all = std::mem::take(&mut w.particles.pos);
        let mut vel_all = std::mem::take(&mut w.particles.vel);
        let mut omega_all = std::mem::take(&mut w.particles.omega);
        let p = &w.particles;
        let owned = p.owned;

        // One particle material (the common case): one set of pair
        // constants, looked up once rather than per pair.
        let makeup = self.makeup.of(nl, p);
        let uniform = makeup
            .material
            .map(|m| table.particle_particle(m as usize, m as usize));
        let batch_constants = uniform.filter(|pc| !pc.adhesive());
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
            table,
            periodic,
            uniform,
            body,
            touched: &self.touched[..],
            dt,
            inv_dt,
        };
        let wall_slots = &self.wall_slots;
        let mask = self.bands.mask;
        let radius = &p.radius;
        let (pairs_all, adjacency, adj_offsets, wall_offsets) = (
            &nl.pairs[..],
            &nl.adjacency[..],
            &nl.adj_offsets[..],
            &nl.wall_offsets[..],
        );
        let (live_all, records_all) = nl.pair_hist.parts_mut();
        let bands = &self.bands;
        let n_bands = bands.ends.len();
        reserve_total(&mut self.progress, n_bands);
        self.progress.clear();
        self.progress.resize_with(n_bands, BandProgress::default);
        let progress = &self.progress[..];
        let (pairs_ready, gathers_ready) = (AtomicUsize::new(0), AtomicUsize::new(0));
        let failed = AtomicBool::new(false);
        let (pair_nanos, gather_nanos) = (AtomicU64::new(0), AtomicU64::new(0));
        let records = SharedSlice::new(records_all);
        let live = SharedSlice::new(live_all);
        let slots = SharedSlice::new(&mut self.pair_slots[..]);
        let forces = SharedSlice::new(&mut force_out[..]);
        let torques = SharedSlice::new(&mut torque_out[..]);
        let (pos, vel, omega) = (
            SharedSlice::new(&mut pos_all[..]),
            SharedSlice::new(&mut vel_all[..]),
            SharedSlice::new(&mut omega_all[..]),
        );
        // SAFETY: a pair task reads the particles of its band's pairs,
        // which all lie at or after the band's first particle (`Bands`),
        // while the sums that run meanwhile, of earlier bands, move only
        // particles before it; the sums of its own band and later ones
        // wait for it. Without `step`, nothing writes them.
        let motion = unsafe {
            Motion {
                pos: pos.column(),
                vel: vel.column(),
                omega: omega.column(),
            }
        };
        let (any_bad, any_far) = (AtomicBool::new(false), AtomicBool::new(false));
        // After this step's rebuild, if any: the lists are built, for every
        // particle.
        let ref_pos = &nl.ref_pos[..];
        debug_assert_eq!(ref_pos.len(), p.len());
        // The items, claimed in the order of `Bands::segments`: band 0's
        // pair tasks, band 1's, band 0's sums, band 2's pair tasks, band
        // 1's sums, … A band's sums wait until the pairs of every band up
        // to theirs are done; a band's pairs wait until the sums that read
        // the ring slots they overwrite are done. Each waits only on items
        // claimed before it, so the items run as a pipeline with no
        // barrier between bands: while one thread sums a band, another
        // evaluates the pairs of the band after next.
        let item = |i: usize| {
            let segment =
                bands.segments[bands.segments.partition_point(|s| s.first as usize <= i) - 1];
            let b = segment.band as usize;
            let band = bands.ends[b];
            let (pair_start, particle_start) = bands.starts(b);
            let k = i - segment.first as usize;
            if !segment.sums {
                let ready = || {
                    advance(&gathers_ready, progress, |q, b| {
                        q.gathers.load(Ordering::SeqCst) == bands.ends[b].sums
                    }) >= band.guard as usize
                };
                if !wait_for(ready, &failed) {
                    return;
                }
                let clock = Instant::now();
                let _abort = AbortOnUnwind(&failed);
                let from = pair_start + k * TASK_PAIRS;
                let to = (from + TASK_PAIRS).min(band.pairs as usize);
                // A band starts at a region's start, so each task is one
                // region of the histories.
                debug_assert!(pair_start.is_multiple_of(TASK_PAIRS));
                // SAFETY: task `k` of band `b` is the only item that touches
                // these pairs' records and live words, and these slots are
                // read only by sums of bands up to `b`, which run after this
                // item is done, or by sums that read pairs a ring's length
                // earlier, which `ready` waited for.
                let (records, slots, live) = unsafe {
                    (
                        records.range_mut(from..to),
                        slots.range_mut(from & mask..(from & mask) + (to - from)),
                        live.range_mut(from / LANES..to.div_ceil(LANES)),
                    )
                };
                with_batch(batch_constants, body, |batch| {
                    let args = (batch, &pairs_all[from..to], records, slots, live);
                    if sparse {
                        stage.task::<true>(motion, args);
                    } else {
                        stage.task::<false>(motion, args);
                    }
                });
                progress[b].pairs.fetch_add(1, Ordering::SeqCst);
                pair_nanos.fetch_add(clock.elapsed().as_nanos() as u64, Ordering::Relaxed);
                return;
            }
            let ready = || {
                advance(&pairs_ready, progress, |q, b| {
                    q.pairs.load(Ordering::SeqCst) == bands.ends[b].tasks
                }) > b
            };
            if !wait_for(ready, &failed) {
                return;
            }
            let clock = Instant::now();
            let _abort = AbortOnUnwind(&failed);
            let base = particle_start + k * GATHER_RUN;
            let len = GATHER_RUN.min(band.particles as usize - base);
            // SAFETY: sum item `k` of band `b` is the only item that writes
            // these particles' sums.
            let (forces, torques) = unsafe {
                (
                    forces.range_mut(base..base + len),
                    torques.range_mut(base..base + len),
                )
            };
            let radius = &radius[base..base + len];
            let adj_offsets = &adj_offsets[base..=base + len];
            let wall_offsets = &wall_offsets[base..=base + len];
            // With `step`, each particle is moved as soon as it is summed.
            let run = base..(base + len).min(owned).max(base);
            // SAFETY: every pair of these particles is done (`ready`) and
            // no later item reads them (see `motion`): this item alone
            // touches them now.
            let mut moving = step.as_ref().map(|step| unsafe {
                Moving {
                    step,
                    vel: vel.range_mut(run.clone()),
                    pos: pos.range_mut(run.clone()),
                    omega: omega.range_mut(run.clone()),
                    inv_mass: &p.inv_mass[run.clone()],
                    inv_inertia: &p.inv_inertia[run.clone()],
                    ref_pos: &ref_pos[run.clone()],
                }
            });
            let (mut bad, mut far) = (false, false);
            for (k, (f, tq)) in forces.iter_mut().zip(torques.iter_mut()).enumerate() {
                let entries = &adjacency[adj_offsets[k] as usize..adj_offsets[k + 1] as usize];
                // SAFETY: the pairs of these particles are all in bands up
                // to `b`, all done (`ready`), and their slots are not
                // overwritten before this item is done (the bands' guards).
                let (mut fs, mut ts) = unsafe {
                    if sparse {
                        if marked(stage.touched, base + k) {
                            gather_pairs::<D, true>(entries, &slots, mask, &live, radius[k])
                        } else {
                            // No pair of this particle has a slot: the sum
                            // of nothing, as the loop would leave it.
                            (D::V::ZERO, D::A::ZERO)
                        }
                    } else {
                        gather_pairs::<D, false>(entries, &slots, mask, &live, radius[k])
                    }
                };
                let (a, b) = (wall_offsets[k] as usize, wall_offsets[k + 1] as usize);
                for s in &wall_slots[a..b] {
                    fs += s.force;
                    ts += s.torque;
                }
                *f = fs;
                *tq = ts;
                if let Some(m) = &mut moving
                    && k < m.vel.len()
                {
                    bad |= m.step.update(
                        (&mut m.vel[k], &mut m.pos[k], &mut m.omega[k]),
                        (fs, ts),
                        (m.inv_mass[k], m.inv_inertia[k]),
                    );
                    far |= reach.passed(m.ref_pos[k], m.pos[k]);
                }
            }
            if bad {
                any_bad.store(true, Ordering::Relaxed);
            }
            if far {
                any_far.store(true, Ordering::Relaxed);
            }
            gather_nanos.fetch_add(clock.elapsed().as_nanos() as u64, Ordering::Relaxed);
            progress[b].gathers.fetch_add(1, Ordering::SeqCst);
        };
        let clock = Instant::now();
        if pairs_all.len() < 2 * PARALLEL_MIN {
            (0..bands.items).for_each(item);
        } else {
            team.for_each(bands.items, item);
        }
        // The pipeline's time, shared between the two stages as their
        // items' times were.
        let spent = clock.elapsed();
        let (pn, gn) = (
            pair_nanos.into_inner() as f64,
            gather_nanos.into_inner() as f64,
        );
        let pair_share = if pn + gn > 0.0 { pn / (pn + gn) } else { 1.0 };
        let pair_time = spent.mul_f64(pair_share);
        let gather_time = spent - pair_time;
        if step.is_some() {
            self.moves = (owned == w.particles.len()).then(|| Moves {
                generation: nl.generation(),
                step: w.step + 1,
                particles: owned,
                far: any_far.into_inner(),
            });
        }
        let p = &mut w.particles;
        (p.force, p.torque) = (force_out, torque_out);
        (p.pos, p.vel, p.omega) = (pos_all, vel_all, omega_all);
        let clock = Instant::now();
        // The next step's mode, from this step's share of touching pairs.
        let live = nl.pair_hist.count();
        self.sparse = self.forced_mode.unwrap_or(live * 8 < nl.pairs.len());
        self.timings.pair_forces += pair_time;
        self.timings.gather += gather_time + clock.elapsed();
        any_bad.into_inner()
    }

    /// Stage 6: leapfrog update v(t+Δt/2) = v(t−Δt/2) + a(t)Δt,
    /// x(t+Δt) = x(t) + v(t+Δt/2)Δt, the same for spin; time advances.
    pub fn integrate(&mut self, w: &mut World<D>) -> Result<(), StepError> {
        let clock = Instant::now();
        let team = team_of(&mut self.team);
        let step = Leapfrog::of(w);
        // In vacuum the fluid force is zero throughout: it is not read (one
        // stream fewer in a stage that is bound by memory traffic).
        let gas = w.gas.is_some();
        let p = &mut w.particles;
        let owned = p.owned;
        // Each particle tested against the lists as it moves (see `Moves`),
        // if they are built for these particles.
        let nl = &w.neighbours;
        let tested = nl.built && nl.ref_pos.len() == owned && owned == p.len();
        let (ref_pos, reach) = (&nl.ref_pos[..], nl.reach(&w.periodic));
        let any_far = AtomicBool::new(false);
        let (vel, pos, omega) = (
            &mut p.vel[..owned],
            &mut p.pos[..owned],
            &mut p.omega[..owned],
        );
        let (force, torque) = (&p.force[..owned], &p.torque[..owned]);
        let (inv_mass, inv_inertia) = (&p.inv_mass[..owned], &p.inv_inertia[..owned]);
        let fluid = gas.then(|| &p.fluid_force[..owned]);
        // In runs of particles with the arrays as local slices: the update
        // is then a plain loop body (a zip of eight parallel iterators cost
        // a third more instructions per particle).
        const RUN: usize = 1024;
        let any_bad = AtomicBool::new(false);
        team.for_chunks(
            (
                ChunksMut::new(vel, RUN),
                ChunksMut::new(pos, RUN),
                ChunksMut::new(omega, RUN),
            ),
            2 * PARALLEL_MIN / RUN,
            |c, (vel, pos, omega)| {
                let range = c * RUN..c * RUN + vel.len();
                let (force, torque) = (&force[range.clone()], &torque[range.clone()]);
                let (inv_mass, inv_inertia) =
                    (&inv_mass[range.clone()], &inv_inertia[range.clone()]);
                let ref_pos = tested.then(|| &ref_pos[range.clone()]);
                let fluid = fluid.map(|ff| &ff[range]);
                let (mut bad, mut far) = (false, false);
                for k in 0..vel.len() {
                    let f = match fluid {
                        Some(ff) => force[k] + ff[k],
                        None => force[k],
                    };
                    bad |= step.update(
                        (&mut vel[k], &mut pos[k], &mut omega[k]),
                        (f, torque[k]),
                        (inv_mass[k], inv_inertia[k]),
                    );
                    if let Some(r) = ref_pos {
                        far |= reach.passed(r[k], pos[k]);
                    }
                }
                if bad {
                    any_bad.store(true, Ordering::Relaxed);
                }
                if far {
                    any_far.store(true, Ordering::Relaxed);
                }
            },
        );
        self.moves = tested.then(|| Moves {
            generation: nl.generation(),
            step: w.step + 1,
            particles: owned,
            far: any_far.into_inner(),
        });
        self.timings.integrate += clock.elapsed();
        self.moved(w, any_bad.into_inner())
    }

    /// The end of stage 6: time advances; an error names the particle
    /// with the lowest id (whatever the storage order) whose state is not
    /// finite, looked for only when `any_bad`.
    fn moved(&mut self, w: &mut World<D>, any_bad: bool) -> Result<(), StepError> {
        w.time = (w.step + 1) as f64 * w.dt;
        w.step += 1;
        let p = &w.particles;
        let bad = if any_bad {
            (0..p.owned)
                .filter(|&i| !(p.pos[i].is_finite() && p.vel[i].is_finite()))
                .map(|i| p.id[i])
                .min()
        } else {
            None
        };
        if let Some(id) = bad {
            return Err(StepError::NonFinite {
                id,
                time: w.time,
                step: w.step,
            });
        }
        Ok(())
    }

    /// Stage 5: gas coupling (physics.md §2) every `interval` steps —
    /// deposit the particles, advance the gas, renew `fluid_force`.
    /// Returns the gas step's report when one was taken.
    pub fn couple_gas(&mut self, w: &mut World<D>) -> Option<StepReport> {
        let gas = w.gas.as_mut()?;
        let clock = Instant::now();
        let rep = gas.couple(&mut w.particles, w.step, w.time, w.dt);
        self.timings.gas += clock.elapsed();
        rep
    }

    /// Forget what the last move found (see [`Moves`]): the next step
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::BenchConfig;
    use crate::dem::contact::batch::Path;
    use crate::dem::dim::Dim3;
    use crate::dem::pair_history::PairHistories;
    use glam::DVec3;

    /// The sparse and the dense pair modes give the same bits, whatever
    /// the state: a flowing block whose touching share starts high and
    /// falls below the switch, stepped always sparse, always dense and
    /// adaptively (which then switches).
    #[test]
    fn sparse_and_dense_pair_modes_agree_bitwise() {
        let cfg = BenchConfig::for_particles(Dimension::Three, 1000, true);
        // One size (the sparse mode's shortcut for one reach), and sizes
        // varied by up to 1 % (each pair's own radii).
        for spread in [0.0, 0.005] {
            check_modes_agree(&cfg, spread);
        }
    }

    fn check_modes_agree(cfg: &BenchConfig, spread: f64) {
        let digest = |mode: Option<bool>| {
            let mut w = cfg.world::<Dim3>().unwrap();
            for (k, r) in w.particles.radius.iter_mut().enumerate() {
                *r *= 1.0 + spread * (k % 3) as f64;
            }
            let mut stepper = Stepper::new();
            if let Some(sparse) = mode {
                stepper.force_mode(sparse);
            }
            let mut modes = [false; 2];
            for _ in 0..400 {
                stepper.step(&mut w).unwrap();
                modes[usize::from(stepper.sparse)] = true;
            }
            (w.state_digest(), modes)
        };
        let (adaptive, modes) = digest(None);
        assert_eq!(modes, [true, true], "the adaptive run used both modes");
        assert_eq!(digest(Some(true)).0, adaptive);
        assert_eq!(digest(Some(false)).0, adaptive);
    }

    /// The banded schedule with its ring of slots gives the same bits as
    /// one pass over all pairs, then all particles, then the move: a
    /// flowing block (rebuilt, dense then sparse) stepped in bands of 1024
    /// pairs, on one, two and three threads, with the particles moved in
    /// the pipeline and not, and in one band on one thread, moved after.
    #[test]
    fn bands_and_slot_ring_change_no_bit() {
        let cfg = BenchConfig::for_particles(Dimension::Three, 3000, true);
        let run = |band_pairs: usize, threads: usize, fused: bool| {
            let mut w = cfg.world::<Dim3>().unwrap();
            let mut stepper = Stepper::new();
            stepper.set_band_pairs(band_pairs);
            let (mut banded, mut modes) = (0, [false; 2]);
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            for _ in 0..700 {
                pool.install(|| advance(&mut stepper, &mut w, fused))
                    .unwrap();
                let b = &stepper.bands;
                if b.ends.len() > 1 {
                    assert!(
                        b.slots < w.neighbours.pairs.len(),
                        "a ring, not a slot per pair"
                    );
                    assert_eq!(stepper.pair_slots.len(), b.slots);
                    banded += 1;
                    modes[usize::from(stepper.sparse)] = true;
                }
            }
            (w.state_digest(), banded, modes, w.neighbours.rebuilds)
        };
        let (one, one_banded, _, _) = run(1 << 40, 1, false);
        // The band pipeline on one thread, and on two and three, where its
        // items wait for one another, with the particles moved in it
        // (`step` in vacuum) and in a pass of their own.
        for threads in [1, 2, 3] {
            for fused in [true, false] {
                let (bands, banded, modes, rebuilds) = run(TASK_PAIRS, threads, fused);
                assert_eq!(one_banded, 0);
                assert_eq!(banded, 700, "every step ran in bands");
                assert_eq!(modes, [true, true], "in both pair modes");
                assert!(rebuilds > 1, "across rebuilds: {rebuilds}");
                assert_eq!(
                    bands, one,
                    "{threads} threads, moved in the pipeline: {fused}"
                );
            }
        }
    }

    /// One step in vacuum, the particles moved in the force pipeline
    /// (`fused`) or in a pass of their own.
    fn advance(
        stepper: &mut Stepper<Dim3>,
        w: &mut World<Dim3>,
        fused: bool,
    ) -> Result<(), StepError> {
        if fused {
            stepper.forces_and_move(w)
        } else {
            stepper.compute_forces(w);
            stepper.integrate(w)
        }
    }

    /// The rebuild decision from what the last move found is the full
    /// scan's, step after step, with the particles moved in the force
    /// pipeline and in a pass of their own: a flowing block that rebuilds.
    /// A stepper told to forget reads the positions again.
    #[test]
    fn the_last_move_decides_as_the_scan() {
        let cfg = BenchConfig::for_particles(Dimension::Three, 3000, true);
        for fused in [true, false] {
            let mut w = cfg.world::<Dim3>().unwrap();
            let mut stepper = Stepper::new();
            let (mut held, mut far) = (0, 0);
            for _ in 0..700 {
                if let Some(m) = stepper.moves.filter(|m| m.holds(&w)) {
                    let (nl, p) = (&w.neighbours, &w.particles);
                    let scan = nl.needs_rebuild(p, &w.walls, w.time, &w.periodic);
                    let stale = nl.stale(p, &w.walls, w.time);
                    assert_eq!(m.far || stale, scan, "step {}, fused: {fused}", w.step);
                    held += 1;
                    far += usize::from(m.far);
                }
                advance(&mut stepper, &mut w, fused).unwrap();
            }
            assert!(
                held >= 699 && far >= 2,
                "held {held}, far {far}, fused: {fused}"
            );
            // Particles moved by hand, by a skin: the next step rebuilds.
            let skin = w.neighbours.skin;
            for x in &mut w.particles.pos {
                x.x += skin;
            }
            stepper.forget_moves();
            let rebuilds = w.neighbours.rebuilds;
            stepper.step(&mut w).unwrap();
            assert_eq!(w.neighbours.rebuilds, rebuilds + 1);
        }
    }

    /// A particle whose state is not finite after a step is named, the
    /// one with the lowest id, the same whether the particles are moved
    /// in the force pipeline or in a pass of their own.
    #[test]
    fn a_non_finite_particle_is_named() {
        let cfg = BenchConfig::for_particles(Dimension::Three, 1000, true);
        let named = |fused: bool| {
            let mut w = cfg.world::<Dim3>().unwrap();
            let mut stepper = Stepper::new();
            stepper.step(&mut w).unwrap();
            // Two particles far apart in storage (their neighbours' forces
            // turn non-finite with them).
            let n = w.particles.len();
            w.particles.vel[10].x = f64::NAN;
            w.particles.vel[n - 10].y = f64::INFINITY;
            let got = advance(&mut stepper, &mut w, fused);
            let Err(StepError::NonFinite { id, step, .. }) = got else {
                panic!("fused: {fused}: {got:?}");
            };
            assert_eq!(step, 2);
            let p = &w.particles;
            let bad: Vec<u64> = (0..n)
                .filter(|&i| !(p.pos[i].is_finite() && p.vel[i].is_finite()))
                .map(|i| p.id[i])
                .collect();
            assert!(bad.len() >= 2, "{bad:?}");
            assert_eq!(Some(&id), bad.iter().min(), "fused: {fused}");
            (id, w.state_digest())
        };
        assert_eq!(named(true), named(false));
    }

    /// The packing of the histories changes no bit: a flowing block
    /// (rebuilt, dense then sparse, in several bands) stepped as it comes,
    /// and with its histories unpacked and packed again before every step
    /// (which drops the records of contacts that just broke), ends in the
    /// same state.
    #[test]
    fn packing_of_the_histories_changes_no_bit() {
        let cfg = BenchConfig::for_particles(Dimension::Three, 3000, true);
        let run = |repack: bool| {
            let mut w = cfg.world::<Dim3>().unwrap();
            let mut stepper = Stepper::new();
            stepper.set_band_pairs(TASK_PAIRS);
            let (mut dropped, mut modes) = (0, [false; 2]);
            for _ in 0..500 {
                if repack {
                    let h = &mut w.neighbours.pair_hist;
                    let packed = PairHistories::from_aligned(&h.to_aligned());
                    dropped += h.count() - packed.count();
                    *h = packed;
                }
                stepper.step(&mut w).unwrap();
                modes[usize::from(stepper.sparse)] = true;
            }
            (w.state_digest(), dropped, w.neighbours.rebuilds, modes)
        };
        let (plain, _, rebuilds, modes) = run(false);
        let (repacked, dropped, _, _) = run(true);
        assert!(rebuilds > 2, "rebuilt during the run: {rebuilds}");
        assert_eq!(modes, [true, true], "in both pair modes");
        assert!(dropped > 0, "records of broken contacts were dropped");
        assert_eq!(plain, repacked);
    }

    /// The pair stage's new histories are, bit for bit, what `evaluate`
    /// gives each listed pair from its old one, in a flowing block of two
    /// materials, one adhesive: its A–A pairs are evaluated at once and
    /// written between the batched A–B and B–B ones of the same region,
    /// so the packed store sees interleaved writes, contacts forming and
    /// breaking (and JKR contacts held apart), regions whose records grow
    /// in number, across rebuilds and in both pair modes.
    #[test]
    fn pair_stage_histories_match_evaluate_with_an_adhesive_material() {
        let cfg = BenchConfig::for_particles(Dimension::Three, 3000, true);
        let mut case = cfg.case();
        let mut sticky = case.materials[0].clone();
        sticky.name = "sticky".into();
        sticky.surface_energy = 0.2;
        case.materials.push(sticky);
        for (k, q) in case.particles.iter_mut().enumerate() {
            // Along the lattice's first axis A–B pairs, along the others
            // A–A and B–B.
            if k % 2 == 0 {
                q.material = 1;
            }
        }
        let bench = cfg.world::<Dim3>().unwrap();
        let mut w = World::<Dim3>::from_case(&case);
        (w.dt, w.neighbours.skin) = (bench.dt, bench.neighbours.skin);
        let mut stepper = Stepper::new();
        stepper.set_band_pairs(TASK_PAIRS);
        let (mut modes, mut active) = ([false; 2], [0usize; 2]);
        for step in 0..500 {
            if step % 5 == 0 {
                // The lists this step's pair stage will use.
                let (t, periodic) = (w.time, w.periodic);
                if w.neighbours
                    .needs_rebuild(&w.particles, &w.walls, t, &periodic)
                {
                    w.neighbours
                        .rebuild(&mut w.particles, &w.walls, t, &periodic);
                }
                // At every other check, two pairs in five start afresh (a
                // state as valid as any for this comparison): in a dense
                // bed, a region's records then grow in number during the
                // pass, and its writes overtake the reads not yet done.
                let mut want = w.neighbours.pair_hist.to_aligned();
                if step % 10 == 5 {
                    for (k, h) in want.iter_mut().enumerate() {
                        if k % 5 < 2 {
                            *h = ContactHistory::default();
                        }
                    }
                    w.neighbours.pair_hist = PairHistories::from_aligned(&want);
                }
                let (p, nl) = (&w.particles, &w.neighbours);
                let (dt, inv_dt) = (w.dt, 1.0 / w.dt);
                for (q, h) in nl.pairs.iter().zip(want.iter_mut()) {
                    let (i, j) = (q.first as usize, q.second as usize);
                    let d = separation(&w.periodic, p.pos[i], p.pos[j]);
                    let kin = pair_kinematics::<Dim3>(p, &Motion::of(p), i, j, d, dt, inv_dt);
                    let pc = w
                        .table
                        .particle_particle(p.material[i] as usize, p.material[j] as usize);
                    evaluate(&kin, pc, h);
                    if h.active {
                        active[usize::from(pc.adhesive())] += 1;
                    }
                }
                let rebuilds = w.neighbours.rebuilds;
                stepper.compute_forces(&mut w);
                assert_eq!(w.neighbours.rebuilds, rebuilds, "the same lists");
                let got = w.neighbours.pair_hist.to_aligned();
                for (k, (g, e)) in got.iter().zip(&want).enumerate() {
                    // Debug prints every f64 exactly (and −0 as −0).
                    assert_eq!(format!("{g:?}"), format!("{e:?}"), "step {step}, pair {k}");
                }
                modes[usize::from(stepper.sparse)] = true;
                stepper.couple_gas(&mut w);
                stepper.integrate(&mut w).unwrap();
            } else {
                stepper.step(&mut w).unwrap();
            }
        }
        assert!(
            w.neighbours.rebuilds > 2,
            "rebuilt: {}",
            w.neighbours.rebuilds
        );
        assert_eq!(modes, [true, true], "in both pair modes");
        assert!(
            active.iter().all(|&a| a > 1000),
            "active contacts checked, not adhesive / adhesive: {active:?}"
        );
    }

    /// The pair loop's batch path (kinematics formed in the kernel) gives
    /// bitwise what `pair_kinematics` + `evaluate` give, for every candidate
    /// pair of a flowing lattice (contacts loading, unloading, forming and
    /// breaking, pairs apart), with every kernel variant the CPU has, and
    /// with R* and m* formed per pair or set once for the one body size
    /// (`Batch::use_bodies`).
    #[test]
    fn batched_pairs_match_evaluate_bitwise() {
        let cfg = BenchConfig::for_particles(Dimension::Three, 1000, true);
        let mut w = cfg.world::<Dim3>().unwrap();
        let mut stepper = Stepper::new();
        let body = same_body(&w.particles);
        assert!(body.is_some(), "the bench powder is of one size");
        let mut checked = [0usize; 2];
        for step in 0..60 {
            stepper.step(&mut w).unwrap();
            if step % 10 != 9 {
                continue;
            }
            let (p, nl) = (&w.particles, &w.neighbours);
            let (dt, inv_dt) = (w.dt, 1.0 / w.dt);
            for (path, body) in Path::available().flat_map(|p| [(p, None), (p, body)]) {
                let aligned = nl.pair_hist.to_aligned();
                for (pairs, hist) in nl.pairs.chunks(LANES).zip(aligned.chunks(LANES)) {
                    let mut b = Batch::default();
                    b.use_bodies(body);
                    for (k, (q, h)) in pairs.iter().zip(hist).enumerate() {
                        let (i, j) = (q.first as usize, q.second as usize);
                        let d = separation(&w.periodic, p.pos[i], p.pos[j]);
                        let pc = w.table.particle_particle(0, 0);
                        b.push_pair(
                            k as u32,
                            d,
                            [p.vel[i], p.vel[j]],
                            [p.omega[i], p.omega[j]],
                            [p.radius[i], p.radius[j]],
                            [p.mass[i], p.mass[j]],
                            pc,
                            h,
                        );
                    }
                    b.run_pairs_on::<DVec3>(dt, inv_dt, path);
                    for l in 0..b.len {
                        let q = &pairs[l];
                        let (i, j) = (q.first as usize, q.second as usize);
                        let d = separation(&w.periodic, p.pos[i], p.pos[j]);
                        let kin = pair_kinematics::<Dim3>(p, &Motion::of(p), i, j, d, dt, inv_dt);
                        let pc = w.table.particle_particle(0, 0);
                        let mut want = hist[l];
                        let cf = evaluate(&kin, pc, &mut want);
                        assert_eq!(b.aux[l].to_bits(), (0.5 * kin.overlap).to_bits());
                        assert_eq!(b.overlap(l).to_bits(), kin.overlap.to_bits());
                        if kin.overlap > 0.0 {
                            let mut got = hist[l];
                            got.active = true;
                            b.history(l, &mut got);
                            // Debug prints every f64 exactly (and −0 as −0).
                            assert_eq!(
                                format!("{got:?}"),
                                format!("{want:?}"),
                                "{path:?} {body:?}"
                            );
                            let bits = |v: DVec3| v.to_array().map(f64::to_bits);
                            let (force, _) = b.forces::<DVec3>(l);
                            assert_eq!(bits(force), bits(cf.on_first), "{path:?} {body:?}");
                            let moment = Dim3::cross_vv(kin.normal, cf.tangential_on_first);
                            assert_eq!(bits(b.moment(l)), bits(moment), "{path:?} {body:?}");
                            checked[0] += 1;
                        } else {
                            let k2 = b.kinematics::<DVec3>(l);
                            assert_eq!(k2.normal, kin.normal);
                            assert_eq!(k2.d_delta_t, kin.d_delta_t);
                            assert_eq!(k2.d_overlap.to_bits(), kin.d_overlap.to_bits());
                            assert_eq!(k2.r_star.to_bits(), kin.r_star.to_bits());
                            assert_eq!(k2.m_star.to_bits(), kin.m_star.to_bits());
                            checked[1] += 1;
                        }
                    }
                }
            }
        }
        assert!(
            checked.iter().all(|&c| c > 100),
            "touching / apart: {checked:?}"
        );
    }
}
