//! Writes from several threads to disjoint elements of one slice: the seam between the pair
//! passes and the thread parallelism of a step ([`crate::pairs`]'s slabs).
//!
//! A symmetric pair pass adds each pair's term to both particles, so no partition of the pairs
//! gives each thread a slice of its own. The slabs of the pair build do give a guarantee, one
//! level up: the pairs of slab s touch particles of slabs s and s + 1 only, so the slabs of one
//! parity (s, s + 2, …) touch disjoint particles and can run at once. [`Disjoint`] is that
//! slice shared between the threads of one parity; its accessors are `unsafe`, and each caller
//! states why no other thread holds the same element.

use std::marker::PhantomData;

/// A mutable slice handed to several threads, each of which touches only elements no other
/// thread touches while the borrow lasts.
pub struct Disjoint<'a, T> {
    ptr: *mut T,
    len: usize,
    _slice: PhantomData<&'a mut [T]>,
}

// SAFETY: a `Disjoint` only hands out elements through `get`, whose contract is that no two
// threads touch the same element at once; with that, sharing it is sharing `&mut T`s of
// distinct elements, which is `Send` when `T` is.
unsafe impl<T: Send> Sync for Disjoint<'_, T> {}
unsafe impl<T: Send> Send for Disjoint<'_, T> {}

impl<'a, T> Disjoint<'a, T> {
    /// Borrow `slice` exclusively for the threads of one pass.
    pub fn new(slice: &'a mut [T]) -> Self {
        Disjoint {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            _slice: PhantomData,
        }
    }

    /// Element `i` (bounds-checked like a slice index).
    ///
    /// # Safety
    /// While the returned reference lives, no other thread may access element `i` through this
    /// `Disjoint`, and the calling thread may hold no other reference to it.
    #[inline(always)]
    #[allow(clippy::mut_from_ref)]
    pub unsafe fn get(&self, i: usize) -> &mut T {
        assert!(i < self.len, "index {i} out of {}", self.len);
        // SAFETY: in bounds (checked above), and exclusive by the caller's contract.
        unsafe { &mut *self.ptr.add(i) }
    }
}
