//! A global allocator that puts large buffers in transparent huge pages.
//!
//! Why: the contact loop of a large loose powder reads a few scattered
//! records (the histories of the touching pairs, about one listed pair in
//! twenty) out of an array of tens of MiB. In 4 KiB pages each such read
//! missed the TLB as well as the cache, and a software prefetch of the
//! records did not hide it. sc_flow 50k on an AMD EPYC (Zen 3), one
//! thread: the loop's stall on the record was 11–12 % of the profile
//! with 4 KiB pages, with or without a prefetch, 9 % with the records in
//! huge pages, and the run 5–10 % faster side by side. Most distributions
//! leave transparent huge pages at `madvise`, so a process gets them only
//! where it asks.
//!
//! [`HugePages`] is the system allocator for every buffer under
//! [`HUGE_MIN`] bytes; a larger one gets an anonymous mapping of its own,
//! starting on a 2 MiB boundary and advised `MADV_HUGEPAGE` but for its
//! last 2 MiB, so that the kernel backs those 2 MiB stretches with huge
//! pages as they are first touched. Other systems keep the system
//! allocator throughout, and where huge pages are off the advice is
//! ignored. The binary installs it; the library does not, so that a
//! program linking the library keeps its own allocator.

use std::alloc::{GlobalAlloc, Layout, System};

/// Allocations from this size on get mappings of their own, with at least
/// one huge page (smaller buffers are not what the TLB misses on).
pub const HUGE_MIN: usize = 4 << 20;

/// The size of a transparent huge page on Linux with 4 KiB pages (x86-64;
/// elsewhere the advice covers fewer, larger pages or none).
const HUGE: usize = 2 << 20;

/// The system allocator, with buffers of at least [`HUGE_MIN`] bytes in
/// mappings of their own, aligned to and advised for huge pages.
#[derive(Debug, Default, Clone, Copy)]
pub struct HugePages;

/// Whether a buffer of this layout gets a mapping of its own.
#[inline]
fn mapped(layout: &Layout) -> bool {
    cfg!(target_os = "linux") && layout.size() >= HUGE_MIN && layout.align() <= HUGE
}

/// The length of the mapping that holds `size` bytes: whole small pages
/// (rounding up to whole huge pages made each buffer up to 2 MiB larger
/// in memory, +19 MiB on sc_settle 195k).
#[cfg(target_os = "linux")]
fn mapping_len(size: usize) -> usize {
    // SAFETY: sysconf has no preconditions.
    let page = unsafe { libc::sysconf(libc::_SC_PAGESIZE) };
    size.next_multiple_of(usize::try_from(page).unwrap_or(4096).max(1))
}

/// A fresh zeroed mapping of `size` bytes starting on a huge-page
/// boundary, advised `MADV_HUGEPAGE`; null if the system refuses. Not
/// through `malloc`: glibc serves buffers of up to 32 MiB from its heaps
/// once its threshold has adapted, from memory already touched in small
/// pages, and starts its own mappings 16 bytes past a page boundary.
#[cfg(target_os = "linux")]
unsafe fn map(size: usize) -> *mut u8 {
    let len = mapping_len(size);
    let span = len + HUGE;
    // SAFETY: a new private anonymous mapping, then the unaligned ends of
    // it unmapped; nothing else refers to these addresses.
    unsafe {
        let p = libc::mmap(
            std::ptr::null_mut(),
            span,
            libc::PROT_READ | libc::PROT_WRITE,
            libc::MAP_PRIVATE | libc::MAP_ANONYMOUS,
            -1,
            0,
        );
        if p == libc::MAP_FAILED {
            return std::ptr::null_mut();
        }
        let base = p as usize;
        let start = base.next_multiple_of(HUGE);
        let head = start - base;
        if head > 0 {
            libc::munmap(p, head);
        }
        let tail = span - head - len;
        if tail > 0 {
            libc::munmap((start + len) as *mut libc::c_void, tail);
        }
        advise(start, len);
        start as *mut u8
    }
}

/// Advise huge pages for the mapping of `len` bytes at `start` (huge-page
/// aligned), but its last 2 MiB: a huge page is resident whole once any
/// byte of it is touched, and the end of a buffer is where its unused
/// capacity lies (a vector doubled to 6 MiB holding 4.7 MiB: 1.3 MiB more
/// in memory, +18 MiB over sc_settle 195k's buffers).
#[cfg(target_os = "linux")]
unsafe fn advise(start: usize, len: usize) {
    let advised = len.saturating_sub(HUGE) & !(HUGE - 1);
    if advised > 0 {
        // SAFETY: the range lies inside a mapping of this allocator; the
        // advice changes no content. A hint: where huge pages are off,
        // the mapping keeps small ones.
        unsafe {
            libc::madvise(start as *mut libc::c_void, advised, libc::MADV_HUGEPAGE);
        }
    }
}

