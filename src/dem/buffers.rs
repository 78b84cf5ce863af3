//! The growth policy of the scratch buffers that the step and the
//! rebuilds reuse (a leaf module: the neighbour lists, the pair histories
//! and the stepper all size their buffers with it).

/// Make room for `n` entries in all; a buffer that must grow gets half as
/// much again to spare, so that a list whose length fluctuates around its
/// working size stops reallocating.
pub(crate) fn reserve_total<T>(v: &mut Vec<T>, n: usize) {
    if v.capacity() < n {
        v.reserve(n + n / 2 - v.len());
    }
}
