//! A counting global allocator for the "iterations allocate nothing" tests: counts the allocations
//! (and reallocations) made by the current thread inside [`count_allocs`], so other test threads do
//! not disturb the count. Included with `#[path = "support/alloc.rs"] mod alloc;`.

use std::alloc::{GlobalAlloc, Layout, System as SysAlloc};
use std::cell::Cell;

struct Counting;
thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}
fn bump() {
    if COUNTING.with(|c| c.get()) {
        COUNT.with(|c| c.set(c.get() + 1));
    }
}
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        bump();
        unsafe { SysAlloc.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { SysAlloc.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        bump();
        unsafe { SysAlloc.realloc(p, l, n) }
    }
}
#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` and returns its result with the number of allocations this thread made meanwhile.
pub fn count_allocs<R>(f: impl FnOnce() -> R) -> (R, usize) {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|c| c.set(true));
    let r = f();
    COUNTING.with(|c| c.set(false));
    (r, COUNT.with(|c| c.get()))
}

/// Allocations this thread made so far inside the current [`count_allocs`] (0 outside one).
#[allow(dead_code)]
pub fn allocations_so_far() -> usize {
    COUNT.with(|c| c.get())
}
