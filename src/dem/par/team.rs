//! A fixed team of threads for the step's parallel loops.
//!
//! Why not rayon here: a step is some twenty short parallel loops (the
//! wall pass, a pair pass and a gather per band, the integration), each a
//! fraction of a millisecond. Between two of them a rayon worker that
//! finds no work yields a few dozen times and then sleeps on a futex, and
//! the next loop must wake it; a join also waits for the half it handed
//! to a worker that is slow to wake. On a virtual machine whose idle vCPU
//! the host takes back, each wake-up cost far more than the loop: on two
//! vCPUs a 50,000-particle bench took some 15,000 voluntary context
//! switches in 800 steps, and its second thread was idle four tenths of
//! the time. rayon's sleep policy cannot be tuned. The team's threads
//! wait for the next loop by spinning, then by yielding, and only then
//! park, and a loop returns as soon as its items are done, without
//! waiting for a member that never arrived.
//!
//! A loop is a number of items, claimed one at a time in increasing
//! order by whichever member is free (the caller included), so the work
//! spreads by itself when one vCPU is slowed. What an item computes must
//! not depend on who runs it; every loop of the step writes per-item
//! outputs, so the results are the same on any number of threads.
//!
//! The rest of the program (neighbour rebuilds, the gas, outputs) keeps
//! rayon; the team's threads, parked or yielding, leave its workers the
//! CPUs.

use std::marker::PhantomData;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long a member spins on the claim word after a loop before it
/// starts yielding, and how long it yields before it parks. A step's
/// loops follow one another within microseconds; between steps of a run
/// with observers the gap can be milliseconds.
const SPIN: Duration = Duration::from_micros(100);
const YIELD: Duration = Duration::from_millis(2);

/// Items a loop can have; a longer loop is claimed in blocks of
/// consecutive items (the claim word holds the index in 16 bits).
const MAX_CLAIMS: usize = u16::MAX as usize;

/// The claim word: the loop's generation (32 bits), its claim count
/// (16 bits) and the next claim (16 bits), changed only as one, so that a
/// member that loaded it for one loop can never claim in the next.
fn claim_word(generation: u32, claims: usize, next: usize) -> u64 {
    u64::from(generation) << 32 | (claims as u64) << 16 | next as u64
}

fn claim_parts(word: u64) -> (u32, usize, usize) {
    (
        (word >> 32) as u32,
        (word >> 16 & 0xffff) as usize,
        (word & 0xffff) as usize,
    )
}

type Job = *const (dyn Fn(usize) + Sync);

struct Shared {
    claim: AtomicU64,
    /// Claims of the current loop finished (its caller waits for all).
    done: AtomicUsize,
    /// The current loop's body; read only by a member holding a claim of
    /// it, so never after the loop has returned.
    job: JobCell,
    /// Items per claim in the current loop, and the item count.
    block: AtomicUsize,
    items: AtomicUsize,
    /// A member's body panicked in the current loop.
    panicked: AtomicBool,
    stop: AtomicBool,
    sleepers: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

/// The job pointer, in a plain cell (a fat pointer does not fit an
/// atomic): it is written only while no claim of any loop is open.
struct JobCell(std::cell::UnsafeCell<Option<Job>>);

// SAFETY: (par 1) written by the caller only while no claim is open
// (before the claim word of a new loop is published, with release
// ordering) and read by members only while they hold a claim of that loop
// (after acquiring the claim word).
unsafe impl Sync for JobCell {}
// SAFETY: (par 1) as for `Sync`: the pointer is only ever dereferenced
// under a claim, whichever thread holds the cell.
unsafe impl Send for JobCell {}

/// A team of `threads` threads: the caller of [`Team::for_each`] and
/// `threads − 1` members of its own.
pub struct Team {
    shared: Arc<Shared>,
    members: Vec<JoinHandle<()>>,
    generation: std::cell::Cell<u32>,
}

impl std::fmt::Debug for Team {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Team({} threads)", self.threads())
    }
}

