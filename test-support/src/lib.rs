//! Helpers shared by the workspace's test binaries: where the packaged FMUs are
//! ([`packaged_dist`]), and a global allocator that counts the allocations of the
//! current thread, for the "the stepping loop does not allocate" tests
//! (`cosim/tests/masters.rs`, `tools/tests/cosim.rs`). A test binary installs it with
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
use std::path::{Path, PathBuf};

/// The directory of the packaged `.fmu` files that the tests load: `$NHWMM_DIST`
/// (`tools/test.sh` sets it), else the workspace's `dist/`. Panics, naming the
/// command that packages them, if the `.fmu` of a model identifier in `ids` is missing.
pub fn packaged_dist(ids: &[&str]) -> PathBuf {
    let dist = std::env::var_os("NHWMM_DIST")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../dist"));
    for id in ids {
        let p = dist.join(format!("{id}.fmu"));
        assert!(
            p.exists(),
            "{} is missing: run `cargo run --release -p nhwmm-tools -- package` first (tools/test.sh does)",
            p.display()
        );
    }
    dist
}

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
