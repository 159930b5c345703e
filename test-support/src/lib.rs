//! Helpers shared by the workspace's test binaries (`cosim/tests/masters.rs`,
//! `tools/tests/cosim.rs`): a global allocator that counts the allocations of the
//! current thread, for the "the stepping loop does not allocate" tests. A test binary
//! installs it with
//!
//! ```ignore
//! #[global_allocator]
//! static COUNTING: nhwmm_test_support::Counting = nhwmm_test_support::Counting;
//! ```
//!
//! and compares [`allocations`] before and after the code under test.

#![deny(missing_docs)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting each `alloc` and `realloc` of the calling thread
/// (an FMU loaded as a `.so` allocates through its own Rust runtime, not this one).
pub struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// the allocation counter must wrap the system allocator (the workspace denies unsafe_code)
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCATIONS.with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(p, l, n) }
    }
}

/// The allocations of the current thread so far (through [`Counting`], once it is
/// the global allocator).
pub fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}