impl Team {
    /// A team of `threads` (at least one: the caller alone).
    pub fn new(threads: usize) -> Self {
        let shared = Arc::new(Shared {
            claim: AtomicU64::new(claim_word(0, 0, 0)),
            done: AtomicUsize::new(0),
            job: JobCell(std::cell::UnsafeCell::new(None)),
            block: AtomicUsize::new(1),
            items: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            sleepers: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let members = (1..threads.max(1))
            .map(|k| {
                let shared = Arc::clone(&shared);
                std::thread::Builder::new()
                    .name(format!("diefill-team-{k}"))
                    .spawn(move || member(&shared))
                    .expect("cannot start a thread of the step's team")
            })
            .collect();
        Team {
            shared,
            members,
            generation: std::cell::Cell::new(0),
        }
    }

    pub fn threads(&self) -> usize {
        self.members.len() + 1
    }

    /// Call `f(i)` once for each `i` in `0..n`, on the team's threads and
    /// the caller's; returns when every call has returned. A panic in any
    /// call is raised here once all are done.
    pub fn for_each(&self, n: usize, f: impl Fn(usize) + Sync) {
        if n < 2 || self.members.is_empty() {
            (0..n).for_each(f);
            return;
        }
        let block = n.div_ceil(MAX_CLAIMS);
        let claims = n.div_ceil(block);
        let s = &*self.shared;
        let generation = self.generation.get().wrapping_add(1);
        self.generation.set(generation);
        let job: &(dyn Fn(usize) + Sync) = &f;
        // SAFETY: (par 1, par 2) the lifetime is erased for the members;
        // `job` is read only under a claim of this loop, and this call
        // returns only once every claim is done, so no member reads it
        // after `f` is gone.
        let job: Job = unsafe { std::mem::transmute::<&(dyn Fn(usize) + Sync), Job>(job) };
        // SAFETY: (par 1) no claim of any loop is open (the last loop's
        // claims are all done), so no member reads the cell now.
        unsafe { *s.job.0.get() = Some(job) };
        s.block.store(block, Ordering::Relaxed);
        s.items.store(n, Ordering::Relaxed);
        s.done.store(0, Ordering::Relaxed);
        s.claim
            .store(claim_word(generation, claims, 0), Ordering::SeqCst);
        if s.sleepers.load(Ordering::SeqCst) > 0 {
            let _guard = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        let mine = catch_unwind(AssertUnwindSafe(|| work(s, generation)));
        if mine.is_err() {
            // The claim the caller held when its body panicked.
            s.done.fetch_add(1, Ordering::Release);
        }
        let mut spins = 0u32;
        while s.done.load(Ordering::Acquire) < claims {
            spins = spins.wrapping_add(1);
            if spins.is_multiple_of(1024) {
                // A member holding a claim was descheduled: give the CPU.
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
        }
        if let Err(e) = mine {
            resume_unwind(e);
        }
        if s.panicked.swap(false, Ordering::Relaxed) {
            panic!("a thread of the step's team panicked");
        }
    }
}

impl Drop for Team {
    fn drop(&mut self) {
        let s = &*self.shared;
        s.stop.store(true, Ordering::SeqCst);
        let generation = self.generation.get().wrapping_add(1);
        s.claim
            .store(claim_word(generation, 0, 0), Ordering::SeqCst);
        {
            let _guard = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.wake.notify_all();
        }
        for m in self.members.drain(..) {
            let _ = m.join();
        }
    }
}

/// Claim and run items of loop `generation` until none is left (or the
/// loop is over).
fn work(s: &Shared, generation: u32) {
    let mut word = s.claim.load(Ordering::Acquire);
    loop {
        let (g, claims, next) = claim_parts(word);
        if g != generation || next >= claims {
            return;
        }
        match s
            .claim
            .compare_exchange_weak(word, word + 1, Ordering::Acquire, Ordering::Acquire)
        {
            Ok(_) => {
                // SAFETY: (par 1) this thread holds claim `next` of the
                // current loop, whose caller waits for it before `job`
                // changes.
                let job = unsafe { (*s.job.0.get()).expect("a loop's body") };
                let (block, items) = (
                    s.block.load(Ordering::Relaxed),
                    s.items.load(Ordering::Relaxed),
                );
                // SAFETY: (par 1, par 2) the body `job` points to outlives
                // every claim of its loop, and this one is still open.
                let f = unsafe { &*job };
                for i in next * block..((next + 1) * block).min(items) {
                    f(i);
                }
                s.done.fetch_add(1, Ordering::Release);
                word = s.claim.load(Ordering::Acquire);
            }
            Err(now) => word = now,
        }
    }
}

/// A member's life: wait for a loop, work on it, again until the team is
/// dropped.
fn member(s: &Shared) {
    // The team's first generation, not the one current when this thread
    // starts (a loop may already be open then).
    let mut seen = 0;
    loop {
        let generation = wait(s, seen);
        if s.stop.load(Ordering::Acquire) {
            return;
        }
        seen = generation;
        if catch_unwind(AssertUnwindSafe(|| work(s, generation))).is_err() {
            // The claim it held is counted done by `work`'s caller here,
            // so that the loop's caller does not wait for ever.
            s.panicked.store(true, Ordering::Relaxed);
            s.done.fetch_add(1, Ordering::Release);
        }
    }
}

/// Wait until the claim word's generation differs from `seen`: spin,
/// then yield, then park.
fn wait(s: &Shared, seen: u32) -> u32 {
    let start = Instant::now();
    let mut spins = 0u32;
    loop {
        let g = claim_parts(s.claim.load(Ordering::Acquire)).0;
        if g != seen {
            return g;
        }
        spins = spins.wrapping_add(1);
        if !spins.is_multiple_of(64) {
            std::hint::spin_loop();
            continue;
        }
        let waited = start.elapsed();
        if waited < SPIN {
            std::hint::spin_loop();
        } else if waited < YIELD {
            std::thread::yield_now();
        } else {
            let guard = s.lock.lock().unwrap_or_else(|e| e.into_inner());
            s.sleepers.fetch_add(1, Ordering::SeqCst);
            let guard = s
                .wake
                .wait_while(guard, |_| {
                    claim_parts(s.claim.load(Ordering::SeqCst)).0 == seen
                })
                .unwrap_or_else(|e| e.into_inner());
            s.sleepers.fetch_sub(1, Ordering::SeqCst);
            drop(guard);
        }
    }
}

/// A mutable slice cut into chunks of `size`, each handed out once by
/// [`Team::for_chunks`].
pub struct ChunksMut<'a, T> {
    ptr: *mut T,
    len: usize,
    size: usize,
    _life: PhantomData<&'a mut [T]>,
}

// SAFETY: (par 3) it hands out disjoint `&mut [T]` to different threads
// (each chunk once), which is what `&mut [T]: Send` allows.
unsafe impl<T: Send> Sync for ChunksMut<'_, T> {}
// SAFETY: (par 3) it stands for a `&mut [T]`, which is `Send` for
// `T: Send`.
unsafe impl<T: Send> Send for ChunksMut<'_, T> {}

impl<'a, T> ChunksMut<'a, T> {
    pub fn new(slice: &'a mut [T], size: usize) -> Self {
        assert!(size > 0);
        ChunksMut {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            size,
            _life: PhantomData,
        }
    }
}

/// Chunked mutable slices walked together (as `zip` does, up to the
/// shortest).
pub trait Chunks: Sync {
    type Item;
    fn count(&self) -> usize;
    /// # Safety
    /// Each `c` below `count()` is taken at most once in the value's
    /// life.
    unsafe fn take(&self, c: usize) -> Self::Item;
}

impl<'a, T: Send> Chunks for ChunksMut<'a, T> {
    type Item = &'a mut [T];
    fn count(&self) -> usize {
        self.len.div_ceil(self.size)
    }
    unsafe fn take(&self, c: usize) -> &'a mut [T] {
        let start = c * self.size;
        debug_assert!(start < self.len);
        let len = self.size.min(self.len - start);
        // SAFETY: (par 3) in bounds, and chunk `c` is handed out once (the
        // caller's contract), so no two live slices overlap.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(start), len) }
    }
}

macro_rules! chunks_tuple {
    ($($name:ident $index:tt),+) => {
        impl<$($name: Chunks),+> Chunks for ($($name,)+) {
            type Item = ($($name::Item,)+);
            fn count(&self) -> usize {
                [$(self.$index.count()),+].into_iter().min().unwrap_or(0)
            }
            unsafe fn take(&self, c: usize) -> Self::Item {
                // SAFETY: (par 3) forwarded contract: each part's chunk `c`
                // is taken once.
                unsafe { ($(self.$index.take(c),)+) }
            }
        }
    };
}
chunks_tuple!(A 0, B 1);
chunks_tuple!(A 0, B 1, C 2);
chunks_tuple!(A 0, B 1, C 2, D 3);

impl Team {
    /// Call `f(c, chunk c of each of `parts`)` for every chunk, as
    /// [`Team::for_each`] does; on the caller alone when there are fewer
    /// than `min` chunks (handing out a loop that short costs more than it
    /// saves).
    pub fn for_chunks<P: Chunks>(&self, parts: P, min: usize, f: impl Fn(usize, P::Item) + Sync) {
        let n = parts.count();
        // SAFETY: (par 1, par 3) both call the body once per index.
        let body = |c| f(c, unsafe { parts.take(c) });
        if n < min {
            (0..n).for_each(body);
        } else {
            self.for_each(n, body);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every item is run exactly once, on any team size, for loops
    /// shorter and longer than the claim word's reach, one after another.
    #[test]
    fn each_item_once() {
        for threads in [1, 2, 3] {
            let team = Team::new(threads);
            for n in [0, 1, 2, 7, 1000, MAX_CLAIMS + 5, 3 * MAX_CLAIMS] {
                let hits: Vec<AtomicUsize> = (0..n).map(|_| AtomicUsize::new(0)).collect();
                team.for_each(n, |i| {
                    hits[i].fetch_add(1, Ordering::Relaxed);
                });
                assert!(
                    hits.iter().all(|h| h.load(Ordering::Relaxed) == 1),
                    "n = {n}"
                );
            }
        }
    }

    /// Chunks zip as slices do, each written once.
    #[test]
    fn chunks_are_disjoint_and_complete() {
        let team = Team::new(2);
        let mut a = vec![0u32; 1003];
        let mut b = vec![0u64; 2006];
        team.for_chunks(
            (ChunksMut::new(&mut a, 10), ChunksMut::new(&mut b, 20)),
            2,
            |c, (x, y)| {
                for (k, v) in x.iter_mut().enumerate() {
                    *v += (c * 10 + k) as u32;
                }
                for (k, v) in y.iter_mut().enumerate() {
                    *v += (c * 20 + k) as u64;
                }
            },
        );
        assert!(a.iter().enumerate().all(|(i, &v)| v == i as u32));
        assert!(b.iter().enumerate().all(|(i, &v)| v == i as u64));
    }

    /// A loop after the members parked still runs every item (they are
    /// woken), and the team drops cleanly.
    #[test]
    fn runs_after_parking() {
        let team = Team::new(2);
        std::thread::sleep(YIELD + Duration::from_millis(20));
        let sum = AtomicUsize::new(0);
        team.for_each(100, |i| {
            sum.fetch_add(i, Ordering::Relaxed);
        });
        assert_eq!(sum.load(Ordering::Relaxed), 4950);
    }

    /// A panic in a body reaches the caller once the loop is done.
    #[test]
    fn a_panic_reaches_the_caller() {
        let team = Team::new(2);
        let r = catch_unwind(AssertUnwindSafe(|| {
            team.for_each(64, |i| {
                assert!(i != 40, "item 40");
            })
        }));
        assert!(r.is_err());
        let sum = AtomicUsize::new(0);
        team.for_each(10, |i| {
            sum.fetch_add(i, Ordering::Relaxed);
        });
        assert_eq!(sum.load(Ordering::Relaxed), 45);
    }
}
