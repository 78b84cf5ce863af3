//! The step loop allocates nothing: a counting global allocator watches a
//! few hundred steps of running cases — a falling box with walls (one
//! moving, one removed), the flowing lattice (its own neighbour rebuilds)
//! and the settling lattice with a rebuild forced every 7 steps, in 3-D and
//! 2-D, on one and two threads — after a warm-up in which the buffers reach
//! their working sizes.
//!
//! One test only in this binary: the allocator counts every thread. The
//! counting allocator is the dozen lines below rather than a crate
//! (`stats_alloc`, `dhat`): all it needs is a switch and a counter.

mod common;

use diefill::bench::{BenchConfig, RunConfig, advance};
use diefill::case::{Dimension, parse_case};
use diefill::dem::dim::{Dim, Dim2, Dim3};
use diefill::dem::step::Stepper;
use diefill::dem::world::World;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

struct Counting;

static COUNTING: AtomicBool = AtomicBool::new(false);
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: every call is passed on to the system allocator unchanged; the
// count is a side effect only.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's contract, passed on.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.load(Ordering::Relaxed) {
            ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        }
        // SAFETY: the caller's contract, passed on (`ptr` is the system
        // allocator's, as every buffer here).
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as for `realloc`.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made while `steps` steps run after `warm` warm-up steps.
fn allocations_in_steps<D: Dim>(
    world: &mut World<D>,
    threads: usize,
    warm: u64,
    steps: u64,
    rebuild_every: Option<u64>,
) -> (usize, u64) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut stepper = Stepper::<D>::new();
    let run = |steps| RunConfig {
        steps,
        threads: Some(threads),
        rebuild_every,
    };
    // Warm-up: at least `warm` steps and two rebuilds (the lists swap with
    // their scratch copies, so both sets must have been filled once).
    let start = world.neighbours.rebuilds;
    advance(&pool, world, &mut stepper, &run(warm)).unwrap();
    for _ in 0..100 {
        if world.neighbours.rebuilds >= start + 2 {
            break;
        }
        advance(&pool, world, &mut stepper, &run(50)).unwrap();
    }
    let rebuilds = world.neighbours.rebuilds;
    ALLOCATIONS.store(0, Ordering::SeqCst);
    COUNTING.store(true, Ordering::SeqCst);
    advance(&pool, world, &mut stepper, &run(steps)).unwrap();
    COUNTING.store(false, Ordering::SeqCst);
    (
        ALLOCATIONS.load(Ordering::SeqCst),
        world.neighbours.rebuilds - rebuilds,
    )
}

#[test]
fn step_loop_does_not_allocate() {
    let case = parse_case(
        &common::falling_box_case(6, 1.0),
        Path::new("falling-box.toml"),
    )
    .unwrap();
    for threads in [1, 2] {
        // Walls (plane and rectangle), spheres thrown sideways hard enough
        // that the lists are rebuilt within the window.
        let mut w = World::<Dim3>::from_case(&case);
        for v in &mut w.particles.vel {
            *v *= 20.0;
        }
        let (n, rebuilds) = allocations_in_steps(&mut w, threads, 200, 3000, None);
        assert_eq!(n, 0, "falling box, {threads} thread(s): {n} allocations");
        assert!(rebuilds > 0, "falling box: no rebuild in the window");

        let flow = BenchConfig::for_particles(Dimension::Three, 3375, true);
        let mut w = flow.world::<Dim3>();
        let (n, rebuilds) = allocations_in_steps(&mut w, threads, 200, 300, None);
        assert_eq!(n, 0, "sc_flow 3-D, {threads} thread(s): {n} allocations");
        assert!(rebuilds > 0, "sc_flow: no rebuild in the window");

        let settle = BenchConfig::for_particles(Dimension::Three, 3375, false);
        let mut w = settle.world::<Dim3>();
        let (n, _) = allocations_in_steps(&mut w, threads, 20, 200, Some(7));
        assert_eq!(n, 0, "sc_settle 3-D, {threads} thread(s): {n} allocations");

        let settle2 = BenchConfig::for_particles(Dimension::Two, 4096, false);
        let mut w = settle2.world::<Dim2>();
        let (n, _) = allocations_in_steps(&mut w, threads, 20, 300, Some(7));
        assert_eq!(n, 0, "sc_settle 2-D, {threads} thread(s): {n} allocations");
    }
}