/// Shrink the mapping of `old` bytes at `ptr` (from [`map`]) to `new`
/// bytes in place; false if it would have to grow. (Growing is a fresh
/// mapping and a copy: `mremap` refuses a range of two kernel mappings,
/// which the advice of all but the last 2 MiB makes of every buffer.)
#[cfg(target_os = "linux")]
unsafe fn shrink(ptr: *mut u8, old: usize, new: usize) -> bool {
    let (old_len, new_len) = (mapping_len(old), mapping_len(new));
    if new_len < old_len {
        // SAFETY: the tail of a mapping of this allocator, past what the
        // buffer keeps.
        unsafe {
            libc::munmap(ptr.add(new_len).cast(), old_len - new_len);
        }
    }
    new_len <= old_len
}

#[cfg(target_os = "linux")]
unsafe fn unmap(ptr: *mut u8, size: usize) {
    // SAFETY: `ptr` came from `map(size)` (perhaps shrunk to `size`) and is
    // unmapped once.
    unsafe {
        libc::munmap(ptr.cast(), mapping_len(size));
    }
}

#[cfg(not(target_os = "linux"))]
unsafe fn map(_size: usize) -> *mut u8 {
    unreachable!("only Linux maps buffers of its own")
}

#[cfg(not(target_os = "linux"))]
unsafe fn shrink(_ptr: *mut u8, _old: usize, _new: usize) -> bool {
    unreachable!("only Linux maps buffers of its own")
}

#[cfg(not(target_os = "linux"))]
unsafe fn unmap(_ptr: *mut u8, _size: usize) {
    unreachable!("only Linux maps buffers of its own")
}

// SAFETY: small buffers are the system allocator's; a large one is a
// mapping of its own, at least as aligned as asked (huge-page aligned),
// released only by `dealloc` or `realloc` with the same layout.
unsafe impl GlobalAlloc for HugePages {
    #[inline]
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if mapped(&layout) {
            // SAFETY: `map` has no precondition; a mapping starts on a huge
            // page, as aligned as `mapped` allows.
            unsafe { map(layout.size()) }
        } else {
            // SAFETY: the caller's contract for `alloc`, passed on.
            unsafe { System.alloc(layout) }
        }
    }

    #[inline]
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if mapped(&layout) {
            // SAFETY: as in `alloc`; a fresh anonymous mapping reads as
            // zeros.
            unsafe { map(layout.size()) }
        } else {
            // SAFETY: the caller's contract for `alloc_zeroed`, passed on.
            unsafe { System.alloc_zeroed(layout) }
        }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: the caller guarantees that `new_size`, rounded up to
        // `layout.align()`, does not overflow.
        let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
        let (old_mapped, new_mapped) = (mapped(&layout), mapped(&new_layout));
        if !old_mapped && !new_mapped {
            // SAFETY: `ptr` is the system allocator's (a small buffer of
            // `layout`); the caller's contract for `realloc`, passed on.
            return unsafe { System.realloc(ptr, layout, new_size) };
        }
        // SAFETY: `ptr` is a mapping of this allocator of `layout.size()`
        // bytes (both layouts are mapped ones).
        if old_mapped && new_mapped && unsafe { shrink(ptr, layout.size(), new_size) } {
            return ptr;
        }
        // SAFETY: a fresh buffer of the new layout; the old one, valid for
        // `layout.size()` bytes, is copied up to the shorter length and
        // released once, with its own layout.
        unsafe {
            let new = self.alloc(new_layout);
            if !new.is_null() {
                std::ptr::copy_nonoverlapping(ptr, new, layout.size().min(new_size));
                self.dealloc(ptr, layout);
            }
            new
        }
    }

    #[inline]
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if mapped(&layout) {
            // SAFETY: a mapped layout's buffer came from `map` (perhaps
            // shrunk to this size) and is released once.
            unsafe { unmap(ptr, layout.size()) }
        } else {
            // SAFETY: a small buffer, the system allocator's.
            unsafe { System.dealloc(ptr, layout) }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Large and small buffers come back usable and zeroed where asked:
    /// the advice changes no content.
    #[test]
    fn advised_buffers_hold_their_contents() {
        for size in [64, HUGE_MIN, 3 * HUGE_MIN + 12345] {
            let layout_of = |n| Layout::from_size_align(n, 64).unwrap();
            let layout = layout_of(size);
            // SAFETY: each buffer is used within its size and released
            // once, with the layout it was last given.
            unsafe {
                let p = HugePages.alloc_zeroed(layout);
                assert!(!p.is_null());
                let s = std::slice::from_raw_parts_mut(p, size);
                assert!(s.iter().all(|&b| b == 0));
                s[size - 1] = 7;
                // Grow twice (each time to a fresh mapping), then shrink in
                // place below the mapped size: the contents move along.
                let grown = HugePages.realloc(p, layout, 2 * size);
                assert_eq!(*grown.add(size - 1), 7);
                let same = HugePages.realloc(grown, layout_of(2 * size), 2 * size + 1);
                assert_eq!(*same.add(size - 1), 7);
                if mapped(&layout) {
                    assert_eq!(grown as usize % HUGE, 0, "a mapping starts on a huge page");
                    assert_eq!(same as usize % HUGE, 0);
                }
                let small = HugePages.realloc(same, layout_of(2 * size + 1), size);
                assert_eq!(*small.add(size - 1), 7);
                HugePages.dealloc(small, layout_of(size));
            }
        }
    }
}
