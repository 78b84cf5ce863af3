//! The band pipeline: the pair stage and the gather of one step as one
//! team loop, band by band over the pair list, with no barrier between
//! bands (see `Bands` for the schedule, `Pipeline` for the waits).
//! What an item computes is the stepper's ([`crate::dem::step`]); when it
//! may run is decided here (see the soundness rules of [`super`]).

use crate::dem::buffers::reserve_total;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// One band: the pairs before `pairs` are evaluated once it is done, and
/// with them every pair of each particle before `particles`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Band {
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
/// sums, from item `first` on (see [`Pipeline::item`]).
#[derive(Debug, Clone, Copy)]
struct Segment {
    first: u32,
    band: u32,
    sums: bool,
}

/// A band's pair tasks and sums done in the current step.
#[derive(Debug, Default)]
pub(crate) struct BandProgress {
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

/// What the plan reads of a pair list: its version, its length, each
/// pair's lower storage index, and each particle's adjacency row
/// (`adjacency[adj_offsets[i]..adj_offsets[i + 1]]`, pair index × 2, + 1
/// when the particle is the pair's second).
pub(crate) struct Listing<'a, L: Fn(usize) -> usize> {
    pub generation: u64,
    pub pairs: usize,
    pub lower: L,
    pub adjacency: &'a [u32],
    pub adj_offsets: &'a [u32],
}

/// The pair stage's schedule in bands of `size` pairs, and the ring of
/// slots it needs.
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
pub(crate) struct Bands {
    /// Pairs per band (a power of two and a multiple of `task`).
    size: usize,
    /// Pairs per pair task and particles per sum item.
    task: usize,
    run: usize,
    ends: Vec<Band>,
    pub mask: usize,
    /// The ring's length.
    pub slots: usize,
    /// The pipeline's items (every band's pair tasks and sums), and their
    /// order.
    pub items: usize,
    segments: Vec<Segment>,
    /// Whether the plan is for more than one thread (see [`Bands::plan`]).
    lag: bool,
    /// The lists and particle count the plan is for.
    generation: u64,
    pairs: usize,
    particles: usize,
}

