//! This thread's lane batch, kept from task to task and step to step and
//! shared by the wall stage and the pair stage.

use crate::dem::contact::batch::{Body, LaneBatch};
use crate::dem::material::PairConstants;
use std::cell::RefCell;

thread_local! {
    /// One batch per thread, kept from task to task and step to step: a
    /// batch built per task cost two passes over its 17 KiB (building it
    /// and moving it into place) for every task of every step.
    static BATCH: RefCell<LaneBatch> = RefCell::new(LaneBatch::default());
}

/// Run `f` with this thread's batch (the wall stage's and the pair
/// stage's), emptied and set to the constants `pc` and the bodies `body`
/// (see [`LaneBatch::use_constants`] and [`LaneBatch::use_bodies`]). `f`
/// must not start parallel work (a task stolen meanwhile would find the
/// batch taken).
pub(super) fn with_batch<R>(
    pc: Option<&PairConstants>,
    body: Option<Body>,
    f: impl FnOnce(&mut LaneBatch) -> R,
) -> R {
    BATCH.with_borrow_mut(|batch| {
        batch.use_constants(pc);
        batch.use_bodies(body);
        f(batch)
    })
}
