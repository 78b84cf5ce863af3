//! Slices shared by the items of one team loop, for the band pipeline
//! (see [`super::bands`]), whose items hand results to later items.

use std::marker::PhantomData;

/// A slice that the items of one team loop write and read in parts that
/// the loop's schedule keeps apart in time: an item may take a range for
/// writing, or read elements, that no item running at the same time
/// writes. For loops whose items hand results to later items (see
/// [`super::bands`]), where a chunk per item
/// ([`ChunksMut`](super::ChunksMut)) cannot say who reads what.
pub struct SharedSlice<'a, T> {
    ptr: *mut T,
    len: usize,
    _life: PhantomData<&'a mut [T]>,
}

// SAFETY: (par 4) as for `ChunksMut`; the callers of the unsafe accessors
// keep concurrent accesses to one element apart.
unsafe impl<T: Send + Sync> Sync for SharedSlice<'_, T> {}
// SAFETY: (par 4) it stands for a `&mut [T]`, shared as `Sync` says.
unsafe impl<T: Send + Sync> Send for SharedSlice<'_, T> {}

impl<'a, T> SharedSlice<'a, T> {
    pub fn new(slice: &'a mut [T]) -> Self {
        SharedSlice {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            _life: PhantomData,
        }
    }

    /// Elements `range`, to write.
    ///
    /// # Safety
    /// No other thread reads or writes them while the slice lives.
    #[inline(always)]
    pub unsafe fn range_mut(&self, range: std::ops::Range<usize>) -> &'a mut [T] {
        assert!(range.start <= range.end && range.end <= self.len);
        // SAFETY: (par 4) in bounds; exclusive by the caller's contract.
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(range.start), range.len()) }
    }

    /// Element `i`, read.
    ///
    /// # Safety
    /// `i < len()`, and no thread writes element `i` meanwhile.
    #[inline(always)]
    pub unsafe fn get(&self, i: usize) -> T
    where
        T: Copy,
    {
        debug_assert!(i < self.len);
        // SAFETY: (par 4) the caller's contract.
        unsafe { self.ptr.add(i).read() }
    }
}

impl<'a, T> SharedSlice<'a, T> {
    /// The whole slice, to read by index (see [`Column`]).
    ///
    /// # Safety
    /// While the column lives, no thread writes an element read through
    /// it.
    pub unsafe fn column(&self) -> Column<'a, T> {
        Column {
            ptr: self.ptr,
            len: self.len,
            _life: PhantomData,
        }
    }
}

/// A slice to read by index while other parts of it are written: what a
/// pair task reads of the particles, which the step's pipeline moves band
/// by band meanwhile (see [`super::bands`]). No reference to the
/// whole slice exists, only to each element read, and the schedule keeps
/// the elements read apart from those written. Reads are bounds-checked.
pub struct Column<'a, T> {
    ptr: *const T,
    len: usize,
    _life: PhantomData<&'a [T]>,
}

impl<T> Clone for Column<'_, T> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<T> Copy for Column<'_, T> {}

// SAFETY: (par 4) a column only reads, and its creator keeps writes
// elsewhere.
unsafe impl<T: Sync> Sync for Column<'_, T> {}
// SAFETY: (par 4) it stands for a `&[T]`, which is `Send` for `T: Sync`.
unsafe impl<T: Sync> Send for Column<'_, T> {}

impl<'a, T> Column<'a, T> {
    /// A slice borrowed whole, which nothing writes meanwhile.
    pub fn of(slice: &'a [T]) -> Self {
        Column {
            ptr: slice.as_ptr(),
            len: slice.len(),
            _life: PhantomData,
        }
    }

    /// The first `n` elements (so that columns and slices cut to one
    /// length share their bounds checks).
    #[inline(always)]
    pub fn prefix(self, n: usize) -> Self {
        assert!(n <= self.len);
        Column { len: n, ..self }
    }
}

impl<T> std::ops::Index<usize> for Column<'_, T> {
    type Output = T;
    #[inline(always)]
    fn index(&self, i: usize) -> &T {
        assert!(i < self.len);
        // SAFETY: (par 4) in bounds; unwritten by the contract of the
        // column's creator.
        unsafe { &*self.ptr.add(i) }
    }
}