impl Bands {
    /// No plan yet, for bands of `size` pairs, pair tasks of `task` pairs
    /// and sum items of `run` particles.
    pub fn new(size: usize, task: usize, run: usize) -> Self {
        Bands {
            size,
            task,
            run,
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

    /// The number of bands planned.
    #[cfg(test)]
    pub fn count(&self) -> usize {
        self.ends.len()
    }

    /// Whether the plan is for lists `generation` of `pairs` pairs over
    /// `particles` particles, with the lag or not.
    pub fn fits(&self, generation: u64, pairs: usize, particles: usize, lag: bool) -> bool {
        self.lag == lag
            && self.generation == generation
            && self.pairs == pairs
            && self.particles == particles
    }

    /// The schedule for the lists `list`; with `lag`, each band's sums come
    /// after the next band's pairs (for more than one thread).
    pub fn plan<L: Fn(usize) -> usize>(
        &mut self,
        list: Listing<'_, L>,
        particles: usize,
        lag: bool,
    ) {
        self.lag = lag;
        let n_pairs = list.pairs;
        (self.generation, self.pairs, self.particles) = (list.generation, n_pairs, particles);
        let lower = list.lower;
        let size = self.size;
        debug_assert!(size.is_power_of_two() && size.is_multiple_of(self.task));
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
            let rows =
                &list.adjacency[list.adj_offsets[from] as usize..list.adj_offsets[upto] as usize];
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
            b.tasks = (b.pairs - start.0).div_ceil(self.task as u32);
            b.sums = (b.particles - start.1).div_ceil(self.run as u32);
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

/// One step's run of the pipeline planned in [`Bands`]: the items'
/// progress, by band, and the time they took.
pub(crate) struct Pipeline<'a> {
    bands: &'a Bands,
    /// Each band's items done in this step.
    progress: &'a [BandProgress],
    /// The leading bands whose pair tasks, and whose sums, are all done
    /// (see [`advance`]).
    pairs_ready: AtomicUsize,
    gathers_ready: AtomicUsize,
    /// An item panicked: the others stop waiting.
    failed: AtomicBool,
    pair_nanos: AtomicU64,
    gather_nanos: AtomicU64,
}

impl<'a> Pipeline<'a> {
    /// A run of `bands`' items, with `progress` (reused from step to step)
    /// cleared for it.
    pub fn new(bands: &'a Bands, progress: &'a mut Vec<BandProgress>) -> Self {
        let n_bands = bands.ends.len();
        reserve_total(progress, n_bands);
        progress.clear();
        progress.resize_with(n_bands, BandProgress::default);
        Pipeline {
            bands,
            progress: &progress[..],
            pairs_ready: AtomicUsize::new(0),
            gathers_ready: AtomicUsize::new(0),
            failed: AtomicBool::new(false),
            pair_nanos: AtomicU64::new(0),
            gather_nanos: AtomicU64::new(0),
        }
    }

    /// Run item `i` of the loop over the pipeline's items, claimed in the
    /// order of `Bands::segments`: band 0's pair tasks, band 1's, band 0's
    /// sums, band 2's pair tasks, band 1's sums, … A band's sums wait until
    /// the pairs of every band up to theirs are done; a band's pairs wait
    /// until the sums that read the ring slots they overwrite are done.
    /// Each waits only on items claimed before it, so the items run as a
    /// pipeline with no barrier between bands: while one thread sums a
    /// band, another evaluates the pairs of the band after next.
    ///
    /// A pair task is `pairs(start, end, k)`: task k of the band whose
    /// pairs are `start..end`; a sum item `sums(start, end, k)`: item k of
    /// the band whose particles are `start..end`.
    #[inline(always)]
    pub fn item(
        &self,
        i: usize,
        pairs: impl FnOnce(usize, usize, usize),
        sums: impl FnOnce(usize, usize, usize),
    ) {
        let (bands, progress, failed) = (self.bands, self.progress, &self.failed);
        let segment = bands.segments[bands.segments.partition_point(|s| s.first as usize <= i) - 1];
        let b = segment.band as usize;
        let band = bands.ends[b];
        let (pair_start, particle_start) = bands.starts(b);
        let k = i - segment.first as usize;
        if !segment.sums {
            let ready = || {
                advance(&self.gathers_ready, progress, |q, b| {
                    q.gathers.load(Ordering::SeqCst) == bands.ends[b].sums
                }) >= band.guard as usize
            };
            if !wait_for(ready, failed) {
                return;
            }
            let clock = Instant::now();
            let _abort = AbortOnUnwind(failed);
            pairs(pair_start, band.pairs as usize, k);
            progress[b].pairs.fetch_add(1, Ordering::SeqCst);
            self.pair_nanos
                .fetch_add(clock.elapsed().as_nanos() as u64, Ordering::Relaxed);
            return;
        }
        let ready = || {
            advance(&self.pairs_ready, progress, |q, b| {
                q.pairs.load(Ordering::SeqCst) == bands.ends[b].tasks
            }) > b
        };
        if !wait_for(ready, failed) {
            return;
        }
        let clock = Instant::now();
        let _abort = AbortOnUnwind(failed);
        sums(particle_start, band.particles as usize, k);
        self.gather_nanos
            .fetch_add(clock.elapsed().as_nanos() as u64, Ordering::Relaxed);
        progress[b].gathers.fetch_add(1, Ordering::SeqCst);
    }

    /// The pipeline's wall-clock time `spent`, shared between the pair
    /// stage and the gather as their items' times were.
    pub fn shares(self, spent: Duration) -> (Duration, Duration) {
        let (pn, gn) = (
            self.pair_nanos.into_inner() as f64,
            self.gather_nanos.into_inner() as f64,
        );
        let pair_share = if pn + gn > 0.0 { pn / (pn + gn) } else { 1.0 };
        let pair_time = spent.mul_f64(pair_share);
        (pair_time, spent - pair_time)
    }
}
