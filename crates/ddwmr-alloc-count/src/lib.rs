//! A global allocator that forwards to the system allocator and counts every allocation, for
//! the test binaries that prove a loop allocates nothing. Install it in the test binary:
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: ddwmr_alloc_count::Counting = ddwmr_alloc_count::Counting;
//! ```
//!
//! then compare [`allocations`] before and after the code under test, after checking with
//! [`assert_installed`] that the counter sees allocations at all.
#![allow(unsafe_code)] // implementing GlobalAlloc is unsafe by definition

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

/// Counts allocations and reallocations, then forwards to [`System`].
pub struct Counting;

// SAFETY: every method forwards to `System` unchanged; the only addition is a counter.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations (and reallocations) so far in this process.
pub fn allocations() -> usize {
    ALLOCS.load(Ordering::SeqCst)
}

/// Panics unless [`Counting`] is the global allocator: otherwise a zero count proves nothing.
pub fn assert_installed() {
    let before = allocations();
    let v: Vec<u8> = Vec::with_capacity(16);
    std::hint::black_box(&v);
    assert!(allocations() > before, "ddwmr_alloc_count::Counting is not the global allocator");
}
