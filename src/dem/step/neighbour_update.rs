//! Stage 1, the neighbour update: the lists are rebuilt when the Verlet
//! skin is exceeded, decided from what the last move found ([`Moves`]) or,
//! without such a record, from a scan of every position.

use super::integrate::Moves;
use crate::dem::dim::Dim;
use crate::dem::par::{PARALLEL_MIN, Team};
use crate::dem::world::World;
use std::sync::atomic::{AtomicBool, Ordering};

/// Rebuild the lists of `w` if they need it: from `moves`, the last
/// move's record, if it holds for `w`; else checked on `team`.
pub(super) fn update_lists<D: Dim>(team: &Team, w: &mut World<D>, moves: Option<Moves>) {
    let t = w.time;
    let rebuild = match moves {
        Some(m) if m.holds(w) => m.far || w.neighbours.stale(&w.particles, &w.walls, t),
        _ => moved_on(team, w),
    };
    if rebuild {
        w.neighbours
            .rebuild(&mut w.particles, &w.walls, t, &w.periodic);
    }
}

/// Whether the neighbour lists need a rebuild, the particles' part checked
/// in parallel on `team`.
pub(super) fn moved_on<D: Dim>(team: &Team, w: &World<D>) -> bool {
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
