//! A per-thread counting global allocator for the no-allocation tests.
//!
//! A test binary installs it with
//! `#[global_allocator] static GLOBAL: ThreadCountingAllocator = ThreadCountingAllocator;`
//! and compares [`thread_allocations`] before and after the code under test. Only the calling
//! thread's allocations and reallocations are counted: the test harness allocates on other
//! threads, which must not be counted.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    /// Allocations made by this thread. A `const` thread-local `Cell<usize>` needs no
    /// allocation and no destructor, so the allocator may use it.
    static THREAD_ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count_one() {
    THREAD_ALLOCATIONS.with(|c| c.set(c.get() + 1));
}

/// This thread's allocations and reallocations so far (with [`ThreadCountingAllocator`]
/// installed as the global allocator; always 0 otherwise).
pub fn thread_allocations() -> usize {
    THREAD_ALLOCATIONS.with(Cell::get)
}

/// The system allocator, counting each allocation and reallocation of the calling thread.
#[derive(Clone, Copy, Debug, Default)]
pub struct ThreadCountingAllocator;

// SAFETY: every call is forwarded unchanged to the system allocator; only a counter is added.
unsafe impl GlobalAlloc for ThreadCountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_one();
        // SAFETY: the caller's contract for `alloc` is passed on as is.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` was allocated by `System` with `layout` (see `alloc`).
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_one();
        // SAFETY: the caller's contract for `realloc` is passed on as is.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
